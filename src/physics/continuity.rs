//! Continuity equation for the 3-D density (physics-notes §2.6; Spheral SolidSPHHydroBaseRZ):
//!
//!   drho_a/dt = -rho_a (div_2D v + v_r/r)_a,  div_2D v_a = sum_b V_b (v_b - v_a) . grad_a W_ab
//!
//! with areas V_b = m_b/eta_b. Each particle uses its own density (multiphase consistent: the
//! density is never summed across phases).

use glam::DVec2;

/// Pair contribution V_b (v_a - v_b) . grad_a W_ab to -div_2D v (1/s); multiply the sum by rho_a.
#[inline(always)]
pub fn velocity_divergence_pair(area_b: f64, v_ab: DVec2, grad_w: DVec2) -> f64 {
    area_b * v_ab.dot(grad_w)
}
