//! Compare mode's session side: the verdict differences rule by rule and the pairing
//! suggestions, checked against the rules and the coverage samples computed here directly.

mod common;

use acego_core::qc::rules::check;
use acego_core::qc::{Check, Rule, Verdict, caption_ok};
use acego_session::{EpisodeRef, Session};
use common::{demo_files, session};

fn episode(s: &Session, source: &str, position: usize) -> EpisodeRef {
    let src = s.mixture().sources.iter().position(|x| x.config.name == source).unwrap();
    *s.episodes().iter().find(|e| e.source == src && e.position == position).unwrap()
}

/// Mean of an episode's coverage samples, from the table's raw points.
fn centroid(s: &Session, e: EpisodeRef) -> Option<[f64; 2]> {
    let pts: Vec<[f32; 2]> = (0..2).flat_map(|h| s.table().sample(e.row, h).to_vec()).collect();
    if pts.is_empty() {
        return None;
    }
    let n = pts.len() as f64;
    Some([
        pts.iter().map(|p| f64::from(p[0])).sum::<f64>() / n,
        pts.iter().map(|p| f64::from(p[1])).sum::<f64>() / n,
    ])
}

#[test]
fn the_verdict_diff_is_the_rules_per_episode() {
    let s = session(demo_files());
    let (spike, kept, robot) =
        (episode(&s, "ego_demo", 7), episode(&s, "ego_demo", 0), episode(&s, "robot_demo", 2));
    let set = [spike, kept, robot];
    let diff = s.verdict_diff(&set);
    assert_eq!(diff.verdicts, [Verdict::Reject, Verdict::Keep, Verdict::Reject]);
    let spike_row = diff.rows.iter().find(|r| r.rule == Rule::Spike).expect("the spike rule applies");
    assert!(spike_row.differs, "fires on #7 only");
    assert_eq!(
        spike_row.cells.iter().map(|c| c.map(|c| c.fired)).collect::<Vec<_>>()[..2],
        [Some(true), Some(false)]
    );
    // Every cell is what the rule itself says under the episode's own source thresholds.
    for row in &diff.rows {
        for (e, cell) in set.iter().zip(&row.cells) {
            let t = s.thresholds(e.source);
            let ok = caption_ok(&s.table().tasks[s.table().task[e.row] as usize], t);
            match (check(s.table(), e.row, row.rule, t, ok), cell) {
                (Check::NotApplicable, None) => {}
                (Check::Pass { value, .. }, Some(c)) => assert!(!c.fired && c.value == value),
                (Check::Fire { value, .. }, Some(c)) => assert!(c.fired && c.value == value),
                (other, c) => panic!("{:?}: {other:?} vs {c:?}", row.rule),
            }
        }
    }
    let complete_quat = diff.rows.iter().find(|r| r.rule == Rule::CompleteQuat).expect("a robot rule");
    assert!(complete_quat.cells[2].is_some_and(|c| c.fired), "robot_demo #2 has bad quaternions");
}

#[test]
fn pairing_suggestions_follow_task_text_and_coverage() {
    let s = session(demo_files());
    // ego_demo #3 (too short): "pick up the red cube", as ego #0, #6, #9 and robot #0, #2.
    let e = episode(&s, "ego_demo", 3);
    let task = s.table().task[e.row];
    let same = s.same_task(e);
    assert!(!same.is_empty());
    assert!(same.iter().all(|o| s.table().task[o.row] == task && o.row != e.row));
    let all_same = s.episodes().iter().filter(|o| o.row != e.row && s.table().task[o.row] == task).count();
    assert_eq!(same.len(), all_same, "every episode of the task");
    assert_eq!(same.len(), 5);
    assert!(same.iter().any(|o| s.source_name(o.source) == "robot_demo"), "a robot doing the same task");
    // Nearest by centroid distance, by brute force here.
    let at = centroid(&s, e).unwrap();
    let mut want: Vec<(usize, f64)> = s
        .episodes()
        .iter()
        .filter(|o| o.row != e.row)
        .filter_map(|o| centroid(&s, *o).map(|c| (o.row, (c[0] - at[0]).hypot(c[1] - at[1]))))
        .collect();
    want.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    let got = s.nearest_in_coverage(e, 3);
    assert_eq!(got.len(), 3);
    for ((o, d), (row, dw)) in got.iter().zip(&want) {
        assert_eq!(o.row, *row);
        assert!((d - dw).abs() < 1e-12);
    }
    let partner = s.nearest_kept_same_task(e).expect("a kept episode of the same task");
    assert_eq!(s.verdict(&partner), Verdict::Keep);
    assert_eq!(s.table().task[partner.row], task);
    let nearest_kept = want.iter().find(|(row, _)| {
        let o = s.episodes().iter().find(|o| o.row == *row).unwrap();
        s.verdict(o) == Verdict::Keep && s.table().task[*row] == task
    });
    assert_eq!(Some(partner.row), nearest_kept.map(|w| w.0));
}
