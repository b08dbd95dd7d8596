//! Material-point tests of the elastic–plastic solid (physics-notes §3.3–3.5): Jaumann
//! objectivity under the engine's Heun stress step, a single-point J2 driver in uniaxial stress
//! against the analytic Johnson–Cook curve, the radial return at the infinite-slope start of the
//! hardening curve, and the material library.

use cavisph::material::{
    heun_stress_step, radial_return, JohnsonCook, MaterialError, MaterialLibrary, SolidMaterial,
    Strength, SymTensor, VelocityGradient,
};
use std::f64::consts::FRAC_PI_2;

const T_ROOM: f64 = 293.15;

fn a2205() -> SolidMaterial {
    MaterialLibrary::builtin().get("a2205").unwrap().clone()
}

fn a2205_jc() -> JohnsonCook {
    *a2205().strength.johnson_cook().unwrap()
}

// ---------------------------------------------------------------------------------------------
// 1. Jaumann objectivity
// ---------------------------------------------------------------------------------------------

/// Full stress sigma = -p I + S.
fn full(p: f64, s: SymTensor) -> SymTensor {
    SymTensor::isotropic(-p) + s
}

#[test]
fn jaumann_rate_co_rotates_stress_under_rigid_rotation() {
    let m = a2205();
    let (g, k) = (m.shear_modulus(), m.bulk_modulus());
    // Prestressed point: all four deviator components nonzero plus a pressure.
    let s0 = SymTensor::new(200e6, -50e6, 80e6, 30e6).deviator();
    let p0 = 100e6;
    let sigma0 = full(p0, s0);
    let norm0 = sigma0.norm();
    let vm0 = s0.von_mises();

    // Counter-clockwise rigid rotation v = w (-z, r): l = [[0, -w], [w, 0]], d_tt = 0.
    let w = 1e5;
    let grad = VelocityGradient::new([[0.0, -w], [w, 0.0]], 0.0);
    assert_eq!(grad.divergence(), 0.0);
    // Quarter turn in N Heun steps. The deviator's in-plane part turns at 2w, so with
    // a = 2 w dt = pi/N Heun's per-step errors are a^3/6 in phase and a^4/8 in amplitude:
    // N = 400 gives 3.2e-5 (orientation, vs the 1e-3 bound) and 1.9e-7 (invariants, vs 1e-6);
    // N = 100 would already break the invariant bound (1.2e-5).
    let n = 400;
    let dt = FRAC_PI_2 / w / n as f64;
    let (mut s, mut p) = (s0, p0);
    let mut max_err: f64 = 0.0;
    let mut max_vm_err: f64 = 0.0;
    let mut s_eighth = s0;
    for i in 1..=n {
        s = heun_stress_step(s, &grad, g, dt);
        p -= dt * k * grad.divergence(); // linear volumetric law, dp/dt = -K div v
        let exact = sigma0.rotated_in_plane(w * dt * i as f64);
        max_err = max_err.max(full(p, s).max_abs_diff(&exact) / norm0);
        max_vm_err = max_vm_err.max((s.von_mises() / vm0 - 1.0).abs());
        if i == n / 2 {
            s_eighth = s;
        }
    }
    let sigma = full(p, s);
    let err = sigma.max_abs_diff(&sigma0.rotated_in_plane(FRAC_PI_2)) / norm0;
    let p_err = (sigma.pressure() / p0 - 1.0).abs();
    println!(
        "objectivity: quarter-turn error {err:.3e}, max over path {max_err:.3e}, \
         von Mises drift {max_vm_err:.3e}, pressure drift {p_err:.3e}"
    );
    assert!(max_err < 1e-3, "orientation error {max_err:.3e}");
    assert!(max_vm_err < 1e-6, "von Mises drift {max_vm_err:.3e}");
    assert!(p_err < 1e-6, "pressure drift {p_err:.3e}");
    // A quarter turn maps rr <-> zz and rz -> -rz; the hoop component does not rotate.
    assert!((sigma.rr - sigma0.zz).abs() / norm0 < 1e-3);
    assert!((sigma.rz + sigma0.rz).abs() / norm0 < 1e-3);
    assert!((sigma.tt - sigma0.tt).abs() / norm0 < 1e-6);
    // Sign convention: a second-order tensor turned by +90 deg and by -90 deg is the same
    // tensor (they differ by a half turn), so the sense of rotation is checked at the eighth
    // turn: the stress must co-rotate (+45 deg, counter-clockwise); the wrong spin sign
    // (S W - W S) would give the -45 deg tensor.
    let half = full(p0, s_eighth);
    let err_ccw = half.max_abs_diff(&sigma0.rotated_in_plane(0.5 * FRAC_PI_2)) / norm0;
    let err_cw = half.max_abs_diff(&sigma0.rotated_in_plane(-0.5 * FRAC_PI_2)) / norm0;
    println!("objectivity: eighth turn, error vs +45 deg {err_ccw:.3e}, vs -45 deg {err_cw:.3e}");
    assert!(err_ccw < 1e-3 && err_cw > 0.1, "{err_ccw:.3e} {err_cw:.3e}");
}

// ---------------------------------------------------------------------------------------------
// 2. Single-point J2 driver in uniaxial stress
// ---------------------------------------------------------------------------------------------

/// State of the material point.
#[derive(Clone, Copy)]
struct Point {
    s: SymTensor,
    p: f64,
    eps_p: f64,
}

/// One step with axial rate `rate` and lateral rate `x` (d_rr = d_tt = x); returns the new
/// state, sigma_rr and the return-map iterations.
fn step(pt: Point, m: &SolidMaterial, rate: f64, x: f64, dt: f64) -> (Point, SymTensor, u32) {
    let (g, k) = (m.shear_modulus(), m.bulk_modulus());
    let grad = VelocityGradient::new([[x, 0.0], [0.0, rate]], x);
    let s_trial = heun_stress_step(pt.s, &grad, g, dt);
    let p = pt.p - k * grad.divergence() * dt; // p = -K tr(eps)
    let r = m.strength.return_map(s_trial, pt.eps_p, dt, g, T_ROOM);
    let new = Point {
        s: r.s,
        p,
        eps_p: pt.eps_p + r.d_eps_p,
    };
    (new, full(p, r.s), r.iterations)
}

/// Analytic uniaxial J2 curve: sigma(eps) with eps = sigma/E for sigma <= A and
/// eps = sigma/E + ((sigma - A)/B)^(1/n) above (rate-independent Johnson–Cook); bisection.
fn analytic_stress(eps: f64, e: f64, jc: &JohnsonCook) -> f64 {
    if e * eps <= jc.a {
        return e * eps;
    }
    let strain = |s: f64| s / e + ((s - jc.a) / jc.b).powf(1.0 / jc.n);
    let (mut lo, mut hi) = (jc.a, jc.a + jc.b * eps.powf(jc.n));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if strain(mid) < eps {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn uniaxial_stress_driver_follows_analytic_johnson_cook_curve() {
    let mut m = a2205();
    let jc = JohnsonCook {
        c: 0.0,
        ..a2205_jc()
    };
    m.strength = Strength::JohnsonCook(jc);
    let e = m.young;
    let rate = 1e3; // axial strain rate, 1/s
    let eps_end = 0.05;
    let n_steps = 2000; // d eps = 2.5e-5 per step, about 100 steps before yield (A/E = 2.4e-3)
    let dt = eps_end / rate / n_steps as f64;
    // Lateral-rate residual tolerance: 1e-9 A (0.45 Pa), far below the stress errors checked.
    let tol = 1e-9 * jc.a;

    let mut pt = Point {
        s: SymTensor::default(),
        p: 0.0,
        eps_p: 0.0,
    };
    let mut x_prev = -m.poisson * rate;
    let mut max_rel_err: f64 = 0.0;
    let (mut max_secant, mut max_return) = (0u32, 0u32);
    for i in 1..=n_steps {
        // Secant iteration on the lateral rate x so that sigma_rr (= sigma_tt) = 0.
        let (mut x0, mut x1) = (
            x_prev,
            if x_prev == -0.5 * rate {
                -0.4 * rate
            } else {
                -0.5 * rate
            },
        );
        let (_, s0, _) = step(pt, &m, rate, x0, dt);
        let mut f0 = s0.rr;
        let mut done = None;
        for it in 1..=50u32 {
            let (new, sig, iters) = step(pt, &m, rate, x1, dt);
            if sig.rr.abs() <= tol {
                done = Some((new, sig, iters, it));
                break;
            }
            let x2 = x1 - sig.rr * (x1 - x0) / (sig.rr - f0);
            (x0, f0, x1) = (x1, sig.rr, x2);
        }
        let Some((new, sig, iters, it)) = done else {
            panic!("step {i}: lateral rate did not converge");
        };
        max_secant = max_secant.max(it);
        max_return = max_return.max(iters);
        x_prev = x1;
        pt = new;
        assert!(
            sig.tt.abs() <= 10.0 * tol,
            "step {i}: sigma_tt = {}",
            sig.tt
        );
        assert_eq!(sig.rz, 0.0);
        let eps = rate * dt * i as f64;
        let exact = analytic_stress(eps, e, &jc);
        max_rel_err = max_rel_err.max((sig.zz / exact - 1.0).abs());
    }
    let sig_end = analytic_stress(eps_end, e, &jc);
    // Plastic strain = total - elastic for uniaxial stress (eq. plastic strain = axial plastic).
    let eps_p_exact = eps_end - sig_end / e;
    println!(
        "J2 driver: max |sigma_zz/analytic - 1| = {max_rel_err:.3e} up to eps = {eps_end}, \
         sigma_end = {:.2} MPa, eps_p {:.6e} vs {:.6e}, max secant its {max_secant}, \
         max return its {max_return}",
        sig_end / 1e6,
        pt.eps_p,
        eps_p_exact
    );
    // Acceptance bound of the brief: 0.5 %. Along this fixed-direction (proportional) path the
    // radial return is exact and the spin-free Heun step integrates the constant rate exactly,
    // so the measured error is at round-off/solver level; the bound catches a wrong J2 (e.g. the
    // hoop term left out: sigma_eq off by ~10 %), a wrong hardening law or a wrong return factor.
    assert!(max_rel_err < 5e-3, "max relative error {max_rel_err:.3e}");
    assert!((pt.eps_p / eps_p_exact - 1.0).abs() < 5e-3);
}

// ---------------------------------------------------------------------------------------------
// 3. Radial return at eps_p = 0 (infinite hardening slope for n < 1)
// ---------------------------------------------------------------------------------------------

/// Deviator in a fixed mixed direction (all four components) with von Mises stress `vm`.
fn trial(vm: f64) -> SymTensor {
    let dir = SymTensor::new(0.8, -0.2, 0.5, -0.4).deviator();
    dir.scale(vm / dir.von_mises())
}

#[test]
fn radial_return_from_virgin_state_converges_onto_the_yield_surface() {
    let g = a2205().shear_modulus();
    let base = a2205_jc();
    assert_eq!(base.n, 0.4);
    let cases = [
        ("C = 0", JohnsonCook { c: 0.0, ..base }, 1e-8),
        ("C = 0.015, dt = 1e-9", base, 1e-9),
        ("C = 0.1, dt = 1e-10", JohnsonCook { c: 0.1, ..base }, 1e-10),
    ];
    let mut max_it = 0;
    for (label, jc, dt) in cases {
        let mut its = Vec::new();
        for f in [1.0 + 1e-9, 1.0001, 1.01, 1.1, 1.5, 2.0, 5.0, 10.0] {
            let st = trial(f * jc.a);
            let r = radial_return(st, 0.0, dt, g, &jc, T_ROOM);
            let d = r.d_eps_p;
            assert!(d > 0.0, "{label}, {f}: d = {d}");
            let sy = jc.flow_stress(d, d / dt, T_ROOM);
            // On the yield surface: the solver stops at |g| <= 1e-12 sigma_eq*, i.e. at most
            // 1e-11 relative to sigma_y here (sigma_eq* <= 10 A); 1e-10 leaves rounding room.
            let on_surface = (r.s.von_mises() - sy).abs() / sy;
            assert!(on_surface < 1e-10, "{label}, {f}: {on_surface:.3e}");
            // Consistency g(d) = sigma_eq* - 3 G d - sigma_y(d, d/dt) = 0, evaluated here.
            let g_d = st.von_mises() - 3.0 * g * d - sy;
            assert!(g_d.abs() / sy < 1e-10, "{label}, {f}: g(d) = {g_d:.3e}");
            // Radial: same direction as the trial, hoop component scaled with the rest.
            let k = r.s.von_mises() / st.von_mises();
            assert!(r.s.max_abs_diff(&st.scale(k)) <= 1e-12 * st.norm());
            // Log-space Newton from an upper bound of the root converges monotonically; measured
            // <= 7. A plain Newton/bisection mix from d0 = g(0)/(3G) needed up to 43 here, so
            // this bound catches a fallback to bisection-dominated iteration.
            assert!(
                r.iterations <= 12,
                "{label}, {f}: {} iterations",
                r.iterations
            );
            its.push(r.iterations);
            max_it = max_it.max(r.iterations);
        }
        println!("radial return from eps_p = 0, {label}: iterations {its:?}");
    }
    println!("radial return: max iterations {max_it}");
}

#[test]
fn elastic_trial_is_returned_unchanged() {
    let m = a2205();
    let jc = a2205_jc();
    for (eps_p, f) in [(0.0, 0.999), (0.01, 0.999), (0.0, 0.0)] {
        let sy = jc.flow_stress(eps_p, 0.0, T_ROOM);
        let st = trial(f * sy.max(1.0));
        let r = m
            .strength
            .return_map(st, eps_p, 1e-9, m.shear_modulus(), T_ROOM);
        assert_eq!(r.s, st);
        assert_eq!(r.d_eps_p, 0.0);
        assert_eq!(r.iterations, 0);
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Library
// ---------------------------------------------------------------------------------------------

#[test]
fn builtin_library_is_valid_and_complete() {
    let lib = MaterialLibrary::builtin();
    assert_eq!(
        lib.names(),
        [
            "a2205",
            "aluminium",
            "armco_iron",
            "copper",
            "pmma",
            "steel",
            "steel_4340"
        ]
    );
    for m in lib.iter() {
        m.validate().unwrap();
        assert!(
            ["seed", "standard", "estimate"]
                .iter()
                .any(|w| m.status.contains(w)),
            "{}: status {}",
            m.name,
            m.status
        );
    }
    for name in ["a2205", "copper", "armco_iron", "steel_4340"] {
        assert!(matches!(
            lib.get(name).unwrap().strength,
            Strength::JohnsonCook(_)
        ));
    }
    for name in ["steel", "aluminium", "pmma"] {
        assert_eq!(lib.get(name).unwrap().strength, Strength::Elastic);
    }
    let a = lib.get("a2205").unwrap();
    assert_eq!(a.fracture_strain, Some(0.03));
    assert_eq!(a.jc_damage, Some([0.00086, 0.0591, -2.12, 0.002, 0.61]));
    let jc = a.strength.johnson_cook().unwrap();
    assert_eq!((jc.a, jc.b, jc.n, jc.c), (450e6, 1000e6, 0.40, 0.015));
    assert_eq!(
        (jc.eps_dot0, jc.m, jc.t_melt, jc.thermal),
        (1.0, 1.0, 1723.0, false)
    );
    let c4340 = lib.get("steel_4340").unwrap();
    assert_eq!(
        (c4340.density, c4340.young, c4340.poisson),
        (7830.0, 200e9, 0.29)
    );
}

#[test]
fn a2205_derived_elastic_values() {
    let a = a2205();
    // materials.md: K = 155 GPa, G = 71.5 GPa (186/2.6 = 71.54), Z = 4.42e7 Pa s/m.
    assert!(
        (a.bulk_modulus() - 155e9).abs() < 1e6,
        "{}",
        a.bulk_modulus()
    );
    assert!(
        (a.shear_modulus() - 71.5e9).abs() < 0.05e9,
        "{}",
        a.shear_modulus()
    );
    // c_L = sqrt(E (1-nu)/((1+nu)(1-2nu)) / rho0) = sqrt(186e9 * 0.7/0.52 / 7805) = 5663.9 m/s.
    // materials.md lists 5666 m/s, which is this formula with rho0 = 7800 (generic steel), not
    // 7805; the code follows the formula and the listed density.
    let cl = a.longitudinal_speed();
    assert!((cl - 5663.9).abs() < 1.0, "c_L = {cl}");
    assert!(
        (a.impedance() / 4.42e7 - 1.0).abs() < 2e-3,
        "Z = {}",
        a.impedance()
    );
    // Linear volumetric law p = K (rho/rho0 - 1).
    assert!((a.pressure(a.density * 1.001) / (155e9 * 1e-3) - 1.0).abs() < 1e-9);
}

#[test]
fn unknown_material_names_the_available_ones() {
    let e = MaterialLibrary::builtin().get("foo").unwrap_err();
    assert!(matches!(e, MaterialError::Unknown { .. }));
    assert_eq!(
        e.to_string(),
        "unknown material `foo` (available: a2205, aluminium, armco_iron, copper, pmma, steel, \
         steel_4340)"
    );
}

const USER: &str = r#"
[material.mysteel]
status = "estimate (test)"
density = 7900.0
young = 190.0e9
poisson = 0.3

[material.mysteel.johnson_cook]
a = 300.0e6
b = 500.0e6
n = 0.5
c = 0.01
m = 1.0
t_melt = 1700.0
"#;

fn user_error(text: &str) -> String {
    let e = MaterialLibrary::from_toml_str(text, "user.toml")
        .unwrap_err()
        .to_string();
    assert_eq!(e.lines().count(), 1, "not one line: {e}");
    e
}

#[test]
fn bad_johnson_cook_values_are_rejected_naming_key_and_value() {
    assert!(MaterialLibrary::from_toml_str(USER, "user.toml").is_ok());
    let e = user_error(&USER.replace("a = 300.0e6", "a = -1.0e6"));
    assert_eq!(
        e,
        "user.toml: material `mysteel`: johnson_cook.a = -1000000 must be finite and >= 0"
    );
    let e = user_error(&USER.replace("n = 0.5", "n = 0.0"));
    assert_eq!(
        e,
        "user.toml: material `mysteel`: johnson_cook.n = 0 must be > 0"
    );
    let e = user_error(&USER.replace("n = 0.5", "n = -1.0"));
    assert!(e.contains("johnson_cook.n = -1 must be > 0"), "{e}");
    let e = user_error(&USER.replace("poisson = 0.3", "poisson = 0.5"));
    assert!(e.contains("material `mysteel`: poisson = 0.5"), "{e}");
}

#[test]
fn unknown_keys_in_a_user_file_are_rejected() {
    let e = user_error(&USER.replace("density = 7900.0", "densty = 7900.0"));
    assert!(e.starts_with("user.toml: ") && e.contains("densty"), "{e}");
    let e = user_error(&USER.replace("t_melt = 1700.0", "t_melt = 1700.0\nq = 1.0"));
    assert!(e.contains("`q`") || e.contains("q = 1.0"), "{e}");
    let e = user_error(&format!("{USER}\n[solids]\nx = 1\n"));
    assert!(e.contains("solids"), "{e}");
}

#[test]
fn user_file_adds_and_overrides_by_name() {
    let dir = std::env::temp_dir().join(format!("cavisph-mat-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("user.toml");
    let text = format!(
        "{USER}\n[material.a2205]\nstatus = \"estimate (override)\"\ndensity = 7805.0\n\
         young = 195.0e9\npoisson = 0.3\n"
    );
    std::fs::write(&path, text).unwrap();
    let user = MaterialLibrary::from_file(&path).unwrap();
    let lib = MaterialLibrary::builtin().merged(user);
    assert_eq!(lib.len(), 8);
    let a = lib.get("a2205").unwrap();
    assert_eq!(a.young, 195e9);
    assert_eq!(a.strength, Strength::Elastic); // replaced whole, not merged key by key
    assert_eq!(lib.get("mysteel").unwrap().density, 7900.0);
    assert_eq!(lib.get("copper").unwrap().density, 8960.0);
    let missing = MaterialLibrary::from_file(dir.join("nope.toml")).unwrap_err();
    assert!(matches!(missing, MaterialError::Io { .. }));
    assert!(missing.to_string().contains("nope.toml"));
    let _ = std::fs::remove_dir_all(&dir);
}
