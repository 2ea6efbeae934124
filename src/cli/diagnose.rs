//! `gearbox_monitor diagnose --input FILE`: the replay of a recording with every diagnosis of the
//! changes it finds printed in full (each hypothesis's probability and size), and
//! `diagnosis.json`; `replay` prints the last diagnosis of each change and writes the same file.
//! The file's head is the latest diagnosis as `{"hypotheses": [{"name", "probability", "change",
//! "low", "high", "in_set"}, …]}` with the names `bearing_damping`, `bearing_stiffness`,
//! `mesh_stiffness`, `excitation` and `sensor` (its `kind`: `gain_step`, `gain_drift` or
//! `flat_line`), probabilities summing to 1; `diagnoses` holds every diagnosis in full.

use clap::ValueEnum;
use serde::Serialize;

use super::out::say;
use crate::diagnosis::{Diagnosis, Hypothesis};
use crate::node::diagnosis::Diagnosed;
use crate::units;

/// How much of the diagnoses the terminal gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Detail {
    /// The last diagnosis of each change, one line.
    Summary,
    /// Every diagnosis, with a line per hypothesis.
    Full,
}

/// One entry of `diagnosis.json`.
#[derive(Serialize)]
struct Entry<'a> {
    channel: &'a str,
    /// The band it was made on: surrogate id, calibration id.
    surrogate_id: u64,
    calibration_id: u64,
    /// Duration of the diagnosis [s].
    seconds: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    diagnosis: Option<&'a Diagnosis>,
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<&'a str>,
}

/// One cause in the head of `diagnosis.json` (the names: the three sensor faults are one
/// `sensor` entry, the most probable of them saying its `kind`).
#[derive(Serialize)]
struct Cause {
    name: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    kind: Option<&'static str>,
    /// What it is of, in a diagnosis across channels: the sensor, or the order ("46X").
    #[serde(skip_serializing_if = "Option::is_none")]
    subject: Option<String>,
    /// [-]
    probability: f64,
    /// Relative change of the parameter (posterior median) [-].
    change: f64,
    /// [-]
    low: f64,
    /// [-]
    high: f64,
    in_set: bool,
}

/// The head of the file: the latest diagnosis.
#[derive(Serialize)]
struct Head<'a> {
    channel: &'a str,
    /// [s]
    time_s: f64,
    /// [s]
    onset_s: f64,
    samples: usize,
    explained: bool,
    summary: String,
    hypotheses: Vec<Cause>,
    /// Every diagnosis, in time order.
    diagnoses: Vec<Entry<'a>>,
}

/// The causes of `d` under the file's names.
fn causes(d: &Diagnosis) -> Vec<Cause> {
    let cause = |a: &crate::diagnosis::Assessment, name, kind| Cause {
        name,
        kind,
        subject: a.subject.clone(),
        probability: a.probability,
        change: a.size.value,
        low: a.size.lower,
        high: a.size.upper,
        in_set: a.in_set,
    };
    let mut out: Vec<Cause> = d
        .assessments
        .iter()
        .filter(|a| !a.hypothesis.is_sensor())
        .map(|a| cause(a, a.hypothesis.name(), None))
        .collect();
    let sensors: Vec<_> = d
        .assessments
        .iter()
        .filter(|a| a.hypothesis.is_sensor())
        .collect();
    if let Some(top) = sensors.first() {
        let kind = match top.hypothesis {
            Hypothesis::SensorGain => "gain_step",
            Hypothesis::SensorDrift => "gain_drift",
            _ => "flat_line",
        };
        let mut c = cause(top, "sensor", Some(kind));
        c.probability = sensors.iter().map(|a| a.probability).sum();
        c.in_set = sensors.iter().any(|a| a.in_set);
        out.push(c);
    }
    out.sort_by(|a, b| b.probability.total_cmp(&a.probability));
    out
}

/// `diagnosis.json`: the latest diagnosis's causes under the names at the head, then every
/// diagnosis in time order (non-finite numbers as null); `{"hypotheses": [], "diagnoses": […]}`
/// when none ran.
pub fn diagnosis_json(diagnosed: &[Diagnosed], interval: f64) -> anyhow::Result<String> {
    let entries: Vec<Entry> = diagnosed
        .iter()
        .map(|d| Entry {
            channel: &d.channel,
            surrogate_id: d.key.0,
            calibration_id: d.key.1,
            seconds: d.seconds,
            diagnosis: d.result.as_ref().ok(),
            error: d.result.as_ref().err().map(String::as_str),
        })
        .collect();
    let latest = diagnosed
        .iter()
        .rev()
        .find_map(|d| d.result.as_ref().ok().map(|x| (d.channel.as_str(), x)));
    let text = match latest {
        Some((channel, x)) => serde_json::to_string_pretty(&Head {
            channel,
            time_s: x.time,
            onset_s: x.onset,
            samples: x.samples,
            explained: x.explained,
            summary: x.summary(interval),
            hypotheses: causes(x),
            diagnoses: entries,
        })?,
        None => serde_json::to_string_pretty(&serde_json::json!({
            "hypotheses": [],
            "diagnoses": entries,
        }))?,
    };
    Ok(text + "\n")
}

/// The diagnoses for the terminal: the last of each change (`Summary`) or all (`Full`).
pub fn print_diagnoses(diagnosed: &[Diagnosed], interval: f64, detail: Detail) {
    say!("diagnoses of the changes: {}", diagnosed.len());
    let shown: Vec<&Diagnosed> = match detail {
        Detail::Full => diagnosed.iter().collect(),
        // The last of each change: no later diagnosis of the same channel and onset (the
        // channels of a raw replay interleave).
        Detail::Summary => diagnosed
            .iter()
            .enumerate()
            .filter(|(i, d)| {
                !diagnosed[i + 1..]
                    .iter()
                    .any(|n| n.channel == d.channel && onset(n) == onset(d))
            })
            .map(|(_, d)| d)
            .collect(),
    };
    for d in shown {
        match &d.result {
            Err(e) => say!("  diagnosis of channel {} could not run: {e}", d.channel),
            Ok(x) => {
                say!(
                    "  diagnosis at {:.2} s of the change since {:.2} s{} ({} measurements at {:.0}–{:.0} r/min, {:.0} ms): {}",
                    x.time,
                    x.onset,
                    if d.channel == "measured" || d.channel.is_empty() {
                        String::new()
                    } else {
                        format!(" on {}", d.channel)
                    },
                    x.samples,
                    units::to_rpm(x.speed_range.0),
                    units::to_rpm(x.speed_range.1),
                    1e3 * d.seconds,
                    x.summary(interval)
                );
                if detail == Detail::Full {
                    for a in &x.assessments {
                        say!(
                            "    {:<28} probability {:.3}  size {:+7.2} % ({:+.2} to {:+.2} %){}",
                            a.label(),
                            a.probability,
                            100.0 * a.size.value,
                            100.0 * a.size.lower,
                            100.0 * a.size.upper,
                            if a.in_set { "  in the set" } else { "" }
                        );
                    }
                }
            }
        }
    }
}

fn onset(d: &Diagnosed) -> Option<f64> {
    d.result.as_ref().ok().map(|x| x.onset)
}
