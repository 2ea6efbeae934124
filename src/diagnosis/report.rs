//! From the fits to what an operator reads: each hypothesis's probability and size, the set the
//! data cannot tell apart, and whether any of them explains the change.

use super::likelihood::{log_sum_exp, Fit};
use super::{DiagnosisConfig, Hypothesis, Window};

/// A relative change with its interval [-].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Estimate {
    /// Posterior median [-].
    pub value: f64,
    /// Lower end of the interval [-].
    pub lower: f64,
    /// Upper end of the interval [-].
    pub upper: f64,
}

impl Estimate {
    /// The relative changes exp(u) − 1 of the quantiles of u.
    fn of(q: (f64, f64, f64)) -> Self {
        Estimate {
            value: q.1.exp_m1(),
            lower: q.0.exp_m1(),
            upper: q.2.exp_m1(),
        }
    }
}

/// One hypothesis, weighed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Assessment {
    #[serde(serialize_with = "by_name")]
    pub hypothesis: Hypothesis,
    /// What it is of, where a diagnosis across channels weighs it for several: the sensor
    /// (`sensor_gain`), the order (`excitation`, `unbalance`: "46X").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub subject: Option<String>,
    /// Posterior probability among the hypotheses (equal priors) [-].
    pub probability: f64,
    /// The change it would be: a relative change of its parameter (sensor drift: of the gain at
    /// the last measurement; flat line: of the level against the prediction) [-].
    pub size: Estimate,
    /// It fits the data as well as the best one within the set level (the most probable one is
    /// always in the set it is reported with).
    pub in_set: bool,
    /// ln of its evidence [-].
    pub log_evidence: f64,
    /// ln of its likelihood at the best size [-].
    pub max_log_likelihood: f64,
}

fn by_name<S: serde::Serializer>(h: &Hypothesis, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(h.name())
}

/// What a diagnosis found.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Diagnosis {
    /// The change's estimated onset [s].
    pub onset: f64,
    /// The last measurement it used [s].
    pub time: f64,
    /// Measurements at or after the onset [-].
    pub samples: usize,
    /// Healthy measurements before it [-].
    pub reference_samples: usize,
    /// Speeds seen after the onset, (lowest, highest) [rad/s].
    pub speed_range: (f64, f64),
    /// Every hypothesis, most probable first.
    pub assessments: Vec<Assessment>,
    /// Whether the most probable hypothesis explains the data after the onset (its χ² within the
    /// fit level).
    pub explained: bool,
    /// That χ² [-].
    pub chi2: f64,
    /// Its degrees of freedom [-].
    pub dof: f64,
    /// Its limit at the fit level [-].
    pub chi2_limit: f64,
}

/// The fits weighed: every hypothesis most probable first, and the top one's χ², its degrees of
/// freedom and its limit at the fit level.
pub(crate) fn weigh(fits: &[Fit], config: &DiagnosisConfig) -> (Vec<Assessment>, f64, f64, f64) {
    let log_total = log_sum_exp(fits.iter().map(|f| f.log_evidence));
    let best_ll = fits
        .iter()
        .map(|f| f.max_log_likelihood)
        .fold(f64::NEG_INFINITY, f64::max);
    let threshold = config.set_threshold();
    let mut assessments: Vec<Assessment> = fits
        .iter()
        .map(|f| Assessment {
            hypothesis: f.hypothesis,
            subject: f.subject.clone(),
            probability: if log_total.is_finite() {
                (f.log_evidence - log_total).exp()
            } else {
                1.0 / fits.len() as f64
            },
            size: Estimate::of(f.quantiles),
            in_set: 2.0 * (best_ll - f.max_log_likelihood) <= threshold,
            log_evidence: f.log_evidence,
            max_log_likelihood: f.max_log_likelihood,
        })
        .collect();
    assessments.sort_by(|a, b| {
        b.probability
            .total_cmp(&a.probability)
            .then(b.max_log_likelihood.total_cmp(&a.max_log_likelihood))
    });
    // The cause reported first is in the set it is reported with, even where a freer cause fits
    // better than the level allows (an unbalance's two numbers absorbing the model's shape error
    // where a one-number bearing change cannot, but paying more for them in evidence).
    if let Some(top) = assessments.first_mut() {
        top.in_set = true;
    }
    let top = assessments
        .first()
        .map(|a| (a.hypothesis, a.subject.as_deref()));
    let top_fit = fits
        .iter()
        .find(|f| Some((f.hypothesis, f.subject.as_deref())) == top);
    let (chi2, dof) = top_fit.map_or((0.0, 0.0), |f| (f.chi2, f.dof));
    let chi2_limit = if dof > 0.0 {
        crate::uq::law::chi2_quantile(dof, config.fit_level)
    } else {
        f64::INFINITY
    };
    (assessments, chi2, dof, chi2_limit)
}

/// (lowest, highest) of `speeds`; NaN without any [rad/s].
pub(crate) fn speed_range(speeds: impl Iterator<Item = f64>) -> (f64, f64) {
    speeds.fold((f64::NAN, f64::NAN), |(lo, hi), s| (lo.min(s), hi.max(s)))
}

/// Weighs the fits.
pub fn assess(window: &Window, fits: &[Fit], config: &DiagnosisConfig) -> Diagnosis {
    let (assessments, chi2, dof, chi2_limit) = weigh(fits, config);
    let after: Vec<&super::Observation> = window
        .observations
        .iter()
        .filter(|o| o.t >= window.onset)
        .collect();
    let speed_range = speed_range(after.iter().map(|o| o.speed));
    Diagnosis {
        onset: window.onset,
        time: window.observations.last().map_or(window.onset, |o| o.t),
        samples: after.len(),
        reference_samples: window.observations.len() - after.len(),
        speed_range,
        assessments,
        explained: chi2 <= chi2_limit,
        chi2,
        dof,
        chi2_limit,
    }
}

impl Assessment {
    /// What an operator reads: the hypothesis's label, and what it is of.
    pub fn label(&self) -> String {
        match &self.subject {
            Some(s) => format!("{} of {s}", self.hypothesis.label()),
            None => self.hypothesis.label().into(),
        }
    }
}

impl Diagnosis {
    /// The most probable hypothesis.
    pub fn most_probable(&self) -> Option<&Assessment> {
        self.assessments.first()
    }

    /// The hypotheses the data cannot tell apart from the best fitting one, most probable first.
    pub fn set(&self) -> Vec<Hypothesis> {
        self.assessments
            .iter()
            .filter(|a| a.in_set)
            .map(|a| a.hypothesis)
            .collect()
    }

    /// The probability of `h` [-].
    pub fn probability(&self, h: Hypothesis) -> f64 {
        self.assessments
            .iter()
            .find(|a| a.hypothesis == h)
            .map_or(0.0, |a| a.probability)
    }

    /// The assessment of `h`.
    pub fn of(&self, h: Hypothesis) -> Option<&Assessment> {
        self.assessments.iter().find(|a| a.hypothesis == h)
    }

    /// One line: the most probable cause with its size and interval, and the others the data
    /// cannot tell from it.
    pub fn summary(&self, interval: f64) -> String {
        let Some(top) = self.most_probable() else {
            return "no hypothesis".into();
        };
        let pct = |x: f64| format!("{:+.1} %", 100.0 * x);
        let one = |a: &Assessment| {
            format!(
                "{} {} ({:.0} %: {} to {}), probability {:.2}",
                a.label(),
                pct(a.size.value),
                100.0 * interval,
                pct(a.size.lower),
                pct(a.size.upper),
                a.probability
            )
        };
        let mut s = one(top);
        let others: Vec<String> = self
            .assessments
            .iter()
            .skip(1)
            .filter(|a| a.in_set)
            .map(|a| format!("{} {} ({:.2})", a.label(), pct(a.size.value), a.probability))
            .collect();
        if !others.is_empty() {
            s.push_str(&format!(
                "; the data cannot tell it from {}",
                others.join(", ")
            ));
        }
        if !self.explained {
            s.push_str(&format!(
                "; but it leaves more misfit than the noise (χ² {:.0} over {:.0}, limit {:.0}): another cause too, or the model is off at this size",
                self.chi2, self.dof, self.chi2_limit
            ));
        }
        s
    }
}
