//! The QC scan: every episode of a mixture read once, through the loaders, into the
//! per-episode statistics of [`acego_core::qc`]; plus what the per-source summaries need
//! (reliability step differences, coverage hulls, chunk keys), gathered in the same pass.

use std::collections::BTreeMap;

use acego_core::action::Arm;
use acego_core::chunking::{self, BatchKey};
use acego_core::coverage::HullAccumulator;
use acego_core::qc::{EpisodeInput, EpisodeStats, StatsTable};
use acego_core::reliability::StepDifferences;

use crate::columns::Column;
use crate::config::SourceKind;
use crate::frames::FrameReader;
use crate::mixture::{LoadedEpisode, Mixture, Source};

/// At most this many step differences are kept per source and hand for τ and the
/// effective-supervision summary; past it, later episodes are left out of those estimates.
pub const MAX_STEPS_PER_HAND: usize = 4_000_000;
/// Coverage points kept per source and arm for plotting (the hull uses every point).
pub const MAX_PLOT_POINTS: usize = 4000;

/// Per step and hand of a readable episode: Δp, Δ²p (None without the neighbours) and M.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRecord {
    pub row: u32,
    pub jump_m: Option<f32>,
    pub jerk_m: Option<f32>,
    /// Validity mask M: active and (with a camera) projecting inside the image.
    pub valid: bool,
}

/// What the scan keeps per source besides the statistics rows.
#[derive(Debug, Clone, Default)]
pub struct SourceScan {
    /// Per hand, for τ_jump/τ_jerk, w_step and the effective supervision.
    pub steps: [Vec<StepRecord>; 2],
    /// Per arm, the EE positions on the camera x–z plane of each episode, as hulls (exact).
    pub hulls: [BTreeMap<u32, Vec<[f64; 2]>>; 2],
    /// Per arm, a subsample of points for plots.
    pub plot_points: [Vec<[f64; 2]>; 2],
    /// Per episode row: the batch key of every chunk start.
    pub batch_keys: BTreeMap<u32, BTreeMap<BatchKey, usize>>,
    pub horizon_steps: usize,
}

/// The result of scanning a mixture.
#[derive(Debug, Clone, Default)]
pub struct MixtureScan {
    pub table: StatsTable,
    pub sources: Vec<SourceScan>,
}

/// Options of a scan.
#[derive(Debug, Clone, Copy)]
pub struct ScanOptions {
    /// Read video presentation times for the `sync` rule (native only; costs a demux).
    pub video_sync: bool,
    /// Scan at most this many episodes per source.
    pub max_episodes: Option<usize>,
}

impl Default for ScanOptions {
    fn default() -> Self {
        Self { video_sync: true, max_episodes: None }
    }
}

/// Scan every episode; `progress(done, total)` is called after each one.
pub fn scan(mixture: &Mixture, options: &ScanOptions, progress: &mut dyn FnMut(usize, usize)) -> MixtureScan {
    let mut out = MixtureScan::default();
    let chunking = mixture.config.chunking.params();
    let count = |s: &Source| {
        let n = s.dataset.as_ref().map_or(1, |d| d.episodes.len());
        options.max_episodes.map_or(n, |m| n.min(m))
    };
    let total: usize = mixture.sources.iter().map(count).sum();
    let mut done = 0;
    for (si, source) in mixture.sources.iter().enumerate() {
        let si16 = si as u16;
        let fps = source.dataset.as_ref().map_or(1.0, crate::lerobot::Dataset::fps);
        out.table.source_fps_hz.push(fps);
        let mut summary = SourceScan {
            horizon_steps: chunking::horizon_steps(fps, chunking.target_s),
            ..Default::default()
        };
        let is_human = source.kind() == SourceKind::HumanVideo;
        let dataset = match &source.dataset {
            Ok(d) => d,
            Err(e) => {
                // The whole source is unreadable: one row says why.
                out.table.push_unreadable(si16, 0, 0, is_human, e.to_string());
                done += 1;
                progress(done, total);
                out.sources.push(summary);
                continue;
            }
        };
        let mut frames = FrameReader::new();
        for pos in 0..count(source) {
            let meta = &dataset.episodes[pos];
            let row = out.table.len() as u32;
            match source.load_episode(pos) {
                Err(e) => out.table.push_unreadable(
                    si16,
                    meta.episode_index as u32,
                    meta.length as u32,
                    is_human,
                    e.to_string(),
                ),
                Ok(ep) => {
                    let task = out.table.task_id(meta.tasks.first().map_or("", String::as_str));
                    let sync = if options.video_sync { video_sync(&mut frames, source, &ep) } else { None };
                    let stats = episode_stats(source, &ep, fps, is_human, task, sync);
                    out.table.push(si16, meta.episode_index as u32, &stats);
                    collect_summary(
                        &mut summary,
                        row,
                        &ep,
                        &chunking,
                        meta.task_index.unwrap_or(task as usize),
                    );
                }
            }
            done += 1;
            progress(done, total);
        }
        out.sources.push(summary);
    }
    out
}

#[cfg(feature = "native")]
fn video_sync(frames: &mut FrameReader, source: &Source, ep: &LoadedEpisode) -> Option<f64> {
    let mut worst: Option<f64> = None;
    for camera in ep.meta.videos.keys() {
        // An unreadable video fails the episode's frames, not its statistics.
        if let Ok(Some(report)) = frames.sync(source, ep, camera) {
            worst = Some(worst.map_or(report.max_abs_offset_s, |w| w.max(report.max_abs_offset_s)));
        }
    }
    worst
}

#[cfg(not(feature = "native"))]
fn video_sync(_: &mut FrameReader, _: &Source, _: &LoadedEpisode) -> Option<f64> {
    None
}

/// Statistics of one loaded episode.
pub fn episode_stats(
    source: &Source,
    ep: &LoadedEpisode,
    fps: f64,
    is_human: bool,
    task: u32,
    sync: Option<f64>,
) -> EpisodeStats {
    let numeric = |name: &str| ep.columns.numeric(name).map(|(v, _)| v);
    let layout_columns: Vec<&str> = source.layout.as_ref().map(|l| l.column_names()).unwrap_or_default();
    let other_nonfinite = ep
        .columns
        .columns
        .iter()
        .filter(|(name, _)| !layout_columns.contains(&name.as_str()))
        .map(|(_, c)| match c {
            Column::Numeric { values, .. } => values.iter().filter(|v| !v.is_finite()).count(),
            _ => 0,
        })
        .sum();
    let actions = ep.actions.as_ref();
    let gripper = actions.map_or([None, None], |a| a.gripper.map(|g| g.map(|(spread, _)| spread)));
    let input = EpisodeInput {
        fps_hz: fps,
        length: ep.meta.length,
        is_human,
        frame_index: numeric("frame_index"),
        timestamp_s: numeric("timestamp"),
        actions: actions.map(|a| a.actions.as_slice()),
        observed: actions.map(|a| a.observed.as_slice()),
        quat_norm_error: actions.and_then(|a| a.quat_norm_error.as_deref()),
        gripper_spread_m: gripper,
        camera: ep.camera.as_ref(),
        other_nonfinite,
        sync_offset_s: sync,
        face_conf_max: numeric("face_conf").map(|v| v.iter().copied().fold(f64::NAN, f64::max)),
        task,
    };
    EpisodeStats::compute(&input)
}

fn collect_summary(
    s: &mut SourceScan,
    row: u32,
    ep: &LoadedEpisode,
    chunking: &chunking::ChunkingParams,
    task_cluster: usize,
) {
    let mut keys = BTreeMap::new();
    for t in 0..ep.meta.length {
        *keys.entry(chunking.batch_key(task_cluster, t, s.horizon_steps, ep.meta.length)).or_insert(0) += 1;
    }
    s.batch_keys.insert(row, keys);
    let Some(actions) = &ep.actions else { return };
    for arm in Arm::BOTH {
        let h = arm.index();
        let diffs = StepDifferences::of_arm(&actions.actions, arm);
        if s.steps[h].len() + actions.actions.len() <= MAX_STEPS_PER_HAND {
            for (t, a) in actions.actions.iter().enumerate() {
                let valid =
                    a.is_active(arm) && ep.camera.as_ref().is_none_or(|c| c.project(a.position(arm)).valid);
                s.steps[h].push(StepRecord {
                    row,
                    jump_m: diffs.jump_m[t].map(|v| v as f32),
                    jerk_m: diffs.jerk_m[t].map(|v| v as f32),
                    valid,
                });
            }
        }
        let points: Vec<[f64; 2]> =
            actions.actions.iter().filter_map(|a| a.active_position(arm)).map(|p| [p.x, p.z]).collect();
        let mut hull = HullAccumulator::default();
        hull.add(&points);
        s.hulls[h].insert(row, hull.hull().to_vec());
        let room = MAX_PLOT_POINTS.saturating_sub(s.plot_points[h].len());
        let stride = (points.len() / room.max(1)).max(1);
        s.plot_points[h].extend(points.iter().step_by(stride).take(room));
    }
}
