//! The node as a ROS 2 citizen (issue 12): time from `/clock` with `use_sim_time` (stamps, alarm
//! delays, and a replay driven by `/clock` against the offline replay), the latched alarm state a
//! late joiner receives, the `std_srvs/Trigger` acknowledge service, `/rosout` with levels — with
//! a Rust peer, and the same with rclpy (FastDDS) in `rclpy_citizen`. `#[ignore]`d: they start
//! DDS (tests/interop/node.sh runs them inside `unshare --net`).

use super::*;
use gearbox_monitor::alarm::State;
use gearbox_monitor::config::node::{MeasurementType, SpeedType};
use gearbox_monitor::sample::{Sample, Signal};
use gearbox_monitor::telemetry::replay::replay;

/// A peer that owns the time: `/clock`, stamped speed and measurement, and the node's outputs.
struct SimPeer {
    _node: ros2_client::Node,
    clock: Publisher<Clock>,
    speed: Publisher<Float64>,
    stamped_speed: Publisher<ShaftSpeed>,
    measured: Publisher<Measurement>,
    prediction: Subscription<Prediction>,
    alarm: Subscription<AlarmState>,
    _ctx: Context,
}

impl SimPeer {
    fn new(domain: u16, speed_type: SpeedType) -> Self {
        let (ctx, mut node) = peer_node(domain, &format!("sim_peer_{domain}"));
        let topic = |name: &str, ty, qos: &QosProfile| {
            node.create_topic(&Name::parse(name).unwrap(), ty, qos)
                .unwrap()
        };
        let reliable = host::reliable_qos(1000);
        let t_clock = topic("/clock", types::clock(), &reliable);
        // The speed topic carries one type per node; the unused publisher goes to a side topic.
        let (plain, stamped) = match speed_type {
            SpeedType::Float64 => ("/shaft_speed", "/unused_speed"),
            SpeedType::Stamped => ("/unused_speed", "/shaft_speed"),
        };
        let t_speed = topic(plain, types::float64(), &reliable);
        let t_stamped = topic(stamped, types::ours("ShaftSpeed"), &reliable);
        let t_meas = topic("/vibration/measured", types::ours("Measurement"), &reliable);
        let t_pred = topic(
            "/gearbox_monitor/prediction",
            types::ours("Prediction"),
            &reliable,
        );
        let t_alarm = topic(
            "/gearbox_monitor/alarm",
            types::ours("AlarmState"),
            &host::latched_qos(),
        );
        SimPeer {
            clock: node
                .create_publisher(&t_clock, Some(reliable.clone()))
                .unwrap(),
            speed: node
                .create_publisher(&t_speed, Some(reliable.clone()))
                .unwrap(),
            stamped_speed: node
                .create_publisher(&t_stamped, Some(reliable.clone()))
                .unwrap(),
            measured: node
                .create_publisher(&t_meas, Some(reliable.clone()))
                .unwrap(),
            prediction: node.create_subscription(&t_pred, Some(reliable)).unwrap(),
            alarm: node
                .create_subscription(&t_alarm, Some(host::latched_qos()))
                .unwrap(),
            _node: node,
            _ctx: ctx,
        }
    }

    fn tick(&self, t: f64) {
        self.clock
            .publish(Clock {
                clock: Time::from_secs_f64(t),
            })
            .unwrap();
    }
}

/// Sim time, and the stamped measurement the [`SimPeer`] publishes.
fn sim_settings() -> NodeSettings {
    NodeSettings {
        use_sim_time: true,
        measurement_type: MeasurementType::Stamped,
        ..fast_settings()
    }
}

/// The `~/alarm` states a late joiner receives within `wait`.
fn late_joiner(domain: u16, wait: Duration) -> Vec<AlarmState> {
    late_joiner_of(domain, "/gearbox_monitor/alarm", "AlarmState", wait)
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn sim_time_stamps_predictions_and_runs_the_alarm_delays() {
    let mut s = sim_settings();
    s.alarm.on_delay = 2.0;
    let params = s.uncertain_params();
    let _node = NodeUnderTest::start(71, s, builder(0));
    let peer = SimPeer::new(71, SpeedType::Float64);
    let w = 600.0;
    // Predictions carry the /clock time, not the wall clock.
    let t0 = Instant::now();
    let p = loop {
        assert!(t0.elapsed() < T, "no prediction stamped with /clock");
        peer.tick(1000.0);
        std::thread::sleep(Duration::from_millis(5));
        peer.speed.publish(Float64 { data: w }).unwrap();
        std::thread::sleep(Duration::from_millis(15));
        if let Some(p) = drain(&peer.prediction)
            .into_iter()
            .find(|p| p.header.stamp.sec == 1000)
        {
            break p;
        }
    };
    assert_eq!(p.header.stamp, Time::from_secs_f64(1000.0));
    let threshold = oscillator(&params, 1).predict(w).upper * 1.1;
    // Exceed with the clock standing still for 1 s of wall time: the on-delay (2 s) does not
    // run, so the alarm stays PENDING.
    let feed = |ms: u64, clock: Option<(f64, f64)>| -> Vec<AlarmState> {
        let t0 = Instant::now();
        let mut t = clock.map_or(0.0, |c| c.0);
        let mut got = Vec::new();
        while t0.elapsed() < Duration::from_millis(ms) {
            if let Some((_, step)) = clock {
                t += step;
                peer.tick(t);
                std::thread::sleep(Duration::from_millis(2));
            }
            peer.speed.publish(Float64 { data: w }).unwrap();
            peer.measured
                .publish(Measurement {
                    header: Header::default(),
                    amplitude: 2.0 * threshold,
                })
                .unwrap();
            std::thread::sleep(Duration::from_millis(10));
            got.extend(drain(&peer.alarm));
        }
        got
    };
    let still = feed(1000, None);
    let states: Vec<u8> = still.iter().map(|a| a.state).collect();
    assert!(
        states.contains(&(State::Pending as u8)) && !states.contains(&(State::Active as u8)),
        "clock standing still: {states:?}"
    );
    // Now run the clock 0.05 s per ~12 ms of wall time: the alarm is raised after 2 s of /clock,
    // well before 2 s of wall time.
    let wall = Instant::now();
    let ran = feed(1500, Some((1000.0, 0.05)));
    let active = ran
        .iter()
        .find(|a| a.state == State::Active as u8)
        .expect("raised once /clock ran");
    let pending = still
        .iter()
        .find(|a| a.state == State::Pending as u8)
        .unwrap();
    let sim = active.header.stamp.as_secs_f64() - pending.header.stamp.as_secs_f64();
    assert!(
        (2.0..2.3).contains(&sim),
        "on-delay on /clock: {sim} s between PENDING and ACTIVE stamps"
    );
    assert!(
        wall.elapsed() < Duration::from_millis(1600),
        "raised on /clock time, not the wall clock"
    );
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn a_late_joiner_receives_exactly_the_current_alarm_state() {
    let mut s = fast_settings();
    s.alarm.on_delay = 0.2;
    s.alarm.off_delay = 0.2;
    s.alarm.latching = true;
    let params = s.uncertain_params();
    let _node = NodeUnderTest::start(72, s, builder(0));
    let peer = Peer::new(72);
    let w = 600.0;
    peer.wait_for_prediction(w, T);
    let threshold = oscillator(&params, 1).predict(w).upper * 1.1;
    // NORMAL → PENDING → ACTIVE → CLEARING → LATCHED within about two seconds, well inside
    // RustDDS's 6 s history cleaning.
    let mut seen = Vec::new();
    for (ms, m) in [(400, 0.5), (700, 2.0), (700, 0.5)] {
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_millis(ms) {
            peer.speed.publish(Float64 { data: w }).unwrap();
            peer.measured
                .publish(Float64 {
                    data: m * threshold,
                })
                .unwrap();
            std::thread::sleep(Duration::from_millis(10));
            seen.extend(drain(&peer.alarm));
        }
    }
    let states: Vec<u8> = seen.iter().map(|a| a.state).collect();
    assert!(
        states.len() >= 4 && states.last() == Some(&(State::Latched as u8)),
        "the states published: {states:?}"
    );
    // A live reader gets each state once (a writer per state delivered each twice).
    let mut ids: Vec<_> = seen
        .iter()
        .map(|a| (a.header.stamp.sec, a.header.stamp.nanosec, a.state))
        .collect();
    ids.dedup();
    assert_eq!(ids.len(), seen.len(), "a state received twice: {states:?}");
    let late = late_joiner(72, Duration::from_secs(2));
    let states: Vec<u8> = late.iter().map(|a| a.state).collect();
    assert_eq!(
        states,
        vec![State::Latched as u8],
        "a late joiner gets the state in force, once"
    );
    assert!(late[0].latched && late[0].asserted);
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn a_replay_driven_by_clock_gives_the_alarms_of_the_offline_replay() {
    let mut s = sim_settings();
    s.speed_type = SpeedType::Stamped;
    s.measurement_type = MeasurementType::Stamped;
    s.alarm.on_delay = 0.5;
    s.alarm.off_delay = 0.5;
    let params = s.uncertain_params();
    let model = oscillator(&params, 1);
    // A recording: a run-up 500 → 700 rad/s over 16 s at 50 Hz, the amplitude at half the
    // threshold but for two exceedances (1.3×) of 3 s and 0.3 s (too short for the on-delay).
    let dt = 0.02;
    let mut samples = Vec::new();
    for i in 0..800 {
        let t = i as f64 * dt;
        let w = 500.0 + 200.0 * t / 16.0;
        let factor = if (4.0..7.0).contains(&t) || (10.0..10.3).contains(&t) {
            1.3
        } else {
            0.5
        };
        samples.push(Sample {
            time: t,
            signal: Signal::Speed,
            value: w,
        });
        samples.push(Sample {
            time: t + 0.5 * dt,
            signal: Signal::Measured,
            value: factor * model.predict(w).upper * (1.0 + s.alarm.margin),
        });
    }
    let offline = replay(&samples, &model, &s);
    let expected: Vec<(State, f64)> = offline.alarms.iter().map(|a| (a.to, a.time)).collect();
    assert!(
        expected.len() >= 4,
        "the recording raises and clears: {expected:?}"
    );

    let _node = NodeUnderTest::start(73, s, builder(0));
    let peer = SimPeer::new(73, SpeedType::Stamped);
    let start = 5000.0;
    // Wait until the node answers a stamped speed (discovery).
    let t0 = Instant::now();
    loop {
        assert!(t0.elapsed() < T, "no prediction");
        peer.tick(start - 1.0);
        peer.stamped_speed
            .publish(ShaftSpeed {
                header: Header {
                    stamp: Time::from_secs_f64(start - 1.0),
                    frame_id: String::new(),
                },
                speed: 500.0,
            })
            .unwrap();
        std::thread::sleep(Duration::from_millis(20));
        if !drain(&peer.prediction).is_empty() {
            break;
        }
    }
    drain(&peer.alarm);
    // Play: /clock, then the stamped sample, in time order.
    let mut got = Vec::new();
    for smp in &samples {
        let t = start + smp.time;
        peer.tick(t);
        let header = Header {
            stamp: Time::from_secs_f64(t),
            frame_id: String::new(),
        };
        let sent = match smp.signal {
            Signal::Speed => peer
                .stamped_speed
                .publish(ShaftSpeed {
                    header,
                    speed: smp.value,
                })
                .is_ok(),
            Signal::Measured => peer
                .measured
                .publish(Measurement {
                    header,
                    amplitude: smp.value,
                })
                .is_ok(),
        };
        assert!(sent, "publishing sample at {t} s");
        // Lockstep on the speed samples: the next sample goes out once the node has answered
        // this one (the telemetry subscription is best-effort: a player far ahead of a loaded
        // node would lose samples, as a bag played too fast does).
        if smp.signal == Signal::Speed {
            let stamp = Time::from_secs_f64(t);
            let t1 = Instant::now();
            while !drain(&peer.prediction)
                .iter()
                .any(|p| p.header.stamp == stamp)
            {
                assert!(t1.elapsed() < T, "no prediction for the sample at {t} s");
                std::thread::sleep(Duration::from_micros(200));
            }
        } else {
            std::thread::sleep(Duration::from_millis(1));
        }
        got.extend(drain(&peer.alarm));
    }
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_millis(500) {
        got.extend(drain(&peer.alarm));
        std::thread::sleep(Duration::from_millis(20));
    }
    // The node publishes the alarm at every change of its message (a decision too); the
    // transitions are the changes of state.
    let mut node: Vec<(u8, f64)> = Vec::new();
    let mut state = State::Normal as u8;
    for a in &got {
        if a.state != state {
            node.push((a.state, a.header.stamp.as_secs_f64() - start));
            state = a.state;
        }
    }
    assert_eq!(
        node.iter().map(|a| a.0).collect::<Vec<_>>(),
        expected.iter().map(|e| e.0 as u8).collect::<Vec<_>>(),
        "the same alarm transitions: node {node:?}, offline {expected:?}"
    );
    for ((_, tn), (_, te)) in node.iter().zip(&expected) {
        assert!(
            (tn - te).abs() <= 2.0 * dt + 1e-6,
            "at the same times (within two samples): node {node:?}, offline {expected:?}"
        );
    }
}

#[test]
#[ignore = "needs the ros-jazzy wheels, tests/interop/build_msgs.sh and DDS: run tests/interop/node.sh"]
fn rclpy_citizen() {
    let domain = 74;
    let mut s = sim_settings();
    s.alarm.on_delay = 0.2;
    s.alarm.off_delay = 0.2;
    s.alarm.latching = true;
    let params = s.uncertain_params();
    let env: HashMap<String, String> = [
        ("ROS_DOMAIN_ID".to_string(), domain.to_string()),
        ("ROS_LOCALHOST_ONLY".to_string(), "1".to_string()),
    ]
    .into();
    let args =
        gearbox_monitor::ros_args::parse_ros_args(&["--log-level".to_string(), "warn".to_string()])
            .unwrap();
    let l = launch(s, &args, &[], &env).unwrap();
    let _node = host::NodeThread::spawn(l, builder(0)).unwrap();
    // Latch an alarm first, on /clock, from a Rust peer: NORMAL, PENDING, ACTIVE, CLEARING,
    // LATCHED within two seconds.
    let peer = SimPeer::new(domain, SpeedType::Float64);
    let w = 600.0;
    let threshold = oscillator(&params, 1).predict(w).upper * 1.1;
    let mut t = 100.0;
    let mut last = None;
    for (ms, m) in [(600, 0.5), (700, 2.0), (700, 0.5)] {
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_millis(ms) {
            t += 0.02;
            peer.tick(t);
            std::thread::sleep(Duration::from_millis(2));
            peer.speed.publish(Float64 { data: w }).unwrap();
            peer.measured
                .publish(Measurement {
                    header: Header::default(),
                    amplitude: m * threshold,
                })
                .unwrap();
            std::thread::sleep(Duration::from_millis(10));
            if let Some(a) = drain(&peer.alarm).pop() {
                last = Some(a.state);
            }
        }
    }
    assert_eq!(last, Some(State::Latched as u8));
    let out = rclpy_json(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/interop/rclpy_citizen.py"
        ),
        domain,
        &[("GM_SPEED", w.to_string())],
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // Late joiner: exactly the state in force.
    assert_eq!(
        v["late_states"],
        serde_json::json!([State::Latched as u8]),
        "{v}"
    );
    // Stamps follow rclpy's /clock.
    assert_eq!(
        v["prediction_stamp"],
        serde_json::json!([7000, 250_000_000]),
        "{v}"
    );
    // /rosout: the refused speed at WARN from this node; nothing below WARN (--log-level warn).
    assert_eq!(v["rosout_warn_from_node"], true, "{v}");
    assert_eq!(v["rosout_below_warn"], 0, "{v}");
    // ... naming the line that logged it, as rclcpp's macros do (not the logger's own file).
    let file = v["rosout_warn_file"].as_str().unwrap();
    assert!(
        file.starts_with("src/")
            && !file.ends_with("logger.rs")
            && v["rosout_warn_line"].as_u64() > Some(0),
        "{v}"
    );
    // The Trigger service acknowledged the latch, and the alarm went back to NORMAL.
    assert_eq!(v["ack_success"], true, "{v}");
    assert!(
        v["ack_message"].as_str().unwrap().contains("acknowledged"),
        "{v}"
    );
    assert_eq!(v["state_after_ack"], State::Normal as u8, "{v}");
    // One alarm writer in rmw's graph (`ros2 topic info`), each state received once live.
    assert_eq!(v["alarm_publishers"], 1, "{v}");
    assert_eq!(v["states_received_twice"], 0, "{v}");
}
