//! Building an expansion (paper §3, docs/design.md §Uncertainty), from a model or from a design.
//!
//! - [`build_pce`]: draw a design in standard space (Latin hypercube by default), map it to physical
//!   space, evaluate the model once for all samples.
//! - [`fit_pce`]: take the design the caller has, in *physical* space (the space of
//!   [`super::Model::evaluate`] and [`Pce::evaluate`]: fitting at points x and evaluating the
//!   expansion at the same x reproduces the fitted values up to the residual), with the outputs
//!   observed there, e.g. experiments or samples drawn by another tool.
//!
//! Both then fit every output at once by QR least squares on the same basis, with the same degree
//! selection, transforms and diagnostics.

use faer::{Mat, MatRef};
use rand::Rng;

use super::basis::Basis;
use super::design::standard_design;
use super::error::UqError;
use super::fit::{least_squares, select_by_corrected_loo, Candidate, SelectedFit};
use super::law::{to_physical, to_standard, Input, Law};
use super::model::{check_finite_outputs, check_model, evaluate_checked, Model};
use super::multi_index::MultiIndexSet;
use super::pce::{DegreeChoice, OutputDomain, OutputTransform, Pce, PceOptions};

/// Build an expansion of `model` over `inputs` with the options `opts`; `rng` draws the design
/// (and, for `ReciprocalSquare`, the statistics samples).
pub fn build_pce(
    model: &dyn Model,
    inputs: &[Input],
    opts: &PceOptions,
    rng: &mut (impl Rng + ?Sized),
) -> Result<Pce, UqError> {
    check_model(model, inputs.len())?;
    if !(opts.oversampling.is_finite() && opts.oversampling > 0.0) {
        return Err(UqError::InvalidOversampling(opts.oversampling));
    }
    let basis = basis_of(inputs, opts)?;
    let terms = basis.len();
    let n = (opts.oversampling * terms as f64).ceil() as usize;
    if n <= terms {
        return Err(UqError::TooFewSamples { samples: n, terms });
    }
    let z = standard_design(inputs, n, opts.design, rng);
    let x = to_physical(inputs, z.as_ref());
    let y = evaluate_checked(model, x.as_ref(), 0)?;
    fit_design(inputs, basis, z.as_ref(), x.as_ref(), y, opts, rng)
}

/// Fit an expansion over `inputs` to the `outputs` (n × m) observed at the design `points`
/// (n × d, physical space, one column per input in the order of `inputs`).
///
/// `opts.degree`, `truncation`, `transform`, `domain` and `stats_samples` apply as in
/// [`build_pce`]; `oversampling` and `design` are not used (the design is given). `rng` only draws
/// the statistics samples of `ReciprocalSquare`. Refused, with the field and the value: a design
/// with no more points than terms (of the largest degree under degree selection), a point that is
/// not finite or lies outside the support [lo, hi] of a uniform input (up to rounding), an output
/// that is NaN or infinite, and the checks of the transform and the domain.
pub fn fit_pce(
    inputs: &[Input],
    points: MatRef<'_, f64>,
    outputs: MatRef<'_, f64>,
    opts: &PceOptions,
    rng: &mut (impl Rng + ?Sized),
) -> Result<Pce, UqError> {
    if inputs.is_empty() {
        return Err(UqError::NoParameters);
    }
    let (n, d) = points.shape();
    if d != inputs.len() {
        return Err(UqError::PointDimension {
            expected: inputs.len(),
            got: d,
        });
    }
    if outputs.nrows() != n {
        return Err(UqError::DesignRows {
            points: n,
            outputs: outputs.nrows(),
        });
    }
    if outputs.ncols() == 0 {
        return Err(UqError::NoOutputs(0));
    }
    let basis = basis_of(inputs, opts)?;
    if n <= basis.len() {
        return Err(UqError::TooFewSamples {
            samples: n,
            terms: basis.len(),
        });
    }
    check_support(inputs, points)?;
    check_finite_outputs(outputs, points, 0)?;
    let z = to_standard(inputs, points);
    fit_design(
        inputs,
        basis,
        z.as_ref(),
        points,
        outputs.to_owned(),
        opts,
        rng,
    )
}

/// The basis of the largest degree `opts` asks for.
fn basis_of(inputs: &[Input], opts: &PceOptions) -> Result<Basis, UqError> {
    let max_degree = match opts.degree {
        DegreeChoice::Fixed(p) => p,
        DegreeChoice::ByCorrectedLoo { max } if max >= 1 => max,
        DegreeChoice::ByCorrectedLoo { max } => return Err(UqError::InvalidMaxDegree(max)),
    };
    let indices = MultiIndexSet::new(inputs.len(), max_degree, opts.truncation)?;
    Ok(Basis::new(
        inputs.iter().map(Input::family).collect(),
        indices,
    ))
}

/// Every point finite, and inside [lo, hi] for uniform inputs (with a few ulps of slack, so that
/// the image of z = ±1 under [`Input::to_physical`] passes).
fn check_support(inputs: &[Input], points: MatRef<'_, f64>) -> Result<(), UqError> {
    for (j, input) in inputs.iter().enumerate() {
        for i in 0..points.nrows() {
            let value = points[(i, j)];
            if !value.is_finite() {
                return Err(UqError::NonFinitePoint {
                    name: input.name.clone(),
                    sample: i,
                    value,
                });
            }
            if let Law::Uniform { lo, hi } = input.law {
                let slack = 4.0 * f64::EPSILON * lo.abs().max(hi.abs());
                if value < lo - slack || value > hi + slack {
                    return Err(UqError::PointOutsideSupport {
                        name: input.name.clone(),
                        sample: i,
                        value,
                        lo,
                        hi,
                    });
                }
            }
        }
    }
    Ok(())
}

/// The fit shared by both builders: standard points `z`, the same points `x` in physical space
/// (for error messages), outputs `y` (finite, n × m).
fn fit_design(
    inputs: &[Input],
    basis: Basis,
    z: MatRef<'_, f64>,
    x: MatRef<'_, f64>,
    mut y: Mat<f64>,
    opts: &PceOptions,
    rng: &mut (impl Rng + ?Sized),
) -> Result<Pce, UqError> {
    let (n, d) = z.shape();
    let sample_inputs = |i: usize| (0..d).map(|j| x[(i, j)]).collect();
    if opts.domain == OutputDomain::NonNegative {
        for k in 0..y.ncols() {
            if let Some(i) = (0..n).find(|&i| y[(i, k)] < 0.0) {
                return Err(UqError::NegativeOutput {
                    sample: i,
                    output: k,
                    value: y[(i, k)],
                    inputs: sample_inputs(i),
                });
            }
        }
    }
    let mut g_floor = Vec::new();
    if opts.transform == OutputTransform::ReciprocalSquare {
        for k in 0..y.ncols() {
            let mut gmin = f64::INFINITY;
            for i in 0..n {
                let v = y[(i, k)];
                if v <= 0.0 {
                    return Err(UqError::NonPositiveForTransform {
                        sample: i,
                        output: k,
                        value: v,
                        inputs: sample_inputs(i),
                    });
                }
                y[(i, k)] = 1.0 / (v * v);
                gmin = gmin.min(y[(i, k)]);
            }
            g_floor.push(0.25 * gmin);
        }
    }

    let psi = basis.matrix(z);
    let fit: SelectedFit = match opts.degree {
        DegreeChoice::Fixed(p) => least_squares(psi.as_ref(), y.as_ref(), p)?.into(),
        DegreeChoice::ByCorrectedLoo { max } => {
            let candidates = (1..=max)
                .map(|p| {
                    let sub = MultiIndexSet::new(d, p, opts.truncation)?;
                    let columns = sub
                        .iter()
                        .map(|a| basis.indices().position(a).expect("nested truncation"))
                        .collect();
                    Ok(Candidate { degree: p, columns })
                })
                .collect::<Result<Vec<_>, UqError>>()?;
            select_by_corrected_loo(psi.as_ref(), y.as_ref(), &candidates)?
        }
    };

    let mut pce = Pce::assemble(inputs, basis, fit, opts.transform, opts.domain, g_floor);
    if opts.transform != OutputTransform::Identity {
        pce.sample_moments(opts.stats_samples, rng);
    }
    Ok(pce)
}
