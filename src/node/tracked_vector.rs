//! The vector test of one tracked channel and the schedule of its vector diagnoses (docs/design.md
//! §The vector test, §Diagnosis "With the phase"): the test on the band it was learned on, the
//! tested blocks kept for a diagnosis, and when the next one is due.

use crate::detection::{DetectionConfig, VectorEvent, VectorTest};
use crate::diagnosis::vector::{since_onset, VectorObservation, VectorWindow};
use crate::diagnosis::DiagnosisConfig;
use crate::node::band::BandModel;
use crate::node::diagnosis::{Asked, DiagnosisRequest};

/// The vector test of one channel on the band it was learned on, and the schedule of the vector
/// diagnoses of its changes.
#[derive(Debug, Clone)]
pub struct ChannelVector {
    /// The band: (surrogate id, calibration id).
    pub(super) key: (u64, u64),
    pub test: VectorTest,
    /// The tested blocks kept for a diagnosis (at most `diagnosis.max_samples`).
    history: std::collections::VecDeque<VectorObservation>,
    /// The change in force: (its onset, when its next diagnosis is due) [s].
    due: Option<(f64, f64)>,
}

impl ChannelVector {
    /// The block's vector at time `t` [s] on `model`'s shape; a new band restarts the test (its
    /// changes end at `t`).
    pub(super) fn on_block(
        &mut self,
        t: f64,
        e: &crate::signal::OrderEstimate,
        phase: f64,
        model: &dyn BandModel,
        config: DetectionConfig,
    ) -> Vec<VectorEvent> {
        let key = (model.id(), model.calibration_id());
        let mut out = Vec::new();
        if key != self.key || *self.test.config() != config {
            out.extend(
                self.test
                    .changes()
                    .map(|c| VectorEvent::Cleared(c.component, c.direction, t)),
            );
            *self = ChannelVector::new(key, config);
        }
        if let Some(shape) = model.vector_shape() {
            out.extend(self.test.update(t, e.speed, e.amplitude, phase, shape));
        }
        out
    }

    /// The earliest onset of the changes in force [s] (+∞ without any).
    pub(super) fn onset(&self) -> f64 {
        self.test
            .changes()
            .map(|c| c.onset)
            .fold(f64::INFINITY, f64::min)
    }

    /// Its window of the change since `onset` [s] (None before a baseline or without a block).
    pub(super) fn window(&self, onset: f64, scales: [f64; 3], keep: usize) -> Option<VectorWindow> {
        let b = self.test.baseline()?;
        let history: Vec<VectorObservation> = self.history.iter().copied().collect();
        let observations = since_onset(&history, onset, keep);
        (!observations.is_empty()).then_some(VectorWindow {
            observations,
            onset,
            noise: b.noise,
            rho: b.rho,
            scales,
        })
    }

    pub(super) fn new(key: (u64, u64), config: DetectionConfig) -> Self {
        ChannelVector {
            key,
            test: VectorTest::new(config),
            history: Default::default(),
            due: None,
        }
    }

    /// After a block at `t` [s]: keeps its residual and, while a change is in force, asks for
    /// its diagnosis once `min_samples` blocks followed the onset (less those straddling it),
    /// then every `update_interval` (docs/design.md §With the phase).
    pub(super) fn diagnosis_due(
        &mut self,
        t: f64,
        events: &[VectorEvent],
        config: &DiagnosisConfig,
        excitation: f64,
        scales: [f64; 3],
    ) -> Option<DiagnosisRequest> {
        if let Some(r) = self.test.last() {
            self.history.push_back(VectorObservation {
                t,
                speed: r.speed,
                residual: r.residual,
            });
            while self.history.len() > config.max_samples as usize {
                self.history.pop_front();
            }
        }
        let onset = self.onset();
        if !onset.is_finite() {
            self.due = None;
            return None;
        }
        if events.iter().any(|e| matches!(e, VectorEvent::Raised(_)))
            && self.due.is_none_or(|(o, _)| o != onset)
        {
            self.due = Some((onset, t));
        }
        let (onset, next) = self.due?;
        if !config.enabled || t < next {
            return None;
        }
        let window = self.window(onset, scales, config.max_samples as usize)?;
        if window.observations.len() < config.min_samples as usize {
            return None;
        }
        self.due = Some((onset, t + config.update_interval));
        Some(DiagnosisRequest {
            channel: String::new(),
            key: self.key,
            asked: Asked::Vector(window, excitation),
            config: *config,
        })
    }
}
