//! The demo's raw signals: publishes the plant's waveforms and keyphasor in step with the plant's
//! clock, and watches each tracked channel's `~/<channel>/tracked` and `~/<channel>/alarm`.

use super::out::say;
use anyhow::anyhow;
use ros2_client::{Name, Node, Publisher, QosProfile, Subscription};

use crate::config::TrackingConfig;
use crate::host::types;
use crate::msgs::{AlarmState, Header, Keyphasor, OrderTrack, Time, Waveform};
use crate::ros_args::NameResolver;
use crate::telemetry::waveform_bag::{RawMessage, RawRecording};

/// One tracked channel as the viewer sees it.
struct Watched {
    name: String,
    tracked: Subscription<OrderTrack>,
    alarm: Subscription<AlarmState>,
    blocks: usize,
    asserted: bool,
    /// Plant times [s] at which its alarm output rose.
    raised: Vec<f64>,
    /// The last block's amplitude and the prediction's threshold are not on OrderTrack; the
    /// alarm state carries the last band and threshold.
    last: Option<AlarmState>,
}

/// The raw-signal publisher and viewer.
pub struct RawFeed<'a> {
    rec: &'a RawRecording,
    next: usize,
    wave: Publisher<Waveform>,
    key: Publisher<Keyphasor>,
    channels: Vec<Watched>,
    /// Plant time of the last publication [s].
    now: f64,
}

fn dds<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("DDS: {e:?}")
}

impl<'a> RawFeed<'a> {
    /// Publishers of `vibration/waveform` and `keyphasor`, subscriptions of every channel of
    /// `tracking`.
    pub fn new(
        peer: &mut Node,
        names: &NameResolver,
        tracking: &TrackingConfig,
        rec: &'a RawRecording,
        reliable: &QosProfile,
        latched: &QosProfile,
    ) -> anyhow::Result<Self> {
        let topic = |name: &str, ty: &str, qos: &QosProfile| {
            let n = Name::parse(&names.resolve(name)).map_err(|e| anyhow!("{name}: {e:?}"))?;
            peer.create_topic(&n, types::ours(ty), qos)
                .map_err(|e| anyhow!("topic {name}: {e:?}"))
        };
        let tw = topic("vibration/waveform", "Waveform", reliable)?;
        let tk = topic("keyphasor", "Keyphasor", reliable)?;
        let mut topics = Vec::new();
        for c in &tracking.channels {
            topics.push((
                c.name.clone(),
                topic(&format!("~/{}/tracked", c.name), "OrderTrack", reliable)?,
                topic(&format!("~/{}/alarm", c.name), "AlarmState", latched)?,
            ));
        }
        let wave = peer
            .create_publisher(&tw, Some(reliable.clone()))
            .map_err(dds)?;
        let key = peer
            .create_publisher(&tk, Some(reliable.clone()))
            .map_err(dds)?;
        let mut channels = Vec::new();
        for (name, tt, ta) in topics {
            channels.push(Watched {
                name,
                tracked: peer
                    .create_subscription(&tt, Some(reliable.clone()))
                    .map_err(dds)?,
                alarm: peer
                    .create_subscription(&ta, Some(latched.clone()))
                    .map_err(dds)?,
                blocks: 0,
                asserted: false,
                raised: Vec::new(),
                last: None,
            });
        }
        Ok(RawFeed {
            rec,
            next: 0,
            wave,
            key,
            channels,
            now: 0.0,
        })
    }

    /// Publishes every message of the recording up to plant time `t` [s], stamped from Unix time
    /// `unix_start` [s], and takes what the node sent back.
    pub fn publish_until(&mut self, t: f64, unix_start: f64) {
        self.now = t;
        let unix_ns = (unix_start * 1e9).round() as i64;
        while let Some((tm, m)) = self.rec.messages.get(self.next) {
            if crate::msgs::nanos_to_secs(*tm as i64) > t {
                break;
            }
            self.next += 1;
            match m {
                RawMessage::Waveform(w) => {
                    let mut w = w.clone();
                    w.header.stamp = Time::from_nanos(unix_ns + w.header.stamp.as_nanos());
                    let _ = self.wave.publish(w);
                }
                RawMessage::Pulses(p) => {
                    let _ = self.key.publish(Keyphasor {
                        header: Header::default(),
                        pulses: p
                            .iter()
                            .map(|s| Time::from_nanos(unix_ns + s.as_nanos()))
                            .collect(),
                    });
                }
                RawMessage::Speed(_) => {} // the demo publishes the speed itself
            }
        }
        self.absorb();
    }

    /// Takes the tracked blocks and alarm states that arrived.
    pub fn absorb(&mut self) {
        for c in &mut self.channels {
            while let Ok(Some(_)) = c.tracked.take() {
                c.blocks += 1;
            }
            while let Ok(Some((a, _))) = c.alarm.take() {
                if a.asserted && !c.asserted {
                    c.raised.push(self.now);
                }
                c.asserted = a.asserted;
                c.last = Some(a);
            }
        }
    }

    /// One line per channel: blocks tracked, calibration, alarms and the first after the fault.
    pub fn summary(&self, fault: Option<f64>) {
        for c in &self.channels {
            let cal = c.last.as_ref().map_or(0, |a| a.calibration_id);
            let after = fault.and_then(|f| c.raised.iter().find(|&&t| t >= f).map(|t| t - f));
            let before = fault.map_or(c.raised.len(), |f| {
                c.raised.iter().filter(|&&t| t < f).count()
            });
            say!(
                "channel {} (order {}): {} blocks tracked, band of calibration {cal}; alarms raised {} ({before} before the fault){}",
                c.name,
                c.last.as_ref().map_or(f64::NAN, |a| a.order),
                c.blocks,
                c.raised.len(),
                match after {
                    Some(d) => format!("; fault detected {d:.2} s after onset"),
                    None if fault.is_some() => "; fault not seen at this order".into(),
                    None => String::new(),
                }
            );
        }
    }
}
