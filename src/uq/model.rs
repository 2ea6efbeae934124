//! The one thing the uncertainty engine knows about the world: a model maps parameter vectors to
//! output vectors. It knows nothing of rotors; an adapter elsewhere joins the two.

use faer::{Mat, MatRef};

use super::error::{ModelError, UqError};

/// A deterministic model `y = f(x)`, `x ∈ ℝ^n_inputs` (physical units), `y ∈ ℝ^n_outputs`.
pub trait Model {
    /// Number of parameters the model takes.
    fn n_inputs(&self) -> usize;
    /// Number of outputs per sample (e.g. one amplitude per speed of a sweep).
    fn n_outputs(&self) -> usize;
    /// Evaluate many physical-space samples at once: `inputs` is n_samples × n_inputs, the result
    /// n_samples × n_outputs. Batch form, because an adapter may amortise work across samples.
    fn evaluate(&self, inputs: MatRef<'_, f64>) -> Result<Mat<f64>, ModelError>;
}

/// A [`Model`] from a per-sample closure `f(x, y)` that writes the outputs `y` for the inputs `x`.
///
/// Handy for tests, benchmarks and analytic functions.
pub struct FnModel<F> {
    n_inputs: usize,
    n_outputs: usize,
    f: F,
}

impl<F: Fn(&[f64], &mut [f64])> FnModel<F> {
    /// Wrap `f`, which receives `n_inputs` values and fills `n_outputs` values.
    pub fn new(n_inputs: usize, n_outputs: usize, f: F) -> Self {
        Self {
            n_inputs,
            n_outputs,
            f,
        }
    }
}

impl<F: Fn(&[f64], &mut [f64])> Model for FnModel<F> {
    fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    fn n_outputs(&self) -> usize {
        self.n_outputs
    }

    fn evaluate(&self, inputs: MatRef<'_, f64>) -> Result<Mat<f64>, ModelError> {
        let n = inputs.nrows();
        let mut out = Mat::zeros(n, self.n_outputs);
        let mut x = vec![0.0; self.n_inputs];
        let mut y = vec![0.0; self.n_outputs];
        for i in 0..n {
            for (j, xj) in x.iter_mut().enumerate() {
                *xj = inputs[(i, j)];
            }
            (self.f)(&x, &mut y);
            for (k, &yk) in y.iter().enumerate() {
                out[(i, k)] = yk;
            }
        }
        Ok(out)
    }
}

/// Evaluate `model` at physical points `x` and check the result: the shape, and that every value is
/// finite (the error names the sample, counted from `first_sample`, and its inputs).
pub(crate) fn evaluate_checked(
    model: &dyn Model,
    x: MatRef<'_, f64>,
    first_sample: usize,
) -> Result<Mat<f64>, UqError> {
    let y = model.evaluate(x)?;
    let (n, m) = (x.nrows(), model.n_outputs());
    if y.shape() != (n, m) {
        return Err(UqError::OutputShape {
            expected_rows: n,
            expected_cols: m,
            got_rows: y.nrows(),
            got_cols: y.ncols(),
        });
    }
    check_finite_outputs(y.as_ref(), x, first_sample)?;
    Ok(y)
}

/// Every output `y` (n × m) at the physical points `x` (n × d) must be finite; the error names the
/// output, the value, the sample (counted from `first_sample`) and its inputs.
pub(crate) fn check_finite_outputs(
    y: MatRef<'_, f64>,
    x: MatRef<'_, f64>,
    first_sample: usize,
) -> Result<(), UqError> {
    for k in 0..y.ncols() {
        if let Some(i) = (0..y.nrows()).find(|&i| !y[(i, k)].is_finite()) {
            return Err(UqError::NonFiniteOutput {
                sample: first_sample + i,
                output: k,
                value: y[(i, k)],
                inputs: (0..x.ncols()).map(|j| x[(i, j)]).collect(),
            });
        }
    }
    Ok(())
}

/// Check that `model` and `inputs` agree and that there is something to do.
pub(crate) fn check_model(model: &dyn Model, n_inputs: usize) -> Result<(), UqError> {
    if n_inputs == 0 {
        return Err(UqError::NoParameters);
    }
    if model.n_inputs() != n_inputs {
        return Err(UqError::InputCountMismatch {
            model: model.n_inputs(),
            given: n_inputs,
        });
    }
    if model.n_outputs() == 0 {
        return Err(UqError::NoOutputs(0));
    }
    Ok(())
}
