//! The vector test's state of one tracked channel as a `VectorAlert` message (docs/design.md
//! §Detection, "The vector test"). No DDS here: the ROS side publishes what this builds.

use crate::detection::{Component, Direction, VectorTest};
use crate::msgs::{Header, Time, VectorAlert};
use crate::node::band::BandModel;

/// The message of `test` on `model`'s shape for channel `channel` of order `order`; `stamp_of`
/// turns a node time [s] into a ROS time.
pub fn vector_alert_msg(
    test: &VectorTest,
    model: &dyn BandModel,
    (channel, order): (&str, f64),
    header: Header,
    stamp_of: impl Fn(f64) -> Time,
) -> VectorAlert {
    let config = test.config();
    let [a, p] = test.statistics();
    let shape = model.vector_shape();
    let decision = if !config.enabled {
        VectorAlert::DECISION_DISABLED
    } else if shape.is_none() || !test.has_learned_any() {
        VectorAlert::DECISION_NO_PHASE
    } else if test.learning() {
        VectorAlert::DECISION_LEARNING
    } else {
        VectorAlert::DECISION_EVALUATED
    };
    let mut msg = VectorAlert {
        header,
        channel: channel.into(),
        order,
        decision,
        amplitude_state: VectorAlert::AMPLITUDE_NONE,
        phase_state: VectorAlert::PHASE_NONE,
        raised_at: Time::default(),
        onset: Time::default(),
        amplitude_change: f64::NAN,
        phase_change: f64::NAN,
        reference_speed: f64::NAN,
        baseline_amplitude: f64::NAN,
        baseline_phase: f64::NAN,
        acceptance_lower: f64::NAN,
        acceptance_upper: f64::NAN,
        acceptance_half_angle: f64::NAN,
        amplitude_noise: f64::NAN,
        phase_noise: f64::NAN,
        statistic_up: a.up,
        statistic_down: a.down,
        statistic_lead: p.up,
        statistic_lag: p.down,
        threshold: test.threshold(),
        false_alarm_interval: config.false_alarm_interval,
        surrogate_id: model.id(),
    };
    if let (Some(b), Some(shape)) = (test.baseline(), shape) {
        msg.reference_speed = b.reference_speed;
        msg.amplitude_noise = b.noise[0];
        msg.phase_noise = b.noise[1];
        if let Some([lo, hi, centre, half]) = test.acceptance_region(shape, config.coverage_z()) {
            msg.baseline_amplitude = (lo * hi).sqrt();
            msg.baseline_phase = centre;
            msg.acceptance_lower = lo;
            msg.acceptance_upper = hi;
            msg.acceptance_half_angle = half;
        }
    }
    let (mut raised, mut onset) = (f64::INFINITY, f64::INFINITY);
    for c in test.changes() {
        raised = raised.min(c.raised_at);
        onset = onset.min(c.onset);
        let state = match c.direction {
            Direction::Up => 1,
            Direction::Down => 2,
        };
        match c.component {
            Component::Amplitude => {
                msg.amplitude_state = state;
                msg.amplitude_change = c.size;
            }
            Component::Phase => {
                msg.phase_state = state;
                msg.phase_change = c.size;
            }
        }
    }
    if raised.is_finite() {
        msg.raised_at = stamp_of(raised);
        msg.onset = stamp_of(onset);
    }
    msg
}
