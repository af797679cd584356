//! `acego-view scan [PATH] --out STATS`: scan a mixture (on every core, taking unchanged
//! episodes from the table already there) and write its statistics table.

use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;

use acego_loaders::output::{ensure_outside_sources, write_file_atomic};
use acego_loaders::scan::ScanOptions;
use acego_loaders::stats_file::{self, STATS_FILE};

use crate::cli::ScanArgs;

pub fn run(args: &ScanArgs) -> anyhow::Result<ExitCode> {
    let path = crate::open::resolve(args.path.as_deref())?;
    let mixture = crate::open::open(Some(&path), None)?;
    let out = args.out.clone().unwrap_or_else(|| crate::stats::default_dir(&path));
    let file = out.join(STATS_FILE);
    ensure_outside_sources(&mixture, &file)?;
    let options = ScanOptions { video_sync: !args.no_video, threads: args.threads, ..ScanOptions::default() };
    // The table being replaced is the one read back: an unchanged episode is not read again.
    let stats =
        crate::cli::StatsArgs { stats: Some(out.clone()), no_stats: args.full, threads: args.threads };
    let mut warnings = Vec::new();
    let mut progress = crate::progress::Progress::new("scanning");
    let started = Instant::now();
    let scanned = crate::stats::scan(&mixture, &options, &stats, &path, &mut warnings, &mut |d, t| {
        progress.update(d, t);
    });
    let elapsed = started.elapsed().as_secs_f64();
    for w in &warnings {
        eprintln!("warning: {}", super::one_line(w));
    }
    let bytes = stats_file::encode(&mixture, &options, &scanned).map_err(anyhow::Error::msg)?;
    std::fs::create_dir_all(&out).with_context(|| format!("{}: cannot create the folder", out.display()))?;
    write_file_atomic(&file, &bytes)?;
    let rows = scanned.table.len();
    let frames: u64 = scanned.table.length.iter().map(|&l| u64::from(l)).sum();
    println!(
        "{rows} episodes ({frames} frames): {} taken from the table, {} scanned, in {elapsed:.2} s",
        scanned.reused,
        rows - scanned.reused
    );
    for line in crate::commands::qc::unreadable_lines(&mixture, &scanned.table) {
        println!("{line}");
    }
    println!(
        "wrote {}: {} bytes ({} per episode)",
        file.display(),
        bytes.len(),
        bytes.len().checked_div(rows).unwrap_or(0)
    );
    Ok(ExitCode::SUCCESS)
}
