//! A threshold edit on a session of N episodes (default 100,000; `cargo bench -p
//! acego-session --bench edit -- 1000000` for a million): the time until every verdict and
//! every summary (τ, w_data, effective supervision, signal share, coverage hulls, chunking,
//! padding) is re-derived, and the bytes of statistics per episode. Target: < 100 ms.

use std::sync::Arc;
use std::time::Instant;

use acego_core::action::{ArmBlock, UnifiedAction};
use acego_core::qc::{EpisodeInput, EpisodeStats, StatsTable, ThresholdValue};
use acego_loaders::MemorySource;
use acego_loaders::mixture::Mixture;
use acego_session::{Scope, Session};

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

fn main() {
    let n: usize = std::env::args().filter_map(|a| a.parse().ok()).next().unwrap_or(100_000);
    let mut seed = 3u64;
    let mut rng = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let t0 = Instant::now();
    let mut table = StatsTable { source_fps_hz: vec![30.0, 20.0], ..Default::default() };
    let tasks: Vec<u32> = ["pick up the cube", "fold the towel", "clip 7", "open the drawer"]
        .iter()
        .map(|t| table.task_id(t))
        .collect();
    for k in 0..n {
        let source = u16::from(k % 4 == 3);
        let actions = episode(k, &mut rng);
        let fps = table.source_fps_hz[usize::from(source)];
        let task = tasks[k % tasks.len()];
        let stats = EpisodeStats::compute(&EpisodeInput {
            fps_hz: fps,
            length: actions.len(),
            is_human: source == 0,
            actions: Some(&actions),
            gripper_spread_m: [Some(0.01 + 0.04 * rng()), Some(0.01 + 0.04 * rng())],
            task,
            task_cluster: task,
            ..Default::default()
        });
        table.push(source, k as u32, &stats);
    }
    let bytes: usize = (0..table.len()).map(|i| table.row_bytes(i)).sum();
    println!(
        "built {n} episodes in {:.1} s; statistics {:.0} bytes per episode on average (max {})",
        t0.elapsed().as_secs_f64(),
        bytes as f64 / n as f64,
        (0..table.len()).map(|i| table.row_bytes(i)).max().unwrap_or(0)
    );
    let mut files = MemorySource::new();
    files.insert("mixture.toml", CONFIG.as_bytes().to_vec());
    let mixture = Mixture::open_config(Arc::new(files), "mixture.toml").expect("config");
    // The table as a file (`acego-view scan --out`), read back.
    let scanned =
        acego_loaders::scan::Scanned { stamps: vec![Default::default(); table.len()], table, reused: 0 };
    let options = acego_loaders::scan::ScanOptions::default();
    let bytes = acego_loaders::stats_file::encode(&mixture, &options, &scanned).expect("encode");
    let t = Instant::now();
    let stored =
        acego_loaders::stats_file::decode("stats.parquet", bytes.clone().into(), &mixture).expect("decode");
    println!(
        "statistics file: {} bytes ({} per episode), read back in {:.0} ms ({} rows)",
        bytes.len(),
        bytes.len() / n,
        t.elapsed().as_secs_f64() * 1e3,
        stored.len()
    );
    drop(stored);
    let t = Instant::now();
    let mut session = Session::new(mixture, scanned.table);
    println!("open (first evaluation and summaries): {:.0} ms", t.elapsed().as_secs_f64() * 1e3);
    let mut edit = |key: &str, scope: Scope, values: &[f64]| {
        let mut times = Vec::new();
        let mut flipped = 0;
        for v in values {
            let before: Vec<_> = session.evaluation().rows.iter().map(|r| r.verdict).collect();
            let t = Instant::now();
            session.set_threshold(scope, key, ThresholdValue::Number(*v)).expect("valid");
            times.push(t.elapsed().as_secs_f64() * 1e3);
            flipped +=
                before.iter().zip(&session.evaluation().rows).filter(|(a, b)| **a != b.verdict).count();
            std::hint::black_box(session.summary());
        }
        times.sort_by(f64::total_cmp);
        println!(
            "edit {key:<22} verdicts + all summaries: median {:>6.1} ms, max {:>6.1} ms ({} episodes changed verdict over {} edits)",
            times[times.len() / 2],
            times[times.len() - 1],
            flipped,
            values.len()
        );
    };
    edit("spike_sigma", Scope::Global, &[2.5, 2.8, 3.1, 3.4, 3.7, 4.0, 3.0]);
    edit("duration_min_s", Scope::Global, &[5.0, 6.0, 8.0, 10.0, 12.0, 4.0, 3.0]);
    edit("gripper_spread_min_m", Scope::Source(0), &[0.02, 0.03, 0.04, 0.015, 0.01, 0.025, 0.015]);
    edit("static_energy", Scope::Source(1), &[1e-3, 1e-2, 1e-1, 1e-4, 3e-2, 1e-3, 1e-4]);
    let peak = std::fs::read_to_string("/proc/self/status").ok().and_then(|s| {
        s.lines()
            .find(|l| l.starts_with("VmHWM"))
            .map(|l| l.split_whitespace().nth(1).unwrap_or("?").to_owned())
    });
    println!("peak RSS: {} kB", peak.unwrap_or_else(|| "?".into()));
}
