//! The command-line contract (SPEC §11).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "acego-view",
    version,
    about = "Audit mixed-source robot and egocentric human datasets (ACE-Ego-0)"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print a robot's joint-centric morphology graph (nodes, chains, 29 features per joint).
    Graph(GraphArgs),
    /// Write the built-in demo mixture (LeRobot v3.0 folders + mixture.toml), with known
    /// injected defects.
    Demo(DemoArgs),
}

#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Output folder (replaced if it holds an earlier acego-view output).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct GraphArgs {
    /// URDF file.
    pub urdf: PathBuf,
    /// Link where the left manipulation chain ends.
    #[arg(long, value_name = "LINK")]
    pub left_ee: Option<String>,
    /// Link where the right manipulation chain ends.
    #[arg(long, value_name = "LINK")]
    pub right_ee: Option<String>,
    /// Link where both chains start (default: the URDF's root link).
    #[arg(long, value_name = "LINK")]
    pub base_link: Option<String>,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
}
