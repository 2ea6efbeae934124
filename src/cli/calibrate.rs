//! `gearbox_monitor calibrate --input healthy.{csv,mcap} [--config F] --out DIR`: Bayesian model
//! updating from a recording of healthy operation (docs/calibration.md). Writes `summary.json`,
//! `draws.csv`, `bins.csv`, `predictive.svg`, `marginals.svg`, `traces.svg`, the interactive
//! `report.html`, and — when the result is accepted — `calibration.json`, `calibrated.yaml` (the
//! config, pointing at it) and `params.yaml` (a ROS parameter file that makes any node serve it).

use super::out::{say, tell};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};
use clap::Args;
use serde::Serialize;

use super::calibration::{calibrate_samples, findings};
use super::common::{load_config, output_dir, write_file};
use super::recording::{open_recording, Format, TopicArgs};
use crate::calibration::data::pair_samples;
use crate::calibration::inference::{BinFit, Fit, Regime, SamplerReport};
use crate::calibration::{
    CalibrationOptions, CalibrationStore, Coverage, Outcome, RotorCalibrator, Unknown,
    UnknownSummary,
};
use crate::plot::calibration::{
    marginals_svg, traces_svg, Marginal, PredictivePlot, SpeedBand, Trace,
};
use crate::report::{self, Report, Table};
use crate::surrogate::RotorBandBuilder;
use crate::units;

/// Arguments of `calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// A recording of healthy operation: CSV or rosbag2 MCAP (a bag folder stands for its .mcap).
    #[arg(long)]
    pub input: PathBuf,
    /// File format; from the extension without it.
    #[arg(long, value_enum)]
    pub format: Option<Format>,
    #[command(flatten)]
    pub topics: TopicArgs,
    /// Configuration file (YAML) of the model to calibrate; the built-in paper system without one.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/calibrate")]
    pub out: PathBuf,
    /// Calibrate on the samples before this time only [s] (the first part of a recording).
    #[arg(long)]
    pub until: Option<f64>,
    /// Seed of the sampler (default: `calibration.sampler.seed` of the config).
    #[arg(long)]
    pub seed: Option<u64>,
}

/// `summary.json`.
#[derive(Debug, Serialize)]
struct Summary<'a> {
    input: String,
    accepted: bool,
    refusals: Vec<String>,
    regime: Regime,
    findings: Vec<String>,
    coverage: Coverage,
    unknowns: &'a [UnknownSummary],
    correlations: Correlations,
    fit: &'a Fit,
    sampler: SamplerReport,
    seconds: Seconds,
}

#[derive(Debug, Serialize)]
struct Correlations {
    order: Vec<&'static str>,
    matrix: [[f64; 5]; 5],
}

#[derive(Debug, Serialize)]
struct Seconds {
    model_and_prior_band: f64,
    calibration: f64,
    calibrated_band: f64,
}

/// The calibrated config: `cfg_text` (the input config, or the built-in one) pointing at
/// `calibration.json` beside it, commissioning off.
fn calibrated_config(cfg_text: &str, input: &Path) -> anyhow::Result<String> {
    let mut v: serde_yaml_ng::Value =
        serde_yaml_ng::from_str(cfg_text).context("re-reading the configuration")?;
    let map = v
        .as_mapping_mut()
        .context("the configuration is not a mapping")?;
    let node = map
        .entry("node".into())
        .or_insert_with(|| serde_yaml_ng::Value::Mapping(Default::default()));
    let node = node.as_mapping_mut().context("`node` is not a mapping")?;
    let cal = node
        .entry("calibration".into())
        .or_insert_with(|| serde_yaml_ng::Value::Mapping(Default::default()));
    let cal = cal
        .as_mapping_mut()
        .context("`node.calibration` is not a mapping")?;
    cal.insert("file".into(), "calibration.json".into());
    cal.insert("commissioning".into(), "off".into());
    let body = serde_yaml_ng::to_string(&v)?;
    Ok(format!(
        "# gearbox_monitor configuration calibrated by `gearbox_monitor calibrate --input {}`.\n\
         # node.calibration.file is relative to this file; the band it makes is the posterior\n\
         # predictive band of the calibrated machine (README, \"What the bounds mean\").\n{body}",
        input.display()
    ))
}

/// The posterior summary of each unknown: name, mean, std, 5/50/95 % quantiles (factors or
/// ratios), posterior/prior width ratio, the data's own (information) ratio, identification
/// (from the latter), split R̂ and ESS.
fn unknown_rows(o: &Outcome) -> Vec<[String; 11]> {
    o.inference
        .summary
        .iter()
        .map(|s| {
            [
                s.unknown.name().to_string(),
                format!("{:.4}", s.mean),
                format!("{:.4}", s.std),
                format!("{:.4}", s.q05),
                format!("{:.4}", s.q50),
                format!("{:.4}", s.q95),
                format!("{:.3}", s.width_ratio),
                format!("{:.3}", s.information_ratio),
                format!("{:?}", s.identification).to_lowercase(),
                format!("{:.3}", s.rhat),
                format!("{:.0}", s.ess),
            ]
        })
        .collect()
}

/// Writes the table of unknowns to the terminal.
fn print_table(o: &Outcome) {
    say!(
        "{:<18} {:>9} {:>9} {:>9} {:>9} {:>9} {:>7} {:>7}  {:<15} {:>6} {:>6}",
        "unknown",
        "mean",
        "std",
        "5 %",
        "50 %",
        "95 %",
        "ratio",
        "info",
        "identified",
        "R̂",
        "ESS"
    );
    for r in unknown_rows(o) {
        say!(
            "{:<18} {:>9} {:>9} {:>9} {:>9} {:>9} {:>7} {:>7}  {:<15} {:>6} {:>6}",
            r[0],
            r[1],
            r[2],
            r[3],
            r[4],
            r[5],
            r[6],
            r[7],
            r[8],
            r[9],
            r[10]
        );
    }
}

/// The interactive report: the verdict and findings, data against the bands, the posterior
/// summary, the marginals and the chains.
fn calibration_report(
    o: &Outcome,
    findings: &[String],
    plot: &PredictivePlot,
    marginals: &[Marginal],
    traces: &[Trace],
) -> Report {
    let table = Table::new(
        "Posterior summary (factors on the nominal; noise σ of ln amplitude)",
        &[
            "unknown",
            "mean [-]",
            "std [-]",
            "5 % [-]",
            "50 % [-]",
            "95 % [-]",
            "posterior/prior width [-]",
            "information ratio [-]",
            "identified",
            "R̂ [-]",
            "ESS [-]",
        ],
        unknown_rows(o).into_iter().map(Vec::from).collect(),
    );
    let mut r = Report::new(&plot.title);
    r.paragraph(&format!(
        "{}: {}",
        if o.accepted() { "accepted" } else { "refused" },
        o.refusals
            .iter()
            .map(|x| x.to_string())
            .chain(findings.iter().cloned())
            .collect::<Vec<_>>()
            .join("; ")
    ))
    .figure(report::calibration::predictive_figure(plot))
    .table(table)
    .figure(report::calibration::marginals_figure(
        "Posterior marginals (prior range shaded)",
        marginals,
    ))
    .figure(report::calibration::traces_figure(
        "Chains after burn-in (8 walkers)",
        traces,
    ));
    r
}

/// Runs `calibrate`.
pub fn run(args: &CalibrateArgs) -> anyhow::Result<()> {
    let (input, rec) = open_recording(&args.input, args.format, &args.topics)?;
    let cfg = load_config(args.config.as_deref())?;
    let cfg_text = match &args.config {
        Some(p) => std::fs::read_to_string(p)?,
        None => crate::config::DEFAULT_YAML.to_string(),
    };
    let mut samples = rec.samples.clone();
    if let Some(t) = args.until {
        samples.retain(|s| s.time < t);
    }
    let mut opts = CalibrationOptions::from_config(&cfg.calibration);
    if let Some(seed) = args.seed {
        opts.seed = seed;
    }
    let t0 = Instant::now();
    let builder = RotorBandBuilder::from_config(&cfg).context("building the model")?;
    let t_model = t0.elapsed().as_secs_f64();
    let c = calibrate_samples(
        &cfg,
        &builder,
        &samples,
        &input.display().to_string(),
        &opts,
    )?;
    let o = &c.outcome;
    let t1 = Instant::now();
    let table = RotorCalibrator::new(&builder)
        .table(&o.stored)
        .context("building the calibrated band")?;
    let t_band = t1.elapsed().as_secs_f64();
    let dir = output_dir(&args.out)?;
    let coverage = o.stored.coverage;

    // summary.json
    let summary = Summary {
        input: input.display().to_string(),
        accepted: o.accepted(),
        refusals: o.refusals.iter().map(|r| r.to_string()).collect(),
        regime: o.inference.regime,
        findings: findings(o, &cfg, &coverage),
        coverage,
        unknowns: &o.inference.summary,
        correlations: Correlations {
            order: Unknown::ALL.iter().map(|u| u.name()).collect(),
            matrix: o.inference.correlations,
        },
        fit: &o.inference.fit,
        sampler: o.inference.sampler,
        seconds: Seconds {
            model_and_prior_band: t_model,
            calibration: c.seconds,
            calibrated_band: t_band,
        },
    };
    write_file(
        &dir,
        "summary.json",
        &serde_json::to_string_pretty(&summary)?,
    )?;
    let mut draws =
        String::from("excitation,mesh_stiffness,bearing_stiffness,bearing_damping,noise\n");
    for d in &o.inference.draws {
        writeln!(draws, "{},{},{},{},{}", d[0], d[1], d[2], d[3], d[4])?;
    }
    write_file(&dir, "draws.csv", &draws)?;
    let mut bins = String::from("speed_rpm,samples,residual,standardized\n");
    for BinFit {
        speed,
        samples,
        residual,
        standardized,
    } in &o.inference.fit.bins
    {
        writeln!(
            bins,
            "{:.3},{},{:e},{:.4}",
            units::to_rpm(*speed),
            samples,
            residual,
            standardized
        )?;
    }
    write_file(&dir, "bins.csv", &bins)?;

    // Plots: data against the prior and the calibrated band over the recorded speeds (±5 %).
    let (lo, hi) = (coverage.low * 0.95, coverage.high * 1.05);
    let band_over = |t: &crate::surrogate::BandTable, label: &str| {
        let (a, b) = t.range();
        let (a, b) = (lo.max(a), hi.min(b));
        let n = 400;
        let speeds: Vec<f64> = (0..n)
            .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
            .collect();
        let q: Vec<_> = speeds.iter().map(|&s| t.query(s).unwrap()).collect();
        SpeedBand {
            label: label.to_string(),
            speed: speeds.iter().map(|&s| units::to_rpm(s)).collect(),
            lower: q.iter().map(|b| units::to_um(b.lower)).collect(),
            upper: q.iter().map(|b| units::to_um(b.upper)).collect(),
        }
    };
    let pairs = pair_samples(
        &samples,
        cfg.calibration.data.pair_max_age_s,
        cfg.calibration.data.max_gap_s,
    )?;
    let stride = (pairs.len() / 4000).max(1);
    let plot = PredictivePlot {
        title: format!("Calibration on {}", input.display()),
        bands: vec![
            band_over(&c.prior.table, "prior band (configured boxes)"),
            band_over(&table.table, "calibrated band (posterior predictive)"),
        ],
        samples: pairs
            .iter()
            .step_by(stride)
            .map(|p| (units::to_rpm(p.1), units::to_um(p.2)))
            .collect(),
        bin_means: o
            .bins
            .iter()
            .map(|b| (units::to_rpm(b.speed), units::to_um(b.mean.exp())))
            .collect(),
    };
    write_file(
        &dir,
        "predictive.svg",
        &plot.to_svg(1000, 640).map_err(anyhow::Error::msg)?,
    )?;
    let marg: Vec<Marginal> = Unknown::ALL
        .iter()
        .map(|&u| Marginal {
            name: axis_name(u),
            draws: o.inference.draws.iter().map(|d| d[u.index()]).collect(),
            prior: u.prior(&o.inference.priors).range(),
            truth: None,
        })
        .collect();
    write_file(
        &dir,
        "marginals.svg",
        &marginals_svg("Posterior marginals (prior range shaded)", &marg, 1100, 640)
            .map_err(anyhow::Error::msg)?,
    )?;
    let traces: Vec<Trace> = Unknown::ALL
        .iter()
        .map(|&u| Trace {
            name: match u {
                Unknown::Excitation => "ln excitation [-]".to_string(),
                Unknown::Noise => "ln noise σ [-]".to_string(),
                other => axis_name(other),
            },
            walkers: o.inference.trace(u, 8),
        })
        .collect();
    write_file(
        &dir,
        "traces.svg",
        &traces_svg("Chains after burn-in (8 walkers)", &traces, 1000, 900)
            .map_err(anyhow::Error::msg)?,
    )?;

    let html = write_file(
        &dir,
        "report.html",
        &calibration_report(o, &summary.findings, &plot, &marg, &traces).to_html(),
    )?;
    print_table(o);
    for line in &summary.findings {
        say!("- {line}");
    }
    say!(
        "calibration of {} samples in {:.2} s ({} walkers × {} steps, acceptance {:.2}); calibrated band in {:.2} s",
        coverage.samples,
        c.seconds,
        o.inference.sampler.walkers,
        o.inference.sampler.steps,
        o.inference.sampler.acceptance,
        t_band
    );
    if !o.accepted() {
        for r in &o.refusals {
            tell!("refused: {r}");
        }
        bail!(
            "calibration refused; nothing applied (see {}/summary.json, the plots and {})",
            dir.display(),
            html.display()
        );
    }
    let store = CalibrationStore {
        current: Some(o.stored.clone()),
        previous: None,
    };
    let cal = write_file(&dir, "calibration.json", &store.to_json())?;
    write_file(
        &dir,
        "calibrated.yaml",
        &calibrated_config(&cfg_text, &input)?,
    )?;
    let abs = std::fs::canonicalize(&cal).unwrap_or(cal.clone());
    write_file(
        &dir,
        "params.yaml",
        &format!(
            "# ROS 2 parameters of gearbox_monitor: serve the calibration made by `gearbox_monitor calibrate`\n\
             # on {}. Use with the configuration it was made with.\n/**:\n  ros__parameters:\n    calibration:\n      file: {}\n      commissioning: \"off\"\n",
            input.display(),
            serde_json::to_string(&abs.display().to_string())?
        ),
    )?;
    say!(
        "accepted: wrote {} (calibration.json, calibrated.yaml, params.yaml, summary.json, plots, report.html)",
        dir.display()
    );
    Ok(())
}

/// An unknown's axis title: what it is, with its unit (all are factors or ratios) [-].
fn axis_name(u: Unknown) -> String {
    match u {
        Unknown::Noise => "noise σ of ln amplitude [-]".to_string(),
        other => format!("{} factor [-]", other.name().replace('_', " ")),
    }
}
