//! The reference solve: assemble A(ω; θ) and Q(θ) in full and factorize. Slow and simple; the
//! low-rank path is checked against it.

use faer::c64;
use faer::linalg::solvers::Solve;

use super::excitation::Excitation;
use super::system::{ParametricSystem, Scales};
use super::{check_outputs, check_speed, ResponseError};

/// Full dense complex LU per (speed, sample).
#[derive(Debug, Clone, Copy)]
pub struct DirectSolver<'a> {
    /// The system.
    pub system: &'a ParametricSystem,
    /// The load case.
    pub excitation: Excitation,
}

impl<'a> DirectSolver<'a> {
    /// A solver for one load case; checks the load case against the system.
    pub fn new(
        system: &'a ParametricSystem,
        excitation: Excitation,
    ) -> Result<Self, ResponseError> {
        excitation.validate(system)?;
        Ok(Self { system, excitation })
    }

    /// Complex response amplitudes at `outputs` (global DOFs) [m, rad], at reference speed Ω [rad/s].
    pub fn solve(
        &self,
        speed: f64,
        scales: &Scales,
        outputs: &[usize],
    ) -> Result<Vec<c64>, ResponseError> {
        let sys = self.system;
        check_speed(speed)?;
        check_outputs(outputs, sys.ndof())?;
        scales.validate(sys.supports.len())?;
        let omega = self.excitation.frequency(sys, speed);
        let a = sys.dynamic_stiffness(speed, omega, scales);
        let blocks = sys.blocks(speed, omega, scales);
        let q = self.excitation.load(sys, speed, &blocks);
        let x = a.partial_piv_lu().solve(q.as_mat());
        let out: Vec<c64> = outputs.iter().map(|&d| x[(d, 0)]).collect();
        if out.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
            Ok(out)
        } else {
            Err(ResponseError::NonFinite { speed })
        }
    }
}
