//! Isotropic linear-elastic shaft material.

use crate::config::model::MaterialConfig;
use crate::units;

/// Isotropic linear-elastic material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus [Pa].
    pub youngs_modulus: f64,
    /// Poisson's ratio [-].
    pub poisson_ratio: f64,
    /// Density [kg/m³].
    pub density: f64,
}

impl Material {
    /// From the (validated) configuration.
    pub fn from_config(c: &MaterialConfig) -> Self {
        Self {
            youngs_modulus: units::gpa(c.youngs_modulus_gpa),
            poisson_ratio: c.poisson_ratio,
            density: c.density_kg_m3,
        }
    }

    /// Shear modulus G = E / (2(1+ν)) [Pa].
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Timoshenko shear coefficient of a solid circular section, κ = 6(1+ν)/(7+6ν) [-].
    pub fn shear_coefficient(&self) -> f64 {
        let nu = self.poisson_ratio;
        6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)
    }
}
