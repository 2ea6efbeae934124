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

/// What a vibration sensor measures: the model's displacement X, or its first or second time
/// derivative at the excitation frequency ω (jωX, −ω²X).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// Displacement, e.g. a proximity probe [m].
    Displacement,
    /// Velocity, e.g. a velocity pickup [m/s].
    Velocity,
    /// Acceleration, e.g. an accelerometer [m/s²].
    Acceleration,
}

impl Quantity {
    /// All quantities, in wire order.
    pub const ALL: [Quantity; 3] = [
        Quantity::Displacement,
        Quantity::Velocity,
        Quantity::Acceleration,
    ];

    /// The configuration name.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Displacement => "displacement",
            Quantity::Velocity => "velocity",
            Quantity::Acceleration => "acceleration",
        }
    }

    /// The SI unit of its amplitude.
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::Displacement => "m",
            Quantity::Velocity => "m/s",
            Quantity::Acceleration => "m/s²",
        }
    }

    /// The wire code (`Waveform.QUANTITY_*`).
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The quantity of a wire code; `None` for an unknown code.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.get(code as usize).copied()
    }

    /// The display unit of its amplitude and the factor from SI to it: µm, mm/s or m/s² (display
    /// code only) [display unit / SI unit].
    pub fn display(self) -> (f64, &'static str) {
        match self {
            Quantity::Displacement => (crate::units::to_um(1.0), "µm"),
            Quantity::Velocity => (crate::units::to_mm(1.0), "mm/s"),
            Quantity::Acceleration => (1.0, "m/s²"),
        }
    }

    /// The factor ωᵏ from a displacement amplitude to this quantity's amplitude at excitation
    /// frequency `omega`: 1, ω or ω² [1 | 1/s | 1/s²].
    pub fn factor(self, omega: f64) -> f64 {
        match self {
            Quantity::Displacement => 1.0,
            Quantity::Velocity => omega,
            Quantity::Acceleration => omega * omega,
        }
    }
}
