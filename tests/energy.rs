//! Issue 7, acceptance 5: the energy budget closes.
//!
//! An elastic planar slab (A-2205 without plasticity, laterally periodic, free faces,
//! artificial viscosity alpha = 0.2 and artificial stress at their defaults) starts at rest
//! with a smooth Gaussian velocity pulse (e-folding half-width 16 dx); the two half pulses
//! it launches run 60 dx and do not reach the free faces. The same is done in a periodic
//! column of water. kinetic + internal - ledger must stay within 1e-4 of the initial energy
//! while the viscous dissipation booked is itself above that bar (so the bar tests the
//! bookkeeping, not a negligible term), and halving dt must shrink the residual (it is the
//! integrator's error, not a missing term).
//!
//! The bar holds for the energy-consistent numerics: the plain SPH velocity gradient in the
//! solid (`solid.numerics.renormalised_gradient = false`) and the plain velocity divergence
//! in the liquid (`numerics.corrected_divergence = false`), whose pair sums are the exact
//! adjoints of the symmetric momentum equation. The defaults renormalise both (first-order
//! consistency at free surfaces, needed by the indentation and the bubble), which breaks that
//! adjointness: their residual is measured here too (about 2e-3 of the initial energy) and
//! held below 5e-3 so that it cannot grow unnoticed.
//!
//! With damage, failing particles release their stored energy through the stress ramp. The
//! `damage` ledger term books it, and the budget of a failing plastic slab closes too (last
//! test).

use cavisph::geometry::Geometry;
use cavisph::material::{DamageModel, JohnsonCook, MaterialLibrary, SolidMaterial, Strength};
use cavisph::observe::EnergyLog;
use cavisph::particles::{Kind, Particles};
use cavisph::physics::eos::Tait;
use cavisph::scene::{InitialPressure, SceneBuilder, Shape};
use cavisph::simulation::{
    DamageSpec, HoopForm, MomentumForm, Numerics, Setup, Simulation, SolidSetup,
};
use glam::DVec2;

const DX: f64 = 10e-6;
const WIDTH: f64 = 8.0 * DX;
const LENGTH: f64 = 240.0 * DX;

/// A Gaussian pulse v_y = 2 m/s exp(-((y - L/2)/16 dx)^2) on every particle.
fn add_pulse(parts: &mut Particles) {
    let w = 16.0 * DX;
    for i in 0..parts.n_owned {
        let s = (parts.x[i].y - 0.5 * LENGTH) / w;
        parts.v[i] = DVec2::new(0.0, 2.0 * (-s * s).exp());
    }
}

/// Runs until the pulses have run `travel` at `speed`; returns (max |error|, viscous
/// dissipation), both relative to the initial energy.
fn budget(setup: Setup, parts: Particles, speed: f64) -> (f64, f64) {
    let b = budget_with(setup, parts, speed, 1.0, 60.0 * DX);
    (b.error, b.viscous)
}

/// What `budget_with` measures, relative to the initial energy E0.
struct Budget {
    /// max |error| / E0.
    error: f64,
    /// -viscous / E0 (dissipated).
    viscous: f64,
    /// -damage / E0 (released by the stress ramps of failing particles).
    damage: f64,
    /// Number of particles removed.
    removed: usize,
}

/// Like `budget`, with the pulse scaled by `amplitude`.
fn budget_with(
    setup: Setup,
    mut parts: Particles,
    speed: f64,
    amplitude: f64,
    travel: f64,
) -> Budget {
    for v in &mut parts.v[..parts.n_owned] {
        *v *= amplitude;
    }
    let mut sim = Simulation::new(setup, parts).unwrap();
    let t_end = travel / speed;
    let mut log = EnergyLog::new(&sim, t_end / 100.0);
    while sim.t < t_end {
        sim.step().unwrap();
        log.sample(&sim);
    }
    log.record(&sim);
    let e0 = log.initial_energy();
    let out = (log.max_error() / e0, -log.last("viscous") / e0);
    println!(
        "E0 = {e0:.4e} J/m: max |error| {:.3e} E0, viscous {:.3e} E0, artificial stress {:.3e} \
         E0, diffusion {:.3e} E0, {} steps",
        out.0,
        out.1,
        log.last("artificial_stress") / e0,
        log.last("diffusion") / e0,
        sim.step
    );
    println!(
        "plastic {:.3e} E0, damage {:.3e} E0, removed {:.3e} E0 ({} particles)",
        log.last("plastic") / e0,
        log.last("damage") / e0,
        log.last("removed") / e0,
        sim.removed.len()
    );
    Budget {
        error: out.0,
        viscous: out.1,
        damage: -log.last("damage") / e0,
        removed: sim.removed.len(),
    }
}

/// The laterally periodic slab of material `m` at rest with the Gaussian pulse, as particles
/// and the solid setup `sd` (returned with c_L).
fn slab_scene(m: SolidMaterial) -> (Particles, SolidSetup, f64) {
    let c_l = m.longitudinal_speed();
    let mut sb = SceneBuilder::new(Geometry::Planar, DX, Tait::default());
    let rho0 = m.density;
    sb.fill_with_density(
        &Shape::Rectangle {
            min: [0.0, 0.0],
            max: [WIDTH, LENGTH],
        },
        Kind::Solid,
        DVec2::ZERO,
        |_| rho0,
    );
    let mut parts = sb.parts;
    add_pulse(&mut parts);
    (parts, SolidSetup::new(m), c_l)
}

/// The planar setup of the slab with solid `sd` and time-step factor `cfl`.
fn slab_setup(sd: SolidSetup, cfl: f64) -> Setup {
    Setup {
        periodic: [Some((0.0, WIDTH)), None],
        solid: Some(sd),
        numerics: Numerics {
            cfl,
            ..Numerics::default()
        },
        threads: 2,
        ..Setup::new(Geometry::Planar, DX)
    }
}

fn slab(renormalised: bool, cfl: f64) -> (f64, f64) {
    let mut m = MaterialLibrary::builtin().get("a2205").unwrap().clone();
    m.strength = Strength::Elastic;
    let (parts, mut sd, c_l) = slab_scene(m);
    sd.numerics.renormalised_gradient = renormalised;
    budget(slab_setup(sd, cfl), parts, c_l)
}

/// The slab of `slab`, plastic (50 MPa, perfectly plastic) and failing at eps_p = eps_f,
/// with the pulse scaled by `amplitude`.
fn failing_slab(eps_f: f64, amplitude: f64) -> Budget {
    let mut m = MaterialLibrary::builtin().get("a2205").unwrap().clone();
    m.strength = Strength::JohnsonCook(JohnsonCook::perfectly_plastic(50e6));
    m.fracture_strain = Some(eps_f);
    let (parts, mut sd, c_l) = slab_scene(m);
    sd.numerics.renormalised_gradient = false;
    sd.damage = DamageSpec {
        model: DamageModel::FractureStrain,
        ramp_steps: 5,
    };
    let setup = slab_setup(sd, Numerics::default().cfl);
    budget_with(setup, parts, c_l, amplitude, 60.0 * DX)
}

/// An axisymmetric column of water, r in [0, 48 dx], z periodic over 16 dx, free outer
/// surface, with a ring pulse v_r = 2 m/s exp(-((r - 24 dx)/8 dx)^2); runs 12 dx.
fn ring_pulse(form: MomentumForm, corrected_divergence: bool, cfl: f64) -> Budget {
    let lz = 16.0 * DX;
    let mut sb = SceneBuilder::new(Geometry::Axisymmetric, DX, Tait::default());
    sb.fill(
        &Shape::Rectangle {
            min: [0.0, 0.0],
            max: [48.0 * DX, lz],
        },
        Kind::Fluid,
        DVec2::ZERO,
        &InitialPressure::Uniform { pressure: 0.0 },
    );
    let mut parts = sb.parts;
    for i in 0..parts.n_owned {
        let s = (parts.x[i].x - 24.0 * DX) / (8.0 * DX);
        parts.v[i] = DVec2::new(2.0 * (-s * s).exp(), 0.0);
    }
    let setup = Setup {
        periodic: [None, Some((0.0, lz))],
        numerics: Numerics {
            momentum_form: form,
            corrected_divergence,
            cfl,
            ..Numerics::default()
        },
        threads: 2,
        ..Setup::new(Geometry::Axisymmetric, DX)
    };
    let b = budget_with(setup, parts, Tait::default().c0, 1.0, 12.0 * DX);
    // the pulse must book a dissipation above every bar of the tests that use it
    assert!(
        b.viscous > 1e-3,
        "{form:?}: dissipation {:.3e} E0",
        b.viscous
    );
    b
}

/// Axisymmetric liquid: the ring-weighted pressure force (García-Senz et al. 2009:
/// (1/rho_a) sum_b V_b (p_a + p_b r_b/r_a) grad W minus the hoop force p_a/(rho_a r_a) e_r)
/// with the plain divergence plus v_r/r. Their pair sums are exact adjoints, up to the
/// signed radius of the axis ghosts. It is not the default because it fails the axis
/// lattice tests of tests/fluid_engine.rs (uniform 60 MPa and the quiescent lattice,
/// measured with it as the default). Its residual must stay below 1e-3 E0 (measured
/// 4.2e-4) and shrink when dt is halved (measured 1.7e-4), because it is the integrator's.
#[test]
fn axisymmetric_ring_pulse_energy_closes_with_the_ring_weighted_force() {
    let cfl = Numerics::default().cfl;
    let ring = ring_pulse(MomentumForm::RingWeighted, false, cfl);
    assert!(
        ring.error <= 1e-3,
        "ring-weighted: energy error {:.3e} E0",
        ring.error
    );
    let half = ring_pulse(MomentumForm::RingWeighted, false, 0.5 * cfl);
    assert!(
        half.error < 0.6 * ring.error,
        "halving dt: {:.3e} vs {:.3e}",
        half.error,
        ring.error
    );
}

/// The default pair: the area-weighted force with the flux-form hoop of the continuity
/// equation (geometry::hoop_compression). With the plain divergence the hoop uses grad W and
/// the pair is the exact adjoint away from the axis band: measured 1.74e-4 E0, as the
/// area_adjoint form (1.75e-4), against 3.9e-3 with the particle's own
/// v_r/r (`numerics.hoop = "particle"`, the sessions 1-4 default). Bar 3e-4 as for
/// area_adjoint: a tenth of the particle form's error. With the default renormalised
/// divergence (first-order consistent at free surfaces, not an adjoint; the hoop uses the
/// same L grad W): measured 2.7e-3 E0 (5.7e-3 with the particle form), held below 4e-3.
/// (Halving dt gave 1.45e-4 for the plain pair, measured once: unlike the ring-weighted
/// form's, most of this residual is not the integrator's, so it is not asserted.)
#[test]
fn axisymmetric_ring_pulse_energy_closes_with_the_flux_hoop() {
    let cfl = Numerics::default().cfl;
    let plain = ring_pulse(MomentumForm::Symmetric, false, cfl);
    let default = ring_pulse(MomentumForm::Symmetric, true, cfl);
    println!(
        "flux hoop ring pulse: plain {:.3e}, corrected divergence {:.3e} E0",
        plain.error, default.error
    );
    assert!(plain.error <= 3e-4, "flux hoop: {:.3e} E0", plain.error);
    assert!(
        default.error <= 4e-3,
        "default numerics: {:.3e} E0",
        default.error
    );
}

/// The `area_adjoint` form (the area-weighted force plus the self hoop force, with the
/// adjoint continuity weight; geometry::self_hoop_acceleration) on the same ring pulse with
/// the plain divergence. Measured 1.75e-4 E0 (1.4e-4 at half dt), against 3.9e-3 for the
/// area-weighted form alone and 4.2e-4 for the ring-weighted form. Bar 3e-4: below the
/// ring-weighted form's residual and a tenth of the area-weighted form's error, so a
/// broken pairing (the hoop force or the weight left out) fails it.
#[test]
fn axisymmetric_ring_pulse_energy_closes_with_the_area_adjoint_form() {
    let cfl = Numerics::default().cfl;
    let adj = ring_pulse(MomentumForm::AreaAdjoint, false, cfl);
    println!(
        "area_adjoint ring pulse: error {:.3e} E0, viscous {:.3e} E0",
        adj.error, adj.viscous
    );
    assert!(
        adj.error <= 3e-4,
        "area_adjoint: energy error {:.3e} E0",
        adj.error
    );
}

/// Damage: the slab of `slab` with a soft (50 MPa) perfectly plastic steel that fails at
/// eps_p = 3e-4, hit with a 10 m/s pulse (5 times the elastic one). Particles fail, their
/// stress is ramped to zero over 5 steps and they are removed. The stress ramp releases
/// their stored energy, which the `damage` term books (simulation::energy). The budget must
/// close to 5e-3 of the initial energy. Measured: 2.5e-3. This is the error of the 5-step
/// ramp's trapezoid rule: a 20-step ramp gives 1.7e-3. The released energy must be at least
/// ten times that bar (measured 0.10 E0). A ramp left out of the budget then fails the
/// test: the former bookkeeping, which took the whole stored energy away at the removal,
/// measured 2.0e-2.
#[test]
fn failing_particles_energy_closes_with_the_damage_term() {
    let b = failing_slab(3e-4, 5.0);
    assert!(
        b.removed >= 100,
        "{} particles removed: the test must fail many",
        b.removed
    );
    assert!(
        b.damage >= 10.0 * 5e-3,
        "released {:.3e} E0: the test must release more than ten times the bar",
        b.damage
    );
    assert!(
        b.error <= 5e-3,
        "energy error {:.3e} of the initial energy",
        b.error
    );
}

/// A column of water at rest at p = 0, WIDTH x LENGTH (periodic in the tests that use it).
fn water_column() -> Particles {
    let mut sb = SceneBuilder::new(Geometry::Planar, DX, Tait::default());
    sb.fill(
        &Shape::Rectangle {
            min: [0.0, 0.0],
            max: [WIDTH, LENGTH],
        },
        Kind::Fluid,
        DVec2::ZERO,
        &InitialPressure::Uniform { pressure: 0.0 },
    );
    sb.parts
}

fn column(corrected_divergence: bool, cfl: f64) -> (f64, f64) {
    let mut parts = water_column();
    add_pulse(&mut parts);
    let setup = Setup {
        periodic: [Some((0.0, WIDTH)), Some((0.0, LENGTH))],
        numerics: Numerics {
            cfl,
            corrected_divergence,
            ..Numerics::default()
        },
        threads: 2,
        ..Setup::new(Geometry::Planar, DX)
    };
    budget(setup, parts, Tait::default().c0)
}

#[test]
fn elastic_slab_wave_energy_closes_to_1e_minus_4() {
    let cfl = Numerics::default().cfl;
    let (err, dissipated) = slab(false, cfl);
    assert!(err <= 1e-4, "energy error {err:.3e} of the initial energy");
    assert!(
        dissipated > 1e-4,
        "the test must book a dissipation above the bar"
    );
    let (err_half, _) = slab(false, 0.5 * cfl);
    assert!(
        err_half < 0.5 * err,
        "halving dt: {err_half:.3e} vs {err:.3e}"
    );
    // the default (renormalised) gradient: the known, bounded inconsistency
    let (err_default, _) = slab(true, cfl);
    assert!(err_default <= 5e-3, "default numerics: {err_default:.3e}");
}

#[test]
fn liquid_pulse_energy_closes_to_1e_minus_4() {
    let cfl = Numerics::default().cfl;
    let (err, dissipated) = column(false, cfl);
    assert!(err <= 1e-4, "energy error {err:.3e} of the initial energy");
    assert!(
        dissipated > 1e-4,
        "the test must book a dissipation above the bar"
    );
    let (err_default, _) = column(true, cfl);
    assert!(err_default <= 5e-3, "default numerics: {err_default:.3e}");
}

/// Issue 7, acceptance 5, coupled case: the seed's bubble near an A-2205 wall at coarse
/// resolution as shipped (cases/bubble_near_wall.toml, 18,778 particles, to 1.2 us: arrival
/// of the 50 MPa wave, collapse, jet impact and wall loading). energy_error_max is the
/// largest |E - E0 - W_boundary| of energy.csv; the bar is 1 % of the total boundary
/// (piston) work. The case runs the liquid's energy-consistent numerics: the plain divergence
/// (`numerics.corrected_divergence = false`, grad W normalised by the lattice moment) with
/// the flux-form hoop is the exact adjoint of the area-weighted pressure force, there is no
/// particle shifting (a non-Hamiltonian motion), and the tension clamp books the work of the
/// opening voids. Measured 0.56 %. It shows that the ledger books every term of the coupled
/// case: liquid, solid, interface, penalty contact, absorbing faces, cavitation.
#[test]
fn coupled_bubble_near_wall_energy_closes_below_1_percent_of_the_boundary_work() {
    let text = include_str!("../cases/bubble_near_wall.toml");
    coupled_budget(text, "the case as shipped", 0.01);
}

/// The case's numerics block (the energy-consistent liquid numerics).
const EC_NUMERICS: &str =
    "[numerics]\ncorrected_divergence = false\nshifting = 0.0\ntension_clamp = true\n";

/// The same coupled case with the engine's default liquid numerics (renormalised divergence,
/// particle shifting): measured 1.31 %, which the 1 % does not admit; the
/// renormalised divergence is not the adjoint of the force and the shift is not booked
/// exactly. A guard at 1.5 %, not the bar: the particle-form hoop (8.3 %,
/// `numerics.hoop = "particle"`, the sessions 1-4 default) or any regression of the defaults
/// of more than about a tenth fails it.
#[test]
fn coupled_budget_with_the_default_liquid_numerics_stays_below_1p5_percent() {
    let shipped = include_str!("../cases/bubble_near_wall.toml");
    // else the replacement below would silently leave the case's own numerics in place
    assert!(
        shipped.contains(EC_NUMERICS),
        "the case's numerics block changed"
    );
    let text = shipped.replace(EC_NUMERICS, "");
    coupled_budget(&text, "default liquid numerics", 0.015);
}

/// Runs the coupled coarse case `text` and asserts energy_error_max <= `bar` times the
/// boundary work (which must be positive: the piston must do work).
fn coupled_budget(text: &str, label: &str, bar: f64) {
    use cavisph::case::Case;
    use cavisph::run::{run_case, RunOptions};
    let case = Case::from_toml(text, "cases/bubble_near_wall.toml").unwrap();
    let res = run_case(&case, &RunOptions::default()).expect("runs");
    let metric = |k: &str| res.summary.metrics[k].as_f64().unwrap();
    let (err, work) = (metric("energy_error_max"), metric("energy_external_work"));
    println!(
        "coupled coarse, {label}: energy error {err:.3e} J of boundary work {work:.3e} J ({:.2} %)",
        100.0 * err / work
    );
    assert!(work > 1e-3, "the piston must do work: {work:e} J");
    assert!(
        err <= bar * work,
        "energy error {:.2} %",
        100.0 * err / work
    );
}

/// Tension clamp (`numerics.tension_clamp`, physics::eos::tension_clamp): a periodic water
/// column pulled apart by v_y = -U sin(2 pi y / L), U = 30 m/s, reaches the -10 MPa floor
/// (rho c U = 45 MPa) where it diverges; the clamp holds every liquid density at rho(p_min)
/// or above and books the tension's work on the opened voids as the `cavitation` term.
/// The voids take a quarter of the initial (kinetic) energy: the `cavitation` term is
/// -0.26 E0 (measured). With the energy-consistent numerics the budget closes to 1e-4 of
/// E0 (measured 3.4e-5), the bar of the liquid pulse: so the term is booked exactly, with
/// its sign (with the opposite sign the error was 0.52 E0).
#[test]
fn tension_clamp_books_the_work_of_the_opening_voids() {
    let tait = Tait::default();
    let mut parts = water_column();
    for i in 0..parts.n_owned {
        let s = (2.0 * std::f64::consts::PI * parts.x[i].y / LENGTH).sin();
        parts.v[i] = DVec2::new(0.0, -30.0 * s);
    }
    let setup = Setup {
        periodic: [Some((0.0, WIDTH)), Some((0.0, LENGTH))],
        numerics: Numerics {
            corrected_divergence: false,
            shifting: 0.0,
            tension_clamp: true,
            ..Numerics::default()
        },
        threads: 2,
        ..Setup::new(Geometry::Planar, DX)
    };
    let mut sim = Simulation::new(setup, parts).unwrap();
    let t_end = 60.0 * DX / tait.c0;
    let mut log = EnergyLog::new(&sim, t_end / 100.0);
    let rho_c = tait.density(sim.setup.p_min);
    let mut rho_min = f64::INFINITY;
    while sim.t < t_end {
        sim.step().unwrap();
        log.sample(&sim);
        rho_min = rho_min.min(
            sim.parts.rho[..sim.parts.n_owned]
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min),
        );
    }
    log.record(&sim);
    let e0 = log.initial_energy();
    let (err, cav) = (log.max_error() / e0, log.last("cavitation") / e0);
    println!("max |error| {err:.3e} E0, cavitation {cav:.3e} E0");
    assert!(
        rho_min >= rho_c,
        "density {rho_min} below the clamp {rho_c}"
    );
    assert!(
        cav < -1e-2,
        "the voids must take a sizeable energy: {cav:.3e} E0"
    );
    assert!(err <= 1e-4, "energy error {err:.3e} of the initial energy");
}

/// A 10 dx x 10 dx block of liquid at rest at p = 0, from r (or x) = `x0` dx, 0 <= z < 10 dx:
/// the liquid beside the droplets of the spray tests.
fn block_at_rest(geom: Geometry, x0: f64) -> Particles {
    let mut sb = SceneBuilder::new(geom, DX, Tait::default());
    sb.fill(
        &Shape::Rectangle {
            min: [x0 * DX, 0.0],
            max: [(x0 + 10.0) * DX, 10.0 * DX],
        },
        Kind::Fluid,
        DVec2::ZERO,
        &InitialPressure::Uniform { pressure: 0.0 },
    );
    sb.parts
}

/// Steps `sim` to `t_end` (or to a stop, whose message is returned), logging the energy
/// budget 200 times and calling `each` after every step; returns the stop and the largest
/// budget error relative to the initial energy.
fn run_budget(
    sim: &mut Simulation,
    t_end: f64,
    mut each: impl FnMut(&Simulation),
) -> (Option<String>, f64, EnergyLog) {
    let mut log = EnergyLog::new(sim, t_end / 200.0);
    let mut stop = None;
    while sim.t < t_end {
        if let Err(e) = sim.step() {
            stop = Some(e.to_string());
            break;
        }
        each(sim);
        log.sample(sim);
    }
    log.record(sim);
    let err = log.max_error() / log.initial_energy();
    (stop, err, log)
}

/// Two droplets of spray (2 x 2 liquid particles each, a free surface all round), planar,
/// collide head-on at 2 x 300 m/s beside a block of liquid at rest at p = 0, with the
/// energy-consistent numerics. The collision's water hammer (about rho0 c0 300 m/s = 450
/// MPa, rho = 1.13 rho0) takes them out of the density band narrowed to [0.5, 1.05] rho0.
/// Returns the run's stop message (None when it ran to the end), the spray particles
/// removed, and the budget relative to E0 (the droplets' kinetic energy): (max |error|,
/// -removed).
fn colliding_droplets(spray_removal: f64, cfl: f64) -> (Option<String>, usize, f64, f64) {
    let geom = Geometry::Planar;
    let tait = Tait::default();
    let mut parts = block_at_rest(geom, 20.0);
    let first = parts.n_owned as u32;
    for (side, x0) in [(1.0, 0.0), (-1.0, 4.0)] {
        for (i, j) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let x = DVec2::new((x0 + i as f64) * DX, (4.0 + j as f64) * DX);
            let v = DVec2::new(side * 300.0, 0.0);
            parts.push(x, v, tait.rho0, tait.rho0 * DX * DX, Kind::Fluid, DX * DX);
        }
    }
    let setup = Setup {
        numerics: Numerics {
            corrected_divergence: false,
            shifting: 0.0,
            cfl,
            ..Numerics::default()
        },
        density_band: (0.5, 1.05),
        spray_removal,
        ..Setup::new(geom, DX)
    };
    let mut sim = Simulation::new(setup, parts).unwrap();
    let (stop, err, log) = run_budget(&mut sim, 4.0 * DX / 300.0, |_| {});
    let e0 = log.initial_energy();
    let removed = -log.last("removed") / e0;
    println!(
        "spray_removal {spray_removal:e}: stop {stop:?}, {} removed, max |error| {err:.3e} E0, \
         removed {removed:.4} E0, viscous {:.4} E0, {} steps",
        sim.spray_removed.len(),
        log.last("viscous") / e0,
        sim.step
    );
    for r in &sim.spray_removed {
        assert!(r.id >= first, "only droplet particles are removed");
        println!(
            "removed {} at x = {:.3} dx, rho/rho0 = {:.4}",
            r.id,
            r.x.x / DX,
            r.eps_p
        );
    }
    (stop, sim.spray_removed.len(), err, removed)
}

/// Spray removal (`run.spray_removal`, Simulation::remove_spray). Without it the droplets
/// of `colliding_droplets` stop the run on the density band. With it their particles are
/// removed as they leave the band and the run goes on: the `removed` term books their
/// energy (94 % of E0: the kinetic energy left, part of it turned into compression, less
/// the 5-6 % the viscosity dissipates in the impact), and the rest of the budget error is
/// the integrator's on the impact: measured 1.9e-3, 4.8e-4 and 1.4e-4 E0 at CFL 0.25,
/// 0.125 and 0.0625 (second order; without the removal, up to the stop: 1.1e-3, 2.4e-4,
/// 6.9e-5). So the test asks for a second-order fall (ratio > 3 per halving, which a
/// missing or wrong term would not give) and 2e-4 E0 at the smallest step. With a cap
/// below the droplets' share of the liquid mass (7 %), nothing is removed and the band
/// stops the run again.
#[test]
fn spray_removal_takes_colliding_droplets_out_and_books_their_energy() {
    let (stop, removed, _, _) = colliding_droplets(0.0, 0.25);
    let stop = stop.expect("without spray removal the band stops the run");
    assert!(stop.contains("density"), "unexpected stop: {stop}");
    assert_eq!(removed, 0);
    let mut errors = Vec::new();
    for cfl in [0.25, 0.125, 0.0625] {
        let (stop, removed, err, booked) = colliding_droplets(0.1, cfl);
        assert!(
            stop.is_none(),
            "with spray removal the run goes on: {stop:?}"
        );
        assert_eq!(removed, 8, "both droplets are removed");
        assert!(
            booked > 0.9,
            "the removed term books the droplets' energy: {booked:.3} E0"
        );
        errors.push(err);
    }
    assert!(
        errors[0] > 3.0 * errors[1] && errors[1] > 3.0 * errors[2],
        "{errors:?}"
    );
    assert!(errors[2] < 2e-4, "budget error {:.3e} E0", errors[2]);
    let (stop, removed, _, _) = colliding_droplets(1e-2, 0.25);
    let stop = stop.expect("beyond the cap the band stops the run");
    assert!(
        stop.contains("spray removal declined") && removed == 0,
        "{stop}"
    );
}

/// One lone liquid ring particle (a droplet of spray, no neighbour but its axis mirror)
/// flying at 1000 m/s onto the axis from r = 4.5 dx, beside a block of liquid at rest,
/// axisymmetric, plain divergence without shifting, CFL 0.0625. Returns the budget error
/// relative to E0 (the droplet's kinetic energy), the droplet's largest rho / rho0 and its
/// smallest r / dx.
fn lone_droplet_on_the_axis(hoop: HoopForm) -> (f64, f64, f64) {
    let geom = Geometry::Axisymmetric;
    let tait = Tait::default();
    let mut parts = block_at_rest(geom, 12.0);
    let x = DVec2::new(4.5 * DX, 5.5 * DX);
    let mass = geom.particle_mass(x, tait.rho0, DX * DX);
    let v = DVec2::new(-1000.0, 0.0);
    parts.push(x, v, tait.rho0, mass, Kind::Fluid, DX * DX);
    let id = parts.id[parts.n_owned - 1];
    let setup = Setup {
        numerics: Numerics {
            corrected_divergence: false,
            shifting: 0.0,
            cfl: 0.0625,
            hoop,
            ..Numerics::default()
        },
        ..Setup::new(geom, DX)
    };
    let mut sim = Simulation::new(setup, parts).unwrap();
    let (mut rho_max, mut r_min) = (0.0_f64, f64::INFINITY);
    let (stop, err, _) = run_budget(&mut sim, 8.0 * DX / 1000.0, |sim| {
        let p = &sim.parts;
        let i = (0..p.n_owned).find(|&i| p.id[i] == id).unwrap();
        rho_max = rho_max.max(p.rho[i] / tait.rho0);
        r_min = r_min.min(p.x[i].x / DX);
    });
    assert!(stop.is_none(), "{stop:?}");
    println!(
        "{hoop:?}: max |error| {err:.4} E0, droplet rho_max {rho_max:.3} rho0, r_min {r_min:.3} dx"
    );
    (err, rho_max, r_min)
}

/// The common obstacle of the medium and fine bubble runs (session 7: a void-surface or
/// spray particle with a few neighbours converging on the axis is compressed past
/// 2 rho0), reduced to one particle. With the flux form down to the axis
/// (`"flux_to_axis"`) the droplet flies through ballistically, reflected at the axis, and
/// the budget closes to 1e-3 of E0 (measured 9e-4): the test asks for 2e-3, and for the
/// droplet to get within h/2 = 0.8 dx of the axis (measured 0.07 dx), deep into the band
/// where the default hands over to dv_r/dr, so that the closure is not that of a droplet
/// that never got there. The default (`"flux"`) is printed, not asserted, as it is the
/// defect this measures: the droplet compresses itself to 1.58 rho0 with nothing pushing
/// back and the budget gains 0.66 E0 (0.70, 0.67 and 0.66 at CFL 0.125, 0.0625 and 0.031:
/// a term, not the integrator). `flux_to_axis` is no remedy (it is unstable in the bubble
/// cases, `HoopForm::FluxToAxis`); a remedy must pass this test too.
#[test]
fn lone_droplet_on_the_axis_keeps_its_energy_with_the_flux_form_to_the_axis() {
    let (err, rho_max, r_min) = lone_droplet_on_the_axis(HoopForm::FluxToAxis);
    assert!(
        err < 2e-3 && rho_max < 1.01,
        "{err:.2e} E0, {rho_max:.3} rho0"
    );
    assert!(
        r_min < 0.8,
        "the droplet got to {r_min:.3} dx from the axis only"
    );
    lone_droplet_on_the_axis(HoopForm::Flux);
}
