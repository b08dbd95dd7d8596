//! Spherical empty-bubble collapse ODEs: Rayleigh–Plesset, Keller–Miksis and Gilmore.
//!
//! Setting (physics-notes §7.1): an empty (vacuum, p_B = 0) bubble of radius R0 in a liquid at
//! rest, no viscosity, no surface tension; the far-field pressure is stepped from 0 to dp at
//! t = 0 and held. All three models are integrated in the dimensionless variables
//! x = R/R0, w = R'/sqrt(dp/rho0), tau = t / (R0 sqrt(rho0/dp)) with the adaptive
//! Dormand–Prince integrator of [`super::ode`], and the results are scaled back to SI.

use super::ode::{dopri5, DpOptions, DpStatus};
use crate::physics::eos::Tait;

/// Bubble-dynamics model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BubbleModel {
    /// Rayleigh–Plesset, incompressible: R R'' + 3/2 R'^2 = -dp/rho0
    /// (Plesset & Prosperetti, Annu. Rev. Fluid Mech. 9 (1977) 145, eq. 1.1 with p_B = 0).
    RayleighPlesset,
    /// Keller–Miksis with sound speed `c`:
    /// (1 - R'/c) R R'' + 3/2 (1 - R'/(3c)) R'^2 = -(1 + R'/c) dp/rho0
    /// (Keller & Miksis, J. Acoust. Soc. Am. 68 (1980) 628; the (R/(rho c)) d(p_B - p_inf)/dt
    /// term vanishes for constant pressures after the step and R'(0) = 0 is used).
    KellerMiksis { c: f64 },
    /// Gilmore with the Tait enthalpy (Gilmore 1952, Caltech Hydrodyn. Lab. Rep. 26-4; Knapp,
    /// Daily & Hammitt, "Cavitation", 1970):
    /// (1 - U/C) R U' + 3/2 (1 - U/(3C)) U^2 = (1 + U/C) H + (1 - U/C)(R/C) dH/dt,
    /// H = h(p_wall) - h(p_inf) = -enthalpy(dp) (p_wall = 0, vacuum), C = c(p_wall) = c0
    /// for this Tait form, dH/dt = 0 (constant wall and far-field pressures).
    Gilmore,
}

/// Radius history of a bubble ODE, SI units.
#[derive(Clone, Debug, Default)]
pub struct BubbleHistory {
    /// Time, s.
    pub t: Vec<f64>,
    /// Bubble radius R, m.
    pub r: Vec<f64>,
    /// Wall velocity R', m/s.
    pub v: Vec<f64>,
}

/// Gilmore driving enthalpy H = h(p_wall) - h(p_inf) = int_{p_inf}^{p_wall} dp/rho for the Tait
/// liquid with p_wall = 0 and p_inf = dp: H = -enthalpy(dp), J/kg (Knapp, Daily & Hammitt 1970,
/// Gilmore model). For c0 = 1500, gamma = 7, dp = 60 MPa: H = -0.98753 dp/rho0.
pub fn gilmore_enthalpy(tait: &Tait, dp: f64) -> f64 {
    tait.enthalpy(0.0) - tait.enthalpy(dp)
}

/// Right-hand side in dimensionless variables y = [x, w], d/dtau:
/// x' = w and w' from the model equation solved for R'' (see [`BubbleModel`]), with the Mach
/// scale m = sqrt(dp/rho0)/c and the dimensionless enthalpy eta = H/(dp/rho0).
fn rhs(model: BubbleModel, tait: &Tait, dp: f64, y: &[f64; 2]) -> [f64; 2] {
    let (x, w) = (y[0], y[1]);
    let us = (dp / tait.rho0).sqrt();
    let a = match model {
        BubbleModel::RayleighPlesset => (-1.0 - 1.5 * w * w) / x,
        BubbleModel::KellerMiksis { c } => {
            let m = us / c;
            (-(1.0 + m * w) - 1.5 * (1.0 - m * w / 3.0) * w * w) / ((1.0 - m * w) * x)
        }
        BubbleModel::Gilmore => {
            let m = us / tait.sound_speed_at_pressure(0.0);
            let eta = gilmore_enthalpy(tait, dp) / (us * us);
            ((1.0 + m * w) * eta - 1.5 * (1.0 - m * w / 3.0) * w * w) / ((1.0 - m * w) * x)
        }
    };
    [w, a]
}

/// Integrate `model` from R = r0, R' = 0 at t = 0 until R = stop_fraction * r0 (located to
/// ~1e-13 relative in time) or, if that never happens, until 20 Rayleigh times.
/// Tolerances rtol = 1e-11, atol = 1e-13 on the dimensionless state.
pub fn integrate_bubble(
    model: BubbleModel,
    tait: &Tait,
    r0: f64,
    dp: f64,
    stop_fraction: f64,
) -> BubbleHistory {
    let us = (dp / tait.rho0).sqrt();
    let ts = r0 / us;
    let opts = DpOptions {
        rtol: 1e-11,
        atol: 1e-13,
        h_max: 0.01,
        ..DpOptions::default()
    };
    let sol = dopri5(
        |_, y| rhs(model, tait, dp, y),
        0.0,
        [1.0, 0.0],
        20.0,
        &opts,
        |_, y| y[0] - stop_fraction,
    );
    debug_assert!(
        matches!(sol.status, DpStatus::Event | DpStatus::Finished),
        "{:?}",
        sol.status
    );
    BubbleHistory {
        t: sol.t.iter().map(|&t| t * ts).collect(),
        r: sol.y.iter().map(|y| y[0] * r0).collect(),
        v: sol.y.iter().map(|y| y[1] * us).collect(),
    }
}

/// First time the history crosses radius `r` (m), from the cubic Hermite interpolant on
/// (t, R, R') of the bracketing samples (4th-order accurate), solved by bisection.
/// Returns None if R never reaches `r`.
pub fn time_to_radius(hist: &BubbleHistory, r: f64) -> Option<f64> {
    if hist.r.first().is_some_and(|&r0| r0 <= r) {
        return hist.t.first().copied();
    }
    let i = hist.r.iter().position(|&ri| ri <= r)?;
    let (t0, t1) = (hist.t[i - 1], hist.t[i]);
    let (r0, r1) = (hist.r[i - 1], hist.r[i]);
    let h = t1 - t0;
    let (d0, d1) = (hist.v[i - 1] * h, hist.v[i] * h);
    // Hermite basis on s in [0, 1].
    let herm = |s: f64| {
        let (s2, s3) = (s * s, s * s * s);
        (2.0 * s3 - 3.0 * s2 + 1.0) * r0
            + (s3 - 2.0 * s2 + s) * d0
            + (-2.0 * s3 + 3.0 * s2) * r1
            + (s3 - s2) * d1
    };
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if herm(mid) > r {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(t0 + 0.5 * (lo + hi) * h)
}

/// Lanczos approximation of the Gamma function (g = 7, 9 coefficients; Lanczos, SIAM J.
/// Numer. Anal. B 1 (1964) 86; coefficients as in Numerical Recipes / Godfrey), relative
/// accuracy ~1e-15 for x > 0.
fn gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const P: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return std::f64::consts::PI / ((std::f64::consts::PI * x).sin() * gamma(1.0 - x));
    }
    let x = x - 1.0;
    let mut a = P[0];
    let t = x + G + 0.5;
    for (i, &p) in P.iter().enumerate().skip(1) {
        a += p / (x + i as f64);
    }
    (2.0 * std::f64::consts::PI).sqrt() * t.powf(x + 0.5) * (-t).exp() * a
}

/// Rayleigh collapse-time coefficient: t_c = factor R0 sqrt(rho/dp) with
/// factor = sqrt(3/2) int_0^1 x^(3/2) (1 - x^3)^(-1/2) dx = sqrt(3/2) B(5/6, 1/2) / 3
/// = 0.914681 (Rayleigh, Phil. Mag. 34 (1917) 94; from the RP first integral
/// R'^2 = (2 dp/(3 rho)) (R0^3/R^3 - 1), substitution u = x^3).
pub fn rayleigh_factor() -> f64 {
    let beta = gamma(5.0 / 6.0) * gamma(0.5) / gamma(4.0 / 3.0);
    1.5f64.sqrt() * beta / 3.0
}

/// Rayleigh collapse time t_c = rayleigh_factor() R0 sqrt(rho/dp), s.
pub fn rayleigh_time(r0: f64, dp: f64, rho: f64) -> f64 {
    rayleigh_factor() * r0 * (rho / dp).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    const R0: f64 = 0.095e-3;
    const DP: f64 = 60e6;

    fn t_end(model: BubbleModel, frac: f64) -> f64 {
        let h = integrate_bubble(model, &Tait::default(), R0, DP, frac);
        assert!((h.r.last().unwrap() / R0 / frac - 1.0).abs() < 1e-3);
        *h.t.last().unwrap()
    }

    #[test]
    fn rayleigh_factor_value_and_quadrature() {
        let f = rayleigh_factor();
        assert!((f - 0.914681).abs() < 1e-5, "{f}");
        // Independent check: x = sin^(2/3)(theta)... use u = 1 - s^2 to remove the endpoint
        // singularity: int_0^1 u^(-1/6) (1-u)^(-1/2) du = int_0^1 2 (1 - s^2)^(-1/6) ds,
        // and 1 - s^2 = (1-s)(1+s); then s = 1 - v^(6/5) removes the remaining (1-s)^(-1/6).
        let n = 200_000;
        let mut sum = 0.0;
        for k in 0..n {
            let v = (k as f64 + 0.5) / n as f64;
            let s = 1.0 - v.powf(1.2);
            let ds_dv = 1.2 * v.powf(0.2);
            sum += 2.0 * (v.powf(1.2) * (1.0 + s)).powf(-1.0 / 6.0) * ds_dv / n as f64;
        }
        let fq = 1.5f64.sqrt() * sum / 3.0;
        assert!((fq / f - 1.0).abs() < 1e-7, "{fq} vs {f}");
    }

    #[test]
    fn collapse_times_to_0p02_r0() {
        let t = Tait::default();
        let rp = t_end(BubbleModel::RayleighPlesset, 0.02);
        let km = t_end(BubbleModel::KellerMiksis { c: t.c0 }, 0.02);
        let gi = t_end(BubbleModel::Gilmore, 0.02);
        eprintln!(
            "t(0.02 R0): RP {:.4} ns, KM {:.4} ns, Gilmore {:.4} ns",
            rp * 1e9,
            km * 1e9,
            gi * 1e9
        );
        assert!((rp / 354.736e-9 - 1.0).abs() < 1e-4, "RP {rp}");
        assert!((km / 389.349e-9 - 1.0).abs() < 1e-4, "KM {km}");
        assert!((gi / 391.601e-9 - 1.0).abs() < 1e-4, "Gilmore {gi}");
    }

    #[test]
    fn rp_end_time_is_rayleigh_time() {
        let te = t_end(BubbleModel::RayleighPlesset, 1e-4);
        let tc = rayleigh_time(R0, DP, 1000.0);
        assert!((te / tc - 1.0).abs() < 1e-4, "{te} vs {tc}");
        // R(t) table of physics-notes 7.1: t/t_end = 0.9 -> R/R0 = 0.5047.
        let h = integrate_bubble(BubbleModel::RayleighPlesset, &Tait::default(), R0, DP, 1e-4);
        let t05 = time_to_radius(&h, 0.5047 * R0).unwrap();
        assert!((t05 / te - 0.9).abs() < 2e-4, "{}", t05 / te);
    }

    #[test]
    fn km_tends_to_rp_for_infinite_c() {
        let rp = t_end(BubbleModel::RayleighPlesset, 0.02);
        let km = t_end(BubbleModel::KellerMiksis { c: 1e7 }, 0.02);
        assert!((km / rp - 1.0).abs() < 1e-4, "{km} {rp}");
    }

    #[test]
    fn gilmore_enthalpy_ratio() {
        let t = Tait::default();
        let eta = gilmore_enthalpy(&t, DP) / (DP / t.rho0);
        assert!(eta < 0.0);
        assert!((eta.abs() - 0.98753).abs() < 1e-5, "{eta}");
        // C at the wall (p = 0) is c0 for this Tait form: c^2 = c_inf^2 + (gamma-1) H.
        let c_inf = t.sound_speed_at_pressure(DP);
        let c_wall = (c_inf * c_inf + (t.gamma - 1.0) * gilmore_enthalpy(&t, DP)).sqrt();
        assert!((c_wall / t.c0 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn time_to_radius_interpolates() {
        let h = integrate_bubble(BubbleModel::RayleighPlesset, &Tait::default(), R0, DP, 0.02);
        // Exact RP first integral: t(R) = sqrt(3 rho/(2 dp)) R0 int_x^1 dx / sqrt(x^-3 - 1).
        let x = 0.5;
        let n = 400_000;
        let mut s = 0.0;
        // substitution x = 1 - v^2 removes the 1/sqrt singularity at x = 1
        let vmax = (1.0f64 - x).sqrt();
        for k in 0..n {
            let v = (k as f64 + 0.5) / n as f64 * vmax;
            let xx = 1.0 - v * v;
            s += 2.0 * v / (1.0 / (xx * xx * xx) - 1.0).sqrt() * vmax / n as f64;
        }
        let exact = (1.5 * 1000.0 / DP).sqrt() * R0 * s;
        let t = time_to_radius(&h, x * R0).unwrap();
        assert!((t / exact - 1.0).abs() < 1e-7, "{t} {exact}");
    }
}
