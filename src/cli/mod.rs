//! The command-line edge: argument parsing, file I/O and display. The only place with `anyhow`.

pub mod args;
pub mod bands;
pub mod bench;
pub mod calibrate;
pub mod calibration;
pub mod campbell;
pub mod common;
#[cfg(feature = "ros")]
pub mod demo;
#[cfg(feature = "ros")]
pub mod demo_raw;
pub mod diagnose;
#[cfg(feature = "ros")]
pub mod fleet;
#[cfg(feature = "ros")]
pub mod install;
#[cfg(feature = "security")]
pub mod keystore;
pub mod out;
pub mod plant;
#[cfg(feature = "ros")]
pub mod priority;
#[cfg(feature = "ros")]
pub mod process;
pub mod raw;
pub mod recording;
pub mod replay;
pub mod response;
#[cfg(feature = "ros")]
pub mod run;
pub mod simulate;
pub mod surrogate_cache;
#[cfg(feature = "zenoh")]
pub mod uplink;
pub mod uq;
pub mod validate;
pub mod validate_detection;
pub mod validate_diagnosis;
pub mod validate_vector;

use clap::{Parser, Subcommand};

/// Vibration bands of a herringbone gearbox: rotordynamic model, polynomial chaos, ROS 2 node.
#[derive(Debug, Parser)]
#[command(name = "gearbox_monitor", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulated plant and node over localhost DDS, live view, plot at the end.
    #[cfg(feature = "ros")]
    Demo(demo::DemoArgs),
    /// The condition-monitoring ROS 2 node: `run [--config F] [--ros-args ...]`.
    #[cfg(feature = "ros")]
    Run(run::RunArgs),
    /// The node as an ament package under a prefix, for `ros2 run` and `ros2 launch`.
    #[cfg(feature = "ros")]
    Install(install::InstallArgs),
    /// A DDS Security (SROS2) keystore and its enclaves, made with OpenSSL.
    #[cfg(feature = "security")]
    Keystore(keystore::KeystoreArgs),
    /// The monitor over recorded telemetry (CSV or rosbag2 MCAP), offline: CSV and a plot.
    Replay(replay::ReplayArgs),
    /// What the changes in a recording are: the replay, with every diagnosis in full.
    Diagnose(replay::ReplayArgs),
    /// Bayesian calibration of the model to the machine, from a healthy recording.
    Calibrate(calibrate::CalibrateArgs),
    /// A simulated plant run (speed ramp through the critical, a fault part-way) to CSV or MCAP.
    Simulate(simulate::SimulateArgs),
    /// Campbell diagram and critical speeds of the model, compared with the paper.
    Campbell(campbell::CampbellArgs),
    /// Forced response of a DOF against speed (paper Figs. 8–9): CSV and SVG.
    Response(response::ResponseArgs),
    /// Can the calibration be trusted? Coverage, false alarms, detection limits, model-form errors.
    ValidateCalibration(validate::ValidateArgs),
    /// The early warning at scale: false alerts over many healthy hours, time to detection.
    ValidateDetection(validate_detection::ValidateDetectionArgs),
    /// Does the diagnosis name the cause? A confusion matrix over seeded faults of every cause.
    ValidateDiagnosis(validate_diagnosis::ValidateDiagnosisArgs),
    /// The vector test and the diagnoses across channels on seeded raw-signal plants (JSON).
    ValidateVector(validate_vector::ValidateVectorArgs),
    /// A site's predictions, alarms, alerts and diagnoses to a central site over Zenoh.
    #[cfg(feature = "zenoh")]
    Uplink(uplink::UplinkArgs),
    /// Uncertainty study (paper Figs. 10–16): PCE against Monte Carlo, CSV, SVG and a summary.
    Uq(uq::UqArgs),
    /// Timing figures as JSON (medians over repeats).
    Bench(bench::BenchArgs),
}

/// The process: the subcommand's result, then stdout's (a full disk fails the run; a closed pipe
/// does not). Errors go to stderr as `Error: …` with their causes; nothing here panics when a
/// stream fails (`out`).
pub fn main() -> std::process::ExitCode {
    let result = dispatch();
    let stdout_failure = out::finish();
    match (result, stdout_failure) {
        (Err(e), _) => {
            // The error and its causes, never a backtrace (`{e:?}` prints one when
            // RUST_BACKTRACE is set in the environment, which an operator did not ask for).
            let mut text = format!("Error: {e}");
            let causes: Vec<String> = e.chain().skip(1).map(|c| c.to_string()).collect();
            match causes.len() {
                0 => {}
                1 => text.push_str(&format!("\n\nCaused by:\n    {}", causes[0])),
                _ => {
                    text.push_str("\n\nCaused by:");
                    for (i, c) in causes.iter().enumerate() {
                        text.push_str(&format!("\n    {i}: {c}"));
                    }
                }
            }
            out::tell!("{text}");
            std::process::ExitCode::FAILURE
        }
        (Ok(()), Some(e)) => {
            out::tell!("Error: writing to stdout: {e}");
            std::process::ExitCode::FAILURE
        }
        (Ok(()), None) => std::process::ExitCode::SUCCESS,
    }
}

fn dispatch() -> anyhow::Result<()> {
    // `--ros-args … [--]` blocks are ROS's, not clap's.
    let argv: Vec<String> = std::env::args().collect();
    let (app, ros) = crate::ros_args::split_ros_args(&argv);
    let cli = Cli::parse_from(app);
    #[cfg(feature = "ros")]
    let is_run = matches!(cli.command, Command::Run(_));
    #[cfg(not(feature = "ros"))]
    let is_run = false;
    if !ros.is_empty() && !is_run {
        anyhow::bail!("--ros-args is only understood by `run`");
    }
    match cli.command {
        Command::Response(a) => response::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Campbell(a) => campbell::run(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Replay(a) => replay::run(&a),
        Command::Diagnose(a) => replay::run_with(&a, diagnose::Detail::Full),
        Command::Calibrate(a) => calibrate::run(&a),
        #[cfg(feature = "ros")]
        Command::Demo(a) => demo::run(&a),
        #[cfg(feature = "ros")]
        Command::Run(a) => run::run(a, &ros),
        #[cfg(feature = "ros")]
        Command::Install(a) => install::run(&a),
        #[cfg(feature = "security")]
        Command::Keystore(a) => keystore::run(&a),
        #[cfg(feature = "zenoh")]
        Command::Uplink(a) => uplink::run(&a),
        Command::Uq(a) => uq::run(a),
        Command::ValidateCalibration(a) => validate::run(&a),
        Command::ValidateDetection(a) => validate_detection::run(&a),
        Command::ValidateDiagnosis(a) => validate_diagnosis::run(&a),
        Command::ValidateVector(a) => validate_vector::run(&a),
    }
}
