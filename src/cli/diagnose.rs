//! `gearbox_monitor diagnose --input FILE`: the replay of a recording with every diagnosis of the
//! changes it finds printed in full (each hypothesis's probability and size), and
//! `diagnosis.json`; `replay` prints the last diagnosis of each change and writes the same file.

use clap::ValueEnum;
use serde::Serialize;

use super::out::say;
use crate::diagnosis::Diagnosis;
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

/// `diagnosis.json`: every diagnosis in time order (non-finite numbers as null).
pub fn diagnosis_json(diagnosed: &[Diagnosed]) -> anyhow::Result<String> {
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
    Ok(serde_json::to_string_pretty(&entries)? + "\n")
}

/// The diagnoses for the terminal: the last of each change (`Summary`) or all (`Full`).
pub fn print_diagnoses(diagnosed: &[Diagnosed], interval: f64, detail: Detail) {
    say!("diagnoses of the changes: {}", diagnosed.len());
    let shown: Vec<&Diagnosed> = match detail {
        Detail::Full => diagnosed.iter().collect(),
        Detail::Summary => diagnosed
            .iter()
            .enumerate()
            .filter(|(i, d)| {
                let next = diagnosed.get(i + 1);
                next.is_none_or(|n| n.channel != d.channel || onset(n) != onset(d))
            })
            .map(|(_, d)| d)
            .collect(),
    };
    for d in shown {
        match &d.result {
            Err(e) => say!("  diagnosis of channel {} could not run: {e}", d.channel),
            Ok(x) => {
                say!(
                    "  diagnosis at {:.2} s of the change since {:.2} s ({} measurements at {:.0}–{:.0} r/min, {:.0} ms): {}",
                    x.time,
                    x.onset,
                    x.samples,
                    units::to_rpm(x.speed_range.0),
                    units::to_rpm(x.speed_range.1),
                    1e3 * d.seconds,
                    x.summary(interval)
                );
                if detail == Detail::Full {
                    for a in &x.assessments {
                        say!(
                            "    {:<20} probability {:.3}  size {:+7.2} % ({:+.2} to {:+.2} %){}",
                            a.hypothesis.label(),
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
