//! Dummy wall particles with extrapolated pressure (Adami, Hu & Adams 2012, J. Comput. Phys.
//! 231, eq. 27):
//!
//!   p_w = [ sum_f p_f W_wf + (g - a_w) . sum_f rho_f x_wf W_wf ] / sum_f W_wf
//!
//! over liquid neighbours f. The wall then carries that pressure in the liquid's pair sums,
//! so a liquid at uniform pressure next to a wall feels no spurious force.

use glam::DVec2;

/// Running sums of the Adami extrapolation for one wall particle.
#[derive(Clone, Copy, Debug, Default)]
pub struct WallSums {
    /// sum_f p_f W_wf
    pub pw: f64,
    /// sum_f rho_f x_wf W_wf
    pub rxw: DVec2,
    /// sum_f W_wf
    pub w: f64,
}

impl WallSums {
    /// Adds a liquid neighbour with pressure p, density rho at offset x_wf = x_w - x_f.
    #[inline(always)]
    pub fn add(&mut self, p: f64, rho: f64, x_wf: DVec2, w: f64) {
        self.pw += p * w;
        self.rxw += x_wf * (rho * w);
        self.w += w;
    }

    /// Extrapolated wall pressure, Pa (0 when no liquid is within reach).
    #[inline]
    pub fn pressure(&self, g_minus_aw: DVec2) -> f64 {
        if self.w <= 0.0 {
            0.0
        } else {
            (self.pw + g_minus_aw.dot(self.rxw)) / self.w
        }
    }
}
