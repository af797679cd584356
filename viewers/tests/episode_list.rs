//! The episode list over a session: filters, sort order and flagged-episode navigation.

use std::sync::{Arc, OnceLock};

use acego_core::qc::{Rule, StatsTable, ThresholdValue, Verdict};
use acego_loaders::mixture::Mixture;
use acego_loaders::scan::{ScanOptions, scan};
use acego_session::{Scope, Session};
use acego_viewers::episode_list::{ListFilter, SortCache, SortKey, filtered, next_flagged};

/// The demo is generated and scanned once for all tests; each gets a fresh session.
fn demo() -> Session {
    static SCANNED: OnceLock<(Mixture, StatsTable)> = OnceLock::new();
    let (m, s) = SCANNED.get_or_init(|| {
        let (_, files) = acego_loaders::demo::in_memory().unwrap();
        let m = Mixture::open_config(Arc::new(files), "mixture.toml").unwrap();
        let s = scan(&m, &ScanOptions::default(), &mut |_, _| {});
        (m, s)
    });
    Session::new(m.clone(), s.clone())
}

/// The list as a fresh workbench shows it (no order kept from before).
fn filtered_anew(session: &Session, f: &ListFilter) -> Vec<u32> {
    filtered(session, f, &mut SortCache::default())
}

#[test]
fn list_filters_order_and_flagged_navigation() {
    let i = demo();
    let all = filtered_anew(&i, &ListFilter::default());
    assert_eq!(all.len(), 17);
    let rejected = filtered_anew(&i, &ListFilter { verdict: Some(Verdict::Reject), ..Default::default() });
    assert_eq!(rejected.len(), 10);
    let robot = filtered_anew(&i, &ListFilter { source: Some(1), ..Default::default() });
    assert_eq!(robot.len(), 4);
    let by_duration =
        filtered_anew(&i, &ListFilter { sort: SortKey::Duration, descending: true, ..Default::default() });
    assert_eq!(i.table().duration_s[i.episodes()[by_duration[0] as usize].row], 31.0);
    // Each order is a stable sort by the column's total order (NaN last, ties by row),
    // reversed when descending.
    let t = i.table();
    for (sort, column) in [
        (SortKey::Duration, &t.duration_s),
        (SortKey::MotionEnergy, &t.motion_energy),
        (SortKey::InterHandDistance, &t.inter_hand_median_m),
    ] {
        for descending in [false, true] {
            let got: Vec<usize> = filtered_anew(&i, &ListFilter { sort, descending, ..Default::default() })
                .iter()
                .map(|p| i.episodes()[*p as usize].row)
                .collect();
            let mut want: Vec<usize> = (0..t.len()).collect();
            want.sort_by(|a, b| column[*a].total_cmp(&column[*b]));
            if descending {
                want.reverse();
            }
            assert_eq!(got, want, "{sort:?}, descending {descending}");
        }
    }
    // A filtered list sorts its own rows: robot episodes by duration, longest first.
    let robot_by_duration: Vec<usize> = filtered_anew(
        &i,
        &ListFilter { source: Some(1), sort: SortKey::Duration, descending: true, ..Default::default() },
    )
    .iter()
    .map(|p| i.episodes()[*p as usize].row)
    .collect();
    let mut want: Vec<usize> = i.episodes().iter().filter(|e| e.source == 1).map(|e| e.row).collect();
    want.sort_by(|a, b| t.duration_s[*a].total_cmp(&t.duration_s[*b]));
    want.reverse();
    assert_eq!(robot_by_duration, want);
    let first = next_flagged(&i, &all, Some(i.episodes()[all[0] as usize]), true).unwrap();
    assert_eq!((first.source, first.position), (0, 3), "episodes 0–2 are clean");
    let back = next_flagged(&i, &all, Some(first), false).unwrap();
    assert_eq!((back.source, back.position), (1, 3), "wraps around to the last flagged one");
}

/// A kept sort order serves filter changes and is sorted again when what its keys read
/// changes: the spike threshold (spike fractions), or the table (a grow).
#[test]
fn a_kept_order_follows_thresholds_and_tables() {
    let mut i = demo();
    let mut kept = SortCache::default();
    let filters = |sort| {
        let robot = ListFilter { source: Some(1), sort, ..Default::default() };
        let rejected =
            ListFilter { verdict: Some(Verdict::Reject), sort, descending: true, ..Default::default() };
        // One spike episode among 17: sorted alone, without a kept order.
        let spikes = ListFilter { rule: Some(Rule::Spike), sort, ..Default::default() };
        [spikes, ListFilter { sort, ..Default::default() }, robot, rejected]
    };
    let check = |i: &Session, kept: &mut SortCache, sort| {
        for f in filters(sort) {
            assert_eq!(filtered(i, &f, kept), filtered_anew(i, &f), "{f:?}");
        }
    };
    for sort in [SortKey::Duration, SortKey::SpikeFraction] {
        check(&i, &mut kept, sort);
    }
    let by_spikes = ListFilter { sort: SortKey::SpikeFraction, ..Default::default() };
    let before = filtered_anew(&i, &by_spikes);
    i.set_threshold(Scope::Global, "spike_sigma", ThresholdValue::Number(1.5)).unwrap();
    assert_ne!(filtered_anew(&i, &by_spikes), before, "κ moves the spike fractions' order");
    check(&i, &mut kept, SortKey::SpikeFraction);
    // The same durations reversed: the order by duration turns over.
    let mut table = i.table().clone();
    table.duration_s.reverse();
    let by_duration = ListFilter { sort: SortKey::Duration, ..Default::default() };
    let before = filtered(&i, &by_duration, &mut kept);
    i.grow(table);
    assert_ne!(filtered_anew(&i, &by_duration), before);
    check(&i, &mut kept, SortKey::Duration);
}
