//! Telemetry as CSV: a header naming each column with its unit, then one row per time.
//!
//! Accepted columns (any order, case-insensitive, other columns ignored and reported):
//! time `time_s`; speed `speed_rad_s` or `speed_rpm`; measured amplitude `measured_m`,
//! `measured_mm` or `measured_um`. Blank lines and lines starting with `#` are skipped.
//!
//! Read with the `csv` crate: a UTF-8 byte-order mark, fields and header names in double quotes
//! (`"time_s"`, `"1.5"`, `""` for a quote inside) and CRLF line ends are accepted; whitespace
//! around a field is dropped. Lines are counted by their `\n`.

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
    // No header row for the crate: the header is the first record that is neither blank nor a
    // comment, found below like the data records.
    let mut records = Records {
        text,
        reader: ::csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true) // field counts are checked here, with the line
            .comment(Some(b'#'))
            .from_reader(text.as_bytes()),
        record: ::csv::StringRecord::new(),
        counted: 0,
        newlines: 0,
    };
    let (_, header) = records.next_record().ok_or(TelemetryError::NoHeader)?;
    let names: Vec<String> = header.into_iter().map(str::to_string).collect();
    let mut slots: [Option<(usize, ToSi)>; 3] = [None; 3];
    let mut ignored = Vec::new();
    for (i, name) in names.iter().enumerate() {
        match column(name)? {
            Some((q, f)) => {
                let slot = &mut slots[q as usize];
                if let Some((j, _)) = slot {
                    return Err(TelemetryError::DuplicateColumn {
                        quantity: quantity_name(q),
                        first: names[*j].clone(),
                        second: name.clone(),
                    });
                }
                *slot = Some((i, f));
            }
            None => ignored.push(name.clone()),
        }
    }
    let need = |q: Quantity, accepted| {
        slots[q as usize].ok_or_else(|| TelemetryError::MissingColumn {
            quantity: quantity_name(q),
            accepted,
            header: names.join(","),
        })
    };
    let time = need(Quantity::Time, TIME_NAMES)?;
    let speed = need(Quantity::Speed, SPEED_NAMES)?;
    let measured = need(Quantity::Measured, MEASURED_NAMES)?;

    let mut rows = Vec::new();
    let mut previous: Option<f64> = None;
    while let Some((line, fields)) = records.next_record() {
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
                    column: names[i].clone(),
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

/// The records of a CSV text that are neither blank nor comments, each with its line.
struct Records<'a> {
    text: &'a str,
    reader: ::csv::Reader<&'a [u8]>,
    record: ::csv::StringRecord,
    /// Bytes of `text` whose newlines are counted in `newlines` [bytes].
    counted: usize,
    /// Newlines in `text[..counted]`.
    newlines: usize,
}

impl Records<'_> {
    /// The next record's line (1-based, where it starts) and fields (unquoted, then trimmed).
    ///
    /// The crate skips empty lines and lines starting with `#`; a line of blanks, or blanks then
    /// `#`, is skipped here.
    fn next_record(&mut self) -> Option<(usize, Vec<&str>)> {
        loop {
            // Reading a `&str` cannot fail: no I/O, valid UTF-8 (fields split at ASCII bytes),
            // and `flexible` accepts any field count.
            let more = self
                .reader
                .read_record(&mut self.record)
                .expect("csv::Reader over a &str with flexible records cannot fail");
            if !more {
                return None;
            }
            let first = self.record.get(0).unwrap_or_default().trim_start();
            if !((self.record.len() == 1 && first.is_empty()) || first.starts_with('#')) {
                break;
            }
        }
        let line = self.start_line();
        Some((line, self.record.iter().map(str::trim).collect()))
    }

    /// The line (1-based) the current record starts on.
    ///
    /// `csv::Position::line` of a record counts from before the blank and comment lines the reader
    /// skipped ahead of it, so the line is counted here: the record's last line is the one holding
    /// the byte before its terminator, and it spans one line more per newline inside its (quoted)
    /// fields. Newlines are counted once, from where the previous record ended.
    fn start_line(&mut self) -> usize {
        let end = self.reader.position().byte() as usize;
        let bytes = self.text.as_bytes();
        let head = &bytes[..end];
        let head = head.strip_suffix(b"\n").unwrap_or(head);
        let head = head.strip_suffix(b"\r").unwrap_or(head);
        let newlines = |b: &[u8]| b.iter().filter(|&&c| c == b'\n').count();
        let upto = self.counted.min(head.len());
        let last = self.newlines + newlines(&head[upto..]);
        // Resume after this record's terminator next time.
        self.newlines = last + newlines(&bytes[head.len()..end]);
        self.counted = end;
        let inside: usize = self.record.iter().map(|f| newlines(f.as_bytes())).sum();
        1 + last - inside
    }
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

    /// Two rows at 600 and 601 rad/s, 1 and 2 µm: what every spelling below must read as.
    fn two_rows() -> Vec<crate::telemetry::Sample> {
        crate::telemetry::rows_to_samples(&[
            Row {
                time: 0.0,
                speed: 600.0,
                measured: 1e-6,
            },
            Row {
                time: 0.1,
                speed: 601.0,
                measured: 2e-6,
            },
        ])
    }

    #[test]
    fn byte_order_mark_is_dropped() {
        // Spreadsheets save "CSV UTF-8" with a BOM; it is not part of the first column's name.
        let r = read(&format!("\u{feff}{HEADER}\n0,600,1e-6\n0.1,601,2e-6\n")).unwrap();
        assert_eq!(r.samples, two_rows());
        assert!(r.ignored_columns.is_empty(), "{:?}", r.ignored_columns);
        // Before a comment too.
        let r = read(&format!(
            "\u{feff}# exported\n{HEADER}\n0,600,1e-6\n0.1,601,2e-6\n"
        ))
        .unwrap();
        assert_eq!(r.samples, two_rows());
    }

    #[test]
    fn quoted_header_names() {
        let r = read(
            "\"time_s\",\"speed_rad_s\",\"measured_m\",\"note\"\n0,600,1e-6,a\n0.1,601,2e-6,b\n",
        )
        .unwrap();
        assert_eq!(r.samples, two_rows());
        assert_eq!(r.ignored_columns, vec!["note".to_string()]);
    }

    #[test]
    fn crlf_line_ends() {
        let text = format!("# exported\r\n{HEADER}\r\n0,600,1e-6\r\n\r\n0.1,601,2e-6\r\n");
        let r = read(&text).unwrap();
        assert_eq!(r.samples, two_rows());
        assert_eq!(r.records, 2);
        // Lines are still counted right: the bad value is on line 5.
        let e = read(&text.replace("601", "x")).unwrap_err();
        assert_eq!(
            e,
            TelemetryError::NotANumber {
                line: 5,
                column: "speed_rad_s".into(),
                value: "x".into()
            }
        );
    }

    #[test]
    fn quoted_values() {
        // Quoted numbers, and a quoted note holding a comma, a doubled quote and a line break.
        let text = "time_s,speed_rad_s,measured_m,note\n\
             \"0\",\"600\",\" 1e-6 \",\"start, \"\"cold\"\"\nsecond line\"\n\
             0.1,601,2e-6,\n";
        let r = read(text).unwrap();
        assert_eq!(r.samples, two_rows());
        assert_eq!(r.records, 2);
        // The record after the two-line note starts on line 4.
        let e = read(&text.replace("0.1,601", "0.1,x")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("line 4, column `speed_rad_s`: `x` is not a number"),
            "{e}"
        );
    }

    #[test]
    fn blank_and_comment_lines_anywhere_keep_line_numbers() {
        // As before the `csv` crate: blank lines, blanks-only lines and indented comments are
        // skipped wherever they are, and every line is counted.
        let text = format!("\n# a\n   \n{HEADER}\n  # b, c\n0,600,1e-6\n\t\n#\n0.1,601,2e-6\n");
        let r = read(&text).unwrap();
        assert_eq!((r.records, r.samples), (2, two_rows()));
        let e = read(&text.replace("0.1,601,2e-6", "0.1,601")).unwrap_err();
        assert_eq!(
            e,
            TelemetryError::FieldCount {
                line: 9,
                found: 2,
                expected: 3
            }
        );
        // A row of empty fields is a row, not a blank line.
        let e = read(&format!("{HEADER}\n,,\n")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("line 2, column `time_s`: `` is not a number"),
            "{e}"
        );
        let e = read("# only a comment\n\n").unwrap_err();
        assert_eq!(e, TelemetryError::NoHeader);
    }
}
