//! `acego-view export [PATH] --out DIR`: the selected episodes of every source as new LeRobot
//! datasets (`DIR/SOURCE/`), videos copied or hard-linked, never re-encoded; unified actions
//! with M and W as columns on request; provenance in `meta/acego.json`; a mixture TOML of the
//! exported sources. Written to a temporary sibling and swapped in; the sources are never
//! modified.

use std::path::PathBuf;
use std::process::ExitCode;

use acego_core::action::ACTION_DIM;
use acego_core::qc::Verdict;
use acego_loaders::lerobot::export::{self, ExportEpisode, ExtraFeature, Format, OutFile};
use acego_loaders::output::{TreeWriter, ensure_outside_sources};
use acego_loaders::scan::ScanOptions;
use acego_session::{ExportRequest, Session, UNIFIED_FEATURES};

use crate::cli::ExportArgs;
use crate::commands::qc::check;

fn parse_verdicts(list: &[String]) -> anyhow::Result<Vec<Verdict>> {
    list.iter()
        .map(|v| match v.as_str() {
            "keep" => Ok(Verdict::Keep),
            "fixup" => Ok(Verdict::Fixup),
            "reject" => Ok(Verdict::Reject),
            other => anyhow::bail!("--verdicts {other}: not a verdict (keep, fixup, reject)"),
        })
        .collect()
}

fn parse_format(f: &str) -> anyhow::Result<Format> {
    match f {
        "v3.0" | "3.0" | "v3" => Ok(Format::V30),
        "v2.1" | "2.1" => Ok(Format::V21),
        other => anyhow::bail!("--format {other}: v3.0 or v2.1"),
    }
}

pub fn run(args: &ExportArgs) -> anyhow::Result<ExitCode> {
    let verdicts = parse_verdicts(&args.verdicts)?;
    let format = parse_format(&args.format)?;
    let path = crate::open::resolve(args.path.as_deref())?;
    let mixture = crate::open::open(Some(&path), None)?;
    super::sources_named(&mixture, &args.source)?;
    ensure_outside_sources(&mixture, &args.out)?;
    let session = check(mixture, &ScanOptions::default(), &crate::cli::StatsArgs::default(), &path);
    let request =
        ExportRequest { verdicts, unified: args.unified, trim: args.trim, sources: args.source.clone() };
    let selection = session.export_selection(&request)?;
    let mut out = TreeWriter::new(&args.out)?;
    let mut written = Vec::new();
    for (s, selected) in &selection {
        let name = session.source_name(*s).to_owned();
        if selected.is_empty() {
            eprintln!("note: {name}: no episode has a selected verdict; not exported");
            continue;
        }
        let source = &session.mixture().sources[*s];
        let with_unified = selected.iter().any(|e| e.unified.is_some());
        let extra: Vec<ExtraFeature> = if with_unified {
            UNIFIED_FEATURES
                .iter()
                .map(|f| ExtraFeature {
                    name: (*f).to_owned(),
                    width: ACTION_DIM,
                    names: Session::unified_channel_names(),
                })
                .collect()
        } else {
            Vec::new()
        };
        let episodes: Vec<ExportEpisode> = selected
            .iter()
            .map(|e| ExportEpisode {
                position: e.position,
                rows: e.rows.clone(),
                extra: e.unified.clone().map(Vec::from).unwrap_or_default(),
            })
            .collect();
        let mut progress = crate::progress::Progress::new(name.clone());
        let exported = export::export(source, &episodes, &extra, format, &mut |d, t| progress.update(d, t))?;
        let files = source.dataset.as_ref().map_err(|e| anyhow::anyhow!("{e}"))?.source();
        for (rel, file) in &exported.files {
            let rel = format!("{name}/{rel}");
            match file {
                OutFile::Bytes(b) => out.add(&rel, b)?,
                OutFile::Copy(from) => out.add_copy(&rel, &PathBuf::from(files.describe(from)))?,
            }
        }
        let provenance = session.provenance(*s, &request, selected, &exported.mapping);
        out.add(&format!("{name}/meta/acego.json"), &serde_json::to_vec_pretty(&provenance)?)?;
        let (n, folder) = (exported.mapping.len(), args.out.join(&name));
        eprintln!("{name}: {n} {} → {}", if n == 1 { "episode" } else { "episodes" }, folder.display());
        written.push((*s, name));
    }
    if written.is_empty() {
        anyhow::bail!("no episode has one of the selected verdicts; nothing exported");
    }
    let toml = session.exported_mixture(&written).map_err(anyhow::Error::msg)?;
    out.add("mixture.toml", toml.as_bytes())?;
    out.finish()?;
    eprintln!("export: {}", args.out.join("mixture.toml").display());
    Ok(ExitCode::SUCCESS)
}
