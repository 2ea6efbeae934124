//! The node over DDS against a peer in a second ros2-client Context (same process; two Contexts
//! match on plain `lo`). Each test uses its own DDS domain so they can run in parallel.
//!
//! These start DDS, so they are `#[ignore]`d: run them with `tests/interop/node.sh`, which runs
//! them inside a private network namespace (`unshare --net`) whose only interface is `lo`.
//!
//! Two surrogates: an honest closed form — a 1-DOF oscillator under unbalance, whose interval
//! bounds over the parameter box are computed exactly — for the node's logic (alarm, staleness,
//! coalesced rebuilds), and the real `RotorBandBuilder` of the built-in configuration (tests
//! `rotor_surrogate_*`), whose predictions must equal the band the library computes directly.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use gearbox_monitor::config::node::NodeSettings;
use gearbox_monitor::host::{self, types};
use gearbox_monitor::msgs::*;
use gearbox_monitor::node::band::{Band, BandModel, BandModelBuilder, BoundKind, UncertainParams};
use gearbox_monitor::node::launch::launch;
use gearbox_monitor::ros_args::{RosArgs, RosEnv};
use ros2_client::{Context, Name, NodeName, NodeOptions, Publisher, QosProfile, Subscription};

/// 1-DOF rotor: m ẍ + c ẋ + k x = m_u e ω² cos ωt. Stiffness k scales with the mesh-stiffness
/// setting, c with the bearing-damping setting. Amplitude |X| = m_u e ω² / √((k − mω²)² + (cω)²).
pub struct Oscillator {
    id: u64,
    /// Stiffness interval [N/m].
    k: (f64, f64),
    /// Damping interval [N·s/m].
    c: (f64, f64),
    /// Speed range of validity [rad/s].
    range: (f64, f64),
}

pub const MASS: f64 = 100.0; // [kg]
pub const K0: f64 = 4.0e7; // [N/m]  → ω_n = 632 rad/s
pub const C0: f64 = 4.0e3; // [N·s/m] (ζ ≈ 3 %)
pub const UNBALANCE: f64 = 1.0e-4; // m_u e [kg·m]

pub fn amplitude(k: f64, c: f64, w: f64) -> f64 {
    UNBALANCE * w * w / ((k - MASS * w * w).powi(2) + (c * w).powi(2)).sqrt()
}

impl BandModel for Oscillator {
    fn id(&self) -> u64 {
        self.id
    }
    fn predict(&self, w: f64) -> Band {
        // |X| decreases with c; in k it peaks at k = mω², so over an interval the maximum is at
        // the point nearest mω² and the minimum at an end.
        let kstar = (MASS * w * w).clamp(self.k.0, self.k.1);
        let upper = amplitude(kstar, self.c.0, w);
        let lower = amplitude(self.k.0, self.c.1, w).min(amplitude(self.k.1, self.c.1, w));
        let mid = amplitude(0.5 * (self.k.0 + self.k.1), 0.5 * (self.c.0 + self.c.1), w);
        Band {
            mean: mid,
            std: (upper - lower) / 12f64.sqrt(),
            lower,
            upper,
            kind: BoundKind::Interval,
            in_range: (self.range.0..=self.range.1).contains(&w),
        }
    }
}

pub fn oscillator(p: &UncertainParams, id: u64) -> Oscillator {
    let iv = |nom: f64, s: gearbox_monitor::node::ParamSetting| {
        (
            nom * s.scale * (1.0 - s.deviation),
            nom * s.scale * (1.0 + s.deviation),
        )
    };
    Oscillator {
        id,
        k: iv(K0, p.mesh_stiffness),
        c: iv(C0, p.bearing_damping),
        range: (100.0, 1500.0),
    }
}

/// Builds [`Oscillator`]s, slowly if asked (to see predictions flow during a rebuild); refuses a
/// mesh-stiffness scale above `fail_above`.
pub struct OscBuilder {
    pub delay: Duration,
    pub fail_above: f64,
    pub builds: AtomicU64,
}

impl BandModelBuilder for OscBuilder {
    fn build(&self, p: &UncertainParams, id: u64) -> Result<Arc<dyn BandModel>, String> {
        self.builds.fetch_add(1, Ordering::SeqCst);
        std::thread::sleep(self.delay);
        if p.mesh_stiffness.scale > self.fail_above {
            return Err(format!(
                "test builder refuses mesh_stiffness.scale = {}",
                p.mesh_stiffness.scale
            ));
        }
        Ok(Arc::new(oscillator(p, id)))
    }

    fn diagnose(
        &self,
        window: &gearbox_monitor::diagnosis::Window,
        config: &gearbox_monitor::diagnosis::DiagnosisConfig,
    ) -> Result<gearbox_monitor::diagnosis::Diagnosis, String> {
        let speeds = window.profile_speeds(config.profile_speeds as usize);
        Ok(gearbox_monitor::diagnosis::diagnose(
            window,
            &OscSensitivity { speeds },
            config,
        ))
    }
}

/// The oscillator's ln |X| for the diagnosis: k scales with mesh stiffness, c with bearing
/// damping (bearing stiffness does nothing here).
struct OscSensitivity {
    speeds: Vec<f64>,
}

impl gearbox_monitor::diagnosis::Sensitivity for OscSensitivity {
    fn speeds(&self) -> &[f64] {
        &self.speeds
    }
    fn log_amplitudes(&self, s: [f64; 3], out: &mut [f64]) {
        for (o, &w) in out.iter_mut().zip(&self.speeds) {
            *o = amplitude(K0 * s[0], C0 * s[2], w).ln();
        }
    }
}

/// The node under test, on its own thread and runtime (stopped on drop).
pub struct NodeUnderTest {
    _node: host::NodeThread,
}

impl NodeUnderTest {
    pub fn start(domain: u16, settings: NodeSettings, builder: Arc<dyn BandModelBuilder>) -> Self {
        let env: HashMap<String, String> = [
            ("ROS_DOMAIN_ID".to_string(), domain.to_string()),
            ("ROS_LOCALHOST_ONLY".to_string(), "1".to_string()),
        ]
        .into();
        let l = launch(settings, &RosArgs::default(), &[], &env).unwrap();
        NodeUnderTest {
            _node: host::NodeThread::spawn(l, builder).unwrap(),
        }
    }
}

/// The peer: another Context on the same domain, publishing inputs and reading outputs.
pub struct Peer {
    _node: ros2_client::Node,
    pub speed: Publisher<Float64>,
    pub measured: Publisher<Float64>,
    pub mesh: Publisher<UncertainParameter>,
    pub damping: Publisher<UncertainParameter>,
    pub ack: Publisher<Empty>,
    pub prediction: Subscription<Prediction>,
    pub alarm: Subscription<AlarmState>,
    pub diagnostics: Subscription<DiagnosticArray>,
    _ctx: Context,
}

/// A peer's own Context on `domain` (loopback only) with a node `name` in it (no rosout).
pub fn peer_node(domain: u16, name: &str) -> (Context, ros2_client::Node) {
    peer_node_secured(domain, name, &gearbox_monitor::security::Resolved::Off)
}

/// [`peer_node`] with the DDS Security `security` resolves to.
pub fn peer_node_secured(
    domain: u16,
    name: &str,
    security: &gearbox_monitor::security::Resolved,
) -> (Context, ros2_client::Node) {
    let env = RosEnv {
        domain_id: domain,
        discovery_range: gearbox_monitor::ros_args::DiscoveryRange::Localhost,
        static_peers: Vec::new(),
    };
    let ctx = host::context_for(&env, security).unwrap();
    let node = ctx
        .new_node(
            NodeName::new("/", name).unwrap(),
            NodeOptions::new().enable_rosout(false),
        )
        .unwrap();
    (ctx, node)
}

impl Peer {
    pub fn new(domain: u16) -> Self {
        let (ctx, mut node) = peer_node(domain, &format!("peer_{domain}"));
        let publ = |name: &str, ty, qos: QosProfile| {
            let t = node
                .create_topic(&Name::parse(name).unwrap(), ty, &qos)
                .unwrap();
            (t, qos)
        };
        let reliable = || host::reliable_qos(1000);
        let (t1, q1) = publ("/shaft_speed", types::float64(), reliable());
        let (t2, q2) = publ("/vibration/measured", types::float64(), reliable());
        let (t3, q3) = publ(
            "/uncertain/mesh_stiffness",
            types::ours("UncertainParameter"),
            host::latched_qos(),
        );
        let (t4, q4) = publ("/gearbox_monitor/acknowledge", types::empty(), reliable());
        let (t8, q8) = publ(
            "/uncertain/bearing_damping",
            types::ours("UncertainParameter"),
            host::latched_qos(),
        );
        let (t5, q5) = publ(
            "/gearbox_monitor/prediction",
            types::ours("Prediction"),
            reliable(),
        );
        let (t6, q6) = publ(
            "/gearbox_monitor/alarm",
            types::ours("AlarmState"),
            host::latched_qos(),
        );
        let (t7, q7) = publ(
            "/diagnostics",
            types::diagnostic_array(),
            host::reliable_qos(10),
        );
        Peer {
            speed: node.create_publisher(&t1, Some(q1)).unwrap(),
            measured: node.create_publisher(&t2, Some(q2)).unwrap(),
            mesh: node.create_publisher(&t3, Some(q3)).unwrap(),
            damping: node.create_publisher(&t8, Some(q8)).unwrap(),
            ack: node.create_publisher(&t4, Some(q4)).unwrap(),
            prediction: node.create_subscription(&t5, Some(q5)).unwrap(),
            alarm: node.create_subscription(&t6, Some(q6)).unwrap(),
            diagnostics: node.create_subscription(&t7, Some(q7)).unwrap(),
            _node: node,
            _ctx: ctx,
        }
    }

    /// Publishes speed samples until a prediction arrives (discovery takes ~0.1–1 s).
    pub fn wait_for_prediction(&self, w: f64, timeout: Duration) -> Prediction {
        let t0 = Instant::now();
        while t0.elapsed() < timeout {
            self.speed.publish(Float64 { data: w }).unwrap();
            std::thread::sleep(Duration::from_millis(20));
            if let Some(p) = drain(&self.prediction).pop() {
                return p;
            }
        }
        panic!("no prediction within {timeout:?}");
    }

    /// Waits for a DiagnosticArray satisfying `f`.
    pub fn wait_diagnostics(
        &self,
        timeout: Duration,
        f: impl Fn(&DiagnosticArray) -> bool,
    ) -> DiagnosticArray {
        self.wait_diagnostics_feeding(timeout, None, f)
    }

    /// Waits for a DiagnosticArray satisfying `f`, publishing speed `feed` meanwhile if given.
    pub fn wait_diagnostics_feeding(
        &self,
        timeout: Duration,
        feed: Option<f64>,
        f: impl Fn(&DiagnosticArray) -> bool,
    ) -> DiagnosticArray {
        let t0 = Instant::now();
        while t0.elapsed() < timeout {
            if let Some(w) = feed {
                self.speed.publish(Float64 { data: w }).unwrap();
            }
            for d in drain(&self.diagnostics) {
                if f(&d) {
                    return d;
                }
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        panic!("no matching /diagnostics within {timeout:?}");
    }
}

fn builder(delay_ms: u64) -> Arc<OscBuilder> {
    Arc::new(OscBuilder {
        delay: Duration::from_millis(delay_ms),
        fail_above: 1.5,
        builds: AtomicU64::new(0),
    })
}

fn fast_settings() -> NodeSettings {
    NodeSettings {
        diagnostics_period: 0.2,
        ..Default::default()
    }
}

const T: Duration = Duration::from_secs(10);

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn speed_in_prediction_out() {
    let s = fast_settings();
    let params = s.uncertain_params();
    let _node = NodeUnderTest::start(41, s, builder(0));
    let peer = Peer::new(41);
    let w = 600.0;
    let p = peer.wait_for_prediction(w, T);
    // The band of the closed form, computed here independently of the node.
    let lo_k = K0 * (1.0 - params.mesh_stiffness.deviation);
    let hi_k = K0 * (1.0 + params.mesh_stiffness.deviation);
    let lo_c = C0 * (1.0 - params.bearing_damping.deviation);
    let hi_c = C0 * (1.0 + params.bearing_damping.deviation);
    let upper = amplitude((MASS * w * w).clamp(lo_k, hi_k), lo_c, w);
    let lower = amplitude(lo_k, hi_c, w).min(amplitude(hi_k, hi_c, w));
    assert_eq!(p.shaft_speed, w);
    assert_eq!(p.upper, upper);
    assert_eq!(p.lower, lower);
    assert!(p.lower < p.mean && p.mean < p.upper);
    assert!(p.in_range);
    assert_eq!(p.surrogate_id, 1);
    assert_eq!(p.monitored_node, 11);
    assert_eq!(p.direction, Prediction::DIRECTION_X);
    assert_eq!(p.bounds_kind, Prediction::BOUNDS_INTERVAL);
    assert!((p.alarm_threshold - upper * 1.1).abs() <= 1e-12 * upper);
    assert!(p.header.stamp.sec > 1_600_000_000, "wall-clock stamp");
    // Out of range: flagged, no threshold.
    let far = peer.wait_for_prediction(2000.0, T);
    let far = if far.shaft_speed == 2000.0 {
        far
    } else {
        peer.wait_for_prediction(2000.0, T)
    };
    assert!(!far.in_range && far.alarm_threshold.is_nan());
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn parameter_update_swaps_the_surrogate_while_predictions_flow() {
    let b = builder(400);
    let _node = NodeUnderTest::start(42, fast_settings(), b.clone());
    let peer = Peer::new(42);
    let w = 600.0;
    assert_eq!(peer.wait_for_prediction(w, T).surrogate_id, 1);
    peer.mesh
        .publish(UncertainParameter {
            header: Header::default(),
            scale: 1.2,
            deviation: 0.05,
        })
        .unwrap();
    // Publish at 200 Hz for 2 s; record (arrival, id, upper).
    let t0 = Instant::now();
    let mut got: Vec<(f64, u64, f64)> = Vec::new();
    while t0.elapsed() < Duration::from_secs(2) {
        peer.speed.publish(Float64 { data: w }).unwrap();
        std::thread::sleep(Duration::from_millis(5));
        for p in drain(&peer.prediction) {
            got.push((t0.elapsed().as_secs_f64(), p.surrogate_id, p.upper));
        }
    }
    let switch = got
        .iter()
        .position(|g| g.1 == 2)
        .expect("surrogate 2 never arrived");
    assert!(
        switch > 20,
        "old surrogate kept answering during the 0.4 s build: {switch}"
    );
    assert!(got[switch..].iter().all(|g| g.1 == 2), "ids never go back");
    let gaps = got.windows(2).map(|p| p[1].0 - p[0].0).fold(0.0, f64::max);
    assert!(gaps < 0.2, "predictions stalled for {gaps} s");
    let mut p = UncertainParams {
        ..fast_settings().uncertain_params()
    };
    p.mesh_stiffness.scale = 1.2;
    p.mesh_stiffness.deviation = 0.05;
    assert_eq!(got.last().unwrap().2, oscillator(&p, 2).predict(w).upper);

    // An invalid update is counted and changes nothing; a failing build keeps surrogate 2.
    peer.mesh
        .publish(UncertainParameter {
            header: Header::default(),
            scale: 1.0,
            deviation: 1.0,
        })
        .unwrap();
    let d = peer.wait_diagnostics(T, |d| value(d, "inputs", "bad_parameter") == "1");
    assert!(value(&d, "inputs", "last_rejection").contains("mesh_stiffness.deviation"));
    peer.mesh
        .publish(UncertainParameter {
            header: Header::default(),
            scale: 2.0,
            deviation: 0.05,
        })
        .unwrap();
    let d = peer.wait_diagnostics(T, |d| value(d, "surrogate", "rebuild_failures") == "1");
    assert_eq!(value(&d, "surrogate", "surrogate_id"), "2");
    assert!(value(&d, "surrogate", "last_rebuild_error").contains("refuses"));
    assert_eq!(peer.wait_for_prediction(w, T).surrogate_id, 2);
    // The failed change is taken back: a later valid update of another parameter builds (with
    // the mesh stiffness in force, 1.2), instead of failing again on the mesh value that failed.
    peer.damping
        .publish(UncertainParameter {
            header: Header::default(),
            scale: 1.1,
            deviation: 0.05,
        })
        .unwrap();
    let d =
        peer.wait_diagnostics_feeding(T, Some(w), |d| value(d, "surrogate", "surrogate_id") == "3");
    assert_eq!(value(&d, "surrogate", "rebuild_failures"), "1");
    p.bearing_damping.scale = 1.1;
    p.bearing_damping.deviation = 0.05;
    let got = peer.wait_for_prediction(w, T);
    assert_eq!(got.surrogate_id, 3);
    assert_eq!(got.upper, oscillator(&p, 3).predict(w).upper);
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn alarm_raises_latches_and_is_acknowledged() {
    let mut s = fast_settings();
    s.alarm.on_delay = 0.2;
    s.alarm.off_delay = 0.2;
    s.alarm.latching = true;
    let params = s.uncertain_params();
    let _node = NodeUnderTest::start(43, s, builder(0));
    let peer = Peer::new(43);
    let w = 600.0;
    let p = peer.wait_for_prediction(w, T);
    let threshold = p.alarm_threshold;
    assert_eq!(threshold, oscillator(&params, 1).predict(w).upper * 1.1);
    // The alarm is published at each change (latched): the state in force is the last received.
    let last = std::cell::RefCell::new(None);
    let last_alarm = |peer: &Peer, ms: u64, measured: f64| -> AlarmState {
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_millis(ms) {
            peer.speed.publish(Float64 { data: w }).unwrap();
            peer.measured.publish(Float64 { data: measured }).unwrap();
            std::thread::sleep(Duration::from_millis(10));
            if let Some(a) = drain(&peer.alarm).pop() {
                *last.borrow_mut() = Some(a);
            }
        }
        last.borrow().clone().expect("no alarm message")
    };
    let a = last_alarm(&peer, 600, 0.5 * threshold);
    assert_eq!((a.state, a.asserted), (0, false));
    let a = last_alarm(&peer, 800, 2.0 * threshold);
    assert_eq!((a.state, a.asserted, a.latched), (2, true, true));
    assert!((a.residual - threshold).abs() < 1e-9 * threshold);
    // Between threshold and clear level (hysteresis 5 %): still active.
    let a = last_alarm(&peer, 600, 0.97 * threshold);
    assert_eq!(a.state, 2);
    // Below the clear level: clears after the off-delay but the latch holds.
    let a = last_alarm(&peer, 800, 0.5 * threshold);
    assert_eq!((a.state, a.asserted, a.latched), (4, true, true));
    peer.ack.publish(Empty::default()).unwrap();
    let a = last_alarm(&peer, 600, 0.5 * threshold);
    assert_eq!((a.state, a.asserted, a.latched), (0, false, false));
}

/// A plant that falls silent while the alarm waits for its on-delay (a partition, issue 24):
/// the alarm goes to no decision, `DECISION_STALE`, within the stale timeout and a diagnostics
/// period, instead of sitting in Pending on a frozen timer; when the plant is back the
/// on-delay starts afresh.
#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn a_silent_plant_gives_a_stale_alarm_decision_not_a_frozen_timer() {
    let mut s = fast_settings();
    s.alarm.on_delay = 60.0;
    s.stale_timeout = 0.5;
    let _node = NodeUnderTest::start(95, s, builder(0));
    let peer = Peer::new(95);
    let w = 600.0;
    let threshold = peer.wait_for_prediction(w, T).alarm_threshold;
    let feed = |ms: u64| {
        let mut got = Vec::new();
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_millis(ms) {
            peer.speed.publish(Float64 { data: w }).unwrap();
            peer.measured
                .publish(Float64 {
                    data: 2.0 * threshold,
                })
                .unwrap();
            std::thread::sleep(Duration::from_millis(10));
            got.extend(drain(&peer.alarm));
        }
        got
    };
    let pending = feed(800);
    assert_eq!(pending.last().map(|a| a.state), Some(1), "Pending");
    // Silence: the next state says why there is no decision.
    let t0 = Instant::now();
    let mut stale = None;
    while stale.is_none() && t0.elapsed() < T {
        stale = drain(&peer.alarm).into_iter().find(|a| a.decision == 4);
        std::thread::sleep(Duration::from_millis(20));
    }
    let stale = stale.expect("no stale decision within 10 s of silence");
    assert_eq!((stale.state, stale.asserted), (0, false));
    assert!(stale.threshold.is_nan());
    assert!(
        t0.elapsed() < Duration::from_secs(2),
        "{:?} after the silence began",
        t0.elapsed()
    );
    // The plant is back: Pending again, evaluated.
    let back = feed(500);
    let last = back.last().expect("alarm states after the silence");
    assert_eq!((last.state, last.decision), (1, 0));
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn stale_inputs_warn_and_bad_messages_are_counted() {
    let mut s = fast_settings();
    s.stale_timeout = 0.5;
    let _node = NodeUnderTest::start(44, s, builder(0));
    let peer = Peer::new(44);
    peer.wait_for_prediction(600.0, T);
    drain(&peer.diagnostics); // from before the speed flowed
                              // Speed flows, the measurement never came: WARN naming it.
    let d = peer.wait_diagnostics_feeding(T, Some(600.0), |d| {
        d.status[0].level == DiagnosticStatus::WARN
    });
    assert!(
        d.status[0].message.contains("vibration/measured"),
        "{:?}",
        d.status[0]
    );
    assert!(!d.status[0].message.contains("shaft_speed"));
    assert_eq!(d.status[0].hardware_id, "gearbox");
    for bad in [f64::NAN, -5.0, 1e7, f64::INFINITY] {
        peer.speed.publish(Float64 { data: bad }).unwrap();
    }
    peer.measured.publish(Float64 { data: -1e-6 }).unwrap();
    peer.measured.publish(Float64 { data: f64::NAN }).unwrap();
    let d = peer.wait_diagnostics(T, |d| {
        value(d, "inputs", "bad_speed") == "4" && value(d, "inputs", "bad_measurement") == "2"
    });
    assert!(value(&d, "inputs", "last_rejection").contains("measured"));
    // Still alive and predicting.
    assert_eq!(peer.wait_for_prediction(700.0, T).surrogate_id, 1);
    // Both inputs silent: both stale.
    let d = peer.wait_diagnostics(T, |d| value(d, "inputs", "speed_stale") == "true");
    assert!(d.status[0].message.contains("shaft_speed"));
}

/// Interop with real ROS 2: rclpy on FastDDS (PyPI `ros-jazzy-*` wheels, `tests/interop/setup.sh`)
/// publishes speed, reads /diagnostics and sets parameters through our parameter services.
/// A Rust peer checks meanwhile that rclpy's speed samples come out as predictions.
#[test]
#[ignore = "needs the ros-jazzy wheels and DDS: run tests/interop/node.sh"]
fn rclpy_interop() {
    let python = std::env::var("GEARBOX_RCLPY_PYTHON").unwrap_or_else(|_| "python3".into());
    let domain = 45;
    let _node = NodeUnderTest::start(domain, fast_settings(), builder(100));
    let peer = Peer::new(domain);
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/interop/rclpy_peer.py");
    let mut child = std::process::Command::new(&python)
        .arg(script)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
        .env("GM_NODE", "/gearbox_monitor")
        .env("GM_SPEED", "612.5")
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {python}: {e}"));
    // Predictions made from rclpy's samples (the Rust peer publishes no speed here).
    let t0 = Instant::now();
    let mut from_rclpy = 0;
    let status = loop {
        from_rclpy += drain(&peer.prediction)
            .iter()
            .filter(|p| p.shaft_speed == 612.5)
            .count();
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(t0.elapsed() < Duration::from_secs(90), "rclpy peer hangs");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "rclpy peer failed: {status}");
    assert!(from_rclpy > 0, "no prediction for rclpy's speed samples");
}

/// Runs an rclpy peer script (FastDDS, with the Python classes of our messages) on `domain` and
/// returns the last line it printed (one JSON object), failing the test if the peer failed.
pub fn rclpy_json(script: &str, domain: u16, extra: &[(&str, String)]) -> String {
    let python = std::env::var("GEARBOX_RCLPY_PYTHON").unwrap_or_else(|_| "python3".into());
    let prefix = std::env::var("GEARBOX_MSGS_PREFIX").unwrap_or_else(|_| {
        format!(
            "{}/.cache/gearbox_monitor/msgs",
            std::env::var("HOME").unwrap_or_default()
        )
    });
    let out = std::process::Command::new(&python)
        .arg(script)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
        .env("GM_NODE", "/gearbox_monitor")
        .envs(extra.iter().map(|(k, v)| (*k, v.as_str())))
        .env(
            "PYTHONPATH",
            format!("{prefix}/lib/python3.11/site-packages"),
        )
        .env("LD_LIBRARY_PATH", format!("{prefix}/lib"))
        .output()
        .unwrap_or_else(|e| panic!("cannot start {python}: {e}"));
    assert!(
        out.status.success(),
        "rclpy peer failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .last()
        .expect("no output from the rclpy peer")
        .to_string()
}

// ---- The node with the real rotor surrogate ----

use gearbox_monitor::config::Config;
use gearbox_monitor::node::rotor::IdentifiedSurrogate;
use gearbox_monitor::surrogate::RotorBandBuilder;

fn rotor_builder() -> Arc<RotorBandBuilder> {
    Arc::new(RotorBandBuilder::from_config(&Config::default_builtin()).unwrap())
}

fn rotor_settings(b: &RotorBandBuilder) -> NodeSettings {
    NodeSettings {
        monitored_node: b.monitored_node() as u32,
        ..fast_settings()
    }
}

fn same(a: f64, e: f64) -> bool {
    (a - e).abs() <= 1e-12 * e.abs()
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn rotor_surrogate_speed_in_prediction_out() {
    let b = rotor_builder();
    let s = rotor_settings(&b);
    // What the library computes for these parameters, queried directly.
    let direct = b.build(&s.uncertain_params().intervals()).unwrap();
    let _node = NodeUnderTest::start(46, s, b.clone());
    let peer = Peer::new(46);
    let (lo, hi) = direct.table.range();
    for w in [
        gearbox_monitor::units::rpm(5929.0),
        direct.table.speeds()[7],
        0.37 * lo + 0.63 * hi,
    ] {
        let mut p = peer.wait_for_prediction(w, T);
        while p.shaft_speed != w {
            p = peer.wait_for_prediction(w, T);
        }
        let e = direct.query(w).unwrap();
        assert!(
            same(p.mean, e.mean)
                && same(p.std, e.std)
                && same(p.lower, e.lower)
                && same(p.upper, e.upper),
            "{w} rad/s: {p:?} vs {e:?}"
        );
        assert!(p.in_range && p.surrogate_id == 1);
        assert_eq!(p.bounds_kind, Prediction::BOUNDS_INTERVAL);
        assert_eq!(p.monitored_node as usize, b.monitored_node());
    }
    // Outside the surrogate's range (but a plausible speed): flagged, no numbers.
    let w = 1.05 * hi;
    let mut p = peer.wait_for_prediction(w, T);
    while p.shaft_speed != w {
        p = peer.wait_for_prediction(w, T);
    }
    assert!(!p.in_range && p.upper.is_nan() && p.alarm_threshold.is_nan());
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn rotor_surrogate_rebuilds_on_update_and_refuses_bad_messages() {
    let b = rotor_builder();
    let s = rotor_settings(&b);
    let _node = NodeUnderTest::start(47, s.clone(), b.clone());
    let peer = Peer::new(47);
    let w = b.base_grid()[20];
    assert_eq!(peer.wait_for_prediction(w, T).surrogate_id, 1);
    peer.mesh
        .publish(UncertainParameter {
            header: Header::default(),
            scale: 1.1,
            deviation: 0.05,
        })
        .unwrap();
    // Feed at 200 Hz for 3 s; predictions must keep flowing and switch to surrogate 2.
    let t0 = Instant::now();
    let mut got: Vec<(f64, u64, Prediction)> = Vec::new();
    while t0.elapsed() < Duration::from_secs(3) {
        peer.speed.publish(Float64 { data: w }).unwrap();
        std::thread::sleep(Duration::from_millis(5));
        for p in drain(&peer.prediction) {
            got.push((t0.elapsed().as_secs_f64(), p.surrogate_id, p));
        }
    }
    let switch = got
        .iter()
        .position(|g| g.1 == 2)
        .expect("surrogate 2 never arrived");
    assert!(got[switch..].iter().all(|g| g.1 == 2), "ids never go back");
    let gaps = got.windows(2).map(|p| p[1].0 - p[0].0).fold(0.0, f64::max);
    assert!(gaps < 0.2, "predictions stalled for {gaps} s");
    let mut params = s.uncertain_params();
    params.mesh_stiffness.scale = 1.1;
    params.mesh_stiffness.deviation = 0.05;
    let e = IdentifiedSurrogate {
        id: 2,
        surrogate: std::sync::Arc::new(b.build(&params.intervals()).unwrap()),
        shape: None,
    }
    .predict(w);
    let last = &got.last().unwrap().2;
    assert!(
        same(last.upper, e.upper) && same(last.lower, e.lower),
        "{last:?} vs {e:?}"
    );

    // Bad parameter updates: counted, surrogate 2 kept.
    for (scale, deviation) in [(-1.0, 0.1), (1.0, 1.0), (f64::NAN, 0.1)] {
        peer.mesh
            .publish(UncertainParameter {
                header: Header::default(),
                scale,
                deviation,
            })
            .unwrap();
    }
    let d = peer.wait_diagnostics(T, |d| value(d, "inputs", "bad_parameter") == "3");
    assert!(value(&d, "inputs", "last_rejection").contains("mesh_stiffness"));
    // Bad speeds: NaN, negative, absurd — counted, no crash.
    for bad in [f64::NAN, -5.0, 1e7] {
        peer.speed.publish(Float64 { data: bad }).unwrap();
    }
    let d = peer.wait_diagnostics(T, |d| value(d, "inputs", "bad_speed") == "3");
    assert_eq!(value(&d, "surrogate", "surrogate_id"), "2");
    let p = peer.wait_for_prediction(w, T);
    assert_eq!(p.surrogate_id, 2);
    assert!(same(p.upper, e.upper));
}

/// rclpy receives our `Prediction` (Python classes of `msg/` built without colcon by
/// `tests/interop/build_msgs.sh` into `GEARBOX_MSGS_PREFIX`), with the values the library
/// computes for the real rotor surrogate.
#[test]
#[ignore = "needs the ros-jazzy wheels, tests/interop/build_msgs.sh and DDS: run tests/interop/node.sh"]
fn rclpy_receives_rotor_predictions() {
    let b = rotor_builder();
    let s = rotor_settings(&b);
    let direct = b.build(&s.uncertain_params().intervals()).unwrap();
    let domain = 48;
    let _node = NodeUnderTest::start(domain, s, b.clone());
    let w = 620.0;
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/interop/rclpy_prediction.py"
    );
    let out = rclpy_json(script, domain, &[("GM_SPEED", w.to_string())]);
    let line = out.as_str();
    let p: serde_json::Value = serde_json::from_str(line).unwrap();
    let e = direct.query(w).unwrap();
    let f = |k: &str| p[k].as_f64().unwrap_or_else(|| panic!("{k} in {line}"));
    assert_eq!(f("shaft_speed"), w);
    for (k, v) in [
        ("mean", e.mean),
        ("std", e.std),
        ("lower", e.lower),
        ("upper", e.upper),
    ] {
        assert!(same(f(k), v), "{k}: rclpy got {} , library {v}", f(k));
    }
    assert_eq!(p["in_range"], serde_json::Value::Bool(true));
    assert_eq!(p["surrogate_id"].as_u64(), Some(1));
    assert_eq!(
        p["monitored_node"].as_u64(),
        Some(b.monitored_node() as u64)
    );
}

mod alert;
mod peers;
pub use peers::{drain, late_joiner_of, value};
mod calibration;
mod citizen;
mod container;
mod graph;
mod journal;
mod lifecycle;
mod params;
mod ros_run;
#[cfg(feature = "security")]
pub(crate) mod security;
mod services;
mod signals;
mod tracking;
mod type_hashes;
