//! The early warning's cost per measurement: the law of the measurement from the band, the
//! standardized residual, the whitened two-sided CUSUM step (`EarlyWarning::on_band` +
//! `on_measurement`), against the threshold alarm's own step (`Alarm::evaluate`) in the same run.
//! Goal: ≤ 1 µs per measurement. `cargo bench --no-default-features --bench detection`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use gearbox_monitor::alarm::{Alarm, AlarmConfig, BandInput};
use gearbox_monitor::detection::DetectionConfig;
use gearbox_monitor::node::band::{Band, BandModel, BoundKind, MeasurementError};
use gearbox_monitor::node::early_warning::EarlyWarning;

struct Calibrated;
impl BandModel for Calibrated {
    fn id(&self) -> u64 {
        2
    }
    fn predict(&self, speed: f64) -> Band {
        let mean = 1e-6 * (1.0 + 1e-4 * speed);
        Band {
            mean,
            std: 0.005 * mean,
            lower: 0.99 * mean,
            upper: 1.01 * mean,
            kind: BoundKind::Interval,
            in_range: true,
        }
    }
    fn calibration_id(&self) -> u64 {
        2
    }
    fn measurement_error(&self) -> Option<MeasurementError> {
        Some(MeasurementError {
            noise: 0.02,
            model_error: 0.0,
        })
    }
}

fn benches(c: &mut Criterion) {
    let model = Calibrated;
    let mut g = c.benchmark_group("detection");
    let mut w = EarlyWarning::new(DetectionConfig::default());
    let mut i = 0u64;
    g.bench_function("early_warning_per_measurement", |b| {
        b.iter(|| {
            i += 1;
            let speed = 600.0 + (i % 100) as f64;
            let band = model.predict(speed);
            w.on_band(i as f64 * 0.04, &band, &model);
            let m = band.mean * (1.0 + 0.02 * (((i * 7919) % 13) as f64 / 6.0 - 1.0));
            black_box(w.on_measurement(i as f64 * 0.04, black_box(m)))
        })
    });
    let mut a = Alarm::new(AlarmConfig::default());
    let mut j = 0u64;
    g.bench_function("threshold_alarm_per_measurement", |b| {
        b.iter(|| {
            j += 1;
            let band = model.predict(600.0 + (j % 100) as f64);
            black_box(a.evaluate(
                j as f64 * 0.04,
                Some(black_box(band.mean)),
                BandInput {
                    upper: band.upper,
                    in_range: true,
                },
            ))
        })
    });
    g.finish();
}

criterion_group!(detection, benches);
criterion_main!(detection);
