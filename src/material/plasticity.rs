//! J2 (von Mises) plasticity: radial return with Johnson–Cook hardening and rate dependence.
//!
//! Physics-notes §3.5 (Wilkins 1964 radial return; Simo & Hughes 1998, "Computational
//! Inelasticity", §3.3 box 3.1 for the return with nonlinear hardening). After the elastic trial
//! S* = S_n + dt dS/dt (see `tensor::heun_stress_step`), solve for the plastic increment d >= 0
//!
//! ```text
//! g(d) = sigma_eq* - 3 G d - sigma_y(eps_p + d, d/dt) = 0
//! ```
//!
//! and scale the deviator (hoop component included) by (sigma_eq* - 3 G d)/sigma_eq*. The rate
//! in the Johnson–Cook term is the PLASTIC rate d/dt (the original JC definition,
//! physics-notes §3.5 item 4), so a step is elastic when sigma_eq* <= sigma_y(eps_p, 0).

use super::johnson_cook::JohnsonCook;
use super::tensor::SymTensor;
use serde::{Deserialize, Serialize};

/// Relative tolerance on the stress residual |g| / sigma_eq*.
pub const RETURN_TOLERANCE: f64 = 1e-12;
/// Iteration cap of the safeguarded Newton solve (bisection alone reaches a bracket of
/// 2^-60 sigma_eq*/(3G) within this many iterations).
pub const RETURN_MAX_ITERATIONS: u32 = 60;

/// Outcome of a return map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReturnResult {
    /// Deviator on the yield surface, or the elastic trial unchanged.
    pub s: SymTensor,
    /// Equivalent plastic strain increment d >= 0 of this step.
    pub d_eps_p: f64,
    /// Newton/bisection iterations used (0 for an elastic step).
    pub iterations: u32,
    /// Flow stress at the end of the step, sigma_y(eps_p + d, d/dt), Pa (infinite for an
    /// elastic material; for an elastic step the static flow stress sigma_y(eps_p, 0)).
    pub yield_stress: f64,
}

/// J2 radial return (physics-notes §3.5) with JC hardening and rate term using the plastic rate
/// d/dt: solve g(d) = sigma_eq* - 3 G d - sigma_y(eps_p + d, d/dt) = 0 for d >= 0 by a
/// safeguarded Newton iteration (Press et al., Numerical Recipes, `rtsafe`): bracket [lo, hi]
/// with g(lo) > 0 >= g(hi), lo = 0, hi = sigma_eq*/(3G); bisection whenever a step leaves the
/// bracket or g' is not finite (at eps_p + d = 0 with n < 1 the hardening slope is infinite).
/// Converged when |g| <= 1e-12 sigma_eq* or the bracket has collapsed to rounding; at most 60
/// iterations. S (including tt) is scaled by (sigma_eq* - 3 G d)/sigma_eq*.
///
/// The Newton step is taken in u = ln d, where g is concave (3 G e^u, (eps_p + e^u)^n and
/// the rate factor 1 + C (u - ln(dt epsdot0)) are all convex in u), and it starts from an upper
/// bound of the root, d0 = min(g(0)/(3G), hardening-only root): Newton on a concave decreasing
/// function started right of its root converges monotonically from the right, so the
/// safeguard is only a backstop (e.g. for the thermal factor).
///
/// `s_trial` should be deviatoric (a small trace, e.g. drift of a separately evolved S_tt, is
/// scaled along). `dt <= 0` (or not finite) switches the rate term off for this step.
/// `shear_modulus` must be > 0 (checked by `SolidMaterial::validate`).
pub fn radial_return(
    s_trial: SymTensor,
    eps_p: f64,
    dt: f64,
    shear_modulus: f64,
    jc: &JohnsonCook,
    temperature: f64,
) -> ReturnResult {
    let sig_eq = s_trial.von_mises();
    let sigma_y0 = jc.flow_stress(eps_p, 0.0, temperature);
    let g0 = sig_eq - sigma_y0;
    // `!(g0 > 0)` also keeps a NaN trial unchanged instead of iterating on it.
    if !(g0 > 0.0) {
        return ReturnResult {
            s: s_trial,
            d_eps_p: 0.0,
            iterations: 0,
            yield_stress: sigma_y0,
        };
    }
    let g3 = 3.0 * shear_modulus;
    let inv_dt = if dt > 0.0 && dt.is_finite() {
        1.0 / dt
    } else {
        0.0
    };
    // Residual and slope at d.
    let eval = |d: f64| -> (f64, f64, f64) {
        let e = eps_p + d;
        let rate = d * inv_dt;
        let sy = jc.flow_stress(e, rate, temperature);
        let (se, sr) = jc.flow_stress_slopes(e, rate, temperature);
        (sig_eq - g3 * d - sy, -g3 - se - sr * inv_dt, sy)
    };
    let tol = RETURN_TOLERANCE * sig_eq;
    let (mut lo, mut hi) = (0.0_f64, sig_eq / g3);
    // Start from the smaller of two upper bounds of the root (g decreases in d and the rate
    // factor is >= 1): the perfectly plastic d = g0/(3G) and the hardening-only d_h with
    // Theta (h(eps_p + d_h) - h(eps_p)) = g0, h = A + B eps^n. Near the virgin yield point
    // (n < 1, slope -> infinity) d_h is the much better one.
    let mut d = g0 / g3;
    let theta = jc.thermal_factor(temperature);
    if jc.b > 0.0 && theta > 0.0 {
        let h_target = jc.hardening_curve(eps_p) + g0 / theta;
        let d_h = ((h_target - jc.a) / jc.b).powf(1.0 / jc.n) - eps_p.max(0.0);
        if d_h.is_finite() && d_h > 0.0 {
            d = d.min(d_h);
        }
    }
    d = d.clamp(lo, hi);
    let mut iterations = 0;
    let mut sy = sigma_y0;
    while iterations < RETURN_MAX_ITERATIONS {
        iterations += 1;
        let (g, dg, s) = eval(d);
        sy = s;
        if g.abs() <= tol {
            break;
        }
        if g > 0.0 {
            lo = d;
        } else {
            hi = d;
        }
        if hi - lo <= 4.0 * f64::EPSILON * hi {
            break;
        }
        // Newton step in u = ln d: d_new = d exp(-g / (d g')).
        let newton = d * (-g / (d * dg)).exp();
        d = if dg.is_finite() && dg < 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    let f = (sig_eq - g3 * d) / sig_eq;
    ReturnResult {
        s: s_trial.scale(f),
        d_eps_p: d,
        iterations,
        yield_stress: sy,
    }
}

/// Strength model of a solid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Strength {
    /// Purely elastic (no yield).
    Elastic,
    /// J2 plasticity with Johnson–Cook flow stress (elastic–perfectly-plastic:
    /// `JohnsonCook::perfectly_plastic`).
    JohnsonCook(JohnsonCook),
}

impl Strength {
    /// Return map of an elastic trial deviator: Elastic leaves it unchanged, JohnsonCook calls
    /// `radial_return` (physics-notes §3.5).
    pub fn return_map(
        &self,
        s_trial: SymTensor,
        eps_p: f64,
        dt: f64,
        g: f64,
        temperature: f64,
    ) -> ReturnResult {
        match self {
            Strength::Elastic => ReturnResult {
                s: s_trial,
                d_eps_p: 0.0,
                iterations: 0,
                yield_stress: f64::INFINITY,
            },
            Strength::JohnsonCook(jc) => radial_return(s_trial, eps_p, dt, g, jc, temperature),
        }
    }

    /// Flow stress sigma_y(eps_p, epsdot_p, T), Pa (infinite for Elastic).
    pub fn flow_stress(&self, eps_p: f64, eps_dot_p: f64, temperature: f64) -> f64 {
        match self {
            Strength::Elastic => f64::INFINITY,
            Strength::JohnsonCook(jc) => jc.flow_stress(eps_p, eps_dot_p, temperature),
        }
    }

    /// Johnson–Cook parameters, if any.
    pub fn johnson_cook(&self) -> Option<&JohnsonCook> {
        match self {
            Strength::Elastic => None,
            Strength::JohnsonCook(jc) => Some(jc),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 71.5e9;

    fn jc(c: f64) -> JohnsonCook {
        JohnsonCook {
            a: 450e6,
            b: 1000e6,
            n: 0.4,
            c,
            eps_dot0: 1.0,
            m: 1.0,
            t_room: 293.15,
            t_melt: 1723.0,
            thermal: false,
        }
    }

    /// Deviator of von Mises stress `vm` in a fixed mixed direction (all four components).
    fn trial(vm: f64) -> SymTensor {
        let dir = SymTensor::new(1.0, -0.3, 0.6, 0.2).deviator();
        dir.scale(vm / dir.von_mises())
    }

    #[test]
    fn perfectly_plastic_matches_closed_form() {
        // B = C = 0: one-step return f = Y/sigma_eq*, d = (sigma_eq* - Y)/(3G) (Spheral).
        let y = 300e6;
        let st = trial(500e6);
        let r = radial_return(st, 0.01, 1e-8, G, &JohnsonCook::perfectly_plastic(y), 300.0);
        assert!((r.s.von_mises() / y - 1.0).abs() < 1e-13);
        assert!((r.d_eps_p - 200e6 / (3.0 * G)).abs() < 1e-18);
        assert!(r.iterations <= 2, "{}", r.iterations);
        // direction kept: S parallel to the trial
        assert!((r.s.double_dot(&st) / (r.s.norm() * st.norm()) - 1.0).abs() < 1e-14);
    }

    #[test]
    fn hardening_return_with_plastic_history() {
        // eps_p = 0.02 (finite slope): quadratic Newton, few iterations.
        let j = jc(0.015);
        let st = trial(900e6);
        let r = radial_return(st, 0.02, 1e-8, G, &j, 300.0);
        let sy = j.flow_stress(0.02 + r.d_eps_p, r.d_eps_p / 1e-8, 300.0);
        assert!((r.s.von_mises() - sy).abs() / sy < 1e-10);
        assert!(r.d_eps_p > 0.0 && r.iterations <= 10, "{r:?}");
    }

    #[test]
    fn odd_parameter_sets_still_land_on_the_surface() {
        // Convex hardening (n > 1), thermal softening near melt, rate term without a time step:
        // whatever path the safeguard takes, the result satisfies g(d) = 0.
        let sets = [
            (JohnsonCook { n: 1.5, ..jc(0.05) }, 0.0, 1e-9, 300.0),
            (
                JohnsonCook {
                    thermal: true,
                    ..jc(0.015)
                },
                0.0,
                1e-9,
                1600.0,
            ),
            (
                JohnsonCook {
                    thermal: true,
                    ..jc(0.015)
                },
                0.1,
                1e-7,
                1000.0,
            ),
            (jc(0.015), 0.0, 0.0, 300.0),
            (JohnsonCook { n: 1.0, ..jc(0.0) }, 0.5, 1e-8, 300.0),
        ];
        for (j, eps_p, dt, temp) in sets {
            for vm in [460e6, 1e9, 5e9] {
                let st = trial(vm);
                let r = radial_return(st, eps_p, dt, G, &j, temp);
                let rate = if dt > 0.0 { r.d_eps_p / dt } else { 0.0 };
                let sy = j.flow_stress(eps_p + r.d_eps_p, rate, temp);
                if r.iterations == 0 {
                    assert!(j.flow_stress(eps_p, 0.0, temp) >= vm);
                    continue;
                }
                let g = vm - 3.0 * G * r.d_eps_p - sy;
                assert!(g.abs() <= 1e-11 * vm, "{j:?} {eps_p} {vm}: g = {g}, {r:?}");
                assert!(r.iterations <= RETURN_MAX_ITERATIONS);
            }
        }
    }

    #[test]
    fn elastic_model_and_nan_trial_are_left_alone() {
        let st = trial(5e9);
        let r = Strength::Elastic.return_map(st, 0.0, 1e-8, G, 300.0);
        assert_eq!((r.s, r.d_eps_p, r.iterations), (st, 0.0, 0));
        let nan = SymTensor::new(f64::NAN, 0.0, 0.0, 0.0);
        let r = radial_return(nan, 0.0, 1e-8, G, &jc(0.0), 300.0);
        assert_eq!(r.iterations, 0);
    }
}
