//! The managed node (`run --managed`, `Launch::managed`) driven through its lifecycle by rclpy with
//! the `lifecycle_msgs` services, as `ros2 lifecycle set` and a lifecycle manager drive it
//! (tests/interop/rclpy_lifecycle.py). The contract: the node appears Unconfigured and publishes
//! nothing; configure builds the surrogate (still silent); activate publishes predictions;
//! deactivate stops them; cleanup drops the surrogate; shutdown finalizes. Every step is published
//! on `~/transition_event`, two per change (start → transition state → goal), as rcl_lifecycle
//! does, with the transition's id and label.

use std::collections::HashMap;
use std::sync::Arc;

use futures::StreamExt;
use gearbox_monitor::config::node::NodeSettings;
use gearbox_monitor::host::lifecycle::{answer_query, serve_lifecycle, stamp_ns, LifecycleRequest};
use gearbox_monitor::host::{self, types};
use gearbox_monitor::msgs::{Float64, Prediction};
use gearbox_monitor::node::band::BandModelBuilder;
use gearbox_monitor::node::launch::launch;
use gearbox_monitor::node::lifecycle::{Callback, Lifecycle, State};
use gearbox_monitor::ros_args::RosArgs;
use ros2_client::{Name, Publisher, Subscription};
use serde_json::Value;
use tokio::sync::{mpsc, oneshot};

use super::{builder, fast_settings, rclpy_json};

/// The node under test in managed mode, on its own thread and runtime (stopped on drop).
fn start_managed(
    domain: u16,
    settings: NodeSettings,
    builder: Arc<dyn BandModelBuilder>,
) -> host::NodeThread {
    let env: HashMap<String, String> = [
        ("ROS_DOMAIN_ID".to_string(), domain.to_string()),
        ("ROS_LOCALHOST_ONLY".to_string(), "1".to_string()),
    ]
    .into();
    let mut l = launch(settings, &RosArgs::default(), &[], &env).unwrap();
    l.managed = true;
    host::NodeThread::spawn(l, builder).unwrap()
}

/// A transition as the script reports it: (transition id, label, start state id, goal state id).
type Row = (u8, &'static str, u8, u8);

/// design.ros2.org/articles/node_lifecycle.html, written out as `get_available_transitions`
/// answers it in each primary state: (transition id, label, start state id, goal state id); the
/// goal of a requested transition is its transition state. Finalized has none.
const AVAILABLE: [(u8, &[Row]); 4] = [
    (1, &[(1, "configure", 1, 10), (5, "shutdown", 1, 12)]),
    (
        2,
        &[
            (2, "cleanup", 2, 11),
            (3, "activate", 2, 13),
            (6, "shutdown", 2, 12),
        ],
    ),
    (3, &[(4, "deactivate", 3, 14), (7, "shutdown", 3, 12)]),
    (4, &[]),
];

/// Every state of `get_available_states` (rcl_lifecycle registers `unknown` too).
const STATES: [(u8, &str); 11] = [
    (0, "unknown"),
    (1, "unconfigured"),
    (2, "inactive"),
    (3, "active"),
    (4, "finalized"),
    (10, "configuring"),
    (11, "cleaningup"),
    (12, "shuttingdown"),
    (13, "activating"),
    (14, "deactivating"),
    (15, "errorprocessing"),
];

/// The transition events of the script's changes (the refused activate publishes none):
/// (transition id, label, start state id, goal state id).
const EVENTS: [Row; 14] = [
    (1, "configure", 1, 10),
    (10, "transition_success", 10, 2),
    (3, "activate", 2, 13),
    (30, "transition_success", 13, 3),
    (4, "deactivate", 3, 14),
    (40, "transition_success", 14, 2),
    (2, "cleanup", 2, 11),
    (20, "transition_success", 11, 1),
    (1, "configure", 1, 10),
    (10, "transition_success", 10, 2),
    (2, "cleanup", 2, 11),
    (20, "transition_success", 11, 1),
    (5, "shutdown", 1, 12),
    (50, "transition_success", 12, 4),
];

fn label(id: u8) -> &'static str {
    STATES.iter().find(|s| s.0 == id).map_or("?", |s| s.1)
}

/// A list of `[id, label, start, goal, ...]` rows from the script.
fn rows(v: &Value) -> Vec<(u64, String, u64, u64)> {
    v.as_array()
        .unwrap_or_else(|| panic!("not a list: {v}"))
        .iter()
        .map(|r| {
            (
                r[0].as_u64().unwrap_or(999),
                r[1].as_str().unwrap_or("?").to_string(),
                r[2].as_u64().unwrap_or(999),
                r[3].as_u64().unwrap_or(999),
            )
        })
        .collect()
}

fn owned(t: &[Row]) -> Vec<(u64, String, u64, u64)> {
    t.iter()
        .map(|&(i, l, s, g)| (i.into(), l.to_string(), s.into(), g.into()))
        .collect()
}

/// Checks one phase: the change's answer, the state after it, the transitions available there
/// (the article's) and, when speed was published, the predictions seen.
fn phase(out: &Value, name: &str, success: Option<bool>, state: u8, predictions: Option<bool>) {
    let p = out["phases"]
        .as_array()
        .and_then(|a| a.iter().find(|p| p["name"] == name))
        .unwrap_or_else(|| panic!("no phase {name} in {out}"));
    assert_eq!(
        p["success"].as_bool(),
        success,
        "{name}: change_state answered {p}"
    );
    assert_eq!(
        p["state"],
        serde_json::json!([state, label(state)]),
        "{name}: get_state"
    );
    let want = AVAILABLE.iter().find(|a| a.0 == state).map(|a| a.1);
    assert_eq!(
        rows(&p["available"]),
        owned(want.unwrap_or_else(|| panic!("{state} is not a primary state"))),
        "{name}: get_available_transitions in {}",
        label(state)
    );
    if let Some(expected) = predictions {
        let n = p["predictions"].as_u64().unwrap_or(0);
        assert_eq!(
            n > 0,
            expected,
            "{name} ({}): {n} predictions (node topics matched: {})",
            label(state),
            p["matched"]
        );
    }
}

/// What `ros2 topic info` and `ros2 service list` show of the node (not of the stand-in, whose
/// topics live as long as it does): nothing of its topics and services after cleanup, each once
/// after configuring again.
fn check_graph(out: &Value) {
    assert_eq!(
        out["graph_after_cleanup"],
        serde_json::json!({"prediction_publishers": 0, "speed_subscriptions": 0,
            "acknowledge_listed": false}),
        "after cleanup"
    );
    assert_eq!(
        out["graph_after_reconfigure"],
        serde_json::json!({"prediction_publishers": 1, "speed_subscriptions": 1,
            "acknowledge_listed": true, "success": true}),
        "after a second configure"
    );
}

/// Everything the script saw, against the contract.
fn check(out: &Value) {
    let states: Vec<(u64, String)> = out["states"]
        .as_array()
        .unwrap_or_else(|| panic!("no states in {out}"))
        .iter()
        .map(|s| {
            (
                s[0].as_u64().unwrap_or(999),
                s[1].as_str().unwrap_or("?").into(),
            )
        })
        .collect();
    let want: Vec<(u64, String)> = STATES.iter().map(|&(i, l)| (i.into(), l.into())).collect();
    assert_eq!(states, want, "get_available_states");
    let graph = rows(&out["graph"]);
    assert_eq!(graph.len(), 25, "get_transition_graph: {graph:?}");
    for (_, edges) in AVAILABLE {
        for e in owned(edges) {
            assert!(graph.contains(&e), "{e:?} not in the transition graph");
        }
    }
    phase(out, "start", None, 1, Some(false));
    phase(out, "activate_unconfigured", Some(false), 1, None);
    phase(out, "configure", Some(true), 2, Some(false));
    phase(out, "activate", Some(true), 3, Some(true));
    phase(out, "deactivate", Some(true), 2, Some(false));
    phase(out, "cleanup", Some(true), 1, None);

    // After shutdown the node may be gone; if it still answers, it is finalized.
    let last = &out["phases"][6];
    assert_eq!(last["name"], "shutdown");
    assert_eq!(last["success"].as_bool(), Some(true), "shutdown: {last}");
    if !last["state"].is_null() {
        assert_eq!(last["state"], serde_json::json!([4, "finalized"]), "{last}");
        assert_eq!(rows(&last["available"]), owned(&[]), "{last}");
    }
    let events = rows(&out["events"]);
    assert_eq!(events, owned(&EVENTS), "transition_event");
    let stamps: Vec<u64> = out["events"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|e| e[4].as_u64().unwrap_or(0))
        .collect();
    assert!(
        stamps.iter().all(|&t| t > 1_600_000_000_000_000_000) && stamps.is_sorted(),
        "event timestamps [ns since the epoch] in order: {stamps:?}"
    );
}

#[test]
#[ignore = "needs the ros-jazzy wheels, tests/interop/build_msgs.sh and DDS: run tests/interop/node.sh"]
fn rclpy_drives_the_managed_node_through_its_lifecycle() {
    let domain = 66;
    let node = start_managed(domain, fast_settings(), builder(0));
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/interop/rclpy_lifecycle.py"
    );
    let line = rclpy_json(script, domain, &[]);
    let out: Value =
        serde_json::from_str(&line).unwrap_or_else(|e| panic!("not JSON ({e}): {line}"));
    check(&out);
    check_graph(&out);
    node.stop().expect("the node after shutdown");
}

enum StandInEvent {
    Speed(f64),
    Lifecycle(LifecycleRequest),
}

/// The lifecycle layer alone, on a bare node named `/gearbox_monitor` whose event loop keeps the
/// contract with a stand-in for the surrogate (a prediction echoes the speed): what the node's
/// loop does with `serve_lifecycle`, `answer_query`, `begin`/`finish`, `publish_steps` and
/// `respond`. Runs until `stop`.
fn stand_in(domain: u16, stop: oneshot::Receiver<()>) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .enable_all()
            .build()
            .unwrap();
        let local = tokio::task::LocalSet::new();
        rt.block_on(local.run_until(async move {
            let (_ctx, mut node) = super::peer_node(domain, "gearbox_monitor");
            let (tx, mut rx) = mpsc::unbounded_channel();
            let events = serve_lifecycle(
                &mut node,
                "/gearbox_monitor",
                tx.clone(),
                StandInEvent::Lifecycle,
            )
            .unwrap();
            let qos = host::reliable_qos(100);
            let t = node
                .create_topic(
                    &Name::parse("/gearbox_monitor/prediction").unwrap(),
                    types::ours("Prediction"),
                    &qos,
                )
                .unwrap();
            let pred: Publisher<Prediction> = node.create_publisher(&t, Some(qos)).unwrap();
            let t = node
                .create_topic(
                    &Name::parse("/shaft_speed").unwrap(),
                    types::float64(),
                    &host::telemetry_qos(),
                )
                .unwrap();
            let speed: Subscription<Float64> = node
                .create_subscription(&t, Some(host::telemetry_qos()))
                .unwrap();
            tokio::task::spawn_local(async move {
                let mut s = std::pin::pin!(speed.async_stream());
                while let Some(Ok((m, _))) = s.next().await {
                    if tx.send(StandInEvent::Speed(m.data)).is_err() {
                        break;
                    }
                }
            });
            let spin = tokio::spawn(node.spinner().unwrap().spin());
            let mut lifecycle = Lifecycle::new();
            let mut surrogate = false;
            let mut stop = std::pin::pin!(stop);
            loop {
                tokio::select! {
                    _ = &mut stop => break,
                    ev = rx.recv() => match ev {
                        None => break,
                        Some(StandInEvent::Speed(w)) => {
                            if lifecycle.state() == State::Active && surrogate {
                                let p = Prediction { shaft_speed: w, ..Default::default() };
                                let _ = pred.async_publish(p).await;
                            }
                        }
                        Some(StandInEvent::Lifecycle(req)) => {
                            let Some(change) = answer_query(&lifecycle, req) else { continue };
                            let Ok(callback) = lifecycle.begin(change.request()) else {
                                change.respond(false);
                                continue;
                            };
                            surrogate = match callback {
                                Callback::Configure => true,
                                Callback::Activate | Callback::Deactivate => surrogate,
                                Callback::Cleanup | Callback::Shutdown => false,
                            };
                            lifecycle.finish(true);
                            let steps = lifecycle.take_steps();
                            events.publish_steps(&steps, stamp_ns(host::stamp_now())).await.unwrap();
                            change.respond(true);
                        }
                    }
                }
            }
            node.stop_spinner();
            spin.abort();
        }));
    })
}

/// The lifecycle layer over DDS against rclpy now, before the node integrates it: the same script
/// and checks against [`stand_in`].
#[test]
#[ignore = "needs the ros-jazzy wheels, tests/interop/build_msgs.sh and DDS: run tests/interop/node.sh"]
fn rclpy_drives_the_lifecycle_layer_on_a_stand_in() {
    let domain = 67;
    let (stop, stopped) = oneshot::channel();
    let node = stand_in(domain, stopped);
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/interop/rclpy_lifecycle.py"
    );
    let line = rclpy_json(script, domain, &[]);
    let out: Value =
        serde_json::from_str(&line).unwrap_or_else(|e| panic!("not JSON ({e}): {line}"));
    let _ = stop.send(());
    node.join().unwrap();
    check(&out);
}
