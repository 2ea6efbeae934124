//! Monte Carlo reference: plain random sampling of the model itself, summarised with the same
//! statistics as surrogate sampling ([`SampleStats`]) so that PCE and MC compare line by line.
//! With n samples the mean is uncertain by about std/√n, and the sample extremes of a bounded output
//! approach the true bounds only as the probability mass near them is sampled (slowly in the corners
//! of the box).

use rand::Rng;

use super::design::{standard_design, DesignKind};
use super::error::UqError;
use super::law::{to_physical, Input};
use super::model::{check_model, evaluate_checked, Model};
use super::stats::{check_levels, SampleStats};

/// Samples handed to the model per call.
pub const MC_BATCH: usize = 4096;

/// Statistics of `model` over `n` independent draws from the input laws, at quantile `levels`.
pub fn monte_carlo(
    model: &dyn Model,
    inputs: &[Input],
    n: usize,
    levels: &[f64],
    rng: &mut (impl Rng + ?Sized),
) -> Result<SampleStats, UqError> {
    check_model(model, inputs.len())?;
    check_levels(levels)?;
    if n < 2 {
        return Err(UqError::TooFewDraws {
            what: "Monte Carlo",
            min: 2,
            got: n,
        });
    }
    let z = standard_design(inputs, n, DesignKind::MonteCarlo, rng);
    let x = to_physical(inputs, z.as_ref());
    let mut y = faer::Mat::<f64>::zeros(n, model.n_outputs());
    for start in (0..n).step_by(MC_BATCH) {
        let len = MC_BATCH.min(n - start);
        let yb = evaluate_checked(model, x.as_ref().subrows(start, len), start)?;
        y.as_mut().subrows_mut(start, len).copy_from(&yb);
    }
    SampleStats::from_samples(y.as_ref(), levels)
}
