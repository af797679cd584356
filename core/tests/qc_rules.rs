//! Each rule at, just below and just above its threshold, on hand-built episodes.

use acego_core::action::{ArmBlock, UnifiedAction};
use acego_core::camera::{CameraModel, Intrinsics};
use acego_core::qc::{EpisodeInput, EpisodeStats, QcThresholds, Rule, StatsTable, Verdict, evaluate};

mod common;

const I6: [f64; 6] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0];

fn arm(p: [f64; 3]) -> ArmBlock {
    ArmBlock { position: p, rot6d: I6, gripper: 0.5, active: true }
}

/// Both hands moving along x with the given per-step displacements, 0.2 m apart.
fn walking(steps: &[f64]) -> Vec<UnifiedAction> {
    let mut x = 0.0;
    let mut out = vec![UnifiedAction::from_arms(&arm([-0.1, 0.0, 0.5]), &arm([0.1, 0.0, 0.5]))];
    for d in steps {
        x += d;
        out.push(UnifiedAction::from_arms(&arm([x - 0.1, 0.0, 0.5]), &arm([x + 0.1, 0.0, 0.5])));
    }
    out
}

fn table_of(inputs: &[EpisodeInput<'_>]) -> StatsTable {
    let mut t = StatsTable { source_fps_hz: vec![inputs[0].fps_hz], ..Default::default() };
    for (i, input) in inputs.iter().enumerate() {
        t.push(0, i as u32, &EpisodeStats::compute(input));
    }
    t.task_id("pick up the cube");
    t
}

fn fired(table: &StatsTable, t: &QcThresholds, rule: Rule) -> Vec<bool> {
    evaluate(table, std::slice::from_ref(t)).rows.iter().map(|r| r.fired(rule)).collect()
}

fn base(actions: &[UnifiedAction]) -> EpisodeInput<'_> {
    EpisodeInput {
        fps_hz: 30.0,
        length: actions.len(),
        is_human: true,
        actions: Some(actions),
        ..Default::default()
    }
}

#[test]
fn duration_at_the_bounds() {
    let inputs: Vec<EpisodeInput> = [119usize, 120, 900, 901]
        .iter()
        .map(|&l| EpisodeInput { fps_hz: 30.0, length: l, is_human: true, ..Default::default() })
        .collect();
    let t = QcThresholds::default();
    assert_eq!(fired(&table_of(&inputs), &t, Rule::Duration), [true, false, false, true]);
    let robot = EpisodeInput { is_human: false, ..inputs[0] };
    let table = table_of(&[robot]);
    let rows = evaluate(&table, std::slice::from_ref(&t)).rows;
    assert!(!rows[0].applies(Rule::Duration), "robots are exempt by default");
    let strict = QcThresholds { duration_applies_to_robots: true, ..t };
    assert!(fired(&table, &strict, Rule::Duration)[0]);
}

#[test]
fn static_energy_at_the_threshold() {
    // 1 mm per step at 30 Hz: E = (30 · 0.001)² = 9e-4 m²/s² for both hands.
    let moving = walking(&[0.001; 60]);
    let table = table_of(&[base(&moving)]);
    assert!((table.motion_energy[0] - 9e-4).abs() < 1e-15);
    let at = |e: f64| QcThresholds { static_energy: e, ..Default::default() };
    assert!(fired(&table, &at(9e-4 + 1e-12), Rule::Static)[0], "above the energy: static");
    assert!(fired(&table, &at(table.motion_energy[0]), Rule::Static)[0], "E ≤ τ is static");
    assert!(!fired(&table, &at(8.99e-4), Rule::Static)[0]);
}

#[test]
fn spike_fraction_and_sigma() {
    // 100 speeds: 95 of 1 mm, 5 of 20 mm. μ = 1.95 mm, σ = √(0.05·0.95)·19 mm, the spikes'
    // z = 0.95·19/(√0.0475·19) = 4.3589, the rest −0.2294.
    let mut steps = vec![0.001; 100];
    for k in [10, 30, 50, 70, 90] {
        steps[k] = 0.02;
    }
    let a = walking(&steps);
    let table = table_of(&[base(&a)]);
    let z = 0.95 / 0.0475f64.sqrt();
    let at =
        |kappa: f64, rho: f64| QcThresholds { spike_sigma: kappa, spike_fraction: rho, ..Default::default() };
    assert_eq!(table.spike_fraction(0, 0, 3.0), 0.05);
    assert!(!fired(&table, &at(3.0, 0.05), Rule::Spike)[0], "5% is not more than 5%");
    assert!(fired(&table, &at(3.0, 0.0499), Rule::Spike)[0]);
    assert!(!fired(&table, &at(z + 1e-4, 0.0), Rule::Spike)[0], "κ above the spikes' z");
    assert!(fired(&table, &at(z - 1e-4, 0.0), Rule::Spike)[0]);
    // κ below the ordinary steps' z: every step counts; k = ⌊0.3·100⌋ + 1 = 31 is within the
    // kept top, so still exact.
    assert!(fired(&table, &at(-1.0, 0.3), Rule::Spike)[0]);
    assert!(!table.spike_inexact(0, -1.0, 0.3));
}

#[test]
fn bimanual_distance_order_and_correlation() {
    let pair = |d: f64, swapped: bool| {
        let s = if swapped { -1.0 } else { 1.0 };
        (0..30)
            .map(|k| {
                let x = 0.001 * f64::from(k);
                UnifiedAction::from_arms(&arm([x - s * d / 2.0, 0.0, 0.5]), &arm([x + s * d / 2.0, 0.0, 0.5]))
            })
            .collect::<Vec<_>>()
    };
    let (near, at, ok, swapped) = (pair(0.049, false), pair(0.05, false), pair(0.3, false), pair(0.3, true));
    let table = table_of(&[base(&near), base(&at), base(&ok), base(&swapped)]);
    let t = QcThresholds::default();
    assert_eq!(fired(&table, &t, Rule::Bimanual), [true, false, false, true]);
    assert_eq!(table.order_fraction[3], 0.0);
    let far = QcThresholds { bimanual_distance_max_m: 0.29, ..t.clone() };
    assert_eq!(fired(&table, &far, Rule::Bimanual), [true, false, true, true]);
}

#[test]
fn projection_gripper_quat_finite() {
    let cam = CameraModel::pinhole(Intrinsics {
        fx: 100.0,
        fy: 100.0,
        cx: 50.0,
        cy: 50.0,
        width: 100.0,
        height: 100.0,
    });
    // Half the left-hand steps off the image (x = 2 m at z = 0.5 m), the right hand inactive.
    let a: Vec<UnifiedAction> = (0..10)
        .map(|k| {
            let x = if k < 5 { 0.0 } else { 2.0 };
            UnifiedAction::from_arms(&arm([x, 0.0, 0.5]), &ArmBlock::ABSENT)
        })
        .collect();
    let mut broken = a.clone();
    broken[3].0[6] = 1.1; // rot6d b = (1.1, 1, 0): |a·b| = 1.1 dominates |b| − 1 = 0.4866
    broken[6].0[0] = f64::NAN; // observed left arm, NaN position (an off-image step)
    let inputs = [
        EpisodeInput { camera: Some(&cam), gripper_spread_m: [Some(0.015), None], ..base(&a) },
        EpisodeInput { camera: Some(&cam), gripper_spread_m: [Some(0.0149), Some(0.05)], ..base(&broken) },
    ];
    let table = table_of(&inputs);
    assert_eq!(table.projection_fraction[0], 0.5);
    let t = QcThresholds::default();
    assert_eq!(fired(&table, &t, Rule::Projection), [false, false]);
    let stricter = QcThresholds { projection_min_fraction: 0.51, ..t.clone() };
    assert_eq!(fired(&table, &stricter, Rule::Projection), [true, true]);
    assert_eq!(fired(&table, &t, Rule::GripperDegenerate), [false, true]);
    let eval = evaluate(&table, std::slice::from_ref(&t));
    assert_eq!(eval.rows[1].verdict, Verdict::Reject, "finite/quat reject beats the gripper fix-up");
    assert!((table.rotation_error[1] - 1.1).abs() < 1e-12);
    assert_eq!(fired(&table, &t, Rule::CompleteQuat), [false, true]);
    let loose = QcThresholds { quat_tolerance: 1.1, ..t.clone() };
    assert_eq!(fired(&table, &loose, Rule::CompleteQuat), [false, false]);
    assert_eq!(table.nonfinite[1], 1);
    assert_eq!(fired(&table, &t, Rule::CompleteFinite), [false, true]);
    // Only the gripper: a fix-up, not a rejection.
    let steady = walking(&[0.001; 150]); // 5 s, so `duration` passes
    let fist = [EpisodeInput { gripper_spread_m: [Some(0.01), None], ..base(&steady) }];
    let row = evaluate(&table_of(&fist), std::slice::from_ref(&t)).rows[0];
    assert_eq!(row.verdict, Verdict::Fixup, "{:?}", row.fired_rules().collect::<Vec<_>>());
}

#[test]
fn timing_sync_caption_face() {
    let f = 20.0;
    let ts =
        |jump: f64| (0..10).map(|k| f64::from(k) / f + if k >= 5 { jump } else { 0.0 }).collect::<Vec<_>>();
    // Just inside and just outside the 0.5/f tolerance (floating-point steps are never exact).
    let (exact, over) = (ts(0.49 / f), ts(0.51 / f));
    let fi: Vec<f64> = (0..10).map(f64::from).collect();
    let mut gap = fi.clone();
    gap[7] = 8.0;
    let e = |ts: &'static [f64]| EpisodeInput {
        fps_hz: f,
        length: 10,
        timestamp_s: Some(ts),
        frame_index: Some(&fi),
        ..Default::default()
    };
    let (exact, over): (&'static [f64], &'static [f64]) = (exact.leak(), over.leak());
    let inputs = [
        e(exact),
        e(over),
        EpisodeInput { frame_index: Some(&gap), ..e(exact) },
        EpisodeInput { sync_offset_s: Some(0.5 / f), face_conf_max: Some(0.5), ..e(exact) },
        EpisodeInput { sync_offset_s: Some(0.5 / f + 1e-9), face_conf_max: Some(0.51), task: 1, ..e(exact) },
    ];
    let mut table = table_of(&inputs);
    table.task_id("clip 0042");
    let t = QcThresholds::default();
    assert_eq!(fired(&table, &t, Rule::CompleteContiguous), [false, true, true, false, false]);
    assert_eq!(fired(&table, &t, Rule::Sync), [false, false, false, false, true]);
    assert_eq!(fired(&table, &t, Rule::FaceConf), [false, false, false, false, true]);
    assert_eq!(fired(&table, &t, Rule::Caption), [false, false, false, false, true]);
    let no_caption = QcThresholds { caption_required: false, ..t.clone() };
    assert_eq!(fired(&table, &no_caption, Rule::Caption), [false; 5]);
    table.push(0, 9, &EpisodeStats::unreadable(table.source_fps_hz[0], 10, true));
    table.set_unreadable(table.len() - 1, "broken.parquet: truncated".into());
    let eval = evaluate(&table, std::slice::from_ref(&t));
    let last = eval.rows.last().unwrap();
    assert_eq!(
        (last.verdict, last.fired_rules().collect::<Vec<_>>()),
        (Verdict::Reject, vec![Rule::Unreadable])
    );
}

#[test]
fn spike_counts_are_exact_where_the_grid_or_the_kept_scores_decide() {
    use acego_core::qc::{SPIKE_KEPT, SpikeStat};
    let mut rng = common::Rng(7);
    let mut next = move || rng.unit();
    let mut decided_by_grid_past_kept = 0;
    for round in 0..400 {
        let n = 2 + (next() * 400.0) as usize;
        // Scores on the grid's 0.5 steps and between them, with heavy upper tails.
        let z: Vec<(usize, f32)> = (0..n)
            .map(|t| {
                (
                    t,
                    if next() < 0.3 {
                        (next() * 9.0) as f32
                    } else {
                        (next() * 18.0).round() as f32 / 2.0 - 2.0
                    },
                )
            })
            .collect();
        let stat = SpikeStat::of_z_scores(&z);
        for kappa in [3.0, 4.5, 1.0, 8.5, 2.0 + 6.0 * next(), 3.25, 9.3] {
            let direct = z.iter().filter(|(_, v)| *v > kappa as f32).count();
            let level = |g: f32| z.iter().filter(|(_, v)| *v > g).count();
            let (below, above) = ((kappa * 2.0).floor() / 2.0, (kappa * 2.0).floor() / 2.0 + 0.5);
            let grid_agrees = below >= 1.0 && above <= 8.5 && level(below as f32) == level(above as f32);
            let on_level = (1.0..=8.5).contains(&kappa) && (kappa * 2.0).fract() == 0.0;
            let counted = stat.fraction_above(kappa) * n as f64;
            if on_level || grid_agrees || direct < SPIKE_KEPT {
                assert!(
                    (counted - direct as f64).abs() < 1e-9,
                    "round {round}, κ {kappa}: {counted} vs {direct}"
                );
                decided_by_grid_past_kept += usize::from(direct >= SPIKE_KEPT);
            }
        }
    }
    assert!(
        decided_by_grid_past_kept > 100,
        "the grid decided {decided_by_grid_past_kept} counts past the kept scores"
    );
}

#[test]
fn a_reservation_the_allocator_refuses_leaves_the_table_as_it_was() {
    let a = walking(&[0.001; 20]);
    let mut table = table_of(&[base(&a)]);
    let before = table.clone();
    table.reserve(usize::MAX);
    // Debug text: NaN statistics compare equal to themselves there.
    assert_eq!(format!("{table:?}"), format!("{before:?}"));
    table.reserve(1000);
    table.push(0, 1, &EpisodeStats::compute(&base(&a)));
    assert_eq!(table.len(), 2);
    assert_eq!(format!("{:?}", table.row_stats(1)), format!("{:?}", table.row_stats(0)));
}
