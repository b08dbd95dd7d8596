//! Absorbing (Lysmer–Kuhlemeyer dashpot) faces of the solid (issue 6): a normally incident
//! longitudinal pulse is reflected by less than 5 % of its amplitude, against a full reflection
//! by a free face measured the same way; a prestressed block with an absorbing face holding
//! the same far-field pressure stays at rest.

use cavisph::boundary::indenter::Indenter;
use cavisph::geometry::Geometry;
use cavisph::material::{MaterialLibrary, SolidMaterial, Strength, SymTensor};
use cavisph::particles::Kind;
use cavisph::physics::eos::Tait;
use cavisph::scene::{SceneBuilder, Shape};
use cavisph::simulation::{Absorbing, Setup, Simulation, SolidSetup};
use glam::DVec2;

const DX: f64 = 10e-6;

fn elastic_steel() -> SolidMaterial {
    let mut m = MaterialLibrary::builtin()
        .get("a2205")
        .expect("built-in A-2205")
        .clone();
    m.strength = Strength::Elastic;
    m
}

/// Peak |sigma_zz| of the reflected wave over the incident peak, at a row 40 dx above the
/// bottom of a laterally periodic planar slab 120 dx long. The top layer moves with a sin^2
/// velocity pulse 60 dx long (as in tests/solid_engine.rs), so at the row the incident pulse
/// has passed (t < 150 dx/c_L) before the reflection arrives (t > 160 dx/c_L).
fn reflection(absorbing: Option<Absorbing>) -> f64 {
    let m = elastic_steel();
    let c_l = m.longitudinal_speed();
    let (width, length, layer) = (8.0 * DX, 120.0 * DX, 4.0 * DX);
    let t_pulse = 60.0 * DX / c_l;
    let law = Indenter {
        radius: 1e3, // uniform over the slab
        depth: 0.5 * t_pulse,
        t_load: t_pulse,
        t_hold: 1.0,
        t_release: 0.0,
        sticking: false,
        release_damping: 0.0,
        cycles: 0,
    };
    let mut sb = SceneBuilder::new(Geometry::Planar, DX, Tait::default());
    let rho0 = m.density;
    let rect = |y0: f64, y1: f64| Shape::Rectangle {
        min: [0.0, y0],
        max: [width, y1],
    };
    sb.fill_with_density(&rect(0.0, length), Kind::Solid, DVec2::ZERO, |_| rho0);
    sb.fill_with_density(
        &rect(length, length + layer),
        Kind::Indenter,
        DVec2::ZERO,
        |_| rho0,
    );
    let setup = Setup {
        periodic: [Some((0.0, width)), None],
        solid: Some(SolidSetup {
            indenter: Some(law),
            absorbing,
            ..SolidSetup::new(m)
        }),
        threads: 2,
        ..Setup::new(Geometry::Planar, DX)
    };
    let mut sim = Simulation::new(setup, sb.parts).expect("start");
    let row = 40.5 * DX;
    let (t_split, t_end) = (150.0 * DX / c_l, 235.0 * DX / c_l);
    let (mut incident, mut reflected) = (0.0f64, 0.0f64);
    while sim.t < t_end {
        sim.step().expect("stable");
        let (mut s, mut k) = (0.0, 0usize);
        for i in 0..sim.parts.n_owned {
            if sim.parts.kind[i] == Kind::Solid && (sim.parts.x[i].y - row).abs() < 0.5 * DX {
                s += sim.sigma[i].zz;
                k += 1;
            }
        }
        let s = (s / k.max(1) as f64).abs();
        if sim.t < t_split {
            incident = incident.max(s);
        } else {
            reflected = reflected.max(s);
        }
    }
    println!(
        "incident {incident:.4e} Pa (rho c_L v = {:.4e}), reflected {reflected:.4e} Pa",
        rho0 * c_l
    );
    reflected / incident
}

/// Issue 6: < 5 % reflection of a normally incident longitudinal pulse at an absorbing
/// bottom; the free bottom, measured the same way, reflects more than 80 % (so the
/// measurement sees a reflection when there is one).
#[test]
fn dashpot_absorbs_a_normally_incident_longitudinal_pulse() {
    let free = reflection(None);
    let dashpot = reflection(Some(Absorbing {
        bottom: Some(0.0),
        ..Absorbing::default()
    }));
    println!("reflection: free bottom {free:.4}, absorbing bottom {dashpot:.4}");
    assert!(free > 0.8, "free face reflection {free}");
    assert!(dashpot < 0.05, "absorbing face reflection {dashpot}");
}

/// A hydrostatically prestressed block (sigma = -50 MPa I) on the axis, periodic in z, whose
/// outer face r = R is absorbing with p_ref = 50 MPa, stays at rest: the far-field traction
/// cancels the surface term of the stress sum (physics::solid::dashpot_acceleration).
/// Bar: max |v| < 1e-3 of the velocity 50 MPa / (rho c_L) of a wave of that amplitude.
#[test]
fn prestressed_block_with_absorbing_face_stays_at_rest() {
    let m = elastic_steel();
    let p0 = 50e6;
    let (rmax, lz) = (30.0 * DX, 24.0 * DX);
    let mut sb = SceneBuilder::new(Geometry::Axisymmetric, DX, Tait::default());
    let rho = m.density * (1.0 + p0 / m.bulk_modulus());
    sb.fill_with_density(
        &Shape::Rectangle {
            min: [0.0, 0.0],
            max: [rmax, lz],
        },
        Kind::Solid,
        DVec2::ZERO,
        |_| rho,
    );
    let mut parts = sb.parts;
    for i in 0..parts.n_owned {
        parts.stress[i] = SymTensor::default();
    }
    let v_scale = p0 / (m.density * m.longitudinal_speed());
    let setup = Setup {
        periodic: [None, Some((0.0, lz))],
        solid: Some(SolidSetup {
            absorbing: Some(Absorbing {
                outer: Some(rmax),
                pressure: p0,
                ..Absorbing::default()
            }),
            ..SolidSetup::new(m)
        }),
        threads: 2,
        ..Setup::new(Geometry::Axisymmetric, DX)
    };
    let mut sim = Simulation::new(setup, parts).expect("start");
    let mut vmax = 0.0f64;
    for _ in 0..400 {
        sim.step().expect("stable");
        for i in 0..sim.parts.n_owned {
            vmax = vmax.max(sim.parts.v[i].length());
        }
    }
    println!(
        "max |v| {vmax:.3e} m/s, {:.3e} of p0/(rho c_L)",
        vmax / v_scale
    );
    assert!(vmax < 1e-3 * v_scale, "max |v| {vmax}");
}
