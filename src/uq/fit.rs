//! Least squares by Householder QR for all outputs at once, with leave-one-out errors.
//!
//! With Ψ = QR (thin, Q: N × P, R: P × P upper triangular) the coefficients are C = R⁻¹QᵀY,
//! the fitted values QQᵀY, and the hat matrix H = Ψ(ΨᵀΨ)⁻¹Ψᵀ = QQᵀ, so its diagonal is the
//! squared row norms of Q. The leave-one-out residual of sample i is r_i/(1 − h_i) (exact for
//! linear least squares, no refit needed). The normal equations ΨᵀΨc = ΨᵀY (paper Eq. 38) are never
//! formed: they square the condition number.
//!
//! Corrected LOO (Blatman & Sudret 2011, J. Comput. Phys. 230, Eq. 20): ε* = ε·T(P, N),
//! T = N/(N − P)·(1 + tr(C_emp⁻¹)/N), C_emp = ΨᵀΨ/N, and tr(C_emp⁻¹)/N = ‖R⁻¹‖²_F. T and the
//! condition number κ(C_emp) = (σ_max(R)/σ_min(R))² are each fit's [`FitDiagnostics`]
//! (thresholds and warnings in [`super::diagnostics`]).

use faer::linalg::matmul::matmul;
use faer::linalg::triangular_inverse::invert_upper_triangular;
use faer::linalg::triangular_solve::solve_upper_triangular_in_place;
use faer::{Accum, Mat, MatRef, Par};

use super::diagnostics::FitDiagnostics;
use super::error::UqError;

/// Reciprocal condition estimate (min |R_kk| / max |R_kk|) below which the design is rejected.
pub const RCOND_MIN: f64 = 1e-12;

/// Result of one least-squares fit of every output.
#[derive(Debug, Clone)]
pub struct LeastSquaresFit {
    /// Coefficients, terms × outputs.
    pub coefficients: Mat<f64>,
    /// Relative leave-one-out error per output: mean of squared LOO residuals / sample variance.
    pub loo: Vec<f64>,
    /// Corrected relative leave-one-out error per output (Blatman & Sudret 2011).
    pub corrected_loo: Vec<f64>,
    /// The correction factor T(P, N) shared by all outputs [-].
    pub correction: f64,
    /// Reciprocal condition estimate of Ψ from the diagonal of R [-].
    pub rcond: f64,
    /// 2-norm condition number of the information matrix ΨᵀΨ/N, (σ_max(R)/σ_min(R))² [-].
    pub condition: f64,
    /// The degree the fit was labelled with.
    pub degree: usize,
    /// Number of samples N.
    pub samples: usize,
}

impl LeastSquaresFit {
    /// T, κ and the sizes of this fit.
    pub fn diagnostics(&self) -> FitDiagnostics {
        FitDiagnostics {
            degree: self.degree,
            terms: self.coefficients.nrows(),
            samples: self.samples,
            correction: self.correction,
            condition: self.condition,
            rcond: self.rcond,
        }
    }
}

/// Fit Y ≈ ΨC (Ψ: N × P, Y: N × m) by one QR factorization of Ψ. `degree` only labels errors and
/// the diagnostics.
pub fn least_squares(
    psi: MatRef<'_, f64>,
    y: MatRef<'_, f64>,
    degree: usize,
) -> Result<LeastSquaresFit, UqError> {
    let (n, p) = psi.shape();
    assert_eq!(y.nrows(), n, "one row of outputs per sample");
    if n <= p {
        return Err(UqError::TooFewSamples {
            samples: n,
            terms: p,
        });
    }
    let par = Par::Seq;
    let qr = psi.qr();
    let r = qr.thin_R();
    let (dmin, dmax) = (0..p).fold((f64::INFINITY, 0.0f64), |(lo, hi), k| {
        let v = r[(k, k)].abs();
        (lo.min(v), hi.max(v))
    });
    let rcond = if dmax > 0.0 { dmin / dmax } else { 0.0 };
    if rcond.is_nan() || rcond < RCOND_MIN {
        return Err(UqError::RankDeficient { degree, rcond });
    }
    let q = qr.compute_thin_Q();

    // Qᵀ Y, then C = R⁻¹ (Qᵀ Y) and the fitted values Q (Qᵀ Y).
    let mut qty = Mat::<f64>::zeros(p, y.ncols());
    matmul(qty.as_mut(), Accum::Replace, q.transpose(), y, 1.0, par);
    let mut fitted = Mat::<f64>::zeros(n, y.ncols());
    matmul(
        fitted.as_mut(),
        Accum::Replace,
        q.as_ref(),
        qty.as_ref(),
        1.0,
        par,
    );
    let mut coefficients = qty;
    solve_upper_triangular_in_place(r, coefficients.as_mut(), par);

    // Hat-matrix diagonal: squared row norms of the thin Q.
    let mut h = vec![0.0; n];
    for t in 0..p {
        for (hi, &qi) in h.iter_mut().zip(q.col_as_slice(t)) {
            *hi += qi * qi;
        }
    }

    let mut r_inv = Mat::<f64>::zeros(p, p);
    invert_upper_triangular(r_inv.as_mut(), r, par);
    let mut tr = 0.0;
    for j in 0..p {
        for i in 0..=j {
            tr += r_inv[(i, j)] * r_inv[(i, j)];
        }
    }
    let correction = n as f64 / (n - p) as f64 * (1.0 + tr);
    let condition = information_condition(r);

    let mut loo = Vec::with_capacity(y.ncols());
    for k in 0..y.ncols() {
        let col = y.col(k);
        let mean = (0..n).map(|i| col[i]).sum::<f64>() / n as f64;
        let var = (0..n).map(|i| (col[i] - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let press = (0..n)
            .map(|i| ((col[i] - fitted[(i, k)]) / (1.0 - h[i])).powi(2))
            .sum::<f64>()
            / n as f64;
        loo.push(if var > 0.0 { press / var } else { 0.0 });
    }
    let corrected_loo = loo.iter().map(|e| e * correction).collect();
    Ok(LeastSquaresFit {
        coefficients,
        loo,
        corrected_loo,
        correction,
        rcond,
        condition,
        degree,
        samples: n,
    })
}

/// κ₂(RᵀR) = (σ_max(R)/σ_min(R))² from the singular values of the upper triangle of `r` (the
/// storage below the diagonal is not relied on); ∞ when R is singular or the SVD fails.
fn information_condition(r: MatRef<'_, f64>) -> f64 {
    let p = r.ncols();
    let upper = Mat::from_fn(p, p, |i, j| if i <= j { r[(i, j)] } else { 0.0 });
    match upper.singular_values() {
        Ok(s) if s[p - 1] > 0.0 => (s[0] / s[p - 1]).powi(2),
        _ => f64::INFINITY,
    }
}

/// One candidate degree for degree selection: its degree and the columns of the full basis that
/// form its (nested) basis.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// Degree p of the candidate basis.
    pub degree: usize,
    /// Columns of the full (maximum-degree) basis belonging to it.
    pub columns: Vec<usize>,
}

/// Result of degree selection: each output keeps the degree with the smallest corrected LOO.
#[derive(Debug, Clone)]
pub struct SelectedFit {
    /// Coefficients in the full basis (zeros on the terms above an output's degree), terms × outputs.
    pub coefficients: Mat<f64>,
    /// Relative LOO error of the chosen degree, per output.
    pub loo: Vec<f64>,
    /// Corrected relative LOO error of the chosen degree, per output.
    pub corrected_loo: Vec<f64>,
    /// Chosen degree per output.
    pub degrees: Vec<usize>,
    /// Diagnostics of the chosen degree's fit, per output.
    pub diagnostics: Vec<FitDiagnostics>,
    /// Number of samples N.
    pub samples: usize,
}

impl From<LeastSquaresFit> for SelectedFit {
    /// A single fit as a selection of its one degree for every output.
    fn from(fit: LeastSquaresFit) -> Self {
        let m = fit.coefficients.ncols();
        Self {
            diagnostics: vec![fit.diagnostics(); m],
            degrees: vec![fit.degree; m],
            samples: fit.samples,
            coefficients: fit.coefficients,
            loo: fit.loo,
            corrected_loo: fit.corrected_loo,
        }
    }
}

/// Fit every candidate on the same samples (one QR per candidate, all outputs at once) and keep, per
/// output, the candidate with the smallest corrected LOO. Candidates whose design is rank deficient
/// are skipped; if all are, the last error is returned.
pub fn select_by_corrected_loo(
    psi_full: MatRef<'_, f64>,
    y: MatRef<'_, f64>,
    candidates: &[Candidate],
) -> Result<SelectedFit, UqError> {
    let m = y.ncols();
    let mut best: Option<SelectedFit> = None;
    let mut last_err = None;
    for cand in candidates {
        let psi = Mat::from_fn(psi_full.nrows(), cand.columns.len(), |i, t| {
            psi_full[(i, cand.columns[t])]
        });
        let fit = match least_squares(psi.as_ref(), y, cand.degree) {
            Ok(f) => f,
            Err(e @ UqError::RankDeficient { .. }) => {
                last_err = Some(e);
                continue;
            }
            Err(e) => return Err(e),
        };
        let sel = best.get_or_insert_with(|| SelectedFit {
            coefficients: Mat::zeros(psi_full.ncols(), m),
            loo: vec![f64::INFINITY; m],
            corrected_loo: vec![f64::INFINITY; m],
            degrees: vec![cand.degree; m],
            diagnostics: vec![fit.diagnostics(); m],
            samples: psi_full.nrows(),
        });
        for k in 0..m {
            if fit.corrected_loo[k] < sel.corrected_loo[k] {
                sel.corrected_loo[k] = fit.corrected_loo[k];
                sel.loo[k] = fit.loo[k];
                sel.degrees[k] = cand.degree;
                sel.diagnostics[k] = fit.diagnostics();
                for t in 0..psi_full.ncols() {
                    sel.coefficients[(t, k)] = 0.0;
                }
                for (t, &c) in cand.columns.iter().enumerate() {
                    sel.coefficients[(c, k)] = fit.coefficients[(t, k)];
                }
            }
        }
    }
    best.ok_or_else(|| last_err.expect("at least one candidate degree"))
}
