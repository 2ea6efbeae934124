//! The early warning's cost per measurement: the law of the measurement from the band, the
//! standardized residual, the whitened two-sided CUSUM step (`EarlyWarning::on_band` +
//! `on_measurement`), against the threshold alarm's own step (`Alarm::evaluate`) in the same run.
//! Goal: ≤ 1 µs per measurement. The vector test's step per tracked block (amplitude and phase on
//! the model's shape). And one diagnosis (crate::diagnosis) on the rotor, off the hot
//! path. `cargo bench --no-default-features --bench detection`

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

/// One diagnosis on the rotor of the built-in configuration (the node's worker does this at the
/// raise and every 5 s while a change lasts): 250 healthy measurements and 400 after the onset
/// over the paper's 5600–6100 r/min with a +6 % shift. Goal: well under a second.
fn diagnosis(c: &mut Criterion) {
    use gearbox_monitor::diagnosis::{DiagnosisConfig, Observation, Window};
    use gearbox_monitor::node::band::BandModelBuilder;
    let cfg = gearbox_monitor::config::Config::default_builtin();
    let rotor = gearbox_monitor::surrogate::RotorBandBuilder::from_config(&cfg).unwrap();
    let observations = (0..650)
        .map(|i| {
            let t = i as f64 / 25.0;
            let rpm = 5600.0 + 500.0 * (0.5 - 0.5 * (t / 26.0 * std::f64::consts::TAU).cos());
            let e = 0.02 * (((i * 7919) % 13) as f64 / 6.0 - 1.0);
            Observation {
                t,
                speed: gearbox_monitor::units::rpm(rpm),
                ln_value: -13.0 + e + if t >= 10.0 { 0.06 } else { 0.0 },
                ln_mean: -13.0,
            }
        })
        .collect();
    let window = Window {
        observations,
        onset: 10.0,
        noise: 0.02,
        bias: 0.005,
        rho: 0.1,
        scales: [1.0; 3],
    };
    let config = DiagnosisConfig::default();
    let mut g = c.benchmark_group("diagnosis");
    g.sample_size(10);
    g.bench_function("rotor_650_measurements", |b| {
        b.iter(|| black_box(rotor.diagnose(black_box(&window), &config).unwrap()))
    });
    g.finish();
}

/// The vector test's step per tracked block, on the shape of the built-in configuration's 1X
/// channel (its prior band's grid, 8 corners): interpolating the shape and its corners, the bias
/// bound and both CUSUM steps, after the baseline was learned. Goal: ≤ 1 µs per block.
fn vector(c: &mut Criterion) {
    use gearbox_monitor::detection::VectorTest;
    use gearbox_monitor::surrogate::RotorBandBuilder;
    let cfg = gearbox_monitor::config::Config::default_builtin();
    let ch = &cfg.tracking.channels[0];
    let rotor = RotorBandBuilder::for_channel(&cfg, ch).unwrap();
    let params = cfg.node.uncertain_params();
    let model = rotor.build(&params.intervals()).unwrap();
    let shape = rotor
        .vector_shape(&model.parameters, 1.0, model.table.speeds())
        .unwrap()
        .unwrap();
    let mut t = VectorTest::new(DetectionConfig::default());
    let speed = |i: u64| gearbox_monitor::units::rpm(5600.0 + (i % 500) as f64);
    let block = |i: u64| {
        let at = shape.at(speed(i)).unwrap();
        let e = 1e-3 * (((i * 7919) % 13) as f64 / 6.0 - 1.0);
        ((at.centre[0] + e).exp(), at.centre[1] + 0.3 + e)
    };
    for i in 0..300 {
        let (a, p) = block(i);
        t.update(i as f64 * 0.1, speed(i), a, p, &shape);
    }
    assert!(!t.learning());
    let mut i = 300u64;
    let mut g = c.benchmark_group("detection");
    g.bench_function("vector_test_per_block", |b| {
        b.iter(|| {
            i += 1;
            let (a, p) = block(i);
            black_box(t.update(i as f64 * 0.1, speed(i), black_box(a), p, &shape))
        })
    });
    g.finish();
}

criterion_group!(detection, benches, vector, diagnosis);
criterion_main!(detection);
