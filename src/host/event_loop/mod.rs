//! The node's event loop over DDS: every input (samples, parameter updates, service calls, the
//! rebuild worker's results, `/clock`) arrives as one [`Event`] and is handled here in order, so
//! the [`Monitor`], the [`Commissioner`] and the publications never race. Set up by
//! [`crate::host::plain::run`].

mod alert;
mod calibration;

use std::future::Future;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ros2_client::ParameterValue;
use tokio::sync::mpsc;

use crate::alarm::{Decision, Verdict};
use crate::config::node::Effect;
use crate::host::calibration_file::{read_store, Echoes};
use crate::host::dds::stamp_now;
use crate::host::event::{Event, Publishers};
use crate::host::lifecycle::LifecycleRequest;
use crate::host::logger::NodeLog;
use crate::host::setup::{ClockInput, Core, TaskSet, Wiring};
use crate::host::start::Start;
use crate::host::tracking::TrackingIo;
use crate::host::trigger::CommandRequest;
use crate::msgs::{Header, KeyValue, Time, UncertainParameter as UncertainParameterMsg};
use crate::node::band::{SurrogateSlot, UncertainParams};
use crate::node::clock::{NodeClock, TimeSource};
use crate::node::commissioning::{Commissioner, Phase};
use crate::node::journal::{finite, Entry, EntryKind, Journal, Recovered};
use crate::node::monitor::Monitor;
use crate::node::worker::Rebuilder;
use crate::ros_args::{LogLevel, ParamValue};
use crate::security::Resolved;
use crate::surrogate::UncertainParameter;

/// Everything the event loop owns.
pub(crate) struct EventLoop {
    pub node: ros2_client::Node,
    pub fqn: String,
    pub hardware_id: String,
    pub monitor: Monitor,
    pub commissioner: Commissioner,
    pub rebuilder: Rebuilder,
    pub slot: Arc<SurrogateSlot>,
    pub tracking: Option<TrackingIo>,
    /// The parameters of the prior band last asked of the worker.
    pub requested: UncertainParams,
    pub calibration_error: Option<String>,
    pub echoes: Echoes,
    pub undecodable: u64,
    pub undecodable_topic: &'static str,
    pub clock: NodeClock,
    /// Origin of the steady clock.
    pub t0: Instant,
    pub log: NodeLog,
    pub pubs: Publishers,
    /// The source named in calibration records.
    pub source: String,
    /// The alarm journal, if `journal_file` is set.
    pub journal: Option<Journal>,
    /// Publishing and taking samples (a managed node between `activate` and `deactivate`; a
    /// plain node always).
    pub active: bool,
    /// A managed (lifecycle) node.
    pub managed: bool,
    /// Samples that arrived while inactive (ignored).
    pub ignored_inactive: u64,
    /// The ROS times of the early warning in force, fixed when it was first published:
    /// (its monitor time of raising [s], raised_at, onset).
    pub alert_stamps: Option<(f64, Time, Time)>,
    /// The diagnosis worker and the builder its diagnoses run on.
    pub diagnoser: crate::node::diagnosis::DiagnosisWorker,
    pub builder: Arc<dyn crate::node::band::BandModelBuilder>,
    /// The one-line summary of the latest diagnosis, for `/diagnostics`.
    pub last_diagnosis: Option<String>,
    /// The subscription forwarders and service servers of this configuration (held: dropping
    /// the loop ends them).
    _tasks: TaskSet,
    /// The `/clock` subscription, while `use_sim_time` is on.
    clock_input: Option<ClockInput>,
    /// Into this loop, for inputs made later.
    self_tx: mpsc::UnboundedSender<Event>,
    /// When the node started, for the readiness line.
    started: Instant,
    /// Parameters accepted but not applied (`qos_overrides.*`), logged at start.
    not_applied: Vec<String>,
    /// DDS Security as resolved at start-up (said in the readiness line).
    security: Resolved,
    /// What the journal held at start-up, until [`EventLoop::start`] acts on it.
    recovered: Option<Recovered>,
    tick: tokio::time::Interval,
    period: Duration,
}

/// Why [`EventLoop::serve`] returned.
pub(crate) enum Exit {
    /// The shutdown future resolved, or every input closed.
    Stop,
    /// A lifecycle service call, for the managed driver.
    Lifecycle(LifecycleRequest),
}

fn interval(period: Duration) -> tokio::time::Interval {
    let mut tick = tokio::time::interval(period);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    tick
}

/// What one event changed, to publish after it.
#[derive(Default)]
pub(crate) struct Changes {
    pub alarm: bool,
    pub calibration: bool,
}

fn unix_now() -> f64 {
    stamp_now().as_secs_f64()
}

impl EventLoop {
    /// The loop of a configured node: its surrogate side, its topics, and what it started with.
    pub fn assemble(
        node: ros2_client::Node,
        core: Core,
        wiring: Wiring,
        start: Start,
        managed: bool,
    ) -> Self {
        let Start {
            launch,
            started,
            t0,
            mut clock,
            journal,
            recovered,
            security,
            ..
        } = start;
        let settings = launch.settings;
        let fqn = launch.names.fqn();
        let now = clock.now(t0.elapsed().as_secs_f64());
        let rosout = launch.log.rosout.then(|| node.logging_handle());
        if launch.log.rosout {
            crate::host::dds_log::attach_rosout(node.logging_handle());
        }
        let period = Duration::from_secs_f64(settings.diagnostics_period);
        EventLoop {
            hardware_id: settings.hardware_id.clone(),
            requested: settings.uncertain_params(),
            log: NodeLog::new(launch.log.level, &fqn, rosout, launch.log.stderr),
            source: format!("node {fqn} commissioning"),
            monitor: Monitor::new(settings, now),
            node,
            fqn,
            commissioner: core.commissioner,
            rebuilder: core.rebuilder,
            slot: core.slot,
            calibration_error: core.calibration_error,
            diagnoser: core.diagnoser,
            builder: core.builder,
            last_diagnosis: None,
            tracking: wiring.tracking,
            pubs: wiring.pubs,
            _tasks: wiring.tasks,
            clock_input: wiring.clock,
            self_tx: wiring.events,
            echoes: Echoes::default(),
            undecodable: 0,
            undecodable_topic: "",
            clock,
            t0,
            journal,
            active: !managed,
            managed,
            ignored_inactive: 0,
            alert_stamps: None,
            started,
            recovered,
            not_applied: launch.not_applied,
            security,
            tick: interval(period),
            period,
        }
    }

    /// What comes back of the loop when a managed node is cleaned up: the node, its clock and
    /// its journal (the rest — surrogate, topics, services — is dropped).
    pub fn into_parts(self) -> (ros2_client::Node, NodeClock, Option<Journal>) {
        (self.node, self.clock, self.journal)
    }

    /// Acts on the journal read at start-up (a latch held again), publishes the first states
    /// and logs readiness.
    pub async fn start(&mut self) {
        if let Some(r) = self.recovered.take() {
            let file = self.monitor.settings().journal_file.clone();
            let channel = self.monitor.channel().name.clone();
            if self.monitor.settings().alarm.latching && r.latched(&channel) {
                let before = self.monitor.verdict();
                self.monitor.restore_latch();
                self.journal(EntryKind::Restored, before);
                self.warn(&format!(
                    "the alarm was latched when the node stopped (journal {file}): held until acknowledged"
                ));
            }
            if r.damaged > 0 {
                self.warn(&format!(
                    "journal {file}: {} damaged line(s) skipped (a write cut short by a crash), {} entries read",
                    r.damaged, r.entries
                ));
            }
        }
        if !self.not_applied.is_empty() {
            self.warn(&format!(
                "accepted but not applied (the node's QoS is fixed): {}",
                self.not_applied.join(", ")
            ));
        }
        if let Resolved::Unsecured { why } = &self.security {
            self.warn(&format!(
                "DDS Security asked for (ROS_SECURITY_ENABLE=true) but {why}: running WITHOUT security (ROS_SECURITY_STRATEGY=Permissive)"
            ));
        }
        self.publish_initial().await;
        self.info(&format!(
            "ready in {:.2} s: surrogate {} in force, time from {}{}{}",
            self.started.elapsed().as_secs_f64(),
            self.slot.snapshot().id(),
            match self.clock.source() {
                TimeSource::Simulated => "/clock (use_sim_time)",
                TimeSource::System => "the system clock",
            },
            match &self.security {
                Resolved::Secure(e) => format!("; DDS Security on, enclave {}", e.name),
                _ => String::new(),
            },
            if self.managed {
                "; inactive until activated"
            } else {
                ""
            }
        ));
    }

    /// Handles events and ticks until `shutdown` resolves, the inputs close, or (managed) a
    /// lifecycle call arrives on `lifecycle`.
    pub async fn serve(
        &mut self,
        rx: &mut mpsc::UnboundedReceiver<Event>,
        shutdown: &mut (impl Future<Output = ()> + Unpin),
        mut lifecycle: Option<&mut mpsc::UnboundedReceiver<LifecycleRequest>>,
    ) -> Exit {
        loop {
            tokio::select! {
                _ = &mut *shutdown => return Exit::Stop,
                _ = self.tick.tick() => self.tick().await,
                req = async {
                    match lifecycle.as_mut() {
                        Some(l) => l.recv().await,
                        None => std::future::pending().await,
                    }
                } => match req {
                    Some(r) => return Exit::Lifecycle(r),
                    None => return Exit::Stop,
                },
                ev = rx.recv() => {
                    let Some(ev) = ev else { return Exit::Stop };
                    self.handle(ev).await;
                    if self.diagnostics_period() != self.period {
                        self.period = self.diagnostics_period();
                        self.tick = interval(self.period);
                    }
                }
            }
        }
    }

    /// Steady seconds since start [s].
    fn steady(&self) -> f64 {
        self.t0.elapsed().as_secs_f64()
    }

    /// Monitor time now [s].
    pub fn now(&mut self) -> f64 {
        let s = self.steady();
        self.clock.now(s)
    }

    /// A header stamped with the node's ROS time.
    pub fn header(&self) -> Header {
        Header {
            stamp: self.stamp(),
            frame_id: String::new(),
        }
    }

    pub(crate) fn stamp(&self) -> Time {
        self.clock.stamp(stamp_now())
    }

    #[track_caller]
    pub fn info(&self, msg: &str) {
        self.log.log(LogLevel::Info, self.stamp(), msg);
    }

    #[track_caller]
    pub(crate) fn warn(&self, msg: &str) {
        self.log.log(LogLevel::Warn, self.stamp(), msg);
    }

    /// The first states: alarm and calibration, for late joiners.
    pub async fn publish_initial(&mut self) {
        let msg = self.monitor.alarm_msg(self.header());
        let _ = self.pubs.alarm.async_publish(msg).await;
        self.publish_alert().await;
        let now = self.now();
        if let Some(tr) = &mut self.tracking {
            tr.publish_initial(now).await;
        }
        self.publish_calibration().await;
    }

    async fn publish_calibration(&self) {
        let msg = self
            .commissioner
            .to_msg(self.header(), self.slot.snapshot().id());
        let _ = self.pubs.calibration.async_publish(msg).await;
    }

    /// The period of `/diagnostics` in force [s].
    pub fn diagnostics_period(&self) -> Duration {
        Duration::from_secs_f64(self.monitor.settings().diagnostics_period)
    }

    /// The periodic tick: `/diagnostics`, and the calibration's progress while it learns.
    pub async fn tick(&mut self) {
        let now = self.now();
        let model = self.slot.snapshot();
        let mut d = self.monitor.diagnostics(
            now,
            &self.fqn,
            &self.rebuilder.status(),
            model.id(),
            self.header(),
        );
        if let Some(s) = d.status.first_mut() {
            let kv = |key: &str, value: String| KeyValue {
                key: key.into(),
                value,
            };
            s.values
                .push(kv("undecodable", self.undecodable.to_string()));
            s.values
                .push(kv("last_undecodable_topic", self.undecodable_topic.into()));
            s.values.push(kv(
                "time_source",
                match self.clock.source() {
                    TimeSource::System => "system".into(),
                    TimeSource::Simulated => "/clock".into(),
                },
            ));
            s.values
                .push(kv("clock_jumps_back", self.clock.jumps_back().to_string()));
            if self.managed {
                s.values.push(kv(
                    "lifecycle",
                    if self.active { "active" } else { "inactive" }.into(),
                ));
                s.values
                    .push(kv("ignored_inactive", self.ignored_inactive.to_string()));
            }
            if let Some(j) = &self.journal {
                s.values.push(kv("journal", j.path().display().to_string()));
                s.values
                    .push(kv("journal_entries_written", j.appended().to_string()));
                s.values.push(kv(
                    "journal_error",
                    j.error().unwrap_or_default().to_string(),
                ));
                if j.error().is_some() {
                    s.level = s.level.max(crate::msgs::DiagnosticStatus::WARN);
                }
            }
        }
        d.status.push(calibration::calibration_status(
            &self.commissioner,
            &self.fqn,
            &self.hardware_id,
            self.calibration_error.as_deref(),
        ));
        if let Some(text) = &self.last_diagnosis {
            let early = d
                .status
                .iter_mut()
                .find(|s| s.name.ends_with("early warning"));
            if let Some(s) = early {
                s.values.push(KeyValue {
                    key: "diagnosis".into(),
                    value: text.clone(),
                });
            }
        }
        if let Some(tr) = &self.tracking {
            d.status.extend(tr.statuses(now, &self.fqn));
        }
        let _ = self.pubs.diagnostics.async_publish(d).await;
        self.publish_alert().await;
        // A silent speed input: no decision, published as a change (docs/design.md §Surrogate
        // and node), not a Pending or Clearing timer frozen at the last sample.
        let alarm_before = self.monitor.verdict();
        if self.active && self.monitor.on_tick(now) {
            self.publish_alarm_change(alarm_before).await;
        }
        if self.commissioner.phase() == Phase::Learning {
            self.publish_calibration().await;
        }
    }

    /// Handles one event and publishes what it changed.
    pub async fn handle(&mut self, ev: Event) {
        if !self.active
            && matches!(
                ev,
                Event::Speed(..) | Event::Measured(..) | Event::Waveform(_) | Event::Pulses(_)
            )
        {
            self.ignored_inactive += 1;
            return;
        }
        let alarm_before = self.monitor.verdict();
        let mut ch = Changes::default();
        match ev {
            Event::Speed(raw, stamped) => self.on_speed(raw, stamped, &mut ch).await,
            Event::Measured(m, stamp) => self.on_measured(m, stamp, &mut ch),
            Event::Waveform(w) => {
                let now = self.now();
                if let Some(tr) = &mut self.tracking {
                    let out = tr.on_waveform(now, &w).await;
                    for (channel, w) in &out.warnings {
                        self.log_warning(channel, w);
                    }
                    for (channel, e) in &out.vector {
                        self.log_vector(channel, e);
                    }
                    for (builders, r) in out.diagnoses {
                        self.diagnoser.submit(builders, r);
                    }
                }
            }
            Event::Pulses(p) => {
                if let Some(tr) = &mut self.tracking {
                    tr.on_pulses(&p);
                }
            }
            Event::Acknowledge => self.acknowledge(&mut ch).await,
            Event::Uncertain(k, u) => self.on_uncertain(k, u),
            Event::Param(name, v) => self.on_param(&name, &v, &mut ch),
            Event::Command(CommandRequest { command, reply }) => {
                let resp = self.on_command(command, &mut ch).await;
                let _ = reply.send(resp);
            }
            Event::Params(req) => {
                let settings = self.monitor.settings();
                for (name, v) in crate::host::params::answer(&self.node, settings, req) {
                    self.on_param(&name, &v, &mut ch);
                }
            }
            Event::Worker(ev) => self.on_worker(*ev, &mut ch).await,
            Event::Diagnosed(d) => self.publish_diagnosis(*d).await,
            Event::Clock(t) => {
                let s = self.steady();
                self.clock.on_clock(t.as_secs_f64(), s);
            }
            Event::IncompatibleQos(text) => self.warn(&text),
            Event::Undecodable(topic) => {
                self.undecodable += 1;
                self.undecodable_topic = topic;
                let (t, stamp) = (self.now(), self.stamp());
                self.log.throttled(
                    "undecodable",
                    t,
                    LogLevel::Warn,
                    stamp,
                    &format!("a sample on {topic} did not deserialize; dropped"),
                );
            }
        }
        let want = self.monitor.settings().uncertain_params();
        if want != self.requested && self.commissioner.serves_prior() {
            self.requested = want;
            self.rebuilder.request(want);
            self.info(
                "the prior changed: rebuilding the surrogate (the band in force serves meanwhile)",
            );
        }
        if let Some(tr) = &mut self.tracking {
            tr.request(want);
        }
        if ch.calibration {
            self.publish_calibration().await;
        }
        if ch.alarm {
            self.publish_alarm_change(alarm_before).await;
        }
        self.publish_warnings().await;
        for r in self.monitor.take_diagnosis_requests() {
            self.diagnoser.submit(vec![self.builder.clone()], r);
        }
    }

    /// Logs, journals and publishes the main alarm after a change from `alarm_before`.
    async fn publish_alarm_change(&mut self, alarm_before: Verdict) {
        let after = self.monitor.verdict();
        if after.state != alarm_before.state || after.latched != alarm_before.latched {
            let level = if after.asserted && !alarm_before.asserted {
                LogLevel::Warn
            } else {
                LogLevel::Info
            };
            let m = self.monitor.alarm_msg(self.header());
            let why = if after.decision == Decision::Stale {
                format!(
                    "no decision: the speed input is stale (no message for > {} s)",
                    self.monitor.settings().stale_timeout
                )
            } else {
                format!(
                    "measured {:.3} µm, threshold {:.3} µm at {:.0} r/min",
                    m.measured * 1e6,
                    m.threshold * 1e6,
                    crate::units::to_rpm(m.shaft_speed),
                )
            };
            self.log.log(
                level,
                self.stamp(),
                &format!(
                    "alarm {:?} → {:?}{}: {why}",
                    alarm_before.state,
                    after.state,
                    if after.latched { " (latched)" } else { "" },
                ),
            );
            self.journal(EntryKind::Transition, alarm_before);
        }
        let msg = self.monitor.alarm_msg(self.header());
        let _ = self.pubs.alarm.async_publish(msg).await;
    }

    /// Appends an entry for the main alarm to the journal (before the state is published); a
    /// failure is logged and reported in `/diagnostics`, and the node goes on.
    pub fn journal(&mut self, kind: EntryKind, before: Verdict) {
        let (from, to) = (
            format!("{:?}", before.state),
            format!("{:?}", self.monitor.verdict().state),
        );
        self.append_entry(kind, None, from, to, None);
    }

    /// Appends an early-warning or diagnosis entry of `channel` to the journal (`from` → `to`,
    /// what it said in `text`), with the alarm's state as it is; failures as in [`Self::journal`].
    pub fn journal_note(
        &mut self,
        kind: EntryKind,
        channel: &str,
        from: &str,
        to: &str,
        text: &str,
    ) {
        let text = Some(text.to_string());
        self.append_entry(kind, Some(channel), from.into(), to.into(), text);
    }

    /// One journal entry with the alarm's state and inputs as they are now (`channel`: the main
    /// alarm's if none).
    fn append_entry(
        &mut self,
        kind: EntryKind,
        channel: Option<&str>,
        from: String,
        to: String,
        text: Option<String>,
    ) {
        if self.journal.is_none() {
            return;
        }
        let v = self.monitor.verdict();
        let m = self.monitor.alarm_msg(self.header());
        let entry = Entry {
            kind,
            unix_time: unix_now(),
            stamp: m.header.stamp.as_secs_f64(),
            node: self.fqn.clone(),
            channel: channel.map_or_else(|| m.channel.clone(), str::to_string),
            from,
            to,
            asserted: v.asserted,
            latched: v.latched,
            measured: finite(m.measured),
            threshold: finite(m.threshold),
            shaft_speed: finite(m.shaft_speed),
            surrogate_id: m.surrogate_id,
            calibration_id: m.calibration_id,
            text,
        };
        let written = self.journal.as_mut().map(|j| j.append(&entry));
        if let Some(Err(e)) = written {
            self.log.log(LogLevel::Error, m.header.stamp, &e);
        }
    }

    async fn on_speed(&mut self, raw: f64, stamped: Option<Header>, ch: &mut Changes) {
        let model = self.slot.snapshot();
        let steady = self.steady();
        let t = self
            .clock
            .sample_time(stamped.as_ref().map(|h| &h.stamp), steady);
        // A prediction carries the time its speed was measured, when the speed says so.
        let header = match stamped {
            Some(h) if h.stamp != Time::default() => h,
            _ => self.header(),
        };
        match self.monitor.on_speed(t, raw, &*model, header) {
            Ok((p, changed)) => {
                self.commissioner.on_speed(t, p.shaft_speed);
                if let Some(tr) = &mut self.tracking {
                    tr.on_speed(stamp_now(), p.shaft_speed);
                }
                let _ = self.pubs.prediction.async_publish(p).await;
                ch.alarm |= changed;
            }
            Err(e) => {
                let stamp = self.stamp();
                self.log
                    .throttled("speed", t, LogLevel::Warn, stamp, &format!("refused: {e}"));
            }
        }
    }

    fn on_measured(&mut self, m: f64, stamp: Option<Time>, ch: &mut Changes) {
        let steady = self.steady();
        let t = self.clock.sample_time(stamp.as_ref(), steady);
        match self.monitor.on_measurement(t, m) {
            Ok(changed) => {
                ch.alarm |= changed;
                let model = self.slot.snapshot();
                let prior = self.monitor.settings().uncertain_params();
                if let Some(job) =
                    self.commissioner
                        .on_measurement(t, m, &model, &prior, &self.source, unix_now())
                {
                    self.rebuilder.submit(job);
                    self.info("commissioning: enough healthy data, calibrating");
                    ch.calibration = true;
                }
            }
            Err(e) => {
                let stamp = self.stamp();
                self.log.throttled(
                    "measurement",
                    t,
                    LogLevel::Warn,
                    stamp,
                    &format!("refused: {e}"),
                );
            }
        }
    }

    pub(crate) async fn acknowledge(&mut self, ch: &mut Changes) {
        let before = self.monitor.verdict();
        ch.alarm |= self.monitor.acknowledge();
        self.journal(EntryKind::Acknowledged, before);
        if let Some(tr) = &mut self.tracking {
            tr.acknowledge().await;
        }
    }

    fn on_uncertain(&mut self, k: UncertainParameter, u: UncertainParameterMsg) {
        if self.echoes.is_echo(k, u.scale, u.deviation) {
            return; // our own publication of a calibration: not a new prior
        }
        match self.monitor.on_uncertain(k, u.scale, u.deviation) {
            Ok(_) => {
                // Mirror into the declared parameters so `ros2 param get` agrees; the set
                // actions come back as Param events (only a change acts).
                let _ = self.node.set_parameter(
                    &format!("{}.scale", k.name()),
                    ParameterValue::Double(u.scale),
                );
                let _ = self.node.set_parameter(
                    &format!("{}.deviation", k.name()),
                    ParameterValue::Double(u.deviation),
                );
            }
            Err(e) => self.warn(&format!("uncertain/{}: refused: {e}", k.name())),
        }
    }

    fn on_param(&mut self, name: &str, v: &ParamValue, ch: &mut Changes) {
        // Already validated by the parameter service. Only a change acts (a set action may
        // repeat the value in force).
        let before = self.monitor.settings().clone();
        let effect = match self.monitor.on_param(name, v) {
            Ok(e) => e,
            Err(e) => {
                self.warn(&format!("parameter refused: {e}"));
                return;
            }
        };
        let after = self.monitor.settings().clone();
        if before == after {
            return;
        }
        self.info(&format!("parameter {name} set to {v}"));
        if before.use_sim_time != after.use_sim_time {
            // Subscribe to /clock only while it is the time source, as rclcpp does.
            match (after.use_sim_time, self.clock_input.take()) {
                (true, None) => match ClockInput::subscribe(&mut self.node, &self.self_tx) {
                    Ok(c) => self.clock_input = Some(c),
                    Err(e) => self.warn(&format!("cannot subscribe to /clock: {e}")),
                },
                (false, Some(c)) => c.unsubscribe(&mut self.node),
                (_, kept) => self.clock_input = kept,
            }
            let s = self.steady();
            self.clock.set_source(
                if after.use_sim_time {
                    TimeSource::Simulated
                } else {
                    TimeSource::System
                },
                s,
            );
        }
        if effect == Effect::Calibration && before.calibration != after.calibration {
            let prior = after.uncertain_params();
            if name == "calibration.commissioning" {
                self.commissioner.set_mode(after.calibration.commissioning);
            } else if after.calibration.file.is_empty() {
                self.rebuilder.submit(self.commissioner.clear(&prior));
                if let Some(tr) = &mut self.tracking {
                    tr.uncalibrated();
                }
                self.requested = prior;
            } else {
                let file = after.calibration.file.clone();
                match read_store(Path::new(&file)) {
                    Ok(Some(store)) => {
                        if let Some(job) = self.commissioner.load(store) {
                            self.rebuilder.submit(job);
                        }
                        self.calibration_error = None;
                    }
                    Ok(None) => {
                        self.calibration_error = Some(format!(
                            "calibration file {file} does not exist (it is written at the next calibration)"
                        ))
                    }
                    Err(e) => self.calibration_error = Some(e),
                }
            }
            ch.calibration = true;
        }
    }
}
