//! The cases of the study: one parameter at a time (Figs. 10–15) and the hybrid cases (Fig. 16).

use super::StudyError;
use crate::surrogate::{ParameterInterval, UncertainParameter};

/// How a case was formed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CaseFamily {
    /// Only `parameter` is uncertain (paper Figs. 10–15).
    Single { parameter: UncertainParameter },
    /// Every chosen parameter is uncertain; `varied` takes the case's ξ, the others the base ξ
    /// (paper Fig. 16 a–c).
    Hybrid { varied: UncertainParameter },
}

/// One case: a set of uncertain parameters with their intervals.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// File-safe name, e.g. `mesh_stiffness_xi0.10` or `hybrid_bearing_damping_xi0.15`.
    pub name: String,
    /// How the case was formed.
    pub family: CaseFamily,
    /// The uncertain parameters, in the model's input order.
    pub intervals: Vec<ParameterInterval>,
}

impl Case {
    /// The uncertain parameters, in input order.
    pub fn parameters(&self) -> Vec<UncertainParameter> {
        self.intervals.iter().map(|i| i.parameter).collect()
    }

    /// ξ of the case: that of the single or the varied parameter (dimensionless).
    pub fn xi(&self) -> f64 {
        let p = match self.family {
            CaseFamily::Single { parameter } => parameter,
            CaseFamily::Hybrid { varied } => varied,
        };
        self.intervals
            .iter()
            .find(|i| i.parameter == p)
            .map_or(f64::NAN, |i| i.deviation)
    }

    /// A human-readable label, e.g. `ξ_km = 0.10` or `hybrid, ξ_cb = 0.15 (others 0.05)`.
    pub fn label(&self) -> String {
        match self.family {
            CaseFamily::Single { parameter } => {
                format!("{} = {:.2}", parameter.xi_symbol(), self.xi())
            }
            CaseFamily::Hybrid { varied } => {
                let others: Vec<String> = self
                    .intervals
                    .iter()
                    .filter(|i| i.parameter != varied)
                    .map(|i| format!("{} = {:.2}", i.parameter.xi_symbol(), i.deviation))
                    .collect();
                format!(
                    "hybrid, {} = {:.2} ({})",
                    varied.xi_symbol(),
                    self.xi(),
                    others.join(", ")
                )
            }
        }
    }
}

fn check_xi(parameter: UncertainParameter, value: f64) -> Result<(), StudyError> {
    if value > 0.0 && value < 1.0 {
        Ok(())
    } else {
        Err(StudyError::BadDeviation {
            symbol: parameter.xi_symbol(),
            value,
        })
    }
}

fn interval(parameter: UncertainParameter, deviation: f64) -> ParameterInterval {
    ParameterInterval {
        parameter,
        nominal: 1.0,
        deviation,
    }
}

/// The paper's cases for `parameters` and deviation coefficients `xis`: every parameter alone at
/// every ξ, then — with two or more parameters and `hybrid_base = Some(ξ₀)` — the hybrid cases of
/// Fig. 16: for each parameter and each ξ, that parameter at ξ and every other one at ξ₀. A hybrid
/// case that equals one already listed (all at ξ₀) is kept only once, under the first parameter.
pub fn paper_cases(
    parameters: &[UncertainParameter],
    xis: &[f64],
    hybrid_base: Option<f64>,
) -> Result<Vec<Case>, StudyError> {
    if parameters.is_empty() {
        return Err(StudyError::NoParameters);
    }
    if xis.is_empty() {
        return Err(StudyError::NoDeviations);
    }
    for (i, p) in parameters.iter().enumerate() {
        if parameters[..i].contains(p) {
            return Err(StudyError::DuplicateParameter(p.name()));
        }
        for &xi in xis {
            check_xi(*p, xi)?;
        }
    }
    let mut cases = Vec::new();
    for &p in parameters {
        for &xi in xis {
            cases.push(Case {
                name: format!("{}_xi{xi:.2}", p.name()),
                family: CaseFamily::Single { parameter: p },
                intervals: vec![interval(p, xi)],
            });
        }
    }
    if let (Some(base), true) = (hybrid_base, parameters.len() > 1) {
        for &p in parameters {
            check_xi(p, base)?;
        }
        let mut seen: Vec<Vec<(UncertainParameter, u64)>> = Vec::new();
        for &varied in parameters {
            for &xi in xis {
                let intervals: Vec<ParameterInterval> = parameters
                    .iter()
                    .map(|&q| interval(q, if q == varied { xi } else { base }))
                    .collect();
                let key: Vec<_> = intervals
                    .iter()
                    .map(|i| (i.parameter, i.deviation.to_bits()))
                    .collect();
                if seen.contains(&key) {
                    continue;
                }
                seen.push(key);
                cases.push(Case {
                    name: format!("hybrid_{}_xi{xi:.2}", varied.name()),
                    family: CaseFamily::Hybrid { varied },
                    intervals,
                });
            }
        }
    }
    Ok(cases)
}
