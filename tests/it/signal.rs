//! Computed order tracking (`gearbox_monitor::signal`) on seeded synthetic waveforms: accuracy
//! against the truth and against an independent time-domain least-squares fit, lag, interpolation,
//! bad inputs and the memory bound (those in `signal/inputs.rs`).
//!
//! Noise sets the block length. With σ the noise and M the samples in a block, the amplitude of a
//! component A scatters by (σ/A)·√(2·ENBW/M) (the Cramér–Rao bound of a sinusoid's amplitude; Hann
//! ENBW 1.5). At 20 dB SNR against the power of 1X 1.0 + 2X 0.4 + 46X 0.25 (σ = 0.078), a block of
//! R = 16 revolutions (4200 samples at 25.6 kHz) scatters 0.21 % / 0.52 % / 0.84 % at 1X / 2X / 46X —
//! measured 0.21 / 0.52 / 0.83 % — so "within 1 % at every block" needs R = 128 (1.3 s, 46X
//! scatter 0.30 %): the 20 dB tests use R = 128; the exactness of the method is checked without noise.

use std::f64::consts::{PI, TAU};

use gearbox_monitor::signal::{
    Amplitude, Component, Interpolation, OrderEstimate, OrderTracker, Record, Reference,
    SpeedProfile, Synth, TrackerConfig, Window,
};
use gearbox_monitor::units::rpm;
use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::SeedableRng;

mod inputs;
mod jitter;

const FS: f64 = 25_600.0;
/// (order, amplitude, phase [rad]) of the three-order test signal.
const TRUTH: [(f64, f64, f64); 3] = [(1.0, 1.0, 0.3), (2.0, 0.4, -1.2), (46.0, 0.25, 2.0)];

fn ramp(from_rpm: f64, to_rpm: f64, duration: f64) -> SpeedProfile {
    SpeedProfile::Ramp {
        from: rpm(from_rpm),
        to: rpm(to_rpm),
        duration,
    }
}

/// The three-order signal at 25.6 kHz over `profile` for `duration` [s], θ(0) = 0.7 rad.
fn three_orders(profile: SpeedProfile, duration: f64, snr_db: Option<f64>) -> Synth {
    Synth {
        profile,
        start_angle: 0.7,
        components: TRUTH
            .iter()
            .map(|&(order, a, phase)| Component {
                order,
                amplitude: Amplitude::Constant(a),
                phase,
            })
            .collect(),
        sample_rate: FS,
        duration,
        snr_db,
        speed_rate: 100.0,
    }
}

fn config(r: usize, reference: Reference) -> TrackerConfig {
    TrackerConfig {
        orders: TRUTH.iter().map(|t| t.0).collect(),
        revolutions_per_block: r,
        reference,
        ..TrackerConfig::default()
    }
}

/// Feeds `rec` as 100 ms waveform messages; after each, the pulses (or speed samples) stamped
/// before its end − `lag` (a negative lag: the reference leads) [s].
fn feed(tracker: &mut OrderTracker, rec: &Record, lag: f64) {
    let m = (0.1 * rec.sample_rate) as usize;
    let (mut p, mut s) = (0, 0);
    for (i, chunk) in rec.samples.chunks(m).enumerate() {
        let t0 = (i * m) as f64 / rec.sample_rate;
        tracker.push_waveform(t0, rec.sample_rate, chunk).unwrap();
        let until = t0 + chunk.len() as f64 / rec.sample_rate - lag;
        match tracker.config().reference {
            Reference::Keyphasor => {
                while p < rec.pulses.len() && rec.pulses[p] < until {
                    tracker.push_pulse(rec.pulses[p]).unwrap();
                    p += 1;
                }
            }
            Reference::Tachometer => {
                while s < rec.speeds.len() && rec.speeds[s].0 < until {
                    tracker
                        .push_speed(rec.speeds[s].0, rec.speeds[s].1)
                        .unwrap();
                    s += 1;
                }
            }
        }
    }
}

fn track(rec: &Record, cfg: TrackerConfig, lag: f64) -> Vec<OrderEstimate> {
    let mut tracker = OrderTracker::new(cfg).unwrap();
    feed(&mut tracker, rec, lag);
    assert_eq!(tracker.take_notices(), vec![]);
    tracker.take_estimates()
}

/// a − b wrapped to (−π, π] [rad].
fn wrap(d: f64) -> f64 {
    PI - (PI - d).rem_euclid(TAU)
}

/// Three figures in scientific notation.
fn sci(x: [f64; 3]) -> String {
    format!("[{:.2e}, {:.2e}, {:.2e}]", x[0], x[1], x[2])
}

/// Worst relative amplitude error and worst phase error [°] per order of TRUTH, and the blocks.
fn worst(est: &[OrderEstimate]) -> ([f64; 3], [f64; 3], usize) {
    let (mut amp, mut ph) = ([0.0f64; 3], [0.0f64; 3]);
    for e in est {
        let i = TRUTH.iter().position(|t| t.0 == e.order).unwrap();
        amp[i] = amp[i].max((e.amplitude / TRUTH[i].1 - 1.0).abs());
        if let Some(p) = e.phase {
            ph[i] = ph[i].max(wrap(p - TRUTH[i].2).abs().to_degrees());
        }
    }
    (amp, ph, est.len() / 3)
}

/// Every block within 1 % and 2° (keyphasor) of the truth; returns the worst figures.
fn within_1_percent(est: &[OrderEstimate], phase: bool) -> ([f64; 3], [f64; 3]) {
    let (amp, ph, blocks) = worst(est);
    eprintln!(
        "{blocks} blocks, worst amplitude error {}, worst phase error {ph:.3?}°",
        sci(amp)
    );
    assert!(blocks >= 20, "{blocks} blocks");
    assert!(amp.iter().all(|&a| a < 0.01), "{amp:?}");
    assert!(est.iter().all(|e| e.phase.is_some() == phase));
    assert!(ph.iter().all(|&p| p < 2.0), "{ph:?}");
    (amp, ph)
}

#[test]
fn run_up_12_5_rpm_per_s_keyphasor_within_1_percent_and_2_degrees() {
    // 5600 → 6100 r/min in 40 s, 20 dB SNR; the keyphasor arrives 30 ms after the waveform.
    let rec = three_orders(ramp(5600.0, 6100.0, 40.0), 40.0, Some(20.0))
        .generate(&mut StdRng::seed_from_u64(1))
        .unwrap();
    let est = track(&rec, config(128, Reference::Keyphasor), 0.03);
    within_1_percent(&est, true);
    // The waveform arriving 30 ms after the keyphasor gives the same estimates.
    assert_eq!(track(&rec, config(128, Reference::Keyphasor), -0.03), est);
    // Block times: centre between start and end, speed the ramp's mean over the block.
    for e in &est {
        assert!(e.start < e.time && e.time < e.end);
        let mean = rpm(5600.0) + rpm(500.0) * (0.5 * (e.start + e.end)) / 40.0;
        assert!((e.speed / mean - 1.0).abs() < 1e-9, "{} {mean}", e.speed);
    }
}

#[test]
fn run_down_12_5_rpm_per_s_keyphasor_within_1_percent_and_2_degrees() {
    let rec = three_orders(ramp(6100.0, 5600.0, 40.0), 40.0, Some(20.0))
        .generate(&mut StdRng::seed_from_u64(2))
        .unwrap();
    within_1_percent(&track(&rec, config(128, Reference::Keyphasor), 0.03), true);
}

#[test]
fn run_up_with_a_100_hz_tachometer_within_1_percent_without_phase() {
    let rec = three_orders(ramp(5600.0, 6100.0, 40.0), 40.0, Some(20.0))
        .generate(&mut StdRng::seed_from_u64(3))
        .unwrap();
    within_1_percent(
        &track(&rec, config(128, Reference::Tachometer), 0.03),
        false,
    );
}

#[test]
fn fast_run_up_2500_rpm_per_s_exact_without_noise_and_at_the_noise_bound_with_it() {
    // 3000 → 9000 r/min in 2.4 s (10× the 250 r/min/s of a fast machine): the speed changes by up to
    // 35 % of its mean within a 32-revolution block. N = 512: at 3000 r/min 256 angle samples a
    // revolution would be 12.8 kHz, below the sample rate, and the noise above 6.4 kHz would fold in.
    let profile = || ramp(3000.0, 9000.0, 2.4);
    let cfg = |reference| TrackerConfig {
        samples_per_revolution: 512,
        ..config(32, reference)
    };
    let rec = three_orders(profile(), 2.4, None)
        .generate(&mut StdRng::seed_from_u64(4))
        .unwrap();
    for reference in [Reference::Keyphasor, Reference::Tachometer] {
        let est = track(&rec, cfg(reference), 0.03);
        let (amp, ph, blocks) = worst(&est);
        let change = est
            .iter()
            .map(|e| (e.end - e.start) * rpm(2500.0) / e.speed)
            .fold(0.0, f64::max);
        eprintln!("{reference:?}, no noise: {blocks} blocks, speed change ≤ {change:.2} of the mean, worst {}, {ph:.4?}°", sci(amp));
        assert!(blocks >= 12 && amp.iter().all(|&a| a < 1e-4), "{amp:?}");
        assert!(ph.iter().all(|&p| p < 0.01), "{ph:?}");
        assert!(change > 0.3);
    }
    // At 20 dB SNR, 8 records: 1X within 1 % and 2° everywhere; every estimate within 4.5 times the
    // noise bound of its block (32 revolutions hold too few samples for 1 % at 2X and 46X), and the
    // scatter is the bound's (rms of the normalised errors ≈ 1): the speed change adds nothing.
    let mut z2 = [0.0; 3];
    let mut count = 0.0;
    let (mut amp_worst, mut ph_worst) = ([0.0f64; 3], [0.0f64; 3]);
    for seed in 0..8 {
        let rec = three_orders(profile(), 2.4, Some(20.0))
            .generate(&mut StdRng::seed_from_u64(50 + seed))
            .unwrap();
        let est = track(&rec, cfg(Reference::Keyphasor), 0.03);
        let (amp, ph, blocks) = worst(&est);
        for i in 0..3 {
            amp_worst[i] = amp_worst[i].max(amp[i]);
            ph_worst[i] = ph_worst[i].max(ph[i]);
        }
        count += blocks as f64;
        for e in &est {
            let i = TRUTH.iter().position(|t| t.0 == e.order).unwrap();
            let m = (e.end - e.start) * FS;
            let bound = rec.noise_std / TRUTH[i].1 * (2.0 * 1.5 / m).sqrt();
            let z = (e.amplitude / TRUTH[i].1 - 1.0) / bound;
            assert!(z.abs() < 4.5, "order {} at {} s: {z} σ", e.order, e.time);
            z2[i] += z * z;
        }
    }
    let rms = z2.map(|z| (z / count).sqrt());
    eprintln!(
        "20 dB: {count} blocks, worst {}, {ph_worst:.3?}°, rms error / noise bound {rms:.2?}",
        sci(amp_worst)
    );
    assert!(amp_worst[0] < 0.01 && ph_worst[0] < 2.0);
    assert!(rms.iter().all(|&r| (0.75..1.25).contains(&r)), "{rms:?}");
}

#[test]
fn a_resonance_is_tracked_with_the_lag_of_half_a_block() {
    // 1X through a resonance at 5929 r/min (ζ = 0.5 %: half-power width 59 r/min, 4.7 s of the
    // 12.5 r/min/s run-up); R = 32 (0.33 s blocks). Against the truth at the block centre the error
    // is the window's curvature term, ≤ ¼ of the change over half a block; stamped at the block end
    // it would be that change itself.
    let wn = rpm(5929.0);
    let a = move |w: f64| 0.1 / ((1.0 - (w / wn).powi(2)).powi(2) + (0.01 * w / wn).powi(2)).sqrt();
    let mut synth = three_orders(ramp(5600.0, 6100.0, 40.0), 40.0, None);
    synth.components[0].amplitude = Amplitude::OfSpeed(Box::new(a));
    let rec = synth.generate(&mut StdRng::seed_from_u64(6)).unwrap();
    let est: Vec<_> = track(&rec, config(32, Reference::Keyphasor), 0.03)
        .into_iter()
        .filter(|e| e.order == 1.0)
        .collect();
    let truth = |t: f64| synth.amplitude_at(0, t).unwrap();
    let (mut worst, mut at_end) = (0.0f64, 0.0f64);
    for e in &est {
        let half = 0.5 * (e.end - e.start);
        let change = (truth(e.time + half) - truth(e.time))
            .abs()
            .max((truth(e.time - half) - truth(e.time)).abs());
        let err = (e.amplitude - truth(e.time)).abs();
        assert!(
            err <= 0.25 * change + 1e-5 * truth(e.time),
            "at {} s: {err} against {change}",
            e.time
        );
        worst = worst.max(err / truth(e.time));
        at_end = at_end.max((e.amplitude - truth(e.end)).abs() / truth(e.end));
    }
    // The lag that fits best: the shift τ minimising Σ (A_est − A(t_centre − τ))², on a 1 ms grid.
    let cost = |tau: f64| -> f64 {
        est.iter()
            .map(|e| (e.amplitude - truth(e.time - tau)).powi(2))
            .sum()
    };
    let tau = (-300..=300)
        .map(|i| i as f64 * 1e-3)
        .min_by(|x, y| cost(*x).total_cmp(&cost(*y)))
        .unwrap();
    let block = est[0].end - est[0].start;
    eprintln!(
        "resonance: peak {:.3}, worst error at the centre {:.2e}, stamped at the end {:.2e}; best-fit lag {:.1} ms behind the centre stamp; available {:.0} ms (half a block) after it",
        a(wn), worst, at_end, tau * 1e3, 0.5 * block * 1e3
    );
    assert!(tau.abs() <= 0.005, "{tau}");
    assert!(at_end > 10.0 * worst);
}

/// Time-domain least squares of the raw samples in [start, end) onto cos kθ(t), sin kθ(t) of every
/// order at once, θ(t) exact: amplitude and phase per order.
fn least_squares(synth: &Synth, rec: &Record, start: f64, end: f64) -> Vec<(f64, f64)> {
    let (n0, n1) = ((start * FS).ceil() as usize, (end * FS).ceil() as usize);
    let cols = 2 * TRUTH.len();
    let a = DMatrix::from_fn(n1 - n0, cols, |i, j| {
        let th = TRUTH[j / 2].0 * synth.angle_at((n0 + i) as f64 / FS);
        if j % 2 == 0 {
            th.cos()
        } else {
            th.sin()
        }
    });
    let y = DVector::from_column_slice(&rec.samples[n0..n1]);
    let c = (a.transpose() * &a)
        .cholesky()
        .unwrap()
        .solve(&(a.transpose() * y));
    // x = c·cos + s·sin = A·cos(kθ + φ) with A = √(c² + s²), φ = atan2(−s, c).
    (0..TRUTH.len())
        .map(|k| {
            (
                c[2 * k].hypot(c[2 * k + 1]),
                (-c[2 * k + 1]).atan2(c[2 * k]),
            )
        })
        .collect()
}

#[test]
fn cot_agrees_with_time_domain_least_squares_on_the_same_noisy_signal() {
    // The signal of examples/order_track.rs and tests/interop/order.sh (written to nothing here):
    // the 40 s run-up at 20 dB SNR, R = 128. With the rectangular window both estimators weigh the
    // samples alike (uniform in angle vs in time: 0.3 % apart within a block), so they differ by far
    // less than the noise: measured 3e-5, bound 1e-4. The Hann window weighs them differently; the
    // difference scatters by √(1.5 − 1) = 0.71 of the least-squares scatter (0.24 % at 46X): 0.17 %,
    // measured worst 0.48 % over 59 blocks; bound 0.8 % (4.7σ).
    let synth = three_orders(ramp(5600.0, 6100.0, 40.0), 40.0, Some(20.0));
    let rec = synth.generate(&mut StdRng::seed_from_u64(7)).unwrap();
    for (window, bound) in [(Window::Rectangular, 1e-4), (Window::Hann, 8e-3)] {
        let cfg = TrackerConfig {
            window,
            ..config(128, Reference::Keyphasor)
        };
        let est = track(&rec, cfg, 0.03);
        let (mut amp, mut ph) = ([0.0f64; 3], [0.0f64; 3]);
        for block in est.chunks(3) {
            let ls = least_squares(&synth, &rec, block[0].start, block[0].end);
            for (i, e) in block.iter().enumerate() {
                amp[i] = amp[i].max((e.amplitude / ls[i].0 - 1.0).abs());
                ph[i] = ph[i].max(wrap(e.phase.unwrap() - ls[i].1).abs().to_degrees());
                assert!(
                    (ls[i].0 / TRUTH[i].1 - 1.0).abs() < 0.01,
                    "LS {} at {}",
                    ls[i].0,
                    e.time
                );
            }
        }
        eprintln!(
            "{window:?}: COT vs LS worst amplitude difference {}, phase {ph:.3?}°",
            sci(amp)
        );
        assert!(amp.iter().all(|&a| a < bound), "{amp:?}");
    }
}

#[test]
fn the_46x_needs_more_than_linear_interpolation() {
    // No noise, 5950 r/min held: the 46X is at 4.56 kHz, 0.18 of the 25.6 kHz sample rate (not
    // 6000 r/min: 256 angle samples a revolution would then fall at one fractional delay).
    let rec = three_orders(ramp(5950.0, 5950.0, 1.0), 4.0, None)
        .generate(&mut StdRng::seed_from_u64(8))
        .unwrap();
    let mut errors = Vec::new();
    for interpolation in [
        Interpolation::Linear,
        Interpolation::Cubic,
        Interpolation::Sinc,
    ] {
        let cfg = TrackerConfig {
            interpolation,
            ..config(16, Reference::Keyphasor)
        };
        let (amp, _, blocks) = worst(&track(&rec, cfg, 0.0));
        eprintln!(
            "{interpolation:?}: worst amplitude error at 1X, 2X, 46X {} ({blocks} blocks)",
            sci(amp)
        );
        errors.push(amp[2]);
    }
    // Linear: its mean gain over the fractional delays, sinc²(0.18) = 0.898.
    let f = 46.0 * 5950.0 / 60.0 / FS;
    let sinc2 = ((PI * f).sin() / (PI * f)).powi(2);
    assert!(
        errors[0] > 0.08 && (errors[0] - (1.0 - sinc2)).abs() < 0.01,
        "{errors:?}"
    );
    assert!(errors[1] > 0.01, "{errors:?}");
    assert!(errors[2] < 1e-3, "{errors:?}");
}
