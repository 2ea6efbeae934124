//! `gearbox_monitor bench`: timing figures printed as JSON. Medians over repeats, and every
//! comparison a ratio measured in the same run (the machines are shared and noisy).

use super::out::say;
use std::time::Instant;

use anyhow::Context;
use clap::{Args, ValueEnum};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde_json::json;

use super::common::load_config;
use crate::response::rotor::RotorSetup;
use crate::response::{DirectSolver, LowRankPoint, LowRankSweep, Scales};
use crate::units;

/// What to measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BenchTarget {
    /// Direct solve against a low-rank sample, and a 20,000-sample × 501-speed sweep.
    Response,
}

/// Arguments of `bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// What to measure.
    pub target: BenchTarget,
    /// Configuration file (YAML); the built-in paper system without one.
    #[arg(long)]
    pub config: Option<std::path::PathBuf>,
    /// Repeats of each measurement; the median is reported.
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
    /// Parameter samples of the sweep.
    #[arg(long, default_value_t = 20_000)]
    pub samples: usize,
    /// Speeds of the sweep.
    #[arg(long, default_value_t = 501)]
    pub speeds: usize,
}

/// Median of the wall-clock times of `repeats` runs of `f` [s].
pub fn median_seconds(repeats: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..repeats.max(1))
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// Runs `bench`.
pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    match args.target {
        BenchTarget::Response => bench_response(&args),
    }
}

fn random_scales(rng: &mut StdRng, bearings: usize) -> Scales {
    Scales {
        mesh_stiffness: rng.random_range(0.5..1.5),
        bearing_stiffness: (0..bearings).map(|_| rng.random_range(0.5..1.5)).collect(),
        bearing_damping: (0..bearings).map(|_| rng.random_range(0.5..1.5)).collect(),
    }
}

fn bench_response(args: &BenchArgs) -> anyhow::Result<()> {
    let cfg = load_config(args.config.as_deref())?;
    let RotorSetup {
        rotor,
        system: sys,
        excitation,
        monitored_dof,
    } = RotorSetup::from_config(&cfg).context("building the rotor model")?;
    let out = [monitored_dof];
    let nb = sys.supports.len();
    let mut rng = StdRng::seed_from_u64(1);
    let speed = units::rpm(5929.0);

    // One speed: a full direct solve against one low-rank sample.
    let direct = DirectSolver::new(&sys, excitation)?;
    let probe = random_scales(&mut rng, nb);
    let t_direct = median_seconds(args.repeats, || {
        std::hint::black_box(direct.solve(speed, &probe, &out).unwrap());
    });
    let t_setup = median_seconds(args.repeats, || {
        std::hint::black_box(LowRankPoint::new(&sys, &excitation, speed, &out).unwrap());
    });
    let point = LowRankPoint::new(&sys, &excitation, speed, &out)?;
    let batch: Vec<Scales> = (0..10_000).map(|_| random_scales(&mut rng, nb)).collect();
    let mut buf = [faer::c64::ZERO];
    let t_sample = median_seconds(args.repeats, || {
        for s in &batch {
            point.solve_into(s, &mut buf);
            std::hint::black_box(buf[0]);
        }
    }) / batch.len() as f64;

    // Spot check: low-rank against direct at a few speeds and draws.
    let check_speeds = [units::rpm(5600.0), speed, units::rpm(6100.0)];
    let mut worst: f64 = 0.0;
    for &w in &check_speeds {
        let p = LowRankPoint::new(&sys, &excitation, w, &out)?;
        for _ in 0..5 {
            let s = random_scales(&mut rng, nb);
            let a = direct.solve(w, &s, &out)?[0];
            let b = p.solve(&s)[0];
            worst = worst.max((a - b).norm() / a.norm());
        }
    }

    // The whole sweep: factorize every speed, then every sample at every speed.
    let speeds = crate::cli::args::linspace(units::rpm(5600.0), units::rpm(6100.0), args.speeds);
    let samples: Vec<Scales> = (0..args.samples)
        .map(|_| random_scales(&mut rng, nb))
        .collect();
    let mut t_factor_all = Vec::new();
    let t_sweep = median_seconds(args.repeats.min(3), || {
        let t0 = Instant::now();
        let sweep = LowRankSweep::new(&sys, &excitation, &speeds, &out).unwrap();
        t_factor_all.push(t0.elapsed().as_secs_f64());
        std::hint::black_box(sweep.amplitudes(&samples, 0).unwrap());
    });
    t_factor_all.sort_by(f64::total_cmp);
    let report = json!({
        "benchmark": "response",
        "model": { "dofs": rotor.ndof, "meshes": sys.meshes.len(), "bearings": nb, "rank": sys.rank() },
        "repeats": args.repeats,
        "threads": rayon::current_num_threads(),
        "one_speed_rpm": 5929.0,
        "direct_solve_s": t_direct,
        "low_rank_setup_s": t_setup,
        "low_rank_sample_s": t_sample,
        "direct_over_low_rank_sample": t_direct / t_sample,
        "spot_check_max_relative_difference": worst,
        "sweep": {
            "samples": args.samples,
            "speeds": args.speeds,
            "total_s": t_sweep,
            "factorizations_s": t_factor_all[t_factor_all.len() / 2],
            "per_sample_speed_s": t_sweep / (args.samples * args.speeds) as f64,
        },
        "goals": { "ratio_min": 100.0, "sweep_max_s": 10.0, "spot_check_max": 1e-9 },
    });
    say!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
