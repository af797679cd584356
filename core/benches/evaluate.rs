//! Live re-verdict latency: `evaluate` over 1,000,000 synthetic episode-statistics rows after
//! one threshold change, on one core. Target: < 16 ms (one GUI frame). Prints the numbers.

use std::time::Instant;

use acego_core::qc::{EpisodeStats, LiveEvaluation, QcThresholds, SpikeStat, StatsTable, evaluate};

fn main() {
    let rows = 1_000_000;
    let mut table = StatsTable { source_fps_hz: vec![30.0, 20.0], ..Default::default() };
    table.tasks = vec!["pick up the red cube".to_owned(), "clip 7".into(), "fold the towel".into()].into();
    let mut seed = 1u64;
    let mut next = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let t0 = Instant::now();
    for i in 0..rows {
        // Uniform speeds on [0, 1): z = (v − ½)/σ with σ = 1/√12.
        let z: Vec<(usize, f32)> = (0..40).map(|t| (t, ((next() - 0.5) * 12f64.sqrt()) as f32)).collect();
        let s = EpisodeStats {
            length: 150 + (next() * 600.0) as u32,
            duration_s: 2.0 + next() * 35.0,
            is_human: i % 3 != 0,
            frame_index_ok: next() > 0.001,
            timestamp_step_error_s: next() * 0.02,
            nonfinite: u32::from(next() < 0.01),
            rotation_error: next() * 2e-3,
            motion_energy: next() * 1e-2,
            spike: [SpikeStat::of_z_scores(&z), SpikeStat::of_z_scores(&z[..30])],
            inter_hand_median_m: next() * 1.2,
            order_fraction: next(),
            speed_correlation: next() * 2.0 - 1.0,
            gripper_spread_m: next() * 0.05,
            projection_fraction: next(),
            sync_offset_s: next() * 0.03,
            window_error_frames: f64::NAN,
            face_conf_max: next(),
            task: (i % 3) as u32,
            task_cluster: (i % 3) as u32,
            fingerprint: i as u64,
            steps: Default::default(),
            hull: Default::default(),
            sample: Default::default(),
        };
        table.push((i % 2) as u16, i as u32, &s);
    }
    println!(
        "built {rows} rows in {:.2} s ({} spike z-scores kept)",
        t0.elapsed().as_secs_f64(),
        table.spike_z.len()
    );
    let base = vec![QcThresholds::default(); 2];
    let t = Instant::now();
    let (mut live, _) = LiveEvaluation::new(&table, &base);
    println!("first evaluation, every rule:        {:>6.1} ms", t.elapsed().as_secs_f64() * 1e3);
    let mut changed = base.clone();
    let mut report = |name: &str, change: &dyn Fn(&mut QcThresholds, f64)| {
        let mut best = f64::INFINITY;
        for k in 0..7 {
            change(&mut changed[0], f64::from(k));
            let t = Instant::now();
            let e = live.update(&table, &changed);
            best = best.min(t.elapsed().as_secs_f64() * 1e3);
            std::hint::black_box(&e);
        }
        let e = live.update(&table, &changed);
        assert_eq!(e, evaluate(&table, &changed), "live update equals a full evaluation");
        let kept: usize = e.sources.iter().map(|s| s.kept).sum();
        println!(
            "after one change of {name:<16} {best:>6.1} ms for {rows} rows (best of 7, one core; {kept} kept)"
        );
    };
    report("spike_sigma", &|t, k| t.spike_sigma = 2.5 + 0.1 * k);
    report("spike_fraction", &|t, k| t.spike_fraction = 0.02 + 0.01 * k);
    report("duration_min_s", &|t, k| t.duration_min_s = 3.0 + 0.2 * k);
    narrations(rows);
}

/// A narration per episode (egocentric clips are often narrated one by one): the table's
/// interning of `rows` distinct texts, next to the search per row it replaced, timed on a
/// fiftieth of the texts (it grows with their square).
fn narrations(rows: usize) {
    let texts: Vec<String> = (0..rows).map(|i| format!("clip {i}: the left hand opens the drawer")).collect();
    let t = Instant::now();
    let mut table = StatsTable::default();
    let ids: Vec<u32> = texts.iter().map(|text| table.task_id(text)).collect();
    let interned_ms = t.elapsed().as_secs_f64() * 1e3;
    assert!(ids.iter().enumerate().all(|(i, id)| *id as usize == i), "one id per text");
    let few = &texts[..rows / 50];
    let t = Instant::now();
    let mut searched: Vec<&str> = Vec::new();
    for text in few {
        if !searched.contains(&text.as_str()) {
            searched.push(text);
        }
    }
    println!(
        "{rows} distinct narrations interned in {interned_ms:.0} ms; a search per row over {}: {:.0} ms",
        few.len(),
        t.elapsed().as_secs_f64() * 1e3
    );
}
