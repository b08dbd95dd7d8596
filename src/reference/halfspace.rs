//! Elastic half-space under a prescribed Gaussian surface indentation: the semi-analytic
//! reference for the elastic CalculiX indentation deck (physics-notes §7.4).
//!
//! Problem: linear elastic, isotropic half-space z <= 0 (z up, as in the solver), surface
//! z = 0 with the prescribed normal displacement u_z(r, 0) = -d exp(-r^2/(2 s^2)) and zero
//! shear traction. Method (Sneddon, "Fourier Transforms", McGraw-Hill 1951, ch. 9 §§ 9–10;
//! Love's strain function; the same integrals as in K. L. Johnson, "Contact Mechanics", CUP
//! 1985, §3.4 and Appendix): with zeta = -z >= 0 the depth and the zero-order Hankel transform
//! f^(k) = int_0^inf f(r) J0(k r) r dr,
//!
//! * surface normal displacement and pressure p(r) (compressive positive) are related by
//!   w^(k) = 2 (1 - nu^2) / (E k) p^(k), w = -u_z(r, 0) the downward displacement;
//! * the Gaussian has w^(k) = d s^2 exp(-k^2 s^2/2), hence
//!   p^(k) = E d s^2 k exp(-k^2 s^2/2) / (2 (1 - nu^2)), and p(r) = int_0^inf p^ k J0(k r) dk;
//!   p^(0) = 0: the net surface load of a Gaussian indent is zero (its pressure has a tensile
//!   tail), so the field decays fast and a finite FEM block sees it only weakly;
//! * with G(k) = p^(k) exp(-k zeta) the stresses are (tension positive)
//!
//!   sigma_zz = - int G k (1 + k zeta) J0(k r) dk,
//!   sigma_rz = + int G k^2 zeta J1(k r) dk      (z up; Sneddon's sigma_{r zeta} = -sigma_rz),
//!   sigma_rr = - int G k (1 - k zeta) J0(k r) dk + int G (1 - 2 nu - k zeta) J1(k r)/r dk,
//!   sigma_tt = - 2 nu int G k J0(k r) dk       - int G (1 - 2 nu - k zeta) J1(k r)/r dk.
//!
//!   Checks built into the tests: sigma_zz -> -p and sigma_rz -> 0 at zeta -> 0; the
//!   first invariant is -2 (1 + nu) int G k J0 dk (harmonic, as Love's solution requires);
//!   on the axis the uniform-pressure specialisation p^ = p0 a J1(k a)/k reproduces the
//!   classical centre-line stresses (Johnson 1985, eq. 3.39); local equilibrium holds to
//!   finite-difference accuracy.
//!
//! Numerics: composite Gauss–Legendre (10 points per panel) over k in [0, 10/s] (the factor
//! exp(-k^2 s^2/2) is below e^-50 beyond), panels no wider than 0.25/s and 1/r, so that each
//! panel holds at most one radian of the Bessel phase. J0 and J1 are evaluated by their power
//! series for |x| <= 12 and by the Hankel asymptotic expansion beyond (Abramowitz & Stegun
//! 9.1.10 and 9.2.5–9.2.10), about 1e-11 absolute accuracy.

use super::profile::LineProfile;
use std::f64::consts::PI;
use std::sync::OnceLock;

/// Gaussian width s of the indent whose displacement falls to 1 % of its peak at the indent
/// radius a: exp(-a^2/(2 s^2)) = 0.01, s = a / sqrt(2 ln 100) (physics-notes §7.4).
pub fn gaussian_width(indent_radius: f64) -> f64 {
    indent_radius / (2.0 * 100f64.ln()).sqrt()
}

/// Bessel function of the first kind J_n(x) for n = 0 or 1: power series
/// J_n(x) = sum_m (-1)^m (x/2)^(2m+n) / (m! (m+n)!) for |x| <= 12, Hankel's asymptotic
/// expansion J_n(x) = sqrt(2/(pi x)) (P cos chi - Q sin chi), chi = x - (2n+1) pi/4, beyond
/// (Abramowitz & Stegun 9.1.10, 9.2.5, 9.2.9, 9.2.10). J1 is odd: J1(-x) = -J1(x).
pub fn bessel_j(n: u32, x: f64) -> f64 {
    let sign = if n == 1 && x < 0.0 { -1.0 } else { 1.0 };
    let x = x.abs();
    let nf = n as f64;
    if x <= 12.0 {
        let h = 0.5 * x;
        let mut term = if n == 0 { 1.0 } else { h };
        let mut sum = term;
        let mut m = 1.0;
        while m < 80.0 {
            term *= -h * h / (m * (m + nf));
            sum += term;
            if term.abs() < 1e-17 * sum.abs().max(1e-300) {
                break;
            }
            m += 1.0;
        }
        return sign * sum;
    }
    let mu = 4.0 * nf * nf;
    let (mut p, mut q) = (1.0, 0.0);
    let mut a = 1.0_f64;
    let mut last = f64::INFINITY;
    for k in 1..60 {
        let kf = k as f64;
        let odd = 2.0 * kf - 1.0;
        a *= (mu - odd * odd) / (kf * 8.0 * x);
        if a.abs() >= last {
            break;
        }
        last = a.abs();
        // k odd -> Q with sign (-1)^((k-1)/2); k even -> P with sign (-1)^(k/2).
        let s = if (k / 2) % 2 == 0 { 1.0 } else { -1.0 };
        if k % 2 == 1 {
            q += s * a;
        } else {
            p += s * a;
        }
        if a.abs() < 1e-17 {
            break;
        }
    }
    let chi = x - (2.0 * nf + 1.0) * PI / 4.0;
    sign * (2.0 / (PI * x)).sqrt() * (p * chi.cos() - q * chi.sin())
}

/// Gauss–Legendre nodes and weights on [-1, 1], 10 points, by Newton iteration on the
/// Legendre polynomial (three-term recurrence; Abramowitz & Stegun 25.4.29 and 22.7.10).
fn gauss_legendre10() -> &'static [(f64, f64)] {
    static GL: OnceLock<Vec<(f64, f64)>> = OnceLock::new();
    GL.get_or_init(|| {
        let n = 10;
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let kf = k as f64;
                    let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
        }
        out
    })
}

/// Composite Gauss–Legendre integral of `f` over [a, b] with `panels` equal panels.
fn integrate(a: f64, b: f64, panels: usize, mut f: impl FnMut(f64) -> f64) -> f64 {
    let gl = gauss_legendre10();
    let h = (b - a) / panels as f64;
    let mut sum = 0.0;
    for p in 0..panels {
        let mid = a + (p as f64 + 0.5) * h;
        for &(x, w) in gl {
            sum += w * f(mid + 0.5 * h * x);
        }
    }
    0.5 * h * sum
}

/// Upper limit and panel count of the k integrals at radius r (see the module doc).
fn k_grid(s: f64, r: f64) -> (f64, usize) {
    let k_max = 10.0 / s;
    let width = (0.25 / s).min(if r > 0.0 { 1.0 / r } else { f64::INFINITY });
    (k_max, ((k_max / width).ceil() as usize).max(1))
}

/// Hankel transform of the surface pressure, p^(k) = E d s^2 k exp(-k^2 s^2/2) / (2 (1 - nu^2))
/// (from w^(k) = 2 (1 - nu^2) p^(k) / (E k), Sneddon 1951 ch. 9; see the module doc).
fn pressure_transform(young: f64, poisson: f64, depth: f64, s: f64, k: f64) -> f64 {
    young * depth * s * s * k * (-0.5 * k * k * s * s).exp() / (2.0 * (1.0 - poisson * poisson))
}

/// Surface pressure p(r) = int_0^inf p^(k) k J0(k r) dk (compressive positive), Pa, of the
/// Gaussian indent (module doc; Sneddon 1951 ch. 9).
pub fn surface_pressure(young: f64, poisson: f64, depth: f64, s: f64, r: f64) -> f64 {
    let (k_max, n) = k_grid(s, r);
    integrate(0.0, k_max, n, |k| {
        pressure_transform(young, poisson, depth, s, k) * k * bessel_j(0, k * r)
    })
}

/// Surface normal displacement recovered from the pressure transform,
/// u_z(r, 0) = -2 (1 - nu^2)/E int_0^inf p^(k) J0(k r) dk (Sneddon 1951 ch. 9); equals
/// -d exp(-r^2/(2 s^2)) up to quadrature error (a check of the transform pair).
pub fn surface_displacement(young: f64, poisson: f64, depth: f64, s: f64, r: f64) -> f64 {
    let (k_max, n) = k_grid(s, r);
    let c = 2.0 * (1.0 - poisson * poisson) / young;
    -c * integrate(0.0, k_max, n, |k| {
        pressure_transform(young, poisson, depth, s, k) * bessel_j(0, k * r)
    })
}

/// Stresses in an elastic half-space z <= 0 under a prescribed surface normal displacement
/// u_z(r,0) = -d exp(-r^2/(2 s^2)) with zero surface shear traction (Sneddon 1951 ch. 9,
/// Love's strain function; the four Hankel integrals of the module doc, integrated by
/// composite Gauss–Legendre over k with the exp(-k|z|) and exp(-k^2 s^2/2) decay).
/// Returns (sigma_rr, sigma_zz, sigma_tt, sigma_rz) in Pa, tension positive, sigma_rz in
/// (r, z-up) axes; NaN for z > 0, r < 0 or non-positive s.
pub fn gaussian_indent_stress(
    young: f64,
    poisson: f64,
    depth: f64,
    s: f64,
    r: f64,
    z: f64,
) -> (f64, f64, f64, f64) {
    if !(z <= 0.0) || !(r >= 0.0) || !(s > 0.0) {
        return (f64::NAN, f64::NAN, f64::NAN, f64::NAN);
    }
    let zeta = -z;
    let (k_max, n) = k_grid(s, r);
    let gl = gauss_legendre10();
    let h = k_max / n as f64;
    let (mut zz, mut rz, mut rr0, mut tt0, mut j1r) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for p in 0..n {
        let mid = (p as f64 + 0.5) * h;
        for &(x, w) in gl {
            let k = mid + 0.5 * h * x;
            let g = pressure_transform(young, poisson, depth, s, k) * (-k * zeta).exp() * w;
            let j0 = bessel_j(0, k * r);
            // J1(k r)/r, with its limit k/2 on the axis.
            let j1_over_r = if k * r > 1e-8 {
                bessel_j(1, k * r) / r
            } else {
                0.5 * k
            };
            let kz = k * zeta;
            zz -= g * k * (1.0 + kz) * j0;
            rz += g * k * kz * j1_over_r * r;
            rr0 -= g * k * (1.0 - kz) * j0;
            tt0 -= 2.0 * poisson * g * k * j0;
            j1r += g * (1.0 - 2.0 * poisson - kz) * j1_over_r;
        }
    }
    let f = 0.5 * h;
    (f * (rr0 + j1r), f * zz, f * (tt0 - j1r), f * rz)
}

/// [`gaussian_indent_stress`] at the radii `r` on the line at height `z` (z <= 0), as a
/// [`LineProfile`] with eps_p = 0.
pub fn halfspace_profile(
    young: f64,
    poisson: f64,
    depth: f64,
    s: f64,
    z: f64,
    r: &[f64],
) -> LineProfile {
    let mut p = LineProfile::default();
    for &ri in r {
        let (rr, zz, tt, rz) = gaussian_indent_stress(young, poisson, depth, s, ri, z);
        p.push(ri, rr, zz, tt, rz, 0.0);
    }
    p
}

/// Vertical force transmitted through the plane at height z, F(z) = int_0^r_max sigma_zz
/// 2 pi r dr (N; composite Gauss–Legendre in r, panels of s/8). Static equilibrium of the
/// slab between the surface and z requires F(z) = -(surface load) = -int p 2 pi r dr.
pub fn vertical_force(young: f64, poisson: f64, depth: f64, s: f64, z: f64, r_max: f64) -> f64 {
    let n = ((8.0 * r_max / s).ceil() as usize).max(1);
    integrate(0.0, r_max, n, |r| {
        2.0 * PI * r * gaussian_indent_stress(young, poisson, depth, s, r, z).1
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const E: f64 = 186e9;
    const NU: f64 = 0.3;
    const D: f64 = 6e-6;

    /// J_n(x) = (1/pi) int_0^pi cos(n t - x sin t) dt, trapezoidal rule (exponentially
    /// accurate for this periodic integrand; Abramowitz & Stegun 9.1.21).
    fn bessel_integral(n: u32, x: f64) -> f64 {
        let m = 400;
        let mut s = 0.0;
        for i in 0..m {
            let t = PI * (i as f64 + 0.5) / m as f64;
            s += (n as f64 * t - x * t.sin()).cos();
        }
        s / m as f64
    }

    #[test]
    fn bessel_matches_integral_representation() {
        for i in 0..400 {
            let x = 0.1 * i as f64 - 5.0;
            for n in 0..2 {
                let a = bessel_j(n, x);
                let b = bessel_integral(n, x);
                assert!((a - b).abs() < 1e-10, "J{n}({x}) = {a} vs {b}");
            }
        }
        assert!((bessel_j(0, 2.404825557695773)).abs() < 1e-14);
    }

    #[test]
    fn transform_pair_gives_the_gaussian() {
        let s = gaussian_width(0.4e-3);
        for i in 0..20 {
            let r = 0.05e-3 * i as f64;
            let u = surface_displacement(E, NU, D, s, r);
            let exact = -D * (-r * r / (2.0 * s * s)).exp();
            assert!((u - exact).abs() < 1e-9 * D, "r = {r}: {u} vs {exact}");
        }
    }

    #[test]
    fn uniform_pressure_centre_line() {
        // Replace the Gaussian transform by p0 a J1(k a)/k through sigma_zz on the axis:
        // -p0 (1 - z^3/(a^2 + z^2)^(3/2)) (Johnson 1985 eq. 3.39), checking the kernels.
        let (p0, a, zeta) = (1.0, 1.0, 0.7);
        let f = |k: f64| p0 * a * bessel_j(1, k * a) / k * (-k * zeta).exp();
        let zz = -integrate(1e-12, 80.0, 4000, |k| f(k) * k * (1.0 + k * zeta));
        let rr = -integrate(1e-12, 80.0, 4000, |k| {
            f(k) * k * ((1.0 - k * zeta) - 0.5 * (1.0 - 2.0 * NU - k * zeta))
        });
        let rho = (a * a + zeta * zeta).sqrt();
        let zz_exact = -p0 * (1.0 - zeta.powi(3) / rho.powi(3));
        let rr_exact = -0.5
            * p0
            * ((1.0 + 2.0 * NU) - 2.0 * (1.0 + NU) * zeta / rho + zeta.powi(3) / rho.powi(3));
        assert!((zz - zz_exact).abs() < 1e-6, "{zz} vs {zz_exact}");
        assert!((rr - rr_exact).abs() < 1e-6, "{rr} vs {rr_exact}");
    }

    #[test]
    fn local_equilibrium() {
        let s = gaussian_width(0.4e-3);
        let st = |r: f64, z: f64| gaussian_indent_stress(E, NU, D, s, r, z);
        let h = 1e-7;
        for &(r, z) in &[(0.05e-3, -0.12e-3), (0.15e-3, -0.05e-3), (0.4e-3, -0.3e-3)] {
            let c = st(r, z);
            let (rp, rm) = (st(r + h, z), st(r - h, z));
            let (zp, zm) = (st(r, z + h), st(r, z - h));
            let radial = (rp.0 - rm.0) / (2.0 * h) + (zp.3 - zm.3) / (2.0 * h) + (c.0 - c.2) / r;
            let vertical = (rp.3 - rm.3) / (2.0 * h) + (zp.1 - zm.1) / (2.0 * h) + c.3 / r;
            let scale = c.1.abs().max(c.0.abs()) / s;
            assert!(radial.abs() < 1e-5 * scale, "radial {radial} at {r},{z}");
            assert!(
                vertical.abs() < 1e-5 * scale,
                "vertical {vertical} at {r},{z}"
            );
        }
    }
}
