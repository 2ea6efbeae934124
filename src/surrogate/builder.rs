//! The speed-indexed surrogate of the rotor: per-speed PCE bands of the monitored amplitude over a
//! refined speed grid (docs/design.md §Surrogate and node), and the builder that makes them from a
//! configuration.
//!
//! The expensive, parameter-free part — rotor, sparse pattern, one factorization of the nominal
//! system per grid speed — is done once by [`RotorBandBuilder::from_config`] and cached; a build
//! for new parameter intervals is PCE fits (one shared design, every speed a right-hand side)
//! plus the factorization of the few new midpoints the refinement asks for.
//!
//! Determinism: every batch draws its design from a fresh `StdRng` seeded with the configured
//! seed, so the band at a speed does not depend on which batch it was computed in — it equals
//! `build_pce` on that speed alone.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use rayon::prelude::*;

use super::bands::{bands_at, known_excitation, FitReport, RemedyOptions};
use super::grid::{linspace, refine, RefineError, RefineOptions};
use super::prepared::{BuilderSnapshot, Memo};
use super::rotor_model::{ParameterInterval, UncertainParameter};
use super::table::{BandPoint, BandTable, TableError};
use crate::config::surrogate::{BoundsConfig, FitConfig, RemedyConfig, SurrogateConfig};
use crate::config::tracking::ChannelConfig;
use crate::config::Config;
use crate::model::ModelError as RotorModelError;
use crate::response::rotor::{ChannelSetupError, RotorSetup};
use crate::response::sparse::SparseAssembly;
use crate::response::{Excitation, LowRankPoint, ParametricSystem, ResponseError};
use crate::sample::Quantity;
use crate::units;
use crate::uq::{BoundKind, DegreeChoice, OutputDomain, OutputTransform, PceOptions, UqError};

/// Which bounds a band carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BandBounds {
    /// Min/max of the PCE over the parameter box.
    Interval,
    /// Quantiles `lo`, `hi` of the PCE over `draws` Latin-hypercube draws.
    Quantile { lo: f64, hi: f64, draws: usize },
}

/// How a surrogate is built (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurrogateOptions {
    /// Lowest and highest speed covered [rad/s].
    pub speed_range: (f64, f64),
    /// Evenly spaced speeds the first grid has.
    pub initial_count: usize,
    /// Grid refinement.
    pub refine: RefineOptions,
    /// The per-speed PCE.
    pub pce: PceOptions,
    /// Which bounds.
    pub bounds: BandBounds,
    /// Seed of every design.
    pub seed: u64,
    /// The second fit of poorly fitted speeds; `None` keeps the first fit.
    pub remedy: Option<RemedyOptions>,
}

impl SurrogateOptions {
    /// The options of a (validated) `surrogate` config section.
    pub fn from_config(c: &SurrogateConfig) -> Self {
        let pce = PceOptions {
            degree: DegreeChoice::Fixed(c.degree),
            oversampling: c.oversampling,
            transform: match c.fit {
                FitConfig::Amplitude => OutputTransform::Identity,
                FitConfig::ReciprocalSquare => OutputTransform::ReciprocalSquare,
            },
            // Amplitudes: a negative sample is refused, a negative bound reported.
            domain: OutputDomain::NonNegative,
            ..PceOptions::default()
        };
        Self {
            speed_range: (
                units::rpm(c.speed_range_rpm.start),
                units::rpm(c.speed_range_rpm.stop),
            ),
            initial_count: c.initial_count,
            refine: RefineOptions {
                tolerance: c.tolerance,
                max_count: c.max_count,
            },
            pce,
            bounds: match c.bounds {
                BoundsConfig::Interval => BandBounds::Interval,
                BoundsConfig::Quantile { lo, hi, draws } => BandBounds::Quantile { lo, hi, draws },
            },
            seed: c.seed,
            remedy: match c.remedy {
                RemedyConfig::None => None,
                RemedyConfig::ReciprocalSquare {
                    loo_tolerance,
                    bound_tolerance,
                    max_degree,
                } => Some(RemedyOptions {
                    loo_tolerance,
                    bound_tolerance,
                    pce: PceOptions {
                        transform: OutputTransform::ReciprocalSquare,
                        oversampling: c.oversampling.max(3.0),
                        degree: DegreeChoice::ByCorrectedLoo { max: max_degree },
                        ..pce
                    },
                }),
            },
        }
    }

    fn kind(&self) -> BoundKind {
        match self.bounds {
            BandBounds::Interval => BoundKind::Interval,
            BandBounds::Quantile { lo, hi, .. } => BoundKind::Quantile { lo, hi },
        }
    }
}

/// Why a surrogate could not be built; each names what failed and with which value.
#[derive(Debug, thiserror::Error)]
pub enum SurrogateError {
    #[error("rotor model: {0}")]
    Model(#[from] RotorModelError),
    #[error("forced response: {0}")]
    Response(#[from] ResponseError),
    #[error("PCE: {0}")]
    Pce(#[from] UqError),
    #[error("band table: {0}")]
    Table(#[from] TableError),
    #[error(
        "the surrogate needs the three scales once each, in order, and the excitation; got {0:?}"
    )]
    Parameters(Vec<UncertainParameter>),
    #[error("excitation scale = {scale}, deviation = {deviation}: needs scale > 0 and 0 ≤ ξ < 1")]
    Excitation { scale: f64, deviation: f64 },
    #[error(transparent)]
    Channel(#[from] ChannelSetupError),
}

impl From<RefineError<SurrogateError>> for SurrogateError {
    fn from(e: RefineError<SurrogateError>) -> Self {
        match e {
            RefineError::Bands(e) => e,
            RefineError::Table(e) => e.into(),
        }
    }
}

/// A built surrogate: the band table and how it was made. Immutable; queries allocate nothing.
#[derive(Debug, Clone)]
pub struct SpeedSurrogate {
    /// The band at the grid speeds, interpolated between them.
    pub table: BandTable,
    /// The parameter intervals it was built for (mesh stiffness, bearing stiffness, damping).
    pub parameters: [ParameterInterval; 3],
    /// The excitation factor's interval.
    pub excitation: ParameterInterval,
    /// Every interval's midpoint met the tolerance (false: the size cap stopped refinement).
    pub converged: bool,
    /// The largest relative midpoint error left [-].
    pub worst_error: f64,
    /// Speeds whose PCE was fitted during the build.
    pub evaluations: usize,
}

impl SpeedSurrogate {
    /// The band at `speed` [rad/s]; `None` outside the grid.
    #[inline]
    pub fn query(&self, speed: f64) -> Option<BandPoint> {
        self.table.query(speed)
    }

    /// The kind of the bounds.
    pub fn kind(&self) -> BoundKind {
        self.table.kind()
    }
}

/// Factorized points of one load by speed (f64 bits of a positive speed sort like the speed).
type PointCache = Mutex<BTreeMap<u64, Arc<LowRankPoint>>>;

/// Builds [`SpeedSurrogate`]s of the configured rotor for any parameter intervals.
pub struct RotorBandBuilder {
    sys: ParametricSystem,
    excitation: Excitation,
    assembly: SparseAssembly,
    output_dof: usize,
    monitored_node: usize,
    /// What the sensor measures: the band is that of ωᵏ·|X|.
    quantity: Quantity,
    options: SurrogateOptions,
    /// The grid refined for the configured parameters: where every build starts.
    base_grid: Vec<f64>,
    /// Factorized points by speed (f64 bits of a positive speed sort like the speed).
    points: PointCache,
    /// A second load at the same frequency and its points (a channel's unbalance beside the
    /// configured load).
    extra: Option<(Excitation, PointCache)>,
    /// The configured intervals (the node's `uncertain` section).
    configured: [ParameterInterval; 3],
    /// The last few builds, shared (`src/surrogate/prepared.rs`).
    memo: Memo,
}

impl std::fmt::Debug for RotorBandBuilder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RotorBandBuilder")
            .field("ndof", &self.sys.ndof())
            .field("output_dof", &self.output_dof)
            .field("options", &self.options)
            .field("base_grid", &self.base_grid.len())
            .finish_non_exhaustive()
    }
}

/// The three intervals in the surrogate's order, from (scale, deviation) of each parameter.
pub fn intervals(
    mesh_stiffness: (f64, f64),
    bearing_stiffness: (f64, f64),
    bearing_damping: (f64, f64),
) -> [ParameterInterval; 3] {
    let iv = |parameter, (nominal, deviation): (f64, f64)| ParameterInterval {
        parameter,
        nominal,
        deviation,
    };
    [
        iv(UncertainParameter::MeshStiffness, mesh_stiffness),
        iv(UncertainParameter::BearingStiffness, bearing_stiffness),
        iv(UncertainParameter::BearingDamping, bearing_damping),
    ]
}

impl RotorBandBuilder {
    /// The rotor, load and monitored DOF of `cfg`, factorized over the initial grid of
    /// `cfg.surrogate`, with the grid refined for the intervals of `cfg.node.uncertain`.
    pub fn from_config(cfg: &Config) -> Result<Self, SurrogateError> {
        let mut b = Self::unbuilt(cfg)?;
        b.first_build()?;
        Ok(b)
    }

    /// As [`Self::from_config`], for the tracked channel `channel` of `cfg.tracking`: its order's
    /// load, its sensor's DOF and quantity.
    pub fn for_channel(cfg: &Config, channel: &ChannelConfig) -> Result<Self, SurrogateError> {
        let mut b = Self::channel_unbuilt(cfg, channel)?;
        b.first_build()?;
        Ok(b)
    }

    /// As [`Self::from_config`] from a snapshot of an earlier builder of the same configuration
    /// (`src/surrogate/prepared.rs`): nothing is factorized or fitted now. The outer error is
    /// the model's; the inner one says why the snapshot was refused.
    pub fn restored(
        cfg: &Config,
        snap: BuilderSnapshot,
    ) -> Result<Result<Self, String>, SurrogateError> {
        let mut b = Self::unbuilt(cfg)?;
        Ok(b.restore(snap).map(|()| b))
    }

    /// As [`Self::restored`], for the tracked channel `channel`.
    pub fn channel_restored(
        cfg: &Config,
        channel: &ChannelConfig,
        snap: BuilderSnapshot,
    ) -> Result<Result<Self, String>, SurrogateError> {
        let mut b = Self::channel_unbuilt(cfg, channel)?;
        Ok(b.restore(snap).map(|()| b))
    }

    fn unbuilt(cfg: &Config) -> Result<Self, SurrogateError> {
        let setup = RotorSetup::from_config(cfg)?;
        let node = setup.rotor.monitored.node;
        Self::with_setup(cfg, setup, node, Quantity::Displacement, None)
    }

    fn channel_unbuilt(cfg: &Config, channel: &ChannelConfig) -> Result<Self, SurrogateError> {
        let c = RotorSetup::for_channel(cfg, channel)?;
        Self::with_setup(cfg, c.setup, c.node, c.quantity, c.extra)
    }

    /// The build for the configured intervals from the initial grid, whose refined speeds become
    /// the base grid. It is not remembered: a build from the refined grid can differ from it.
    fn first_build(&mut self) -> Result<(), SurrogateError> {
        let first = self.build(&self.configured)?;
        self.base_grid = first.table.speeds().to_vec();
        Ok(())
    }

    pub(super) fn memo(&self) -> &Memo {
        &self.memo
    }

    pub(super) fn set_base_grid(&mut self, grid: Vec<f64>) {
        self.base_grid = grid;
    }

    /// The kind of bounds every build has.
    pub(super) fn kind(&self) -> BoundKind {
        self.options.kind()
    }

    /// The builder before its first build (the grid not yet refined).
    fn with_setup(
        cfg: &Config,
        setup: RotorSetup,
        monitored_node: usize,
        quantity: Quantity,
        extra: Option<Excitation>,
    ) -> Result<Self, SurrogateError> {
        let RotorSetup {
            system: sys,
            excitation,
            monitored_dof: output_dof,
            ..
        } = setup;
        let u = &cfg.node.uncertain;
        let configured = intervals(
            (u.mesh_stiffness.scale, u.mesh_stiffness.deviation),
            (u.bearing_stiffness.scale, u.bearing_stiffness.deviation),
            (u.bearing_damping.scale, u.bearing_damping.deviation),
        );
        let options = SurrogateOptions::from_config(&cfg.surrogate);
        let b = Self {
            assembly: SparseAssembly::new(&sys),
            sys,
            excitation,
            output_dof,
            monitored_node,
            quantity,
            options,
            base_grid: linspace(
                options.speed_range.0,
                options.speed_range.1,
                options.initial_count,
            ),
            points: Mutex::new(BTreeMap::new()),
            extra: extra.map(|e| (e, Mutex::new(BTreeMap::new()))),
            configured,
            memo: Memo::default(),
        };
        Ok(b)
    }

    /// The options in force.
    pub fn options(&self) -> &SurrogateOptions {
        &self.options
    }

    /// The intervals of the configuration.
    pub fn configured(&self) -> [ParameterInterval; 3] {
        self.configured
    }

    /// Global index of the monitored node.
    pub fn monitored_node(&self) -> usize {
        self.monitored_node
    }

    /// What the band is of: displacement, velocity or acceleration at the monitored DOF.
    pub fn quantity(&self) -> Quantity {
        self.quantity
    }

    /// The order of the load: ω/Ω [-].
    pub fn order(&self) -> f64 {
        self.excitation.frequency(&self.sys, 1.0)
    }

    /// The monitored DOF.
    pub fn output_dof(&self) -> usize {
        self.output_dof
    }

    /// The parametric system (for checks against the direct solver).
    pub fn system(&self) -> &ParametricSystem {
        &self.sys
    }

    /// The load case.
    pub fn excitation(&self) -> &Excitation {
        &self.excitation
    }

    /// The grid every build starts from [rad/s].
    pub fn base_grid(&self) -> &[f64] {
        &self.base_grid
    }

    /// Factorized points at `speeds` [rad/s], from the cache or factorized now (in parallel).
    pub fn points_at(&self, speeds: &[f64]) -> Result<Vec<Arc<LowRankPoint>>, SurrogateError> {
        self.cached_points(&self.excitation, &self.points, speeds)
    }

    /// The points of the second load at `speeds` [rad/s], if the channel has one.
    pub fn extra_points_at(
        &self,
        speeds: &[f64],
    ) -> Result<Option<Vec<Arc<LowRankPoint>>>, SurrogateError> {
        match &self.extra {
            Some((load, cache)) => Ok(Some(self.cached_points(load, cache, speeds)?)),
            None => Ok(None),
        }
    }

    fn cached_points(
        &self,
        load: &Excitation,
        points: &PointCache,
        speeds: &[f64],
    ) -> Result<Vec<Arc<LowRankPoint>>, SurrogateError> {
        let missing: Vec<f64> = {
            let cache = points.lock().unwrap_or_else(|e| e.into_inner());
            speeds
                .iter()
                .copied()
                .filter(|s| !cache.contains_key(&s.to_bits()))
                .collect()
        };
        let new = missing
            .par_iter()
            .map(|&s| {
                LowRankPoint::with_assembly(&self.sys, &self.assembly, load, s, &[self.output_dof])
                    .map(|p| (s.to_bits(), Arc::new(p)))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut cache = points.lock().unwrap_or_else(|e| e.into_inner());
        cache.extend(new);
        Ok(speeds.iter().map(|s| cache[&s.to_bits()].clone()).collect())
    }

    /// The PCE band at `speeds` [rad/s] for `parameters` and the known excitation, without
    /// interpolation.
    pub fn bands_at(
        &self,
        speeds: &[f64],
        parameters: &[ParameterInterval; 3],
    ) -> Result<Vec<BandPoint>, SurrogateError> {
        self.bands_with_excitation(speeds, parameters, &known_excitation())
    }

    /// As [`Self::bands_at`], for an uncertain excitation factor.
    pub fn bands_with_excitation(
        &self,
        speeds: &[f64],
        parameters: &[ParameterInterval; 3],
        excitation: &ParameterInterval,
    ) -> Result<Vec<BandPoint>, SurrogateError> {
        self.bands_with_report(speeds, parameters, excitation)
            .map(|(bands, _)| bands)
    }

    /// As [`Self::bands_with_excitation`], with how each speed was fitted (first fit or remedy).
    pub fn bands_with_report(
        &self,
        speeds: &[f64],
        parameters: &[ParameterInterval; 3],
        excitation: &ParameterInterval,
    ) -> Result<(Vec<BandPoint>, Vec<FitReport>), SurrogateError> {
        let points = self.points_at(speeds)?;
        let extra = self.extra_points_at(speeds)?;
        let factors: Vec<f64> = speeds
            .iter()
            .map(|&s| {
                self.quantity
                    .factor(self.excitation.frequency(&self.sys, s))
            })
            .collect();
        bands_at(
            &points,
            extra.as_deref(),
            self.sys.supports.len(),
            parameters,
            excitation,
            &factors,
            &self.options,
        )
    }

    /// A surrogate for `parameters` (mesh stiffness, bearing stiffness, bearing damping, in that
    /// order; `nominal` is the scale on the configured coefficients) with the configured load.
    pub fn build(
        &self,
        parameters: &[ParameterInterval; 3],
    ) -> Result<SpeedSurrogate, SurrogateError> {
        self.build_with_excitation(parameters, &known_excitation())
    }

    /// As [`Self::build`], with the excitation factor uniform on its interval.
    pub fn build_with_excitation(
        &self,
        parameters: &[ParameterInterval; 3],
        excitation: &ParameterInterval,
    ) -> Result<SpeedSurrogate, SurrogateError> {
        let order: Vec<UncertainParameter> = parameters.iter().map(|p| p.parameter).collect();
        if order != UncertainParameter::ALL
            || excitation.parameter != UncertainParameter::Excitation
        {
            let mut all = order;
            all.push(excitation.parameter);
            return Err(SurrogateError::Parameters(all));
        }
        let (s, xi) = (excitation.nominal, excitation.deviation);
        if !(s.is_finite() && s > 0.0 && (0.0..1.0).contains(&xi)) {
            return Err(SurrogateError::Excitation {
                scale: s,
                deviation: xi,
            });
        }
        let r = refine(
            &self.base_grid,
            self.options.kind(),
            self.options.refine,
            |speeds| self.bands_with_excitation(speeds, parameters, excitation),
        )?;
        Ok(SpeedSurrogate {
            table: r.table,
            parameters: *parameters,
            excitation: *excitation,
            converged: r.converged,
            worst_error: r.worst_error,
            evaluations: r.evaluations,
        })
    }
}
