//! Where a mixture's statistics table lives and how a command opens a mixture with it:
//! `NAME.acego-stats/` beside what was opened (never inside a dataset), read when there,
//! so an unchanged episode is not read again.

use std::path::{Path, PathBuf};

use acego_loaders::mixture::Mixture;
use acego_loaders::scan::{ScanOptions, Scanned, scan_incremental};
use acego_loaders::stats_file::{self, STATS_FILE, StoredStats};

use acego_session::Session;

use crate::cli::StatsArgs;

/// `x/mix.toml` → `x/mix.acego-stats`, `x/dataset/` → `x/dataset.acego-stats`.
pub fn default_dir(opened: &Path) -> PathBuf {
    let name = opened.file_name().map_or_else(|| "mixture".into(), |s| s.to_string_lossy().into_owned());
    opened.with_file_name(stats_file::table_dir_name(&name, opened.is_dir()))
}

/// The table folder `args` names for what was opened: `None` with `--no-stats`.
pub fn dir(args: &StatsArgs, opened: &Path) -> Option<PathBuf> {
    if args.no_stats {
        return None;
    }
    Some(args.stats.clone().unwrap_or_else(|| default_dir(opened)))
}

/// Read the table in `dir` for `mixture`: `None` when there is none; a table that cannot be
/// used is `None` with the reason in `warnings`, as is each source it cannot serve.
pub fn load(
    dir: &Path,
    mixture: &Mixture,
    options: &ScanOptions,
    warnings: &mut Vec<String>,
) -> Option<StoredStats> {
    let file = dir.join(STATS_FILE);
    if !file.exists() {
        return None;
    }
    let shown = file.display().to_string();
    // Read from the file as it decodes: the table's bytes are never all in memory at once.
    let stored = acego_loaders::bytes_source::open_regular_file(&file)
        .map_err(|e| format!("{shown}: {e}"))
        .and_then(|f| stats_file::decode(&shown, f, mixture).map_err(|e| e.to_string()));
    match stored {
        Ok(s) => {
            warnings.extend(s.stale_sources(mixture, options));
            Some(s)
        }
        Err(e) => {
            warnings.push(format!("{e}; every episode is scanned"));
            None
        }
    }
}

/// Scan `mixture` with `options` (`args.threads` is not read here), taking the rows of the
/// table `args` points at where their files did not change; problems with the table go to
/// `warnings`.
pub fn scan(
    mixture: &Mixture,
    options: &ScanOptions,
    args: &StatsArgs,
    opened: &Path,
    warnings: &mut Vec<String>,
    progress: &mut dyn FnMut(usize, usize),
) -> Scanned {
    let previous = dir(args, opened).and_then(|d| load(&d, mixture, options, warnings));
    scan_incremental(mixture, options, previous.as_ref(), progress)
}

/// A session on `mixture`, scanned with its table as [`scan`] does (its later rescans use
/// the same options), with the review files beside `opened` merged: what every command and
/// the GUI open. Returns the session, the episodes taken from the table, and the problems
/// with the table or the reviews.
pub fn open_session(
    mixture: Mixture,
    options: &ScanOptions,
    args: &StatsArgs,
    opened: &Path,
    progress: &mut dyn FnMut(usize, usize),
) -> (Session, usize, Vec<String>) {
    let mut problems = Vec::new();
    if let Some(named) = args.stats.as_ref().filter(|d| !d.join(STATS_FILE).exists()) {
        problems.push(format!(
            "--stats {}: no statistics table there; every episode is scanned (`acego-view scan --out {0}` writes one)",
            named.display()
        ));
    }
    let options = ScanOptions { threads: args.threads, ..*options };
    let scanned = scan(&mixture, &options, args, opened, &mut problems, progress);
    let mut session = Session::scanned(mixture, &options, scanned.table);
    problems.extend(crate::reviews::load(&mut session, opened));
    (session, scanned.reused, problems)
}
