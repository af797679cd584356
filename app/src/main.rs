//! `acego-view`: audit mixed-source robot and egocentric human datasets.
#![warn(clippy::unwrap_used)]

use acego_view::{cli, commands, gui};

use std::process::ExitCode;

fn main() -> ExitCode {
    default_sigpipe();
    let cli = cli::Cli::parse_args();
    if cli.command.is_some() {
        quiet_device_select();
    }
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            // One line, whatever the chain of causes: CI logs and shells read it.
            eprintln!("error: {}", commands::one_line(format_args!("{e:#}")));
            ExitCode::from(2)
        }
    }
}

/// Exit status: 0 success, 1 a quality gate failed, 2 bad input or usage (SPEC §11).
fn run(cli: cli::Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        None if cli.headless => anyhow::bail!(
            "--headless renders offscreen for a command: `acego-view --headless report [PATH] --out DIR`"
        ),
        None => gui::run(cli.path),
        Some(cli::Command::Graph(args)) => commands::graph::run(&args),
        Some(cli::Command::Demo(args)) => commands::demo::run(&args),
        Some(cli::Command::Qc(args)) => commands::qc::run(&args),
        Some(cli::Command::Report(args)) => commands::report::run(&args),
        Some(cli::Command::ExportRrd(args)) => commands::export_rrd::run(&args),
        Some(cli::Command::Export(args)) => commands::export::run(&args),
        Some(cli::Command::Scan(args)) => commands::scan::run(&args),
        Some(cli::Command::Doctor(cmd)) => commands::doctor::run(&cmd),
    }
}

/// Rust ignores SIGPIPE, so printing into a closed pipe (`acego-view doctor projection | head`)
/// panics in `println!`; with the signal's default action the process ends quietly, as every
/// Unix tool does.
fn default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in `main`, before any other thread exists; SIG_DFL is a
    // valid disposition for SIGPIPE.
    #[allow(unsafe_code)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Mesa's device-select Vulkan layer (implicit, so on wherever Mesa is) asks a Wayland or X
/// display which GPU to prefer, and prints "XDG_RUNTIME_DIR is invalid" where there is none:
/// on every headless run in CI. The commands pick their adapter through wgpu alone, so they
/// turn the layer off (`NODEVICE_SELECT`, its documented switch) unless the user set it.
fn quiet_device_select() {
    if std::env::var_os("NODEVICE_SELECT").is_none() {
        // SAFETY: called first thing in `main`, before any other thread exists.
        #[allow(unsafe_code)]
        unsafe {
            std::env::set_var("NODEVICE_SELECT", "1");
        }
    }
}
