//! A synthetic mixture of N episodes for the million-row benches (`edit` here, `list` in
//! the viewers): a human `hand_pose` source and a robot `eef_cam` one, statistics computed
//! from generated actions on every core, deterministic per episode.

use std::sync::Arc;

use acego_core::action::{ArmBlock, UnifiedAction};
use acego_core::qc::{EpisodeInput, EpisodeStats, StatsTable};
use acego_loaders::MemorySource;
use acego_loaders::mixture::Mixture;

const CONFIG: &str = r#"
[[source]]
name = "human"
kind = "human_video"
path = "human"
layout = "hand_pose"
weight = 0.3
[[source]]
name = "robot"
kind = "robot"
path = "robot"
layout = "eef_cam"
weight = 0.7
"#;

/// One synthetic episode: both hands on smooth loops with noise and rare glitches.
fn episode(k: usize, rng: &mut impl FnMut() -> f64) -> Vec<UnifiedAction> {
    let len = 120 + (rng() * 300.0) as usize;
    let r6 = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let speed = 0.5 + 2.0 * rng();
    (0..len)
        .map(|t| {
            let phase = t as f64 * 0.05 * speed + k as f64;
            let glitch = if rng() < 0.01 { 0.05 } else { 0.0 };
            let mut arm = |side: f64| ArmBlock {
                position: [
                    side * 0.15 + 0.1 * phase.cos() + 0.002 * rng() + glitch,
                    0.05 * phase.sin(),
                    0.5 + 0.05 * (2.0 * phase).sin(),
                ],
                rot6d: r6,
                gripper: 0.5,
                active: true,
            };
            UnifiedAction::from_arms(&arm(-1.0), &arm(1.0))
        })
        .collect()
}

/// Episodes per worker and round.
const BLOCK: usize = 4096;

/// The mixture the table belongs to.
pub fn mixture() -> Mixture {
    let mut files = MemorySource::new();
    files.insert("mixture.toml", CONFIG.as_bytes().to_vec());
    Mixture::open_config(Arc::new(files), "mixture.toml").expect("config")
}

/// Episode `k`'s statistics, from its own random stream.
fn stats(k: usize, table: &StatsTable, tasks: &[u32]) -> (u16, EpisodeStats) {
    let mut seed = 3u64 ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let mut rng = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let source = u16::from(k % 4 == 3);
    let actions = episode(k, &mut rng);
    let task = tasks[k % tasks.len()];
    let stats = EpisodeStats::compute(&EpisodeInput {
        fps_hz: table.source_fps_hz[usize::from(source)],
        length: actions.len(),
        is_human: source == 0,
        actions: Some(&actions),
        gripper_spread_m: [Some(0.01 + 0.04 * rng()), Some(0.01 + 0.04 * rng())],
        task,
        task_cluster: task,
        ..Default::default()
    });
    (source, stats)
}

/// The statistics table of `n` episodes.
pub fn table(n: usize) -> StatsTable {
    let mut table = StatsTable { source_fps_hz: vec![30.0, 20.0], ..Default::default() };
    let tasks: Vec<u32> = ["pick up the cube", "fold the towel", "clip 7", "open the drawer"]
        .iter()
        .map(|t| table.task_id(t))
        .collect();
    let threads = std::thread::available_parallelism().map_or(1, usize::from);
    for start in (0..n).step_by(BLOCK * threads) {
        let parts: Vec<Vec<(u16, EpisodeStats)>> = std::thread::scope(|scope| {
            let workers: Vec<_> = (0..threads)
                .map(|w| {
                    let (table, tasks) = (&table, &tasks);
                    let from = (start + w * BLOCK).min(n);
                    let to = (from + BLOCK).min(n);
                    scope.spawn(move || (from..to).map(|k| stats(k, table, tasks)).collect())
                })
                .collect();
            workers.into_iter().map(|w| w.join().expect("worker")).collect()
        });
        for (source, s) in parts.into_iter().flatten() {
            let k = table.len() as u32;
            table.push(source, k, &s);
        }
    }
    table
}
