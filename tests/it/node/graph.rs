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
    let qos = ros::reliable_qos(10);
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
