//! Tests of the elastic–plastic solid in the SPH engine (issue 3, acceptance 2): patch tests
//! on the axis lattice, the velocity gradient of a linear field, and the longitudinal wave.
//! Each asserts physics with a stated tolerance and can fail.

use cavisph::boundary::indenter::Indenter;
use cavisph::geometry::Geometry;
use cavisph::material::{MaterialLibrary, SolidMaterial, Strength, SymTensor};
use cavisph::particles::{Kind, Particles};
use cavisph::physics::eos::Tait;
use cavisph::scene::{SceneBuilder, Shape};
use cavisph::simulation::{Numerics, Setup, Simulation, SolidSetup};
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

fn setup(
    geometry: Geometry,
    periodic: [Option<(f64, f64)>; 2],
    material: SolidMaterial,
    indenter: Option<Indenter>,
) -> Setup {
    Setup {
        periodic,
        solid: Some(SolidSetup {
            indenter,
            ..SolidSetup::new(material)
        }),
        threads: 2,
        ..Setup::new(geometry, DX)
    }
}

/// Solid lattice r in [0, 20h], z periodic over 24 dx (issue 3 patch-test geometry).
fn axis_block(m: &SolidMaterial) -> (Particles, f64, f64) {
    let h = Numerics::default().h_over_dx * DX;
    let rmax = (20.0 * h / DX).round() * DX;
    let lz = 24.0 * DX;
    let mut sb = SceneBuilder::new(Geometry::Axisymmetric, DX, Tait::default());
    let rho0 = m.density;
    sb.fill_with_density(
        &Shape::Rectangle {
            min: [0.0, 0.0],
            max: [rmax, lz],
        },
        Kind::Solid,
        DVec2::ZERO,
        |_| rho0,
    );
    (sb.parts, rmax, lz)
}

/// Sets a uniform total stress sigma = -p I + S: the pressure through the density of the
/// linear EOS, p = K (rho/rho0 - 1), the deviator directly; masses follow the density.
fn impose_stress(parts: &mut Particles, m: &SolidMaterial, sigma: SymTensor) {
    let p = -sigma.mean();
    let rho = m.density * (1.0 + p / m.bulk_modulus());
    for i in 0..parts.n_owned {
        parts.rho[i] = rho;
        parts.mass[i] = Geometry::Axisymmetric.particle_mass(parts.x[i], rho, DX * DX);
        parts.stress[i] = sigma.deviator();
    }
}

/// Patch tests (issue 3 acceptance 2): uniform hydrostatic, uniaxial sigma_zz and
/// sigma_rr = sigma_tt states give |a| < 1e-3 sigma/(rho h), including r < 2h. The uniaxial
/// sigma_zz state is traction-free on the outer surface r = 20h, so it is an equilibrium
/// state of the whole block and is checked everywhere; the other two need a radial traction
/// at r = 20h that a free surface does not supply, so they are checked on r < 20h - 2h (one
/// kernel support inside the surface), which includes the axis rows.
#[test]
fn uniform_stress_states_stay_at_rest_also_on_the_axis() {
    let m = elastic_steel();
    let h = Numerics::default().h_over_dx * DX;
    let s0 = 500e6;
    let states = [
        (
            "hydrostatic",
            SymTensor {
                rr: -s0,
                zz: -s0,
                rz: 0.0,
                tt: -s0,
            },
            false,
        ),
        (
            "uniaxial zz",
            SymTensor {
                rr: 0.0,
                zz: -s0,
                rz: 0.0,
                tt: 0.0,
            },
            true,
        ),
        (
            "rr = tt",
            SymTensor {
                rr: -s0,
                zz: 0.0,
                rz: 0.0,
                tt: -s0,
            },
            false,
        ),
    ];
    for (name, sigma, everywhere) in states {
        let (mut parts, rmax, lz) = axis_block(&m);
        impose_stress(&mut parts, &m, sigma);
        let sim = Simulation::new(
            setup(
                Geometry::Axisymmetric,
                [None, Some((0.0, lz))],
                m.clone(),
                None,
            ),
            parts,
        )
        .expect("start");
        let scale = s0 / (m.density * h);
        let r_check = if everywhere { rmax } else { rmax - 2.0 * h };
        let mut worst: (f64, f64) = (0.0, 0.0);
        for i in 0..sim.parts.n_owned {
            let r = sim.parts.x[i].x;
            if r < r_check {
                let a = sim.acc[i].length() / scale;
                if a > worst.0 {
                    worst = (a, r);
                }
            }
        }
        println!(
            "{name}: max |a| rho h / sigma = {:.3e} at r = {:.2} h",
            worst.0,
            worst.1 / h
        );
        assert!(
            worst.0 < 1e-3,
            "{name}: |a| = {:.3e} sigma/(rho h) at r = {:e}",
            worst.0,
            worst.1
        );
    }
}

/// v_r = epsdot r, v_z = 0 (issue 3 acceptance 2): the renormalised velocity gradient with
/// the axis mirror ghosts gives D_rr = D_tt = epsdot (and D_zz = 0) within 1 % at every
/// particle, including the first rows next to the axis and the free outer surface. D is read
/// back from the density rate, -rho tr D, and the Jaumann stress rate, 2G (D - tr D/3).
#[test]
fn radial_stretching_gives_equal_radial_and_hoop_strain_rates() {
    let m = elastic_steel();
    let g = m.shear_modulus();
    let epsdot = 1e3;
    let (mut parts, _rmax, lz) = axis_block(&m);
    for i in 0..parts.n_owned {
        parts.v[i] = DVec2::new(epsdot * parts.x[i].x, 0.0);
    }
    let sim = Simulation::new(
        setup(Geometry::Axisymmetric, [None, Some((0.0, lz))], m, None),
        parts,
    )
    .expect("start");
    let mut worst: f64 = 0.0;
    for i in 0..sim.parts.n_owned {
        let tr = -sim.drho[i] / sim.parts.rho[i];
        let ds = sim.dstress[i];
        let d_rr = ds.rr / (2.0 * g) + tr / 3.0;
        let d_tt = ds.tt / (2.0 * g) + tr / 3.0;
        let d_zz = ds.zz / (2.0 * g) + tr / 3.0;
        let e = [(d_rr - epsdot).abs(), (d_tt - epsdot).abs(), d_zz.abs()]
            .into_iter()
            .fold(0.0, f64::max)
            / epsdot;
        worst = worst.max(e);
    }
    println!("max relative error of D_rr, D_tt, D_zz: {worst:.3e}");
    assert!(worst < 0.01, "strain-rate error {worst:.3e}");
}

/// Longitudinal wave in uniaxial strain (issue 3 acceptance 2; physics-notes §3.2 test 3):
/// a laterally periodic planar slab, 160 dx long, is pushed on its top face by a layer
/// moving with a smooth sin^2 velocity pulse (30 dx long). The half-amplitude arrival times at
/// two rows 100 dx apart give c_L = sqrt((K + 4G/3)/rho) within 1 %, and the peak stress falls
/// by less than 5 % over those 100 dx (the artificial viscosity must not over-damp it).
#[test]
fn longitudinal_wave_speed_and_amplitude() {
    let m = elastic_steel();
    let c_l = m.longitudinal_speed();
    let width = 8.0 * DX;
    let length = 160.0 * DX;
    let layer = 4.0 * DX;
    let t_pulse = 60.0 * DX / c_l;
    let v_peak = 1.0;
    let law = Indenter {
        radius: 1e3, // a Gaussian 1e3 m wide: uniform over the slab
        depth: 0.5 * v_peak * t_pulse,
        t_load: t_pulse,
        t_hold: 1.0,
        t_release: 0.0,
        sticking: false,
        release_damping: 0.0,
        cycles: 0,
    };
    let mut sb = SceneBuilder::new(Geometry::Planar, DX, Tait::default());
    let rho0 = m.density;
    sb.fill_with_density(
        &Shape::Rectangle {
            min: [0.0, 0.0],
            max: [width, length],
        },
        Kind::Solid,
        DVec2::ZERO,
        |_| rho0,
    );
    sb.fill_with_density(
        &Shape::Rectangle {
            min: [0.0, length],
            max: [width, length + layer],
        },
        Kind::Indenter,
        DVec2::ZERO,
        |_| rho0,
    );
    let mut sim = Simulation::new(
        setup(
            Geometry::Planar,
            [Some((0.0, width)), None],
            m.clone(),
            Some(law),
        ),
        sb.parts,
    )
    .expect("start");
    let rows = [length - 20.5 * DX, length - 120.5 * DX];
    let t_end = (120.0 * DX + 70.0 * DX) / c_l;
    let mut hist: Vec<(f64, [f64; 2])> = Vec::new();
    while sim.t < t_end {
        sim.step().expect("stable");
        let mut s = [0.0; 2];
        let mut k = [0usize; 2];
        for i in 0..sim.parts.n_owned {
            for (j, &y) in rows.iter().enumerate() {
                if sim.parts.kind[i] == Kind::Solid && (sim.parts.x[i].y - y).abs() < 0.5 * DX {
                    s[j] += -sim.sigma[i].zz;
                    k[j] += 1;
                }
            }
        }
        hist.push((
            sim.t,
            [s[0] / k[0].max(1) as f64, s[1] / k[1].max(1) as f64],
        ));
    }
    let peak = |j: usize| hist.iter().map(|h| h.1[j]).fold(0.0, f64::max);
    let arrival = |j: usize| {
        let half = 0.5 * peak(j);
        let w = hist
            .windows(2)
            .find(|w| w[0].1[j] < half && w[1].1[j] >= half)
            .expect("front");
        let (t0, s0, t1, s1) = (w[0].0, w[0].1[j], w[1].0, w[1].1[j]);
        t0 + (half - s0) / (s1 - s0) * (t1 - t0)
    };
    let c_meas = 100.0 * DX / (arrival(1) - arrival(0));
    let loss = 1.0 - peak(1) / peak(0);
    let expected = rho0 * c_l * v_peak;
    println!(
        "c_L measured {c_meas:.1} m/s vs {c_l:.1} ({:+.3} %), peaks {:.4e} / {:.4e} Pa (rho c_L v = {expected:.4e}), loss {:.2} %",
        100.0 * (c_meas / c_l - 1.0),
        peak(0),
        peak(1),
        100.0 * loss
    );
    assert!((c_meas / c_l - 1.0).abs() < 0.01, "c_L {c_meas} vs {c_l}");
    assert!(loss < 0.05, "amplitude loss {loss}");
}
