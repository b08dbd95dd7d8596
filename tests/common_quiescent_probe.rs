use cavisph::geometry::Geometry;
use cavisph::particles::Kind;
use cavisph::physics::eos::Tait;
use cavisph::scene::{InitialPressure, SceneBuilder, Shape};
use cavisph::simulation::{Numerics, Setup, Simulation, MomentumForm};
use glam::DVec2;

#[test]
#[ignore]
fn probe_quiescent() {
    for form in [if std::env::var("DIFF").is_ok() { MomentumForm::Difference } else { MomentumForm::Symmetric }] {
    for hdx in [1.6] {
    let dx = 1e-6;
    let num = Numerics { h_over_dx: hdx, momentum_form: form, kernel_correction: std::env::var("KC").is_ok(), alpha: std::env::var("ALPHA").map(|s| s.parse().unwrap()).unwrap_or(0.1), ..Numerics::default() };
    let h = hdx * dx;
    let tait = Tait::default();
    let p0: f64 = std::env::var("P0").map(|s| s.parse().unwrap()).unwrap_or(60e6);
    let nr = (20.0 * h / dx).round() as i64;
    let lz = 12.0 * dx;
    let mut sb = SceneBuilder::new(Geometry::Axisymmetric, dx, tait);
    let init = InitialPressure::Uniform { pressure: p0 };
    sb.fill(&Shape::Rectangle { min: [0.0, 0.0], max: [nr as f64 * dx, lz] }, Kind::Fluid, DVec2::ZERO, &init);
    let nw = (2.0 * h / dx).ceil() as f64 + 1.0;
    sb.fill(&Shape::Rectangle { min: [0.0, 0.0], max: [(nr as f64 + nw) * dx, lz] }, Kind::Wall, DVec2::ZERO, &init);
    let setup = Setup { geometry: Geometry::Axisymmetric, dx, tait, p_min: -10e6, numerics: num, gravity: DVec2::ZERO,
        periodic: [None, Some((0.0, lz))], wavemaker: None, piston: None,
        domain: (DVec2::new(-1.0, -1.0), DVec2::new(1.0, 1.0)), threads: 2 };
    let rho0: Vec<f64> = sb.parts.rho.clone();
    if std::env::var("PERT").is_ok() { let mut s = 1u64; for i in 0..sb.parts.n_owned { if sb.parts.kind[i]==Kind::Fluid { s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407); let u = ((s >> 11) as f64 / (1u64<<53) as f64) - 0.5; s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407); let w = ((s >> 11) as f64 / (1u64<<53) as f64) - 0.5; sb.parts.v[i] = DVec2::new(u, w) * 0.02; } } }
    let mut sim = Simulation::new(setup, sb.parts).unwrap();
    // initial accelerations by row
    let mut rows = vec![0.0f64; 6];
    for i in 0..sim.parts.n_owned { if sim.parts.kind[i]==Kind::Fluid { let k = (sim.parts.x[i].x/dx) as usize; if k<6 { rows[k] = rows[k].max(sim.acc[i].length()*sim.parts.rho[i]*h/p0); } } }
    let mut vmax=0.0f64; let mut drmax=0.0f64;
    for st in 0..1000 { sim.step().unwrap();
        if st % 50 == 0 { let (mut vm, mut im) = (0.0, 0); for i in 0..sim.parts.n_owned { if sim.parts.kind[i]==Kind::Fluid && sim.parts.v[i].length() > vm { vm = sim.parts.v[i].length(); im = i; } } println!("step {st} vmax {vm:.3e} at {:?} v {:?}", sim.parts.x[im]/dx, sim.parts.v[im]); }
        for i in 0..sim.parts.n_owned { if sim.parts.kind[i]==Kind::Fluid { vmax = vmax.max(sim.parts.v[i].length()); drmax = drmax.max((sim.parts.rho[i]/rho0[0]-1.0).abs()); } } }
    println!("{form:?} h={hdx}: a0 rows {rows:.4?} vmax {vmax:.4} drho {drmax:.2e} dt {:.3e}", sim.dt);
    }}
}
