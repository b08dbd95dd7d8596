//! Non-reflecting wavemaker shell (the exact form, so that the SPH and the 1-D
//! reference solve the same problem).
//!
//! A spherical (in the meridian plane, circular) shell of boundary particles around `center`.
//! With the Tait Riemann variable F(p) = 2 (c(p) - c0)/(gamma - 1) and u the radial velocity
//! (positive outward), the shell holds the incoming invariant J- = u - F at
//! S(t) (-2 F(p_w)), S the cosine ramp, while the outgoing invariant J+ = u + F is read from
//! the liquid just inside the shell face (Shepard average one kernel support inside the face).
//! Then u = (J+ + J-)/2 and F = (J+ - J-)/2 give the shell's velocity and pressure
//! (characteristic boundary condition, Thompson 1987 J. Comput. Phys. 68; Riemann invariants
//! of the simple wave). An incoming simple wave into liquid at rest has J+ = 0 and so carries
//! exactly p_w with u = -F(p_w) (38.07 m/s inward for 60 MPa); outgoing waves leave freely.

use crate::boundary::piston::cosine_ramp;
use crate::physics::eos::Tait;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Wavemaker parameters (case table `[wavemaker]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WavemakerSpec {
    /// Centre of the shell, m.
    pub center: [f64; 2],
    /// Radius of the shell's inner face at t = 0, m.
    pub radius: f64,
    /// Amplitude of the incoming wave p_w, Pa.
    pub pressure: f64,
    /// Ramp time T_r of S(t), s.
    pub t_ramp: f64,
}

/// State of the wavemaker during a run.
#[derive(Clone, Copy, Debug)]
pub struct Wavemaker {
    /// The specification.
    pub spec: WavemakerSpec,
    /// Current radius of the inner face, m (moves with the mean shell velocity).
    pub face_radius: f64,
}

impl Wavemaker {
    /// Starts a wavemaker at its initial face radius.
    pub fn new(spec: WavemakerSpec) -> Self {
        Wavemaker {
            spec,
            face_radius: spec.radius,
        }
    }

    /// Prescribed incoming invariant J-(t) = S(t) (-2 F(p_w)), m/s.
    #[inline]
    pub fn incoming_invariant(&self, t: f64, tait: &Tait) -> f64 {
        cosine_ramp(t, self.spec.t_ramp) * (-2.0 * tait.riemann_f(self.spec.pressure))
    }

    /// Outward unit normal at a shell particle.
    #[inline]
    pub fn normal(&self, x: DVec2) -> DVec2 {
        (x - DVec2::from(self.spec.center)).normalize_or(DVec2::Y)
    }

    /// Point where the outgoing invariant is sampled for a shell particle at x: on its ray,
    /// one kernel support inside the face.
    #[inline]
    pub fn sample_point(&self, x: DVec2, support: f64) -> DVec2 {
        DVec2::from(self.spec.center) + self.normal(x) * (self.face_radius - support)
    }

    /// Shell state from the invariants: returns (radial velocity u, pressure p).
    #[inline]
    pub fn shell_state(&self, j_plus: f64, j_minus: f64, tait: &Tait) -> (f64, f64) {
        let u = 0.5 * (j_plus + j_minus);
        let f = 0.5 * (j_plus - j_minus);
        (u, tait.pressure_from_riemann_f(f))
    }
}
