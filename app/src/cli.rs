//! The command-line contract (SPEC §11).

use std::path::PathBuf;

use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand};

/// The exit statuses every command keeps (SPEC §11), so that scripts can tell a gate from a
/// mistake.
const EXIT_STATUS: &str = "Exit status: 0 done; 1 a quality gate failed (`--fail-on` rules fired, a doctor \
finding); 2 the command could not do its job (bad arguments, an unreadable PATH or config, an output \
refused or not written, nothing matched to export).";

#[derive(Debug, Parser)]
#[command(
    name = "acego-view",
    version,
    about = "Audit mixed-source robot and egocentric human datasets (ACE-Ego-0)"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Open this LeRobot folder or mixture TOML in the GUI (default: the built-in demo).
    pub path: Option<PathBuf>,
    /// No window: for `report`, which renders offscreen (accepted for the SPEC's form
    /// `acego-view --headless report ...`).
    #[arg(long, global = true)]
    pub headless: bool,
}

impl Cli {
    /// The arguments of this process, with every command's help ending in the exit statuses.
    pub fn parse_args() -> Self {
        fn with_status(c: clap::Command) -> clap::Command {
            c.after_help(EXIT_STATUS).mut_subcommands(with_status)
        }
        let matches = with_status(Self::command()).get_matches();
        Self::from_arg_matches(&matches).unwrap_or_else(|e| e.exit())
    }
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print a robot's joint-centric morphology graph (nodes, chains, 29 features per joint).
    Graph(GraphArgs),
    /// Write the built-in demo mixture (LeRobot v3.0 folders + mixture.toml), with known
    /// injected defects.
    Demo(DemoArgs),
    /// Run every QC rule over a mixture: per-source table, summary.json (--json), manifest.
    Qc(QcArgs),
    /// Render the QC report offscreen: index.html, PNGs, summary.json, manifest, SARIF.
    Report(ReportArgs),
    /// Export episodes with their QC and reliability annotations to a Rerun .rrd file.
    ExportRrd(ExportRrdArgs),
    /// Write the selected episodes as new LeRobot datasets (no video re-encode), optionally
    /// with the unified action, its mask and its weights as columns.
    Export(ExportArgs),
    /// Scan a mixture into its statistics table (Parquet), which `qc`, `report` and the GUI
    /// then open with it, rescanning only episodes whose files changed.
    Scan(ScanArgs),
    /// Find why trajectories do not land (calibration search) and check video windows.
    #[command(subcommand)]
    Doctor(DoctorCommand),
}

#[derive(Debug, Subcommand)]
pub enum DoctorCommand {
    /// Search the likely calibration mistakes of sources whose `projection` rule fails (or
    /// of the named ones) and rank them by what the episodes show. Exit 1 when a source
    /// needs a change.
    Projection(DoctorProjectionArgs),
    /// List every episode whose video window disagrees with its metadata (`sync.window`), and
    /// those that could not be read. Exit 1 when there is one of either.
    Windows(DoctorWindowsArgs),
}

#[derive(Debug, Args)]
pub struct DoctorProjectionArgs {
    /// LeRobot folder or mixture TOML (default: the built-in demo).
    pub path: Option<PathBuf>,
    /// Diagnose these sources (default: those the projection rule rejects episodes of).
    #[arg(long, value_name = "NAME")]
    pub source: Vec<String>,
    /// Diagnose every source.
    #[arg(long)]
    pub all: bool,
    /// Print the diagnoses as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write the mixture config with each diagnosed source's best change applied (atomically;
    /// never inside a dataset). Its source paths are as written: put it beside the mixture.
    #[arg(long, value_name = "FILE")]
    pub write_config: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct DoctorWindowsArgs {
    /// LeRobot folder or mixture TOML (default: the built-in demo).
    pub path: Option<PathBuf>,
    /// Print the findings as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// LeRobot folder or mixture TOML (default: the built-in demo).
    pub path: Option<PathBuf>,
    /// Output folder: one LeRobot dataset per source and a mixture.toml.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Verdicts in force (rules, or a reviewer's) to export.
    #[arg(long, value_name = "V,...", value_delimiter = ',', default_value = "keep,fixup")]
    pub verdicts: Vec<String>,
    /// Add action.unified, action.unified_mask (M) and action.unified_weight (W), float32[22].
    #[arg(long)]
    pub unified: bool,
    /// Export the reviewers' bookmarked ranges of an episode (each as an episode) instead of
    /// the whole episode, where it has any.
    #[arg(long)]
    pub trim: bool,
    /// The LeRobot version to write.
    #[arg(long, value_name = "v3.0|v2.1", default_value = "v3.0")]
    pub format: String,
    /// Only these sources.
    #[arg(long, value_name = "NAME")]
    pub source: Vec<String>,
}

#[derive(Debug, Args)]
pub struct ExportRrdArgs {
    /// LeRobot folder or mixture TOML (default: the built-in demo).
    pub path: Option<PathBuf>,
    /// The .rrd file to write.
    #[arg(long, value_name = "FILE.rrd")]
    pub out: PathBuf,
    /// Only these episodes, as `report --episodes` takes them: "3,7-9" of every source, or
    /// "ego_demo:3,7-9 robot_demo:2".
    #[arg(long, value_name = "SPEC")]
    pub episodes: Option<String>,
    /// Only this source.
    #[arg(long, value_name = "NAME")]
    pub source: Option<String>,
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// LeRobot folder or mixture TOML (default: the built-in demo).
    pub path: Option<PathBuf>,
    /// Output folder (replaced if it holds an earlier acego-view output).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Mixture TOML whose [qc], [reliability], [chunking] and [review] apply instead of PATH's.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Exit 1 when any of these rules fired (spaces or commas between them).
    #[arg(long, value_name = "RULE", num_args = 1.., value_delimiter = ',')]
    pub fail_on: Vec<String>,
    /// Scan at most this many episodes per source.
    #[arg(long, value_name = "N")]
    pub max_episodes: Option<usize>,
    /// Only these episodes in the per-episode pages, e.g. "ego_demo:3,7-9 robot_demo:2".
    #[arg(long, value_name = "SPEC")]
    pub episodes: Option<String>,
    /// Kept episodes shown per source, so reviewers see good data too.
    #[arg(long, value_name = "N", default_value_t = 2)]
    pub kept_samples: usize,
    /// Flagged episodes with pictures per source and rule (the first ones, in episode
    /// order); every flagged episode is still in the table, the manifest and summary.json.
    /// Reviewed episodes and those `--episodes` names always get pictures.
    #[arg(long, value_name = "N", default_value_t = 8)]
    pub pages_per_rule: usize,
    /// Also write the findings as SARIF 2.1.0 (code-scanning UIs).
    #[arg(long, value_name = "FILE")]
    pub sarif: Option<PathBuf>,
    /// Who draws the pictures: the GPU (wgpu), the CPU, or the GPU when an adapter exists.
    #[arg(long, value_enum, default_value_t)]
    pub renderer: crate::render::RendererChoice,
    #[command(flatten)]
    pub stats: StatsArgs,
}

/// The statistics table a command opens the mixture with.
#[derive(Debug, Clone, Default, Args)]
pub struct StatsArgs {
    /// The table's folder (default: NAME.acego-stats beside PATH, used when it is there).
    #[arg(long, value_name = "DIR")]
    pub stats: Option<PathBuf>,
    /// Scan every episode: no statistics table.
    #[arg(long, conflicts_with = "stats")]
    pub no_stats: bool,
    /// Scan threads, 1 to 256 (default: one per core).
    #[arg(long, value_name = "N", value_parser = scan_threads)]
    pub threads: Option<usize>,
}

#[derive(Debug, Args)]
pub struct ScanArgs {
    /// LeRobot folder or mixture TOML (default: the built-in demo).
    pub path: Option<PathBuf>,
    /// The table's folder (default: NAME.acego-stats beside PATH); never inside a dataset.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Rescan every episode, even those the table already holds.
    #[arg(long)]
    pub full: bool,
    /// Skip the video checks (`sync`, `sync.window`): no video is opened.
    #[arg(long)]
    pub no_video: bool,
    /// Scan threads, 1 to 256 (default: one per core).
    #[arg(long, value_name = "N", value_parser = scan_threads)]
    pub threads: Option<usize>,
}

#[derive(Debug, Args)]
pub struct QcArgs {
    /// LeRobot folder or mixture TOML (default: the built-in demo).
    pub path: Option<PathBuf>,
    /// Mixture TOML whose [qc], [reliability], [chunking] and [review] apply instead of PATH's.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Print summary.json (SPEC §11) instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write the manifest as OUT.jsonl and OUT.parquet.
    #[arg(long, value_name = "OUT")]
    pub manifest: Option<PathBuf>,
    /// Exit 1 when any of these rules fired (e.g. spike,complete.finite; spaces or commas).
    #[arg(long, value_name = "RULE", num_args = 1.., value_delimiter = ',')]
    pub fail_on: Vec<String>,
    /// Print how each rule agrees with the review labels and the thresholds that would agree
    /// best (and rules that reject too much of a source).
    #[arg(long)]
    pub calibrate: bool,
    /// Triage from metadata only: decide what the episode index and the recorded feature
    /// statistics prove (duration, caption, static, contiguity) without reading episode
    /// data; every other rule stays pending.
    #[arg(long, conflicts_with_all = ["manifest", "calibrate"])]
    pub triage: bool,
    #[command(flatten)]
    pub stats: StatsArgs,
}

#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Output folder (replaced if it holds an earlier acego-view output).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write the alignment demo instead: small sources with one calibration mistake each,
    /// for `acego-view doctor projection`.
    #[arg(long)]
    pub alignment: bool,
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

/// `--threads`: a pool of thousands only spends its time starting threads.
fn scan_threads(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n @ 1..=256) => Ok(n),
        _ => Err(format!("{text} is not a thread count from 1 to 256")),
    }
}
