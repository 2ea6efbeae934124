//! Input laws, the interval → law convention, and the maps between physical and standard space.
//!
//! Every input has a *standard* variable `z` on which its orthonormal polynomials live (Askey scheme):
//! - `Uniform { lo, hi }`: `x = (lo + hi)/2 + (hi − lo)/2 · z`, `z ~ U[−1, 1]` → Legendre.
//! - `Normal { mean, sd }`: `x = mean + sd · z`, `z ~ N(0, 1)` → Hermite.
//!
//! An uncertain parameter given as an interval `[k(1 − ξ), k(1 + ξ)]` (paper §4) becomes either the
//! uniform law on that interval or, with [`IntervalShape::Normal`], the normal law whose
//! ±`half_width_in_sigmas`·σ interval is the given one: `σ = ξ·k / half_width_in_sigmas`.

use faer::{Mat, MatRef};

use super::error::UqError;
use super::poly::Family;

/// The probability law of one uncertain input, in physical units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// Uniform on `[lo, hi]` (same unit as the parameter).
    Uniform { lo: f64, hi: f64 },
    /// Normal with the given mean and standard deviation (same unit as the parameter).
    Normal { mean: f64, sd: f64 },
}

/// How an interval `[k(1 − ξ), k(1 + ξ)]` is read as a probability law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IntervalShape {
    /// Uniform on the interval.
    Uniform,
    /// Normal, centred on the nominal value, with the interval spanning ±`half_width_in_sigmas`·σ
    /// (e.g. 3: the interval is ±3σ and holds 99.73 % of the law).
    Normal { half_width_in_sigmas: f64 },
}

/// One named uncertain input.
#[derive(Debug, Clone, PartialEq)]
pub struct Input {
    /// Name used in error messages and reports.
    pub name: String,
    /// Its law in physical units.
    pub law: Law,
    /// Half width of the standard-space box used for interval bounds: 1 for uniform inputs (the
    /// whole support), `half_width_in_sigmas` for normal inputs built from an interval, 3 otherwise.
    pub box_half_width: f64,
}

/// Default half width [σ] of the bounding box of a normal input that was not built from an interval.
pub const DEFAULT_NORMAL_BOX_SIGMAS: f64 = 3.0;

impl Input {
    /// An input with an explicit law; the law's parameters are validated.
    pub fn new(name: impl Into<String>, law: Law) -> Result<Self, UqError> {
        let name = name.into();
        match law {
            Law::Uniform { lo, hi } => {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(UqError::InvalidUniformBounds { name, lo, hi });
                }
            }
            Law::Normal { mean, sd } => {
                if !(mean.is_finite() && sd.is_finite() && sd > 0.0) {
                    return Err(UqError::InvalidNormal { name, mean, sd });
                }
            }
        }
        let box_half_width = match law {
            Law::Uniform { .. } => 1.0,
            Law::Normal { .. } => DEFAULT_NORMAL_BOX_SIGMAS,
        };
        Ok(Self {
            name,
            law,
            box_half_width,
        })
    }

    /// A positive parameter with nominal value `nominal` known to lie in `[k(1 − ξ), k(1 + ξ)]`.
    ///
    /// Requires `nominal > 0` and `0 < ξ < 1` (the interval must stay positive); the error names the
    /// parameter and the offending value.
    pub fn interval(
        name: impl Into<String>,
        nominal: f64,
        xi: f64,
        shape: IntervalShape,
    ) -> Result<Self, UqError> {
        let name = name.into();
        if !(nominal.is_finite() && nominal > 0.0) {
            return Err(UqError::NonPositiveNominal {
                name,
                value: nominal,
            });
        }
        if !(xi > 0.0 && xi < 1.0) {
            return Err(UqError::DeviationOutOfRange { name, xi });
        }
        let half = xi * nominal;
        match shape {
            IntervalShape::Uniform => Self::new(
                name,
                Law::Uniform {
                    lo: nominal - half,
                    hi: nominal + half,
                },
            ),
            IntervalShape::Normal {
                half_width_in_sigmas: h,
            } => {
                if !(h.is_finite() && h > 0.0) {
                    return Err(UqError::InvalidHalfWidth { name, value: h });
                }
                let mut input = Self::new(
                    name,
                    Law::Normal {
                        mean: nominal,
                        sd: half / h,
                    },
                )?;
                input.box_half_width = h;
                Ok(input)
            }
        }
    }

    /// The orthonormal polynomial family of this input's standard variable.
    pub fn family(&self) -> Family {
        match self.law {
            Law::Uniform { .. } => Family::Legendre,
            Law::Normal { .. } => Family::Hermite,
        }
    }

    /// Physical value of the standard variable `z` (same unit as the parameter).
    pub fn to_physical(&self, z: f64) -> f64 {
        match self.law {
            Law::Uniform { lo, hi } => 0.5 * (lo + hi) + 0.5 * (hi - lo) * z,
            Law::Normal { mean, sd } => mean + sd * z,
        }
    }

    /// Standard variable of the physical value `x`.
    pub fn to_standard(&self, x: f64) -> f64 {
        match self.law {
            Law::Uniform { lo, hi } => (2.0 * x - (lo + hi)) / (hi - lo),
            Law::Normal { mean, sd } => (x - mean) / sd,
        }
    }

    /// Standard variable at cumulative probability `u ∈ (0, 1)` (the inverse CDF of the standard law).
    pub fn standard_quantile(&self, u: f64) -> f64 {
        match self.law {
            Law::Uniform { .. } => 2.0 * u - 1.0,
            Law::Normal { .. } => inverse_normal_cdf(u),
        }
    }
}

/// The `level` quantile of χ² with `dof` degrees of freedom, by Wilson and Hilferty's cube-root
/// approximation (relative error below 1 % for dof ≥ 3 at the 0.999 level) [-].
pub fn chi2_quantile(dof: f64, level: f64) -> f64 {
    let z = inverse_normal_cdf(level);
    let a = 2.0 / (9.0 * dof);
    dof * (1.0 - a + z * a.sqrt()).powi(3)
}

/// Inverse of the standard normal CDF, Φ⁻¹(u) for u ∈ (0, 1); ±∞ at the ends.
///
/// P. J. Acklam's rational approximation (relative error below 1.2e-9), ample for sampling designs.
pub fn inverse_normal_cdf(u: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const P_LOW: f64 = 0.024_25;
    if u <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if u >= 1.0 {
        return f64::INFINITY;
    }
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if u < P_LOW {
        tail((-2.0 * u.ln()).sqrt())
    } else if u > 1.0 - P_LOW {
        -tail((-2.0 * (1.0 - u).ln()).sqrt())
    } else {
        let q = u - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// Physical points (n × d) of standard-space points `z` (n × d), input by input.
pub fn to_physical(inputs: &[Input], z: MatRef<'_, f64>) -> Mat<f64> {
    Mat::from_fn(z.nrows(), z.ncols(), |i, j| {
        inputs[j].to_physical(z[(i, j)])
    })
}

/// Standard-space points (n × d) of physical points `x` (n × d), input by input.
pub fn to_standard(inputs: &[Input], x: MatRef<'_, f64>) -> Mat<f64> {
    Mat::from_fn(x.nrows(), x.ncols(), |i, j| {
        inputs[j].to_standard(x[(i, j)])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_normal_cdf_matches_tabulated_values() {
        // Φ(1) = 0.841344746068543, Φ(1.959963984540054) = 0.975, Φ(−3) = 0.001349898031630.
        assert!((inverse_normal_cdf(0.841_344_746_068_543) - 1.0).abs() < 1e-8);
        assert!((inverse_normal_cdf(0.975) - 1.959_963_984_540_054).abs() < 1e-8);
        assert!((inverse_normal_cdf(0.001_349_898_031_630_1) + 3.0).abs() < 1e-8);
        assert_eq!(inverse_normal_cdf(0.5), 0.0);
        for u in [1e-3, 0.01, 0.2, 0.4] {
            assert!((inverse_normal_cdf(u) + inverse_normal_cdf(1.0 - u)).abs() < 1e-8);
        }
    }

    #[test]
    fn interval_normal_convention() {
        let inp = Input::interval(
            "k",
            2.0,
            0.15,
            IntervalShape::Normal {
                half_width_in_sigmas: 3.0,
            },
        )
        .unwrap();
        let Law::Normal { mean, sd } = inp.law else {
            panic!("expected a normal law, got {:?}", inp.law)
        };
        assert_eq!(mean, 2.0);
        assert!((sd - 0.1).abs() < 1e-15);
        assert!((inp.to_physical(3.0) - 2.3).abs() < 1e-12);
        assert!((inp.to_standard(1.7) + 3.0).abs() < 1e-12);
    }
}
