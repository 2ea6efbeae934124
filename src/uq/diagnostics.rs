//! Diagnostics of a fit and of its bounds, as typed values the caller can print (the engine prints
//! nothing).
//!
//! - **Conditioning of the design.** With Ψ = QR, the information matrix is C = ΨᵀΨ/N = RᵀR/N; its
//!   2-norm condition number is κ(C) = (σ_max(R)/σ_min(R))² = κ(Ψ)². For an orthonormal basis a
//!   well-spread design has C ≈ I (κ ≈ 1). The correction factor of the corrected LOO,
//!   T(P, N) = N/(N − P)·(1 + tr(C⁻¹)/N) (Chapelle et al. 2002; Blatman & Sudret 2011), is
//!   (N + P)/(N − P) for C = I: 3 at N = 2P, 2 at N = 3P. tr(C⁻¹)/N is also the factor by which the
//!   fit amplifies unresolved model variation into coefficient error, so a large T says the design
//!   does not support the basis, even when R is far from singular (the rank check on the diagonal
//!   of R, [`super::fit::RCOND_MIN`], only catches numerical singularity).
//! - **Thresholds.** [`CORRECTION_WARN`] = 20 on T (an order of magnitude above the ideal 2–3:
//!   the corrected LOO is then mostly the correction, not the model), [`CONDITION_WARN`] = 1e4 on
//!   κ(C) (κ(Ψ) = 100: some combination of coefficients is determined 100× less precisely than
//!   another). Measured on Latin hypercube designs of a degree-6, 3-input Legendre basis (84 terms,
//!   300 seeds): T = 6.3…26 and κ(C) = 200…9,000 at N = 2P, T = 2.6…4.8 and κ(C) = 56…1,600 at
//!   N = 3P; with Hermite (normal inputs) T = 500…2,200 at 2P and 60…170 at 3P, κ(C) ≥ 6,000.
//! - **Bounds of a non-negative output.** A polynomial may dip below zero where the output cannot
//!   (an amplitude). The bounds are not clamped — they are the surrogate's, as in UQLab or chaospy —
//!   but an output declared [`super::pce::OutputDomain::NonNegative`] whose lower bound is below
//!   zero gets a [`BoundWarning`].

use std::fmt;

use super::bounds::BoundKind;

/// T(P, N) above which a fit gets [`FitWarning::LooCorrection`] [-].
pub const CORRECTION_WARN: f64 = 20.0;
/// κ₂(ΨᵀΨ/N) above which a fit gets [`FitWarning::IllConditioned`] [-].
pub const CONDITION_WARN: f64 = 1e4;

/// How well one design supports one basis: one least-squares fit (all outputs fitted on the same
/// design and basis share it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitDiagnostics {
    /// Degree p of the basis.
    pub degree: usize,
    /// Number of terms P.
    pub terms: usize,
    /// Number of design points N.
    pub samples: usize,
    /// Correction factor T(P, N) = N/(N − P)·(1 + tr((ΨᵀΨ/N)⁻¹)/N) of the corrected LOO [-].
    pub correction: f64,
    /// 2-norm condition number κ(ΨᵀΨ/N) = (σ_max(R)/σ_min(R))² of the information matrix [-].
    pub condition: f64,
    /// min |R_kk| / max |R_kk|, the crude estimate the rank check uses [-].
    pub rcond: f64,
}

impl FitDiagnostics {
    /// Whether T or κ exceeds its threshold.
    pub fn is_suspect(&self) -> bool {
        self.correction > CORRECTION_WARN || self.condition > CONDITION_WARN
    }
}

/// A warning about a fit. The fit is still usable; its LOO error estimate and coefficients are less
/// trustworthy than the numbers suggest. `outputs` lists the outputs fitted with that design and
/// basis (several for a fixed degree, those that chose `degree` under degree selection).
#[derive(Debug, Clone, PartialEq)]
pub enum FitWarning {
    /// T(P, N) exceeds [`CORRECTION_WARN`].
    LooCorrection {
        degree: usize,
        terms: usize,
        samples: usize,
        correction: f64,
        threshold: f64,
        outputs: Vec<usize>,
    },
    /// κ(ΨᵀΨ/N) exceeds [`CONDITION_WARN`].
    IllConditioned {
        degree: usize,
        terms: usize,
        samples: usize,
        condition: f64,
        threshold: f64,
        outputs: Vec<usize>,
    },
}

impl fmt::Display for FitWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::LooCorrection {
                degree,
                terms,
                samples,
                correction,
                threshold,
                outputs,
            } => write!(
                f,
                "degree-{degree} fit ({terms} terms, {samples} samples, outputs {}): corrected-LOO \
                 factor T = {correction:.3} exceeds {threshold}; the design barely supports the \
                 basis (raise the oversampling or lower the degree)",
                list(outputs)
            ),
            Self::IllConditioned {
                degree,
                terms,
                samples,
                condition,
                threshold,
                outputs,
            } => write!(
                f,
                "degree-{degree} fit ({terms} terms, {samples} samples, outputs {}): condition \
                 number of ΨᵀΨ/N = {condition:.3e} exceeds {threshold:e} (raise the oversampling \
                 or lower the degree)",
                list(outputs)
            ),
        }
    }
}

/// The warnings of per-output diagnostics: one per distinct fit (degree) and criterion, with the
/// outputs that share it, in increasing degree.
pub fn fit_warnings(per_output: &[FitDiagnostics]) -> Vec<FitWarning> {
    let mut degrees: Vec<usize> = per_output.iter().map(|d| d.degree).collect();
    degrees.sort_unstable();
    degrees.dedup();
    let mut out = Vec::new();
    for degree in degrees {
        let outputs: Vec<usize> = (0..per_output.len())
            .filter(|&k| per_output[k].degree == degree)
            .collect();
        let d = per_output[outputs[0]];
        if d.correction > CORRECTION_WARN {
            out.push(FitWarning::LooCorrection {
                degree,
                terms: d.terms,
                samples: d.samples,
                correction: d.correction,
                threshold: CORRECTION_WARN,
                outputs: outputs.clone(),
            });
        }
        if d.condition > CONDITION_WARN {
            out.push(FitWarning::IllConditioned {
                degree,
                terms: d.terms,
                samples: d.samples,
                condition: d.condition,
                threshold: CONDITION_WARN,
                outputs,
            });
        }
    }
    out
}

/// A warning about a bound.
#[derive(Debug, Clone, PartialEq)]
pub enum BoundWarning {
    /// The lower bound of an output declared non-negative is below zero (reported, not clamped).
    NegativeLowerBound {
        output: usize,
        kind: BoundKind,
        lower: f64,
    },
}

impl fmt::Display for BoundWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NegativeLowerBound {
                output,
                kind,
                lower,
            } => write!(
                f,
                "output {output}: {} lower bound {lower:e} < 0 for an output declared \
                 non-negative; the polynomial dips below zero (not clamped): refit (reciprocal-square \
                 transform, other degree, more samples)",
                match kind {
                    BoundKind::Interval => "interval",
                    BoundKind::Quantile { .. } => "quantile",
                }
            ),
        }
    }
}

/// "0–3", "2, 5, 7" or "1".
fn list(outputs: &[usize]) -> String {
    let contiguous = outputs.windows(2).all(|w| w[1] == w[0] + 1);
    match outputs {
        [] => String::new(),
        [one] => one.to_string(),
        [first, .., last] if contiguous => format!("{first}–{last}"),
        _ => outputs
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(", "),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn diag(degree: usize, correction: f64, condition: f64) -> FitDiagnostics {
        FitDiagnostics {
            degree,
            terms: 10 * degree,
            samples: 20 * degree,
            correction,
            condition,
            rcond: 0.5,
        }
    }

    #[test]
    fn warnings_group_the_outputs_of_one_fit() {
        let d = [
            diag(3, 2.0, 10.0),
            diag(6, 30.0, 2e4),
            diag(3, 2.0, 10.0),
            diag(6, 30.0, 2e4),
        ];
        let w = fit_warnings(&d);
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(
            matches!(&w[0], FitWarning::LooCorrection { degree: 6, outputs, .. } if outputs == &[1, 3])
        );
        assert!(
            matches!(&w[1], FitWarning::IllConditioned { degree: 6, outputs, .. } if outputs == &[1, 3])
        );
        assert!(w[0].to_string().contains("T = 30.000") && w[0].to_string().contains("1, 3"));
        assert!(fit_warnings(&[diag(3, CORRECTION_WARN, CONDITION_WARN)]).is_empty());
        assert_eq!(list(&[4, 5, 6]), "4–6");
    }
}
