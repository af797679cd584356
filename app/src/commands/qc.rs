//! `acego-view qc [PATH]`: scan a mixture, print the per-source table (or summary.json),
//! write the manifest, and exit 1 when a `--fail-on` rule fired.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use acego_core::qc::{Rule, StatsTable, Verdict};
use acego_loaders::LoadError;
use acego_loaders::manifest;
use acego_loaders::mixture::Mixture;
use acego_loaders::output::{ensure_outside_sources, write_file_atomic_with};
use acego_loaders::scan::ScanOptions;
use acego_session::{Session, TOOL_VERSION, TriageReport, thresholds_in_force};

use crate::cli::{QcArgs, StatsArgs};

/// Rule ids of `--fail-on`, checked before any work.
pub fn parse_fail_on(ids: &[String]) -> anyhow::Result<Vec<Rule>> {
    ids.iter()
        .map(|id| {
            Rule::from_id(id).ok_or_else(|| {
                let known: Vec<&str> = Rule::ALL.iter().map(|r| r.id()).collect();
                // `--fail-on` takes every word after it: a PATH there reads as a rule.
                let path = if Path::new(id).exists() { "; give PATH before --fail-on" } else { "" };
                anyhow::anyhow!("--fail-on {id}: unknown rule (rules: {}){path}", known.join(", "))
            })
        })
        .collect()
}

/// Scan into a session (with the statistics table `stats` names, a progress bar on a
/// terminal), and merge the review files of `opened` (what the user pointed at).
pub fn check(mixture: Mixture, options: &ScanOptions, stats: &StatsArgs, opened: &Path) -> Session {
    let mut progress = crate::progress::Progress::new("scanning");
    let (session, reused, problems) =
        crate::stats::open_session(mixture, options, stats, opened, &mut |d, t| progress.update(d, t));
    if reused > 0 {
        let rows = session.table().len();
        eprintln!("statistics table: {reused} of {rows} episodes unchanged, {} scanned", rows - reused);
    }
    for problem in problems {
        eprintln!("warning: {}", super::one_line(problem));
    }
    session
}

/// 1 when any `fail_on` rule fired on an episode no reviewer has decided to keep, else 0;
/// each failing rule is named on stderr with the episodes that fail it, so a red CI log says
/// why.
pub fn gate(session: &Session, fail_on: &[Rule]) -> ExitCode {
    let overruled = |e: &acego_session::EpisodeRef| {
        session
            .review_of(e.row)
            .and_then(acego_session::EpisodeReview::verdict)
            .is_some_and(|v| v != Verdict::Reject)
    };
    let mut hit = false;
    for &rule in fail_on {
        let mut failing = session
            .episodes()
            .iter()
            .filter(|e| session.evaluation().rows[e.row].fired(rule) && !overruled(e));
        let shown: Vec<String> = failing
            .by_ref()
            .take(NAMED_EPISODES)
            .map(|e| format!("{} {}", session.source_name(e.source), session.table().episode_index[e.row]))
            .collect();
        if shown.is_empty() {
            continue;
        }
        hit = true;
        let mut named = shown.join(", ");
        let rest = failing.count();
        if rest > 0 {
            named += &format!(", … ({} in all)", shown.len() + rest);
        }
        eprintln!("gate: `{}` fired on {named}", rule.id());
    }
    if hit { ExitCode::from(1) } else { ExitCode::SUCCESS }
}

/// Write `<stem>.jsonl` and `<stem>.parquet` for `--manifest OUT` (any extension of OUT is
/// replaced).
pub fn write_manifest(session: &Session, out: &Path) -> anyhow::Result<(PathBuf, PathBuf)> {
    ensure_outside_sources(session.mixture(), out)?;
    Ok(write_manifest_files(session, out)?)
}

/// The two manifest files of `--manifest OUT` and the GUI's Export, wherever `out` points.
pub fn write_manifest_files(session: &Session, out: &Path) -> Result<(PathBuf, PathBuf), LoadError> {
    let (jsonl, parquet) = (out.with_extension("jsonl"), out.with_extension("parquet"));
    // Both stream from the session, a row at a time: a million episodes' manifest is never
    // built in memory.
    let config = session.config_json();
    write_file_atomic_with(&jsonl, |out| {
        manifest::write_jsonl(out, &config, session.manifest_rows(), TOOL_VERSION)
    })?;
    write_file_atomic_with(&parquet, |out| {
        manifest::write_parquet(out, &config, session.manifest_rows(), TOOL_VERSION)
    })?;
    Ok((jsonl, parquet))
}

/// The width of the tables' source column: its longest name, so a long one does not push
/// its row's numbers out from under their headings.
fn name_width(mixture: &Mixture) -> usize {
    mixture.sources.iter().map(|s| s.config.name.chars().count()).max().unwrap_or(0).max(16)
}

fn print_table(session: &Session) {
    let evaluation = session.evaluation();
    let fired: Vec<Rule> = Rule::ALL.into_iter().filter(|r| evaluation.fired(*r) > 0).collect();
    let name_w = name_width(session.mixture());
    print!(
        "{:<name_w$} {:<12} {:>8} {:>8} {:>6} {:>8} {:>6}",
        "source", "kind", "episodes", "hours", "kept", "rejected", "fixup"
    );
    for r in &fired {
        print!(" {:>w$}", r.id(), w = r.id().len().max(4));
    }
    println!();
    for (s, counts) in session.mixture().sources.iter().zip(session.counts()) {
        print!(
            "{:<name_w$} {:<12} {:>8} {:>8.3} {:>6} {:>8} {:>6}",
            s.config.name,
            s.kind().as_str(),
            counts.episodes,
            counts.hours,
            counts.kept,
            counts.rejected,
            counts.fixup
        );
        for r in &fired {
            print!(" {:>w$}", counts.per_rule[*r as usize], w = r.id().len().max(4));
        }
        println!();
    }
    let summary = session.summary();
    println!();
    for (s, source) in summary.sources.iter().zip(&session.mixture().sources) {
        let mut line = format!("{:<name_w$} f = {} Hz, H_d = {} steps", s.name, s.fps_hz, s.horizon_steps);
        if let Some(r) = &s.reliability {
            line += &format!(
                ", w_data = {:.2}/{:.2}, effective position weight = {:.3}, signal share = {:.1}%",
                r.w_data[0],
                r.w_data[1],
                r.effective[0],
                100.0 * r.signal_share
            );
        }
        if source.layout.is_some() {
            let areas = s.coverage.each_ref().map(|c| c.area_m2);
            line += &format!(", coverage L/R = {:.4}/{:.4} m²", areas[0], areas[1]);
        } else {
            line += ", coverage n/a (no action layout)";
        }
        println!("{line}");
    }
    println!(
        "padding overhead: naive {:.1}%, key-grouped {:.1}%",
        100.0 * summary.padding_naive,
        100.0 * summary.padding_grouped
    );
    for (i, s) in session.mixture().sources.iter().enumerate() {
        for n in &s.notices {
            println!("note: {n}");
        }
        if let Some(Err(e)) = session.robot(i) {
            println!("note: the robot of `{}` did not load: {}", s.config.name, super::one_line(e));
        }
    }
    for line in unreadable_lines(session.mixture(), session.table()) {
        println!("{line}");
    }
}

/// Episodes a group of unreadable ones names before it counts the rest.
const NAMED_EPISODES: usize = 8;
/// Distinct errors printed per source; `--json` carries every episode's.
const NAMED_ERRORS: usize = 5;

/// Why episodes are unreadable (`qc`'s table and `scan` print these): per source, one line
/// per distinct error (a bad file fails all its episodes alike) with the episodes it failed,
/// so a count of unreadable episodes has its cause beside it.
pub fn unreadable_lines(mixture: &Mixture, table: &StatsTable) -> Vec<String> {
    // Per source, the errors in the order their first row comes, each with its episodes:
    // one pass over the table's errors (a few rows), not over its rows.
    let mut groups: Vec<Vec<(&str, Vec<u32>)>> = vec![Vec::new(); mixture.sources.len()];
    let mut group_of: std::collections::HashMap<(usize, &str), usize> = Default::default();
    for (&row, error) in &table.errors {
        let Some(&source) = table.source.get(row as usize) else { continue };
        let Some(groups) = groups.get_mut(usize::from(source)) else { continue };
        let g = *group_of.entry((usize::from(source), error.as_str())).or_insert_with(|| {
            groups.push((error.as_str(), Vec::new()));
            groups.len() - 1
        });
        groups[g].1.push(table.episode_index[row as usize]);
    }
    let mut lines = Vec::new();
    for (source, groups) in mixture.sources.iter().zip(&groups) {
        for (error, episodes) in groups.iter().take(NAMED_ERRORS) {
            let mut named: Vec<String> = episodes.iter().take(NAMED_EPISODES).map(u32::to_string).collect();
            if episodes.len() > NAMED_EPISODES {
                named.push(format!("… ({} in all)", episodes.len()));
            }
            let noun = if episodes.len() == 1 { "episode" } else { "episodes" };
            lines.push(super::one_line(format_args!(
                "unreadable: `{}` {noun} {}: {error}",
                source.config.name,
                named.join(", ")
            )));
        }
        if groups.len() > NAMED_ERRORS {
            let rest: usize = groups[NAMED_ERRORS..].iter().map(|(_, e)| e.len()).sum();
            let (n, name) = (groups.len() - NAMED_ERRORS, &source.config.name);
            let (errors, episodes) =
                (if n == 1 { "error" } else { "errors" }, if rest == 1 { "episode" } else { "episodes" });
            lines.push(format!(
                "unreadable: `{name}`: {n} other {errors} in {rest} {episodes} (every one in --json)"
            ));
        }
    }
    lines
}

/// The calibration against the reviewers' labels, into `out` (stderr beside `--json`, so
/// stdout stays one JSON document).
fn print_calibration(session: &Session, out: &mut dyn Write) -> std::io::Result<()> {
    let percent = |v: Option<f64>| v.map_or("—".to_owned(), |x| format!("{:.0}%", 100.0 * x));
    writeln!(out)?;
    let labelled: usize = (0..session.mixture().sources.len()).map(|s| session.labelled_rows(s).len()).sum();
    writeln!(out, "calibration against {labelled} labelled episodes")?;
    let name_w = name_width(session.mixture());
    for r in session.calibration() {
        let c = r.confusion;
        writeln!(
            out,
            "{:<name_w$} {:<20} TP {:>3} FP {:>3} FN {:>3} TN {:>3}  precision {:>4}  recall {:>4}",
            session.source_name(r.source),
            r.rule.id(),
            c.true_positive,
            c.false_positive,
            c.false_negative,
            c.true_negative,
            percent(c.precision()),
            percent(c.recall())
        )?;
        for s in &r.suggestions {
            writeln!(
                out,
                "    suggest [qc.source.{}] {} = {} (now {}; flips {} episode(s), {} disagreement(s) left)",
                session.source_name(r.source),
                s.key,
                s.suggested,
                s.current,
                s.flips.len(),
                s.confusion.disagreements()
            )?;
        }
    }
    for o in session.over_flagging() {
        writeln!(
            out,
            "warning: `{}` rejects {:.0}% of {} (more than {:.0}%)",
            o.rule.id(),
            100.0 * o.share,
            session.source_name(o.source),
            100.0 * session.mixture().config.review.over_flag_share
        )?;
    }
    Ok(())
}

/// `--triage`: the metadata's verdicts, per source and (with `--json`) per episode; exit 1
/// when a `--fail-on` rule was decided to fire.
fn triage(mixture: &Mixture, json: bool, fail_on: &[Rule]) -> ExitCode {
    let report = TriageReport::of(mixture, &thresholds_in_force(mixture));
    for problem in &report.problems {
        eprintln!("warning: {}", super::one_line(problem));
    }
    if json {
        println!("{}", report.json());
    } else {
        let fired: Vec<(Rule, Vec<usize>)> = Rule::ALL
            .into_iter()
            .map(|r| (r, report.fired(r)))
            .filter(|(_, n)| n.iter().sum::<usize>() > 0)
            .collect();
        let name_w = name_width(mixture);
        print!("{:<name_w$} {:<12} {:>8} {:>8} {:>8}", "source", "kind", "episodes", "rejected", "pending");
        for (r, _) in &fired {
            print!(" {:>w$}", r.id(), w = r.id().len().max(4));
        }
        println!();
        for (s, (episodes, rejected)) in report.counts().into_iter().enumerate() {
            let source = &mixture.sources[s];
            print!(
                "{:<name_w$} {:<12} {:>8} {:>8} {:>8}",
                source.config.name,
                source.kind().as_str(),
                episodes,
                rejected,
                episodes - rejected
            );
            for (r, n) in &fired {
                print!(" {:>w$}", n[s], w = r.id().len().max(4));
            }
            println!();
        }
        println!("\ntriaged from metadata: no episode data read; pending episodes wait for a scan");
    }
    let hit = report.rows.iter().any(|r| r.reasons.iter().any(|x| fail_on.contains(&x.rule)));
    if hit { ExitCode::from(1) } else { ExitCode::SUCCESS }
}

pub fn run(args: &QcArgs) -> anyhow::Result<ExitCode> {
    let fail_on = parse_fail_on(&args.fail_on)?;
    let path = crate::open::resolve(args.path.as_deref())?;
    let mixture = crate::open::open(Some(&path), args.config.as_deref())?;
    if args.triage {
        return Ok(triage(&mixture, args.json, &fail_on));
    }
    let session = check(mixture, &ScanOptions::default(), &args.stats, &path);
    if let Some(out) = &args.manifest {
        let (jsonl, parquet) = write_manifest(&session, out)?;
        eprintln!("manifest: {} and {}", jsonl.display(), parquet.display());
    }
    if args.json {
        let mut out = std::io::BufWriter::new(std::io::stdout().lock());
        serde_json::to_writer(&mut out, &session.summary_document())?;
        writeln!(out)?;
        out.flush()?;
    } else {
        print_table(&session);
    }
    if args.calibrate {
        let (mut stdout, mut stderr) = (std::io::stdout(), std::io::stderr());
        let out: &mut dyn Write = if args.json { &mut stderr } else { &mut stdout };
        print_calibration(&session, out)?;
    }
    Ok(gate(&session, &fail_on))
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use acego_core::qc::EpisodeStats;
    use acego_loaders::MemorySource;

    use super::*;

    /// The lines for rows `(source, error)` (read when `None`) of sources `cam` and `arm`;
    /// row k is episode 100 + k.
    fn lines(rows: &[(u16, Option<String>)]) -> Vec<String> {
        let mut files = MemorySource::new();
        let config = "[[source]]\nname = \"cam\"\nkind = \"robot\"\npath = \"cam\"\n\
                      [[source]]\nname = \"arm\"\nkind = \"robot\"\npath = \"arm\"\n";
        files.insert("mixture.toml", config.as_bytes().to_vec());
        let mixture = Mixture::open_config(Arc::new(files), "mixture.toml").expect("config");
        let mut table = StatsTable { source_fps_hz: vec![30.0; 2], ..Default::default() };
        for (k, (source, error)) in rows.iter().enumerate() {
            table.push(*source, 100 + k as u32, &EpisodeStats::unreadable(30.0, 60, false));
            if let Some(e) = error {
                table.set_unreadable(k, e.clone());
            }
        }
        unreadable_lines(&mixture, &table)
    }

    #[test]
    fn unreadable_lines_group_by_error_and_count_what_they_leave_out() {
        // One file failing 10 episodes, a read one between, then 6 errors of one episode each.
        let mut rows: Vec<(u16, Option<String>)> = vec![(0, Some("a.parquet: corrupt".into())); 10];
        rows.insert(3, (0, None));
        rows.extend((0..6).map(|k| (0, Some(format!("e{k}.parquet: missing")))));
        assert_eq!(
            lines(&rows),
            [
                "unreadable: `cam` episodes 100, 101, 102, 104, 105, 106, 107, 108, … (10 in all): a.parquet: corrupt",
                "unreadable: `cam` episode 111: e0.parquet: missing",
                "unreadable: `cam` episode 112: e1.parquet: missing",
                "unreadable: `cam` episode 113: e2.parquet: missing",
                "unreadable: `cam` episode 114: e3.parquet: missing",
                "unreadable: `cam`: 2 other errors in 2 episodes (every one in --json)",
            ]
        );
        // The same words in two sources are two errors, each under its source, in source order.
        let bad = || Some("x.parquet: bad".to_owned());
        assert_eq!(
            lines(&[(1, bad()), (0, bad()), (0, None), (1, bad())]),
            [
                "unreadable: `cam` episode 101: x.parquet: bad",
                "unreadable: `arm` episodes 100, 103: x.parquet: bad"
            ]
        );
        assert!(lines(&[(0, None), (1, None)]).is_empty());
    }
}
