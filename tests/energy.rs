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

use cavisph::geometry::Geometry;
use cavisph::material::{MaterialLibrary, Strength};
use cavisph::observe::EnergyLog;
use cavisph::particles::{Kind, Particles};
use cavisph::physics::eos::Tait;
use cavisph::scene::{InitialPressure, SceneBuilder, Shape};
use cavisph::simulation::{Numerics, Setup, Simulation, SolidSetup};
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

/// Runs until the pulses have run `60 dx` at `speed`; returns (max |error|, viscous
/// dissipation), both relative to the initial energy.
fn budget(setup: Setup, parts: Particles, speed: f64) -> (f64, f64) {
    let mut sim = Simulation::new(setup, parts).unwrap();
    let t_end = 60.0 * DX / speed;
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
    out
}

fn slab(renormalised: bool, cfl: f64) -> (f64, f64) {
    let mut m = MaterialLibrary::builtin().get("a2205").unwrap().clone();
    m.strength = Strength::Elastic;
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
    let mut sd = SolidSetup::new(m);
    sd.numerics.renormalised_gradient = renormalised;
    let setup = Setup {
        periodic: [Some((0.0, WIDTH)), None],
        solid: Some(sd),
        numerics: Numerics {
            cfl,
            ..Numerics::default()
        },
        threads: 2,
        ..Setup::new(Geometry::Planar, DX)
    };
    budget(setup, parts, c_l)
}

fn column(corrected_divergence: bool, cfl: f64) -> (f64, f64) {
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
    let mut parts = sb.parts;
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
