mod common;

use acego_core::action::{ACTION_DIM, Arm, ArmBlock, UnifiedAction};
use acego_core::reliability::*;
use common::assert_close;

#[test]
fn percentile_matches_numpy_linear() {
    // np.percentile(...) — tests/golden/core_golden.txt.
    let a = [3.0, 1.0, 2.0];
    for (q, want) in [(0.0, 1.0), (10.0, 1.2), (50.0, 2.0), (95.0, 2.9), (100.0, 3.0)] {
        assert_close(percentile(&a, q), want, 1e-12, &format!("q{q}"));
    }
    let b = [0.5, 7.25, -1.0, 4.0, 4.0, 10.0, 2.5];
    for (q, want) in [
        (5.0, -0.5499999999999999),
        (33.3, 2.4959999999999996),
        (90.0, 8.350000000000001),
        (95.0, 9.174999999999997),
    ] {
        assert_close(percentile(&b, q), want, 1e-12, &format!("q{q}"));
    }
    assert!(percentile(&[], 50.0).is_nan());
}

#[test]
fn w_step_shape() {
    let p = ReliabilityParams::default();
    assert_eq!(p.w_step(0.0), 1.0);
    assert_eq!(p.w_step(1.0), 1.0);
    assert_eq!(p.w_step(100.0), 0.2, "floor w_min");
    // Hand computation: q = 1.5 → exp(−1.5·0.5) = exp(−0.75) = 0.4723665527410147.
    assert_close(p.w_step(1.5), 0.4723665527410147, 1e-15, "midpoint");
    // exp(−1.5(q−1)) = 0.2 at q = 1 + ln 5 / 1.5 = 2.0729586082894...
    assert_close(p.w_step(2.07), (-1.5f64 * 1.07).exp(), 1e-15, "just above the floor");
    assert_eq!(p.w_step(2.08), 0.2);
}

#[test]
fn channel_priors_and_dataset_prior() {
    let p = ReliabilityParams::default();
    let rho: Vec<f64> = (0..ACTION_DIM).map(|j| p.rho(j)).collect();
    assert_eq!(rho.iter().filter(|r| **r == 1.0).count(), 6, "six position channels");
    assert_eq!(&rho[0..3], &[1.0; 3]);
    assert_eq!(&rho[11..14], &[1.0; 3]);
    assert!(rho[3..11].iter().all(|r| *r == 0.001));
    // r = max(0.5/0.25, 4/4) = 2; s = 0.9 → 0.45.
    let r = dataset_ratio([0.5, 4.0], Some([0.25, 4.0]));
    assert_eq!(r, 2.0);
    assert_close(p.w_data(0.9, r), 0.45, 1e-15, "w_data");
    assert_eq!(p.w_data(0.9, 0.5), 0.9, "a smoother source is not boosted above s");
    assert_eq!(p.w_data(0.1, 4.0), 0.25, "clamped at the floor");
    assert_eq!(dataset_ratio([0.5, 4.0], None), 1.0, "no robot reference");
}

fn episode(points: &[Option<[f64; 3]>]) -> Vec<UnifiedAction> {
    points
        .iter()
        .map(|p| {
            let right = match p {
                Some(p) => ArmBlock {
                    position: *p,
                    rot6d: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
                    gripper: 0.5,
                    active: true,
                },
                None => ArmBlock::ABSENT,
            };
            UnifiedAction::from_arms(&ArmBlock::ABSENT, &right)
        })
        .collect()
}

#[test]
fn thresholds_and_weights_match_numpy_reference() {
    // Two episodes of one hand — the same data as tests/golden/core_golden.py.
    let ep1 = episode(&[
        Some([0.0, 0.0, 1.0]),
        Some([0.01, 0.0, 1.0]),
        Some([0.02, 0.001, 1.0]),
        Some([0.03, 0.001, 1.002]),
        Some([0.08, 0.001, 1.0]),
        Some([0.09, 0.0, 1.0]),
    ]);
    let ep2 = episode(&[
        Some([0.1, 0.1, 0.9]),
        None,
        Some([0.1, 0.12, 0.9]),
        Some([0.1, 0.13, 0.91]),
        Some([0.1, 0.14, 0.92]),
    ]);
    let diffs = [StepDifferences::of_arm(&ep1, Arm::Right), StepDifferences::of_arm(&ep2, Arm::Right)];
    assert_eq!(diffs[1].jump_m[1], None, "needs the inactive step");
    assert_eq!(diffs[1].jump_m[2], None);
    assert_eq!(diffs[0].jerk_m[0], None, "needs step −1");
    let tau = StepThresholds::from_differences(&diffs, 95.0);
    assert_close(tau.jump_m, 0.03927062949607032, 1e-15, "tau_jump");
    assert_close(tau.jerk_m, 0.04017209223719091, 1e-15, "tau_jerk");
    let p = ReliabilityParams::default();
    let none = StepThresholds { jump_m: 1.0, jerk_m: 1.0 };
    let m = reliability_matrix(&ep1, [none, tau], [1.0, 0.8], &p);
    let want = [1.0, 1.0, 1.0, 0.9989770426326487, 0.6627539423346986, 1.0];
    for (t, w) in want.iter().enumerate() {
        assert_close(m.w_step[1][t], *w, 1e-12, &format!("w_step t={t}"));
        assert_close(m.weights[t][11], 0.8 * w, 1e-12, "W position = 1 · w_data · w_step");
        assert_close(m.weights[t][14], 0.001 * 0.8 * w, 1e-15, "W rotation");
    }
    let m2 = reliability_matrix(&ep2, [none, tau], [1.0, 1.0], &p);
    assert!(m2.w_step[1].iter().all(|w| *w == 1.0));
    assert_eq!(robot_weights(&[[true, false]])[0][3], 1.0);
    assert_eq!(robot_weights(&[[true, false]])[0][12], 0.0);
}

#[test]
fn smoothing_window_three() {
    let ep = episode(&[Some([0.0, 0.0, 1.0]), Some([0.3, 0.0, 1.0]), Some([0.0, 0.0, 1.0]), None]);
    let s = smooth_window3(&ep);
    assert_close(s[0].position(Arm::Right).x, 0.15, 1e-15, "edge: mean of two");
    assert_close(s[1].position(Arm::Right).x, 0.1, 1e-15, "centre: mean of three");
    assert_close(s[2].position(Arm::Right).x, 0.15, 1e-15, "inactive neighbour left out");
    assert!(!s[3].is_active(Arm::Right));
    assert_eq!(s[1].position(Arm::Right).z, 1.0);
    let r6 = s[1].rot6d(Arm::Right);
    assert!(acego_core::rotation::rot6d_orthonormality_error(&r6) < 1e-12);
}

#[test]
fn merged_step_sketches_give_percentiles_within_their_bound() {
    use acego_core::reliability::sketch::{
        HistogramSum, KeySet, StepSketch, percentile as sketched, relative_bound,
    };
    // 400 episodes of log-normal step sizes with per-episode scales, some long.
    let mut rng = acego_testkit::Rng(9);
    // In (0, 1]: a logarithm is taken.
    let mut unit = || 1.0 - rng.unit();
    let mut all = Vec::new();
    let mut sketches = Vec::new();
    for e in 0..400 {
        let scale = 1e-3 * (3.0 * unit()).exp();
        let n = if e % 50 == 0 { 5000 } else { 150 + (unit() * 300.0) as usize };
        let v: Vec<Option<f64>> = (0..n)
            .map(|_| {
                let g = (-2.0 * unit().ln()).sqrt() * (std::f64::consts::TAU * unit()).cos();
                Some(scale * (0.8 * g).exp())
            })
            .collect();
        all.extend(v.iter().flatten());
        sketches.push(StepSketch::of(&v, &v, &vec![true; n]));
    }
    // The sum over every bin's key; each episode then adds and removes its own bins.
    let keys =
        KeySet::of(sketches.iter().flat_map(|s| s.jump.bins.iter().map(|b| (s.jump.scale.level, b.code))));
    let empty = HistogramSum::over(keys);
    let apply = |sum: &mut HistogramSum, k: usize, add: bool| {
        let s = &sketches[k];
        let entries = s.jump.bins.iter().map(|b| ((s.jump.scale.level, b.code), b.count, 0));
        sum.apply(s.jump.scale, entries, add);
    };
    let mut sum = empty.clone();
    for (k, s) in sketches.iter().enumerate() {
        apply(&mut sum, k, true);
        assert!(s.bytes() <= 6 + 3 * 64 + 6 * 32, "bounded size");
    }
    let bound = relative_bound(sum.max_level());
    for p in [50.0, 90.0, 95.0, 99.0] {
        let exact = percentile(&all, p);
        let got = sketched(&[(&sum, 1.0)], p);
        let rel = (got / exact - 1.0).abs();
        assert!(rel <= bound, "p{p}: {got} vs {exact} (error {rel}, bound {bound})");
        assert!(rel < 0.02, "p{p}: {got} vs {exact} (error {rel})");
    }
    // Removing episodes again leaves exactly the sum of the others.
    let mut partial = sum.clone();
    (0..200).for_each(|k| apply(&mut partial, k, false));
    let mut fresh = empty;
    (200..sketches.len()).for_each(|k| apply(&mut fresh, k, true));
    assert_eq!(sketched(&[(&partial, 1.0)], 95.0).to_bits(), sketched(&[(&fresh, 1.0)], 95.0).to_bits());
}
