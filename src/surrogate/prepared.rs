//! Builds that are made once and shared (docs/design.md §Fleet): a [`RotorBandBuilder`] keeps its
//! last few builds, each an immutable [`Prepared`] (the band table and the vector shape, behind
//! `Arc`s), so that every gearbox of one model — and every rebuild for parameters already built —
//! answers from the same memory instead of refitting. A [`BuilderSnapshot`] is what a builder
//! knows beyond its configuration (the refined grid and those builds), as plain numbers for the
//! surrogate cache on disk; [`RotorBandBuilder::restore`] checks every one of them on the way
//! back (a damaged or foreign snapshot is refused, with what is wrong, never trusted). Builds are
//! deterministic (every design is drawn from the configured seed), so a remembered build is the
//! build that would be made again.
//!
//! Pure: no files here; the cache file is `src/cli/surrogate_cache.rs`.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use serde::{Deserialize, Serialize};

use super::builder::{RotorBandBuilder, SpeedSurrogate, SurrogateError};
use super::rotor_model::{ParameterInterval, UncertainParameter};
use super::table::{BandPoint, BandTable};
use crate::detection::shape::{ShapeParts, VectorShape};

/// How many builds a builder remembers (the configured one, the node's, a few parameter
/// updates) [-].
pub const REMEMBERED: usize = 4;

/// One build, shared: the surrogate and the vector shape on its grid (None if it could not be
/// formed).
#[derive(Debug, Clone)]
pub struct Prepared {
    pub surrogate: Arc<SpeedSurrogate>,
    pub shape: Option<Arc<VectorShape>>,
}

/// The parameters of a build as exact bits: (nominal, deviation) of the three scales and the
/// excitation.
type Key = [u64; 8];

fn key(parameters: &[ParameterInterval; 3], excitation: &ParameterInterval) -> Key {
    let mut k = [0; 8];
    for (i, p) in parameters
        .iter()
        .chain(std::iter::once(excitation))
        .enumerate()
    {
        k[2 * i] = p.nominal.to_bits();
        k[2 * i + 1] = p.deviation.to_bits();
    }
    k
}

/// The remembered builds, newest last; the lock on `building` makes a second caller of the same
/// parameters wait for the first build instead of repeating it.
#[derive(Default)]
pub(super) struct Memo {
    builds: Mutex<VecDeque<(Key, Prepared)>>,
    building: Mutex<()>,
}

impl Memo {
    fn get(&self, k: &Key) -> Option<Prepared> {
        let b = self.builds.lock().unwrap_or_else(|e| e.into_inner());
        b.iter().find(|(kk, _)| kk == k).map(|(_, p)| p.clone())
    }

    fn put(&self, k: Key, p: Prepared) {
        let mut b = self.builds.lock().unwrap_or_else(|e| e.into_inner());
        b.retain(|(kk, _)| *kk != k);
        b.push_back((k, p));
        while b.len() > REMEMBERED {
            b.pop_front();
        }
    }

    pub(super) fn clear(&self) {
        self.builds
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clear();
    }

    fn all(&self) -> Vec<Prepared> {
        let b = self.builds.lock().unwrap_or_else(|e| e.into_inner());
        b.iter().map(|(_, p)| p.clone()).collect()
    }
}

impl RotorBandBuilder {
    /// The build for `parameters` and `excitation`: remembered, or made now (the surrogate, then
    /// the vector shape on its grid, whose points are factorized by then) and remembered.
    pub fn prepare(
        &self,
        parameters: &[ParameterInterval; 3],
        excitation: &ParameterInterval,
    ) -> Result<Prepared, SurrogateError> {
        let k = key(parameters, excitation);
        if let Some(p) = self.memo().get(&k) {
            return Ok(p);
        }
        let _one_at_a_time = self
            .memo()
            .building
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        if let Some(p) = self.memo().get(&k) {
            return Ok(p);
        }
        let surrogate = self.build_with_excitation(parameters, excitation)?;
        let shape = self
            .vector_shape(
                &surrogate.parameters,
                surrogate.excitation.nominal,
                surrogate.table.speeds(),
            )
            .ok()
            .flatten()
            .map(Arc::new);
        let p = Prepared {
            surrogate: Arc::new(surrogate),
            shape,
        };
        self.memo().put(k, p.clone());
        Ok(p)
    }

    /// What this builder knows beyond its configuration: the refined grid and the remembered
    /// builds.
    pub fn snapshot(&self) -> BuilderSnapshot {
        BuilderSnapshot {
            base_grid: self.base_grid().to_vec(),
            builds: self.memo().all().iter().map(BuildSnapshot::of).collect(),
        }
    }

    /// Takes `snap` in place of the first build: its grid becomes the base grid, its builds are
    /// remembered. Every number is checked first (a grid of increasing finite speeds inside the
    /// configured range; tables, shapes and intervals a build could have made with this
    /// builder's bounds); on any error nothing changes.
    pub fn restore(&mut self, snap: BuilderSnapshot) -> Result<(), String> {
        let (lo, hi) = self.options().speed_range;
        let g = &snap.base_grid;
        if g.len() < 2 || !g.windows(2).all(|w| w[0].is_finite() && w[1] > w[0]) {
            return Err(format!("base grid: {} speeds, not increasing", g.len()));
        }
        let tol = 1e-9 * hi;
        if (g[0] - lo).abs() > tol || (g[g.len() - 1] - hi).abs() > tol {
            return Err(format!(
                "base grid {}–{} rad/s: the configured range is {lo}–{hi} rad/s",
                g[0],
                g[g.len() - 1]
            ));
        }
        let kind = self.kind();
        let builds = snap
            .builds
            .into_iter()
            .enumerate()
            .map(|(i, b)| b.into_prepared(kind).map_err(|e| format!("build {i}: {e}")))
            .collect::<Result<Vec<_>, _>>()?;
        self.set_base_grid(snap.base_grid);
        self.memo().clear();
        for p in builds {
            let k = key(&p.surrogate.parameters, &p.surrogate.excitation);
            self.memo().put(k, p);
        }
        Ok(())
    }
}

/// A builder's refined grid and remembered builds, as numbers (serde).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BuilderSnapshot {
    /// Where every build starts [rad/s].
    pub base_grid: Vec<f64>,
    pub builds: Vec<BuildSnapshot>,
}

/// One build as numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BuildSnapshot {
    /// (nominal, deviation) of mesh stiffness, bearing stiffness, bearing damping [-].
    pub parameters: [(f64, f64); 3],
    /// (nominal, deviation) of the excitation factor [-].
    pub excitation: (f64, f64),
    /// Grid speeds [rad/s].
    pub speeds: Vec<f64>,
    /// (mean, std, lower, upper) at each grid speed [m, or the sensed quantity's unit].
    pub bands: Vec<[f64; 4]>,
    pub converged: bool,
    /// [-]
    pub worst_error: f64,
    pub evaluations: usize,
    pub shape: Option<ShapeParts>,
}

impl BuildSnapshot {
    fn of(p: &Prepared) -> Self {
        let s = &p.surrogate;
        BuildSnapshot {
            parameters: s.parameters.map(|p| (p.nominal, p.deviation)),
            excitation: (s.excitation.nominal, s.excitation.deviation),
            speeds: s.table.speeds().to_vec(),
            bands: s
                .table
                .points()
                .iter()
                .map(|b| [b.mean, b.std, b.lower, b.upper])
                .collect(),
            converged: s.converged,
            worst_error: s.worst_error,
            evaluations: s.evaluations,
            shape: p.shape.as_ref().map(|s| s.to_parts()),
        }
    }

    fn into_prepared(self, kind: crate::uq::BoundKind) -> Result<Prepared, String> {
        let iv = |parameter, (nominal, deviation): (f64, f64)| {
            if nominal.is_finite() && nominal > 0.0 && (0.0..1.0).contains(&deviation) {
                Ok(ParameterInterval {
                    parameter,
                    nominal,
                    deviation,
                })
            } else {
                Err(format!(
                    "{}: scale {nominal}, deviation {deviation}",
                    parameter.name()
                ))
            }
        };
        let [m, k, c] = self.parameters;
        let parameters = [
            iv(UncertainParameter::MeshStiffness, m)?,
            iv(UncertainParameter::BearingStiffness, k)?,
            iv(UncertainParameter::BearingDamping, c)?,
        ];
        let excitation = iv(UncertainParameter::Excitation, self.excitation)?;
        if !(self.worst_error.is_finite() && self.worst_error >= 0.0) {
            return Err(format!("worst error = {}", self.worst_error));
        }
        let bands = self
            .bands
            .iter()
            .map(|&[mean, std, lower, upper]| BandPoint {
                mean,
                std,
                lower,
                upper,
            })
            .collect();
        let table = BandTable::new(self.speeds, bands, kind).map_err(|e| e.to_string())?;
        let shape = match self.shape {
            Some(s) => Some(Arc::new(VectorShape::from_parts(s)?)),
            None => None,
        };
        Ok(Prepared {
            surrogate: Arc::new(SpeedSurrogate {
                table,
                parameters,
                excitation,
                converged: self.converged,
                worst_error: self.worst_error,
                evaluations: self.evaluations,
            }),
            shape,
        })
    }
}
