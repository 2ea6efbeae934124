//! Does the diagnosis name the cause? Seeded plants, calibrated on a healthy run, then a run with
//! one fault of a known cause at half of it, replayed through the node's monitor; the diagnoses it
//! asks for run on the rotor, and the last one of the first change after the onset is scored: its
//! most probable cause against the truth (a confusion matrix), whether the set the data cannot tell
//! apart holds the truth, and whether a sensor fault was taken for a machine fault.

use std::collections::BTreeMap;

use rand::rngs::StdRng;
use rand::SeedableRng;
use serde::Serialize;

use super::studies::draw_truth;
use super::{Bench, Run, ValidationError};
use crate::diagnosis::Hypothesis;
use crate::telemetry::plant::{Fault, SpeedProfile};
use crate::telemetry::replay::diagnose_all;
use crate::telemetry::{Sample, Signal};

/// The fault a case injects; each is one of the diagnosis's hypotheses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Cause {
    /// Bearing damping × (1 − level).
    DampingLoss,
    /// Bearing stiffness × (1 − level).
    StiffnessLoss,
    /// Bearing stiffness × (1 + level).
    StiffnessGain,
    /// The load × (1 + level).
    Excitation,
    /// The sensor's gain × (1 + level) from the onset.
    SensorGain,
    /// The sensor's gain drifting to × (1 + level) at the end of the run.
    SensorDrift,
    /// The sensor stuck at its reading at the onset.
    SensorFlat,
}

impl Cause {
    pub const ALL: [Cause; 7] = [
        Cause::DampingLoss,
        Cause::StiffnessLoss,
        Cause::StiffnessGain,
        Cause::Excitation,
        Cause::SensorGain,
        Cause::SensorDrift,
        Cause::SensorFlat,
    ];

    /// Its name in the report.
    pub fn name(self) -> &'static str {
        match self {
            Cause::DampingLoss => "damping_loss",
            Cause::StiffnessLoss => "stiffness_loss",
            Cause::StiffnessGain => "stiffness_gain",
            Cause::Excitation => "excitation",
            Cause::SensorGain => "sensor_gain",
            Cause::SensorDrift => "sensor_drift",
            Cause::SensorFlat => "sensor_flat",
        }
    }

    /// The hypothesis that is this cause.
    pub fn hypothesis(self) -> Hypothesis {
        match self {
            Cause::DampingLoss => Hypothesis::BearingDamping,
            Cause::StiffnessLoss | Cause::StiffnessGain => Hypothesis::BearingStiffness,
            Cause::Excitation => Hypothesis::Excitation,
            Cause::SensorGain => Hypothesis::SensorGain,
            Cause::SensorDrift => Hypothesis::SensorDrift,
            Cause::SensorFlat => Hypothesis::SensorFlat,
        }
    }

    /// The default level: twice the early warning's detection limits of the README (2 % damping,
    /// 5 % stiffness), a 3-σ level shift twice, and a 10 % drift by the end.
    pub fn default_level(self) -> f64 {
        match self {
            Cause::DampingLoss => 0.04,
            Cause::StiffnessLoss | Cause::StiffnessGain => 0.10,
            Cause::Excitation | Cause::SensorGain => 0.12,
            Cause::SensorDrift => 0.10,
            Cause::SensorFlat => 0.0,
        }
    }

    fn fault(self, level: f64, time: f64) -> Option<Fault> {
        let (d, k) = match self {
            Cause::DampingLoss => (1.0 - level, 1.0),
            Cause::StiffnessLoss => (1.0, 1.0 - level),
            Cause::StiffnessGain => (1.0, 1.0 + level),
            _ => return None,
        };
        Some(Fault {
            time,
            bearing_damping_factor: d,
            bearing_stiffness_factor: k,
        })
    }

    /// What the cause does to the measured samples after `onset` [s] of a run ending at `end` [s]
    /// (the machine's faults are the plant's, not the samples').
    fn edit(self, samples: &mut [Sample], level: f64, onset: f64, end: f64) {
        let mut stuck = None;
        for s in samples
            .iter_mut()
            .filter(|s| s.signal == Signal::Measured && s.time >= onset)
        {
            match self {
                Cause::Excitation | Cause::SensorGain => s.value *= 1.0 + level,
                Cause::SensorDrift => {
                    s.value *= (level.ln_1p() * (s.time - onset) / (end - onset)).exp()
                }
                Cause::SensorFlat => s.value = *stuck.get_or_insert(s.value),
                _ => {}
            }
        }
    }
}

/// One scored case.
#[derive(Debug, Clone, Serialize)]
pub struct Case {
    pub cause: Cause,
    pub level: f64,
    pub seed: u64,
    /// The early warning raised after the onset, and a diagnosis ran.
    pub diagnosed: bool,
    /// The most probable cause of the last diagnosis, and its probability [-].
    pub top: Option<&'static str>,
    pub top_probability: f64,
    /// The causes the data could not tell from the best.
    pub set: Vec<&'static str>,
    pub top_correct: bool,
    /// The truth is as probable as the most probable cause without being it: the data are the
    /// same function of both (a sensor-gain step and an excitation change on one channel).
    pub top_tied: bool,
    pub truth_in_set: bool,
    /// A sensor fault with a machine fault strictly more probable than it.
    pub sensor_as_machine: bool,
    /// The probability the diagnosis gave the true cause [-].
    pub truth_probability: f64,
}

/// The scores of one profile.
#[derive(Debug, Clone, Serialize)]
pub struct ConfusionReport {
    pub profile: super::studies::ProfileSummary,
    /// truth → most probable cause → count (`none`: not diagnosed).
    pub matrix: BTreeMap<String, BTreeMap<String, usize>>,
    pub cases: Vec<Case>,
    /// Over the diagnosed cases: the most probable cause is the truth [-].
    pub top_accuracy: f64,
    /// The same, or tied with the truth [-].
    pub top_or_tied: f64,
    pub set_coverage: f64,
    /// Cases diagnosed / run.
    pub diagnosed: usize,
    pub run: usize,
    pub sensor_as_machine: usize,
    /// The same per cause: (diagnosed, top correct, truth in set).
    pub per_cause: BTreeMap<String, (usize, usize, usize)>,
}

/// `plants` seeded plants (excitation 0.8–1.5, scales anywhere in the boxes), each calibrated on a
/// healthy run of `profile`, then one faulty run per cause of `causes` at its level (fault at half
/// of the run), at `rate` [Hz] and relative `noise` [-].
pub fn confusion(
    bench: &Bench,
    profile: SpeedProfile,
    causes: &[(Cause, f64)],
    plants: usize,
    rate: f64,
    noise: f64,
    seed: u64,
) -> Result<ConfusionReport, ValidationError> {
    let mut rng = StdRng::seed_from_u64(seed);
    let onset = 0.5 * profile.duration;
    let end = profile.duration * profile.cycles as f64;
    let mut cases = Vec::new();
    for p in 0..plants {
        let truth = draw_truth(bench, (0.8, 1.5), &mut rng);
        let plant_seed = seed.wrapping_mul(1000).wrapping_add(p as u64);
        let run = |fault, seed| Run {
            truth,
            profile,
            rate,
            noise,
            fault,
            seed,
        };
        let healthy = bench.simulate(&run(None, plant_seed))?;
        let o = bench.calibrate(&healthy, plant_seed)?;
        let band = bench.calibrated(&o.stored)?;
        for (k, &(cause, level)) in causes.iter().enumerate() {
            let case_seed = plant_seed.wrapping_mul(31).wrapping_add(k as u64 + 1);
            let mut samples = bench.simulate(&run(cause.fault(level, onset), case_seed))?;
            cause.edit(&mut samples, level, onset, end);
            let r = bench.monitor(&samples, &*band);
            let first = r.detections.iter().find(|d| d.time >= onset);
            let last = first.and_then(|d| {
                let asked: Vec<_> = r
                    .diagnosis_requests
                    .iter()
                    .filter(|q| q.onset() == d.onset)
                    .cloned()
                    .collect();
                let done = diagnose_all(&bench.node, asked.last().map(std::slice::from_ref)?);
                done.into_iter().next()?.result.ok()
            });
            let truth_h = cause.hypothesis();
            cases.push(match last {
                None => Case {
                    cause,
                    level,
                    seed: case_seed,
                    diagnosed: false,
                    top: None,
                    top_probability: 0.0,
                    set: Vec::new(),
                    top_correct: false,
                    top_tied: false,
                    truth_in_set: false,
                    sensor_as_machine: false,
                    truth_probability: 0.0,
                },
                Some(d) => {
                    let top = d.most_probable().map(|a| a.hypothesis);
                    let p_top = d.most_probable().map_or(0.0, |a| a.probability);
                    let p_truth = d.probability(truth_h);
                    let tied = top != Some(truth_h) && (p_top - p_truth).abs() <= 1e-9 * p_top;
                    let set = d.set();
                    Case {
                        cause,
                        level,
                        seed: case_seed,
                        diagnosed: true,
                        top: top.map(Hypothesis::name),
                        top_probability: d.most_probable().map_or(0.0, |a| a.probability),
                        set: set.iter().map(|h| h.name()).collect(),
                        top_correct: top == Some(truth_h),
                        top_tied: tied,
                        truth_in_set: set.contains(&truth_h),
                        sensor_as_machine: truth_h.is_sensor()
                            && !tied
                            && top.is_some_and(|h| !h.is_sensor()),
                        truth_probability: p_truth,
                    }
                }
            });
        }
    }
    Ok(score(profile, rate, cases))
}

fn score(profile: SpeedProfile, rate: f64, cases: Vec<Case>) -> ConfusionReport {
    let mut matrix: BTreeMap<String, BTreeMap<String, usize>> = BTreeMap::new();
    let mut per_cause: BTreeMap<String, (usize, usize, usize)> = BTreeMap::new();
    let name = |c: Cause| c.name().to_string();
    for c in &cases {
        *matrix
            .entry(name(c.cause))
            .or_default()
            .entry(c.top.unwrap_or("none").to_string())
            .or_default() += 1;
        let e = per_cause.entry(name(c.cause)).or_default();
        e.0 += usize::from(c.diagnosed);
        e.1 += usize::from(c.top_correct);
        e.2 += usize::from(c.truth_in_set);
    }
    let diagnosed = cases.iter().filter(|c| c.diagnosed).count();
    let frac = |n: usize| n as f64 / diagnosed.max(1) as f64;
    ConfusionReport {
        profile: super::studies::ProfileSummary::of(&profile, rate),
        matrix,
        top_accuracy: frac(cases.iter().filter(|c| c.top_correct).count()),
        top_or_tied: frac(cases.iter().filter(|c| c.top_correct || c.top_tied).count()),
        set_coverage: frac(cases.iter().filter(|c| c.truth_in_set).count()),
        diagnosed,
        run: cases.len(),
        sensor_as_machine: cases.iter().filter(|c| c.sensor_as_machine).count(),
        per_cause,
        cases,
    }
}
