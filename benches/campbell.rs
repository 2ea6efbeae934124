//! Time of a 50-speed Campbell diagram (500–15000 r/min) of the default model.

use criterion::{criterion_group, criterion_main, Criterion};
use gearbox_monitor::cli::args::SpeedRangeRpm;
use gearbox_monitor::config::Config;
use gearbox_monitor::model::campbell::{campbell, CampbellOptions};
use gearbox_monitor::model::Rotor;

fn bench(c: &mut Criterion) {
    let rotor = Rotor::from_config(&Config::default_builtin().model).unwrap();
    let speeds = SpeedRangeRpm {
        start: 500.0,
        stop: 15000.0,
        count: 50,
    }
    .speeds_rad_s();
    let opts = CampbellOptions::default();
    let mut g = c.benchmark_group("campbell");
    g.sample_size(10);
    g.bench_function(
        format!("default model, {} DOF, 50 speeds", rotor.ndof),
        |b| b.iter(|| campbell(&rotor, &speeds, &opts).unwrap()),
    );
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
