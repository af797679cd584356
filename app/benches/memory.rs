//! Peak RSS and time of `acego-view qc` and `acego-view --headless report` on synthetic
//! `hand_pose` v3.0 datasets with video (an H.264 camera, every episode's frames in one
//! mp4), each command in a process of its own: memory must grow with episodes (the
//! statistics table), not frames.
//!
//! `cargo bench -p acego-view --bench memory` (sizes: `ACEGO_BENCH_SIZES=2000,10000,50000`,
//! steps per episode: `ACEGO_BENCH_STEPS=20`). Needs the `ffmpeg` executable to encode the
//! videos; the datasets are kept in the target folder between runs.

#[path = "../../loaders/benches/synthetic_hands.rs"]
mod synthetic_hands;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

const HEIGHT: usize = 48;
const WIDTH: usize = 64;

fn env_list(key: &str, default: &str) -> Vec<usize> {
    let text = std::env::var(key).unwrap_or_else(|_| default.to_owned());
    text.split(',')
        .map(|n| n.trim().parse().unwrap_or_else(|_| panic!("{key}: `{n}` is not a count")))
        .collect()
}

/// An H.264 mp4 of `episodes` × `steps` grey frames at 30 fps, a keyframe every 10 frames:
/// each episode its own pattern (so no episode's first frame repeats the one before's last,
/// which the window check would flag) moving a little per step. `None` without an ffmpeg.
fn mp4(episodes: usize, steps: usize, out: &Path) -> Option<Vec<u8>> {
    use std::io::Write;
    let mut ffmpeg = Command::new("ffmpeg")
        .args(["-v", "error", "-y", "-f", "rawvideo", "-pix_fmt", "gray", "-s"])
        .arg(format!("{WIDTH}x{HEIGHT}"))
        .args(["-r", "30", "-i", "-", "-c:v", "libx264", "-preset", "ultrafast", "-g", "10"])
        .args(["-pix_fmt", "yuv420p"])
        .arg(out)
        .stdin(std::process::Stdio::piped())
        .spawn()
        .ok()?;
    let mut input = ffmpeg.stdin.take()?;
    let mut frame = vec![0u8; WIDTH * HEIGHT];
    for e in 0..episodes {
        let (a, b) = (1 + e % 7, 1 + (e / 7) % 5);
        for t in 0..steps {
            for (i, px) in frame.iter_mut().enumerate() {
                let (x, y) = (i % WIDTH, i / WIDTH);
                *px = ((x * a + y * b) * 8 + t + e * 61) as u8;
            }
            input.write_all(&frame).ok()?;
        }
    }
    drop(input);
    let bytes = ffmpeg.wait().ok()?.success().then(|| std::fs::read(out).ok()).flatten();
    std::fs::remove_file(out).ok();
    bytes
}

/// The dataset of `episodes` × `steps`, written once, by a process of its own: a child
/// starts with its parent's peak RSS on the kernel's count, so this one stays small.
fn dataset(root: &Path, episodes: usize, steps: usize) -> Option<PathBuf> {
    let dir = root.join(format!("hands-{episodes}x{steps}"));
    if !dir.join("meta/info.json").is_file() {
        let me = std::env::current_exe().expect("this bench");
        let args = [dir.display().to_string(), episodes.to_string(), steps.to_string()];
        let status = Command::new(me).arg("--write").args(args).status().expect("run the writer");
        if !status.success() {
            return None;
        }
    }
    Some(dir)
}

/// `--write DIR EPISODES STEPS`: encode the video and write the dataset.
fn write(dir: &Path, episodes: usize, steps: usize) {
    let t = Instant::now();
    let Some(video) = mp4(episodes, steps, &dir.with_extension("mp4")) else { std::process::exit(1) };
    let bytes = video.len();
    synthetic_hands::write_source(dir, episodes, steps, 0, Some((video, HEIGHT, WIDTH)));
    println!("wrote {} ({bytes} bytes of video) in {:.0} s", dir.display(), t.elapsed().as_secs_f64());
}

/// Run `acego-view ARGS`: (seconds, peak RSS in MB, exit status). The peak is the kernel's
/// own count for that child (wait4), not a sample.
#[allow(unsafe_code)]
#[expect(clippy::zombie_processes, reason = "wait4 reaps the child, to read its peak RSS")]
fn measure(args: &[&str]) -> (f64, f64, i32) {
    let t = Instant::now();
    let child = Command::new(env!("CARGO_BIN_EXE_acego-view"))
        .args(args)
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("start acego-view");
    let mut status = 0;
    // SAFETY: an all-zero `rusage` is a valid value, and wait4 writes to the two pointers,
    // which live for the call.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: as above; `child.id()` is our own child, not yet waited for.
    let pid = unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut usage) };
    assert_eq!(pid, child.id() as i32, "wait for acego-view");
    let code = if libc::WIFEXITED(status) { libc::WEXITSTATUS(status) } else { -1 };
    // ru_maxrss is in kB on Linux.
    (t.elapsed().as_secs_f64(), usage.ru_maxrss as f64 / 1024.0, code)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let [_, flag, dir, episodes, steps] = args.as_slice()
        && flag == "--write"
    {
        let count = |n: &str| n.parse().expect("a count");
        return write(Path::new(dir), count(episodes), count(steps));
    }
    let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("acego-memory-bench");
    std::fs::create_dir_all(&root).expect("bench folder");
    let steps = env_list("ACEGO_BENCH_STEPS", "20")[0];
    for episodes in env_list("ACEGO_BENCH_SIZES", "2000,10000,50000") {
        let Some(dir) = dataset(&root, episodes, steps) else {
            println!("skipping: no ffmpeg to encode the videos");
            return;
        };
        let data = dir.display().to_string();
        let report = root.join(format!("report-{episodes}"));
        let runs = [
            ("qc", vec!["qc", &data]),
            ("report", vec!["--headless", "report", &data, "--out", report.to_str().expect("a path")]),
        ];
        for (name, args) in runs {
            let (s, mb, code) = measure(&args);
            println!(
                "{episodes:>6} episodes × {steps} steps with video: {name:<6} {s:>7.1} s ({:>5.2} s per 1,000 episodes), peak RSS {mb:>6.0} MB, exit {code}",
                s * 1000.0 / episodes as f64
            );
        }
        std::fs::remove_dir_all(&report).ok();
    }
}
