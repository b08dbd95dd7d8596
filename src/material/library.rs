//! Solid materials by name: the built-in library (materials/library.toml, data from the design
//! note materials.md) plus user files that add or override entries.
//!
//! Elastic constants: K = E/(3(1 - 2 nu)), G = E/(2(1 + nu)), longitudinal speed
//! c_L = sqrt((K + 4G/3)/rho0) (physics-notes §3.4; used in CFL and artificial viscosity).

use super::johnson_cook::JohnsonCook;
use super::plasticity::Strength;
use crate::messages::{flatten_toml_error, one_line};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The built-in library text.
pub const BUILTIN_LIBRARY: &str = include_str!("../../materials/library.toml");

/// A bad material file or name: one line naming the material, the key and the value.
#[derive(Debug, thiserror::Error)]
pub enum MaterialError {
    /// The file could not be read.
    #[error("cannot read material file {path}: {cause}")]
    Io {
        /// File.
        path: String,
        /// Cause (in the message, not chained as a source: it would print twice).
        cause: std::io::Error,
    },
    /// TOML syntax, unknown key or wrong type (the parser's message, with line and column).
    #[error("{source_name}: {message}")]
    Parse {
        /// File or other source of the text.
        source_name: String,
        /// The parser's message flattened to one line.
        message: String,
    },
    /// A value out of range.
    #[error("material `{material}`: {message}")]
    Invalid {
        /// Material name.
        material: String,
        /// "key = value must be ...".
        message: String,
    },
    /// An error in a named source (file), wrapping one of the above.
    #[error("{source_name}: {error}")]
    InSource {
        /// File or other source of the text.
        source_name: String,
        /// The error.
        error: Box<MaterialError>,
    },
    /// A name not in the library.
    #[error("unknown material `{name}` (available: {available})")]
    Unknown {
        /// The name asked for.
        name: String,
        /// Comma-separated list of the names in the library.
        available: String,
    },
}

/// Volumetric law of a solid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum SolidEos {
    /// p = K (rho/rho0 - 1) (physics-notes §3.4; enough for |strain| ~ 1e-3).
    #[default]
    Linear,
    /// Mie–Grüneisen with a linear U_s = c0 + s u_p Hugoniot as reference, evaluated at zero
    /// specific internal energy (the energy term Gamma0 rho0 e is NEGLECTED):
    /// mu = rho/rho0 - 1; compression p = rho0 c0^2 mu [1 + (1 - Gamma0/2) mu]/[1 - (s - 1) mu]^2,
    /// tension p = rho0 c0^2 mu (the usual hydrocode form, e.g. LS-DYNA *EOS_GRUNEISEN with e = 0).
    MieGruneisen {
        /// Bulk sound speed c0 of the Hugoniot fit, m/s.
        c0: f64,
        /// Hugoniot slope s (dimensionless).
        s: f64,
        /// Grüneisen coefficient Gamma0 (dimensionless).
        gamma0: f64,
    },
}

/// A solid material (SI units).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SolidMaterial {
    /// Library name.
    pub name: String,
    /// Reference density rho0, kg/m^3.
    pub density: f64,
    /// Young's modulus E, Pa.
    pub young: f64,
    /// Poisson's ratio nu.
    pub poisson: f64,
    /// Strength model (elastic or Johnson–Cook J2 plasticity).
    pub strength: Strength,
    /// Volumetric law.
    pub eos: SolidEos,
    /// Constant failure strain (criterion 1, physics-notes §3.6), if any.
    pub fracture_strain: Option<f64>,
    /// Johnson–Cook (1985) damage constants D1..D5 (criterion 2), if any.
    pub jc_damage: Option<[f64; 5]>,
    /// Provenance note from the file (seed / standard / estimate per quantity).
    pub status: String,
}

/// Upper clamp on the compression mu = rho/rho0 - 1 fed to the Mie–Grüneisen denominator
/// [1 - (s - 1) mu]^2: stays below its pole mu = 1/(s - 1) (~2 for steels, far beyond any
/// cavitation load); the clamp only avoids a sign change in a diverged particle.
const MG_DENOMINATOR_FLOOR: f64 = 1e-3;

impl SolidMaterial {
    /// Bulk modulus K = E/(3(1 - 2 nu)), Pa.
    #[inline]
    pub fn bulk_modulus(&self) -> f64 {
        self.young / (3.0 * (1.0 - 2.0 * self.poisson))
    }

    /// Shear modulus G = E/(2(1 + nu)), Pa.
    #[inline]
    pub fn shear_modulus(&self) -> f64 {
        self.young / (2.0 * (1.0 + self.poisson))
    }

    /// Longitudinal (P-wave) speed c_L = sqrt((K + 4G/3)/rho0), m/s (physics-notes §3.4).
    #[inline]
    pub fn longitudinal_speed(&self) -> f64 {
        ((self.bulk_modulus() + 4.0 / 3.0 * self.shear_modulus()) / self.density).sqrt()
    }

    /// Shear-wave speed c_S = sqrt(G/rho0), m/s.
    #[inline]
    pub fn shear_speed(&self) -> f64 {
        (self.shear_modulus() / self.density).sqrt()
    }

    /// Acoustic impedance Z = rho0 c_L, Pa s/m (materials.md).
    #[inline]
    pub fn impedance(&self) -> f64 {
        self.density * self.longitudinal_speed()
    }

    /// Pressure p(rho), Pa, from the volumetric law (`SolidEos`): linear p = K (rho/rho0 - 1)
    /// (physics-notes §3.4) or Mie–Grüneisen at e = 0 (see `SolidEos::MieGruneisen`).
    #[inline]
    pub fn pressure(&self, rho: f64) -> f64 {
        let mu = rho / self.density - 1.0;
        match self.eos {
            SolidEos::Linear => self.bulk_modulus() * mu,
            SolidEos::MieGruneisen { c0, s, gamma0 } => {
                let k0 = self.density * c0 * c0;
                if mu <= 0.0 {
                    k0 * mu
                } else {
                    let den = (1.0 - (s - 1.0) * mu).max(MG_DENOMINATOR_FLOOR);
                    k0 * mu * (1.0 + (1.0 - 0.5 * gamma0) * mu) / (den * den)
                }
            }
        }
    }

    /// Checks every value; the error names the material, the key and the value.
    pub fn validate(&self) -> Result<(), MaterialError> {
        let bad = |message: String| {
            Err(MaterialError::Invalid {
                material: one_line(&self.name),
                message,
            })
        };
        if self.name.trim().is_empty() {
            return bad("the name must not be empty".into());
        }
        if !(self.density.is_finite() && self.density > 0.0) {
            return bad(format!("density = {} must be > 0", self.density));
        }
        if !(self.young.is_finite() && self.young > 0.0) {
            return bad(format!("young = {} must be > 0", self.young));
        }
        if !(self.poisson > -1.0 && self.poisson < 0.5) {
            return bad(format!("poisson = {} must be in (-1, 0.5)", self.poisson));
        }
        let c_l = self.longitudinal_speed();
        if !(c_l.is_finite() && c_l > 0.0) {
            return bad(format!(
                "density = {} and young = {} give the wave speed c_L = {c_l} m/s (must be finite and > 0)",
                self.density, self.young
            ));
        }
        if let Strength::JohnsonCook(jc) = &self.strength {
            if let Err(m) = jc.validate() {
                return bad(m);
            }
        }
        if let SolidEos::MieGruneisen { c0, s, gamma0 } = self.eos {
            if !(c0.is_finite() && c0 > 0.0) {
                return bad(format!("eos.c0 = {c0} must be > 0"));
            }
            if !(s.is_finite() && s >= 0.0) {
                return bad(format!("eos.s = {s} must be >= 0"));
            }
            if !(gamma0.is_finite() && gamma0 >= 0.0) {
                return bad(format!("eos.gamma0 = {gamma0} must be >= 0"));
            }
        }
        if let Some(ef) = self.fracture_strain {
            if !(ef.is_finite() && ef > 0.0) {
                return bad(format!("fracture_strain = {ef} must be > 0"));
            }
        }
        if let Some(d) = self.jc_damage {
            if let Some(i) = d.iter().position(|x| !x.is_finite()) {
                return bad(format!("jc_damage[{i}] = {} must be finite", d[i]));
            }
        }
        if self.status.trim().is_empty() {
            return bad(
                "status = \"\" must give the provenance (seed / standard / estimate)".into(),
            );
        }
        Ok(())
    }
}

/// One `[material.NAME]` table of a library file (keys documented in materials/library.toml).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialEntry {
    status: String,
    density: f64,
    young: f64,
    poisson: f64,
    #[serde(default)]
    johnson_cook: Option<JohnsonCook>,
    #[serde(default)]
    eos: SolidEos,
    #[serde(default)]
    fracture_strain: Option<f64>,
    #[serde(default)]
    jc_damage: Option<[f64; 5]>,
}

/// A library file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LibraryFile {
    #[serde(default)]
    material: BTreeMap<String, MaterialEntry>,
}

/// Solid materials by name.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialLibrary {
    materials: BTreeMap<String, SolidMaterial>,
}

impl MaterialLibrary {
    /// The built-in library (materials/library.toml, compiled in; its validity is a test).
    pub fn builtin() -> Self {
        match Self::from_toml_str(BUILTIN_LIBRARY, "materials/library.toml (built in)") {
            Ok(lib) => lib,
            // Not user input: the file ships with the code and `builtin_library_is_valid`
            // guards it.
            Err(e) => panic!("built-in material library is invalid: {e}"),
        }
    }

    /// Parses and validates a library from TOML text; `source_name` is used in messages.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Self, MaterialError> {
        let file: LibraryFile = toml::from_str(text).map_err(|e| MaterialError::Parse {
            source_name: source_name.to_string(),
            message: flatten_toml_error(&e.to_string()),
        })?;
        let mut materials = BTreeMap::new();
        for (name, e) in file.material {
            let m = SolidMaterial {
                name: name.clone(),
                density: e.density,
                young: e.young,
                poisson: e.poisson,
                strength: match e.johnson_cook {
                    Some(jc) => Strength::JohnsonCook(jc),
                    None => Strength::Elastic,
                },
                eos: e.eos,
                fracture_strain: e.fracture_strain,
                jc_damage: e.jc_damage,
                status: e.status,
            };
            m.validate().map_err(|err| MaterialError::InSource {
                source_name: source_name.to_string(),
                error: Box::new(err),
            })?;
            materials.insert(name, m);
        }
        Ok(MaterialLibrary { materials })
    }

    /// Reads a library file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, MaterialError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| MaterialError::Io {
            path: path.display().to_string(),
            cause: e,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// This library with the entries of `other` added; an entry of `other` replaces the one of
    /// the same name.
    pub fn merged(mut self, other: MaterialLibrary) -> Self {
        self.materials.extend(other.materials);
        self
    }

    /// Adds or replaces one material (validated).
    pub fn insert(&mut self, material: SolidMaterial) -> Result<(), MaterialError> {
        material.validate()?;
        self.materials.insert(material.name.clone(), material);
        Ok(())
    }

    /// The material of that name, or an error listing the available names.
    pub fn get(&self, name: &str) -> Result<&SolidMaterial, MaterialError> {
        self.materials
            .get(name)
            .ok_or_else(|| MaterialError::Unknown {
                name: one_line(name),
                available: one_line(&self.names().join(", ")),
            })
    }

    /// Material names, sorted.
    pub fn names(&self) -> Vec<&str> {
        self.materials.keys().map(String::as_str).collect()
    }

    /// All materials, sorted by name.
    pub fn iter(&self) -> impl Iterator<Item = &SolidMaterial> {
        self.materials.values()
    }

    /// Number of materials.
    pub fn len(&self) -> usize {
        self.materials.len()
    }

    /// True when the library has no material.
    pub fn is_empty(&self) -> bool {
        self.materials.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mie_gruneisen_reduces_to_linear_at_small_strain() {
        let mut m = MaterialLibrary::builtin().get("a2205").unwrap().clone();
        m.eos = SolidEos::MieGruneisen {
            c0: 4570.0,
            s: 1.49,
            gamma0: 1.93,
        };
        m.validate().unwrap();
        let k0 = m.density * 4570.0 * 4570.0;
        // dp/dmu at mu = 0 is rho0 c0^2 on both sides
        let h = 1e-7;
        let slope =
            (m.pressure(m.density * (1.0 + h)) - m.pressure(m.density * (1.0 - h))) / (2.0 * h);
        assert!((slope / k0 - 1.0).abs() < 1e-6);
        // mu = 0.1: rho0 c0^2 0.1 (1 + 0.035 * 1)/(1 - 0.049)^2 by hand
        let p = m.pressure(1.1 * m.density);
        let hand = k0 * 0.1 * (1.0 + (1.0 - 0.965) * 0.1) / (1.0 - 0.049f64).powi(2);
        assert!((p / hand - 1.0).abs() < 1e-12);
        assert_eq!(m.pressure(m.density), 0.0);
    }

    #[test]
    fn flatten_keeps_the_offending_line() {
        let e = MaterialLibrary::from_toml_str("[material.x]\ndensty = 1.0\n", "u.toml")
            .unwrap_err()
            .to_string();
        assert!(!e.contains('\n'), "{e}");
        assert!(e.starts_with("u.toml: ") && e.contains("densty"), "{e}");
    }
}
