//! Benchmark (not a test): does the early warning (and the diagnosis behind it) cost the node
//! anything a user would see? Two nodes in this process on the same loopback DDS, one with
//! `detection` and `diagnosis` enabled (the default), one with both disabled, are fed the same
//! 1 kHz stream of shaft speeds and healthy measurements (in the paper's range, on the prior band's
//! mean with 2 % noise); the latency from each speed to each node's prediction is measured in the
//! same run, side by side, and their ratio printed.
//!
//! Starts DDS, so run it inside a private network namespace:
//! `unshare --net sh -c 'ip link set lo up; exec cargo bench --bench node_detection_cost'`
//! `GEARBOX_BENCH_SECS` sets the duration (default 30 s).

use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use gearbox_monitor::calibration::CalibrationOptions;
use gearbox_monitor::config::node::NodeSettings;
use gearbox_monitor::config::Config;
use gearbox_monitor::host::{self, types};
use gearbox_monitor::msgs::{Alert, Float64, Prediction};
use gearbox_monitor::node::launch::launch;
use gearbox_monitor::node::rotor::RotorNodeBuilder;
use gearbox_monitor::ros_args::{DiscoveryRange, RosArgs, RosEnv};
use gearbox_monitor::surrogate::RotorBandBuilder;
use ros2_client::{Name, NodeName, NodeOptions, Subscription};

const BASE: f64 = 620.0;
const STEP: f64 = 1e-4;

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

/// The latencies [ms] of the predictions on `pred` whose speed names a sent sample.
fn drain(pred: &Subscription<Prediction>, sent: &[Option<Instant>], out: &mut Vec<f64>) {
    while let Ok(Some((p, _))) = pred.take() {
        let k = ((p.shaft_speed - BASE) / STEP).round();
        if k >= 0.0 {
            if let Some(Some(t)) = sent.get(k as usize) {
                out.push(t.elapsed().as_secs_f64() * 1e3);
            }
        }
    }
}

fn main() {
    let secs: f64 = std::env::var("GEARBOX_BENCH_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(30.0);
    // The node started first is served first by the stream (p50 up to 25 % apart either way), so
    // each order runs for half the time and the ratios are their geometric means.
    let a = round(true, secs / 2.0, 78);
    let b = round(false, secs / 2.0, 79);
    println!(
        "both orders: ratio on/off p50 {:.3}, p99 {:.3} (geometric means)",
        (a[0] / a[2] * b[0] / b[2]).sqrt(),
        (a[1] / a[3] * b[1] / b[3]).sqrt()
    );
}

/// One run of `secs` with the detecting node started first if `on_first`, on DDS domain
/// `domain`: p50 and p99 [ms] of the detecting node, then of the plain one.
fn round(on_first: bool, secs: f64, domain: u16) -> [f64; 4] {
    let cfg = Config::default_builtin();
    let builder = RotorBandBuilder::from_config(&cfg).unwrap();
    let band = builder.build(&builder.configured()).unwrap();
    let env: HashMap<String, String> = [
        ("ROS_DOMAIN_ID".to_string(), domain.to_string()),
        ("ROS_LOCALHOST_ONLY".to_string(), "1".to_string()),
    ]
    .into();
    let spawn = |name: &str, detect: bool| {
        let mut settings = NodeSettings {
            node_name: name.to_string(),
            monitored_node: builder.monitored_node() as u32,
            ..NodeSettings::default()
        };
        settings.detection.enabled = detect;
        settings.diagnosis.enabled = detect;
        let l = launch(settings, &RosArgs::default(), &[], &env).unwrap();
        let nb = RotorNodeBuilder {
            builder: RotorBandBuilder::from_config(&cfg).unwrap(),
            calibration: CalibrationOptions::from_config(&cfg.calibration),
            channels: Vec::new(),
        };
        host::NodeThread::spawn(l, Arc::new(nb)).unwrap()
    };
    let (on, off) = if on_first {
        let on = spawn("monitor_detecting", true);
        (on, spawn("monitor_plain", false))
    } else {
        let off = spawn("monitor_plain", false);
        (spawn("monitor_detecting", true), off)
    };

    let ctx = host::context(&RosEnv {
        domain_id: domain,
        discovery_range: DiscoveryRange::Localhost,
        static_peers: Vec::new(),
    })
    .unwrap();
    let mut node = ctx
        .new_node(
            NodeName::new("/", "bench_peer").unwrap(),
            NodeOptions::new().enable_rosout(false),
        )
        .unwrap();
    let q = host::reliable_qos(1000);
    let topic = |node: &mut ros2_client::Node, name: &str, ty| {
        node.create_topic(&Name::parse(name).unwrap(), ty, &q)
            .unwrap()
    };
    let t = topic(&mut node, "/shaft_speed", types::float64());
    let speed = node
        .create_publisher::<Float64>(&t, Some(q.clone()))
        .unwrap();
    let t = topic(&mut node, "/vibration/measured", types::float64());
    let measured = node
        .create_publisher::<Float64>(&t, Some(q.clone()))
        .unwrap();
    let mut sub = |name: &str| {
        let t = topic(&mut node, name, types::ours("Prediction"));
        node.create_subscription::<Prediction>(&t, Some(q.clone()))
            .unwrap()
    };
    let pred_on = sub("/monitor_detecting/prediction");
    let pred_off = sub("/monitor_plain/prediction");
    let lq = host::latched_qos();
    let mut alerts = |name: &str| {
        let t = node
            .create_topic(&Name::parse(name).unwrap(), types::ours("Alert"), &lq)
            .unwrap();
        node.create_subscription::<Alert>(&t, Some(lq.clone()))
            .unwrap()
    };
    let alert_on = alerts("/monitor_detecting/alert");
    let alert_off = alerts("/monitor_plain/alert");

    // Warm up until both answer.
    let t0 = Instant::now();
    let (mut a, mut b) = (false, false);
    while !(a && b) {
        speed.publish(Float64 { data: BASE }).unwrap();
        std::thread::sleep(Duration::from_millis(10));
        a |= pred_on.take().ok().flatten().is_some();
        b |= pred_off.take().ok().flatten().is_some();
        assert!(t0.elapsed() < Duration::from_secs(20), "no match");
    }
    std::thread::sleep(Duration::from_millis(300));
    while pred_on.take().ok().flatten().is_some() || pred_off.take().ok().flatten().is_some() {}

    // Healthy measurements on the band's mean: a deterministic 2 % noise from a LCG.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut noise = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        // Sum of 4 uniforms ≈ a normal (variance 4/12).
        let u: f64 = (0..4)
            .map(|k| ((state >> (16 * k)) & 0xffff) as f64 / 65535.0)
            .sum();
        (u - 2.0) / (4.0f64 / 12.0).sqrt()
    };
    let n = (secs * 1000.0) as usize;
    let mut sent = vec![None::<Instant>; n];
    let (mut lat_on, mut lat_off) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let start = Instant::now();
    let mut i = 0;
    while i < n || start.elapsed().as_secs_f64() < secs + 0.5 {
        let due = start + Duration::from_micros(1000 * i as u64);
        if i < n && Instant::now() >= due {
            let w = BASE + i as f64 * STEP;
            sent[i] = Some(Instant::now());
            speed.publish(Float64 { data: w }).unwrap();
            let y = band.query(w).map_or(1e-6, |b| b.mean) * (0.02 * noise()).exp();
            measured.publish(Float64 { data: y }).unwrap();
            i += 1;
        }
        drain(&pred_on, &sent, &mut lat_on);
        drain(&pred_off, &sent, &mut lat_off);
        std::thread::sleep(Duration::from_micros(100));
    }
    let report = |name: &str, v: &mut Vec<f64>| {
        let got = v.len();
        let (p50, p99, max) = (pct(v, 0.5), pct(v, 0.99), pct(v, 1.0));
        println!(
            "{name}: {got}/{n} predictions, p50 {p50:.3} ms, p99 {p99:.3} ms, max {max:.3} ms"
        );
        (p50, p99)
    };
    println!(
        "{secs} s at 1 kHz, speeds and healthy measurements, two nodes side by side ({} started first):",
        if on_first { "the detecting node" } else { "the plain node" }
    );
    let (p50_on, p99_on) = report("  detection and diagnosis on ", &mut lat_on);
    let (p50_off, p99_off) = report("  detection and diagnosis off", &mut lat_off);
    println!(
        "  ratio on/off: p50 {:.3}, p99 {:.3}",
        p50_on / p50_off,
        p99_on / p99_off
    );
    // What each detector said last: the first must have evaluated every measurement.
    for (name, sub) in [("on", &alert_on), ("off", &alert_off)] {
        let mut last = None;
        while let Ok(Some((a, _))) = sub.take() {
            last = Some(a);
        }
        match last {
            Some(a) => println!(
                "  last alert of the node with detection {name}: decision {} ({}: evaluated, {}: disabled), residual {:+.2}, S+ {:.2}, S- {:.2}, h {:.2}",
                a.decision,
                Alert::DECISION_EVALUATED,
                Alert::DECISION_DISABLED,
                a.residual,
                a.statistic_up,
                a.statistic_down,
                a.threshold
            ),
            None => println!("  no alert message from the node with detection {name}"),
        }
    }
    on.stop().unwrap();
    off.stop().unwrap();
    [p50_on, p99_on, p50_off, p99_off]
}
