//! The adapter between the rotor model (and its configuration) and the response layer.

use std::sync::Arc;

use crate::config::model::{MeshDampingConfig, ShaftName};
use crate::config::response::{Direction, ExcitationConfig};
use crate::model::assembly::{Dof, Rotor};
use crate::units;

use super::excitation::Excitation;
use super::system::{MeshDampingScaling, MeshTerm, ParametricSystem, SupportTerm};

impl From<&MeshDampingConfig> for MeshDampingScaling {
    fn from(cfg: &MeshDampingConfig) -> Self {
        match cfg {
            MeshDampingConfig::DampingRatio(_) => Self::SqrtOfStiffness,
            MeshDampingConfig::NsPerMm(_) => Self::Constant,
        }
    }
}

impl From<Direction> for Dof {
    fn from(d: Direction) -> Self {
        match d {
            Direction::X => Dof::X,
            Direction::Y => Dof::Y,
            Direction::Z => Dof::Z,
            Direction::ThetaX => Dof::ThetaX,
            Direction::ThetaY => Dof::ThetaY,
            Direction::ThetaZ => Dof::ThetaZ,
        }
    }
}

impl ParametricSystem {
    /// The rotor's matrices with its meshes and bearings as low-rank terms. The reference speed is
    /// the pinion's; `scaling` says how mesh damping follows mesh stiffness.
    pub fn from_rotor(rotor: &Rotor, scaling: MeshDampingScaling) -> Self {
        Self {
            mass: rotor.mass.clone(),
            stiffness: rotor.shaft_stiffness.clone(),
            damping: rotor.shaft_damping.clone(),
            gyroscopic: rotor.gyroscopic.clone(),
            meshes: rotor
                .meshes
                .iter()
                .map(|m| MeshTerm {
                    dofs: m.dofs,
                    v: m.v,
                    stiffness: m.stiffness,
                    damping: m.damping,
                })
                .collect(),
            supports: rotor
                .bearings
                .iter()
                .map(|b| {
                    let coefficients = b.coefficients.clone();
                    SupportTerm {
                        name: b.name.clone(),
                        dofs: b.dofs,
                        law: Arc::new(move |speed| coefficients.at(speed)),
                    }
                })
                .collect(),
            mesh_damping_scaling: scaling,
            node_speed_ratio: rotor
                .nodes
                .iter()
                .map(|n| rotor.spin_ratio(n.shaft))
                .collect(),
        }
    }
}

/// The global node of `shaft` nearest to axial position `z` [m].
pub fn nearest_node(rotor: &Rotor, shaft: ShaftName, z: f64) -> usize {
    rotor
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.shaft == shaft)
        .min_by(|(_, a), (_, b)| (a.z - z).abs().total_cmp(&(b.z - z).abs()))
        .map(|(i, _)| i)
        .expect("every shaft has nodes")
}

/// The load case of a configuration, in SI.
pub fn excitation_from_config(cfg: &ExcitationConfig, rotor: &Rotor) -> Excitation {
    match *cfg {
        ExcitationConfig::TransmissionError {
            amplitude_um,
            order,
        } => Excitation::TransmissionError {
            amplitude: units::um(amplitude_um),
            order,
        },
        ExcitationConfig::Unbalance {
            shaft,
            z_mm,
            moment_g_mm,
            phase_deg,
        } => Excitation::Unbalance {
            node: nearest_node(rotor, shaft, units::mm(z_mm)),
            moment: units::g_mm(moment_g_mm),
            phase: units::deg(phase_deg),
        },
    }
}

/// The rotor of a configuration with its parametric system, its load case and the monitored DOF:
/// what every analysis of the configured machine starts from.
#[derive(Debug, Clone)]
pub struct RotorSetup {
    /// The assembled rotor.
    pub rotor: Rotor,
    /// Its matrices with meshes and bearings as low-rank terms.
    pub system: ParametricSystem,
    /// The configured load case (SI).
    pub excitation: Excitation,
    /// Global DOF of the monitored point in the configured output direction.
    pub monitored_dof: usize,
}

impl RotorSetup {
    /// Builds the rotor, the parametric system and the load of `cfg`.
    pub fn from_config(cfg: &crate::config::Config) -> Result<Self, crate::model::ModelError> {
        let rotor = Rotor::from_config(&cfg.model)?;
        let system = ParametricSystem::from_rotor(&rotor, (&cfg.model.mesh.damping).into());
        let excitation = excitation_from_config(&cfg.response.excitation, &rotor);
        let monitored_dof = rotor.dof(rotor.monitored.node, cfg.response.output_direction.into());
        Ok(Self {
            rotor,
            system,
            excitation,
            monitored_dof,
        })
    }

    /// Sets the order of a transmission-error load (ω = order·Ω); an unbalance is synchronous and
    /// takes none.
    pub fn with_order(mut self, order: f64) -> Result<Self, super::ResponseError> {
        match &mut self.excitation {
            Excitation::TransmissionError { order: o, .. } => *o = order,
            Excitation::Unbalance { .. } => {
                return Err(super::ResponseError::OrderForUnbalance { order })
            }
        }
        self.excitation.validate(&self.system)?;
        Ok(self)
    }
}
