//! `gearbox_monitor validate-vector [--plants 8] [--config F] --out DIR`: the vector test and the
//! diagnoses of a tracked order with a keyphasor, on raw-signal plants (docs/design.md §The vector
//! test, §Diagnosis "With the phase", "Across channels"). Seeded plants (the true scales drawn in
//! their boxes by `simulate`'s seed) of a configuration with 1X read on both sensors (the built-in
//! one plus `order1_a` on the accelerometer, unless `--config`), each run healthy and with one change
//! of every class (`simulate --waveforms` with the flags printed), replayed through the node's
//! tracking as `replay` does: false alerts, detection and its delay, and the last diagnosis of the
//! change, across channels and of the channel that alerted first, scored against the truth.
//! Writes `config.yaml` (the configuration, to reproduce any case with the CLI) and
//! `vector_validation.json`, and prints a summary.

use super::out::say;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::{Args, Parser};
use serde::Serialize;

use super::common::{output_dir, write_file};
use super::plant::{PlantArgs, PlantDefaults};
use super::raw::{channel_bands, simulate_raw, track_raw, RawArgs};
use crate::detection::VectorEvent;
use crate::diagnosis::{Diagnosis, Hypothesis};
use crate::node::diagnosis::ACROSS_CHANNELS;

/// Arguments of `validate-vector`.
#[derive(Debug, Args)]
pub struct ValidateVectorArgs {
    /// Configuration file (YAML) with a keyphasor and two or more tracked channels; the built-in
    /// one with 1X on the accelerometer too without it.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Plants (each run healthy and with every change).
    #[arg(long, default_value_t = 8)]
    pub plants: usize,
    /// Seed of the first plant (the others follow).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Healthy operation per plant and channel of the block-level false-alert study [h]
    /// (10 h × 8 plants × 3 channels ≈ 10⁷ blocks).
    #[arg(long, default_value_t = 10.0)]
    pub block_hours: f64,
    /// Output folder.
    #[arg(long, default_value = "out/validate-vector")]
    pub out: PathBuf,
}

/// `simulate`'s plant and raw-signal flags, parsed as the CLI parses them.
#[derive(Parser)]
struct Flags {
    #[command(flatten)]
    plant: PlantArgs,
    #[command(flatten)]
    raw: RawArgs,
}

/// A change the study injects at 55 % of the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
enum Change {
    Healthy,
    DampingLoss,
    StiffnessLoss,
    StiffnessGain,
    MeshWear,
    UnbalanceTurn,
    FirstSensorGain,
    SecondSensorGain,
}

impl Change {
    const ALL: [Change; 8] = [
        Change::Healthy,
        Change::DampingLoss,
        Change::StiffnessLoss,
        Change::StiffnessGain,
        Change::MeshWear,
        Change::UnbalanceTurn,
        Change::FirstSensorGain,
        Change::SecondSensorGain,
    ];

    /// Its name in the report.
    fn name(self) -> &'static str {
        match self {
            Change::Healthy => "healthy",
            Change::DampingLoss => "damping_loss",
            Change::StiffnessLoss => "stiffness_loss",
            Change::StiffnessGain => "stiffness_gain",
            Change::MeshWear => "mesh_wear",
            Change::UnbalanceTurn => "unbalance_turn",
            Change::FirstSensorGain => "first_sensor_gain",
            Change::SecondSensorGain => "second_sensor_gain",
        }
    }

    /// `simulate --waveforms` flags of the change (`sensors`: the configuration's, in order).
    fn flags(self, sensors: &[String]) -> Vec<String> {
        let gain = |k: usize| format!("{}=1.05", sensors.get(k).map_or("", String::as_str));
        match self {
            Change::Healthy => vec!["--damping-loss".into(), "0".into()],
            Change::DampingLoss => vec!["--damping-loss".into(), "0.05".into()],
            Change::StiffnessLoss | Change::StiffnessGain => vec![
                "--damping-loss".into(),
                "0".into(),
                "--stiffness-change".into(),
                if self == Change::StiffnessLoss {
                    "-0.05"
                } else {
                    "0.05"
                }
                .into(),
            ],
            Change::MeshWear => vec![
                "--damping-loss".into(),
                "0".into(),
                "--mesh-wear".into(),
                "0.05".into(),
            ],
            Change::UnbalanceTurn => vec![
                "--damping-loss".into(),
                "0".into(),
                "--unbalance-turn-deg".into(),
                "2".into(),
            ],
            Change::FirstSensorGain | Change::SecondSensorGain => vec![
                "--damping-loss".into(),
                "0".into(),
                "--sensor-gain".into(),
                gain(usize::from(self == Change::SecondSensorGain)),
            ],
        }
    }

    /// The cause a diagnosis should name: its hypothesis and, across channels, its subject.
    fn truth(self, sensors: &[String], mesh: &str) -> Option<Named> {
        Some(match self {
            Change::Healthy => return None,
            Change::DampingLoss => (Hypothesis::BearingDamping, None),
            Change::StiffnessLoss | Change::StiffnessGain => (Hypothesis::BearingStiffness, None),
            Change::MeshWear => (Hypothesis::Excitation, Some(mesh.to_string())),
            Change::UnbalanceTurn => (Hypothesis::Unbalance, Some("1X".into())),
            Change::FirstSensorGain => (Hypothesis::SensorGain, sensors.first().cloned()),
            Change::SecondSensorGain => (Hypothesis::SensorGain, sensors.get(1).cloned()),
        })
    }
}

/// What one run gave.
struct Outcome {
    /// Centres of the tested blocks over every channel [s].
    blocks: Vec<f64>,
    /// (channel, raised at [s]) of every vector alert.
    alerts: Vec<(String, f64)>,
    /// The last diagnosis across channels.
    across: Option<Diagnosis>,
    /// The last vector diagnosis of the channel that alerted first.
    alone: Option<Diagnosis>,
    /// Each channel's learned noise σ and lag-1 ρ of (ln A, φ), if it learned a baseline.
    learned: Vec<Option<([f64; 2], [f64; 2])>>,
}

/// The tallies of one change class.
#[derive(Debug, Default, Serialize)]
struct Tally {
    runs: usize,
    /// Runs with a vector alert at or after the change.
    alerted: usize,
    /// Vector alerts before the change (every one of a healthy run) [-].
    false_alerts: usize,
    /// Tested blocks before the change (all of a healthy run) [-].
    blocks_before: usize,
    /// Median delay of the first alert after the change [s].
    delay_median: Option<f64>,
    /// Across channels: the most probable cause is the truth (with its subject).
    across_top: usize,
    /// … the set the data cannot tell apart holds it.
    across_set: usize,
    /// The alerted channel alone: the most probable cause is the truth (its hypothesis).
    alone_top: usize,
    alone_set: usize,
    /// Sensor changes whose most probable cause across channels is a machine fault.
    sensor_as_machine: usize,
    /// The most probable cause across channels, by label.
    named: BTreeMap<String, usize>,
    #[serde(skip)]
    delays: Vec<f64>,
}

/// A cause and what it is of.
type Named = (Hypothesis, Option<String>);

/// (hypothesis, subject) of the assessments of `d`: the most probable and those in the set.
fn named(d: &Diagnosis) -> (Option<Named>, Vec<Named>) {
    let key = |a: &crate::diagnosis::Assessment| (a.hypothesis, a.subject.clone());
    (
        d.most_probable().map(key),
        d.assessments.iter().filter(|a| a.in_set).map(key).collect(),
    )
}

/// The built-in configuration with 1X read on the accelerometer too.
fn three_channels() -> anyhow::Result<String> {
    let text = crate::config::DEFAULT_YAML;
    let line = "    - { name: order1_x, sensor: probe_x, order: 1, excitation: configured }\n";
    anyhow::ensure!(
        text.contains(line),
        "the built-in configuration's 1X channel is not where this study adds the second"
    );
    Ok(text.replace(
        line,
        &format!(
            "{line}    - {{ name: order1_a, sensor: accel_x, order: 1, excitation: configured }}\n"
        ),
    ))
}

/// Runs `validate-vector`.
pub fn run(args: &ValidateVectorArgs) -> anyhow::Result<()> {
    let dir = output_dir(&args.out)?;
    let text = match &args.config {
        Some(p) => {
            std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?
        }
        None => three_channels()?,
    };
    let config_path = write_file(&dir, "config.yaml", &text)?;
    let cfg = crate::config::Config::from_yaml_str(&text)
        .with_context(|| format!("the configuration {}", config_path.display()))?;
    let sensors: Vec<String> = cfg
        .tracking
        .sensors
        .iter()
        .map(|s| s.name.clone())
        .collect();
    let mesh = cfg
        .tracking
        .channels
        .iter()
        .map(|c| c.order)
        .fold(1.0, f64::max);
    let mesh = format!("{mesh}X");
    let bands = channel_bands(&cfg)?;
    let t0 = Instant::now();
    let mut tallies: BTreeMap<Change, Tally> = BTreeMap::new();
    let mut blocks = BlockStudy::default();
    for p in 0..args.plants {
        let seed = args.seed + p as u64;
        for change in Change::ALL {
            let flags = change.flags(&sensors);
            let o = run_one(&config_path, seed, &flags, &cfg, &bands)
                .with_context(|| format!("plant seed {seed}, {change:?} ({})", flags.join(" ")))?;
            score(
                tallies.entry(change).or_default(),
                change,
                &o,
                &sensors,
                &mesh,
            );
            if change == Change::Healthy {
                block_study(
                    &mut blocks,
                    &cfg,
                    &bands,
                    &o.learned,
                    args.block_hours,
                    seed,
                )?;
            }
        }
        say!(
            "plant seed {seed}: {} runs in {:.0} s",
            Change::ALL.len(),
            t0.elapsed().as_secs_f64()
        );
    }
    for (change, t) in &mut tallies {
        t.delays.sort_by(f64::total_cmp);
        t.delay_median = t.delays.get(t.delays.len() / 2).copied();
        say!(
            "{}: {} runs, alerted {}, false alerts {} in {} blocks before the change, median delay {}; across channels top {} / set {}; the alerted channel alone top {} / set {}; sensor taken for the machine {}; named {:?}",
            change.name(),
            t.runs,
            t.alerted,
            t.false_alerts,
            t.blocks_before,
            t.delay_median.map_or("-".into(), |d| format!("{d:.2} s")),
            t.across_top,
            t.across_set,
            t.alone_top,
            t.alone_set,
            t.sensor_as_machine,
            t.named,
        );
    }
    for (interval, n) in &blocks.alerts {
        say!(
            "block-level healthy runs: {} blocks ({:.0} h of operation over {} channels × plants); at an interval of {interval:.0} s: {n} vector alerts, the configured rate allows {:.2}",
            blocks.blocks,
            blocks.hours,
            blocks.runs,
            blocks.blocks as f64 / (interval * cfg.node.detection.sample_rate)
        );
    }
    let doc = serde_json::json!({
        "plants": args.plants,
        "seed": args.seed,
        "config": config_path.display().to_string(),
        "change_at": FAULT_AT,
        "flags": Change::ALL.iter().map(|c| (c.name(), c.flags(&sensors).join(" "))).collect::<BTreeMap<_, _>>(),
        "changes": tallies,
        "healthy_blocks": {
            "blocks": blocks.blocks,
            "hours": blocks.hours,
            "runs": blocks.runs,
            "alerts_by_interval_s": blocks.alerts.iter().map(|(i, n)| serde_json::json!({
                "interval_s": i,
                "alerts": n,
                "allowed": blocks.blocks as f64 / (i * cfg.node.detection.sample_rate),
            })).collect::<Vec<_>>(),
        },
        "seconds": t0.elapsed().as_secs_f64(),
    });
    let path = write_file(
        &dir,
        "vector_validation.json",
        &(serde_json::to_string_pretty(&doc)? + "\n"),
    )?;
    say!("wrote {}", path.display());
    Ok(())
}

/// Where in the run the change sets in (`simulate`'s default `--fault-at`) [-].
const FAULT_AT: f64 = PlantDefaults::SIMULATE.fault_at;

/// One simulated raw run of plant `seed` with `flags`, replayed through the tracking.
fn run_one(
    config: &std::path::Path,
    seed: u64,
    flags: &[String],
    cfg: &crate::config::Config,
    bands: &super::raw::ChannelBands,
) -> anyhow::Result<Outcome> {
    let argv = [
        "simulate".to_string(),
        "--config".into(),
        config.display().to_string(),
    ]
    .into_iter()
    .chain(["--seed".to_string(), seed.to_string()])
    .chain(flags.iter().cloned());
    let f = Flags::try_parse_from(argv)?;
    let (_, rec, _) = simulate_raw(
        &f.plant,
        &PlantDefaults::SIMULATE,
        &f.raw,
        super::simulate::START_UNIX_S,
    )?;
    let (r, diagnosed) = track_raw(cfg, &rec, bands)?;
    let name = |i: usize| bands.0[i].name.clone();
    let mut alerts = Vec::new();
    let mut blocks = Vec::new();
    for b in &r.outputs {
        if b.output.vector_residual.is_some() {
            blocks.push(b.centre);
        }
        for e in &b.output.vector {
            if let VectorEvent::Raised(c) = e {
                alerts.push((name(b.output.channel), c.raised_at));
            }
        }
    }
    let last = |channel: &str| {
        diagnosed
            .iter()
            .rev()
            .find(|d| d.channel == channel)
            .and_then(|d| d.result.clone().ok())
    };
    let alone = alerts
        .first()
        .and_then(|(c, _)| last(&format!("{c}/vector")));
    let learned = r
        .vectors
        .iter()
        .map(|v| {
            v.as_ref()
                .and_then(|t| t.baseline())
                .map(|b| (b.noise, b.rho))
        })
        .collect();
    Ok(Outcome {
        blocks,
        across: last(ACROSS_CHANNELS),
        alone,
        alerts,
        learned,
    })
}

/// Adds `o` to `t`.
fn score(t: &mut Tally, change: Change, o: &Outcome, sensors: &[String], mesh: &str) {
    let duration = PlantDefaults::SIMULATE.duration;
    let at = FAULT_AT * duration;
    t.runs += 1;
    let before = if change == Change::Healthy {
        f64::INFINITY
    } else {
        at
    };
    t.false_alerts += o.alerts.iter().filter(|a| a.1 < before).count();
    t.blocks_before += o.blocks.iter().filter(|&&c| c < before).count();
    let Some(truth) = change.truth(sensors, mesh) else {
        return;
    };
    if let Some(first) = o.alerts.iter().find(|a| a.1 >= at) {
        t.alerted += 1;
        t.delays.push(first.1 - at);
    }
    if let Some(d) = &o.across {
        let (top, set) = named(d);
        if let Some(top) = &top {
            let label = d.most_probable().map(|a| a.label()).unwrap_or_default();
            *t.named.entry(label).or_default() += 1;
            t.across_top += usize::from(*top == truth);
            t.sensor_as_machine += usize::from(truth.0.is_sensor() && top.0.parameter().is_some());
        }
        t.across_set += usize::from(set.contains(&truth));
    }
    if let Some(d) = &o.alone {
        let (top, set) = named(d);
        t.alone_top += usize::from(top.is_some_and(|h| h.0 == truth.0));
        t.alone_set += usize::from(set.iter().any(|h| h.0 == truth.0));
    }
}

/// The block-level false-alert study's tallies.
#[derive(Debug, Default)]
struct BlockStudy {
    blocks: usize,
    /// Operation summed over channels and plants [h].
    hours: f64,
    /// Channel runs [-].
    runs: usize,
    /// (configured interval [s], alerts) at the configuration's own interval, 1 h and 10 min.
    alerts: Vec<(f64, usize)>,
}

/// Every channel of plant `seed` (true scales drawn in the box) that learned a baseline in its
/// healthy raw run, `hours` of healthy blocks at that noise over the paper's range, tested at
/// three intervals (crate::validation::vector).
fn block_study(
    study: &mut BlockStudy,
    cfg: &crate::config::Config,
    bands: &super::raw::ChannelBands,
    learned: &[Option<([f64; 2], [f64; 2])>],
    hours: f64,
    seed: u64,
) -> anyhow::Result<()> {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed ^ 0x5eed_b10c);
    let p = cfg.node.uncertain_params();
    let mut pick = |s: crate::config::uncertain::ParamSetting| {
        (
            rng.random_range(s.scale * (1.0 - s.deviation)..=s.scale * (1.0 + s.deviation)),
            0.0,
        )
    };
    let truth = crate::surrogate::intervals(
        pick(p.mesh_stiffness),
        pick(p.bearing_stiffness),
        pick(p.bearing_damping),
    );
    let tracker = &cfg.tracking.tracker;
    let intervals = [cfg.node.detection.false_alarm_interval, 3600.0, 600.0];
    if study.alerts.is_empty() {
        study.alerts = intervals.iter().map(|&i| (i, 0)).collect();
    }
    let (low, high) = (crate::units::rpm(5600.0), crate::units::rpm(6100.0));
    for (i, noise) in learned.iter().enumerate() {
        let (Some((noise, rho)), Some(band)) = (noise, bands.1[i].vector_shape()) else {
            continue;
        };
        let (lo, hi) = band.range();
        let speeds: Vec<f64> = (0..=200)
            .map(|k| lo + (hi - lo) * k as f64 / 200.0)
            .collect();
        let truth_shape = bands.2[i]
            .vector_shape(&truth, band.excitation(), &speeds)?
            .context("the plant's vector shape")?;
        // Blocks per second at the mid speed: revolutions per second over the new revolutions
        // per block.
        let rate = 0.5 * (low + high)
            / std::f64::consts::TAU
            / (tracker.revolutions_per_block as f64 * (1.0 - tracker.overlap));
        let run = crate::validation::vector::HealthyBlocks {
            blocks: (hours * 3600.0 * rate) as usize,
            rate,
            low,
            high,
            period: 120.0,
            noise: *noise,
            rho: *rho,
        };
        for (k, &interval) in intervals.iter().enumerate() {
            let config = crate::detection::DetectionConfig {
                false_alarm_interval: interval,
                ..cfg.node.detection
            };
            study.alerts[k].1 += crate::validation::vector::healthy_alerts(
                &truth_shape,
                band,
                config,
                &run,
                seed.wrapping_mul(101).wrapping_add(i as u64),
            );
        }
        study.blocks += run.blocks;
        study.hours += hours;
        study.runs += 1;
    }
    Ok(())
}
