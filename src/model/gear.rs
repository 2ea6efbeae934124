//! Involute helical gear-pair geometry (docs/design.md §Model, paper Table 1).

use crate::config::model::GearPairConfig;
use crate::units;

/// Geometry of a helical (or herringbone) gear pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearPair {
    /// Pinion teeth.
    pub teeth_pinion: u32,
    /// Gear teeth.
    pub teeth_gear: u32,
    /// Normal module [m].
    pub normal_module: f64,
    /// Normal pressure angle α_n [rad].
    pub normal_pressure_angle: f64,
    /// Helix angle at the pitch circle β [rad].
    pub helix_angle: f64,
}

impl GearPair {
    /// From the configuration and the two tooth counts.
    pub fn from_config(c: &GearPairConfig, teeth_pinion: u32, teeth_gear: u32) -> Self {
        Self {
            teeth_pinion,
            teeth_gear,
            normal_module: units::mm(c.normal_module_mm),
            normal_pressure_angle: units::deg(c.normal_pressure_angle_deg),
            helix_angle: units::deg(c.helix_angle_deg),
        }
    }

    /// Transverse pressure angle α_t = atan(tan α_n / cos β) [rad].
    pub fn transverse_pressure_angle(&self) -> f64 {
        (self.normal_pressure_angle.tan() / self.helix_angle.cos()).atan()
    }

    /// Base helix angle β_b = atan(tan β · cos α_t) [rad].
    pub fn base_helix_angle(&self) -> f64 {
        (self.helix_angle.tan() * self.transverse_pressure_angle().cos()).atan()
    }

    /// Pitch radius r = m_n z / (2 cos β) of a member with `teeth` teeth [m].
    pub fn pitch_radius(&self, teeth: u32) -> f64 {
        self.normal_module * teeth as f64 / (2.0 * self.helix_angle.cos())
    }

    /// Base radius r_b = r cos α_t [m].
    pub fn base_radius(&self, teeth: u32) -> f64 {
        self.pitch_radius(teeth) * self.transverse_pressure_angle().cos()
    }

    /// Pinion pitch radius [m].
    pub fn pitch_radius_pinion(&self) -> f64 {
        self.pitch_radius(self.teeth_pinion)
    }

    /// Gear pitch radius [m].
    pub fn pitch_radius_gear(&self) -> f64 {
        self.pitch_radius(self.teeth_gear)
    }

    /// Centre distance r_p + r_g [m].
    pub fn centre_distance(&self) -> f64 {
        self.pitch_radius_pinion() + self.pitch_radius_gear()
    }

    /// Speed ratio gear/pinion z_p/z_g (magnitude) [-].
    pub fn ratio(&self) -> f64 {
        self.teeth_pinion as f64 / self.teeth_gear as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    /// docs/design.md §Model's worked numbers.
    #[test]
    fn paper_geometry() {
        let cfg = Config::default_builtin().model;
        let g = GearPair::from_config(&cfg.gear_pair, 46, 93);
        assert!((units::to_deg(g.transverse_pressure_angle()) - 26.93).abs() < 0.01);
        assert!((units::to_mm(g.pitch_radius_pinion()) - 175.40).abs() < 0.01);
        assert!((units::to_mm(g.pitch_radius_gear()) - 354.62).abs() < 0.01);
        assert!((units::to_mm(g.base_radius(46)) - 156.38).abs() < 0.01);
        assert!((units::to_mm(g.base_radius(93)) - 316.16).abs() < 0.01);
        assert!((units::to_deg(g.base_helix_angle()) - 21.08).abs() < 0.01);
    }
}
