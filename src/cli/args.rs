//! Argument types shared by several subcommands. Engineering units (r/min) live here, at the edge,
//! and are converted to SI through [`crate::units`] before anything reaches the core.

use std::str::FromStr;

use crate::model::assembly::{Dof, Rotor};
use crate::units;

/// A speed sweep given on the command line as `START:STOP:COUNT` in r/min, e.g. `5600:6100:501`.
/// START may be 0 (a Campbell diagram starts at standstill); commands that need a running shaft
/// check [`SpeedRangeRpm::require_running`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedRangeRpm {
    /// First speed [r/min].
    pub start: f64,
    /// Last speed [r/min].
    pub stop: f64,
    /// Number of speeds, both ends included.
    pub count: usize,
}

impl SpeedRangeRpm {
    /// The speeds of the sweep, evenly spaced [rad/s].
    pub fn speeds_rad_s(&self) -> Vec<f64> {
        linspace(units::rpm(self.start), units::rpm(self.stop), self.count)
    }
}

/// `count` evenly spaced values from `a` to `b`, both included (one value: `a`).
pub fn linspace(a: f64, b: f64, count: usize) -> Vec<f64> {
    match count {
        0 => Vec::new(),
        1 => vec![a],
        n => (0..n)
            .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
            .collect(),
    }
}

impl FromStr for SpeedRangeRpm {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let parts: Vec<&str> = s.split(':').collect();
        let [a, b, n] = parts[..] else {
            return Err(format!(
                "speed range `{s}`: expected START:STOP:COUNT in r/min, e.g. 5600:6100:501"
            ));
        };
        let num = |name: &str, v: &str| -> Result<f64, String> {
            let x: f64 = v
                .trim()
                .parse()
                .map_err(|_| format!("speed range `{s}`: {name} `{v}` is not a number"))?;
            if !x.is_finite() || x < 0.0 {
                return Err(format!(
                    "speed range `{s}`: {name} = {v} r/min must be finite and ≥ 0"
                ));
            }
            Ok(x)
        };
        let start = num("START", a)?;
        let stop = num("STOP", b)?;
        if stop < start {
            return Err(format!(
                "speed range `{s}`: STOP = {stop} r/min is below START = {start} r/min"
            ));
        }
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("speed range `{s}`: COUNT `{n}` is not a whole number"))?;
        if count == 0 || (count == 1 && stop != start) {
            return Err(format!(
                "speed range `{s}`: COUNT = {count} gives an empty or degenerate range (need ≥ 2, or 1 with START = STOP)"
            ));
        }
        if stop == 0.0 && count > 1 {
            return Err(format!(
                "speed range `{s}`: STOP = 0 r/min leaves nothing to sweep"
            ));
        }
        Ok(Self { start, stop, count })
    }
}

impl SpeedRangeRpm {
    /// Refuses a range that starts at standstill, for commands that need Ω > 0 (a forced
    /// response at ω = order·Ω = 0 is a static deflection, not a vibration).
    pub fn require_running(&self, flag: &str) -> Result<(), String> {
        if self.start > 0.0 {
            return Ok(());
        }
        Err(format!(
            "{flag} {}:{}:{}: START = 0 r/min; this command needs a running shaft (> 0 r/min)",
            self.start, self.stop, self.count
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_rejects() {
        let r: SpeedRangeRpm = "5600:6100:501".parse().unwrap();
        assert_eq!(r.count, 501);
        let w = r.speeds_rad_s();
        assert_eq!(w.len(), 501);
        assert!((units::to_rpm(w[500]) - 6100.0).abs() < 1e-9);
        assert!((units::to_rpm(w[250]) - 5850.0).abs() < 1e-9);
        for bad in [
            "", "1:2", "0:0:5", "-1:10:5", "10:5:3", "1:2:0", "1:2:x", "nan:3:4", "1:2:1",
        ] {
            let e = bad.parse::<SpeedRangeRpm>().unwrap_err();
            assert!(e.contains(bad), "{e}");
        }
        // A Campbell diagram starts at standstill; a forced response does not.
        let z: SpeedRangeRpm = "0:10:5".parse().unwrap();
        assert_eq!(z.speeds_rad_s()[0], 0.0);
        let e = z.require_running("--speed-range").unwrap_err();
        assert!(e.contains("0:10:5") && e.contains("START = 0"), "{e}");
        assert!(r.require_running("--speed-range").is_ok());
    }
}

/// A DOF named on the command line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DofSpec {
    /// Global node index, or `None` for the monitored point.
    pub node: Option<usize>,
    /// Direction.
    pub dof: Dof,
}

impl FromStr for DofSpec {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (node, dir) = s
            .split_once(':')
            .ok_or_else(|| format!("DOF `{s}`: expected NODE:DIR, e.g. monitored:x or 12:y"))?;
        let dof = match dir.trim() {
            "x" => Dof::X,
            "y" => Dof::Y,
            "z" => Dof::Z,
            "tx" => Dof::ThetaX,
            "ty" => Dof::ThetaY,
            "tz" => Dof::ThetaZ,
            other => {
                return Err(format!(
                    "DOF `{s}`: direction `{other}` is not one of x, y, z, tx, ty, tz"
                ))
            }
        };
        let node = match node.trim() {
            "monitored" => None,
            n => Some(n.parse().map_err(|_| {
                format!("DOF `{s}`: node `{n}` is neither `monitored` nor a node index")
            })?),
        };
        Ok(Self { node, dof })
    }
}

impl DofSpec {
    /// The direction as written on the command line.
    pub fn dir(&self) -> &'static str {
        match self.dof {
            Dof::X => "x",
            Dof::Y => "y",
            Dof::Z => "z",
            Dof::ThetaX => "tx",
            Dof::ThetaY => "ty",
            Dof::ThetaZ => "tz",
        }
    }

    pub fn label(&self, rotor: &Rotor) -> String {
        let dir = self.dir();
        match self.node {
            None => format!("{} {dir}", rotor.monitored.label),
            Some(n) => format!("node {n} {dir}"),
        }
    }
}
