//! Linear isotropic elastic materials: presets by name, validation, Lamé parameters, and the
//! per-region material map used by the assembly.

use std::collections::BTreeMap;

/// A linear isotropic elastic material in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio ν, dimensionless (−1 < ν < 0.5).
    pub poisson_ratio: f64,
    /// Mass density ρ, kg/m³.
    pub density: f64,
}

/// Names and values of the built-in material presets (E in Pa, ν, ρ in kg/m³).
pub const PRESETS: [(&str, Material); 3] = [
    (
        "steel",
        Material {
            youngs_modulus: 2.1e11,
            poisson_ratio: 0.3,
            density: 7850.0,
        },
    ),
    (
        "aluminium",
        Material {
            youngs_modulus: 7.0e10,
            poisson_ratio: 0.33,
            density: 2700.0,
        },
    ),
    (
        "titanium",
        Material {
            youngs_modulus: 1.1e11,
            poisson_ratio: 0.34,
            density: 4430.0,
        },
    ),
];

/// Why a material could not be made or is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MaterialError {
    /// The preset name is not known.
    #[error("unknown material preset '{name}': valid names are {valid}; or give E, nu and rho explicitly")]
    UnknownPreset {
        /// The name that was asked for.
        name: String,
        /// Comma-separated list of valid preset names.
        valid: String,
    },
    /// A material parameter is out of its physical range.
    #[error("invalid material: {parameter} = {value} ({requirement})")]
    OutOfRange {
        /// Which parameter (`E`, `nu` or `rho`).
        parameter: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        requirement: &'static str,
    },
}

impl Material {
    /// The preset called `name` (`steel`, `aluminium`, `titanium`; case-insensitive;
    /// `aluminum` is accepted for `aluminium`).
    pub fn preset(name: &str) -> Result<Material, MaterialError> {
        let key = name.trim().to_ascii_lowercase();
        let key = if key == "aluminum" {
            "aluminium".to_string()
        } else {
            key
        };
        PRESETS
            .iter()
            .find(|(n, _)| *n == key)
            .map(|(_, m)| *m)
            .ok_or_else(|| MaterialError::UnknownPreset {
                name: name.to_string(),
                valid: PRESETS
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// Check E > 0, −1 < ν < 0.5, ρ > 0, all finite.
    pub fn validate(&self) -> Result<(), MaterialError> {
        let e = self.youngs_modulus;
        if !(e.is_finite() && e > 0.0) {
            return Err(MaterialError::OutOfRange {
                parameter: "E",
                value: e,
                requirement: "Young's modulus must be finite and > 0, in Pa",
            });
        }
        let nu = self.poisson_ratio;
        if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
            return Err(MaterialError::OutOfRange {
                parameter: "nu",
                value: nu,
                requirement: "Poisson's ratio must satisfy -1 < nu < 0.5",
            });
        }
        let rho = self.density;
        if !(rho.is_finite() && rho > 0.0) {
            return Err(MaterialError::OutOfRange {
                parameter: "rho",
                value: rho,
                requirement: "density must be finite and > 0, in kg/m^3",
            });
        }
        Ok(())
    }

    /// First Lamé parameter λ = Eν / ((1+ν)(1−2ν)), Pa.
    pub fn lame_lambda(&self) -> f64 {
        let (e, nu) = (self.youngs_modulus, self.poisson_ratio);
        e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
    }

    /// Shear modulus (second Lamé parameter) μ = E / (2(1+ν)), Pa.
    pub fn lame_mu(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Cauchy stress σ = λ tr(ε) I + 2μ ε (Pa) of a symmetric strain ε (dimensionless).
    pub fn stress(&self, strain: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
        let (lambda, mu) = (self.lame_lambda(), self.lame_mu());
        let tr = strain[0][0] + strain[1][1] + strain[2][2];
        let mut s = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                s[i][j] = 2.0 * mu * strain[i][j] + if i == j { lambda * tr } else { 0.0 };
            }
        }
        s
    }
}

/// Materials of a mesh: one default and optional overrides per volume region
/// (physical volume group name).
#[derive(Debug, Clone, PartialEq)]
pub struct Materials {
    /// Material of every region without an override.
    pub default: Material,
    /// Region name → material.
    pub per_region: BTreeMap<String, Material>,
}

impl Materials {
    /// The same material everywhere.
    pub fn uniform(material: Material) -> Materials {
        Materials {
            default: material,
            per_region: BTreeMap::new(),
        }
    }

    /// Add (or replace) the material of region `region`.
    pub fn with_region(mut self, region: impl Into<String>, material: Material) -> Materials {
        self.per_region.insert(region.into(), material);
        self
    }

    /// The material of region `region` (its override, else the default).
    pub fn for_region(&self, region: &str) -> &Material {
        self.per_region.get(region).unwrap_or(&self.default)
    }

    /// Validate the default and every override; the error names the region.
    pub fn validate(&self) -> Result<(), (Option<String>, MaterialError)> {
        self.default.validate().map_err(|e| (None, e))?;
        for (name, m) in &self.per_region {
            m.validate().map_err(|e| (Some(name.clone()), e))?;
        }
        Ok(())
    }
}
