//! Outliers in the telemetry (issue 22, item 6): a healthy recording of which 1 % of the
//! measurements are spikes 5 × too large calibrates as the clean one does, with the spikes
//! counted and set aside; a healthy run with the same spikes raises no early warning on the
//! calibrated band; and a real fault among the spikes is still seen.

use std::sync::OnceLock;

use gearbox_monitor::config::Config;
use gearbox_monitor::sample::{Sample, Signal};
use gearbox_monitor::telemetry::plant::{Fault, TrueParameters};
use gearbox_monitor::units;
use gearbox_monitor::validation::{paper_profile, Bench, Run};

fn bench() -> &'static Bench {
    static B: OnceLock<Bench> = OnceLock::new();
    B.get_or_init(|| {
        let cfg = Config::default_builtin();
        Bench::new(&cfg, &cfg, None, units::rpm(5400.0), units::rpm(6300.0)).unwrap()
    })
}

const TRUTH: TrueParameters = TrueParameters {
    excitation: 1.2,
    mesh_stiffness: 1.0,
    bearing_stiffness: 1.02,
    bearing_damping: 0.97,
};

/// Every hundredth measurement (from the 50th) multiplied by `factor`; the count.
fn spiked(mut samples: Vec<Sample>, factor: f64) -> (Vec<Sample>, u64) {
    let mut n = 0;
    for s in samples
        .iter_mut()
        .filter(|s| s.signal == Signal::Measured)
        .skip(50)
        .step_by(100)
    {
        s.value *= factor;
        n += 1;
    }
    (samples, n)
}

fn run(seed: u64, fault: Option<Fault>) -> Run {
    Run {
        fault,
        ..Run::healthy(TRUTH, paper_profile(40.0), seed)
    }
}

#[test]
fn one_percent_of_spikes_is_set_aside_and_the_calibration_is_the_clean_ones() {
    let b = bench();
    let clean = b.simulate(&run(5, None)).unwrap();
    let (dirty, spikes) = spiked(clean.clone(), 5.0);
    assert!(spikes >= 9, "{spikes}");
    let c = b.calibrate(&clean, 3).unwrap();
    let d = b.calibrate(&dirty, 3).unwrap();
    assert!(
        c.accepted() && d.accepted(),
        "{:?} {:?}",
        c.refusals,
        d.refusals
    );
    assert_eq!(c.stored.coverage.outliers, 0);
    assert_eq!(d.stored.coverage.outliers, spikes);
    // Without the test the noise read 16 % (issue 22); with it, the clean recording's.
    let (nc, nd) = (c.stored.coverage.noise, d.stored.coverage.noise);
    assert!((nd / nc - 1.0).abs() < 0.05, "noise {nd} against {nc}");
    assert!(d.inference.fit.misfit < 1.2, "{}", d.inference.fit.misfit);
    // The calibrated bands are as wide as each other (not eight times too lax).
    let (bc, bd) = (
        b.calibrated(&c.stored).unwrap(),
        b.calibrated(&d.stored).unwrap(),
    );
    for rpm in [5650.0, 5850.0, 6050.0] {
        let (pc, pd) = (bc.predict(units::rpm(rpm)), bd.predict(units::rpm(rpm)));
        let (wc, wd) = (pc.upper / pc.lower, pd.upper / pd.lower);
        assert!(
            (wd.ln() / wc.ln() - 1.0).abs() < 0.25,
            "at {rpm} r/min the band spans ×{wd:.4} against ×{wc:.4}"
        );
    }

    // On the clean calibration's band, healthy runs with the spikes raise no early warning…
    for seed in [11, 12, 13] {
        let (samples, _) = spiked(b.simulate(&run(seed, None)).unwrap(), 5.0);
        let r = b.monitor(&samples, &*bc);
        assert!(r.detections.is_empty(), "seed {seed}: {:?}", r.detections);
        // A spike puts the alarm in Pending for one sample; its on-delay keeps it from rising.
        assert!(
            r.alarms.iter().all(|a| !a.asserted),
            "seed {seed}: {:?}",
            r.alarms
        );
    }
    // …and a 5 % bearing-damping loss among them is still warned of within 2 s.
    let fault = Fault {
        time: 20.0,
        bearing_damping_factor: 0.95,
        bearing_stiffness_factor: 1.0,
    };
    let (samples, _) = spiked(b.simulate(&run(14, Some(fault))).unwrap(), 5.0);
    let r = b.monitor(&samples, &*bc);
    let first = r
        .detections
        .first()
        .expect("the 5 % damping loss is warned of");
    assert!(
        (20.0..22.0).contains(&first.time),
        "warned at {} s",
        first.time
    );
}
