//! Density diffusion, delta-SPH (Antuono, Colagrossi, Marrone & Molteni 2010, Comput. Phys.
//! Commun. 181, eq. 4 with the renormalised gradients of eq. 5):
//!
//!   D_a = delta h c0 sum_b psi_ab . grad_a W_ab V_b,
//!   psi_ab = 2 (rho_b - rho_a) x_ba / |x_ab|^2 - (<grad rho>^L_a + <grad rho>^L_b)
//!
//! The correction makes psi vanish for a linear density field, so a smooth initial field
//! (e.g. the 1/r field of the clean bubble case) is left unchanged to second order. In
//! axisymmetric geometry the flux is weighted by the mean ring radius over r_a, the SPH form of
//! (1/r) div(r F) (see `Geometry::flux_weight`). Applied between liquid particles only, and
//! not to particles at a free surface (the one-sided sum there acts like half a Laplacian;
//! measured on the clean bubble case's initial field: 0.6 % of p_inf in 100 steps at the
//! bubble wall, against < 0.2 % in the bulk).

use glam::DVec2;

/// psi_ab . x_ab for the Antuono form: -2 (rho_b - rho_a) - (g_a + g_b) . x_ab, kg/m^3.
/// The pair contribution is delta h c0 V_b f_ab F_ab (psi . x_ab), with grad W = F x_ab.
#[inline(always)]
pub fn antuono_psi_dot_x(rho_a: f64, rho_b: f64, grad_a: DVec2, grad_b: DVec2, x_ab: DVec2) -> f64 {
    -2.0 * (rho_b - rho_a) - (grad_a + grad_b).dot(x_ab)
}

/// Renormalisation matrix L = M^-1, M = sum_b V_b (x_b - x_a) (x) grad_a W_ab (symmetric for
/// radial kernels), given M as (xx, xy, yy). Falls back to the identity where M is badly
/// conditioned (free surfaces with too few neighbours): det M < 0.1 of the full-support value.
#[inline]
pub fn renormalisation_matrix(m: [f64; 3]) -> [f64; 3] {
    let det = m[0] * m[2] - m[1] * m[1];
    if det < 0.1 || !det.is_finite() {
        return [1.0, 0.0, 1.0];
    }
    [m[2] / det, -m[1] / det, m[0] / det]
}

/// Applies a symmetric 2x2 matrix (xx, xy, yy) to a vector.
#[inline(always)]
pub fn sym_apply(l: [f64; 3], g: DVec2) -> DVec2 {
    DVec2::new(l[0] * g.x + l[1] * g.y, l[1] * g.x + l[2] * g.y)
}
