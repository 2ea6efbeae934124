//! The command-line edge: argument parsing, file I/O and display. The only place with `anyhow`.

pub mod args;
pub mod bench;
pub mod campbell;
pub mod common;
pub mod response;
#[cfg(feature = "ros")]
pub mod run;
pub mod uq;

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
    /// Forced response of a DOF against speed (paper Figs. 8–9): CSV and SVG.
    Response(response::ResponseArgs),
    /// Timing figures as JSON (medians over repeats).
    Bench(bench::BenchArgs),
    /// Campbell diagram and critical speeds of the model, compared with the paper.
    Campbell(campbell::CampbellArgs),
    /// The condition-monitoring ROS 2 node: `run [--config F] [--ros-args ...]`.
    #[cfg(feature = "ros")]
    Run(run::RunArgs),
    /// Uncertainty study (paper Figs. 10–16): PCE against Monte Carlo, CSV, SVG and a summary.
    Uq(uq::UqArgs),
}

pub fn main() -> anyhow::Result<()> {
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
        #[cfg(feature = "ros")]
        Command::Run(a) => run::run(a, &ros),
        Command::Uq(a) => uq::run(a),
    }
}
