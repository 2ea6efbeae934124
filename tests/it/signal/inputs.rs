//! Bad configurations and inputs, the memory bound, garbage, and the synthetic generator itself.

use std::f64::consts::TAU;

use gearbox_monitor::signal::{
    Interpolation, OrderEstimate, OrderTracker, Record, Reference, SignalError, SpeedProfile,
    Synth, TrackerConfig, Window,
};
use gearbox_monitor::units::rpm;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use super::{config, ramp, three_orders, worst, FS};

/// 5950 r/min held, no noise, `duration` [s].
fn steady(duration: f64) -> Record {
    three_orders(ramp(5950.0, 5950.0, 1.0), duration, None)
        .generate(&mut StdRng::seed_from_u64(9))
        .unwrap()
}

/// The estimates of blocks starting after `t` [s] exist and are exact to 1e-3.
fn resumes_after(est: &[OrderEstimate], t: f64) {
    let later: Vec<_> = est.iter().filter(|e| e.start > t).cloned().collect();
    assert!(later.len() >= 3, "no estimate after {t} s");
    let (amp, _, _) = worst(&later);
    assert!(amp.iter().all(|&a| a < 1e-3), "{amp:?}");
}

#[test]
fn bad_configurations_name_the_field() {
    let k = Reference::Keyphasor;
    let cases: Vec<(TrackerConfig, &str)> = vec![
        (
            TrackerConfig {
                samples_per_revolution: 100,
                ..config(8, k)
            },
            "samples_per_revolution",
        ),
        (
            TrackerConfig {
                samples_per_revolution: 128,
                ..config(8, k)
            },
            "orders",
        ),
        (
            TrackerConfig {
                orders: vec![f64::NAN],
                ..config(8, k)
            },
            "orders",
        ),
        (
            TrackerConfig {
                orders: vec![],
                ..config(8, k)
            },
            "orders",
        ),
        (
            TrackerConfig {
                orders: vec![-1.0],
                ..config(8, k)
            },
            "orders",
        ),
        (config(0, k), "revolutions_per_block"),
        (config(1 << 20, k), "revolutions_per_block"),
        (
            TrackerConfig {
                overlap: 1.0,
                ..config(8, k)
            },
            "overlap",
        ),
        (
            TrackerConfig {
                overlap: f64::NAN,
                ..config(8, k)
            },
            "overlap",
        ),
        (
            TrackerConfig {
                horizon: f64::INFINITY,
                ..config(8, k)
            },
            "horizon",
        ),
        (
            TrackerConfig {
                max_buffered_samples: 10,
                ..config(8, k)
            },
            "max_buffered_samples",
        ),
        (
            TrackerConfig {
                pulse_ratio_limit: 1.0,
                ..config(8, k)
            },
            "pulse_ratio_limit",
        ),
    ];
    for (cfg, name) in cases {
        match OrderTracker::new(cfg) {
            Err(SignalError::Config { field, .. }) => assert_eq!(field, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    let mut s = three_orders(ramp(5950.0, 5950.0, 1.0), 1.0, None);
    s.sample_rate = 2e7;
    let e = s.generate(&mut StdRng::seed_from_u64(0)).unwrap_err();
    assert_eq!(e, SignalError::SampleRate { value: 2e7 });
    s.sample_rate = FS;
    s.duration = f64::NAN;
    assert!(matches!(
        s.generate(&mut StdRng::seed_from_u64(0)),
        Err(SignalError::Config {
            field: "duration",
            ..
        })
    ));
}

#[test]
fn bad_inputs_are_refused_or_counted_with_the_reason_and_tracking_resumes() {
    let rec = steady(6.0);
    let m = 2560;
    let chunk = |i: usize| (i as f64 * 0.1, &rec.samples[i * m..(i + 1) * m]);
    let mut tr = OrderTracker::new(config(8, Reference::Keyphasor)).unwrap();
    let mut p = 0;
    let mut refused = 0;
    let mut est = Vec::new();
    for i in 0..60 {
        let (t0, x) = chunk(i);
        let bad: Vec<SignalError> = match i {
            10 => [0.0, -1.0, f64::NAN, 2e7]
                .iter()
                .map(|&fs| tr.push_waveform(t0, fs, x).unwrap_err())
                .collect(),
            12 => vec![
                tr.push_waveform(f64::NAN, FS, x).unwrap_err(),
                tr.push_waveform(t0, FS, &[]).unwrap_err(),
            ],
            14 => {
                let mut y = x.to_vec();
                y[5] = f64::INFINITY;
                vec![tr.push_waveform(t0, FS, &y).unwrap_err()]
            }
            16 => vec![tr.push_waveform(t0 - 0.01, FS, x).unwrap_err()],
            18 => {
                let last = rec.pulses[p - 1];
                vec![
                    tr.push_pulse(last).unwrap_err(),
                    tr.push_pulse(f64::NAN).unwrap_err(),
                    tr.push_speed(t0, 600.0).unwrap_err(),
                ]
            }
            _ => vec![],
        };
        refused += bad.len() as u64;
        for e in &bad {
            assert!(e.is_refusal(), "{e}");
            eprintln!("refused: {e}");
        }
        match i {
            10 => assert!(matches!(bad[2], SignalError::SampleRate { value } if value.is_nan())),
            12 => assert!(matches!(
                bad[..],
                [
                    SignalError::StartTime { .. },
                    SignalError::EmptyBlock { t0: _ }
                ]
            )),
            14 => assert!(
                matches!(bad[0], SignalError::NonFiniteSample { index: 5, value, .. } if value == f64::INFINITY)
            ),
            16 => assert!(
                matches!(bad[0], SignalError::Overlap { by, .. } if (by - 0.01).abs() < 1e-9)
            ),
            18 => assert!(matches!(
                bad[..],
                [
                    SignalError::PulseOrder { .. },
                    SignalError::PulseTime { .. },
                    SignalError::WrongReference {
                        expected: Reference::Keyphasor,
                        got: Reference::Tachometer
                    }
                ]
            )),
            _ => {}
        }
        // 30: a 100 ms gap (the message is skipped); 40: a sample-rate change and back.
        if i == 30 {
            continue;
        }
        let fs = if i == 40 { 25_000.0 } else { FS };
        tr.push_waveform(t0, fs, x).unwrap();
        while p < rec.pulses.len() && rec.pulses[p] < t0 + 0.1 {
            tr.push_pulse(rec.pulses[p]).unwrap();
            p += 1;
        }
        est.extend(tr.take_estimates());
    }
    let st = tr.stats();
    eprintln!("{st:?}");
    assert_eq!(st.refused, refused);
    assert_eq!((st.gaps, st.rate_changes), (1, 2));
    assert!(st.partial_blocks_lost >= 2);
    let notices = tr.take_notices();
    assert!(
        matches!(notices[0], SignalError::Gap { by, .. } if (by - 0.1).abs() < 1e-9),
        "{notices:?}"
    );
    assert!(matches!(
        notices[1],
        SignalError::RateChange {
            from: FS,
            to: 25_000.0,
            ..
        }
    ));
    assert!(notices.iter().all(|n| !n.is_refusal()));
    // Refusals left the stream untouched; after the gap and the rate changes the tracking resumes.
    resumes_after(&est[..est.iter().position(|e| e.start > 3.0).unwrap()], 1.0);
    resumes_after(&est, 4.2);

    // The tachometer's own refusals.
    let mut tr = OrderTracker::new(config(8, Reference::Tachometer)).unwrap();
    tr.push_speed(0.0, 600.0).unwrap();
    assert!(matches!(
        tr.push_speed(0.01, f64::NAN),
        Err(SignalError::Speed { .. })
    ));
    assert!(matches!(
        tr.push_speed(0.01, -1.0),
        Err(SignalError::Speed { value: -1.0, .. })
    ));
    assert!(matches!(
        tr.push_speed(f64::INFINITY, 600.0),
        Err(SignalError::SpeedTime { .. })
    ));
    assert!(matches!(
        tr.push_speed(0.0, 600.0),
        Err(SignalError::SpeedOrder { .. })
    ));
    assert!(matches!(
        tr.push_pulse(0.1),
        Err(SignalError::WrongReference {
            expected: Reference::Tachometer,
            ..
        })
    ));
    assert_eq!(tr.stats().refused, 5);
    for (t, w) in rec.speeds.iter().skip(1) {
        tr.push_speed(*t, *w).unwrap();
    }
    // The whole record in one message is longer than the horizon: refused, naming `samples`,
    // even with its reference all there (a message is one short block).
    let max = tr.max_message_samples(FS);
    assert_eq!(max, (tr.config().horizon * FS).floor() as usize);
    assert!(rec.samples.len() > max);
    let e = tr.push_waveform(0.0, FS, &rec.samples).unwrap_err();
    assert!(
        matches!(e, SignalError::LongBlock { count, max: m, .. } if count == rec.samples.len() && m == max),
        "{e:?}"
    );
    assert!(
        e.is_refusal() && e.to_string().contains("samples has"),
        "{e}"
    );
    assert!(tr.push_waveform(0.0, FS, &rec.samples[..max + 1]).is_err());
    for (k, chunk) in rec.samples.chunks(max).enumerate() {
        tr.push_waveform((k * max) as f64 / FS, FS, chunk).unwrap();
    }
    resumes_after(&tr.take_estimates(), 0.0);
}

#[test]
fn a_stopped_keyphasor_keeps_memory_bounded_and_reports_the_dropped_samples() {
    let rec = steady(16.0);
    let horizon = 0.5;
    let cfg = TrackerConfig {
        horizon,
        ..config(8, Reference::Keyphasor)
    };
    let mut tr = OrderTracker::new(cfg).unwrap();
    let (m, mut p, mut most) = (2560, 0, 0);
    for (i, x) in rec.samples.chunks(m).enumerate() {
        let t0 = i as f64 * 0.1;
        tr.push_waveform(t0, FS, x).unwrap();
        // The keyphasor stops from 2 s to 12 s.
        while p < rec.pulses.len() && rec.pulses[p] < t0 + 0.1 {
            if !(2.0..12.0).contains(&rec.pulses[p]) {
                tr.push_pulse(rec.pulses[p]).unwrap();
            }
            p += 1;
        }
        most = most.max(tr.buffered_samples());
    }
    let st = tr.stats();
    let notices = tr.take_notices();
    eprintln!("{st:?}\n{notices:?}\nmost buffered {most}");
    assert!(most as f64 <= horizon * FS + 4096.0 + 64.0, "{most}");
    let dropped = match notices[..] {
        [SignalError::NoReference {
            dropped, from, to, ..
        }, SignalError::ReferenceRestart { interval, .. }] => {
            assert!(
                from > 1.9 && to < 12.0 && interval > 10.0,
                "{from} {to} {interval}"
            );
            dropped
        }
        _ => panic!("{notices:?}"),
    };
    assert_eq!(dropped, st.dropped_samples);
    // From the last resolved sample (≈ 2 s) to the horizon before the first pulse after 12 s.
    assert!((dropped as f64 - 9.6 * FS).abs() < 0.1 * FS, "{dropped}");
    assert_eq!(st.reference_restarts, 1);
    resumes_after(&tr.take_estimates(), 12.1);

    // With a horizon longer than the outage the cap bounds the buffer instead.
    let cap = 1 << 15;
    let cfg = TrackerConfig {
        horizon: 100.0,
        max_buffered_samples: cap,
        ..config(8, Reference::Keyphasor)
    };
    let mut tr = OrderTracker::new(cfg).unwrap();
    for (i, x) in rec.samples.chunks(m).enumerate() {
        tr.push_waveform(i as f64 * 0.1, FS, x).unwrap();
        assert!(tr.buffered_samples() <= cap);
    }
    assert!(matches!(
        tr.take_notices()[0],
        SignalError::BufferFull { cap: 32768, .. }
    ));
    assert!(tr.stats().dropped_samples as usize >= rec.samples.len() - cap);
}

#[test]
fn the_synthetic_pulses_are_where_the_angle_crosses_2_pi_k() {
    let (w0, w1) = (rpm(5600.0), rpm(6100.0));
    let profiles = [
        ramp(5600.0, 6100.0, 2.0),
        SpeedProfile::Table(vec![(0.0, w0), (1.0, w1), (2.0, w0)]),
        SpeedProfile::Function(Box::new(move |t: f64| w0 + (w1 - w0) * (t / 2.0).min(1.0))),
    ];
    let mut ramp_pulses = Vec::new();
    for (n, profile) in profiles.into_iter().enumerate() {
        let s = three_orders(profile, 2.0, Some(20.0));
        let rec = s.generate(&mut StdRng::seed_from_u64(10)).unwrap();
        let k0 = (0.7 / TAU).ceil();
        for (k, &t) in rec.pulses.iter().enumerate() {
            assert!(
                (s.angle_at(t) - TAU * (k0 + k as f64)).abs() < 1e-9,
                "pulse {k} at {t}"
            );
        }
        assert!((rec.speeds[50].1 - s.speed_at(0.5)).abs() < 1e-9 && rec.speeds.len() == 200);
        let clean = Synth { snr_db: None, ..s }
            .generate(&mut StdRng::seed_from_u64(10))
            .unwrap();
        let noise: f64 = rec
            .samples
            .iter()
            .zip(&clean.samples)
            .map(|(a, b)| (a - b).powi(2))
            .sum();
        let snr = 10.0 * (clean.signal_power / (noise / rec.samples.len() as f64)).log10();
        assert!((snr - 20.0).abs() < 0.15, "{snr} dB"); // 5σ of a 51,200-sample variance
        match n {
            0 => ramp_pulses = rec.pulses.clone(),
            2 => {
                // The ramp as a speed function: the same pulses to 1e-9 s.
                assert_eq!(rec.pulses.len(), ramp_pulses.len());
                let d = rec
                    .pulses
                    .iter()
                    .zip(&ramp_pulses)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(d < 1e-9, "{d}");
            }
            _ => {}
        }
    }
}

#[test]
fn nothing_panics_on_garbage() {
    let mut rng = StdRng::seed_from_u64(11);
    let odd = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0,
        -1.0,
        1e-300,
        1e300,
        -1e300,
        5e-324,
    ];
    let pick = |rng: &mut StdRng, scale: f64| -> f64 {
        if rng.random_range(0..4) == 0 {
            odd[rng.random_range(0..odd.len())]
        } else {
            rng.random_range(0.0..scale)
        }
    };
    for case in 0..40 {
        let reference = if case % 2 == 0 {
            Reference::Keyphasor
        } else {
            Reference::Tachometer
        };
        let cfg = TrackerConfig {
            orders: vec![0.5, 1.0, 2.0],
            samples_per_revolution: 8,
            revolutions_per_block: 1 + case % 3,
            overlap: 0.5,
            horizon: 0.2,
            max_buffered_samples: 1024,
            window: if case % 4 < 2 {
                Window::Hann
            } else {
                Window::Rectangular
            },
            interpolation: [
                Interpolation::Linear,
                Interpolation::Cubic,
                Interpolation::Sinc,
            ][case % 3],
            reference,
            ..TrackerConfig::default()
        };
        let mut tr = OrderTracker::new(cfg).unwrap();
        let mut t = 0.0;
        for _ in 0..400 {
            t += pick(&mut rng, 0.05);
            let _ = match rng.random_range(0..3) {
                0 => {
                    let n = rng.random_range(0..3000);
                    let x: Vec<f64> = (0..n).map(|_| pick(&mut rng, 1e3) - 500.0).collect();
                    let fs = if rng.random_range(0..3) == 0 {
                        pick(&mut rng, 1e5)
                    } else {
                        1e4
                    };
                    tr.push_waveform(t, fs, &x)
                }
                1 => tr.push_pulse(t + pick(&mut rng, 0.01)),
                _ => tr.push_speed(t, pick(&mut rng, 500.0)),
            };
            assert!(tr.buffered_samples() <= 1024);
        }
        for e in tr.take_estimates() {
            assert!(
                e.amplitude.is_finite() && e.speed.is_finite() && e.speed > 0.0,
                "{e:?}"
            );
        }
        let _ = tr.take_notices();
    }
}
