//! One telemetry sample and one plant row: the smallest vocabulary of measured data, shared by the
//! calibration (which bins samples), the telemetry readers and the replay engine.

/// Which signal a sample carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Signal {
    /// Shaft speed Ω [rad/s].
    Speed,
    /// Measured vibration amplitude at the monitored point [m].
    Measured,
}

/// One telemetry sample, as the node would receive it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time since the start of the recording [s].
    pub time: f64,
    pub signal: Signal,
    /// The value in SI units (rad/s or m) [rad/s | m].
    pub value: f64,
}

/// One row of a plant's telemetry: both signals at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Time since the start [s].
    pub time: f64,
    /// Shaft speed [rad/s].
    pub speed: f64,
    /// Measured amplitude [m].
    pub measured: f64,
}

impl Row {
    /// The row as the two samples the node receives: speed first, then the measurement.
    pub fn samples(&self) -> [Sample; 2] {
        [
            Sample {
                time: self.time,
                signal: Signal::Speed,
                value: self.speed,
            },
            Sample {
                time: self.time,
                signal: Signal::Measured,
                value: self.measured,
            },
        ]
    }
}

/// Samples of all rows, in order.
pub fn rows_to_samples(rows: &[Row]) -> Vec<Sample> {
    rows.iter().flat_map(|r| r.samples()).collect()
}
