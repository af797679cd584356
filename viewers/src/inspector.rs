//! The inspector's model, shared by the GUI and the headless report: the mixture, its QC
//! scan, the thresholds being edited, the live verdicts and the summaries. No drawing here.

use acego_core::qc::{Evaluation, LiveEvaluation, QcThresholds, Rule, Verdict};
use acego_loaders::bytes_source::join;
use acego_loaders::manifest::{self, ManifestRow};
use acego_loaders::mixture::Mixture;
use acego_loaders::robot::{LoadedRobot, load_robot};
use acego_loaders::scan::MixtureScan;
use acego_loaders::summary::{self, MixtureSummary};

/// One row of the episode list: where it comes from and its statistics row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EpisodeRef {
    pub source: usize,
    /// Position in the source dataset's episode index.
    pub position: usize,
    /// Row of the statistics table.
    pub row: usize,
}

/// The mixture with its statistics and the verdicts under the thresholds being edited.
#[derive(Debug)]
pub struct Inspector {
    pub mixture: Mixture,
    pub scan: MixtureScan,
    /// Thresholds in force per source (`[qc]` + overrides), as edited.
    pub thresholds: Vec<QcThresholds>,
    /// The thresholds as loaded, for the diff.
    pub thresholds_on_disk: Vec<QcThresholds>,
    pub evaluation: Evaluation,
    pub summary: MixtureSummary,
    live: LiveEvaluation,
    pub episodes: Vec<EpisodeRef>,
    /// Per source: its robot (URDF, graph, meshes) from the registry, or why it did not load;
    /// `None` for sources without a robot.
    pub robots: Vec<Option<Result<LoadedRobot, String>>>,
    /// Bumped whenever the verdicts change, so views redo their filtering only then.
    pub generation: u64,
}

/// Load the robot a source names, through the mixture's registry.
fn load_source_robot(mixture: &Mixture, source: usize) -> Option<Result<LoadedRobot, String>> {
    let id = mixture.sources[source].config.robot.as_deref()?;
    let (_, entry) = mixture.registry.lookup(id)?;
    let base = mixture.config_path.as_deref().map_or("", acego_loaders::bytes_source::parent);
    let path = match join(base, &entry.urdf) {
        Ok(p) => p,
        Err(e) => return Some(Err(e.to_string())),
    };
    let mut entry = entry.clone();
    entry.package_roots = entry.package_roots.iter().filter_map(|r| join(base, r).ok()).collect();
    Some(load_robot(mixture.files.as_ref(), &path, &entry).map_err(|e| e.to_string()))
}

impl Inspector {
    pub fn new(mixture: Mixture, scan: MixtureScan) -> Self {
        let thresholds = manifest::thresholds(&mixture);
        let (live, evaluation) = LiveEvaluation::new(&scan.table, &thresholds);
        let summary = summary::summarize(&mixture, &scan, &evaluation);
        let mut positions = vec![0usize; mixture.sources.len()];
        let episodes = (0..scan.table.len())
            .map(|row| {
                let source = usize::from(scan.table.source[row]);
                let position = positions[source];
                positions[source] += 1;
                EpisodeRef { source, position, row }
            })
            .collect();
        let robots = (0..mixture.sources.len()).map(|s| load_source_robot(&mixture, s)).collect();
        Self {
            thresholds_on_disk: thresholds.clone(),
            thresholds,
            evaluation,
            summary,
            live,
            episodes,
            robots,
            generation: 0,
            mixture,
            scan,
        }
    }

    /// Re-derive every verdict after a threshold edit (no frames are read).
    pub fn set_thresholds(&mut self, thresholds: Vec<QcThresholds>) {
        self.evaluation = self.live.update(&self.scan.table, &thresholds);
        self.thresholds = thresholds;
        self.generation += 1;
    }

    /// Recompute the reliability / chunking / coverage summaries under the current verdicts
    /// (heavier than a re-verdict; the GUI does it when an edit settles).
    pub fn refresh_summary(&mut self) {
        self.summary = summary::summarize(&self.mixture, &self.scan, &self.evaluation);
    }

    pub fn verdict(&self, e: &EpisodeRef) -> Verdict {
        self.evaluation.rows[e.row].verdict
    }

    pub fn fired(&self, e: &EpisodeRef) -> Vec<Rule> {
        self.evaluation.rows[e.row].fired_rules().collect()
    }

    pub fn source_name(&self, source: usize) -> &str {
        &self.mixture.sources[source].config.name
    }

    /// Manifest rows (reasons with values and thresholds) under the current thresholds.
    pub fn manifest_rows(&self) -> Vec<ManifestRow> {
        manifest::rows(&self.mixture, &self.scan.table, &self.evaluation, &self.thresholds)
    }

    /// `(key, on disk, now)` of every threshold that differs from the loaded config.
    pub fn threshold_diff(&self) -> Vec<(String, String, String)> {
        let mut out = Vec::new();
        for (s, (now, disk)) in self.thresholds.iter().zip(&self.thresholds_on_disk).enumerate() {
            for ((key, a), (_, b)) in disk.entries().into_iter().zip(now.entries()) {
                if a != b {
                    out.push((format!("{}.{key}", self.source_name(s)), a, b));
                }
            }
        }
        out
    }

    /// The config with the edited thresholds written back as `[qc]` (the first source's) and
    /// `[qc.source.NAME]` overrides for sources that differ from it.
    pub fn config_with_edits(&self) -> acego_loaders::config::MixtureConfig {
        let mut config = self.mixture.config.clone();
        let Some(global) = self.thresholds.first() else { return config };
        config.qc.global = global.clone();
        config.qc.source.clear();
        for (s, t) in self.thresholds.iter().enumerate().skip(1) {
            if t != global {
                let o = overrides_between(global, t);
                config.qc.source.insert(self.source_name(s).to_owned(), o);
            }
        }
        config
    }
}

/// The overrides that turn `base` into `target`, via the TOML tables (one field list).
fn overrides_between(base: &QcThresholds, target: &QcThresholds) -> acego_core::qc::QcOverrides {
    let (Ok(b), Ok(t)) = (toml::Table::try_from(base), toml::Table::try_from(target)) else {
        return Default::default();
    };
    let diff: toml::Table = t.into_iter().filter(|(k, v)| b.get(k) != Some(v)).collect();
    diff.try_into().unwrap_or_default()
}
