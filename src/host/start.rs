//! What a gearbox starts with before its surrogate is built ([`Start`], [`prepare`]), and what every
//! gearbox of a process shares ([`Host`]: the participant, the types in use, the worker pool).

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use ros2_client::Context;

use super::dds::NodeError;
use super::type_description::TypesInUse;
use crate::node::band::BandModelBuilder;
use crate::node::clock::{NodeClock, TimeSource};
use crate::node::journal::{Journal, Recovered};
use crate::node::launch::Launch;
use crate::node::pool::WorkerPool;
use crate::security::Resolved;

/// The worker threads of one node run on its own (rebuilds, calibrations, diagnoses of every
/// channel) [-].
pub const NODE_WORKERS: usize = 2;

/// What every node of a process shares: one DDS participant, the types its endpoints use, and
/// the worker pool (docs/design.md §Fleet).
#[derive(Clone)]
pub struct Host {
    pub ctx: Context,
    pub types: TypesInUse,
    pub pool: Arc<WorkerPool>,
}

/// What the node starts with, beside the surrogate.
pub(crate) struct Start {
    pub launch: Launch,
    pub builder: Arc<dyn BandModelBuilder>,
    pub started: Instant,
    pub t0: Instant,
    pub clock: NodeClock,
    pub journal: Option<Journal>,
    pub recovered: Option<Recovered>,
    /// DDS Security as resolved before anything was built.
    pub security: Resolved,
    /// Where its rebuilds, calibrations and diagnoses run.
    pub pool: Arc<WorkerPool>,
}

/// Everything a node needs before its surrogate is built: DDS Security resolved first (an
/// enforced enclave that is missing stops the node before the build, naming what is missing),
/// its clock, and its alarm journal, opened first (a journal that cannot be written is an
/// error before anything is built; a latch held when the node last stopped is held again from
/// the first message on).
pub(crate) fn prepare(
    launch: Launch,
    builder: Arc<dyn BandModelBuilder>,
    pool: Arc<WorkerPool>,
) -> Result<Start, NodeError> {
    let security = crate::security::resolve(&launch.security, cfg!(feature = "security"))
        .map_err(|e| NodeError::Security(e.to_string()))?;
    let settings = &launch.settings;
    let clock = NodeClock::new(
        if settings.use_sim_time {
            TimeSource::Simulated
        } else {
            TimeSource::System
        },
        0.0,
    );
    let (journal, recovered) = if settings.journal_file.is_empty() {
        (None, None)
    } else {
        let (j, r) =
            Journal::open(Path::new(&settings.journal_file)).map_err(NodeError::Journal)?;
        (Some(j), Some(r))
    };
    Ok(Start {
        launch,
        builder,
        started: Instant::now(),
        t0: Instant::now(),
        clock,
        journal,
        recovered,
        security,
        pool,
    })
}
