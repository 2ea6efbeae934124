//! The architecture of docs/design.md §Layers, checked on the source: each top-level module uses
//! only the modules below it, the ROS host's own modules (`src/host/`) import each other one way
//! only, and the numerical core touches no file, clock, environment, network, terminal or global
//! RNG. A new upward `use crate::…`, a circle in the host or a `std::fs` in the core fails here.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Each top-level module of `src/`, bottom first, and the modules it builds on directly; it may use
/// those and everything they may use (docs/design.md §Layers).
const LAYERS: &[(&str, &[&str])] = &[
    ("units", &[]),
    ("uq", &[]),
    ("alarm", &[]),
    ("detection", &["uq"]),
    ("diagnosis", &["uq"]),
    ("ros_args", &[]),
    ("sample", &["units"]),
    ("signal", &[]),
    ("msgs", &[]),
    ("interfaces", &[]),
    ("security", &["ros_args"]),
    (
        "config",
        &[
            "units",
            "alarm",
            "detection",
            "diagnosis",
            "ros_args",
            "sample",
        ],
    ),
    ("model", &["config"]),
    ("response", &["model"]),
    ("surrogate", &["response", "uq"]),
    ("study", &["surrogate"]),
    ("calibration", &["surrogate", "sample"]),
    (
        "node",
        &["calibration", "msgs", "interfaces", "signal", "security"],
    ),
    ("host", &["node"]),
    ("telemetry", &["node"]),
    ("plot", &["telemetry"]),
    ("report", &["plot"]),
    ("validation", &["telemetry"]),
    ("uplink", &["host", "telemetry"]),
];

/// The ROS host's modules (`src/host/`), bottom first, and the host modules each builds on
/// directly (src/host/mod.rs has the same table by layer).
const HOST_LAYERS: &[(&str, &[&str])] = &[
    ("qos", &[]),
    ("service", &["qos"]),
    ("type_description", &["service"]),
    ("dds", &["type_description"]),
    ("logger", &[]),
    ("dds_log", &["logger"]),
    ("calibration_file", &[]),
    ("trigger", &["service"]),
    ("params", &["dds"]),
    ("lifecycle", &["service"]),
    ("tracking", &["dds"]),
    ("event", &["params", "trigger"]),
    ("start", &["dds"]),
    ("setup", &["event", "tracking", "calibration_file", "start"]),
    ("event_loop", &["setup", "lifecycle", "dds_log"]),
    ("managed", &["event_loop"]),
    ("plain", &["managed"]),
    ("container", &["plain"]),
];

/// What each module may use: its direct foundations and, transitively, theirs.
fn allowed() -> BTreeMap<&'static str, BTreeSet<&'static str>> {
    closure(LAYERS)
}

/// Each module of `layers` with its direct foundations and, transitively, theirs.
fn closure(
    layers: &[(&'static str, &[&'static str])],
) -> BTreeMap<&'static str, BTreeSet<&'static str>> {
    let mut out: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    for (m, direct) in layers {
        let mut all = BTreeSet::new();
        for d in *direct {
            all.insert(*d);
            all.extend(out.get(d).into_iter().flatten().copied());
        }
        out.insert(m, all);
    }
    out
}

/// The pure numerical core: no I/O of any kind, no clock, no global RNG (seeds are arguments).
const PURE: &[&str] = &[
    "units",
    "uq",
    "detection",
    "diagnosis",
    "sample",
    "signal",
    "config",
    "model",
    "response",
    "surrogate",
    "study",
    "calibration",
];

/// Tokens that would make a core module impure.
const IMPURE: &[&str] = &[
    "std::fs",
    "std::env",
    "std::net",
    "std::time::Instant",
    "SystemTime",
    "Instant::now",
    "thread_rng",
    "rand::rng()",
    "from_entropy",
    "from_os_rng",
    "println!",
    "eprintln!",
    "std::io::stdout",
    "std::process",
];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The source of top-level module `m` (its file or its folder), comments removed.
fn module_code(m: &str) -> Vec<(PathBuf, String)> {
    let mut files = Vec::new();
    let single = src().join(format!("{m}.rs"));
    if single.exists() {
        files.push(single);
    }
    let dir = src().join(m);
    if dir.is_dir() {
        rust_files(&dir, &mut files);
    }
    assert!(!files.is_empty(), "module {m} not found under src/");
    files
        .into_iter()
        .map(|p| {
            let code = without_comments(&std::fs::read_to_string(&p).unwrap());
            (p, code)
        })
        .collect()
}

/// `text` without its comment lines.
fn without_comments(text: &str) -> String {
    text.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .map(|l| format!("{l}\n"))
        .collect()
}

/// `path` relative to `src/`, for messages.
fn rel(path: &Path) -> String {
    path.strip_prefix(src()).unwrap().display().to_string()
}

/// The crate modules named as `crate::NAME` in `code`.
fn crate_uses(code: &str) -> BTreeSet<String> {
    names_after(code, "crate::")
}

/// The names that follow `prefix` in `code` where `prefix` starts a path (not `x_crate::`,
/// `a::super::`).
fn names_after(code: &str, prefix: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (i, _) in code.match_indices(prefix) {
        if i > 0 && code[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_' || c == ':') {
            continue; // `gearbox_monitor_crate::` and the like
        }
        let name: String = code[i + prefix.len()..]
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        if !name.is_empty() {
            out.insert(name);
        }
    }
    out
}

/// A layer table has no cycle: every foundation is a module listed earlier.
fn assert_bottom_first(layers: &[(&str, &[&str])], what: &str) {
    let order: Vec<&str> = layers.iter().map(|(m, _)| *m).collect();
    for (i, (m, ok)) in layers.iter().enumerate() {
        for d in *ok {
            let j = order.iter().position(|x| x == d);
            assert!(
                j.is_some_and(|j| j < i),
                "{what}{m} may use {d}, which is not below it"
            );
        }
    }
}

fn top_level_modules() -> BTreeSet<String> {
    let lib = std::fs::read_to_string(src().join("lib.rs")).unwrap();
    lib.lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod "))
        .map(|l| l.trim_end_matches(';').to_string())
        .collect()
}

#[test]
fn every_module_has_a_place_in_the_layers() {
    let listed: BTreeSet<String> = LAYERS.iter().map(|(m, _)| m.to_string()).collect();
    let mut missing: Vec<String> = top_level_modules()
        .difference(&listed)
        .filter(|m| *m != "cli") // the top: it may use everything
        .cloned()
        .collect();
    missing.sort();
    assert!(
        missing.is_empty(),
        "modules without a layer in docs/design.md §Layers and tests/it/layering.rs: {missing:?}"
    );
}

#[test]
fn dependencies_point_one_way() {
    let allowed = allowed();
    let mut upward = Vec::new();
    for (m, ok) in &allowed {
        for (path, code) in module_code(m) {
            for used in crate_uses(&code) {
                if used != *m && !ok.contains(used.as_str()) {
                    upward.push(format!("{} uses crate::{used}", rel(&path)));
                }
            }
        }
    }
    assert!(
        upward.is_empty(),
        "dependencies against docs/design.md §Layers:\n{}",
        upward.join("\n")
    );
    assert_bottom_first(LAYERS, "");
}

/// The host modules named in `code`: `crate::host::NAME`, and `super::NAME` in a file directly
/// under `src/host/` (a child of the event loop's folder says `super::` for the loop itself).
fn host_uses(code: &str, direct_child: bool) -> BTreeSet<String> {
    let mut out = names_after(code, "crate::host::");
    if direct_child {
        out.extend(names_after(code, "super::"));
    }
    out
}

#[test]
fn the_host_imports_one_way_without_a_circle() {
    let allowed = closure(HOST_LAYERS);
    let dir = src().join("host");
    let mut files = Vec::new();
    rust_files(&dir, &mut files);
    let mut found: BTreeSet<String> = BTreeSet::new();
    let mut against = Vec::new();
    for path in files {
        let r = path.strip_prefix(&dir).unwrap();
        let parts: Vec<String> = r.iter().map(|c| c.to_string_lossy().into_owned()).collect();
        let own = parts[0].trim_end_matches(".rs").to_string();
        if own == "mod" {
            continue; // src/host/mod.rs: declarations and re-exports only
        }
        found.insert(own.clone());
        let code = without_comments(&std::fs::read_to_string(&path).unwrap());
        let lib = code.split("#[cfg(test)]").next().unwrap_or("").to_string();
        for used in host_uses(&lib, parts.len() == 1) {
            let known = HOST_LAYERS.iter().any(|(m, _)| *m == used);
            let ok = allowed
                .get(own.as_str())
                .is_some_and(|a| a.contains(used.as_str()));
            if used != own && known && !ok {
                against.push(format!("{} uses host::{used}", rel(&path)));
            }
        }
    }
    assert!(
        against.is_empty(),
        "host imports against src/host/mod.rs's table (an upward arrow or a circle):\n{}",
        against.join("\n")
    );
    let listed: BTreeSet<String> = HOST_LAYERS.iter().map(|(m, _)| m.to_string()).collect();
    assert_eq!(
        found, listed,
        "every host module has a place in the table, and only those"
    );
    assert_bottom_first(HOST_LAYERS, "host::");
    // The checker itself: an upward use and a `super::` sibling are both seen.
    let seen = host_uses(
        "use super::event_loop::EventLoop;\nlet q = crate::host::qos::latched_qos();",
        true,
    );
    assert_eq!(seen.into_iter().collect::<Vec<_>>(), ["event_loop", "qos"]);
    assert!(!allowed["setup"].contains("event_loop") && allowed["container"].contains("qos"));
}

#[test]
fn the_numerical_core_is_pure() {
    let mut found = Vec::new();
    for m in PURE {
        for (path, code) in module_code(m) {
            // Unit tests may read fixtures; only the library code counts.
            let lib = code.split("#[cfg(test)]").next().unwrap_or("");
            for t in IMPURE {
                if lib.contains(t) {
                    found.push(format!("{}: {t}", rel(&path)));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "impure code in the core:\n{}",
        found.join("\n")
    );
}

#[test]
fn the_checker_sees_an_upward_use() {
    let code = "use crate::node::band::Band;\nlet x = crate::units::to_rpm(1.0);\n// crate::cli\n";
    let uses: Vec<String> = crate_uses(&without_comments(code)).into_iter().collect();
    assert_eq!(uses, ["node", "units"]);
    // The closure: the node may use the units through its foundations; nothing below it may use it.
    let a = allowed();
    assert!(a["node"].contains("units") && a["node"].contains("uq"));
    assert!(a.iter().all(|(m, ok)| *m == "node"
        || !ok.contains("node")
        || [
            "host",
            "telemetry",
            "plot",
            "report",
            "validation",
            "uplink"
        ]
        .contains(m)));
    assert!(a["uq"].is_empty() && !a["config"].contains("model"));
}
