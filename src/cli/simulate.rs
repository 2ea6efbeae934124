//! `gearbox_monitor simulate`: a simulated plant run written as CSV or rosbag2 MCAP, without DDS.
//! Also the plant and rotor-sweep set-up that `demo` and `replay` share.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context};
use clap::{Args, ValueEnum};

use super::common::load_config;
use crate::config::response::Direction as ModelDirection;
use crate::config::Config;
use crate::model::assembly::Rotor;
use crate::node::band::{BandModelBuilder, UncertainParams};
use crate::node::settings::Direction;
use crate::node::NodeSettings;
use crate::response::rotor::RotorSetup;
use crate::response::LowRankSweep;
use crate::surrogate::RotorBandBuilder;
use crate::telemetry::bag::{self, Topics};
use crate::telemetry::plant::{Fault, Plant, PlantConfig, SpeedProfile};
use crate::telemetry::sampled_band::SampledBandBuilder;
use crate::telemetry::{csv, Row};
use crate::units;

/// Speeds in a factorized sweep over the run's range.
const SWEEP_POINTS: usize = 101;

/// A recording's file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Csv,
    Mcap,
}

impl Format {
    /// From the file name's extension (`.csv`, `.mcap`).
    pub fn from_path(path: &Path) -> anyhow::Result<Self> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("csv") => Ok(Format::Csv),
            Some("mcap") => Ok(Format::Mcap),
            _ => bail!(
                "{}: cannot tell the format from the extension (use .csv or .mcap, or --format)",
                path.display()
            ),
        }
    }
}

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

/// The band model builder `choice` for `cfg`; the sampled one covers `low`–`high` [rad/s].
pub fn band_builder(
    cfg: &Config,
    choice: BandChoice,
    low: f64,
    high: f64,
) -> anyhow::Result<(Arc<dyn BandModelBuilder>, NodeSettings)> {
    Ok(match choice {
        BandChoice::Pce => {
            let b = RotorBandBuilder::from_config(cfg).context("building the surrogate")?;
            let s = node_settings(cfg, b.monitored_node())?;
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

/// Topic names of a recording.
#[derive(Debug, Clone, Args)]
pub struct TopicArgs {
    /// Topic of the shaft speed (std_msgs/msg/Float64 [rad/s]) in MCAP files.
    #[arg(long, default_value = "/shaft_speed")]
    pub speed_topic: String,
    /// Topic of the measured amplitude (std_msgs/msg/Float64 [m]) in MCAP files.
    #[arg(long, default_value = "/vibration/measured")]
    pub measured_topic: String,
}

impl TopicArgs {
    pub fn topics(&self) -> Topics {
        Topics {
            speed: self.speed_topic.clone(),
            measured: self.measured_topic.clone(),
        }
    }
}

/// The simulated plant's settings.
#[derive(Debug, Clone, Args)]
pub struct PlantArgs {
    /// Configuration file (YAML); the built-in paper system without one.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Length of the run-up and run-down [s].
    #[arg(long, default_value_t = 40.0)]
    pub duration: f64,
    /// Samples per second of speed and vibration [Hz].
    #[arg(long, default_value_t = 25.0)]
    pub rate: f64,
    /// Lowest speed (start and end of the run) [r/min].
    #[arg(long, default_value_t = 5600.0)]
    pub low_rpm: f64,
    /// Top speed, reached at half time [r/min].
    #[arg(long, default_value_t = 6100.0)]
    pub high_rpm: f64,
    /// Relative standard deviation of the measurement noise [-].
    #[arg(long, default_value_t = 0.02)]
    pub noise: f64,
    /// When the fault sets in, as a fraction of the run [-].
    #[arg(long, default_value_t = 0.55)]
    pub fault_at: f64,
    /// Loss of bearing damping at the fault, as a fraction [-] (0 = no fault).
    #[arg(long, default_value_t = 0.4)]
    pub damping_loss: f64,
    /// Seed of the true parameters and the noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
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

impl PlantArgs {
    /// Checks the values; errors name the option and the value.
    pub fn validate(&self) -> anyhow::Result<()> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                bail!("--{name} {v}: must be finite and > 0")
            }
        };
        pos("duration", self.duration)?;
        pos("rate", self.rate)?;
        pos("low-rpm", self.low_rpm)?;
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
        if !(0.0..=1.0).contains(&self.fault_at) {
            bail!(
                "--fault-at {}: must be in [0, 1] (a fraction of the run)",
                self.fault_at
            );
        }
        if !(0.0..1.0).contains(&self.damping_loss) {
            bail!("--damping-loss {}: must be in [0, 1)", self.damping_loss);
        }
        Ok(())
    }

    /// The plant's settings.
    pub fn plant_config(&self) -> PlantConfig {
        PlantConfig {
            profile: SpeedProfile {
                low: units::rpm(self.low_rpm),
                high: units::rpm(self.high_rpm),
                duration: self.duration,
            },
            rate: self.rate,
            noise: self.noise,
            fault: (self.damping_loss > 0.0).then_some(Fault {
                time: self.fault_at * self.duration,
                bearing_damping_factor: 1.0 - self.damping_loss,
            }),
        }
    }

    /// The config, the rotor sweep over the run's speeds, and the plant with its true parameters
    /// drawn inside the node's configured bands.
    pub fn build(&self) -> anyhow::Result<(Config, RotorSweep, Plant, UncertainParams)> {
        self.validate()?;
        let cfg = load_config(self.config.as_deref())?;
        let pc = self.plant_config();
        let rs = rotor_sweep(&cfg, pc.profile.low, pc.profile.high, SWEEP_POINTS)?;
        let bands = cfg.node.uncertain_params();
        let plant = Plant::from_sweep(pc, &bands, &rs.sweep, rs.output, self.seed)
            .context("tabulating the plant's amplitudes")?;
        Ok((cfg, rs, plant, bands))
    }
}

/// Writes `rows` to `path` in `format`.
pub fn write_recording(
    path: &Path,
    format: Format,
    rows: &[Row],
    topics: &Topics,
) -> anyhow::Result<()> {
    let bytes = match format {
        Format::Csv => csv::write(rows).into_bytes(),
        // A fixed start stamp keeps the file reproducible (2026-01-01T00:00:00Z).
        Format::Mcap => bag::write(rows, topics, 1_767_225_600_000_000_000)?,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    std::fs::write(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

/// Arguments of `simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    #[command(flatten)]
    pub topics: TopicArgs,
    /// Output file, `.csv` or `.mcap` (rosbag2, ros2 profile).
    #[arg(long)]
    pub out: PathBuf,
    /// File format; from the extension without it.
    #[arg(long, value_enum)]
    pub format: Option<Format>,
}

/// Runs `simulate`.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    let format = match args.format {
        Some(f) => f,
        None => Format::from_path(&args.out)?,
    };
    let (_, _, plant, _) = args.plant.build()?;
    let truth = plant.truth;
    let fault = plant.config.fault;
    let rows: Vec<Row> = plant.collect();
    write_recording(&args.out, format, &rows, &args.topics.topics())?;
    println!(
        "true factors: mesh stiffness {:.4}, bearing stiffness {:.4}, bearing damping {:.4}",
        truth.mesh_stiffness, truth.bearing_stiffness, truth.bearing_damping
    );
    if let Some(f) = fault {
        println!(
            "fault: bearing damping × {:.2} from {:.2} s",
            f.bearing_damping_factor, f.time
        );
    }
    println!("wrote {} rows to {}", rows.len(), args.out.display());
    Ok(())
}
