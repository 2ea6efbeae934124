//! The rebuild worker: builds surrogates off the hot path, on the worker pool ([`super::pool`]),
//! and swaps them into the slot atomically; its jobs run one at a time. Jobs run in the order they were asked for, except that a new prior-band
//! request replaces one still waiting (bursts of parameter updates coalesce). A calibration runs
//! here too (seconds of MCMC), at low priority, while the old surrogate keeps answering.
//! Every surrogate swapped in gets the next id; a job that fails keeps the old one and says why.

use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use super::band::{
    BandModelBuilder, CalibrationJob, CalibrationReport, SurrogateSlot, UncertainParams,
};
use super::pool::WorkerPool;
use crate::calibration::StoredCalibration;

/// What the worker is asked to do.
#[derive(Clone)]
pub enum Job {
    /// The prior band for these parameters.
    Prior(UncertainParams),
    /// Calibrate on gathered data; serve the result if it is accepted.
    Calibrate(Box<CalibrationJob>),
    /// Serve a stored calibration (loaded from a file, or restored).
    Apply(Box<StoredCalibration>),
}

impl Job {
    fn name(&self) -> &'static str {
        match self {
            Job::Prior(_) => "prior band",
            Job::Calibrate(_) => "calibration",
            Job::Apply(_) => "stored calibration",
        }
    }

    /// The parameters of a prior-band job.
    fn prior_params(&self) -> Option<UncertainParams> {
        match self {
            Job::Prior(p) => Some(*p),
            _ => None,
        }
    }
}

/// What a job did, for whoever listens (the node's event loop).
#[derive(Debug, Clone)]
pub enum WorkerEvent {
    /// A prior band is in force.
    PriorBuilt { id: u64, params: UncertainParams },
    /// A calibrated band is in force: a new calibration (`report` set) or a stored one.
    Calibrated {
        id: u64,
        calibration_id: u64,
        stored: Box<StoredCalibration>,
        report: Option<Box<CalibrationReport>>,
    },
    /// A calibration ran and was refused; nothing changed.
    CalibrationRefused { report: Box<CalibrationReport> },
    /// A job failed; nothing changed. `prior` holds the parameters of a failed prior-band job, so
    /// that the node can take back the change that asked for it (docs/design.md §Data path).
    Failed {
        job: &'static str,
        reason: String,
        prior: Option<UncertainParams>,
    },
}

/// What the worker did so far.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RebuildStatus {
    /// Surrogates built and swapped in.
    pub builds: u64,
    /// Jobs that failed (the previous surrogate stayed).
    pub failures: u64,
    /// Prior-band requests merged into a later one before they were started.
    pub coalesced: u64,
    /// The reason of the last failure, cleared by the next success.
    pub last_error: Option<String>,
    /// Duration of the last job [s].
    pub last_duration: f64,
    /// The parameters of the prior band in force, if the band in force is a prior one.
    pub params: Option<UncertainParams>,
    /// The calibration in force (0: none, the prior band serves).
    pub calibration_id: u64,
    /// A job is running or waiting.
    pub busy: bool,
}

/// Receives the worker's events (on the worker thread: keep it short, e.g. send on a channel).
pub type Notify = Box<dyn Fn(WorkerEvent) + Send + Sync>;

struct Shared {
    queue: VecDeque<Job>,
    status: RebuildStatus,
    next_id: u64,
    stop: bool,
    /// A pool job is taking jobs off the queue.
    running: bool,
}

/// What a pool job of this worker needs.
struct Inner {
    builder: Arc<dyn BandModelBuilder>,
    slot: Arc<SurrogateSlot>,
    shared: Arc<(Mutex<Shared>, Condvar)>,
    notify: Option<Notify>,
}

/// The worker: its queue, and a job on the pool while the queue is not empty. Drop stops it
/// (after the job it is running).
pub struct Rebuilder {
    slot: Arc<SurrogateSlot>,
    shared: Arc<(Mutex<Shared>, Condvar)>,
    inner: Arc<Inner>,
    pool: Arc<WorkerPool>,
}

impl Rebuilder {
    /// Builds the prior band for `initial` synchronously (id 1) and starts the worker.
    pub fn start(
        builder: Arc<dyn BandModelBuilder>,
        initial: UncertainParams,
    ) -> Result<Self, String> {
        Self::start_with(builder, initial, None)
    }

    /// As [`Self::start`], with a listener for the events of later jobs, on a pool of its own
    /// (one thread).
    pub fn start_with(
        builder: Arc<dyn BandModelBuilder>,
        initial: UncertainParams,
        notify: Option<Notify>,
    ) -> Result<Self, String> {
        Self::start_in(&WorkerPool::new(1)?, builder, initial, notify)
    }

    /// As [`Self::start_with`], its jobs on `pool`.
    pub fn start_in(
        pool: &Arc<WorkerPool>,
        builder: Arc<dyn BandModelBuilder>,
        initial: UncertainParams,
        notify: Option<Notify>,
    ) -> Result<Self, String> {
        initial.validate().map_err(|e| e.to_string())?;
        let t0 = Instant::now();
        let first = builder.build(&initial, 1)?;
        let slot = Arc::new(SurrogateSlot::new(first));
        let status = RebuildStatus {
            builds: 1,
            last_duration: t0.elapsed().as_secs_f64(),
            params: Some(initial),
            ..Default::default()
        };
        let shared = Arc::new((
            Mutex::new(Shared {
                queue: VecDeque::new(),
                status,
                next_id: 2,
                stop: false,
                running: false,
            }),
            Condvar::new(),
        ));
        let inner = Arc::new(Inner {
            builder,
            slot: slot.clone(),
            shared: shared.clone(),
            notify,
        });
        Ok(Rebuilder {
            slot,
            shared,
            inner,
            pool: pool.clone(),
        })
    }

    pub fn slot(&self) -> Arc<SurrogateSlot> {
        self.slot.clone()
    }

    /// Asks for the prior band of `params`; returns at once.
    pub fn request(&self, params: UncertainParams) {
        self.submit(Job::Prior(params));
    }

    /// Queues `job`; returns at once. A prior-band job replaces one still waiting.
    pub fn submit(&self, job: Job) {
        let (m, cv) = &*self.shared;
        let mut s = m.lock().unwrap_or_else(|e| e.into_inner());
        if let Job::Prior(_) = job {
            if let Some(k) = s.queue.iter().position(|j| matches!(j, Job::Prior(_))) {
                s.queue.remove(k);
                s.status.coalesced += 1;
            }
        }
        s.queue.push_back(job);
        s.status.busy = true;
        if !s.running && !s.stop {
            s.running = true;
            let inner = self.inner.clone();
            self.pool.spawn(move || drain(&inner));
        }
        cv.notify_all();
    }

    pub fn status(&self) -> RebuildStatus {
        self.shared
            .0
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .status
            .clone()
    }

    /// Waits until no job is running or waiting, at most `timeout`; true if idle.
    pub fn wait_idle(&self, timeout: Duration) -> bool {
        let (m, cv) = &*self.shared;
        let g = m.lock().unwrap_or_else(|e| e.into_inner());
        let (g, _) = cv
            .wait_timeout_while(g, timeout, |s| s.status.busy)
            .unwrap_or_else(|e| e.into_inner());
        !g.status.busy
    }
}

impl Drop for Rebuilder {
    fn drop(&mut self) {
        let (m, cv) = &*self.shared;
        let mut s = m.lock().unwrap_or_else(|e| e.into_inner());
        s.stop = true;
        s.queue.clear();
        cv.notify_all();
        while s.running {
            s = cv.wait(s).unwrap_or_else(|e| e.into_inner());
        }
    }
}

/// Runs `job` on the calling thread (the offline replay's way): the new band, if any, is swapped
/// into `slot` as surrogate `id`; the event says what happened.
pub fn run_job(
    builder: &dyn BandModelBuilder,
    slot: &SurrogateSlot,
    job: Job,
    id: u64,
) -> WorkerEvent {
    let name = job.name();
    let prior = job.prior_params();
    match run(builder, slot, job, id) {
        Done::Swapped(ev, ..) | Done::Nothing(ev) => ev,
        Done::Failed(reason) => WorkerEvent::Failed {
            job: name,
            reason,
            prior,
        },
    }
}

/// The outcome of one job, before the status is updated.
enum Done {
    Swapped(WorkerEvent, Option<UncertainParams>, u64),
    Nothing(WorkerEvent),
    Failed(String),
}

fn run(builder: &dyn BandModelBuilder, slot: &SurrogateSlot, job: Job, id: u64) -> Done {
    let caught = |f: &mut dyn FnMut() -> Done| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
            .unwrap_or_else(|_| Done::Failed(format!("the {} panicked", job_name(&job))))
    };
    fn job_name(j: &Job) -> &'static str {
        j.name()
    }
    match &job {
        Job::Prior(params) => caught(&mut || {
            if let Err(e) = params.validate() {
                return Done::Failed(e.to_string());
            }
            match builder.build(params, id) {
                Ok(m) => {
                    slot.swap(m);
                    Done::Swapped(
                        WorkerEvent::PriorBuilt {
                            id,
                            params: *params,
                        },
                        Some(*params),
                        0,
                    )
                }
                Err(e) => Done::Failed(e),
            }
        }),
        // The calibration id is the surrogate id that first serves it: unique and increasing.
        Job::Apply(stored) => caught(&mut || match builder.build_calibrated(stored, id, id) {
            Ok(m) => {
                slot.swap(m);
                Done::Swapped(
                    WorkerEvent::Calibrated {
                        id,
                        calibration_id: id,
                        stored: stored.clone(),
                        report: None,
                    },
                    None,
                    id,
                )
            }
            Err(e) => Done::Failed(e),
        }),
        Job::Calibrate(data) => caught(&mut || {
            let report = match builder.calibrate(data) {
                Ok(r) => r,
                Err(e) => return Done::Failed(e),
            };
            if !report.refusals.is_empty() {
                return Done::Nothing(WorkerEvent::CalibrationRefused {
                    report: Box::new(report),
                });
            }
            match builder.build_calibrated(&report.stored, id, id) {
                Ok(m) => {
                    slot.swap(m);
                    Done::Swapped(
                        WorkerEvent::Calibrated {
                            id,
                            calibration_id: id,
                            stored: Box::new(report.stored.clone()),
                            report: Some(Box::new(report)),
                        },
                        None,
                        id,
                    )
                }
                Err(e) => Done::Failed(e),
            }
        }),
    }
}

/// The pool job of a worker: runs its jobs until the queue is empty (or the worker is dropped).
fn drain(inner: &Inner) {
    let (m, cv) = &*inner.shared;
    loop {
        let (job, id) = {
            let mut s = m.lock().unwrap_or_else(|e| e.into_inner());
            match (s.stop, s.queue.pop_front()) {
                (false, Some(j)) => (j, s.next_id),
                _ => {
                    s.running = false;
                    s.status.busy = false;
                    cv.notify_all();
                    return;
                }
            }
        };
        let name = job.name();
        let prior = job.prior_params();
        let t0 = Instant::now();
        let done = run(&*inner.builder, &inner.slot, job, id);
        let elapsed = t0.elapsed().as_secs_f64();
        let event = {
            let mut s = m.lock().unwrap_or_else(|e| e.into_inner());
            s.status.last_duration = elapsed;
            let event = match done {
                Done::Swapped(ev, params, cid) => {
                    s.next_id += 1;
                    s.status.builds += 1;
                    s.status.last_error = None;
                    s.status.params = params;
                    s.status.calibration_id = cid;
                    ev
                }
                Done::Nothing(ev) => {
                    if let WorkerEvent::CalibrationRefused { report } = &ev {
                        s.status.last_error = Some(format!(
                            "calibration refused: {}",
                            report.refusals.join("; ")
                        ));
                    }
                    ev
                }
                Done::Failed(reason) => {
                    s.status.failures += 1;
                    s.status.last_error = Some(format!("{name}: {reason}"));
                    WorkerEvent::Failed {
                        job: name,
                        reason,
                        prior,
                    }
                }
            };
            s.status.busy = !s.queue.is_empty();
            event
        };
        if let Some(n) = &inner.notify {
            n(event);
        }
        cv.notify_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::node::band::{Band, BandModel, BoundKind};
    use std::sync::atomic::{AtomicUsize, Ordering};

    struct Flat {
        id: u64,
        level: f64,
    }

    impl BandModel for Flat {
        fn id(&self) -> u64 {
            self.id
        }
        fn predict(&self, _speed: f64) -> Band {
            Band {
                mean: self.level,
                std: 0.0,
                lower: self.level,
                upper: self.level,
                kind: BoundKind::Interval,
                in_range: true,
            }
        }
    }

    /// Builds a flat band at `scale` of the mesh stiffness, slowly; fails for scale > 5.
    struct SlowBuilder {
        calls: AtomicUsize,
        delay: Duration,
    }

    impl BandModelBuilder for SlowBuilder {
        fn build(&self, p: &UncertainParams, id: u64) -> Result<Arc<dyn BandModel>, String> {
            self.calls.fetch_add(1, Ordering::SeqCst);
            std::thread::sleep(self.delay);
            if p.mesh_stiffness.scale > 5.0 {
                return Err(format!("scale {} too large", p.mesh_stiffness.scale));
            }
            Ok(Arc::new(Flat {
                id,
                level: p.mesh_stiffness.scale,
            }))
        }
    }

    fn params(scale: f64) -> UncertainParams {
        crate::node::band::test_params(scale)
    }

    #[test]
    fn bursts_coalesce_failures_keep_the_old_model() {
        let b = Arc::new(SlowBuilder {
            calls: AtomicUsize::new(0),
            delay: Duration::from_millis(50),
        });
        let r = Rebuilder::start(b.clone(), params(1.0)).unwrap();
        let slot = r.slot();
        assert_eq!(slot.snapshot().id(), 1);
        // A burst of five: the first starts at once, the other four collapse into the newest.
        for s in [2.0, 2.5, 3.0, 3.5, 4.0] {
            r.request(params(s));
        }
        // The old surrogate answers while the build runs.
        assert_eq!(slot.snapshot().predict(0.0).mean, 1.0);
        assert!(r.wait_idle(Duration::from_secs(5)));
        let m = slot.snapshot();
        assert_eq!(m.predict(0.0).mean, 4.0);
        // Each request was either built or merged into a later one; at most the first of the
        // burst can have started before the rest arrived.
        let st = r.status();
        assert!(st.coalesced >= 3, "{st:?}");
        assert_eq!(st.builds + st.coalesced, 1 + 5);
        assert_eq!(st.failures, 0);
        assert_eq!(m.id(), st.builds, "ids count the successful builds");
        assert_eq!(b.calls.load(Ordering::SeqCst) as u64, st.builds);
        let builds = st.builds;
        // A failing build keeps the previous surrogate and says why.
        r.request(params(9.0));
        assert!(r.wait_idle(Duration::from_secs(5)));
        assert_eq!(slot.snapshot().id(), builds);
        let st = r.status();
        assert_eq!(st.failures, 1);
        assert!(st.last_error.unwrap().contains("scale 9"));
        // Invalid parameters never reach the builder.
        let mut p = params(1.0);
        p.bearing_damping.deviation = 1.0;
        r.request(p);
        assert!(r.wait_idle(Duration::from_secs(5)));
        assert!(r
            .status()
            .last_error
            .unwrap()
            .contains("bearing_damping.deviation"));
        assert_eq!(b.calls.load(Ordering::SeqCst) as u64, builds + 1);
        // And the next good one has the next id.
        r.request(params(1.5));
        assert!(r.wait_idle(Duration::from_secs(5)));
        assert_eq!(slot.snapshot().id(), builds + 1);
    }

    /// Calibrates by "fitting" a flat band at the data's mean ln residual; refuses an empty set.
    struct CalBuilder;
    impl BandModelBuilder for CalBuilder {
        fn build(&self, p: &UncertainParams, id: u64) -> Result<Arc<dyn BandModel>, String> {
            Ok(Arc::new(Flat {
                id,
                level: p.mesh_stiffness.scale,
            }))
        }
        fn calibrate(&self, job: &CalibrationJob) -> Result<CalibrationReport, String> {
            let stored = crate::calibration::stored::tests_support::stored(job.bins.samples());
            let refusals = if job.bins.samples() < 3 {
                vec!["too few".to_string()]
            } else {
                vec![]
            };
            Ok(CalibrationReport {
                stored,
                refusals,
                seconds: 0.0,
            })
        }
        fn build_calibrated(
            &self,
            s: &StoredCalibration,
            id: u64,
            _cid: u64,
        ) -> Result<Arc<dyn BandModel>, String> {
            Ok(Arc::new(Flat {
                id,
                level: s.draws[0][0],
            }))
        }
    }

    #[test]
    fn calibrations_swap_in_with_the_next_id_and_refusals_change_nothing() {
        let events = Arc::new(Mutex::new(Vec::new()));
        let ev2 = events.clone();
        let r = Rebuilder::start_with(
            Arc::new(CalBuilder),
            params(1.0),
            Some(Box::new(move |e| ev2.lock().unwrap().push(e))),
        )
        .unwrap();
        let job = |n: usize| {
            let mut bins = crate::calibration::SpeedBins::new(0.0, 10.0, 1.0).unwrap();
            for i in 0..n {
                bins.push(5.0, 1.0 + i as f64, 1.0);
            }
            bins.finish();
            Job::Calibrate(Box::new(CalibrationJob {
                bins,
                prior: params(1.0),
                reference: r.slot().snapshot(),
                source: "test".into(),
                created_unix_s: 0.0,
            }))
        };
        r.submit(job(1));
        assert!(r.wait_idle(Duration::from_secs(5)));
        assert_eq!(r.slot().snapshot().id(), 1, "a refusal keeps the band");
        assert!(r.status().last_error.unwrap().contains("too few"));
        r.submit(job(5));
        assert!(r.wait_idle(Duration::from_secs(5)));
        let st = r.status();
        assert_eq!((r.slot().snapshot().id(), st.calibration_id), (2, 2));
        assert_eq!(st.params, None, "a calibrated band has no prior parameters");
        // A prior band afterwards takes the next id and clears the calibration in force.
        r.request(params(3.0));
        assert!(r.wait_idle(Duration::from_secs(5)));
        assert_eq!(
            (r.slot().snapshot().id(), r.status().calibration_id),
            (3, 0)
        );
        let ev = events.lock().unwrap();
        assert!(matches!(ev[0], WorkerEvent::CalibrationRefused { .. }));
        assert!(matches!(
            ev[1],
            WorkerEvent::Calibrated {
                id: 2,
                calibration_id: 2,
                ..
            }
        ));
        assert!(matches!(ev[2], WorkerEvent::PriorBuilt { id: 3, .. }));
    }
}
