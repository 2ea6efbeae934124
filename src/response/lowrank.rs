//! Fast parametric response by a low-rank update of one factorization per speed (DESIGN §2).
//!
//! With U the coupling basis (mesh line-of-action vectors and bearing unit vectors) and D(θ) the
//! complex blocks of the mesh and bearing terms, A(θ) = A₀ + U ΔD(θ) Uᵀ with A₀ = A(θ = 1) and
//! ΔD = D(θ) − D(1). One LU of A₀ per speed gives W = A₀⁻¹U and S = UᵀW (r × r, r ≈ 10). Then
//! - for transmission error the load lies in the span of U, Q(θ) = U a(θ), and
//!   X(θ) = W (I + ΔD S)⁻¹ a(θ);
//! - for a fixed load Q, with z = A₀⁻¹Q and y = Uᵀz, X(θ) = z − W (I + ΔD S)⁻¹ ΔD y.
//!
//! Both are exact (the Woodbury identity), so a sample costs one r × r solve: a few thousand flops.

use faer::linalg::solvers::Solve;
use faer::{c64, Mat};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use super::excitation::Excitation;
use super::system::{Blocks, MeshDampingScaling, NominalCoefficients, ParametricSystem, Scales};
use super::{check_outputs, check_speed, ResponseError};

/// How the load enters the reduced solve.
#[derive(Debug, Clone)]
enum PointLoad {
    /// Q(θ) = U a(θ): transmission error of amplitude e [m] on every mesh.
    InSpan { amplitude: f64 },
    /// A fixed load: z = A₀⁻¹Q at the outputs, and y = UᵀA₀⁻¹Q.
    Fixed { z_out: Vec<c64>, y: DVector<c64> },
}

/// One speed, factorized once: everything a parameter sample needs.
#[derive(Debug, Clone)]
pub struct LowRankPoint {
    /// Reference shaft speed Ω [rad/s].
    pub speed: f64,
    /// Excitation frequency ω [rad/s].
    pub omega: f64,
    nominal: NominalCoefficients,
    base: Blocks,
    /// S = Uᵀ A₀⁻¹ U (r × r).
    s: DMatrix<c64>,
    /// Rows of W = A₀⁻¹U at the output DOFs (outputs × r).
    w_out: DMatrix<c64>,
    load: PointLoad,
    scaling: MeshDampingScaling,
}

impl LowRankPoint {
    /// Factorizes the nominal system at `speed` [rad/s] and keeps what the samples need.
    pub fn new(
        sys: &ParametricSystem,
        excitation: &Excitation,
        speed: f64,
        outputs: &[usize],
    ) -> Result<Self, ResponseError> {
        check_speed(speed)?;
        check_outputs(outputs, sys.ndof())?;
        excitation.validate(sys)?;
        let omega = excitation.frequency(sys, speed);
        let nominal_scales = Scales::nominal(sys.supports.len());
        let a0 = sys.dynamic_stiffness(speed, omega, &nominal_scales);
        let lu = a0.partial_piv_lu();
        let u = sys.coupling_basis();
        let r = u.ncols();
        let mut rhs = Mat::<c64>::from_fn(sys.ndof(), r + 1, |i, j| {
            if j < r {
                c64::from(u[(i, j)])
            } else {
                c64::ZERO
            }
        });
        let nominal = sys.coefficients_at(speed);
        let base = nominal.blocks(sys.mesh_damping_scaling, omega, &nominal_scales);
        let fixed = matches!(excitation, Excitation::Unbalance { .. });
        if fixed {
            let q = excitation.load(sys, speed, &base);
            for i in 0..sys.ndof() {
                rhs[(i, r)] = q[i];
            }
        }
        lu.solve_in_place(rhs.as_mut());
        // Uᵀ·(columns of A₀⁻¹[U Q]) exploiting the sparsity of U's columns.
        let ut_times = |col: usize| -> DVector<c64> {
            DVector::from_fn(r, |i, _| {
                (0..sys.ndof())
                    .filter(|&d| u[(d, i)] != 0.0)
                    .map(|d| rhs[(d, col)] * u[(d, i)])
                    .sum()
            })
        };
        let mut s = DMatrix::<c64>::zeros(r, r);
        for j in 0..r {
            s.set_column(j, &ut_times(j));
        }
        let w_out = DMatrix::from_fn(outputs.len(), r, |o, j| rhs[(outputs[o], j)]);
        let load = match *excitation {
            Excitation::TransmissionError { amplitude, .. } => PointLoad::InSpan { amplitude },
            Excitation::Unbalance { .. } => PointLoad::Fixed {
                z_out: outputs.iter().map(|&d| rhs[(d, r)]).collect(),
                y: ut_times(r),
            },
        };
        let point = Self {
            speed,
            omega,
            nominal,
            base,
            s,
            w_out,
            load,
            scaling: sys.mesh_damping_scaling,
        };
        if point
            .s
            .iter()
            .chain(point.w_out.iter())
            .all(|z| z.re.is_finite() && z.im.is_finite())
        {
            Ok(point)
        } else {
            Err(ResponseError::NonFinite { speed })
        }
    }

    /// Number of outputs this point was built for.
    pub fn n_outputs(&self) -> usize {
        self.w_out.nrows()
    }

    /// Complex responses at the outputs for one parameter sample [m, rad], written into `out`.
    /// `scales` must be valid for the system (see [`Scales::validate`]).
    pub fn solve_into(&self, scales: &Scales, out: &mut [c64]) {
        let blocks = self.nominal.blocks(self.scaling, self.omega, scales);
        let r = self.s.nrows();
        let nm = blocks.mesh.len();
        // M = I + ΔD S, row block by row block (ΔD is block diagonal).
        let mut m = DMatrix::<c64>::identity(r, r);
        for (j, (d, d0)) in blocks.mesh.iter().zip(&self.base.mesh).enumerate() {
            let delta = d - d0;
            for col in 0..r {
                m[(j, col)] += delta * self.s[(j, col)];
            }
        }
        for (b, (d, d0)) in blocks.supports.iter().zip(&self.base.supports).enumerate() {
            let i0 = nm + 2 * b;
            let delta = d - d0;
            for p in 0..2 {
                for col in 0..r {
                    m[(i0 + p, col)] +=
                        delta[(p, 0)] * self.s[(i0, col)] + delta[(p, 1)] * self.s[(i0 + 1, col)];
                }
            }
        }
        let mut rhs = DVector::<c64>::zeros(r);
        match &self.load {
            PointLoad::InSpan { amplitude } => {
                for (j, d) in blocks.mesh.iter().enumerate() {
                    rhs[j] = d * *amplitude;
                }
            }
            PointLoad::Fixed { y, .. } => {
                for (j, (d, d0)) in blocks.mesh.iter().zip(&self.base.mesh).enumerate() {
                    rhs[j] = (d - d0) * y[j];
                }
                for (b, (d, d0)) in blocks.supports.iter().zip(&self.base.supports).enumerate() {
                    let i0 = nm + 2 * b;
                    let delta = d - d0;
                    for p in 0..2 {
                        rhs[i0 + p] = delta[(p, 0)] * y[i0] + delta[(p, 1)] * y[i0 + 1];
                    }
                }
            }
        }
        let x = m
            .lu()
            .solve(&rhs)
            .unwrap_or_else(|| DVector::from_element(r, c64::new(f64::NAN, f64::NAN)));
        for (o, slot) in out.iter_mut().enumerate() {
            let wx: c64 = (0..r).map(|j| self.w_out[(o, j)] * x[j]).sum();
            *slot = match &self.load {
                PointLoad::InSpan { .. } => wx,
                PointLoad::Fixed { z_out, .. } => z_out[o] - wx,
            };
        }
    }

    /// Complex responses at the outputs for one sample [m, rad].
    pub fn solve(&self, scales: &Scales) -> Vec<c64> {
        let mut out = vec![c64::ZERO; self.n_outputs()];
        self.solve_into(scales, &mut out);
        out
    }
}

/// A speed sweep of factorized points, for many parameter samples.
#[derive(Debug, Clone)]
pub struct LowRankSweep {
    points: Vec<LowRankPoint>,
    outputs: Vec<usize>,
    bearings: usize,
}

impl LowRankSweep {
    /// Factorizes the nominal system at every speed [rad/s] (in parallel).
    pub fn new(
        sys: &ParametricSystem,
        excitation: &Excitation,
        speeds: &[f64],
        outputs: &[usize],
    ) -> Result<Self, ResponseError> {
        if speeds.is_empty() {
            return Err(ResponseError::EmptySpeeds);
        }
        let points = speeds
            .par_iter()
            .map(|&speed| LowRankPoint::new(sys, excitation, speed, outputs))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            points,
            outputs: outputs.to_vec(),
            bearings: sys.supports.len(),
        })
    }

    /// The factorized points, one per speed.
    pub fn points(&self) -> &[LowRankPoint] {
        &self.points
    }

    /// The reference speeds [rad/s].
    pub fn speeds(&self) -> Vec<f64> {
        self.points.iter().map(|p| p.speed).collect()
    }

    /// The output DOFs.
    pub fn outputs(&self) -> &[usize] {
        &self.outputs
    }

    /// Number of bearings the scales must cover.
    pub fn bearings(&self) -> usize {
        self.bearings
    }

    /// Response amplitudes |X| [m, rad] of output `output` (index into [`Self::outputs`]) for every
    /// sample (rows) and speed (columns). Parallel over speeds.
    pub fn amplitudes(&self, samples: &[Scales], output: usize) -> Result<Mat<f64>, ResponseError> {
        for s in samples {
            s.validate(self.bearings)?;
        }
        let columns: Vec<Vec<f64>> = self
            .points
            .par_iter()
            .map(|p| {
                let mut out = vec![c64::ZERO; p.n_outputs()];
                samples
                    .iter()
                    .map(|s| {
                        p.solve_into(s, &mut out);
                        out[output].norm()
                    })
                    .collect()
            })
            .collect();
        let mat = Mat::from_fn(samples.len(), self.points.len(), |i, j| columns[j][i]);
        if let Some(j) =
            (0..mat.ncols()).find(|&j| (0..mat.nrows()).any(|i| !mat[(i, j)].is_finite()))
        {
            return Err(ResponseError::NonFinite {
                speed: self.points[j].speed,
            });
        }
        Ok(mat)
    }
}
