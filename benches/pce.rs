//! Polynomial chaos speed goals (issue 4):
//! - fit d = 3, p = 6 (84 terms) with 3N = 252 samples and 501 outputs: goal ≤ 20 ms;
//! - evaluate the surrogate at 200,000 points × 41 outputs: goal ≤ 0.2 s.
//!
//! References on this machine (numpy / chaospy): the d = 2, p = 6, 41-output fit in 0.8 ms / 37 ms,
//! its evaluation at 200,000 points in 0.14 s / 1.9 s. The d = 2 cases are benchmarked too.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use faer::Mat;
use gearbox_monitor::uq::basis::Basis;
use gearbox_monitor::uq::design::standard_design;
use gearbox_monitor::uq::fit::least_squares;
use gearbox_monitor::uq::multi_index::MultiIndexSet;
use gearbox_monitor::uq::{
    build_pce, DegreeChoice, DesignKind, FnModel, Input, Law, PceOptions, Truncation,
};
use rand::rngs::StdRng;
use rand::SeedableRng;

fn inputs(d: usize) -> Vec<Input> {
    (0..d)
        .map(|j| Input::new(format!("x{j}"), Law::Uniform { lo: 0.9, hi: 1.1 }).unwrap())
        .collect()
}

/// Outputs that look like a resonance sweep: one smooth rational response per "speed".
fn sweep(m: usize) -> impl Fn(&[f64], &mut [f64]) {
    move |x: &[f64], y: &mut [f64]| {
        let k: f64 = x.iter().product();
        for (i, yi) in y.iter_mut().enumerate() {
            let w = 0.8 + 0.4 * i as f64 / m as f64;
            *yi = 1.0 / ((k - w * w).powi(2) + 0.05).sqrt();
        }
    }
}

fn fit_case(c: &mut Criterion, d: usize, p: usize, m: usize) {
    let ins = inputs(d);
    let basis = Basis::new(
        ins.iter().map(Input::family).collect(),
        MultiIndexSet::new(d, p, Truncation::TotalDegree).unwrap(),
    );
    let n = 3 * basis.len();
    let z = standard_design(
        &ins,
        n,
        DesignKind::LatinHypercube,
        &mut StdRng::seed_from_u64(1),
    );
    let f = sweep(m);
    let mut y = Mat::<f64>::zeros(n, m);
    let mut row = vec![0.0; m];
    for i in 0..n {
        let x: Vec<f64> = (0..d).map(|j| ins[j].to_physical(z[(i, j)])).collect();
        f(&x, &mut row);
        for k in 0..m {
            y[(i, k)] = row[k];
        }
    }
    c.bench_function(&format!("fit d={d} p={p} n={n} outputs={m}"), |b| {
        b.iter(|| {
            let psi = basis.matrix(black_box(z.as_ref()));
            black_box(least_squares(psi.as_ref(), y.as_ref(), p).unwrap())
        })
    });
}

fn build_case(c: &mut Criterion, d: usize, p: usize, m: usize) {
    let ins = inputs(d);
    let model = FnModel::new(d, m, sweep(m));
    let opts = PceOptions {
        degree: DegreeChoice::Fixed(p),
        ..PceOptions::default()
    };
    c.bench_function(&format!("build_pce d={d} p={p} 3N outputs={m}"), |b| {
        let mut rng = StdRng::seed_from_u64(2);
        b.iter(|| black_box(build_pce(&model, &ins, &opts, &mut rng).unwrap()))
    });
}

fn evaluate_case(c: &mut Criterion, d: usize, p: usize, m: usize, points: usize) {
    let ins = inputs(d);
    let model = FnModel::new(d, m, sweep(m));
    let opts = PceOptions {
        degree: DegreeChoice::Fixed(p),
        ..PceOptions::default()
    };
    let mut rng = StdRng::seed_from_u64(3);
    let pce = build_pce(&model, &ins, &opts, &mut rng).unwrap();
    let z = standard_design(&ins, points, DesignKind::MonteCarlo, &mut rng);
    let x = Mat::from_fn(points, d, |i, j| ins[j].to_physical(z[(i, j)]));
    let mut group = c.benchmark_group("evaluate");
    group.sample_size(10);
    group.bench_function(format!("d={d} p={p} points={points} outputs={m}"), |b| {
        b.iter(|| black_box(pce.evaluate(black_box(x.as_ref()))))
    });
    group.finish();
}

fn bounds_case(c: &mut Criterion, d: usize, p: usize, m: usize) {
    let ins = inputs(d);
    let model = FnModel::new(d, m, sweep(m));
    let opts = PceOptions {
        degree: DegreeChoice::Fixed(p),
        ..PceOptions::default()
    };
    let pce = build_pce(&model, &ins, &opts, &mut StdRng::seed_from_u64(4)).unwrap();
    let mut group = c.benchmark_group("interval_bounds");
    group.sample_size(10);
    group.bench_function(format!("d={d} p={p} outputs={m}"), |b| {
        b.iter(|| black_box(pce.interval_bounds()))
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    fit_case(c, 3, 6, 501);
    fit_case(c, 2, 6, 41);
    build_case(c, 3, 6, 501);
    evaluate_case(c, 3, 6, 41, 200_000);
    evaluate_case(c, 2, 6, 41, 200_000);
    bounds_case(c, 3, 6, 501);
}

criterion_group!(pce, benches);
criterion_main!(pce);
