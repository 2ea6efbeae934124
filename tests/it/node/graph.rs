//! Endpoints that a node no longer needs leave DDS and the ROS graph (issue 23 item 1): a removed
//! publisher or subscription disappears from a peer's DDS discovery and from the node's entity list
//! on `ros_discovery_info`. `#[ignore]`d: they start DDS (tests/interop/node.sh).

use super::*;

/// Polls `f` every 20 ms for up to `timeout`.
fn eventually(timeout: Duration, f: impl Fn() -> bool) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < timeout {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    f()
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn removed_endpoints_leave_dds_and_the_node_entity_list() {
    let domain = 79;
    let (_a_ctx, mut a) = peer_node(domain, "graph_owner");
    let (_b_ctx, b) = peer_node(domain, "graph_watcher");
    let qos = host::reliable_qos(10);
    let t = a
        .create_topic(&Name::parse("/graph_x").unwrap(), types::float64(), &qos)
        .unwrap();
    let p: Publisher<Float64> = a.create_publisher(&t, Some(qos.clone())).unwrap();
    let s: Subscription<Float64> = a.create_subscription(&t, Some(qos)).unwrap();
    let (readers0, writers0) = a.entity_gids();
    assert!(
        eventually(T, || b.publisher_count("/graph_x") == 1
            && b.subscription_count("/graph_x") == 1),
        "the peer discovers both"
    );
    a.remove_publisher(p);
    a.remove_subscription(s);
    let (readers1, writers1) = a.entity_gids();
    assert_eq!(
        (
            readers0.len() - readers1.len(),
            writers0.len() - writers1.len()
        ),
        (1, 1),
        "the node's entity list lost both"
    );
    assert!(
        eventually(T, || b.publisher_count("/graph_x") == 0
            && b.subscription_count("/graph_x") == 0),
        "the peer still discovers {} writers and {} readers",
        b.publisher_count("/graph_x"),
        b.subscription_count("/graph_x")
    );
}

/// A writer whose QoS cannot match the node's reader (a volatile writer on a transient-local
/// topic) is warned about on /rosout in rclcpp's words, naming the topic and the policy; before,
/// the two simply never matched and nothing said why (issue 23 item 11).
#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn an_incompatible_writer_is_warned_about_as_rclcpp_does() {
    let domain = 89;
    let _node = NodeUnderTest::start(domain, fast_settings(), builder(0));
    let peer = Peer::new(domain);
    peer.wait_for_prediction(600.0, T);
    let env = RosEnv {
        domain_id: domain,
        discovery_range: gearbox_monitor::ros_args::DiscoveryRange::Localhost,
        static_peers: Vec::new(),
    };
    let ctx = host::context_for(&env, &gearbox_monitor::security::Resolved::Off).unwrap();
    let mut watcher = ctx
        .new_node(
            NodeName::new("/", "qos_watcher").unwrap(),
            NodeOptions::new().enable_rosout(false).read_rosout(true),
        )
        .unwrap();
    // The node reads uncertain/* reliable and transient-local; this writer is volatile.
    let volatile = host::reliable_qos(10);
    let t = watcher
        .create_topic(
            &Name::parse("/uncertain/mesh_stiffness").unwrap(),
            types::ours("UncertainParameter"),
            &volatile,
        )
        .unwrap();
    let _w: Publisher<UncertainParameter> = watcher.create_publisher(&t, Some(volatile)).unwrap();
    let rosout = watcher.rosout_subscription().expect("reading /rosout");
    let t0 = Instant::now();
    let mut seen = Vec::new();
    while t0.elapsed() < T {
        while let Ok(Some((log, _))) = rosout.take() {
            seen.push(log);
        }
        if seen.iter().any(|l| l.msg.contains("incompatible QoS")) {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let warn = seen
        .iter()
        .find(|l| l.msg.contains("incompatible QoS"))
        .unwrap_or_else(|| {
            panic!(
                "no warning on /rosout; saw {:?}",
                seen.iter().map(|l| &l.msg).collect::<Vec<_>>()
            )
        });
    assert_eq!(warn.level, 30, "WARN");
    assert_eq!(warn.name, "gearbox_monitor");
    assert!(
        warn.msg
            .contains("New publisher discovered on topic '/uncertain/mesh_stiffness'")
            && warn.msg.contains("DURABILITY_QOS_POLICY"),
        "{}",
        warn.msg
    );
}

/// Single messages from short-lived publishers arrive, as `ros2 topic pub --once` sends them: a
/// fresh rclpy publisher waits for the match, publishes once and goes 0.1 s later; every update
/// must be applied (issue 23 item 6: one-shots on `uncertain/*` applied 11 of 18 times).
#[test]
#[ignore = "needs the ros-jazzy wheels and DDS: run tests/interop/node.sh"]
fn one_shots_from_short_lived_publishers_arrive() {
    let domain = 90;
    let _node = NodeUnderTest::start(domain, fast_settings(), builder(0));
    let peer = Peer::new(domain);
    peer.wait_for_prediction(600.0, T);
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/interop/rclpy_oneshot.py"
    );
    let line = rclpy_json(script, domain, &[("GM_SHOTS", "12".into())]);
    let v: serde_json::Value = serde_json::from_str(&line).unwrap();
    assert_eq!(v["applied"], v["sent"], "one-shot updates applied: {line}");
}

/// A transient-local writer's LIFESPAN holds for late joiners (issue 23 item 11: a late joiner
/// of /rosout got lines 18 s old despite its 10 s lifespan): a sample older than the lifespan
/// is not delivered, a younger one is. The vendored RustDDS answers a request for an expired
/// sample with a GAP (vendor/rustdds/PATCHES.md, patch 12).
#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn a_late_joiner_gets_only_samples_younger_than_the_writers_lifespan() {
    let domain = 94;
    let (_a_ctx, mut a) = peer_node(domain, "lifespan_writer");
    let (_b_ctx, mut b) = peer_node(domain, "lifespan_late_joiner");
    let qos = host::latched_qos()
        .history(ros2_client::qos::History::KeepLast { depth: 10 })
        .lifespan(Some(Duration::from_millis(800)));
    let t = a
        .create_topic(&Name::parse("/lifespan_x").unwrap(), types::float64(), &qos)
        .unwrap();
    let p: Publisher<Float64> = a.create_publisher(&t, Some(qos.clone())).unwrap();
    p.publish(Float64 { data: 1.0 }).unwrap(); // expires before the late joiner comes
    std::thread::sleep(Duration::from_millis(1500));
    p.publish(Float64 { data: 2.0 }).unwrap(); // still young when it does
    let t = b
        .create_topic(&Name::parse("/lifespan_x").unwrap(), types::float64(), &qos)
        .unwrap();
    let s: Subscription<Float64> = b.create_subscription(&t, Some(qos)).unwrap();
    let mut got = Vec::new();
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_millis(600) {
        while let Ok(Some((m, _))) = s.take() {
            got.push(m.data);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(got, [2.0], "the late joiner's samples");
}

/// A burst of endpoints is announced on `ros_discovery_info` in a few samples, the last listing
/// all of them. Each sample lists every node of the participant with all its endpoints; ros2-client
/// published one per endpoint created, so a container creating 125 nodes of ~30 endpoints sent
/// ~3,700 samples of up to ~100 kB to every peer (vendor/ros2-client/PATCHES.md, patch 6).
#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn a_burst_of_endpoints_is_announced_in_a_few_ros_discovery_info_samples() {
    use ros2_client::builtin_topics::ros_discovery;
    use ros2_client::dds::rustdds::{
        no_key::DataReader, policy, CDRDeserializerAdapter, Duration as DdsDuration,
        QosPolicyBuilder, RTPSEntity, TopicKind,
    };
    use ros2_client::entities_info::ParticipantEntitiesInfo;
    let domain = 91;
    let (l_ctx, _l) = peer_node(domain, "graph_listener");
    let dp = l_ctx.domain_participant();
    let topic = dp
        .create_topic(
            ros_discovery::TOPIC_NAME.to_string(),
            ros_discovery::TYPE_NAME.to_string(),
            &ros_discovery::QOS_SUB,
            TopicKind::NoKey,
        )
        .unwrap();
    // Every sample the writer sends, none replaced by a newer one.
    let keep_all = QosPolicyBuilder::new()
        .reliable(DdsDuration::ZERO)
        .history(policy::History::KeepAll)
        .build();
    let sub = dp.create_subscriber(&keep_all).unwrap();
    let mut reader: DataReader<ParticipantEntitiesInfo, CDRDeserializerAdapter<_>> = sub
        .create_datareader_no_key(&topic, Some(keep_all.clone()))
        .unwrap();
    let (a_ctx, mut a) = peer_node(domain, "graph_burst");
    let a_gid = ros2_client::Gid::from(a_ctx.domain_participant().guid());
    // The burst's writers listed in a sample of `a`'s participant, and how many samples came.
    let mut take = |samples: &mut usize| -> usize {
        let mut listed = 0;
        while let Ok(Some(s)) = reader.take_next_sample() {
            let info = s.into_value();
            if info.gid() != a_gid {
                continue;
            }
            *samples += 1;
            listed = info
                .nodes()
                .iter()
                .find(|n| n.name() == "graph_burst")
                .map_or(0, |n| n.writer_gids().len());
        }
        listed
    };
    let mut before = 0;
    let t0 = Instant::now();
    let mut base = 0;
    while base == 0 && t0.elapsed() < T {
        base = take(&mut before);
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(base > 0, "the listener heard the node's first announcement");
    const BURST: usize = 40;
    let qos = host::reliable_qos(1);
    let pubs: Vec<Publisher<Float64>> = (0..BURST)
        .map(|i| {
            let t = a
                .create_topic(
                    &Name::parse(&format!("/burst_{i}")).unwrap(),
                    types::float64(),
                    &qos,
                )
                .unwrap();
            a.create_publisher(&t, Some(qos.clone())).unwrap()
        })
        .collect();
    let mut samples = 0;
    let mut listed = 0;
    let t1 = Instant::now();
    while listed < base + BURST && t1.elapsed() < T {
        let l = take(&mut samples);
        listed = listed.max(l);
        std::thread::sleep(Duration::from_millis(20));
    }
    // Whatever else is still on its way.
    std::thread::sleep(Duration::from_millis(300));
    take(&mut samples);
    assert_eq!(listed, base + BURST, "the last sample lists every writer");
    assert!(
        samples <= BURST / 4,
        "{BURST} writers were announced in {samples} samples"
    );
    drop(pubs);
}
