//! Issue 6 (acceptance 3, partly): the seed's bubble near an A-2205 wall at coarse resolution
//! (R0/dx = 15): the re-entrant jet forms and points at the wall, and no liquid particle
//! penetrates the solid or comes closer than 0.5 dx to a solid particle.

use cavisph::case::Case;
use cavisph::particles::Kind;
use cavisph::run::{run_case_observed, RunOptions};
use cavisph::simulation::Simulation;

/// Upper and lower surface of the void on the axis (the liquid particles next to the axis
/// bounding the largest gap along z), m.
fn axis_void(sim: &Simulation, dx: f64) -> Option<(f64, f64)> {
    let p = &sim.parts;
    let mut zs: Vec<f64> = (0..p.n_owned)
        .filter(|&i| p.kind[i] == Kind::Fluid && p.x[i].x < dx)
        .map(|i| p.x[i].y)
        .collect();
    zs.sort_by(f64::total_cmp);
    zs.windows(2)
        .filter(|w| w[1] - w[0] > 2.5 * dx)
        .max_by(|a, b| (a[1] - a[0]).total_cmp(&(b[1] - b[0])))
        .map(|w| (w[1], w[0]))
}

#[test]
fn jet_points_at_the_wall_and_no_liquid_enters_the_solid() {
    let text = include_str!("../cases/bubble_near_wall.toml");
    let mut case = Case::from_toml(text, "cases/bubble_near_wall.toml").unwrap();
    case.run.end_time = 0.9e-6; // up to the closure of the void on the axis
    let dx = case.dx(None).unwrap().1;
    let (mut first, mut last) = (None, None);
    let mut closest = f64::INFINITY;
    let mut observer = |sim: &Simulation| -> bool {
        if let Some(v) = axis_void(sim, dx) {
            if first.is_none() && sim.t > 0.1e-6 {
                first = Some(v);
            }
            last = Some(v);
        }
        if sim.step.is_multiple_of(20) {
            let p = &sim.parts;
            let solid: Vec<usize> = (0..p.n_owned)
                .filter(|&i| p.kind[i] == Kind::Solid)
                .collect();
            for i in (0..p.n_owned).filter(|&i| p.kind[i] == Kind::Fluid && p.x[i].y < 3.0 * dx) {
                for &j in &solid {
                    closest = closest.min(p.x[i].distance(p.x[j]));
                }
            }
        }
        false
    };
    let opts = RunOptions::default(); // quiet, all cores, the case's resolution
    run_case_observed(&case, &opts, &mut observer).expect("runs");
    let ((top0, bottom0), (top1, bottom1)) = (first.unwrap(), last.unwrap());
    let (d_top, d_bottom) = (top0 - top1, bottom1 - bottom0);
    println!(
        "axis void: top {:.0} -> {:.0} um, bottom {:.0} -> {:.0} um; closest liquid-solid {:.2} dx",
        top0 * 1e6,
        top1 * 1e6,
        bottom0 * 1e6,
        bottom1 * 1e6,
        closest / dx
    );
    // the far side of the bubble travels towards the wall much more than the near side
    assert!(
        d_top > 3.0 * d_bottom.max(dx),
        "top moved {d_top:e} m, bottom {d_bottom:e} m"
    );
    assert!(
        closest >= 0.5 * dx,
        "liquid {:.2} dx from the solid",
        closest / dx
    );
}

/// Issue 6 (rayleigh variant, coarse): a vacuum bubble collapsing from rest in liquid at a
/// uniform 50 MPa takes longer next to the prestressed A-2205 block than in free liquid at
/// the same resolution: wall_time_ratio = T_wall / T_free in [1.08, 1.30] (the issue's
/// bounds around Rattray's 1 + 0.205 R0/d = 1.154), T = t_minvol of observe::collapse.
#[test]
fn rayleigh_collapse_is_slower_next_to_the_wall() {
    use cavisph::validate::bubble_near_wall::{rayleigh_case, WallKind, RATIO_BOUNDS};
    let t_min = |wall: Option<WallKind>| {
        let case = rayleigh_case(wall, "coarse").unwrap();
        let opts = RunOptions {
            resolution: Some("coarse".into()),
            ..RunOptions::default()
        };
        let r = run_case_observed(&case, &opts, &mut |_| false).expect("runs");
        r.summary.metrics["t_minvol"].as_f64().expect("t_minvol")
    };
    let (tw, tf) = (t_min(Some(WallKind::Elastoplastic)), t_min(None));
    let ratio = tw / tf;
    println!("T_wall {tw:.4e} s, T_free {tf:.4e} s, wall_time_ratio {ratio:.4}");
    assert!(
        (RATIO_BOUNDS.0..=RATIO_BOUNDS.1).contains(&ratio),
        "wall_time_ratio {ratio}"
    );
}

/// The seed case's geometry without the bubble, shortened (liquid column 0.4 mm, block
/// 0.3 mm deep with absorbing bottom and outer faces): a plane 50 MPa wave from the piston.
/// `wall` is "solid" (A-2205) or "wall" (fixed wall particles, the rigid variant).
fn plane_wave_case(wall: &str) -> Case {
    let solid = if wall == "solid" {
        "[solid]\nmaterial = \"a2205\"\nabsorbing = { bottom = -0.3e-3, outer = 1.04e-3 }\n"
    } else {
        ""
    };
    let bottom = if wall == "solid" { -0.3e-3 } else { -0.05e-3 };
    let text = format!(
        r#"
name = "plane_wave_on_{wall}"
geometry = "axisymmetric"
[resolution]
default = "coarse"
dx = {{ coarse = 10e-6 }}
[run]
end_time = 0.48e-6
{solid}
[piston]
velocity = [0.0, -31.97]
t_ramp = 20e-9
[[particles]]
name = "liquid"
kind = "fluid"
shape = {{ type = "rectangle", min = [0.0, 0.0], max = [1.0e-3, 0.4e-3] }}
[[particles]]
name = "piston"
kind = "piston"
shape = {{ type = "rectangle", min = [0.0, 0.4e-3], max = [1.04e-3, 0.44e-3] }}
[[particles]]
name = "lateral wall"
kind = "wall"
shape = {{ type = "rectangle", min = [1.0e-3, 0.0], max = [1.04e-3, 0.4e-3] }}
[[particles]]
name = "specimen"
kind = "{wall}"
shape = {{ type = "rectangle", min = [0.0, {bottom:e}], max = [1.04e-3, 0.0] }}
"#
    );
    Case::from_toml(&text, "plane_wave").unwrap()
}

/// Issue 6 (the wall-pressure sensor, `wall.csv`): under a plane 50 MPa wave the two sensors
/// read the impedance-matching values. Rigid wall (Adami pressure of the top wall row): the
/// Tait shock reflected to rest, 104.17 MPa; A-2205 (-sigma_zz of the top solid row): the
/// exact Tait/elastic matching with Z2 = rho c_L, 100.20 MPa (`reference::impedance`).
/// Mean of the axis sensor over 0.1 us of the plateau, from 0.1 us after the front's
/// arrival (the coarse front rings for about 0.05 us) to before the wave reflected at the
/// wall comes back from the piston. Tolerance 1.5 %: well below the 4 % by which the rigid
/// and the steel values differ in theory, so a sensor that read the other wall's value
/// fails; measured +0.09 % (steel) and -0.48 % (rigid). The readings must also come out in
/// the impedance order (rigid higher).
#[test]
fn wall_sensors_read_impedance_matching_under_a_plane_wave() {
    use cavisph::observe::solid::WallSensor;
    use cavisph::reference::impedance::tait_on_elastic;
    let plateau = |wall: &str| -> f64 {
        let case = plane_wave_case(wall);
        let mut sensor: Option<WallSensor> = None;
        let mut observer = |sim: &Simulation| -> bool {
            let s = sensor.get_or_insert_with(|| WallSensor::new(sim, 3, 2e-9).expect("sensor"));
            s.sample(sim);
            false
        };
        let opts = RunOptions::default();
        run_case_observed(&case, &opts, &mut observer).expect("runs");
        let s = sensor.unwrap();
        // arrival: the axis reading first crosses 25 MPa (half the incident amplitude)
        let t_a = s
            .history
            .iter()
            .find(|(_, row)| row[0] > 25e6)
            .map(|(t, _)| *t)
            .expect("the front reaches the wall");
        let window: Vec<f64> = s
            .history
            .iter()
            .filter(|(t, _)| *t >= t_a + 0.1e-6 && *t < t_a + 0.2e-6)
            .map(|(_, row)| row[0])
            .collect();
        let mean = window.iter().sum::<f64>() / window.len() as f64;
        println!(
            "{wall}: arrival {:.3} us, plateau {:.2} MPa",
            t_a * 1e6,
            mean / 1e6
        );
        mean
    };
    let steel_case = plane_wave_case("solid");
    let tait = steel_case.tait();
    let a2205 = steel_case
        .solid
        .as_ref()
        .unwrap()
        .resolve_material()
        .unwrap();
    let z_steel = a2205.density * a2205.longitudinal_speed();
    let p_steel = 50e6 * tait_on_elastic(&tait, 50e6, z_steel).transmission;
    let p_rigid = 50e6 * tait_on_elastic(&tait, 50e6, 1e30).transmission;
    let (steel, rigid) = (plateau("solid"), plateau("wall"));
    println!(
        "theory: steel {:.2} MPa, rigid {:.2} MPa",
        p_steel / 1e6,
        p_rigid / 1e6
    );
    assert!(
        (steel / p_steel - 1.0).abs() < 0.015,
        "steel {steel:e} vs {p_steel:e}"
    );
    assert!(
        (rigid / p_rigid - 1.0).abs() < 0.015,
        "rigid {rigid:e} vs {p_rigid:e}"
    );
    assert!(rigid > steel, "rigid {rigid:e} not above steel {steel:e}");
}
