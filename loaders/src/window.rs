//! The `sync.window` check: every episode's video window, per camera, held against its
//! metadata. From the metadata alone: the window spans `length` frames and neither overlaps
//! nor leaves a gap to the episodes beside it in the same file. From the file's index: the
//! window holds exactly `length` presentation times, starting at `from_timestamp`. From two
//! decoded frames (first and last of the window, at most two GOPs): the first frame does not
//! repeat the previous episode's first or last frame.

use std::collections::BTreeMap;

use crate::lerobot::{EpisodeMeta, VideoWindow};

/// One disagreement of a window with its metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowFinding {
    pub camera: String,
    /// How far off, in frames (1 for a repeated frame).
    pub frames: f64,
    pub what: String,
}

/// A finding is reported when the window is off by more than this many frames (rounding of
/// timestamps stays well below it).
const FRAME_SLACK: f64 = 0.5;

/// Per camera and episode position: the episodes just before and after it in the same video
/// file, ordered by `from_timestamp`.
#[derive(Debug, Clone, Default)]
pub struct Neighbours {
    by_camera: BTreeMap<String, Vec<[Option<usize>; 2]>>,
}

impl Neighbours {
    /// One sort per camera over the episode index.
    pub fn of(episodes: &[EpisodeMeta]) -> Self {
        let mut by_camera = BTreeMap::new();
        let cameras: std::collections::BTreeSet<&str> =
            episodes.iter().flat_map(|e| e.videos.keys()).collect();
        for camera in cameras {
            let mut order: Vec<(&str, f64, usize)> = episodes
                .iter()
                .enumerate()
                .filter_map(|(p, e)| e.videos.get(camera).map(|w| (&*w.path, w.from_timestamp_s, p)))
                .collect();
            order.sort_by(|a, b| a.0.cmp(b.0).then(a.1.total_cmp(&b.1)).then(a.2.cmp(&b.2)));
            let mut slots = vec![[None, None]; episodes.len()];
            for pair in order.windows(2) {
                if pair[0].0 == pair[1].0 {
                    slots[pair[1].2][0] = Some(pair[0].2);
                    slots[pair[0].2][1] = Some(pair[1].2);
                }
            }
            by_camera.insert(camera.to_owned(), slots);
        }
        Self { by_camera }
    }

    /// `[before, after]` of the episode at `position` for `camera`.
    pub fn of_episode(&self, camera: &str, position: usize) -> [Option<usize>; 2] {
        self.by_camera.get(camera).and_then(|v| v.get(position).copied()).unwrap_or([None, None])
    }
}

/// What the metadata alone says about the windows of the episode at `position`.
pub fn metadata_findings(
    episodes: &[EpisodeMeta],
    position: usize,
    fps: f64,
    neighbours: &Neighbours,
) -> Vec<WindowFinding> {
    let Some(meta) = episodes.get(position) else { return Vec::new() };
    let mut out = Vec::new();
    for (camera, w) in &meta.videos {
        let mut push = |frames: f64, what: String| {
            out.push(WindowFinding { camera: camera.to_owned(), frames, what });
        };
        let span = (w.to_timestamp_s - w.from_timestamp_s) * fps;
        let rows = meta.length as f64;
        // A window that is not a number of frames at all counts as infinitely off.
        let off = if span.is_finite() { (span - rows).abs() } else { f64::INFINITY };
        if off > FRAME_SLACK {
            push(
                off,
                format!(
                    "window {:.3}–{:.3} s spans {span:.1} frames but the episode has {} rows",
                    w.from_timestamp_s, w.to_timestamp_s, meta.length
                ),
            );
        }
        let [before, after] = neighbours.of_episode(camera, position);
        let window = |p: usize| episodes[p].videos.get(camera).map(|n| (episodes[p].episode_index, n));
        if let Some((index, prev)) = before.and_then(window) {
            boundary(prev.to_timestamp_s, w.from_timestamp_s, fps, index, "before", &mut push);
        }
        if let Some((index, next)) = after.and_then(window) {
            boundary(w.to_timestamp_s, next.from_timestamp_s, fps, index, "after", &mut push);
        }
    }
    out
}

/// The boundary between a window ending at `end_s` and the next starting at `start_s`.
fn boundary(
    end_s: f64,
    start_s: f64,
    fps: f64,
    other: usize,
    side: &str,
    push: &mut impl FnMut(f64, String),
) {
    let frames = (end_s - start_s) * fps;
    if frames > FRAME_SLACK {
        push(
            frames,
            format!("overlaps episode {other} (the one {side} it in the file) by {frames:.1} frames"),
        );
    } else if frames < -FRAME_SLACK {
        push(
            -frames,
            format!(
                "leaves a gap of {:.1} frames to episode {other} (the one {side} it in the file)",
                -frames
            ),
        );
    }
}

/// What the file's presentation times (sorted) say about one window of `length` rows.
pub fn pts_findings(
    camera: &str,
    pts_s: &[f64],
    w: &VideoWindow,
    length: usize,
    fps: f64,
) -> Vec<WindowFinding> {
    let half = 0.5 / fps;
    let (lo, hi) = (w.from_timestamp_s - half, w.to_timestamp_s - half);
    let first = pts_s.partition_point(|&t| t < lo);
    let end = pts_s.partition_point(|&t| t < hi);
    let inside = end.saturating_sub(first);
    let mut out = Vec::new();
    let mut push =
        |frames: f64, what: String| out.push(WindowFinding { camera: camera.to_owned(), frames, what });
    if inside != length {
        push(
            inside.abs_diff(length) as f64,
            format!("the file has {inside} frames in the window, the episode has {length} rows"),
        );
    }
    if let Some(&t0) = pts_s.get(first).filter(|_| inside > 0) {
        let off = (t0 - w.from_timestamp_s) * fps;
        if off.abs() > FRAME_SLACK {
            push(
                off.abs(),
                format!("first frame at {t0:.3} s, the window starts at {:.3} s", w.from_timestamp_s),
            );
        }
    }
    if let Some(&last) = pts_s.last() {
        let past = (w.to_timestamp_s - 1.0 / fps - last) * fps;
        if past > FRAME_SLACK {
            push(past, format!("the window ends {past:.1} frames after the file's last frame ({last:.3} s)"));
        }
    }
    out
}

/// A small grey thumbnail of a frame, for telling repeated frames apart from new ones.
#[derive(Debug, Clone, PartialEq)]
pub struct Thumb(Vec<u8>);

/// Thumbnail size: coarse enough that compression noise averages out.
const THUMB: (usize, usize) = (16, 12);
/// Mean absolute grey difference below which two thumbnails show the same picture (a new
/// frame of real or synthetic video differs by several levels).
const REPEAT_MAD: f64 = 0.5;

impl Thumb {
    /// Box-filter an RGB8 frame, as the doctor's grey levels, down to [`THUMB`].
    pub fn of(width: u32, height: u32, rgb: &[u8]) -> Self {
        let (w, h) = (width as usize, height as usize);
        let grey = acego_core::doctor::Grey::from_rgb(w, h, rgb);
        let (tw, th) = THUMB;
        let mut out = Vec::with_capacity(tw * th);
        for ty in 0..th {
            for tx in 0..tw {
                let (x0, x1) = (tx * w / tw, ((tx + 1) * w / tw).max(tx * w / tw + 1).min(w));
                let (y0, y1) = (ty * h / th, ((ty + 1) * h / th).max(ty * h / th + 1).min(h));
                let (mut sum, mut n) = (0u64, 0u64);
                for y in y0..y1 {
                    for x in x0..x1 {
                        sum += u64::from(grey.pixels.get(y * w + x).copied().unwrap_or(0));
                        n += 1;
                    }
                }
                out.push((sum / n.max(1)) as u8);
            }
        }
        Self(out)
    }

    /// Whether two thumbnails show the same picture.
    pub fn repeats(&self, other: &Thumb) -> bool {
        let n = self.0.len().max(1) as f64;
        let mad = self.0.iter().zip(&other.0).map(|(a, b)| f64::from(a.abs_diff(*b))).sum::<f64>() / n;
        self.0.len() == other.0.len() && mad < REPEAT_MAD
    }
}

/// The worst finding in frames and every finding in words (`camera: what; …`), or `None`
/// when the episode has no video window at all.
pub fn summarize(meta: &EpisodeMeta, findings: &[WindowFinding]) -> Option<(f64, Option<String>)> {
    if meta.videos.is_empty() {
        return None;
    }
    let worst = findings.iter().map(|f| f.frames).fold(0.0, f64::max);
    let mut by_camera: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for f in findings {
        by_camera.entry(&f.camera).or_default().push(&f.what);
    }
    let text = (!findings.is_empty()).then(|| {
        by_camera
            .iter()
            .map(|(camera, what)| format!("{camera}: {}", what.join("; ")))
            .collect::<Vec<_>>()
            .join(" | ")
    });
    Some((worst, text))
}

#[cfg(feature = "native")]
pub use decode::FrameChecks;

#[cfg(feature = "native")]
mod decode {
    use std::collections::BTreeMap;

    use super::{Thumb, WindowFinding, pts_findings};
    use crate::error::LoadError;
    use crate::frames::FrameReader;
    use crate::lerobot::EpisodeMeta;
    use crate::mixture::Source;

    /// The checks that read the video: presentation times from the file's index, and the first
    /// and last frame of each window decoded. Keeps the last episode's thumbnails per camera
    /// (two per camera, whatever the episode count) for the repeat check.
    #[derive(Debug, Default)]
    pub struct FrameChecks {
        previous: BTreeMap<String, (usize, [Thumb; 2])>,
    }

    impl FrameChecks {
        /// Findings for the episode at `position`; the repeat check compares with the episode
        /// run just before, when that was `position − 1`.
        pub fn run(
            &mut self,
            frames: &mut FrameReader,
            source: &Source,
            position: usize,
            meta: &EpisodeMeta,
            fps: f64,
        ) -> Result<Vec<WindowFinding>, LoadError> {
            let mut out = Vec::new();
            for (camera, w) in &meta.videos {
                let stream = frames.stream(source, &w.path)?;
                let pts = stream.presentation_times_s();
                out.extend(pts_findings(camera, pts, w, meta.length, fps));
                let half = 0.5 / fps;
                let first = pts.partition_point(|&t| t < w.from_timestamp_s - half);
                let end = pts.partition_point(|&t| t < w.to_timestamp_s - half);
                if first >= end {
                    self.previous.remove(camera);
                    continue;
                }
                let (t_first, t_last) = (pts[first], pts[end - 1]);
                let thumb = |stream: &mut crate::video::VideoStream, t: f64| {
                    stream.frame_alone_at(t).map(|f| Thumb::of(f.width, f.height, &f.rgb))
                };
                let thumbs = [thumb(stream, t_first)?, thumb(stream, t_last)?];
                if let Some((p, prev)) = self.previous.get(camera).filter(|(p, _)| p + 1 == position) {
                    let index = source
                        .dataset
                        .as_ref()
                        .ok()
                        .and_then(|d| d.episodes.get(*p))
                        .map_or(*p, |m| m.episode_index);
                    // A reset can legitimately start two episodes on the same picture, so a
                    // copy needs both ends to repeat; the boundary frame repeating is enough.
                    let what = if thumbs[0].repeats(&prev[1]) {
                        Some(format!(
                            "its first frame ({t_first:.3} s in {}) repeats the last frame of episode {index}",
                            w.path
                        ))
                    } else if thumbs[0].repeats(&prev[0]) && thumbs[1].repeats(&prev[1]) {
                        Some(format!(
                            "its first and last frames repeat those of episode {index}: the same video twice?"
                        ))
                    } else {
                        None
                    };
                    if let Some(what) = what {
                        out.push(WindowFinding { camera: camera.to_owned(), frames: 1.0, what });
                    }
                }
                self.previous.insert(camera.to_owned(), (position, thumbs));
            }
            Ok(out)
        }
    }
}
