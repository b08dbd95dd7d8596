//! Continuity equation for the 3-D density (physics-notes §2.6; Spheral SolidSPHHydroBaseRZ):
//!
//!   drho_a/dt = -rho_a (div_2D v + v_r/r)_a,  div_2D v_a = sum_b V_b (v_b - v_a) . grad_a W_ab
//!
//! with areas V_b = m_b/eta_b. Each particle uses its own density (multiphase consistent: the
//! density is never summed across phases).

use crate::lanes::{F4, M4};
use glam::DVec2;
use std::ops::{Add, Mul};

/// Pair contribution V_b (v_a - v_b) . grad_a W_ab to -div_2D v (1/s); multiply the sum by rho_a.
#[inline(always)]
pub fn velocity_divergence_pair(area_b: f64, v_ab: DVec2, grad_w: DVec2) -> f64 {
    area_b * v_ab.dot(grad_w)
}

/// Where `exp_of_small` uses its polynomial: |x| < 2^-10. The half step's ln-density
/// change tau drho/rho is smaller in 99 % of the calls or more (counted over whole coarse
/// runs: wavemaker bubble 99.0 %, bubble near the wall 99.94 %, repeated collapses
/// 99.97 %, dam-break 99.88 %; the largest |x| seen, 0.056, near the wall's jet impact):
/// the rest take the library's exp.
pub const SMALL_EXPONENT: f64 = 1.0 / 1024.0;

/// exp(x) for the density update's small exponents (Simulation's continuity_update): the
/// degree-4 Taylor polynomial 1 + x + x^2/2 + x^3/6 + x^4/24 in Horner form where
/// |x| < 2^-10, the library's exp elsewhere. Its truncation error is below
/// |x|^5/120 e^|x| < 7.5e-18, a fifteenth of half an ulp of the result (near 1), and the
/// Horner steps round on terms at most 2^-10 in size, so the value is exp(x) to within
/// one ulp (tested against the library's exp: `small_exponents_are_exp_to_an_ulp`). It
/// takes about a fifth of the instructions of a call to glibc's exp, and it gives the
/// same value on every platform, where libm's exp need not.
#[inline(always)]
pub fn exp_of_small(x: f64) -> f64 {
    if x.abs() < SMALL_EXPONENT {
        taylor4(x)
    } else {
        x.exp()
    }
}

/// `exp_of_small` of four exponents, lane by lane, where all four take its polynomial
/// (|x| < SMALL_EXPONENT): the same Horner steps (one `taylor4` for both), so each lane is
/// bitwise the scalar value; None where any lane needs the library's exp (the caller then
/// takes the scalar path for all four).
#[inline(always)]
pub fn exp_of_small4(x: F4) -> Option<F4> {
    (x.abs().less_mask(F4::splat(SMALL_EXPONENT)) == M4::ALL).then(|| taylor4(x))
}

/// The degree-4 Taylor polynomial of exp in Horner form, 1 + x (1 + x (1/2 + x (1/6 +
/// x/24))), for one value or four lanes: one sequence of operations, so the lanes and the
/// scalar round alike.
#[inline(always)]
fn taylor4<T>(x: T) -> T
where
    T: Copy + Mul<T, Output = T> + Mul<f64, Output = T>,
    f64: Add<T, Output = T>,
{
    const C3: f64 = 1.0 / 6.0;
    const C4: f64 = 1.0 / 24.0;
    1.0 + x * (1.0 + x * (0.5 + x * (C3 + x * C4)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance of a from b in units in the last place of b (a and b of one sign).
    fn ulps(a: f64, b: f64) -> u64 {
        a.to_bits().abs_diff(b.to_bits())
    }

    /// Over a million exponents spread on |x| < 2^-10 (uniformly, and logarithmically down
    /// to 1e-20), both signs, the polynomial is the library's exp to within one ulp, and
    /// equal to it in most cases (both are faithfully rounded, so they may differ only
    /// where exp(x) lies near a rounding boundary). At and beyond the switch it is the
    /// library's exp itself.
    #[test]
    fn small_exponents_are_exp_to_an_ulp() {
        let mut seed = 17u64;
        let (mut equal, mut n) = (0, 0);
        for k in 0..1_000_000 {
            let u = crate::random::unit(&mut seed);
            let m = if k % 2 == 0 {
                u * SMALL_EXPONENT
            } else {
                SMALL_EXPONENT * (1e-17f64).powf(u)
            };
            for x in [m, -m] {
                let (got, want) = (exp_of_small(x), x.exp());
                assert!(ulps(got, want) <= 1, "x = {x:e}: {got:e} against {want:e}");
                equal += usize::from(got == want);
                n += 1;
            }
        }
        assert!(equal as f64 > 0.99 * n as f64, "{equal} of {n} equal");
        for x in [SMALL_EXPONENT, -SMALL_EXPONENT, 0.01, -0.3, 2.0] {
            assert_eq!(exp_of_small(x).to_bits(), x.exp().to_bits());
        }
    }

    /// The four-lane form is the scalar one bitwise where all four lanes take the
    /// polynomial, and declines (None) where any lane is at or beyond the switch or NaN.
    #[test]
    fn four_lane_exponentials_are_the_scalar_ones() {
        let mut seed = 5u64;
        for _ in 0..10_000 {
            let x: [f64; 4] = std::array::from_fn(|_| {
                (2.0 * crate::random::unit(&mut seed) - 1.0) * SMALL_EXPONENT
            });
            let got = exp_of_small4(F4::new(x)).expect("all small");
            assert_eq!(
                got.to_array().map(f64::to_bits),
                x.map(|v| exp_of_small(v).to_bits())
            );
        }
        for bad in [
            SMALL_EXPONENT,
            -SMALL_EXPONENT,
            0.3,
            f64::NAN,
            f64::INFINITY,
        ] {
            for l in 0..4 {
                let mut x = [1e-5; 4];
                x[l] = bad;
                assert!(exp_of_small4(F4::new(x)).is_none(), "{bad} in lane {l}");
            }
        }
    }
}
