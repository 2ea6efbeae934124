//! The container of gearboxes (`gearbox_monitor run --fleet`, src/host/container.rs) as a
//! process, against a peer in a Context of its own: it serves its fleet file (a gearbox whose
//! configuration is bad is reported and the others serve), loads, lists and unloads gearboxes
//! through composition_interfaces' services as `ros2 component` calls them, refuses what it
//! cannot load with the reason, and one gearbox flooded with bad samples does not starve
//! another. `#[ignore]`d: it starts DDS (tests/interop/node.sh, inside `unshare --net`).

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};

use super::*;
use gearbox_monitor::host::container::{
    ListNodesRequest, ListNodesResponse, LoadNodeRequest, LoadNodeResponse, UnloadNodeRequest,
    UnloadNodeResponse, PACKAGE, PLUGIN,
};
use ros2_client::parameters::raw;
use ros2_client::{Client, ServiceMapping, ServiceTypeName};

/// A fresh folder `name` with the fleet file `fleet` in it: (folder, fleet file).
fn fleet_dir(name: &str, fleet: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let dir = std::env::temp_dir().join(format!("gearbox_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("fleet.yaml");
    std::fs::write(&file, fleet).unwrap();
    (dir, file)
}

/// The container process, killed on drop (a failing test leaves none behind).
struct Running(Option<Child>);

impl Drop for Running {
    fn drop(&mut self) {
        if let Some(mut c) = self.0.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Starts the container of `fleet` on `domain` and waits for its `ready` line (returned).
fn container(fleet: &Path, domain: u16) -> (Running, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_gearbox_monitor"))
        .args(["run", "--fleet"])
        .arg(fleet)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .env("RUST_LOG", "error")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut seen = String::new();
    let t0 = Instant::now();
    loop {
        let mut line = String::new();
        assert!(
            err.read_line(&mut line).unwrap() > 0,
            "the container ended: {seen}"
        );
        seen.push_str(&line);
        if line.contains(": ready: ") {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(90),
            "no ready line: {seen}"
        );
    }
    // Keep reading its log, so that it never blocks on a full pipe.
    std::thread::spawn(move || for _ in err.lines() {});
    (Running(Some(child)), seen)
}

/// A container starts at nice 19 (the fleet file's default `start_nice`) and, once it is
/// ready, every thread but the worker pool's is back where it began (docs/fleet.md, "A restart
/// at low priority"); where it may not raise a priority back, it leaves it alone and says so.
fn started_low_and_came_back(running: &Running, log: &str) {
    let Some(from) = log
        .split("start-up priority: nice 19 (from ")
        .nth(1)
        .and_then(|r| r.split(')').next())
        .and_then(|n| n.parse::<i32>().ok())
    else {
        assert!(log.contains("start-up priority: unchanged ("), "{log}");
        return;
    };
    let pid = running.0.as_ref().expect("running").id();
    let not_back = || -> Vec<(String, i32)> {
        gearbox_monitor::cli::priority::threads_of(&pid.to_string())
            .unwrap()
            .into_iter()
            .filter(|t| t.name != "worker" && t.nice != from)
            .map(|t| (t.name, t.nice))
            .collect()
    };
    let t0 = Instant::now();
    while !not_back().is_empty() {
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "threads not back at nice {from} after ready: {:?}",
            not_back()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn stop(mut running: Running) {
    let child = running.0.as_mut().expect("running");
    // SAFETY: kill(2) on our own child's pid.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(20) {
        if let Some(s) = child.try_wait().unwrap() {
            running.0 = None;
            assert!(s.success(), "the container exited with {s}");
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("the container did not stop on SIGINT (killed on drop)");
}

struct Composer {
    node: ros2_client::Node,
    load: Client<LoadNodeRequest, LoadNodeResponse>,
    unload: Client<UnloadNodeRequest, UnloadNodeResponse>,
    list: Client<ListNodesRequest, ListNodesResponse>,
    _ctx: Context,
}

/// Calls `client` with `req`, resending until the server answers (discovery), at most `limit`.
fn call<Req: ros2_client::Message + Clone + 'static, Resp: ros2_client::Message + 'static>(
    client: &Client<Req, Resp>,
    req: Req,
    limit: Duration,
) -> Resp {
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        let id = client.send_request(req.clone()).unwrap();
        let t1 = Instant::now();
        while t1.elapsed() < Duration::from_secs(2).min(limit) {
            if let Ok(Some((rid, resp))) = client.receive_response() {
                if rid == id {
                    return resp;
                }
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    panic!("no answer within {limit:?}");
}

impl Composer {
    fn new(domain: u16) -> Self {
        let (ctx, mut node) = peer_node(domain, "composer");
        let base = "/ComponentManager/_container";
        fn client<
            Req: ros2_client::Message + Clone + 'static,
            Resp: ros2_client::Message + 'static,
        >(
            node: &mut ros2_client::Node,
            name: &str,
            ty: &str,
        ) -> Client<Req, Resp> {
            node.create_client::<Req, Resp>(
                ServiceMapping::Enhanced,
                &Name::parse(name).unwrap(),
                &ServiceTypeName::new("composition_interfaces", ty),
                host::reliable_qos(10),
                host::reliable_qos(10),
            )
            .unwrap()
        }
        Composer {
            load: client(&mut node, &format!("{base}/load_node"), "LoadNode"),
            unload: client(&mut node, &format!("{base}/unload_node"), "UnloadNode"),
            list: client(&mut node, &format!("{base}/list_nodes"), "ListNodes"),
            node,
            _ctx: ctx,
        }
    }

    fn names(&self) -> Vec<(u64, String)> {
        let r = call(&self.list, ListNodesRequest::default(), T);
        assert_eq!(r.full_node_names.len(), r.unique_ids.len());
        r.unique_ids.into_iter().zip(r.full_node_names).collect()
    }

    /// A prediction feed of the gearbox in `ns`.
    fn gearbox(&mut self, ns: &str) -> (Publisher<Float64>, Subscription<Prediction>) {
        let rel = host::reliable_qos(1000);
        let t = self
            .node
            .create_topic(
                &Name::parse(&format!("{ns}/shaft_speed")).unwrap(),
                types::float64(),
                &rel,
            )
            .unwrap();
        let p = self
            .node
            .create_topic(
                &Name::parse(&format!("{ns}/gearbox_monitor/prediction")).unwrap(),
                types::ours("Prediction"),
                &rel,
            )
            .unwrap();
        (
            self.node.create_publisher(&t, Some(rel.clone())).unwrap(),
            self.node.create_subscription(&p, Some(rel)).unwrap(),
        )
    }
}

/// Publishes `w` until a prediction for it arrives (at most `limit`).
fn prediction(
    feed: &(Publisher<Float64>, Subscription<Prediction>),
    w: f64,
    limit: Duration,
) -> Option<Prediction> {
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        feed.0.publish(Float64 { data: w }).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        if let Some(p) = drain(&feed.1).into_iter().find(|p| p.shaft_speed == w) {
            return Some(p);
        }
    }
    None
}

fn load_request(ns: &str, margin: Option<f64>, extra: Vec<raw::Parameter>) -> LoadNodeRequest {
    LoadNodeRequest {
        package_name: PACKAGE.into(),
        plugin_name: PLUGIN.into(),
        node_namespace: ns.into(),
        parameters: margin
            .map(|m| raw::Parameter {
                name: "alarm.margin".into(),
                value: ros2_client::parameters::ParameterValue::Double(m).into(),
            })
            .into_iter()
            .collect(),
        extra_arguments: extra,
        ..Default::default()
    }
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn a_container_serves_its_fleet_loads_lists_and_unloads_and_refuses_what_it_cannot_load() {
    let domain = 151;
    let (dir, fleet) = fleet_dir(
        "container",
        "surrogate_cache: cache\ngearboxes:\n  - {namespace: /line1/gb01, params: {alarm.margin: 0.12}}\n  - {namespace: /line1/gb02}\n  - {namespace: /line1/gb03, config: bad.yaml}\n",
    );
    std::fs::write(dir.join("bad.yaml"), "model: 3\n").unwrap();
    let (child, log) = container(&fleet, domain);
    assert!(log.contains("ready: 2 of 3 gearboxes serving"), "{log}");
    started_low_and_came_back(&child, &log);
    assert!(log.contains("not loaded: /line1/gb03"), "{log}");
    assert!(log.contains("bad.yaml"), "{log}");
    // One build for both (the second shares it), written to the cache.
    assert_eq!(log.matches("cached in").count(), 1, "{log}");
    assert_eq!(log.matches("shared with a gearbox").count(), 1, "{log}");

    let mut c = Composer::new(domain);
    let mut names: Vec<String> = c.names().into_iter().map(|(_, n)| n).collect();
    names.sort();
    assert_eq!(
        names,
        ["/line1/gb01/gearbox_monitor", "/line1/gb02/gearbox_monitor"]
    );

    // Each gearbox answers on its own topics, with its own settings.
    let w = 600.0;
    let gb01 = c.gearbox("/line1/gb01");
    let gb02 = c.gearbox("/line1/gb02");
    let p1 = prediction(&gb01, w, T).expect("gb01 answers");
    let p2 = prediction(&gb02, w, T).expect("gb02 answers");
    assert_eq!(
        (p1.mean, p1.upper),
        (p2.mean, p2.upper),
        "one model, one band"
    );
    assert!(
        (p1.alarm_threshold / p1.upper - 1.12).abs() < 1e-12,
        "{p1:?}"
    );
    assert!(p2.alarm_threshold / p2.upper < 1.12, "{p2:?}");

    // Load a third at run time, with a parameter of its own.
    let r = call(
        &c.load,
        load_request("/line1/gb04", Some(0.2), Vec::new()),
        Duration::from_secs(60),
    );
    assert!(r.success, "{}", r.error_message);
    assert_eq!(r.full_node_name, "/line1/gb04/gearbox_monitor");
    let gb04 = c.gearbox("/line1/gb04");
    let p4 = prediction(&gb04, w, T).expect("the loaded gearbox answers");
    assert!(
        (p4.alarm_threshold / p4.upper - 1.2).abs() < 1e-12,
        "{p4:?}"
    );
    let listed = c.names();
    assert_eq!(listed.len(), 3);
    assert!(
        listed.contains(&(r.unique_id, r.full_node_name.clone())),
        "{listed:?}"
    );

    // What it cannot load is refused, with the reason, and changes nothing.
    let dup = call(&c.load, load_request("/line1/gb04", None, Vec::new()), T);
    assert!(
        !dup.success && dup.error_message.contains("already"),
        "{dup:?}"
    );
    let mut wrong = load_request("/line1/gb05", None, Vec::new());
    wrong.plugin_name = "demo_nodes_cpp::Talker".into();
    let wrong = call(&c.load, wrong, T);
    assert!(
        !wrong.success && wrong.error_message.contains("demo_nodes_cpp::Talker"),
        "{wrong:?}"
    );
    let cfg = raw::Parameter {
        name: "config".into(),
        value: ros2_client::parameters::ParameterValue::String(
            dir.join("bad.yaml").display().to_string(),
        )
        .into(),
    };
    let bad = call(&c.load, load_request("/line1/gb06", None, vec![cfg]), T);
    assert!(
        !bad.success && bad.error_message.contains("bad.yaml"),
        "{bad:?}"
    );
    let param = call(
        &c.load,
        load_request("/line1/gb07", Some(-3.0), Vec::new()),
        T,
    );
    assert!(
        !param.success && param.error_message.contains("alarm.margin"),
        "{param:?}"
    );
    assert_eq!(c.names().len(), 3);

    // Unloaded, it leaves; the others stay.
    let u = call(
        &c.unload,
        UnloadNodeRequest {
            unique_id: r.unique_id,
        },
        T,
    );
    assert!(u.success, "{}", u.error_message);
    let left: Vec<u64> = c.names().into_iter().map(|(id, _)| id).collect();
    assert_eq!(left.len(), 2);
    assert!(!left.contains(&r.unique_id));
    drain(&gb04.1);
    assert!(
        prediction(&gb04, w + 1.0, Duration::from_secs(2)).is_none(),
        "an unloaded gearbox answered"
    );
    assert!(
        prediction(&gb01, w + 1.0, T).is_some(),
        "gb01 after the unload"
    );
    let none = call(&c.unload, UnloadNodeRequest { unique_id: 999 }, T);
    assert!(
        !none.success && none.error_message.contains("999"),
        "{none:?}"
    );
    stop(child);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The flood: 200 times the feed's rate [samples/s].
const FLOOD_HZ: u64 = 20_000;

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn a_gearbox_flooded_with_bad_samples_does_not_starve_the_others() {
    let domain = 152;
    let (dir, fleet) = fleet_dir(
        "flood",
        "gearboxes:\n  - {namespace: /a}\n  - {namespace: /b}\n",
    );
    let (child, _) = container(&fleet, domain);
    let mut c = Composer::new(domain);
    let a = c.gearbox("/a");
    let b = c.gearbox("/b");
    assert!(prediction(&a, 600.0, T).is_some() && prediction(&b, 600.0, T).is_some());
    drop(b);
    drain(&a.1);
    // /b gets bad samples as fast as one thread can publish them while /a gets 100 Hz of
    // good ones for 5 s.
    // The flooder is a process of its own on the network: here, a Context of its own.
    let mut flooder_side = Composer::new(domain);
    let (bad, _) = flooder_side.gearbox("/b");
    let flood = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
    let f2 = flood.clone();
    let rate: u64 = std::env::var("GEARBOX_FLOOD_HZ")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(FLOOD_HZ);
    let flooder = std::thread::spawn(move || {
        let _keep = flooder_side;
        let t0 = Instant::now();
        let mut n = 0u64;
        while f2.load(Ordering::Relaxed) {
            for v in [f64::NAN, -1.0, f64::INFINITY, 1e9] {
                let _ = bad.publish(Float64 { data: v });
                n += 1;
            }
            // Paced to `rate` samples per second.
            let due = Duration::from_secs_f64(n as f64 / rate as f64);
            if let Some(wait) = due.checked_sub(t0.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        n
    });
    let mut sent = Vec::new();
    let mut got = std::collections::HashSet::new();
    for k in 0..500 {
        let w = 600.0 + k as f64 * 1e-3;
        a.0.publish(Float64 { data: w }).unwrap();
        sent.push(w);
        for p in drain(&a.1) {
            got.insert(p.shaft_speed.to_bits());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    flood.store(false, Ordering::Relaxed);
    let flooded = flooder.join().unwrap();
    let t0 = Instant::now();
    while got.len() < sent.len() && t0.elapsed() < Duration::from_secs(5) {
        for p in drain(&a.1) {
            got.insert(p.shaft_speed.to_bits());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let answered = sent.iter().filter(|w| got.contains(&w.to_bits())).count();
    assert!(
        flooded as f64 > 0.5 * 5.0 * rate as f64,
        "the flood was only {flooded} samples"
    );
    assert_eq!(
        answered,
        sent.len(),
        "/a answered {answered} of {} beside a flood of {flooded}",
        sent.len()
    );
    // The flooded gearbox lives on.
    let (tb, pb) = c.gearbox("/b");
    assert!(
        prediction(&(tb, pb), 601.0, T).is_some(),
        "/b after the flood"
    );
    stop(child);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[ignore = "needs the ros-jazzy venv and the built messages: run tests/interop/node.sh"]
fn rclpy_loads_lists_and_unloads_gearboxes_as_ros2_component_does() {
    let domain = 153;
    let (dir, fleet) = fleet_dir("rclpy_comp", "gearboxes:\n  - {namespace: /line1/gb01}\n");
    let (child, _) = container(&fleet, domain);
    let out = rclpy_json(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/interop/rclpy_composition.py"
        ),
        domain,
        &[],
    );
    stop(child);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        v["containers"],
        serde_json::json!(["/ComponentManager"]),
        "{v}"
    );
    assert_eq!(
        v["before"],
        serde_json::json!(["/line1/gb01/gearbox_monitor"]),
        "{v}"
    );
    assert_eq!(v["load"]["success"], true, "{v}");
    assert_eq!(v["load"]["name"], "/line1/gb02/gearbox_monitor", "{v}");
    assert_eq!(v["listed"].as_array().unwrap().len(), 2, "{v}");
    assert_eq!(v["in_graph_after_load"], true, "{v}");
    let p = &v["prediction"];
    let (upper, threshold) = (
        p["upper"].as_f64().unwrap(),
        p["threshold"].as_f64().unwrap(),
    );
    assert!(
        (threshold / upper - 1.25).abs() < 1e-12,
        "its own alarm.margin: {v}"
    );
    assert_eq!(v["unload"]["success"], true, "{v}");
    assert_eq!(v["in_graph_after_unload"], false, "{v}");
    assert_eq!(
        v["after"],
        serde_json::json!(["/line1/gb01/gearbox_monitor"]),
        "{v}"
    );
    assert_eq!(v["unknown"]["success"], false, "{v}");
    let _ = std::fs::remove_dir_all(&dir);
}
