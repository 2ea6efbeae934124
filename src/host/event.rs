//! What flows into a gearbox's event loop ([`Event`]: every sample, parameter update, service
//! call and worker result, in order) and what it publishes on ([`Publishers`]).

use std::collections::HashMap;

use ros2_client::Publisher;

use super::params::ParamRequest;
use super::trigger::CommandRequest;
use crate::msgs::{
    AlarmState, Calibration as CalibrationMsg, DiagnosticArray, Header, Prediction, Time,
    UncertainParameter as UncertainParameterMsg,
};
use crate::node::worker::WorkerEvent;
use crate::ros_args::ParamValue;
use crate::surrogate::UncertainParameter;

/// One input of the event loop.
pub(crate) enum Event {
    /// A speed sample, raw in the configured unit, with its stamp if stamped.
    Speed(f64, Option<Header>),
    /// A measured amplitude [m], with its stamp if stamped.
    Measured(f64, Option<Time>),
    /// A raw waveform block (tracked channels).
    Waveform(Box<crate::msgs::Waveform>),
    /// Keyphasor pulse times.
    Pulses(Vec<Time>),
    Uncertain(UncertainParameter, UncertainParameterMsg),
    /// A message on `~/acknowledge`.
    Acknowledge,
    Param(String, ParamValue),
    /// A call of a `std_srvs/Trigger` service of the node.
    Command(CommandRequest),
    /// A call of a parameter service (`super::params`).
    Params(ParamRequest),
    /// The rebuild worker finished a job.
    Worker(Box<WorkerEvent>),
    /// The diagnosis worker finished a diagnosis.
    Diagnosed(Box<crate::node::diagnosis::Diagnosed>),
    /// `/clock`.
    Clock(Time),
    /// A sample that did not deserialize, on this topic.
    Undecodable(&'static str),
    /// A remote endpoint whose QoS cannot match one of the node's (`setup::watch_qos`): the
    /// warning, in rclcpp's words.
    IncompatibleQos(String),
}

/// The node's publishers.
pub(crate) struct Publishers {
    pub prediction: Publisher<Prediction>,
    pub alarm: Publisher<AlarmState>,
    pub alert: Publisher<crate::msgs::Alert>,
    pub diagnosis: Publisher<crate::msgs::Diagnosis>,
    pub calibration: Publisher<CalibrationMsg>,
    pub diagnostics: Publisher<DiagnosticArray>,
    pub uncertain: HashMap<UncertainParameter, Publisher<UncertainParameterMsg>>,
}
