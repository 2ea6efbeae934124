//! The command-line edge: argument parsing, file I/O and display. The only place with `anyhow`.

pub mod args;
pub mod campbell;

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
    /// Campbell diagram and critical speeds of the model, compared with the paper.
    Campbell(campbell::CampbellArgs),
}

pub fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Campbell(a) => campbell::run(&a),
    }
}
