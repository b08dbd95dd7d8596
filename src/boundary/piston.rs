//! Planar velocity piston: a layer of wall particles moving with v(t) = u_p S(t) n, a smooth
//! cosine ramp S(t) = (1 - cos(pi t / T_r))/2 for t < T_r, 1 after (physics-notes §5.2-1).
//! The pressure behind the front follows from the Tait Hugoniot (u_p = 38.07 m/s for 60 MPa).

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Smooth start S(t) = (1 - cos(pi t / T_r))/2 for t < T_r and 1 after (dimensionless).
#[inline]
pub fn cosine_ramp(t: f64, t_ramp: f64) -> f64 {
    if t_ramp <= 0.0 || t >= t_ramp {
        1.0
    } else if t <= 0.0 {
        0.0
    } else {
        0.5 * (1.0 - (std::f64::consts::PI * t / t_ramp).cos())
    }
}

/// Prescribed piston motion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Piston {
    /// Final piston velocity vector, m/s.
    pub velocity: [f64; 2],
    /// Ramp time T_r, s.
    pub t_ramp: f64,
}

impl Piston {
    /// Velocity at time t, m/s.
    #[inline]
    pub fn velocity_at(&self, t: f64) -> DVec2 {
        DVec2::from(self.velocity) * cosine_ramp(t, self.t_ramp)
    }
    /// Acceleration at time t, m/s^2 (used in the wall pressure extrapolation).
    #[inline]
    pub fn acceleration_at(&self, t: f64) -> DVec2 {
        if t <= 0.0 || t >= self.t_ramp || self.t_ramp <= 0.0 {
            return DVec2::ZERO;
        }
        let pi = std::f64::consts::PI;
        DVec2::from(self.velocity) * (0.5 * pi / self.t_ramp * (pi * t / self.t_ramp).sin())
    }
}
