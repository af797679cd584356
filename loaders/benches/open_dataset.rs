//! How long opening a LeRobot v3.0 dataset takes as the episode count grows. Opening reads
//! metadata only, so the time should grow with the episode index alone (one small row per
//! episode), not with the data. Prints a table; run with `cargo bench -p acego-loaders`.

use std::sync::Arc;
use std::time::Instant;

use acego_loaders::bytes_source::LocalSource;
use acego_loaders::lerobot::Dataset;
use acego_loaders::lerobot::writer::{DatasetSpec, EpisodeRows, FeatureDef, FeatureKind};
use acego_loaders::output::write_tree_atomic;

const STEPS: usize = 60;

fn spec(episodes: usize) -> DatasetSpec {
    let features = vec![
        FeatureDef { name: "observation.state".into(), kind: FeatureKind::Float32(16), names: None },
        FeatureDef { name: "action".into(), kind: FeatureKind::Float32(16), names: None },
    ];
    let episodes = (0..episodes)
        .map(|e| {
            let values: Vec<f32> = (0..STEPS * 16).map(|i| ((i + e) as f32 * 0.01).sin()).collect();
            EpisodeRows {
                task: format!("task {}", e % 7),
                length: STEPS,
                floats: [("observation.state".to_owned(), values.clone()), ("action".to_owned(), values)]
                    .into(),
                ..Default::default()
            }
        })
        .collect();
    DatasetSpec { fps: 30.0, robot_type: "bench".into(), features, episodes }
}

fn main() {
    let root = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("acego-bench-open-{}", std::process::id()));
    println!(
        "{:>9} {:>10} {:>12} {:>14} {:>16}",
        "episodes", "frames", "data MiB", "open (ms)", "ms / 1k episodes"
    );
    for n in [10usize, 1_000, 10_000] {
        let dir = root.join(format!("n{n}"));
        let files = spec(n).write().expect("synthetic dataset");
        let data_bytes: usize =
            files.iter().filter(|(p, _)| p.starts_with("data/")).map(|(_, b)| b.len()).sum();
        write_tree_atomic(&dir, &files).expect("write");
        let source = Arc::new(LocalSource::new(&dir));
        let runs = 5;
        let mut best = f64::INFINITY;
        for _ in 0..runs {
            let t = Instant::now();
            let ds = Dataset::open(source.clone(), "").expect("open");
            best = best.min(t.elapsed().as_secs_f64() * 1e3);
            assert_eq!(ds.episodes.len(), n);
        }
        println!(
            "{n:>9} {:>10} {:>12.1} {best:>14.2} {:>16.2}",
            n * STEPS,
            data_bytes as f64 / f64::from(1 << 20),
            best / n as f64 * 1e3,
        );
    }
    std::fs::remove_dir_all(&root).ok();
}
