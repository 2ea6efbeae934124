//! Keyphasor timing jitter: what it does to the tracked orders, and that the tracker measures it
//! (`PulseScatter`, docs/design.md §Order tracking "Keyphasor jitter").
//!
//! The truth is the synthetic signal's; the jitter is Gaussian, added to the exact pulse times with
//! a seeded RNG. The mean amplitude over the blocks is compared with the clean one (so the method's
//! own error cancels) and with the bias `PulseScatter::amplitude_bias` predicts from the interval
//! scatter the tracker measured — an independent route (a closed form in the jitter it estimates).

use gearbox_monitor::signal::{OrderTracker, Record, Reference, SpeedProfile, Synth};
use gearbox_monitor::units::rpm;
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

use super::{config, ramp, three_orders, TRUTH};

/// Tracks `rec` with its pulses moved by Gaussian jitter of rms `sigma` [s]; the mean amplitude per
/// order of TRUTH over the blocks, and the tracker.
fn track_jittered(rec: &Record, sigma: f64, seed: u64) -> ([f64; 3], OrderTracker) {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut jittered = rec.clone();
    if sigma > 0.0 {
        let n = Normal::new(0.0, sigma).unwrap();
        for p in &mut jittered.pulses {
            *p += n.sample(&mut rng);
        }
    }
    let mut tracker = OrderTracker::new(config(16, Reference::Keyphasor)).unwrap();
    super::feed(&mut tracker, &jittered, -0.05);
    let est = tracker.take_estimates();
    let mut mean = [0.0; 3];
    for (i, m) in mean.iter_mut().enumerate() {
        let a: Vec<f64> = est
            .iter()
            .filter(|e| e.order == TRUTH[i].0)
            .map(|e| e.amplitude)
            .collect();
        assert!(a.len() >= 50, "{} blocks", a.len());
        *m = a.iter().sum::<f64>() / a.len() as f64;
    }
    (mean, tracker)
}

fn steady(rpm_: f64, duration: f64) -> Record {
    three_orders(ramp(rpm_, rpm_, 1.0), duration, None)
        .generate(&mut StdRng::seed_from_u64(21))
        .unwrap()
}

/// 20 µs of jitter at 5700 r/min: 46X reads about 11 % low, 1X unharmed; the measured scatter
/// gives the jitter back and predicts the bias.
#[test]
fn twenty_microseconds_of_keyphasor_jitter_reads_the_46x_low_as_predicted() {
    let rec = steady(5700.0, 20.0);
    let (clean, t0) = track_jittered(&rec, 0.0, 1);
    let s0 = t0.pulse_scatter().expect("pulses measured");
    assert!(s0.jitter_rms < 1e-9, "exact pulses: {s0:?}");
    let sigma = 20e-6;
    let mut bias = [0.0; 3];
    let mut predicted = [0.0; 3];
    let mut jitter = 0.0;
    let seeds = 4;
    for seed in 0..seeds {
        let (m, t) = track_jittered(&rec, sigma, 100 + seed);
        let s = t.pulse_scatter().unwrap();
        jitter += s.jitter_rms / seeds as f64;
        for i in 0..3 {
            bias[i] += (1.0 - m[i] / clean[i]) / seeds as f64;
            predicted[i] += s.amplitude_bias(TRUTH[i].0) / seeds as f64;
        }
    }
    eprintln!(
        "5700 r/min, pulse jitter {:.1} µs rms (measured {:.2} µs): amplitude low by {:.4?} % \
         (predicted {:.4?} %) at orders {:?}",
        sigma * 1e6,
        jitter * 1e6,
        bias.map(|b| 100.0 * b),
        predicted.map(|b| 100.0 * b),
        TRUTH.map(|t| t.0)
    );
    assert!(
        (jitter / sigma - 1.0).abs() < 0.1,
        "jitter measured {jitter} s, true {sigma} s"
    );
    // 46X: 8 … 14 % low, and within 20 % (relative) of the prediction.
    assert!((0.08..0.14).contains(&bias[2]), "46X low by {}", bias[2]);
    assert!(
        (bias[2] / predicted[2] - 1.0).abs() < 0.2,
        "46X: {} vs predicted {}",
        bias[2],
        predicted[2]
    );
    // 1X and 2X: the predicted bias is below 1e-3 and so is the measured one.
    for i in 0..2 {
        assert!(
            predicted[i] < 1e-3 && bias[i].abs() < 1e-3,
            "{i}: {bias:?} {predicted:?}"
        );
    }
}

/// A run-up does not read as jitter: the local mean follows the speed (750 r/min/s from 3000 r/min:
/// the intervals' curvature reads as under 0.2 µs, 1 % of the jitter above).
#[test]
fn a_fast_run_up_without_jitter_measures_no_scatter() {
    let rec = Synth {
        profile: SpeedProfile::Ramp {
            from: rpm(3000.0),
            to: rpm(6000.0),
            duration: 4.0,
        },
        ..three_orders(ramp(0.0, 0.0, 1.0), 4.0, None)
    }
    .generate(&mut StdRng::seed_from_u64(3))
    .unwrap();
    let mut tracker = OrderTracker::new(config(16, Reference::Keyphasor)).unwrap();
    super::feed(&mut tracker, &rec, -0.05);
    let s = tracker.pulse_scatter().unwrap();
    assert!(s.intervals > 200, "{s:?}");
    eprintln!("run-up 3000 → 6000 r/min in 4 s, exact pulses: {s:?}");
    assert!(s.jitter_rms < 0.2e-6 && s.relative_rms < 1e-4, "{s:?}");
    assert!(s.amplitude_bias(46.0) < 1e-4, "{s:?}");
}
