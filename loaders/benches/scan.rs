//! QC scan throughput on a large synthetic `hand_pose` source (no camera frames), next to the
//! raw throughput of only decoding the same parquet columns: the physical limit on this
//! machine. Target: the scan at ≥ 50% of raw decode. Prints frames/s.

use std::sync::Arc;
use std::time::Instant;

use acego_loaders::bytes_source::LocalSource;
use acego_loaders::lerobot::writer::{DatasetSpec, EpisodeRows};
use acego_loaders::mixture::Mixture;
use acego_loaders::output::write_tree_atomic;
use acego_loaders::scan::{ScanOptions, scan};

const EPISODES: usize = 200;
const STEPS: usize = 300;

/// A hand that translates along a circle: joints spread around the wrist, thumb opening.
fn hand(t: f64, side: f64) -> Vec<f32> {
    let wrist = [side * 0.12 + 0.05 * (t * 1.3).sin(), 0.1 + 0.02 * (t * 0.7).cos(), 0.45 + 0.03 * t.sin()];
    (0..21)
        .flat_map(|j| {
            let f = f64::from(j);
            let open = if j == 4 { 0.03 * (t * 2.1).sin() } else { 0.0 };
            [wrist[0] + 0.004 * f * side + open, wrist[1] - 0.006 * f, wrist[2] + 0.001 * (f * 0.7).sin()]
        })
        .map(|v| v as f32)
        .collect()
}

fn main() {
    let features = acego_loaders::lerobot::writer::hand_pose_features();
    let episodes = (0..EPISODES)
        .map(|e| {
            let mut rows =
                EpisodeRows { task: "pick up the cube".into(), length: STEPS, ..Default::default() };
            for (h, side) in [("left", -1.0), ("right", 1.0)] {
                let joints: Vec<f32> = (0..STEPS).flat_map(|k| hand((k + e) as f64 / 30.0, side)).collect();
                rows.floats.insert(format!("action.hand_pose.{h}.joints_cam"), joints);
                rows.floats.insert(format!("action.hand_pose.{h}.presence"), vec![1.0; STEPS]);
                rows.floats.insert(format!("action.hand_pose.{h}.visible"), vec![1.0; STEPS]);
            }
            rows
        })
        .collect();
    let spec = DatasetSpec { fps: 30.0, robot_type: "bench".into(), features, episodes };
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("acego-bench-scan-{}", std::process::id()));
    write_tree_atomic(&dir, &spec.write().expect("synthetic dataset")).expect("write");
    let frames = (EPISODES * STEPS) as f64;
    let mixture = Mixture::open_folder(Arc::new(LocalSource::new(&dir)), "", "bench").expect("open");
    let source = &mixture.sources[0];
    let ds = source.dataset.as_ref().expect("dataset");
    let columns: Vec<&str> = source.layout.as_ref().expect("hand_pose detected").column_names();
    let runs = 3;
    let (mut raw, mut full) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..runs {
        let t = Instant::now();
        for pos in 0..ds.episodes.len() {
            std::hint::black_box(ds.read_episode(pos, Some(&columns)).expect("read"));
        }
        raw = raw.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let s = scan(&mixture, &ScanOptions::default(), &mut |_, _| {});
        full = full.min(t.elapsed().as_secs_f64());
        assert_eq!(s.len(), EPISODES);
    }
    println!("{EPISODES} episodes × {STEPS} steps, hand_pose, {} columns", columns.len());
    println!("raw parquet decode of the layout columns: {:>10.0} frames/s", frames / raw);
    println!("full QC scan (read + unified action + statistics): {:>10.0} frames/s", frames / full);
    println!("scan / raw decode: {:.0}%", 100.0 * raw / full);
    std::fs::remove_dir_all(&dir).ok();
}
