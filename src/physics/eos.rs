//! Equations of state.
//!
//! Tait (Cole 1948; Monaghan 1994 "Simulating free surface flows with SPH", J. Comput. Phys.
//! 110, eq. 3.3): p = B [(rho/rho0)^gamma - 1], B = rho0 c0^2 / gamma, with the physical sound
//! speed of water (materials.md). No background pressure: p = 0 at rho = rho0.

use crate::lanes::F4;
use serde::{Deserialize, Serialize};
use std::ops::Mul;

/// Tait equation of state for a weakly compressible liquid (SI units).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tait {
    /// Reference density rho0, kg/m^3.
    pub rho0: f64,
    /// Sound speed at rho0, m/s.
    pub c0: f64,
    /// Tait exponent gamma (dimensionless).
    pub gamma: f64,
}

impl Default for Tait {
    /// Water: rho0 = 1000 kg/m^3, c0 = 1500 m/s, gamma = 7 (materials.md).
    fn default() -> Self {
        Tait {
            rho0: 1000.0,
            c0: 1500.0,
            gamma: 7.0,
        }
    }
}

/// x^7 as (x x^2) x^4 with x^2 = x x and x^4 = x^2 x^2: the multiplications of the binary
/// expansion of the exponent, written out once for one value and for four lanes alike. It
/// is what `f64::powi(7)` computed in this project's native build (the runs' checksums did
/// not move when `pressure` switched to it), but powi's evaluation is the compiler's
/// choice: in this crate's test build for x86-64-v2, powi(7) of x = 1.160304137951802 came
/// out one ulp above this product (the value of powf(x, 7)). Written out, every build
/// takes the same operations.
#[inline(always)]
pub fn seventh_power<T: Copy + Mul<Output = T>>(x: T) -> T {
    let x2 = x * x;
    let x4 = x2 * x2;
    x * x2 * x4
}

impl Tait {
    /// Stiffness B = rho0 c0^2 / gamma, Pa.
    #[inline]
    pub fn b(&self) -> f64 {
        self.rho0 * self.c0 * self.c0 / self.gamma
    }

    /// Pressure p(rho) = B [(rho/rho0)^gamma - 1], Pa (Monaghan 1994, eq. 3.3).
    /// gamma = 7 (water) takes the exact integer power (`seventh_power`).
    #[inline]
    pub fn pressure(&self, rho: f64) -> f64 {
        let x = rho / self.rho0;
        let xg = if self.gamma == 7.0 {
            seventh_power(x)
        } else {
            x.powf(self.gamma)
        };
        self.b() * (xg - 1.0)
    }

    /// `pressure` and `sound_speed` of four densities, lane by lane, for gamma = 7 (the same
    /// operations: bitwise the scalar ones, `four_lane_tait_is_the_scalar_one`).
    #[inline(always)]
    pub fn pressure_and_sound_speed4(&self, rho: F4) -> (F4, F4) {
        debug_assert!(self.gamma == 7.0);
        let x = rho / self.rho0;
        let p = self.b() * (seventh_power(x) - 1.0);
        (p, self.c0 * (x * x * x))
    }

    /// Density for a pressure, rho(p) = rho0 (1 + p/B)^(1/gamma), kg/m^3 (inverse of Tait).
    #[inline]
    pub fn density(&self, p: f64) -> f64 {
        if p == 0.0 {
            // the powf of 1 is 1 (IEEE 754 pow): the same value without the call (a wall
            // with no liquid in reach has p = 0)
            return self.rho0;
        }
        self.rho0 * (1.0 + p / self.b()).powf(1.0 / self.gamma)
    }

    /// Sound speed c(rho) = c0 (rho/rho0)^((gamma-1)/2), m/s (c^2 = dp/drho).
    #[inline]
    pub fn sound_speed(&self, rho: f64) -> f64 {
        let x = rho / self.rho0;
        let xe = if self.gamma == 7.0 {
            x * x * x
        } else {
            x.powf(0.5 * (self.gamma - 1.0))
        };
        self.c0 * xe
    }

    /// Riemann variable from a sound speed, F = 2 (c - c0)/(gamma - 1), m/s.
    #[inline]
    pub fn riemann_f_from_sound_speed(&self, c: f64) -> f64 {
        2.0 * (c - self.c0) / (self.gamma - 1.0)
    }

    /// Sound speed at pressure p, m/s.
    #[inline]
    pub fn sound_speed_at_pressure(&self, p: f64) -> f64 {
        self.sound_speed(self.density(p))
    }

    /// Riemann variable F(p) = int c drho / rho = 2 (c(p) - c0)/(gamma - 1), m/s.
    /// A simple wave carries u -/+ F constant along the C+/C- characteristics.
    #[inline]
    pub fn riemann_f(&self, p: f64) -> f64 {
        2.0 * (self.sound_speed_at_pressure(p) - self.c0) / (self.gamma - 1.0)
    }

    /// Pressure for a Riemann variable F: c = c0 + (gamma-1) F / 2, rho = rho0 (c/c0)^(2/(gamma-1)).
    #[inline]
    pub fn pressure_from_riemann_f(&self, f: f64) -> f64 {
        let c = (self.c0 + 0.5 * (self.gamma - 1.0) * f).max(0.0);
        self.pressure(self.rho0 * (c / self.c0).powf(2.0 / (self.gamma - 1.0)))
    }

    /// Specific enthalpy h(p) = int_0^p dp'/rho(p') relative to p = 0, J/kg
    /// (Tait: h = c0^2/(gamma-1) [(rho/rho0)^(gamma-1) - 1]).
    #[inline]
    pub fn enthalpy(&self, p: f64) -> f64 {
        let x = self.density(p) / self.rho0;
        self.c0 * self.c0 / (self.gamma - 1.0) * (x.powf(self.gamma - 1.0) - 1.0)
    }

    /// Rankine–Hugoniot shock from rest at p = 0 to pressure dp (mass and momentum jump
    /// conditions): returns (rho1, piston speed u_p, shock speed U_s), SI.
    /// u_p = sqrt(dp (1/rho0 - 1/rho1)), U_s = dp / (rho0 u_p).
    pub fn hugoniot(&self, dp: f64) -> (f64, f64, f64) {
        let rho1 = self.density(dp);
        let up = (dp * (1.0 / self.rho0 - 1.0 / rho1)).sqrt();
        (rho1, up, dp / (self.rho0 * up))
    }
}

/// Tension clamp of a liquid particle (`numerics.tension_clamp`): the density is kept at or
/// above rho_c = rho(p_min), where the Tait pressure reaches the floor p_min. Below rho_c
/// the liquid has cavitated: it cannot carry more tension than p_min, and the volume a
/// stretched particle would gain is a void opening between the particles, not liquid. A
/// particle kept at rho_c keeps its kernel volume (without the clamp a cavitating jet-tip
/// particle of the medium bubble-near-wall case expanded twelvefold, to 8 % of rho0, and
/// the run diverged, session 6), and keeps pulling on its neighbours with p_min.
///
/// Returns the clamped density and the specific energy (J/kg) the tension put into the
/// opened void: p_min (1/rho_c - 1/rho) >= 0, the Tait internal energy the particle would
/// have gained from rho_c down to rho (physics::energy::tait_specific_energy below the
/// floor); the energy budget books minus it as its `cavitation` term (energy taken from the
/// particles into the voids).
#[inline]
pub fn tension_clamp(rho: f64, rho_c: f64, p_min: f64) -> (f64, f64) {
    if rho >= rho_c {
        (rho, 0.0)
    } else {
        (rho_c, p_min * (1.0 / rho_c - 1.0 / rho))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tait_round_trip_and_speed() {
        let t = Tait::default();
        for &p in &[-10e6, 0.0, 1e6, 60e6, 1e9] {
            let rel = (t.pressure(t.density(p)) - p).abs() / p.abs().max(1.0);
            assert!(rel < 1e-12, "p = {p}: {rel}");
        }
        // c^2 = dp/drho by central difference
        let rho = 1020.0;
        let d = 1e-4;
        let c2 = (t.pressure(rho + d) - t.pressure(rho - d)) / (2.0 * d);
        assert!((c2.sqrt() / t.sound_speed(rho) - 1.0).abs() < 1e-8);
        // Riemann variable inverse
        let f = t.riemann_f(60e6);
        assert!((t.pressure_from_riemann_f(f) / 60e6 - 1.0).abs() < 1e-10);
    }

    #[test]
    fn hugoniot_matches_physics_notes_table() {
        // physics-notes 4.1: c0 = 1500, gamma = 7: 60 MPa -> rho1 1024.75, u_p 38.07, U_s 1576.1
        let (rho1, up, us) = Tait::default().hugoniot(60e6);
        assert!((rho1 - 1024.75).abs() < 0.01);
        assert!((up - 38.07).abs() < 0.01);
        assert!((us - 1576.1).abs() < 0.1);
        let (_, up50, _) = Tait::default().hugoniot(50e6);
        assert!((up50 - 31.97).abs() < 0.01);
    }

    #[test]
    fn simple_wave_velocity_60mpa() {
        // The wavemaker: an incoming simple wave of 60 MPa has inward speed 38.07 m/s.
        let t = Tait::default();
        assert!(
            (t.riemann_f(60e6) - 38.07).abs() < 0.05,
            "{}",
            t.riemann_f(60e6)
        );
    }

    /// The four-lane pressure and sound speed are the scalar ones, bitwise: 40,000
    /// densities from 0 to 3000 kg/m^3 (far past any the runs reach) and a NaN; and
    /// `seventh_power` is f64::powi(7) to 4 eps relative (the bound derived below; powi's
    /// evaluation is the compiler's: `seventh_power`'s doc).
    #[test]
    fn four_lane_tait_is_the_scalar_one() {
        let t = Tait::default();
        let mut seed = 5u64;
        for k in 0..10_000 {
            let mut rho: [f64; 4] =
                std::array::from_fn(|_| 3000.0 * crate::random::unit(&mut seed));
            if k == 77 {
                rho[1] = f64::NAN;
            }
            let (p, c) = t.pressure_and_sound_speed4(F4::new(rho));
            let (p, c) = (p.to_array(), c.to_array());
            for l in 0..4 {
                let x = rho[l] / t.rho0;
                // the product's four roundings keep it within (1 + u)^6 - 1 < 3 eps of x^7
                // (u = eps / 2; x^2's error enters x^4 twice and the result three times), and
                // powi, product or pow, is within that or one eps: 4 eps between them
                let (p7, want) = (seventh_power(x), x.powi(7));
                assert!(
                    x.is_nan() || (p7 - want).abs() <= 4.0 * f64::EPSILON * want,
                    "x = {x}"
                );
                assert_eq!(
                    p[l].to_bits(),
                    t.pressure(rho[l]).to_bits(),
                    "rho {}",
                    rho[l]
                );
                assert_eq!(
                    c[l].to_bits(),
                    t.sound_speed(rho[l]).to_bits(),
                    "rho {}",
                    rho[l]
                );
            }
        }
    }
}
