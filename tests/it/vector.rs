//! The vector test of the tracked channels with a keyphasor (`detection::vector`, docs/design.md
//! §Detection, "The vector test"), end to end on raw-signal recordings of the default model's
//! plant (`simulate --waveforms`: 40 s up and down 5600–6100 r/min, 25.6 kHz, 30 dB SNR, the
//! change at 22 s) replayed by `gearbox_monitor replay`: a turned unbalance that leaves the
//! amplitude as it was, and a small growth of the mesh-order transmission error, are alerted by
//! the vector test and by nothing else; healthy plants raise nothing. No DDS.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gearbox_monitor"))
}

/// When the simulated change sets in [s].
const FAULT: f64 = 22.0;

/// One row of `detections.csv`.
#[derive(Debug, Clone)]
struct Row {
    channel: String,
    detector: String,
    direction: String,
    onset: f64,
    size: f64,
}

/// Simulates the raw plant with `args` (seed `seed`) and replays it; the replay's directory and
/// its detections.
fn replayed(name: &str, seed: u64, args: &[&str]) -> (PathBuf, Vec<Row>) {
    replayed_on(name, seed, None, args)
}

/// [`replayed`] with the configuration `config` (YAML text) for the plant and the replay.
fn replayed_on(name: &str, seed: u64, config: Option<&str>, args: &[&str]) -> (PathBuf, Vec<Row>) {
    let dir = std::env::temp_dir().join(format!("gm-vector-{}-{name}-{seed}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rec = dir.join("raw.mcap");
    let with_config = |c: &mut Command| {
        if let Some(text) = config {
            let path = dir.join("config.yaml");
            std::fs::write(&path, text).unwrap();
            c.arg("--config").arg(path);
        }
    };
    let mut simulate = bin();
    simulate.arg("simulate");
    with_config(&mut simulate);
    let out = simulate
        .args(["--waveforms", "--seed", &seed.to_string(), "--out"])
        .arg(&rec)
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut replay = bin();
    replay.arg("replay");
    with_config(&mut replay);
    let out = replay
        .arg("--input")
        .arg(&rec)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (dir.join("out"), detections(&dir.join("out")))
}

/// The head of `diagnosis.json`: (name, probability, change, in_set) of each cause, most probable
/// first.
fn diagnosis(dir: &Path) -> Vec<(String, f64, f64, bool)> {
    let text = std::fs::read_to_string(dir.join("diagnosis.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["hypotheses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| {
            (
                h["name"].as_str().unwrap().to_string(),
                h["probability"].as_f64().unwrap(),
                h["change"].as_f64().unwrap(),
                h["in_set"].as_bool().unwrap(),
            )
        })
        .collect()
}

fn detections(dir: &Path) -> Vec<Row> {
    let text = std::fs::read_to_string(dir.join("detections.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (c, d, r, o, s) = (
        col("channel"),
        col("detector"),
        col("direction"),
        col("onset_s"),
        col("size"),
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Row {
                channel: f[c].into(),
                detector: f[d].into(),
                direction: f[r].into(),
                onset: f[o].parse().unwrap(),
                size: f[s].parse().unwrap(),
            }
        })
        .collect()
}

#[test]
fn healthy_plants_raise_no_vector_alert() {
    for seed in [3, 8, 21] {
        let (_, rows) = replayed("healthy", seed, &["--damping-loss", "0"]);
        assert!(rows.is_empty(), "seed {seed}: {rows:?}");
    }
}

/// An unbalance that moved by 2° on the shaft: the 1X amplitude does not change, so neither the
/// band's test nor the alarm can see it; the vector test says `lead` by about 2°, from 22 s, on
/// 1X only. The polar plot shows the region and the blocks that left it.
#[test]
fn a_moved_unbalance_is_seen_in_the_phase_and_only_there() {
    let (dir, rows) = replayed(
        "turn",
        5,
        &["--damping-loss", "0", "--unbalance-turn-deg", "2"],
    );
    assert_eq!(rows.len(), 1, "{rows:?}");
    let r = &rows[0];
    assert_eq!(
        (
            r.channel.as_str(),
            r.detector.as_str(),
            r.direction.as_str()
        ),
        ("order1_x", "vector", "lead")
    );
    assert!((r.onset - FAULT).abs() < 0.5, "onset {}", r.onset);
    let deg = r.size.to_degrees();
    assert!((1.4..=2.4).contains(&deg), "{deg}°");
    // Diagnosed from amplitude and phase: an unbalance, the load vector changed by
    // |e^{i·2°} − 1| = 2 sin 1° ≈ 3.5 %, alone in its set.
    let d = diagnosis(&dir);
    assert_eq!(d[0].0, "unbalance", "{d:?}");
    assert!(d[0].1 > 0.9 && (d[0].2 - 0.0349).abs() < 0.003, "{d:?}");
    assert!(d[1..].iter().all(|h| !h.3), "{d:?}");
    let svg = std::fs::read_to_string(dir.join("polar_order1_x.svg")).unwrap();
    for text in [
        "acceptance region",
        "[µm]",
        "blocks from the first vector alert",
    ] {
        assert!(svg.contains(text), "the polar plot lacks `{text}`");
    }
}

/// A 5 % growth of the mesh-order transmission error (early tooth damage): the mesh channel's
/// band test on its prior band cannot see it (its allowance is the band's spread); the vector
/// test on its learned baseline says `up` by about 5 %, on the mesh channel only.
#[test]
fn a_small_growth_of_the_mesh_order_is_alerted_with_its_size() {
    let (_, rows) = replayed("wear", 5, &["--damping-loss", "0", "--mesh-wear", "0.05"]);
    assert!(
        rows.iter()
            .all(|r| r.channel == "mesh_x" && r.detector == "vector"),
        "{rows:?}"
    );
    let up = rows
        .iter()
        .find(|r| r.direction == "up")
        .unwrap_or_else(|| panic!("no rise: {rows:?}"));
    assert!((up.onset - FAULT).abs() < 0.5, "onset {}", up.onset);
    assert!((0.035..=0.065).contains(&up.size), "size {}", up.size);
}

/// Bearing damping −5 % and bearing stiffness ±5 %, over the paper's narrow run-up where the
/// amplitude alone cannot tell a bearing from the level (the scalar diagnosis names a set): the
/// vector test alerts each, and the vector diagnosis names the cause with its size, because the
/// rotor fixes how far each turns the 1X vector for how much it grows it.
#[test]
fn the_phase_tells_a_bearing_change_from_the_level_on_the_narrow_run_up() {
    for (args, name, size) in [
        (
            ["--damping-loss", "0.05", "--stiffness-change", "0"],
            "bearing_damping",
            -0.05,
        ),
        (
            ["--damping-loss", "0", "--stiffness-change", "-0.05"],
            "bearing_stiffness",
            -0.05,
        ),
        (
            ["--damping-loss", "0", "--stiffness-change", "0.05"],
            "bearing_stiffness",
            0.05,
        ),
    ] {
        let (dir, rows) = replayed(name, 1, &args);
        assert!(
            rows.iter()
                .any(|r| r.channel == "order1_x" && r.detector == "vector"),
            "{args:?}: {rows:?}"
        );
        assert!(
            rows.iter().all(|r| r.detector == "vector"),
            "{args:?}: the band's test raised too: {rows:?}"
        );
        // The truth first; an unbalance (two numbers) may fit the model's small shape error as
        // well, the level may not.
        let d = diagnosis(&dir);
        assert_eq!(d[0].0, name, "{args:?}: {d:?}");
        assert!(d[0].1 > 0.6, "{args:?}: {d:?}");
        assert!((d[0].2 - size).abs() < 0.006, "{args:?}: {d:?}");
        let level = d.iter().find(|h| h.0 == "excitation").unwrap();
        assert!(!level.3 && level.1 < 0.01, "{args:?}: {d:?}");
    }
}

/// The default configuration with a third channel, 1X on the accelerometer: 1X is then read by
/// two sensors and the accelerometer carries two orders, so a sensor's gain, a load and the
/// machine each move a different set of channels.
fn three_channels() -> String {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/default.yaml"))
        .unwrap();
    let line = "    - { name: order1_x, sensor: probe_x, order: 1, excitation: configured }\n";
    assert!(text.contains(line), "the default config's 1X channel moved");
    text.replace(
        line,
        &format!(
            "{line}    - {{ name: order1_a, sensor: accel_x, order: 1, excitation: configured }}\n"
        ),
    )
}

/// The last diagnosis of `channel` in `diagnosis.json`: (name, subject, probability, change,
/// in_set) of each cause, most probable first.
fn last_of(dir: &Path, channel: &str) -> Vec<(String, Option<String>, f64, f64, bool)> {
    let text = std::fs::read_to_string(dir.join("diagnosis.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let last = v["diagnoses"]
        .as_array()
        .unwrap()
        .iter()
        .rev()
        .find(|d| d["channel"] == channel)
        .unwrap_or_else(|| panic!("no diagnosis of {channel}: {text}"));
    last["diagnosis"]["assessments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| {
            (
                a["hypothesis"].as_str().unwrap().to_string(),
                a["subject"].as_str().map(String::from),
                a["probability"].as_f64().unwrap(),
                a["size"]["value"].as_f64().unwrap(),
                a["in_set"].as_bool().unwrap(),
            )
        })
        .collect()
}

/// A probe that reads 5 % high from 22 s: on its own channel that is the level or the gain (one
/// set); across the channels only the probe's gain moves that channel and no other, so the
/// diagnosis names the probe alone. A 5 % growth of the mesh-order load is the mesh order's
/// excitation, not the accelerometer it is read on (whose 1X did not move).
#[test]
fn a_sensor_that_disagrees_with_the_others_is_named_and_a_load_is_not_a_sensor() {
    let config = three_channels();
    let (dir, _) = replayed_on(
        "gain",
        1,
        Some(&config),
        &["--damping-loss", "0", "--sensor-gain", "probe_x=1.05"],
    );
    let alone = last_of(&dir, "order1_x/vector");
    let set: Vec<&str> = alone.iter().filter(|a| a.4).map(|a| a.0.as_str()).collect();
    assert!(
        set.contains(&"excitation") && set.contains(&"sensor_gain"),
        "one channel alone: {alone:?}"
    );
    let across = last_of(&dir, "all/vector");
    let top = &across[0];
    assert_eq!(
        (top.0.as_str(), top.1.as_deref()),
        ("sensor_gain", Some("probe_x")),
        "{across:?}"
    );
    assert!(top.2 > 0.9 && (top.3 - 0.05).abs() < 0.005, "{across:?}");
    assert!(across[1..].iter().all(|a| !a.4), "{across:?}");

    let (dir, _) = replayed_on(
        "load",
        1,
        Some(&config),
        &["--damping-loss", "0", "--mesh-wear", "0.05"],
    );
    let across = last_of(&dir, "all/vector");
    let top = &across[0];
    assert_eq!(
        (top.0.as_str(), top.1.as_deref()),
        ("excitation", Some("46X")),
        "{across:?}"
    );
    assert!((top.3 - 0.05).abs() < 0.005, "{across:?}");
    assert!(
        across.iter().all(|a| !(a.0 == "sensor_gain" && a.4)),
        "a sensor in the set: {across:?}"
    );
}

/// `validate-vector` on one plant (bounded; the full study is `validate-vector --plants 8`): every
/// change of every class is alerted after it and not before, and the diagnosis across channels
/// names it (with its sensor or order) first; no sensor change is taken for the machine; the
/// block-level healthy runs raise no more vector alerts than the configured rate allows.
#[test]
fn validate_vector_names_every_change_on_one_plant() {
    let dir = std::env::temp_dir().join(format!("gm-vector-study-{}", std::process::id()));
    let out = bin()
        .args([
            "validate-vector",
            "--plants",
            "1",
            "--block-hours",
            "0.5",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.join("vector_validation.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let changes = v["changes"].as_object().unwrap();
    assert_eq!(changes.len(), 8, "{text}");
    for (name, t) in changes {
        let n = |k: &str| t[k].as_u64().unwrap();
        assert_eq!(n("runs"), 1, "{name}");
        assert_eq!(n("false_alerts"), 0, "{name}: {t}");
        assert_eq!(n("sensor_as_machine"), 0, "{name}: {t}");
        if name == "healthy" {
            assert_eq!(n("alerted"), 0, "{t}");
            continue;
        }
        assert_eq!(n("alerted"), 1, "{name}: {t}");
        assert_eq!(n("across_top"), 1, "{name}: {t}");
        assert_eq!(n("across_set"), 1, "{name}: {t}");
    }
    // A probe's gain alone is one set with the 1X load; across channels it is the probe.
    assert_eq!(changes["first_sensor_gain"]["alone_top"], 0, "{text}");
    let blocks = &v["healthy_blocks"];
    assert!(blocks["blocks"].as_u64().unwrap() > 50_000, "{blocks}");
    for b in blocks["alerts_by_interval_s"].as_array().unwrap() {
        let (n, allowed) = (
            b["alerts"].as_f64().unwrap(),
            b["allowed"].as_f64().unwrap(),
        );
        assert!(n <= allowed.max(0.0) * 3.0 + 2.0, "{b}");
    }
}
