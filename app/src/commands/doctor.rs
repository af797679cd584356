//! `acego-view doctor projection|windows [PATH]`: why a source's trail does not land, and
//! which video windows disagree with their metadata.

use std::process::ExitCode;

use acego_core::qc::Rule;
use acego_loaders::output::write_file_atomic;
use acego_loaders::scan::ScanOptions;
use acego_session::{Diagnosis, Session};

use crate::cli::{DoctorCommand, DoctorProjectionArgs, DoctorWindowsArgs};

pub fn run(cmd: &DoctorCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        DoctorCommand::Projection(args) => projection(args),
        DoctorCommand::Windows(args) => windows(args),
    }
}

fn open(path: Option<&std::path::Path>) -> anyhow::Result<Session> {
    let path = crate::open::resolve(path)?;
    let mixture = crate::open::open(Some(&path), None)?;
    Ok(super::qc::check(mixture, &ScanOptions::default(), &crate::cli::StatsArgs::default(), &path))
}

/// Why no diagnosis was made: no source needs one (`none_chosen`), or none chosen could be
/// diagnosed; sources without an action layout are named, as their trajectories are not
/// projected at all (the rule cannot reject them).
pub fn nothing_to_diagnose(session: &Session, none_chosen: bool) -> String {
    let mut text = if none_chosen {
        "no source to diagnose: the projection rule rejects no episode (`--all` or `--source` diagnose anyway)"
            .to_owned()
    } else {
        "no source could be diagnosed (see the warnings)".to_owned()
    };
    let unlaid: Vec<&str> = session
        .mixture()
        .sources
        .iter()
        .filter(|s| s.layout.is_none())
        .map(|s| s.config.name.as_str())
        .collect();
    if !unlaid.is_empty() {
        text += &format!("; without an action layout, nothing is projected for {}", unlaid.join(", "));
    }
    text
}

/// The sources to diagnose: named, all, or those the projection rule rejects episodes of.
pub fn chosen_sources(session: &Session, names: &[String], all: bool) -> anyhow::Result<Vec<usize>> {
    if !names.is_empty() {
        return super::sources_named(session.mixture(), names);
    }
    let n = session.mixture().sources.len();
    let failing = |s: usize| {
        session
            .episodes()
            .iter()
            .any(|e| e.source == s && session.evaluation().rows[e.row].fired(Rule::Projection))
    };
    Ok((0..n).filter(|&s| all || failing(s)).collect())
}

fn projection(args: &DoctorProjectionArgs) -> anyhow::Result<ExitCode> {
    let mut session = open(args.path.as_deref())?;
    let sources = chosen_sources(&session, &args.source, args.all)?;
    let mut diagnoses: Vec<Diagnosis> = Vec::new();
    for &s in &sources {
        match session.doctor_projection(s) {
            Ok(d) => diagnoses.push(d),
            Err(e) => eprintln!("warning: {}", super::one_line(e)),
        }
    }
    if args.json {
        let list: Vec<serde_json::Value> = diagnoses.iter().map(|d| d.to_json(&session)).collect();
        println!("{}", serde_json::json!({ "sources": list }));
    } else if diagnoses.is_empty() {
        println!("{}", nothing_to_diagnose(&session, sources.is_empty()));
    } else {
        for d in &diagnoses {
            print_diagnosis(&session, d);
        }
    }
    let needs_change = diagnoses.iter().any(|d| d.best().is_some_and(|c| !c.is_no_change()));
    if let Some(out) = &args.write_config {
        acego_loaders::output::ensure_outside_sources(session.mixture(), out)?;
        for d in &diagnoses {
            if let Some(best) = d.best().filter(|c| !c.is_no_change()) {
                session.apply_source_config(d.source, best.config.clone()).map_err(anyhow::Error::msg)?;
            }
        }
        let name = session.mixture().sources.first().map_or("dataset", |s| s.config.name.as_str()).to_owned();
        let text = session.save_text(Some(&name))?;
        write_file_atomic(out, text.as_bytes())?;
        eprintln!("config: {}", out.display());
    }
    Ok(if needs_change { ExitCode::from(1) } else { ExitCode::SUCCESS })
}

fn print_diagnosis(session: &Session, d: &Diagnosis) {
    let name = session.source_name(d.source);
    println!(
        "source {name}: projection rejects {:.0}% of episodes; {} readings scored on {} episodes, {} frames",
        100.0 * d.projection_failing,
        d.evaluated,
        d.episodes.len(),
        d.frames_decoded
    );
    println!(
        "  {:>5}  {:>5} {:>5} {:>5} {:>5} {:>6}  change",
        "rank", "image", "depth", "smooth", "moving", "motion"
    );
    let current = &session.mixture().sources[d.source].config;
    for c in &d.candidates {
        let e = &c.evidence;
        let motion = e.motion.map_or("—".to_owned(), |m| format!("{m:.3}"));
        println!(
            "  {:>5.3}  {:>5.3} {:>5.3} {:>5.3} {:>5.3} {motion:>6}  {}",
            c.rank,
            e.in_image,
            e.plausible_depth,
            e.smooth,
            e.moving,
            c.describe()
        );
    }
    if let Some(best) = d.best() {
        if best.is_no_change() {
            println!("  answer: no change");
        } else {
            println!("  answer: {}", best.edits(current).join(", "));
        }
    }
    for n in &d.notes {
        println!("  note: {n}");
    }
}

fn windows(args: &DoctorWindowsArgs) -> anyhow::Result<ExitCode> {
    let session = open(args.path.as_deref())?;
    let found = session.window_findings();
    // An episode whose video did not open has no window to compare: the doctor says so
    // instead of calling every window fine.
    let unreadable = session.table().unreadable.iter().filter(|u| **u).count();
    if args.json {
        let list: Vec<serde_json::Value> = found.iter().map(|f| f.to_json(&session)).collect();
        println!("{}", serde_json::json!({ "windows": list, "unreadable_episodes": unreadable }));
    } else {
        if found.is_empty() && unreadable == 0 {
            println!("every video window matches its metadata");
        }
        for f in &found {
            println!(
                "{} episode {}: off by {:.1} frames: {}",
                session.source_name(f.episode.source),
                f.episode_index,
                f.frames,
                f.what
            );
        }
        if unreadable > 0 {
            let noun = if unreadable == 1 { "episode" } else { "episodes" };
            println!("{unreadable} {noun} could not be read, so their windows are unchecked:");
            for line in super::qc::unreadable_lines(session.mixture(), session.table()) {
                println!("  {line}");
            }
        }
    }
    Ok(if found.is_empty() && unreadable == 0 { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
