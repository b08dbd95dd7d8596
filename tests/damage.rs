//! Damage and particle removal (issue 4, acceptance 3): exact mass bookkeeping, removal once,
//! and locality of a removal. (Fracture-strain and triaxiality hand values: unit tests in
//! src/material/damage.rs.)

use cavisph::boundary::indenter::Indenter;
use cavisph::geometry::Geometry;
use cavisph::material::{DamageModel, JohnsonCook, MaterialLibrary, SolidMaterial, Strength};
use cavisph::particles::Kind;
use cavisph::physics::eos::Tait;
use cavisph::scene::{SceneBuilder, Shape};
use cavisph::simulation::{DamageSpec, KahanSum, Setup, Simulation, SolidSetup};
use glam::DVec2;
use std::collections::HashSet;

const DX: f64 = 10e-6;

fn soft_steel(eps_f: f64) -> SolidMaterial {
    let mut m = MaterialLibrary::builtin().get("a2205").unwrap().clone();
    m.strength = Strength::JohnsonCook(JohnsonCook::perfectly_plastic(50e6));
    m.fracture_strain = Some(eps_f);
    m
}

fn setup(m: SolidMaterial, indenter: Option<Indenter>, threads: usize) -> Setup {
    Setup {
        solid: Some(SolidSetup {
            indenter,
            damage: DamageSpec {
                model: DamageModel::FractureStrain,
                ramp_steps: 5,
            },
            ..SolidSetup::new(m)
        }),
        threads,
        ..Setup::new(Geometry::Axisymmetric, DX)
    }
}

/// A small block r in [0, 0.3 mm], z in [-0.2 mm, 0] under a fast Gaussian indenter, with a
/// soft (50 MPa, perfectly plastic) steel failing at eps_p = 2e-3.
fn indented_block(threads: usize) -> Simulation {
    let m = soft_steel(2e-3);
    let rho0 = m.density;
    let law = Indenter {
        radius: 0.15e-3,
        depth: 4e-6,
        t_load: 0.3e-6,
        t_hold: 1.0,
        t_release: 0.0,
        sticking: false,
        release_damping: 0.0,
        cycles: 0,
    };
    let mut sb = SceneBuilder::new(Geometry::Axisymmetric, DX, Tait::default());
    let fill = |sb: &mut SceneBuilder, min: [f64; 2], max: [f64; 2], k: Kind| {
        sb.fill_with_density(&Shape::Rectangle { min, max }, k, DVec2::ZERO, |_| rho0)
    };
    fill(&mut sb, [0.0, -0.2e-3], [0.3e-3, 0.0], Kind::Solid);
    fill(&mut sb, [0.0, 0.0], [0.3e-3, 40e-6], Kind::Indenter);
    fill(&mut sb, [0.0, -0.24e-3], [0.3e-3, -0.2e-3], Kind::Roller);
    Simulation::new(setup(m, Some(law), threads), sb.parts).expect("start")
}

fn kahan_mass(sim: &Simulation) -> f64 {
    let mut k = KahanSum::default();
    for i in 0..sim.parts.n_owned {
        k.add(sim.parts.mass[i]);
    }
    k.value()
}

/// Particles pushed past eps_f are removed exactly once (no id twice, none of them left in
/// the particle set), and removed + remaining mass equals the initial mass to 1e-12 relative
/// at every step (the bookkeeping is exact up to round-off of compensated sums).
#[test]
fn failed_particles_are_removed_once_and_mass_is_conserved() {
    let mut sim = indented_block(2);
    let m0 = kahan_mass(&sim);
    let mut worst: f64 = 0.0;
    for _ in 0..600 {
        sim.step().expect("stable");
        let err = ((kahan_mass(&sim) + sim.removed_mass()) - m0).abs() / m0;
        worst = worst.max(err);
    }
    let ids: Vec<u32> = sim.removed.iter().map(|r| r.id).collect();
    let unique: HashSet<u32> = ids.iter().copied().collect();
    println!(
        "{} particles removed, max relative mass error {worst:.2e}",
        ids.len()
    );
    assert!(!ids.is_empty(), "the test must remove particles");
    assert_eq!(unique.len(), ids.len(), "a particle was removed twice");
    let left: HashSet<u32> = sim.parts.id[..sim.parts.n_owned].iter().copied().collect();
    assert!(
        unique.is_disjoint(&left),
        "a removed particle is still there"
    );
    assert!(sim.removed.iter().all(|r| r.eps_p >= 2e-3 * (1.0 - 1e-9)));
    assert!(worst <= 1e-12, "mass error {worst:e}");
}

/// Removing one particle changes nothing outside its kernel support: after the step in which
/// it is removed, every particle farther than one support (plus the distance moved) from it is
/// bitwise identical to the same particle of a run without the removal.
#[test]
fn removal_is_local() {
    let mut a = indented_block(2);
    let mut b = indented_block(2);
    for _ in 0..200 {
        a.step().unwrap();
        b.step().unwrap();
    }
    // mark one bulk particle as failed with its ramp complete: it leaves at the end of the step
    let k = (0..b.parts.n_owned)
        .find(|&i| {
            b.parts.kind[i] == Kind::Solid
                && (b.parts.x[i] - DVec2::new(0.1e-3, -0.1e-3)).length() < DX
        })
        .unwrap();
    let (xk, idk) = (b.parts.x[k], b.parts.id[k]);
    b.parts.failing[k] = 6;
    let ramp_done = b.removed.len();
    a.step().unwrap();
    b.step().unwrap();
    assert_eq!(b.removed.len(), ramp_done + 1);
    assert_eq!(b.removed.last().unwrap().id, idk);
    let reach = b.support() + 0.1 * DX;
    let mut compared = 0;
    for i in 0..b.parts.n_owned {
        if (b.parts.x[i] - xk).length() <= reach {
            continue;
        }
        let id = b.parts.id[i];
        let j = (0..a.parts.n_owned).find(|&j| a.parts.id[j] == id).unwrap();
        assert_eq!(a.parts.x[j], b.parts.x[i], "id {id}");
        assert_eq!(a.parts.v[j], b.parts.v[i], "id {id}");
        assert_eq!(a.parts.rho[j], b.parts.rho[i], "id {id}");
        assert_eq!(a.parts.stress[j], b.parts.stress[i], "id {id}");
        compared += 1;
    }
    assert!(compared > 100);
}
