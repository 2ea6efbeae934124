//! A fleet of `gearbox_monitor run` nodes on one host (issue 13): N node processes, one per
//! gearbox namespace (`/gearbox_01` … ), the built-in configuration, fed shaft speed and measured
//! amplitude at 100 Hz (the first `--fast` of them at 1 kHz) by this driver, which times every
//! prediction against the sample it answers, reads each process's CPU and RSS from /proc, and
//! kills one node (SIGKILL) half-way through and restarts it.
//!
//! Starts DDS: run it inside a private network namespace whose only interface is lo, as
//! `benches/fleet.sh` (the full run) and `tests/interop/fleet.sh` (the CI check) do:
//! `unshare --net sh -c 'ip link set lo up; exec target/release/examples/fleet --nodes 20'`
//!
//! Prints one JSON document on stdout (also written to `--json`), a table on stderr; with
//! `--check`, exits 1 when a check fails (docs/fleet.md lists them).

#[cfg(feature = "ros")]
mod drive;
#[cfg(feature = "ros")]
mod procfs;
#[cfg(feature = "ros")]
mod report;
#[cfg(feature = "ros")]
mod stats;

#[cfg(feature = "ros")]
fn main() {
    match run::main() {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("fleet: {e:#}");
            std::process::exit(2);
        }
    }
}

#[cfg(not(feature = "ros"))]
fn main() {
    eprintln!("fleet: needs the `ros` feature (on by default)");
    std::process::exit(2);
}

#[cfg(feature = "ros")]
mod run;
