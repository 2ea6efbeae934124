//! A raw-signal recording replayed through the tracked channels (`telemetry::waveforms::replay`
//! and `gearbox_monitor replay` of an MCAP with waveforms): each block at its own start, centre
//! and end, exact to the nanosecond at Unix-time stamps; refused pulses, notices and keyphasor
//! jitter reported; a message too long refused; an all-refused run fails. No DDS.

use std::path::PathBuf;
use std::process::{Command, Output};

use gearbox_monitor::msgs::{Time, Waveform};
use gearbox_monitor::node::tracked::Tracking;
use gearbox_monitor::signal::Record;
use gearbox_monitor::telemetry::waveform_bag::{self, RawMessage, RawRecording};
use gearbox_monitor::telemetry::waveforms::{replay, WaveformReplay};
use gearbox_monitor::units;
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

use super::tracking::{channel, record, setup, waveform, Setup};

/// Unix time of the record's start, not a round number: every digit down to the nanosecond
/// counts [ns].
const T0_NS: i64 = 1_765_000_000_123_456_789;

/// The probe's record (1X of order1_x, 2X nuisance, 20 dB, 20 s run-up 5600 → 6100 r/min at
/// 2560 Hz).
fn probe(s: &Setup) -> Record {
    let (i1, _) = channel(&s.cfg, "order1_x");
    record(s.models[i1].clone(), 1.0, 2.0, |_| 1.0, 2560.0, 5)
}

/// Record time `t` [s] as ns since the epoch [ns].
fn ns(t: f64) -> i64 {
    T0_NS + (t * 1e9).round() as i64
}

/// `r`'s pulses and waveform as 100 ms keyphasor and waveform messages logged at the end of each
/// 100 ms, after a speed sample logged at the record's start (so that the replay's origin is the
/// record's t = 0); `steps` of them; pulses moved by `pulse(t)` [s].
fn recording(
    s: &Setup,
    r: &Record,
    steps: usize,
    pulse: &mut dyn FnMut(f64) -> i64,
) -> RawRecording {
    let (i1, _) = channel(&s.cfg, "order1_x");
    let mut messages = vec![(T0_NS as u64, RawMessage::Speed(600.0))];
    for step in 0..steps {
        let (a, b) = (step as f64 * 0.1, (step + 1) as f64 * 0.1);
        let p: Vec<Time> = r
            .pulses
            .iter()
            .filter(|&&t| t >= a && t < b)
            .map(|&t| Time::from_nanos(pulse(t)))
            .collect();
        messages.push((ns(b) as u64, RawMessage::Pulses(p)));
        let n0 = (a * r.sample_rate).round() as usize;
        let n1 = ((b * r.sample_rate).round() as usize).min(r.samples.len());
        let mut w = waveform(
            &s.infos[i1],
            "probe_x",
            r.sample_rate,
            0.0,
            &r.samples[n0..n1],
        );
        w.header.stamp = Time::from_nanos(ns(n0 as f64 / r.sample_rate));
        messages.push((ns(b) as u64, RawMessage::Waveform(w)));
    }
    RawRecording {
        messages,
        ..Default::default()
    }
}

fn run(s: &Setup, rec: &RawRecording) -> WaveformReplay {
    replay(
        rec,
        &s.cfg.tracking,
        s.infos.clone(),
        &s.models,
        &s.cfg.node,
    )
    .unwrap()
}

/// θ(t) of the record's ramp, in revolutions (closed form: constant acceleration) [-].
fn revolutions(t: f64) -> f64 {
    let (w0, w1) = (units::rpm(5600.0), units::rpm(6100.0));
    (0.3 + w0 * t + 0.5 * (w1 - w0) / 20.0 * t * t) / std::f64::consts::TAU
}

#[test]
fn each_block_has_its_own_start_centre_and_end_exact_to_the_nanosecond() {
    let s = setup();
    let r = probe(&s);
    let rec = recording(&s, &r, 200, &mut ns);
    let out = run(&s, &rec);
    let (i1, _) = channel(&s.cfg, "order1_x");
    let blocks: Vec<_> = out
        .outputs
        .iter()
        .filter(|b| b.output.channel == i1)
        .collect();
    assert!(blocks.len() > 200, "{} blocks", blocks.len());
    let pulses: Vec<i64> = r.pulses.iter().map(|&t| ns(t) - T0_NS).collect();
    let mut previous = f64::NEG_INFINITY;
    for b in &blocks {
        assert!(
            b.start < b.centre && b.centre < b.end && b.end <= b.available,
            "{b:?}"
        );
        assert!(
            b.centre > previous,
            "two blocks share a centre: {previous} s"
        );
        previous = b.centre;
        // The start and the end are keyphasor pulses, to the nanosecond.
        for t in [b.start, b.end] {
            let t_ns = (t * 1e9).round() as i64;
            let i = pulses.partition_point(|&p| p < t_ns);
            let near = [i.saturating_sub(1), i.min(pulses.len() - 1)]
                .map(|k| (pulses[k] - t_ns).abs())
                .into_iter()
                .min()
                .unwrap();
            assert!(near <= 1, "{t} s is {near} ns from a pulse");
        }
        // 16 revolutions per block, the centre at 8 (the ramp's closed-form angle).
        let (r0, rc, r1) = (
            revolutions(b.start),
            revolutions(b.centre),
            revolutions(b.end),
        );
        assert!(
            (rc - r0 - 8.0).abs() < 1e-6,
            "centre at {} revolutions",
            rc - r0
        );
        assert!(
            (r1 - r0 - 16.0).abs() < 1e-6,
            "end at {} revolutions",
            r1 - r0
        );
        // The message's stamp is the centre, and its block times the same instants.
        let stamp = b.output.track.header.stamp.as_nanos() - T0_NS;
        assert_eq!(stamp, (b.centre * 1e9).round() as i64);
        assert_eq!(b.output.block.start - T0_NS, (b.start * 1e9).round() as i64);
        assert!((b.output.track.block_end - (T0_NS as f64 / 1e9 + b.end)).abs() < 1e-6);
    }
    assert_eq!(
        out.counters.refused_waveforms + out.counters.refused_pulses,
        0
    );
    assert!(out.jitter.is_none(), "{:?}", out.jitter);
}

#[test]
fn stale_pulses_and_notices_are_reported_by_kind() {
    let s = setup();
    let r = probe(&s);
    let mut rec = recording(&s, &r, 40, &mut ns);
    // A stale pulse: message 10's pulses again, 1 s later; and a 50 ms hole in the waveform.
    let (_, RawMessage::Pulses(old)) = rec.messages[1 + 2 * 10].clone() else {
        panic!("not a keyphasor message");
    };
    let stale = old.len() as u64;
    rec.messages
        .insert(1 + 2 * 20, (ns(2.0) as u64, RawMessage::Pulses(old)));
    if let Some((_, RawMessage::Waveform(w))) = rec.messages.get_mut(1 + 2 * 30 + 2) {
        w.samples.truncate(w.samples.len() / 2);
    }
    let out = run(&s, &rec);
    assert_eq!(out.counters.refused_pulses, stale);
    let k = out
        .refusals
        .0
        .get("keyphasor pulse: stale pulse (not after the previous one)")
        .unwrap_or_else(|| panic!("{:?}", out.refusals));
    assert_eq!(k.count, stale);
    assert!(
        k.first.contains("not after the previous pulse"),
        "{}",
        k.first
    );
    let gap = out
        .notices
        .0
        .get("waveform gap")
        .unwrap_or_else(|| panic!("{:?}", out.notices));
    assert!(
        gap.first.contains("gap of") && gap.first.contains("probe_x"),
        "{}",
        gap.first
    );
    assert_eq!(out.notices.total(), out.counters.notices);
}

#[test]
fn twenty_microseconds_of_keyphasor_jitter_is_warned_about_naming_the_46x() {
    let s = setup();
    let r = probe(&s);
    let mut rng = StdRng::seed_from_u64(8);
    let n = Normal::new(0.0, 20e-6).unwrap();
    let rec = recording(&s, &r, 100, &mut |t| ns(t + n.sample(&mut rng)));
    let out = run(&s, &rec);
    let sc = out.scatter.expect("scatter measured");
    assert!((sc.jitter_rms / 20e-6 - 1.0).abs() < 0.15, "{sc:?}");
    let j = out.jitter.expect("a jitter warning");
    assert_eq!((j.channel.as_str(), j.order), ("mesh_x", 46.0));
    assert!((0.05..0.2).contains(&j.bias), "{j:?}");
    let text = j.to_string();
    assert!(
        text.contains("46X") && text.contains("speed reference"),
        "{text}"
    );
    // The node's tracked-channel diagnostics say it too.
    let mut tracking = Tracking::new(&s.cfg.tracking, s.infos.clone(), &s.cfg.node, 0.0).unwrap();
    for (_, m) in &rec.messages {
        if let RawMessage::Pulses(p) = m {
            tracking.on_pulses(p);
        }
    }
    let st = tracking.status("/gm", "gb");
    assert_eq!(st.level, gearbox_monitor::msgs::DiagnosticStatus::WARN);
    assert!(st.message.contains("46X"), "{}", st.message);
    assert!(st.values.iter().any(|kv| kv.key == "pulse_jitter_s"));
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gearbox_monitor"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearbox_raw_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `gearbox_monitor replay` of `rec` written as MCAP.
fn replay_cli(rec: &RawRecording, name: &str) -> (Output, PathBuf) {
    let d = tmp(name);
    let input = d.join("raw.mcap");
    std::fs::write(&input, waveform_bag::write(&rec.messages).unwrap()).unwrap();
    let out = d.join("out");
    let o = bin()
        .args(["replay", "--input"])
        .arg(&input)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    (o, out)
}

#[test]
fn replay_prints_refused_pulses_notices_and_a_too_long_message_and_writes_block_times() {
    let s = setup();
    let r = probe(&s);
    let mut rec = recording(&s, &r, 30, &mut ns);
    let (_, RawMessage::Pulses(old)) = rec.messages[1 + 2 * 5].clone() else {
        panic!("not a keyphasor message");
    };
    rec.messages
        .insert(1 + 2 * 10, (ns(1.0) as u64, RawMessage::Pulses(old)));
    // 5 million samples in one message (≈ 33 min at 2560 Hz) after the rest.
    let (i1, _) = channel(&s.cfg, "order1_x");
    let mut long: Waveform = waveform(&s.infos[i1], "probe_x", 2560.0, 0.0, &[]);
    long.header.stamp = Time::from_nanos(ns(3.0));
    long.samples = vec![1e-6; 5_000_000];
    rec.messages
        .push((ns(3.1) as u64, RawMessage::Waveform(long)));
    let (o, out) = replay_cli(&rec, "report");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout.contains("keyphasor pulses (")
            && stdout.contains("refused: ")
            && stdout.contains("keyphasor pulse: stale pulse"),
        "{stdout}"
    );
    assert!(
        stdout.contains("waveform: waveform too long")
            && stdout.contains("samples has 5000000 values"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(out.join("tracked.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header[..5],
        [
            "block_start_s",
            "block_centre_s",
            "block_end_s",
            "available_s",
            "channel"
        ]
    );
    let mut n = 0;
    for l in lines {
        let f: Vec<f64> = l.split(',').take(4).map(|x| x.parse().unwrap()).collect();
        assert!(f[0] < f[1] && f[1] < f[2] && f[2] <= f[3] + 1e-6, "{l}");
        n += 1;
    }
    assert!(n > 20, "{n} rows");
}

#[test]
fn replay_fails_when_every_waveform_was_refused() {
    let s = setup();
    let r = probe(&s);
    let mut rec = recording(&s, &r, 10, &mut ns);
    for (_, m) in &mut rec.messages {
        if let RawMessage::Waveform(w) = m {
            w.node += 1;
        }
    }
    let (o, _) = replay_cli(&rec, "refused");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "exit 0 with every waveform refused");
    assert!(
        stderr.contains("every one of the 10 waveform messages was refused")
            && stderr.contains("mismatched node"),
        "{stderr}"
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    let (i1, _) = channel(&s.cfg, "order1_x");
    let want = format!(
        "waveform from sensor `probe_x`: node = {}",
        s.infos[i1].node + 1
    );
    assert!(stdout.contains(&want), "{stdout}");
}
