//! Benchmark (not a test): speed in → prediction out over loopback DDS at 1 kHz, and the time from
//! a parameter-topic update to the first prediction from the new surrogate.
//!
//! Starts DDS, so run it inside a private network namespace:
//! `unshare --net sh -c 'ip link set lo up; exec cargo bench --bench node_latency'`
//! `GEARBOX_BENCH_SECS` sets the duration (default 60 s). The surrogate is the real one
//! (`RotorBandBuilder` of the built-in configuration: per-speed PCE bands over the refined grid);
//! the rebuild is timed both through the node (update → first prediction of the new surrogate)
//! and directly (median of a few `build` calls).
//! Then a calibration in the background: the node (learning) is fed one healthy run-up of a
//! plant 30 % above its model, and the 1 kHz latency is measured again while the calibration
//! runs on the worker's low-priority thread.
//! Goals: p99 ≤ 2 ms, no drops on reliable QoS, rebuild ≤ 1 s, p99 ≤ 2 ms during a calibration.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use gearbox_monitor::calibration::CalibrationOptions;
use gearbox_monitor::config::node::{Commissioning, NodeSettings};
use gearbox_monitor::config::Config;
use gearbox_monitor::host::{self, types};
use gearbox_monitor::msgs::{Calibration, Float64, Header, Prediction, UncertainParameter};
use gearbox_monitor::node::launch::launch;
use gearbox_monitor::node::rotor::RotorNodeBuilder;
use gearbox_monitor::ros_args::{DiscoveryRange, RosArgs, RosEnv};
use gearbox_monitor::surrogate::RotorBandBuilder;
use gearbox_monitor::telemetry::plant::TrueParameters;
use gearbox_monitor::telemetry::Signal;
use gearbox_monitor::validation::{paper_profile, Bench, Run};
use ros2_client::{Name, NodeName, NodeOptions, Publisher, Subscription};

/// Publishes speeds at 1 kHz for `secs` (sample i carries 100 + base + i·1e-3 rad/s, so each
/// prediction names its sample) and returns the (send time since the start [s], latency [ms]) of
/// the predictions received.
fn latency_run(
    speed: &Publisher<Float64>,
    pred: &Subscription<Prediction>,
    secs: f64,
    base: f64,
    mut also: impl FnMut(),
) -> (usize, Vec<(f64, f64)>) {
    let n = (secs * 1000.0) as usize;
    let mut sent = vec![None::<Instant>; n];
    let mut lat = Vec::with_capacity(n);
    let start = Instant::now();
    let mut i = 0;
    while i < n || start.elapsed().as_secs_f64() < secs + 0.5 {
        let due = start + Duration::from_micros(1000 * i as u64);
        if i < n && Instant::now() >= due {
            sent[i] = Some(Instant::now());
            speed
                .publish(Float64 {
                    data: 100.0 + base + i as f64 * 1e-3,
                })
                .unwrap();
            i += 1;
        }
        while let Ok(Some((p, _))) = pred.take() {
            let k = ((p.shaft_speed - 100.0 - base) * 1e3).round();
            if k >= 0.0 {
                if let Some(Some(t)) = sent.get(k as usize) {
                    lat.push((
                        t.duration_since(start).as_secs_f64(),
                        t.elapsed().as_secs_f64() * 1e3,
                    ));
                }
            }
        }
        also();
        std::thread::sleep(Duration::from_micros(100)); // no busy-wait: leave the cores to the node
    }
    (n, lat)
}

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

fn main() {
    let secs: f64 = std::env::var("GEARBOX_BENCH_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    let t_b = Instant::now();
    let builder = Arc::new(RotorBandBuilder::from_config(&Config::default_builtin()).unwrap());
    println!(
        "surrogate: from_config {:.1} ms, {} grid speeds",
        t_b.elapsed().as_secs_f64() * 1e3,
        builder.base_grid().len()
    );
    let mut builds: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            builder.build(&builder.configured()).unwrap();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    println!(
        "surrogate: build (direct, 5 runs) median {:.1} ms",
        pct(&mut builds, 0.5)
    );
    let mut settings = NodeSettings {
        monitored_node: builder.monitored_node() as u32,
        ..NodeSettings::default()
    };
    // Learning from the start; only the last phase publishes measurements.
    settings.calibration.commissioning = Commissioning::Learn;
    let mut cfg = Config::default_builtin();
    cfg.calibration.data.min_samples = 300;
    let domain = 77;
    let env: HashMap<String, String> = [
        ("ROS_DOMAIN_ID".to_string(), domain.to_string()),
        ("ROS_LOCALHOST_ONLY".to_string(), "1".to_string()),
    ]
    .into();
    let l = launch(settings, &RosArgs::default(), &[], &env)
        .unwrap()
        .with_calibration(cfg.calibration);
    let node_builder = RotorNodeBuilder {
        builder: RotorBandBuilder::from_config(&cfg).unwrap(),
        calibration: CalibrationOptions::from_config(&cfg.calibration),
        channels: Vec::new(),
    };
    let node_thread = host::NodeThread::spawn(l, Arc::new(node_builder)).unwrap();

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
    let t = node
        .create_topic(&Name::parse("/shaft_speed").unwrap(), types::float64(), &q)
        .unwrap();
    let speed = node
        .create_publisher::<Float64>(&t, Some(q.clone()))
        .unwrap();
    let t = node
        .create_topic(
            &Name::parse("/gearbox_monitor/prediction").unwrap(),
            types::ours("Prediction"),
            &q,
        )
        .unwrap();
    let pred = node
        .create_subscription::<Prediction>(&t, Some(q.clone()))
        .unwrap();
    let lq = host::latched_qos();
    let t = node
        .create_topic(
            &Name::parse("/uncertain/mesh_stiffness").unwrap(),
            types::ours("UncertainParameter"),
            &lq,
        )
        .unwrap();
    let mesh = node
        .create_publisher::<UncertainParameter>(&t, Some(lq))
        .unwrap();

    // Warm up until matched.
    let t0 = Instant::now();
    loop {
        speed.publish(Float64 { data: 1.0 }).unwrap();
        std::thread::sleep(Duration::from_millis(10));
        if pred.take().ok().flatten().is_some() {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(20), "no match");
    }
    std::thread::sleep(Duration::from_millis(200));
    while pred.take().ok().flatten().is_some() {}

    let (n, lat) = latency_run(&speed, &pred, secs, 0.0, || {});
    let mut lat: Vec<f64> = lat.into_iter().map(|l| l.1).collect();
    let got = lat.len();
    let (p50, p99, max) = (pct(&mut lat, 0.5), pct(&mut lat, 0.99), pct(&mut lat, 1.0));
    println!("latency over {secs} s at 1 kHz: {got}/{n} predictions, drops {}, p50 {p50:.3} ms, p99 {p99:.3} ms, max {max:.3} ms", n - got);

    // Rebuild: parameter update → first prediction from the new surrogate.
    let t_up = Instant::now();
    mesh.publish(UncertainParameter {
        header: Header::default(),
        scale: 1.1,
        deviation: 0.1,
    })
    .unwrap();
    let mut seen = None;
    while t_up.elapsed() < Duration::from_secs(10) && seen.is_none() {
        speed.publish(Float64 { data: 620.0 }).unwrap();
        std::thread::sleep(Duration::from_micros(500));
        while let Ok(Some((p, _))) = pred.take() {
            if p.surrogate_id == 2 && seen.is_none() {
                seen = Some(t_up.elapsed().as_secs_f64() * 1e3);
            }
        }
    }
    match seen {
        Some(ms) => {
            println!("rebuild (real PCE): update → first new prediction {ms:.1} ms")
        }
        None => println!("rebuild: no new surrogate within 10 s"),
    }

    // A calibration in the background: one healthy run-up (401 pairs at ~1 kHz) starts it; the
    // 1 kHz latency is measured while it runs.
    let t = node
        .create_topic(
            &Name::parse("/vibration/measured").unwrap(),
            types::float64(),
            &q,
        )
        .unwrap();
    let measured = node
        .create_publisher::<Float64>(&t, Some(q.clone()))
        .unwrap();
    let t = node
        .create_topic(
            &Name::parse("/gearbox_monitor/calibration").unwrap(),
            types::ours("Calibration"),
            &host::latched_qos(),
        )
        .unwrap();
    let cal = node
        .create_subscription::<Calibration>(&t, Some(host::latched_qos()))
        .unwrap();
    let plant = Bench::new(&cfg, &cfg, None, 580.0, 650.0).unwrap();
    let samples = plant
        .simulate(&Run::healthy(
            TrueParameters {
                excitation: 1.3,
                mesh_stiffness: 1.0,
                bearing_stiffness: 0.97,
                bearing_damping: 1.03,
            },
            paper_profile(16.0),
            1,
        ))
        .unwrap();
    while cal.take().ok().flatten().is_some() {}
    for s in &samples {
        let m = Float64 { data: s.value };
        match s.signal {
            Signal::Speed => speed.publish(m).unwrap(),
            Signal::Measured => {
                measured.publish(m).unwrap();
                std::thread::sleep(Duration::from_micros(1000));
            }
        }
    }
    let t_fed = Instant::now();
    let mut calibrated_at = None;
    let mut calibrating_seen = false;
    let mut message = String::new();
    let window = secs.min(10.0);
    let t_window = Instant::now();
    let mut in_force_at = None;
    let (n2, lat2) = latency_run(&speed, &pred, window, 1000.0, || {
        while let Ok(Some((c, _))) = cal.take() {
            calibrating_seen |= c.state == Calibration::STATE_CALIBRATING;
            if c.state == Calibration::STATE_CALIBRATED && calibrated_at.is_none() {
                calibrated_at = Some(t_fed.elapsed().as_secs_f64());
                in_force_at = Some(t_window.elapsed().as_secs_f64());
                message = c.message.clone();
            }
        }
    });
    let got2 = lat2.len();
    // The samples sent while the calibration ran (before its result was in force).
    let until = in_force_at.unwrap_or(window);
    let mut during: Vec<f64> = lat2.iter().filter(|l| l.0 < until).map(|l| l.1).collect();
    let mut all: Vec<f64> = lat2.iter().map(|l| l.1).collect();
    println!(
        "latency while the calibration ran ({} samples in {until:.2} s at 1 kHz): p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms; whole {window} s window: {got2}/{n2} predictions, drops {}, p99 {:.3} ms",
        during.len(),
        pct(&mut during, 0.5),
        pct(&mut during, 0.99),
        pct(&mut during, 1.0),
        n2 - got2,
        pct(&mut all, 0.99),
    );
    match calibrated_at {
        Some(t) => println!(
            "calibration: started {}, in force {t:.2} s after the data were fed ({message})",
            if calibrating_seen {
                "(seen)"
            } else {
                "(before the window)"
            }
        ),
        None => println!("calibration: not finished within the {window} s window"),
    }
    node_thread.stop().unwrap();
}
