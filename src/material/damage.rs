//! Damage and failure of a material point (physics-notes §3.6; issue 4).
//!
//! - `fracture_strain` (the seed's criterion): D = eps_p / eps_f with the material's constant
//!   fracture strain (0.03 for A-2205); failure at D >= 1.
//! - `johnson_cook` (Johnson & Cook 1985, Eng. Fract. Mech. 21, eq. 2-3): cumulative damage
//!   D = sum d eps_p / eps_f(eta), eps_f = [D1 + D2 exp(D3 eta)][1 + D4 ln max(epsdot*, 1)]
//!   [1 + D5 T*], eta = mean stress / von Mises (triaxiality). No damage accumulates for
//!   eta < -1/3: the fit is not meant for strong compression (below -1/3 the fracture locus of
//!   Bao & Wierzbicki 2005 shows no fracture), a documented cut-off.

use super::johnson_cook::jc_failure_strain;
use super::library::SolidMaterial;
use super::tensor::SymTensor;
use serde::{Deserialize, Serialize};

/// Triaxiality below which no Johnson–Cook damage accumulates.
pub const TRIAXIALITY_CUTOFF: f64 = -1.0 / 3.0;

/// Damage criterion (case key `solid.damage.model`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DamageModel {
    /// No damage.
    #[default]
    None,
    /// D = eps_p / eps_f (material `fracture_strain`).
    FractureStrain,
    /// Johnson–Cook 1985 cumulative damage (material `jc_damage`).
    JohnsonCook,
}

/// Stress triaxiality eta = sigma_m / sigma_vm of a total stress (0 when the deviator
/// vanishes). Uniaxial tension: 1/3; pure shear: 0; uniaxial compression: -1/3.
pub fn triaxiality(sigma: &SymTensor) -> f64 {
    let vm = sigma.deviator().von_mises();
    if vm > 0.0 {
        sigma.mean() / vm
    } else {
        0.0
    }
}

impl DamageModel {
    /// Damage increment of a step with plastic strain increment d_eps_p under the total
    /// stress sigma at the plastic strain rate eps_dot_p (1/s).
    pub fn increment(
        self,
        m: &SolidMaterial,
        d_eps_p: f64,
        sigma: &SymTensor,
        eps_dot_p: f64,
    ) -> f64 {
        if d_eps_p <= 0.0 {
            return 0.0;
        }
        match self {
            DamageModel::None => 0.0,
            DamageModel::FractureStrain => d_eps_p / m.fracture_strain.unwrap_or(f64::INFINITY),
            DamageModel::JohnsonCook => {
                let Some(d) = m.jc_damage else { return 0.0 };
                let eta = triaxiality(sigma);
                if eta < TRIAXIALITY_CUTOFF {
                    return 0.0;
                }
                let eps_dot0 = m.strength.johnson_cook().map_or(1.0, |jc| jc.eps_dot0);
                let ef = jc_failure_strain(&d, eta, eps_dot_p / eps_dot0, 0.0);
                if ef > 0.0 {
                    d_eps_p / ef
                } else {
                    f64::INFINITY
                }
            }
        }
    }

    /// Checks that the material has the data this model needs; the message names the key.
    pub fn check(self, m: &SolidMaterial) -> Result<(), String> {
        match self {
            DamageModel::FractureStrain if m.fracture_strain.is_none() => {
                Err(format!("material `{}` has no fracture_strain", m.name))
            }
            DamageModel::JohnsonCook if m.jc_damage.is_none() => {
                Err(format!("material `{}` has no jc_damage", m.name))
            }
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::MaterialLibrary;

    #[test]
    fn triaxiality_of_tension_shear_compression() {
        let s = 100e6;
        let tension = SymTensor {
            rr: 0.0,
            zz: s,
            rz: 0.0,
            tt: 0.0,
        };
        let shear = SymTensor {
            rr: 0.0,
            zz: 0.0,
            rz: s,
            tt: 0.0,
        };
        let compression = SymTensor {
            rr: 0.0,
            zz: -s,
            rz: 0.0,
            tt: 0.0,
        };
        assert!((triaxiality(&tension) - 1.0 / 3.0).abs() < 1e-14);
        assert!(triaxiality(&shear).abs() < 1e-14);
        assert!((triaxiality(&compression) + 1.0 / 3.0).abs() < 1e-14);
    }

    /// Hand values of eps_f = D1 + D2 exp(D3 eta) for A-2205 (materials.md: D1 = 0.00086,
    /// D2 = 0.0591, D3 = -2.12; rate and thermal factors 1 at epsdot* <= 1, T* = 0).
    #[test]
    fn johnson_cook_fracture_strain_hand_values() {
        let lib = MaterialLibrary::builtin();
        let m = lib.get("a2205").unwrap();
        let d = m.jc_damage.unwrap();
        for (eta, hand) in [
            (-1.0 / 3.0, 0.00086 + 0.0591 * (2.12f64 / 3.0).exp()),
            (0.0, 0.00086 + 0.0591),
            (1.0 / 3.0, 0.00086 + 0.0591 * (-2.12f64 / 3.0).exp()),
            (1.0, 0.00086 + 0.0591 * (-2.12f64).exp()),
        ] {
            let ef = jc_failure_strain(&d, eta, 1.0, 0.0);
            assert!((ef - hand).abs() < 1e-15, "eta {eta}: {ef} vs {hand}");
        }
        let ef13 = jc_failure_strain(&d, 1.0 / 3.0, 1.0, 0.0);
        assert!((ef13 - 0.03).abs() < 5e-5, "eps_f(1/3) = {ef13}");
        // below the cut-off nothing accumulates; in tension it does
        let comp = SymTensor {
            rr: -500e6,
            zz: -900e6,
            rz: 0.0,
            tt: -500e6,
        };
        assert!(triaxiality(&comp) < TRIAXIALITY_CUTOFF);
        assert_eq!(DamageModel::JohnsonCook.increment(m, 1e-3, &comp, 1.0), 0.0);
        let ten = SymTensor {
            rr: 0.0,
            zz: 500e6,
            rz: 0.0,
            tt: 0.0,
        };
        let inc = DamageModel::JohnsonCook.increment(m, 1e-3, &ten, 1.0);
        assert!((inc - 1e-3 / ef13).abs() < 1e-12);
        assert!(
            (DamageModel::FractureStrain.increment(m, 1e-3, &ten, 1.0) - 1e-3 / 0.03).abs() < 1e-15
        );
    }
}
