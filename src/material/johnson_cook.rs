//! Johnson–Cook flow stress and failure strain.
//!
//! Strength (Johnson & Cook 1983, "A constitutive model and data for metals subjected to large
//! strains, high strain rates and high temperatures", 7th Int. Symp. Ballistics; physics-notes
//! §3.5): sigma_y = (A + B eps_p^n)(1 + C ln max(epsdot/epsdot0, 1))(1 - T*^m),
//! T* = (T - T_room)/(T_melt - T_room). The rate factor is floored at 1 (common practice,
//! physics-notes §3.5 item 4) and the thermal factor is applied only when `thermal` is set
//! (off by default: plastic strains ~1e-3 heat the cavitation target by < 1 K, §3.5 item 5).
//!
//! Failure (Johnson & Cook 1985, Eng. Fract. Mech. 21): eps_f = [D1 + D2 exp(D3 sigma*)]
//! [1 + D4 ln epsdot*][1 + D5 T*], sigma* = mean stress / von Mises (physics-notes §3.6).

use serde::{Deserialize, Serialize};

fn default_eps_dot0() -> f64 {
    1.0
}

fn default_t_room() -> f64 {
    293.15
}

/// Johnson–Cook strength parameters (SI: Pa, 1/s, K).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JohnsonCook {
    /// Initial yield stress A, Pa.
    pub a: f64,
    /// Hardening modulus B, Pa.
    pub b: f64,
    /// Hardening exponent n.
    pub n: f64,
    /// Strain-rate coefficient C (0: rate independent).
    pub c: f64,
    /// Reference strain rate epsdot0, 1/s (default 1).
    #[serde(default = "default_eps_dot0")]
    pub eps_dot0: f64,
    /// Thermal softening exponent m.
    pub m: f64,
    /// Room (reference) temperature T_room, K (default 293.15).
    #[serde(default = "default_t_room")]
    pub t_room: f64,
    /// Melting temperature T_melt, K.
    pub t_melt: f64,
    /// Apply the thermal factor (1 - T*^m) (default false).
    #[serde(default)]
    pub thermal: bool,
}

impl JohnsonCook {
    /// Elastic–perfectly-plastic special case: A = yield stress, B = C = 0 (thermal off;
    /// Spheral's one-step return, physics-notes §3.5, is its radial return).
    pub fn perfectly_plastic(yield_stress: f64) -> Self {
        JohnsonCook {
            a: yield_stress,
            b: 0.0,
            n: 1.0,
            c: 0.0,
            eps_dot0: 1.0,
            m: 1.0,
            t_room: default_t_room(),
            t_melt: 2.0 * default_t_room(),
            thermal: false,
        }
    }

    /// Strain hardening A + B eps_p^n (Johnson & Cook 1983), rate and thermal factors off;
    /// eps_p < 0 is treated as 0.
    #[inline]
    pub fn hardening_curve(&self, eps_p: f64) -> f64 {
        self.a + self.b * eps_p.max(0.0).powf(self.n)
    }

    /// d(A + B eps_p^n)/d eps_p = B n eps_p^(n-1); +infinity at eps_p = 0 for n < 1.
    #[inline]
    pub fn hardening_slope(&self, eps_p: f64) -> f64 {
        if self.b == 0.0 {
            0.0
        } else {
            self.b * self.n * eps_p.max(0.0).powf(self.n - 1.0)
        }
    }

    /// Rate factor 1 + C ln max(epsdot/epsdot0, 1) (Johnson & Cook 1983, floored at 1).
    #[inline]
    pub fn rate_factor(&self, eps_dot: f64) -> f64 {
        let x = eps_dot / self.eps_dot0;
        if x > 1.0 {
            1.0 + self.c * x.ln()
        } else {
            1.0
        }
    }

    /// d(rate factor)/d epsdot = C/epsdot above epsdot0, 0 below.
    #[inline]
    pub fn rate_factor_slope(&self, eps_dot: f64) -> f64 {
        if eps_dot / self.eps_dot0 > 1.0 {
            self.c / eps_dot
        } else {
            0.0
        }
    }

    /// Thermal factor 1 - T*^m, T* = (T - T_room)/(T_melt - T_room) clipped to [0, 1]
    /// (Johnson & Cook 1983); 1 when `thermal` is off.
    #[inline]
    pub fn thermal_factor(&self, temperature: f64) -> f64 {
        if !self.thermal {
            return 1.0;
        }
        let ts = (temperature - self.t_room) / (self.t_melt - self.t_room);
        if ts <= 0.0 {
            1.0
        } else if ts >= 1.0 {
            0.0
        } else {
            1.0 - ts.powf(self.m)
        }
    }

    /// sigma_y = (A + B eps_p^n)(1 + C ln max(epsdot/epsdot0, 1))(1 - T*^m) (Johnson & Cook 1983);
    /// thermal factor only when `thermal` (off by default).
    #[inline]
    pub fn flow_stress(&self, eps_p: f64, eps_dot_p: f64, temperature: f64) -> f64 {
        self.hardening_curve(eps_p) * self.rate_factor(eps_dot_p) * self.thermal_factor(temperature)
    }

    /// Partial derivatives (d sigma_y/d eps_p, d sigma_y/d epsdot_p) of `flow_stress`
    /// (product rule on Johnson & Cook 1983); the first is +infinity at eps_p = 0 for n < 1.
    #[inline]
    pub fn flow_stress_slopes(&self, eps_p: f64, eps_dot_p: f64, temperature: f64) -> (f64, f64) {
        let th = self.thermal_factor(temperature);
        let d_eps = self.hardening_slope(eps_p) * self.rate_factor(eps_dot_p) * th;
        let d_rate = self.hardening_curve(eps_p) * self.rate_factor_slope(eps_dot_p) * th;
        (d_eps, d_rate)
    }

    /// Checks A >= 0, B >= 0, n > 0, C >= 0, eps_dot0 > 0, m > 0, t_melt > t_room (all finite);
    /// the message names the key and the value, e.g. "johnson_cook.n = -1 must be > 0".
    pub fn validate(&self) -> Result<(), String> {
        let bad = |key: &str, v: f64, rule: &str| Err(format!("johnson_cook.{key} = {v} {rule}"));
        let nonneg = [("a", self.a), ("b", self.b), ("c", self.c)];
        for (k, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return bad(k, v, "must be finite and >= 0");
            }
        }
        let pos = [("n", self.n), ("eps_dot0", self.eps_dot0), ("m", self.m)];
        for (k, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return bad(k, v, "must be > 0");
            }
        }
        if !(self.t_room.is_finite() && self.t_room >= 0.0) {
            return bad("t_room", self.t_room, "must be a temperature >= 0 K");
        }
        if !(self.t_melt.is_finite() && self.t_melt > self.t_room) {
            return bad(
                "t_melt",
                self.t_melt,
                &format!("must be > johnson_cook.t_room = {}", self.t_room),
            );
        }
        Ok(())
    }
}

/// Johnson–Cook (1985) failure strain eps_f = [D1 + D2 exp(D3 sigma*)][1 + D4 ln epsdot*]
/// [1 + D5 T*] with triaxiality sigma* = mean stress / von Mises, epsdot* = epsdot/epsdot0
/// (floored at 1 like the strength rate term) and homologous temperature T* (physics-notes §3.6).
/// Damage D = sum d eps_p / eps_f; failure at D >= 1.
pub fn jc_failure_strain(d: &[f64; 5], triaxiality: f64, eps_dot_star: f64, t_star: f64) -> f64 {
    (d[0] + d[1] * (d[2] * triaxiality).exp())
        * (1.0 + d[3] * eps_dot_star.max(1.0).ln())
        * (1.0 + d[4] * t_star)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn a2205() -> JohnsonCook {
        JohnsonCook {
            a: 450e6,
            b: 1000e6,
            n: 0.4,
            c: 0.015,
            eps_dot0: 1.0,
            m: 1.0,
            t_room: 293.15,
            t_melt: 1723.0,
            thermal: false,
        }
    }

    #[test]
    fn flow_stress_values() {
        let jc = a2205();
        assert_eq!(jc.flow_stress(0.0, 0.0, 293.15), 450e6);
        // eps_p = 0.01: 450 + 1000 * 0.01^0.4 = 450 + 158.489 MPa
        let h = 450e6 + 1000e6 * 0.01f64.powf(0.4);
        assert!((jc.hardening_curve(0.01) - h).abs() < 1e-6);
        // rate 1e4 1/s: factor 1 + 0.015 ln 1e4 = 1.138155
        let f = 1.0 + 0.015 * 1e4f64.ln();
        assert!((jc.flow_stress(0.01, 1e4, 293.15) / h - f).abs() < 1e-14);
        // rates below epsdot0 do not soften
        assert_eq!(jc.flow_stress(0.01, 1e-3, 293.15), h);
        // thermal off by default; on: halfway to melt with m = 1 halves the stress
        assert_eq!(jc.flow_stress(0.0, 0.0, 1500.0), 450e6);
        let hot = JohnsonCook {
            thermal: true,
            ..jc
        };
        let t_half = 0.5 * (293.15 + 1723.0);
        assert!((hot.flow_stress(0.0, 0.0, t_half) / 225e6 - 1.0).abs() < 1e-12);
        assert_eq!(hot.flow_stress(0.0, 0.0, 2000.0), 0.0);
    }

    #[test]
    fn slopes_match_central_differences() {
        let jc = a2205();
        let (e, r) = (0.02, 3e3);
        let (de, dr) = jc.flow_stress_slopes(e, r, 300.0);
        let h = 1e-7;
        let fd_e = (jc.flow_stress(e + h, r, 300.0) - jc.flow_stress(e - h, r, 300.0)) / (2.0 * h);
        let fd_r = (jc.flow_stress(e, r + 1e-2, 300.0) - jc.flow_stress(e, r - 1e-2, 300.0)) / 2e-2;
        assert!((de / fd_e - 1.0).abs() < 1e-6, "{de} vs {fd_e}");
        assert!((dr / fd_r - 1.0).abs() < 1e-6, "{dr} vs {fd_r}");
        assert!(jc.flow_stress_slopes(0.0, 0.0, 300.0).0.is_infinite());
        assert_eq!(
            JohnsonCook::perfectly_plastic(1e8).hardening_slope(0.0),
            0.0
        );
    }

    #[test]
    fn validate_names_key_and_value() {
        assert!(a2205().validate().is_ok());
        assert!(JohnsonCook::perfectly_plastic(300e6).validate().is_ok());
        let e = JohnsonCook { n: -1.0, ..a2205() }.validate().unwrap_err();
        assert_eq!(e, "johnson_cook.n = -1 must be > 0");
        let e = JohnsonCook { a: -5.0, ..a2205() }.validate().unwrap_err();
        assert!(e.contains("johnson_cook.a = -5"), "{e}");
        let e = JohnsonCook {
            c: f64::NAN,
            ..a2205()
        }
        .validate()
        .unwrap_err();
        assert!(e.contains("johnson_cook.c = NaN"), "{e}");
        let e = JohnsonCook {
            t_melt: 200.0,
            ..a2205()
        }
        .validate()
        .unwrap_err();
        assert!(e.contains("johnson_cook.t_melt = 200"), "{e}");
    }

    #[test]
    fn a2205_damage_set_gives_seed_fracture_strain() {
        // materials.md: the 4340 shape scaled so that eps_f = 0.03 at triaxiality 1/3.
        let d = [0.00086, 0.0591, -2.12, 0.002, 0.61];
        let ef = jc_failure_strain(&d, 1.0 / 3.0, 1.0, 0.0);
        assert!((ef - 0.03).abs() < 1e-4, "{ef}");
    }
}
