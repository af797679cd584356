//! Camera frames from mp4 video, decoded natively with ffmpeg.
//!
//! # Why ffmpeg-next
//!
//! LeRobot datasets store cameras as AV1 (sometimes H.264) mp4. Natively we link the system's
//! libav* (Debian's 5.1, built with libdav1d) through `ffmpeg-next`: AV1 and H.264 both decode
//! and, by our measurements, AV1 640x480 decodes at ~400 fps against ~270 fps for re_video's
//! pure-Rust path. The web build will use the browser's own decoder instead, so nothing of
//! ffmpeg shows in this module's public API: callers see [`VideoStream`], [`VideoFrame`] (plain
//! RGB8 bytes) and seconds as `f64`.
//!
//! # Timing
//!
//! Every time is on the file's own timeline: packet/frame pts times the stream's time base,
//! in seconds, not shifted by the stream's start time. Frames are found by their decoded pts
//! (ffmpeg's `best_effort_timestamp`), never by counting frames, so B-frame reordering (H.264)
//! cannot shift a frame by one.
//!
//! The first [`VideoStream::open`] sets ffmpeg's process-wide log level to `fatal`: every
//! problem ffmpeg would print (e.g. "moov atom not found") comes back as a [`LoadError`]
//! naming the file instead.

use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};
use std::sync::Once;
use std::sync::atomic::{AtomicU64, Ordering};

use ffmpeg_next as ffmpeg;
use ffmpeg_next::codec::threading;
use ffmpeg_next::format::Pixel;
use ffmpeg_next::software::scaling;

use crate::bytes_source::ByteSource;
use crate::error::LoadError;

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

/// One video stream of an mp4 (or anything else libavformat opens), with random access to
/// frames by presentation time.
///
/// # GOP cache
///
/// [`frame_at`](Self::frame_at) seeks to the keyframe at or before the wanted frame and
/// decodes forward to the next keyframe, converting every frame of that GOP to RGB. The RGB
/// frames of the last [`CACHE_MAX_GOPS`] decoded GOPs are kept, keyed by their keyframe's pts,
/// within a budget of [`CACHE_MAX_BYTES`]; the least recently used GOP goes first, and the GOP
/// just decoded is always kept. When a single GOP would not fit in the budget, its frames are
/// kept in decode order while they fit, plus the requested frame; a later request for a frame
/// that was left out decodes the GOP again. So stepping frame by frame inside a GOP, or back
/// and forth across a few GOPs, decodes each GOP once.
pub struct VideoStream {
    /// The file as named in errors (`ByteSource::describe`).
    file: String,
    opened_path: PathBuf,
    input: ffmpeg::format::context::Input,
    decoder: ffmpeg::decoder::Video,
    stream_index: usize,
    time_base: (i64, i64),
    width: u32,
    height: u32,
    codec_name: String,
    /// Packet pts (time-base units), sorted, unique, non-negative.
    pts: Vec<i64>,
    /// `pts` in seconds.
    times_s: Vec<f64>,
    /// Pts of keyframe packets, sorted, unique.
    keyframes: Vec<i64>,
    cache: GopCache,
    gop_decodes: u64,
    /// Declared last so the file is removed only after `input` has closed it.
    _temp: Option<TempFile>,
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
    /// Open the best video stream of `path` and index its frames (demuxing only, no
    /// decoding). A local file is opened in place; other sources are copied to a temporary
    /// file, removed when the stream is dropped.
    pub fn open(source: &dyn ByteSource, path: &str) -> Result<Self, LoadError> {
        init_ffmpeg();
        let file = source.describe(path);
        let local = Path::new(&file);
        let is_local = local.is_absolute()
            && std::fs::metadata(local).is_ok_and(|m| m.is_file() && source.len(path).ok() == Some(m.len()));
        let (open_path, temp) = if is_local {
            (local.to_path_buf(), None)
        } else {
            let bytes = source.read_all(path)?;
            let temp = TempFile::write(path, &bytes).map_err(|e| {
                LoadError::file(&file, format_args!("cannot write a temporary copy for ffmpeg: {e}"))
            })?;
            (temp.0.clone(), Some(temp))
        };
        let err = |what: &str, e: ffmpeg::Error| LoadError::file(&file, format_args!("{what}: {e}"));

        let mut input = ffmpeg::format::input(&open_path).map_err(|e| err("not a readable video file", e))?;
        let stream = input
            .streams()
            .best(ffmpeg::media::Type::Video)
            .ok_or_else(|| LoadError::file(&file, "no video stream"))?;
        let stream_index = stream.index();
        let tb = stream.time_base();
        if tb.numerator() <= 0 || tb.denominator() <= 0 {
            return Err(LoadError::file(&file, format_args!("invalid time base {tb}")));
        }
        let time_base = (i64::from(tb.numerator()), i64::from(tb.denominator()));
        let indexed_frames = stream.frames();
        let mut ctx = ffmpeg::codec::context::Context::from_parameters(stream.parameters())
            .map_err(|e| err("unreadable codec parameters", e))?;
        let codec_name = ctx.id().name().to_owned();
        ctx.set_threading(threading::Config::kind(threading::Type::Frame));
        let decoder =
            ctx.decoder().video().map_err(|e| err(&format!("cannot open a {codec_name} decoder"), e))?;
        let (width, height) = (decoder.width(), decoder.height());
        if width == 0 || height == 0 {
            return Err(LoadError::file(&file, format_args!("video stream has size {width}x{height}")));
        }

        let (pts, keyframes) =
            demux_index(&mut input, stream_index).map_err(|e| err("corrupt video data", e))?;
        if pts.is_empty() {
            return Err(LoadError::file(&file, "video stream has no frames"));
        }
        if indexed_frames > 0 && (pts.len() as i64) < indexed_frames {
            return Err(LoadError::file(
                &file,
                format_args!(
                    "truncated video: the index lists {indexed_frames} frames but only {} could be read",
                    pts.len()
                ),
            ));
        }
        let times_s = pts.iter().map(|&p| ticks_to_s(p, time_base)).collect();
        Ok(VideoStream {
            file,
            opened_path: open_path,
            input,
            decoder,
            stream_index,
            time_base,
            width,
            height,
            codec_name,
            pts,
            times_s,
            keyframes,
            cache: GopCache::default(),
            gop_decodes: 0,
            _temp: temp,
        })
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// The codec's short name as ffmpeg spells it (`av1`, `h264`, ...).
    pub fn codec_name(&self) -> &str {
        &self.codec_name
    }

    /// The file as named in errors.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The filesystem path ffmpeg reads: the local file itself, or the temporary copy
    /// (removed when the stream is dropped).
    pub fn opened_path(&self) -> &Path {
        &self.opened_path
    }

    /// Presentation times (seconds) of every frame in the file, sorted ascending (from
    /// demuxed packet pts * time_base, no decoding needed).
    pub fn presentation_times_s(&self) -> &[f64] {
        &self.times_s
    }

    /// Presentation times of the keyframes (seconds), sorted ascending.
    pub fn keyframe_times_s(&self) -> Vec<f64> {
        self.keyframes.iter().map(|&p| ticks_to_s(p, self.time_base)).collect()
    }

    /// How many times a GOP has been decoded so far (cache misses; for tests and profiling).
    pub fn gop_decodes(&self) -> u64 {
        self.gop_decodes
    }

    /// Decode the frame whose presentation time is nearest to `t_s` (seconds, file
    /// timeline). Seeks to the keyframe at or before it and decodes forward; frames are
    /// matched by their decoded pts, so B-frame reordering is handled. See the type's docs
    /// for the GOP cache.
    pub fn frame_at(&mut self, t_s: f64) -> Result<VideoFrame, LoadError> {
        let i = nearest_index(&self.times_s, t_s)
            .ok_or_else(|| LoadError::file(&self.file, format_args!("no frame near t = {t_s} s")))?;
        let target = self.pts[i];
        if let Some(frame) = self.cache.get(target) {
            return Ok(frame);
        }
        // The GOP holding `target`: the last keyframe at or before it. If decoding from
        // there does not produce `target` (a seek that landed late, an open GOP), start one
        // keyframe earlier, down to the start of the file.
        let mut k = self.keyframes.partition_point(|&p| p <= target).checked_sub(1);
        let end = self.keyframes.get(k.map_or(0, |ki| ki + 1)).copied().unwrap_or(i64::MAX);
        loop {
            let gop = self.decode_gop(k, end, target)?;
            if let Some(frame) = gop.frames.get(&target).cloned() {
                self.cache.insert(gop);
                return Ok(frame);
            }
            let started_late = gop.first_decoded.is_none_or(|p| p > target);
            match k {
                Some(ki) if started_late => k = ki.checked_sub(1),
                _ => {
                    return Err(LoadError::file(
                        &self.file,
                        format_args!(
                            "frame at {:.6} s (pts {target}) is listed but did not decode",
                            self.times_s[i]
                        ),
                    ));
                }
            }
        }
    }

    /// Seek to keyframe `k` (or the file start for `None`) and decode up to pts `end`
    /// (exclusive), keeping the frames in `[keyframe, end)` as RGB within the cache budget,
    /// and always `target`.
    fn decode_gop(&mut self, k: Option<usize>, end: i64, target: i64) -> Result<Gop, LoadError> {
        let file = self.file.clone();
        let err = |what: &str, e: ffmpeg::Error| LoadError::file(&file, format_args!("{what}: {e}"));
        let start = k.map_or(i64::MIN, |ki| self.keyframes[ki]);
        let key_pts = k.map_or_else(|| self.pts[0], |ki| self.keyframes[ki]);
        // Frames this GOP should produce: once all are in, decoding stops.
        let expected = self.pts.partition_point(|&p| p < end) - self.pts.partition_point(|&p| p < start);

        match k {
            // Seek in AV_TIME_BASE (µs), rounded up so that ffmpeg's rescale back to the
            // stream's time base does not land one tick before the keyframe.
            Some(_) => {
                let us = ceil_div_i128(
                    i128::from(start) * i128::from(self.time_base.0) * 1_000_000,
                    i128::from(self.time_base.1),
                );
                let us = i64::try_from(us).unwrap_or(i64::MAX);
                self.input.seek(us, ..us).map_err(|e| err("seek failed", e))?;
            }
            // Backward from 0: the first keyframe, or the first sample when none is before 0.
            None => self.input.seek(0, ..0).map_err(|e| err("seek to start failed", e))?,
        }
        self.decoder.flush();

        self.gop_decodes += 1;
        let mut gop = Gop { key_pts, frames: BTreeMap::new(), bytes: 0, first_decoded: None };
        let mut seen = 0;
        let mut scaler: Option<(ScalerKey, scaling::Context)> = None;
        let mut decoded = ffmpeg::frame::Video::empty();
        let mut packet = ffmpeg::Packet::empty();
        let mut at_eof = false;
        loop {
            // Drain every frame the decoder has ready.
            loop {
                match self.decoder.receive_frame(&mut decoded) {
                    Ok(()) => {}
                    Err(ffmpeg::Error::Eof | ffmpeg::Error::Other { errno: ffmpeg::error::EAGAIN }) => break,
                    Err(e) => return Err(err("corrupt video data", e)),
                }
                let Some(pts) = decoded.timestamp().or_else(|| decoded.pts()) else { continue };
                gop.first_decoded.get_or_insert(pts);
                if pts >= end {
                    return Ok(gop);
                }
                if pts < start {
                    continue;
                }
                seen += 1;
                let frame_bytes = decoded.width() as usize * decoded.height() as usize * 3;
                if pts == target || gop.bytes + frame_bytes <= CACHE_MAX_BYTES {
                    let frame = self.to_rgb(&decoded, pts, &mut scaler)?;
                    gop.bytes += frame.rgb.len();
                    gop.frames.insert(pts, frame);
                }
                let budget_full = gop.bytes + frame_bytes > CACHE_MAX_BYTES;
                if seen >= expected || (budget_full && gop.frames.contains_key(&target)) {
                    return Ok(gop);
                }
            }
            if at_eof {
                return Ok(gop);
            }
            match packet.read(&mut self.input) {
                Ok(()) => {
                    if packet.stream() == self.stream_index {
                        self.decoder.send_packet(&packet).map_err(|e| err("corrupt video data", e))?;
                    }
                }
                Err(ffmpeg::Error::Eof) => {
                    // A decoder already at EOF refuses a second one; nothing more to drain then.
                    let _ = self.decoder.send_eof();
                    at_eof = true;
                }
                Err(e) => return Err(err("corrupt video data", e)),
            }
        }
    }

    /// Convert a decoded frame to packed RGB8 with ffmpeg's software scaler (same size).
    fn to_rgb(
        &self,
        decoded: &ffmpeg::frame::Video,
        pts: i64,
        scaler: &mut Option<(ScalerKey, scaling::Context)>,
    ) -> Result<VideoFrame, LoadError> {
        let err = |e: ffmpeg::Error| LoadError::file(&self.file, format_args!("RGB conversion failed: {e}"));
        let (w, h) = (decoded.width(), decoded.height());
        let key = (decoded.format(), w, h);
        if scaler.as_ref().is_none_or(|(k, _)| *k != key) {
            let ctx = scaling::Context::get(key.0, w, h, Pixel::RGB24, w, h, scaling::Flags::BICUBIC)
                .map_err(err)?;
            *scaler = Some((key, ctx));
        }
        let Some((_, ctx)) = scaler.as_mut() else { unreachable!("scaler was just set") };
        let mut out = ffmpeg::frame::Video::empty();
        ctx.run(decoded, &mut out).map_err(err)?;
        let row = w as usize * 3;
        let stride = out.stride(0);
        let data = out.data(0);
        let mut rgb = Vec::with_capacity(row * h as usize);
        for y in 0..h as usize {
            rgb.extend_from_slice(&data[y * stride..y * stride + row]);
        }
        Ok(VideoFrame { width: w, height: h, rgb, pts_s: ticks_to_s(pts, self.time_base) })
    }
}

type ScalerKey = (Pixel, u32, u32);

/// Read every packet of the stream: sorted unique non-negative pts, and the keyframes' pts.
fn demux_index(
    input: &mut ffmpeg::format::context::Input,
    stream_index: usize,
) -> Result<(Vec<i64>, Vec<i64>), ffmpeg::Error> {
    let mut pts = Vec::new();
    let mut keyframes = Vec::new();
    let mut packet = ffmpeg::Packet::empty();
    loop {
        match packet.read(input) {
            Ok(()) => {}
            Err(ffmpeg::Error::Eof) => break,
            Err(e) => return Err(e),
        }
        if packet.stream() != stream_index {
            continue;
        }
        // Packets before 0 are pre-roll cut by an edit list: never presented.
        let Some(p) = packet.pts().filter(|&p| p >= 0) else { continue };
        pts.push(p);
        if packet.is_key() {
            keyframes.push(p);
        }
    }
    pts.sort_unstable();
    pts.dedup();
    keyframes.sort_unstable();
    keyframes.dedup();
    Ok((pts, keyframes))
}

fn ticks_to_s(pts: i64, (num, den): (i64, i64)) -> f64 {
    (i128::from(pts) * i128::from(num)) as f64 / den as f64
}

fn ceil_div_i128(a: i128, b: i128) -> i128 {
    let q = a / b;
    if (a % b != 0) && ((a < 0) == (b < 0)) { q + 1 } else { q }
}

fn init_ffmpeg() {
    static INIT: Once = Once::new();
    INIT.call_once(|| {
        // Registration cannot fail with libav* ≥ 5; a failure would surface at open anyway.
        let _ = ffmpeg::init();
        ffmpeg::util::log::set_level(ffmpeg::util::log::Level::Fatal);
    });
}

/// The decoded RGB frames of one GOP.
#[derive(Debug)]
struct Gop {
    key_pts: i64,
    frames: BTreeMap<i64, VideoFrame>,
    bytes: usize,
    /// Pts of the first frame the decoder produced after the seek (to detect a late seek).
    first_decoded: Option<i64>,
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

/// A temporary copy of a non-local video, removed on drop.
#[derive(Debug)]
struct TempFile(PathBuf);

impl TempFile {
    fn write(name: &str, bytes: &[u8]) -> std::io::Result<Self> {
        use std::io::Write;
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        // Keep the extension: it helps libavformat's probing.
        let ext =
            Path::new(name).extension().and_then(|e| e.to_str()).filter(|e| e.len() <= 8).unwrap_or("bin");
        let nanos =
            std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
        let path = std::env::temp_dir().join(format!(
            "acego-video-{}-{}-{nanos}.{ext}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let mut f = std::fs::OpenOptions::new().write(true).create_new(true).open(&path)?;
        let temp = TempFile(path);
        f.write_all(bytes)?;
        f.flush()?;
        Ok(temp)
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}
