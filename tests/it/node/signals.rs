//! `gearbox_monitor run` as a process: SIGINT, SIGTERM and SIGHUP stop it cleanly at any time —
//! during the first surrogate build too — and a node name ROS 2 would refuse is refused before
//! anything is built (issue 13, item 7). The signal tests start DDS, so they are `#[ignore]`d and
//! run by tests/interop/node.sh inside `unshare --net`.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn run(extra: &[&str], domain: u16) -> Child {
    Command::new(env!("CARGO_BIN_EXE_gearbox_monitor"))
        .arg("run")
        .args(extra)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .env("RUST_LOG", "error")
        .env("RUST_BACKTRACE", "0")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: kill(2) on our own child's pid.
    assert_eq!(unsafe { libc::kill(child.id() as i32, sig) }, 0);
}

/// Waits for the child to exit (at most `limit`): its exit code and stderr.
fn finish(mut child: Child, limit: Duration) -> (Option<i32>, String) {
    let t0 = Instant::now();
    loop {
        if let Some(_status) = child.try_wait().unwrap() {
            let o = child.wait_with_output().unwrap();
            return (
                o.status.code(),
                String::from_utf8_lossy(&o.stderr).into_owned(),
            );
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            panic!("still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
#[ignore = "starts DDS: run by tests/interop/node.sh inside unshare --net"]
fn a_signal_during_the_surrogate_build_stops_the_node_cleanly() {
    for (sig, name, domain) in [
        (libc::SIGTERM, "SIGTERM", 141),
        (libc::SIGINT, "SIGINT", 142),
    ] {
        let child = run(&[], domain);
        // The build of the built-in system takes about a second: signal well inside it.
        std::thread::sleep(Duration::from_millis(200));
        signal(&child, sig);
        let (code, stderr) = finish(child, Duration::from_secs(10));
        assert_eq!(code, Some(0), "{name}: {stderr}");
        assert!(
            stderr.contains(&format!("{name} during the surrogate build: stopped")),
            "{name}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

#[test]
#[ignore = "starts DDS: run by tests/interop/node.sh inside unshare --net"]
fn sighup_stops_a_serving_node_cleanly() {
    let mut child = run(&[], 143);
    // Wait until it serves (its start-up line), then hang up.
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let t0 = Instant::now();
    while !line.contains("built in") {
        line.clear();
        assert!(
            err.read_line(&mut line).unwrap() > 0,
            "stderr closed before serving"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "not serving after 60 s"
        );
    }
    signal(&child, libc::SIGHUP);
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0), "{rest}");
    assert!(
        rest.contains("SIGHUP: stopping") && rest.contains("stopped"),
        "{rest}"
    );
}

#[test]
fn a_bad_node_name_is_refused_before_the_build() {
    let cfg = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/default.yaml"))
        .unwrap();
    // (A relative namespace gets its leading `/` and a trailing `/` is dropped, as in rclcpp.)
    for (from, to, want) in [
        (
            "node_name: gearbox_monitor",
            "node_name: 9lives",
            "node name `9lives`: must not start with a digit",
        ),
        (
            "node_name: gearbox_monitor",
            "node_name: gear-box",
            "node name `gear-box`: character '-' at 4",
        ),
        (
            "namespace: /",
            "namespace: /plant//a",
            "namespace `/plant//a`: has an empty part",
        ),
        (
            "namespace: /",
            "namespace: /7plant",
            "namespace `/7plant`: part `7plant` must not start with a digit",
        ),
    ] {
        assert!(cfg.contains(from));
        let path = std::env::temp_dir().join(format!("gm_badname_{}.yaml", std::process::id()));
        std::fs::write(&path, cfg.replacen(from, to, 1)).unwrap();
        let t0 = Instant::now();
        let child = run(&["--config", path.to_str().unwrap()], 144);
        let (code, stderr) = finish(child, Duration::from_secs(20));
        assert_eq!(code, Some(1), "{to}: {stderr}");
        assert!(stderr.contains(want), "{to}: {stderr}");
        // Refused before the surrogate build (about a second) and before DDS started.
        assert!(
            t0.elapsed() < Duration::from_millis(900),
            "{to}: took {:?}",
            t0.elapsed()
        );
        assert!(!stderr.contains("built in"), "{stderr}");
    }
}
