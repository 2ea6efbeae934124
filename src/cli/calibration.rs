//! The calibration pieces that `calibrate` and `replay --commission` share: the prior band, the
//! calibration of a recording's healthy samples, and the findings in words.

use std::time::Instant;

use anyhow::Context;

use crate::calibration::data::pair_samples;
use crate::calibration::Regime;
use crate::calibration::{
    CalibrationOptions, Coverage, Identification, Outcome, RotorCalibrator, SpeedBins, Unknown,
};
use crate::config::Config;
use crate::surrogate::{RotorBandBuilder, SpeedSurrogate};
use crate::telemetry::Sample;
use crate::units;

/// The prior band the data are detrended with, and the calibration of `samples` under `cfg`.
pub struct Calibrated {
    pub prior: SpeedSurrogate,
    pub bins: SpeedBins,
    pub outcome: Outcome,
    /// Seconds of the calibration proper (binning, forward model, MCMC) [s].
    pub seconds: f64,
}

/// The prior band of `cfg` (the node's `uncertain` boxes, its excitation interval).
pub fn prior_band(cfg: &Config, builder: &RotorBandBuilder) -> anyhow::Result<SpeedSurrogate> {
    let p = cfg.node.uncertain_params();
    builder
        .build_with_excitation(&p.intervals(), &p.excitation_interval())
        .context("building the prior band")
}

/// Calibrates the model of `builder` (made from `cfg`) on the healthy `samples` (SI, time order).
pub fn calibrate_samples(
    cfg: &Config,
    builder: &RotorBandBuilder,
    samples: &[Sample],
    source: &str,
    opts: &CalibrationOptions,
) -> anyhow::Result<Calibrated> {
    let prior = prior_band(cfg, builder)?;
    let t0 = Instant::now();
    let pairs = pair_samples(samples, opts.pair_max_age, opts.max_gap)?;
    let (lo, hi) = builder.options().speed_range;
    let mut bins = SpeedBins::new(lo, hi, opts.bin_width)?;
    let reference = |s: f64| prior.query(s).map_or(f64::NAN, |b| b.mean);
    for &(_, speed, measured) in &pairs {
        bins.push(speed, measured, reference(speed));
    }
    bins.finish();
    let created = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64());
    let outcome = RotorCalibrator::new(builder).calibrate(
        &bins,
        &reference,
        &cfg.node.uncertain_params().intervals(),
        source,
        created,
        opts,
    )?;
    Ok(Calibrated {
        prior,
        bins,
        outcome,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// What an engineer should read first, in words.
pub fn findings(o: &Outcome, cfg: &Config, coverage: &Coverage) -> Vec<String> {
    let s = &o.inference.summary;
    let get = |u: Unknown| &s[u.index()];
    let mut f = Vec::new();
    let span = format!(
        "{:.0}–{:.0} r/min",
        units::to_rpm(coverage.low),
        units::to_rpm(coverage.high)
    );
    let exc = get(Unknown::Excitation);
    f.push(format!(
        "excitation level {:.3} × the configured load (90 % interval {:.3}–{:.3})",
        exc.q50, exc.q05, exc.q95
    ));
    let scales = [
        Unknown::MeshStiffness,
        Unknown::BearingStiffness,
        Unknown::BearingDamping,
    ];
    let (known, unknown): (Vec<_>, Vec<_>) = scales
        .iter()
        .map(|&u| get(u))
        .partition(|x| x.identification == Identification::Identified);
    match o.inference.regime {
        Regime::LevelOnly => f.push(format!(
            "over {span} the recording identifies the level only: {} are not identified (information ratios {}: 1 when the data add nothing, under 0.5 identified; posterior width ratios {}) — every scale acts as a level shift there, and a posterior narrower than its box is the box's doing; a wider run-up identifies the bearing terms",
            unknown.iter().map(|x| x.unknown.name()).collect::<Vec<_>>().join(", "),
            unknown.iter().map(|x| format!("{:.2}", x.information_ratio)).collect::<Vec<_>>().join(", "),
            unknown.iter().map(|x| format!("{:.2}", x.width_ratio)).collect::<Vec<_>>().join(", ")
        )),
        Regime::LevelAndShape => f.push(format!(
            "over {span} the recording identifies the level and {} (information ratios {}); {} are not identified by it",
            known.iter().map(|x| x.unknown.name()).collect::<Vec<_>>().join(", "),
            known.iter().map(|x| format!("{:.2}", x.information_ratio)).collect::<Vec<_>>().join(", "),
            if unknown.is_empty() { "none".to_string() } else { unknown.iter().map(|x| x.unknown.name()).collect::<Vec<_>>().join(", ") }
        )),
        Regime::Nothing => f.push(format!("over {span} the recording identifies nothing: the data are too few or too noisy")),
    }
    for x in s.iter().filter(|x| x.edge.is_some()) {
        f.push(format!(
            "{} presses against the {} side of its prior box [{:.3}, {:.3}]: the data pull that way by {:.1} σ and want a value outside it — widen `node.uncertain.{}` or suspect the model",
            x.unknown.name(),
            match x.edge { Some(crate::calibration::posterior::Edge::Lower) => "lower", _ => "upper" },
            x.prior.range().0,
            x.prior.range().1,
            x.pull.abs(),
            x.unknown.name()
        ));
    }
    if coverage.outliers > 0 {
        let total = coverage.samples + coverage.outliers;
        f.push(format!(
            "{} of {} samples ({:.2} %) set aside as outliers (over {} noise σ from the median of their neighbours in time); the noise and the bins are of the rest",
            coverage.outliers,
            total,
            100.0 * coverage.outliers as f64 / total as f64,
            crate::calibration::data::OUTLIER_SIGMAS
        ));
    }
    let fit = &o.inference.fit;
    f.push(format!(
        "misfit {:.2}: residual σ {:.2} % against a model-free noise of {:.2} % (limit {})",
        fit.misfit,
        100.0 * fit.noise_posterior,
        100.0 * fit.noise_reference,
        cfg.calibration.acceptance.max_misfit
    ));
    let margin = cfg.node.alarm.margin;
    f.push(format!(
        "the alarm margin {:.0} % covers {:.1} σ of measurement noise",
        100.0 * margin,
        margin / fit.noise_reference.max(1e-12)
    ));
    f
}
