//! Prescribed-motion solid layer: the seed's Gaussian indenter (physics-notes §7.4).
//!
//! A layer of solid particles (at least one kernel support deep, over the whole top surface)
//! moves with v_z(r, t) = -V(t) exp(-r^2 / (2 s^2)), s = a / sqrt(2 ln 100), so the velocity
//! falls to 1 % of its peak at the indent radius a. Only v_z is prescribed by default; v_r
//! follows the forces (frictionless, like an FEM surface with u_z prescribed and u_r free);
//! `sticking = true` also sets v_r = 0.
//!
//! Cyclic mode (`cycles = N > 0`, issue 4, seed Fig. 5-6): N cycles of a down stroke to the
//! depth d and an up stroke back to the flat position, each of duration t_load with the same
//! sin^2 speed profile (displacement controlled both ways, as the seed's boundary particles);
//! no hold, no release.
//!
//! Schedule (so that the dynamic SPH is comparable with a quasi-static FEM, issue 3):
//! - loading, 0 <= t < t_load: V(t) = (2 d / t_load) sin^2(pi t / t_load), a smooth pulse whose
//!   integral is the depth d;
//! - hold, t_load <= t < t_load + t_hold: V = 0;
//! - release, over t_release: the layer stops (v = 0), its stress is ramped to zero by the
//!   factor 1 - phi(t), phi = sin^2(pi/2 (t - t_r0) / t_release), and it no longer enters the
//!   specimen's velocity gradient, so the specimen surface sees a traction that falls smoothly
//!   to zero; then the layer is removed and the surface is traction-free. Mass-proportional
//!   damping a -= zeta v acts on the specimen during the release and the relaxation after it
//!   (only then), so that the released state settles.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The indenter law (case table `[indenter]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Indenter {
    /// Indent radius a, m: where the velocity is 1 % of its peak.
    pub radius: f64,
    /// Indent depth d, m (displacement of the layer on the axis at the end of loading).
    pub depth: f64,
    /// Loading time, s.
    pub t_load: f64,
    /// Hold time after loading, s.
    pub t_hold: f64,
    /// Release ramp time, s (0 or absent: no release, the layer stays).
    #[serde(default)]
    pub t_release: f64,
    /// Also prescribe v_r = 0 in the layer (default false: frictionless).
    #[serde(default)]
    pub sticking: bool,
    /// Mass-proportional damping rate zeta during release and relaxation, 1/s (default 0).
    #[serde(default)]
    pub release_damping: f64,
    /// Cyclic mode: number of down-and-up cycles (default 0: load, hold, release).
    #[serde(default)]
    pub cycles: u32,
}

/// Where the schedule is at a given time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IndentPhase {
    /// The layer moves (loading or hold).
    Driving,
    /// The layer's stress is ramped off; the factor still applied to it (1 -> 0).
    Releasing(f64),
    /// The layer is gone.
    Released,
}

impl Indenter {
    /// Gaussian width s = a / sqrt(2 ln 100), m (physics-notes §7.4).
    #[inline]
    pub fn sigma(&self) -> f64 {
        self.radius / (2.0 * 100f64.ln()).sqrt()
    }

    /// Peak of V(t), m/s: 2 d / t_load.
    #[inline]
    pub fn peak_speed(&self) -> f64 {
        2.0 * self.depth / self.t_load
    }

    /// Speed on the axis V(t), m/s (positive downwards; negative on the up strokes of the
    /// cyclic mode).
    #[inline]
    pub fn speed(&self, t: f64) -> f64 {
        if self.cycles > 0 {
            let stroke = (t / self.t_load).floor();
            if t <= 0.0 || stroke >= 2.0 * self.cycles as f64 {
                return 0.0;
            }
            let tau = t - stroke * self.t_load;
            let sign = if (stroke as u64).is_multiple_of(2) {
                1.0
            } else {
                -1.0
            };
            return sign * self.peak_speed() * (PI * tau / self.t_load).sin().powi(2);
        }
        if t <= 0.0 || t >= self.t_load {
            0.0
        } else {
            self.peak_speed() * (PI * t / self.t_load).sin().powi(2)
        }
    }

    /// Cycle number at time t (cyclic mode; 0 during the first cycle).
    #[inline]
    pub fn cycle(&self, t: f64) -> f64 {
        t / (2.0 * self.t_load)
    }

    /// Axial displacement of the layer on the axis at time t, m (negative downwards).
    pub fn displacement_on_axis(&self, t: f64) -> f64 {
        let tc = t.clamp(0.0, self.t_load);
        let th = PI * tc / self.t_load;
        -self.peak_speed() * (0.5 * tc - self.t_load / (4.0 * PI) * (2.0 * th).sin())
    }

    /// Prescribed v_z at radius r and time t, m/s.
    #[inline]
    pub fn velocity_z(&self, r: f64, t: f64) -> f64 {
        let s = self.sigma();
        -self.speed(t) * (-r * r / (2.0 * s * s)).exp()
    }

    /// Start of the release, s.
    #[inline]
    pub fn release_start(&self) -> f64 {
        self.t_load + self.t_hold
    }

    /// Phase of the schedule at time t.
    pub fn phase(&self, t: f64) -> IndentPhase {
        let t0 = self.release_start();
        if self.cycles > 0 || self.t_release <= 0.0 || t < t0 {
            IndentPhase::Driving
        } else if t < t0 + self.t_release {
            let phi = (0.5 * PI * (t - t0) / self.t_release).sin().powi(2);
            IndentPhase::Releasing(1.0 - phi)
        } else {
            IndentPhase::Released
        }
    }

    /// Damping rate acting on the specimen at time t, 1/s (only after the release started).
    #[inline]
    pub fn damping_at(&self, t: f64) -> f64 {
        if self.t_release > 0.0 && t >= self.release_start() {
            self.release_damping
        } else {
            0.0
        }
    }

    /// Checks the values; returns the offending key and value.
    pub fn validate(&self) -> Result<(), (&'static str, f64)> {
        let pos = [
            ("radius", self.radius),
            ("depth", self.depth),
            ("t_load", self.t_load),
        ];
        for (k, v) in pos {
            if !(v > 0.0 && v.is_finite()) {
                return Err((k, v));
            }
        }
        for (k, v) in [
            ("t_hold", self.t_hold),
            ("t_release", self.t_release),
            ("release_damping", self.release_damping),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err((k, v));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> Indenter {
        Indenter {
            radius: 0.4e-3,
            depth: 6e-6,
            t_load: 3e-6,
            t_hold: 1e-6,
            t_release: 1e-6,
            sticking: false,
            release_damping: 0.0,
            cycles: 0,
        }
    }

    #[test]
    fn depth_reached_and_one_percent_at_the_indent_radius() {
        let l = law();
        // integral of V by the midpoint rule equals the closed form and the depth
        let n = 20_000;
        let dt = l.t_load / n as f64;
        let d: f64 = (0..n).map(|i| l.speed((i as f64 + 0.5) * dt) * dt).sum();
        assert!((d - l.depth).abs() < 1e-9 * l.depth, "{d}");
        assert!((l.displacement_on_axis(l.t_load) + l.depth).abs() < 1e-15);
        let t = 0.5 * l.t_load;
        let ratio = l.velocity_z(l.radius, t) / l.velocity_z(0.0, t);
        assert!((ratio - 0.01).abs() < 1e-12, "{ratio}");
    }

    #[test]
    fn release_ramps_from_one_to_zero() {
        let l = law();
        assert_eq!(l.phase(3.5e-6), IndentPhase::Driving);
        assert_eq!(l.phase(4.0e-6), IndentPhase::Releasing(1.0));
        match l.phase(4.5e-6) {
            IndentPhase::Releasing(f) => assert!((f - 0.5).abs() < 1e-12),
            p => panic!("{p:?}"),
        }
        assert_eq!(l.phase(5.0e-6), IndentPhase::Released);
    }

    #[test]
    fn cycles_go_down_to_the_depth_and_back() {
        let l = Indenter { cycles: 3, ..law() };
        let n = 60_000;
        let dt = 6.0 * l.t_load / n as f64;
        let mut z = 0.0f64;
        let mut zmin = 0.0f64;
        for i in 0..n {
            z -= l.speed((i as f64 + 0.5) * dt) * dt;
            zmin = zmin.min(z);
        }
        assert!((zmin + l.depth).abs() < 1e-9 * l.depth, "{zmin}");
        assert!(z.abs() < 1e-9 * l.depth, "back to flat: {z}");
        assert_eq!(l.speed(6.5 * l.t_load), 0.0);
        assert_eq!(l.phase(5.0e-6), IndentPhase::Driving);
    }
}
