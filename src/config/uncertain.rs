//! The uncertain parameters: which they are, and the setting of each (a scale on the configured
//! nominal and a deviation coefficient). The vocabulary that the configuration, the surrogate, the
//! calibration and the node share, so it lives at the bottom, with the configuration
//! (docs/design.md §Layers).

/// An uncertain parameter: a factor on a configured nominal (dimensionless, 1 = as configured).
/// The three scales of the paper's study are the PCE inputs; the excitation level multiplies the
/// response, which is linear in the load, so the surrogate applies it in closed form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum UncertainParameter {
    /// The configured load (transmission-error amplitude or unbalance moment).
    Excitation,
    /// Mesh stiffness k_m of every mesh (mesh damping follows it when it is derived from it).
    MeshStiffness,
    /// All four 2×2 stiffness entries of every bearing.
    BearingStiffness,
    /// All four 2×2 damping entries of every bearing.
    BearingDamping,
}

impl UncertainParameter {
    /// The scales of the system, in the paper's order: the inputs of every PCE.
    pub const ALL: [Self; 3] = [
        Self::MeshStiffness,
        Self::BearingStiffness,
        Self::BearingDamping,
    ];

    /// Every parameter the node serves and calibrates: the excitation level, then the scales.
    pub const NODE: [Self; 4] = [
        Self::Excitation,
        Self::MeshStiffness,
        Self::BearingStiffness,
        Self::BearingDamping,
    ];

    /// Snake-case name, for reports and messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::Excitation => "excitation",
            Self::MeshStiffness => "mesh_stiffness",
            Self::BearingStiffness => "bearing_stiffness",
            Self::BearingDamping => "bearing_damping",
        }
    }

    /// The paper's symbol for its deviation coefficient.
    pub fn xi_symbol(self) -> &'static str {
        match self {
            Self::Excitation => "ξ_e",
            Self::MeshStiffness => "ξ_km",
            Self::BearingStiffness => "ξ_kb",
            Self::BearingDamping => "ξ_cb",
        }
    }
}

/// One uncertain parameter: uniform on [s·k₀(1 − ξ), s·k₀(1 + ξ)] around the configured nominal k₀.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSetting {
    /// Multiplies the configured nominal, > 0 [-].
    pub scale: f64,
    /// Deviation coefficient ξ, 0 < ξ < 1 (0 ≤ ξ for the excitation: a known load) [-].
    pub deviation: f64,
}

impl ParamSetting {
    /// Checks the domain; the error names the parameter, the field and the value.
    pub fn validate(&self, which: UncertainParameter) -> Result<(), ParamError> {
        let bad = |field: &'static str, value: f64, reason: &'static str| ParamError {
            which,
            field,
            value,
            reason,
        };
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return Err(bad("scale", self.scale, "must be finite and > 0"));
        }
        if which == UncertainParameter::Excitation {
            if !(self.deviation >= 0.0 && self.deviation < 1.0) {
                return Err(bad("deviation", self.deviation, "must satisfy 0 ≤ ξ < 1"));
            }
        } else if !(self.deviation > 0.0 && self.deviation < 1.0) {
            return Err(bad("deviation", self.deviation, "must satisfy 0 < ξ < 1"));
        }
        Ok(())
    }
}

/// An uncertain-parameter setting out of its domain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}.{field} = {value:?}: {reason}", which.name())]
pub struct ParamError {
    pub which: UncertainParameter,
    pub field: &'static str,
    pub value: f64,
    pub reason: &'static str,
}

/// The uncertain parameters a surrogate is built for: the excitation level and the three scales.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UncertainParams {
    pub excitation: ParamSetting,
    pub mesh_stiffness: ParamSetting,
    pub bearing_stiffness: ParamSetting,
    pub bearing_damping: ParamSetting,
}

impl UncertainParams {
    pub fn get(&self, k: UncertainParameter) -> ParamSetting {
        match k {
            UncertainParameter::Excitation => self.excitation,
            UncertainParameter::MeshStiffness => self.mesh_stiffness,
            UncertainParameter::BearingStiffness => self.bearing_stiffness,
            UncertainParameter::BearingDamping => self.bearing_damping,
        }
    }

    pub fn get_mut(&mut self, k: UncertainParameter) -> &mut ParamSetting {
        match k {
            UncertainParameter::Excitation => &mut self.excitation,
            UncertainParameter::MeshStiffness => &mut self.mesh_stiffness,
            UncertainParameter::BearingStiffness => &mut self.bearing_stiffness,
            UncertainParameter::BearingDamping => &mut self.bearing_damping,
        }
    }

    pub fn validate(&self) -> Result<(), ParamError> {
        UncertainParameter::NODE
            .iter()
            .try_for_each(|&k| self.get(k).validate(k))
    }
}
