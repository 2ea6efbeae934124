//! Nothing lost across restarts (issue 13): the alarm journal holds every alarm event the node
//! published, even after `kill -9`, and a latch held when the node died is held again after the
//! restart until acknowledged. The node runs as a process (`gearbox_monitor run`, the built-in
//! rotor surrogate); `#[ignore]`d, run by tests/interop/node.sh inside `unshare --net`.

use super::*;
use gearbox_monitor::alarm::State;
use gearbox_monitor::node::journal::parse;
use std::process::{Child, Command, Stdio};

fn start(domain: u16, journal: &std::path::Path, log: &std::path::Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_gearbox_monitor"))
        .args(["run", "--ros-args", "-p"])
        .arg(format!("journal_file:={}", journal.display()))
        .args([
            "-p",
            "alarm.latching:=true",
            "-p",
            "alarm.on_delay:=0.1",
            "-p",
            "alarm.off_delay:=0.1",
            "-p",
            "diagnostics_period:=0.2",
        ])
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .env("RUST_LOG", "error")
        .stdout(Stdio::null())
        .stderr(Stdio::from(std::fs::File::create(log).unwrap()))
        .spawn()
        .unwrap()
}

fn state_name(s: u8) -> &'static str {
    match s {
        0 => "Normal",
        1 => "Pending",
        2 => "Active",
        3 => "Clearing",
        4 => "Latched",
        _ => "?",
    }
}

#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn every_published_alarm_event_is_journaled_and_a_latch_survives_kill_9() {
    let domain = 76;
    let dir = std::env::temp_dir().join(format!("gm_journal_it_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let journal = dir.join("alarms.jsonl");
    let mut node = start(domain, &journal, &dir.join("run1.log"));
    let peer = Peer::new(domain);
    let w = 600.0; // 5730 r/min, inside the built-in surrogate's range
    let p = peer.wait_for_prediction(w, Duration::from_secs(90));
    let threshold = p.alarm_threshold;
    assert!(threshold > 0.0, "{p:?}");
    // Raise, clear (latched), raise again, and kill the node while it is raised.
    let mut seen: Vec<AlarmState> = Vec::new();
    for (ms, m) in [(500, 0.2), (600, 3.0), (600, 0.2), (600, 3.0)] {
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
    node.kill().unwrap(); // SIGKILL
    node.wait().unwrap();
    let mut published: Vec<&str> = Vec::new();
    let mut last = State::Normal as u8;
    for a in &seen {
        if a.state != last {
            published.push(state_name(a.state));
            last = a.state;
        }
    }
    assert!(
        published.contains(&"Active") && published.contains(&"Latched"),
        "the alarm went through its states: {published:?}"
    );
    let text = std::fs::read_to_string(&journal).unwrap();
    let r = parse(&text);
    assert_eq!(r.damaged, 0, "{text}");
    let journaled: Vec<String> = text
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|v| v["kind"] == "transition")
        .map(|v| v["to"].as_str().unwrap().to_string())
        .collect();
    // Every state change published before the kill is in the journal, in order (the journal
    // may hold one more: written, then killed before it went out).
    assert!(
        journaled.len() >= published.len() && journaled[..published.len()] == published[..],
        "published {published:?}, journaled {journaled:?}"
    );
    assert!(r.latched("measured"), "killed while latched: {text}");

    // Restart: the latch is held again, and a late joiner sees it at once.
    let mut node = start(domain, &journal, &dir.join("run2.log"));
    let late = Peer::new(domain);
    let t0 = Instant::now();
    let restored = loop {
        assert!(
            t0.elapsed() < Duration::from_secs(90),
            "no alarm state after the restart"
        );
        if let Some(a) = drain(&late.alarm).pop() {
            break a;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(
        (restored.state, restored.asserted, restored.latched),
        (State::Latched as u8, true, true),
        "{restored:?}"
    );
    // Acknowledged (the condition is gone): back to normal, and journaled.
    let t0 = Instant::now();
    let after = loop {
        assert!(t0.elapsed() < T, "no NORMAL after the acknowledgement");
        late.ack.publish(Empty::default()).unwrap();
        late.speed.publish(Float64 { data: w }).unwrap();
        late.measured
            .publish(Float64 {
                data: 0.2 * threshold,
            })
            .unwrap();
        std::thread::sleep(Duration::from_millis(50));
        if let Some(a) = drain(&late.alarm).into_iter().find(|a| a.state == 0) {
            break a;
        }
    };
    assert!(!after.latched);
    node.kill().unwrap();
    node.wait().unwrap();
    let text = std::fs::read_to_string(&journal).unwrap();
    let kinds: Vec<String> = text
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .map(|v| v["kind"].as_str().unwrap().to_string())
        .collect();
    let restored_at = kinds
        .iter()
        .position(|k| k == "restored")
        .expect("restored entry");
    assert!(
        kinds[restored_at..].iter().any(|k| k == "acknowledged"),
        "{kinds:?}"
    );
    assert!(!parse(&text).latched("measured"));
    let _ = std::fs::remove_dir_all(&dir);
}
