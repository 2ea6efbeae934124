//! The `model:` section: everything the rotordynamic model needs, in engineering units.

use serde::Deserialize;

use super::ConfigError;

/// The rotordynamic model's configuration (engineering units; see `config/default.yaml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// Shaft material, shared by both shafts.
    pub material: MaterialConfig,
    /// Proportional shaft damping coefficient γ in C = γ·K [s].
    pub shaft_damping_gamma_s: f64,
    /// The pinion shaft (driver).
    pub pinion: ShaftConfig,
    /// The gear shaft (driven).
    pub gear: ShaftConfig,
    /// Gear-pair geometry and arrangement.
    pub gear_pair: GearPairConfig,
    /// The tooth mesh.
    pub mesh: MeshConfig,
    /// The journal bearings.
    pub bearings: Vec<BearingConfig>,
    /// The response point (the paper's "node 11").
    pub monitored: MonitoredConfig,
    /// Largest element length after refinement [mm].
    pub max_element_length_mm: f64,
}

/// Isotropic linear-elastic shaft material.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialConfig {
    /// Young's modulus [GPa].
    pub youngs_modulus_gpa: f64,
    /// Poisson's ratio [-].
    pub poisson_ratio: f64,
    /// Density [kg/m³].
    pub density_kg_m3: f64,
}

/// One stepped shaft: solid cylindrical segments from left to right (paper Table 1).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShaftConfig {
    /// Number of teeth of the gear member on this shaft.
    pub teeth: u32,
    /// Face width of the herringbone member (both helices and the gap) [mm].
    pub face_width_mm: f64,
    /// Segment outer diameters [mm].
    pub diameters_mm: Vec<f64>,
    /// Segment lengths [mm].
    pub lengths_mm: Vec<f64>,
    /// The two helix segments (1-based), left then right.
    pub helix_segments: [usize; 2],
}

/// Which shaft a bearing or monitored point sits on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShaftName {
    /// The pinion (driver) shaft.
    Pinion,
    /// The gear (driven) shaft.
    Gear,
}

/// Sense of rotation of the pinion about +z.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rotation {
    /// Counter-clockwise about +z (positive spin vector +z).
    Ccw,
    /// Clockwise about +z.
    Cw,
}

/// Gear-pair geometry (paper Table 1) and its placement.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GearPairConfig {
    /// Normal module [mm].
    pub normal_module_mm: f64,
    /// Normal pressure angle [°].
    pub normal_pressure_angle_deg: f64,
    /// Helix angle at the pitch circle [°].
    pub helix_angle_deg: f64,
    /// Direction of the pinion → gear centre line, from +x toward +y [°].
    pub centre_line_angle_deg: f64,
    /// Pinion sense of rotation.
    pub pinion_rotation: Rotation,
}

/// How the herringbone mesh is represented.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeshModel {
    /// Two opposite-hand helical meshes at the helix centres, each with half the stiffness and damping.
    Herringbone,
    /// One helical mesh with the full stiffness midway between the helix centres (paper Eq. 5).
    SingleHelical,
}

/// Where a mesh attaches to its shafts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactNodes {
    /// Nodes are added at the helix centres (and their midpoint) and the meshes attach there.
    #[default]
    HelixCentres,
    /// No node is added: each mesh attaches at the existing node nearest its contact point
    /// (segment boundaries, bearings, the monitored point, refinement), through a rigid arm to the
    /// contact point. A plain shaft layout, as ROSS builds it, is reproduced node for node.
    Nearest,
}

/// The tooth mesh.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshConfig {
    /// Herringbone (two meshes) or a single helical mesh.
    pub model: MeshModel,
    /// Where the meshes attach: added helix-centre nodes (default) or the nearest existing node.
    #[serde(default)]
    pub contact_nodes: ContactNodes,
    /// Total normal mesh stiffness [N/mm].
    pub stiffness_n_per_mm: f64,
    /// Mesh damping, given or derived.
    pub damping: MeshDampingConfig,
}

/// Mesh damping: a damping ratio on the equivalent torsional mass, or a coefficient.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum MeshDampingConfig {
    /// c = 2ζ·sqrt(k·m_e) with m_e = J_p J_g / (J_p r_bg² + J_g r_bp²) [-].
    DampingRatio(f64),
    /// Total mesh damping coefficient [N·s/mm].
    NsPerMm(f64),
}

/// A 2×2 coefficient block on (x, y): row = force direction, column = displacement direction.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Coeff2 {
    /// xx entry.
    pub xx: f64,
    /// xy entry (force x per displacement y).
    pub xy: f64,
    /// yx entry.
    pub yx: f64,
    /// yy entry.
    pub yy: f64,
}

/// Bearing stiffness and damping at one operating point.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BearingPointConfig {
    /// Stiffness [N/mm].
    pub k_n_per_mm: Coeff2,
    /// Damping [N·s/mm].
    pub c_ns_per_mm: Coeff2,
}

/// One row of a speed-dependent bearing table.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BearingTableRow {
    /// Shaft speed of this row [r/min].
    pub speed_rpm: f64,
    /// Stiffness [N/mm].
    pub k_n_per_mm: Coeff2,
    /// Damping [N·s/mm].
    pub c_ns_per_mm: Coeff2,
}

/// Bearing coefficients: constant, or tabulated over speed (linear interpolation, held at the ends).
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum BearingCoefficientsConfig {
    /// One set for all speeds (the paper's Table 2).
    Constant(BearingPointConfig),
    /// Rows in increasing speed.
    Table(Vec<BearingTableRow>),
}

/// One journal bearing.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BearingConfig {
    /// Display name, e.g. "bearing 1".
    pub name: String,
    /// Shaft carrying the journal.
    pub shaft: ShaftName,
    /// Axial position from the shaft's left end [mm].
    pub z_mm: f64,
    /// Stiffness and damping.
    pub coefficients: BearingCoefficientsConfig,
}

/// The monitored response point.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonitoredConfig {
    /// Display label, e.g. "node 11".
    pub label: String,
    /// Shaft carrying the point.
    pub shaft: ShaftName,
    /// Axial position from the shaft's left end [mm].
    pub z_mm: f64,
}

fn positive(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(field, v, "must be finite and > 0"))
    }
}

fn finite(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::invalid(field, v, "must be finite"))
    }
}

fn finite_coeff(field: &str, c: &Coeff2) -> Result<(), ConfigError> {
    for (k, v) in [("xx", c.xx), ("xy", c.xy), ("yx", c.yx), ("yy", c.yy)] {
        finite(&format!("{field}.{k}"), v)?;
    }
    Ok(())
}

impl ShaftConfig {
    /// Total length [mm].
    pub fn length_mm(&self) -> f64 {
        self.lengths_mm.iter().sum()
    }

    fn validate(&self, name: &str) -> Result<(), ConfigError> {
        if self.teeth == 0 {
            return Err(ConfigError::invalid(
                format!("{name}.teeth"),
                0,
                "must be ≥ 1",
            ));
        }
        positive(&format!("{name}.face_width_mm"), self.face_width_mm)?;
        if self.diameters_mm.is_empty() {
            return Err(ConfigError::invalid(
                format!("{name}.diameters_mm"),
                "[]",
                "needs at least one segment",
            ));
        }
        if self.diameters_mm.len() != self.lengths_mm.len() {
            return Err(ConfigError::invalid(
                format!("{name}.lengths_mm"),
                format!("{} entries", self.lengths_mm.len()),
                format!(
                    "must match diameters_mm ({} entries)",
                    self.diameters_mm.len()
                ),
            ));
        }
        for (i, &d) in self.diameters_mm.iter().enumerate() {
            positive(&format!("{name}.diameters_mm[{i}]"), d)?;
        }
        for (i, &l) in self.lengths_mm.iter().enumerate() {
            positive(&format!("{name}.lengths_mm[{i}]"), l)?;
        }
        let n = self.diameters_mm.len();
        for (i, &s) in self.helix_segments.iter().enumerate() {
            if s == 0 || s > n {
                return Err(ConfigError::invalid(
                    format!("{name}.helix_segments[{i}]"),
                    s,
                    format!("no such segment (1-based, shaft has {n})"),
                ));
            }
        }
        if self.helix_segments[0] >= self.helix_segments[1] {
            return Err(ConfigError::invalid(
                format!("{name}.helix_segments"),
                format!("{:?}", self.helix_segments),
                "must be two different segments, left one first",
            ));
        }
        Ok(())
    }
}

impl ModelConfig {
    /// The shaft section by name.
    pub fn shaft(&self, s: ShaftName) -> &ShaftConfig {
        match s {
            ShaftName::Pinion => &self.pinion,
            ShaftName::Gear => &self.gear,
        }
    }

    /// Checks every number; the error names the field and the value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let m = &self.material;
        positive("model.material.youngs_modulus_gpa", m.youngs_modulus_gpa)?;
        positive("model.material.density_kg_m3", m.density_kg_m3)?;
        if !(m.poisson_ratio.is_finite() && m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5) {
            return Err(ConfigError::invalid(
                "model.material.poisson_ratio",
                m.poisson_ratio,
                "must lie in (-1, 0.5)",
            ));
        }
        if !(self.shaft_damping_gamma_s.is_finite() && self.shaft_damping_gamma_s >= 0.0) {
            return Err(ConfigError::invalid(
                "model.shaft_damping_gamma_s",
                self.shaft_damping_gamma_s,
                "must be finite and ≥ 0",
            ));
        }
        self.pinion.validate("model.pinion")?;
        self.gear.validate("model.gear")?;

        let g = &self.gear_pair;
        positive("model.gear_pair.normal_module_mm", g.normal_module_mm)?;
        for (f, v) in [
            (
                "model.gear_pair.normal_pressure_angle_deg",
                g.normal_pressure_angle_deg,
            ),
            ("model.gear_pair.helix_angle_deg", g.helix_angle_deg),
        ] {
            if !(v.is_finite() && (0.0..90.0).contains(&v)) {
                return Err(ConfigError::invalid(f, v, "must lie in [0, 90) °"));
            }
        }
        if g.normal_pressure_angle_deg == 0.0 {
            return Err(ConfigError::invalid(
                "model.gear_pair.normal_pressure_angle_deg",
                0,
                "must be > 0",
            ));
        }
        finite(
            "model.gear_pair.centre_line_angle_deg",
            g.centre_line_angle_deg,
        )?;

        positive(
            "model.mesh.stiffness_n_per_mm",
            self.mesh.stiffness_n_per_mm,
        )?;
        match self.mesh.damping {
            MeshDampingConfig::DampingRatio(z) if !(z.is_finite() && z >= 0.0) => {
                return Err(ConfigError::invalid(
                    "model.mesh.damping.damping_ratio",
                    z,
                    "must be finite and ≥ 0",
                ));
            }
            MeshDampingConfig::NsPerMm(c) if !(c.is_finite() && c >= 0.0) => {
                return Err(ConfigError::invalid(
                    "model.mesh.damping.ns_per_mm",
                    c,
                    "must be finite and ≥ 0",
                ));
            }
            _ => {}
        }

        if self.bearings.is_empty() {
            return Err(ConfigError::invalid(
                "model.bearings",
                "[]",
                "needs at least one bearing",
            ));
        }
        for (i, b) in self.bearings.iter().enumerate() {
            let f = format!("model.bearings[{i}]");
            self.check_position(&format!("{f}.z_mm"), b.shaft, b.z_mm)?;
            match &b.coefficients {
                BearingCoefficientsConfig::Constant(p) => {
                    finite_coeff(
                        &format!("{f}.coefficients.constant.k_n_per_mm"),
                        &p.k_n_per_mm,
                    )?;
                    finite_coeff(
                        &format!("{f}.coefficients.constant.c_ns_per_mm"),
                        &p.c_ns_per_mm,
                    )?;
                }
                BearingCoefficientsConfig::Table(rows) => {
                    if rows.is_empty() {
                        return Err(ConfigError::invalid(
                            format!("{f}.coefficients.table"),
                            "[]",
                            "needs at least one row",
                        ));
                    }
                    for (j, r) in rows.iter().enumerate() {
                        let rf = format!("{f}.coefficients.table[{j}]");
                        if !(r.speed_rpm.is_finite() && r.speed_rpm >= 0.0) {
                            return Err(ConfigError::invalid(
                                format!("{rf}.speed_rpm"),
                                r.speed_rpm,
                                "must be finite and ≥ 0",
                            ));
                        }
                        if j > 0 && r.speed_rpm <= rows[j - 1].speed_rpm {
                            return Err(ConfigError::invalid(
                                format!("{rf}.speed_rpm"),
                                r.speed_rpm,
                                format!(
                                    "rows must increase in speed (previous {})",
                                    rows[j - 1].speed_rpm
                                ),
                            ));
                        }
                        finite_coeff(&format!("{rf}.k_n_per_mm"), &r.k_n_per_mm)?;
                        finite_coeff(&format!("{rf}.c_ns_per_mm"), &r.c_ns_per_mm)?;
                    }
                }
            }
        }
        self.check_position(
            "model.monitored.z_mm",
            self.monitored.shaft,
            self.monitored.z_mm,
        )?;
        positive("model.max_element_length_mm", self.max_element_length_mm)?;
        super::budget::check_model(self)
    }

    fn check_position(&self, field: &str, shaft: ShaftName, z_mm: f64) -> Result<(), ConfigError> {
        let len = self.shaft(shaft).length_mm();
        if z_mm.is_finite() && (0.0..=len).contains(&z_mm) {
            Ok(())
        } else {
            Err(ConfigError::invalid(
                field,
                z_mm,
                format!("no such position on the {shaft:?} shaft (0 to {len} mm)"),
            ))
        }
    }
}
