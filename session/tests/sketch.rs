//! The step sketches against an exact recomputation from every kept step: τ within the
//! bound the summary states, the effective supervision within the bound that follows.

mod common;

use acego_core::action::Arm;
use acego_core::qc::Verdict;
use acego_core::reliability::{StepDifferences, percentile};
use common::{demo_files, session};

#[test]
fn tau_and_effective_supervision_match_the_exact_values_within_the_stated_bound() {
    let s = session(demo_files());
    let params = s.mixture().config.reliability;
    let r = s.summary().sources[0].reliability.clone().unwrap();
    let (mut jumps, mut jerks) = ([Vec::new(), Vec::new()], [Vec::new(), Vec::new()]);
    let mut kept = Vec::new();
    for e in s.episodes().iter().filter(|e| e.source == 0 && s.verdict(e) != Verdict::Reject) {
        let ep = s.load_episode(*e).unwrap();
        for arm in Arm::BOTH {
            let d = StepDifferences::of_arm(ep.actions().unwrap(), arm);
            jumps[arm.index()].extend(d.jump_m.iter().flatten());
            jerks[arm.index()].extend(d.jerk_m.iter().flatten());
        }
        kept.push(ep);
    }
    let bound = r.tau_bound_rel;
    assert!(bound > 0.0 && bound < 0.5, "bound {bound}");
    for h in 0..2 {
        let exact =
            [percentile(&jumps[h], params.tau_percentile), percentile(&jerks[h], params.tau_percentile)];
        let sketched = [r.tau[h].jump_m, r.tau[h].jerk_m];
        for (e, k) in exact.iter().zip(sketched) {
            let rel = (k / e - 1.0).abs();
            eprintln!(
                "hand {h}: τ exact {e:.6e}, sketch {k:.6e}, relative error {rel:.4} (bound {bound:.4})"
            );
            assert!(rel <= bound, "hand {h}: {k} vs {e}, beyond the stated bound");
            assert!(rel < 0.02, "hand {h}: {k} vs {e}: the typical error stays near 1%");
        }
    }
    // Σ M·W / Σ M with the exact τ and every valid step.
    let exact_tau = [0, 1].map(|h| acego_core::reliability::StepThresholds {
        jump_m: percentile(&jumps[h], params.tau_percentile),
        jerk_m: percentile(&jerks[h], params.tau_percentile),
    });
    let (mut sum, mut n) = (0.0, 0.0);
    for ep in &kept {
        for arm in Arm::BOTH {
            let h = arm.index();
            let d = StepDifferences::of_arm(ep.actions().unwrap(), arm);
            for (t, m) in ep.mask().unwrap().iter().enumerate() {
                if m[h] {
                    sum += r.w_data[h] * params.w_step(d.q(t, &exact_tau[h]));
                    n += 1.0;
                }
            }
        }
    }
    let exact = sum / n;
    // The joint histogram is coarser (its cells sit at their centres), but the mean of w over
    // thousands of steps is what the summary shows.
    let err = (r.effective[0] - exact).abs();
    eprintln!(
        "effective position supervision: exact {exact:.5}, sketch {:.5} (|Δ| {err:.5})",
        r.effective[0]
    );
    assert!(err < 0.01);
}
