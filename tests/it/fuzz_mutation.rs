//! The seeded mutation test of every parser of outside input (issue 13; docs/fuzzing.md): the
//! committed fuzz corpus of each parser (`fuzz/corpus/<target>/`), mutated many times with a fixed
//! seed — bit flips, bytes set to 0x00/0xFF/0x7F/0x80, words set to extreme integers and floats,
//! truncation, insertion, duplicated ranges, splices of two corpus files and, in the text formats,
//! numbers replaced by 1e300, -0, NaN, huge integers — and fed through the same entry points as
//! the coverage-guided targets (`fuzz/src/lib.rs`, included here). Every case must give `Ok` or an
//! `Err` with a message, never a panic, and must not allocate absurdly (a counting allocator
//! watches the parser's thread). Stable Rust, no fuzzer, bounded time; the number of cases per
//! parser is printed (`cargo test --release --test it fuzz_mutation -- --nocapture`).
//!
//! The exhaustive single-byte damage of MCAP recordings is `mcap_damage`'s; here the MCAP cases
//! are the stacked, multi-byte and splicing mutations it does not make.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

#[path = "../../fuzz/src/lib.rs"]
mod harness;

use harness::Outcome;

// ---------------------------------------------------------------------------------------------
// Allocation watch

/// The system allocator, counting what the watched thread holds while a case runs. It is the
/// allocator of the whole `it` test binary; it counts only on a thread that is running a case of
/// this module (one thread-local flag read on every other allocation).
struct Counting;

thread_local! {
    static WATCHING: Cell<bool> = const { Cell::new(false) };
    /// Bytes allocated minus bytes freed since the case began [bytes].
    static LIVE: Cell<isize> = const { Cell::new(0) };
    /// The most `LIVE` reached [bytes].
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

/// Adds `delta` bytes to the watched thread's account (nothing when it is not watched).
fn note(delta: isize) {
    let _ = WATCHING.try_with(|w| {
        if w.get() {
            let live = LIVE.with(|l| {
                l.set(l.get() + delta);
                l.get()
            });
            PEAK.with(|p| p.set(p.get().max(live)));
        }
    });
}

// SAFETY: every call is forwarded to `System` unchanged; the bookkeeping touches only
// const-initialised thread locals (no allocation, no destructor).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size() as isize);
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size() as isize);
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note(-(layout.size() as isize));
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size as isize - layout.size() as isize);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Most memory one case may hold at once [bytes]: the inputs are at most tens of kilobytes, so
/// anything near this is an allocation sized by a damaged length field.
const MAX_CASE_BYTES: isize = 256 << 20;

/// Runs `f` with the allocation watch on; returns its value and the peak it held [bytes].
fn watched<T>(f: impl FnOnce() -> T) -> (T, isize) {
    LIVE.with(|l| l.set(0));
    PEAK.with(|p| p.set(0));
    WATCHING.with(|w| w.set(true));
    let out = f();
    WATCHING.with(|w| w.set(false));
    (out, PEAK.with(Cell::get))
}

// ---------------------------------------------------------------------------------------------
// Corpus

fn corpus_dir(target: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target)
}

/// The committed corpus of `target` (name, bytes), in file-name order (the test is
/// deterministic).
fn corpus(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = corpus_dir(target);
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    paths.sort();
    let files: Vec<(String, Vec<u8>)> = paths
        .iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(p).unwrap())
        })
        .collect();
    assert!(!files.is_empty(), "{}: an empty corpus", dir.display());
    files
}

// ---------------------------------------------------------------------------------------------
// Mutations

/// Integers and floats a damaged length, count or value field holds, as raw words.
fn extreme_word(rng: &mut StdRng) -> Vec<u8> {
    let words: [&[u8]; 14] = [
        &0u32.to_le_bytes(),
        &u32::MAX.to_le_bytes(),
        &0x7FFF_FFFFu32.to_le_bytes(),
        &0x8000_0000u32.to_le_bytes(),
        &0x8000_0000u32.to_be_bytes(),
        &u64::MAX.to_le_bytes(),
        &(i64::MAX as u64).to_le_bytes(),
        &(1u64 << 32).to_le_bytes(),
        &f64::NAN.to_le_bytes(),
        &f64::INFINITY.to_le_bytes(),
        &f64::NEG_INFINITY.to_le_bytes(),
        &(-0.0f64).to_le_bytes(),
        &1e300f64.to_le_bytes(),
        &f64::MIN_POSITIVE.to_le_bytes(),
    ];
    words[rng.random_range(0..words.len())].to_vec()
}

/// One byte-level mutation of `b` in place; `other` is another corpus file (for splicing).
fn mutate_bytes(rng: &mut StdRng, b: &mut Vec<u8>, other: &[u8]) {
    if b.is_empty() {
        b.extend_from_slice(&other[..other.len().min(64)]);
        return;
    }
    let n = b.len();
    let at = rng.random_range(0..n);
    match rng.random_range(0..9) {
        0 => b[at] ^= 1 << rng.random_range(0..8),
        1 => b[at] = [0x00, 0xFF, 0x7F, 0x80][rng.random_range(0..4)],
        2 => {
            // A word at an aligned offset (CDR, MCAP lengths), or anywhere.
            let w = extreme_word(rng);
            let at = if rng.random_bool(0.5) { at & !3 } else { at };
            for (i, x) in w.into_iter().enumerate() {
                if let Some(y) = b.get_mut(at + i) {
                    *y = x;
                }
            }
        }
        3 => b.truncate(at),
        4 => {
            let k = rng.random_range(1..=16);
            let ins: Vec<u8> = (0..k).map(|_| rng.random::<u8>()).collect();
            b.splice(at..at, ins);
        }
        5 => {
            // A range duplicated in place (a repeated record, field or line).
            let len = rng.random_range(1..=(n - at).min(512));
            let r = b[at..at + len].to_vec();
            b.splice(at..at, r);
        }
        6 => {
            // Splice: the head of this file, the tail of another.
            let cut = rng.random_range(0..=other.len());
            b.truncate(at);
            b.extend_from_slice(&other[cut..]);
        }
        7 => {
            // A range removed.
            let len = rng.random_range(1..=(n - at).min(512));
            b.drain(at..at + len);
        }
        _ => {
            // A range of the other file copied over this one.
            if !other.is_empty() {
                let from = rng.random_range(0..other.len());
                let len = rng.random_range(1..=(other.len() - from).min(64));
                for (i, &x) in other[from..from + len].iter().enumerate() {
                    if let Some(y) = b.get_mut(at + i) {
                        *y = x;
                    }
                }
            }
        }
    }
}

/// What a number in a text format is replaced by.
const NUMBERS: [&str; 20] = [
    "1e300",
    "-1e300",
    "1e-320",
    "-0",
    "-0.0",
    "NaN",
    "nan",
    ".nan",
    "inf",
    "-inf",
    ".inf",
    "-.inf",
    "0",
    "99999999999999999999999999",
    "-9223372036854775809",
    "9223372036854775807",
    "18446744073709551616",
    "4294967296",
    "1e309",
    "0x7fffffff",
];

/// The byte ranges of the numbers in `t` (digits, with a sign, a point and an exponent).
fn numbers(t: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < t.len() {
        if t[i].is_ascii_digit() {
            let mut start = i;
            if start > 0 && (t[start - 1] == b'-' || t[start - 1] == b'+') {
                start -= 1;
            }
            while i < t.len() && (t[i].is_ascii_digit() || b".eE".contains(&t[i])) {
                if (t[i] == b'e' || t[i] == b'E') && i + 1 < t.len() && b"+-".contains(&t[i + 1]) {
                    i += 1;
                }
                i += 1;
            }
            out.push((start, i));
        } else {
            i += 1;
        }
    }
    out
}

/// One mutation of a text input: mostly on its numbers and lines (so it stays text the parser
/// reads far into), sometimes on its bytes.
fn mutate_text(rng: &mut StdRng, b: &mut Vec<u8>, other: &[u8]) {
    match rng.random_range(0..10) {
        0..=3 => {
            let nums = numbers(b);
            if nums.is_empty() {
                return mutate_bytes(rng, b, other);
            }
            let (s, e) = nums[rng.random_range(0..nums.len())];
            let with = NUMBERS[rng.random_range(0..NUMBERS.len())];
            b.splice(s..e, with.bytes());
        }
        4..=6 => {
            // Lines: one duplicated, removed, or taken from the other file.
            let lines: Vec<&[u8]> = b.split_inclusive(|&c| c == b'\n').collect();
            let theirs: Vec<&[u8]> = other.split_inclusive(|&c| c == b'\n').collect();
            if lines.is_empty() || theirs.is_empty() {
                return mutate_bytes(rng, b, other);
            }
            let k = rng.random_range(0..lines.len());
            let mut out: Vec<&[u8]> = lines.clone();
            match rng.random_range(0..3) {
                0 => out.insert(k, lines[k]),
                1 => {
                    out.remove(k);
                }
                _ => out.insert(k, theirs[rng.random_range(0..theirs.len())]),
            }
            *b = out.concat();
        }
        _ => mutate_bytes(rng, b, other),
    }
}

// ---------------------------------------------------------------------------------------------
// The runner

/// Cases of one parser: how many, and how they ended.
#[derive(Debug, Default)]
struct Tally {
    cases: usize,
    ok: usize,
    refused: usize,
    peak: isize,
}

/// Where a failing case is written, to rerun under the fuzzer (`cargo fuzz run T FILE`).
fn save_failure(target: &str, case: usize, input: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join("gearbox_fuzz_mutation");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{target}-{case}.bin"));
    std::fs::write(&p, input).unwrap();
    p
}

/// Runs `cases` mutated inputs of `target`'s corpus through `parse` (seeded by `seed`), at most
/// for `budget`: the unmutated corpus first, then 1–4 stacked mutations of a random file (a seed
/// half the time).
fn run(
    target: &str,
    seed: u64,
    cases: usize,
    budget: Duration,
    text: bool,
    parse: fn(&[u8]) -> Outcome,
) -> Tally {
    let files = corpus(target);
    let seeds: Vec<usize> = (0..files.len())
        .filter(|&i| files[i].0.starts_with("seed_"))
        .collect();
    let mut rng = StdRng::seed_from_u64(seed);
    let mut tally = Tally::default();
    let t0 = Instant::now();
    for case in 0..cases {
        if t0.elapsed() > budget {
            break;
        }
        let input = if case < files.len() {
            files[case].1.clone()
        } else {
            // Half the cases start from a seed (a valid input, so the mutation lands deep in the
            // parser), half from any corpus file.
            let from = if !seeds.is_empty() && rng.random_bool(0.5) {
                seeds[rng.random_range(0..seeds.len())]
            } else {
                rng.random_range(0..files.len())
            };
            let mut b = files[from].1.clone();
            let other = &files[rng.random_range(0..files.len())].1;
            for _ in 0..rng.random_range(1..=4) {
                if text {
                    mutate_text(&mut rng, &mut b, other);
                } else {
                    mutate_bytes(&mut rng, &mut b, other);
                }
            }
            b
        };
        let (outcome, peak) =
            watched(|| catch_unwind(AssertUnwindSafe(|| harness::check(target, parse(&input)))));
        tally.cases += 1;
        tally.peak = tally.peak.max(peak);
        match outcome {
            Ok(true) => tally.ok += 1,
            Ok(false) if case < files.len() && files[case].0.starts_with("seed_") => {
                // The seeds are valid inputs: a refusal is a fault of the harness or the parser.
                panic!(
                    "{target}: seed {} refused: {:?}",
                    files[case].0,
                    parse(&input)
                );
            }
            Ok(false) => tally.refused += 1,
            Err(_) => {
                let p = save_failure(target, case, &input);
                panic!(
                    "{target}: case {case} panicked or refused without a message; input in {}",
                    p.display()
                );
            }
        }
        if peak > MAX_CASE_BYTES {
            let p = save_failure(target, case, &input);
            panic!(
                "{target}: case {case} held {peak} bytes at once for a {}-byte input; input in {}",
                input.len(),
                p.display()
            );
        }
    }
    println!(
        "fuzz_mutation {target}: {} cases ({} files in the corpus): {} Ok, {} Err; peak {:.1} MiB; {:.2} s",
        tally.cases,
        files.len(),
        tally.ok,
        tally.refused,
        tally.peak as f64 / (1 << 20) as f64,
        t0.elapsed().as_secs_f64()
    );
    assert!(
        tally.cases >= files.len().min(cases),
        "{target}: too few cases ran"
    );
    tally
}

/// Time each parser may take at most [s]: the case counts take 2–4 s each on this 2-core
/// machine under load, the six run in parallel, the module stays inside 10–20 s.
const BUDGET: Duration = Duration::from_secs(5);

#[test]
fn mcap_recordings_survive_mutation() {
    let t = run("mcap", 13, 60_000, BUDGET, false, harness::mcap);
    assert!(t.ok > 0 && t.refused > 0, "{t:?}");
}

#[test]
fn csv_recordings_survive_mutation() {
    let t = run("csv", 14, 90_000, BUDGET, true, harness::csv);
    assert!(t.ok > 0 && t.refused > 0, "{t:?}");
}

#[test]
fn config_files_survive_mutation() {
    let t = run("config", 15, 12_000, BUDGET, true, harness::config);
    assert!(t.ok > 0 && t.refused > 0, "{t:?}");
}

#[test]
fn params_files_survive_mutation() {
    let t = run(
        "params_file",
        16,
        45_000,
        BUDGET,
        true,
        harness::params_file,
    );
    assert!(t.ok > 0 && t.refused > 0, "{t:?}");
}

#[test]
fn ros_args_survive_mutation() {
    let t = run("ros_args", 17, 100_000, BUDGET, true, harness::ros_args);
    assert!(t.ok > 0 && t.refused > 0, "{t:?}");
}

#[cfg(feature = "ros")]
#[test]
fn cdr_payloads_survive_mutation() {
    let t = run("cdr", 18, 15_000, BUDGET, false, harness::cdr);
    assert!(t.ok > 0 && t.refused > 0, "{t:?}");
}

// ---------------------------------------------------------------------------------------------
// Findings of the coverage-guided runs (docs/fuzzing.md §Findings), each with its reproducer in
// the corpus.

/// Finding 1 (`fuzz/corpus/mcap/finding1_record_length_overflow.mcap`): a record length near
/// 2^64 overflowed `start + len` in `mcap_walk::body_range` before the length was refused
/// (`bool::then_some` evaluates its argument first): a panic wherever overflow checks are on
/// (`cargo test`, debug builds, the fuzz build). Top-level records, records inside a chunk, and
/// both readers.
#[test]
fn finding1_an_mcap_record_length_near_2_pow_64_is_refused() {
    let sample =
        std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/sample.mcap"))
            .unwrap();
    let repro =
        std::fs::read(corpus_dir("mcap").join("finding1_record_length_overflow.mcap")).unwrap();
    // The header record's length (bytes 9..17, after the magic and the opcode).
    let mut top = sample.clone();
    top[9..17].copy_from_slice(&u64::MAX.to_le_bytes());
    let mut near = sample.clone();
    near[9..17].copy_from_slice(&(u64::MAX - 8).to_le_bytes());
    // The reproducer's long record is in a tail the reader recovers from (a truncated file).
    let r = catch_unwind(AssertUnwindSafe(|| harness::mcap(&repro)));
    assert!(
        harness::check("mcap", r.expect("reproducer: the MCAP readers panicked")),
        "the reproducer's complete messages are recovered"
    );
    for (what, b) in [("u64::MAX", top), ("2^64 - 9", near)] {
        let r = catch_unwind(AssertUnwindSafe(|| harness::mcap(&b)));
        let e = r
            .unwrap_or_else(|_| panic!("{what}: the MCAP readers panicked"))
            .unwrap_err();
        assert!(e.contains("record at byte 8"), "{what}: {e}");
    }
}

// ---------------------------------------------------------------------------------------------
// Seeds

/// Writes the seed inputs of every target into `fuzz/corpus/<target>/seed_*` (valid inputs:
/// the test recordings, the default config, parameter files, argument lists, the CDR of every
/// subscribed message and service request). Run once by hand before fuzzing; the committed corpus
/// is these seeds plus what `cargo fuzz cmin` kept (docs/fuzzing.md):
/// `cargo test --release --test it write_seed_corpus -- --ignored`.
#[test]
#[ignore = "writes fuzz/corpus; run by hand"]
fn write_seed_corpus() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let put = |target: &str, name: &str, bytes: &[u8]| {
        let dir = corpus_dir(target);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(format!("seed_{name}")), bytes).unwrap();
    };
    let read = |p: &str| std::fs::read(root.join(p)).unwrap();

    // MCAP: the amplitude recording of the tests and a small raw-signal recording.
    put("mcap", "sample.mcap", &read("tests/data/sample.mcap"));
    let raw = super::mcap_damage::raw_recording(3, 64);
    let raw = gearbox_monitor::telemetry::waveform_bag::write(&raw).unwrap();
    put("mcap", "raw.mcap", &raw);

    // CSV: the head of the test recording, and the other units, quoting, BOM, CRLF, comments.
    let sample = String::from_utf8(read("tests/data/sample.csv")).unwrap();
    let head: String = sample.lines().take(12).map(|l| format!("{l}\n")).collect();
    put("csv", "sample.csv", head.as_bytes());
    put(
        "csv",
        "rpm_um.csv",
        b"# plant 7\ntime_s,speed_rpm,measured_um,temperature_c\n0,5600,1.2,40\n0.04,5601.5,1.25,40\n\n0.08,5603,1.19,41\n",
    );
    put(
        "csv",
        "quoted_crlf.csv",
        "\u{feff}\"time_s\",\"measured_mm\",\"speed_rad_s\"\r\n\"0.0\",\"0.0012\",\"586.4\"\r\n 0.5 , 0.0013 , 590 \r\n"
            .as_bytes(),
    );

    // Configuration files: the default one and a short partial one.
    put("config", "default.yaml", &read("config/default.yaml"));
    let plant = String::from_utf8(read("config/default.yaml"))
        .unwrap()
        .replace("namespace: /\n", "namespace: /plant\n")
        .replace("node_name: gearbox_monitor", "node_name: gb7");
    put("config", "plant.yaml", plant.as_bytes());

    // Parameter files: exact, nested, wildcard, every node parameter, QoS overrides.
    put(
        "params_file",
        "wildcards.yaml",
        b"/**:\n  ros__parameters:\n    alarm:\n      margin: 0.1\n    hardware_id: \"any\"\n/gearbox_monitor:\n  ros__parameters:\n    alarm:\n      margin: 0.25\n      on_delay: 0.5\nplant:\n  \"*\":\n    ros__parameters:\n      alarm:\n        latching: true\n",
    );
    let mut all = String::from("/gearbox_monitor:\n  ros__parameters:\n");
    for (name, value) in gearbox_monitor::config::node::NodeSettings::default().to_params() {
        all += &format!("    {name}: {}\n", yaml(&value));
    }
    put("params_file", "all.yaml", all.as_bytes());
    put(
        "params_file",
        "qos.yaml",
        b"gearbox_monitor:\n  ros__parameters:\n    use_sim_time: true\n    qos_overrides:\n      /shaft_speed:\n        subscription:\n          depth: 10\n          reliability: reliable\n    max_speed: 1.5e3\n",
    );

    // --ros-args lists, one argument a line.
    for (name, args) in [
        (
            "every_flag",
            &[
                "run",
                "--ros-args",
                "--params-file",
                "p.yaml",
                "-p",
                "alarm.margin:=0.2",
                "--param",
                "alarm.latching:=true",
                "-p",
                "hardware_id:=gb-7",
                "-p",
                "max_speed:=1.5e3",
                "-r",
                "__ns:=/plant",
                "-r",
                "__node:=gb7",
                "-r",
                "shaft_speed:=/plant/speed",
                "--log-level",
                "debug",
                "--enclave",
                "/gearbox",
                "--",
                "--config",
                "gb7.yaml",
            ][..],
        ),
        (
            "launch_ros",
            &[
                "--ros-args",
                "--log-level",
                "gearbox_monitor:=info",
                "-r",
                "__node:=gearbox_monitor",
                "-r",
                "__ns:=/",
                "--params-file",
                "/tmp/launch_params.yaml",
                "--disable-rosout-logs",
                "--disable-stdout-logs",
            ][..],
        ),
        (
            "values",
            &[
                "-p",
                "speed_unit:=rpm",
                "-p",
                "use_sim_time:=True",
                "-p",
                "alarm.margin:=0.3",
            ][..],
        ),
    ] {
        put(
            "ros_args",
            &format!("{name}.txt"),
            args.join("\n").as_bytes(),
        );
    }

    #[cfg(feature = "ros")]
    for (name, input) in harness::cdr_seeds() {
        put("cdr", &format!("{name}.cdr"), &input);
    }
}

/// `value` as a YAML scalar or flow sequence.
fn yaml(value: &gearbox_monitor::ros_args::ParamValue) -> String {
    use gearbox_monitor::ros_args::ParamValue as V;
    fn list<T: std::fmt::Debug>(v: &[T]) -> String {
        let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
        format!("[{}]", items.join(", "))
    }
    match value {
        V::Bool(b) => b.to_string(),
        V::Integer(i) => i.to_string(),
        V::Double(d) => format!("{d:?}"),
        V::String(s) => format!("{s:?}"),
        V::BoolArray(a) => list(a),
        V::IntegerArray(a) => list(a),
        V::DoubleArray(a) => list(a),
        V::StringArray(a) => list(a),
    }
}
