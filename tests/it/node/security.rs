//! DDS Security (SROS2) end to end (issue 13): `gearbox_monitor run` as a process under
//! `ROS_SECURITY_STRATEGY=Enforce`, with a keystore made by `gearbox_monitor keystore`, against
//! peers that are second ros2-client participants in this process (RustDDS's builtin plugins:
//! no independent DDS with security support installs here — the PyPI FastDDS and CycloneDDS
//! builds carry no security plugins; README §DDS Security says how that was checked).
//!
//! The matrix, under sros2's encrypting governance and under authentication and access control
//! alone: an enrolled peer exchanges speed and predictions with the node; a peer without
//! credentials, and one whose credentials another CA signed, neither receive predictions nor get
//! a speed accepted; permissions that do not grant a topic are enforced; Enforce without a usable
//! enclave refuses to start, saying why; Permissive without one runs unsecured, saying so.
//! Secured payloads of every length get through, encrypted or signed (the RustDDS fix in
//! vendor/rustdds/PATCHES.md).
//! `#[ignore]`d: tests/interop/node.sh runs them inside `unshare --net`.

use super::*;
use gearbox_monitor::security::{Enclave, Resolved};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_gearbox_monitor");

fn keystore(args: &[&str]) {
    let out = Command::new(BIN)
        .arg("keystore")
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "keystore {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A keystore with enclaves `/gearbox_monitor` (everything), `/peer` (everything) and
/// `/limited` (may publish `/shaft_speed` only), for `domain`, with `--protection protection`.
fn make_keystore(root: &Path, domain: u16, protection: &str) {
    let _ = std::fs::remove_dir_all(root);
    let (r, d) = (root.to_str().unwrap(), domain.to_string());
    keystore(&["create", r, "--domain", &d, "--protection", protection]);
    keystore(&["enclave", r, "/gearbox_monitor", "--domain", &d]);
    keystore(&["enclave", r, "/peer", "--domain", &d]);
    keystore(&[
        "enclave",
        r,
        "/limited",
        "--domain",
        &d,
        "--publish",
        "/shaft_speed",
    ]);
}

fn node_env(cmd: &mut Command, domain: u16, ks: &Path, strategy: &str) {
    cmd.env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .env("RUST_LOG", "error")
        .env("RUST_BACKTRACE", "0")
        .env("ROS_SECURITY_ENABLE", "true")
        .env("ROS_SECURITY_STRATEGY", strategy)
        .env("ROS_SECURITY_KEYSTORE", ks);
}

fn start_node(domain: u16, ks: &Path, log: &Path) -> Child {
    let mut cmd = Command::new(BIN);
    cmd.args(["run", "--ros-args", "--enclave", "/gearbox_monitor"]);
    node_env(&mut cmd, domain, ks, "Enforce");
    cmd.stdout(Stdio::null())
        .stderr(Stdio::from(std::fs::File::create(log).unwrap()))
        .spawn()
        .unwrap()
}

/// A node run that must end by itself within `timeout` (a refusal).
fn run_to_end(domain: u16, ks: &Path, strategy: &str, enclave: &str, timeout: Duration) -> Output {
    let mut cmd = Command::new(BIN);
    cmd.args(["run", "--ros-args", "--enclave", enclave]);
    node_env(&mut cmd, domain, ks, strategy);
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > timeout {
            let _ = child.kill();
            panic!("still running after {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

/// A peer participant: secured with `enclave` of `ks`, or plain.
struct SecurePeer {
    speed: Option<Publisher<Float64>>,
    prediction: Option<Subscription<Prediction>>,
    /// Why a subscription to the predictions was refused, if it was.
    refused: Option<String>,
    /// Why a publisher of the speed was refused, if it was.
    speed_refused: Option<String>,
    _node: ros2_client::Node,
    _ctx: Context,
}

fn peer(domain: u16, name: &str, enclave: Option<(&Path, &str)>) -> SecurePeer {
    let (ctx, mut node) = secured_node(domain, name, enclave);
    let qos = host::reliable_qos(1000);
    let t_speed = node
        .create_topic(
            &Name::parse("/shaft_speed").unwrap(),
            types::float64(),
            &qos,
        )
        .unwrap();
    let (speed, speed_refused) = match node.create_publisher(&t_speed, Some(qos.clone())) {
        Ok(p) => (Some(p), None),
        Err(e) => (None, Some(format!("{e:?}"))),
    };
    // Access control may refuse the topic itself, or the reader on it.
    let (prediction, refused) = match node
        .create_topic(
            &Name::parse("/gearbox_monitor/prediction").unwrap(),
            types::ours("Prediction"),
            &qos,
        )
        .map_err(|e| format!("{e:?}"))
        .and_then(|t| {
            node.create_subscription(&t, Some(qos))
                .map_err(|e| format!("{e:?}"))
        }) {
        Ok(s) => (Some(s), None),
        Err(e) => (None, Some(e)),
    };
    SecurePeer {
        speed,
        speed_refused,
        prediction,
        refused,
        _node: node,
        _ctx: ctx,
    }
}

/// A participant on `domain` (localhost only), secured with `enclave` of a keystore or plain, and
/// a node `name` on it.
fn secured_node(
    domain: u16,
    name: &str,
    enclave: Option<(&Path, &str)>,
) -> (Context, ros2_client::Node) {
    let security = match enclave {
        Some((ks, e)) => Resolved::Secure(Enclave {
            name: e.into(),
            dir: ks.join("enclaves").join(e.trim_start_matches('/')),
        }),
        None => Resolved::Off,
    };
    peer_node_secured(domain, name, &security)
}

impl SecurePeer {
    fn publish(&self, w: f64) {
        if let Some(p) = &self.speed {
            let _ = p.publish(Float64 { data: w });
        }
    }
    fn predictions(&self) -> Vec<Prediction> {
        self.prediction.as_ref().map(drain).unwrap_or_default()
    }
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gm_sec_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn enforce_without_a_usable_enclave_refuses_to_start_and_says_why() {
    let domain = 78;
    let dir = temp("enforce");
    let ks = dir.join("keystore");
    make_keystore(&ks, domain, "encrypt");
    let quick = Duration::from_secs(60);
    // 1. No such enclave: refused before the surrogate is built.
    let out = run_to_end(domain, &ks, "Enforce", "/absent", quick);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("enclave `/absent` has no directory") && err.contains("refusing to start"),
        "{err}"
    );
    assert!(
        !err.contains("built in"),
        "refused before the surrogate build: {err}"
    );
    // 2. A key.pem from another enclave: RustDDS would start with it ("DDS Security on") and
    //    then never complete a handshake, saying nothing; refused before DDS starts.
    std::fs::copy(
        ks.join("enclaves/limited/key.pem"),
        ks.join("enclaves/peer/key.pem"),
    )
    .unwrap();
    let out = run_to_end(domain, &ks, "Enforce", "/peer", quick);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("enclave `/peer`")
            && err.contains("key.pem is not the private key of cert.pem")
            && err.contains("refusing to start"),
        "{err}"
    );
    assert!(!err.contains("DDS Security on"), "{err}");
    // 3. A file missing.
    std::fs::remove_file(ks.join("enclaves/peer/key.pem")).unwrap();
    let out = run_to_end(domain, &ks, "Enforce", "/peer", quick);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("lacks key.pem"),
        "{err}"
    );
    // 4. An identity another CA signed: RustDDS refuses to validate it.
    let foreign = dir.join("foreign");
    make_keystore(&foreign, domain, "encrypt");
    for f in ["cert.pem", "key.pem"] {
        std::fs::copy(
            foreign.join("enclaves/gearbox_monitor").join(f),
            ks.join("enclaves/gearbox_monitor").join(f),
        )
        .unwrap();
    }
    let out = run_to_end(domain, &ks, "Enforce", "/gearbox_monitor", quick);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("enclave `/gearbox_monitor`") && err.contains("refused"),
        "{err}"
    );
    // 5. A permissions document changed after signing.
    let p = ks.join("enclaves/limited/permissions.p7s");
    let text = std::fs::read_to_string(&p).unwrap();
    std::fs::write(
        &p,
        text.replacen("<default>DENY</default>", "<default>ALLOW</default>", 1),
    )
    .unwrap();
    let out = run_to_end(domain, &ks, "Enforce", "/limited", quick);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("enclave `/limited`") && err.contains("refused"),
        "{err}"
    );
    // 6. A value rcl would read as "off" is refused, naming it.
    let mut cmd = Command::new(BIN);
    cmd.args(["run"]);
    node_env(&mut cmd, domain, &ks, "Enforce");
    let out = cmd.env("ROS_SECURITY_ENABLE", "True").output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("ROS_SECURITY_ENABLE=`True`"),
        "{err}"
    );
    // 7. Permissive without an enclave: runs, unsecured, and says so.
    let mut cmd = Command::new(BIN);
    cmd.args(["run", "--ros-args", "--enclave", "/absent"]);
    node_env(&mut cmd, domain, &ks, "Permissive");
    let log = dir.join("permissive.log");
    let mut child = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::from(std::fs::File::create(&log).unwrap()))
        .spawn()
        .unwrap();
    wait_for_line(&log, "ready in", &mut child, quick);
    let _ = child.kill();
    let _ = child.wait();
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(
        text.contains("running WITHOUT security") && text.contains("/absent"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn permissions_that_do_not_grant_a_topic_are_enforced() {
    let domain = 79;
    let dir = temp("permissions");
    let ks = dir.join("keystore");
    make_keystore(&ks, domain, "encrypt");
    // `/limited` may publish the speed and nothing else: its reader of the predictions is
    // refused by its own access control, from the signed document.
    let limited = peer(domain, "limited", Some((&ks, "/limited")));
    assert!(
        limited.speed_refused.is_none(),
        "{:?}",
        limited.speed_refused
    );
    let why = limited
        .refused
        .clone()
        .expect("a reader its permissions do not grant");
    assert!(
        why.contains("not allowed by security") && why.contains("rt/gearbox_monitor/prediction"),
        "{why}"
    );
    // `/peer` (every topic) may do both; a participant without security is not checked.
    let full = peer(domain, "full", Some((&ks, "/peer")));
    assert!(full.refused.is_none() && full.speed_refused.is_none());
    // The same enclave with a grant for another domain may not join this one at all.
    let other = dir.join("other");
    make_keystore(&other, domain + 1, "encrypt");
    let env = RosEnv {
        domain_id: domain,
        discovery_range: gearbox_monitor::ros_args::DiscoveryRange::Localhost,
        static_peers: Vec::new(),
    };
    let e = host::context_for(
        &env,
        &Resolved::Secure(Enclave {
            name: "/peer".into(),
            dir: other.join("enclaves/peer"),
        }),
    )
    .err()
    .expect("a grant for another domain");
    assert!(e.to_string().contains("enclave `/peer`"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn only_enrolled_permitted_participants_exchange_with_a_secured_node() {
    exchange_matrix(75, "none");
}

/// The same matrix under sros2's own governance: discovery, liveliness and data encrypted, RTPS
/// messages signed. It failed with the crates.io RustDDS 0.15.1, whose readers could not decrypt
/// the node's predictions (vendor/rustdds/PATCHES.md).
#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn only_enrolled_permitted_participants_exchange_under_sros2s_encrypting_governance() {
    exchange_matrix(77, "encrypt");
}

/// std_msgs/String, for payloads of any length.
#[derive(serde::Serialize, serde::Deserialize, Debug, Clone, PartialEq)]
struct Text {
    data: String,
}
impl ros2_client::Message for Text {}

/// RustDDS 0.15.1 lost every secured sample whose encoded payload is not a multiple of 4 bytes
/// long: it looked for the CryptoFooter at the very end of the payload, which RTPS pads to 4
/// bytes (vendor/rustdds/PATCHES.md). Strings of 0-7 characters make CDR payloads of 9-16 bytes,
/// every length modulo 4 twice; each must arrive under encryption (AES-GCM, whose content gives
/// its own length) and under signing only (AES-GMAC, where the padding is found by the MAC).
#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn secured_payloads_of_every_length_modulo_4_arrive() {
    for (domain, protection) in [(68, "encrypt"), (69, "sign")] {
        let dir = temp(&format!("payload_{protection}"));
        let ks = dir.join("keystore");
        make_keystore(&ks, domain, protection);
        let (_ca, mut a) = secured_node(domain, "writer", Some((&ks, "/peer")));
        let (_cb, mut b) = secured_node(domain, "reader", Some((&ks, "/gearbox_monitor")));
        // Best effort: a reliable reader would stall behind the first lost sample, hiding which
        // lengths get through.
        let qos = host::telemetry_qos();
        let name = Name::parse("/lengths").unwrap();
        let ty = ros2_client::MessageTypeName::new("std_msgs", "String");
        let ta = a.create_topic(&name, ty.clone(), &qos).unwrap();
        let tb = b.create_topic(&name, ty, &qos).unwrap();
        let w: Publisher<Text> = a.create_publisher(&ta, Some(qos.clone())).unwrap();
        let r: Subscription<Text> = b.create_subscription(&tb, Some(qos)).unwrap();
        let sent: Vec<String> = (0..8).map(|n| "x".repeat(n)).collect();
        let mut got = std::collections::BTreeSet::new();
        let t0 = Instant::now();
        while got.len() < sent.len() && t0.elapsed() < Duration::from_secs(90) {
            for t in &sent {
                let _ = w.publish(Text { data: t.clone() });
            }
            std::thread::sleep(Duration::from_millis(100));
            got.extend(drain(&r).into_iter().map(|t| t.data.len()));
        }
        let lost: Vec<usize> = (0..sent.len()).filter(|n| !got.contains(n)).collect();
        assert!(
            lost.is_empty(),
            "{protection}: strings of these lengths never arrived: {lost:?} (received {got:?})"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// Waits up to `timeout` for `needle` in the log a node process writes; panics, with the log, if
/// the node exits or the time runs out first.
fn wait_for_line(log: &Path, needle: &str, node: &mut Child, timeout: Duration) {
    let t0 = Instant::now();
    loop {
        let text = std::fs::read_to_string(log).unwrap_or_default();
        if text.contains(needle) {
            return;
        }
        if let Some(status) = node.try_wait().unwrap() {
            panic!("the node exited ({status}) before saying `{needle}`: {text}");
        }
        if t0.elapsed() > timeout {
            let stacks = stacks_of(node.id());
            let _ = node.kill();
            panic!("no `{needle}` from the node in {timeout:?}: {text}\nits threads:\n{stacks}");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Every thread's stack of process `pid`, by gdb where it is installed (.ci/run installs it), so
/// that a node that hangs says where.
fn stacks_of(pid: u32) -> String {
    match Command::new("gdb")
        .args([
            "-p",
            &pid.to_string(),
            "-batch",
            "-ex",
            "thread apply all bt",
        ])
        .output()
    {
        Ok(out) => String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter(|l| l.starts_with('#') || l.starts_with("Thread"))
            .collect::<Vec<_>>()
            .join("\n"),
        Err(e) => format!("(no gdb: {e})"),
    }
}

/// A secured node and the keystores of its peers.
struct SecuredNode {
    /// The test's folder.
    dir: PathBuf,
    /// The node's stderr.
    log: PathBuf,
    /// The keystore the node and the enrolled peers share.
    ks: PathBuf,
    /// A keystore with the same enclave names under another CA.
    foreign: PathBuf,
    node: Child,
}

/// A keystore of `protection` and a foreign one under `temp(name)`, and the node started with
/// the first, once it says it is ready: the exchange windows count from its readiness line, not
/// from its start, because a loaded machine can take most of a minute for the surrogate build
/// (seen in CI).
fn start_secured_node(name: &str, domain: u16, protection: &str) -> SecuredNode {
    let dir = temp(name);
    let ks = dir.join("keystore");
    make_keystore(&ks, domain, protection);
    let foreign = dir.join("foreign");
    make_keystore(&foreign, domain, protection);
    let log = dir.join("node.log");
    let mut node = start_node(domain, &ks, &log);
    wait_for_line(
        &log,
        "DDS Security on, enclave /gearbox_monitor",
        &mut node,
        Duration::from_secs(180),
    );
    SecuredNode {
        dir,
        log,
        ks,
        foreign,
        node,
    }
}

/// The matrix under a keystore of `protection` on `domain`.
fn exchange_matrix(domain: u16, protection: &str) {
    let SecuredNode {
        dir,
        log,
        ks,
        foreign,
        mut node,
    } = start_secured_node(&format!("matrix_{protection}"), domain, protection);
    let enrolled = peer(domain, "enrolled", Some((&ks, "/peer")));
    let plain = peer(domain, "plain", None);
    let impostor = peer(domain, "impostor", Some((&foreign, "/peer")));
    let limited = peer(domain, "limited", Some((&ks, "/limited")));
    // Each publishes its own speed, so the node's predictions say whose sample it took.
    let (w_enrolled, w_plain, w_impostor, w_limited) = (600.0, 610.0, 620.0, 630.0);
    let mut seen: HashMap<&str, Vec<f64>> = HashMap::new();
    let t0 = Instant::now();
    let mut first = None;
    while t0.elapsed() < Duration::from_secs(120) {
        enrolled.publish(w_enrolled);
        plain.publish(w_plain);
        impostor.publish(w_impostor);
        limited.publish(w_limited);
        std::thread::sleep(Duration::from_millis(20));
        for (who, p) in [
            ("enrolled", &enrolled),
            ("plain", &plain),
            ("impostor", &impostor),
        ] {
            seen.entry(who)
                .or_default()
                .extend(p.predictions().iter().map(|p| p.shaft_speed));
        }
        let e = &seen["enrolled"];
        if first.is_none() && e.contains(&w_enrolled) && e.contains(&w_limited) {
            first = Some(t0.elapsed());
        }
        // After both allowed speeds came back, watch five more seconds for any leak.
        if first.is_some_and(|f| t0.elapsed() > f + Duration::from_secs(5)) {
            break;
        }
    }
    let _ = node.kill();
    let _ = node.wait();
    let stderr = std::fs::read_to_string(&log).unwrap();
    assert!(
        stderr.contains("DDS Security on, enclave /gearbox_monitor"),
        "the node says it is secured: {stderr}"
    );
    assert!(first.is_some(), "the enrolled peer got predictions of its own and the limited peer's speed: {seen:?}\n{stderr}");
    let e = &seen["enrolled"];
    // Unauthenticated and foreign-CA participants: their speeds never reached the node, and
    // nothing reached them.
    assert!(!e.contains(&w_plain) && !e.contains(&w_impostor), "{e:?}");
    assert!(seen["plain"].is_empty(), "{:?}", seen["plain"]);
    assert!(seen["impostor"].is_empty(), "{:?}", seen["impostor"]);
    // The limited enclave may publish the speed (accepted above) but not read predictions.
    let why = limited
        .refused
        .expect("a subscription its permissions do not grant");
    assert!(why.to_lowercase().contains("security"), "{why}");
    assert!(enrolled.refused.is_none() && plain.refused.is_none());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The Python of the venv with the `cyclonedds` 0.10.2 binding built against Debian's Cyclone DDS
/// and its security plugins (tests/interop/setup.sh makes it): `GEARBOX_CYCLONE_SEC_PYTHON`, else
/// `~/.cache/gearbox_monitor/cyclone-sec-venv/bin/python`. Without it the Cyclone test is skipped,
/// saying so, except in CI (`CI=true`), where setup.sh must have made it.
fn cyclone_security_python() -> Option<PathBuf> {
    let python = std::env::var_os("GEARBOX_CYCLONE_SEC_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(std::env::var_os("HOME").unwrap_or_default())
                .join(".cache/gearbox_monitor/cyclone-sec-venv/bin/python")
        });
    if python.is_file() {
        return Some(python);
    }
    let why = format!(
        "no Cyclone DDS security venv at {} (tests/interop/setup.sh makes it, after \
         `apt-get install cyclonedds-dev`)",
        python.display()
    );
    assert!(std::env::var("CI").as_deref() != Ok("true"), "{why}");
    eprintln!("SKIPPED cyclone_dds_with_its_security_plugins: {why}");
    None
}

/// What a Cyclone peer (tests/interop/cyclone_secure_peer.py) printed so far: the shaft speeds of
/// the predictions it received, and whether its own access control refused its reader.
fn cyclone_peer_output(out: &Path) -> (Vec<f64>, Option<String>) {
    let text = std::fs::read_to_string(out).unwrap_or_default();
    let (mut speeds, mut refused) = (Vec::new(), None);
    // The last line may be partly written: only whole lines count.
    for line in text.lines().filter(|l| l.ends_with('}')) {
        let v: serde_json::Value = serde_json::from_str(line).unwrap_or_default();
        match v["ev"].as_str() {
            Some("pred") => speeds.extend(v["w"].as_f64()),
            Some("refused") if v["what"] == "reader" => refused = Some(v["why"].to_string()),
            _ => {}
        }
    }
    (speeds, refused)
}

/// Interop with another DDS Security implementation: Cyclone DDS 0.10.2 with its own builtin
/// plugins (Debian's libddsc0debian), configured from enclaves of a keystore made by
/// `gearbox_monitor keystore`, under sros2's encrypting governance, as a plant on rmw_cyclonedds
/// would be. An enrolled Cyclone peer's speed reaches the node and the node's predictions reach
/// it; a Cyclone peer without security, one whose certificate another CA signed and one whose
/// permissions do not grant the predictions get none, and the first two's speeds never reach the
/// node (`/limited` may publish the speed: its samples are predicted). It fails without any of
/// patches 5-7 of vendor/rustdds/PATCHES.md: the handshake without DDS Security 1.1's optional
/// fields ("dh1 not found"), algorithm names with a terminating NUL ("Unknown signature algorithm
/// name"), Cyclone refusing a key material of kind NONE in the tokens of the secure discovery
/// writers ("Invalid Crypto token"); and now and then without patch 8 (crypto tokens that Cyclone
/// missed during the handshake were never resent).
#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn cyclone_dds_with_its_security_plugins_exchanges_only_as_permitted() {
    let Some(python) = cyclone_security_python() else {
        return;
    };
    let domain = 72;
    let SecuredNode {
        dir,
        log,
        ks,
        foreign,
        mut node,
    } = start_secured_node("cyclone", domain, "encrypt");
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/interop/cyclone_secure_peer.py"
    );
    let peers: Vec<(&str, f64, Option<PathBuf>)> = vec![
        ("enrolled", 640.0, Some(ks.join("enclaves/peer"))),
        ("plain", 650.0, None),
        ("limited", 660.0, Some(ks.join("enclaves/limited"))),
        ("impostor", 670.0, Some(foreign.join("enclaves/peer"))),
    ];
    let mut children = Vec::new();
    for (who, w, enclave) in &peers {
        let out = dir.join(format!("{who}.jsonl"));
        let mut cmd = Command::new(&python);
        cmd.arg(script)
            .args(["--speed", &w.to_string(), "--duration", "90"])
            .env("ROS_DOMAIN_ID", domain.to_string())
            .stdout(Stdio::from(std::fs::File::create(&out).unwrap()))
            .stderr(Stdio::from(
                std::fs::File::create(dir.join(format!("{who}.err"))).unwrap(),
            ));
        if let Some(e) = enclave {
            cmd.arg("--enclave").arg(e);
        }
        children.push((*who, out, cmd.spawn().unwrap()));
    }
    let output = |who: &str| {
        let (_, out, _) = children.iter().find(|(w, ..)| *w == who).unwrap();
        cyclone_peer_output(out)
    };
    let t0 = Instant::now();
    let mut first = None;
    while t0.elapsed() < Duration::from_secs(60) {
        let (e, _) = output("enrolled");
        if first.is_none() && e.contains(&640.0) && e.contains(&660.0) {
            first = Some(t0.elapsed());
        }
        // After both allowed speeds came back, watch three more seconds for any leak.
        if first.is_some_and(|f| t0.elapsed() > f + Duration::from_secs(3)) {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let results: HashMap<&str, (Vec<f64>, Option<String>)> =
        peers.iter().map(|(who, ..)| (*who, output(who))).collect();
    for (_, _, child) in &mut children {
        let _ = child.kill();
        let _ = child.wait();
    }
    let _ = node.kill();
    let _ = node.wait();
    let stderr = std::fs::read_to_string(&log).unwrap();
    let peer_err = |who: &str| std::fs::read_to_string(dir.join(format!("{who}.err"))).unwrap();
    let (e, _) = &results["enrolled"];
    assert!(
        first.is_some(),
        "the enrolled Cyclone peer got predictions of its own speed and the limited one's in 60 s: \
         {results:?}\nnode: {stderr}\nenrolled: {}",
        peer_err("enrolled")
    );
    eprintln!(
        "cyclone: predictions of the enrolled and the /limited peer's speeds at the enrolled peer after {:.1} s",
        first.unwrap().as_secs_f64()
    );
    // The unauthenticated and foreign-CA peers' speeds never reached the node, and nothing
    // reached them.
    assert!(!e.contains(&650.0) && !e.contains(&670.0), "{e:?}");
    assert!(results["plain"].0.is_empty(), "{results:?}");
    assert!(results["impostor"].0.is_empty(), "{results:?}");
    // `/limited` may publish the speed (predicted above) but its own access control refused it a
    // reader of the predictions.
    let (l, why) = &results["limited"];
    assert!(l.is_empty(), "{l:?}");
    assert!(
        why.is_some(),
        "Cyclone refused /limited a reader: {}",
        peer_err("limited")
    );
    assert!(results["enrolled"].1.is_none(), "{results:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
