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
    let opts = RunOptions {
        out: None,
        threads: 0,
        resolution: None,
        end_time: None,
        progress: false,
    };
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
            out: None,
            threads: 0,
            resolution: Some("coarse".into()),
            end_time: None,
            progress: false,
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
