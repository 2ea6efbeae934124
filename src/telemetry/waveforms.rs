//! The simulated plant's raw signals and their replay through the tracked channels
//! (docs/design.md §Order tracking).
//!
//! [`WaveformPlant`] makes what the plant's sensors would deliver: each sensor's waveform is the sum
//! of its channels' orders, each at the rotor model's amplitude for the plant's true parameters (and
//! fault) times the sensor's ωᵏ, plus broadband noise, with the keyphasor pulses and the speed; all
//! cut into 100 ms messages. [`replay`] runs the node's [`Tracking`] over such a recording.

use std::sync::Arc;

use rand::rngs::StdRng;
use rand::SeedableRng;

use super::plant::{interpolate, AmplitudeTable, SpeedProfile};
use super::waveform_bag::{RawMessage, RawRecording};
use crate::config::node::NodeSettings;
use crate::config::TrackingConfig;
use crate::detection::VectorTest;
use crate::msgs::{nanos_to_secs, Header, Time, Waveform};
use crate::node::band::BandModel;
use crate::node::monitor::ChannelInfo;
use crate::node::tracked::{JitterWarning, Tally, TrackedOutput, Tracking, TrackingCounters};
use crate::signal::{synth, Amplitude, Component, PulseScatter, Synth};

/// One order of one sensor, as the plant really has it.
pub struct PlantComponent {
    /// Order of the pinion speed [-].
    pub order: f64,
    /// Its displacement amplitude against speed, healthy [m].
    pub healthy: AmplitudeTable,
    /// And with the fault [m].
    pub faulty: AmplitudeTable,
    /// Phase at θ = 0 added to the response's own phase (the load's angle against the
    /// keyphasor mark) [rad].
    pub phase: f64,
    /// At the fault the load's vector turns by this angle, its magnitude unchanged (an
    /// unbalance that moved) [rad].
    pub turn: f64,
}

/// One sensor of the plant.
pub struct PlantSensor {
    pub info: ChannelInfo,
    /// Its name (`Waveform.sensor`).
    pub name: String,
    pub components: Vec<PlantComponent>,
    /// Its gain from the fault on (1: sound) [-].
    pub gain: f64,
}

/// Settings of a raw-signal run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaveformRun {
    pub profile: SpeedProfile,
    /// Sample rate of every sensor [Hz].
    pub sample_rate: f64,
    /// Broadband noise: signal-to-noise ratio of each sensor over the run [dB].
    pub snr_db: f64,
    /// When the fault sets in; `None` for a healthy run [s].
    pub fault_time: Option<f64>,
    /// Unix time of the first sample [s].
    pub start: f64,
    /// Rate of the speed samples [Hz].
    pub speed_rate: f64,
}

/// Length of one waveform message [s].
pub const MESSAGE_LENGTH: f64 = 0.1;

/// The speed profile's knots: up and down `cycles` times.
fn knots(p: &SpeedProfile) -> Vec<(f64, f64)> {
    let n = 2 * p.cycles.max(1) as usize;
    (0..=n)
        .map(|k| {
            let t = p.duration * k as f64 / n as f64;
            (t, if k % 2 == 0 { p.low } else { p.high })
        })
        .collect()
}

fn record_of(
    run: &WaveformRun,
    sensor: &PlantSensor,
    faulty: bool,
    seed: u64,
) -> Result<synth::Record, crate::signal::SignalError> {
    let q = sensor.info.quantity;
    let components = sensor
        .components
        .iter()
        .map(|c| {
            let table = if faulty { &c.faulty } else { &c.healthy };
            let (speeds, amps, order) = (table.speeds.clone(), table.amplitudes.clone(), c.order);
            let phases = table.phases.clone();
            Component {
                order,
                amplitude: Amplitude::VectorOfSpeed(Box::new(move |w| {
                    (
                        interpolate(&speeds, &amps, w) * q.factor(order * w),
                        interpolate(&speeds, &phases, w),
                    )
                })),
                phase: c.phase + if faulty { c.turn } else { 0.0 },
            }
        })
        .collect();
    Synth {
        profile: synth::SpeedProfile::Table(knots(&run.profile)),
        start_angle: 0.0,
        components,
        sample_rate: run.sample_rate,
        duration: run.profile.duration,
        snr_db: Some(run.snr_db),
        speed_rate: run.speed_rate,
    }
    .generate(&mut StdRng::seed_from_u64(seed))
}

/// The recording of a run: every sensor's waveform in 100 ms messages, the keyphasor pulses of
/// each 100 ms, and the speed samples, in time order. Healthy and faulty signals share their noise
/// and angle; the faulty one takes over at the fault.
pub fn simulate(
    run: &WaveformRun,
    sensors: &[PlantSensor],
    seed: u64,
) -> Result<RawRecording, crate::signal::SignalError> {
    let mut records = Vec::new();
    for (k, s) in sensors.iter().enumerate() {
        let healthy = record_of(run, s, false, seed + k as u64)?;
        let samples = match run.fault_time {
            Some(tf) => {
                let faulty = record_of(run, s, true, seed + k as u64)?;
                let cut = ((tf * run.sample_rate).ceil() as usize).min(healthy.samples.len());
                let mut v = healthy.samples[..cut].to_vec();
                v.extend(faulty.samples[cut..].iter().map(|x| x * s.gain));
                v
            }
            None => healthy.samples.clone(),
        };
        records.push((healthy.pulses.clone(), healthy.speeds.clone(), samples));
    }
    let mut messages: Vec<(u64, RawMessage)> = Vec::new();
    // Integer nanoseconds since the epoch from here on.
    let start = (run.start * 1e9).round() as i64;
    let at = |t: f64| start + (t * 1e9).round() as i64;
    let log = |t: f64| at(t).max(0) as u64;
    let per = (MESSAGE_LENGTH * run.sample_rate).round() as usize;
    let steps = (run.profile.duration / MESSAGE_LENGTH).floor() as usize;
    let (pulses, speeds) = records
        .first()
        .map(|(p, s, _)| (p.clone(), s.clone()))
        .unwrap_or_default();
    for step in 0..steps {
        let (a, b) = (
            step as f64 * MESSAGE_LENGTH,
            (step + 1) as f64 * MESSAGE_LENGTH,
        );
        let p: Vec<Time> = pulses
            .iter()
            .filter(|&&t| t >= a && t < b)
            .map(|&t| Time::from_nanos(at(t)))
            .collect();
        messages.push((log(b), RawMessage::Pulses(p)));
        for &(t, w) in speeds.iter().filter(|&&(t, _)| t >= a && t < b) {
            messages.push((log(t), RawMessage::Speed(w)));
        }
        for (s, (_, _, samples)) in sensors.iter().zip(&records) {
            let n0 = step * per;
            let n1 = ((step + 1) * per).min(samples.len());
            if n0 >= n1 {
                continue;
            }
            messages.push((
                log(b),
                RawMessage::Waveform(Waveform {
                    header: Header {
                        stamp: Time::from_nanos(at(n0 as f64 / run.sample_rate)),
                        frame_id: String::new(),
                    },
                    sensor: s.name.clone(),
                    node: s.info.node,
                    direction: match s.info.direction {
                        crate::config::node::Direction::X => Waveform::DIRECTION_X,
                        crate::config::node::Direction::Y => Waveform::DIRECTION_Y,
                    },
                    quantity: s.info.quantity.code(),
                    sample_rate: run.sample_rate,
                    samples: samples[n0..n1].to_vec(),
                }),
            ));
        }
    }
    messages.sort_by_key(|m| m.0);
    Ok(RawRecording {
        messages,
        ..Default::default()
    })
}

/// One tracked block of a replay, its times in seconds since the recording's start (its first
/// log time), subtracted in integer nanoseconds.
#[derive(Debug, Clone)]
pub struct ReplayedBlock {
    /// The block's first instant (a keyphasor pulse), in the waveform's clock [s].
    pub start: f64,
    /// Its angular centre, where the window peaks: the time the estimate describes
    /// (`OrderTrack.header.stamp`) [s].
    pub centre: f64,
    /// Its last instant [s].
    pub end: f64,
    /// The log time of the waveform message after which it came out [s].
    pub available: f64,
    pub output: TrackedOutput,
}

/// A replay of a raw-signal recording through the tracked channels.
#[derive(Debug, Clone)]
pub struct WaveformReplay {
    /// Every block of every channel, in the order they came out.
    pub outputs: Vec<ReplayedBlock>,
    /// Per channel, when its alarm output rose (log time since the start) [s].
    pub raised: Vec<Vec<f64>>,
    pub counters: TrackingCounters,
    /// Waveforms, keyphasor pulses and speed samples refused, by kind.
    pub refusals: Tally,
    /// Notices (gaps, restarts, dropped samples), by kind.
    pub notices: Tally,
    /// The scatter of the keyphasor pulse intervals at the end.
    pub scatter: Option<PulseScatter>,
    /// Set when that scatter biases the highest tracked order by more than 1 %.
    pub jitter: Option<JitterWarning>,
    /// Each channel's vector test at the end (its baseline, if learned).
    pub vectors: Vec<Option<VectorTest>>,
}

impl WaveformReplay {
    /// True when waveforms came and every one was refused.
    pub fn all_waveforms_refused(&self) -> bool {
        let c = self.counters;
        c.waveforms > 0 && c.refused_waveforms == c.waveforms
    }

    /// `detections.csv` of a raw replay: one row per change raised on a tracked channel, by the
    /// band's scalar test (`cusum`; `size` relative) or the vector test (`vector`; direction
    /// `up`/`down` of the amplitude, `size` relative, or `lead`/`lag` of the phase, `size` in
    /// rad); times are log times since the start [s].
    pub fn detections_csv(&self) -> String {
        use crate::node::early_warning::Warning;
        use std::fmt::Write as _;
        let mut s =
            String::from("time_s,channel,detector,direction,onset_s,size,shift_sigma,component\n");
        for b in &self.outputs {
            let o = &b.output;
            for w in &o.warnings {
                if let Warning::Raised(c) = w {
                    let _ = writeln!(
                        s,
                        "{},{},cusum,{},{},{:.5},{:.3},amplitude",
                        c.raised_at,
                        o.track.channel,
                        c.direction.name(),
                        c.onset,
                        c.relative,
                        c.shift
                    );
                }
            }
            for v in &o.vector {
                if let crate::detection::VectorEvent::Raised(c) = v {
                    let _ = writeln!(
                        s,
                        "{},{},vector,{},{},{:.5},{:.3},{}",
                        c.raised_at,
                        o.track.channel,
                        c.component.direction_name(c.direction),
                        c.onset,
                        c.size,
                        c.shift,
                        c.component.name()
                    );
                }
            }
        }
        s
    }
}

/// Runs the tracked channels of `cfg` (`infos[i]`, `models[i]`) over `rec`, with the node's
/// `settings` (alarm, staleness); the node's clock is the recording's log time since its start.
pub fn replay(
    rec: &RawRecording,
    cfg: &TrackingConfig,
    infos: Vec<ChannelInfo>,
    models: &[Arc<dyn BandModel>],
    settings: &NodeSettings,
) -> Result<WaveformReplay, crate::signal::SignalError> {
    let ns = |t: u64| i64::try_from(t).unwrap_or(i64::MAX);
    let t0 = rec.messages.first().map_or(0, |(t, _)| ns(*t));
    let since = |t: i64| nanos_to_secs(t - t0);
    let n = infos.len();
    let mut tracking = Tracking::new(cfg, infos, settings, 0.0)?;
    let mut out = WaveformReplay {
        outputs: Vec::new(),
        raised: vec![Vec::new(); n],
        counters: TrackingCounters::default(),
        refusals: Tally::default(),
        notices: Tally::default(),
        scatter: None,
        jitter: None,
        vectors: Vec::new(),
    };
    let mut asserted = vec![false; n];
    for (t, m) in &rec.messages {
        let now = since(ns(*t));
        match m {
            RawMessage::Pulses(p) => tracking.on_pulses(p),
            RawMessage::Speed(w) => tracking.on_speed(Time::from_nanos(ns(*t)), *w),
            RawMessage::Waveform(w) => {
                // A refusal is counted and tallied by the tracking.
                if let Ok(outs) = tracking.on_waveform(now, w, models) {
                    out.outputs.extend(outs.into_iter().map(|o| ReplayedBlock {
                        start: since(o.block.start),
                        centre: since(o.block.centre),
                        end: since(o.block.end),
                        available: now,
                        output: o,
                    }));
                }
            }
        }
        for (i, m) in tracking.monitors().iter().enumerate() {
            let a = m.verdict().asserted;
            if a && !asserted[i] {
                out.raised[i].push(now);
            }
            asserted[i] = a;
        }
    }
    out.counters = tracking.counters();
    out.refusals = tracking.refusals().clone();
    out.notices = tracking.notices().clone();
    out.scatter = tracking.pulse_scatter();
    out.jitter = tracking.jitter_warning();
    out.vectors = (0..n).map(|i| tracking.vector(i).cloned()).collect();
    Ok(out)
}
