//! The node's view of the surrogate: a small trait the real surrogate implements, the slot that
//! holds the current one (swapped atomically), and the rebuild worker that builds new ones off the
//! hot path, coalescing bursts of updates. No DDS here: this is testable on its own.

use std::sync::{Arc, Condvar, Mutex, RwLock};
use std::time::{Duration, Instant};

pub use crate::surrogate::UncertainParameter;
/// How a band's bounds were obtained (interval or quantile); `Prediction.bounds_kind` numbers them.
pub use crate::uq::BoundKind;

/// The predicted band of vibration amplitude at one speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    /// Mean amplitude [m].
    pub mean: f64,
    /// Standard deviation of the amplitude [m].
    pub std: f64,
    /// Lower bound [m].
    pub lower: f64,
    /// Upper bound [m].
    pub upper: f64,
    pub kind: BoundKind,
    /// The speed lies inside the surrogate's range; outside, the numbers are not to be trusted.
    pub in_range: bool,
}

/// One built surrogate: immutable, cheap to query (well under a microsecond).
pub trait BandModel: Send + Sync {
    /// Which build this is; the node stamps it on every prediction.
    fn id(&self) -> u64;
    /// The band at shaft speed `speed` [rad/s]. Outside the range: `in_range = false`.
    fn predict(&self, speed: f64) -> Band;
    /// The calibration this band is the posterior predictive band of; 0 for the uncalibrated
    /// prior band (the configured parameter boxes).
    fn calibration_id(&self) -> u64 {
        0
    }
}

/// One uncertain parameter: uniform on [s·k₀(1 − ξ), s·k₀(1 + ξ)] around the configured nominal k₀.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSetting {
    /// Multiplies the configured nominal, > 0 [-].
    pub scale: f64,
    /// Deviation coefficient ξ, 0 < ξ < 1 (0 ≤ ξ for the excitation: a known load) [-].
    pub deviation: f64,
}

impl ParamSetting {
    /// Checks the domain; the error names the parameter, the field and the value.
    pub fn validate(&self, which: UncertainParameter) -> Result<(), ParamError> {
        let bad = |field: &'static str, value: f64, reason: &'static str| ParamError {
            which,
            field,
            value,
            reason,
        };
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return Err(bad("scale", self.scale, "must be finite and > 0"));
        }
        if which == UncertainParameter::Excitation {
            if !(self.deviation >= 0.0 && self.deviation < 1.0) {
                return Err(bad("deviation", self.deviation, "must satisfy 0 ≤ ξ < 1"));
            }
        } else if !(self.deviation > 0.0 && self.deviation < 1.0) {
            return Err(bad("deviation", self.deviation, "must satisfy 0 < ξ < 1"));
        }
        Ok(())
    }
}

/// An uncertain-parameter setting out of its domain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}.{field} = {value}: {reason}", which.name())]
pub struct ParamError {
    pub which: UncertainParameter,
    pub field: &'static str,
    pub value: f64,
    pub reason: &'static str,
}

/// The uncertain parameters a surrogate is built for: the excitation level and the three scales.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UncertainParams {
    pub excitation: ParamSetting,
    pub mesh_stiffness: ParamSetting,
    pub bearing_stiffness: ParamSetting,
    pub bearing_damping: ParamSetting,
}

impl UncertainParams {
    pub fn get(&self, k: UncertainParameter) -> ParamSetting {
        match k {
            UncertainParameter::Excitation => self.excitation,
            UncertainParameter::MeshStiffness => self.mesh_stiffness,
            UncertainParameter::BearingStiffness => self.bearing_stiffness,
            UncertainParameter::BearingDamping => self.bearing_damping,
        }
    }

    pub fn get_mut(&mut self, k: UncertainParameter) -> &mut ParamSetting {
        match k {
            UncertainParameter::Excitation => &mut self.excitation,
            UncertainParameter::MeshStiffness => &mut self.mesh_stiffness,
            UncertainParameter::BearingStiffness => &mut self.bearing_stiffness,
            UncertainParameter::BearingDamping => &mut self.bearing_damping,
        }
    }

    pub fn validate(&self) -> Result<(), ParamError> {
        UncertainParameter::NODE
            .iter()
            .try_for_each(|&k| self.get(k).validate(k))
    }
}

/// Builds surrogates; slow (up to about a second), runs on the rebuild thread.
pub trait BandModelBuilder: Send + Sync {
    /// A surrogate for `params` that reports `id`. An error says why (and keeps the old one).
    fn build(&self, params: &UncertainParams, id: u64) -> Result<Arc<dyn BandModel>, String>;
}

/// The current surrogate. Readers take a cheap snapshot (`Arc` clone under a read lock held for
/// nanoseconds); the rebuild thread swaps in a new one atomically.
pub struct SurrogateSlot {
    current: RwLock<Arc<dyn BandModel>>,
}

impl SurrogateSlot {
    pub fn new(initial: Arc<dyn BandModel>) -> Self {
        SurrogateSlot {
            current: RwLock::new(initial),
        }
    }

    /// The surrogate in force now.
    pub fn snapshot(&self) -> Arc<dyn BandModel> {
        self.current
            .read()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    fn swap(&self, new: Arc<dyn BandModel>) {
        *self.current.write().unwrap_or_else(|e| e.into_inner()) = new;
    }
}

/// What the last rebuild did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RebuildStatus {
    /// Builds that succeeded and were swapped in.
    pub builds: u64,
    /// Builds that failed (the previous surrogate stayed).
    pub failures: u64,
    /// Requests merged into a later one before they were started.
    pub coalesced: u64,
    /// The reason of the last failure, cleared by the next success.
    pub last_error: Option<String>,
    /// Duration of the last build [s].
    pub last_duration: f64,
    /// The parameters of the surrogate in force.
    pub params: Option<UncertainParams>,
    /// A build is running or waiting.
    pub busy: bool,
}

struct Shared {
    pending: Option<UncertainParams>,
    status: RebuildStatus,
    next_id: u64,
    stop: bool,
}

/// The rebuild worker: one thread that builds the newest requested parameters. Requests made
/// while a build runs replace each other (only the newest is built next). Drop stops it.
pub struct Rebuilder {
    slot: Arc<SurrogateSlot>,
    shared: Arc<(Mutex<Shared>, Condvar)>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Rebuilder {
    /// Builds the initial surrogate synchronously (id 1) and starts the worker.
    pub fn start(
        builder: Arc<dyn BandModelBuilder>,
        initial: UncertainParams,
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
                pending: None,
                status,
                next_id: 2,
                stop: false,
            }),
            Condvar::new(),
        ));
        let (s2, slot2) = (shared.clone(), slot.clone());
        let thread = std::thread::Builder::new()
            .name("surrogate-rebuild".into())
            .spawn(move || worker(builder, slot2, s2))
            .map_err(|e| format!("cannot start the rebuild thread: {e}"))?;
        Ok(Rebuilder {
            slot,
            shared,
            thread: Some(thread),
        })
    }

    pub fn slot(&self) -> Arc<SurrogateSlot> {
        self.slot.clone()
    }

    /// Asks for a surrogate built for `params`; returns at once.
    pub fn request(&self, params: UncertainParams) {
        let (m, cv) = &*self.shared;
        let mut s = m.lock().unwrap_or_else(|e| e.into_inner());
        if s.pending.replace(params).is_some() {
            s.status.coalesced += 1;
        }
        s.status.busy = true;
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

    /// Waits until no build is running or pending, at most `timeout`; true if idle.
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
        {
            let (m, cv) = &*self.shared;
            m.lock().unwrap_or_else(|e| e.into_inner()).stop = true;
            cv.notify_all();
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn worker(
    builder: Arc<dyn BandModelBuilder>,
    slot: Arc<SurrogateSlot>,
    shared: Arc<(Mutex<Shared>, Condvar)>,
) {
    let (m, cv) = &*shared;
    loop {
        let (params, id) = {
            let mut s = m.lock().unwrap_or_else(|e| e.into_inner());
            while s.pending.is_none() && !s.stop {
                s = cv.wait(s).unwrap_or_else(|e| e.into_inner());
            }
            if s.stop {
                return;
            }
            let p = s.pending.take().expect("pending checked above");
            (p, s.next_id)
        };
        let t0 = Instant::now();
        let result = params.validate().map_err(|e| e.to_string()).and_then(|_| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| builder.build(&params, id)))
                .unwrap_or_else(|_| Err("the surrogate builder panicked".into()))
        });
        let elapsed = t0.elapsed().as_secs_f64();
        if let Ok(model) = &result {
            slot.swap(model.clone());
        }
        let mut s = m.lock().unwrap_or_else(|e| e.into_inner());
        s.status.last_duration = elapsed;
        match result {
            Ok(_) => {
                s.next_id += 1;
                s.status.builds += 1;
                s.status.last_error = None;
                s.status.params = Some(params);
            }
            Err(e) => {
                s.status.failures += 1;
                s.status.last_error = Some(e);
            }
        }
        s.status.busy = s.pending.is_some();
        cv.notify_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
        let s = ParamSetting {
            scale,
            deviation: 0.1,
        };
        UncertainParams {
            excitation: ParamSetting {
                scale: 1.0,
                deviation: 0.0,
            },
            mesh_stiffness: s,
            bearing_stiffness: s,
            bearing_damping: s,
        }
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

    #[test]
    fn validation_names_parameter_field_and_value() {
        let mut p = params(1.0);
        p.mesh_stiffness.scale = -2.0;
        let e = p.validate().unwrap_err().to_string();
        assert!(
            e.contains("mesh_stiffness.scale") && e.contains("-2"),
            "{e}"
        );
        let mut p = params(1.0);
        p.bearing_stiffness.deviation = f64::NAN;
        assert_eq!(p.validate().unwrap_err().field, "deviation");
    }
}
