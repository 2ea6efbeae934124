//! Output domains (negative bounds of a non-negative output) and the conditioning of designs.

use super::*;
use gearbox_monitor::uq::fit::RCOND_MIN;
use gearbox_monitor::uq::{
    BoundWarning, FitWarning, OutputDomain, CONDITION_WARN, CORRECTION_WARN,
};

/// A sharp resonance (ζ = 0.005, k ±10 %) fitted in amplitude with degree 6 on 3N samples: the
/// polynomial's lower interval bound is negative although the amplitude is ≥ amp(0.9) > 0 (closed
/// form). Declared non-negative, the output gets a warning with the unclamped value; a smooth output
/// next to it, a `Real` declaration and the reciprocal-square fit get none. A negative sample of a
/// non-negative output is refused.
#[test]
fn a_negative_lower_bound_of_a_non_negative_output_is_reported_not_clamped() {
    let c = 0.01;
    let amp = move |k: f64| 1.0 / ((k - 1.0f64).powi(2) + c * c).sqrt();
    let inputs = vec![Input::interval("k", 1.0, 0.1, IntervalShape::Uniform).unwrap()];
    let model = FnModel::new(1, 2, move |x: &[f64], y: &mut [f64]| {
        y[0] = amp(x[0]);
        y[1] = 1.0 + x[0] * x[0];
    });
    let fit = |domain, transform| {
        let o = PceOptions {
            domain,
            transform,
            ..opts(6, 3.0)
        };
        build_pce(&model, &inputs, &o, &mut rng(1)).unwrap()
    };
    let pce = fit(OutputDomain::NonNegative, OutputTransform::Identity);
    let b = pce.interval_bounds();
    assert!(
        b.lower[0] < 0.0 && amp(0.9).min(amp(1.1)) > 0.0,
        "lower {}",
        b.lower[0]
    );
    assert!(b.lower[1] > 0.0);
    let w = pce.bound_warnings(&b);
    let want = BoundWarning::NegativeLowerBound {
        output: 0,
        kind: BoundKind::Interval,
        lower: b.lower[0],
    };
    assert_eq!(w, [want]);
    assert!(
        w[0].to_string().contains(&format!("{:e}", b.lower[0])),
        "{}",
        w[0]
    );
    let real = fit(OutputDomain::Real, OutputTransform::Identity);
    assert_eq!(
        real.interval_bounds(),
        b,
        "the declaration must not change the bounds"
    );
    assert!(real.bound_warnings(&b).is_empty());
    let q = pce.quantile_bounds(0.0, 1.0, 20_000, &mut rng(2)).unwrap();
    let flagged: Vec<usize> = pce
        .bound_warnings(&q)
        .iter()
        .map(|w| match w {
            BoundWarning::NegativeLowerBound { output, kind, .. } => {
                assert_eq!(*kind, q.kind);
                *output
            }
        })
        .collect();
    assert_eq!(
        flagged,
        (0..2).filter(|&k| q.lower[k] < 0.0).collect::<Vec<_>>()
    );
    let rs = fit(OutputDomain::NonNegative, OutputTransform::ReciprocalSquare);
    let rb = rs.interval_bounds();
    assert!(rb.lower[0] > 0.0 && rs.bound_warnings(&rb).is_empty());

    let signed = FnModel::new(1, 1, |x: &[f64], y: &mut [f64]| y[0] = x[0] - 1.0);
    let o = PceOptions {
        domain: OutputDomain::NonNegative,
        ..opts(2, 3.0)
    };
    let e = build_pce(&signed, &inputs, &o, &mut rng(1)).unwrap_err();
    assert!(
        matches!(e, UqError::NegativeOutput { output: 0, value, ref inputs, .. }
        if value < 0.0 && (value - (inputs[0] - 1.0)).abs() < 1e-15),
        "{e}"
    );
}

/// The corrected-LOO factor T and κ(ΨᵀΨ/N), checked against their direct computation, and the
/// warnings they raise. Degree 6 in 3 inputs (84 terms), Latin hypercube designs: over 300 seeds,
/// T = 6.3…26 at N = 2P = 168 and 2.6…4.8 at N = 3P = 252 (Legendre); seed 56 gives T ≈ 26 at 2P.
/// The rank check on diag(R) sees nothing wrong (rcond ≈ 0.3). With normal inputs (Hermite), the
/// 3P design of seed 1 is ill-conditioned (κ ≫ 1e4).
#[test]
fn badly_conditioned_designs_are_flagged_well_spread_ones_are_not() {
    let uniform3: Vec<Input> = (0..3)
        .map(|j| uniform(&format!("s{j}"), 0.9, 1.1))
        .collect();
    let normal3: Vec<Input> = (0..3)
        .map(|j| {
            Input::new(
                format!("g{j}"),
                Law::Normal {
                    mean: 1.0,
                    sd: 0.05,
                },
            )
            .unwrap()
        })
        .collect();
    let model = FnModel::new(3, 2, |x: &[f64], y: &mut [f64]| {
        y[0] = 1.0 / (x[0] * x[1] + 0.3 * x[2]);
        y[1] = (x[0] - x[2]).exp();
    });
    let check = |inputs: &[Input], over: f64, seed: u64| {
        let pce = build_pce(&model, inputs, &opts(6, over), &mut rng(seed)).unwrap();
        let z = standard_design(
            inputs,
            pce.n_samples(),
            DesignKind::LatinHypercube,
            &mut rng(seed),
        );
        let (t, kappa) = correction_and_condition(&pce.basis().matrix(z.as_ref()));
        for d in pce.diagnostics() {
            assert_eq!((d.degree, d.terms, d.samples), (6, 84, pce.n_samples()));
            assert!(
                (d.correction - t).abs() < 1e-9 * t,
                "T {} vs {t}",
                d.correction
            );
            assert!(
                (d.condition - kappa).abs() < 1e-6 * kappa,
                "κ {} vs {kappa}",
                d.condition
            );
            assert!(d.rcond > RCOND_MIN);
        }
        let w = pce.warnings();
        let has_t = w.iter().any(|w| {
            matches!(w, FitWarning::LooCorrection { correction, outputs, .. }
            if *correction == pce.diagnostics()[0].correction && outputs == &[0, 1])
        });
        let has_k = w.iter().any(|w| {
            matches!(w, FitWarning::IllConditioned { condition, outputs, .. }
            if *condition == pce.diagnostics()[0].condition && outputs == &[0, 1])
        });
        assert_eq!(
            has_t,
            t > CORRECTION_WARN,
            "seed {seed}, {over}N: T = {t}, {w:?}"
        );
        assert_eq!(
            has_k,
            kappa > CONDITION_WARN,
            "seed {seed}, {over}N: κ = {kappa}, {w:?}"
        );
        assert_eq!(w.len(), has_t as usize + has_k as usize);
        (t, kappa, w)
    };
    let (t, _, w) = check(&uniform3, 2.0, 56);
    assert!(t > CORRECTION_WARN, "seed 56 at 2N: T = {t}");
    assert!(
        w[0].to_string().contains(&format!("T = {t:.3}")),
        "{}",
        w[0]
    );
    for seed in [56, 0, 1, 2, 3, 4] {
        let (t, kappa, w) = check(&uniform3, 3.0, seed);
        assert!(
            w.is_empty() && t < 5.0 && kappa < CONDITION_WARN,
            "seed {seed}: {w:?}"
        );
    }
    let (_, kappa, _) = check(&normal3, 3.0, 1);
    assert!(kappa > CONDITION_WARN, "Hermite at 3N: κ = {kappa}");
}
