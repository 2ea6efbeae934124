//! A failing stdout or stderr never panics the binary (issue 13, item 4): a reader that closes
//! the pipe early (`| head -c1`) ends the output quietly with the work done and rc 0; a full disk
//! (`> /dev/full`) does the work, then fails with an error that says so; a closed stderr is ignored.

use std::io::Read;
use std::process::{Command, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gearbox_monitor"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("gearbox_monitor_out_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

const SAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/sample.mcap");

#[test]
fn a_reader_that_stops_early_ends_the_output_quietly() {
    for (name, args) in [
        ("replay", vec!["replay", "--input", SAMPLE, "--out"]),
        (
            "campbell",
            vec!["campbell", "--speed-range", "1000:14000:8", "--out"],
        ),
    ] {
        let out = tmp(name);
        let mut child = bin()
            .args(&args)
            .arg(&out)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Read one byte, then close the pipe: as `| head -c1` does.
        let mut first = [0u8; 1];
        child.stdout.take().unwrap().read_exact(&mut first).unwrap();
        let o = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        assert!(o.status.success(), "{name}: {:?} {stderr}", o.status);
        // The work was done: its files are all there.
        let want: &[&str] = if name == "replay" {
            &["predictions.csv", "alarms.csv", "replay.svg"]
        } else {
            &["campbell.csv", "critical_speeds.csv", "campbell.svg"]
        };
        for f in want {
            assert!(out.join(f).exists(), "{name}: no {f}");
        }
    }
}

#[test]
fn a_full_disk_fails_the_run_with_a_message_not_a_panic() {
    let out = tmp("full");
    let o = bin()
        .args(["replay", "--input", SAMPLE, "--out"])
        .arg(&out)
        .stdout(std::fs::File::create("/dev/full").unwrap())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("writing to stdout") && stderr.contains("No space left on device"),
        "{stderr}"
    );
    assert!(
        out.join("predictions.csv").exists(),
        "the work was not done"
    );
}

#[test]
fn a_closed_stderr_is_ignored() {
    // An error to report, with stderr gone: the exit code still says so, no panic (a panic would
    // be rc 101).
    let o = bin()
        .args(["replay", "--input", "/nonexistent.mcap", "--out", "/tmp/x"])
        .stderr(std::fs::File::create("/dev/full").unwrap())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{:?}", o.status);
}
