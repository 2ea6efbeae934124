//! The adapter between the rotor model (and its configuration) and the response layer.

use std::sync::Arc;

use crate::config::model::{MeshDampingConfig, ShaftName};
use crate::config::response::{Direction, ExcitationConfig};
use crate::config::tracking::{ChannelConfig, ChannelExcitation, SensorDirection};
use crate::model::assembly::{Dof, Rotor};
use crate::sample::Quantity;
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

    /// The rotor of `cfg` with the load and output of the tracked channel `channel`: the global
    /// node of its sensor, what the sensor measures, and a second load at the same frequency if
    /// the channel has one.
    pub fn for_channel(
        cfg: &crate::config::Config,
        channel: &ChannelConfig,
    ) -> Result<ChannelSetup, ChannelSetupError> {
        let field = |k: &str| format!("tracking.channels[{}].{k}", channel.name);
        let sensor = cfg
            .tracking
            .sensor(&channel.sensor)
            .ok_or_else(|| ChannelSetupError {
                field: field("sensor"),
                value: channel.sensor.clone(),
                reason: "is not one of tracking.sensors".into(),
            })?;
        let mut setup = Self::from_config(cfg).map_err(|e| ChannelSetupError {
            field: "model".into(),
            value: String::new(),
            reason: e.to_string(),
        })?;
        let mut extra = None;
        setup.excitation = match channel.excitation {
            ChannelExcitation::Configured => setup.excitation,
            ChannelExcitation::TransmissionError { amplitude_um } => {
                Excitation::TransmissionError {
                    amplitude: units::um(amplitude_um),
                    order: channel.order,
                }
            }
            ChannelExcitation::ConfiguredWithUnbalance {
                shaft,
                z_mm,
                moment_g_mm,
                phase_deg,
            } => {
                extra = Some(Excitation::Unbalance {
                    node: nearest_node(&setup.rotor, shaft, units::mm(z_mm)),
                    moment: units::g_mm(moment_g_mm),
                    phase: units::deg(phase_deg),
                });
                setup.excitation
            }
        };
        let loads = [
            ("excitation", Some(setup.excitation)),
            ("excitation.configured_with_unbalance", extra),
        ];
        for (what, load) in loads {
            let Some(load) = load else { continue };
            let order = load.frequency(&setup.system, 1.0);
            if (order - channel.order).abs() > 1e-9 * channel.order.max(1.0) {
                return Err(ChannelSetupError {
                    field: field("order"),
                    value: channel.order.to_string(),
                    reason: format!(
                        "its {what} (`configured`: response.excitation) is at order {order}"
                    ),
                });
            }
            load.validate(&setup.system)
                .map_err(|e| ChannelSetupError {
                    field: field(what),
                    value: String::new(),
                    reason: e.to_string(),
                })?;
        }
        let node = nearest_node(&setup.rotor, sensor.shaft, units::mm(sensor.z_mm));
        let dof = match sensor.direction {
            SensorDirection::X => Dof::X,
            SensorDirection::Y => Dof::Y,
        };
        setup.monitored_dof = setup.rotor.dof(node, dof);
        Ok(ChannelSetup {
            setup,
            node,
            quantity: sensor.quantity,
            extra,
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

/// A tracked channel that the model cannot serve, with the field and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{field}` = {value}: {reason}")]
pub struct ChannelSetupError {
    /// Dotted path of the field, e.g. `tracking.channels[mesh].order`.
    pub field: String,
    /// The value as written.
    pub value: String,
    /// What is wrong with it.
    pub reason: String,
}

/// A tracked channel's rotor, load and output.
#[derive(Debug, Clone)]
pub struct ChannelSetup {
    /// The rotor with the channel's (first) load and the sensor's DOF as `monitored_dof`.
    pub setup: RotorSetup,
    /// Global node of the sensor.
    pub node: usize,
    /// What the sensor measures.
    pub quantity: Quantity,
    /// A second load at the same frequency, added to the first as a complex amplitude.
    pub extra: Option<Excitation>,
}
