//! The studies: coverage of the posterior intervals, false alarms after calibration, the smallest
//! detected faults (calibrated against uncalibrated), and model-form errors flagged by the misfit.

use super::baseline::Baseline;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::Serialize;

use super::{Bench, Run, ValidationError};
use crate::calibration::{Identification, Unknown};
use crate::node::band::BandModel;
use crate::telemetry::plant::{Fault, SpeedProfile, TrueParameters};

/// One calibrated plant of the coverage study.
#[derive(Debug, Clone, Serialize)]
pub struct CoverageCase {
    pub seed: u64,
    /// True excitation, mesh stiffness, bearing stiffness, bearing damping, noise.
    pub truth: [f64; 5],
    /// Per unknown: 5 %, 50 %, 95 % point and the width ratio.
    pub posterior: Vec<[f64; 4]>,
    pub identified: Vec<bool>,
    pub accepted: bool,
    pub misfit: f64,
}

/// How often the 90 % interval of one unknown held the truth.
#[derive(Debug, Clone, Serialize)]
pub struct UnknownCoverage {
    pub unknown: &'static str,
    pub cases: usize,
    pub covered: usize,
    /// Cases in which the unknown was identified (width ratio < 0.5), and of those covered.
    pub identified_cases: usize,
    pub identified_covered: usize,
}

/// The coverage study.
#[derive(Debug, Clone, Serialize)]
pub struct CoverageReport {
    pub profile: ProfileSummary,
    pub cases: Vec<CoverageCase>,
    pub per_unknown: Vec<UnknownCoverage>,
    /// Covered / cases over every identified unknown of every plant [-].
    pub identified_coverage: f64,
    /// Covered / cases over every unknown of every plant [-].
    pub overall_coverage: f64,
}

/// A speed profile in display units, for the reports.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ProfileSummary {
    pub low_rpm: f64,
    pub high_rpm: f64,
    pub duration_s: f64,
    pub cycles: u32,
    pub rate_hz: f64,
}

impl ProfileSummary {
    pub(crate) fn of(p: &SpeedProfile, rate: f64) -> Self {
        Self {
            low_rpm: crate::units::to_rpm(p.low),
            high_rpm: crate::units::to_rpm(p.high),
            duration_s: p.duration,
            cycles: p.cycles,
            rate_hz: rate,
        }
    }
}

/// Draws a plant: excitation uniform on `excitation`, scales uniform in the node's prior boxes.
pub fn draw_truth(bench: &Bench, excitation: (f64, f64), rng: &mut StdRng) -> TrueParameters {
    let mut pick = |s: crate::node::band::ParamSetting| {
        rng.random_range(s.scale * (1.0 - s.deviation)..=s.scale * (1.0 + s.deviation))
    };
    let p = bench.prior;
    TrueParameters {
        excitation: 0.0,
        mesh_stiffness: pick(p.mesh_stiffness),
        bearing_stiffness: pick(p.bearing_stiffness),
        bearing_damping: pick(p.bearing_damping),
    }
    .with_excitation(rng.random_range(excitation.0..=excitation.1))
}

impl TrueParameters {
    fn with_excitation(mut self, e: f64) -> Self {
        self.excitation = e;
        self
    }
}

/// Calibrates `plants` seeded plants (excitation uniform on `excitation`, scales anywhere in the
/// boxes, noise `noise`, one run of `profile` at `rate` each) and counts how often each posterior
/// 90 % interval holds the truth.
pub fn coverage(
    bench: &Bench,
    plants: usize,
    seed: u64,
    excitation: (f64, f64),
    profile: SpeedProfile,
    rate: f64,
    noise: f64,
) -> Result<CoverageReport, ValidationError> {
    let mut cases = Vec::with_capacity(plants);
    for k in 0..plants {
        let s = seed.wrapping_add(k as u64);
        let mut rng = StdRng::seed_from_u64(s);
        let truth = draw_truth(bench, excitation, &mut rng);
        let run = Run {
            truth,
            profile,
            rate,
            noise,
            fault: None,
            seed: s ^ 0x5eed,
        };
        let samples = bench.simulate(&run)?;
        let o = bench.calibrate(&samples, s)?;
        let t = [
            truth.excitation,
            truth.mesh_stiffness,
            truth.bearing_stiffness,
            truth.bearing_damping,
            noise,
        ];
        cases.push(CoverageCase {
            seed: s,
            truth: t,
            posterior: o
                .inference
                .summary
                .iter()
                .map(|u| [u.q05, u.q50, u.q95, u.width_ratio])
                .collect(),
            identified: o
                .inference
                .summary
                .iter()
                .map(|u| u.identification == Identification::Identified)
                .collect(),
            accepted: o.accepted(),
            misfit: o.inference.fit.misfit,
        });
    }
    let per_unknown: Vec<UnknownCoverage> = Unknown::ALL
        .iter()
        .map(|&u| {
            let k = u.index();
            let hit = |c: &CoverageCase| {
                c.posterior[k][0] <= c.truth[k] && c.truth[k] <= c.posterior[k][2]
            };
            UnknownCoverage {
                unknown: u.name(),
                cases: cases.len(),
                covered: cases.iter().filter(|c| hit(c)).count(),
                identified_cases: cases.iter().filter(|c| c.identified[k]).count(),
                identified_covered: cases.iter().filter(|c| c.identified[k] && hit(c)).count(),
            }
        })
        .collect();
    let sum = |f: fn(&UnknownCoverage) -> usize| per_unknown.iter().map(f).sum::<usize>() as f64;
    Ok(CoverageReport {
        profile: ProfileSummary::of(&profile, rate),
        identified_coverage: sum(|u| u.identified_covered) / sum(|u| u.identified_cases).max(1.0),
        overall_coverage: sum(|u| u.covered) / sum(|u| u.cases).max(1.0),
        cases,
        per_unknown,
    })
}

/// Alarms of healthy runs on one band.
#[derive(Debug, Clone, Copy, Serialize, Default)]
pub struct AlarmCount {
    pub runs: usize,
    /// Runs with at least one alarm.
    pub alarmed_runs: usize,
    pub alarms: usize,
}

/// The healthy-replay profiles: other seeds and other speed profiles inside `base`'s range.
pub fn healthy_profiles(base: SpeedProfile, count: usize) -> Vec<SpeedProfile> {
    let span = base.high - base.low;
    (0..count)
        .map(|k| {
            let f = k as f64 / count.max(1) as f64;
            SpeedProfile {
                low: base.low + 0.15 * span * f,
                high: base.high - 0.1 * span * (1.0 - f),
                duration: base.duration * (0.5 + f),
                cycles: 1 + (k % 3) as u32,
            }
        })
        .collect()
}

/// Healthy runs of `truth` (other seeds, `profiles`) through the monitor on `band`: the
/// threshold alarm's count.
pub fn healthy_alarms(
    bench: &Bench,
    truth: TrueParameters,
    band: &dyn BandModel,
    profiles: &[SpeedProfile],
    rate: f64,
    noise: f64,
    seed: u64,
) -> Result<AlarmCount, ValidationError> {
    Ok(healthy_counts(bench, truth, band, profiles, rate, noise, seed)?[0])
}

/// Healthy runs as [`healthy_alarms`]: the threshold alarm's count, and the early warning's
/// (alerts of the detector on the residual).
pub fn healthy_counts(
    bench: &Bench,
    truth: TrueParameters,
    band: &dyn BandModel,
    profiles: &[SpeedProfile],
    rate: f64,
    noise: f64,
    seed: u64,
) -> Result<[AlarmCount; 2], ValidationError> {
    let mut c = [AlarmCount::default(); 2];
    for (k, p) in profiles.iter().enumerate() {
        let samples = bench.simulate(&Run {
            truth,
            profile: *p,
            rate,
            noise,
            fault: None,
            seed: seed.wrapping_add(1000 + k as u64),
        })?;
        let r = bench.monitor(&samples, band);
        for (c, n) in c.iter_mut().zip([r.raised().len(), r.detections.len()]) {
            c.runs += 1;
            c.alarmed_runs += usize::from(n > 0);
            c.alarms += n;
        }
    }
    Ok(c)
}

/// Which fault a detection study injects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// Bearing damping × (1 − level).
    DampingLoss,
    /// Bearing stiffness × (1 − level).
    StiffnessLoss,
    /// Bearing stiffness × (1 + level).
    StiffnessGain,
}

impl FaultKind {
    pub(crate) fn fault(self, level: f64, time: f64) -> Fault {
        let (d, k) = match self {
            FaultKind::DampingLoss => (1.0 - level, 1.0),
            FaultKind::StiffnessLoss => (1.0, 1.0 - level),
            FaultKind::StiffnessGain => (1.0, 1.0 + level),
        };
        Fault {
            time,
            bearing_damping_factor: d,
            bearing_stiffness_factor: k,
        }
    }
}

/// One fault level on both bands.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct DetectionRow {
    pub level: f64,
    /// Time from onset to the first alarm on the calibrated band, if any [s].
    pub delay_calibrated: Option<f64>,
    /// The same on the prior band [s].
    pub delay_prior: Option<f64>,
    /// Time from onset to the first early warning on the calibrated band, if any [s].
    pub delay_early: Option<f64>,
    /// Its estimated onset minus the true onset [s].
    pub onset_error_early: Option<f64>,
    /// Time from onset to the first alert of the model-free baseline, if any [s].
    pub delay_baseline: Option<f64>,
}

/// The smallest faults of one kind detected, on both bands.
#[derive(Debug, Clone, Serialize)]
pub struct DetectionReport {
    pub kind: FaultKind,
    pub truth: [f64; 4],
    pub rows: Vec<DetectionRow>,
    /// Healthy replays and their alarms on each band.
    pub healthy_calibrated: AlarmCount,
    pub healthy_prior: AlarmCount,
    /// The early warnings of the healthy replays on the calibrated band.
    pub healthy_early: AlarmCount,
    /// The alerts of the model-free baseline (learned on one healthy run) on the healthy runs.
    pub healthy_baseline: AlarmCount,
    /// Smallest level detected, provided the band raised no false alarm on the healthy replays.
    pub limit_calibrated: Option<f64>,
    pub limit_prior: Option<f64>,
    /// Smallest level the early warning detected, provided it raised nothing on the healthy
    /// replays.
    pub limit_early: Option<f64>,
    /// The same for the model-free baseline.
    pub limit_baseline: Option<f64>,
}

/// Fault levels of `kind` injected at `fault_at` × the run into runs of `truth`, watched by the
/// calibrated `band` and by the prior band; `healthy` replays count the false alarms of each.
#[allow(clippy::too_many_arguments)]
pub fn detection(
    bench: &Bench,
    truth: TrueParameters,
    band: &dyn BandModel,
    kind: FaultKind,
    levels: &[f64],
    profile: SpeedProfile,
    fault_at: f64,
    healthy: usize,
    rate: f64,
    noise: f64,
    seed: u64,
) -> Result<DetectionReport, ValidationError> {
    let profiles = healthy_profiles(profile, healthy);
    let prior = &*bench.prior_band;
    let [healthy_calibrated, healthy_early] =
        healthy_counts(bench, truth, band, &profiles, rate, noise, seed)?;
    let healthy_prior = healthy_alarms(bench, truth, prior, &profiles, rate, noise, seed)?;
    // The model-free baseline: learned on one more healthy run of this plant, 40 speed bins.
    let run = |p: SpeedProfile, fault, seed| Run {
        truth,
        profile: p,
        rate,
        noise,
        fault,
        seed,
    };
    let reference = bench.simulate(&run(profile, None, seed ^ 0xba5e))?;
    let baseline = Baseline::learn(&reference, profile.low, profile.high * (1.0 + 1e-9), 40)
        .ok_or_else(|| ValidationError::Plant("no baseline could be learned".into()))?;
    let detect = bench.settings.detection;
    let mut healthy_baseline = AlarmCount::default();
    for (k, p) in profiles.iter().enumerate() {
        let samples = bench.simulate(&run(*p, None, seed.wrapping_add(1000 + k as u64)))?;
        let n = baseline.alerts(&samples, &detect).len();
        healthy_baseline.runs += 1;
        healthy_baseline.alarmed_runs += usize::from(n > 0);
        healthy_baseline.alarms += n;
    }
    let onset = fault_at * profile.duration;
    let mut rows = Vec::new();
    for (k, &level) in levels.iter().enumerate() {
        let samples = bench.simulate(&Run {
            truth,
            profile,
            rate,
            noise,
            fault: Some(kind.fault(level, onset)),
            seed: seed.wrapping_add(k as u64),
        })?;
        let delay = |r: &crate::telemetry::replay::Replay| {
            r.raised()
                .into_iter()
                .find(|&t| t >= onset)
                .map(|t| t - onset)
        };
        let calibrated = bench.monitor(&samples, band);
        let early = calibrated.detections.iter().find(|d| d.time >= onset);
        let base = baseline
            .alerts(&samples, &detect)
            .into_iter()
            .find(|a| a.0 >= onset);
        rows.push(DetectionRow {
            level,
            delay_calibrated: delay(&calibrated),
            delay_prior: delay(&bench.monitor(&samples, prior)),
            delay_early: early.map(|d| d.time - onset),
            onset_error_early: early.map(|d| d.onset - onset),
            delay_baseline: base.map(|a| a.0 - onset),
        });
    }
    let limit = |clean: bool, f: fn(&DetectionRow) -> Option<f64>| {
        clean
            .then(|| rows.iter().find(|r| f(r).is_some()).map(|r| r.level))
            .flatten()
    };
    Ok(DetectionReport {
        kind,
        truth: [
            truth.excitation,
            truth.mesh_stiffness,
            truth.bearing_stiffness,
            truth.bearing_damping,
        ],
        limit_calibrated: limit(healthy_calibrated.alarmed_runs == 0, |r| r.delay_calibrated),
        limit_prior: limit(healthy_prior.alarmed_runs == 0, |r| r.delay_prior),
        limit_early: limit(healthy_early.alarmed_runs == 0, |r| r.delay_early),
        limit_baseline: limit(healthy_baseline.alarmed_runs == 0, |r| r.delay_baseline),
        rows,
        healthy_calibrated,
        healthy_prior,
        healthy_early,
        healthy_baseline,
    })
}
