//! Fluid–structure interaction in the one pair loop (issue 5, acceptance 2). Each test asserts
//! physics with a stated tolerance and can fail.

use cavisph::geometry::Geometry;
use cavisph::material::{MaterialLibrary, SolidMaterial, Strength, SymTensor};
use cavisph::particles::{Kind, Particles};
use cavisph::physics::eos::Tait;
use cavisph::scene::{InitialPressure, SceneBuilder, Shape};
use cavisph::simulation::{Setup, Simulation, SolidSetup};
use cavisph::validate::wave_transmission::{run, WaveOptions};
use glam::DVec2;

const DX: f64 = 10e-6;

fn steel() -> SolidMaterial {
    let mut m = MaterialLibrary::builtin().get("steel").unwrap().clone();
    m.strength = Strength::Elastic;
    m
}

fn setup(periodic_x: f64, m: SolidMaterial) -> Setup {
    Setup {
        periodic: [Some((0.0, periodic_x)), None],
        solid: Some(SolidSetup::new(m)),
        threads: 2,
        ..Setup::new(Geometry::Planar, DX)
    }
}

/// A flat water/steel interface at rest under 50 MPa (issue 5): the solid prestressed to
/// -50 MPa hydrostatic (on a roller layer with the same stress), the water at its Tait
/// density for 50 MPa under an Adami wall, laterally periodic. In 2000 steps no particle may
/// reach 1 % of p/Z1 = 0.33 m/s: the multiphase pair formula balances a uniform pressure
/// across the 7.8:1 density jump.
#[test]
fn flat_interface_under_uniform_pressure_stays_at_rest() {
    let m = steel();
    let p0 = 50e6;
    let width = 10.0 * DX;
    let tait = Tait::default();
    let rho_s = m.density * (1.0 + p0 / m.bulk_modulus());
    let mut sb = SceneBuilder::new(Geometry::Planar, DX, tait);
    let rect = |y0: f64, y1: f64| Shape::Rectangle {
        min: [0.0, y0],
        max: [width, y1],
    };
    sb.fill(
        &rect(0.0, 40.0 * DX),
        Kind::Fluid,
        DVec2::ZERO,
        &InitialPressure::Uniform { pressure: p0 },
    );
    sb.fill(
        &rect(40.0 * DX, 44.0 * DX),
        Kind::Wall,
        DVec2::ZERO,
        &InitialPressure::Uniform { pressure: p0 },
    );
    sb.fill_with_density(&rect(-40.0 * DX, 0.0), Kind::Solid, DVec2::ZERO, |_| rho_s);
    sb.fill_with_density(
        &rect(-44.0 * DX, -40.0 * DX),
        Kind::Roller,
        DVec2::ZERO,
        |_| rho_s,
    );
    let mut parts: Particles = sb.parts;
    for i in 0..parts.n_owned {
        if parts.kind[i].is_solid() {
            parts.mass[i] = rho_s * DX * DX;
            parts.stress[i] = SymTensor::default(); // hydrostatic: no deviator
        }
    }
    let mut sim = Simulation::new(setup(width, m), parts).expect("start");
    let mut vmax: f64 = 0.0;
    for _ in 0..2000 {
        sim.step().expect("stable");
        let v = (0..sim.parts.n_owned)
            .map(|i| sim.parts.v[i].length())
            .fold(0.0, f64::max);
        vmax = vmax.max(v);
    }
    println!("max |v| over 2000 steps: {vmax:.3e} m/s");
    assert!(vmax < 0.33, "max |v| = {vmax} m/s");
}

/// The first liquid row on the solid stays quiet in the axisymmetric transmission test
/// (issue 5): coarse water/steel at 1 MPa, the column on the axis inside the slip plane.
/// Over 1.0-1.85 us (after the transmitted wave has passed the interface, before the piston
/// echo) the largest |v_r| of a liquid particle within dx of the interface must stay below
/// 1 % of the particle velocity p/Z1 of the incident wave. Measured: 1.0e-4 m/s with the
/// default `extrapolated` coupling; with the former `normal` coupling (the solid's normal
/// stress in the liquid pairs) a ripple alternating from particle to particle grew there to
/// 0.04 m/s by 1.77 us (at medium it reached 0.6 m/s and failed T and R by 8 %).
#[test]
fn axisymmetric_first_liquid_row_stays_quiet() {
    use cavisph::run::{run_case_observed, RunOptions};
    use cavisph::validate::wave_transmission::wave_case;
    let opts = WaveOptions {
        solid: "steel".into(),
        amplitude: 1e6,
        resolution: "coarse".into(),
        out: std::env::temp_dir(),
        threads: 2,
        geometry: Geometry::Axisymmetric,
    };
    let case = wave_case(&opts).expect("case");
    let tait = Tait::default();
    let u_p = opts.amplitude / (tait.rho0 * tait.c0);
    let mut vr_max: f64 = 0.0;
    let mut observer = |sim: &Simulation| -> bool {
        if (1.0e-6..=1.85e-6).contains(&sim.t) {
            let p = &sim.parts;
            for i in 0..p.n_owned {
                if p.kind[i] == Kind::Fluid && p.x[i].y < DX {
                    vr_max = vr_max.max(p.v[i].x.abs());
                }
            }
        }
        false
    };
    let ro = RunOptions {
        out: None,
        threads: 2,
        resolution: Some("coarse".into()),
        end_time: Some(1.86e-6),
        progress: false,
    };
    run_case_observed(&case, &ro, &mut observer).expect("run");
    println!("first liquid row: max |v_r| = {vr_max:.3e} m/s (u_p = {u_p:.3e})");
    assert!(vr_max < 0.01 * u_p, "max |v_r| = {vr_max} m/s");
}

/// The coarse water/steel transmission (1 MPa, planar) against the exact impedance matching:
/// T, R within 8 % (the CI bound; medium is held to 3 % by hand) and c_L within 1 %.
#[test]
fn coarse_water_steel_coefficients() {
    let out = std::env::temp_dir().join(format!("cavisph-fsi-{}", std::process::id()));
    let r = run(&WaveOptions {
        solid: "steel".into(),
        amplitude: 1e6,
        resolution: "coarse".into(),
        out,
        threads: 0,
        geometry: Geometry::Planar,
    })
    .expect("runs");
    let et = r.transmission / r.transmission_reference - 1.0;
    let er = r.reflection / r.reflection_reference - 1.0;
    let ec = r.c_l_measured / r.c_l_theory - 1.0;
    println!("T {et:+.4}, R {er:+.4}, c_L {ec:+.4}");
    assert!(et.abs() <= 0.08 && er.abs() <= 0.08, "T {et}, R {er}");
    assert!(ec.abs() <= 0.01, "c_L {ec}");
}

/// A laterally periodic steel plate of width `width`: 30 dx of solid with its top row at
/// -0.5 dx, on 4 dx of roller layer.
fn steel_plate(sb: &mut SceneBuilder, width: f64, rho0: f64) {
    let rect = |y0: f64, y1: f64| Shape::Rectangle {
        min: [0.0, y0],
        max: [width, y1],
    };
    sb.fill_with_density(&rect(-30.0 * DX, 0.0), Kind::Solid, DVec2::ZERO, |_| rho0);
    sb.fill_with_density(
        &rect(-34.0 * DX, -30.0 * DX),
        Kind::Roller,
        DVec2::ZERO,
        |_| rho0,
    );
}

/// A 100 m/s water column hits a steel plate (coarse): no liquid particle ends below the
/// surface through the top row of solid particles, nor closer than 0.5 dx to a solid particle,
/// and the penalty contact (physics::solid::contact_potential) never engages: the impact is
/// carried by the pressure term alone.
#[test]
fn impacting_water_does_not_penetrate_the_plate() {
    let m = steel();
    let width = 20.0 * DX;
    let tait = Tait::default();
    let rho0 = m.density;
    let mut sb = SceneBuilder::new(Geometry::Planar, DX, tait);
    let rect = |y0: f64, y1: f64| Shape::Rectangle {
        min: [0.0, y0],
        max: [width, y1],
    };
    sb.fill(
        &rect(0.5 * DX, 30.5 * DX),
        Kind::Fluid,
        DVec2::new(0.0, -100.0),
        &InitialPressure::Uniform { pressure: 0.0 },
    );
    steel_plate(&mut sb, width, rho0);
    let mut sim = Simulation::new(setup(width, m), sb.parts).expect("start");
    let mut worst_gap = f64::INFINITY;
    let mut worst_depth = f64::NEG_INFINITY;
    let mut contact: f64 = 0.0;
    for step in 0..1500 {
        sim.step().expect("stable");
        contact = contact.max(sim.state_energy().contact);
        if step % 10 != 0 {
            continue;
        }
        let n = sim.parts.n_owned;
        // surface: the top row of solid particles, interpolated per lateral cell of dx
        let cells = (width / DX).round() as usize;
        let mut top = vec![f64::NEG_INFINITY; cells];
        for i in (0..n).filter(|&i| sim.parts.kind[i] == Kind::Solid) {
            let c = ((sim.parts.x[i].x / DX) as usize).min(cells - 1);
            top[c] = top[c].max(sim.parts.x[i].y);
        }
        for i in (0..n).filter(|&i| sim.parts.kind[i] == Kind::Fluid) {
            let x = sim.parts.x[i];
            let c = ((x.x / DX) as usize).min(cells - 1);
            worst_depth = worst_depth.max(top[c] - x.y);
            for j in (0..n).filter(|&j| sim.parts.kind[j] == Kind::Solid) {
                let mut d = x - sim.parts.x[j];
                d.x -= width * (d.x / width).round();
                worst_gap = worst_gap.min(d.length());
            }
        }
    }
    println!(
        "closest liquid-solid distance {:.3} dx, deepest liquid below the top row {:.3} dx",
        worst_gap / DX,
        worst_depth / DX
    );
    assert!(
        worst_depth < 0.0,
        "liquid below the solid surface by {worst_depth:e} m"
    );
    assert!(
        worst_gap >= 0.5 * DX,
        "liquid {:.3} dx from a solid particle",
        worst_gap / DX
    );
    // the pressure term alone keeps a compressed liquid off the solid: the penalty contact
    // (range 0.75 dx) never acts here
    assert!(contact == 0.0, "contact potential {contact:e} J");
}

/// Spray on steel: lone liquid particles at the -10 MPa clip density (no liquid neighbour
/// within 2h: 5 dx apart, laterally periodic), 1.5 dx above the top solid row, hit a steel
/// plate head-on at `speed`. Returns the closest liquid-solid distance over the impact in dx,
/// 0 if the run stopped on the penetration criterion (any other stop fails the test).
fn spray_impact(speed: f64, contact_range: f64, contact_core: f64) -> f64 {
    let m = steel();
    let width = 20.0 * DX;
    let tait = Tait::default();
    let rho0 = m.density;
    let mut sb = SceneBuilder::new(Geometry::Planar, DX, tait);
    steel_plate(&mut sb, width, rho0);
    let mut parts = sb.parts;
    let rho_c = tait.density(-10e6);
    let area = DX * DX;
    for k in 0..4 {
        let x = DVec2::new((0.5 + 5.0 * k as f64) * DX, (1.0 + 0.05 * k as f64) * DX);
        parts.push(
            x,
            DVec2::new(0.0, -speed),
            rho_c,
            rho_c * area,
            Kind::Fluid,
            area,
        );
    }
    let mut s = setup(width, m);
    let sn = &mut s.solid.as_mut().unwrap().numerics;
    (sn.contact_range, sn.contact_core) = (contact_range, contact_core);
    let mut sim = Simulation::new(s, parts).expect("start");
    let mut gap = f64::INFINITY;
    // the approach (1.5 dx) and the bounce
    let t_end = 6.0 * DX / speed;
    while sim.t < t_end {
        if let Err(e) = sim.step() {
            let msg = e.to_string();
            assert!(msg.contains("inside the solid"), "unexpected stop: {msg}");
            return 0.0;
        }
        let n = sim.parts.n_owned;
        for i in (0..n).filter(|&i| sim.parts.kind[i] == Kind::Fluid) {
            for j in (0..n).filter(|&j| sim.parts.kind[j] == Kind::Solid) {
                let mut d = sim.parts.x[i] - sim.parts.x[j];
                d.x -= width * (d.x / width).round();
                gap = gap.min(d.length());
            }
        }
    }
    gap / DX
}

/// The penalty contact (physics::solid::contact_potential) is the backstop when the
/// pressure term is overwhelmed. Lone spray particles at the -10 MPa clip are stopped by the
/// compression of their own density alone down to about 3000 m/s (closest approach
/// 0.54 dx, measured); at 3500 m/s that fails and the run stops on the penetration
/// criterion (0.5 dx). With the default contact (range 0.75 dx, core 0.3 dx) they stay
/// beyond 0.5 dx (measured 0.549 dx); with the session-6 form without a core they do not.
#[test]
fn contact_keeps_hypervelocity_spray_off_the_solid() {
    let without = spray_impact(3500.0, 0.0, 0.0);
    let coreless = spray_impact(3500.0, 0.75, 0.0);
    let with = spray_impact(3500.0, 0.75, 0.3);
    println!("closest approach: {without:.3} dx without the contact, {coreless:.3} dx coreless, {with:.3} dx with the default");
    // both stop on the penetration criterion (spray_impact's 0), which must catch them
    assert!(
        without == 0.0,
        "without the contact: {without:.3} dx, not stopped"
    );
    assert!(
        coreless == 0.0,
        "without the core: {coreless:.3} dx, not stopped"
    );
    assert!(with >= 0.5, "with the contact: {with:.3} dx");
}

/// Free slip (issue 5): the solid slides tangentially under still water at 1 MPa (Adami wall
/// on top, laterally periodic). The pair force is central with the solid's normal traction,
/// so after 1000 steps the water's mean tangential velocity is < 1 % of the solid's.
#[test]
fn sliding_solid_leaves_the_water_at_rest() {
    tangential_motion_under_water(false);
}

/// Free slip for a tangential shear wave: the solid starts with v_x = v0 cos(pi d / (2 L)),
/// d the depth below its surface, L = 20 dx (a standing shear wave, largest at the surface,
/// fixed at the roller); over 1000 steps (several shear periods) the water's mean tangential
/// velocity never exceeds 1 % of v0.
#[test]
fn tangential_shear_wave_puts_under_one_percent_into_the_water() {
    tangential_motion_under_water(true);
}

fn tangential_motion_under_water(wave: bool) {
    let m = steel();
    let p0 = 1e6;
    let width = 10.0 * DX;
    let tait = Tait::default();
    let rho_s = m.density * (1.0 + p0 / m.bulk_modulus());
    let mut sb = SceneBuilder::new(Geometry::Planar, DX, tait);
    let rect = |y0: f64, y1: f64| Shape::Rectangle {
        min: [0.0, y0],
        max: [width, y1],
    };
    let v0 = 10.0;
    sb.fill(
        &rect(0.0, 20.0 * DX),
        Kind::Fluid,
        DVec2::ZERO,
        &InitialPressure::Uniform { pressure: p0 },
    );
    sb.fill(
        &rect(20.0 * DX, 24.0 * DX),
        Kind::Wall,
        DVec2::ZERO,
        &InitialPressure::Uniform { pressure: p0 },
    );
    sb.fill_with_density(
        &rect(-20.0 * DX, 0.0),
        Kind::Solid,
        DVec2::new(v0, 0.0),
        |_| rho_s,
    );
    sb.fill_with_density(
        &rect(-24.0 * DX, -20.0 * DX),
        Kind::Roller,
        DVec2::new(v0, 0.0),
        |_| rho_s,
    );
    let mut parts: Particles = sb.parts;
    for i in 0..parts.n_owned {
        if parts.kind[i].is_solid() {
            parts.mass[i] = rho_s * DX * DX;
        }
    }
    if wave {
        for i in 0..parts.n_owned {
            if parts.kind[i].is_solid() {
                let d = (-parts.x[i].y).max(0.0);
                let f = (std::f64::consts::FRAC_PI_2 * d / (20.0 * DX))
                    .cos()
                    .max(0.0);
                parts.v[i] = DVec2::new(v0 * f, 0.0);
            }
        }
    }
    let mut sim = Simulation::new(setup(width, m), parts).expect("start");
    let mut worst: f64 = 0.0;
    for _ in 0..1000 {
        sim.step().expect("stable");
        let (mut s, mut k) = (0.0, 0);
        for i in 0..sim.parts.n_owned {
            if sim.parts.kind[i] == Kind::Fluid {
                s += sim.parts.v[i].x;
                k += 1;
            }
        }
        worst = worst.max((s / k as f64).abs());
    }
    println!("largest mean tangential water velocity over the run: {worst:.3e} m/s");
    assert!(worst < 0.01 * v0, "water dragged to {worst} m/s");
    if wave {
        return;
    }
    let n = sim.parts.n_owned;
    let (mut vw, mut k) = (0.0, 0);
    let (mut vs, mut ks) = (0.0, 0);
    for i in 0..n {
        match sim.parts.kind[i] {
            Kind::Fluid => {
                vw += sim.parts.v[i].x;
                k += 1;
            }
            Kind::Solid => {
                vs += sim.parts.v[i].x;
                ks += 1;
            }
            _ => {}
        }
    }
    let (vw, vs) = (vw / k as f64, vs / ks as f64);
    println!("mean tangential velocity: water {vw:.4e} m/s, solid {vs:.4e} m/s");
    assert!(vw.abs() < 0.01 * v0, "water dragged to {vw} m/s");
    assert!((vs - v0).abs() < 0.01 * v0, "solid slowed to {vs} m/s");
}
