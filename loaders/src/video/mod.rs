//! Camera frames from mp4 video, decoded by crates alone.
//!
//! # Decoders
//!
//! LeRobot stores cameras as AV1 mp4 (sometimes H.264). The container is demuxed by
//! `re_video` (Rerun's mp4 reader: it reads the `moov` index, never the whole file), AV1 is
//! decoded by rav1d (a pure-Rust port of dav1d) and H.264, B-frames included, by OpenH264
//! built from the sources its crate bundles; YUV becomes RGB in [`yuv`]. Nothing is linked
//! from the system, so `cargo build` works with only a Rust toolchain and a C/C++ compiler.
//! The web build uses the browser's own decoder instead, so nothing of this shows in the
//! public API: callers see [`VideoStream`], [`VideoFrame`] (plain RGB8 bytes) and seconds
//! as `f64`.
//!
//! # Timing
//!
//! Every time is on the file's own timeline: a sample's presentation timestamp over the
//! track's timescale, in seconds, with the earliest at 0 (as the demuxer shifts them).
//! Frames are found by their pts, never by counting decoded pictures, so B-frame reordering
//! (H.264) cannot shift a frame by one.

mod av1;
mod h264;
mod reader;
pub mod yuv;

use std::collections::{BTreeMap, VecDeque};
use std::ops::Range;
use std::sync::Arc;

use re_video::{Time, Timescale, VideoCodec, VideoDataDescription, VideoLoadError, VideoSource};

use crate::bytes_source::ByteSource;
use crate::error::LoadError;
use yuv::Planes;

/// At most this many decoded GOPs are kept (see [`VideoStream`]).
pub const CACHE_MAX_GOPS: usize = 4;
/// At most this many bytes of RGB frames are kept (see [`VideoStream`]).
pub const CACHE_MAX_BYTES: usize = 64 << 20;

/// One decoded picture.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoFrame {
    pub width: u32,
    pub height: u32,
    /// `width * height * 3` bytes, row-major RGB8, no padding.
    pub rgb: Vec<u8>,
    /// Presentation time in seconds on the file's timeline.
    pub pts_s: f64,
}

pub use crate::frames::{SyncReport, nearest_index, sync_report};

/// The decoder of one codec: samples in decode order in, pictures with their pts out.
trait Decode: Send + std::fmt::Debug {
    /// Submit one sample; every picture the decoder releases goes to `out`.
    fn push(
        &mut self,
        sample: Vec<u8>,
        pts: i64,
        keyframe: bool,
        out: &mut dyn FnMut(i64, &Planes<'_>) -> Result<(), String>,
    ) -> Result<(), String>;
    /// End of a GOP: release every picture still held back.
    fn finish(&mut self, out: &mut dyn FnMut(i64, &Planes<'_>) -> Result<(), String>) -> Result<(), String>;
    /// Forget everything after an error, so the next GOP starts clean.
    fn reset(&mut self);
}

/// One sample (coded picture) of the track.
#[derive(Debug, Clone)]
struct Sample {
    pts: i64,
    bytes: Range<u64>,
    keyframe: bool,
}

/// The video track of an mp4, with random access to frames by presentation time.
///
/// # GOP cache
///
/// [`frame_at`](Self::frame_at) decodes the GOP holding the wanted frame (from its keyframe
/// to the next, in decode order), converting its frames to RGB. The RGB frames of the last
/// [`CACHE_MAX_GOPS`] decoded GOPs are kept, keyed by pts, within a budget of
/// [`CACHE_MAX_BYTES`]; the least recently used GOP goes first, and the GOP just decoded is
/// always kept. When a single GOP would not fit in the budget, its frames are kept in
/// presentation order while they fit, plus the requested frame; a later request for a frame
/// that was left out decodes the GOP again. So stepping frame by frame inside a GOP, or back
/// and forth across a few GOPs, decodes each GOP once.
pub struct VideoStream {
    /// The file as named in errors (`ByteSource::describe`).
    file: String,
    source: Arc<dyn ByteSource>,
    path: String,
    codec_name: &'static str,
    width: u32,
    height: u32,
    timescale: Timescale,
    /// Decode order.
    samples: Vec<Sample>,
    /// Indices into `samples` of the keyframes, ascending.
    keyframes: Vec<usize>,
    /// Sample pts, sorted, unique, non-negative.
    pts: Vec<i64>,
    /// `pts` in seconds.
    times_s: Vec<f64>,
    /// For `pts[i]`, the index of its sample.
    sample_of: Vec<usize>,
    decoder: Box<dyn Decode>,
    cache: GopCache,
    gop_decodes: u64,
}

impl std::fmt::Debug for VideoStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VideoStream")
            .field("file", &self.file)
            .field("codec", &self.codec_name)
            .field("width", &self.width)
            .field("height", &self.height)
            .field("frames", &self.pts.len())
            .field("keyframes", &self.keyframes.len())
            .field("cached_gops", &self.cache.gops.len())
            .finish_non_exhaustive()
    }
}

impl VideoStream {
    /// Open the video track of the mp4 at `path` and index its samples (the container's
    /// index only: no sample data is read, nothing is decoded).
    pub fn open(source: Arc<dyn ByteSource>, path: &str) -> Result<Self, LoadError> {
        let file = source.describe(path);
        let fail = |message: String| LoadError::file(&file, message);
        let len = source.len(path)?;
        if len == 0 {
            return Err(fail("not a readable video file: the file is empty".into()));
        }
        let mut reader = reader::SourceReader::new(source.as_ref(), path, len);
        let vd = crate::guard::guarded(|| VideoDataDescription::load_mp4_from_reader(&mut reader, len, path))
            .map_err(|m| fail(format!("not a readable video file (the demuxer gave up: {m})")))?
            .map_err(|e| match e {
                VideoLoadError::NoVideoTrack => fail("no video stream".into()),
                e => fail(format!("not a readable video file: {e}")),
            })?;
        let timescale = vd.timescale.ok_or_else(|| fail("the video track has no timescale".into()))?;
        let details = vd.encoding_details.as_ref();
        let (codec_name, decoder): (&'static str, Box<dyn Decode>) = match vd.codec {
            VideoCodec::AV1 => ("av1", Box::new(av1::Av1::new().map_err(&fail)?)),
            VideoCodec::H264 => {
                let avc1 = match details.and_then(|d| d.stsd.as_ref()).map(|s| &s.contents) {
                    Some(re_mp4::StsdBoxContent::Avc1(avc1)) => avc1.clone(),
                    _ => return Err(fail("H.264 track without its avcC parameter sets".into())),
                };
                ("h264", Box::new(h264::H264::new(avc1).map_err(&fail)?))
            }
            other => {
                return Err(fail(format!(
                    "{other:?} video is not supported: the built-in decoders read AV1 and H.264 \
                     (re-encode with `ffmpeg -i IN -c:v libsvtav1 OUT.mp4`)"
                )));
            }
        };
        let [width, height] = details.map_or([0, 0], |d| d.coded_dimensions).map(u32::from);
        if width == 0 || height == 0 {
            return Err(fail(format!("video stream has size {width}x{height}")));
        }

        let mut samples = Vec::with_capacity(vd.samples.num_elements());
        for (i, state) in vd.samples.iter().enumerate() {
            let Some(meta) = state.sample() else { continue };
            let VideoSource::Span(span) = meta.source else { continue };
            let bytes = span.start..span.start.saturating_add(span.len);
            if bytes.end > len {
                return Err(fail(format!(
                    "truncated video: sample {i} lies at bytes {}..{}, past the end of the file ({len} bytes)",
                    bytes.start, bytes.end
                )));
            }
            samples.push(Sample { pts: meta.presentation_timestamp.0, bytes, keyframe: meta.is_sync });
        }
        // Samples before 0 are pre-roll cut by an edit list: never presented.
        let mut order: Vec<(i64, usize)> =
            samples.iter().enumerate().filter(|(_, s)| s.pts >= 0).map(|(i, s)| (s.pts, i)).collect();
        order.sort_unstable();
        order.dedup_by_key(|&mut (p, _)| p);
        if order.is_empty() {
            return Err(fail("video stream has no frames".into()));
        }
        let keyframes: Vec<usize> = (0..samples.len()).filter(|&i| samples[i].keyframe).collect();
        if keyframes.is_empty() {
            return Err(fail("video stream has no keyframe".into()));
        }
        let pts: Vec<i64> = order.iter().map(|&(p, _)| p).collect();
        Ok(VideoStream {
            times_s: pts.iter().map(|&p| Time(p).into_secs(timescale)).collect(),
            sample_of: order.iter().map(|&(_, i)| i).collect(),
            pts,
            file,
            source,
            path: path.to_owned(),
            codec_name,
            width,
            height,
            timescale,
            samples,
            keyframes,
            decoder,
            cache: GopCache::default(),
            gop_decodes: 0,
        })
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// The codec's short name (`av1`, `h264`).
    pub fn codec_name(&self) -> &str {
        self.codec_name
    }

    /// The file as named in errors.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// Presentation times (seconds) of every frame in the file, sorted ascending (from the
    /// container's index, no decoding needed).
    pub fn presentation_times_s(&self) -> &[f64] {
        &self.times_s
    }

    /// Presentation times of the keyframes (seconds), sorted ascending.
    pub fn keyframe_times_s(&self) -> Vec<f64> {
        let mut times: Vec<f64> =
            self.keyframes.iter().map(|&i| Time(self.samples[i].pts).into_secs(self.timescale)).collect();
        times.sort_by(f64::total_cmp);
        times
    }

    /// How many times a GOP has been decoded so far (cache misses; for tests and profiling).
    pub fn gop_decodes(&self) -> u64 {
        self.gop_decodes
    }

    /// Decode the frame whose presentation time is nearest to `t_s` (seconds, file
    /// timeline). See the type's docs for the GOP cache.
    pub fn frame_at(&mut self, t_s: f64) -> Result<VideoFrame, LoadError> {
        let i = nearest_index(&self.times_s, t_s)
            .ok_or_else(|| LoadError::file(&self.file, format_args!("no frame near t = {t_s} s")))?;
        let target = self.pts[i];
        if let Some(frame) = self.cache.get(target) {
            return Ok(frame);
        }
        // The GOP holding the sample: from the last keyframe at or before it (the file's start
        // when there is none) to the next keyframe. An open GOP's leading pictures need the
        // GOP before as well: if the target does not come out, start one keyframe earlier.
        let sample = self.sample_of[i];
        let k = self.keyframes.partition_point(|&s| s <= sample);
        let end = self.keyframes.get(k).copied().unwrap_or(self.samples.len());
        for back in [1, 2] {
            let start = k.checked_sub(back).map_or(0, |ki| self.keyframes[ki]);
            let gop = crate::guard::guarded(|| self.decode_gop(start..end, target)).map_err(|m| {
                LoadError::file(&self.file, format!("the decoder gave up on this stream: {m}"))
            })??;
            if let Some(frame) = gop.frames.get(&target).cloned() {
                self.cache.insert(gop);
                return Ok(frame);
            }
            if start == 0 {
                break;
            }
        }
        Err(LoadError::file(
            &self.file,
            format_args!("frame at {:.6} s (pts {target}) is listed but did not decode", self.times_s[i]),
        ))
    }

    /// Decode samples `range` (decode order), keeping their frames as RGB within the cache
    /// budget in presentation order, and always `target`.
    fn decode_gop(&mut self, range: Range<usize>, target: i64) -> Result<Gop, LoadError> {
        self.gop_decodes += 1;
        let data = self.read_samples(range.clone())?;
        let mut wanted: Vec<i64> = self.samples[range.clone()].iter().map(|s| s.pts).collect();
        wanted.sort_unstable();
        // The frames that fit the budget: the earliest ones, and the target.
        let frame_bytes = self.width as usize * self.height as usize * 3;
        let fit = (CACHE_MAX_BYTES / frame_bytes.max(1)).max(1);
        let keep = |pts: i64| pts == target || wanted.binary_search(&pts).is_ok_and(|i| i < fit);

        let (timescale, key_pts) = (self.timescale, self.samples[range.start].pts);
        let mut gop = Gop { key_pts, frames: BTreeMap::new(), bytes: 0 };
        let mut store = |pts: i64, planes: &Planes<'_>| -> Result<(), String> {
            if !keep(pts) {
                return Ok(());
            }
            let rgb = yuv::to_rgb(planes).ok_or("a decoded picture is smaller than its declared size")?;
            gop.bytes += rgb.len();
            let (width, height) = (planes.width as u32, planes.height as u32);
            gop.frames.insert(pts, VideoFrame { width, height, rgb, pts_s: Time(pts).into_secs(timescale) });
            Ok(())
        };
        let decoded = range
            .zip(data)
            .try_for_each(|(i, bytes)| {
                let s = &self.samples[i];
                self.decoder.push(bytes, s.pts, s.keyframe, &mut store)
            })
            .and_then(|()| self.decoder.finish(&mut store));
        if let Err(e) = decoded {
            self.decoder.reset();
            return Err(LoadError::file(&self.file, e));
        }
        Ok(gop)
    }

    /// The bytes of samples `range`: one read when they lie together (the usual mp4 with one
    /// track), one read per sample otherwise.
    fn read_samples(&self, range: Range<usize>) -> Result<Vec<Vec<u8>>, LoadError> {
        let samples = &self.samples[range];
        let lo = samples.iter().map(|s| s.bytes.start).min().unwrap_or(0);
        let hi = samples.iter().map(|s| s.bytes.end).max().unwrap_or(0);
        let total: u64 = samples.iter().map(|s| s.bytes.end - s.bytes.start).sum();
        if hi - lo > total.saturating_mul(2).saturating_add(1 << 20) {
            return samples
                .iter()
                .map(|s| Ok(self.source.read_range(&self.path, s.bytes.clone())?))
                .collect();
        }
        let block = self.source.read_range(&self.path, lo..hi)?;
        samples
            .iter()
            .map(|s| {
                let (a, b) = ((s.bytes.start - lo) as usize, (s.bytes.end - lo) as usize);
                block.get(a..b).map(<[u8]>::to_vec).ok_or_else(|| {
                    LoadError::file(
                        &self.file,
                        format_args!("truncated video: bytes {a}..{b} could not be read"),
                    )
                })
            })
            .collect()
    }
}

/// The decoded RGB frames of one GOP.
#[derive(Debug)]
struct Gop {
    key_pts: i64,
    frames: BTreeMap<i64, VideoFrame>,
    bytes: usize,
}

/// Least-recently-used GOPs, most recent first.
#[derive(Debug, Default)]
struct GopCache {
    gops: VecDeque<Gop>,
}

impl GopCache {
    fn get(&mut self, pts: i64) -> Option<VideoFrame> {
        let i = self.gops.iter().position(|g| g.frames.contains_key(&pts))?;
        let gop = self.gops.remove(i)?;
        let frame = gop.frames.get(&pts).cloned();
        self.gops.push_front(gop);
        frame
    }

    fn insert(&mut self, gop: Gop) {
        self.gops.retain(|g| g.key_pts != gop.key_pts);
        self.gops.push_front(gop);
        while self.gops.len() > CACHE_MAX_GOPS
            || (self.gops.len() > 1 && self.gops.iter().map(|g| g.bytes).sum::<usize>() > CACHE_MAX_BYTES)
        {
            self.gops.pop_back();
        }
    }
}
