//! The band models the offline commands and the demo serve: the PCE surrogate the node runs, or
//! the sampled check; the node settings that name the model's monitored point; the rotor sweep
//! the plant and the sampled band share.

use std::sync::Arc;

use anyhow::{bail, Context};
use clap::ValueEnum;

use crate::calibration::CalibrationOptions;
use crate::config::node::Direction;
use crate::config::response::Direction as ModelDirection;
use crate::config::Config;
use crate::model::assembly::Rotor;
use crate::node::band::BandModelBuilder;
use crate::node::rotor::RotorNodeBuilder;
use crate::node::NodeSettings;
use crate::response::rotor::RotorSetup;
use crate::response::LowRankSweep;
use crate::surrogate::RotorBandBuilder;
use crate::telemetry::sampled_band::SampledBandBuilder;

/// Which band model the monitor uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BandChoice {
    /// The PCE surrogate of the `surrogate:` config section (what `run` serves).
    Pce,
    /// Min/max over a 5×5×5 grid of the parameter box at each speed of a 121-speed sweep over
    /// the run's speeds: an independent check of the PCE bands.
    Sampled,
}

/// The node's settings from the config, naming the model's monitored point and direction.
pub fn node_settings(cfg: &Config, monitored_node: usize) -> anyhow::Result<NodeSettings> {
    let mut s = cfg.node.clone();
    s.monitored_node = monitored_node as u32;
    s.direction = match cfg.response.output_direction {
        ModelDirection::X => Direction::X,
        ModelDirection::Y => Direction::Y,
        other => bail!(
            "response.output_direction = {other:?}: the node monitors a lateral amplitude (x or y)"
        ),
    };
    Ok(s)
}

/// The rotor surrogate of `cfg` with its calibration settings (what `run` serves), and the node
/// settings naming its monitored point.
pub fn node_builder(cfg: &Config) -> anyhow::Result<(RotorNodeBuilder, NodeSettings)> {
    let b = RotorBandBuilder::from_config(cfg).context("building the surrogate")?;
    let s = node_settings(cfg, b.monitored_node())?;
    let channels =
        RotorNodeBuilder::tracked_channels(cfg).context("building the tracked channels")?;
    Ok((
        RotorNodeBuilder {
            builder: b,
            calibration: CalibrationOptions::from_config(&cfg.calibration),
            channels,
        },
        s,
    ))
}

/// The band model builder `choice` for `cfg`; the sampled one covers `low`–`high` [rad/s].
pub fn band_builder(
    cfg: &Config,
    choice: BandChoice,
    low: f64,
    high: f64,
) -> anyhow::Result<(Arc<dyn BandModelBuilder>, NodeSettings)> {
    Ok(match choice {
        BandChoice::Pce => {
            let (b, s) = node_builder(cfg)?;
            (Arc::new(b), s)
        }
        BandChoice::Sampled => {
            let rs = rotor_sweep(cfg, low, high, 121)?;
            let rotor = Rotor::from_config(&cfg.model).context("building the rotor model")?;
            let s = node_settings(cfg, rotor.monitored.node)?;
            (Arc::new(SampledBandBuilder::new(rs.sweep, rs.output)), s)
        }
    })
}

/// The rotor's factorized sweep at the monitored DOF over the run's speed range.
pub struct RotorSweep {
    pub sweep: Arc<LowRankSweep>,
    /// Index of the monitored DOF among the sweep's outputs.
    pub output: usize,
}

/// Builds the rotor of `cfg` and factorizes it over `count` speeds from `low` to `high` [rad/s].
pub fn rotor_sweep(cfg: &Config, low: f64, high: f64, count: usize) -> anyhow::Result<RotorSweep> {
    let setup = RotorSetup::from_config(cfg).context("building the rotor model")?;
    let speeds = super::args::linspace(low, high, count);
    let sweep = LowRankSweep::new(
        &setup.system,
        &setup.excitation,
        &speeds,
        &[setup.monitored_dof],
    )
    .context("factorizing the rotor over the run's speeds")?;
    Ok(RotorSweep {
        sweep: Arc::new(sweep),
        output: 0,
    })
}
