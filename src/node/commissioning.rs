//! Commissioning and recalibration in the running node, as a pure state machine — no DDS, no
//! files, no clock (docs/calibration.md §5). It gathers healthy samples while the prior band
//! serves (speed-binned: bounded memory), asks the worker for a calibration once the configured
//! data requirements are met, tracks which calibration is in force and keeps the one before it,
//! starts over after maintenance and restores the previous on request. The node's event loop and
//! the offline `replay` drive the same machine.

use std::sync::Arc;

use crate::calibration::posterior::Edge;
use crate::calibration::{
    CalibrationStore, Identification, Regime, Requirements, SpeedBins, StoredCalibration, Unknown,
};
use crate::config::node::Commissioning;
use crate::config::CalibrationConfig;
use crate::msgs::{Calibration, Header, PosteriorSummary};
use crate::node::band::{BandModel, CalibrationJob, UncertainParameter, UncertainParams};
use crate::node::worker::{Job, WorkerEvent};
use crate::units;

/// Where commissioning stands; the numbering is `Calibration.msg`'s `STATE_*`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Phase {
    /// The prior band serves; not learning.
    Uncalibrated = 0,
    /// The prior band serves; gathering healthy samples.
    Learning = 1,
    /// The data requirements are met; the calibration runs in the background.
    Calibrating = 2,
    /// A calibrated band serves.
    Calibrated = 3,
}

/// The commissioning state machine.
pub struct Commissioner {
    mode: Commissioning,
    requirements: Requirements,
    pair_max_age: f64,
    bins: SpeedBins,
    phase: Phase,
    /// Latest accepted speed: (time [s], speed [rad/s]).
    speed: Option<(f64, f64)>,
    /// The band the gathered samples are detrended with (the first prior band seen).
    reference: Option<Arc<dyn BandModel>>,
    store: CalibrationStore,
    /// Calibration id in force (0: none).
    in_force: u64,
    message: String,
    attempts: u64,
    refused: u64,
    last_report_seconds: f64,
}

/// What changed for the outside world after an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Changes {
    /// The store (current and previous calibration) changed: write the calibration file.
    pub store: bool,
    /// A new calibration was made: publish it (message, parameter topics).
    pub calibrated: bool,
}

impl Commissioner {
    /// A commissioner for speeds in `range` [rad/s] (the surrogate's), with the calibration
    /// settings `cfg`; learning at once if `mode` is [`Commissioning::Learn`].
    pub fn new(
        mode: Commissioning,
        cfg: &CalibrationConfig,
        range: (f64, f64),
    ) -> Result<Self, String> {
        let bins = SpeedBins::new(range.0, range.1, cfg.bin_width()).map_err(|e| e.to_string())?;
        Ok(Self {
            mode,
            requirements: Requirements {
                min_samples: cfg.data.min_samples,
                min_span: units::rpm(cfg.data.min_span_rpm),
                min_bins: cfg.data.min_bins,
            },
            pair_max_age: cfg.data.pair_max_age_s,
            bins,
            phase: if mode == Commissioning::Learn {
                Phase::Learning
            } else {
                Phase::Uncalibrated
            },
            speed: None,
            reference: None,
            store: CalibrationStore::default(),
            in_force: 0,
            message: match mode {
                Commissioning::Learn => "learning: gathering healthy samples".into(),
                Commissioning::Off => "uncalibrated: serving the prior band".into(),
            },
            attempts: 0,
            refused: 0,
            last_report_seconds: 0.0,
        })
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    pub fn mode(&self) -> Commissioning {
        self.mode
    }

    /// What happened last, in words.
    pub fn message(&self) -> &str {
        &self.message
    }

    /// The calibration in force and the one before it.
    pub fn store(&self) -> &CalibrationStore {
        &self.store
    }

    /// The calibration in force, if any.
    pub fn current(&self) -> Option<&StoredCalibration> {
        (self.in_force > 0)
            .then_some(self.store.current.as_ref())
            .flatten()
    }

    /// Calibration id in force (0: none).
    pub fn in_force(&self) -> u64 {
        self.in_force
    }

    /// The data gathered so far.
    pub fn bins(&self) -> &SpeedBins {
        &self.bins
    }

    /// What the data must cover.
    pub fn requirements(&self) -> &Requirements {
        &self.requirements
    }

    /// Calibrations asked for, and refused, so far; the duration of the last one [s].
    pub fn attempts(&self) -> (u64, u64, f64) {
        (self.attempts, self.refused, self.last_report_seconds)
    }

    /// Whether a change of the uncertain parameters should rebuild the prior band now. While a
    /// calibration serves (or runs), the change only sets the prior of the next calibration.
    pub fn serves_prior(&self) -> bool {
        self.in_force == 0 && self.phase != Phase::Calibrating
    }

    /// A calibration file read at start-up (or named by `calibration.file`): its current
    /// calibration is to be served.
    pub fn load(&mut self, store: CalibrationStore) -> Option<Job> {
        let job = store.current.clone().map(|c| Job::Apply(Box::new(c)));
        self.store = store;
        if job.is_some() {
            self.message = "loading the stored calibration".into();
        }
        job
    }

    /// A speed sample accepted by the monitor at `t` [s] [rad/s].
    pub fn on_speed(&mut self, t: f64, speed: f64) {
        self.speed = Some((t, speed));
    }

    /// A measurement accepted by the monitor at `t` [s] [m], while `model` serves: gathered while
    /// learning on a prior band. Returns the calibration job once the data requirements are met.
    pub fn on_measurement(
        &mut self,
        t: f64,
        measured: f64,
        model: &Arc<dyn BandModel>,
        prior: &UncertainParams,
        source: &str,
        created_unix_s: f64,
    ) -> Option<Job> {
        if self.phase != Phase::Learning || model.calibration_id() != 0 {
            return None;
        }
        let (ts, speed) = self.speed?;
        if t - ts > self.pair_max_age || t < ts {
            self.bins.break_sequence();
            return None;
        }
        let reference = self.reference.get_or_insert_with(|| model.clone());
        let r = reference.predict(speed);
        self.bins.push(speed, measured, r.mean);
        let coverage = self.bins.check(&self.requirements).ok()?;
        self.phase = Phase::Calibrating;
        self.attempts += 1;
        self.message = format!(
            "calibrating on {} samples over {:.0}–{:.0} r/min",
            coverage.samples,
            units::to_rpm(coverage.low),
            units::to_rpm(coverage.high)
        );
        Some(Job::Calibrate(Box::new(CalibrationJob {
            bins: self.bins.clone(),
            prior: *prior,
            reference: reference.clone(),
            source: source.to_string(),
            created_unix_s,
        })))
    }

    fn relearn_or_idle(&mut self) {
        self.bins.clear();
        self.reference = None;
        self.phase = match (self.mode, self.in_force) {
            (_, id) if id > 0 => Phase::Calibrated,
            (Commissioning::Learn, _) => Phase::Learning,
            (Commissioning::Off, _) => Phase::Uncalibrated,
        };
    }

    /// What the worker did.
    pub fn on_event(&mut self, ev: &WorkerEvent) -> Changes {
        let mut ch = Changes::default();
        match ev {
            WorkerEvent::Calibrated {
                calibration_id,
                stored,
                report,
                ..
            } => {
                self.in_force = *calibration_id;
                self.phase = Phase::Calibrated;
                self.bins.clear();
                self.reference = None;
                if let Some(r) = report {
                    self.store.push((**stored).clone());
                    self.last_report_seconds = r.seconds;
                    ch.store = true;
                    ch.calibrated = true;
                    self.message = format!(
                        "calibrated on {} samples in {:.1} s (misfit {:.2})",
                        stored.coverage.samples, r.seconds, stored.fit.misfit
                    );
                } else {
                    self.message = format!("serving the stored calibration from {}", stored.source);
                }
            }
            WorkerEvent::CalibrationRefused { report } => {
                self.refused += 1;
                self.last_report_seconds = report.seconds;
                self.message = format!(
                    "calibration refused, nothing applied: {}",
                    report.refusals.join("; ")
                );
                self.relearn_or_idle();
            }
            WorkerEvent::Failed { job, reason, .. } => {
                self.message = format!("{job} failed, nothing applied: {reason}");
                if self.phase == Phase::Calibrating {
                    self.refused += 1;
                }
                self.relearn_or_idle();
            }
            WorkerEvent::PriorBuilt { .. } => {
                self.in_force = 0;
                if self.phase == Phase::Calibrated {
                    self.phase = match self.mode {
                        Commissioning::Learn => Phase::Learning,
                        Commissioning::Off => Phase::Uncalibrated,
                    };
                }
            }
        }
        ch
    }

    /// Starts a new calibration (after maintenance): the prior band serves again while fresh
    /// healthy samples are gathered. Returns the job that puts the prior band back.
    pub fn start(&mut self, prior: &UncertainParams) -> Job {
        self.in_force = 0;
        self.bins.clear();
        self.reference = None;
        self.phase = Phase::Learning;
        self.message = "learning: gathering healthy samples (new calibration asked for)".into();
        Job::Prior(*prior)
    }

    /// Restores the previous calibration (it becomes current, the current one previous).
    pub fn restore(&mut self) -> Result<(Job, Changes), String> {
        if !self.store.restore_previous() {
            return Err("there is no previous calibration to restore".into());
        }
        let current = self.store.current.clone().expect("restored a previous one");
        self.message = "restoring the previous calibration".into();
        Ok((
            Job::Apply(Box::new(current)),
            Changes {
                store: true,
                calibrated: false,
            },
        ))
    }

    /// Commissioning switched on or off.
    pub fn set_mode(&mut self, mode: Commissioning) {
        self.mode = mode;
        if self.in_force == 0 && self.phase != Phase::Calibrating {
            self.relearn_or_idle();
        }
    }

    /// Forgets the calibration in force (the prior band serves); the store keeps it as previous.
    pub fn clear(&mut self, prior: &UncertainParams) -> Job {
        self.in_force = 0;
        if let Some(c) = self.store.current.take() {
            self.store.previous = Some(c);
        }
        self.relearn_or_idle();
        self.message = "calibration cleared: serving the prior band".into();
        Job::Prior(*prior)
    }
}

impl Commissioner {
    /// The `~/calibration` message for the state now; `surrogate_id` is the one serving.
    pub fn to_msg(&self, header: Header, surrogate_id: u64) -> Calibration {
        let cov = self.bins.coverage();
        let current = self.current();
        let (samples, lo, hi) = match current {
            Some(c) if self.phase == Phase::Calibrated => {
                (c.coverage.samples, c.coverage.low, c.coverage.high)
            }
            _ => (cov.samples, cov.low, cov.high),
        };
        let nan = f64::NAN;
        Calibration {
            header,
            state: self.phase as u8,
            calibration_id: self.in_force,
            surrogate_id,
            message: self.message.clone(),
            attempts: self.attempts,
            refused: self.refused,
            samples,
            samples_needed: self.requirements.min_samples,
            speed_low: lo,
            speed_high: hi,
            span_needed: self.requirements.min_span,
            noise: current.map_or(nan, |c| c.fit.noise_reference),
            misfit: current.map_or(nan, |c| c.fit.misfit),
            model_error: current.map_or(nan, |c| c.model_error),
            max_rhat: current.map_or(nan, |c| c.sampler.max_rhat),
            min_ess: current.map_or(nan, |c| c.sampler.min_ess),
            regime: current.map_or(String::new(), |c| regime_name(c.regime).into()),
            source: current.map_or(String::new(), |c| c.source.clone()),
            unknowns: current.map_or(Vec::new(), |c| {
                c.summary
                    .iter()
                    .map(|u| {
                        let (lo, hi) = u.prior.range();
                        PosteriorSummary {
                            name: u.unknown.name().into(),
                            mean: u.mean,
                            std: u.std,
                            q05: u.q05,
                            q50: u.q50,
                            q95: u.q95,
                            prior_low: lo,
                            prior_high: hi,
                            width_ratio: u.width_ratio,
                            identification: match u.identification {
                                Identification::Identified => "identified",
                                Identification::Partly => "partly",
                                Identification::NotIdentified => "not_identified",
                            }
                            .into(),
                            edge: match u.edge {
                                Some(Edge::Lower) => "lower",
                                Some(Edge::Upper) => "upper",
                                None => "",
                            }
                            .into(),
                            rhat: u.rhat,
                            ess: u.ess,
                        }
                    })
                    .collect()
            }),
        }
    }

    /// The calibration in force as uncertain-parameter settings, for the parameter topics: the
    /// posterior median as the scale, and as the deviation the half-width of the uniform box whose
    /// central 90 % matches the posterior's, (q95 − q05)/(1.8·q50), kept inside (0, 1).
    pub fn posterior_parameters(&self) -> Vec<(UncertainParameter, f64, f64)> {
        let Some(c) = self.current() else {
            return Vec::new();
        };
        UncertainParameter::NODE
            .iter()
            .filter_map(|&p| {
                let u = match p {
                    UncertainParameter::Excitation => Unknown::Excitation,
                    UncertainParameter::MeshStiffness => Unknown::MeshStiffness,
                    UncertainParameter::BearingStiffness => Unknown::BearingStiffness,
                    UncertainParameter::BearingDamping => Unknown::BearingDamping,
                };
                let s = c.get(u)?;
                let dev = ((s.q95 - s.q05) / (1.8 * s.q50)).clamp(1e-6, 0.99);
                Some((p, s.q50, dev))
            })
            .collect()
    }
}

/// Snake-case name of a regime, as in `summary.json`.
pub fn regime_name(r: Regime) -> &'static str {
    match r {
        Regime::LevelOnly => "level_only",
        Regime::LevelAndShape => "level_and_shape",
        Regime::Nothing => "nothing",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::node::band::{Band, BoundKind};
    use crate::node::worker::WorkerEvent;

    struct Flat(u64);
    impl BandModel for Flat {
        fn id(&self) -> u64 {
            1
        }
        fn predict(&self, _speed: f64) -> Band {
            Band {
                mean: 1e-6,
                std: 0.0,
                lower: 0.9e-6,
                upper: 1.1e-6,
                kind: BoundKind::Interval,
                in_range: true,
            }
        }
        fn calibration_id(&self) -> u64 {
            self.0
        }
    }

    fn commissioner() -> Commissioner {
        let mut cfg = Config::default_builtin().calibration;
        cfg.data.min_samples = 50;
        cfg.data.min_span_rpm = 100.0;
        cfg.data.min_bins = 5;
        Commissioner::new(Commissioning::Learn, &cfg, (100.0, 1000.0)).unwrap()
    }

    #[test]
    fn learns_until_the_requirements_then_asks_once() {
        let mut c = commissioner();
        let prior = crate::node::NodeSettings::default().uncertain_params();
        let model: Arc<dyn BandModel> = Arc::new(Flat(0));
        let mut jobs = 0;
        for i in 0..200 {
            let t = i as f64 * 0.04;
            // 600 → 640 rad/s: 382 r/min.
            c.on_speed(t, 600.0 + 0.2 * i as f64);
            if c.on_measurement(t, 1e-6, &model, &prior, "test", 0.0)
                .is_some()
            {
                jobs += 1;
                assert!(i >= 49, "asked at sample {i}");
            }
        }
        assert_eq!(jobs, 1);
        assert_eq!(c.phase(), Phase::Calibrating);
        // A measurement without a fresh speed is not paired.
        let mut d = commissioner();
        d.on_speed(0.0, 600.0);
        d.on_measurement(5.0, 1e-6, &model, &prior, "test", 0.0);
        assert_eq!(d.bins().samples(), 0);
        // Nothing is gathered on a calibrated band.
        let cal: Arc<dyn BandModel> = Arc::new(Flat(7));
        d.on_speed(5.0, 600.0);
        d.on_measurement(5.0, 1e-6, &cal, &prior, "test", 0.0);
        assert_eq!(d.bins().samples(), 0);
    }

    #[test]
    fn refusal_relearns_success_stores_and_restore_swaps() {
        let mut c = commissioner();
        let prior = crate::node::NodeSettings::default().uncertain_params();
        let s1 = crate::calibration::stored::tests_support::stored(100);
        let s2 = crate::calibration::stored::tests_support::stored(200);
        let report = |s: &StoredCalibration, refusals: Vec<String>| {
            Box::new(crate::node::band::CalibrationReport {
                stored: s.clone(),
                refusals,
                seconds: 1.5,
            })
        };
        c.phase = Phase::Calibrating;
        c.on_event(&WorkerEvent::CalibrationRefused {
            report: report(&s1, vec!["misfit 3 > 1.5".into()]),
        });
        assert_eq!(c.phase(), Phase::Learning);
        assert!(c.message().contains("misfit 3"));
        assert_eq!(c.attempts().1, 1);
        for (s, id) in [(&s1, 2), (&s2, 3)] {
            let ch = c.on_event(&WorkerEvent::Calibrated {
                id,
                calibration_id: id,
                stored: Box::new(s.clone()),
                report: Some(report(s, vec![])),
            });
            assert!(ch.store && ch.calibrated);
        }
        assert_eq!(c.in_force(), 3);
        assert!(!c.serves_prior());
        assert_eq!(c.store().current.as_ref().unwrap().coverage.samples, 200);
        let (job, ch) = c.restore().unwrap();
        assert!(ch.store);
        match job {
            Job::Apply(s) => assert_eq!(s.coverage.samples, 100),
            _ => panic!("restore applies the previous calibration"),
        }
        assert_eq!(c.store().previous.as_ref().unwrap().coverage.samples, 200);
        // Start over: the prior band comes back, learning starts afresh.
        assert!(matches!(c.start(&prior), Job::Prior(_)));
        assert_eq!((c.phase(), c.in_force()), (Phase::Learning, 0));
        let mut e = commissioner();
        assert!(e.restore().is_err(), "nothing to restore yet");
    }
}
