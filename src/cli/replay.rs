//! `gearbox_monitor replay --input FILE --out DIR`: the node's monitor over recorded telemetry
//! (CSV or rosbag2 MCAP), offline and deterministic; writes `predictions.csv`, `alarms.csv`,
//! `detections.csv` (the early warnings), `diagnosis.json` (what each change is, by
//! crate::diagnosis), `replay.svg` and the interactive `report.html`; of a raw-signal recording
//! (crate::cli::raw) `tracked.csv`, `detections.csv`, `polar_<channel>.svg`, `diagnosis.json` and
//! `report.html` with the polar plots.

use super::out::say;
use std::path::PathBuf;

use anyhow::{bail, Context};
use clap::Args;

use std::sync::Arc;

use super::bands::{band_builder, node_builder, BandChoice};
use super::calibration::{calibrate_samples, findings};
use super::common::{calibration_path, load_config, output_dir, read_store, write_file};
use super::diagnose::{diagnosis_json, print_diagnoses, Detail};
use super::recording::{open_recording, Format, TopicArgs};
use crate::calibration::StoredCalibration;
use crate::config::node::{Commissioning, UncalibratedAlarm};
use crate::config::tracking::MEASURED_CHANNEL;
use crate::config::Config;
use crate::node::band::{BandModel, BandModelBuilder};
use crate::node::commissioning::Commissioner;
use crate::node::diagnosis::Diagnosed;
use crate::plot::replay::ReplayPlot;
use crate::plot::residual::ResidualPlot;
use crate::report::replay::{replay_figures, residual_figure};
use crate::report::{Report, Section, Table};
use crate::telemetry::replay::{diagnose_all, replay, replay_with, Replay, ReplayBands};
use crate::telemetry::{Recording, Sample, Signal};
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
    /// Serve this calibration (`calibration.json` of `calibrate`, or a node's calibration file)
    /// from the start; without it, the config's `node.calibration.file`, if set.
    #[arg(long)]
    pub calibration: Option<PathBuf>,
    /// Calibrate on the samples before this time [s], then monitor with the calibrated band from
    /// then on (before it the prior band serves, not armed: commissioning).
    #[arg(long, conflicts_with_all = ["calibration", "calibrate_on", "commission"])]
    pub calibrate_until: Option<f64>,
    /// Calibrate on another (healthy) recording first, then monitor this one with the result.
    #[arg(long, conflicts_with_all = ["calibration", "commission"])]
    pub calibrate_on: Option<PathBuf>,
    /// Commission as the node does: learn from the start (the prior band serves, not armed),
    /// calibrate once the `calibration.data` requirements are met, monitor with the result.
    #[arg(long, conflicts_with = "calibration")]
    pub commission: bool,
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
    run_with(args, Detail::Summary)
}

/// Runs `replay` (`diagnose`: with every diagnosis in full).
pub fn run_with(args: &ReplayArgs, detail: Detail) -> anyhow::Result<()> {
    let input = super::recording::resolve_input(&args.input)?;
    if args.format != Some(Format::Csv) && Format::from_path(&input).ok() == Some(Format::Mcap) {
        let bytes =
            std::fs::read(&input).with_context(|| format!("cannot read {}", input.display()))?;
        if crate::telemetry::waveform_bag::has_waveforms(&bytes) {
            let rec = crate::telemetry::waveform_bag::read(&bytes)
                .with_context(|| format!("{}", input.display()))?;
            let (w, k, s) = rec.counts();
            say!(
                "{}: raw signals, {w} waveform, {k} keyphasor and {s} speed messages",
                input.display()
            );
            for note in rec.notes() {
                say!("{}: {note}", input.display());
            }
            let cfg = load_config(args.config.as_deref())?;
            let dir = output_dir(&args.out)?;
            super::raw::replay_raw(&cfg, &rec, &dir)?;
            return Ok(());
        }
    }
    let (input, rec) = open_recording(&args.input, args.format, &args.topics)?;
    let cfg = load_config(args.config.as_deref())?;
    let calibrating =
        args.calibrate_until.is_some() || args.calibrate_on.is_some() || args.commission;
    let r = match args.band {
        BandChoice::Sampled => {
            if calibrating || args.calibration.is_some() {
                bail!("--band sampled cannot be calibrated: use the PCE band (the default)");
            }
            let (lo, hi) = speed_span(&rec)?;
            let (builder, settings) = band_builder(&cfg, args.band, lo, hi)?;
            let model = builder
                .build(&settings.uncertain_params(), 1)
                .map_err(anyhow::Error::msg)
                .context("building the band model")?;
            let r = replay(&rec.samples, &*model, &settings);
            let d = diagnose_all(&*builder, &r.diagnosis_requests);
            (r, d)
        }
        BandChoice::Pce => replay_calibrated(args, &cfg, &rec)?,
    };
    let (r, diagnosed) = r;
    let dir = output_dir(&args.out)?;
    let interval = cfg.node.diagnosis.interval;
    let j = write_file(
        &dir,
        "diagnosis.json",
        &diagnosis_json(&diagnosed, interval)?,
    )?;
    let p = write_file(&dir, "predictions.csv", &r.predictions_csv())?;
    let a = write_file(&dir, "alarms.csv", &r.alarms_csv())?;
    let d = write_file(&dir, "detections.csv", &r.detections_csv(MEASURED_CHANNEL))?;
    let title = format!("Replay of {}", input.display());
    let plot = ReplayPlot::from_evaluations(&title, &r.evaluations, &r.raised(), &r.cleared());
    let svg = plot.to_svg(1000, 800).map_err(anyhow::Error::msg)?;
    let s = write_file(&dir, "replay.svg", &svg)?;
    let residual = ResidualPlot::from_replay(
        &format!("Early warning — {title}"),
        &r.evaluations,
        &r.detections,
    );
    if !residual.points.is_empty() {
        let svg = residual.to_svg(1000, 700).map_err(anyhow::Error::msg)?;
        write_file(&dir, "residual.svg", &svg)?;
    }
    let html = write_file(
        &dir,
        "report.html",
        &replay_report(&plot, &residual, &r).to_html(),
    )?;
    for c in band_change_rows(&r) {
        say!(
            "at {} s: {} (surrogate {}, calibration {})",
            c[0],
            c[1],
            c[2],
            c[3]
        );
    }
    print_summary(&r);
    print_diagnoses(&diagnosed, interval, detail);
    say!(
        "wrote {}, {}, {}, {}, {} and {}",
        p.display(),
        a.display(),
        d.display(),
        j.display(),
        s.display(),
        html.display()
    );
    Ok(())
}

/// The band changes: time [s], what changed, surrogate and calibration ids.
fn band_change_rows(r: &Replay) -> Vec<[String; 4]> {
    r.band_changes
        .iter()
        .map(|c| {
            [
                format!("{:.2}", c.time),
                c.message.clone(),
                c.surrogate_id.to_string(),
                c.calibration_id.to_string(),
            ]
        })
        .collect()
}

/// The alarms raised: time [s], speed [r/min], measured and threshold [µm].
fn raised_rows(r: &Replay) -> Vec<[String; 4]> {
    let raised = r.raised();
    r.alarms
        .iter()
        .filter(|a| a.asserted && raised.contains(&a.time))
        .map(|a| {
            [
                format!("{:.2}", a.time),
                format!("{:.0}", units::to_rpm(a.speed)),
                format!("{:.3}", units::to_um(a.measured)),
                format!("{:.3}", units::to_um(a.threshold)),
            ]
        })
        .collect()
}

/// The interactive report: both panels, the summary, the alarms and the band changes.
fn replay_report(plot: &ReplayPlot, residual: &ResidualPlot, r: &Replay) -> Report {
    let c = r.counters;
    let summary = Table::key_values(
        "Summary",
        vec![
            ("predictions".into(), c.predictions.to_string()),
            (
                "outside the band's range".into(),
                c.out_of_range.to_string(),
            ),
            ("measurements".into(), c.measurements.to_string()),
            ("refused speeds".into(), c.bad_speed.to_string()),
            ("refused measurements".into(), c.bad_measurement.to_string()),
            ("alarms raised".into(), r.raised().len().to_string()),
            ("alarms cleared".into(), r.cleared().len().to_string()),
        ],
    );
    let alarms = Table::new(
        "Alarms raised",
        &[
            "time [s]",
            "speed [r/min]",
            "measured [µm]",
            "threshold [µm]",
        ],
        raised_rows(r).into_iter().map(Vec::from).collect(),
    );
    let changes = Table::new(
        "Band changes",
        &["time [s]", "change", "surrogate", "calibration"],
        band_change_rows(r).into_iter().map(Vec::from).collect(),
    );
    let mut figs = replay_figures(plot).into_iter();
    let mut rep = Report::new(&plot.title);
    if let Some(f) = figs.next() {
        rep.push(Section::Row(vec![
            Section::Figure(f),
            Section::Table(summary),
        ]));
    }
    rep.table(alarms);
    for f in figs {
        rep.figure(f);
    }
    if !residual.points.is_empty() {
        rep.figure(residual_figure(residual));
    }
    rep.table(changes);
    rep
}

/// The PCE band, calibrated as asked: a stored calibration, one made on another recording or on
/// the first part of this one, or commissioning.
fn replay_calibrated(
    args: &ReplayArgs,
    cfg: &Config,
    rec: &Recording,
) -> anyhow::Result<(Replay, Vec<Diagnosed>)> {
    let (builder, mut settings) = node_builder(cfg)?;
    let prior = builder
        .build(&settings.uncertain_params(), 1)
        .map_err(anyhow::Error::msg)
        .context("building the prior band")?;
    let calibrated = |stored: &StoredCalibration, id: u64| -> anyhow::Result<Arc<dyn BandModel>> {
        Ok(Arc::new(
            builder
                .calibrated(stored, id, id)
                .map_err(anyhow::Error::msg)
                .context("building the calibrated band")?,
        ))
    };
    let calibrate = |samples: &[Sample], source: &str| -> anyhow::Result<StoredCalibration> {
        let c = calibrate_samples(cfg, &builder.builder, samples, source, &builder.calibration)?;
        let o = &c.outcome;
        say!(
            "calibrated on {} samples of {source} in {:.2} s: {}",
            o.stored.coverage.samples,
            c.seconds,
            findings(o, cfg, &o.stored.coverage).join("; ")
        );
        if !o.accepted() {
            let why: Vec<String> = o.refusals.iter().map(|r| r.to_string()).collect();
            bail!("calibration refused, nothing applied: {}", why.join("; "));
        }
        Ok(o.stored.clone())
    };
    let stored_file = args
        .calibration
        .clone()
        .or_else(|| calibration_path(cfg, args.config.as_deref()));
    let bands = if let Some(t) = args.calibrate_until {
        let first: Vec<Sample> = rec.samples.iter().copied().filter(|s| s.time < t).collect();
        let stored = calibrate(&first, &format!("the first {t} s"))?;
        settings.calibration.uncalibrated_alarm = UncalibratedAlarm::Disarmed;
        ReplayBands {
            initial: prior,
            switches: vec![(t, calibrated(&stored, 2)?)],
            commissioning: None,
        }
    } else if let Some(other) = &args.calibrate_on {
        let (other, healthy) = open_recording(other, None, &args.topics)?;
        let stored = calibrate(&healthy.samples, &other.display().to_string())?;
        ReplayBands::fixed(calibrated(&stored, 2)?)
    } else if args.commission {
        settings.calibration.uncalibrated_alarm = UncalibratedAlarm::Disarmed;
        let c = Commissioner::new(
            Commissioning::Learn,
            &cfg.calibration,
            builder.builder.options().speed_range,
        )
        .map_err(anyhow::Error::msg)?;
        ReplayBands {
            initial: prior,
            switches: Vec::new(),
            commissioning: Some((c, &builder)),
        }
    } else if let Some(path) = stored_file {
        let store = read_store(&path)?;
        match &store.current {
            Some(c) => {
                say!(
                    "serving the calibration in {} (from {})",
                    path.display(),
                    c.source
                );
                ReplayBands::fixed(calibrated(c, 2)?)
            }
            None => ReplayBands::fixed(prior),
        }
    } else {
        ReplayBands::fixed(prior)
    };
    let r = replay_with(&rec.samples, bands, &settings);
    let d = diagnose_all(&builder, &r.diagnosis_requests);
    Ok((r, d))
}

/// Alarms and refusals, for the terminal.
pub fn print_summary(r: &Replay) {
    let c = r.counters;
    say!(
        "{} predictions ({} outside the band's range), {} measurements; refused: {} speeds, {} measurements",
        c.predictions, c.out_of_range, c.measurements, c.bad_speed, c.bad_measurement
    );
    for x in r.rejections.iter().take(5) {
        say!("  sample {} at {:.3} s: {}", x.sample, x.time, x.reason);
    }
    if r.rejections.len() > 5 {
        say!("  … and {} more", r.rejections.len() - 5);
    }
    say!("alarms raised: {}", r.raised().len());
    for a in raised_rows(r) {
        say!(
            "  at {} s, {} r/min: measured {} µm > threshold {} µm",
            a[0],
            a[1],
            a[2],
            a[3]
        );
    }
    say!(
        "early warnings (CUSUM on the residual, both ways): {}",
        r.detections.len()
    );
    for d in &r.detections {
        say!(
            "  early warning at {:.2} s: {} by {:+.1} % ({:+.1} noise σ) since {:.2} s{}",
            d.time,
            d.direction.name(),
            100.0 * d.size,
            d.shift,
            d.onset,
            d.cleared
                .map_or(String::new(), |t| format!(", over at {t:.2} s"))
        );
    }
}
