//! The indentation references of issue 3: the semi-analytic elastic half-space solution and
//! the CalculiX deck (elastic and plastic, with release), checked against each other and for
//! mesh convergence on the line z = -0.12 mm, r in [0, 1 mm] (201 points).
//!
//! These tests need CalculiX (`ccx`, Debian package calculix-ccx; `CAVISPH_CCX` overrides
//! the path). Without it they fail with the one-line `FemError::CcxMissing` message.
//! Run with `--nocapture` to see the measured errors and ccx wall times.

use cavisph::reference::calculix::{run_indentation, FemSolution, IndentDeck};
use cavisph::reference::calculix::{CONVERGENCE_ELEMENT_SIZE, PRODUCTION_ELEMENT_SIZE};
use cavisph::reference::halfspace::{
    gaussian_indent_stress, gaussian_width, halfspace_profile, surface_pressure, vertical_force,
};
use cavisph::reference::profile::{profile_errors, profile_max_differences, LineProfile};
use std::f64::consts::PI;
use std::path::PathBuf;
use std::sync::OnceLock;

const E: f64 = 186e9;
const NU: f64 = 0.3;
const D: f64 = 6e-6;
const A: f64 = 0.4e-3;
const LINE_Z: f64 = -0.12e-3;

fn line_r() -> Vec<f64> {
    LineProfile::uniform_r(1e-3, 201)
}

fn workdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cavisph-fem-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs a deck; any error (ccx missing included) fails the test with its message.
fn solve(deck: &IndentDeck, name: &str) -> FemSolution {
    let dir = workdir(name);
    let sol = run_indentation(deck, &dir).unwrap_or_else(|e| panic!("{e}"));
    println!(
        "{name}: h = {:.1} um, {} nodes, {} CAX8R elements, ccx wall {:.2} s",
        deck.element_size * 1e6,
        sol.nodes,
        sol.elements,
        sol.wall_seconds
    );
    let _ = std::fs::remove_dir_all(&dir);
    sol
}

/// The seed plastic case (with release) at the production element size, shared by the
/// convergence and release tests.
fn plastic_production() -> &'static FemSolution {
    static SOL: OnceLock<FemSolution> = OnceLock::new();
    SOL.get_or_init(|| {
        solve(
            &IndentDeck::seed_plastic(PRODUCTION_ELEMENT_SIZE),
            "plastic-h",
        )
    })
}

#[test]
fn halfspace_surface_limits_and_vertical_equilibrium() {
    let s = gaussian_width(A);
    let p0 = surface_pressure(E, NU, D, s, 0.0);
    // Surface limits: sigma_zz -> -p(r), sigma_rz -> 0.
    for i in 0..=40 {
        let r = 0.025e-3 * i as f64;
        let (_, zz, _, rz) = gaussian_indent_stress(E, NU, D, s, r, -1e-9);
        let p = surface_pressure(E, NU, D, s, r);
        assert!(
            (zz + p).abs() < 1e-3 * p0,
            "r = {r}: sigma_zz {zz} vs -p {}",
            -p
        );
        assert!(rz.abs() < 1e-3 * p0, "r = {r}: sigma_rz {rz}");
    }
    // Vertical equilibrium of the cylinder r < R, z < z' < 0 (tractions: -p on the top,
    // -sigma_zz on the bottom face, sigma_rz on the side):
    //   int_0^R p 2 pi r dr = -int_0^R sigma_zz(r, z) 2 pi r dr + int_z^0 sigma_rz(R, z') 2 pi R dz'.
    // For R -> infinity the side term vanishes and the bottom force equals the surface load
    // (zero for a Gaussian indent, p^(0) = 0; its 1/r^3 pressure tail makes the plain
    // integrals converge like 1/R, hence the finite cylinder). Scale: the compressive load.
    let simpson = |a: f64, b: f64, n: usize, f: &dyn Fn(f64) -> f64| {
        let h = (b - a) / n as f64;
        let mut sum = f(a) + f(b);
        for i in 1..n {
            sum += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        sum * h / 3.0
    };
    let compressive = simpson(0.0, 4.0 * s, 400, &|r| {
        surface_pressure(E, NU, D, s, r).max(0.0) * 2.0 * PI * r
    });
    println!("half-space: p(0) = {p0:.4e} Pa, compressive load {compressive:.4e} N");
    for &big_r in &[2.0 * s, 5.0 * s, 20.0 * s] {
        let n = 2 * ((big_r / s * 40.0) as usize);
        let load = simpson(0.0, big_r, n, &|r| {
            surface_pressure(E, NU, D, s, r) * 2.0 * PI * r
        });
        for &z in &[-0.05e-3, -0.12e-3, -0.3e-3] {
            let bottom = -vertical_force(E, NU, D, s, z, big_r);
            let side = simpson(z, 0.0, 200, &|zz| {
                gaussian_indent_stress(E, NU, D, s, big_r, zz).3 * 2.0 * PI * big_r
            });
            let residual = (bottom + side - load) / compressive;
            println!(
                "  R = {:.2} mm, z = {:.2} mm: load {load:.4e} N = bottom {bottom:.4e} N + side \
                 {side:.4e} N, residual {residual:.1e} of the compressive load",
                big_r * 1e3,
                z * 1e3
            );
            assert!(residual.abs() < 1e-3, "R = {big_r}, z = {z}: {residual}");
        }
    }
}

#[test]
fn elastic_deck_matches_halfspace_on_6mm_block() {
    let deck = IndentDeck {
        block_radius: 6e-3,
        block_height: 6e-3,
        ..IndentDeck::seed_elastic(PRODUCTION_ELEMENT_SIZE)
    };
    let sol = solve(&deck, "elastic-6mm");
    let r = line_r();
    let fem = sol.loaded.sample_line(LINE_Z, &r);
    let exact = halfspace_profile(E, NU, D, deck.gaussian_width(), LINE_Z, &r);
    let e = profile_errors(&fem, &exact);
    println!(
        "elastic 6x6 mm vs half-space (RMS / max vM = {:.4e} Pa): {e:?}",
        exact.max_von_mises()
    );
    println!("  max-norm: {:?}", profile_max_differences(&fem, &exact));
    assert!(e.worst_component() < 0.01, "{e:?}");
    assert!(e.l2_von_mises < 0.01, "{e:?}");
}

#[test]
fn seed_meshes_h_and_h2_agree() {
    let r = line_r();
    let (h, h2) = (CONVERGENCE_ELEMENT_SIZE, PRODUCTION_ELEMENT_SIZE);
    assert!((h - 2.0 * h2).abs() < 1e-15 * h);
    // Elastic.
    let coarse = solve(&IndentDeck::seed_elastic(h), "elastic-coarse");
    let fine = solve(&IndentDeck::seed_elastic(h2), "elastic-fine");
    let (pc, pf) = (
        coarse.loaded.sample_line(LINE_Z, &r),
        fine.loaded.sample_line(LINE_Z, &r),
    );
    let d = profile_max_differences(&pc, &pf);
    println!(
        "elastic seed, h = {:.0} um vs {:.0} um: {d:?} (max vM {:.4e} Pa)",
        h * 1e6,
        h2 * 1e6,
        pf.max_von_mises()
    );
    assert!(d.worst_component() < 0.005, "{d:?}");
    // Plastic, loaded. The released state is held to the same 0.5 % bar only on the finer
    // pair (ignored test below): at 20 vs 10 um it differs by 0.68 % (sigma_tt at the
    // elastic-plastic front r = 0.35 mm, where the nodal extrapolation smears the kink), and a
    // bar widened to pass it would test nothing.
    let coarse = solve(&IndentDeck::seed_plastic(h), "plastic-coarse");
    let fine = plastic_production();
    let (pc, pf) = (
        coarse.loaded.sample_line(LINE_Z, &r),
        fine.loaded.sample_line(LINE_Z, &r),
    );
    let d = profile_max_differences(&pc, &pf);
    println!(
        "plastic seed loaded, h = {:.0} um vs {:.0} um: {d:?} (max vM {:.4e} Pa, max PEEQ {:.4e})",
        h * 1e6,
        h2 * 1e6,
        pf.max_von_mises(),
        pf.max_eps_p()
    );
    assert!(d.worst_component() < 0.005, "loaded: {d:?}");
}

/// The finer pair h = 10 um (production) vs 5 um for the plastic seed case, loaded and
/// released: the 0.5 % bar everywhere. Slow (about 2 minutes of ccx on one core; measured 0.16 % loaded, 0.22 % released): run with
/// `cargo test --release --test fem_reference -- --ignored`.
#[test]
#[ignore]
fn seed_plastic_production_mesh_converged() {
    let r = line_r();
    let fine = solve(
        &IndentDeck::seed_plastic(0.5 * PRODUCTION_ELEMENT_SIZE),
        "plastic-h2",
    );
    let prod = plastic_production();
    for (what, c, f) in [
        ("loaded", &prod.loaded, &fine.loaded),
        (
            "released",
            prod.released.as_ref().unwrap(),
            fine.released.as_ref().unwrap(),
        ),
    ] {
        let d = profile_max_differences(&c.sample_line(LINE_Z, &r), &f.sample_line(LINE_Z, &r));
        println!("plastic seed {what}, 10 um vs 5 um: {d:?}");
        assert!(d.worst_component() < 0.005, "{what}: {d:?}");
    }
}

#[test]
fn plastic_release_keeps_plastic_strain_and_leaves_residual_stress() {
    let sol = plastic_production();
    let rel = sol.released.as_ref().expect("release step results");
    let r = line_r();
    let loaded = sol.loaded.sample_line(LINE_Z, &r);
    let released = rel.sample_line(LINE_Z, &r);
    println!(
        "plastic seed on the line: loaded max vM {:.4e} Pa, max PEEQ {:.4e}; released max vM \
         {:.4e} Pa, max PEEQ {:.4e}; whole mesh max PEEQ {:.4e} / {:.4e}",
        loaded.max_von_mises(),
        loaded.max_eps_p(),
        released.max_von_mises(),
        released.max_eps_p(),
        sol.loaded.max_eps_p(),
        rel.max_eps_p()
    );
    // Yielding under the indent, on the line.
    assert!(
        loaded.eps_p[0] > 1e-4,
        "PEEQ on the axis {}",
        loaded.eps_p[0]
    );
    // Residual stress after release: nonzero, below the loaded level.
    let vm = released.max_von_mises();
    assert!(vm > 0.1 * 450e6, "residual von Mises {vm}");
    assert!(vm < loaded.max_von_mises());
    // Plastic strain cannot decrease; the release is elastic or adds (reverse) yielding.
    let mut grew = 0.0_f64;
    for (a, b) in sol.loaded.eps_p.iter().zip(&rel.eps_p) {
        assert!(*b >= *a - 1e-9, "PEEQ decreased from {a} to {b}");
        grew = grew.max(b - a);
    }
    println!("  largest PEEQ increase during release (nodes): {grew:.3e}");
    // The released surface keeps a permanent dent, the loaded one follows the prescription.
    let top = &sol.loaded.mesh.top;
    let uz0 = rel.displacement[top[0]][1];
    println!(
        "  axis surface u_z: loaded {:.4e} m, released {:.4e} m",
        sol.loaded.displacement[top[0]][1], uz0
    );
    assert!((sol.loaded.displacement[top[0]][1] + D).abs() < 1e-6 * D);
    assert!(uz0 < 0.0 && uz0 > -D);
}
