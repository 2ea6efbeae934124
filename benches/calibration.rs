//! Calibration of a 1,001-sample healthy recording (the paper's range, one 40 s run-up and
//! run-down at 25 Hz) of a plant 30 % above the model: binning, the forward model at the bins
//! (PCE fitted on the exact solve, or the exact solve itself), 32 walkers × 3,000 steps, the
//! diagnostics and the summary; and the calibrated band over the surrogate's grid.
//! Goal: ≤ 5 s on this 2-core machine. The two forward models are measured in the same run.
//! `cargo bench --no-default-features --bench calibration`

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use gearbox_monitor::calibration::rotor::ForwardKind;
use gearbox_monitor::calibration::RotorCalibrator;
use gearbox_monitor::config::Config;
use gearbox_monitor::telemetry::plant::TrueParameters;
use gearbox_monitor::units;
use gearbox_monitor::validation::{paper_profile, Bench, Run};

fn benches(c: &mut Criterion) {
    let cfg = Config::default_builtin();
    let b = Bench::new(&cfg, &cfg, None, units::rpm(5500.0), units::rpm(6200.0)).unwrap();
    let samples = b
        .simulate(&Run::healthy(
            TrueParameters {
                excitation: 1.3,
                mesh_stiffness: 1.02,
                bearing_stiffness: 0.97,
                bearing_damping: 1.03,
            },
            paper_profile(40.0),
            1,
        ))
        .unwrap();
    assert_eq!(samples.len(), 2 * 1001);
    let mut g = c.benchmark_group("calibration");
    g.sample_size(10).measurement_time(Duration::from_secs(30));
    let pce = b.node.calibration;
    let exact = gearbox_monitor::calibration::CalibrationOptions {
        forward: ForwardKind::Exact,
        ..pce
    };
    g.bench_function("1001_samples_pce_forward", |bench| {
        bench.iter(|| b.calibrate_with(black_box(&samples), &pce).unwrap())
    });
    g.bench_function("1001_samples_exact_forward", |bench| {
        bench.iter(|| b.calibrate_with(black_box(&samples), &exact).unwrap())
    });
    let o = b.calibrate_with(&samples, &pce).unwrap();
    g.bench_function("calibrated_band", |bench| {
        bench.iter(|| {
            RotorCalibrator::new(&b.node.builder)
                .table(black_box(&o.stored))
                .unwrap()
        })
    });
    g.finish();
}

criterion_group!(calibration, benches);
criterion_main!(calibration);
