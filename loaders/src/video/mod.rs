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

/// One sample (coded picture) of the track: 24 bytes, one per frame of the file.
#[derive(Debug, Clone, Copy)]
struct Sample {
    pts: i64,
    offset: u64,
    len: u32,
    keyframe: bool,
}

impl Sample {
    fn bytes(&self) -> Range<u64> {
        self.offset..self.offset + u64::from(self.len)
    }
}

/// The codec and what its decoder is made from.
#[derive(Debug)]
enum Codec {
    Av1,
    H264(Box<re_mp4::Avc1Box>),
}

/// The container's index of an mp4's video track: what every stream of the file reads and
/// none changes. One is shared (behind an `Arc`) by all the streams of a file, so scan
/// workers that read the same mp4 hold it once: ~37 bytes per frame of the file.
pub struct VideoIndex {
    /// The file as named in errors (`ByteSource::describe`).
    file: String,
    source: Arc<dyn ByteSource>,
    path: String,
    codec: Codec,
    width: u32,
    height: u32,
    timescale: Timescale,
    /// Decode order.
    samples: Vec<Sample>,
    /// Indices into `samples` of the keyframes, ascending.
    keyframes: Vec<u32>,
    /// Presentation times in seconds, sorted, unique, non-negative.
    times_s: Vec<f64>,
    /// For `times_s[i]`, the index of its sample.
    sample_of: Vec<u32>,
}

impl std::fmt::Debug for VideoIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VideoIndex")
            .field("file", &self.file)
            .field("codec", &self.codec_name())
            .field("width", &self.width)
            .field("height", &self.height)
            .field("frames", &self.times_s.len())
            .field("keyframes", &self.keyframes.len())
            .finish_non_exhaustive()
    }
}

impl VideoIndex {
    /// Read the video track's index of the mp4 at `path` (the container's index only: no
    /// sample data is read, nothing is decoded).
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
        let codec = match vd.codec {
            VideoCodec::AV1 => Codec::Av1,
            VideoCodec::H264 => match details.and_then(|d| d.stsd.as_ref()).map(|s| &s.contents) {
                Some(re_mp4::StsdBoxContent::Avc1(avc1)) => Codec::H264(Box::new(avc1.clone())),
                _ => return Err(fail("H.264 track without its avcC parameter sets".into())),
            },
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
        if u32::try_from(vd.samples.num_elements()).is_err() {
            return Err(fail(format!(
                "{} samples, more than an mp4 track can index",
                vd.samples.num_elements()
            )));
        }

        let mut samples = Vec::with_capacity(vd.samples.num_elements());
        for (i, state) in vd.samples.iter().enumerate() {
            let Some(meta) = state.sample() else { continue };
            let VideoSource::Span(span) = meta.source else { continue };
            let end = span.start.saturating_add(span.len);
            if end > len {
                return Err(fail(format!(
                    "truncated video: sample {i} lies at bytes {}..{end}, past the end of the file ({len} bytes)",
                    span.start
                )));
            }
            let len = u32::try_from(span.len).map_err(|_| {
                fail(format!("sample {i} claims {} bytes, more than an mp4 sample holds", span.len))
            })?;
            samples.push(Sample {
                pts: meta.presentation_timestamp.0,
                offset: span.start,
                len,
                keyframe: meta.is_sync,
            });
        }
        drop(vd);
        // Samples before 0 are pre-roll cut by an edit list: never presented. (Indices fit in
        // u32: checked above.)
        let mut order: Vec<(i64, u32)> =
            samples.iter().enumerate().filter(|(_, s)| s.pts >= 0).map(|(i, s)| (s.pts, i as u32)).collect();
        order.sort_unstable();
        order.dedup_by_key(|&mut (p, _)| p);
        if order.is_empty() {
            return Err(fail("video stream has no frames".into()));
        }
        let keyframes: Vec<u32> =
            (0..samples.len() as u32).filter(|&i| samples[i as usize].keyframe).collect();
        if keyframes.is_empty() {
            return Err(fail("video stream has no keyframe".into()));
        }
        Ok(VideoIndex {
            times_s: order.iter().map(|&(p, _)| Time(p).into_secs(timescale)).collect(),
            sample_of: order.iter().map(|&(_, i)| i).collect(),
            file,
            source,
            path: path.to_owned(),
            codec,
            width,
            height,
            timescale,
            samples,
            keyframes,
        })
    }

    /// The codec's short name (`av1`, `h264`).
    pub fn codec_name(&self) -> &'static str {
        match self.codec {
            Codec::Av1 => "av1",
            Codec::H264(_) => "h264",
        }
    }

    /// The pts of frame `i` in presentation order.
    fn pts(&self, i: usize) -> i64 {
        self.samples[self.sample_of[i] as usize].pts
    }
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
    index: Arc<VideoIndex>,
    decoder: Box<dyn Decode>,
    cache: GopCache,
    gop_decodes: u64,
}

impl std::fmt::Debug for VideoStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VideoStream")
            .field("index", &self.index)
            .field("cached_gops", &self.cache.gops.len())
            .finish_non_exhaustive()
    }
}

impl VideoStream {
    /// Open the video track of the mp4 at `path` (see [`VideoIndex::open`]).
    pub fn open(source: Arc<dyn ByteSource>, path: &str) -> Result<Self, LoadError> {
        Self::new(Arc::new(VideoIndex::open(source, path)?))
    }

    /// A stream of its own (decoder and GOP cache) over a shared index.
    pub fn new(index: Arc<VideoIndex>) -> Result<Self, LoadError> {
        let decoder: Box<dyn Decode> = match &index.codec {
            Codec::Av1 => Box::new(av1::Av1::new().map_err(|e| LoadError::file(&index.file, e))?),
            Codec::H264(avc1) => {
                Box::new(h264::H264::new((**avc1).clone()).map_err(|e| LoadError::file(&index.file, e))?)
            }
        };
        Ok(VideoStream { index, decoder, cache: GopCache::default(), gop_decodes: 0 })
    }

    /// The index this stream reads, to share with other streams of the file.
    pub fn index(&self) -> &Arc<VideoIndex> {
        &self.index
    }

    pub fn width(&self) -> u32 {
        self.index.width
    }

    pub fn height(&self) -> u32 {
        self.index.height
    }

    /// The codec's short name (`av1`, `h264`).
    pub fn codec_name(&self) -> &str {
        self.index.codec_name()
    }

    /// The file as named in errors.
    pub fn file(&self) -> &str {
        &self.index.file
    }

    /// Presentation times (seconds) of every frame in the file, sorted ascending (from the
    /// container's index, no decoding needed).
    pub fn presentation_times_s(&self) -> &[f64] {
        &self.index.times_s
    }

    /// Presentation times of the keyframes (seconds), sorted ascending.
    pub fn keyframe_times_s(&self) -> Vec<f64> {
        let ix = &self.index;
        let mut times: Vec<f64> =
            ix.keyframes.iter().map(|&i| Time(ix.samples[i as usize].pts).into_secs(ix.timescale)).collect();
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
        self.frame(t_s, true)
    }

    /// The frame shown at `t_s`, as [`frame_at`](Self::frame_at), with only that frame of its
    /// GOP converted to RGB and kept: for a reader that wants one or two frames of a GOP (the
    /// scan's checks want each episode's first and last), converting the others took a fifth
    /// of a scan of short episodes, and kept up to [`CACHE_MAX_BYTES`] of pictures per stream.
    pub fn frame_alone_at(&mut self, t_s: f64) -> Result<VideoFrame, LoadError> {
        self.frame(t_s, false)
    }

    fn frame(&mut self, t_s: f64, whole_gop: bool) -> Result<VideoFrame, LoadError> {
        let index = Arc::clone(&self.index);
        let i = nearest_index(&index.times_s, t_s)
            .ok_or_else(|| LoadError::file(&index.file, format_args!("no frame near t = {t_s} s")))?;
        let target = index.pts(i);
        if let Some(frame) = self.cache.get(target) {
            return Ok(frame);
        }
        // The GOP holding the sample: from the last keyframe at or before it (the file's start
        // when there is none) to the next keyframe. An open GOP's leading pictures need the
        // GOP before as well: if the target does not come out, start one keyframe earlier.
        let sample = index.sample_of[i];
        let k = index.keyframes.partition_point(|&s| s <= sample);
        let end = index.keyframes.get(k).map_or(index.samples.len(), |&s| s as usize);
        for back in [1, 2] {
            let start = k.checked_sub(back).map_or(0, |ki| index.keyframes[ki] as usize);
            let gop =
                crate::guard::guarded(|| self.decode_gop(start..end, target, whole_gop)).map_err(|m| {
                    LoadError::file(&index.file, format!("the decoder gave up on this stream: {m}"))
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
            &index.file,
            format_args!("frame at {:.6} s (pts {target}) is listed but did not decode", index.times_s[i]),
        ))
    }

    /// Decode samples `range` (decode order), keeping `target` as RGB and, when `whole_gop`,
    /// the other frames within the cache budget in presentation order.
    fn decode_gop(&mut self, range: Range<usize>, target: i64, whole_gop: bool) -> Result<Gop, LoadError> {
        self.gop_decodes += 1;
        let index = &self.index;
        let data = index.read_samples(range.clone())?;
        let mut wanted: Vec<i64> = index.samples[range.clone()].iter().map(|s| s.pts).collect();
        wanted.sort_unstable();
        // The frames that fit the budget: the earliest ones, and the target.
        let frame_bytes = index.width as usize * index.height as usize * 3;
        let fit = if whole_gop { (CACHE_MAX_BYTES / frame_bytes.max(1)).max(1) } else { 0 };
        let keep = |pts: i64| pts == target || wanted.binary_search(&pts).is_ok_and(|i| i < fit);

        let (timescale, key_pts) = (index.timescale, index.samples[range.start].pts);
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
                let s = &index.samples[i];
                self.decoder.push(bytes, s.pts, s.keyframe, &mut store)
            })
            .and_then(|()| self.decoder.finish(&mut store));
        if let Err(e) = decoded {
            self.decoder.reset();
            return Err(LoadError::file(&index.file, e));
        }
        Ok(gop)
    }
}

impl VideoIndex {
    /// The bytes of samples `range`: one read when they lie together (the usual mp4 with one
    /// track), one read per sample otherwise.
    fn read_samples(&self, range: Range<usize>) -> Result<Vec<Vec<u8>>, LoadError> {
        let samples = &self.samples[range];
        let lo = samples.iter().map(|s| s.offset).min().unwrap_or(0);
        let hi = samples.iter().map(|s| s.bytes().end).max().unwrap_or(0);
        let total: u64 = samples.iter().map(|s| u64::from(s.len)).sum();
        if hi - lo > total.saturating_mul(2).saturating_add(1 << 20) {
            return samples.iter().map(|s| Ok(self.source.read_range(&self.path, s.bytes())?)).collect();
        }
        let block = self.source.read_range(&self.path, lo..hi)?;
        samples
            .iter()
            .map(|s| {
                let (a, b) = ((s.offset - lo) as usize, (s.bytes().end - lo) as usize);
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
