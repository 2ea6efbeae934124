//! `gearbox_monitor validate-calibration [--plants 20] --out DIR`: can the calibration be trusted?
//! Seeded simulated plants, calibrated and replayed through the node's monitor: coverage of the
//! posterior intervals, false alarms after calibration, detection limits calibrated against
//! uncalibrated, model-form errors flagged by the misfit, and the time of each calibration.
//! Writes `validation.json` and prints a summary.

use super::out::say;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use rand::rngs::StdRng;
use rand::SeedableRng;
use serde_json::json;

use super::common::{load_config, output_dir, write_file};
use crate::config::model::ShaftName;
use crate::config::Config;
use crate::telemetry::plant::{SpeedProfile, TrueParameters};
use crate::validation::studies::{
    coverage, detection, draw_truth, healthy_alarms, healthy_counts, healthy_profiles,
    CoverageReport, FaultKind,
};
use crate::validation::{Bench, Run};

/// Arguments of `validate-calibration`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Configuration file (YAML) of the node's model; the built-in paper system without one.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Plants of each coverage study.
    #[arg(long, default_value_t = 40)]
    pub plants: usize,
    /// Healthy replays of each false-alarm count.
    #[arg(long, default_value_t = 20)]
    pub healthy: usize,
    /// Seed of the plants.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Length of the long healthy run of one calibrated plant, for the early warning's false
    /// alerts [h] (0: none).
    #[arg(long, default_value_t = 24.0)]
    pub long_run_hours: f64,
    /// Output folder.
    #[arg(long, default_value = "out/validate")]
    pub out: PathBuf,
}

/// `cfg` with bearing `index` (0-based) moved to the centre of the next segment of its shaft:
/// a plant that the node's model cannot describe exactly.
pub fn bearing_moved(cfg: &Config, index: usize) -> anyhow::Result<Config> {
    let mut c = cfg.clone();
    let b = c
        .model
        .bearings
        .get_mut(index)
        .with_context(|| format!("no bearing {index}"))?;
    let shaft = match b.shaft {
        ShaftName::Pinion => &cfg.model.pinion,
        ShaftName::Gear => &cfg.model.gear,
    };
    let mut start = 0.0;
    let mut centres = Vec::new();
    for l in &shaft.lengths_mm {
        centres.push(start + 0.5 * l);
        start += l;
    }
    let k = centres
        .iter()
        .position(|&z| (z - b.z_mm).abs() < 1e-6)
        .context("the bearing is not at a segment centre")?;
    let next = if k + 1 < centres.len() { k + 1 } else { k - 1 };
    b.z_mm = centres[next];
    c.validate()?;
    Ok(c)
}

fn print_coverage(name: &str, r: &CoverageReport) {
    say!(
        "coverage, {name} ({:.0}–{:.0} r/min, {} plants): identified unknowns {:.0} %, all unknowns {:.0} %",
        r.profile.low_rpm,
        r.profile.high_rpm,
        r.cases.len(),
        100.0 * r.identified_coverage,
        100.0 * r.overall_coverage
    );
    for u in &r.per_unknown {
        say!(
            "  {:<18} held the truth in {:>2}/{:<2} plants; identified in {:>2}, of which held {:>2}",
            u.unknown, u.covered, u.cases, u.identified_cases, u.identified_covered
        );
    }
}

/// Runs `validate-calibration`.
pub fn run(args: &ValidateArgs) -> anyhow::Result<()> {
    let cfg = load_config(args.config.as_deref())?;
    let dir = output_dir(&args.out)?;
    let (rate, noise) = (25.0, 0.02);
    // The paper's range, one 40 s run-up and run-down (1001 samples), and a wide run-up.
    let (paper, wide) = (
        crate::validation::paper_profile(40.0),
        crate::validation::wide_profile(40.0),
    );
    let t0 = Instant::now();
    let bench = Bench::new(&cfg, &cfg, None, paper.low * 0.98, paper.high * 1.02)?;
    let bench_wide = Bench::new(&cfg, &cfg, None, wide.low * 0.98, wide.high * 1.02)?;
    say!(
        "models and plants set up in {:.1} s",
        t0.elapsed().as_secs_f64()
    );

    // Coverage: excitation from −50 % to +100 % of nominal, scales anywhere in their boxes.
    let t = Instant::now();
    let cov = coverage(
        &bench,
        args.plants,
        args.seed,
        (0.5, 2.0),
        paper,
        rate,
        noise,
    )?;
    let t_cov = t.elapsed().as_secs_f64() / args.plants.max(1) as f64;
    print_coverage("paper range", &cov);
    let cov_wide = coverage(
        &bench_wide,
        args.plants,
        args.seed + 500,
        (0.5, 2.0),
        wide,
        rate,
        noise,
    )?;
    print_coverage("wide run-up", &cov_wide);

    // False alarms: plants of the coverage study, calibrated, then healthy runs with other
    // seeds and other profiles inside the calibrated range.
    let mut fa = Vec::new();
    for case in cov.cases.iter().take(5) {
        let truth = TrueParameters {
            excitation: case.truth[0],
            mesh_stiffness: case.truth[1],
            bearing_stiffness: case.truth[2],
            bearing_damping: case.truth[3],
        };
        let samples = bench.simulate(&Run::healthy(truth, paper, case.seed ^ 0x5eed))?;
        let o = bench.calibrate(&samples, case.seed)?;
        let band = bench.calibrated(&o.stored)?;
        let [count, early] = healthy_counts(
            &bench,
            truth,
            &*band,
            &healthy_profiles(paper, args.healthy),
            rate,
            noise,
            case.seed,
        )?;
        let prior = healthy_alarms(
            &bench,
            truth,
            &*bench.prior_band,
            &healthy_profiles(paper, args.healthy),
            rate,
            noise,
            case.seed,
        )?;
        say!(
            "false alarms, plant {} (excitation {:.2}): calibrated {} alarms and {} early warnings in {} healthy runs; prior band {} runs of {} in alarm",
            case.seed, case.truth[0], count.alarms, early.alarms, count.runs, prior.alarmed_runs, prior.runs
        );
        fa.push(
            json!({"seed": case.seed, "truth": case.truth, "calibrated": count, "early_warning": early, "prior": prior}),
        );
    }

    // Detection limits: a plant inside the prior (excitation as configured) so that the prior
    // band is a fair comparison, and the plant 30 % above it.
    let mut det = Vec::new();
    let mut rng = StdRng::seed_from_u64(args.seed + 900);
    for excitation in [1.0, 1.3] {
        let mut truth = draw_truth(&bench, (excitation, excitation), &mut rng);
        truth.excitation = excitation;
        let samples = bench.simulate(&Run::healthy(truth, paper, 4242))?;
        let o = bench.calibrate(&samples, 4242)?;
        let band = bench.calibrated(&o.stored)?;
        for (kind, levels) in [
            (
                FaultKind::DampingLoss,
                vec![0.01, 0.02, 0.03, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5],
            ),
            (
                FaultKind::StiffnessLoss,
                vec![0.01, 0.02, 0.03, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4],
            ),
            (
                FaultKind::StiffnessGain,
                vec![0.01, 0.02, 0.03, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4],
            ),
        ] {
            let r = detection(
                &bench,
                truth,
                &*band,
                kind,
                &levels,
                paper,
                0.25,
                args.healthy,
                rate,
                noise,
                77,
            )?;
            let show = |l: Option<f64>| l.map_or("none".into(), |v| format!("{:.0} %", 100.0 * v));
            say!(
                "detection, {kind:?}, plant at excitation {excitation}: early warning {} (false alerts {}/{} runs), model-free baseline {} (false alerts {}/{} runs), calibrated alarm {} (false alarms {}/{} runs), prior band {} (false alarms {}/{} runs)",
                show(r.limit_early),
                r.healthy_early.alarmed_runs,
                r.healthy_early.runs,
                show(r.limit_baseline),
                r.healthy_baseline.alarmed_runs,
                r.healthy_baseline.runs,
                show(r.limit_calibrated),
                r.healthy_calibrated.alarmed_runs,
                r.healthy_calibrated.runs,
                show(r.limit_prior),
                r.healthy_prior.alarmed_runs,
                r.healthy_prior.runs,
            );
            let delay = |d: Option<f64>| d.map_or("never".into(), |d| format!("{d:.2} s"));
            for row in r
                .rows
                .iter()
                .filter(|x| [0.05, 0.1, 0.4].contains(&x.level))
            {
                say!(
                    "  {:.0} %: early warning {} after onset (onset estimate off by {}), model-free baseline {}, calibrated alarm {}",
                    100.0 * row.level,
                    delay(row.delay_early),
                    row.onset_error_early
                        .map_or("-".into(), |e| format!("{e:+.2} s")),
                    delay(row.delay_baseline),
                    delay(row.delay_calibrated)
                );
            }
            det.push(serde_json::to_value(&r)?);
        }
    }

    // A long healthy run of one calibrated plant: the calibration's own error must not
    // accumulate into an alert. At the configured interval (one year) none is due; at 1 h and
    // 10 min the count says how the real rate compares with the configured one.
    let mut long = serde_json::Value::Null;
    if args.long_run_hours > 0.0 {
        let mut rng = StdRng::seed_from_u64(args.seed + 1100);
        let mut truth = draw_truth(&bench, (1.2, 1.2), &mut rng);
        truth.excitation = 1.2;
        let o = bench.calibrate(&bench.simulate(&Run::healthy(truth, paper, 51))?, 51)?;
        let band = bench.calibrated(&o.stored)?;
        let duration = args.long_run_hours * 3600.0;
        let day = SpeedProfile {
            duration,
            cycles: (duration / paper.duration).ceil().max(1.0) as u32,
            ..paper
        };
        let t = Instant::now();
        let samples = bench.simulate(&Run::healthy(truth, day, 52))?;
        let mut rows = Vec::new();
        for interval in [crate::detection::YEAR, 3600.0, 600.0] {
            let mut settings = bench.settings.clone();
            settings.detection.false_alarm_interval = interval;
            let r = crate::telemetry::replay::replay(&samples, &*band, &settings);
            let expected_at_most = duration / interval;
            say!(
                "a {:.0} h healthy run of a calibrated plant ({} measurements), false-alarm interval {:.0} s: {} early warnings (the configured rate allows {:.2}), {} alarms",
                args.long_run_hours,
                r.counters.measurements,
                interval,
                r.detections.len(),
                expected_at_most,
                r.raised().len()
            );
            rows.push(json!({
                "false_alarm_interval_s": interval,
                "measurements": r.counters.measurements,
                "early_warnings": r.detections.len(),
                "configured_rate_allows": expected_at_most,
                "alarms": r.raised().len(),
            }));
        }
        long = json!({"hours": args.long_run_hours, "truth": [truth.excitation, truth.mesh_stiffness, truth.bearing_stiffness, truth.bearing_damping], "runs": rows, "seconds": t.elapsed().as_secs_f64()});
    }

    // Model-form errors: a bearing one segment away, and an unbalance added to the
    // transmission error. The misfit must flag them.
    let mut form = Vec::new();
    let mut rng = StdRng::seed_from_u64(args.seed + 1300);
    let moved = bearing_moved(&cfg, 1)?;
    for (name, plant_cfg, extra) in [
        ("bearing 2 one segment outboard", moved.clone(), None),
        (
            "unbalance 5000 g·mm at the monitored point added",
            cfg.clone(),
            Some((5000.0, 90.0)),
        ),
        ("the model itself (control)", cfg.clone(), None),
    ] {
        let b = Bench::new(&cfg, &plant_cfg, extra, wide.low * 0.98, wide.high * 1.02)?;
        let mut truth = draw_truth(&b, (1.2, 1.2), &mut rng);
        truth.excitation = 1.2;
        let samples = b.simulate(&Run::healthy(truth, wide, 99))?;
        let t = Instant::now();
        let o = b.calibrate(&samples, 99)?;
        say!(
            "model form, {name}: misfit {:.2} ({}) in {:.2} s",
            o.inference.fit.misfit,
            if o.accepted() { "accepted" } else { "refused" },
            t.elapsed().as_secs_f64()
        );
        form.push(json!({
            "plant": name,
            "misfit": o.inference.fit.misfit,
            "accepted": o.accepted(),
            "refusals": o.refusals.iter().map(|r| r.to_string()).collect::<Vec<_>>(),
        }));
    }
    let report = json!({
        "coverage_paper_range": cov,
        "coverage_wide_run_up": cov_wide,
        "false_alarms": fa,
        "detection": det,
        "long_healthy_run": long,
        "model_form": form,
        "seconds_per_coverage_plant": t_cov,
        "seconds_total": t0.elapsed().as_secs_f64(),
    });
    let p = write_file(
        &dir,
        "validation.json",
        &serde_json::to_string_pretty(&report)?,
    )?;
    say!(
        "wrote {} in {:.0} s",
        p.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
