//! The simulated plant of `simulate`, `demo` and `validate`: its command-line settings and the
//! plant and rotor sweep they set up; the descriptions of its truth and fault for the terminal.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{bail, Context};
use clap::Args;
use rand::rngs::StdRng;
use rand::SeedableRng;

use super::bands::{rotor_sweep, RotorSweep};
use super::common::load_config;
use crate::config::response::ExcitationConfig;
use crate::config::Config;
use crate::node::band::UncertainParams;
use crate::response::LowRankSweep;
use crate::telemetry::plant::{Fault, Plant, PlantConfig, SpeedProfile, TrueParameters};
use crate::units;

/// Speeds in a factorized sweep over the run's range.
const SWEEP_POINTS: usize = 101;

/// The simulated plant's settings. The plant's model is `--config` (or the built-in one); its
/// true excitation and scales are given, or drawn inside that config's `node.uncertain` boxes.
#[derive(Debug, Clone, Args)]
pub struct PlantArgs {
    /// Configuration file (YAML) of the plant's own model; the built-in paper system without one.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Length of the run [s] (default 40; the demo: 60).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Up-and-down speed cycles in the run (default 1; the demo: 3).
    #[arg(long)]
    pub cycles: Option<u32>,
    /// Samples per second of speed and vibration [Hz].
    #[arg(long, default_value_t = 25.0)]
    pub rate: f64,
    /// Lowest speed (start and end of each cycle) [r/min].
    #[arg(long, default_value_t = 5600.0)]
    pub low_rpm: f64,
    /// Top speed, reached in the middle of each cycle [r/min].
    #[arg(long, default_value_t = 6100.0)]
    pub high_rpm: f64,
    /// Relative standard deviation of the measurement noise [-].
    #[arg(long, default_value_t = 0.02)]
    pub noise: f64,
    /// True excitation: factor on the configured load [-] (default: drawn in the config's
    /// `node.uncertain.excitation` box, which is 1 exactly by default; the demo: 1.3).
    #[arg(long)]
    pub excitation: Option<f64>,
    /// True mesh-stiffness factor [-] (default: drawn in its box).
    #[arg(long)]
    pub mesh_stiffness: Option<f64>,
    /// True bearing-stiffness factor [-] (default: drawn in its box).
    #[arg(long)]
    pub bearing_stiffness: Option<f64>,
    /// True bearing-damping factor [-] (default: drawn in its box).
    #[arg(long)]
    pub bearing_damping: Option<f64>,
    /// An unbalance at the monitored point on top of the configured load, which the node's model
    /// does not have (a model-form error) [g·mm].
    #[arg(long, default_value_t = 0.0)]
    pub unbalance_g_mm: f64,
    /// Angular position of that unbalance [°].
    #[arg(long, default_value_t = 0.0)]
    pub unbalance_phase_deg: f64,
    /// When the fault sets in, as a fraction of the run [-] (default 0.55; the demo: 0.75).
    #[arg(long)]
    pub fault_at: Option<f64>,
    /// Loss of bearing damping at the fault, as a fraction [-] (0 = none).
    #[arg(long, default_value_t = 0.4)]
    pub damping_loss: f64,
    /// Change of bearing stiffness at the fault, as a fraction (−0.2 = 20 % loss) [-].
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub stiffness_change: f64,
    /// Seed of the drawn parameters and of the noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Defaults of a command that uses the plant.
#[derive(Debug, Clone, Copy)]
pub struct PlantDefaults {
    pub duration: f64,
    pub cycles: u32,
    pub excitation: Option<f64>,
    pub fault_at: f64,
}

impl PlantDefaults {
    /// `simulate`'s: one 40 s cycle, the configured load, the fault at 55 %.
    pub const SIMULATE: PlantDefaults = PlantDefaults {
        duration: 40.0,
        cycles: 1,
        excitation: None,
        fault_at: 0.55,
    };

    /// The demo's: a machine that is not the model (excitation 30 % above the configured load,
    /// scales drawn in their boxes), three 20 s cycles — commissioning in the first, healthy
    /// monitoring in the second, the fault at 75 % in the third.
    pub const DEMO: PlantDefaults = PlantDefaults {
        duration: 60.0,
        cycles: 3,
        excitation: Some(1.3),
        fault_at: 0.75,
    };
}

impl PlantArgs {
    fn duration(&self, d: &PlantDefaults) -> f64 {
        self.duration.unwrap_or(d.duration)
    }

    /// Checks the values; errors name the option and the value.
    pub fn validate(&self, d: &PlantDefaults) -> anyhow::Result<()> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                bail!("--{name} {v}: must be finite and > 0")
            }
        };
        pos("duration", self.duration(d))?;
        pos("rate", self.rate)?;
        pos("low-rpm", self.low_rpm)?;
        for (name, v) in [
            ("excitation", self.excitation.or(d.excitation)),
            ("mesh-stiffness", self.mesh_stiffness),
            ("bearing-stiffness", self.bearing_stiffness),
            ("bearing-damping", self.bearing_damping),
        ] {
            if let Some(v) = v {
                pos(name, v)?;
            }
        }
        if self.cycles.unwrap_or(d.cycles) == 0 {
            bail!("--cycles 0: a run needs at least one cycle");
        }
        if self.high_rpm.partial_cmp(&self.low_rpm) != Some(std::cmp::Ordering::Greater) {
            bail!(
                "--high-rpm {}: must exceed --low-rpm {}",
                self.high_rpm,
                self.low_rpm
            );
        }
        if !(0.0..=1.0).contains(&self.noise) {
            bail!("--noise {}: must be in [0, 1]", self.noise);
        }
        let fault_at = self.fault_at.unwrap_or(d.fault_at);
        if !(0.0..=1.0).contains(&fault_at) {
            bail!("--fault-at {fault_at}: must be in [0, 1] (a fraction of the run)");
        }
        if !(0.0..1.0).contains(&self.damping_loss) {
            bail!("--damping-loss {}: must be in [0, 1)", self.damping_loss);
        }
        if !(self.stiffness_change > -1.0 && self.stiffness_change.is_finite()) {
            bail!(
                "--stiffness-change {}: must be finite and > −1",
                self.stiffness_change
            );
        }
        if !(self.unbalance_g_mm.is_finite() && self.unbalance_g_mm >= 0.0) {
            bail!(
                "--unbalance-g-mm {}: must be finite and ≥ 0",
                self.unbalance_g_mm
            );
        }
        Ok(())
    }

    /// The plant's settings.
    pub fn plant_config(&self, d: &PlantDefaults) -> PlantConfig {
        let faulty = self.damping_loss > 0.0 || self.stiffness_change != 0.0;
        PlantConfig {
            profile: SpeedProfile {
                low: units::rpm(self.low_rpm),
                high: units::rpm(self.high_rpm),
                duration: self.duration(d),
                cycles: self.cycles.unwrap_or(d.cycles),
            },
            rate: self.rate,
            noise: self.noise,
            fault: faulty.then_some(Fault {
                time: self.fault_at.unwrap_or(d.fault_at) * self.duration(d),
                bearing_damping_factor: 1.0 - self.damping_loss,
                bearing_stiffness_factor: 1.0 + self.stiffness_change,
            }),
        }
    }

    /// The config, the rotor sweep over the run's speeds, and the plant: its true parameters
    /// given or drawn inside the config's `node.uncertain` boxes, its load the configured one
    /// (times the true excitation) plus the extra unbalance, if any.
    pub fn build(
        &self,
        d: &PlantDefaults,
    ) -> anyhow::Result<(Config, RotorSweep, Plant, UncertainParams)> {
        self.validate(d)?;
        let cfg = load_config(self.config.as_deref())?;
        let pc = self.plant_config(d);
        let rs = rotor_sweep(&cfg, pc.profile.low, pc.profile.high, SWEEP_POINTS)?;
        let bands = cfg.node.uncertain_params();
        let mut rng = StdRng::seed_from_u64(self.seed);
        let drawn = TrueParameters::draw(&bands, &mut rng);
        let truth = TrueParameters {
            excitation: self.excitation.or(d.excitation).unwrap_or(drawn.excitation),
            mesh_stiffness: self.mesh_stiffness.unwrap_or(drawn.mesh_stiffness),
            bearing_stiffness: self.bearing_stiffness.unwrap_or(drawn.bearing_stiffness),
            bearing_damping: self.bearing_damping.unwrap_or(drawn.bearing_damping),
        };
        let extra = if self.unbalance_g_mm > 0.0 {
            Some(unbalance_sweep(self, &cfg, &pc)?)
        } else {
            None
        };
        let mut loads: Vec<(&LowRankSweep, f64)> = vec![(&rs.sweep, 1.0)];
        if let Some(u) = &extra {
            loads.push((u, 1.0));
        }
        let plant = Plant::with_truth(pc, truth, &loads, rs.output, rng)
            .context("tabulating the plant's amplitudes")?;
        Ok((cfg, rs, plant, bands))
    }
}

/// The sweep of the extra unbalance at the monitored point, at the speeds of the plant's sweep.
fn unbalance_sweep(a: &PlantArgs, cfg: &Config, pc: &PlantConfig) -> anyhow::Result<LowRankSweep> {
    match cfg.response.excitation {
        ExcitationConfig::TransmissionError { order: 1.0, .. } => {}
        ExcitationConfig::TransmissionError { order, .. } => bail!(
            "--unbalance-g-mm: the configured transmission error is at order {order}; an unbalance \
             is synchronous and adds to a load at order 1 only"
        ),
        ExcitationConfig::Unbalance { .. } => {}
    }
    let mut ucfg = cfg.clone();
    ucfg.response.excitation = ExcitationConfig::Unbalance {
        shaft: cfg.model.monitored.shaft,
        z_mm: cfg.model.monitored.z_mm,
        moment_g_mm: a.unbalance_g_mm,
        phase_deg: a.unbalance_phase_deg,
    };
    let rs = rotor_sweep(&ucfg, pc.profile.low, pc.profile.high, SWEEP_POINTS)?;
    Arc::try_unwrap(rs.sweep).map_err(|_| anyhow::anyhow!("the unbalance sweep is shared"))
}

/// The true parameters, for the terminal.
pub fn describe_truth(t: &TrueParameters) -> String {
    format!(
        "true factors: excitation {:.4}, mesh stiffness {:.4}, bearing stiffness {:.4}, bearing damping {:.4}",
        t.excitation, t.mesh_stiffness, t.bearing_stiffness, t.bearing_damping
    )
}

/// A fault, for the terminal.
pub fn describe_fault(f: &Fault) -> String {
    let mut parts = Vec::new();
    if f.bearing_damping_factor != 1.0 {
        parts.push(format!("bearing damping × {:.2}", f.bearing_damping_factor));
    }
    if f.bearing_stiffness_factor != 1.0 {
        parts.push(format!(
            "bearing stiffness × {:.2}",
            f.bearing_stiffness_factor
        ));
    }
    format!("fault: {} from {:.2} s", parts.join(", "), f.time)
}
