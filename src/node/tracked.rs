//! The tracked channels of the node, without DDS (docs/design.md §Order tracking): raw waveforms
//! and the angle reference in; per channel the tracked vector, the band at the block's speed and
//! the alarm out. One [`OrderTracker`] per sensor tracks every order its channels watch; one
//! [`Monitor`] per channel holds that channel's alarm, so a fault that shows at the mesh order
//! raises the mesh channel's alarm and leaves 1X alone.
//!
//! Bad input never stops the node: a waveform from an unknown sensor, or whose location, direction
//! or quantity is not the configured one, is refused and counted with the reason; the tracker's own
//! refusals (sample rate, NaN, overlapping stamps) and notices (gaps, a keyphasor that stopped) are
//! counted by kind, with the first and the last text of each kind ([`Tally`]).
//!
//! Times: the ROS times of the inputs become seconds after the first input's whole second by
//! subtracting integer nanoseconds ([`Time::secs_since`]), so the trackers see exact times (an f64
//! Unix time resolves only ≈ 240 ns); a block's times go back out as integer nanoseconds.
//!
//! Keyphasor jitter: the pulse intervals' scatter about their local mean is measured
//! ([`crate::signal::PulseScatter`]); when the bias it implies at a channel's order exceeds
//! [`JITTER_WARN_BIAS`], [`Tracking::jitter_warning`] says so and `/diagnostics` warns.

use std::collections::BTreeMap;

use crate::config::node::{Direction, NodeSettings};
use crate::config::tracking::{AngleReference, SensorDirection, TrackingConfig};
use crate::detection::{VectorEvent, VectorTest};
use crate::diagnosis::DiagnosisConfig;
use crate::msgs::{
    AlarmState, DiagnosticStatus, Header, KeyValue, OrderTrack, Prediction, Time, Waveform,
};
use crate::node::band::BandModel;
use crate::node::diagnosis::{Asked, ChannelPart, DiagnosisRequest, ACROSS_CHANNELS};
use crate::node::monitor::{ChannelInfo, Monitor};
pub use crate::node::tracked_vector::ChannelVector;
use crate::signal::{OrderTracker, PulseScatter, Reference, SignalError, TrackerConfig};

/// The expected amplitude bias from keyphasor jitter at a channel's order above which the
/// tracking warns [-].
pub const JITTER_WARN_BIAS: f64 = 0.01;

/// Pulse intervals measured before the jitter is judged [-].
pub const JITTER_MIN_INTERVALS: usize = 64;

/// One configured sensor and the tracker of its waveform.
struct Sensor {
    name: String,
    /// Finite-element node of its location.
    node: u32,
    direction: SensorDirection,
    quantity: crate::sample::Quantity,
    tracker: OrderTracker,
    /// The channels on this sensor, as (channel index, order).
    channels: Vec<(usize, f64)>,
}

/// Counts of the raw-signal inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TrackingCounters {
    pub waveforms: u64,
    /// Refused: unknown sensor, mismatched location or quantity, or the tracker refused it.
    pub refused_waveforms: u64,
    pub pulses: u64,
    pub refused_pulses: u64,
    /// Gaps, restarts, dropped samples: reported, not refused.
    pub notices: u64,
    /// Block estimates turned into predictions.
    pub estimates: u64,
}

/// A waveform or pulse refused, with the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrackingRejected {
    #[error("waveform from sensor `{0}`: not a configured sensor (tracking.sensors)")]
    UnknownSensor(String),
    #[error("waveform from sensor `{sensor}`: {field} = {got}, configured {want}")]
    Mismatch {
        sensor: String,
        field: &'static str,
        got: String,
        want: String,
    },
    #[error("{0}")]
    Signal(#[from] SignalError),
}

impl TrackingRejected {
    /// The kind of refusal, for counting by kind.
    pub fn kind(&self) -> String {
        match self {
            TrackingRejected::UnknownSensor(_) => "unknown sensor".into(),
            TrackingRejected::Mismatch { field, .. } => format!("mismatched {field}"),
            TrackingRejected::Signal(e) => e.kind().into(),
        }
    }
}

/// One kind of refusal or notice: how many, and the first and last text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Kind {
    pub count: u64,
    pub first: String,
    pub last: String,
}

/// Refusals or notices counted by kind (a bounded set of kinds: the error variants).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Tally(pub BTreeMap<String, Kind>);

impl Tally {
    fn add(&mut self, kind: String, text: String) {
        match self.0.get_mut(&kind) {
            Some(k) => {
                k.count += 1;
                k.last = text;
            }
            None => {
                let k = Kind {
                    count: 1,
                    first: text.clone(),
                    last: text,
                };
                self.0.insert(kind, k);
            }
        }
    }

    /// The total count [-].
    pub fn total(&self) -> u64 {
        self.0.values().map(|k| k.count).sum()
    }

    /// One line per kind: `N × kind, e.g. first text`.
    pub fn lines(&self) -> Vec<String> {
        self.0
            .iter()
            .map(|(kind, k)| format!("{} × {kind}, e.g. {}", k.count, k.first))
            .collect()
    }
}

/// Keyphasor jitter that biases a tracked order (see [`JITTER_WARN_BIAS`]).
#[derive(Debug, Clone, PartialEq)]
pub struct JitterWarning {
    pub scatter: PulseScatter,
    /// The channel most affected (its order is the highest) and its order [-].
    pub channel: String,
    pub order: f64,
    /// The expected fraction its amplitude reads low [-].
    pub bias: f64,
}

impl std::fmt::Display for JitterWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = &self.scatter;
        write!(
            f,
            "keyphasor pulse intervals scatter {:.3} % rms about their local mean over the last {} \
             (pulse jitter ≈ {:.1} µs at {:.2} ms per revolution): the {}X of channel {} reads \
             ≈ {:.1} % low on average; fix the keyphasor or use the speed reference \
             (tracking.tracker.reference: speed; docs/design.md §Order tracking)",
            100.0 * s.relative_rms,
            s.intervals,
            1e6 * s.jitter_rms,
            1e3 * s.mean_interval,
            self.order,
            self.channel,
            100.0 * self.bias
        )
    }
}

/// A block's start, centre and end in integer nanoseconds since the epoch, in the waveform's clock
/// [ns].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BlockTimes {
    pub start: i64,
    pub centre: i64,
    pub end: i64,
}

/// What one tracked block gives a channel.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackedOutput {
    /// Index of the channel (in configuration order).
    pub channel: usize,
    pub track: OrderTrack,
    /// The block's times, exact (`track` has them as f64 seconds since the epoch).
    pub block: BlockTimes,
    pub prediction: Prediction,
    /// The channel's alarm state changed.
    pub alarm_changed: bool,
    /// What the channel's early warning raised and cleared on this block.
    pub warnings: Vec<crate::node::early_warning::Warning>,
    /// The diagnoses due on this block: of its changes (the band's test's, and the vector test's
    /// on the channel `<name>/vector`), and the one across channels (`all/vector`).
    pub diagnoses: Vec<DiagnosisRequest>,
    /// What the channel's vector test (with a keyphasor) raised and cleared on this block.
    pub vector: Vec<VectorEvent>,
    /// The vector test's residual of this block, if it was tested.
    pub vector_residual: Option<crate::detection::VectorResidual>,
}

/// Every tracked channel's tracker input, monitor and counters.
pub struct Tracking {
    sensors: Vec<Sensor>,
    monitors: Vec<Monitor>,
    /// Each channel's vector test (used when its blocks have a phase).
    vectors: Vec<ChannelVector>,
    /// The change across channels in force: (its onset, when its next diagnosis is due) [s].
    across: Option<(f64, f64)>,
    counters: TrackingCounters,
    last_rejection: Option<String>,
    last_notice: Option<String>,
    refusals: Tally,
    notices: Tally,
    /// The trackers' angle comes from the speed (else from the keyphasor).
    by_speed: bool,
    /// The first input's whole second, subtracted from every input time in integer nanoseconds
    /// so that the trackers work near zero (an f64 Unix time resolves only ≈ 240 ns) [ns].
    epoch: Option<i64>,
}

impl Tracking {
    /// The channels of `cfg` at time `now` [s]: `channels[i]` is channel i's info (its name, order,
    /// sensor node and quantity, from its surrogate). `settings` supply the alarm and staleness.
    pub fn new(
        cfg: &TrackingConfig,
        channels: Vec<ChannelInfo>,
        settings: &NodeSettings,
        now: f64,
    ) -> Result<Self, SignalError> {
        let mut sensors = Vec::new();
        for s in &cfg.sensors {
            let on: Vec<(usize, f64)> = cfg
                .channels
                .iter()
                .enumerate()
                .filter(|(_, c)| c.sensor == s.name)
                .map(|(i, c)| (i, c.order))
                .collect();
            let Some(&(first, _)) = on.first() else {
                continue; // a sensor no channel watches: its waveforms are refused as unknown
            };
            let t = &cfg.tracker;
            let tracker = OrderTracker::new(TrackerConfig {
                orders: on.iter().map(|&(_, k)| k).collect(),
                samples_per_revolution: t.samples_per_revolution,
                revolutions_per_block: t.revolutions_per_block,
                overlap: t.overlap,
                reference: match t.reference {
                    AngleReference::Keyphasor => Reference::Keyphasor,
                    AngleReference::Speed => Reference::Tachometer,
                },
                horizon: t.reference_timeout_s,
                ..TrackerConfig::default()
            })?;
            sensors.push(Sensor {
                name: s.name.clone(),
                node: channels.get(first).map_or(0, |c| c.node),
                direction: s.direction,
                quantity: s.quantity,
                tracker,
                channels: on,
            });
        }
        let monitors: Vec<Monitor> = channels
            .into_iter()
            .map(|info| Monitor::new(settings.clone(), now).with_channel(info))
            .collect();
        let vectors = (0..monitors.len())
            .map(|_| ChannelVector::new((0, 0), settings.detection))
            .collect();
        Ok(Tracking {
            sensors,
            monitors,
            vectors,
            across: None,
            counters: TrackingCounters::default(),
            last_rejection: None,
            last_notice: None,
            refusals: Tally::default(),
            notices: Tally::default(),
            epoch: None,
            by_speed: cfg.tracker.reference == AngleReference::Speed,
        })
    }

    /// The channels' monitors, in configuration order.
    pub fn monitors(&self) -> &[Monitor] {
        &self.monitors
    }

    /// Channel `i`'s vector test (meaningful when its blocks carry a phase).
    pub fn vector(&self, i: usize) -> Option<&VectorTest> {
        self.vectors.get(i).map(|v| &v.test)
    }

    pub fn counters(&self) -> TrackingCounters {
        self.counters
    }

    /// The last refusal, if any.
    pub fn last_rejection(&self) -> Option<&str> {
        self.last_rejection.as_deref()
    }

    /// The refusals so far, by kind (waveforms and keyphasor pulses).
    pub fn refusals(&self) -> &Tally {
        &self.refusals
    }

    /// The notices so far, by kind (gaps, restarts, dropped samples).
    pub fn notices(&self) -> &Tally {
        &self.notices
    }

    /// The origin of the trackers' times: the first input's whole second since the epoch, `None`
    /// before any input [ns].
    pub fn epoch_ns(&self) -> Option<i64> {
        self.epoch
    }

    /// `t` relative to the epoch (set by the first input), subtracted in integer nanoseconds [s].
    fn rel(&mut self, t: Time) -> f64 {
        let e = *self
            .epoch
            .get_or_insert(t.as_nanos().div_euclid(1_000_000_000) * 1_000_000_000);
        t.secs_since(e)
    }

    /// A tracker time `t` [s] as nanoseconds since the epoch [ns].
    fn abs_ns(&self, t: f64) -> i64 {
        self.epoch.unwrap_or(0) + (t * 1e9).round() as i64
    }

    fn refuse<T>(&mut self, r: TrackingRejected) -> Result<T, TrackingRejected> {
        self.counters.refused_waveforms += 1;
        let text = r.to_string();
        self.refusals
            .add(format!("waveform: {}", r.kind()), text.clone());
        self.last_rejection = Some(text);
        Err(r)
    }

    /// The scatter of the keyphasor pulse intervals (every tracker sees the same pulses); `None`
    /// with the speed reference or before four pulses in a row.
    pub fn pulse_scatter(&self) -> Option<PulseScatter> {
        self.sensors.iter().find_map(|s| s.tracker.pulse_scatter())
    }

    /// A warning when the measured keyphasor jitter (over at least [`JITTER_MIN_INTERVALS`]
    /// intervals) biases the highest tracked order by more than [`JITTER_WARN_BIAS`].
    pub fn jitter_warning(&self) -> Option<JitterWarning> {
        let scatter = self.pulse_scatter()?;
        if scatter.intervals < JITTER_MIN_INTERVALS {
            return None;
        }
        let m = self
            .monitors
            .iter()
            .max_by(|a, b| a.channel().order.total_cmp(&b.channel().order))?;
        let order = m.channel().order;
        let bias = scatter.amplitude_bias(order);
        (bias > JITTER_WARN_BIAS).then(|| JitterWarning {
            scatter,
            channel: m.channel().name.clone(),
            order,
            bias,
        })
    }

    /// One waveform message at node time `now` [s]; `models[i]` is channel i's band in force.
    /// Returns the outputs of every block it completed.
    pub fn on_waveform(
        &mut self,
        now: f64,
        w: &Waveform,
        models: &[std::sync::Arc<dyn BandModel>],
    ) -> Result<Vec<TrackedOutput>, TrackingRejected> {
        self.counters.waveforms += 1;
        let Some(k) = self.sensors.iter().position(|s| s.name == w.sensor) else {
            return self.refuse(TrackingRejected::UnknownSensor(w.sensor.clone()));
        };
        let s = &self.sensors[k];
        let mismatch = if w.node != s.node {
            Some(("node", w.node.to_string(), s.node.to_string()))
        } else if w.direction != s.direction.code() {
            Some((
                "direction",
                w.direction.to_string(),
                format!("{} ({:?})", s.direction.code(), s.direction),
            ))
        } else if w.quantity != s.quantity.code() {
            Some((
                "quantity",
                w.quantity.to_string(),
                format!("{} ({})", s.quantity.code(), s.quantity.name()),
            ))
        } else {
            None
        };
        if let Some((field, got, want)) = mismatch {
            let sensor = s.name.clone();
            return self.refuse(TrackingRejected::Mismatch {
                sensor,
                field,
                got,
                want,
            });
        }
        let t0 = self.rel(w.header.stamp);
        let epoch = self.epoch.unwrap_or(0);
        if let Err(e) = self.sensors[k]
            .tracker
            .push_waveform(t0, w.sample_rate, &w.samples)
        {
            return self.refuse(e.into());
        }
        self.take_notices(k);
        let estimates = self.sensors[k].tracker.take_estimates();
        let mut out = Vec::with_capacity(estimates.len());
        for e in estimates {
            let s = &self.sensors[k];
            let Some(&(ch, _)) = s.channels.iter().find(|&&(_, o)| o == e.order) else {
                continue;
            };
            let (sensor, quantity) = (s.name.clone(), s.quantity);
            let Some(model) = models.get(ch) else {
                continue;
            };
            let block = BlockTimes {
                start: self.abs_ns(e.start),
                centre: self.abs_ns(e.time),
                end: self.abs_ns(e.end),
            };
            let header = Header {
                stamp: Time::from_nanos(block.centre),
                frame_id: String::new(),
            };
            let secs = |t: f64| crate::msgs::nanos_to_secs(epoch) + t;
            let m = &mut self.monitors[ch];
            let Ok((prediction, a)) = m.on_speed_si(now, e.speed, &**model, header.clone()) else {
                continue;
            };
            let b = m.on_measurement(now, e.amplitude).unwrap_or(false);
            self.counters.estimates += 1;
            let (mut vector, mut vector_residual) = (Vec::new(), None);
            let mut vector_diagnosis = None;
            if let (Some(phase), true) = (e.phase, m.armed()) {
                let v = &mut self.vectors[ch];
                vector = v.on_block(now, &e, phase, &**model, m.settings().detection);
                vector_residual = v.test.last();
                let excitation = model.vector_shape().map_or(1.0, |s| s.excitation());
                let due = v.diagnosis_due(
                    now,
                    &vector,
                    &m.settings().diagnosis,
                    excitation,
                    model.operating_point(),
                );
                vector_diagnosis = due.map(|r| DiagnosisRequest {
                    channel: format!("{}/vector", m.channel().name),
                    ..r
                });
            }
            out.push(TrackedOutput {
                channel: ch,
                track: OrderTrack {
                    header,
                    channel: m.channel().name.clone(),
                    sensor,
                    order: e.order,
                    quantity: quantity.code(),
                    shaft_speed: e.speed,
                    amplitude: e.amplitude,
                    has_phase: e.phase.is_some(),
                    phase: e.phase.unwrap_or(f64::NAN),
                    block_start: secs(e.start),
                    block_end: secs(e.end),
                },
                block,
                prediction,
                alarm_changed: a || b,
                warnings: m.take_warnings(),
                diagnoses: m
                    .take_diagnosis_requests()
                    .into_iter()
                    .chain(vector_diagnosis)
                    .collect(),
                vector,
                vector_residual,
            });
            if e.phase.is_some() {
                let config = self.monitors[ch].settings().diagnosis;
                let across = self.across_due(now, models, &config);
                if let Some(o) = out.last_mut() {
                    o.diagnoses.extend(across);
                }
            }
        }
        Ok(out)
    }

    /// While a vector test's change is in force on any channel and two or more channels have a
    /// baseline: the diagnosis across channels of the earliest change, each channel's blocks since
    /// its onset, on the vector diagnosis's schedule (`min_samples` blocks of the channel that
    /// raised it, then every `update_interval`) (docs/design.md §Diagnosis, "Across channels").
    fn across_due(
        &mut self,
        now: f64,
        models: &[std::sync::Arc<dyn BandModel>],
        config: &DiagnosisConfig,
    ) -> Option<DiagnosisRequest> {
        let (lead, onset) = self
            .vectors
            .iter()
            .enumerate()
            .map(|(i, v)| (i, v.onset()))
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        if !onset.is_finite() {
            self.across = None;
            return None;
        }
        if self.across.is_none_or(|(o, _)| o != onset) {
            self.across = Some((onset, now));
        }
        let (_, next) = self.across?;
        if !config.enabled || now < next {
            return None;
        }
        let keep = config.max_samples as usize;
        let mut parts: Vec<ChannelPart> = Vec::new();
        // The channel that raised it first: the diagnosis's onset is its.
        let order = std::iter::once(lead).chain((0..self.vectors.len()).filter(|&i| i != lead));
        for i in order {
            let Some(model) = models.get(i) else {
                continue;
            };
            let Some(window) = self.vectors[i].window(onset, model.operating_point(), keep) else {
                continue;
            };
            if i == lead && window.observations.len() < config.min_samples as usize {
                return None;
            }
            let Some(sensor) = self
                .sensors
                .iter()
                .find(|s| s.channels.iter().any(|&(c, _)| c == i))
            else {
                continue;
            };
            parts.push(ChannelPart {
                channel: i,
                sensor: sensor.name.clone(),
                order: self.monitors[i].channel().order,
                window,
                excitation: model.vector_shape().map_or(1.0, |s| s.excitation()),
            });
        }
        if parts.len() < 2 || parts[0].channel != lead {
            return None;
        }
        self.across = Some((onset, now + config.update_interval));
        Some(DiagnosisRequest {
            channel: ACROSS_CHANNELS.into(),
            key: self.vectors[lead].key,
            asked: Asked::Channels(parts),
            config: *config,
        })
    }

    fn take_notices(&mut self, k: usize) {
        for n in self.sensors[k].tracker.take_notices() {
            self.counters.notices += 1;
            let text = format!("{}: {n}", self.sensors[k].name);
            self.notices.add(n.kind().into(), text.clone());
            self.last_notice = Some(text);
        }
    }

    /// Keyphasor pulses at times `pulses` (the waveforms' clock), to every tracker.
    pub fn on_pulses(&mut self, pulses: &[Time]) {
        for &p in pulses {
            self.counters.pulses += 1;
            let p = self.rel(p);
            let mut refused = None;
            for s in &mut self.sensors {
                if let Err(e) = s.tracker.push_pulse(p) {
                    refused = Some(e);
                }
            }
            if let Some(e) = refused {
                self.counters.refused_pulses += 1;
                let text = format!("keyphasor pulse: {e}");
                self.refusals
                    .add(format!("keyphasor pulse: {}", e.kind()), text.clone());
                self.last_rejection = Some(text);
            }
        }
        for k in 0..self.sensors.len() {
            self.take_notices(k);
        }
    }

    /// A shaft speed `omega` [rad/s] at time `t` (the waveforms' clock), for trackers whose
    /// angle comes from the speed.
    pub fn on_speed(&mut self, t: Time, omega: f64) {
        if !self.by_speed {
            return;
        }
        let t = self.rel(t);
        let mut refused = None;
        for s in &mut self.sensors {
            if let Err(e) = s.tracker.push_speed(t, omega) {
                refused = Some(e);
            }
        }
        if let Some(e) = refused {
            self.refusals.add(
                format!("speed sample: {}", e.kind()),
                format!("speed sample: {e}"),
            );
        }
    }

    /// Acknowledges every channel's alarm; the indices of those whose state changed.
    pub fn acknowledge(&mut self) -> Vec<usize> {
        (0..self.monitors.len())
            .filter(|&i| self.monitors[i].acknowledge())
            .collect()
    }

    /// Channel `i`'s alarm message.
    pub fn alarm_msg(&self, i: usize, header: Header) -> AlarmState {
        self.monitors[i].alarm_msg(header)
    }

    /// The raw-signal input's `/diagnostics` status: WARN after a refusal or a notice.
    pub fn status(&self, fqn: &str, hardware_id: &str) -> DiagnosticStatus {
        let c = self.counters;
        let kv = |k: &str, v: String| KeyValue {
            key: k.into(),
            value: v,
        };
        let mut values = vec![
            kv("waveforms", c.waveforms.to_string()),
            kv("refused_waveforms", c.refused_waveforms.to_string()),
            kv("pulses", c.pulses.to_string()),
            kv("refused_pulses", c.refused_pulses.to_string()),
            kv("notices", c.notices.to_string()),
            kv("estimates", c.estimates.to_string()),
        ];
        for s in &self.sensors {
            let st = s.tracker.stats();
            values.push(kv(&format!("{}.blocks", s.name), st.blocks.to_string()));
            values.push(kv(
                &format!("{}.dropped_samples", s.name),
                st.dropped_samples.to_string(),
            ));
            values.push(kv(
                &format!("{}.buffered_samples", s.name),
                s.tracker.buffered_samples().to_string(),
            ));
        }
        for (kind, k) in self.refusals.0.iter().chain(&self.notices.0) {
            values.push(kv(&format!("count.{kind}"), k.count.to_string()));
        }
        if let Some(r) = &self.last_rejection {
            values.push(kv("last_rejection", r.clone()));
        }
        if let Some(n) = &self.last_notice {
            values.push(kv("last_notice", n.clone()));
        }
        if let Some(s) = self.pulse_scatter() {
            values.push(kv(
                "pulse_interval_scatter",
                format!("{:.3e}", s.relative_rms),
            ));
            values.push(kv("pulse_jitter_s", format!("{:.3e}", s.jitter_rms)));
        }
        let jitter = self.jitter_warning();
        if let Some(j) = &jitter {
            values.push(kv("jitter_warning", j.to_string()));
        }
        let warn = c.refused_waveforms + c.refused_pulses + c.notices > 0 || jitter.is_some();
        DiagnosticStatus {
            level: if warn {
                DiagnosticStatus::WARN
            } else {
                DiagnosticStatus::OK
            },
            name: format!("{fqn}: order tracking"),
            message: match (&self.last_rejection, &jitter, &self.last_notice) {
                (Some(r), _, _) => r.clone(),
                (None, Some(j), _) => j.to_string(),
                (None, None, Some(n)) => n.clone(),
                (None, None, None) => format!("{} blocks tracked", c.estimates),
            },
            hardware_id: hardware_id.into(),
            values,
        }
    }
}

/// The info of a tracked channel from its surrogate builder's facts; its blocks come from the
/// waveform and the angle `reference`.
pub fn channel_info(
    name: &str,
    order: f64,
    quantity: crate::sample::Quantity,
    node: usize,
    direction: SensorDirection,
    reference: crate::config::tracking::AngleReference,
) -> ChannelInfo {
    use crate::config::tracking::AngleReference;
    ChannelInfo {
        inputs: [
            match reference {
                AngleReference::Keyphasor => "keyphasor",
                AngleReference::Speed => "shaft_speed",
            },
            "vibration/waveform",
        ],
        name: name.into(),
        order,
        quantity,
        node: node as u32,
        direction: match direction {
            SensorDirection::X => Direction::X,
            SensorDirection::Y => Direction::Y,
        },
    }
}
