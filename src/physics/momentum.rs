//! Momentum equation: the isotropic (pressure) stress term.
//!
//! Default, `symmetric` (area-weighted RZ form of Spheral's SolidSPHHydroBaseRZ / Petschek &
//! Libersky 1993, in its multiphase volume form, Colagrossi & Landrini 2003 eq. 14):
//!
//!   dv_a/dt = -(1/rho_a) sum_b V_b (p_a + p_b) grad_a W_ab,   V_b = m_b / eta_b (areas)
//!
//! It is the 2-D SPH gradient of p in the meridian plane, with mirror ghosts across the axis.
//! In (r, z) the pressure part of the continuum equation has no hoop term, so none is added
//! (only deviatoric stress has hoop terms, physics-notes §3.2-i). For a uniform p it needs
//! only sum_b V_b grad W = 0, whatever the neighbours' densities, so a water/steel interface
//! under uniform pressure stays at rest. Planar: the force on a from b is -V_a V_b (p_a + p_b)
//! grad W, antisymmetric, so momentum is conserved to round-off. Axisymmetric: z-momentum is
//! conserved up to the ring factor r_a/r_b of each pair (exact conservation is given up for
//! stability, below).
//!
//! Why not the García-Senz et al. (2009) ring-weighted form (1/(rho_a r_a)) sum_b V_b
//! (r_a p_a + r_b p_b) grad W + p_a/(rho_a r_a) e_r (option `ring_weighted`)? It conserves
//! z-momentum exactly, but with antisymmetric (signed-radius) axis ghosts we measured it
//! unstable in the first particle row: on the quiescent lattice (r in [0, 20h], h = 1.6
//! dx, Wendland C2) a 0.01 m/s perturbation grows to several m/s within 500 steps even at
//! p = 0, and at 60 MPa the unperturbed lattice reaches 94 m/s. The area-weighted form decays
//! the same perturbation at p = 0 and keeps the unperturbed 60 MPa lattice at rest to 1e-12.

/// Scalar coefficient of the symmetric pressure pair term: (p_a + p_b w), Pa, with w = 1
/// (area-weighted form) or w = r_b / r_a (ring-weighted form).
/// The acceleration contribution is -(V_b / rho_a) * coefficient * grad_a W_ab.
#[inline(always)]
pub fn symmetric_pressure_coefficient(p_a: f64, p_b: f64, w_b_over_w_a: f64) -> f64 {
    p_a + p_b * w_b_over_w_a
}

/// Scalar coefficient of the difference (non-conservative, zero-order consistent) form
/// dv_a/dt = -(1/rho_a) sum_b V_b (p_b - p_a) grad W (physics-notes §2.4; Bonet & Lok 1999
/// discuss the trade-off). It does not feel a free surface's missing neighbours.
#[inline(always)]
pub fn difference_pressure_coefficient(p_a: f64, p_b: f64) -> f64 {
    p_b - p_a
}
