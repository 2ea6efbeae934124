//! Telemetry as CSV: a header naming each column with its unit, then one row per time.
//!
//! Accepted columns (any order, case-insensitive, other columns ignored and reported):
//! time `time_s`; speed `speed_rad_s` or `speed_rpm`; measured amplitude `measured_m`,
//! `measured_mm` or `measured_um`. Blank lines and lines starting with `#` are skipped.

use std::fmt::Write as _;

use super::{Recording, Row, TelemetryError};
use crate::units;

/// The header the writer produces.
pub const HEADER: &str = "time_s,speed_rad_s,measured_m";

/// Converts a column's value to SI.
type ToSi = fn(f64) -> f64;

/// A column's quantity.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Quantity {
    Time,
    Speed,
    Measured,
}

const TIME_NAMES: &str = "time_s";
const SPEED_NAMES: &str = "speed_rad_s, speed_rpm";
const MEASURED_NAMES: &str = "measured_m, measured_mm, measured_um";

/// Recognises a column name: its quantity and the conversion of a value to SI.
fn column(name: &str) -> Result<Option<(Quantity, ToSi)>, TelemetryError> {
    let n = name.trim().to_ascii_lowercase();
    let si = |v: f64| v;
    Ok(Some(match n.as_str() {
        "time_s" => (Quantity::Time, si),
        "speed_rad_s" => (Quantity::Speed, si),
        "speed_rpm" => (Quantity::Speed, units::rpm),
        "measured_m" => (Quantity::Measured, si),
        "measured_mm" => (Quantity::Measured, units::mm),
        "measured_um" => (Quantity::Measured, units::um),
        "time" | "speed" | "measured" => {
            return Err(TelemetryError::NoUnit {
                column: name.trim().to_string(),
                accepted: match n.as_str() {
                    "time" => TIME_NAMES,
                    "speed" => SPEED_NAMES,
                    _ => MEASURED_NAMES,
                },
            })
        }
        _ => return Ok(None),
    }))
}

/// Reads CSV telemetry. Errors name the line (1-based, counting every line) and the value.
pub fn read(text: &str) -> Result<Recording, TelemetryError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (_, header) = lines.next().ok_or(TelemetryError::NoHeader)?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut slots: [Option<(usize, ToSi)>; 3] = [None; 3];
    let mut ignored = Vec::new();
    for (i, name) in names.iter().enumerate() {
        match column(name)? {
            Some((q, f)) => {
                let slot = &mut slots[q as usize];
                if let Some((j, _)) = slot {
                    return Err(TelemetryError::DuplicateColumn {
                        quantity: quantity_name(q),
                        first: names[*j].to_string(),
                        second: name.to_string(),
                    });
                }
                *slot = Some((i, f));
            }
            None => ignored.push(name.to_string()),
        }
    }
    let need = |q: Quantity, accepted| {
        slots[q as usize].ok_or_else(|| TelemetryError::MissingColumn {
            quantity: quantity_name(q),
            accepted,
            header: header.trim().to_string(),
        })
    };
    let time = need(Quantity::Time, TIME_NAMES)?;
    let speed = need(Quantity::Speed, SPEED_NAMES)?;
    let measured = need(Quantity::Measured, MEASURED_NAMES)?;

    let mut rows = Vec::new();
    let mut previous: Option<f64> = None;
    for (line, l) in lines {
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(TelemetryError::FieldCount {
                line,
                found: fields.len(),
                expected: names.len(),
            });
        }
        let num = |(i, f): (usize, ToSi)| {
            fields[i]
                .parse::<f64>()
                .map(f)
                .map_err(|_| TelemetryError::NotANumber {
                    line,
                    column: names[i].to_string(),
                    value: fields[i].to_string(),
                })
        };
        let t = num(time)?;
        if !t.is_finite() {
            return Err(TelemetryError::BadTime { line, time: t });
        }
        if let Some(p) = previous.filter(|&p| t < p) {
            return Err(TelemetryError::TimeBackwards {
                line,
                time: t,
                previous: p,
            });
        }
        previous = Some(t);
        // Non-finite or negative speeds and amplitudes are passed on: the monitor refuses and
        // counts them, exactly as the node does on the wire.
        rows.push(Row {
            time: t,
            speed: num(speed)?,
            measured: num(measured)?,
        });
    }
    Ok(Recording {
        records: rows.len(),
        samples: super::rows_to_samples(&rows),
        ignored_columns: ignored,
        ..Default::default()
    })
}

fn quantity_name(q: Quantity) -> &'static str {
    match q {
        Quantity::Time => "time",
        Quantity::Speed => "speed",
        Quantity::Measured => "measured amplitude",
    }
}

/// Writes rows as CSV with [`HEADER`]; values in shortest round-trip form.
pub fn write(rows: &[Row]) -> String {
    let mut s = String::from(HEADER);
    s.push('\n');
    for r in rows {
        writeln!(s, "{},{},{:e}", r.time, r.speed, r.measured).unwrap();
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::telemetry::Signal;

    #[test]
    fn round_trip_and_units() {
        let rows = vec![
            Row {
                time: 0.0,
                speed: 600.0,
                measured: 1.25e-6,
            },
            Row {
                time: 0.02,
                speed: 601.5,
                measured: 1.5e-6,
            },
        ];
        let back = read(&write(&rows)).unwrap();
        assert_eq!(back.samples, crate::telemetry::rows_to_samples(&rows));
        // Units named in the header, other column order, an extra column.
        let r = read("# comment\nmeasured_um,note,speed_rpm,time_s\n2.5,a,6000,1.5\n").unwrap();
        let s = &r.samples;
        assert_eq!(s[0].signal, Signal::Speed);
        assert!((s[0].value - 6000.0 * std::f64::consts::PI / 30.0).abs() < 1e-9);
        assert!((s[1].value - 2.5e-6).abs() < 1e-18);
        assert_eq!(s[1].time, 1.5);
        assert_eq!(r.ignored_columns, vec!["note".to_string()]);
    }

    #[test]
    fn bad_input_names_line_and_value() {
        let e = read("time_s,speed_rad_s\n0,1\n").unwrap_err();
        assert!(matches!(
            e,
            TelemetryError::MissingColumn {
                quantity: "measured amplitude",
                ..
            }
        ));
        let e = read("time,speed_rad_s,measured_m\n").unwrap_err();
        assert!(e.to_string().contains("`time` names no unit"), "{e}");
        let e = read(&format!("{HEADER}\n0,1,1e-6\n0.1,x1,2e-6\n")).unwrap_err();
        assert_eq!(
            e,
            TelemetryError::NotANumber {
                line: 3,
                column: "speed_rad_s".into(),
                value: "x1".into()
            }
        );
        let e = read(&format!("{HEADER}\n0.2,1,1e-6\n\n0.1,1,2e-6\n")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("line 4: time 0.1 s goes backwards"),
            "{e}"
        );
        let e = read(&format!("{HEADER}\n0.2,1\n")).unwrap_err();
        assert!(matches!(
            e,
            TelemetryError::FieldCount {
                line: 2,
                found: 2,
                expected: 3
            }
        ));
        assert_eq!(read("").unwrap_err(), TelemetryError::NoHeader);
    }
}
