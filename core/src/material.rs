//! Linear elastic isotropic material (thesis eq. 6.19, 17.55).

use serde::{Deserialize, Serialize};

/// Isotropic linear elastic material, with the density needed for mass and gravity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Elastic {
    /// Young's modulus `E` (Pa).
    pub young: f64,
    /// Poisson's ratio `ν`.
    pub poisson: f64,
    /// Mass density `ρ` (kg/m³; only mass matrices and gravity use it).
    #[serde(default)]
    pub density: f64,
}

impl Elastic {
    /// A validated material: `E > 0`, `−1 < ν < 0.5`, `ρ ≥ 0`, all finite.
    pub fn new(young: f64, poisson: f64, density: f64) -> Result<Self, String> {
        let m = Self {
            young,
            poisson,
            density,
        };
        m.validate()?;
        Ok(m)
    }

    /// Check that `E > 0`, `−1 < ν < 0.5` and `ρ ≥ 0`, all finite; the error names the offending constant.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.young.is_finite() && self.young > 0.0) {
            return Err(format!(
                "Young's modulus must be positive and finite, got {}",
                self.young
            ));
        }
        if !(self.poisson.is_finite() && self.poisson > -1.0 && self.poisson < 0.5) {
            return Err(format!(
                "Poisson's ratio must satisfy -1 < nu < 0.5 (0.5 is incompressible: plane-stress and \
                 3-D constitutive matrices are singular), got {}",
                self.poisson
            ));
        }
        if !(self.density.is_finite() && self.density >= 0.0) {
            return Err(format!(
                "density must be non-negative and finite, got {}",
                self.density
            ));
        }
        Ok(())
    }

    /// Plane-stress modulus `E / (1 − ν²)`.
    pub fn plane_stress_modulus(&self) -> f64 {
        self.young / (1.0 - self.poisson * self.poisson)
    }

    /// Shear modulus `G = E / (2 (1 + ν))`.
    pub fn shear_modulus(&self) -> f64 {
        self.young / (2.0 * (1.0 + self.poisson))
    }

    /// Lamé's first parameter `λ = E ν / ((1 + ν)(1 − 2ν))`.
    pub fn lame_lambda(&self) -> f64 {
        self.young * self.poisson / ((1.0 + self.poisson) * (1.0 - 2.0 * self.poisson))
    }
}
