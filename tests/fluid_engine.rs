//! Tests of the fluid engine (issue: axisymmetric SPH fluid engine). Each asserts physics
//! with a stated tolerance and can fail.

use cavisph::geometry::Geometry;
use cavisph::particles::{Kind, Particles};
use cavisph::physics::eos::Tait;
use cavisph::scene::{InitialPressure, SceneBuilder, Shape};
use cavisph::simulation::{Numerics, Setup, Simulation};
use glam::DVec2;

const DX: f64 = 1e-6;

fn setup(geometry: Geometry, periodic: [Option<(f64, f64)>; 2], threads: usize) -> Setup {
    Setup {
        periodic,
        threads,
        ..Setup::new(geometry, DX)
    }
}

/// Axisymmetric lattice r in [0, 20h], z periodic over `lz`, with a pressure-carrying
/// outer wall (Adami), the pressure field given by `p(x)`.
fn axis_lattice(p: impl Fn(DVec2) -> f64, lz: f64) -> (Particles, f64) {
    let h = Numerics::default().h_over_dx * DX;
    let rmax = (20.0 * h / DX).round() * DX;
    let tait = Tait::default();
    let mut sb = SceneBuilder::new(Geometry::Axisymmetric, DX, tait);
    sb.fill(
        &Shape::Rectangle {
            min: [0.0, 0.0],
            max: [rmax, lz],
        },
        Kind::Fluid,
        DVec2::ZERO,
        &InitialPressure::Uniform { pressure: 0.0 },
    );
    let layers = (2.0 * h / DX).ceil() + 1.0;
    sb.fill(
        &Shape::Rectangle {
            min: [0.0, 0.0],
            max: [rmax + layers * DX, lz],
        },
        Kind::Wall,
        DVec2::ZERO,
        &InitialPressure::Uniform { pressure: 0.0 },
    );
    let mut parts = sb.parts;
    for i in 0..parts.n_owned {
        let rho = tait.density(p(parts.x[i]));
        parts.rho[i] = rho;
        if parts.kind[i] == Kind::Fluid {
            parts.mass[i] = Geometry::Axisymmetric.particle_mass(parts.x[i], rho, DX * DX);
        }
    }
    (parts, rmax)
}

/// Uniform p0 on the lattice: |a| rho0 h / p0 < 1e-3 for every liquid particle, also for
/// r < 2h.
fn assert_uniform_pressure_equilibrium(sim: &Simulation, p0: f64) {
    let h = Numerics::default().h_over_dx * DX;
    let rho0 = 1000.0;
    for i in 0..sim.parts.n_owned {
        if sim.parts.kind[i] == Kind::Fluid {
            let a = sim.acc[i].length() * rho0 * h / p0;
            assert!(
                a < 1e-3,
                "uniform p: |a| rho h / p = {a} at {:?}",
                sim.parts.x[i] / DX
            );
        }
    }
}

/// Runs 1000 steps; returns the largest liquid speed (m/s) and |rho/rho_init - 1| seen.
fn quiescent_extremes(sim: &mut Simulation, rho_init: f64) -> (f64, f64) {
    let (mut vmax, mut drho): (f64, f64) = (0.0, 0.0);
    for _ in 0..1000 {
        sim.step().unwrap();
        for i in 0..sim.parts.n_owned {
            if sim.parts.kind[i] == Kind::Fluid {
                vmax = vmax.max(sim.parts.v[i].length());
                drho = drho.max((sim.parts.rho[i] / rho_init - 1.0).abs());
            }
        }
    }
    (vmax, drho)
}

/// physics-notes §2.4 lattice tests: uniform p, p linear in z, p linear in r. The initial
/// accelerations must be those of -(1/rho) grad p.
#[test]
fn axis_lattice_uniform_and_linear_pressure() {
    let h = Numerics::default().h_over_dx * DX;
    // uniform p: |a| < 1e-3 p/(rho h) everywhere, also for r < 2h (the notes' signed-ghost
    // GS09 variant gives 0.027 in the first row; the area-weighted form is exact on a lattice)
    let p0 = 60e6;
    let lz = 24.0 * DX;
    let (parts, rmax) = axis_lattice(|_| p0, lz);
    let sim = Simulation::new(
        setup(Geometry::Axisymmetric, [None, Some((0.0, lz))], 2),
        parts,
    )
    .unwrap();
    assert_uniform_pressure_equilibrium(&sim, p0);
    // linear in z (non-periodic z: check the rows away from the z ends): a_z = -G/rho within 1 %
    let g = 1e12; // Pa/m: 1 MPa per micrometre, 24 MPa over the column
    let lz = 40.0 * DX;
    let (parts, _) = axis_lattice(|x| p0 + g * (x.y - 0.5 * lz), lz);
    let sim = Simulation::new(setup(Geometry::Axisymmetric, [None, None], 2), parts).unwrap();
    let mut checked = 0;
    for i in 0..sim.parts.n_owned {
        let x = sim.parts.x[i];
        if sim.parts.kind[i] == Kind::Fluid
            && x.y > 2.5 * h
            && x.y < lz - 2.5 * h
            && x.x < rmax - 2.5 * h
        {
            let want = -g / sim.parts.rho[i];
            let az = sim.acc[i].y;
            assert!(
                (az / want - 1.0).abs() < 0.01,
                "linear z: a_z {az} vs {want} at {:?}",
                x / DX
            );
            assert!(
                sim.acc[i].x.abs() < 0.01 * want.abs(),
                "linear z: a_r {} at {:?}",
                sim.acc[i].x,
                x / DX
            );
            checked += 1;
        }
    }
    assert!(checked > 100);
    // linear in r: a_r = -G/rho within 2 % for r > 2h (physics-notes: the symmetric form is
    // 2 % at r = 7.5 dx with h = 1.6 dx; the mirror ghost sees p even in r, so the kink at
    // r = 0 is real for r < 2h)
    let lz = 24.0 * DX;
    let (parts, _) = axis_lattice(|x| p0 + g * x.x, lz);
    let sim = Simulation::new(
        setup(Geometry::Axisymmetric, [None, Some((0.0, lz))], 2),
        parts,
    )
    .unwrap();
    let mut checked = 0;
    for i in 0..sim.parts.n_owned {
        let x = sim.parts.x[i];
        if sim.parts.kind[i] == Kind::Fluid && x.x > 2.0 * h && x.x < rmax - 2.5 * h {
            let want = -g / sim.parts.rho[i];
            assert!(
                (sim.acc[i].x / want - 1.0).abs() < 0.02,
                "linear r: a_r {} vs {want} at {:?}",
                sim.acc[i].x,
                x / DX
            );
            checked += 1;
        }
    }
    assert!(checked > 100);
}

/// Quiescent liquid at uniform 60 MPa on the axis lattice, periodic in z, pressure-carrying
/// outer wall, 1000 steps: max |v| < 0.4 m/s (1 % of p/(rho0 c0)) and |rho/rho_init - 1| <
/// 1e-3 everywhere, also for r < 2h.
#[test]
fn quiescent_liquid_at_60_mpa_stays_at_rest() {
    let p0 = 60e6;
    let lz = 16.0 * DX;
    let (parts, _) = axis_lattice(|_| p0, lz);
    let rho_init = Tait::default().density(p0);
    let mut sim = Simulation::new(
        setup(Geometry::Axisymmetric, [None, Some((0.0, lz))], 2),
        parts,
    )
    .unwrap();
    let (vmax, drho) = quiescent_extremes(&mut sim, rho_init);
    assert!(vmax < 0.4, "max |v| = {vmax} m/s");
    assert!(drho < 1e-3, "max |rho/rho_init - 1| = {drho}");
}

/// Density diffusion leaves the clean bubble case's initial field p = p_inf (1 - R0/r)
/// unchanged to 0.5 % of p_inf over 100 steps with velocities frozen.
#[test]
fn density_diffusion_keeps_the_clean_case_field() {
    let case = cavisph::validate::rayleigh_plesset::clean_case(0.095e-3, 60e6).unwrap();
    let built = case.build(Some("coarse"), 2).unwrap();
    let tait = case.tait();
    let p_init: Vec<f64> = built
        .particles
        .rho
        .iter()
        .map(|&r| tait.pressure(r))
        .collect();
    let ids: Vec<u32> = built.particles.id.clone();
    let mut sim = Simulation::new(built.setup, built.particles).unwrap();
    sim.frozen = true;
    for _ in 0..100 {
        sim.step().unwrap();
    }
    let mut worst: f64 = 0.0;
    for i in 0..sim.parts.n_owned {
        if sim.parts.kind[i] == Kind::Fluid {
            let id = sim.parts.id[i] as usize;
            assert_eq!(ids[id] as usize, id);
            let e = (tait.pressure(sim.parts.rho[i]) - p_init[id]).abs() / 60e6;
            worst = worst.max(e);
        }
    }
    assert!(worst < 0.005, "max |p - p_init| / p_inf = {worst}");
}

/// Planar strip, periodic in y, with a right-going Gaussian acoustic pulse: the peak
/// travels at c0 within 1 %.
#[test]
fn planar_acoustic_pulse_travels_at_c0() {
    acoustic_pulse(Numerics::default());
}

/// The same with the plain divergence (`numerics.corrected_divergence = false`), whose
/// grad W is normalised by the lattice moment (simulation::liquid_gradient_scale).
/// Measured without that factor: 1484 m/s, 1.05 % slow, so the check can fail.
#[test]
fn planar_acoustic_pulse_travels_at_c0_with_the_plain_divergence() {
    acoustic_pulse(Numerics {
        corrected_divergence: false,
        ..Numerics::default()
    });
}

fn acoustic_pulse(numerics: Numerics) {
    let tait = Tait::default();
    let (lx, ly) = (400.0 * DX, 6.0 * DX);
    let mut sb = SceneBuilder::new(Geometry::Planar, DX, tait);
    sb.fill(
        &Shape::Rectangle {
            min: [0.0, 0.0],
            max: [lx, ly],
        },
        Kind::Fluid,
        DVec2::ZERO,
        &InitialPressure::Uniform { pressure: 0.0 },
    );
    let mut parts = sb.parts;
    let (amp, x0, w) = (0.1e6, 80.0 * DX, 10.0 * DX);
    for i in 0..parts.n_owned {
        let p = amp * (-((parts.x[i].x - x0) / w).powi(2)).exp();
        parts.rho[i] = tait.density(p);
        parts.mass[i] = parts.rho[i] * DX * DX;
        parts.v[i] = DVec2::new(p / (tait.rho0 * tait.c0), 0.0);
    }
    let mut sim = Simulation::new(
        Setup {
            numerics,
            ..setup(Geometry::Planar, [Some((0.0, lx)), Some((0.0, ly))], 2)
        },
        parts,
    )
    .unwrap();
    let peak = |sim: &Simulation| -> f64 {
        // pressure-weighted centroid of the pulse (robust to lattice sampling)
        let (mut s, mut sx) = (0.0, 0.0);
        for i in 0..sim.parts.n_owned {
            let p = sim.p[i].max(0.0);
            if p > 0.2 * amp {
                s += p;
                sx += p * sim.parts.x[i].x;
            }
        }
        sx / s
    };
    while sim.t < 20e-9 {
        sim.step().unwrap();
    }
    let (t1, x1) = (sim.t, peak(&sim));
    while sim.t < 170e-9 {
        sim.step().unwrap();
    }
    let (t2, x2) = (sim.t, peak(&sim));
    let c = (x2 - x1) / (t2 - t1);
    println!("pulse speed {c:.1} m/s");
    assert!((c / tait.c0 - 1.0).abs() < 0.01, "pulse speed {c} m/s");
}

/// Axisymmetric: an outgoing spherical pulse centred on the axis decays as 1/r within 5 %
/// (peak pressure times distance at 60 and 110 dx from the centre, on the equator and at 45
/// degrees). The Gaussian is 12 dx wide: SPH dispersion spreads narrower pulses (measured in
/// planar geometry, a 6 dx pulse loses 26 % of its peak over 170 dx of travel, which would
/// hide the geometric decay).
#[test]
fn spherical_pulse_decays_as_one_over_r() {
    let plain = spherical_pulse_ratios(0.0);
    // the weak-shock switch (Numerics::alpha_mach) must leave an acoustic pulse alone:
    // its compression Mach number is about 6e-6, far below S0 = 0.005 (measured: the
    // ratios change by 1e-4)
    let switched = spherical_pulse_ratios(0.005);
    for (a, b) in plain.iter().zip(&switched) {
        assert!((a - b).abs() < 1e-3, "alpha_mach 0.005: {b} against {a}");
    }
}

/// p r at 110 dx over p r at 60 dx of the spherical pulse, along r and at 45 degrees,
/// asserted within 5 % of 1.
fn spherical_pulse_ratios(alpha_mach: f64) -> [f64; 2] {
    let tait = Tait::default();
    let rd = 190.0 * DX;
    let mut sb = SceneBuilder::new(Geometry::Axisymmetric, DX, tait);
    sb.fill(
        &Shape::Disc {
            center: [0.0, 0.0],
            radius: rd,
        },
        Kind::Fluid,
        DVec2::ZERO,
        &InitialPressure::Uniform { pressure: 0.0 },
    );
    let mut parts = sb.parts;
    let (amp, r0, w) = (0.1e6, 35.0 * DX, 12.0 * DX);
    for i in 0..parts.n_owned {
        let d = parts.x[i].length();
        let p = amp * (-((d - r0) / w).powi(2)).exp();
        parts.rho[i] = tait.density(p);
        parts.mass[i] = Geometry::Axisymmetric.particle_mass(parts.x[i], parts.rho[i], DX * DX);
        parts.v[i] = parts.x[i].normalize() * (p / (tait.rho0 * tait.c0));
    }
    let mut base = setup(Geometry::Axisymmetric, [None, None], 2);
    base.numerics.alpha_mach = alpha_mach;
    let mut sim = Simulation::new(base, parts).unwrap();
    let dirs = [DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0).normalize()];
    let radii = [60.0 * DX, 110.0 * DX];
    let mut peaks = [[0.0f64; 2]; 2];
    while sim.t < (115.0 * DX - r0 + 4.0 * w) / tait.c0 {
        sim.step().unwrap();
        for (d, dir) in dirs.iter().enumerate() {
            for (k, &r) in radii.iter().enumerate() {
                if let Some(p) = sim.sample_pressure(*dir * r) {
                    peaks[d][k] = peaks[d][k].max(p);
                }
            }
        }
    }
    let mut ratios = [0.0; 2];
    for (d, pk) in peaks.iter().enumerate() {
        let ratio = (pk[1] * radii[1]) / (pk[0] * radii[0]);
        println!("alpha_mach {alpha_mach}, direction {d}: p r at 110 dx / at 60 dx = {ratio:.4}");
        assert!(
            (ratio - 1.0).abs() < 0.05,
            "direction {d}: p r at 110 dx / at 60 dx = {ratio}"
        );
        ratios[d] = ratio;
    }
    ratios
}

/// The seed's Fig. 1 wavemaker case as shipped (cases/bubble_collapse.toml, with its
/// `[numerics]` block: no particle shifting, the weak-shock switch alpha_mach = 0.005) at
/// coarse resolution: every probe peak within the 10 % of the 1-D reference and
/// t_02 within its coarse 6 % (measured: +6.2 %, -0.2 %, -0.8 %; t_02 -3.0 %). Without the
/// switch the 60 MPa front rings (an undular bore: +40 % at the 1.5 R0 probe), so this test
/// fails when the switch is off.
#[test]
fn coarse_wavemaker_case_meets_the_probe_and_t02_bars() {
    use cavisph::case::Case;
    use cavisph::run::RunOptions;
    use cavisph::validate::run_with_reference;
    let text = include_str!("../cases/bubble_collapse.toml");
    let case = Case::from_toml(text, "cases/bubble_collapse.toml").unwrap();
    let out = std::env::temp_dir().join(format!("cavisph-fe-wavemaker-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let opts = RunOptions {
        out: Some(out.clone()),
        ..RunOptions::default()
    };
    let res = run_with_reference(&case, &opts).expect("runs");
    // the comparison with the 1-D solution is written, with its plots
    for f in [
        "summary.json",
        "radius.csv",
        "probes.csv",
        "probes_reference_1d.csv",
        "radius_vs_reference.png",
        "probes_vs_reference.png",
    ] {
        let len = std::fs::metadata(out.join(f)).map_or(0, |m| m.len());
        assert!(len > 0, "{f} missing or empty in {}", out.display());
    }
    let _ = std::fs::remove_dir_all(&out);
    let m = |k: &str| res.summary.metrics[k].as_f64().unwrap();
    for k in 0..3 {
        let e = m(&format!("probe{k}_peak_error"));
        println!("probe {k}: peak error {:+.2} %", 100.0 * e);
        assert!(e.abs() <= 0.10, "probe {k}: peak error {e}");
    }
    let e = m("t_02_error");
    println!("t_02 error {:+.2} %", 100.0 * e);
    assert!(e.abs() <= 0.06, "t_02 error {e}");
}

/// The corrected pressure term (`numerics.kernel_correction`: L_a grad W in the force as in
/// the renormalised divergence, the identity at a free surface) is the adjoint of the
/// continuity equation: the coarse wavemaker case with it closes its energy budget to 0.1 %
/// of the wavemaker's work (measured 0.044 %; t_02 -0.48 %). As shipped (without it) the
/// error is 0.40 %, so the check fails when the two terms stop using the same L_a.
#[test]
fn corrected_pressure_term_closes_the_wavemaker_energy_budget() {
    use cavisph::case::Case;
    use cavisph::run::{run_case, RunOptions};
    let text = include_str!("../cases/bubble_collapse.toml");
    let mut case = Case::from_toml(text, "cases/bubble_collapse.toml").unwrap();
    case.numerics.kernel_correction = true;
    // no output directory: the budget is in the returned summary
    let res = run_case(&case, &RunOptions::default()).expect("runs");
    let m = |k: &str| res.summary.metrics[k].as_f64().unwrap();
    let energy = m("energy_error_max") / m("energy_external_work");
    println!(
        "energy error {:.3} % of the wavemaker's work",
        100.0 * energy
    );
    assert!(energy <= 1e-3, "energy error {energy} of the work");
}

/// The clean case (`validate rayleigh-plesset`) and the wavemaker case validate one scheme:
/// their `[numerics]` must resolve to the same parameters, so that a change to one case's
/// block cannot leave the other's validation behind.
#[test]
fn both_bubble_cases_run_the_same_numerics() {
    use cavisph::case::Case;
    let clean = Case::from_toml(include_str!("../cases/bubble_clean.toml"), "clean").unwrap();
    let wave = Case::from_toml(include_str!("../cases/bubble_collapse.toml"), "wave").unwrap();
    assert_eq!(clean.numerics, wave.numerics);
    // and it is the scheme the two tests below measure: no shifting, the weak-shock switch
    assert_eq!(wave.numerics.shifting, 0.0);
    assert!(wave.numerics.alpha_mach > 0.0 && wave.numerics.corrected_divergence);
}

/// R_eq must not depend on the control sphere that measures it: V_void = V_enclosed -
/// sum m/rho is the void only where the particle volumes m/rho fill the space the liquid
/// occupies. The coarse wavemaker case as shipped is run until R_eq = 0.3 R0 with two
/// observers, the run's own (2.5 R0, taper R0) and a tighter one (1.5 R0, taper 0.5 R0);
/// they must agree within 0.02 R0 (the noise margin of `BubbleObserver::rebounded`) at every
/// step. Measured: 0.0037 R0 at most. With particle shifting on (`shifting = 1`, the
/// engine's default) they part by 0.103 R0 and this test fails: the shift moves particles
/// without the volume change of that motion.
#[test]
fn wavemaker_void_volume_does_not_depend_on_the_control_sphere() {
    use cavisph::case::Case;
    use cavisph::observe::BubbleObserver;
    let text = include_str!("../cases/bubble_collapse.toml");
    let case = Case::from_toml(text, "cases/bubble_collapse.toml").unwrap();
    let built = case.build(Some("coarse"), 2).unwrap();
    let mut sim = Simulation::new(built.setup, built.particles).unwrap();
    let (r0, c) = (case.bubble[0].radius, DVec2::from(case.bubble[0].center));
    let mut wide = BubbleObserver::new(&sim, r0, c);
    let mut tight = BubbleObserver::with_control(&sim, r0, c, (1.5 * r0, 0.5 * r0));
    let mut worst: f64 = 0.0;
    loop {
        sim.step().unwrap();
        let (a, b) = (wide.sample(&sim), tight.sample(&sim));
        worst = worst.max((a - b).abs() / r0);
        if a.max(b) <= 0.3 * r0 {
            break;
        }
        assert!(
            sim.t < 0.6e-6,
            "R_eq stays above 0.3 R0 (now {} R0)",
            a / r0
        );
    }
    println!(
        "largest |R_eq(2.5 R0) - R_eq(1.5 R0)| down to 0.3 R0: {worst:.4} R0 (t = {:e} s)",
        sim.t
    );
    assert!(
        worst < 0.02,
        "R_eq differs by {worst} R0 between the control spheres"
    );
}

/// Planar liquid lattice at rest at 1 MPa filling the square [0, l]^2.
fn square_lattice(l: f64) -> Particles {
    let mut sb = SceneBuilder::new(Geometry::Planar, DX, Tait::default());
    sb.fill(
        &Shape::Rectangle {
            min: [0.0, 0.0],
            max: [l, l],
        },
        Kind::Fluid,
        DVec2::ZERO,
        &InitialPressure::Uniform { pressure: 1e6 },
    );
    sb.parts
}

fn random_box(threads: usize) -> Simulation {
    let l = 20.0 * DX;
    let mut parts = square_lattice(l);
    let mut s = 12345u64;
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for i in 0..parts.n_owned {
        parts.v[i] = DVec2::new(rnd(), rnd()) * 20.0;
    }
    Simulation::new(
        setup(Geometry::Planar, [Some((0.0, l)), Some((0.0, l))], threads),
        parts,
    )
    .unwrap()
}

/// Fully periodic planar box with random velocities: total momentum is conserved to 1e-12
/// of sum m|v| over 1000 steps (every pair term is antisymmetric).
#[test]
fn momentum_is_conserved_in_a_periodic_box() {
    let mut sim = random_box(2);
    let momentum = |s: &Simulation| -> (DVec2, f64) {
        (0..s.parts.n_owned).fold((DVec2::ZERO, 0.0), |(p, a), i| {
            (
                p + s.parts.v[i] * s.parts.mass[i],
                a + s.parts.v[i].length() * s.parts.mass[i],
            )
        })
    };
    let (p0, scale) = momentum(&sim);
    for _ in 0..1000 {
        sim.step().unwrap();
    }
    let (p1, _) = momentum(&sim);
    let err = (p1 - p0).length() / scale;
    assert!(err < 1e-12, "momentum drift {err} of sum m|v|");
}

/// One and two threads give bitwise identical states; so do steps taken in turn on a
/// one-thread and a two-thread pool (`bench --interleave`: `swap_pool`, `timed_step`).
#[test]
fn results_are_bitwise_independent_of_thread_count() {
    let mut a = random_box(1);
    let mut b = random_box(2);
    let mut c = random_box(2);
    let mut other = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    for _ in 0..200 {
        a.step().unwrap();
        b.step().unwrap();
        c.swap_pool(&mut other);
        assert!(c.timed_step().unwrap() > 0.0);
    }
    for b in [&b, &c] {
        assert_eq!(a.t.to_bits(), b.t.to_bits());
        for i in 0..a.parts.n_owned {
            assert_eq!(a.parts.id[i], b.parts.id[i]);
            assert_eq!(a.parts.x[i].x.to_bits(), b.parts.x[i].x.to_bits());
            assert_eq!(a.parts.x[i].y.to_bits(), b.parts.x[i].y.to_bits());
            assert_eq!(a.parts.v[i].x.to_bits(), b.parts.v[i].x.to_bits());
            assert_eq!(a.parts.rho[i].to_bits(), b.parts.rho[i].to_bits());
        }
    }
}

/// The coarse clean bubble reaches 0.2 R0 within 6 % of the converged 1-D reference.
#[test]
fn coarse_clean_bubble_matches_the_1d_reference() {
    let case = cavisph::validate::rayleigh_plesset::clean_case(0.095e-3, 60e6).unwrap();
    let opts = cavisph::run::RunOptions {
        out: None,
        threads: 2,
        resolution: Some("coarse".into()),
        end_time: None,
        progress: false,
    };
    let res = cavisph::run::run_case(&case, &opts).unwrap();
    let t02 = res
        .bubble
        .as_ref()
        .unwrap()
        .time_to(0.2)
        .expect("reaches 0.2 R0");
    let cfg = cavisph::validate::spherical_equivalent(&case).unwrap();
    let reference = cavisph::reference::spherical1d::solve(&cfg.refined(2))
        .time_to_radius(0.2)
        .unwrap();
    let err = t02 / reference - 1.0;
    assert!(
        err.abs() < 0.06,
        "t_02 = {t02:e} s vs 1-D {reference:e} s: error {err}"
    );
}

/// The energy-consistent `area_adjoint` form (simulation::MomentumForm::AreaAdjoint) must
/// keep the axis lattice tests of the default: a uniform 60 MPa lattice in equilibrium
/// (|a| rho h / p < 1e-3 on every row, also r < 2h), and the quiescent lattice at rest
/// over 1000 steps (max |v| < 0.4 m/s, |rho/rho_init - 1| < 1e-3). The ring-weighted form,
/// the other energy-consistent candidate, fails both (84 m/s).
#[test]
fn area_adjoint_form_keeps_the_axis_lattice_at_rest() {
    use cavisph::simulation::MomentumForm;
    let adjoint = |periodic| Setup {
        numerics: Numerics {
            momentum_form: MomentumForm::AreaAdjoint,
            ..Numerics::default()
        },
        ..setup(Geometry::Axisymmetric, periodic, 2)
    };
    let p0 = 60e6;
    let lz = 16.0 * DX;
    let rho_init = Tait::default().density(p0);
    let (parts, _) = axis_lattice(|_| p0, lz);
    let mut sim = Simulation::new(adjoint([None, Some((0.0, lz))]), parts).unwrap();
    assert_uniform_pressure_equilibrium(&sim, p0);
    let (vmax, drho) = quiescent_extremes(&mut sim, rho_init);
    println!("area_adjoint quiescent lattice: max |v| {vmax:.3e} m/s, max drho {drho:.3e}");
    assert!(vmax < 0.4, "max |v| = {vmax} m/s");
    assert!(drho < 1e-3, "max |rho/rho_init - 1| = {drho}");
}

/// The ALE-consistent shift (`shift_velocity_correction`, Sun et al. 2019) moves each
/// particle's velocity by (dr . grad) v with the renormalised gradient of the last
/// evaluation. On a periodic lattice carrying the shear field v = U (sin ky, cos kx),
/// k = 2 pi / (40 dx), that gradient equals the analytic one, U k (0, cos ky, -sin kx, 0),
/// to 1.5 % of U k. The renormalised gradient is exact for linear fields; a sinusoid leaves
/// the cubic Taylor term, of order (k h)^2 / 6 at k h = 0.25 (measured: 0.88 %). A
/// transposed gradient, a wrong sign or a missing renormalisation errs by order 100 %.
#[test]
fn shift_velocity_gradient_matches_a_periodic_shear_field() {
    let l = 40.0 * DX;
    let mut parts = square_lattice(l);
    let (u, k) = (10.0, 2.0 * std::f64::consts::PI / l);
    for i in 0..parts.n_owned {
        let x = parts.x[i];
        parts.v[i] = DVec2::new((k * x.y).sin(), (k * x.x).cos()) * u;
    }
    let mut s = setup(Geometry::Planar, [Some((0.0, l)), Some((0.0, l))], 2);
    s.numerics = Numerics {
        shift_velocity_correction: true,
        ..Numerics::default()
    };
    let sim = Simulation::new(s, parts).unwrap();
    let mut worst: f64 = 0.0;
    for i in 0..sim.parts.n_owned {
        let x = sim.parts.x[i];
        let want = [0.0, (k * x.y).cos(), -(k * x.x).sin(), 0.0];
        let got = sim.shift_velocity_gradient(i);
        for c in 0..4 {
            worst = worst.max((got[c] / (u * k) - want[c]).abs());
        }
    }
    assert!(worst < 0.015, "largest gradient error {worst} of U k");
}
