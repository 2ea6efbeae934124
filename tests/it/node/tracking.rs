//! The tracked channels over DDS: a peer publishes raw waveforms of two sensors (25.6 kHz) and the
//! keyphasor; the node publishes, per channel, the tracked vector on `~/<channel>/tracked` and its
//! band on `~/<channel>/prediction`, which must match the truth of the synthetic signal.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use gearbox_monitor::calibration::CalibrationOptions;
use gearbox_monitor::host::{self, types};
use gearbox_monitor::msgs::*;
use gearbox_monitor::node::launch::launch;
use gearbox_monitor::node::rotor::RotorNodeBuilder;
use gearbox_monitor::ros_args::RosArgs;
use gearbox_monitor::surrogate::RotorBandBuilder;
use ros2_client::{Name, Publisher, Subscription};

use super::drain;
use crate::tracking::{channel, record, setup, waveform, T0};

#[test]
#[ignore = "starts DDS: run inside `unshare --net` (tests/interop/node.sh)"]
fn waveforms_over_dds_give_each_channel_its_tracked_vector_and_band() {
    let domain = 64;
    let s = setup();
    let cfg = &s.cfg;
    let (i1, _) = channel(cfg, "order1_x");
    let (im, _) = channel(cfg, "mesh_x");
    let probe = record(s.models[i1].clone(), 1.0, 2.0, |_| 1.0, 25_600.0, 5);
    let accel = record(s.models[im].clone(), 46.0, 1.0, |_| 1.0, 25_600.0, 6);

    let b = RotorBandBuilder::from_config(cfg).unwrap();
    let mut settings = cfg.node.clone();
    settings.monitored_node = b.monitored_node() as u32;
    let env: HashMap<String, String> = [
        ("ROS_DOMAIN_ID".to_string(), domain.to_string()),
        ("ROS_LOCALHOST_ONLY".to_string(), "1".to_string()),
    ]
    .into();
    let l = launch(settings, &RosArgs::default(), &[], &env)
        .unwrap()
        .with_tracking(cfg.tracking.clone());
    let builder = RotorNodeBuilder {
        builder: b,
        calibration: CalibrationOptions::from_config(&cfg.calibration),
        channels: RotorNodeBuilder::tracked_channels(cfg).unwrap(),
    };
    let _node = host::NodeThread::spawn(l, Arc::new(builder)).unwrap();

    let (_ctx, mut node) = super::peer_node(domain, "waveform_peer");
    let reliable = host::reliable_qos(1000);
    let topic = |name: &str, ty: &str| {
        node.create_topic(&Name::parse(name).unwrap(), types::ours(ty), &reliable)
            .unwrap()
    };
    let (tw, tk) = (
        topic("/vibration/waveform", "Waveform"),
        topic("/keyphasor", "Keyphasor"),
    );
    let tracked_topics: Vec<_> = [i1, im]
        .iter()
        .map(|&i| {
            (
                topic(
                    &format!("/gearbox_monitor/{}/tracked", s.infos[i].name),
                    "OrderTrack",
                ),
                topic(
                    &format!("/gearbox_monitor/{}/prediction", s.infos[i].name),
                    "Prediction",
                ),
            )
        })
        .collect();
    let wave: Publisher<Waveform> = node.create_publisher(&tw, Some(reliable.clone())).unwrap();
    let keyphasor: Publisher<Keyphasor> =
        node.create_publisher(&tk, Some(reliable.clone())).unwrap();
    let subs: Vec<(Subscription<OrderTrack>, Subscription<Prediction>)> = tracked_topics
        .iter()
        .map(|(t, p)| {
            (
                node.create_subscription(t, Some(reliable.clone())).unwrap(),
                node.create_subscription(p, Some(reliable.clone())).unwrap(),
            )
        })
        .collect();
    std::thread::sleep(Duration::from_secs(2)); // discovery

    let mut tracks: Vec<Vec<OrderTrack>> = vec![Vec::new(), Vec::new()];
    let mut predictions: Vec<Vec<Prediction>> = vec![Vec::new(), Vec::new()];
    let collect = |tracks: &mut Vec<Vec<OrderTrack>>, predictions: &mut Vec<Vec<Prediction>>| {
        for (k, (t, p)) in subs.iter().enumerate() {
            tracks[k].extend(drain(t));
            predictions[k].extend(drain(p));
        }
    };
    // 6 s of the run-up in 100 ms messages, published at twice real time.
    for step in 0..60 {
        let (a, b) = (step as f64 * 0.1, (step + 1) as f64 * 0.1);
        let pulses: Vec<Time> = probe
            .pulses
            .iter()
            .filter(|&&t| t >= a && t < b)
            .map(|t| Time::from_secs_f64(T0 + t))
            .collect();
        keyphasor
            .publish(Keyphasor {
                header: Header::default(),
                pulses,
            })
            .unwrap();
        for (i, sensor, r) in [(i1, "probe_x", &probe), (im, "accel_x", &accel)] {
            let (n0, n1) = ((a * 25_600.0) as usize, (b * 25_600.0) as usize);
            wave.publish(waveform(
                &s.infos[i],
                sensor,
                25_600.0,
                a,
                &r.samples[n0..n1],
            ))
            .unwrap();
        }
        std::thread::sleep(Duration::from_millis(50));
        collect(&mut tracks, &mut predictions);
    }
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(5) && tracks.iter().any(|t| t.len() < 60) {
        std::thread::sleep(Duration::from_millis(50));
        collect(&mut tracks, &mut predictions);
    }
    for (k, &ch) in [i1, im].iter().enumerate() {
        let info = &s.infos[ch];
        // ≈ 95 revolutions a second, a block every 8: ≈ 70 in 6 s.
        assert!(
            tracks[k].len() >= 60,
            "{}: {} tracked blocks",
            info.name,
            tracks[k].len()
        );
        assert_eq!(predictions[k].len(), tracks[k].len(), "{}", info.name);
        let mut worst: f64 = 0.0;
        for (t, p) in tracks[k].iter().zip(&predictions[k]) {
            assert_eq!(
                (t.channel.as_str(), t.order),
                (info.name.as_str(), info.order)
            );
            assert_eq!(
                (p.channel.as_str(), p.order),
                (info.name.as_str(), info.order)
            );
            assert_eq!(p.quantity, info.quantity.code());
            assert!(t.has_phase && p.in_range);
            assert_eq!(p.shaft_speed, t.shaft_speed);
            let truth = s.models[ch].predict(t.shaft_speed).mean;
            worst = worst.max((t.amplitude - truth).abs() / truth);
            assert!(p.lower <= truth && truth <= p.upper);
        }
        eprintln!(
            "{}: {} blocks over DDS, worst amplitude error {:.3} %",
            info.name,
            tracks[k].len(),
            100.0 * worst
        );
        assert!(worst < 0.02, "{}: worst amplitude error {worst}", info.name);
    }
    // Each channel's early warning on its own latched topic: a subscriber that joins now gets
    // the state in force (still learning the residuals' correlation after ~70 blocks).
    let latched = host::latched_qos();
    for &ch in &[i1, im] {
        let name = &s.infos[ch].name;
        let t = node
            .create_topic(
                &Name::parse(&format!("/gearbox_monitor/{name}/alert")).unwrap(),
                types::ours("Alert"),
                &latched,
            )
            .unwrap();
        let sub: Subscription<Alert> = node.create_subscription(&t, Some(latched.clone())).unwrap();
        let t0 = Instant::now();
        let mut got = Vec::new();
        while got.is_empty() && t0.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(50));
            got.extend(drain(&sub));
        }
        let a = got
            .last()
            .unwrap_or_else(|| panic!("{name}: no ~/{name}/alert"));
        assert_eq!(&a.channel, name);
        assert_eq!(a.state, Alert::STATE_NONE, "{a:?}");
        assert!(
            [Alert::DECISION_LEARNING, Alert::DECISION_EVALUATED].contains(&a.decision),
            "{a:?}"
        );
        let h = cfg.node.detection.threshold();
        assert!(
            (a.threshold - h).abs() < 1e-9,
            "{} against {h}",
            a.threshold
        );
        // The vector test (the blocks have a phase) on its own latched topic: still learning its
        // baseline after ~70 of its 250 blocks, nothing raised, no baseline yet; each component's
        // threshold is the one for twice the interval.
        let t = node
            .create_topic(
                &Name::parse(&format!("/gearbox_monitor/{name}/vector_alert")).unwrap(),
                types::ours("VectorAlert"),
                &latched,
            )
            .unwrap();
        let sub: Subscription<VectorAlert> =
            node.create_subscription(&t, Some(latched.clone())).unwrap();
        let t0 = Instant::now();
        let mut got = Vec::new();
        while got.is_empty() && t0.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(50));
            got.extend(drain(&sub));
        }
        let v = got
            .last()
            .unwrap_or_else(|| panic!("{name}: no ~/{name}/vector_alert"));
        assert_eq!(&v.channel, name);
        assert_eq!(v.decision, VectorAlert::DECISION_LEARNING, "{v:?}");
        assert_eq!(
            (v.amplitude_state, v.phase_state),
            (VectorAlert::AMPLITUDE_NONE, VectorAlert::PHASE_NONE)
        );
        assert!(
            v.baseline_amplitude.is_nan() && v.amplitude_change.is_nan(),
            "{v:?}"
        );
        let d = cfg.node.detection;
        let h2 = gearbox_monitor::detection::threshold_for_run_length(
            2.0 * d.false_alarm_interval * d.sample_rate,
            d.reference(),
        );
        assert!(
            (v.threshold - h2).abs() < 1e-9 && h2 > h,
            "{} against {h2}",
            v.threshold
        );
    }
}
