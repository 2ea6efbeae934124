//! Benchmark (not a test): raw waveforms through the node over loopback DDS. One 25.6 kHz
//! accelerometer stream (1X + 46X) and one 2.56 kHz proximity probe (1X + 2X), both in 100 ms
//! messages, and the keyphasor, paced in real time, into `gearbox_monitor run` (its own process,
//! the built-in configuration with its two tracked channels). Measures, over the run after a
//! warm-up:
//! - block-to-prediction latency: receipt of each `OrderTrack` minus the publication of the
//!   latest waveform message of its sensor (the message that completed the block);
//! - the node process's CPU (utime + stime from /proc), as a fraction of one core;
//! - its resident memory (VmRSS) every 10 s, flat or not.
//!
//! Starts DDS, so run it inside a private network namespace:
//! `unshare --net sh -c 'ip link set lo up; exec cargo bench --bench node_waveform'`
//! `GEARBOX_BENCH_SECS` sets the duration (default 60 s; the memory goal asks for 600).
//! `GEARBOX_BENCH_SENSOR=accel_x` (or `probe_x`) feeds that sensor alone.
//! Goals: p99 ≤ 5 ms, CPU < 20 % of one core, memory flat. Prints one JSON line.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use gearbox_monitor::config::Config;
use gearbox_monitor::host::{self, types};
use gearbox_monitor::msgs::{DiagnosticArray, Header, Keyphasor, OrderTrack, Time, Waveform};
use gearbox_monitor::response::rotor::RotorSetup;
use gearbox_monitor::ros_args::{DiscoveryRange, RosEnv};
use ros2_client::{Name, NodeName, NodeOptions, Publisher, Subscription};

const DOMAIN: u16 = 88;
/// Pinion speed: 6000 r/min, 100 revolutions a second [rad/s].
const OMEGA: f64 = 200.0 * std::f64::consts::PI;

fn proc_field(pid: u32, file: &str, key: &str) -> Option<f64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/{file}")).ok()?;
    if file == "stat" {
        // utime and stime are fields 14 and 15, after the parenthesised command name.
        let rest = text.rsplit_once(')')?.1;
        let f: Vec<&str> = rest.split_whitespace().collect();
        let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
        return Some(ticks / 100.0); // CLK_TCK = 100 on Linux [s]
    }
    text.lines()
        .find(|l| l.starts_with(key))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
}

fn pct(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

struct Node(Child);

impl Drop for Node {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn main() {
    // `GEARBOX_BENCH_SENSOR=accel_x|probe_x` feeds one sensor only (to tell their costs apart).
    let only_sensor = std::env::var("GEARBOX_BENCH_SENSOR").ok();
    let only = only_sensor.as_deref();
    let secs: f64 = std::env::var("GEARBOX_BENCH_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    let node = Node(
        Command::new(env!("CARGO_BIN_EXE_gearbox_monitor"))
            .arg("run")
            .env("ROS_DOMAIN_ID", DOMAIN.to_string())
            .env("ROS_LOCALHOST_ONLY", "1")
            .env("RUST_LOG", "error")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("gearbox_monitor run"),
    );
    let pid = node.0.id();
    let ctx = host::context(&RosEnv {
        domain_id: DOMAIN,
        discovery_range: DiscoveryRange::Localhost,
        static_peers: Vec::new(),
    })
    .unwrap();
    let mut peer = ctx
        .new_node(
            NodeName::new("/", "waveform_bench").unwrap(),
            NodeOptions::new().enable_rosout(false),
        )
        .unwrap();
    let q = host::reliable_qos(1000);
    let topic = |peer: &mut ros2_client::Node, name: &str, ty: &str| {
        peer.create_topic(&Name::parse(name).unwrap(), types::ours(ty), &q)
            .unwrap()
    };
    let tw = topic(&mut peer, "/vibration/waveform", "Waveform");
    let tk = topic(&mut peer, "/keyphasor", "Keyphasor");
    let t1 = topic(&mut peer, "/gearbox_monitor/order1_x/tracked", "OrderTrack");
    let t2 = topic(&mut peer, "/gearbox_monitor/mesh_x/tracked", "OrderTrack");
    let wave: Publisher<Waveform> = peer.create_publisher(&tw, Some(q.clone())).unwrap();
    let key: Publisher<Keyphasor> = peer.create_publisher(&tk, Some(q.clone())).unwrap();
    let subs: [Subscription<OrderTrack>; 2] = [
        peer.create_subscription(&t1, Some(q.clone())).unwrap(),
        peer.create_subscription(&t2, Some(q.clone())).unwrap(),
    ];
    let td = peer
        .create_topic(
            &Name::parse("/diagnostics").unwrap(),
            types::diagnostic_array(),
            &host::reliable_qos(10),
        )
        .unwrap();
    let diagnostics: Subscription<DiagnosticArray> = peer
        .create_subscription(&td, Some(host::reliable_qos(10)))
        .unwrap();
    // The node builds three surrogates before it is discovered; its first /diagnostics says it runs.
    let t_start = Instant::now();
    while !matches!(diagnostics.take(), Ok(Some(_))) {
        assert!(
            t_start.elapsed() < Duration::from_secs(180),
            "the node did not appear within 180 s"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    std::thread::sleep(Duration::from_secs(1));
    let startup = t_start.elapsed().as_secs_f64();

    let unix0 = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
        .floor();
    // Sensors: (name, node, quantity, rate [Hz], components (order, amplitude)).
    let sensors = [
        (
            "accel_x",
            Waveform::QUANTITY_ACCELERATION,
            25_600.0,
            [(1.0, 0.05), (46.0, 2.0)],
        ),
        (
            "probe_x",
            Waveform::QUANTITY_DISPLACEMENT,
            2_560.0,
            [(1.0, 2.0e-5), (2.0, 5.0e-6)],
        ),
    ];
    // The FE node of the built-in sensors (both watch node 11).
    let cfg = Config::default_builtin();
    let node_index = RotorSetup::for_channel(&cfg, &cfg.tracking.channels[0])
        .unwrap()
        .node as u32;
    let steps = (secs / 0.1) as usize;
    let warmup = 50; // the first 5 s
    let mut published: [Vec<Instant>; 2] = [Vec::new(), Vec::new()];
    let mut latency: Vec<f64> = Vec::new();
    // Per channel (order1_x, mesh_x) [ms].
    let mut by_channel: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    let mut blocks = [0usize; 2];
    let mut rss: Vec<(f64, f64)> = Vec::new();
    let mut cpu0 = None;
    let run0 = Instant::now();
    for step in 0..steps {
        let due = run0 + Duration::from_millis(100 * step as u64);
        while Instant::now() < due {
            for (k, s) in subs.iter().enumerate() {
                while let Ok(Some((_m, _))) = s.take() {
                    blocks[k] += 1;
                    if step > warmup {
                        // order1_x is the probe's (sensor 1), mesh_x the accelerometer's (0).
                        if let Some(t) = published[[1, 0][k]].last() {
                            let ms = t.elapsed().as_secs_f64() * 1e3;
                            latency.push(ms);
                            by_channel[k].push(ms);
                        }
                    }
                }
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        if step == warmup {
            cpu0 = proc_field(pid, "stat", "").map(|c| (c, Instant::now()));
        }
        if step % 100 == 0 {
            if let Some(kb) = proc_field(pid, "status", "VmRSS:") {
                rss.push((step as f64 * 0.1, kb / 1024.0));
            }
        }
        let (a, b) = (step as f64 * 0.1, (step + 1) as f64 * 0.1);
        // Pulses every 10 ms (θ = 2πk), sent with the block they end in.
        let pulses: Vec<Time> = ((a * 100.0).ceil() as u64..(b * 100.0).ceil() as u64)
            .map(|k| Time::from_secs_f64(unix0 + k as f64 * 0.01))
            .collect();
        key.publish(Keyphasor {
            header: Header::default(),
            pulses,
        })
        .unwrap();
        for (k, (name, quantity, rate, comps)) in sensors.iter().enumerate() {
            if only.is_some_and(|o| o != *name) {
                continue;
            }
            let n = (0.1 * rate) as usize;
            let samples: Vec<f64> = (0..n)
                .map(|i| {
                    let t = a + i as f64 / rate;
                    comps
                        .iter()
                        .map(|(o, amp)| amp * (o * OMEGA * t).cos())
                        .sum()
                })
                .collect();
            wave.publish(Waveform {
                header: Header {
                    stamp: Time::from_secs_f64(unix0 + a),
                    frame_id: String::new(),
                },
                sensor: name.to_string(),
                node: node_index,
                direction: Waveform::DIRECTION_X,
                quantity: *quantity,
                sample_rate: *rate,
                samples,
            })
            .unwrap();
            // Index 0: accelerometer (feeds mesh_x, subscription 1); 1: probe (order1_x, 0).
            published[k].push(Instant::now());
        }
    }
    let cpu = match (cpu0, proc_field(pid, "stat", "")) {
        (Some((c0, t0)), Some(c1)) => (c1 - c0) / t0.elapsed().as_secs_f64(),
        _ => f64::NAN,
    };
    if let Some(kb) = proc_field(pid, "status", "VmRSS:") {
        rss.push((secs, kb / 1024.0));
    }
    let expected = secs * 100.0 / 8.0; // a block every 8 revolutions
    let (p50, p99, max) = (
        pct(&mut latency, 0.5),
        pct(&mut latency, 0.99),
        pct(&mut latency, 1.0),
    );
    let p99_by_channel = [pct(&mut by_channel[0], 0.99), pct(&mut by_channel[1], 0.99)];
    let rss_first = rss
        .iter()
        .find(|(t, _)| *t >= 10.0)
        .map_or(f64::NAN, |r| r.1);
    let rss_last = rss.last().map_or(f64::NAN, |r| r.1);
    println!(
        "{{\"secs\": {secs}, \"startup_s\": {startup:.1}, \"blocks\": [{}, {}], \"blocks_expected_each\": {expected:.0}, \
         \"latency_ms\": {{\"p50\": {p50:.3}, \"p99\": {p99:.3}, \"max\": {max:.3}, \"n\": {}, \"p99_order1_x\": {:.3}, \"p99_mesh_x\": {:.3}}}, \
         \"cpu_fraction_of_one_core\": {cpu:.4}, \"rss_mb\": {{\"at_10s\": {rss_first:.1}, \"end\": {rss_last:.1}, \"series\": {:?}}}}}",
        blocks[0],
        blocks[1],
        latency.len(),
        p99_by_channel[0],
        p99_by_channel[1],
        rss.iter().map(|(t, m)| (t.round() as u64, (m * 10.0).round() / 10.0)).collect::<Vec<_>>()
    );
}
