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
