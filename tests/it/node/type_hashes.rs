//! RIHS01 type hashes (REP 2011) against Jazzy's own tools: the hashes and type descriptions
//! that rosidl_generator_type_description wrote for the same `.msg`/`.srv` files (the JSON files
//! beside them in the rclpy venv, and in the message prefix that tests/interop/build_msgs.sh
//! built from `msg/`), the hashes rclpy's graph reads from the node's endpoints, and rclpy's call
//! of `~/get_type_description`. Run by tests/interop/node.sh (setup.sh makes the venv).

use std::path::PathBuf;

use gearbox_monitor::interfaces::{Interfaces, SOURCES};
use serde_json::Value;

use super::{builder, fast_settings, rclpy_json, NodeUnderTest};

/// The `share` folders that hold rosidl's JSON: the venv's (the standard interfaces) and the
/// message prefix's (ours).
fn shares() -> Vec<PathBuf> {
    let home = std::env::var("HOME").unwrap_or_default();
    let python = std::env::var("GEARBOX_RCLPY_PYTHON")
        .unwrap_or_else(|_| format!("{home}/.cache/gearbox_monitor/ros-venv/bin/python"));
    let venv = PathBuf::from(python)
        .parent()
        .and_then(|bin| bin.parent())
        .map(PathBuf::from)
        .expect("GEARBOX_RCLPY_PYTHON is <venv>/bin/python");
    let prefix = std::env::var("GEARBOX_MSGS_PREFIX")
        .unwrap_or_else(|_| format!("{home}/.cache/gearbox_monitor/msgs"));
    vec![venv.join("share"), PathBuf::from(prefix).join("share")]
}

/// rosidl's JSON for the interface file `pkg/kind/Name`.
fn rosidl_json(type_name: &str) -> Value {
    let rel = format!("{type_name}.json");
    let path = shares()
        .into_iter()
        .map(|s| s.join(&rel))
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("no rosidl JSON for {type_name} in {:?}", shares()));
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

#[test]
#[ignore = "needs the ros-jazzy venv and the built messages: run tests/interop/node.sh"]
fn every_interface_hashes_and_is_described_as_jazzys_rosidl_does() {
    let known = Interfaces::known();
    let mut hashes_compared = 0;
    for source in SOURCES.iter().flat_map(|s| s.iter()) {
        let name = source.type_name();
        let j = rosidl_json(&name);
        // The file's own type, fully described, exactly (default values included).
        let ours = known.get(&name).unwrap();
        assert_eq!(
            serde_json::to_value(&ours.description).unwrap(),
            j["type_description_msg"],
            "{name}: the type description differs from rosidl's"
        );
        // Its hash and those of every type it refers to (a service's request, response and
        // event types among them).
        for h in j["type_hashes"].as_array().unwrap() {
            let t = h["type_name"].as_str().unwrap();
            let theirs = h["hash_string"].as_str().unwrap();
            let ours = known
                .get(t)
                .unwrap_or_else(|| panic!("{name} refers to {t}, which we do not know"));
            assert_eq!(ours.hash, theirs, "{t}: our hash differs from rosidl's");
            hashes_compared += 1;
        }
    }
    // Every type we know was compared at least once (as a file's own type or a referenced one).
    assert!(hashes_compared >= known.iter().count(), "{hashes_compared}");
}

#[test]
#[ignore = "needs the ros-jazzy wheels and DDS: run tests/interop/node.sh"]
fn rclpy_reads_the_type_hash_of_every_endpoint_and_the_nodes_type_descriptions() {
    let domain = 93;
    let _node = NodeUnderTest::start(domain, fast_settings(), builder(100));
    let out = rclpy_json(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/interop/rclpy_type_hashes.py"
        ),
        domain,
        &[],
    );
    let v: Value = serde_json::from_str(&out).unwrap();
    let hash_of = |file: &str| {
        rosidl_json(file)["type_hashes"][0]["hash_string"]
            .as_str()
            .unwrap()
            .to_string()
    };
    // What rclpy's graph read from each endpoint (ros2 topic info -v prints the same), against
    // the hash rosidl computed for its type.
    for (endpoint, file) in [
        ("prediction", "gearbox_monitor_msgs/msg/Prediction"),
        ("alarm", "gearbox_monitor_msgs/msg/AlarmState"),
        ("diagnostics", "diagnostic_msgs/msg/DiagnosticArray"),
        ("rosout", "rcl_interfaces/msg/Log"),
        ("parameter_events", "rcl_interfaces/msg/ParameterEvent"),
        ("shaft_speed", "std_msgs/msg/Float64"),
        ("acknowledge", "std_msgs/msg/Empty"),
        ("get_parameters_request", "rcl_interfaces/srv/GetParameters"),
        ("get_parameters_reply", "rcl_interfaces/srv/GetParameters"),
        (
            "get_type_description_request",
            "type_description_interfaces/srv/GetTypeDescription",
        ),
    ] {
        let expected = hash_of(file);
        let seen = v["hashes"][endpoint].as_array().unwrap();
        assert!(!seen.is_empty(), "{endpoint}: {v}");
        for h in seen {
            assert_eq!(h.as_str(), Some(expected.as_str()), "{endpoint} ({file})");
        }
    }
    // get_type_description: the description rosidl wrote, and the .msg file as its source.
    let d = &v["described"];
    assert_eq!(d["successful"], true, "{d}");
    let j = rosidl_json("gearbox_monitor_msgs/msg/Prediction");
    assert_eq!(d["type_description"], j["type_description_msg"]);
    let sources = d["type_sources"].as_array().unwrap();
    assert_eq!(
        sources[0]["type_name"],
        "gearbox_monitor_msgs/msg/Prediction"
    );
    assert_eq!(sources[0]["encoding"], "msg");
    assert_eq!(
        sources[0]["raw_file_contents"].as_str(),
        Some(include_str!("../../../msg/msg/Prediction.msg"))
    );
    let referenced = j["type_description_msg"]["referenced_type_descriptions"]
        .as_array()
        .unwrap();
    assert_eq!(sources.len(), 1 + referenced.len());
    // /rosout's lifespan is rcl's 10 s (a late joiner gets the lines of the last 10 s only:
    // graph.rs, a_late_joiner_gets_only_samples_younger_than_the_writers_lifespan).
    assert_eq!(
        v["rosout_lifespan_ns"],
        serde_json::json!([10_000_000_000u64])
    );
    // A type the node does not use is refused as rcl refuses it.
    assert_eq!(v["unused"]["successful"], false);
    assert_eq!(
        v["unused"]["failure_reason"],
        "Type not currently in use by this node"
    );
}
