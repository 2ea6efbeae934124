//! The early warning measured at scale (crate::validation::detector), in bounded versions of what
//! `validate-detection` runs: healthy hours of self-calibrated plants on several profiles raise no
//! more false alerts than the configured rate allows, and the time to detection falls as the
//! change grows, with the onset estimated where it happened.

use gearbox_monitor::config::Config;
use gearbox_monitor::telemetry::plant::TrueParameters;
use gearbox_monitor::validation::detector::{delay_curve, false_alerts, INTERVALS};
use gearbox_monitor::validation::studies::FaultKind;
use gearbox_monitor::validation::{paper_profile, Bench, Run};

fn bench() -> Bench {
    let cfg = Config::default_builtin();
    let p = paper_profile(40.0);
    Bench::new(&cfg, &cfg, None, p.low * 0.98, p.high * 1.02).unwrap()
}

#[test]
fn healthy_hours_raise_no_more_false_alerts_than_the_configured_rate() {
    let b = bench();
    // 4 plants × 1 h at 25 Hz: 360,000 measurements.
    let r = false_alerts(&b, 4, 1.0, paper_profile(40.0), 25.0, 0.02, 5).unwrap();
    assert_eq!(r.plants.len(), 4);
    assert!(
        r.plants.iter().all(|p| p.measurements >= 89_990),
        "{:?}",
        r.plants.iter().map(|p| p.measurements).collect::<Vec<_>>()
    );
    assert_eq!(r.intervals.len(), INTERVALS.len());
    // One year: none is due in 4 h. Ten minutes: 24 allowed; a CUSUM at its configured run
    // length would raise about that many, the allowance for the calibration's error fewer.
    assert_eq!(r.intervals[0].early_warnings, 0, "{r:?}");
    let ten_min = &r.intervals[2];
    assert!((ten_min.allowed - 24.0).abs() < 0.1, "{ten_min:?}");
    assert!(
        (ten_min.early_warnings as f64) <= 2.0 * ten_min.allowed,
        "{ten_min:?}"
    );
    assert_eq!(r.alarms, 0);
}

#[test]
fn the_time_to_detection_falls_as_the_change_grows() {
    let b = bench();
    let truth = TrueParameters {
        excitation: 1.2,
        mesh_stiffness: 1.0,
        bearing_stiffness: 0.98,
        bearing_damping: 1.03,
    };
    let paper = paper_profile(40.0);
    let o = b
        .calibrate(&b.simulate(&Run::healthy(truth, paper, 61)).unwrap(), 61)
        .unwrap();
    let band = b.calibrated(&o.stored).unwrap();
    let levels = [0.03, 0.1, 0.4];
    let c = delay_curve(
        &b,
        truth,
        &*band,
        FaultKind::DampingLoss,
        &levels,
        5,
        paper,
        0.25,
        25.0,
        0.02,
        300,
    )
    .unwrap();
    let med: Vec<f64> = c.iter().map(|p| p.delay_median.unwrap()).collect();
    assert!(c.iter().all(|p| p.detected == 5), "{c:?}");
    assert!(med[0] > med[1] && med[1] > med[2], "{med:?}");
    // A 40 % loss: the innovation limit (6 σ) makes it four measurements, not one.
    assert!((0.08..=0.2).contains(&med[2]), "{med:?}");
    assert!(c[1].onset_error_median.unwrap() <= 0.2, "{c:?}");
    // The threshold alarm sees only the largest, and later.
    assert_eq!(c[0].alarm_detected, 0);
    assert!(c[2].alarm_delay_median.unwrap() > med[2]);
    assert!(c.iter().all(|p| p.early_before_onset == 0), "{c:?}");
}

/// Issue 22, item 6: with both cross-coupling stiffness terms of every bearing doubled, 5 % noise,
/// the default model's calibration is accepted (over this range the data cannot tell the change
/// from the excitation), and the threshold alarm missed 4 of 10 losses of 40 % of the bearing
/// damping. An accepted wrong model must not hide a fault: the early warning sees all ten.
#[test]
fn an_accepted_wrong_model_does_not_hide_a_forty_percent_damping_loss() {
    use gearbox_monitor::config::model::BearingCoefficientsConfig;
    use gearbox_monitor::telemetry::plant::Fault;
    let cfg = Config::default_builtin();
    let mut plant = cfg.clone();
    for b in &mut plant.model.bearings {
        if let BearingCoefficientsConfig::Constant(p) = &mut b.coefficients {
            p.k_n_per_mm.xy *= 2.0;
            p.k_n_per_mm.yx *= 2.0;
        }
    }
    plant.validate().unwrap();
    let paper = paper_profile(40.0);
    let b = Bench::new(&cfg, &plant, None, paper.low * 0.98, paper.high * 1.02).unwrap();
    let truth = TrueParameters {
        excitation: 1.0,
        mesh_stiffness: 1.0,
        bearing_stiffness: 1.0,
        bearing_damping: 1.0,
    };
    let run = |seed, fault| Run {
        noise: 0.05,
        fault,
        ..Run::healthy(truth, paper, seed)
    };
    let o = b.calibrate(&b.simulate(&run(1, None)).unwrap(), 1).unwrap();
    assert!(o.accepted(), "the wrong model is refused: {:?}", o.refusals);
    let band = b.calibrated(&o.stored).unwrap();
    let fault = Fault {
        time: 10.0,
        bearing_damping_factor: 0.6,
        bearing_stiffness_factor: 1.0,
    };
    let (mut warned, mut alarmed) = (0, 0);
    for seed in 0..10 {
        let r = b.monitor(&b.simulate(&run(100 + seed, Some(fault))).unwrap(), &*band);
        alarmed += usize::from(!r.raised().is_empty());
        assert!(
            r.detections.iter().all(|d| d.time >= 10.0),
            "a false alert: {:?}",
            r.detections
        );
        warned += usize::from(r.detections.iter().any(|d| d.time < 12.0));
    }
    eprintln!(
        "cross-coupling ×2, 5 % noise, misfit {:.2}: early warning within 2 s in {warned}/10, threshold alarm in {alarmed}/10",
        o.inference.fit.misfit
    );
    assert_eq!(warned, 10, "the early warning missed some of the 10 faults");
}
