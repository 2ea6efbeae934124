//! Damaged and truncated MCAP recordings (GitHub issue 13). Any byte of a recording may be wrong
//! and any tail missing: the readers answer Ok or Err, never a panic or an abort, quickly; a
//! damaged byte never changes a sample silently; a truncated recording gives back every complete
//! message (counted independently from the intact file's chunk and message indexes).

use std::collections::BTreeMap;
use std::io::Cursor;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use gearbox_monitor::msgs::{Header, Time, Waveform};
use gearbox_monitor::telemetry::bag::{self, Topics};
use gearbox_monitor::telemetry::waveform_bag::{self, RawMessage};
use gearbox_monitor::telemetry::{Recording, TelemetryError, Truncation};

fn sample() -> Vec<u8> {
    std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/sample.mcap")).unwrap()
}

fn read(b: &[u8]) -> Result<Recording, TelemetryError> {
    bag::read(b, &Topics::default())
}

/// `f(bytes)`, with a panic turned into a test failure that names `what`.
fn no_panic<T>(what: &str, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|_| panic!("{what}: the reader panicked"))
}

/// Messages of the intact `file` inside chunks that end by byte `len` (its summary's chunk
/// indexes and message indexes, read by the `mcap` crate: not our reader).
fn intact_messages(file: &[u8], len: usize) -> usize {
    let summary = mcap::Summary::read(file).unwrap().unwrap();
    summary
        .chunk_indexes
        .iter()
        .filter(|c| (c.chunk_start_offset + c.chunk_length) as usize <= len)
        .map(|c| {
            summary
                .read_message_indexes(file, c)
                .unwrap()
                .values()
                .map(Vec::len)
                .sum::<usize>()
        })
        .sum()
}

/// The recording's samples as bit patterns, to compare exactly.
fn bits(r: &Recording) -> Vec<(u64, u64)> {
    r.samples
        .iter()
        .map(|s| (s.time.to_bits(), s.value.to_bits()))
        .collect()
}

#[test]
fn the_flipped_byte_of_the_issue_is_an_error_naming_the_chunk() {
    let mut b = sample();
    b[6410] = 0x21;
    let e = read(&b).unwrap_err();
    assert!(
        matches!(e, TelemetryError::McapRecord { offset: 44, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("CRC"), "{e}");
    assert!(!waveform_bag::has_waveforms(&b));
    assert!(waveform_bag::read(&b).is_err());
    // Through the CLI: exit status 1 (it was SIGABRT), the file and the record named.
    let dir = std::env::temp_dir().join(format!("gearbox_damage_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.mcap");
    std::fs::write(&path, &b).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_gearbox_monitor"))
        .args(["replay", "--input"])
        .arg(&path)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("bad.mcap") && err.contains("MCAP record at byte 44"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// Every byte of sample.mcap set to three other values: an answer every time, and a recording
/// read whole from a damaged file holds exactly the original samples (the chunk CRC guards them).
#[test]
fn every_damaged_byte_gives_an_answer_and_never_a_wrong_sample() {
    let b = sample();
    let good = bits(&read(&b).unwrap());
    let t = Instant::now();
    let (mut tried, mut ok, mut truncated) = (0, 0, 0);
    let mut m = b.clone();
    for pos in 0..b.len() {
        for v in [b[pos] ^ 0x01, b[pos] ^ 0x80, 0xFF ^ b[pos]] {
            m[pos] = v;
            tried += 1;
            match no_panic(&format!("byte {pos} = 0x{v:02x}"), || read(&m)) {
                Ok(r) if r.truncated.is_some() => {
                    truncated += 1;
                    let got = bits(&r);
                    assert!(got.is_empty() || got == good, "byte {pos} = 0x{v:02x}");
                }
                Ok(r) => {
                    ok += 1;
                    assert_eq!(bits(&r), good, "byte {pos} = 0x{v:02x} changed the samples");
                }
                Err(_) => {}
            }
        }
        m[pos] = b[pos];
    }
    let took = t.elapsed();
    eprintln!(
        "{tried} damaged files ({} positions × 3 values) in {took:.2?}: {ok} read whole with the \
         original samples, {truncated} read as truncated, {} refused",
        b.len(),
        tried - ok - truncated
    );
    assert!(took.as_secs_f64() < 60.0, "{took:?}");
}

#[test]
fn a_truncated_recording_keeps_every_complete_message() {
    let b = sample();
    let full = read(&b).unwrap();
    assert_eq!((full.records, full.truncated), (602, None));
    let mut last = 0;
    for len in (0..b.len()).step_by(100).chain([b.len() - 1, b.len()]) {
        let r = no_panic(&format!("length {len}"), || read(&b[..len]));
        let n = match r {
            Ok(rec) => {
                if len < b.len() {
                    let t = rec.truncated.expect("a short file is truncated");
                    assert_eq!((t.at_byte, t.messages_recovered), (len as u64, rec.records));
                }
                rec.records
            }
            // Only a file without a whole header has nothing to recover.
            Err(e) => {
                assert!(len < 44, "length {len}: {e}");
                0
            }
        };
        assert_eq!(n, intact_messages(&b, len), "length {len}");
        assert!(n >= last, "length {len}: {n} < {last}");
        last = n;
    }
    // The recorder that died at byte 12000, inside the first message index after the chunk.
    let rec = read(&b[..12000]).unwrap();
    assert_eq!(intact_messages(&b, 12000), 602);
    assert_eq!(
        rec.truncated,
        Some(Truncation {
            at_byte: 12000,
            record_offset: 8103,
            messages_recovered: 602
        })
    );
    assert_eq!(bits(&rec), bits(&full));
    assert!(rec.summary().contains("truncated"), "{}", rec.summary());
}

/// A recording in many small chunks, so that truncation loses them one by one.
fn chunked(rows: usize, chunk_size: u64) -> Vec<u8> {
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .chunk_size(Some(chunk_size))
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let schema = w
        .add_schema(bag::FLOAT64, "ros2msg", b"float64 data\n")
        .unwrap();
    let none = BTreeMap::new();
    let speed = w.add_channel(schema, "/shaft_speed", "cdr", &none).unwrap();
    let meas = w
        .add_channel(schema, "/vibration/measured", "cdr", &none)
        .unwrap();
    for i in 0..rows as u64 {
        for (ch, v) in [(speed, 600.0 + i as f64), (meas, 1e-6 * i as f64)] {
            let mut data = vec![0, 1, 0, 0];
            data.extend(f64::to_le_bytes(v));
            let h = mcap::records::MessageHeader {
                channel_id: ch,
                sequence: i as u32,
                log_time: 1_000_000_000 + i * 10_000_000,
                publish_time: 0,
            };
            w.write_to_known_channel(&h, &data).unwrap();
        }
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

#[test]
fn truncation_loses_chunks_one_by_one() {
    let b = chunked(400, 2000);
    let chunks = mcap::Summary::read(&b)
        .unwrap()
        .unwrap()
        .chunk_indexes
        .len();
    assert!(chunks >= 10, "{chunks} chunks");
    let mut last = 0;
    let mut steps = 0;
    for len in (0..=b.len()).step_by(100) {
        let n = match no_panic(&format!("length {len}"), || read(&b[..len])) {
            Ok(r) => r.records,
            Err(_) => 0,
        };
        assert_eq!(n, intact_messages(&b, len), "length {len}");
        assert!(n >= last);
        steps += usize::from(n > last);
        last = n;
    }
    assert!(steps >= chunks - 1, "{steps} steps for {chunks} chunks");
    assert_eq!(read(&b).unwrap().records, 800);
}

/// `file` rewritten with every message outside chunks (by the `mcap` crate).
fn unchunked(file: &[u8]) -> Vec<u8> {
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .use_chunks(false)
        .create(Cursor::new(Vec::new()))
        .unwrap();
    for m in mcap::MessageStream::new(file).unwrap() {
        w.write(&m.unwrap()).unwrap();
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

pub(crate) fn raw_recording(messages: usize, samples: usize) -> Vec<(u64, RawMessage)> {
    let t0: u64 = 1_767_225_600_000_000_000;
    let ms = 1_000_000;
    let time = |t: u64| Time::from_nanos(t as i64);
    let mut v = Vec::new();
    for k in 0..messages as u64 {
        let t = t0 + 100 * ms * k;
        v.push((t, RawMessage::Pulses(vec![time(t - 50 * ms), time(t)])));
        v.push((t + 10 * ms, RawMessage::Speed(600.0 + k as f64)));
        v.push((
            t + 20 * ms,
            RawMessage::Waveform(Waveform {
                header: Header {
                    stamp: time(t),
                    frame_id: String::new(),
                },
                sensor: "probe_x".into(),
                node: 11,
                direction: Waveform::DIRECTION_X,
                quantity: Waveform::QUANTITY_DISPLACEMENT,
                sample_rate: 25_600.0,
                samples: (0..samples)
                    .map(|i| 1e-6 * ((i as u64 * 7 + k * 13) as f64 * 0.37).sin())
                    .collect(),
            }),
        ));
    }
    v
}

#[test]
fn damaged_and_truncated_waveform_recordings() {
    // Small: every byte damaged three ways.
    let small = waveform_bag::write(&raw_recording(6, 64)).unwrap();
    let good = waveform_bag::read(&small).unwrap();
    let t = Instant::now();
    let mut m = small.clone();
    for pos in 0..small.len() {
        for v in [small[pos] ^ 0x01, small[pos] ^ 0x80, 0xFF ^ small[pos]] {
            m[pos] = v;
            let what = format!("byte {pos} = 0x{v:02x}");
            no_panic(&what, || waveform_bag::has_waveforms(&m));
            if let Ok(r) = no_panic(&what, || waveform_bag::read(&m)) {
                if r.truncated.is_none() {
                    assert_eq!(r.messages, good.messages, "{what} changed a message");
                }
            }
        }
        m[pos] = small[pos];
    }
    // The same messages unchunked: no CRC guards them, so damage reaches the CDR decoder of every
    // message kind (sequence lengths, strings): still an answer every time.
    let bare = unchunked(&small);
    let mut m = bare.clone();
    for pos in 0..bare.len() {
        for v in [bare[pos] ^ 0x01, bare[pos] ^ 0x80, 0xFF ^ bare[pos]] {
            m[pos] = v;
            let what = format!("unchunked byte {pos} = 0x{v:02x}");
            let _ = no_panic(&what, || waveform_bag::read(&m));
        }
        m[pos] = bare[pos];
    }
    eprintln!(
        "waveform recording: {} + {} (unchunked) positions × 3 values in {:.2?}",
        small.len(),
        bare.len(),
        t.elapsed()
    );
    // Large (several 1 MiB chunks): every ~1/300 of the file cut off, and each chunk's end.
    let large = waveform_bag::write(&raw_recording(200, 1024)).unwrap();
    let chunk_ends: Vec<usize> = mcap::Summary::read(&large)
        .unwrap()
        .unwrap()
        .chunk_indexes
        .iter()
        .map(|c| (c.chunk_start_offset + c.chunk_length) as usize)
        .collect();
    assert!(chunk_ends.len() >= 2, "{chunk_ends:?}");
    let mut cuts: Vec<usize> = (0..=300).map(|k| large.len() * k / 300).collect();
    cuts.extend(chunk_ends.iter().flat_map(|&e| [e - 1, e, e + 1]));
    cuts.sort_unstable();
    let mut last = 0;
    for len in cuts {
        let n = match no_panic(&format!("length {len}"), || {
            waveform_bag::read(&large[..len])
        }) {
            Ok(r) => {
                let t = r
                    .truncated
                    .map_or(r.messages.len(), |t| t.messages_recovered);
                assert_eq!(t, r.messages.len());
                r.messages.len()
            }
            Err(_) => 0,
        };
        assert_eq!(n, intact_messages(&large, len), "length {len}");
        assert!(n >= last, "length {len}");
        last = n;
    }
    assert_eq!(last, 600);
    // The note the CLI can print for a truncated raw recording.
    let cut = waveform_bag::read(&large[..chunk_ends[0] + 10]).unwrap();
    let notes = cut.notes();
    assert!(notes.iter().any(|n| n.contains("truncated")), "{notes:?}");
}
