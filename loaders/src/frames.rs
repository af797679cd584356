//! Camera frames of an episode, whatever stores them: `image` features (PNG/JPEG bytes in
//! the parquet rows) decode with the `image` crate; `video` features (mp4) decode natively
//! through [`crate::video`]. Rows are matched to video frames by presentation time
//! (`from_timestamp` + the row's `timestamp`, nearest PTS), never by uniform spacing.

#[cfg(feature = "native")]
use std::sync::{Arc, Mutex, PoisonError, Weak};

use crate::columns::Column;
use crate::error::LoadError;
use crate::mixture::{LoadedEpisode, Source};

/// A decoded RGB8 picture.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbImage {
    pub width: u32,
    pub height: u32,
    /// `width * height * 3` bytes, row-major.
    pub rgb: Vec<u8>,
}

/// Decode PNG/JPEG bytes; errors name the file and the camera field.
pub fn decode_image(file: &str, field: &str, bytes: &[u8]) -> Result<RgbImage, LoadError> {
    let img = image::load_from_memory(bytes)
        .map_err(|e| LoadError::field(file, field, format!("undecodable image: {e}")))?;
    let rgb = img.to_rgb8();
    Ok(RgbImage { width: rgb.width(), height: rgb.height(), rgb: rgb.into_raw() })
}

/// A frame and the time it was shown at (video PTS, or the row's timestamp for images).
#[derive(Debug, Clone, PartialEq)]
pub struct CameraFrame {
    pub image: RgbImage,
    pub time_s: f64,
}

/// At most this many video streams stay open (each holds its index and a GOP cache); the
/// least recently used closes first.
pub const MAX_OPEN_STREAMS: usize = 8;

/// A video file: the address of its byte source and the path in it, so equal relative paths
/// of two datasets stay apart (a stream or index holds its source, so the source's address
/// stays its own while the entry lives).
#[cfg(feature = "native")]
type StreamKey = (usize, String);

/// The indexes of the video files that the [`FrameReader`]s [`sharing`](FrameReader::sharing)
/// one of these read: the scan's workers decode the same mp4s, and each kept its own index
/// of every frame of them. An index lives as long as a stream reads it (entries are weak).
#[cfg(feature = "native")]
#[derive(Debug, Clone, Default)]
pub struct SharedIndexes(Arc<Mutex<Vec<IndexEntry>>>);

#[cfg(feature = "native")]
type IndexEntry = (StreamKey, Weak<crate::video::VideoIndex>);

#[cfg(feature = "native")]
impl SharedIndexes {
    /// The file's index, read under the lock when no stream holds it, so readers that reach
    /// a new file together read it once.
    fn get_or_open(
        &self,
        key: &StreamKey,
        source: &Arc<dyn crate::ByteSource>,
        path: &str,
    ) -> Result<Arc<crate::video::VideoIndex>, LoadError> {
        let mut kept = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        kept.retain(|(_, index)| index.strong_count() > 0);
        if let Some(index) = kept.iter().find(|(k, _)| k == key).and_then(|(_, index)| index.upgrade()) {
            return Ok(index);
        }
        let index = Arc::new(crate::video::VideoIndex::open(Arc::clone(source), path)?);
        kept.push((key.clone(), Arc::downgrade(&index)));
        Ok(index)
    }

    /// How many files' indexes some stream holds now.
    pub fn held(&self) -> usize {
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .iter()
            .filter(|(_, i)| i.strong_count() > 0)
            .count()
    }
}

/// Opens and keeps video streams between frame requests (the GOP caches live in them).
#[derive(Debug, Default)]
pub struct FrameReader {
    /// Least recently used first.
    #[cfg(feature = "native")]
    streams: Vec<(StreamKey, crate::video::VideoStream)>,
    #[cfg(feature = "native")]
    indexes: SharedIndexes,
    #[cfg(not(feature = "native"))]
    streams: Vec<()>,
}

fn row_timestamp(episode: &LoadedEpisode, row: usize) -> f64 {
    episode.columns.numeric("timestamp").and_then(|(v, _)| v.get(row).copied()).unwrap_or(f64::NAN)
}

/// Where a camera frame comes from: an `image` row (decoded here, it is in memory already)
/// or a time in a video file, for whichever decoder the platform has.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameLocation {
    Image(CameraFrame),
    /// `time_s` is the presentation time in the file (`from_timestamp` + the row's timestamp).
    Video {
        path: String,
        time_s: f64,
    },
}

/// Find the frame of `camera` shown with row `row` of an episode: the frame of row
/// `row + camera.frame_offset` for the source's overlay camera (a time that far past the
/// episode's ends for video), of `row` itself for any other camera.
pub fn locate(
    source: &Source,
    episode: &LoadedEpisode,
    camera: &str,
    row: usize,
) -> Result<FrameLocation, LoadError> {
    let file = source
        .dataset
        .as_ref()
        .map_or_else(|_| String::new(), |d| d.source().describe(&episode.meta.data_path));
    let offset = source.camera.as_ref().filter(|c| c.key == camera).map_or(0, |c| i64::from(c.frame_offset));
    let wanted = row as i64 + offset;
    let last = episode.columns.len.saturating_sub(1) as i64;
    let shown = wanted.clamp(0, last.max(0)) as usize;
    if let Some(Column::Image { bytes }) = episode.columns.get(camera) {
        let b = bytes.get(shown).and_then(Option::as_ref).ok_or_else(|| {
            LoadError::field(
                &file,
                camera,
                format!("row {shown} has no image (episode has {} rows)", bytes.len()),
            )
        })?;
        return Ok(FrameLocation::Image(CameraFrame {
            image: decode_image(&file, camera, b)?,
            time_s: row_timestamp(episode, row),
        }));
    }
    let window = episode
        .meta
        .videos
        .get(camera)
        .ok_or_else(|| LoadError::field(&file, camera, "not a camera of this episode"))?;
    let beyond_s =
        (wanted - shown as i64) as f64 / source.dataset.as_ref().map_or(1.0, crate::lerobot::Dataset::fps);
    Ok(FrameLocation::Video {
        path: window.path.to_string(),
        time_s: window.from_timestamp_s + row_timestamp(episode, shown) + beyond_s,
    })
}

impl FrameReader {
    pub fn new() -> Self {
        Self::default()
    }

    /// A reader whose streams share their files' indexes with every other reader of `indexes`.
    #[cfg(feature = "native")]
    pub fn sharing(indexes: &SharedIndexes) -> Self {
        Self { streams: Vec::new(), indexes: indexes.clone() }
    }

    /// Number of open video streams.
    pub fn open_streams(&self) -> usize {
        self.streams.len()
    }

    /// The frame of `camera` for row `row` of an episode.
    pub fn frame(
        &mut self,
        source: &Source,
        episode: &LoadedEpisode,
        camera: &str,
        row: usize,
    ) -> Result<CameraFrame, LoadError> {
        match locate(source, episode, camera, row)? {
            FrameLocation::Image(frame) => Ok(frame),
            FrameLocation::Video { path, time_s } => self.video_frame(source, &path, time_s),
        }
    }

    #[cfg(feature = "native")]
    pub(crate) fn stream(
        &mut self,
        source: &Source,
        path: &str,
    ) -> Result<&mut crate::video::VideoStream, LoadError> {
        let ds = source.dataset.as_ref().map_err(Clone::clone)?;
        let key = (Arc::as_ptr(ds.source()).cast::<()>() as usize, path.to_owned());
        let entry = match self.streams.iter().position(|(k, _)| *k == key) {
            Some(i) => self.streams.remove(i),
            None => {
                let index = self.indexes.get_or_open(&key, ds.source(), path)?;
                (key, crate::video::VideoStream::new(index)?)
            }
        };
        if self.streams.len() >= MAX_OPEN_STREAMS {
            self.streams.remove(0);
        }
        self.streams.push(entry);
        Ok(&mut self.streams.last_mut().expect("pushed above").1)
    }

    #[cfg(feature = "native")]
    fn video_frame(&mut self, source: &Source, path: &str, t_s: f64) -> Result<CameraFrame, LoadError> {
        let f = self.stream(source, path)?.frame_at(t_s)?;
        Ok(CameraFrame { image: RgbImage { width: f.width, height: f.height, rgb: f.rgb }, time_s: f.pts_s })
    }

    #[cfg(not(feature = "native"))]
    fn video_frame(&mut self, source: &Source, path: &str, _t_s: f64) -> Result<CameraFrame, LoadError> {
        let ds = source.dataset.as_ref().map_err(Clone::clone)?;
        Err(LoadError::file(ds.source().describe(path), "video decoding is not built into this target"))
    }

    /// Presentation times vs row timestamps of a video camera (the `sync` rule's data);
    /// `None` for `image` cameras, whose frames are the rows themselves.
    #[cfg(feature = "native")]
    pub fn sync(
        &mut self,
        source: &Source,
        episode: &LoadedEpisode,
        camera: &str,
    ) -> Result<Option<SyncReport>, LoadError> {
        let Some(window) = episode.meta.videos.get(camera) else { return Ok(None) };
        let rows: Vec<f64> = (0..episode.meta.length).map(|r| row_timestamp(episode, r)).collect();
        let from = window.from_timestamp_s;
        let stream = self.stream(source, &window.path)?;
        Ok(Some(sync_report(stream.presentation_times_s(), &rows, from)))
    }
}

/// PTS-vs-timestamp check for the `sync` QC rule (see [`sync_report`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SyncReport {
    /// Per row: `nearest_pts - (from_timestamp_s + ts)`, in seconds (signed).
    pub offsets_s: Vec<f64>,
    /// Largest `|offset|`; 0 when there are no rows. Infinite when the video has no frames.
    pub max_abs_offset_s: f64,
}

/// For each row timestamp (plus `from_timestamp_s`, the episode's offset inside a v3.0
/// shared mp4), the signed offset to the nearest presentation time: `nearest - (from + ts)`.
/// `presentation_times_s` must be sorted ascending (as `VideoStream::presentation_times_s`
/// returns them). With no presentation times every offset is infinite.
pub fn sync_report(
    presentation_times_s: &[f64],
    row_timestamps_s: &[f64],
    from_timestamp_s: f64,
) -> SyncReport {
    let offsets_s: Vec<f64> = row_timestamps_s
        .iter()
        .map(|&ts| {
            let t = from_timestamp_s + ts;
            nearest_index(presentation_times_s, t).map_or(f64::INFINITY, |i| presentation_times_s[i] - t)
        })
        .collect();
    let max_abs_offset_s = offsets_s.iter().fold(0.0_f64, |m, o| m.max(o.abs()));
    SyncReport { offsets_s, max_abs_offset_s }
}

/// Index of the value nearest to `t` in a sorted slice (the earlier one on a tie).
pub fn nearest_index(sorted: &[f64], t: f64) -> Option<usize> {
    if sorted.is_empty() || t.is_nan() {
        return None;
    }
    let i = sorted.partition_point(|&v| v < t);
    if i == 0 {
        return Some(0);
    }
    if i == sorted.len() {
        return Some(i - 1);
    }
    Some(if sorted[i] - t < t - sorted[i - 1] { i } else { i - 1 })
}
