//! Expansions from a given design (`fit_pce`) and from low-level fits (`Pce::from_fit`).

use super::*;
use gearbox_monitor::uq::fit::{select_by_corrected_loo, Candidate};
use gearbox_monitor::uq::{fit_pce, OutputDomain, Pce};

/// `fit_pce` on the design `build_pce` draws (physical points, model outputs there) is the same
/// expansion, for a fixed degree and for degree selection; on a design `build_pce` never draws (a
/// tensor Gauss grid) a degree-4 polynomial is recovered exactly, with mean and variance equal to
/// the Gauss quadrature of the model itself.
#[test]
fn a_given_design_fits_like_a_drawn_one() {
    let inputs = vec![
        uniform("a", 1.0, 3.0),
        Input::new("b", Law::Normal { mean: 2.0, sd: 0.5 }).unwrap(),
    ];
    let model = FnModel::new(2, 2, |x: &[f64], y: &mut [f64]| {
        y[0] = (0.7 * x[0]).exp() * (x[1] - 2.0).cos();
        y[1] = x[0] * x[0] * x[1] - 0.5 * x[1].powi(4) + 3.0;
    });
    for degree in [
        DegreeChoice::Fixed(5),
        DegreeChoice::ByCorrectedLoo { max: 6 },
    ] {
        let o = PceOptions {
            degree,
            oversampling: 2.5,
            ..PceOptions::default()
        };
        let built = build_pce(&model, &inputs, &o, &mut rng(9)).unwrap();
        let z = standard_design(&inputs, built.n_samples(), o.design, &mut rng(9));
        let x = to_physical(&inputs, z.as_ref());
        let y = model.evaluate(x.as_ref()).unwrap();
        let given = fit_pce(&inputs, x.as_ref(), y.as_ref(), &o, &mut rng(0)).unwrap();
        assert_eq!(given.n_samples(), built.n_samples());
        assert_eq!(given.degrees(), built.degrees(), "{degree:?}");
        // The given points go through to_standard(to_physical(z)): equal up to rounding.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-10 * b.abs().max(1e-6);
        for (g, b) in given.diagnostics().iter().zip(built.diagnostics()) {
            assert_eq!(
                (g.degree, g.terms, g.samples),
                (b.degree, b.terms, b.samples)
            );
            assert!(close(g.correction, b.correction) && close(g.condition, b.condition));
        }
        let (cg, cb) = (given.coefficients(), built.coefficients());
        for k in 0..2 {
            assert!(close(given.loo()[k], built.loo()[k]), "{degree:?}");
            let scale = (0..cb.nrows())
                .map(|t| cb[(t, k)].abs())
                .fold(0.0, f64::max);
            for t in 0..cb.nrows() {
                let d = (cg[(t, k)] - cb[(t, k)]).abs();
                assert!(d <= 1e-10 * scale, "{degree:?} term {t}: {d:e} of {scale}");
            }
        }
    }

    // A 6 × 6 Gauss–Legendre × Gauss–Hermite grid (36 points, 15 terms) in physical units.
    let poly = |x: &[f64], y: &mut [f64]| {
        y[0] = x[0].powi(3) * x[1] - 2.0 * x[0] * x[1].powi(2) + x[1].powi(4) / 7.0 + 1.0;
    };
    let model = FnModel::new(2, 1, poly);
    let grid = |q: usize| {
        let (za, wa) = Family::Legendre.gauss(q);
        let (zb, wb) = Family::Hermite.gauss(q);
        let x = Mat::from_fn(q * q, 2, |i, j| match j {
            0 => inputs[0].to_physical(za[i / q]),
            _ => inputs[1].to_physical(zb[i % q]),
        });
        let w: Vec<f64> = (0..q * q).map(|i| wa[i / q] * wb[i % q]).collect();
        (x, w)
    };
    let (x, _) = grid(6);
    let y = model.evaluate(x.as_ref()).unwrap();
    let pce = fit_pce(&inputs, x.as_ref(), y.as_ref(), &opts(4, 0.0), &mut rng(0)).unwrap();
    let pts = random_points(&inputs, 100, &mut rng(3));
    let (want, got) = (
        model.evaluate(pts.as_ref()).unwrap(),
        pce.evaluate(pts.as_ref()),
    );
    for i in 0..100 {
        assert!((got[(i, 0)] - want[(i, 0)]).abs() < 1e-9 * want[(i, 0)].abs().max(1.0));
    }
    // 8-point rules integrate y² (degree 8 per variable) exactly.
    let (xq, wq) = grid(8);
    let yq = model.evaluate(xq.as_ref()).unwrap();
    let mean: f64 = (0..wq.len()).map(|i| wq[i] * yq[(i, 0)]).sum();
    let var: f64 = (0..wq.len())
        .map(|i| wq[i] * (yq[(i, 0)] - mean).powi(2))
        .sum();
    assert!((pce.mean()[0] - mean).abs() < 1e-9 * mean.abs());
    assert!((pce.variance()[0] - var).abs() < 1e-9 * var);
}

#[test]
fn a_bad_given_design_is_refused_naming_the_field_and_value() {
    let inputs = vec![
        uniform("mesh_scale", 0.9, 1.1),
        Input::new("load", Law::Normal { mean: 1.0, sd: 0.1 }).unwrap(),
    ];
    let o = opts(4, 0.0); // 15 terms
    let f = |x: &[f64], y: &mut [f64]| {
        y[0] = x[0] * x[1];
        y[1] = x[0] - x[1];
    };
    let model = FnModel::new(2, 2, f);
    let design = |n: usize| {
        let z = standard_design(&inputs, n, DesignKind::LatinHypercube, &mut rng(n as u64));
        let x = to_physical(&inputs, z.as_ref());
        let y = model.evaluate(x.as_ref()).unwrap();
        (x, y)
    };
    let fit =
        |x: &Mat<f64>, y: &Mat<f64>| fit_pce(&inputs, x.as_ref(), y.as_ref(), &o, &mut rng(0));
    for n in [10, 15] {
        let (x, y) = design(n);
        let e = fit(&x, &y).unwrap_err();
        assert!(
            matches!(e, UqError::TooFewSamples { samples, terms: 15 } if samples == n),
            "{e}"
        );
    }
    let (mut x, mut y) = design(40);
    // Points on the ends of the support (and the image of z = ±1) and a normal input at 10σ are in.
    x[(0, 0)] = 0.9;
    x[(1, 0)] = inputs[0].to_physical(1.0);
    x[(2, 1)] = 2.0;
    let y_ok = model.evaluate(x.as_ref()).unwrap();
    assert!(fit(&x, &y_ok).is_ok());
    for (bad, value) in [(f64::NAN, "NaN"), (f64::INFINITY, "inf")] {
        y[(7, 1)] = bad;
        let e = fit(&x, &y).unwrap_err();
        let msg = e.to_string();
        assert!(
            matches!(e, UqError::NonFiniteOutput { sample: 7, output: 1, ref inputs, .. }
                if inputs[0] == x[(7, 0)] && inputs[1] == x[(7, 1)]),
            "{msg}"
        );
        assert!(
            msg.contains(value) && msg.contains(&format!("{}", x[(7, 0)])),
            "{msg}"
        );
    }
    for value in [1.2, 0.9 - 1e-9] {
        x[(3, 0)] = value;
        let e = fit(&x, &y_ok).unwrap_err();
        let msg = e.to_string();
        assert!(
            matches!(e, UqError::PointOutsideSupport { sample: 3, value: v, .. } if v == value),
            "{msg}"
        );
        assert!(
            msg.contains("mesh_scale") && msg.contains(&format!("{value}")),
            "{msg}"
        );
    }
    x[(3, 0)] = 1.0;
    x[(5, 1)] = f64::NAN;
    let e = fit(&x, &y_ok).unwrap_err();
    assert!(
        matches!(e, UqError::NonFinitePoint { ref name, sample: 5, .. } if name == "load"),
        "{e}"
    );
    let e = fit(&x, &Mat::zeros(39, 2)).unwrap_err();
    assert!(
        matches!(
            e,
            UqError::DesignRows {
                points: 40,
                outputs: 39
            }
        ),
        "{e}"
    );
    let e = fit_pce(&inputs[..1], x.as_ref(), y.as_ref(), &o, &mut rng(0)).unwrap_err();
    assert!(
        matches!(
            e,
            UqError::PointDimension {
                expected: 1,
                got: 2
            }
        ),
        "{e}"
    );
}

/// A fit made with the low-level functions becomes a `Pce` with its statistics: `least_squares` on
/// the design `build_pce` draws gives the same statistics as `build_pce`; `select_by_corrected_loo`
/// on an Ishigami design gives the closed-form Sobol indices (tolerances as in
/// `ishigami_statistics_match_closed_form`).
#[test]
fn a_low_level_fit_becomes_a_pce_with_its_statistics() {
    let inputs = vec![uniform("a", 0.0, 2.0), uniform("b", -1.0, 1.0)];
    let model = FnModel::new(2, 2, |x: &[f64], y: &mut [f64]| {
        y[0] = (x[0] * x[1]).sin() + x[0];
        y[1] = 1.0 / (1.5 + x[0] + x[1]);
    });
    let built = build_pce(&model, &inputs, &opts(5, 3.0), &mut rng(13)).unwrap();
    let z = standard_design(
        &inputs,
        built.n_samples(),
        DesignKind::LatinHypercube,
        &mut rng(13),
    );
    let y = model
        .evaluate(to_physical(&inputs, z.as_ref()).as_ref())
        .unwrap();
    let basis = built.basis().clone();
    let fit = least_squares(basis.matrix(z.as_ref()).as_ref(), y.as_ref(), 5).unwrap();
    let pce = Pce::from_fit(&inputs, basis.clone(), fit.clone(), OutputDomain::Real).unwrap();
    assert_eq!(pce.stats_source(), StatsSource::Analytic);
    assert_eq!(
        (pce.n_samples(), pce.degrees()),
        (built.n_samples(), &[5, 5][..])
    );
    assert_eq!(pce.diagnostics(), &[fit.diagnostics(); 2]);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-3);
    for k in 0..2 {
        assert!(
            close(pce.mean()[k], built.mean()[k]) && close(pce.variance()[k], built.variance()[k])
        );
        assert!(
            close(pce.loo()[k], built.loo()[k])
                && close(pce.corrected_loo()[k], fit.corrected_loo[k])
        );
        for j in 0..2 {
            assert!(close(
                pce.sobol_first()[(k, j)],
                built.sobol_first()[(k, j)]
            ));
            assert!(close(
                pce.sobol_total()[(k, j)],
                built.sobol_total()[(k, j)]
            ));
        }
    }
    assert_eq!(pce.interval_bounds(), built.interval_bounds());

    // Ishigami, degree chosen among 9..=11 by corrected LOO on a 3N design of degree 11.
    let (a, b) = (7.0, 0.1);
    let inputs: Vec<Input> = (1..=3)
        .map(|i| uniform(&format!("x{i}"), -PI, PI))
        .collect();
    let full = MultiIndexSet::new(3, 11, Truncation::TotalDegree).unwrap();
    let basis = Basis::new(vec![Family::Legendre; 3], full);
    let n = 3 * basis.len();
    let z = standard_design(&inputs, n, DesignKind::LatinHypercube, &mut rng(31));
    let y = FnModel::new(3, 1, ishigami(a, b)).evaluate(to_physical(&inputs, z.as_ref()).as_ref());
    let candidates: Vec<Candidate> = (9..=11)
        .map(|p| {
            let sub = MultiIndexSet::new(3, p, Truncation::TotalDegree).unwrap();
            let columns = sub
                .iter()
                .map(|a| basis.indices().position(a).unwrap())
                .collect();
            Candidate { degree: p, columns }
        })
        .collect();
    let psi = basis.matrix(z.as_ref());
    let sel = select_by_corrected_loo(psi.as_ref(), y.unwrap().as_ref(), &candidates).unwrap();
    let pce = Pce::from_fit(&inputs, basis.clone(), sel.clone(), OutputDomain::Real).unwrap();
    assert_eq!(
        (pce.degrees(), pce.corrected_loo()),
        (&sel.degrees[..], &sel.corrected_loo[..])
    );
    let (mean, var, s, st) = ishigami_reference(a, b);
    let eps = pce.corrected_loo()[0];
    assert!(eps < 1e-4, "corrected LOO {eps}");
    let tol = 2.0 * eps.max(1e-6).sqrt() + eps;
    assert!((pce.mean()[0] - mean).abs() < (eps.max(1e-6) * var).sqrt());
    assert!((pce.variance()[0] / var - 1.0).abs() < tol);
    for j in 0..3 {
        assert!((pce.sobol_first()[(0, j)] - s[j]).abs() < 2.0 * tol, "S{j}");
        assert!(
            (pce.sobol_total()[(0, j)] - st[j]).abs() < 2.0 * tol,
            "ST{j}"
        );
    }

    // A basis that does not belong to the inputs or to the fit is refused.
    let hermite = Basis::new(
        vec![Family::Legendre, Family::Hermite, Family::Legendre],
        basis.indices().clone(),
    );
    let e = Pce::from_fit(&inputs, hermite, sel.clone(), OutputDomain::Real).unwrap_err();
    assert!(
        matches!(e, UqError::FamilyMismatch { ref name, dim: 1, .. } if name == "x2"),
        "{e}"
    );
    let small = Basis::new(
        vec![Family::Legendre; 3],
        MultiIndexSet::new(3, 9, Truncation::TotalDegree).unwrap(),
    );
    let e = Pce::from_fit(&inputs, small, sel.clone(), OutputDomain::Real).unwrap_err();
    assert!(
        matches!(
            e,
            UqError::FitShape {
                expected: 220,
                got: 364,
                ..
            }
        ),
        "{e}"
    );
    let e = Pce::from_fit(&inputs[..2], basis, sel, OutputDomain::Real).unwrap_err();
    assert!(
        matches!(
            e,
            UqError::BasisDimension {
                basis: 3,
                inputs: 2
            }
        ),
        "{e}"
    );
}
