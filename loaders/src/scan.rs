//! The QC scan: every episode of a mixture read once, through the loaders, into the
//! per-episode statistics of [`acego_core::qc`] — everything the rules and the live
//! summaries need, bounded in size per episode.
//!
//! Episodes are scanned in blocks of consecutive positions, natively on a work-stealing
//! pool; at most two blocks per thread are in flight, and rows join the table in mixture
//! order, so the table is the same for any number of threads. With a previous statistics
//! table, episodes whose files did not change are taken from it without reading their data.

use std::collections::HashMap;
use std::ops::Range;
use std::sync::Arc;

use acego_core::qc::{EpisodeInput, EpisodeStats, StatsTable};

use crate::bytes_source::FileStamp;
use crate::columns::Column;
use crate::config::SourceKind;
use crate::frames::FrameReader;
use crate::lerobot::{Dataset, EpisodeMeta};
use crate::mixture::{LoadedEpisode, Mixture, Source};
use crate::stats_file::StoredStats;
use crate::window;

/// Options of a scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ScanOptions {
    /// Read video presentation times for the `sync` rule (native only; costs a demux).
    pub video_sync: bool,
    /// Scan at most this many episodes per source.
    pub max_episodes: Option<usize>,
    /// Worker threads (native); `None`: one per core.
    pub threads: Option<usize>,
    /// Consecutive episodes one worker takes at a time.
    pub block_episodes: usize,
}

impl Default for ScanOptions {
    fn default() -> Self {
        Self { video_sync: true, max_episodes: None, threads: None, block_episodes: 16 }
    }
}

/// One episode's row before it joins a table; the task is text because task ids are the
/// table's own.
#[derive(Debug, Clone, PartialEq)]
pub struct ScannedRow {
    pub episode_index: u32,
    /// `task` and `task_cluster` are set when the row joins a table.
    pub stats: EpisodeStats,
    /// The narration; `None` for an unreadable episode (task id 0).
    pub task: Option<String>,
    /// c_task read from the source's `task_cluster_column`; `None`: the task's id.
    pub cluster: Option<u32>,
    /// Why the episode could not be read.
    pub error: Option<String>,
    /// What the window check found (`sync.window`).
    pub window_text: Option<String>,
}

impl ScannedRow {
    fn unreadable(fps: f64, episode_index: usize, length: usize, is_human: bool, error: String) -> Self {
        Self {
            episode_index: episode_index as u32,
            stats: EpisodeStats::unreadable(fps, length as u32, is_human),
            task: None,
            cluster: None,
            error: Some(error),
            window_text: None,
        }
    }

    /// Append the row to `table` as a row of source `source`.
    pub fn push_into(self, table: &mut StatsTable, source: u16) {
        let mut stats = self.stats;
        if let Some(task) = &self.task {
            stats.task = table.task_id(task);
            stats.task_cluster = self.cluster.unwrap_or(stats.task);
        }
        table.push(source, self.episode_index, &stats);
        let row = table.len() - 1;
        if let Some(error) = self.error {
            table.set_unreadable(row, error);
        }
        if let Some(text) = self.window_text {
            table.window_findings.insert(row as u32, text);
        }
    }
}

/// A scanned mixture: its table and, per row, the fingerprint of the episode's files.
#[derive(Debug, Clone, Default)]
pub struct Scanned {
    pub table: StatsTable,
    /// Per row: [`episode_stamp`] (zeros for a source that did not open).
    pub stamps: Vec<EpisodeStamp>,
    /// Rows taken from the previous table without reading their data.
    pub reused: usize,
}

/// Scan every episode; `progress(done, total)` is called as episodes finish.
pub fn scan(mixture: &Mixture, options: &ScanOptions, progress: &mut dyn FnMut(usize, usize)) -> StatsTable {
    run(mixture, options, None, None, false, progress).table
}

/// Scan only the episodes at `positions` of source `source` (a cluster task's share: a
/// source that did not open gives its one row for the range that starts at 0), with their
/// file fingerprints.
pub fn scan_part(
    mixture: &Mixture,
    options: &ScanOptions,
    source: usize,
    positions: Range<usize>,
) -> Scanned {
    run(mixture, options, None, Some(&(source, positions)), true, &mut |_, _| {})
}

/// Each source's control frequency (1 for a source that did not open).
pub fn source_fps(mixture: &Mixture) -> Vec<f64> {
    mixture.sources.iter().map(|s| s.dataset.as_ref().map_or(1.0, Dataset::fps)).collect()
}

/// Scan the episodes `previous` does not already hold for their current files, and take the
/// rest from it; every row gets its file fingerprint.
pub fn scan_incremental(
    mixture: &Mixture,
    options: &ScanOptions,
    previous: Option<&StoredStats>,
    progress: &mut dyn FnMut(usize, usize),
) -> Scanned {
    run(mixture, options, previous, None, true, progress)
}

/// A scan in steps (the web page scans between fetches and shows each step's table): a
/// step scans the next episodes of every source (1, 2, 4, … then at most `most` more) and
/// takes the earlier steps' rows from memory, so it reads only its own episodes' data.
/// After a step the table holds the first [`progress`](Self::progress)`.0` episodes of every
/// source.
#[derive(Debug, Clone)]
pub struct Steps {
    options: ScanOptions,
    most: usize,
    done: usize,
    total: usize,
    so_far: Option<StoredStats>,
}

impl Steps {
    pub fn new(mixture: &Mixture, options: &ScanOptions, most: usize) -> Self {
        let total = mixture.sources.iter().map(|s| episode_count(s, options)).max().unwrap_or(0);
        Self { options: *options, most: most.max(1), done: 0, total, so_far: None }
    }

    /// Episodes per source scanned so far, and in all (the most of one source).
    pub fn progress(&self) -> (usize, usize) {
        (self.done.min(self.total), self.total)
    }

    pub fn finished(&self) -> bool {
        self.so_far.is_some() && self.done >= self.total
    }

    /// Scan the next step; it counts once [`take`](Self::take)n (an attempt that missed
    /// bytes is run again).
    pub fn next(&self, mixture: &Mixture) -> Scanned {
        let options = ScanOptions { max_episodes: Some(self.upto().min(self.total)), ..self.options };
        scan_incremental(mixture, &options, self.so_far.as_ref(), &mut |_, _| {})
    }

    /// Episodes per source once the next step is taken.
    fn upto(&self) -> usize {
        self.done + self.done.clamp(1, self.most)
    }

    /// Count a step's scan: its table is the mixture's so far.
    pub fn take(&mut self, mixture: &Mixture, scanned: &Scanned) {
        self.done = self.upto();
        self.so_far = Some(StoredStats::of_scanned("the scan so far", mixture, &self.options, scanned));
    }
}

/// Episodes of a source the scan covers.
pub fn episode_count(source: &Source, options: &ScanOptions) -> usize {
    let n = source.dataset.as_ref().map_or(1, |d| d.episodes.len());
    options.max_episodes.map_or(n, |m| n.min(m))
}

/// An episode's file fingerprints: one with the files' modification times and one from
/// their sizes alone, which is what a reader whose files carry no times (HTTP) can compare.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EpisodeStamp {
    pub timed: u64,
    pub sized: u64,
    /// Every file had a modification time here.
    pub has_times: bool,
}

impl EpisodeStamp {
    /// Whether a stored row made from `stored` still holds for the files as they are now.
    pub fn matches(&self, stored: &EpisodeStamp) -> bool {
        if self.has_times { self.timed == stored.timed } else { self.sized == stored.sized }
    }
}

/// What an episode's statistics are made from, without reading its rows: its index entry
/// (length, rows, task, video windows) and the sizes (and modification times) of its data
/// and video files; `stamps` caches those per path (many episodes share a file).
pub fn episode_stamp(
    dataset: &Dataset,
    meta: &EpisodeMeta,
    stamps: &mut HashMap<Arc<str>, Option<FileStamp>>,
) -> EpisodeStamp {
    let mut h = crate::digest::Digest::new();
    for w in [meta.episode_index, meta.length, meta.file_rows.start, meta.file_rows.end] {
        h.u64(w as u64);
    }
    meta.tasks.iter().for_each(|t| h.text(t));
    for (camera, w) in &meta.videos {
        h.text(camera);
        h.u64(w.from_timestamp_s.to_bits());
        h.u64(w.to_timestamp_s.to_bits());
    }
    let (mut timed, mut has_times) = (h, true);
    let files = std::iter::once(&meta.data_path).chain(meta.videos.values().map(|w| &w.path));
    for path in files {
        let stamp = *stamps.entry(Arc::clone(path)).or_insert_with(|| dataset.source().stamp(path).ok());
        h.text(path);
        timed.text(path);
        let len = stamp.map_or(u64::MAX, |s| s.len);
        h.u64(len);
        timed.u64(len);
        let t = stamp.and_then(|s| s.modified_ns);
        // A file that cannot be stamped leaves the timed digest to say so.
        has_times &= stamp.is_none_or(|s| s.modified_ns.is_some());
        let t = t.unwrap_or(-1);
        timed.u64(t as u64);
        timed.u64((t >> 64) as u64);
    }
    EpisodeStamp { timed: timed.finish(), sized: h.finish(), has_times }
}

/// Read the stamp of every episode file of the mixture once, and fail when one is still
/// being fetched, after asking for all: a fetching source (HTTP) then records every size
/// still missing in one go, and an open with a table stops there instead of reading the
/// episodes whose stamps could not be compared yet. Other errors are the scan's to report
/// (a missing file makes its own episodes unreadable).
pub fn stat_files(mixture: &Mixture) -> Result<(), crate::ByteError> {
    let mut pending = None;
    let mut seen = std::collections::HashSet::new();
    for dataset in mixture.sources.iter().filter_map(|s| s.dataset.as_ref().ok()) {
        for meta in &dataset.episodes {
            for path in std::iter::once(&meta.data_path).chain(meta.videos.values().map(|w| &w.path)) {
                if seen.insert(&**path)
                    && let Err(e @ crate::ByteError::Pending { .. }) = dataset.source().stamp(path)
                {
                    pending.get_or_insert(e);
                }
            }
        }
    }
    pending.map_or(Ok(()), Err)
}

/// What the scan does, in mixture order.
enum Part {
    /// The one row of a source that did not open.
    Unreadable { source: u16, row: Box<ScannedRow> },
    /// A row of the previous table, still valid for the episode's files.
    Stored { source: u16, row: usize, stamp: EpisodeStamp },
    /// Consecutive positions of a source to scan.
    Block { source: usize, positions: Range<usize>, stamps: Vec<EpisodeStamp> },
}

fn plan(
    mixture: &Mixture,
    options: &ScanOptions,
    previous: Option<&StoredStats>,
    // Positions of one source to scan, when not all.
    only: Option<&(usize, Range<usize>)>,
    stamp: bool,
) -> Vec<Part> {
    let mut parts = Vec::new();
    let block = options.block_episodes.max(1);
    for (si, source) in mixture.sources.iter().enumerate() {
        let count = episode_count(source, options);
        let range = match only {
            Some((s, _)) if *s != si => continue,
            Some((_, r)) => r.start.min(count)..r.end.min(count),
            None => 0..count,
        };
        let dataset = match &source.dataset {
            Ok(_) if range.is_empty() => continue,
            Ok(d) => d,
            Err(_) if range.start != 0 => continue,
            Err(e) => {
                // The whole source is unreadable: one row says why.
                let row =
                    ScannedRow::unreadable(1.0, 0, 0, source.kind() == SourceKind::HumanVideo, e.to_string());
                parts.push(Part::Unreadable { source: si as u16, row: Box::new(row) });
                continue;
            }
        };
        let reuse = previous.and_then(|p| p.source_rows(mixture, si, options));
        let mut cache = HashMap::new();
        let mut pending: Option<(Range<usize>, Vec<EpisodeStamp>)> = None;
        for pos in range {
            let meta = &dataset.episodes[pos];
            let s = if stamp { episode_stamp(dataset, meta, &mut cache) } else { EpisodeStamp::default() };
            if let Some(row) = reuse.as_ref().and_then(|r| r.row(meta.episode_index, &s)) {
                if let Some((positions, stamps)) = pending.take() {
                    parts.push(Part::Block { source: si, positions, stamps });
                }
                parts.push(Part::Stored { source: si as u16, row, stamp: s });
                continue;
            }
            let (positions, stamps) = pending.get_or_insert_with(|| (pos..pos, Vec::new()));
            positions.end = pos + 1;
            stamps.push(s);
            if positions.len() == block {
                let (positions, stamps) = pending.take().expect("just filled");
                parts.push(Part::Block { source: si, positions, stamps });
            }
        }
        if let Some((positions, stamps)) = pending {
            parts.push(Part::Block { source: si, positions, stamps });
        }
    }
    parts
}

fn run(
    mixture: &Mixture,
    options: &ScanOptions,
    previous: Option<&StoredStats>,
    only: Option<&(usize, Range<usize>)>,
    stamp: bool,
    progress: &mut dyn FnMut(usize, usize),
) -> Scanned {
    let mut out = Scanned::default();
    out.table.source_fps_hz = source_fps(mixture);
    let plan = plan(mixture, options, previous, only, stamp);
    let total: usize = plan
        .iter()
        .map(|p| match p {
            Part::Block { positions, .. } => positions.len(),
            _ => 1,
        })
        .sum();
    // Only for the sources with episodes to scan: a re-open from the table, or a cluster
    // task's share of one source, sorts no other source's episodes.
    let mut neighbours: Vec<Option<window::Neighbours>> = vec![None; mixture.sources.len()];
    for part in &plan {
        if let Part::Block { source, .. } = part
            && neighbours[*source].is_none()
        {
            let episodes = mixture.sources[*source].dataset.as_ref().map(|d| d.episodes.as_slice());
            neighbours[*source] = episodes.ok().map(window::Neighbours::of);
        }
    }
    let workers = Workers::new(options.threads);
    let mut parts = plan.into_iter().peekable();
    let mut done = 0;
    while parts.peek().is_some() {
        // Up to two blocks per worker, and the ready rows between them.
        let mut window = Vec::new();
        let mut blocks = 0;
        while let Some(part) =
            parts.next_if(|p| blocks < 2 * workers.count() || !matches!(p, Part::Block { .. }))
        {
            blocks += usize::from(matches!(part, Part::Block { .. }));
            window.push(part);
        }
        let jobs: Vec<(usize, Range<usize>)> = window
            .iter()
            .filter_map(|p| match p {
                Part::Block { source, positions, .. } => Some((*source, positions.clone())),
                _ => None,
            })
            .collect();
        let mut scanned = workers
            .map(&jobs, &|(si, positions), frames| {
                let source = &mixture.sources[*si];
                let near = neighbours[*si].as_ref().expect("blocks come from opened sources");
                scan_block(source, positions.clone(), options, near, frames)
            })
            .into_iter();
        for part in window {
            match part {
                Part::Unreadable { source, row } => {
                    row.push_into(&mut out.table, source);
                    out.stamps.push(EpisodeStamp::default());
                    done += 1;
                }
                Part::Stored { source, row, stamp } => {
                    previous.expect("stored rows come from a previous table").push_row(
                        row,
                        &mut out.table,
                        source,
                    );
                    out.stamps.push(stamp);
                    out.reused += 1;
                    done += 1;
                }
                Part::Block { source, stamps, .. } => {
                    for row in scanned.next().expect("one result per block") {
                        row.push_into(&mut out.table, source as u16);
                        done += 1;
                    }
                    out.stamps.extend(stamps);
                }
            }
        }
        progress(done.min(total), total);
    }
    out
}

/// The pool blocks run on: natively a work-stealing pool of the given size (and the video
/// readers it reuses), elsewhere the calling thread.
struct Workers {
    #[cfg(feature = "native")]
    pool: Option<rayon::ThreadPool>,
    #[cfg(feature = "native")]
    readers: std::sync::Mutex<Vec<FrameReader>>,
    #[cfg(feature = "native")]
    indexes: crate::frames::SharedIndexes,
}

impl Workers {
    #[cfg(feature = "native")]
    fn new(threads: Option<usize>) -> Self {
        let n = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from)).max(1);
        let pool = (n > 1).then(|| rayon::ThreadPoolBuilder::new().num_threads(n).build().ok()).flatten();
        Self { pool, readers: Default::default(), indexes: Default::default() }
    }

    #[cfg(not(feature = "native"))]
    fn new(_threads: Option<usize>) -> Self {
        Self {}
    }

    fn count(&self) -> usize {
        #[cfg(feature = "native")]
        if let Some(pool) = &self.pool {
            return pool.current_num_threads();
        }
        1
    }

    /// `f` over `jobs`, results in the jobs' order.
    #[cfg(feature = "native")]
    fn map<J: Sync, R: Send>(&self, jobs: &[J], f: &(dyn Fn(&J, &mut FrameReader) -> R + Sync)) -> Vec<R> {
        use rayon::prelude::*;
        let one = |job: &J| {
            let mut frames = self
                .readers
                .lock()
                .ok()
                .and_then(|mut r| r.pop())
                .unwrap_or_else(|| FrameReader::sharing(&self.indexes));
            let out = f(job, &mut frames);
            if let Ok(mut r) = self.readers.lock() {
                r.push(frames);
            }
            out
        };
        match &self.pool {
            Some(pool) => pool.install(|| jobs.par_iter().map(one).collect()),
            None => jobs.iter().map(one).collect(),
        }
    }

    #[cfg(not(feature = "native"))]
    fn map<J, R>(&self, jobs: &[J], f: &dyn Fn(&J, &mut FrameReader) -> R) -> Vec<R> {
        let mut frames = FrameReader::new();
        jobs.iter().map(|j| f(j, &mut frames)).collect()
    }
}

/// Scan consecutive positions of a source. The window checks' repeat check compares each
/// episode with the one before, so a block starts by reading its predecessor's frames.
fn scan_block(
    source: &Source,
    positions: Range<usize>,
    options: &ScanOptions,
    neighbours: &window::Neighbours,
    frames: &mut FrameReader,
) -> Vec<ScannedRow> {
    let dataset = source.dataset.as_ref().expect("blocks come from opened sources");
    let fps = dataset.fps();
    #[cfg(feature = "native")]
    let mut checks = window::FrameChecks::default();
    #[cfg(feature = "native")]
    if options.video_sync && positions.start > 0 {
        let p = positions.start - 1;
        checks.run(frames, source, p, &dataset.episodes[p], fps).ok();
    }
    let mut rows = Vec::with_capacity(positions.len());
    let is_human = source.kind() == SourceKind::HumanVideo;
    for pos in positions {
        let meta = &dataset.episodes[pos];
        // First, so that an episode whose rows do not read still leaves its frames.
        #[cfg(feature = "native")]
        let found = options
            .video_sync
            .then(|| checks.run(frames, source, pos, meta, fps).map_err(|e| format!("video window: {e}")));
        #[cfg(not(feature = "native"))]
        let found: Option<Result<Vec<window::WindowFinding>, String>> =
            options.video_sync.then(|| Ok(Vec::new()));
        let ep = match source.load_episode(pos) {
            Ok(ep) => ep,
            Err(e) => {
                rows.push(ScannedRow::unreadable(
                    fps,
                    meta.episode_index,
                    meta.length,
                    is_human,
                    e.to_string(),
                ));
                continue;
            }
        };
        let sync = if options.video_sync { video_sync(frames, source, &ep) } else { Ok(None) };
        let (sync, mut found) = match sync.and_then(|s| found.unwrap_or(Ok(Vec::new())).map(|f| (s, f))) {
            Ok(v) => v,
            // Rows without their frames are no training sample: the episode is unreadable,
            // with the video's error as the reason.
            Err(why) => {
                rows.push(ScannedRow::unreadable(fps, meta.episode_index, meta.length, is_human, why));
                continue;
            }
        };
        found.splice(0..0, window::metadata_findings(&dataset.episodes, pos, fps, neighbours));
        let window = window::summarize(&ep.meta, &found);
        let mut stats = episode_stats(source, &ep, fps, is_human, [0, 0], sync);
        stats.window_error_frames = window.as_ref().map_or(f64::NAN, |w| w.0);
        rows.push(ScannedRow {
            episode_index: meta.episode_index as u32,
            stats,
            task: Some(meta.tasks.first().cloned().unwrap_or_default()),
            cluster: task_cluster(source, &ep),
            error: None,
            window_text: window.and_then(|w| w.1),
        });
    }
    rows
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
