//! `gearbox_monitor replay --input FILE --out DIR`: the node's monitor over recorded telemetry
//! (CSV or rosbag2 MCAP), offline and deterministic; writes `predictions.csv`, `alarms.csv` and
//! `replay.svg`.

use std::path::PathBuf;

use anyhow::{bail, Context};
use clap::Args;

use super::bands::{band_builder, BandChoice};
use super::common::{load_config, output_dir, write_file};
use super::recording::{read_recording, resolve_input, Format, TopicArgs};
use crate::plot::replay::ReplayPlot;
use crate::telemetry::replay::{replay, Replay};
use crate::telemetry::{Recording, Signal};
use crate::units;

/// Arguments of `replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// Recorded telemetry: CSV (`time_s,speed_rad_s,measured_m`, units may be named otherwise) or a
    /// rosbag2 MCAP file (std_msgs/msg/Float64 in CDR).
    #[arg(long)]
    pub input: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out/replay")]
    pub out: PathBuf,
    /// File format; from the extension without it.
    #[arg(long, value_enum)]
    pub format: Option<Format>,
    #[command(flatten)]
    pub topics: TopicArgs,
    /// Configuration file (YAML); the built-in paper system without one.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The band model.
    #[arg(long, value_enum, default_value = "pce")]
    pub band: BandChoice,
}

/// The speed span of a recording's valid speed samples [rad/s].
fn speed_span(rec: &Recording) -> anyhow::Result<(f64, f64)> {
    let (lo, hi) = rec
        .samples
        .iter()
        .filter(|s| s.signal == Signal::Speed && s.value.is_finite() && s.value > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
            (a.min(s.value), b.max(s.value))
        });
    if !lo.is_finite() {
        bail!("the recording has no valid (finite, > 0) speed samples");
    }
    // A little margin so the ends are inside the band's range; a constant speed gets ±1 %.
    Ok((lo * 0.99, hi * 1.01))
}

/// Runs `replay`.
pub fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    let input = resolve_input(&args.input)?;
    let format = match args.format {
        Some(f) => f,
        None => Format::from_path(&input)?,
    };
    let rec = read_recording(&input, format, &args.topics)?;
    println!("{}: {}", input.display(), rec.summary());
    let cfg = load_config(args.config.as_deref())?;
    let (lo, hi) = speed_span(&rec)?;
    let (builder, settings) = band_builder(&cfg, args.band, lo, hi)?;
    let model = builder
        .build(&settings.uncertain_params(), 1)
        .map_err(anyhow::Error::msg)
        .context("building the band model")?;
    let r = replay(&rec.samples, &*model, &settings);
    let dir = output_dir(&args.out)?;
    let p = write_file(&dir, "predictions.csv", &r.predictions_csv())?;
    let a = write_file(&dir, "alarms.csv", &r.alarms_csv())?;
    let title = format!("Replay of {}", input.display());
    let svg = ReplayPlot::from_evaluations(&title, &r.evaluations, &r.raised(), &r.cleared())
        .to_svg(1000, 800)
        .map_err(anyhow::Error::msg)?;
    let s = write_file(&dir, "replay.svg", &svg)?;
    print_summary(&r);
    println!("wrote {}, {} and {}", p.display(), a.display(), s.display());
    Ok(())
}

/// Alarms and refusals, for the terminal.
pub fn print_summary(r: &Replay) {
    let c = r.counters;
    println!(
        "{} predictions ({} outside the band's range), {} measurements; refused: {} speeds, {} measurements",
        c.predictions, c.out_of_range, c.measurements, c.bad_speed, c.bad_measurement
    );
    for x in r.rejections.iter().take(5) {
        println!("  sample {} at {:.3} s: {}", x.sample, x.time, x.reason);
    }
    if r.rejections.len() > 5 {
        println!("  … and {} more", r.rejections.len() - 5);
    }
    let raised = r.raised();
    println!("alarms raised: {}", raised.len());
    for a in r
        .alarms
        .iter()
        .filter(|a| a.asserted && raised.contains(&a.time))
    {
        println!(
            "  at {:.2} s, {:.0} r/min: measured {:.3} µm > threshold {:.3} µm",
            a.time,
            units::to_rpm(a.speed),
            units::to_um(a.measured),
            units::to_um(a.threshold)
        );
    }
}
