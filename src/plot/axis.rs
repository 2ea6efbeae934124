//! Axis ticks chosen for the reader: at least four labelled ticks on every axis, whatever its range.
//!
//! `plotters` puts log-axis ticks at powers of ten only, so a log axis spanning less than a decade
//! (the response of Fig. 8, 1.11–1.32 µm) gets one label or none. Here a log axis over less than a
//! decade takes the ticks a linear axis would (1.15, 1.20, 1.25, 1.30 — still drawn on the log
//! scale), and one over more than a decade takes 1-2-5 (or 1…9) multiples of each decade until four
//! fall inside. Labels are the shortest decimal that tells neighbouring ticks apart.

use plotters::coord::combinators::{IntoLogRange, LogCoord};
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;

/// The fewest labelled ticks an axis gets.
pub const MIN_TICKS: usize = 4;

/// "Nice" ticks (1, 2, 2.5 or 5 × 10ᵏ apart) inside `[lo, hi]`: the widest spacing that gives at
/// least `min` of them.
pub fn linear_ticks(lo: f64, hi: f64, min: usize) -> Vec<f64> {
    let (lo, hi) = ordered(lo, hi);
    let span = hi - lo;
    if span.is_nan() || span <= 0.0 || !span.is_finite() {
        return vec![lo];
    }
    let min = min.max(2);
    // Start from a spacing a little coarser than span/min and refine through 5, 2.5, 2, 1 × 10ᵏ.
    let mut decade = 10f64.powf((span / min as f64).log10().ceil() + 1.0);
    for _ in 0..40 {
        for m in [5.0, 2.5, 2.0, 1.0] {
            let step = m * decade / 10.0;
            let ticks = ticks_with_step(lo, hi, step);
            if ticks.len() >= min {
                return ticks;
            }
        }
        decade /= 10.0;
    }
    vec![lo, hi]
}

/// Multiples of `step` inside `[lo, hi]` (with a tolerance of 10⁻⁹ step at the ends).
fn ticks_with_step(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    if last < first || last - first > 10_000 {
        return Vec::new();
    }
    (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            // 0.30000000000000004 → 0.3: round to the step's own precision.
            let digits = decimals_for(step) as i32 + 1;
            let scale = 10f64.powi(digits);
            (v * scale).round() / scale
        })
        .collect()
}

/// Ticks of a logarithmic axis over `[lo, hi]`, `0 < lo < hi`: linear ticks below a decade, else
/// the multiples {1}, {1, 2, 5}, {1, 2, 3, 5}, {1, …, 9} of each decade, the first set that puts at
/// least [`MIN_TICKS`] inside (and not more than about a dozen per label row).
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (lo, hi) = ordered(lo, hi);
    if lo.is_nan() || lo <= 0.0 || !hi.is_finite() || hi <= lo {
        return linear_ticks(lo, hi, MIN_TICKS);
    }
    if hi / lo < 10.0 {
        return linear_ticks(lo, hi, MIN_TICKS)
            .into_iter()
            .filter(|&v| v > 0.0)
            .collect();
    }
    let sets: [&[f64]; 4] = [
        &[1.0],
        &[1.0, 2.0, 5.0],
        &[1.0, 2.0, 3.0, 5.0],
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
    ];
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let mut best = Vec::new();
    for set in sets {
        let ticks: Vec<f64> = (k0..=k1)
            .flat_map(|k| set.iter().map(move |m| m * 10f64.powi(k)))
            .map(|v| round_significant(v, 6))
            .filter(|&v| v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12))
            .collect();
        let enough = ticks.len() >= MIN_TICKS;
        best = ticks;
        if enough {
            break;
        }
    }
    best
}

/// Labels for a set of ticks: each the shortest decimal (or, far from 1, scientific notation) that
/// tells it from its neighbours.
pub fn labels(ticks: &[f64]) -> Vec<String> {
    ticks.iter().map(|&v| label(v, ticks)).collect()
}

/// The label of `v` among `ticks` (see [`labels`]).
pub fn label(v: f64, ticks: &[f64]) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.3e}");
        return trim_scientific(&s);
    }
    // Enough decimals to separate the closest pair of ticks, and v's own significant digits.
    let gap = ticks
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|g| *g > 0.0)
        .fold(f64::INFINITY, f64::min);
    let from_gap = if gap.is_finite() {
        decimals_for(gap)
    } else {
        0
    };
    let own = decimals_for_value(v);
    let d = from_gap.max(own).min(9);
    trim_zeros(&format!("{v:.d$}"))
}

/// Decimals needed to write a spacing `step` exactly when it is 1, 2, 2.5 or 5 × 10ᵏ.
fn decimals_for(step: f64) -> usize {
    let mut d = 0usize;
    let mut s = step.abs();
    while d < 12 && (s - s.round()).abs() > 1e-9 * s.max(1.0) {
        s *= 10.0;
        d += 1;
    }
    d
}

/// Decimals of a tick value's own significant digits (at most six significant).
fn decimals_for_value(v: f64) -> usize {
    decimals_for(round_significant(v, 6))
}

fn round_significant(v: f64, digits: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let k = digits - 1 - v.abs().log10().floor() as i32;
    let scale = 10f64.powi(k);
    (v * scale).round() / scale
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

fn trim_scientific(s: &str) -> String {
    match s.split_once('e') {
        Some((m, e)) => format!("{}e{e}", trim_zeros(m)),
        None => s.to_string(),
    }
}

fn ordered(a: f64, b: f64) -> (f64, f64) {
    if a <= b {
        (a, b)
    } else {
        (b, a)
    }
}

/// A coordinate that draws its ticks where [`linear_ticks`] / [`log_ticks`] put them and labels
/// them with [`labels`]: plotters' own key points and its `Debug` labels are not used.
#[derive(Debug, Clone)]
pub struct Ticked<R> {
    inner: R,
    ticks: Vec<f64>,
}

impl<R> Ticked<R> {
    /// The ticks drawn.
    pub fn ticks(&self) -> &[f64] {
        &self.ticks
    }
}

/// A linear axis over `[lo, hi]` with at least `min` ticks.
pub fn linear(lo: f64, hi: f64, min: usize) -> Ticked<RangedCoordf64> {
    Ticked {
        inner: (lo..hi).into(),
        ticks: linear_ticks(lo, hi, min),
    }
}

/// A logarithmic axis over `[lo, hi]`, `0 < lo < hi`, with at least [`MIN_TICKS`] ticks.
pub fn log(lo: f64, hi: f64) -> Ticked<LogCoord<f64>> {
    Ticked {
        inner: (lo..hi).log_scale().into(),
        ticks: log_ticks(lo, hi),
    }
}

impl<R: Ranged<ValueType = f64>> Ranged for Ticked<R> {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        // Bold (labelled) points only; no light grid lines in between.
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }

    fn axis_pixel_range(&self, limit: (i32, i32)) -> std::ops::Range<i32> {
        self.inner.axis_pixel_range(limit)
    }
}

impl<R: Ranged<ValueType = f64>> ValueFormatter<f64> for Ticked<R> {
    fn format_ext(&self, value: &f64) -> String {
        label(*value, &self.ticks)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn narrow_log_range_gets_linear_ticks() {
        let t = log_ticks(1.11 / 1.3, 1.32 * 1.3);
        assert!(t.len() >= MIN_TICKS, "{t:?}");
        let t = log_ticks(1.11, 1.32);
        assert!(t.len() >= MIN_TICKS, "{t:?}");
        assert!(t.iter().all(|&v| (1.11..=1.32).contains(&v)), "{t:?}");
    }

    #[test]
    fn wide_log_range_gets_decades() {
        let t = log_ticks(0.013, 170.0);
        assert!(
            t.contains(&0.1) && t.contains(&1.0) && t.contains(&10.0),
            "{t:?}"
        );
        let t = log_ticks(1.5, 16.0);
        assert!(t.len() >= MIN_TICKS, "{t:?}");
    }

    #[test]
    fn labels_tell_neighbours_apart() {
        let t = linear_ticks(1.11, 1.32, 4);
        let l = labels(&t);
        let mut u = l.clone();
        u.dedup();
        assert_eq!(u.len(), l.len(), "{l:?}");
        assert_eq!(labels(&[0.5, 1.0, 2.0]), ["0.5", "1", "2"]);
        assert_eq!(labels(&[1e-6, 1e-5]), ["1e-6", "1e-5"]);
    }
}
