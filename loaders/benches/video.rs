//! Video decode throughput through `VideoStream::frame_at` (every frame, RGB included, open
//! included), next to the `ffmpeg` executable decoding the same file to RGB when one is on the
//! PATH (libdav1d with assembly: the fast peer). Prints frames/s, best of 3.
//!
//! `cargo bench -p acego-loaders --bench video`

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use acego_loaders::bytes_source::LocalSource;
use acego_loaders::video::VideoStream;

fn best_of_3(mut run: impl FnMut() -> usize) -> (usize, f64) {
    let mut best = f64::INFINITY;
    let mut frames = 0;
    for _ in 0..3 {
        let t = Instant::now();
        frames = run();
        best = best.min(t.elapsed().as_secs_f64());
    }
    (frames, best)
}

fn ours(dir: &Path, file: &str) -> (usize, f64) {
    let source = Arc::new(LocalSource::new(dir));
    best_of_3(|| {
        let mut v = VideoStream::open(source.clone(), file).expect("open");
        let times = v.presentation_times_s().to_vec();
        for &t in &times {
            std::hint::black_box(v.frame_at(t).expect("decode"));
        }
        times.len()
    })
}

/// `ffmpeg -threads N` decoding to RGB24 and discarding it; `None` without an ffmpeg.
fn ffmpeg(path: &Path, frames: usize, threads: &str) -> Option<f64> {
    let run = || {
        std::process::Command::new("ffmpeg")
            .args(["-v", "error", "-threads", threads, "-i"])
            .arg(path)
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24", "-y", "/dev/null"])
            .status()
            .is_ok_and(|s| s.success())
    };
    run().then(|| best_of_3(|| if run() { frames } else { 0 }).1)
}

fn main() {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let shared: PathBuf = here.join("../../shared/data/lerobot/synthetic_bimanual_v30");
    let cases = [
        (here.join("tests/data"), "av1_640x480.mp4", "AV1 640x480 (GOP 2)"),
        (shared, "videos/observation.images.cam_high/chunk-000/file-000.mp4", "AV1 320x240 (GOP 2, LeRobot)"),
        (here.join("tests/data"), "h264_bframes.mp4", "H.264 64x48 (B-frames)"),
    ];
    println!("| clip | frames | acego-view (rav1d / OpenH264) | ffmpeg -threads 1 | ffmpeg (auto threads) |");
    println!("|---|---|---|---|---|");
    for (dir, file, label) in cases {
        if !dir.join(file).is_file() {
            println!("| {label} | skipped: {} absent | | | |", dir.join(file).display());
            continue;
        }
        let (frames, s) = ours(&dir, file);
        let fps = |s: Option<f64>| {
            s.map_or_else(|| "no ffmpeg".to_owned(), |s| format!("{:.0} fps", frames as f64 / s))
        };
        let one = ffmpeg(&dir.join(file), frames, "1");
        let auto = ffmpeg(&dir.join(file), frames, "0");
        println!("| {label} | {frames} | {:.0} fps | {} | {} |", frames as f64 / s, fps(one), fps(auto));
    }
}
