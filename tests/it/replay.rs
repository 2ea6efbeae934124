//! Offline replay: the samples in tests/data (written by `gearbox_monitor simulate --duration 12
//! --rate 25 --seed 7`, once as CSV and once as MCAP), the readers' handling of bad input, and the
//! replay's determinism. No DDS here.

use std::path::{Path, PathBuf};
use std::process::Command;

use gearbox_monitor::msgs::Float64;
use gearbox_monitor::node::NodeSettings;
use gearbox_monitor::telemetry::bag::{self, Topics};
use gearbox_monitor::telemetry::{csv, Signal, TelemetryError};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gearbox_monitor"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearbox_replay_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn csv_and_mcap_samples_hold_the_same_run() {
    let c = csv::read(&std::fs::read_to_string(data("sample.csv")).unwrap()).unwrap();
    let m = bag::read(
        &std::fs::read(data("sample.mcap")).unwrap(),
        &Topics::default(),
    )
    .unwrap();
    assert_eq!(c.records, 301);
    assert_eq!(m.records, 602, "one message per signal and row");
    assert_eq!(c.samples, m.samples);
    assert!(m.unknown_topics.is_empty() && m.reordered == 0);
    // The run: 5600 → 6100 → 5600 r/min over 12 s.
    let speeds: Vec<f64> = c
        .samples
        .iter()
        .filter(|s| s.signal == Signal::Speed)
        .map(|s| s.value)
        .collect();
    let rpm = |w: f64| w * 30.0 / std::f64::consts::PI;
    assert!((rpm(speeds[0]) - 5600.0).abs() < 1e-6);
    assert!((rpm(speeds[150]) - 6100.0).abs() < 1e-6);
}

#[test]
fn mcap_payloads_decode_with_an_independent_cdr_codec() {
    // Every message of the sample, decoded by `cdr-encoding` (RustDDS's codec), not by our reader.
    let bytes = std::fs::read(data("sample.mcap")).unwrap();
    let mut n = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.message_encoding, "cdr");
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(
            (schema.name.as_str(), schema.encoding.as_str()),
            ("std_msgs/msg/Float64", "ros2msg")
        );
        assert_eq!(&m.data[..4], &[0, 1, 0, 0], "CDR_LE encapsulation");
        let (v, _): (Float64, usize) =
            cdr_encoding::from_bytes::<Float64, byteorder::LittleEndian>(&m.data[4..]).unwrap();
        assert!(v.data.is_finite() && v.data > 0.0);
        n += 1;
    }
    assert_eq!(n, 602);
    let header = mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .next()
        .unwrap()
        .unwrap();
    match header {
        mcap::records::Record::Header(h) => assert_eq!(h.profile, "ros2"),
        other => panic!("first record is {other:?}"),
    }
}

/// Runs `replay` on `input` into a fresh folder; returns the folder and stdout.
fn replay(input: &Path, name: &str) -> (PathBuf, String) {
    let out = tmp(name);
    let o = bin()
        .args(["replay", "--input"])
        .arg(input)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (out, String::from_utf8(o.stdout).unwrap())
}

#[test]
fn replay_is_deterministic_and_format_blind() {
    let (a, stdout) = replay(&data("sample.csv"), "a");
    let (b, _) = replay(&data("sample.csv"), "b");
    let (m, _) = replay(&data("sample.mcap"), "m");
    let read = |d: &Path, f: &str| std::fs::read(d.join(f)).unwrap();
    for f in ["predictions.csv", "alarms.csv", "replay.svg"] {
        assert!(read(&a, f) == read(&b, f), "{f} differs between runs");
    }
    // The plot's title names the input file; the numbers must not depend on the format.
    for f in ["predictions.csv", "alarms.csv"] {
        assert!(
            read(&a, f) == read(&m, f),
            "{f}: CSV and MCAP replays differ"
        );
    }
    let preds = std::fs::read_to_string(a.join("predictions.csv")).unwrap();
    assert_eq!(preds.lines().count(), 1 + 301);
    // The healthy plant stays inside the band; the fault (bearing damping −40 % at 6.6 s) is
    // detected within the on-delay after the measurements leave it.
    let alarms = std::fs::read_to_string(a.join("alarms.csv")).unwrap();
    let raised: Vec<f64> = alarms
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(3) == Some("true"))
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(!raised.is_empty(), "{alarms}");
    assert!(raised[0] >= 6.6 && raised[0] < 8.0, "raised at {raised:?}");
    assert!(stdout.contains("alarms raised: 1"), "{stdout}");
    for d in [a, b, m] {
        let _ = std::fs::remove_dir_all(d);
    }
}

fn replay_err(input: &Path) -> String {
    let o = bin()
        .args(["replay", "--input"])
        .arg(input)
        .arg("--out")
        .arg(tmp("err"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    String::from_utf8(o.stderr).unwrap()
}

#[test]
fn bad_csv_gets_the_line_number() {
    let good = std::fs::read_to_string(data("sample.csv")).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: String| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    // Missing column.
    let p = write(
        "missing.csv",
        lines
            .iter()
            .map(|l| l.rsplit_once(',').unwrap().0)
            .collect::<Vec<_>>()
            .join("\n"),
    );
    let e = replay_err(&p);
    assert!(
        e.contains("no column for measured amplitude") && e.contains("missing.csv"),
        "{e}"
    );
    // A non-numeric field on line 101.
    let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    let f: Vec<&str> = lines[100].split(',').collect();
    v[100] = format!("{},{},n/a", f[0], f[1]);
    let e = replay_err(&write("text.csv", v.join("\n")));
    assert!(
        e.contains("line 101, column `measured_m`: `n/a` is not a number"),
        "{e}"
    );
    // Time going backwards on line 201 (rows 200 and 201 swapped).
    let mut v: Vec<&str> = lines.clone();
    v.swap(199, 200);
    let e = replay_err(&write("back.csv", v.join("\n")));
    assert!(
        e.contains("line 201: time 7.92 s goes backwards (the line before has 7.96 s)"),
        "{e}"
    );
    // A negative amplitude is refused by the monitor, counted and reported.
    let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    let g: Vec<&str> = lines[50].split(',').collect();
    v[50] = format!("{},{},-1e-6", g[0], g[1]);
    let (out, stdout) = replay(&write("neg.csv", v.join("\n")), "neg");
    assert!(
        stdout.contains("refused: 0 speeds, 1 measurements"),
        "{stdout}"
    );
    assert!(
        stdout.contains("sample 100 at 1.960 s: measured amplitude = -1e-6 m: negative"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(out);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn mcap_unknown_topics_are_counted_and_wrong_types_named() {
    use std::collections::BTreeMap;
    use std::io::Cursor;
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let f64_schema = w
        .add_schema("std_msgs/msg/Float64", "ros2msg", b"float64 data")
        .unwrap();
    let str_schema = w
        .add_schema("std_msgs/msg/String", "ros2msg", b"string data")
        .unwrap();
    let none = BTreeMap::new();
    let speed = w
        .add_channel(f64_schema, "/shaft_speed", "cdr", &none)
        .unwrap();
    let meas = w
        .add_channel(f64_schema, "/vibration/measured", "cdr", &none)
        .unwrap();
    let other = w
        .add_channel(f64_schema, "/temperature", "cdr", &none)
        .unwrap();
    let wrong = w
        .add_channel(str_schema, "/shaft_speed_text", "cdr", &none)
        .unwrap();
    let msg = |w: &mut mcap::Writer<Cursor<Vec<u8>>>, ch: u16, i: u64, v: f64| {
        let mut b = vec![0, 1, 0, 0];
        b.extend(v.to_le_bytes());
        let h = mcap::records::MessageHeader {
            channel_id: ch,
            sequence: i as u32,
            log_time: 1_000_000_000 + i * 10_000_000,
            publish_time: 0,
        };
        w.write_to_known_channel(&h, &b).unwrap();
    };
    for i in 0..20 {
        msg(&mut w, speed, i, 600.0);
        msg(&mut w, meas, i, 1e-6);
        msg(&mut w, other, i, 40.0);
    }
    msg(&mut w, wrong, 20, 1.0);
    w.finish().unwrap();
    let bytes = w.into_inner().into_inner();
    let rec = bag::read(&bytes, &Topics::default()).unwrap();
    assert_eq!(rec.samples.len(), 40);
    assert_eq!(rec.unknown_topics.get("/temperature"), Some(&20));
    assert_eq!(rec.unknown_topics.get("/shaft_speed_text"), Some(&1));
    assert!(
        rec.summary()
            .contains("skipped 21 messages on unknown topics"),
        "{}",
        rec.summary()
    );
    // The String topic read as the speed topic: an error naming message 61 and the type.
    let topics = Topics {
        speed: "/shaft_speed_text".into(),
        ..Topics::default()
    };
    let e = bag::read(&bytes, &topics).unwrap_err();
    assert!(
        matches!(&e, TelemetryError::Message { message: 61, topic, .. } if topic == "/shaft_speed_text"),
        "{e}"
    );
    assert!(e.to_string().contains("std_msgs/msg/String"), "{e}");
    // Not a rosbag2 file.
    let mut w = mcap::WriteOptions::new()
        .profile("")
        .create(Cursor::new(Vec::new()))
        .unwrap();
    w.finish().unwrap();
    let e = bag::read(&w.into_inner().into_inner(), &Topics::default()).unwrap_err();
    assert!(matches!(e, TelemetryError::Profile { .. }), "{e}");
}

#[test]
fn sampled_band_bounds_a_monte_carlo_of_the_rotor() {
    use gearbox_monitor::config::Config;
    use gearbox_monitor::model::assembly::Rotor;
    use gearbox_monitor::node::band::BandModelBuilder;
    use gearbox_monitor::response::rotor::excitation_from_config;
    use gearbox_monitor::response::{LowRankSweep, ParametricSystem, Scales};
    use gearbox_monitor::telemetry::sampled_band::SampledBandBuilder;
    use rand::rngs::StdRng;
    use rand::{RngExt, SeedableRng};
    use std::sync::Arc;

    let cfg = Config::default_builtin();
    let rotor = Rotor::from_config(&cfg.model).unwrap();
    let sys = ParametricSystem::from_rotor(&rotor, (&cfg.model.mesh.damping).into());
    let ex = excitation_from_config(&cfg.response.excitation, &rotor);
    let dof = rotor.dof(rotor.monitored.node, cfg.response.output_direction.into());
    let speeds: Vec<f64> = (0..11).map(|i| 586.0 + 5.0 * i as f64).collect();
    let sweep = Arc::new(LowRankSweep::new(&sys, &ex, &speeds, &[dof]).unwrap());
    let params = NodeSettings::default().uncertain_params();
    let band = SampledBandBuilder::new(sweep.clone(), 0)
        .build(&params, 9)
        .unwrap();
    assert_eq!(band.id(), 9);
    // 300 uniform draws in the box, evaluated by the sweep directly.
    let mut rng = StdRng::seed_from_u64(11);
    let iv = |p: gearbox_monitor::node::ParamSetting, rng: &mut StdRng| {
        rng.random_range(p.scale * (1.0 - p.deviation)..=p.scale * (1.0 + p.deviation))
    };
    let samples: Vec<Scales> = (0..300)
        .map(|_| {
            Scales::uniform(
                iv(params.mesh_stiffness, &mut rng),
                iv(params.bearing_stiffness, &mut rng),
                iv(params.bearing_damping, &mut rng),
                sweep.bearings(),
            )
        })
        .collect();
    let a = sweep.amplitudes(&samples, 0).unwrap();
    for (j, &w) in speeds.iter().enumerate() {
        let b = band.predict(w);
        assert!(b.in_range);
        let col: Vec<f64> = (0..a.nrows()).map(|i| a[(i, j)]).collect();
        let (lo, hi) = col
            .iter()
            .fold((f64::MAX, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
        let mean = col.iter().sum::<f64>() / col.len() as f64;
        assert!(
            lo >= b.lower * (1.0 - 1e-9) && hi <= b.upper * (1.0 + 1e-9),
            "{w}: MC [{lo}, {hi}] vs band [{}, {}]",
            b.lower,
            b.upper
        );
        // Monte Carlo mean within 3 standard errors of the quadrature mean.
        assert!(
            (mean - b.mean).abs() < 3.0 * b.std / (col.len() as f64).sqrt(),
            "{w}: {mean} vs {}",
            b.mean
        );
    }
    assert!(!band.predict(500.0).in_range);
}

#[test]
fn pce_surrogate_agrees_with_the_sampled_band() {
    // Two routes to the band over the demo's speeds: the PCE surrogate `run` serves, and min/max
    // over a 5×5×5 grid of the parameter box on a direct low-rank sweep.
    use gearbox_monitor::cli::bands::{rotor_sweep, BandChoice};
    use gearbox_monitor::config::Config;
    use gearbox_monitor::node::band::BandModelBuilder;
    use gearbox_monitor::surrogate::RotorBandBuilder;
    use gearbox_monitor::telemetry::sampled_band::SampledBandBuilder;
    let _ = BandChoice::Pce;
    let cfg = Config::default_builtin();
    let params = cfg.node.uncertain_params();
    let builder = RotorBandBuilder::from_config(&cfg).unwrap();
    let pce = BandModelBuilder::build(&builder, &params, 1).unwrap();
    let rpm = |r: f64| r * std::f64::consts::PI / 30.0;
    let rs = rotor_sweep(&cfg, rpm(5600.0), rpm(6100.0), 51).unwrap();
    let sampled = SampledBandBuilder::new(rs.sweep, rs.output)
        .build(&params, 1)
        .unwrap();
    for i in 0..=50 {
        let w = rpm(5600.0 + 10.0 * i as f64);
        let (a, b) = (pce.predict(w), sampled.predict(w));
        assert!(a.in_range && b.in_range);
        for (what, x, y) in [
            ("lower", a.lower, b.lower),
            ("upper", a.upper, b.upper),
            ("mean", a.mean, b.mean),
        ] {
            assert!(
                (x - y).abs() < 2e-3 * y,
                "{what} at {w} rad/s: PCE {x:e} vs sampled {y:e}"
            );
        }
    }
}
