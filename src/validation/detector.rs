//! The early warning measured at scale (issue 22, "Measured"): its false alerts over many hours of
//! healthy operation across seeded plants, their own calibrations and several speed profiles,
//! against the rate it was configured for; and its time to detection as a function of the size
//! of a change, with the error of its onset estimate, beside the threshold alarm's.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use serde::Serialize;

use super::studies::{draw_truth, FaultKind, ProfileSummary};
use super::{Bench, Run, ValidationError};
use crate::node::band::BandModel;
use crate::telemetry::plant::{SpeedProfile, TrueParameters};
use crate::telemetry::replay::replay;

/// Healthy operation of one calibrated plant.
#[derive(Debug, Clone, Serialize)]
pub struct HealthyPlant {
    pub seed: u64,
    /// True excitation, mesh stiffness, bearing stiffness, bearing damping.
    pub truth: [f64; 4],
    pub profile: ProfileSummary,
    pub measurements: u64,
    /// Per false-alarm interval: the early warnings raised.
    pub early_warnings: Vec<usize>,
    /// Threshold alarms raised (the protection level).
    pub alarms: usize,
}

/// The false alerts of every plant at one configured interval.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct IntervalCount {
    /// The configured mean time between false alerts [s].
    pub interval_s: f64,
    pub early_warnings: usize,
    /// What that rate allows over the whole operating time: time / interval [-].
    pub allowed: f64,
}

/// The false-alert study.
#[derive(Debug, Clone, Serialize)]
pub struct FalseAlertReport {
    pub plants: Vec<HealthyPlant>,
    pub measurements: u64,
    /// Operating time of all plants together [s].
    pub operating_s: f64,
    pub intervals: Vec<IntervalCount>,
    pub alarms: usize,
}

/// The intervals every plant is replayed at: one year (the default), one hour, ten minutes [s].
pub const INTERVALS: [f64; 3] = [crate::detection::YEAR, 3600.0, 600.0];

/// `plants` seeded plants (excitation 0.8–1.5, scales anywhere in their boxes), each calibrated on
/// its own 40 s healthy run over `profile` and then run healthy for `hours` [h] at `rate` [Hz]
/// with relative `noise`, on one of six profiles inside the calibrated span (the whole span or its
/// lower or upper 60 %, cycles of 40, 120 or 600 s); each run replayed at every interval of
/// [`INTERVALS`]. Plants run in parallel.
pub fn false_alerts(
    bench: &Bench,
    plants: usize,
    hours: f64,
    profile: SpeedProfile,
    rate: f64,
    noise: f64,
    seed: u64,
) -> Result<FalseAlertReport, ValidationError> {
    let rows: Vec<HealthyPlant> = (0..plants)
        .into_par_iter()
        .map(|i| {
            let s = seed.wrapping_add(i as u64);
            let mut rng = StdRng::seed_from_u64(s ^ 0xfa15e);
            let truth = draw_truth(bench, (0.8, 1.5), &mut rng);
            let cal = bench.simulate(&Run {
                rate,
                noise,
                ..Run::healthy(truth, profile, s)
            })?;
            let o = bench.calibrate(&cal, s)?;
            let band = bench.calibrated(&o.stored)?;
            let span = profile.high - profile.low;
            let (low, high) = match i % 3 {
                0 => (profile.low, profile.high),
                1 => (profile.low, profile.low + 0.6 * span),
                _ => (profile.high - 0.6 * span, profile.high),
            };
            let cycle = [40.0, 120.0, 600.0][(i / 3) % 3] * rng.random_range(0.9..1.1);
            let duration = hours * 3600.0;
            let run_profile = SpeedProfile {
                low,
                high,
                duration,
                cycles: (duration / cycle).ceil().max(1.0) as u32,
            };
            let samples = bench.simulate(&Run {
                truth,
                profile: run_profile,
                rate,
                noise,
                fault: None,
                seed: s.wrapping_add(7919),
            })?;
            let mut early = Vec::new();
            let (mut measurements, mut alarms) = (0, 0);
            for interval in INTERVALS {
                let mut settings = bench.settings.clone();
                settings.detection.false_alarm_interval = interval;
                let r = replay(&samples, &*band, &settings);
                early.push(r.detections.len());
                measurements = r.counters.measurements;
                alarms = r.raised().len();
            }
            Ok(HealthyPlant {
                seed: s,
                truth: truth_array(&truth),
                profile: ProfileSummary::of(&run_profile, rate),
                measurements,
                early_warnings: early,
                alarms,
            })
        })
        .collect::<Result<_, ValidationError>>()?;
    let measurements: u64 = rows.iter().map(|p| p.measurements).sum();
    let operating_s = measurements as f64 / rate;
    let intervals = INTERVALS
        .iter()
        .enumerate()
        .map(|(k, &interval_s)| IntervalCount {
            interval_s,
            early_warnings: rows.iter().map(|p| p.early_warnings[k]).sum(),
            allowed: operating_s / interval_s,
        })
        .collect();
    Ok(FalseAlertReport {
        alarms: rows.iter().map(|p| p.alarms).sum(),
        plants: rows,
        measurements,
        operating_s,
        intervals,
    })
}

fn truth_array(t: &TrueParameters) -> [f64; 4] {
    [
        t.excitation,
        t.mesh_stiffness,
        t.bearing_stiffness,
        t.bearing_damping,
    ]
}

/// The time to detection of one change size, over many runs.
#[derive(Debug, Clone, Serialize)]
pub struct DelayPoint {
    pub kind: FaultKind,
    /// Relative size of the change of the parameter [-].
    pub level: f64,
    pub runs: usize,
    /// Runs the early warning alerted after the onset, before the run ended.
    pub detected: usize,
    /// Median, 10 % and 90 % points of the delays of the detected runs [s].
    pub delay_median: Option<f64>,
    pub delay_p10: Option<f64>,
    pub delay_p90: Option<f64>,
    /// Median absolute error of the estimated onset [s].
    pub onset_error_median: Option<f64>,
    /// Runs the threshold alarm rose in after the onset, and its median delay [s].
    pub alarm_detected: usize,
    pub alarm_delay_median: Option<f64>,
    /// Early warnings before the onset (false alerts) over all runs.
    pub early_before_onset: usize,
}

/// `runs` runs of `truth` per size in `levels` of a change of `kind` at `fault_at` × the run,
/// watched by the calibrated `band`: the early warning's delays and onset errors, the alarm's.
#[allow(clippy::too_many_arguments)]
pub fn delay_curve(
    bench: &Bench,
    truth: TrueParameters,
    band: &dyn BandModel,
    kind: FaultKind,
    levels: &[f64],
    runs: usize,
    profile: SpeedProfile,
    fault_at: f64,
    rate: f64,
    noise: f64,
    seed: u64,
) -> Result<Vec<DelayPoint>, ValidationError> {
    let onset = fault_at * profile.duration;
    levels
        .iter()
        .enumerate()
        .map(|(k, &level)| {
            let mut delays = Vec::new();
            let mut onset_errors = Vec::new();
            let mut alarm_delays = Vec::new();
            let mut before = 0;
            for r in 0..runs {
                let samples = bench.simulate(&Run {
                    truth,
                    profile,
                    rate,
                    noise,
                    fault: Some(kind.fault(level, onset)),
                    seed: seed.wrapping_add((k * 1000 + r) as u64),
                })?;
                let out = bench.monitor(&samples, band);
                before += out.detections.iter().filter(|d| d.time < onset).count();
                if let Some(d) = out.detections.iter().find(|d| d.time >= onset) {
                    delays.push(d.time - onset);
                    onset_errors.push((d.onset - onset).abs());
                }
                if let Some(t) = out.raised().into_iter().find(|&t| t >= onset) {
                    alarm_delays.push(t - onset);
                }
            }
            Ok(DelayPoint {
                kind,
                level,
                runs,
                detected: delays.len(),
                delay_median: quantile(&mut delays, 0.5),
                delay_p10: quantile(&mut delays, 0.1),
                delay_p90: quantile(&mut delays, 0.9),
                onset_error_median: quantile(&mut onset_errors, 0.5),
                alarm_detected: alarm_delays.len(),
                alarm_delay_median: quantile(&mut alarm_delays, 0.5),
                early_before_onset: before,
            })
        })
        .collect()
}

/// The `q` point of `v` (nearest rank), if any.
fn quantile(v: &mut [f64], q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let i = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    Some(v[i])
}

#[cfg(test)]
mod tests {
    use super::quantile;

    #[test]
    fn nearest_rank_quantiles() {
        let mut v = vec![5.0, 1.0, 4.0, 2.0, 3.0];
        assert_eq!(quantile(&mut v, 0.5), Some(3.0));
        assert_eq!(quantile(&mut v, 0.1), Some(1.0));
        assert_eq!(quantile(&mut v, 0.9), Some(5.0));
        assert_eq!(quantile(&mut [], 0.5), None);
    }
}
