//! The replay engine: the node's [`Monitor`] — the same input checks, band lookup and alarm the
//! node runs on DDS — and its [`Commissioner`], driven by a recording. Time is the recording's,
//! so a replay is deterministic and runs as fast as the band model answers. The band in force can
//! change during the replay: at given times (a calibration made beforehand), or when
//! commissioning asks for a calibration — run at once, synchronously, where the node runs it in
//! the background for a second or two.

use std::fmt::Write as _;
use std::sync::Arc;

use super::{Sample, Signal};
use crate::alarm::State;
use crate::config::node::{NodeSettings, SpeedUnit};
use crate::detection::Direction;
use crate::msgs::{Header, Time};
use crate::node::band::{BandModel, BandModelBuilder, SurrogateSlot};
use crate::node::commissioning::Commissioner;
use crate::node::diagnosis::{run_request, Diagnosed, DiagnosisRequest};
use crate::node::early_warning::Warning;
use crate::node::monitor::{Counters, Monitor};
use crate::node::worker::{run_job, WorkerEvent};
use crate::units;

/// One prediction, made for a speed sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictionRow {
    /// [s]
    pub time: f64,
    /// [rad/s]
    pub speed: f64,
    /// Latest accepted measurement, NaN before the first [m].
    pub measured: f64,
    /// Band mean [m].
    pub mean: f64,
    /// [m]
    pub lower: f64,
    /// [m]
    pub upper: f64,
    /// Alarm threshold, NaN outside the surrogate's range [m].
    pub threshold: f64,
    pub in_range: bool,
    pub surrogate_id: u64,
    /// Calibration of the band, 0 for the prior band.
    pub calibration_id: u64,
    /// The alarm decides on this band.
    pub armed: bool,
    /// Alarm state after this sample.
    pub state: State,
    pub asserted: bool,
    /// Where the next measurement should fall, NaN without a band [m].
    pub measurement_lower: f64,
    /// [m]
    pub measurement_upper: f64,
}

/// One measurement as the alarm judged it, against the band at the latest speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// [s]
    pub time: f64,
    /// Latest speed, NaN before the first [rad/s].
    pub speed: f64,
    /// [m]
    pub measured: f64,
    /// Band at `speed`, NaN before the first speed [m].
    pub lower: f64,
    /// [m]
    pub upper: f64,
    /// [m]
    pub threshold: f64,
    pub asserted: bool,
    /// The surrogate of the band, 0 before the first speed.
    pub surrogate_id: u64,
    /// Standardized residual of the measurement against where it should fall, NaN without a
    /// band [-].
    pub residual: f64,
    /// The early warning's statistics S⁺, S⁻ and threshold h after it, NaN while it learns or
    /// without a band [-].
    pub statistic: [f64; 3],
}

/// A change the early warning found (crate::detection).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// When it was alerted [s].
    pub time: f64,
    pub direction: Direction,
    /// Its estimated start [s].
    pub onset: f64,
    /// The relative change of the amplitude since the onset [-].
    pub size: f64,
    /// The same in measurement-noise σ [-].
    pub shift: f64,
    /// When it was over, if it was [s].
    pub cleared: Option<f64>,
}

/// A change of the alarm state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlarmEvent {
    /// [s]
    pub time: f64,
    pub from: State,
    pub to: State,
    pub asserted: bool,
    /// Latest speed [rad/s].
    pub speed: f64,
    /// Latest measurement [m].
    pub measured: f64,
    /// Threshold in force [m].
    pub threshold: f64,
}

/// A sample the monitor refused.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejection {
    /// 1-based index of the sample in the recording.
    pub sample: usize,
    /// [s]
    pub time: f64,
    pub reason: String,
}

/// A change of the band in force, or a calibration that was refused.
#[derive(Debug, Clone, PartialEq)]
pub struct BandChange {
    /// [s]
    pub time: f64,
    /// Surrogate in force after it.
    pub surrogate_id: u64,
    /// Calibration in force after it (0: the prior band).
    pub calibration_id: u64,
    /// What happened.
    pub message: String,
}

/// Everything a replay produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Replay {
    pub predictions: Vec<PredictionRow>,
    pub evaluations: Vec<Evaluation>,
    pub alarms: Vec<AlarmEvent>,
    pub rejections: Vec<Rejection>,
    pub counters: Counters,
    /// Band changes and refused calibrations, in time order.
    pub band_changes: Vec<BandChange>,
    /// What the early warning raised, in time order.
    pub detections: Vec<Detection>,
    /// The diagnoses due, in time order (run them with [`diagnose_all`]).
    pub diagnosis_requests: Vec<DiagnosisRequest>,
}

/// The bands of a replay.
pub struct ReplayBands<'a> {
    /// The band at the start.
    pub initial: Arc<dyn BandModel>,
    /// Bands that take over at given times [s], in time order.
    pub switches: Vec<(f64, Arc<dyn BandModel>)>,
    /// Commissioning driven by the data, and the builder that runs its jobs.
    pub commissioning: Option<(Commissioner, &'a dyn BandModelBuilder)>,
}

impl<'a> ReplayBands<'a> {
    /// One band throughout.
    pub fn fixed(model: Arc<dyn BandModel>) -> Self {
        Self {
            initial: model,
            switches: Vec::new(),
            commissioning: None,
        }
    }
}

/// Replays `samples` (SI units, time order) through a fresh monitor with `settings` against
/// `model`. The speed unit of `settings` is ignored: recordings are read into rad/s.
pub fn replay(samples: &[Sample], model: &dyn BandModel, settings: &NodeSettings) -> Replay {
    let mut out = Replay::empty();
    run_inner(samples, settings, &mut out, &mut |_, _| None, model);
    out
}

/// Replays `samples` with the bands of `bands`: switches at their times, and commissioning
/// (learning, calibrating at once when the requirements are met, serving the result).
pub fn replay_with(samples: &[Sample], bands: ReplayBands<'_>, settings: &NodeSettings) -> Replay {
    let ReplayBands {
        initial,
        mut switches,
        mut commissioning,
    } = bands;
    switches.reverse();
    let slot = SurrogateSlot::new(initial);
    let mut next_id = slot.snapshot().id() + 1;
    let prior = settings.uncertain_params();
    let mut out = Replay::empty();
    let mut changes: Vec<BandChange> = Vec::new();
    let mut hook = |s: &Sample, accepted: bool| -> Option<Arc<dyn BandModel>> {
        while switches.last().is_some_and(|(t, _)| *t <= s.time) {
            let (t, m) = switches.pop().expect("checked");
            changes.push(BandChange {
                time: t,
                surrogate_id: m.id(),
                calibration_id: m.calibration_id(),
                message: "band switched".into(),
            });
            slot.swap(m);
        }
        if let (Some((c, builder)), true) = (commissioning.as_mut(), accepted) {
            let job = match s.signal {
                Signal::Speed => {
                    c.on_speed(s.time, s.value);
                    None
                }
                Signal::Measured => {
                    let model = slot.snapshot();
                    c.on_measurement(s.time, s.value, &model, &prior, "replay commissioning", 0.0)
                }
            };
            if let Some(job) = job {
                let ev = run_job(*builder, &slot, job, next_id);
                if matches!(
                    ev,
                    WorkerEvent::Calibrated { .. } | WorkerEvent::PriorBuilt { .. }
                ) {
                    next_id += 1;
                }
                c.on_event(&ev);
                let m = slot.snapshot();
                changes.push(BandChange {
                    time: s.time,
                    surrogate_id: m.id(),
                    calibration_id: m.calibration_id(),
                    message: c.message().to_string(),
                });
            }
        }
        Some(slot.snapshot())
    };
    run_inner(samples, settings, &mut out, &mut hook, &NoBand);
    out.band_changes = changes;
    out
}

impl Replay {
    fn empty() -> Self {
        Replay {
            predictions: Vec::new(),
            evaluations: Vec::new(),
            alarms: Vec::new(),
            rejections: Vec::new(),
            counters: Counters::default(),
            band_changes: Vec::new(),
            detections: Vec::new(),
            diagnosis_requests: Vec::new(),
        }
    }
}

/// Chooses the band after each sample (see [`run_inner`]).
type BandHook<'a> = dyn FnMut(&Sample, bool) -> Option<Arc<dyn BandModel>> + 'a;

/// Stands in until the hook names the first model (before the first sample).
struct NoBand;

impl BandModel for NoBand {
    fn id(&self) -> u64 {
        0
    }
    fn predict(&self, _: f64) -> crate::node::band::Band {
        unreachable!("the hook names a model before the first sample")
    }
}

/// The engine: the monitor over `samples`, with the model in force chosen by `hook` (called
/// before the first sample with a NaN copy of it, then after each sample with whether the
/// monitor accepted it; `None` keeps the model), `fixed` until it names one.
fn run_inner(
    samples: &[Sample],
    settings: &NodeSettings,
    out: &mut Replay,
    hook: &mut BandHook<'_>,
    fixed: &dyn BandModel,
) {
    let mut settings = settings.clone();
    settings.speed_unit = SpeedUnit::RadPerS;
    let t0 = samples.first().map_or(0.0, |s| s.time);
    let mut monitor = Monitor::new(settings, t0);
    let mut speed = f64::NAN;
    let mut measured = f64::NAN;
    let mut band = (f64::NAN, f64::NAN, f64::NAN);
    let mut surrogate_id = 0;
    let mut current: Option<Arc<dyn BandModel>> = None;
    for (i, s) in samples.iter().enumerate() {
        if i == 0 {
            // Let the hook apply the switches due at the start (no sample accepted yet).
            current = hook(
                &Sample {
                    value: f64::NAN,
                    ..*s
                },
                false,
            );
        }
        let model: &dyn BandModel = current.as_deref().unwrap_or(fixed);
        let before = monitor.verdict();
        let header = Header {
            stamp: Time::from_secs_f64(s.time),
            frame_id: String::new(),
        };
        let result = match s.signal {
            Signal::Speed => monitor
                .on_speed(s.time, s.value, model, header)
                .map(|(p, _)| {
                    speed = p.shaft_speed;
                    band = (p.lower, p.upper, p.alarm_threshold);
                    surrogate_id = p.surrogate_id;
                    let v = monitor.verdict();
                    out.predictions.push(PredictionRow {
                        time: s.time,
                        speed,
                        measured,
                        mean: p.mean,
                        lower: p.lower,
                        upper: p.upper,
                        threshold: p.alarm_threshold,
                        in_range: p.in_range,
                        surrogate_id: p.surrogate_id,
                        calibration_id: p.calibration_id,
                        armed: p.alarm_armed,
                        state: v.state,
                        asserted: v.asserted,
                        measurement_lower: p.measurement_lower,
                        measurement_upper: p.measurement_upper,
                    });
                }),
            Signal::Measured => monitor.on_measurement(s.time, s.value).map(|_| {
                measured = s.value;
                out.evaluations.push(Evaluation {
                    time: s.time,
                    speed,
                    measured,
                    lower: band.0,
                    upper: band.1,
                    threshold: band.2,
                    asserted: monitor.verdict().asserted,
                    surrogate_id,
                    residual: monitor.early_warning().last_residual(),
                    statistic: {
                        let st = monitor.early_warning().statistic();
                        if st.learning || !monitor.early_warning().last_residual().is_finite() {
                            [f64::NAN; 3]
                        } else {
                            [st.up, st.down, st.threshold]
                        }
                    },
                });
            }),
        };
        let accepted = result.is_ok();
        if let Err(r) = result {
            out.rejections.push(Rejection {
                sample: i + 1,
                time: s.time,
                reason: r.to_string(),
            });
        }
        for w in monitor.take_warnings() {
            match w {
                Warning::Raised(c) => out.detections.push(Detection {
                    time: c.raised_at,
                    direction: c.direction,
                    onset: c.onset,
                    size: c.relative,
                    shift: c.shift,
                    cleared: None,
                }),
                Warning::Cleared(d, t) => {
                    let open = out
                        .detections
                        .iter_mut()
                        .rev()
                        .find(|x| x.direction == d && x.cleared.is_none());
                    if let Some(x) = open {
                        x.cleared = Some(t);
                    }
                }
            }
        }
        out.diagnosis_requests
            .extend(monitor.take_diagnosis_requests());
        let after = monitor.verdict();
        if (before.state, before.asserted) != (after.state, after.asserted) {
            out.alarms.push(AlarmEvent {
                time: s.time,
                from: before.state,
                to: after.state,
                asserted: after.asserted,
                speed,
                measured,
                threshold: after.threshold,
            });
        }
        if let Some(m) = hook(s, accepted) {
            current = Some(m);
        }
    }
    out.counters = monitor.counters();
}

/// Runs the diagnoses `requests` with `builder`, in parallel, in their order.
pub fn diagnose_all(
    builder: &dyn BandModelBuilder,
    requests: &[DiagnosisRequest],
) -> Vec<Diagnosed> {
    use rayon::prelude::*;
    requests
        .par_iter()
        .map(|r| run_request(&[builder], r))
        .collect()
}

impl Replay {
    /// `predictions.csv`: one row per speed sample.
    pub fn predictions_csv(&self) -> String {
        let mut s = String::from(
            "time_s,speed_rad_s,speed_rpm,measured_m,mean_m,lower_m,upper_m,threshold_m,in_range,surrogate_id,calibration_id,armed,state,asserted,measurement_lower_m,measurement_upper_m\n",
        );
        for p in &self.predictions {
            writeln!(
                s,
                "{},{},{:.3},{:e},{:e},{:e},{:e},{:e},{},{},{},{},{:?},{},{:e},{:e}",
                p.time,
                p.speed,
                units::to_rpm(p.speed),
                p.measured,
                p.mean,
                p.lower,
                p.upper,
                p.threshold,
                p.in_range,
                p.surrogate_id,
                p.calibration_id,
                p.armed,
                p.state,
                p.asserted,
                p.measurement_lower,
                p.measurement_upper
            )
            .unwrap();
        }
        s
    }

    /// `alarms.csv`: one row per change of the alarm state.
    pub fn alarms_csv(&self) -> String {
        let mut s =
            String::from("time_s,from,to,asserted,speed_rad_s,speed_rpm,measured_m,threshold_m\n");
        for a in &self.alarms {
            writeln!(
                s,
                "{},{:?},{:?},{},{},{:.3},{:e},{:e}",
                a.time,
                a.from,
                a.to,
                a.asserted,
                a.speed,
                units::to_rpm(a.speed),
                a.measured,
                a.threshold
            )
            .unwrap();
        }
        s
    }

    /// `detections.csv`: one row per change the early warning raised (`detector` is `cusum`,
    /// `size` the relative change of the amplitude, `cleared_s` empty while it lasts).
    pub fn detections_csv(&self, channel: &str) -> String {
        let mut s =
            String::from("time_s,channel,detector,direction,onset_s,size,shift_sigma,cleared_s\n");
        for d in &self.detections {
            writeln!(
                s,
                "{},{},cusum,{},{},{:.5},{:.3},{}",
                d.time,
                channel,
                d.direction.name(),
                d.onset,
                d.size,
                d.shift,
                d.cleared.map_or(String::new(), |t| t.to_string())
            )
            .unwrap();
        }
        s
    }

    /// Times at which the alarm was raised (asserted turned on) [s].
    pub fn raised(&self) -> Vec<f64> {
        let mut was = false;
        let mut t = Vec::new();
        for a in &self.alarms {
            if a.asserted && !was {
                t.push(a.time);
            }
            was = a.asserted;
        }
        t
    }

    /// Times at which the alarm cleared (asserted turned off) [s].
    pub fn cleared(&self) -> Vec<f64> {
        let mut was = false;
        let mut t = Vec::new();
        for a in &self.alarms {
            if !a.asserted && was {
                t.push(a.time);
            }
            was = a.asserted;
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::node::band::{Band, BoundKind};

    /// Band [1, 2] µm everywhere below 1000 rad/s.
    struct Flat;
    impl BandModel for Flat {
        fn id(&self) -> u64 {
            3
        }
        fn predict(&self, speed: f64) -> Band {
            Band {
                mean: 1.5e-6,
                std: 0.3e-6,
                lower: 1e-6,
                upper: 2e-6,
                kind: BoundKind::Interval,
                in_range: speed < 1000.0,
            }
        }
    }

    #[test]
    fn raises_after_the_on_delay_and_counts_refusals() {
        let mut s = NodeSettings::default();
        s.alarm.on_delay = 0.5;
        s.alarm.off_delay = 0.0;
        s.alarm.margin = 0.1; // threshold 2.2 µm
        let rows: Vec<super::super::Row> = (0..100)
            .map(|i| {
                let t = i as f64 * 0.1;
                super::super::Row {
                    time: t,
                    speed: if i == 50 { f64::NAN } else { 500.0 },
                    // Above threshold from 3.0 s to 6.0 s (exclusive).
                    measured: if (30..60).contains(&i) { 3e-6 } else { 1.5e-6 },
                }
            })
            .collect();
        let r = replay(&super::super::rows_to_samples(&rows), &Flat, &s);
        assert_eq!(r.predictions.len(), 99);
        assert_eq!(r.counters.bad_speed, 1);
        assert_eq!(r.rejections.len(), 1);
        assert_eq!(
            r.rejections[0].sample, 101,
            "the 51st row's speed is sample 101"
        );
        assert!(r.rejections[0].reason.contains("NaN"));
        // Exceedance starts at 3.0 s; the alarm raises at the first evaluation ≥ 3.5 s.
        let raised = r.raised();
        assert_eq!(raised.len(), 1);
        assert!((raised[0] - 3.5).abs() < 1e-9, "{raised:?}");
        let cleared = r.cleared();
        assert!((cleared[0] - 6.0).abs() < 1e-9, "{cleared:?}");
        assert_eq!(r.alarms.first().unwrap().to, State::Pending);
        // The CSVs have a header and one line per row.
        assert_eq!(r.predictions_csv().lines().count(), 100);
        assert_eq!(r.alarms_csv().lines().count(), 1 + r.alarms.len());
    }
}
