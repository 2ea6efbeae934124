//! `gearbox_monitor validate-detection [--plants 20] [--hours 6] [--runs 10] --out DIR`: the early
//! warning at scale (crate::validation::detector). False alerts over `plants` × `hours` of healthy
//! operation of seeded, each self-calibrated plants on several profiles inside the paper's range,
//! at the default one-year interval and at 1 h and 10 min (where the configured rate allows some,
//! so that the real one can be compared with it); then the time to detection against the size of
//! a bearing-damping loss and a bearing-stiffness loss and gain (`runs` runs per size), with the
//! onset estimate's error and the threshold alarm beside it. Writes `detection_validation.json`.

use super::out::say;
use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use rand::rngs::StdRng;
use rand::SeedableRng;
use serde_json::json;

use super::common::{load_config, output_dir, write_file};
use crate::validation::detector::{delay_curve, false_alerts, DelayPoint};
use crate::validation::studies::{draw_truth, FaultKind};
use crate::validation::{paper_profile, Bench, Run};

/// Arguments of `validate-detection`.
#[derive(Debug, Args)]
pub struct ValidateDetectionArgs {
    /// Configuration file (YAML) of the node's model; the built-in paper system without one.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Plants of the false-alert study (each calibrated on its own healthy run).
    #[arg(long, default_value_t = 20)]
    pub plants: usize,
    /// Healthy operation of each plant [h].
    #[arg(long, default_value_t = 6.0)]
    pub hours: f64,
    /// Runs per change size of the time-to-detection curve.
    #[arg(long, default_value_t = 10)]
    pub runs: usize,
    /// Seed of the plants.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder.
    #[arg(long, default_value = "out/validate-detection")]
    pub out: PathBuf,
}

fn show(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.2}"))
}

fn print_curve(points: &[DelayPoint]) {
    for p in points {
        say!(
            "  {:?} {:>4.0} %: early warning in {}/{} runs, delay median {} s (10–90 %: {}–{} s), onset error median {} s; alarm in {}/{}, median {} s; early warnings before the onset: {}",
            p.kind,
            100.0 * p.level,
            p.detected,
            p.runs,
            show(p.delay_median),
            show(p.delay_p10),
            show(p.delay_p90),
            show(p.onset_error_median),
            p.alarm_detected,
            p.runs,
            show(p.alarm_delay_median),
            p.early_before_onset
        );
    }
}

/// Runs `validate-detection`.
pub fn run(args: &ValidateDetectionArgs) -> anyhow::Result<()> {
    let cfg = load_config(args.config.as_deref())?;
    let dir = output_dir(&args.out)?;
    let (rate, noise) = (25.0, 0.02);
    let paper = paper_profile(40.0);
    let bench = Bench::new(&cfg, &cfg, None, paper.low * 0.98, paper.high * 1.02)?;

    let t = Instant::now();
    let fa = false_alerts(
        &bench,
        args.plants,
        args.hours,
        paper,
        rate,
        noise,
        args.seed,
    )?;
    say!(
        "false alerts: {} plants × {:.1} h, {} healthy measurements ({:.0} h of operation), {:.0} s",
        fa.plants.len(),
        args.hours,
        fa.measurements,
        fa.operating_s / 3600.0,
        t.elapsed().as_secs_f64()
    );
    for c in &fa.intervals {
        say!(
            "  false-alarm interval {:.0} s: {} early warnings, the configured rate allows {:.2}",
            c.interval_s,
            c.early_warnings,
            c.allowed
        );
    }
    say!("  threshold alarms: {}", fa.alarms);

    // The curve on one calibrated plant at excitation 1.2.
    let t = Instant::now();
    let mut rng = StdRng::seed_from_u64(args.seed + 2200);
    let mut truth = draw_truth(&bench, (1.2, 1.2), &mut rng);
    truth.excitation = 1.2;
    let o = bench.calibrate(&bench.simulate(&Run::healthy(truth, paper, 61))?, 61)?;
    let band = bench.calibrated(&o.stored)?;
    let levels = [0.01, 0.02, 0.03, 0.05, 0.07, 0.1, 0.15, 0.2, 0.3, 0.4];
    let mut curves = Vec::new();
    for kind in [
        FaultKind::DampingLoss,
        FaultKind::StiffnessLoss,
        FaultKind::StiffnessGain,
    ] {
        let c = delay_curve(
            &bench, truth, &*band, kind, &levels, args.runs, paper, 0.25, rate, noise, 300,
        )?;
        curves.extend(c);
    }
    say!(
        "time to detection, one calibrated plant (excitation 1.2), fault at 10 s of 40 s, {} runs per size, {:.0} s:",
        args.runs,
        t.elapsed().as_secs_f64()
    );
    print_curve(&curves);
    let doc = json!({
        "noise": noise,
        "rate_hz": rate,
        "seed": args.seed,
        "false_alerts": fa,
        "time_to_detection": {
            "truth": [truth.excitation, truth.mesh_stiffness, truth.bearing_stiffness, truth.bearing_damping],
            "onset_s": 10.0,
            "points": curves,
        },
    });
    let path = write_file(
        &dir,
        "detection_validation.json",
        &(serde_json::to_string_pretty(&doc)? + "\n"),
    )?;
    say!("wrote {}", path.display());
    Ok(())
}
