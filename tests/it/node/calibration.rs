//! Commissioning over DDS with the real rotor model: the node learns from a healthy plant that is
//! not its model (excitation 30 % above the configured load), calibrates in the background,
//! serves the calibrated band (armed), publishes the result on `~/calibration` and the parameter
//! topics, keeps it in its file, starts over and restores the previous through the
//! `std_srvs/Trigger` services, and serves the stored calibration after a restart.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use gearbox_monitor::calibration::{CalibrationOptions, CalibrationStore};
use gearbox_monitor::config::node::{Commissioning, NodeSettings, UncalibratedAlarm};
use gearbox_monitor::config::Config;
use gearbox_monitor::host::{self, types};
use gearbox_monitor::msgs::*;
use gearbox_monitor::node::launch::launch;
use gearbox_monitor::node::rotor::RotorNodeBuilder;
use gearbox_monitor::ros_args::{DiscoveryRange, RosArgs, RosEnv};
use gearbox_monitor::surrogate::RotorBandBuilder;
use gearbox_monitor::telemetry::plant::TrueParameters;
use gearbox_monitor::telemetry::{Sample, Signal};
use gearbox_monitor::units;
use gearbox_monitor::validation::{paper_profile, Bench, Run};
use ros2_client::{
    Client, Context, Name, NodeName, NodeOptions, Publisher, ServiceMapping, ServiceTypeName,
    Subscription,
};

use super::drain;

fn config() -> Config {
    let mut cfg = Config::default_builtin();
    // Learn from one run-up and run-down of the paper's range (the demo's requirements).
    cfg.calibration.data.min_samples = 300;
    cfg.calibration.data.min_span_rpm = 400.0;
    cfg
}

fn start(domain: u16, settings: NodeSettings, cfg: &Config) -> host::NodeThread {
    let b = RotorBandBuilder::from_config(cfg).unwrap();
    let env: HashMap<String, String> = [
        ("ROS_DOMAIN_ID".to_string(), domain.to_string()),
        ("ROS_LOCALHOST_ONLY".to_string(), "1".to_string()),
    ]
    .into();
    let mut s = settings;
    s.monitored_node = b.monitored_node() as u32;
    let l = launch(s, &RosArgs::default(), &[], &env)
        .unwrap()
        .with_calibration(cfg.calibration);
    let builder = RotorNodeBuilder {
        builder: b,
        calibration: CalibrationOptions::from_config(&cfg.calibration),
        channels: Vec::new(),
    };
    host::NodeThread::spawn(l, Arc::new(builder)).unwrap()
}

struct CalPeer {
    _node: ros2_client::Node,
    speed: Publisher<Float64>,
    measured: Publisher<Float64>,
    prediction: Subscription<Prediction>,
    calibration: Subscription<Calibration>,
    excitation: Subscription<UncertainParameter>,
    start: Client<TriggerRequest, TriggerResponse>,
    restore: Client<TriggerRequest, TriggerResponse>,
    _ctx: Context,
}

impl CalPeer {
    fn new(domain: u16) -> Self {
        let ctx = host::context(&RosEnv {
            domain_id: domain,
            discovery_range: DiscoveryRange::Localhost,
            static_peers: Vec::new(),
        })
        .unwrap();
        let mut node = ctx
            .new_node(
                NodeName::new("/", &format!("cal_peer_{domain}")).unwrap(),
                NodeOptions::new().enable_rosout(false),
            )
            .unwrap();
        let rel = host::reliable_qos(2000);
        let latched = host::latched_qos();
        let topic = |name: &str, ty, qos: &ros2_client::QosProfile| {
            node.create_topic(&Name::parse(name).unwrap(), ty, qos)
                .unwrap()
        };
        let t_speed = topic("/shaft_speed", types::float64(), &rel);
        let t_meas = topic("/vibration/measured", types::float64(), &rel);
        let t_pred = topic(
            "/gearbox_monitor/prediction",
            types::ours("Prediction"),
            &rel,
        );
        let t_cal = topic(
            "/gearbox_monitor/calibration",
            types::ours("Calibration"),
            &latched,
        );
        let t_exc = topic(
            "/uncertain/excitation",
            types::ours("UncertainParameter"),
            &latched,
        );
        let client = |node: &mut ros2_client::Node, name: &str| {
            node.create_client::<TriggerRequest, TriggerResponse>(
                ServiceMapping::Enhanced,
                &Name::parse(name).unwrap(),
                &ServiceTypeName::new("std_srvs", "Trigger"),
                host::reliable_qos(10),
                host::reliable_qos(10),
            )
            .unwrap()
        };
        let start = client(&mut node, "/gearbox_monitor/calibration/start");
        let restore = client(&mut node, "/gearbox_monitor/calibration/restore");
        CalPeer {
            speed: node.create_publisher(&t_speed, Some(rel.clone())).unwrap(),
            measured: node.create_publisher(&t_meas, Some(rel.clone())).unwrap(),
            prediction: node.create_subscription(&t_pred, Some(rel)).unwrap(),
            calibration: node
                .create_subscription(&t_cal, Some(latched.clone()))
                .unwrap(),
            excitation: node.create_subscription(&t_exc, Some(latched)).unwrap(),
            start,
            restore,
            _node: node,
            _ctx: ctx,
        }
    }

    /// Publishes `samples` at about 400 Hz (pairs of speed then measurement).
    fn feed(&self, samples: &[Sample]) {
        for s in samples {
            match s.signal {
                Signal::Speed => self.speed.publish(Float64 { data: s.value }).unwrap(),
                Signal::Measured => {
                    self.measured.publish(Float64 { data: s.value }).unwrap();
                    std::thread::sleep(Duration::from_micros(2500));
                }
            }
        }
    }

    fn prediction_at(&self, w: f64) -> Prediction {
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(30) {
            self.speed.publish(Float64 { data: w }).unwrap();
            std::thread::sleep(Duration::from_millis(20));
            if let Some(p) = drain(&self.prediction)
                .into_iter()
                .rev()
                .find(|p| p.shaft_speed == w)
            {
                return p;
            }
        }
        panic!("no prediction at {w} rad/s");
    }

    fn wait_calibration(&self, timeout: Duration, f: impl Fn(&Calibration) -> bool) -> Calibration {
        let t0 = Instant::now();
        while t0.elapsed() < timeout {
            if let Some(c) = drain(&self.calibration).into_iter().rev().find(|c| f(c)) {
                return c;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        panic!("no matching ~/calibration within {timeout:?}");
    }

    /// Calls a Trigger service, resending until the server answers (discovery).
    fn call(&self, client: &Client<TriggerRequest, TriggerResponse>) -> TriggerResponse {
        for _ in 0..40 {
            let id = client.send_request(TriggerRequest::default()).unwrap();
            let t0 = Instant::now();
            while t0.elapsed() < Duration::from_millis(500) {
                if let Ok(Some((rid, resp))) = client.receive_response() {
                    if rid == id {
                        return resp;
                    }
                }
                std::thread::sleep(Duration::from_millis(10));
            }
        }
        panic!("no answer from the service");
    }
}

fn healthy_run(seed: u64) -> Vec<Sample> {
    let cfg = Config::default_builtin();
    let b = Bench::new(&cfg, &cfg, None, units::rpm(5500.0), units::rpm(6200.0)).unwrap();
    b.simulate(&Run::healthy(
        TrueParameters {
            excitation: 1.3,
            mesh_stiffness: 1.02,
            bearing_stiffness: 0.97,
            bearing_damping: 1.03,
        },
        paper_profile(16.0),
        seed,
    ))
    .unwrap()
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn commissions_calibrates_persists_starts_over_and_restores() {
    let cfg = config();
    let dir = std::env::temp_dir().join(format!("gearbox_node_cal_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let file = dir.join("calibration.json");
    let mut s = NodeSettings {
        diagnostics_period: 0.2,
        ..Default::default()
    };
    s.calibration.commissioning = Commissioning::Learn;
    s.calibration.uncalibrated_alarm = UncalibratedAlarm::Disarmed;
    s.calibration.file = file.display().to_string();
    let node = start(61, s.clone(), &cfg);
    let peer = CalPeer::new(61);
    let w = units::rpm(5800.0);
    let p = peer.prediction_at(w);
    assert_eq!(p.band_source, Prediction::BAND_PRIOR);
    assert!(!p.alarm_armed, "not armed while learning");
    let learning = peer.wait_calibration(Duration::from_secs(10), |c| {
        c.state == Calibration::STATE_LEARNING
    });
    assert_eq!(learning.samples_needed, 300);

    // Commissioning: one healthy run (401 pairs) → a calibration in the background.
    let run = healthy_run(1);
    peer.feed(&run);
    let c = peer.wait_calibration(Duration::from_secs(60), |c| {
        c.state == Calibration::STATE_CALIBRATED
    });
    assert!(c.calibration_id >= 2, "{c:?}");
    assert!(c.misfit > 0.8 && c.misfit < 1.3, "{c:?}");
    let e = &c.unknowns[0];
    assert_eq!(e.name, "excitation");
    assert!(e.q50 > 1.15 && e.q50 < 1.45, "{e:?}");
    let p = peer.prediction_at(w);
    assert_eq!(p.band_source, Prediction::BAND_CALIBRATED);
    assert_eq!(p.calibration_id, c.calibration_id);
    assert!(p.alarm_armed);
    assert_eq!(p.bounds_kind, Prediction::BOUNDS_QUANTILE);
    // The posterior goes out on the parameter topic, and into the file.
    let t0 = Instant::now();
    let exc = loop {
        if let Some(m) = drain(&peer.excitation).pop() {
            break m;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "no uncertain/excitation"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!((exc.scale - e.q50).abs() < 1e-12, "{exc:?} vs {e:?}");
    let store = CalibrationStore::from_json(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert!(store.current.is_some() && store.previous.is_none());

    // Nothing to restore yet: refused with the reason.
    let r = peer.call(&peer.restore);
    assert!(!r.success && r.message.contains("no previous"), "{r:?}");
    // After maintenance: start over; the prior band serves (not armed) until the new one.
    let r = peer.call(&peer.start);
    assert!(r.success, "{r:?}");
    peer.wait_calibration(Duration::from_secs(10), |c| {
        c.state == Calibration::STATE_LEARNING
    });
    // The prior band is rebuilt in the background (a fraction of a second).
    let t0 = Instant::now();
    let p = loop {
        let p = peer.prediction_at(w);
        if p.band_source == Prediction::BAND_PRIOR || t0.elapsed() > Duration::from_secs(10) {
            break p;
        }
    };
    assert_eq!(
        (p.band_source, p.alarm_armed),
        (Prediction::BAND_PRIOR, false)
    );
    peer.feed(&healthy_run(2));
    let c2 = peer.wait_calibration(Duration::from_secs(60), |x| {
        x.state == Calibration::STATE_CALIBRATED && x.calibration_id > c.calibration_id
    });
    // Restore the first: it serves again under a new id, and the file keeps the second.
    let r = peer.call(&peer.restore);
    assert!(r.success, "{r:?}");
    let c3 = peer.wait_calibration(Duration::from_secs(30), |x| {
        x.state == Calibration::STATE_CALIBRATED && x.calibration_id > c2.calibration_id
    });
    assert_eq!(c3.samples, c.samples);
    assert_eq!(
        c3.unknowns[0].q50, c.unknowns[0].q50,
        "the first calibration is back"
    );
    let store = CalibrationStore::from_json(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(
        store.previous.unwrap().summary[0].q50,
        c2.unknowns[0].q50,
        "the second is kept as the previous"
    );
    drop(peer);
    node.stop().unwrap();

    // A restart with the file serves the calibration from the first prediction on.
    let mut s2 = s;
    s2.calibration.commissioning = Commissioning::Off;
    let _node = start(62, s2, &cfg);
    let peer = CalPeer::new(62);
    let p = peer.prediction_at(w);
    assert_eq!(p.band_source, Prediction::BAND_CALIBRATED);
    assert!(p.alarm_armed);
    let c4 = peer.wait_calibration(Duration::from_secs(10), |x| {
        x.state == Calibration::STATE_CALIBRATED
    });
    assert_eq!(c4.unknowns[0].q50, c.unknowns[0].q50);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[ignore = "needs the ros-jazzy wheels, tests/interop/build_msgs.sh and DDS: run tests/interop/node.sh"]
fn rclpy_reads_the_calibration_and_starts_a_new_one() {
    // A calibration made offline (as `calibrate` makes it), served from the node's start.
    let cfg = config();
    let b = Bench::new(&cfg, &cfg, None, units::rpm(5500.0), units::rpm(6200.0)).unwrap();
    let o = b.calibrate(&healthy_run(3), 3).unwrap();
    assert!(o.accepted());
    let dir = std::env::temp_dir().join(format!("gearbox_rclpy_cal_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("calibration.json");
    let mut store = CalibrationStore::default();
    store.push(o.stored.clone());
    std::fs::write(&file, store.to_json()).unwrap();
    let mut s = NodeSettings {
        diagnostics_period: 0.2,
        ..Default::default()
    };
    s.calibration.uncalibrated_alarm = UncalibratedAlarm::Disarmed;
    s.calibration.file = file.display().to_string();
    let domain = 63;
    let _node = start(domain, s, &cfg);
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/interop/rclpy_calibration.py"
    );
    let out = super::rclpy_json(script, domain, &[]);
    let line = out.as_str();
    let v: serde_json::Value = serde_json::from_str(line).unwrap();
    assert_eq!(
        v["unknowns"],
        serde_json::json!([
            "excitation",
            "mesh_stiffness",
            "bearing_stiffness",
            "bearing_damping",
            "noise"
        ])
    );
    assert_eq!(
        v["excitation_q50"].as_f64().unwrap(),
        o.stored.summary[0].q50,
        "the stored calibration, bit for bit"
    );
    assert_eq!(v["start_success"], true, "{line}");
    assert_eq!(v["learning_samples_needed"].as_u64(), Some(300));
    assert_eq!(v["prior_alarm_armed"], false);
    assert_eq!(v["prior_calibration_id"].as_u64(), Some(0));
    assert_eq!(
        v["commissioning_while_learning"], "learn",
        "ros2 param get after calibration/start"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
