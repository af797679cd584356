//! `acego-view`: audit mixed-source robot and egocentric human datasets.
#![warn(clippy::unwrap_used)]

use acego_view::{cli, commands, gui};

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            // One line, whatever the chain of causes: CI logs and shells read it.
            eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
            ExitCode::from(2)
        }
    }
}

/// Exit status: 0 success, 1 a quality gate failed, 2 bad input or usage (SPEC §11).
fn run(cli: cli::Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        None => gui::run(cli.path),
        Some(cli::Command::Graph(args)) => commands::graph::run(&args),
        Some(cli::Command::Demo(args)) => commands::demo::run(&args),
        Some(cli::Command::Qc(args)) => commands::qc::run(&args),
        Some(cli::Command::Report(args)) => commands::report::run(&args),
        Some(cli::Command::ExportRrd(args)) => commands::export_rrd::run(&args),
        Some(cli::Command::Export(args)) => commands::export::run(&args),
    }
}
