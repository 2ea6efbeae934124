//! `gearbox_monitor simulate`: a simulated plant run written as CSV or rosbag2 MCAP, without DDS.

use std::path::PathBuf;

use clap::Args;

use super::plant::{describe_fault, describe_truth, PlantArgs, PlantDefaults};
use super::recording::{write_recording, Format, TopicArgs};
use crate::telemetry::Row;

/// Arguments of `simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    #[command(flatten)]
    pub topics: TopicArgs,
    /// Output file, `.csv` or `.mcap` (rosbag2, ros2 profile).
    #[arg(long)]
    pub out: PathBuf,
    /// File format; from the extension without it.
    #[arg(long, value_enum)]
    pub format: Option<Format>,
}

/// Runs `simulate`.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    let format = match args.format {
        Some(f) => f,
        None => Format::from_path(&args.out)?,
    };
    let (_, _, plant, _) = args.plant.build(&PlantDefaults::SIMULATE)?;
    let truth = plant.truth;
    let fault = plant.config.fault;
    let rows: Vec<Row> = plant.collect();
    write_recording(&args.out, format, &rows, &args.topics.topics())?;
    println!("{}", describe_truth(&truth));
    if let Some(f) = fault {
        println!("{}", describe_fault(&f));
    }
    println!("wrote {} rows to {}", rows.len(), args.out.display());
    Ok(())
}
