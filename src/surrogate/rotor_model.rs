//! The one adapter between the uncertainty engine and the rotor: the amplitude of one DOF over a
//! speed sweep as a function of the uncertain scale factors, evaluated by the low-rank solver.

use faer::{Mat, MatRef};

pub use crate::config::uncertain::UncertainParameter;
use crate::response::{LowRankSweep, Scales};
use crate::uq::{Input, IntervalShape, Model, ModelError, UqError};

/// One uncertain parameter with its interval [s(1 − ξ), s(1 + ξ)] on the scale factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParameterInterval {
    /// Which parameter.
    pub parameter: UncertainParameter,
    /// Nominal scale factor s (dimensionless, 1 = as configured).
    pub nominal: f64,
    /// Deviation coefficient ξ, 0 < ξ < 1 (dimensionless).
    pub deviation: f64,
}

impl ParameterInterval {
    /// The uncertain input of the PCE: the scale factor on its interval, read with `shape`.
    pub fn input(&self, shape: IntervalShape) -> Result<Input, UqError> {
        Input::interval(self.parameter.name(), self.nominal, self.deviation, shape)
    }
}

/// Amplitudes |X| [m] of one output DOF at every speed of a sweep, as a [`Model`] of the chosen
/// scale factors. Parameters not in the list stay at their `fixed` factor.
#[derive(Debug, Clone)]
pub struct RotorResponseModel<'a> {
    sweep: &'a LowRankSweep,
    output: usize,
    parameters: Vec<UncertainParameter>,
    fixed: Scales,
}

impl<'a> RotorResponseModel<'a> {
    /// The model of `parameters` (inputs in that order) for output `output` of the sweep
    /// (an index into [`LowRankSweep::outputs`]); the other factors are 1.
    pub fn new(sweep: &'a LowRankSweep, output: usize, parameters: &[UncertainParameter]) -> Self {
        Self {
            sweep,
            output,
            parameters: parameters.to_vec(),
            fixed: Scales::nominal(sweep.bearings()),
        }
    }

    /// Sets the factors of the parameters that do not vary.
    pub fn with_fixed(mut self, fixed: Scales) -> Self {
        self.fixed = fixed;
        self
    }

    /// The scales of one input row.
    pub fn scales(&self, row: &[f64]) -> Scales {
        let mut s = self.fixed.clone();
        for (p, &v) in self.parameters.iter().zip(row) {
            match p {
                // The load is not a coefficient of the system: it scales the response.
                UncertainParameter::Excitation => {}
                UncertainParameter::MeshStiffness => s.mesh_stiffness = v,
                UncertainParameter::BearingStiffness => s.bearing_stiffness.fill(v),
                UncertainParameter::BearingDamping => s.bearing_damping.fill(v),
            }
        }
        s
    }
}

impl Model for RotorResponseModel<'_> {
    fn n_inputs(&self) -> usize {
        self.parameters.len()
    }

    fn n_outputs(&self) -> usize {
        self.sweep.points().len()
    }

    fn evaluate(&self, inputs: MatRef<'_, f64>) -> Result<Mat<f64>, ModelError> {
        let samples: Vec<Scales> = (0..inputs.nrows())
            .map(|i| {
                let row: Vec<f64> = (0..inputs.ncols()).map(|j| inputs[(i, j)]).collect();
                self.scales(&row)
            })
            .collect();
        self.sweep
            .amplitudes(&samples, self.output)
            .map_err(ModelError::new)
    }
}
