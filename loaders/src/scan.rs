//! The QC scan: every episode of a mixture read once, through the loaders, into the
//! per-episode statistics of [`acego_core::qc`] — everything the rules and the live
//! summaries need, bounded in size per episode.

use acego_core::qc::{EpisodeInput, EpisodeStats, StatsTable};

use crate::columns::Column;
use crate::config::SourceKind;
use crate::frames::FrameReader;
use crate::mixture::{LoadedEpisode, Mixture, Source};
use crate::window;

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
pub fn scan(mixture: &Mixture, options: &ScanOptions, progress: &mut dyn FnMut(usize, usize)) -> StatsTable {
    let mut table = StatsTable::default();
    let count = |s: &Source| {
        let n = s.dataset.as_ref().map_or(1, |d| d.episodes.len());
        options.max_episodes.map_or(n, |m| n.min(m))
    };
    let total: usize = mixture.sources.iter().map(count).sum();
    let mut done = 0;
    for (si, source) in mixture.sources.iter().enumerate() {
        let si16 = si as u16;
        let fps = source.dataset.as_ref().map_or(1.0, crate::lerobot::Dataset::fps);
        table.source_fps_hz.push(fps);
        let is_human = source.kind() == SourceKind::HumanVideo;
        let dataset = match &source.dataset {
            Ok(d) => d,
            Err(e) => {
                // The whole source is unreadable: one row says why.
                table.push_unreadable(si16, 0, 0, is_human, e.to_string());
                done += 1;
                progress(done, total);
                continue;
            }
        };
        let mut frames = FrameReader::new();
        let neighbours = window::Neighbours::of(&dataset.episodes);
        // The window checks that read the video, natively (elsewhere the metadata's run alone).
        #[cfg(feature = "native")]
        let mut checks = window::FrameChecks::default();
        for pos in 0..count(source) {
            let meta = &dataset.episodes[pos];
            match source.load_episode(pos) {
                Err(e) => table.push_unreadable(
                    si16,
                    meta.episode_index as u32,
                    meta.length as u32,
                    is_human,
                    e.to_string(),
                ),
                Ok(ep) => {
                    let task = table.task_id(meta.tasks.first().map_or("", String::as_str));
                    let cluster = task_cluster(source, &ep).unwrap_or(task);
                    let video = if options.video_sync {
                        video_sync(&mut frames, source, &ep).and_then(|sync| {
                            #[cfg(feature = "native")]
                            let found = checks
                                .run(&mut frames, source, pos, &ep, fps)
                                .map_err(|e| format!("video window: {e}"));
                            #[cfg(not(feature = "native"))]
                            let found: Result<
                                Vec<window::WindowFinding>,
                                String,
                            > = Ok(Vec::new());
                            found.map(|found| (sync, found))
                        })
                    } else {
                        Ok((None, Vec::new()))
                    };
                    match video {
                        Ok((sync, mut found)) => {
                            found.splice(
                                0..0,
                                window::metadata_findings(&dataset.episodes, pos, fps, &neighbours),
                            );
                            let window = window::summarize(&ep.meta, &found);
                            let mut stats = episode_stats(source, &ep, fps, is_human, [task, cluster], sync);
                            stats.window_error_frames = window.as_ref().map_or(f64::NAN, |w| w.0);
                            table.push(si16, meta.episode_index as u32, &stats);
                            if let Some((_, Some(text))) = window {
                                table.window_findings.insert((table.len() - 1) as u32, text);
                            }
                        }
                        // Rows without their frames are no training sample: the episode is
                        // unreadable, with the video's error as the reason.
                        Err(why) => table.push_unreadable(
                            si16,
                            meta.episode_index as u32,
                            meta.length as u32,
                            is_human,
                            why,
                        ),
                    }
                }
            }
            done += 1;
            progress(done, total);
        }
    }
    table
}

/// c_task from the source's `task_cluster_column` (its first value), when configured.
fn task_cluster(source: &Source, ep: &LoadedEpisode) -> Option<u32> {
    let column = source.config.task_cluster_column.as_deref()?;
    let v = *ep.columns.numeric(column)?.0.first()?;
    (v.is_finite() && v >= 0.0 && v <= f64::from(u32::MAX)).then_some(v as u32)
}

/// The largest presentation-time offset over the episode's videos; the first video that
/// cannot be read is the error.
#[cfg(feature = "native")]
fn video_sync(frames: &mut FrameReader, source: &Source, ep: &LoadedEpisode) -> Result<Option<f64>, String> {
    let mut worst: Option<f64> = None;
    for camera in ep.meta.videos.keys() {
        if let Some(report) =
            frames.sync(source, ep, camera).map_err(|e| format!("camera `{camera}`: {e}"))?
        {
            worst = Some(worst.map_or(report.max_abs_offset_s, |w| w.max(report.max_abs_offset_s)));
        }
    }
    Ok(worst)
}

#[cfg(not(feature = "native"))]
fn video_sync(_: &mut FrameReader, _: &Source, _: &LoadedEpisode) -> Result<Option<f64>, String> {
    Ok(None)
}

/// Statistics of one loaded episode.
pub fn episode_stats(
    source: &Source,
    ep: &LoadedEpisode,
    fps: f64,
    is_human: bool,
    [task, task_cluster]: [u32; 2],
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
    let gripper = actions.map_or([None, None], |a| a.gripper_spread_m);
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
        window_error_frames: None,
        face_conf_max: numeric("face_conf").map(|v| v.iter().copied().fold(f64::NAN, f64::max)),
        task,
        task_cluster,
        fingerprint: ep.columns.fingerprint(),
    };
    EpisodeStats::compute(&input)
}
