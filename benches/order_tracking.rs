//! Computed order tracking in real time: one 25.6 kHz accelerometer (orders 1, 2, 46; N = 256)
//! and one 2.56 kHz proximity probe (orders 1, 2; N = 32), each with its keyphasor, fed in 100 ms
//! messages (R = 16, 50 % overlap, Hann, windowed sinc) during a 5600 → 6100 r/min run-up at 20 dB
//! SNR. Criterion times one pushed message (waveform + its pulses); the closing lines give the
//! median of 2000 single pushes and the fraction of one core that real time needs (median / 100 ms).

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use gearbox_monitor::signal::{
    Amplitude, Component, OrderTracker, Record, SpeedProfile, Synth, TrackerConfig,
};
use gearbox_monitor::units::rpm;
use rand::rngs::StdRng;
use rand::SeedableRng;

struct Stream {
    name: &'static str,
    config: TrackerConfig,
    rec: Record,
    /// Samples per 100 ms message.
    m: usize,
}

fn stream(name: &'static str, fs: f64, orders: &[f64], n: usize) -> Stream {
    let synth = Synth {
        profile: SpeedProfile::Ramp {
            from: rpm(5600.0),
            to: rpm(6100.0),
            duration: 20.0,
        },
        start_angle: 0.0,
        components: orders
            .iter()
            .map(|&order| Component {
                order,
                amplitude: Amplitude::Constant(1.0 / order),
                phase: 0.5,
            })
            .collect(),
        sample_rate: fs,
        duration: 20.0,
        snr_db: Some(20.0),
        speed_rate: 100.0,
    };
    Stream {
        name,
        config: TrackerConfig {
            orders: orders.to_vec(),
            samples_per_revolution: n,
            ..TrackerConfig::default()
        },
        rec: synth.generate(&mut StdRng::seed_from_u64(1)).unwrap(),
        m: (0.1 * fs) as usize,
    }
}

/// Pushes the messages in turn (a fresh tracker when the record is used up, untimed); returns the
/// time of each push.
fn run(s: &Stream, pushes: u64, mut each: impl FnMut(Duration)) {
    let fs = s.rec.sample_rate;
    let blocks = s.rec.samples.len() / s.m;
    let mut tracker = OrderTracker::new(s.config.clone()).unwrap();
    let (mut i, mut p) = (0, 0);
    for _ in 0..pushes {
        if i == blocks {
            tracker = OrderTracker::new(s.config.clone()).unwrap();
            (i, p) = (0, 0);
        }
        let t0 = (i * s.m) as f64 / fs;
        let x = &s.rec.samples[i * s.m..(i + 1) * s.m];
        let end = t0 + 0.1;
        let start = Instant::now();
        tracker.push_waveform(t0, fs, x).unwrap();
        while p < s.rec.pulses.len() && s.rec.pulses[p] < end {
            tracker.push_pulse(s.rec.pulses[p]).unwrap();
            p += 1;
        }
        black_box(tracker.take_estimates());
        each(start.elapsed());
        i += 1;
    }
}

fn streams() -> [Stream; 2] {
    [
        stream(
            "accelerometer 25.6 kHz, orders 1/2/46",
            25_600.0,
            &[1.0, 2.0, 46.0],
            256,
        ),
        stream(
            "proximity probe 2.56 kHz, orders 1/2",
            2_560.0,
            &[1.0, 2.0],
            32,
        ),
    ]
}

fn benches(c: &mut Criterion) {
    let streams = streams();
    let mut g = c.benchmark_group("order_tracking");
    for s in &streams {
        g.bench_function(format!("{}: one 100 ms message", s.name), |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                run(s, iters, |d| total += d);
                total
            })
        });
    }
    g.finish();
    for s in &streams {
        let mut times = Vec::with_capacity(2000);
        run(s, 2000, |d| times.push(d));
        times.sort();
        let median = times[times.len() / 2];
        println!(
            "{}: median {:.1} µs per 100 ms message = {:.3} % of one core for real time",
            s.name,
            median.as_secs_f64() * 1e6,
            median.as_secs_f64() / 0.1 * 100.0
        );
    }
}

criterion_group!(order_tracking, benches);
criterion_main!(order_tracking);
