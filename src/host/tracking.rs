//! The tracked channels over DDS (docs/design.md §Order tracking): per channel a surrogate with its
//! own rebuild worker, and the topics `~/<channel>/tracked` (the measured vector),
//! `~/<channel>/prediction` (its band at the block's speed), `~/<channel>/alarm` and
//! `~/<channel>/alert` (the channel's early warning, as `~/alert` is the measured channel's) and
//! `~/<channel>/vector_alert` (the vector test of amplitude and phase, with a keyphasor; both
//! latched: at start, at each change and when the detector's decision changes). The logic is
//! [`Tracking`]; this only moves its messages out.
//!
//! A calibration of the `measured` channel carries over: the channels rebuild their bands on the
//! posterior's equivalent boxes (median and 90 % width, as published on `uncertain/*`) — the
//! excitation level too for the channels driven by the configured load, not for the mesh order,
//! whose load the calibration did not see — and say which calibration they serve, which arms
//! their alarms. Starting over or clearing the calibration returns them to the prior band.

use crate::node::diagnosis::DiagnosisRequest;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use ros2_client::{Node, Publisher};

use crate::config::node::NodeSettings;
use crate::config::tracking::ChannelExcitation;
use crate::config::TrackingConfig;
use crate::detection::VectorEvent;
use crate::host::dds::{dds, latched_qos, reliable_qos, topic_name, types, NodeError};
use crate::msgs::{
    AlarmState, Alert, DiagnosticStatus, Header, OrderTrack, Prediction, Time, VectorAlert,
    Waveform,
};
use crate::node::band::{
    Band, BandModel, BandModelBuilder, ParamSetting, UncertainParameter, UncertainParams,
};
use crate::node::early_warning::Warning;
use crate::node::monitor::ChannelInfo;
use crate::node::tracked::Tracking;
use crate::node::vector_alert::vector_alert_msg;
use crate::node::worker::Rebuilder;
use crate::ros_args::NameResolver;

/// A band stamped with the calibration whose boxes it was built on (0: the prior).
struct Tagged {
    inner: Arc<dyn BandModel>,
    calibration_id: u64,
}

impl BandModel for Tagged {
    fn id(&self) -> u64 {
        self.inner.id()
    }
    fn predict(&self, speed: f64) -> Band {
        self.inner.predict(speed)
    }
    fn calibration_id(&self) -> u64 {
        self.calibration_id
    }
    fn measurement_error(&self) -> Option<crate::node::band::MeasurementError> {
        self.inner.measurement_error()
    }
    fn operating_point(&self) -> [f64; 3] {
        self.inner.operating_point()
    }
    fn vector_shape(&self) -> Option<&crate::detection::VectorShape> {
        self.inner.vector_shape()
    }
}

/// A channel's builder that stamps its bands with the calibration in force when it builds.
struct TaggedBuilder {
    inner: Arc<dyn BandModelBuilder>,
    calibration: Arc<AtomicU64>,
}

impl BandModelBuilder for TaggedBuilder {
    fn build(&self, params: &UncertainParams, id: u64) -> Result<Arc<dyn BandModel>, String> {
        let calibration_id = self.calibration.load(Ordering::SeqCst);
        let inner = self.inner.build(params, id)?;
        Ok(Arc::new(Tagged {
            inner,
            calibration_id,
        }))
    }
}

/// One channel's surrogate worker and publishers.
struct ChannelIo {
    rebuilder: Rebuilder,
    /// The calibration its next build serves (0: the prior band).
    calibration: Arc<AtomicU64>,
    /// Driven by the configured load (`configured`): takes the calibrated excitation level too.
    configured_load: bool,
    tracked: Publisher<OrderTrack>,
    prediction: Publisher<Prediction>,
    alarm: Publisher<AlarmState>,
    alert: Publisher<Alert>,
    /// The early warning's decision last published (`None` before the first).
    alert_decision: Option<u8>,
    vector_alert: Publisher<VectorAlert>,
    /// The vector test's decision last published (`None` before the first).
    vector_decision: Option<u8>,
    /// The channel's own builder, which its diagnoses run on.
    diagnose_with: Arc<dyn BandModelBuilder>,
}

/// What the tracked channels' early warnings did on a waveform: (channel, warning) to log, and
/// the diagnoses due with the builder each runs on.
#[derive(Default)]
pub struct TrackedWarnings {
    pub warnings: Vec<(String, Warning)>,
    /// What the vector tests raised and cleared, by channel name.
    pub vector: Vec<(String, VectorEvent)>,
    pub diagnoses: Vec<(Vec<Arc<dyn BandModelBuilder>>, DiagnosisRequest)>,
}

/// The tracked channels of a running node.
pub struct TrackingIo {
    tracking: Tracking,
    channels: Vec<ChannelIo>,
    requested: UncertainParams,
}

impl TrackingIo {
    /// Builds every channel's surrogate for `settings`' parameters (before the node appears on the
    /// network) and creates its topics; `None` without channels.
    pub fn create(
        pool: &Arc<crate::node::pool::WorkerPool>,
        node: &mut Node,
        names: &NameResolver,
        cfg: &TrackingConfig,
        builders: Vec<(ChannelInfo, Arc<dyn BandModelBuilder>)>,
        settings: &NodeSettings,
        now: f64,
    ) -> Result<Option<Self>, NodeError> {
        if builders.is_empty() {
            return Ok(None);
        }
        let params = settings.uncertain_params();
        let mut infos = Vec::new();
        let mut channels = Vec::new();
        for ((info, b), c) in builders.into_iter().zip(&cfg.channels) {
            let calibration = Arc::new(AtomicU64::new(0));
            let diagnose_with = b.clone();
            let b = Arc::new(TaggedBuilder {
                inner: b,
                calibration: calibration.clone(),
            });
            let rebuilder = Rebuilder::start_in(pool, b, params, None).map_err(|e| {
                NodeError::Surrogate(format!("tracked channel `{}`: {e}", info.name))
            })?;
            fn publisher<M: serde::Serialize>(
                node: &mut Node,
                full: &str,
                ty: &str,
                qos: ros2_client::QosProfile,
            ) -> Result<Publisher<M>, NodeError> {
                let t = node
                    .create_topic(&topic_name(full)?, types::ours(ty), &qos)
                    .map_err(dds("topic"))?;
                node.create_publisher(&t, Some(qos)).map_err(dds("pub"))
            }
            let full = |leaf: &str| names.resolve(&format!("~/{}/{leaf}", info.name));
            let tracked = publisher(node, &full("tracked"), "OrderTrack", reliable_qos(100))?;
            let prediction = publisher(node, &full("prediction"), "Prediction", reliable_qos(100))?;
            let alarm = publisher(node, &full("alarm"), "AlarmState", latched_qos())?;
            let alert = publisher(node, &full("alert"), "Alert", latched_qos())?;
            let vector_alert =
                publisher(node, &full("vector_alert"), "VectorAlert", latched_qos())?;
            channels.push(ChannelIo {
                rebuilder,
                calibration,
                configured_load: c.excitation == ChannelExcitation::Configured,
                tracked,
                prediction,
                alarm,
                alert,
                alert_decision: None,
                vector_alert,
                vector_decision: None,
                diagnose_with,
            });
            infos.push(info);
        }
        let tracking = Tracking::new(cfg, infos, settings, now)
            .map_err(|e| NodeError::Surrogate(format!("tracking: {e}")))?;
        Ok(Some(TrackingIo {
            tracking,
            channels,
            requested: params,
        }))
    }

    fn models(&self) -> Vec<Arc<dyn BandModel>> {
        self.channels
            .iter()
            .map(|c| c.rebuilder.slot().snapshot())
            .collect()
    }

    /// A waveform at node time `now` [s]: publishes every block it completed (a refusal is
    /// counted and reported in the diagnostics); returns what the channels' early warnings raised
    /// and cleared, by channel name, for the log.
    pub async fn on_waveform(&mut self, now: f64, w: &Waveform) -> TrackedWarnings {
        let models = self.models();
        let Ok(outs) = self.tracking.on_waveform(now, w, &models) else {
            return TrackedWarnings::default();
        };
        let mut out = TrackedWarnings::default();
        for o in outs {
            let name = &self.tracking.monitors()[o.channel].channel().name;
            out.warnings
                .extend(o.warnings.iter().map(|w| (name.clone(), *w)));
            out.vector
                .extend(o.vector.iter().map(|e| (name.clone(), *e)));
            for r in o.diagnoses {
                let builders = r
                    .runs_on(o.channel)
                    .into_iter()
                    .map(|i| self.channels[i].diagnose_with.clone())
                    .collect();
                out.diagnoses.push((builders, r));
            }
            let c = &mut self.channels[o.channel];
            let _ = c.tracked.async_publish(o.track).await;
            let _ = c.prediction.async_publish(o.prediction).await;
            if o.alarm_changed {
                let msg = self.tracking.alarm_msg(o.channel, header());
                let _ = c.alarm.async_publish(msg).await;
            }
            if !o.warnings.is_empty() {
                self.publish_alert(o.channel, now).await;
            }
            if !o.vector.is_empty() {
                self.publish_vector(o.channel, now).await;
            }
        }
        for i in 0..self.channels.len() {
            self.publish_alert_if_decided(i, now).await;
            self.publish_vector_if_decided(i, now).await;
        }
        out
    }

    /// The vector test of channel `i` at node time `now` [s].
    fn vector_msg(&self, i: usize, now: f64) -> Option<VectorAlert> {
        let h = header();
        let stamp = h.stamp.as_nanos();
        let m = &self.tracking.monitors()[i];
        let model = self.channels[i].rebuilder.slot().snapshot();
        Some(vector_alert_msg(
            self.tracking.vector(i)?,
            &*model,
            (&m.channel().name, m.channel().order),
            h,
            |t| Time::from_nanos(stamp - ((now - t) * 1e9).round() as i64),
        ))
    }

    async fn publish_vector(&mut self, i: usize, now: f64) {
        if let Some(msg) = self.vector_msg(i, now) {
            self.channels[i].vector_decision = Some(msg.decision);
            let _ = self.channels[i].vector_alert.async_publish(msg).await;
        }
    }

    /// Publishes channel `i`'s vector test when its decision changed (learning → evaluated, …).
    async fn publish_vector_if_decided(&mut self, i: usize, now: f64) {
        let decision = self.vector_msg(i, now).map(|m| m.decision);
        if decision.is_some() && self.channels[i].vector_decision != decision {
            self.publish_vector(i, now).await;
        }
    }

    /// The early warning of channel `i` at node time `now` [s], its monitor times turned into
    /// ROS times against the system clock.
    fn alert_msg(&self, i: usize, now: f64) -> Alert {
        let h = header();
        let stamp = h.stamp.as_nanos();
        self.tracking.monitors()[i].alert_msg(h, |t| {
            Time::from_nanos(stamp - ((now - t) * 1e9).round() as i64)
        })
    }

    async fn publish_alert(&mut self, i: usize, now: f64) {
        let msg = self.alert_msg(i, now);
        self.channels[i].alert_decision = Some(msg.decision);
        let _ = self.channels[i].alert.async_publish(msg).await;
    }

    /// Publishes channel `i`'s alert when its decision changed (learning → evaluated, …).
    async fn publish_alert_if_decided(&mut self, i: usize, now: f64) {
        let decision = self.alert_msg(i, now).decision;
        if self.channels[i].alert_decision != Some(decision) {
            self.publish_alert(i, now).await;
        }
    }

    /// Keyphasor pulses.
    pub fn on_pulses(&mut self, pulses: &[crate::msgs::Time]) {
        self.tracking.on_pulses(pulses);
    }

    /// A shaft speed [rad/s] at time `t` (for the speed-referenced tracker).
    pub fn on_speed(&mut self, t: crate::msgs::Time, omega: f64) {
        self.tracking.on_speed(t, omega);
    }

    /// Acknowledges every channel's alarm and publishes those that changed.
    pub async fn acknowledge(&mut self) {
        for i in self.tracking.acknowledge() {
            let msg = self.tracking.alarm_msg(i, header());
            let _ = self.channels[i].alarm.async_publish(msg).await;
        }
    }

    /// Every channel's first alarm state and early warning at node time `now` [s] (then one at
    /// each change: the topics are latched).
    pub async fn publish_initial(&mut self, now: f64) {
        for i in 0..self.channels.len() {
            let msg = self.tracking.alarm_msg(i, header());
            let _ = self.channels[i].alarm.async_publish(msg).await;
            self.publish_alert(i, now).await;
            self.publish_vector(i, now).await;
        }
    }

    /// New prior parameters: every channel's prior band is rebuilt (coalesced, old one kept on
    /// failure). While a calibration serves, the prior is only recorded.
    pub fn request(&mut self, params: UncertainParams) {
        if params != self.requested {
            self.requested = params;
            for c in &self.channels {
                if c.calibration.load(Ordering::SeqCst) == 0 {
                    c.rebuilder.request(params);
                }
            }
        }
    }

    /// The calibration `calibration_id` is in force, with the equivalent boxes `posterior`
    /// (parameter, scale, deviation): every channel rebuilds on them.
    pub fn calibrated(
        &mut self,
        posterior: &[(UncertainParameter, f64, f64)],
        calibration_id: u64,
    ) {
        for c in &self.channels {
            let mut p = self.requested;
            for &(k, scale, deviation) in posterior {
                if k != UncertainParameter::Excitation || c.configured_load {
                    *p.get_mut(k) = ParamSetting { scale, deviation };
                }
            }
            c.calibration.store(calibration_id, Ordering::SeqCst);
            c.rebuilder.request(p);
        }
    }

    /// No calibration in force any more: every channel returns to its prior band.
    pub fn uncalibrated(&mut self) {
        for c in &self.channels {
            if c.calibration.swap(0, Ordering::SeqCst) != 0 {
                c.rebuilder.request(self.requested);
            }
        }
    }

    /// The `/diagnostics` statuses: the raw-signal input, then one per channel (its alarm and
    /// surrogate).
    pub fn statuses(&self, now: f64, fqn: &str) -> Vec<DiagnosticStatus> {
        let hw = self
            .tracking
            .monitors()
            .first()
            .map(|m| m.settings().hardware_id.clone())
            .unwrap_or_default();
        let mut out = vec![self.tracking.status(fqn, &hw)];
        for (m, c) in self.tracking.monitors().iter().zip(&self.channels) {
            let model = c.rebuilder.slot().snapshot();
            let d = m.diagnostics(
                now,
                &format!("{fqn}/{}", m.channel().name),
                &c.rebuilder.status(),
                model.id(),
                header(),
            );
            out.extend(d.status);
        }
        out
    }
}

fn header() -> Header {
    Header {
        stamp: crate::host::dds::stamp_now(),
        frame_id: String::new(),
    }
}
