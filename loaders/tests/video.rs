//! Native mp4 decoding: AV1 LeRobot videos (v2.1 per-episode files and the v3.0 shared
//! file), an H.264 clip with B-frames generated for these tests (tests/data/README.md), bad
//! input, and the `sync` report.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use acego_loaders::bytes_source::LocalSource;
use acego_loaders::video::{SyncReport, VideoFrame, VideoStream, sync_report};
use acego_loaders::{ByteSource, LoadError, MemorySource};

const FPS: f64 = 30.0;
const V21_EP1: &str = "videos/chunk-000/observation.images.cam_high/episode_000001.mp4";
const V30_FILE: &str = "videos/observation.images.cam_high/chunk-000/file-000.mp4";
const CLIP: &str = "h264_bframes.mp4";
const CLIP_W: u32 = 64;
const CLIP_H: u32 = 48;
const CLIP_FRAMES: usize = 30;

fn lerobot_root() -> Option<PathBuf> {
    acego_testkit::shared_dataset("synthetic_bimanual_v21")?;
    acego_testkit::shared_dataset("synthetic_bimanual_v30")?.parent().map(Path::to_path_buf)
}

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

/// Mean absolute difference of two equally sized byte buffers.
fn mad(a: &[u8], b: &[u8]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(&x, &y)| (f64::from(x) - f64::from(y)).abs()).sum::<f64>() / a.len() as f64
}

fn variance(bytes: &[u8]) -> f64 {
    let n = bytes.len() as f64;
    let mean = bytes.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    bytes.iter().map(|&v| (f64::from(v) - mean).powi(2)).sum::<f64>() / n
}

fn assert_rgb_frame(f: &VideoFrame, w: u32, h: u32) {
    assert_eq!((f.width, f.height), (w, h));
    assert_eq!(f.rgb.len(), (w * h * 3) as usize);
}

fn assert_names(err: &LoadError, name: &str) {
    let msg = err.to_string();
    assert!(msg.contains(name), "error {msg:?} does not name {name:?}");
}

/// A small deterministic permutation (Fisher–Yates).
fn shuffled(n: usize, seed: u64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    let mut rng = acego_testkit::Rng(seed);
    for i in (1..n).rev() {
        order.swap(i, rng.below(i + 1));
    }
    order
}

// ---------------------------------------------------------------- AV1 (LeRobot)

#[test]
fn av1_v21_episode_frames() {
    let Some(root) = lerobot_root() else { return };
    let src: Arc<dyn ByteSource> = Arc::new(LocalSource::new(root.join("synthetic_bimanual_v21")));
    let mut v = VideoStream::open(src, V21_EP1).unwrap();
    assert_eq!(v.codec_name(), "av1");
    assert_eq!((v.width(), v.height()), (320, 240));

    let times = v.presentation_times_s().to_vec();
    assert_eq!(times.len(), 157);
    assert!(times[0].abs() < 1e-9);
    for (k, t) in times.iter().enumerate() {
        assert!((t - k as f64 / FPS).abs() < 1e-9, "frame {k} at {t}");
    }
    // GOP 2: every other frame is a keyframe.
    assert_eq!(v.keyframe_times_s().len(), 79);

    let f0 = v.frame_at(0.0).unwrap();
    let f100 = v.frame_at(100.0 / FPS).unwrap();
    for f in [&f0, &f100] {
        assert_rgb_frame(f, 320, 240);
        assert!(variance(&f.rgb) > 10.0, "frame is (nearly) uniform");
    }
    assert!(f0.pts_s.abs() < 1e-9);
    assert!((f100.pts_s - 100.0 / FPS).abs() < 1e-9);
    assert!(mad(&f0.rgb, &f100.rgb) > 10.0, "frames 0 and 100 look the same");

    // Nearest frame, from either side, and clamping past the ends.
    for t in [100.0 / FPS + 0.004, 100.0 / FPS - 0.004] {
        let f = v.frame_at(t).unwrap();
        assert!((f.pts_s - 100.0 / FPS).abs() < 1e-9, "t={t} gave {}", f.pts_s);
        assert_eq!(f.rgb, f100.rgb);
    }
    assert!((v.frame_at(100.0 / FPS + 0.02).unwrap().pts_s - 101.0 / FPS).abs() < 1e-9);
    assert!(v.frame_at(-3.0).unwrap().pts_s.abs() < 1e-9);
    assert!((v.frame_at(99.0).unwrap().pts_s - 156.0 / FPS).abs() < 1e-9);
    assert!(v.frame_at(f64::NAN).is_err());
}

#[test]
fn av1_memory_source_decodes_as_the_local_file() {
    let Some(root) = lerobot_root() else { return };
    let local = LocalSource::new(root.join("synthetic_bimanual_v21"));
    let mut mem = MemorySource::new();
    mem.insert(V21_EP1, local.read_all(V21_EP1).unwrap());

    let mut a = VideoStream::open(Arc::new(local), V21_EP1).unwrap();
    let mut b = VideoStream::open(Arc::new(mem), V21_EP1).unwrap();
    assert_eq!(b.file(), V21_EP1);
    assert_eq!(a.presentation_times_s(), b.presentation_times_s());
    for t in [0.0, 2.0, 5.2] {
        assert_eq!(a.frame_at(t).unwrap(), b.frame_at(t).unwrap());
    }
}

#[test]
fn av1_v30_shared_file_sync_and_content() {
    let Some(root) = lerobot_root() else { return };
    let v30 = Arc::new(LocalSource::new(root.join("synthetic_bimanual_v30")));
    let v21 = Arc::new(LocalSource::new(root.join("synthetic_bimanual_v21")));
    let mut shared = VideoStream::open(v30, V30_FILE).unwrap();
    let mut ep1 = VideoStream::open(v21, V21_EP1).unwrap();
    assert_eq!(shared.presentation_times_s().len(), 471);

    // Episode 1: from_timestamp 5.0, 157 rows at k/30.
    let rows: Vec<f64> = (0..157).map(|k| f64::from(k) / FPS).collect();
    let report = sync_report(shared.presentation_times_s(), &rows, 5.0);
    assert_eq!(report.offsets_s.len(), 157);
    assert!(report.max_abs_offset_s < 1.0 / (2.0 * FPS), "max offset {}", report.max_abs_offset_s);
    assert!(report.max_abs_offset_s < 1e-6, "frames should sit exactly on the rows");
    // The same rows against the wrong offset are caught.
    let wrong = sync_report(shared.presentation_times_s(), &rows, 5.0 + 0.5 / FPS);
    assert!(wrong.max_abs_offset_s >= 0.5 / FPS - 1e-9);

    // The v3.0 file holds the same content as v2.1 episode 1, encoded separately: measured
    // mean abs difference 1.6..2.4 between the same frames, >= 20 between neighbouring
    // frames. The bound 5.0 sits between with margin either way.
    const SAME: f64 = 5.0;
    let a = shared.frame_at(5.0 + 100.0 / FPS).unwrap();
    assert!((a.pts_s - (5.0 + 100.0 / FPS)).abs() < 1e-9);
    assert_rgb_frame(&a, 320, 240);
    let b = ep1.frame_at(100.0 / FPS).unwrap();
    let d_same = mad(&a.rgb, &b.rgb);
    assert!(d_same < SAME, "same frame differs by {d_same}");
    for other in [99.0, 101.0, 0.0] {
        let c = ep1.frame_at(other / FPS).unwrap();
        let d = mad(&a.rgb, &c.rgb);
        assert!(d > SAME, "frame {other} is within {d} of frame 100: the bound does not discriminate");
    }
    // And every frame of the episode, not just one.
    for k in 0..157 {
        let a = shared.frame_at(5.0 + f64::from(k) / FPS).unwrap();
        let b = ep1.frame_at(f64::from(k) / FPS).unwrap();
        let d = mad(&a.rgb, &b.rgb);
        assert!(d < SAME, "frame {k}: v3.0 and v2.1 differ by {d}");
    }
}

/// The 640x480 AV1 clip's pattern (tests/data/README.md) in RGB, BT.601 limited range:
/// luma `20 + 6n` above row 240, `16 + (x + 4n) mod 220` below; chroma planes (half size)
/// `cb = 128 + (xc - 320) / 8`, `cr = 128 + (yc - 240) / 8`.
fn av1_clip_expected(n: usize, x: usize, y: usize) -> [f64; 3] {
    let luma = if y < 240 { 20.0 + 6.0 * n as f64 } else { 16.0 + ((x + 4 * n) % 220) as f64 };
    let (cb, cr) = (128.0 + ((x / 2) as f64 - 320.0) / 8.0, 128.0 + ((y / 2) as f64 - 240.0) / 8.0);
    let (l, u, v) =
        ((luma - 16.0) * 255.0 / 219.0, (cb - 128.0) * 255.0 / 224.0, (cr - 128.0) * 255.0 / 224.0);
    [l + 1.402 * v, l - 0.344136 * u - 0.714136 * v, l + 1.772 * u].map(|c| c.clamp(0.0, 255.0))
}

fn av1_clip_error(f: &VideoFrame, n: usize) -> f64 {
    let w = f.width as usize;
    let mut sum = 0.0;
    for (i, px) in f.rgb.chunks_exact(3).enumerate() {
        let e = av1_clip_expected(n, i % w, i / w);
        sum += px.iter().zip(e).map(|(&v, e)| (f64::from(v) - e).abs()).sum::<f64>();
    }
    sum / f.rgb.len() as f64
}

#[test]
fn av1_640x480_clip_matches_its_pattern() {
    let mut v = VideoStream::open(Arc::new(LocalSource::new(data_dir())), "av1_640x480.mp4").unwrap();
    assert_eq!((v.codec_name(), v.width(), v.height()), ("av1", 640, 480));
    let times = v.presentation_times_s().to_vec();
    assert_eq!(times.len(), 30);
    assert_eq!(v.keyframe_times_s().len(), 15, "GOP 2 as LeRobot writes it");
    for n in [0, 1, 14, 29] {
        let f = v.frame_at(times[n]).unwrap();
        assert_rgb_frame(&f, 640, 480);
        assert!((f.pts_s - n as f64 / FPS).abs() < 1e-9);
        let e = av1_clip_error(&f, n);
        // Measured 0.4..0.9 from the pattern, 4.7..8.1 from the neighbour.
        assert!(e < 1.5, "frame {n} is {e} from its pattern");
        // The pattern tells frames apart: a neighbour's is far off.
        let other = if n == 0 { 1 } else { n - 1 };
        assert!(av1_clip_error(&f, other) > 3.0, "frame {n} also matches frame {other}");
    }
}

// ---------------------------------------------------------------- H.264 with B-frames

/// The clip's pattern (tests/data/README.md): luma `20 + 7n` in the top half; in the bottom
/// half `16 + (4x + 8n) mod 200`; chroma neutral. Expected RGB (BT.601 limited range) of
/// pixel (x, y) in frame n.
fn clip_expected_gray(n: usize, x: usize, y: usize) -> f64 {
    let luma = if y < 24 { 20 + 7 * n } else { 16 + (4 * x + 8 * n) % 200 };
    (luma as f64 - 16.0) * 255.0 / 219.0
}

/// Which frame number the top half's brightness says this is.
fn clip_frame_number(f: &VideoFrame) -> f64 {
    let top = &f.rgb[..(f.width * 24 * 3) as usize];
    let mean = top.iter().map(|&v| f64::from(v)).sum::<f64>() / top.len() as f64;
    (mean * 219.0 / 255.0 + 16.0 - 20.0) / 7.0
}

fn clip_pattern_error(f: &VideoFrame, n: usize) -> f64 {
    let w = f.width as usize;
    let mut sum = 0.0;
    for (i, px) in f.rgb.chunks_exact(3).enumerate() {
        let e = clip_expected_gray(n, i % w, i / w);
        sum += px.iter().map(|&v| (f64::from(v) - e).abs()).sum::<f64>();
    }
    sum / f.rgb.len() as f64
}

fn open_clip() -> VideoStream {
    VideoStream::open(Arc::new(LocalSource::new(data_dir())), CLIP).unwrap()
}

#[test]
fn h264_bframes_in_order() {
    let mut v = open_clip();
    assert_eq!(v.codec_name(), "h264");
    assert_eq!((v.width(), v.height()), (CLIP_W, CLIP_H));
    let times = v.presentation_times_s().to_vec();
    assert_eq!(times.len(), CLIP_FRAMES);
    for (k, t) in times.iter().enumerate() {
        assert!((t - k as f64 / FPS).abs() < 1e-9, "frame {k} at {t}");
    }
    // -g 10: keyframes at 0, 10, 20.
    let keys = v.keyframe_times_s();
    assert_eq!(keys.len(), 3);
    for (key, k) in keys.iter().zip([0.0, 10.0, 20.0]) {
        assert!((key - k / FPS).abs() < 1e-9);
    }

    for (n, &t) in times.iter().enumerate() {
        let f = v.frame_at(t).unwrap();
        assert_rgb_frame(&f, CLIP_W, CLIP_H);
        assert_eq!(f.pts_s, t, "asked for frame {n}");
        let got = clip_frame_number(&f);
        assert!((got - n as f64).abs() < 0.3, "frame {n} shows frame number {got}");
        let e = clip_pattern_error(&f, n);
        assert!(e < 3.0, "frame {n} is {e} from its pattern");
        // The pattern discriminates: a neighbour's pattern is far off.
        let other = if n == 0 { 1 } else { n - 1 };
        assert!(clip_pattern_error(&f, other) > 6.0);
    }
}

#[test]
fn h264_bframes_random_order_matches_in_order() {
    let mut v = open_clip();
    let times = v.presentation_times_s().to_vec();
    let in_order: Vec<VideoFrame> = times.iter().map(|&t| v.frame_at(t).unwrap()).collect();

    // A fresh stream per request: every frame is a seek + decode from its keyframe, no cache.
    for &n in &shuffled(CLIP_FRAMES, 7) {
        let f = open_clip().frame_at(times[n]).unwrap();
        assert_eq!(f, in_order[n], "frame {n} decoded alone differs");
    }
    // One stream, random order (seeks back and forth, cache hits and evictions), twice over.
    let mut w = open_clip();
    for seed in [1, 2] {
        for &n in &shuffled(CLIP_FRAMES, seed) {
            assert_eq!(w.frame_at(times[n]).unwrap(), in_order[n], "frame {n} (seed {seed})");
        }
    }
    // Stepping backwards.
    let mut b = open_clip();
    for n in (0..CLIP_FRAMES).rev() {
        assert_eq!(b.frame_at(times[n]).unwrap(), in_order[n], "frame {n} stepping back");
    }
}

#[test]
fn gop_cache_decodes_each_gop_once() {
    let mut v = open_clip();
    let times = v.presentation_times_s().to_vec();
    for &t in &times {
        v.frame_at(t).unwrap();
    }
    assert_eq!(v.gop_decodes(), 3, "30 frames in 3 GOPs");
    // All 3 GOPs fit in the cache: going back costs nothing.
    v.frame_at(times[5]).unwrap();
    v.frame_at(times[25]).unwrap();
    assert_eq!(v.gop_decodes(), 3);

    let Some(root) = lerobot_root() else { return };
    let mut v =
        VideoStream::open(Arc::new(LocalSource::new(root.join("synthetic_bimanual_v21"))), V21_EP1).unwrap();
    let times = v.presentation_times_s().to_vec();
    for &t in &times {
        v.frame_at(t).unwrap();
    }
    assert_eq!(v.gop_decodes(), 79, "157 frames in 79 GOPs of 2");
    // The last 4 GOPs are kept, older ones were evicted.
    v.frame_at(times[150]).unwrap();
    assert_eq!(v.gop_decodes(), 79);
    v.frame_at(times[0]).unwrap();
    assert_eq!(v.gop_decodes(), 80);
}

/// `frame_alone_at` gives the frame `frame_at` gives (B-frames too) and keeps that frame
/// alone: another frame of its GOP decodes the GOP again, the same frame does not.
#[test]
fn a_frame_alone_is_the_frame_and_keeps_no_other() {
    let (mut whole, mut alone) = (open_clip(), open_clip());
    let times = whole.presentation_times_s().to_vec();
    // GOPs start at frames 0, 10 and 20: 0 and 9 share one, 14 and 10 another.
    for n in [0, 14, 29, 9, 10] {
        assert_eq!(alone.frame_alone_at(times[n]).unwrap(), whole.frame_at(times[n]).unwrap(), "frame {n}");
    }
    assert_eq!(whole.gop_decodes(), 3, "frames 9 and 10 came from the GOPs kept whole");
    assert_eq!(alone.gop_decodes(), 5, "frames 9 and 10 decoded their GOPs again");
    alone.frame_alone_at(times[29]).unwrap();
    alone.frame_at(times[10]).unwrap();
    assert_eq!(alone.gop_decodes(), 5, "frames asked for before are kept");
}

#[test]
fn h264_bframes_match_ffmpeg_cli_pngs() {
    let mut v = open_clip();
    // Frame 0 is the I-frame, 14 a B-frame, 29 a P-frame (see tests/data/README.md).
    for n in [0_usize, 14, 29] {
        let png = image::open(data_dir().join(format!("h264_bframes_frame{n:02}.png"))).unwrap().to_rgb8();
        assert_eq!(png.dimensions(), (CLIP_W, CLIP_H));
        let f = v.frame_at(n as f64 / FPS).unwrap();
        let max = f.rgb.iter().zip(png.as_raw()).map(|(&a, &b)| a.abs_diff(b)).max().unwrap_or(0);
        assert!(max <= 2, "frame {n}: up to {max} from ffmpeg's PNG");
        // And not merely similar to any frame: the neighbours are far from this PNG.
        let other = v.frame_at((if n == 0 { 1 } else { n - 1 }) as f64 / FPS).unwrap();
        assert!(mad(&other.rgb, png.as_raw()) > 5.0);
    }
}

// ---------------------------------------------------------------- bad input

#[test]
fn missing_file_is_an_error_naming_it() {
    let err = VideoStream::open(Arc::new(LocalSource::new(data_dir())), "no_such_video.mp4").unwrap_err();
    assert_names(&err, "no_such_video.mp4");
    let err = VideoStream::open(Arc::new(MemorySource::new()), "videos/missing.mp4").unwrap_err();
    assert_names(&err, "videos/missing.mp4");
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("acego-video-test-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn truncated_mp4_is_an_error_naming_it() {
    let Some(root) = lerobot_root() else { return };
    let dir = temp_dir("truncated");
    // v2.1 has its index (moov) at the end, v3.0 at the start: both must fail cleanly.
    let cases = [
        (root.join("synthetic_bimanual_v21").join(V21_EP1), "cut_v21.mp4"),
        (root.join("synthetic_bimanual_v30").join(V30_FILE), "cut_v30.mp4"),
    ];
    for (full, name) in cases {
        let bytes = std::fs::read(&full).unwrap();
        std::fs::write(dir.join(name), &bytes[..bytes.len() * 3 / 10]).unwrap();
        let err = VideoStream::open(Arc::new(LocalSource::new(&dir)), name).unwrap_err();
        assert_names(&err, name);
        // From memory too.
        let mut mem = MemorySource::new();
        mem.insert(name, bytes[..bytes.len() * 3 / 10].to_vec());
        assert_names(&VideoStream::open(Arc::new(mem), name).unwrap_err(), name);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn garbage_and_audio_only_are_errors_naming_them() {
    let dir = temp_dir("garbage");
    let mut rng = acego_testkit::Rng(12345);
    let garbage: Vec<u8> = (0..100_000).map(|_| (rng.next_u64() >> 56) as u8).collect();
    std::fs::write(dir.join("garbage.mp4"), &garbage).unwrap();
    std::fs::write(dir.join("empty.mp4"), b"").unwrap();
    // Garbage after a valid mp4 header box.
    let mut fake = b"\0\0\0\x20ftypisom\0\0\x02\0isomiso2avc1mp41".to_vec();
    fake.extend_from_slice(&garbage[..5000]);
    std::fs::write(dir.join("fake_header.mp4"), &fake).unwrap();
    let local: Arc<dyn ByteSource> = Arc::new(LocalSource::new(&dir));
    for name in ["garbage.mp4", "empty.mp4", "fake_header.mp4"] {
        assert_names(&VideoStream::open(local.clone(), name).unwrap_err(), name);
    }
    std::fs::remove_dir_all(&dir).unwrap();

    let err = VideoStream::open(Arc::new(LocalSource::new(data_dir())), "audio_only.mp4").unwrap_err();
    assert_names(&err, "audio_only.mp4");
    assert!(err.to_string().contains("no video stream"), "{err}");
}

// ---------------------------------------------------------------- sync report

#[test]
fn sync_report_hand_computed() {
    let pts = [0.0, 0.0333, 0.0667];
    let r = sync_report(&pts, &[0.001, 0.04, 0.06], 0.0);
    // 0.001 → 0 (−0.001); 0.04 → 0.0333 (−0.0067); 0.06 → 0.0667 (+0.0067).
    let expected = [-0.001, -0.0067, 0.0067];
    assert_eq!(r.offsets_s.len(), 3);
    for (o, e) in r.offsets_s.iter().zip(expected) {
        assert!((o - e).abs() < 1e-12, "{o} vs {e}");
    }
    assert!((r.max_abs_offset_s - 0.0067).abs() < 1e-12);

    // With an episode offset: 1.0 + 0.02 = 1.02 is nearer 1.0333 (+0.0133) than 1.0.
    let r = sync_report(&[1.0, 1.0333], &[0.02, -0.5], 1.0);
    assert!((r.offsets_s[0] - 0.0133).abs() < 1e-12);
    // Before the first frame: offset to the first (+0.5).
    assert!((r.offsets_s[1] - 0.5).abs() < 1e-12);
    assert!((r.max_abs_offset_s - 0.5).abs() < 1e-12);

    assert_eq!(sync_report(&pts, &[], 0.0), SyncReport { offsets_s: vec![], max_abs_offset_s: 0.0 });
    let none = sync_report(&[], &[0.0], 0.0);
    assert!(none.max_abs_offset_s.is_infinite());
}

/// Decode speed of the v3.0 file (471 AV1 frames, 320x240) through `frame_at`, RGB included.
/// Run with `cargo test -p acego-loaders --test video -- --ignored --nocapture`.
#[test]
#[ignore = "timing, not a check"]
fn decode_speed() {
    let Some(root) = lerobot_root() else { return };
    let src: Arc<dyn ByteSource> = Arc::new(LocalSource::new(root.join("synthetic_bimanual_v30")));
    for pass in 0..3 {
        let start = std::time::Instant::now();
        let mut v = VideoStream::open(src.clone(), V30_FILE).unwrap();
        let times = v.presentation_times_s().to_vec();
        for &t in &times {
            v.frame_at(t).unwrap();
        }
        let s = start.elapsed().as_secs_f64();
        println!(
            "pass {pass}: {} frames in {s:.3} s = {:.0} fps (open included)",
            times.len(),
            times.len() as f64 / s
        );
    }
}

#[test]
fn video_stream_is_send() {
    // A GUI can decode on a worker thread.
    fn assert_send<T: Send>() {}
    assert_send::<VideoStream>();
}

/// Inputs the `mp4` fuzz target found (`tests/data/fuzz/`): each ends in an error naming the
/// file, never a hang.
#[test]
fn fuzz_finds_end_in_errors() {
    let dir = data_dir().join("fuzz");
    for (name, needle) in
        [("moov_child_size_zero.mp4", "loop"), ("empty_sample_table.mp4", "demuxer gave up")]
    {
        let err = VideoStream::open(Arc::new(LocalSource::new(&dir)), name).unwrap_err();
        assert_names(&err, name);
        assert!(err.to_string().contains(needle), "{err}");
    }
}
