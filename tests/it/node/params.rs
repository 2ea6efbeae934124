//! The node's own parameter services (`src/host/params.rs`): descriptions with units,
//! ranges, read-only parameters, refusals outside a range, all-or-nothing atomic sets, rclcpp's
//! listing — against rclpy (FastDDS) and against a ros2-client peer in a second Context. They
//! start DDS, so they are `#[ignore]`d: run them with `tests/interop/node.sh params::`.

use std::time::{Duration, Instant};

use gearbox_monitor::config::node::NodeSettings;
use gearbox_monitor::config::node_params::{self, ParamRange};
use gearbox_monitor::host;
use gearbox_monitor::ros_args::{DiscoveryRange, RosEnv};
use ros2_client::parameters::{raw, Parameter, ParameterValue};
use ros2_client::rcl_interfaces::*;
use ros2_client::{Client, Context, Message, Name, NodeName, NodeOptions, ServiceMapping};
use ros2_client::{Node, ServiceTypeName};
use serde_json::Value;

use super::{builder, fast_settings, rclpy_json, value, NodeUnderTest, Peer, T};

/// The declared parameters' names, sorted as ros2-client's store (and rclcpp) lists them.
fn declared() -> Vec<String> {
    let mut v: Vec<String> = NodeSettings::default()
        .to_params()
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    v.sort();
    v.dedup();
    v
}

#[test]
#[ignore = "needs the ros-jazzy wheels and DDS: run tests/interop/node.sh"]
fn rclpy_describes_and_sets_parameters() {
    let domain = 85;
    let _node = NodeUnderTest::start(domain, fast_settings(), builder(0));
    let peer = Peer::new(domain);
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/interop/rclpy_params.py");
    let line = rclpy_json(script, domain, &[]);
    eprintln!("rclpy: {line}");
    let j: Value = serde_json::from_str(&line).unwrap();
    let s = |v: &Value| v.as_str().unwrap_or_default().to_string();
    let refused = |k: &str, needles: &[&str]| {
        assert_eq!(j[k]["successful"], Value::Bool(false), "{k}: {}", j[k]);
        let reason = s(&j[k]["reason"]);
        for n in needles {
            assert!(reason.contains(n), "{k}: {n:?} not in {reason:?}");
        }
    };
    let accepted = |k: &str| assert_eq!(j[k]["successful"], Value::Bool(true), "{k}: {}", j[k]);

    // 1. Every declared parameter is listed; the `alarm` prefix at depth 2 (rclcpp counts the
    // separator after the prefix) and the top level at depth 1.
    let strings = |v: &Value| -> Vec<String> { v.as_array().unwrap().iter().map(s).collect() };
    let names = strings(&j["names"]);
    assert_eq!(names, declared());
    let alarm: Vec<String> = declared()
        .into_iter()
        .filter(|n| n.starts_with("alarm."))
        .collect();
    assert_eq!(strings(&j["alarm_depth2"]["names"]), alarm);
    assert_eq!(j["alarm_depth2"]["prefixes"], serde_json::json!(["alarm"]));
    let top: Vec<String> = declared()
        .into_iter()
        .filter(|n| !n.contains('.'))
        .collect();
    assert_eq!(strings(&j["top_depth1"]), top);
    assert!(top.contains(&"use_sim_time".to_string()) && top.contains(&"max_speed".to_string()));

    // 2. Descriptions: what node_params says, as rclpy reads it.
    let described = j["described"].as_object().unwrap();
    assert_eq!(described.len(), names.len());
    for (name, d) in described {
        let ours = node_params::describe(name).unwrap();
        let text = s(&d["description"]);
        assert_eq!(text, ours.description, "{name}");
        assert!(!text.is_empty(), "{name}");
        assert_eq!(d["read_only"], Value::Bool(ours.read_only), "{name}");
        let range = d["range"].as_array().unwrap();
        match ours.range {
            ParamRange::Float { from, to, step } => {
                assert_eq!(d["type"], 3, "{name} is a double");
                assert!(text.ends_with(']') && text.contains(" ["), "{name}: {text}");
                assert_eq!(range.len(), 1, "{name}");
                assert_eq!(range[0], serde_json::json!([from, to, step]), "{name}");
            }
            _ => assert!(range.is_empty(), "{name}"),
        }
    }
    assert_eq!(
        described["alarm.margin"]["range"],
        serde_json::json!([[0.0, 10.0, 0.0]])
    );
    assert!(s(&described["alarm.margin"]["description"]).ends_with("[-]"));
    assert!(s(&described["max_speed"]["description"]).ends_with("[rad/s]"));
    let ro: Vec<&String> = described
        .iter()
        .filter(|(_, d)| d["read_only"] == Value::Bool(true))
        .map(|(n, _)| n)
        .collect();
    assert_eq!(ro, ["journal_file", "measurement_type", "speed_type"]);
    assert_eq!(
        j["describe_with_unknown"], 0,
        "an undeclared name: no descriptors"
    );
    assert_eq!(j["types"], serde_json::json!([3, 4, 1, 0]));

    // 3. Outside the range: refused, unchanged. Inside: accepted, visible.
    refused("outside", &["alarm.margin", "10.5", "[0, 10]"]);
    assert_eq!(j["margin_before"], 0.1);
    assert_eq!(j["margin_after_outside"], 0.1);
    accepted("inside");
    assert_eq!(j["margin_after_inside"], 0.3);
    refused("read_only", &["parameter measurement_type is read-only"]);
    assert_eq!(j["measurement_type"], "float64");
    refused(
        "wrong_type",
        &["alarm.margin = 'abc'", "its type is double, not string"],
    );
    accepted("integer_for_double");
    assert_eq!(j["stale_timeout"], 3.0);
    accepted("commissioning_false");
    assert_eq!(j["commissioning"], "off");
    refused("undeclared", &["surrogate.degree"]);
    accepted("use_sim_time");

    // 4. Atomic: one bad value changes nothing; good values change all.
    refused("atomic_bad", &["alarm.hysteresis", "0.95", "[0, 0.9]"]);
    assert_eq!(j["after_atomic_bad"], serde_json::json!([0.5, 0.05]));
    accepted("atomic_good");
    assert_eq!(j["after_atomic_good"], serde_json::json!([1.0, 0.1]));

    // 5. ros2-client still publishes the change, and the event loop applied it.
    assert!(
        j["events_margin"]
            .as_array()
            .unwrap()
            .contains(&serde_json::json!(0.3)),
        "{}",
        j["events_margin"]
    );
    let p = peer.wait_for_prediction(600.0, T);
    assert!(
        (p.alarm_threshold - 1.3 * p.upper).abs() <= 1e-12 * p.upper,
        "threshold {} for upper {} (margin 0.3)",
        p.alarm_threshold,
        p.upper
    );
}

/// A ros2-client peer in its own Context calling the services.
struct ParamPeer {
    node: Node,
    _ctx: Context,
}

impl ParamPeer {
    fn new(domain: u16) -> Self {
        let env = RosEnv {
            domain_id: domain,
            discovery_range: DiscoveryRange::Localhost,
            static_peers: Vec::new(),
        };
        let ctx = host::context(&env).unwrap();
        let node = ctx
            .new_node(
                NodeName::new("/", &format!("param_peer_{domain}")).unwrap(),
                NodeOptions::new()
                    .enable_rosout(false)
                    .start_parameter_services(false),
            )
            .unwrap();
        ParamPeer { node, _ctx: ctx }
    }

    fn client<Req, Resp>(&mut self, service: &str, ty: &str) -> Client<Req, Resp>
    where
        Req: Message + Clone + 'static,
        Resp: Message + 'static,
    {
        let qos = host::reliable_qos(10);
        self.node
            .create_client(
                ServiceMapping::Enhanced,
                &Name::parse(&format!("/gearbox_monitor/{service}")).unwrap(),
                &ServiceTypeName::new("rcl_interfaces", ty),
                qos.clone(),
                qos,
            )
            .unwrap()
    }
}

/// Sends `req` until its answer comes (a request sent before discovery matched is lost).
fn call<Req, Resp>(c: &Client<Req, Resp>, req: Req) -> Resp
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
{
    let t0 = Instant::now();
    while t0.elapsed() < T {
        let id = c.send_request(req.clone()).unwrap();
        let sent = Instant::now();
        while sent.elapsed() < Duration::from_millis(300) {
            if let Ok(Some((rid, resp))) = c.receive_response() {
                if rid == id {
                    return resp;
                }
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    panic!("no answer within {T:?}");
}

fn double(name: &str, v: f64) -> raw::Parameter {
    Parameter {
        name: name.into(),
        value: ParameterValue::Double(v),
    }
    .into()
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn rust_peer_describes_lists_and_sets_atomically() {
    let domain = 86;
    let _node = NodeUnderTest::start(domain, fast_settings(), builder(0));
    let peer = Peer::new(domain);
    let mut pp = ParamPeer::new(domain);
    let describe: Client<DescribeParametersRequest, DescribeParametersResponse> =
        pp.client("describe_parameters", "DescribeParameters");
    let list: Client<ListParametersRequest, ListParametersResponse> =
        pp.client("list_parameters", "ListParameters");
    let get: Client<GetParametersRequest, GetParametersResponse> =
        pp.client("get_parameters", "GetParameters");
    let set: Client<SetParametersRequest, SetParametersResponse> =
        pp.client("set_parameters", "SetParameters");
    let atomic: Client<SetParametersRequest, SetParametersAtomicallyResponse> =
        pp.client("set_parameters_atomically", "SetParametersAtomically");

    let d = call(
        &describe,
        DescribeParametersRequest {
            names: vec!["alarm.margin".into(), "calibration.file".into()],
        },
    );
    let [margin, file] = &d.values[..] else {
        panic!("{d:?}")
    };
    assert_eq!((margin.r#type, margin.read_only), (3, false));
    assert!(margin.description.ends_with("[-]"), "{margin:?}");
    assert_eq!(margin.floating_point_range.len(), 1);
    let r = &margin.floating_point_range[0];
    assert_eq!((r.from_value, r.to_value, r.step), (0.0, 10.0, 0.0));
    assert_eq!(file.r#type, 4);
    assert!(file.floating_point_range.is_empty() && file.integer_range.is_empty());
    assert!(file.additional_constraints.contains("empty"), "{file:?}");
    // A name the node does not declare: no descriptors at all, as rclcpp answers.
    let d = call(
        &describe,
        DescribeParametersRequest {
            names: vec!["alarm.margin".into(), "nonsense".into()],
        },
    );
    assert!(d.values.is_empty(), "{d:?}");

    let l = call(
        &list,
        ListParametersRequest {
            prefixes: vec!["mesh_stiffness".into()],
            depth: 0,
        },
    );
    assert_eq!(
        l.result.names,
        ["mesh_stiffness.deviation", "mesh_stiffness.scale"]
    );
    assert_eq!(l.result.prefixes, ["mesh_stiffness"]);

    // All or nothing: max_speed outside its range keeps alarm.margin as it was.
    let a = call(
        &atomic,
        SetParametersRequest {
            parameter: vec![double("alarm.margin", 0.5), double("max_speed", 2e5)],
        },
    );
    assert!(!a.result.successful);
    for n in ["max_speed", "200000", "[0.1, 100000] [rad/s]"] {
        assert!(
            a.result.reason.contains(n),
            "{n:?} not in {:?}",
            a.result.reason
        );
    }
    let g = call(
        &get,
        GetParametersRequest {
            names: vec!["alarm.margin".into(), "max_speed".into()],
        },
    );
    assert_eq!(g.values[0].double_value, 0.1);
    assert_eq!(g.values[1].double_value, NodeSettings::default().max_speed);

    // Each parameter of a set_parameters on its own: the good one is applied (a new surrogate),
    // the bad one refused.
    let r = call(
        &set,
        SetParametersRequest {
            parameter: vec![
                double("mesh_stiffness.deviation", 0.15),
                double("bearing_damping.deviation", 0.995),
            ],
        },
    );
    assert!(r.results[0].successful, "{:?}", r.results[0]);
    assert!(!r.results[1].successful);
    assert!(
        r.results[1].reason.contains("bearing_damping.deviation")
            && r.results[1].reason.contains("0.995"),
        "{:?}",
        r.results[1]
    );
    let d = peer.wait_diagnostics_feeding(T, Some(600.0), |d| {
        value(d, "surrogate", "surrogate_id") == "2"
    });
    assert_eq!(value(&d, "surrogate", "mesh_stiffness.deviation"), "0.15");
}

/// The readers of `/clock` a peer discovers, with their type names.
fn clock_readers(ctx: &Context) -> Vec<String> {
    ctx.domain_participant()
        .discovered_readers()
        .iter()
        .filter(|r| r.subscription_topic_data.topic_name() == "rt/clock")
        .map(|r| r.subscription_topic_data.type_name().clone())
        .collect()
}

/// `/clock` is read (as rosgraph_msgs/Clock) only while `use_sim_time` is on, as rclcpp's time
/// source does: turning it on subscribes, turning it off unsubscribes (issue 23 item 4).
#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn clock_is_subscribed_only_while_use_sim_time_is_on() {
    let domain = 88;
    let _node = NodeUnderTest::start(domain, fast_settings(), builder(0));
    let peer = Peer::new(domain);
    peer.wait_for_prediction(600.0, T);
    let mut pp = ParamPeer::new(domain);
    let set: Client<SetParametersRequest, SetParametersResponse> =
        pp.client("set_parameters", "SetParameters");
    let settle = |want: usize| {
        let t0 = Instant::now();
        while t0.elapsed() < T && clock_readers(&pp._ctx).len() != want {
            std::thread::sleep(Duration::from_millis(50));
        }
        // and stays so
        std::thread::sleep(Duration::from_millis(500));
        clock_readers(&pp._ctx)
    };
    assert_eq!(settle(0), Vec::<String>::new(), "use_sim_time false");
    let sim = |on: bool| SetParametersRequest {
        parameter: vec![Parameter {
            name: "use_sim_time".into(),
            value: ParameterValue::Boolean(on),
        }
        .into()],
    };
    assert!(call(&set, sim(true)).results[0].successful);
    assert_eq!(
        settle(1),
        ["rosgraph_msgs::msg::dds_::Clock_"],
        "use_sim_time true"
    );
    assert!(call(&set, sim(false)).results[0].successful);
    assert_eq!(settle(0), Vec::<String>::new(), "use_sim_time false again");
}
