//! Repeated impact loads (issue 4): the surface pressure pulse transfers the impulse of its
//! traction, the relaxation meets its energy bar, and one-spot eps_p increments are reported.

use cavisph::boundary::pulses::PulsePhase;
use cavisph::case::Case;
use cavisph::observe::impacts::impact_records;
use cavisph::particles::Kind;
use cavisph::simulation::Simulation;
use std::time::Instant;

fn sim_of(text: &str) -> (Case, Simulation) {
    let case = Case::from_toml(text, "test case").unwrap();
    let built = case.build(None, 1).unwrap();
    let mut sim = Simulation::new(built.setup, built.particles).unwrap();
    sim.pulses = built.pulses;
    (case, sim)
}

/// Momentum error and lateral momentum (over the impulse) of a free A-2205 block (no support,
/// no gravity; planar x in +-0.15 mm or axisymmetric r <= 0.15 mm, z in [-0.1 mm, 0],
/// dx = 5 um) under one 2 GPa pulse (s = 25 um, tau = 50 ns) on its top. The internal forces
/// of the symmetric SPH form conserve momentum exactly in planar geometry, so the block's
/// momentum after the pulse is the impulse of the applied traction, which must equal
/// integral p dx dt = p_max sqrt(2 pi) s tau / 2 (per m of depth).
///
/// Tolerance 0.5 %: the traction is normalised exactly on the flat lattice at rest (the
/// Gaussian is sampled at s/dx = 5, a sampling error ~exp(-2 pi^2 s^2/dx^2)); what is left is
/// the change of the particle areas and surface normals under the load, of the order of the
/// volumetric strain p_max/K = 2 GPa / 155 GPa = 1.3 % at the peak of the pulse and only over
/// the top rows, and the time quadrature of the sin^2 pulse (~140 steps, O(dt^2)).
fn pulse_momentum(geometry: &str, r_min: f64) -> (f64, f64) {
    let text = format!(
        r#"
name = "impulse"
geometry = "{geometry}"
[resolution]
default = "coarse"
dx = {{ coarse = 5e-6 }}
[run]
end_time = 1e-6
[solid]
material = "a2205"
numerics = {{ artificial_stress = 0.0 }}
[pulses]
count = 1
damping = 0.0
[[particles]]
kind = "solid"
shape = {{ type = "rectangle", min = [{r_min}, -0.1e-3], max = [0.15e-3, 0.0] }}
"#
    );
    let start = Instant::now();
    let (case, mut sim) = sim_of(&text);
    let spec = case.pulses.unwrap();
    while matches!(
        sim.pulses.as_ref().unwrap().phase,
        PulsePhase::Loading { .. }
    ) {
        sim.step().unwrap();
    }
    let p = &sim.parts;
    let (mut px, mut py) = (0.0, 0.0);
    for i in 0..p.n_owned {
        px += p.mass[i] * p.v[i].x;
        py += p.mass[i] * p.v[i].y;
    }
    let impulse = spec.impulse(spec.p_max, geometry == "axisymmetric");
    let err = (-py / impulse - 1.0).abs();
    println!(
        "{geometry}: momentum {py:.6e} N s, impulse {impulse:.6e}, relative error {err:.3e}, lateral {px:.2e}, {} steps, {:.1} s",
        sim.step,
        start.elapsed().as_secs_f64()
    );
    (err, px / impulse)
}

#[test]
fn one_pulse_transfers_the_impulse_of_its_traction() {
    let (err, lateral) = pulse_momentum("planar", -0.15e-3);
    assert!(err < 5e-3, "planar: {err}");
    assert!(lateral.abs() < 1e-9, "lateral momentum / impulse {lateral}");
}

/// The same on the axis of an axisymmetric block (r <= 0.15 mm): here the traction's
/// normalisation also meets the near-axis particle areas, and the area-weighted RZ pair terms
/// do not conserve the z-momentum sum m v exactly (they are weighted by r_a, not (r_a + r_b)/2),
/// so this bounds both; the same 0.5 % bar.
#[test]
fn one_pulse_on_the_axis_transfers_its_impulse() {
    let (err, _) = pulse_momentum("axisymmetric", 0.0);
    assert!(err < 5e-3, "axisymmetric: {err}");
}

/// Two 2 GPa pulses on the axis of an A-2205 block (r, depth 0.2 mm, dx = 6.25 um, roller
/// below): each relaxation meets the bar KE <= 1e-3 E_el (not ended by relax_max); the
/// first pulse yields the virgin material (eps_p > 0); the second adds less plastic strain
/// than the first (isotropic hardening and the residual stress of the first impact: the
/// start of shakedown). The increments are printed.
#[test]
fn one_spot_relaxes_and_hardens() {
    let text = r#"
name = "spot"
geometry = "axisymmetric"
[resolution]
default = "coarse"
dx = { coarse = 6.25e-6 }
[run]
end_time = 20e-6
[solid]
material = "a2205"
numerics = { artificial_stress = 0.0 }
damage = { model = "fracture_strain" }
[pulses]
count = 2
[[particles]]
kind = "solid"
shape = { type = "rectangle", min = [0.0, -0.2e-3], max = [0.2e-3, 0.0] }
[[particles]]
kind = "roller"
shape = { type = "rectangle", min = [0.0, -0.22e-3], max = [0.2e-3, -0.2e-3] }
"#;
    let start = Instant::now();
    let (case, mut sim) = sim_of(text);
    while sim.t < case.run.end_time && !sim.pulses.as_ref().unwrap().finished() {
        sim.step().unwrap();
    }
    let records = impact_records(&sim);
    for r in &records {
        println!(
            "impact {}: delta max eps_p {:.5}, max eps_p {:.5}, relaxed at {:.3} us, KE/E_el {:.2e}",
            r.impact,
            r.delta_max_eps_p,
            r.max_eps_p,
            r.t_end * 1e6,
            r.energy_ratio
        );
    }
    println!("{} steps, {:.1} s", sim.step, start.elapsed().as_secs_f64());
    assert_eq!(records.len(), 2, "both impacts completed");
    let bar = case.pulses.unwrap().energy_ratio;
    for r in &records {
        assert!(r.relaxed && r.energy_ratio <= bar, "{r:?}");
    }
    // the solid is at rest to the bar when the next pulse starts
    let ke: f64 = (0..sim.parts.n_owned)
        .filter(|&i| sim.parts.kind[i] == Kind::Solid)
        .map(|i| 0.5 * sim.parts.mass[i] * sim.parts.v[i].length_squared())
        .sum();
    let el = cavisph::observe::solid::solid_energy(&sim).elastic;
    assert!(ke <= bar * el, "KE {ke} vs E_el {el}");
    let (d1, d2) = (records[0].delta_max_eps_p, records[1].delta_max_eps_p);
    assert!(d1 > 1e-3, "the first 2 GPa pulse yields A-2205: {d1}");
    assert!(d2 < d1, "increments: {d1} then {d2}");
}
