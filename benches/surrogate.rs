//! The speed-indexed surrogate of the built-in configuration: one query (goal: well under 1 µs,
//! no allocation), a rebuild for new parameter intervals (PCE fits over the grid; goal ≤ 1 s), and
//! the one-off `from_config` (rotor, factorizations, first refinement).
//! `cargo bench --no-default-features --bench surrogate`

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use gearbox_monitor::config::Config;
use gearbox_monitor::surrogate::RotorBandBuilder;

fn benches(c: &mut Criterion) {
    let cfg = Config::default_builtin();
    let b = RotorBandBuilder::from_config(&cfg).unwrap();
    let s = b.build(&b.configured()).unwrap();
    let (lo, hi) = s.table.range();
    // Speeds spread over the range (golden-ratio sequence), so the binary search is not cached.
    let speeds: Vec<f64> = (0..1024)
        .map(|i| lo + (hi - lo) * ((i as f64 * 0.618_033_988_75) % 1.0))
        .collect();
    let mut i = 0;
    c.bench_function("surrogate/query", |bench| {
        bench.iter(|| {
            i = (i + 1) & 1023;
            black_box(s.query(black_box(speeds[i])))
        })
    });
    let mut g = c.benchmark_group("surrogate/build");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    let mut p = b.configured();
    p[0].nominal = 1.1;
    g.bench_function("rebuild", |bench| {
        bench.iter(|| b.build(black_box(&p)).unwrap())
    });
    g.bench_function("from_config", |bench| {
        bench.iter(|| RotorBandBuilder::from_config(black_box(&cfg)).unwrap())
    });
    g.finish();
}

criterion_group!(surrogate, benches);
criterion_main!(surrogate);
