//! The work and memory an input may ask for, in one place. A configuration (or a recording) that
//! passes every range check can still ask for a petabyte or a century; validation estimates what
//! it implies before anything is allocated and refuses what exceeds these budgets, with the field,
//! the value, the estimate and the limit in the message.
//!
//! Each limit is far above what the paper's system and the tests use, and says why it sits where
//! it does. The estimates are upper bounds computed in floating point, so an absurd value
//! (a segment of 1e300 mm, degree 10⁶) is refused rather than overflowing the count.

use super::model::{ContactNodes, ModelConfig, ShaftConfig, ShaftName};
use super::surrogate::{BoundsConfig, RemedyConfig, SurrogateConfig};
use super::ConfigError;

/// Deepest nesting of a YAML text, checked before it is parsed (defined beside the scanner, in
/// `ros_args`, the bottom layer: parameter files and `-p` values are measured too).
pub use crate::ros_args::yaml_depth::MAX_YAML_DEPTH;

/// Most degrees of freedom of the rotor model. The model assembles dense ndof × ndof matrices:
/// measured peak memory at 2142 DOF (a mesh ten times finer than the built-in 354) 0.34 GB for
/// `response` and 0.60 GB for a surrogate build (`replay`), 4.3 GB for `response` at ~8500 DOF —
/// up to ~130 bytes × ndof², so 4000 DOF keeps the heaviest use near 2 GB.
pub const MAX_MODEL_DOF: f64 = 4000.0;

/// Most speeds of a response sweep (`response.*_range_rpm.count`): one sparse solve each; the
/// built-in operating range has 1451.
pub const MAX_SWEEP_SPEEDS: usize = 100_000;

/// Most grid speeds of a surrogate (`surrogate.max_count`): each keeps a factorization of the
/// nominal system and a PCE; the built-in surrogate stops at 400.
pub const MAX_GRID_SPEEDS: usize = 5000;

/// Most terms of one PCE: C(d + 3, 3) in the three uncertain scales. The remedy's highest degree,
/// 16, has 969; the design matrix is samples × terms and its QR costs samples × terms².
pub const MAX_PCE_TERMS: f64 = 1000.0;

/// Most model evaluations (experimental-design points) of one PCE, per grid speed: the built-in
/// degree 6 at 3× oversampling takes 252.
pub const MAX_PCE_SAMPLES: f64 = 50_000.0;

/// Most entries of one PCE's design matrix, samples × terms (8 bytes each: 80 MB).
pub const MAX_DESIGN_ENTRIES: f64 = 1e7;

/// Most Latin-hypercube draws of the PCE per speed for quantile bounds (the example in
/// config/default.yaml uses 4000).
pub const MAX_QUANTILE_DRAWS: usize = 10_000_000;

/// Most values of the surrogate evaluated at once for quantile bounds: draws × the speeds of one
/// batch (at most `surrogate.max_count`), 8 bytes each (400 MB).
pub const MAX_DRAW_VALUES: f64 = 5e7;

/// Most monitored channels (`tracking.channels`): each builds and serves its own surrogate (the
/// built-in configuration has 2).
pub const MAX_CHANNELS: usize = 16;

/// Longest duration any setting may name (timeouts, delays, periods): one day [s]. A longer one
/// is a typo, and one beyond ~1e19 s does not even fit a `Duration`.
pub const MAX_DURATION_S: f64 = 86_400.0;

/// Most ensemble walkers of the calibration's sampler.
pub const MAX_WALKERS: usize = 1024;
/// Most sampler steps.
pub const MAX_STEPS: usize = 1_000_000;
/// Most likelihood evaluations of one calibration, walkers × steps (the built-in 32 × 3000 is
/// 96 000; each evaluation is a PCE or a low-rank solve per bin).
pub const MAX_EVALUATIONS: usize = 20_000_000;
/// Most posterior draws kept (each makes a band evaluation).
pub const MAX_POSTERIOR_DRAWS: usize = 100_000;
/// Most speed bins of the likelihood.
pub const MAX_BINS: usize = 2000;

/// Largest uncompressed MCAP chunk read into memory: 1 GiB (the `mcap` crate writes 1 MiB
/// chunks) [bytes].
pub const MAX_MCAP_CHUNK_BYTES: u64 = 1 << 30;

/// Largest expansion of a zstd stream: a block holds at most 128 KiB and takes at least 4 bytes
/// (an RLE block: 3-byte header, 1 byte), so 32 768×; a chunk that claims more is damaged.
/// Zeros compress about 20 000-fold (1 MB to 51 bytes at level 3), so a tighter ratio, 64× say,
/// would refuse the recording of a flat-lined sensor.
pub const MAX_ZSTD_EXPANSION: u64 = 32_768;

/// A value as a message shows it: plain, or in exponent form when it is huge or tiny (1e300, not
/// three hundred digits).
pub fn show(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e15).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// Refuses a duration setting outside (0, one day], or [0, one day] when `zero_ok` [s].
pub fn check_duration(field: &str, value: f64, zero_ok: bool) -> Result<(), ConfigError> {
    let low_ok = if zero_ok { value >= 0.0 } else { value > 0.0 };
    if value.is_finite() && low_ok && value <= MAX_DURATION_S {
        return Ok(());
    }
    let lo = if zero_ok { "[0" } else { "(0" };
    Err(ConfigError::invalid(
        field,
        show(value),
        format!("must be in {lo}, {MAX_DURATION_S}] s (the budget of any duration: one day)"),
    ))
}

/// Nodes of one shaft's mesh, at most: one per element plus one, and one more element per
/// required position (helix centres, bearings, the monitored point) that splits an interval.
/// Returns the count and, for the blame, the segment needing most elements and that number.
fn shaft_nodes(m: &ModelConfig, name: ShaftName, s: &ShaftConfig) -> (f64, Option<(usize, f64)>) {
    let mut required = m.bearings.iter().filter(|b| b.shaft == name).count();
    if m.mesh.contact_nodes == ContactNodes::HelixCentres {
        required += 2;
    }
    if m.monitored.shaft == name {
        required += 1;
    }
    let mut worst: Option<(usize, f64)> = None;
    let mut elements = 0.0;
    for (i, &l) in s.lengths_mm.iter().enumerate() {
        let e = (l / m.max_element_length_mm).ceil().max(1.0);
        elements += e;
        if worst.is_none_or(|(_, w)| e > w) {
            worst = Some((i, e));
        }
    }
    (elements + required as f64 + 1.0, worst)
}

/// Refuses a model whose mesh would exceed [`MAX_MODEL_DOF`]; blames the one segment that needs
/// most of the elements if there is one, else `max_element_length_mm`. Call after the range
/// checks (positive, finite lengths).
pub fn check_model(m: &ModelConfig) -> Result<(), ConfigError> {
    let (np, wp) = shaft_nodes(m, ShaftName::Pinion, &m.pinion);
    let (ng, wg) = shaft_nodes(m, ShaftName::Gear, &m.gear);
    let dof = 6.0 * (np + ng);
    if dof <= MAX_MODEL_DOF {
        return Ok(());
    }
    let limit = format!(
        "the model would have about {dof:.3e} DOF, above the budget of {MAX_MODEL_DOF} \
         (dense ndof × ndof matrices: ~130 bytes × ndof² of memory)"
    );
    let worst = [("pinion", wp), ("gear", wg)]
        .into_iter()
        .filter_map(|(s, w)| w.map(|(i, e)| (s, i, e)))
        .max_by(|a, b| a.2.total_cmp(&b.2));
    match worst {
        Some((shaft, i, e)) if 6.0 * e > 0.5 * dof => {
            let l = m
                .shaft(if shaft == "pinion" {
                    ShaftName::Pinion
                } else {
                    ShaftName::Gear
                })
                .lengths_mm[i];
            Err(ConfigError::invalid(
                format!("model.{shaft}.lengths_mm[{i}]"),
                show(l),
                format!(
                    "at max_element_length_mm = {} this segment alone needs {e:.3e} elements: \
                     {limit}",
                    m.max_element_length_mm
                ),
            ))
        }
        _ => Err(ConfigError::invalid(
            "model.max_element_length_mm",
            show(m.max_element_length_mm),
            format!("{limit}; use a longer element"),
        )),
    }
}

/// Terms of a total-degree PCE of `degree` in the three uncertain scales, C(d + 3, 3), in
/// floating point (no overflow for any degree).
pub fn pce_terms(degree: usize) -> f64 {
    let d = degree as f64;
    (d + 1.0) * (d + 2.0) * (d + 3.0) / 6.0
}

/// Refuses a PCE of `degree` with `oversampling` whose basis, design or design matrix exceed
/// the budgets; `degree_field` names where the degree comes from.
fn check_pce(degree_field: &str, degree: usize, oversampling: f64) -> Result<(), ConfigError> {
    let terms = pce_terms(degree);
    if terms > MAX_PCE_TERMS {
        return Err(ConfigError::invalid(
            degree_field,
            degree,
            format!(
                "C({degree} + 3, 3) = {terms:.3e} PCE terms in the three scales, above the budget \
                 of {MAX_PCE_TERMS} (degree ≤ 16)"
            ),
        ));
    }
    let samples = (oversampling * terms).ceil();
    if samples > MAX_PCE_SAMPLES || samples * terms > MAX_DESIGN_ENTRIES {
        return Err(ConfigError::invalid(
            "surrogate.oversampling",
            show(oversampling),
            format!(
                "{samples:.3e} PCE samples × {terms} terms (degree {degree}) per speed, above the \
                 budget of {MAX_PCE_SAMPLES} samples and {MAX_DESIGN_ENTRIES:e} design-matrix \
                 entries"
            ),
        ));
    }
    Ok(())
}

/// Refuses a surrogate section whose grid, PCEs or quantile draws exceed the budgets. Call after
/// the range checks.
pub fn check_surrogate(s: &SurrogateConfig) -> Result<(), ConfigError> {
    if s.max_count > MAX_GRID_SPEEDS {
        return Err(ConfigError::invalid(
            "surrogate.max_count",
            s.max_count,
            format!("above the budget of {MAX_GRID_SPEEDS} grid speeds"),
        ));
    }
    check_pce("surrogate.degree", s.degree, s.oversampling)?;
    if let RemedyConfig::ReciprocalSquare { max_degree, .. } = s.remedy {
        // The remedy fits up to max_degree with at least 3× oversampling.
        check_pce(
            "surrogate.remedy.reciprocal_square.max_degree",
            max_degree,
            s.oversampling.max(3.0),
        )?;
    }
    if let BoundsConfig::Quantile { draws, .. } = s.bounds {
        let field = "surrogate.bounds.quantile.draws";
        if draws > MAX_QUANTILE_DRAWS {
            return Err(ConfigError::invalid(
                field,
                draws,
                format!("above the budget of {MAX_QUANTILE_DRAWS} draws per speed"),
            ));
        }
        let values = draws as f64 * s.max_count as f64;
        if values > MAX_DRAW_VALUES {
            return Err(ConfigError::invalid(
                field,
                draws,
                format!(
                    "draws × surrogate.max_count = {draws} × {} = {values:.3e} surrogate values \
                     evaluated at once, above the budget of {MAX_DRAW_VALUES:e}",
                    s.max_count
                ),
            ));
        }
    }
    Ok(())
}

/// Refuses a speed count of a response sweep above [`MAX_SWEEP_SPEEDS`].
pub fn check_sweep(field: &str, count: usize) -> Result<(), ConfigError> {
    if count > MAX_SWEEP_SPEEDS {
        return Err(ConfigError::invalid(
            field,
            count,
            format!("above the budget of {MAX_SWEEP_SPEEDS} speeds per sweep"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_bound_the_built_in_system() {
        let cfg = crate::config::Config::default_builtin();
        let (np, _) = shaft_nodes(&cfg.model, ShaftName::Pinion, &cfg.model.pinion);
        let (ng, _) = shaft_nodes(&cfg.model, ShaftName::Gear, &cfg.model.gear);
        // 354 DOF in the model (59 nodes); the estimate is an upper bound, and close.
        let dof = 6.0 * (np + ng);
        assert!((354.0..=400.0).contains(&dof), "{dof}");
        assert_eq!(pce_terms(6), 84.0);
        assert_eq!(pce_terms(16), 969.0);
        assert!(pce_terms(usize::MAX).is_finite());
    }
}
