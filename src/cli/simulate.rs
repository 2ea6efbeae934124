//! `gearbox_monitor simulate`: a simulated plant run written as CSV or rosbag2 MCAP, without DDS:
//! the measured amplitude, or with `--waveforms` the raw sensor signals (Waveform, Keyphasor and
//! speed messages) of the config's tracked channels.

use super::out::say;
use std::path::PathBuf;

use clap::Args;

use anyhow::{bail, Context};

use super::plant::{describe_fault, describe_truth, PlantArgs, PlantDefaults};
use super::raw::{simulate_raw, RawArgs};
use super::recording::{write_recording, Format, TopicArgs};
use crate::telemetry::Row;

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
    /// Write the raw sensor signals (MCAP only): every `tracking.sensors` waveform, the
    /// keyphasor and the speed.
    #[arg(long)]
    pub waveforms: bool,
    #[command(flatten)]
    pub raw: RawArgs,
}

/// Unix time of a simulated recording's start (2026-01-01T00:00:00Z): reproducible files [s].
pub const START_UNIX_S: f64 = 1_767_225_600.0;

/// Runs `simulate`.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    let format = match args.format {
        Some(f) => f,
        None => Format::from_path(&args.out)?,
    };
    if args.waveforms {
        if format != Format::Mcap {
            bail!("--waveforms writes rosbag2 MCAP: use an .mcap output");
        }
        let (_, rec, about) = simulate_raw(
            &args.plant,
            &PlantDefaults::SIMULATE,
            &args.raw,
            START_UNIX_S,
        )?;
        let bytes = crate::telemetry::waveform_bag::write(&rec.messages)?;
        if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
        }
        std::fs::write(&args.out, &bytes)
            .with_context(|| format!("cannot write {}", args.out.display()))?;
        let (_, _, plant, _) = args.plant.build(&PlantDefaults::SIMULATE)?;
        say!("{}", describe_truth(&plant.truth));
        if let Some(f) = plant.config.fault {
            say!("{}", describe_fault(&f));
        }
        let (w, k, s) = rec.counts();
        say!("{about}");
        say!(
            "wrote {w} waveform, {k} keyphasor and {s} speed messages ({:.1} MB) to {}",
            bytes.len() as f64 / 1e6,
            args.out.display()
        );
        return Ok(());
    }
    let (_, _, plant, _) = args.plant.build(&PlantDefaults::SIMULATE)?;
    let truth = plant.truth;
    let fault = plant.config.fault;
    let rows: Vec<Row> = plant.collect();
    write_recording(&args.out, format, &rows, &args.topics.topics())?;
    say!("{}", describe_truth(&truth));
    if let Some(f) = fault {
        say!("{}", describe_fault(&f));
    }
    say!("wrote {} rows to {}", rows.len(), args.out.display());
    Ok(())
}
