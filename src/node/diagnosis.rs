//! The diagnosis of one channel's changes (crate::diagnosis), as the node runs it: [`Diagnoser`]
//! keeps the window of recent measurements on the band in force and says when a diagnosis is due
//! (once the early warning has raised a change and `min_samples` measurements followed its onset,
//! then every `update_interval` while it lasts, on all the data since its onset);
//! [`DiagnosisWorker`] runs them on a thread of their own, off the hot path, a newer request of a
//! channel replacing one still waiting. The offline replay runs the same requests with
//! [`run_request`] (`telemetry::replay::diagnose_all`), so that both give the same diagnoses.

use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex};

use crate::detection::Predictive;
use crate::diagnosis::{Diagnosis, DiagnosisConfig, Observation, Window};
use crate::node::band::{BandModel, BandModelBuilder};
use crate::node::early_warning::Warning;
use crate::node::pool::WorkerPool;

/// A diagnosis to run.
#[derive(Debug, Clone, PartialEq)]
pub struct DiagnosisRequest {
    /// The channel it is of (`<channel>/vector` for a vector test's change, [`ACROSS_CHANNELS`]
    /// for one across channels).
    pub channel: String,
    /// The band it was gathered on: (surrogate id, calibration id) (across channels: the
    /// leading channel's).
    pub key: (u64, u64),
    /// What it is asked on.
    pub asked: Asked,
    pub config: DiagnosisConfig,
}

/// The channel name of a diagnosis across every vector channel.
pub const ACROSS_CHANNELS: &str = "all/vector";

/// What a diagnosis is asked on.
#[derive(Debug, Clone, PartialEq)]
pub enum Asked {
    /// The amplitude's window (the band's early warning).
    Amplitude(Window),
    /// The vector test's change of one channel (amplitude and phase), and the factor on the
    /// channel's first load [-].
    Vector(crate::diagnosis::vector::VectorWindow, f64),
    /// A change across every vector channel, one part per channel (docs/design.md §Diagnosis,
    /// "Across channels").
    Channels(Vec<ChannelPart>),
}

/// One channel of a diagnosis across channels.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelPart {
    /// Its index among the tracked channels (which builder it runs on).
    pub channel: usize,
    pub sensor: String,
    /// [-]
    pub order: f64,
    pub window: crate::diagnosis::vector::VectorWindow,
    /// The factor on its first load [-].
    pub excitation: f64,
}

impl DiagnosisRequest {
    /// The change's estimated onset [s].
    pub fn onset(&self) -> f64 {
        match &self.asked {
            Asked::Amplitude(w) => w.onset,
            Asked::Vector(w, _) => w.onset,
            Asked::Channels(parts) => parts.first().map_or(f64::NAN, |p| p.window.onset),
        }
    }

    /// The tracked channels whose builders it runs on, in order: `own` (the channel that asked),
    /// or each part's across channels.
    pub fn runs_on(&self, own: usize) -> Vec<usize> {
        match &self.asked {
            Asked::Channels(parts) => parts.iter().map(|p| p.channel).collect(),
            _ => vec![own],
        }
    }
}

/// A diagnosis that ran.
#[derive(Debug, Clone)]
pub struct Diagnosed {
    pub channel: String,
    pub key: (u64, u64),
    /// What it found, or why it could not run.
    pub result: Result<Diagnosis, String>,
    /// How long it took [s].
    pub seconds: f64,
}

/// The window of one channel and the schedule of its diagnoses.
#[derive(Debug, Clone)]
pub struct Diagnoser {
    config: DiagnosisConfig,
    key: (u64, u64),
    /// Factors on (mesh stiffness, bearing stiffness, bearing damping) of the band in force [-].
    scales: [f64; 3],
    history: VecDeque<Observation>,
    /// The change in force: its onset and when the next diagnosis is due [s].
    change: Option<(f64, f64)>,
}

impl Diagnoser {
    pub fn new(config: DiagnosisConfig) -> Self {
        Diagnoser {
            config,
            key: (0, 0),
            scales: [1.0; 3],
            history: VecDeque::new(),
            change: None,
        }
    }

    /// New settings (the window is kept).
    pub fn set_config(&mut self, config: DiagnosisConfig) {
        self.config = config;
    }

    /// The band in force is `model`: another band than before starts the window afresh.
    pub fn on_band(&mut self, model: &dyn BandModel) {
        let key = (model.id(), model.calibration_id());
        if key != self.key {
            *self = Diagnoser {
                key,
                scales: model.operating_point(),
                ..Diagnoser::new(self.config)
            };
        }
    }

    /// A measurement `m` [m] at `t` [s] and speed `speed` [rad/s] on the law `p`, with what the
    /// early warning made of it and its residuals' lag-1 correlation `rho` [-]. Returns the
    /// diagnosis due now, if any (its `channel` left for the caller to name).
    pub fn on_measurement(
        &mut self,
        t: f64,
        speed: f64,
        m: f64,
        p: &Predictive,
        rho: f64,
        warning: Option<&Warning>,
    ) -> Option<DiagnosisRequest> {
        if !(m > 0.0 && m.is_finite()) {
            return None;
        }
        self.history.push_back(Observation {
            t,
            speed,
            ln_value: m.ln(),
            ln_mean: p.ln_mean,
        });
        while self.history.len() > self.config.max_samples as usize {
            self.history.pop_front();
        }
        match warning {
            Some(Warning::Raised(c)) => self.change = Some((c.onset, t)),
            Some(Warning::Cleared(..)) => self.change = None,
            None => {}
        }
        let (onset, due) = self.change?;
        if !self.config.enabled || t < due {
            return None;
        }
        let after = self.history.iter().rev().take_while(|o| o.t >= onset);
        if after.take(self.config.min_samples as usize).count() < self.config.min_samples as usize {
            return None;
        }
        self.change = Some((onset, t + self.config.update_interval));
        let start = onset - self.config.reference_window;
        let observations: Vec<Observation> = self
            .history
            .iter()
            .filter(|o| o.t >= start)
            .copied()
            .collect();
        Some(DiagnosisRequest {
            channel: String::new(),
            key: self.key,
            asked: Asked::Amplitude(Window {
                observations,
                onset,
                noise: p.noise_sigma,
                bias: p.model_sigma,
                rho,
                scales: self.scales,
            }),
            config: self.config,
        })
    }
}

/// Runs `request` with `builders`: the channel's own (which knows its rotor model), or one per
/// part of a diagnosis across channels.
pub fn run_request(builders: &[&dyn BandModelBuilder], request: &DiagnosisRequest) -> Diagnosed {
    let t0 = std::time::Instant::now();
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let own = builders.first().ok_or("no band model to diagnose on")?;
        match &request.asked {
            Asked::Amplitude(w) => own.diagnose(w, &request.config),
            Asked::Vector(w, excitation) => own.diagnose_vector(w, *excitation, &request.config),
            Asked::Channels(parts) => across_channels(builders, parts, &request.config),
        }
    }))
    .unwrap_or_else(|_| Err("the diagnosis panicked".into()));
    Diagnosed {
        channel: request.channel.clone(),
        key: request.key,
        result,
        seconds: t0.elapsed().as_secs_f64(),
    }
}

/// The diagnosis across the channels of `parts`, each on its builder in `builders`.
fn across_channels(
    builders: &[&dyn BandModelBuilder],
    parts: &[ChannelPart],
    config: &DiagnosisConfig,
) -> Result<Diagnosis, String> {
    if builders.len() != parts.len() {
        return Err(format!(
            "{} band models for {} channels",
            builders.len(),
            parts.len()
        ));
    }
    let rotors = parts
        .iter()
        .zip(builders)
        .map(|(p, b)| b.vector_sensitivity(&p.window, p.excitation, config))
        .collect::<Result<Vec<_>, String>>()?;
    let isolated: Vec<crate::diagnosis::isolation::Part> = parts
        .iter()
        .zip(&rotors)
        .map(|(p, r)| crate::diagnosis::isolation::Part {
            sensor: &p.sensor,
            order: p.order,
            window: &p.window,
            sensitivity: &**r,
        })
        .collect();
    Ok(crate::diagnosis::isolation::isolate(&isolated, config).diagnosis)
}

/// Receives what the worker diagnosed (on its thread: keep it short).
pub type OnDiagnosed = Box<dyn Fn(Diagnosed) + Send + Sync>;

struct Queue {
    jobs: VecDeque<(Vec<Arc<dyn BandModelBuilder>>, DiagnosisRequest)>,
    stop: bool,
    /// A pool job is taking requests off the queue.
    running: bool,
}

/// The diagnosis worker: its queue, and a job on the worker pool while the queue is not empty.
/// Drop stops it (after the diagnosis it is running).
pub struct DiagnosisWorker {
    shared: Arc<(Mutex<Queue>, Condvar)>,
    notify: Arc<OnDiagnosed>,
    pool: Arc<WorkerPool>,
}

impl DiagnosisWorker {
    /// A worker whose diagnoses run on `pool`.
    pub fn start_in(pool: &Arc<WorkerPool>, notify: OnDiagnosed) -> Self {
        DiagnosisWorker {
            shared: Arc::new((
                Mutex::new(Queue {
                    jobs: VecDeque::new(),
                    stop: false,
                    running: false,
                }),
                Condvar::new(),
            )),
            notify: Arc::new(notify),
            pool: pool.clone(),
        }
    }

    /// Queues `request` for `builders` ([`run_request`]); a request of the same channel still
    /// waiting is replaced.
    pub fn submit(&self, builders: Vec<Arc<dyn BandModelBuilder>>, request: DiagnosisRequest) {
        let (m, cv) = &*self.shared;
        let mut q = m.lock().unwrap_or_else(|e| e.into_inner());
        q.jobs.retain(|(_, r)| r.channel != request.channel);
        q.jobs.push_back((builders, request));
        if !q.running && !q.stop {
            q.running = true;
            let (shared, notify) = (self.shared.clone(), self.notify.clone());
            self.pool.spawn(move || loop {
                let job = {
                    let (m, cv) = &*shared;
                    let mut q = m.lock().unwrap_or_else(|e| e.into_inner());
                    match (q.stop, q.jobs.pop_front()) {
                        (false, Some(j)) => j,
                        _ => {
                            q.running = false;
                            cv.notify_all();
                            return;
                        }
                    }
                };
                let (builders, request) = job;
                let builders: Vec<&dyn BandModelBuilder> = builders.iter().map(|b| &**b).collect();
                notify(run_request(&builders, &request));
            });
        }
        cv.notify_all();
    }
}

impl Drop for DiagnosisWorker {
    fn drop(&mut self) {
        let (m, cv) = &*self.shared;
        let mut q = m.lock().unwrap_or_else(|e| e.into_inner());
        q.stop = true;
        q.jobs.clear();
        while q.running {
            q = cv.wait(q).unwrap_or_else(|e| e.into_inner());
        }
    }
}

/// The `~/diagnosis` message of `d` (None if it could not run); `to_ros` turns a monitor time [s]
/// into a ROS time.
pub fn diagnosis_msg(
    d: &Diagnosed,
    header: crate::msgs::Header,
    interval: f64,
    to_ros: impl Fn(f64) -> crate::msgs::Time,
) -> Option<crate::msgs::Diagnosis> {
    let x = d.result.as_ref().ok()?;
    let count = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
    Some(crate::msgs::Diagnosis {
        header,
        channel: d.channel.clone(),
        onset: to_ros(x.onset),
        last_sample: to_ros(x.time),
        samples: count(x.samples),
        reference_samples: count(x.reference_samples),
        speed_min: x.speed_range.0,
        speed_max: x.speed_range.1,
        hypotheses: x
            .assessments
            .iter()
            .map(|a| crate::msgs::DiagnosisHypothesis {
                name: a.hypothesis.name().into(),
                label: a.label(),
                probability: a.probability,
                size: a.size.value,
                size_lower: a.size.lower,
                size_upper: a.size.upper,
                in_set: a.in_set,
            })
            .collect(),
        explained: x.explained,
        chi2: x.chi2,
        chi2_dof: x.dof,
        chi2_limit: x.chi2_limit,
        interval,
        summary: x.summary(interval),
        surrogate_id: d.key.0,
        calibration_id: d.key.1,
    })
}
