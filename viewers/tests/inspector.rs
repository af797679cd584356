//! The inspector model: live threshold edits, the diff against disk and the config that
//! Save writes.

use std::sync::{Arc, OnceLock};

use acego_core::qc::Verdict;
use acego_loaders::config::MixtureConfig;
use acego_loaders::mixture::Mixture;
use acego_loaders::scan::{MixtureScan, ScanOptions, scan};
use acego_viewers::episode::EpisodeData;
use acego_viewers::episode_list::{ListFilter, filtered, next_flagged};
use acego_viewers::inspector::Inspector;

/// The demo is generated and scanned once for all tests; each gets a fresh inspector.
fn demo() -> Inspector {
    static SCANNED: OnceLock<(Mixture, MixtureScan)> = OnceLock::new();
    let (m, s) = SCANNED.get_or_init(|| {
        let (_, files) = acego_loaders::demo::in_memory().unwrap();
        let m = Mixture::open_config(Arc::new(files), "mixture.toml").unwrap();
        let s = scan(&m, &ScanOptions::default(), &mut |_, _| {});
        (m, s)
    });
    Inspector::new(m.clone(), s.clone())
}

#[test]
fn edits_diff_and_saved_config_round_trip() {
    let mut i = demo();
    assert!(i.threshold_diff().is_empty());
    let mut t = i.thresholds.clone();
    t[0].duration_min_s = 2.5; // the 3 s episode becomes acceptable
    t[1].quat_tolerance = 0.1; // the robot's broken rot6d (error 0.05) passes
    i.set_thresholds(t.clone());
    let short = i.episodes.iter().find(|e| e.source == 0 && e.position == 3).copied().unwrap();
    assert_eq!(i.verdict(&short), Verdict::Keep);
    assert_eq!(i.evaluation.sources[1].rejected, 1);
    let diff = i.threshold_diff();
    assert_eq!(diff.len(), 2, "{diff:?}");
    assert!(diff.iter().any(|(k, a, b)| k == "ego_demo.duration_min_s" && a == "4.0" && b == "2.5"));
    let saved = MixtureConfig::parse("saved.toml", &i.config_with_edits().to_toml()).unwrap();
    assert_eq!(saved.thresholds_for("ego_demo"), t[0]);
    assert_eq!(saved.thresholds_for("robot_demo"), t[1]);
    assert_eq!(saved.sources.len(), 2, "sources and robots survive the save");
    assert_eq!(saved.robots.len(), 1);
}

#[test]
fn list_filters_order_and_flagged_navigation() {
    let i = demo();
    let all = filtered(&i, &ListFilter::default());
    assert_eq!(all.len(), 17);
    let rejected = filtered(&i, &ListFilter { verdict: Some(Verdict::Reject), ..Default::default() });
    assert_eq!(rejected.len(), 10);
    let robot = filtered(&i, &ListFilter { source: Some(1), ..Default::default() });
    assert_eq!(robot.len(), 4);
    let by_duration = filtered(
        &i,
        &ListFilter {
            sort: acego_viewers::episode_list::SortKey::Duration,
            descending: true,
            ..Default::default()
        },
    );
    assert_eq!(i.scan.table.duration_s[by_duration[0].row], 31.0);
    let first = next_flagged(&i, &all, Some(all[0]), true).unwrap();
    assert_eq!((first.source, first.position), (0, 3), "episodes 0–2 are clean");
    let back = next_flagged(&i, &all, Some(first), false).unwrap();
    assert_eq!((back.source, back.position), (1, 3), "wraps around to the last flagged one");
}

#[test]
fn episode_data_marks_the_spike_steps() {
    let i = demo();
    let e = i.episodes.iter().find(|e| e.source == 0 && e.position == 7).copied().unwrap();
    let d = EpisodeData::load(&i, e).unwrap();
    let spikes: Vec<usize> =
        d.markers.iter().filter(|m| m.rule == acego_core::qc::Rule::Spike).map(|m| m.step).collect();
    // Glitch frames are every 25th from 12; the jump in and the jump out both spike.
    for k in [12usize, 13, 37, 38] {
        assert!(spikes.contains(&k), "step {k} in {spikes:?}");
    }
    assert!(!spikes.contains(&5));
    let w = d.w_step.as_ref().unwrap();
    assert!(w[0][12] < 1.0 && (w[0][5] - 1.0).abs() < 1e-12);
    assert_eq!(d.horizon_steps, 60);
    assert!(d.projections.is_some() && d.main_camera.as_deref() == Some("observation.images.ego"));
}
