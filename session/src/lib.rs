//! One mixture's live state, shared by the GUI, the web build and every command: the
//! statistics table, the thresholds as the user wrote them (global and per-source
//! overrides), the verdicts and summaries under them, the robots, and the episodes the
//! views show under the same thresholds.
//!
//! The fields are private and every change goes through a method that re-derives all that
//! depends on it at once, so no caller can update one copy and leave another stale: after
//! any sequence of edits, everything equals what a fresh session of the edited config gives.
#![warn(clippy::unwrap_used)]

mod calibration;
mod compare;
mod doctor;
mod document;
mod episode;
mod export;
mod outputs;
mod review;
mod thresholds;
mod triage;

use acego_core::qc::{
    EpisodeActionsRef, Evaluation, LiveEvaluation, QcThresholds, Rule, SourceCounts, StatsTable,
    ThresholdValue, Verdict, counts_of, derive_episode,
};
use acego_core::summary::{MixtureSummary, SourceInfo, SummaryState};
use acego_loaders::LoadError;
use acego_loaders::bytes_source::join;
use acego_loaders::config::SourceKind;
use acego_loaders::mixture::{LoadedEpisode, Mixture};
use acego_loaders::review::{Bookmark, Label, ReviewLine};
use acego_loaders::robot::{LoadedRobot, load_robot};
use acego_loaders::scan::{ScanOptions, scan};

pub use calibration::{OverFlagging, RuleCalibration};
pub use compare::{Alignment, MAX_COMPARED, Pace, RuleCell, RuleRow, VerdictDiff};
pub use doctor::{Candidate, Diagnosis, DoctorJob, Fix, FrameSource, WindowFinding};
pub use document::{KeyEdit, SaveError, source_edits};
pub use episode::{Episode, EpisodeRef};
pub use export::{ExportRequest, Selected, UNIFIED_FEATURES};
pub use outputs::SummaryDocument;
pub use review::{EpisodeReview, Reviews, fingerprint_hex};
pub use thresholds::{DiffRow, Scope, ThresholdState};
pub use triage::{TriageReport, TriageRow};

/// The tool and version written into every output.
pub const TOOL_VERSION: &str = concat!("acego-view ", env!("CARGO_PKG_VERSION"));

/// A reviewer's review of one episode, as an edit.
#[derive(Debug, Clone, PartialEq)]
pub struct ReviewEdit {
    pub label: Label,
    pub tags: Vec<String>,
    pub note: String,
    pub ranges: Vec<Bookmark>,
}

impl Default for ReviewEdit {
    fn default() -> Self {
        Self { label: Label::Clear, tags: Vec::new(), note: String::new(), ranges: Vec::new() }
    }
}

/// Undo steps kept.
const HISTORY: usize = 256;

/// One mixture's live state.
#[derive(Debug)]
pub struct Session {
    mixture: Mixture,
    table: StatsTable,
    infos: Vec<SourceInfo>,
    state: ThresholdState,
    /// The thresholds as the config file has them (the diff and Save start from these).
    saved: ThresholdState,
    undo: Vec<ThresholdState>,
    redo: Vec<ThresholdState>,
    in_force: Vec<QcThresholds>,
    live: LiveEvaluation,
    evaluation: Evaluation,
    reviews: Reviews,
    /// Per row: the reviewers' verdict where they decided, else the rules'.
    verdicts: Vec<Verdict>,
    /// Per source: counts of `verdicts`.
    counts: Vec<SourceCounts>,
    summaries: SummaryState,
    summary: MixtureSummary,
    robots: Vec<Option<Result<LoadedRobot, String>>>,
    episodes: Vec<EpisodeRef>,
    generation: u64,
    /// This process's name for `table`, new with every table the session takes.
    table_id: u64,
    /// How the table was scanned (a config change rescans the same way).
    options: ScanOptions,
    /// Source-config changes since the last save, in words (`source.key = value`).
    config_edits: Vec<String>,
}

/// A name for a table no session in this process has had.
fn next_table_id() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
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

/// The thresholds a mixture's config puts in force, per source: what a session starts from
/// and what triage judges by.
pub fn thresholds_in_force(mixture: &Mixture) -> Vec<QcThresholds> {
    let state = written_state(mixture);
    (0..mixture.sources.len()).map(|s| state.in_force(s)).collect()
}

/// The thresholds a mixture's config writes, per source index.
fn written_state(mixture: &Mixture) -> ThresholdState {
    let qc = &mixture.config.qc;
    ThresholdState {
        global: qc.global.clone(),
        overrides: mixture
            .sources
            .iter()
            .map(|s| qc.source.get(&s.config.name).cloned().unwrap_or_default())
            .collect(),
    }
}

impl Session {
    /// Scan a mixture and open a session on it; `progress(done, total)` after each episode.
    pub fn open(mixture: Mixture, options: &ScanOptions, progress: &mut dyn FnMut(usize, usize)) -> Self {
        let table = scan(&mixture, options, progress);
        Self::scanned(mixture, options, table)
    }

    /// A session over the table a scan of `mixture` with `options` gave (its rescans use the
    /// same options).
    pub fn scanned(mixture: Mixture, options: &ScanOptions, table: StatsTable) -> Self {
        Self { options: *options, ..Self::new(mixture, table) }
    }

    /// A session over a mixture and its statistics table.
    pub fn new(mixture: Mixture, table: StatsTable) -> Self {
        let state = written_state(&mixture);
        let in_force = thresholds_in_force(&mixture);
        let infos: Vec<SourceInfo> = mixture
            .sources
            .iter()
            .map(|s| SourceInfo {
                name: s.config.name.clone(),
                is_robot: s.kind() == SourceKind::Robot,
                has_layout: s.layout.is_some(),
                weight: s.config.weight,
                w_data_override: s.config.w_data,
            })
            .collect();
        let (live, evaluation) = LiveEvaluation::new(&table, &in_force);
        let names: Vec<String> = mixture.sources.iter().map(|s| s.config.name.clone()).collect();
        let reviews = Reviews::new(Vec::new(), &table, &names);
        let verdicts: Vec<Verdict> = evaluation.rows.iter().map(|r| r.verdict).collect();
        let counts = counts_of(&table, &evaluation, &verdicts);
        let mut summaries = SummaryState::new(&table, infos.len(), mixture.config.chunking.params());
        let kept: Vec<bool> = verdicts.iter().map(|v| *v != Verdict::Reject).collect();
        summaries.apply(&table, &kept);
        let summary = summaries.summary(
            &table,
            &infos,
            &counts,
            &mixture.config.reliability,
            mixture.config.chunking.batch_size,
        );
        let mut positions = vec![0usize; mixture.sources.len()];
        let episodes = (0..table.len())
            .map(|row| {
                let source = usize::from(table.source[row]);
                let position = positions[source];
                positions[source] += 1;
                EpisodeRef { source, position, row }
            })
            .collect();
        let robots = (0..mixture.sources.len()).map(|s| load_source_robot(&mixture, s)).collect();
        Self {
            saved: state.clone(),
            state,
            undo: Vec::new(),
            redo: Vec::new(),
            in_force,
            live,
            evaluation,
            reviews,
            verdicts,
            counts,
            summaries,
            summary,
            robots,
            episodes,
            generation: 0,
            table_id: next_table_id(),
            options: ScanOptions::default(),
            config_edits: Vec::new(),
            infos,
            mixture,
            table,
        }
    }

    pub fn mixture(&self) -> &Mixture {
        &self.mixture
    }

    pub fn table(&self) -> &StatsTable {
        &self.table
    }

    /// The rules' verdicts (before any reviewer's label).
    pub fn evaluation(&self) -> &Evaluation {
        &self.evaluation
    }

    /// Per source: kept / rejected / fix-up counts and hours of the verdicts in force, with
    /// the rules' per-rule counts.
    pub fn counts(&self) -> &[SourceCounts] {
        &self.counts
    }

    pub fn summary(&self) -> &MixtureSummary {
        &self.summary
    }

    /// The thresholds in force for source `s`.
    pub fn thresholds(&self, s: usize) -> &QcThresholds {
        &self.in_force[s.min(self.in_force.len().saturating_sub(1))]
    }

    /// The thresholds as written (global and overrides), as edited.
    pub fn threshold_state(&self) -> &ThresholdState {
        &self.state
    }

    /// Per source: its robot, or why it did not load; `None` for sources without one.
    pub fn robot(&self, s: usize) -> Option<&Result<LoadedRobot, String>> {
        self.robots.get(s)?.as_ref()
    }

    pub fn episodes(&self) -> &[EpisodeRef] {
        &self.episodes
    }

    /// Bumped whenever the thresholds in force change: anything derived at an older
    /// generation is stale.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Unique in this process to the table the session holds (a grow or a rescan takes a
    /// new one): what is derived from the statistics alone, such as a sort order, is stale
    /// when it changes.
    pub fn table_id(&self) -> u64 {
        self.table_id
    }

    pub fn source_name(&self, s: usize) -> &str {
        self.mixture.sources.get(s).map_or("", |x| x.config.name.as_str())
    }

    /// The verdict in force: a reviewer's where one decided, else the rules'.
    pub fn verdict(&self, e: &EpisodeRef) -> Verdict {
        self.verdicts[e.row]
    }

    /// The rules' verdict, whatever the reviewers said.
    pub fn rule_verdict(&self, e: &EpisodeRef) -> Verdict {
        self.evaluation.rows[e.row].verdict
    }

    /// The merged reviews of row `row`.
    pub fn review_of(&self, row: usize) -> Option<&EpisodeReview> {
        self.reviews.of(row)
    }

    pub fn reviews(&self) -> &Reviews {
        &self.reviews
    }

    /// Replace the review lines (files opened or merged); verdicts and summaries follow.
    pub fn set_reviews(&mut self, lines: Vec<ReviewLine>) {
        let names: Vec<String> = self.mixture.sources.iter().map(|s| s.config.name.clone()).collect();
        self.reviews = Reviews::new(lines, &self.table, &names);
        self.rederive_verdicts();
    }

    /// A reviewer's review of one episode: their whole current state of it (label, tags,
    /// note, bookmarks) at `unix_s`. Returns the line for the caller to persist (append to
    /// the review file, the browser's storage).
    pub fn review(&mut self, e: &EpisodeRef, reviewer: &str, unix_s: f64, edit: ReviewEdit) -> ReviewLine {
        let line = ReviewLine {
            reviewer: reviewer.to_owned(),
            time: acego_loaders::review::rfc3339(unix_s),
            source: self.source_name(e.source).to_owned(),
            episode_index: self.table.episode_index[e.row],
            fingerprint: fingerprint_hex(&self.table, e.row),
            label: edit.label,
            tags: edit.tags,
            note: edit.note,
            ranges: edit.ranges,
        };
        self.reviews.push(line.clone(), &self.table);
        self.rederive_verdicts();
        line
    }

    /// A reviewer's own current review of an episode (what their next edit starts from).
    pub fn own_review(&self, e: &EpisodeRef, reviewer: &str) -> ReviewEdit {
        self.reviews.of(e.row).and_then(|r| r.by.get(reviewer)).map_or_else(ReviewEdit::default, |l| {
            ReviewEdit {
                label: l.label,
                tags: l.tags.clone(),
                note: l.note.clone(),
                ranges: l.ranges.clone(),
            }
        })
    }

    pub fn fired(&self, e: &EpisodeRef) -> Vec<Rule> {
        self.evaluation.rows[e.row].fired_rules().collect()
    }

    /// Set a threshold at `scope` (refused with the reason when invalid); everything that
    /// depends on it is re-derived before this returns.
    pub fn set_threshold(&mut self, scope: Scope, key: &str, value: ThresholdValue) -> Result<(), String> {
        let mut next = self.state.clone();
        next.set(scope, key, value)?;
        self.commit(next);
        Ok(())
    }

    /// Drop source `s`'s override of `key`; whether there was one.
    pub fn clear_override(&mut self, s: usize, key: &str) -> Result<bool, String> {
        let mut next = self.state.clone();
        let had = next.clear_override(s, key)?;
        if had {
            self.commit(next);
        }
        Ok(had)
    }

    /// Go back to the thresholds on disk (an undoable edit itself).
    pub fn revert(&mut self) {
        if self.state != self.saved {
            self.commit(self.saved.clone());
        }
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Undo the last edit; whether there was one.
    pub fn undo(&mut self) -> bool {
        let Some(previous) = self.undo.pop() else { return false };
        let now = std::mem::replace(&mut self.state, previous);
        self.redo.push(now);
        self.rederive();
        true
    }

    /// Redo the last undone edit; whether there was one.
    pub fn redo(&mut self) -> bool {
        let Some(next) = self.redo.pop() else { return false };
        let now = std::mem::replace(&mut self.state, next);
        self.undo.push(now);
        self.rederive();
        true
    }

    fn commit(&mut self, next: ThresholdState) {
        let previous = std::mem::replace(&mut self.state, next);
        self.undo.push(previous);
        if self.undo.len() > HISTORY {
            self.undo.remove(0);
        }
        self.redo.clear();
        self.rederive();
    }

    /// Everything that depends on the thresholds, from the statistics alone.
    fn rederive(&mut self) {
        self.in_force = (0..self.mixture.sources.len()).map(|s| self.state.in_force(s)).collect();
        self.evaluation = self.live.update(&self.table, &self.in_force);
        self.rederive_verdicts();
    }

    /// The verdicts in force (rules, then reviews), their counts and the summaries.
    fn rederive_verdicts(&mut self) {
        self.verdicts = self.evaluation.rows.iter().map(|r| r.verdict).collect();
        for (row, verdict) in self.reviews.decided() {
            if let Some(v) = self.verdicts.get_mut(row) {
                *v = verdict;
            }
        }
        self.counts = counts_of(&self.table, &self.evaluation, &self.verdicts);
        let kept: Vec<bool> = self.verdicts.iter().map(|v| *v != Verdict::Reject).collect();
        if self.summaries.apply(&self.table, &kept) > 0 {
            let config = &self.mixture.config;
            self.summary = self.summaries.summary(
                &self.table,
                &self.infos,
                &self.counts,
                &config.reliability,
                config.chunking.batch_size,
            );
        } else {
            // The kept set is the same: only the verdict counts (fix-ups) can have moved.
            for (s, c) in self.summary.sources.iter_mut().zip(&self.counts) {
                s.counts = c.clone();
            }
        }
        self.generation += 1;
    }

    /// Thresholds that differ from the config on disk.
    pub fn diff(&self) -> Vec<DiffRow> {
        self.saved.diff(&self.state)
    }

    /// The config text with the edits applied in place (comments and unrelated lines kept).
    /// `source_path` replaces every source's `path` for a bare folder saved beside itself.
    pub fn save_text(&self, source_path: Option<&str>) -> Result<String, SaveError> {
        let names: Vec<String> = self.mixture.sources.iter().map(|s| s.config.name.clone()).collect();
        let base = match &self.mixture.config_text {
            Some(text) => text.clone(),
            None => {
                let mut config = self.mixture.config.clone();
                if let Some(p) = source_path {
                    for s in &mut config.sources {
                        s.path = p.to_owned();
                    }
                }
                toml::to_string_pretty(&config).map_err(|e| SaveError::Parse(e.to_string()))?
            }
        };
        document::apply_edits(&base, &self.saved, &self.state, &names)
    }

    /// The edits are on disk now (after a successful save).
    pub fn mark_saved(&mut self) {
        self.saved = self.state.clone();
        self.config_edits.clear();
    }

    /// Source-config changes not saved yet, in words.
    pub fn config_edits(&self) -> &[String] {
        &self.config_edits
    }

    /// Replace source `s`'s config (a doctor's fix, say): its layout and camera are resolved
    /// again, the mixture is rescanned as it was opened, and every verdict and summary
    /// follows; thresholds, their history and the reviews stay. The config text gets the
    /// changed keys in place for the next save. Returns the changed keys in words.
    pub fn apply_source_config(
        &mut self,
        s: usize,
        config: acego_loaders::config::SourceConfig,
    ) -> Result<Vec<String>, String> {
        let before = self.mixture.sources.get(s).ok_or_else(|| format!("no source {s}"))?.config.clone();
        if config.name != before.name {
            return Err("a source keeps its name".into());
        }
        let edits = source_edits(&before, &config);
        let mut mixture = self.mixture.clone();
        mixture.config.sources[s] = config.clone();
        mixture.config.validate().map_err(|(key, why)| {
            let key: Vec<String> = key.iter().map(ToString::to_string).collect();
            format!("{}: {why}", key.join("."))
        })?;
        if let Some(text) = &mixture.config_text {
            let text = document::apply_source_edits(text, &before.name, &edits).map_err(|e| e.to_string())?;
            mixture.config_text = Some(text);
        }
        mixture.sources[s] = mixture.sources[s].reconfigured(config);
        let table = scan(&mixture, &self.options, &mut |_, _| {});
        self.replace(mixture, table);
        let shown: Vec<String> = edits.iter().map(|e| format!("{}.{}", before.name, e.display())).collect();
        self.config_edits.extend(shown.iter().cloned());
        Ok(shown)
    }

    /// Take the same mixture's table with more of its episodes scanned (the web page scans
    /// in steps and shows each): verdicts, counts and summaries follow; the thresholds,
    /// their history and the reviews stay.
    pub fn grow(&mut self, table: StatsTable) {
        self.replace(self.mixture.clone(), table);
    }

    /// Become a session over `mixture` and `table` that keeps this one's thresholds, their
    /// history, scan options, unsaved config edits and reviews.
    fn replace(&mut self, mixture: Mixture, table: StatsTable) {
        let mut next = Session::new(mixture, table);
        next.state = self.state.clone();
        next.saved = self.saved.clone();
        next.undo = std::mem::take(&mut self.undo);
        next.redo = std::mem::take(&mut self.redo);
        next.options = self.options;
        next.generation = self.generation;
        next.config_edits = std::mem::take(&mut self.config_edits);
        let reviews = self.reviews.lines().to_vec();
        *self = next;
        self.rederive();
        self.set_reviews(reviews);
    }

    /// Read an episode and derive it under the thresholds in force.
    pub fn load_episode(&self, e: EpisodeRef) -> Result<Episode, LoadError> {
        let source = &self.mixture.sources[e.source];
        let loaded = source.load_episode(e.position)?;
        let cameras: Vec<String> = source
            .dataset
            .as_ref()
            .map(|d| d.info.cameras().map(|(k, _)| k.to_owned()).collect())
            .unwrap_or_default();
        let main_camera = source.camera.as_ref().map(|c| c.key.clone()).filter(|k| cameras.contains(k));
        let summary = &self.summary.sources[e.source];
        let derived = self.derive(&loaded, e.source);
        Ok(Episode {
            reference: e,
            fps_hz: summary.fps_hz,
            horizon_steps: summary.horizon_steps,
            cameras,
            main_camera,
            derived,
            generation: self.generation,
            loaded,
        })
    }

    /// Re-derive an episode if the thresholds changed since it was derived; whether it did.
    pub fn refresh(&self, ep: &mut Episode) -> bool {
        if ep.generation == self.generation {
            return false;
        }
        ep.derived = self.derive(&ep.loaded, ep.reference.source);
        ep.generation = self.generation;
        true
    }

    /// An already loaded episode of source `s` under the thresholds in force (`None` without
    /// a layout).
    pub fn derive(&self, loaded: &LoadedEpisode, s: usize) -> Option<acego_core::qc::EpisodeDerived> {
        let a = loaded.actions.as_ref()?;
        let neutral = self.mixture.sources[s].layout.as_ref().map_or(0.5, |l| l.hand.neutral_gripper);
        let input = EpisodeActionsRef {
            actions: &a.actions,
            observed: Some(&a.observed),
            camera: loaded.camera.as_ref(),
            gripper_spread_m: a.gripper_spread_m,
            neutral_gripper: neutral,
        };
        let reliability =
            self.summary.sources.get(s).and_then(acego_core::summary::SourceSummary::episode_reliability);
        Some(derive_episode(
            &input,
            self.thresholds(s),
            reliability.as_ref(),
            &self.mixture.config.reliability,
        ))
    }
}
