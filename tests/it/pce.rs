//! Polynomial chaos engine: closed forms, published numbers, invariants and independent
//! implementations (nalgebra SVD for least squares, Gauss quadrature, monomial moments).
//! Fits on given designs and from low-level fits are in `pce/given_design.rs`; output domains and
//! the conditioning diagnostics in `pce/domain.rs`.

use faer::Mat;
use gearbox_monitor::uq::basis::Basis;
use gearbox_monitor::uq::design::standard_design;
use gearbox_monitor::uq::fit::least_squares;
use gearbox_monitor::uq::law::to_physical;
use gearbox_monitor::uq::multi_index::{total_degree_count, MultiIndexSet};
use gearbox_monitor::uq::{
    build_pce, monte_carlo, BoundKind, DegreeChoice, DesignKind, Family, FnModel, Input,
    IntervalShape, Law, Model, ModelError, OutputTransform, PceOptions, StatsSource, Truncation,
    UqError,
};
use nalgebra::DMatrix;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use std::f64::consts::PI;

mod domain;
mod given_design;

fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

fn uniform(name: &str, lo: f64, hi: f64) -> Input {
    Input::new(name, Law::Uniform { lo, hi }).unwrap()
}

fn opts(degree: usize, oversampling: f64) -> PceOptions {
    PceOptions {
        degree: DegreeChoice::Fixed(degree),
        oversampling,
        ..PceOptions::default()
    }
}

/// The correction factor T(P, N) = N/(N−P)·(1 + tr((ΨᵀΨ/N)⁻¹)/N) and the condition number of
/// ΨᵀΨ/N, computed directly from the basis matrix (nalgebra inverse and SVD, no QR).
fn correction_and_condition(psi: &Mat<f64>) -> (f64, f64) {
    let (n, p) = psi.shape();
    let a = DMatrix::from_fn(n, p, |i, t| psi[(i, t)]);
    let c = a.transpose() * &a / n as f64;
    let sv = c.singular_values();
    let tr = c.try_inverse().unwrap().trace();
    (
        n as f64 / (n - p) as f64 * (1.0 + tr / n as f64),
        sv.max() / sv.min(),
    )
}

/// Random points inside the laws' boxes (physical space), n × d.
fn random_points(inputs: &[Input], n: usize, r: &mut StdRng) -> Mat<f64> {
    Mat::from_fn(n, inputs.len(), |_, j| {
        let z: f64 = inputs[j].box_half_width * (2.0 * r.random::<f64>() - 1.0);
        inputs[j].to_physical(z)
    })
}

// ---------------------------------------------------------------- orthonormality and quadrature

#[test]
fn gauss_rules_match_closed_forms() {
    // Three-point Gauss–Legendre on U[−1, 1]: nodes ±√(3/5), 0; weights 5/18, 8/18, 5/18.
    let (x, w) = Family::Legendre.gauss(3);
    assert!((x[0] + (0.6f64).sqrt()).abs() < 1e-14 && x[1].abs() < 1e-14);
    assert!((w[0] - 5.0 / 18.0).abs() < 1e-14 && (w[1] - 8.0 / 18.0).abs() < 1e-14);
    // Three-point Gauss–Hermite for N(0, 1): nodes ±√3, 0; weights 1/6, 2/3, 1/6.
    let (x, w) = Family::Hermite.gauss(3);
    assert!((x[2] - 3f64.sqrt()).abs() < 1e-13 && (w[1] - 2.0 / 3.0).abs() < 1e-14);
}

#[test]
fn univariate_bases_are_orthonormal_under_gauss_quadrature() {
    let p = 12;
    for fam in [Family::Legendre, Family::Hermite] {
        // p + 1 nodes integrate degree 2p + 1 exactly: every product ψ_a ψ_b with a, b ≤ p.
        let (x, w) = fam.gauss(p + 1);
        let vals: Vec<Vec<f64>> = x.iter().map(|&xi| fam.eval(xi, p)).collect();
        for a in 0..=p {
            for b in 0..=p {
                let g: f64 = (0..x.len()).map(|i| w[i] * vals[i][a] * vals[i][b]).sum();
                let expect = if a == b { 1.0 } else { 0.0 };
                assert!((g - expect).abs() < 1e-10, "{fam:?} <ψ{a}, ψ{b}> = {g}");
            }
        }
    }
}

#[test]
fn multivariate_basis_is_orthonormal_under_tensor_quadrature() {
    let p = 5;
    let idx = MultiIndexSet::new(2, p, Truncation::TotalDegree).unwrap();
    let basis = Basis::new(vec![Family::Legendre, Family::Hermite], idx);
    let (x1, w1) = Family::Legendre.gauss(p + 1);
    let (x2, w2) = Family::Hermite.gauss(p + 1);
    let n = x1.len() * x2.len();
    let z = Mat::from_fn(n, 2, |i, j| {
        if j == 0 {
            x1[i / x2.len()]
        } else {
            x2[i % x2.len()]
        }
    });
    let w: Vec<f64> = (0..n)
        .map(|i| w1[i / x2.len()] * w2[i % x2.len()])
        .collect();
    let psi = basis.matrix(z.as_ref());
    for a in 0..basis.len() {
        for b in 0..basis.len() {
            let g: f64 = (0..n).map(|i| w[i] * psi[(i, a)] * psi[(i, b)]).sum();
            let expect = if a == b { 1.0 } else { 0.0 };
            assert!((g - expect).abs() < 1e-10, "<Ψ{a}, Ψ{b}> = {g}");
        }
    }
}

// ---------------------------------------------------------------- exact recovery of polynomials

/// E[x^k] under a law, from closed-form moments (independent of the polynomial machinery).
fn raw_moment(law: Law, k: u32) -> f64 {
    match law {
        Law::Uniform { lo, hi } => {
            (hi.powi(k as i32 + 1) - lo.powi(k as i32 + 1)) / ((k as f64 + 1.0) * (hi - lo))
        }
        Law::Normal { mean, sd } => {
            // Σ C(k, i) μ^{k−i} σ^i E[z^i], E[z^i] = (i − 1)!! for even i.
            let mut s = 0.0;
            let mut binom = 1.0;
            for i in 0..=k {
                if i > 0 {
                    binom *= (k - i + 1) as f64 / i as f64;
                }
                if i % 2 == 0 {
                    let dfact: f64 = (1..i).step_by(2).map(|v| v as f64).product();
                    s += binom * mean.powi((k - i) as i32) * sd.powi(i as i32) * dfact;
                }
            }
            s
        }
    }
}

#[test]
fn random_polynomial_of_degree_p_is_recovered_exactly() {
    let inputs = vec![
        uniform("a", 1.0, 3.0),
        Input::new("b", Law::Normal { mean: 2.0, sd: 0.5 }).unwrap(),
        uniform("c", -1.0, 0.5),
    ];
    let p = 4;
    let mut r = rng(7);
    // Two outputs, each a random polynomial Σ a_β x^β (monomials in physical units), |β| ≤ p.
    let monomials = MultiIndexSet::new(3, p, Truncation::TotalDegree).unwrap();
    let coefs: Vec<Vec<f64>> = (0..2)
        .map(|_| {
            (0..monomials.len())
                .map(|_| 2.0 * r.random::<f64>() - 1.0)
                .collect()
        })
        .collect();
    let eval = |x: &[f64], out: &mut [f64]| {
        for (k, a) in coefs.iter().enumerate() {
            out[k] = monomials
                .iter()
                .zip(a)
                .map(|(beta, ak)| ak * (0..3).map(|j| x[j].powi(beta[j] as i32)).product::<f64>())
                .sum();
        }
    };
    let model = FnModel::new(3, 2, eval);
    for degree in [p, p + 2] {
        let pce = build_pce(&model, &inputs, &opts(degree, 2.0), &mut r).unwrap();
        let pts = random_points(&inputs, 200, &mut r);
        let want = model.evaluate(pts.as_ref()).unwrap();
        let got = pce.evaluate(pts.as_ref());
        for i in 0..200 {
            for k in 0..2 {
                let tol = 1e-9 * want[(i, k)].abs().max(1.0);
                assert!((got[(i, k)] - want[(i, k)]).abs() < tol, "degree {degree}");
            }
        }
        for (k, a) in coefs.iter().enumerate() {
            assert!(
                pce.loo()[k] < 1e-18,
                "LOO of an exact fit: {}",
                pce.loo()[k]
            );
            // Mean and variance against closed-form monomial moments.
            let moment = |beta: &[u32]| -> f64 {
                (0..3).map(|j| raw_moment(inputs[j].law, beta[j])).product()
            };
            let mean: f64 = monomials.iter().zip(a).map(|(b, ak)| ak * moment(b)).sum();
            let mut second = 0.0;
            for (b1, a1) in monomials.iter().zip(a) {
                for (b2, a2) in monomials.iter().zip(a) {
                    let s: Vec<u32> = b1.iter().zip(b2).map(|(x, y)| x + y).collect();
                    second += a1 * a2 * moment(&s);
                }
            }
            let var = second - mean * mean;
            assert!((pce.mean()[k] - mean).abs() < 1e-9 * mean.abs().max(1.0));
            assert!((pce.variance()[k] - var).abs() < 1e-8 * var);
        }
        assert_eq!(pce.stats_source(), StatsSource::Analytic);
    }
}

// ---------------------------------------------------------------- Ishigami

fn ishigami(a: f64, b: f64) -> impl Fn(&[f64], &mut [f64]) {
    move |x: &[f64], y: &mut [f64]| {
        y[0] = x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin();
    }
}

/// Closed-form mean, variance, first and total indices of the Ishigami function (Sobol' &
/// Levitan 1999; Homma & Saltelli 1996).
fn ishigami_reference(a: f64, b: f64) -> (f64, f64, [f64; 3], [f64; 3]) {
    let pi4 = PI.powi(4);
    let v1 = 0.5 * (1.0 + b * pi4 / 5.0).powi(2);
    let v2 = a * a / 8.0;
    let v13 = b * b * PI.powi(8) * (1.0 / 18.0 - 1.0 / 50.0);
    let v = v1 + v2 + v13;
    (
        a / 2.0,
        v,
        [v1 / v, v2 / v, 0.0],
        [(v1 + v13) / v, v2 / v, v13 / v],
    )
}

#[test]
fn ishigami_reference_matches_the_published_numbers() {
    let (mean, var, s, st) = ishigami_reference(7.0, 0.1);
    assert_eq!(mean, 3.5);
    assert!((var - 13.8446).abs() < 5e-5);
    for (x, y) in s.iter().zip([0.3139, 0.4424, 0.0]) {
        assert!((x - y).abs() < 5e-5);
    }
    for (x, y) in st.iter().zip([0.5576, 0.4424, 0.2437]) {
        assert!((x - y).abs() < 5e-5);
    }
}

/// Degree 12 (455 terms) with 3× oversampling (1365 Latin-hypercube samples).
///
/// Tolerances from the fit's own error estimate: with ε the relative squared L² error of the
/// surrogate (estimated by the corrected LOO, required < 1e-5 here; ≈ 5e-7 is typical for this
/// degree), e = f̂ − f has ‖e‖² = εV, so by Cauchy–Schwarz |Δmean| ≤ √(εV),
/// |ΔV|/V ≤ 2√ε + ε, and each partial variance obeys the same bound, so |ΔS| ≤ 2(2√ε + ε).
/// For ε = 1e-5 these are 0.012 (mean), 6.3e-3 (variance) and 0.013 (indices); we use a floor of
/// ε = 1e-6 so the bounds never collapse. A wrong basis, Sobol bookkeeping or law mapping misses by
/// 0.05 or more (e.g. swapping S₁ and S₂ is off by 0.13).
#[test]
fn ishigami_statistics_match_closed_form() {
    let (a, b) = (7.0, 0.1);
    let inputs: Vec<Input> = (1..=3)
        .map(|i| uniform(&format!("x{i}"), -PI, PI))
        .collect();
    let model = FnModel::new(3, 1, ishigami(a, b));
    let pce = build_pce(&model, &inputs, &opts(12, 3.0), &mut rng(2024)).unwrap();
    assert_eq!(pce.n_samples(), 3 * total_degree_count(3, 12));
    let (mean, var, s, st) = ishigami_reference(a, b);
    let eps = pce.corrected_loo()[0];
    assert!(eps < 1e-5, "corrected LOO {eps}");
    assert!(pce.loo()[0] <= eps, "the correction factor exceeds 1");
    let eps = eps.max(1e-6);
    let rel_var_tol = 2.0 * eps.sqrt() + eps;
    assert!(
        (pce.mean()[0] - mean).abs() < (eps * var).sqrt(),
        "mean {}",
        pce.mean()[0]
    );
    assert!(
        (pce.variance()[0] / var - 1.0).abs() < rel_var_tol,
        "var {}",
        pce.variance()[0]
    );
    for j in 0..3 {
        let (f, t) = (pce.sobol_first()[(0, j)], pce.sobol_total()[(0, j)]);
        assert!(
            (f - s[j]).abs() < 2.0 * rel_var_tol,
            "S{j} = {f}, want {}",
            s[j]
        );
        assert!(
            (t - st[j]).abs() < 2.0 * rel_var_tol,
            "ST{j} = {t}, want {}",
            st[j]
        );
    }
}

/// Monte Carlo (20,000 draws) reproduces the Ishigami mean within 4 standard errors, and the
/// surrogate sampled with the same draws gives the same statistics line by line.
#[test]
fn monte_carlo_matches_ishigami_and_the_surrogate() {
    let (a, b) = (7.0, 0.1);
    let inputs: Vec<Input> = (1..=3)
        .map(|i| uniform(&format!("x{i}"), -PI, PI))
        .collect();
    let model = FnModel::new(3, 1, ishigami(a, b));
    let (mean, var, _, _) = ishigami_reference(a, b);
    let n = 20_000;
    let levels = [0.05, 0.5, 0.95];
    let mc = monte_carlo(&model, &inputs, n, &levels, &mut rng(99)).unwrap();
    let se = (var / n as f64).sqrt();
    assert!(
        (mc.mean[0] - mean).abs() < 4.0 * se,
        "MC mean {}",
        mc.mean[0]
    );
    assert!((mc.std[0] - var.sqrt()).abs() < 0.03 * var.sqrt());
    let pce = build_pce(&model, &inputs, &opts(12, 3.0), &mut rng(5)).unwrap();
    let ps = pce.sample_stats(n, &levels, &mut rng(99)).unwrap();
    // Same seed → same draws; the differences are the surrogate error (cLOO ~ 1e-5 of variance).
    let sd = var.sqrt();
    assert!((ps.mean[0] - mc.mean[0]).abs() < 0.01 * sd);
    assert!((ps.std[0] - mc.std[0]).abs() < 0.01 * sd);
    assert!((ps.min[0] - mc.min[0]).abs() < 0.05 * sd);
    assert!((ps.max[0] - mc.max[0]).abs() < 0.05 * sd);
    for l in 0..levels.len() {
        assert!((ps.quantiles[l][0] - mc.quantiles[l][0]).abs() < 0.02 * sd);
    }
}

// ---------------------------------------------------------------- LOO

/// Leave-one-out residuals by refitting N times with an independent solver (nalgebra SVD) equal the
/// hat-matrix shortcut; the correction factor equals N/(N−P)·(1 + tr((ΨᵀΨ/N)⁻¹)/N) computed directly.
#[test]
fn hat_matrix_loo_equals_brute_force_leave_one_out() {
    use nalgebra::DVector;
    let idx = MultiIndexSet::new(2, 3, Truncation::TotalDegree).unwrap();
    let basis = Basis::new(vec![Family::Legendre, Family::Hermite], idx);
    let inputs = vec![
        uniform("u", -1.0, 1.0),
        Input::new("g", Law::Normal { mean: 0.0, sd: 1.0 }).unwrap(),
    ];
    let n = 25;
    let z = standard_design(&inputs, n, DesignKind::LatinHypercube, &mut rng(3));
    let y = Mat::from_fn(n, 2, |i, k| {
        let (a, b) = (z[(i, 0)], z[(i, 1)]);
        if k == 0 {
            (2.0 * a).exp() + b.sin()
        } else {
            (a * b).cos() / (1.0 + b * b)
        }
    });
    let psi = basis.matrix(z.as_ref());
    let fit = least_squares(psi.as_ref(), y.as_ref(), 3).unwrap();
    let p = basis.len();
    let full = DMatrix::from_fn(n, p, |i, t| psi[(i, t)]);
    for k in 0..2 {
        let mut press = 0.0;
        for leave in 0..n {
            let rows: Vec<usize> = (0..n).filter(|&i| i != leave).collect();
            let a = DMatrix::from_fn(n - 1, p, |r, t| psi[(rows[r], t)]);
            let b = DVector::from_fn(n - 1, |r, _| y[(rows[r], k)]);
            let c = a.svd(true, true).solve(&b, 1e-14).unwrap();
            let pred = (full.row(leave) * &c)[(0, 0)];
            press += (y[(leave, k)] - pred).powi(2);
        }
        let mean = (0..n).map(|i| y[(i, k)]).sum::<f64>() / n as f64;
        let var = (0..n).map(|i| (y[(i, k)] - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let brute = press / n as f64 / var;
        assert!(brute > 1e-6, "a test that can fail needs a nonzero LOO");
        assert!(
            (fit.loo[k] - brute).abs() < 1e-9 * brute,
            "{} vs {brute}",
            fit.loo[k]
        );
    }
    let (t, kappa) = correction_and_condition(&psi);
    assert!((fit.correction - t).abs() < 1e-9 * t);
    assert!(
        (fit.condition - kappa).abs() < 1e-8 * kappa,
        "{} vs {kappa}",
        fit.condition
    );
    for k in 0..2 {
        assert!((fit.corrected_loo[k] - t * fit.loo[k]).abs() < 1e-12 * fit.corrected_loo[k]);
    }
}

// ---------------------------------------------------------------- degree selection

#[test]
fn degree_selection_keeps_the_best_corrected_loo_per_output() {
    let inputs = vec![uniform("a", 0.0, 1.0), uniform("b", 0.0, 1.0)];
    // Output 0 is smooth but not polynomial (higher degree helps); output 1 is linear plus a
    // small kink that no degree resolves well.
    let model = FnModel::new(2, 2, |x: &[f64], y: &mut [f64]| {
        y[0] = (3.0 * x[0]).exp() * (2.0 * x[1]).cos();
        y[1] = x[0] + 0.5 * x[1] + 0.05 * (x[0] - 0.5).abs();
    });
    let max = 8;
    let o = PceOptions {
        degree: DegreeChoice::ByCorrectedLoo { max },
        ..PceOptions::default()
    };
    let pce = build_pce(&model, &inputs, &o, &mut rng(11)).unwrap();
    assert!(
        pce.degrees()[0] >= 6,
        "smooth output chose degree {}",
        pce.degrees()[0]
    );
    // Reproduce the selection by fitting every degree on the same design.
    let z = standard_design(
        &inputs,
        pce.n_samples(),
        DesignKind::LatinHypercube,
        &mut rng(11),
    );
    let x = to_physical(&inputs, z.as_ref());
    let y = model.evaluate(x.as_ref()).unwrap();
    for k in 0..2 {
        let mut best = (f64::INFINITY, 0, 0.0);
        for p in 1..=max {
            let idx = MultiIndexSet::new(2, p, Truncation::TotalDegree).unwrap();
            let basis = Basis::new(vec![Family::Legendre, Family::Legendre], idx);
            let psi = basis.matrix(z.as_ref());
            let fit = least_squares(psi.as_ref(), y.as_ref().subcols(k, 1), p).unwrap();
            if fit.corrected_loo[0] < best.0 {
                best = (fit.corrected_loo[0], p, correction_and_condition(&psi).0);
            }
        }
        assert_eq!(pce.degrees()[k], best.1, "output {k}");
        // Each output carries the diagnostics of its own degree's fit.
        let diag = pce.diagnostics()[k];
        assert_eq!(diag.degree, best.1);
        assert!(
            (diag.correction - best.2).abs() < 1e-9 * best.2,
            "output {k}"
        );
        assert!(
            (pce.corrected_loo()[k] - best.0).abs() <= 1e-8 * best.0,
            "output {k}: {} vs {}",
            pce.corrected_loo()[k],
            best.0
        );
    }
}

// ---------------------------------------------------------------- bounds

/// Extremes in the interior, on an edge and in a corner, including a normal input whose box is
/// ±3σ. The surrogate is exact (degree-4 polynomials), so the bounds must equal the closed forms,
/// and they must be wider than the extremes of the fitting sample.
#[test]
fn interval_bounds_find_interior_edge_and_corner_extremes() {
    let inputs = vec![
        uniform("u", -1.0, 1.0),
        Input::interval(
            "k",
            10.0,
            0.3,
            IntervalShape::Normal {
                half_width_in_sigmas: 3.0,
            },
        )
        .unwrap(),
    ];
    // k ∈ [7, 13] is the box; s = (k − 10)/3 ∈ [−1, 1].
    let model = FnModel::new(2, 3, |x: &[f64], y: &mut [f64]| {
        let (u, s) = (x[0], (x[1] - 10.0) / 3.0);
        y[0] = (u - 0.3).powi(2) + (s + 0.2).powi(2); // min 0 inside, max at (−1, 1): 3.13
        y[1] = u.powi(3) - u + 0.5 * s; // extremes on edges u = ±1/√3, s = ±1
        y[2] = -(u * u + s * s) + 0.25 * u.powi(4); // max 0 at the centre, min −1.75 at corners
    });
    let pce = build_pce(&model, &inputs, &opts(4, 3.0), &mut rng(8)).unwrap();
    let b = pce.interval_bounds();
    assert_eq!(b.kind, BoundKind::Interval);
    let e1 = 2.0 / (3.0 * 3f64.sqrt()) + 0.5;
    let want = [(0.0, 3.13), (-e1, e1), (-1.75, 0.0)];
    for (k, (lo, hi)) in want.into_iter().enumerate() {
        assert!(
            (b.lower[k] - lo).abs() < 1e-8,
            "output {k}: lower {} vs {lo}",
            b.lower[k]
        );
        assert!(
            (b.upper[k] - hi).abs() < 1e-8,
            "output {k}: upper {} vs {hi}",
            b.upper[k]
        );
    }
    // A 2000-point sample of the box does not reach them as closely.
    let mut r = rng(1);
    let pts = random_points(&inputs, 2000, &mut r);
    let y = pce.evaluate(pts.as_ref());
    let smin = (0..2000).map(|i| y[(i, 1)]).fold(f64::INFINITY, f64::min);
    assert!(b.lower[1] < smin - 1e-6);
}

/// 1-DOF oscillator near resonance, |X| = F/√((k − mω²)² + (cω)²) with k uniform ±10 % around
/// mω²: 1/|X|² is a quadratic in k, so the reciprocal-square fit of degree 2 is exact and its interval
/// bounds are the closed forms (upper at k = mω² inside the box, lower at the interval ends).
#[test]
fn reciprocal_square_fit_is_exact_for_a_resonant_oscillator() {
    let (m, w, c, f) = (2.0, 30.0, 6.0, 1.0);
    let k0 = m * w * w;
    let inputs = vec![Input::interval("k", k0, 0.1, IntervalShape::Uniform).unwrap()];
    let amp = move |k: f64| f / ((k - m * w * w).powi(2) + (c * w).powi(2)).sqrt();
    let model = FnModel::new(1, 1, move |x: &[f64], y: &mut [f64]| y[0] = amp(x[0]));
    let o = PceOptions {
        degree: DegreeChoice::Fixed(2),
        transform: OutputTransform::ReciprocalSquare,
        stats_samples: 20_000,
        ..PceOptions::default()
    };
    let pce = build_pce(&model, &inputs, &o, &mut rng(4)).unwrap();
    let b = pce.interval_bounds();
    let (lo, hi) = (amp(0.9 * k0), amp(k0));
    assert!(
        (b.lower[0] - lo).abs() < 1e-9 * lo,
        "{} vs {lo}",
        b.lower[0]
    );
    assert!(
        (b.upper[0] - hi).abs() < 1e-9 * hi,
        "{} vs {hi}",
        b.upper[0]
    );
    // Mean by 200-point Gauss–Legendre quadrature of the true amplitude; sampling error of the
    // surrogate mean with 20,000 draws is std/√n ≈ 0.7 % of std.
    let (zq, wq) = Family::Legendre.gauss(200);
    let mean: f64 = zq
        .iter()
        .zip(&wq)
        .map(|(z, w)| w * amp(k0 * (1.0 + 0.1 * z)))
        .sum();
    let var: f64 = zq
        .iter()
        .zip(&wq)
        .map(|(z, w)| w * (amp(k0 * (1.0 + 0.1 * z)) - mean).powi(2))
        .sum();
    assert!(matches!(
        pce.stats_source(),
        StatsSource::SurrogateSampling { samples: 20_000 }
    ));
    assert!((pce.mean()[0] - mean).abs() < 4.0 * (var / 20_000.0).sqrt());
    assert!((pce.variance()[0] - var).abs() < 0.05 * var);
    let s1 = pce.sobol_first()[(0, 0)];
    assert!((s1 - 1.0).abs() < 0.05, "S1 = {s1}");
}

/// Sobol indices of a reciprocal-square surrogate (pick-freeze sampling) against tensor quadrature
/// of the true function. Pick-freeze with n = 20,000 has standard errors ≈ 0.01 on these indices;
/// the tolerance 0.04 is about 4 of them.
#[test]
fn reciprocal_square_sobol_indices_match_quadrature() {
    let inputs = vec![uniform("a", -1.0, 1.0), uniform("b", -1.0, 1.0)];
    let g = |a: f64, b: f64| 1.2 + 0.8 * a + 0.3 * b * b + 0.2 * a * b;
    let model = FnModel::new(2, 1, move |x: &[f64], y: &mut [f64]| {
        y[0] = 1.0 / g(x[0], x[1]).sqrt()
    });
    let o = PceOptions {
        degree: DegreeChoice::Fixed(2),
        transform: OutputTransform::ReciprocalSquare,
        ..PceOptions::default()
    };
    let pce = build_pce(&model, &inputs, &o, &mut rng(21)).unwrap();
    let (z, w) = Family::Legendre.gauss(40);
    let f = |i: usize, j: usize| 1.0 / g(z[i], z[j]).sqrt();
    let n = z.len();
    let mean: f64 = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| w[i] * w[j] * f(i, j))
        .sum();
    let var: f64 = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| w[i] * w[j] * (f(i, j) - mean).powi(2))
        .sum();
    // V_a = Var(E[y|a]); V_Ta = E_b[Var(y|b)] = V − Var(E[y|b]).
    let cond = |axis: usize| -> f64 {
        (0..n)
            .map(|i| {
                let e: f64 = (0..n)
                    .map(|j| w[j] * if axis == 0 { f(i, j) } else { f(j, i) })
                    .sum();
                w[i] * (e - mean).powi(2)
            })
            .sum()
    };
    let (va, vb) = (cond(0), cond(1));
    assert!((pce.sobol_first()[(0, 0)] - va / var).abs() < 0.04);
    assert!((pce.sobol_first()[(0, 1)] - vb / var).abs() < 0.04);
    assert!((pce.sobol_total()[(0, 0)] - (var - vb) / var).abs() < 0.04);
    assert!((pce.sobol_total()[(0, 1)] - (var - va) / var).abs() < 0.04);
}

#[test]
fn quantile_bounds_of_a_linear_output_are_the_law_quantiles() {
    let inputs = vec![
        uniform("x", 2.0, 4.0),
        Input::new("n", Law::Normal { mean: 0.0, sd: 1.0 }).unwrap(),
    ];
    let model = FnModel::new(2, 2, |x: &[f64], y: &mut [f64]| {
        y[0] = x[0];
        y[1] = x[1];
    });
    let pce = build_pce(&model, &inputs, &opts(2, 3.0), &mut rng(6)).unwrap();
    let n = 40_000;
    let b = pce.quantile_bounds(0.05, 0.95, n, &mut rng(7)).unwrap();
    assert_eq!(b.kind, BoundKind::Quantile { lo: 0.05, hi: 0.95 });
    // LHS stratifies each marginal exactly: the empirical quantile is within one stratum.
    assert!((b.lower[0] - 2.1).abs() < 2.0 / n as f64 * 2.0 + 1e-9);
    assert!((b.upper[0] - 3.9).abs() < 2.0 / n as f64 * 2.0 + 1e-9);
    assert!((b.lower[1] + 1.644_853_626_951_472).abs() < 1e-3);
    assert!((b.upper[1] - 1.644_853_626_951_472).abs() < 1e-3);
    // Interval bounds of the normal input are its ±3σ box.
    let ib = pce.interval_bounds();
    assert!((ib.lower[1] + 3.0).abs() < 1e-9 && (ib.upper[1] - 3.0).abs() < 1e-9);
    assert!(matches!(
        pce.quantile_bounds(0.9, 0.1, 10, &mut rng(1)),
        Err(UqError::QuantileOrder { .. })
    ));
}

// ---------------------------------------------------------------- errors

#[test]
fn bad_input_gets_an_error_naming_it() {
    let model = FnModel::new(1, 1, |x: &[f64], y: &mut [f64]| y[0] = x[0]);
    let inputs = vec![uniform("x", 0.0, 1.0)];

    // More terms than samples.
    let e = build_pce(&model, &inputs, &opts(6, 0.5), &mut rng(1)).unwrap_err();
    assert!(
        matches!(
            e,
            UqError::TooFewSamples {
                samples: 4,
                terms: 7
            }
        ),
        "{e}"
    );

    // ξ out of (0, 1) for a positive parameter: the message names the parameter and the value.
    for xi in [0.0, -0.1, 1.0, 1.5] {
        let e = Input::interval("bearing_stiffness", 1e8, xi, IntervalShape::Uniform).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, UqError::DeviationOutOfRange { .. }));
        assert!(
            msg.contains("bearing_stiffness") && msg.contains(&format!("{xi}")),
            "{msg}"
        );
    }
    let e = Input::interval("k", -2.0, 0.1, IntervalShape::Uniform).unwrap_err();
    assert!(matches!(e, UqError::NonPositiveNominal { value, .. } if value == -2.0));

    // No parameters.
    let none = FnModel::new(0, 1, |_: &[f64], y: &mut [f64]| y[0] = 1.0);
    let e = build_pce(&none, &[], &PceOptions::default(), &mut rng(1)).unwrap_err();
    assert!(matches!(e, UqError::NoParameters));
    assert!(matches!(
        monte_carlo(&none, &[], 10, &[], &mut rng(1)),
        Err(UqError::NoParameters)
    ));

    // Non-finite outputs: reported with the sample that produced them.
    let nan_model = FnModel::new(1, 2, |x: &[f64], y: &mut [f64]| {
        y[0] = x[0];
        y[1] = if x[0] > 0.9 { f64::NAN } else { 1.0 };
    });
    let e = build_pce(&nan_model, &inputs, &opts(3, 3.0), &mut rng(1)).unwrap_err();
    match e {
        UqError::NonFiniteOutput {
            output,
            ref inputs,
            value,
            ..
        } => {
            assert_eq!(output, 1);
            assert!(value.is_nan() && inputs[0] > 0.9);
            assert!(e.to_string().contains(&format!("{}", inputs[0])));
        }
        other => panic!("expected NonFiniteOutput, got {other}"),
    }

    // A model's own failure keeps its message.
    struct Failing;
    impl Model for Failing {
        fn n_inputs(&self) -> usize {
            1
        }
        fn n_outputs(&self) -> usize {
            1
        }
        fn evaluate(&self, _: faer::MatRef<'_, f64>) -> Result<Mat<f64>, ModelError> {
            Err(ModelError::new("singular dynamic stiffness"))
        }
    }
    let e = build_pce(&Failing, &inputs, &PceOptions::default(), &mut rng(1)).unwrap_err();
    assert!(e.to_string().contains("singular dynamic stiffness"));

    // Inputs and model disagree.
    let two = vec![uniform("a", 0.0, 1.0), uniform("b", 0.0, 1.0)];
    assert!(matches!(
        build_pce(&model, &two, &PceOptions::default(), &mut rng(1)),
        Err(UqError::InputCountMismatch { model: 1, given: 2 })
    ));

    // Reciprocal square needs positive outputs.
    let o = PceOptions {
        transform: OutputTransform::ReciprocalSquare,
        ..opts(2, 3.0)
    };
    let signed = vec![uniform("x", -1.0, 1.0)];
    assert!(matches!(
        build_pce(&model, &signed, &o, &mut rng(1)),
        Err(UqError::NonPositiveForTransform { .. })
    ));
    assert!(matches!(
        Input::new("s", Law::Normal { mean: 1.0, sd: 0.0 }),
        Err(UqError::InvalidNormal { .. })
    ));
}

/// docs/design.md §Uncertainty's known trouble, reproduced: a 1-DOF oscillator at resonance (ζ =
/// 0.02, k ±10 %). The identity fit of degree 6 with 2N samples misses the lower interval bound by
/// more than 20 % (the amplitude is a narrow rational peak), while the reciprocal-square fit is
/// exact.
#[test]
fn near_resonance_identity_fit_misses_the_lower_bound_reciprocal_square_does_not() {
    let c = 0.04;
    let amp = move |k: f64| 1.0 / ((k - 1.0f64).powi(2) + c * c).sqrt();
    let inputs = vec![Input::interval("k", 1.0, 0.1, IntervalShape::Uniform).unwrap()];
    let model = FnModel::new(1, 1, move |x: &[f64], y: &mut [f64]| y[0] = amp(x[0]));
    let bounds = |transform| {
        let o = PceOptions {
            transform,
            ..opts(6, 2.0)
        };
        build_pce(&model, &inputs, &o, &mut rng(1))
            .unwrap()
            .interval_bounds()
    };
    let (lo, hi) = (amp(0.9), amp(1.0));
    let id = bounds(OutputTransform::Identity);
    assert!(
        (id.lower[0] - lo).abs() > 0.2 * lo,
        "identity lower {}",
        id.lower[0]
    );
    let rs = bounds(OutputTransform::ReciprocalSquare);
    assert!((rs.lower[0] - lo).abs() < 1e-9 * lo && (rs.upper[0] - hi).abs() < 1e-9 * hi);
}
