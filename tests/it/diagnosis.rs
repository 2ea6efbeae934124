//! The diagnosis end to end on simulated plants (no DDS): calibrate on a healthy run, replay a
//! faulty one through the node's monitor, run the diagnoses it asks for with the rotor model.
//! Over a wide run-up the cause is named; over the paper's narrow range the data cannot tell a
//! bearing change from the excitation or the sensor gain, and the diagnosis gives that set.

use std::sync::OnceLock;

use gearbox_monitor::config::Config;
use gearbox_monitor::diagnosis::{Diagnosis, Hypothesis};
use gearbox_monitor::telemetry::plant::{Fault, SpeedProfile, TrueParameters};
use gearbox_monitor::telemetry::replay::diagnose_all;
use gearbox_monitor::telemetry::{Sample, Signal};
use gearbox_monitor::units;
use gearbox_monitor::validation::{Bench, Run};

fn truth() -> TrueParameters {
    TrueParameters {
        excitation: 1.2,
        mesh_stiffness: 1.0,
        bearing_stiffness: 1.02,
        bearing_damping: 0.97,
    }
}

fn wide() -> SpeedProfile {
    SpeedProfile {
        low: units::rpm(2000.0),
        high: units::rpm(12000.0),
        duration: 40.0,
        cycles: 1,
    }
}

fn wide_bench() -> &'static Bench {
    static B: OnceLock<Bench> = OnceLock::new();
    B.get_or_init(|| {
        let cfg = Config::default_builtin();
        Bench::new(&cfg, &cfg, None, units::rpm(1900.0), units::rpm(12200.0)).unwrap()
    })
}

fn paper_bench() -> &'static Bench {
    static B: OnceLock<Bench> = OnceLock::new();
    B.get_or_init(|| {
        let cfg = Config::default_builtin();
        Bench::new(&cfg, &cfg, None, units::rpm(5400.0), units::rpm(6300.0)).unwrap()
    })
}

/// Calibrated on a healthy run of `profile`, the faulty run (`fault` at 20 s of 40 s, or the
/// healthy run `edit`ed) replayed: the last diagnosis of the first change.
fn last_diagnosis(
    b: &Bench,
    profile: SpeedProfile,
    fault: Option<Fault>,
    edit: impl Fn(&mut Vec<Sample>),
) -> Diagnosis {
    let healthy = b.simulate(&Run::healthy(truth(), profile, 11)).unwrap();
    let o = b.calibrate(&healthy, 3).unwrap();
    assert!(o.accepted(), "{:?}", o.refusals);
    let band = b.calibrated(&o.stored).unwrap();
    let mut samples = b
        .simulate(&Run {
            fault,
            ..Run::healthy(truth(), profile, 12)
        })
        .unwrap();
    edit(&mut samples);
    let r = b.monitor(&samples, &*band);
    assert!(!r.detections.is_empty(), "no early warning");
    let onset = r.detections[0].onset;
    let done = diagnose_all(&b.node, &r.diagnosis_requests);
    let of_first: Vec<Diagnosis> = done
        .into_iter()
        .map(|d| d.result.expect("the diagnosis ran"))
        .filter(|d| d.onset == onset)
        .collect();
    assert!(of_first.len() >= 2, "diagnosed {} times", of_first.len());
    of_first.into_iter().last().unwrap()
}

fn fault(damping: f64, stiffness: f64) -> Option<Fault> {
    Some(Fault {
        time: 20.0,
        bearing_damping_factor: damping,
        bearing_stiffness_factor: stiffness,
    })
}

#[test]
fn over_a_wide_run_up_a_damping_loss_is_named_with_its_size() {
    let d = last_diagnosis(wide_bench(), wide(), fault(0.85, 1.0), |_| {});
    let top = d.most_probable().unwrap();
    assert_eq!(
        top.hypothesis,
        Hypothesis::BearingDamping,
        "{}",
        d.summary(0.9)
    );
    assert!(top.probability > 0.9, "{}", d.summary(0.9));
    // the calibration's posterior is the reference: the interval holds the truth's −15 % within
    // the posterior's own spread
    assert!(
        top.size.lower < -0.12 && top.size.upper > -0.18,
        "{}",
        d.summary(0.9)
    );
}

#[test]
fn over_a_wide_run_up_a_stiffness_loss_is_named() {
    let d = last_diagnosis(wide_bench(), wide(), fault(1.0, 0.85), |_| {});
    let top = d.most_probable().unwrap();
    assert_eq!(
        top.hypothesis,
        Hypothesis::BearingStiffness,
        "{}",
        d.summary(0.9)
    );
    assert!(top.probability > 0.9, "{}", d.summary(0.9));
}

/// On the paper's 5600–6100 r/min a bearing-stiffness loss is a level shift like a damping loss,
/// an excitation change or a sensor-gain step: the diagnosis names that set and is not confident
/// of any one member; a 5 % damping loss is in a set with the level-shift causes too.
#[test]
fn over_the_paper_range_a_bearing_change_is_a_set_not_a_confident_answer() {
    let profile = gearbox_monitor::validation::paper_profile(40.0);
    let d = last_diagnosis(paper_bench(), profile, fault(1.0, 0.9), |_| {});
    let set = d.set();
    for h in [
        Hypothesis::BearingDamping,
        Hypothesis::BearingStiffness,
        Hypothesis::Excitation,
        Hypothesis::SensorGain,
    ] {
        assert!(set.contains(&h), "{h:?} not in the set: {}", d.summary(0.9));
    }
    assert!(!set.contains(&Hypothesis::SensorFlat));
    assert!(
        d.most_probable().unwrap().probability < 0.8,
        "{}",
        d.summary(0.9)
    );
    assert!(d.summary(0.9).contains("cannot tell"), "{}", d.summary(0.9));
    let stiffness = d.of(Hypothesis::BearingStiffness).unwrap().size;
    assert!(
        stiffness.lower < -0.08 && stiffness.upper > -0.12,
        "{stiffness:?}"
    );

    let d = last_diagnosis(paper_bench(), profile, fault(0.95, 1.0), |_| {});
    let set = d.set();
    for h in [
        Hypothesis::BearingDamping,
        Hypothesis::Excitation,
        Hypothesis::SensorGain,
    ] {
        assert!(set.contains(&h), "{h:?} not in the set: {}", d.summary(0.9));
    }
}

/// A sensor that sticks at its reading of 20 s is a flat line, whatever the speed does.
#[test]
fn a_stuck_sensor_is_a_flat_line() {
    let d = last_diagnosis(wide_bench(), wide(), None, |samples| {
        let mut stuck = None;
        for s in samples.iter_mut() {
            if s.signal == Signal::Measured && s.time >= 20.0 {
                s.value = *stuck.get_or_insert(s.value);
            }
        }
    });
    let top = d.most_probable().unwrap();
    assert_eq!(top.hypothesis, Hypothesis::SensorFlat, "{}", d.summary(0.9));
    assert!(top.probability > 0.99);
}

/// `diagnose` on recordings made by `simulate`: `diagnosis.json` has the latest diagnosis at its
/// head under the names, probabilities summing to one, the damping loss among the causes
/// the data cannot tell apart, and every diagnosis in full after it.
#[test]
fn diagnose_writes_the_causes_of_the_latest_diagnosis_under_their_names() {
    let dir = std::env::temp_dir().join(format!("gearbox_monitor_diag_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let bin = env!("CARGO_BIN_EXE_gearbox_monitor");
    let run = |args: &[&str]| {
        let o = std::process::Command::new(bin).args(args).output().unwrap();
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let p = |name: &str| dir.join(name).display().to_string();
    let (h, f) = (p("h.csv"), p("f.csv"));
    let plant = "--excitation 1.2 --bearing-damping 0.95";
    let args = |rest: String| -> Vec<String> {
        format!("simulate {plant} {rest}")
            .split(' ')
            .map(String::from)
            .collect()
    };
    for rest in [
        format!("--damping-loss 0 --seed 5 --out {h}"),
        format!("--damping-loss 0.1 --fault-at 0.55 --seed 6 --out {f}"),
    ] {
        let a = args(rest);
        run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    }
    let out = run(&[
        "diagnose",
        "--input",
        &f,
        "--calibrate-on",
        &h,
        "--out",
        &p("d"),
    ]);
    assert!(out.contains("in the set"), "{out}");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("d/diagnosis.json")).unwrap())
            .unwrap();
    let hs = j["hypotheses"].as_array().unwrap();
    let names: Vec<&str> = hs.iter().map(|h| h["name"].as_str().unwrap()).collect();
    for n in &names {
        assert!(
            [
                "bearing_damping",
                "bearing_stiffness",
                "mesh_stiffness",
                "excitation",
                "sensor"
            ]
            .contains(n),
            "{n}"
        );
    }
    assert_eq!(names.len(), 5, "{names:?}");
    let total: f64 = hs.iter().map(|h| h["probability"].as_f64().unwrap()).sum();
    assert!((total - 1.0).abs() < 1e-9, "{total}");
    let damping = hs.iter().find(|h| h["name"] == "bearing_damping").unwrap();
    assert_eq!(damping["in_set"], true, "{j}");
    let (low, high) = (
        damping["low"].as_f64().unwrap(),
        damping["high"].as_f64().unwrap(),
    );
    assert!(low < -0.07 && high > -0.13 && low < high, "{damping}");
    assert!(j["diagnoses"].as_array().unwrap().len() >= 2, "{j}");
    assert!(j["onset_s"].as_f64().unwrap() > 20.0);
}

/// The confusion study (`validate-diagnosis`) on two seeded plants of a wide run-up, every cause at
/// twice its detection limit: each machine and sensor fault is named, except a sensor-gain step,
/// which on one channel is the same function of the data as an excitation change and is only ever
/// in the set with it.
#[test]
fn the_confusion_study_names_every_cause_a_single_channel_can_tell() {
    use gearbox_monitor::validation::diagnosis::{confusion, Cause};
    let causes: Vec<(Cause, f64)> = Cause::ALL.iter().map(|&c| (c, c.default_level())).collect();
    let r = confusion(wide_bench(), wide(), &causes, 2, 25.0, 0.02, 9).unwrap();
    assert_eq!(r.run, 14);
    assert_eq!(r.diagnosed, 14, "{:?}", r.matrix);
    assert_eq!(r.set_coverage, 1.0, "{:?}", r.matrix);
    for c in &r.cases {
        if c.cause == Cause::SensorGain {
            assert!(
                c.set.contains(&"excitation") && c.set.contains(&"sensor_gain"),
                "{c:?}"
            );
        } else {
            assert!(c.top_correct, "{c:?}");
        }
    }
}
