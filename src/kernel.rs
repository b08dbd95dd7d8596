//! Smoothing kernels, exactly normalised in 2-D (the (x, y) or (r, z) plane).
//!
//! Both kernels have support radius 2h. The gradient is returned as a scalar factor F with
//! grad_a W(x_a - x_b) = F(|x_ab|) x_ab, so a pair computes it once and every term reads it.

use crate::lanes::{Lane, Scalar};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Kernel choice (case key `numerics.kernel`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Kernel {
    /// Wendland C2 (Wendland 1995; 2-D normalisation 7/(4 pi h^2), Dehnen & Aly 2012, table 1):
    /// W = 7/(4 pi h^2) (1 - q/2)^4 (1 + 2q), q = r/h < 2.
    #[default]
    WendlandC2,
    /// Cubic B-spline M4 (Monaghan & Lattanzio 1985; 2-D normalisation 10/(7 pi h^2)).
    CubicSpline,
}

impl Kernel {
    /// Support radius (kernel vanishes for r >= support), m.
    #[inline]
    pub fn support(&self, h: f64) -> f64 {
        2.0 * h
    }

    /// Kernel value W(r, h), 1/m^2 (formulas in `KernelEval::w_and_f`).
    #[inline]
    pub fn w(&self, r: f64, h: f64) -> f64 {
        KernelEval::new(*self, h).w_and_f(r).0
    }

    /// Gradient factor F(r, h) = (dW/dr)/r, 1/m^4, so that grad_a W_ab = F x_ab.
    /// Finite at r = 0 for both kernels.
    #[inline]
    pub fn grad_factor(&self, r: f64, h: f64) -> f64 {
        KernelEval::new(*self, h).w_and_f(r).1
    }

    /// Moment m_xx = sum_b dx^2 (x_b - x_a)_x (grad_a W_ab)_x of a full square lattice of
    /// spacing dx around a lattice point (dimensionless; 1 in the continuum limit, 0.996
    /// for Wendland C2 at h = 1.6 dx). It is the value the moment matrix of a particle with
    /// a complete, regular neighbourhood takes (`lattice_normalisation_and_gradient`).
    pub fn lattice_moment(&self, h: f64, dx: f64) -> f64 {
        let ke = KernelEval::new(*self, h);
        let n = (self.support(h) / dx).ceil() as i64;
        let mut m = 0.0;
        for i in -n..=n {
            for j in -n..=n {
                let (x, y) = (i as f64 * dx, j as f64 * dx);
                let r = (x * x + y * y).sqrt();
                if r > 0.0 && r < self.support(h) {
                    m -= ke.w_and_f(r).1 * dx * dx * x * x;
                }
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `lattice_moment` is the moment m_xx at a lattice point: within 1 % of the continuum
    /// value 1 (as `lattice_normalisation_and_gradient` at an off-lattice point), 0.996 for
    /// Wendland C2 at h = 1.6 dx as its doc says, and independent of the scale dx.
    #[test]
    fn lattice_moment_is_the_discrete_second_moment() {
        for kernel in [Kernel::WendlandC2, Kernel::CubicSpline] {
            let m = kernel.lattice_moment(1.6, 1.0);
            assert!((m - 1.0).abs() < 0.01, "{kernel:?}: {m}");
            let scaled = kernel.lattice_moment(1.6e-6, 1e-6);
            assert!(
                (scaled / m - 1.0).abs() < 1e-12,
                "{kernel:?}: {scaled} vs {m}"
            );
        }
        let m = Kernel::WendlandC2.lattice_moment(1.6, 1.0);
        assert!((m - 0.996).abs() < 5e-4, "Wendland C2 at h = 1.6 dx: {m}");
    }

    /// On a square lattice of spacing dx the sum of W dx^2 approximates the integral (= 1) and
    /// sum (x_b - x_a) (x) grad_a W dx^2 approximates +I: to 1 % for h >= 1.6 dx, and to 2 % at
    /// h = 1.3 dx, where the lattice factor is 1.01 (physics-notes §2.4).
    #[test]
    fn lattice_normalisation_and_gradient() {
        for kernel in [Kernel::WendlandC2, Kernel::CubicSpline] {
            for &hdx in &[1.3, 1.6, 2.0] {
                let dx = 1.0;
                let h = hdx * dx;
                let n = 8;
                let (mut s, mut mxx, mut mxy, mut gx) = (0.0, 0.0, 0.0, 0.0);
                // offset the evaluation point to break lattice symmetry
                let (x0, y0) = (0.31, -0.17);
                for i in -n..=n {
                    for j in -n..=n {
                        let (dxv, dyv) = (x0 - i as f64, y0 - j as f64);
                        let r = (dxv * dxv + dyv * dyv).sqrt();
                        s += kernel.w(r, h);
                        let f = kernel.grad_factor(r, h);
                        mxx += -dxv * f * dxv; // (x_b - x_a) grad_x W
                        mxy += -dxv * f * dyv;
                        gx += f * dxv;
                    }
                }
                assert!((s - 1.0).abs() < 0.01, "{kernel:?} h={hdx}: sum W = {s}");
                let tol = if hdx < 1.5 { 0.02 } else { 0.01 };
                assert!((mxx - 1.0).abs() < tol, "{kernel:?} {hdx}: {mxx}");
                // sum of grad W at an off-lattice point, in units of 1/h
                let gtol = if hdx < 1.5 { 0.05 } else { 0.02 };
                assert!(
                    mxy.abs() < tol && (gx * h).abs() < gtol,
                    "{kernel:?} {hdx}: mxy {mxy} gx {gx}"
                );
            }
        }
    }

    /// The continuous 2-D integral of W is exactly 1 and F matches a finite difference of W.
    #[test]
    fn exact_normalisation_and_derivative() {
        for kernel in [Kernel::WendlandC2, Kernel::CubicSpline] {
            let h = 1.7;
            let n = 200_000;
            let dr = 2.0 * h / n as f64;
            let integral: f64 = (0..n)
                .map(|i| {
                    let r = (i as f64 + 0.5) * dr;
                    2.0 * PI * r * kernel.w(r, h) * dr
                })
                .sum();
            assert!((integral - 1.0).abs() < 1e-9, "{kernel:?}: {integral}");
            for &r in &[0.3, 1.1, 1.9, 2.7, 3.3] {
                let e = 1e-6;
                let fd = (kernel.w(r + e, h) - kernel.w(r - e, h)) / (2.0 * e) / r;
                let f = kernel.grad_factor(r, h);
                assert!(
                    (fd - f).abs() <= 1e-6 * f.abs().max(1e-3),
                    "{kernel:?} r={r}: {fd} vs {f}"
                );
            }
        }
    }
}

/// A kernel with its smoothing length and normalisations folded in, for the pair loops:
/// value and gradient factor from one evaluation of the shared polynomial.
#[derive(Clone, Copy, Debug)]
pub struct KernelEval {
    kernel: Kernel,
    inv_h: f64,
    w_norm: f64,
    f_norm: f64,
}

impl KernelEval {
    /// Prepares `kernel` at smoothing length h.
    pub fn new(kernel: Kernel, h: f64) -> Self {
        let (w_norm, f_norm) = match kernel {
            Kernel::WendlandC2 => (7.0 / (4.0 * PI * h * h), -35.0 / (4.0 * PI * h.powi(4))),
            Kernel::CubicSpline => (10.0 / (7.0 * PI * h * h), 10.0 / (7.0 * PI * h.powi(4))),
        };
        KernelEval {
            kernel,
            inv_h: 1.0 / h,
            w_norm,
            f_norm,
        }
    }

    /// `w_and_f` of four squared distances at once, lane by lane (the Wendland C2
    /// polynomial in vector arithmetic; the cubic spline, whose pieces branch, lane by lane
    /// through `w_and_f`). Each lane equals `w_and_f(sqrt(r2))` bitwise, the cut-off at
    /// q = 2 included.
    #[inline(always)]
    pub fn w_and_f_lanes<L: Lane>(&self, r2: L) -> (L, L)
    where
        f64: Scalar<L>,
    {
        match self.kernel {
            Kernel::WendlandC2 => self.wendland_lanes(r2),
            Kernel::CubicSpline => r2.sqrt().map_pairs(|r| self.w_and_f(r)),
        }
    }

    /// `w_and_f_lanes` of the Wendland C2 kernel (for a `KernelEval` of that kernel).
    #[inline(always)]
    pub fn wendland_lanes<L: Lane>(&self, r2: L) -> (L, L)
    where
        f64: Scalar<L>,
    {
        debug_assert_eq!(self.kernel, Kernel::WendlandC2);
        let q = r2.sqrt() * self.inv_h;
        let s = 1.0 - 0.5 * q;
        let s3 = s * s * s;
        (
            q.where_less(2.0, self.w_norm * s3 * s * (1.0 + 2.0 * q)),
            q.where_less(2.0, self.f_norm * s3),
        )
    }

    /// Which kernel this evaluates.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// (W(r), F(r)) with grad W = F x_ab; identical to `Kernel::w` and `Kernel::grad_factor`.
    #[inline(always)]
    pub fn w_and_f(&self, r: f64) -> (f64, f64) {
        let q = r * self.inv_h;
        match self.kernel {
            Kernel::WendlandC2 => {
                if q >= 2.0 {
                    return (0.0, 0.0);
                }
                let s = 1.0 - 0.5 * q;
                let s3 = s * s * s;
                (self.w_norm * s3 * s * (1.0 + 2.0 * q), self.f_norm * s3)
            }
            Kernel::CubicSpline => {
                if q < 1.0 {
                    (
                        self.w_norm * (1.0 - 1.5 * q * q + 0.75 * q * q * q),
                        self.f_norm * (-3.0 + 2.25 * q),
                    )
                } else if q < 2.0 {
                    let s = 2.0 - q;
                    (
                        self.w_norm * 0.25 * s * s * s,
                        -self.f_norm * 0.75 * s * s / q,
                    )
                } else {
                    (0.0, 0.0)
                }
            }
        }
    }
}
