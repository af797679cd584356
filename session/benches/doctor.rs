//! The alignment doctor's cost: the projection doctor per source (demo human and robot sources,
//! PNG frames; a 640x480 AV1 source written by the LeRobot library), and the `sync.window`
//! check per episode next to the scan of the same episodes. Prints milliseconds.
//!
//! The AV1 source is `$ACEGO_BENCH_AV1` (a LeRobot folder), else made here with
//! `tests/lerobot/video_source.py` when the LeRobot library is installed
//! (`tests/lerobot/install.sh`), else skipped.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use acego_loaders::frames::FrameReader;
use acego_loaders::mixture::{Mixture, open_path};
use acego_loaders::scan::{ScanOptions, scan};
use acego_loaders::window::{FrameChecks, Neighbours, metadata_findings};
use acego_session::Session;

const RUNS: usize = 3;

fn best_ms(mut f: impl FnMut()) -> f64 {
    (0..RUNS)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .fold(f64::INFINITY, f64::min)
}

fn doctor(session: &Session) {
    for s in 0..session.mixture().sources.len() {
        let mut d = None;
        let ms = best_ms(|| d = Some(session.doctor_projection(s).expect("diagnosis")));
        let d = d.expect("ran");
        println!(
            "doctor {:<12} {:>8.1} ms  ({} readings, {} episodes, {} frames decoded; answer: {})",
            session.source_name(s),
            ms,
            d.evaluated,
            d.episodes.len(),
            d.frames_decoded,
            d.best().map_or("-".into(), acego_session::Candidate::describe)
        );
    }
}

/// Scan without video, with video (PTS sync and windows), and the window checks alone.
fn windows(name: &str, m: &Mixture) {
    let episodes: usize = m.sources.iter().map(|s| s.dataset.as_ref().map_or(0, |d| d.episodes.len())).sum();
    let no_video = ScanOptions { video_sync: false, ..ScanOptions::default() };
    let data = best_ms(|| drop(scan(m, &no_video, &mut |_, _| {})));
    let full = best_ms(|| drop(scan(m, &ScanOptions::default(), &mut |_, _| {})));
    let checks = best_ms(|| {
        for source in &m.sources {
            let Ok(ds) = &source.dataset else { continue };
            let neighbours = Neighbours::of(&ds.episodes);
            let (mut frames, mut checks) = (FrameReader::new(), FrameChecks::default());
            for pos in 0..ds.episodes.len() {
                let ep = source.load_episode(pos).expect("episode");
                std::hint::black_box(metadata_findings(&ds.episodes, pos, ds.fps(), &neighbours));
                std::hint::black_box(
                    checks.run(&mut frames, source, pos, &ep.meta, ds.fps()).expect("window"),
                );
            }
        }
    });
    let per = |ms: f64| ms / episodes.max(1) as f64;
    println!(
        "windows {name:<12} per episode: scan without video {:.2} ms, with video (sync + windows) {:.2} ms, window checks (episode read + first/last frame) {:.2} ms",
        per(data),
        per(full),
        per(checks)
    );
}

fn av1_source() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("ACEGO_BENCH_AV1") {
        return Some(PathBuf::from(p));
    }
    let home = std::env::var_os("HOME")?;
    let python = Path::new(&home).join(".cache/acego-view-lerobot/bin/python");
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let out = tmp.join("acego-bench-ego-av1");
    if out.join("meta/info.json").is_file() {
        return Some(out);
    }
    let demo = tmp.join("acego-bench-demo");
    let built = acego_loaders::demo::build().ok()?;
    acego_loaders::output::write_tree_atomic(&demo, &built.files).ok()?;
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/lerobot/video_source.py");
    let ok = std::process::Command::new(python)
        .args([script])
        .arg(demo.join("ego_demo"))
        .arg(&out)
        .arg("3")
        .output()
        .is_ok_and(|o| o.status.success());
    ok.then_some(out)
}

fn main() {
    let (_, files) = acego_loaders::demo::in_memory().expect("demo");
    let m = Mixture::open_config(Arc::new(files), "mixture.toml").expect("demo opens");
    doctor(&Session::open(m, &ScanOptions::default(), &mut |_, _| {}));
    match av1_source() {
        Some(dir) => {
            let m = open_path(&dir).expect("AV1 source opens");
            doctor(&Session::open(m.clone(), &ScanOptions::default(), &mut |_, _| {}));
            windows("ego_av1", &m);
        }
        None => println!("AV1 640x480 source skipped: set ACEGO_BENCH_AV1 or install the LeRobot library"),
    }
    if let Some(dir) = acego_testkit::shared_dataset("synthetic_bimanual_v30") {
        windows("lerobot_v30", &open_path(&dir).expect("opens"));
    }
}
