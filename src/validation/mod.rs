//! Can the calibration be trusted? Seeded simulated plants, calibrated and replayed through the
//! node's own monitor, answer it (docs/calibration.md §6): the coverage of the posterior
//! intervals over many plants, false alarms on healthy runs after calibration, the smallest
//! faults detected (calibrated against uncalibrated), and plants the model cannot describe.
//!
//! Pure like the numerical core: seeds are arguments, nothing is timed or written here (the
//! `validate-calibration` subcommand and the tests do that).

pub mod baseline;
pub mod detector;
pub mod diagnosis;
pub mod studies;
pub mod vector;

use std::sync::Arc;

use rand::rngs::StdRng;
use rand::SeedableRng;

use crate::calibration::{Outcome, RotorCalibrator, SpeedBins, StoredCalibration};
use crate::config::Config;
use crate::node::band::{BandModel, BandModelBuilder, UncertainParams};
use crate::node::rotor::RotorNodeBuilder;
use crate::node::NodeSettings;
use crate::response::rotor::RotorSetup;
use crate::response::LowRankSweep;
use crate::surrogate::grid::linspace;
use crate::telemetry::plant::{Fault, Plant, PlantConfig, SpeedProfile, TrueParameters};
use crate::telemetry::replay::{replay, Replay};
use crate::telemetry::{rows_to_samples, Sample};

/// Why a validation could not run.
#[derive(Debug, thiserror::Error)]
pub enum ValidationError {
    #[error("plant model: {0}")]
    Plant(String),
    #[error("calibration: {0}")]
    Calibration(String),
    #[error("band: {0}")]
    Band(String),
}

/// One simulated run of a plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run {
    pub truth: TrueParameters,
    pub profile: SpeedProfile,
    /// Samples per second [Hz].
    pub rate: f64,
    /// Relative noise [-].
    pub noise: f64,
    pub fault: Option<Fault>,
    /// Seed of the noise.
    pub seed: u64,
}

impl Run {
    /// A healthy run of `truth` over `profile`: 25 Hz, 2 % noise, noise seed `seed`.
    pub fn healthy(truth: TrueParameters, profile: SpeedProfile, seed: u64) -> Self {
        Run {
            truth,
            profile,
            rate: 25.0,
            noise: 0.02,
            fault: None,
            seed,
        }
    }
}

/// The paper's range, 5600–6100 r/min, as one up-and-down cycle of `duration` [s].
pub fn paper_profile(duration: f64) -> SpeedProfile {
    SpeedProfile {
        low: crate::units::rpm(5600.0),
        high: crate::units::rpm(6100.0),
        duration,
        cycles: 1,
    }
}

/// A wide run-up through the criticals, 2000–12000 r/min, once, in `duration` [s].
pub fn wide_profile(duration: f64) -> SpeedProfile {
    SpeedProfile {
        low: crate::units::rpm(2000.0),
        high: crate::units::rpm(12000.0),
        duration,
        cycles: 1,
    }
}

/// The node's model and settings, and a plant's model (the same, or another config's), over a
/// speed span.
pub struct Bench {
    pub node: RotorNodeBuilder,
    pub settings: NodeSettings,
    pub prior: UncertainParams,
    /// The node's prior band (surrogate 1): the detrending reference of its commissioning.
    pub prior_band: Arc<dyn BandModel>,
    /// The plant's response sweeps (load cases that add), at the monitored DOF.
    plant: Vec<(LowRankSweep, f64)>,
}

/// Speeds per r/min of the plant's tabulated response (linear between them).
const PLANT_SPEEDS_PER_RPM: f64 = 0.25;

impl Bench {
    /// The node of `node_cfg` watching a plant of `plant_cfg` (its own load case, plus an
    /// unbalance `extra` at the monitored point as (moment [g·mm], phase [°]) if given), with the
    /// plant tabulated over `low`–`high` [rad/s].
    pub fn new(
        node_cfg: &Config,
        plant_cfg: &Config,
        extra: Option<(f64, f64)>,
        low: f64,
        high: f64,
    ) -> Result<Self, ValidationError> {
        let (node, mut settings) = {
            let b = crate::surrogate::RotorBandBuilder::from_config(node_cfg)
                .map_err(|e| ValidationError::Band(e.to_string()))?;
            let mut s = node_cfg.node.clone();
            s.monitored_node = b.monitored_node() as u32;
            (
                RotorNodeBuilder {
                    builder: b,
                    calibration: crate::calibration::CalibrationOptions::from_config(
                        &node_cfg.calibration,
                    ),
                    channels: Vec::new(),
                },
                s,
            )
        };
        settings.speed_unit = crate::config::node::SpeedUnit::RadPerS;
        let prior = settings.uncertain_params();
        let prior_band = node.build(&prior, 1).map_err(ValidationError::Band)?;
        let count = ((crate::units::to_rpm(high - low) * PLANT_SPEEDS_PER_RPM) as usize).max(21);
        let speeds = linspace(low, high, count);
        let mut cases = vec![(plant_cfg.clone(), 1.0)];
        if let Some((moment, phase)) = extra {
            let mut u = plant_cfg.clone();
            u.response.excitation = crate::config::response::ExcitationConfig::Unbalance {
                shaft: plant_cfg.model.monitored.shaft,
                z_mm: plant_cfg.model.monitored.z_mm,
                moment_g_mm: moment,
                phase_deg: phase,
            };
            cases.push((u, 1.0));
        }
        let plant = cases
            .into_iter()
            .map(|(cfg, f)| {
                let setup = RotorSetup::from_config(&cfg)
                    .map_err(|e| ValidationError::Plant(e.to_string()))?;
                let sweep = LowRankSweep::new(
                    &setup.system,
                    &setup.excitation,
                    &speeds,
                    &[setup.monitored_dof],
                )
                .map_err(|e| ValidationError::Plant(e.to_string()))?;
                Ok((sweep, f))
            })
            .collect::<Result<Vec<_>, ValidationError>>()?;
        Ok(Self {
            node,
            settings,
            prior,
            prior_band,
            plant,
        })
    }

    /// The samples of one run.
    pub fn simulate(&self, run: &Run) -> Result<Vec<Sample>, ValidationError> {
        let loads: Vec<(&LowRankSweep, f64)> = self.plant.iter().map(|(s, f)| (s, *f)).collect();
        let plant = Plant::with_truth(
            PlantConfig {
                profile: run.profile,
                rate: run.rate,
                noise: run.noise,
                fault: run.fault,
            },
            run.truth,
            &loads,
            0,
            StdRng::seed_from_u64(run.seed),
        )
        .map_err(|e| ValidationError::Plant(e.to_string()))?;
        let rows: Vec<_> = plant.collect();
        Ok(rows_to_samples(&rows))
    }

    /// Calibrates on `samples` as the node commissions: speed bins over the surrogate range,
    /// detrended with the prior band, the node's calibration settings (seed `seed`).
    pub fn calibrate(&self, samples: &[Sample], seed: u64) -> Result<Outcome, ValidationError> {
        let mut opts = self.node.calibration;
        opts.seed = seed;
        self.calibrate_with(samples, &opts)
    }

    /// As [`Self::calibrate`], with other calibration options.
    pub fn calibrate_with(
        &self,
        samples: &[Sample],
        o: &crate::calibration::CalibrationOptions,
    ) -> Result<Outcome, ValidationError> {
        let (lo, hi) = self.node.builder.options().speed_range;
        let mut bins = SpeedBins::new(lo, hi, o.bin_width)
            .map_err(|e| ValidationError::Calibration(e.to_string()))?;
        let pairs = crate::calibration::data::pair_samples(samples, o.pair_max_age, o.max_gap)
            .map_err(|e| ValidationError::Calibration(e.to_string()))?;
        let reference = |s: f64| self.prior_band.predict(s).mean;
        for &(_, w, m) in &pairs {
            bins.push(w, m, reference(w));
        }
        bins.finish();
        RotorCalibrator::new(&self.node.builder)
            .calibrate(
                &bins,
                &reference,
                &self.prior.intervals(),
                "validation",
                0.0,
                o,
            )
            .map_err(|e| ValidationError::Calibration(e.to_string()))
    }

    /// The calibrated band of `stored` (surrogate 2).
    pub fn calibrated(
        &self,
        stored: &StoredCalibration,
    ) -> Result<Arc<dyn BandModel>, ValidationError> {
        self.node
            .build_calibrated(stored, 2, 2)
            .map_err(ValidationError::Band)
    }

    /// The node's monitor over `samples` with `band`.
    pub fn monitor(&self, samples: &[Sample], band: &dyn BandModel) -> Replay {
        replay(samples, band, &self.settings)
    }
}
