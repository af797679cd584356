//! The episode list: filter by source, kind, verdict and rule, sort by a statistic, and
//! scroll smoothly through 100k rows (only the visible rows are laid out).

use acego_core::parallel::{Job, run_all};
use acego_core::qc::{Rule, Verdict};
use acego_loaders::config::SourceKind;
use egui::RichText;

use crate::style::verdict_color;
use acego_session::{EpisodeRef, Session};

/// What the list shows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ListFilter {
    pub source: Option<usize>,
    pub kind: Option<SourceKind>,
    pub verdict: Option<Verdict>,
    pub rule: Option<Rule>,
    pub sort: SortKey,
    pub descending: bool,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum SortKey {
    #[default]
    Index,
    Duration,
    MotionEnergy,
    SpikeFraction,
    Projection,
    InterHandDistance,
}

impl SortKey {
    const ALL: [SortKey; 6] = [
        SortKey::Index,
        SortKey::Duration,
        SortKey::MotionEnergy,
        SortKey::SpikeFraction,
        SortKey::Projection,
        SortKey::InterHandDistance,
    ];

    fn label(self) -> &'static str {
        match self {
            SortKey::Index => "index",
            SortKey::Duration => "duration",
            SortKey::MotionEnergy => "motion energy",
            SortKey::SpikeFraction => "spike fraction",
            SortKey::Projection => "projection",
            SortKey::InterHandDistance => "inter-hand distance",
        }
    }

    fn value(self, session: &Session, e: &EpisodeRef) -> f64 {
        let t = session.table();
        let kappa = session.thresholds(e.source).spike_sigma;
        match self {
            SortKey::Index => e.row as f64,
            SortKey::Duration => t.duration_s[e.row],
            SortKey::MotionEnergy => t.motion_energy[e.row],
            SortKey::SpikeFraction => {
                t.spike_fraction(e.row, 0, kappa).max(t.spike_fraction(e.row, 1, kappa))
            }
            SortKey::Projection => t.projection_fraction[e.row],
            SortKey::InterHandDistance => t.inter_hand_median_m[e.row],
        }
    }
}

/// The episodes passing the filter, in the chosen order, as positions in
/// [`Session::episodes`]: 4 bytes a row, where copying a million 24-byte references (and
/// gathering them again in sorted order) took half the list's frame budget. A sorted list
/// is the kept order of every episode (`orders`) with the failing ones left out.
pub fn filtered(session: &Session, f: &ListFilter, orders: &mut SortCache) -> Vec<u32> {
    let n = session.episodes().len();
    // No condition: every position, without a test per episode.
    let every = f.source.is_none() && f.kind.is_none() && f.verdict.is_none() && f.rule.is_none();
    let mut v: Vec<u32> = match (f.sort, every) {
        (SortKey::Index, true) => (0..n as u32).collect(),
        (SortKey::Index, false) => passing(session, f),
        (sort, true) => orders.order(session, sort).to_vec(),
        (sort, false) => {
            let subset = passing(session, f);
            if orders.holds(session, sort) || subset.len() * FEW_PASS >= n {
                // Looked up in sorted order in a table of a byte per episode.
                let mut pass = vec![false; n];
                for p in &subset {
                    pass[*p as usize] = true;
                }
                orders.order(session, sort).iter().copied().filter(|p| pass[*p as usize]).collect()
            } else {
                // Few pass and no order is kept: sorting them alone costs less.
                let episodes = session.episodes();
                let order =
                    stable_order(&subset, |p| sort.value(session, &episodes[*p as usize]), THREADED_SORT);
                order.into_iter().map(|i| subset[i as usize]).collect()
            }
        }
    };
    if f.descending {
        v.reverse();
    }
    v
}

/// Positions of the episodes that pass the filter's conditions.
fn passing(session: &Session, f: &ListFilter) -> Vec<u32> {
    let episodes = session.episodes().iter().enumerate();
    episodes
        .filter(|(_, e)| f.source.is_none_or(|s| s == e.source))
        .filter(|(_, e)| f.kind.is_none_or(|k| session.mixture().sources[e.source].kind() == k))
        .filter(|(_, e)| f.verdict.is_none_or(|v| session.verdict(e) == v))
        .filter(|(_, e)| f.rule.is_none_or(|r| session.evaluation().rows[e.row].fired(r)))
        .map(|(i, _)| i as u32)
        .collect()
}

/// Every episode's position in one key's stable ascending order, kept while the key's
/// values stay: a filter change or an edit of another threshold then costs one pass over
/// it (a million keys take most of the list's frame budget to compute and sort).
#[derive(Debug, Default)]
pub struct SortCache {
    stamp: Option<OrderStamp>,
    order: Vec<u32>,
}

/// What a kept order's keys were computed from.
#[derive(Debug, PartialEq)]
struct OrderStamp {
    key: SortKey,
    table_id: u64,
    /// Per source, the spike threshold a spike fraction counts over (empty for other keys).
    kappas: Vec<u64>,
}

/// A filtered list where fewer than one in this many episodes pass sorts them alone (the
/// subset costs less than a sort of every episode to keep),
/// unless the key's order over every episode is already kept.
const FEW_PASS: usize = 2;

impl OrderStamp {
    fn of(session: &Session, key: SortKey) -> Self {
        let kappas = match key {
            SortKey::SpikeFraction => (0..session.mixture().sources.len())
                .map(|s| session.thresholds(s).spike_sigma.to_bits())
                .collect(),
            _ => Vec::new(),
        };
        OrderStamp { key, table_id: session.table_id(), kappas }
    }
}

impl SortCache {
    /// Whether `key`'s order over the session's episodes is kept as it stands.
    fn holds(&self, session: &Session, key: SortKey) -> bool {
        self.stamp.as_ref() == Some(&OrderStamp::of(session, key))
    }

    /// Every episode in `key`'s order, sorted again only when the table or what the key
    /// reads of the thresholds changed since the last call.
    fn order(&mut self, session: &Session, key: SortKey) -> &[u32] {
        let stamp = OrderStamp::of(session, key);
        if self.stamp.as_ref() != Some(&stamp) {
            let episodes = session.episodes();
            self.order = stable_order(episodes, |e| key.value(session, e), THREADED_SORT);
            self.stamp = Some(stamp);
        }
        &self.order
    }
}

/// Lists at least this long compute and sort their keys on threads (a million spike
/// fractions take tens of milliseconds on one, their sort another twenty).
const THREADED_SORT: usize = 100_000;

/// Positions of `items` in the total order of their keys (NaN last), ties in position
/// order: what a stable sort gives. A million keys sort as plain integers — each key
/// rounded to f32 (which keeps the order) above its position — and only runs that tie in
/// f32 are then put in exact order, since a comparison sort of (f64, position) pairs alone
/// spends most of the list's frame budget. Lists of at least `min_threaded` items compute
/// and sort their keys in one part per thread, whose sorted runs one merge then joins.
fn stable_order<T: Sync>(items: &[T], key: impl Fn(&T) -> f64 + Sync, min_threaded: usize) -> Vec<u32> {
    let mut keys = vec![0.0; items.len()];
    let mut packed = vec![0u64; items.len()];
    let fill = |first: usize, items: &[T], keys: &mut [f64], packed: &mut [u64]| {
        for (i, ((item, k), p)) in items.iter().zip(keys.iter_mut()).zip(packed.iter_mut()).enumerate() {
            *k = key(item);
            *p = (u64::from(f32_order(*k)) << 32) | (first + i) as u64;
        }
        packed.sort_unstable();
    };
    let parts = if items.len() < min_threaded.max(2) {
        1
    } else {
        std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
    };
    let part = items.len().div_ceil(parts).max(1);
    let fill = &fill;
    let jobs = items.chunks(part).zip(keys.chunks_mut(part)).zip(packed.chunks_mut(part)).enumerate();
    run_all(
        jobs.map(|(i, ((items, keys), packed))| {
            Box::new(move || fill(i * part, items, keys, packed)) as Job<'_>
        })
        .collect(),
    );
    if parts > 1 {
        // The standard stable sort finds the parts' sorted runs and merges them.
        packed.sort();
    }
    let mut order: Vec<u32> = packed.iter().map(|p| *p as u32).collect();
    let mut start = 0;
    for run in packed.chunk_by(|a, b| a >> 32 == b >> 32) {
        let end = start + run.len();
        if run.len() > 1 {
            order[start..end].sort_by(|a, b| keys[*a as usize].total_cmp(&keys[*b as usize]));
        }
        start = end;
    }
    order
}

/// `x` rounded to f32, as an integer in f32's total order (NaN of either sign at its end).
fn f32_order(x: f64) -> u32 {
    let b = if x.is_nan() { f32::NAN.copysign(x as f32) } else { x as f32 }.to_bits();
    if b >> 31 == 1 { !b } else { b | 1 << 31 }
}

/// Filter controls; returns true when the filter changed.
pub fn filter_bar(ui: &mut egui::Ui, session: &Session, f: &mut ListFilter) -> bool {
    let before = f.clone();
    ui.horizontal_wrapped(|ui| {
        egui::ComboBox::new("filter-source", "source")
            .selected_text(f.source.map_or("all sources".to_owned(), |s| session.source_name(s).to_owned()))
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut f.source, None, "all sources");
                for s in 0..session.mixture().sources.len() {
                    ui.selectable_value(&mut f.source, Some(s), session.source_name(s));
                }
            });
        egui::ComboBox::new("filter-kind", "kind")
            .selected_text(f.kind.map_or("any kind", SourceKind::as_str))
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut f.kind, None, "any kind");
                ui.selectable_value(&mut f.kind, Some(SourceKind::Robot), "robot");
                ui.selectable_value(&mut f.kind, Some(SourceKind::HumanVideo), "human_video");
            });
        egui::ComboBox::new("filter-verdict", "verdict")
            .selected_text(f.verdict.map_or("any verdict", Verdict::as_str))
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut f.verdict, None, "any verdict");
                for v in [Verdict::Keep, Verdict::Reject, Verdict::Fixup] {
                    ui.selectable_value(&mut f.verdict, Some(v), v.as_str());
                }
            });
        egui::ComboBox::new("filter-rule", "rule")
            .selected_text(f.rule.map_or("any rule", Rule::id))
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut f.rule, None, "any rule");
                for r in Rule::ALL {
                    ui.selectable_value(&mut f.rule, Some(r), r.id());
                }
            });
        egui::ComboBox::new("sort", "sort by").selected_text(f.sort.label()).show_ui(ui, |ui| {
            for k in SortKey::ALL {
                ui.selectable_value(&mut f.sort, k, k.label());
            }
        });
        ui.checkbox(&mut f.descending, "desc");
    });
    *f != before
}

/// The rows (positions in [`Session::episodes`]); returns the clicked episode.
pub fn list(
    ui: &mut egui::Ui,
    session: &Session,
    rows: &[u32],
    selected: Option<EpisodeRef>,
) -> Option<EpisodeRef> {
    let mut clicked = None;
    let row_height = ui.text_style_height(&egui::TextStyle::Body) + 4.0;
    egui::ScrollArea::vertical().auto_shrink([false, false]).show_rows(
        ui,
        row_height,
        rows.len(),
        |ui, range| {
            for e in rows[range].iter().map(|i| &session.episodes()[*i as usize]) {
                let v = session.verdict(e);
                let fired: Vec<&str> = session.fired(e).into_iter().map(Rule::id).collect();
                let text = format!(
                    "{:<12} #{:<5} {:>5.1} s  {}",
                    session.source_name(e.source),
                    session.table().episode_index[e.row],
                    session.table().duration_s[e.row],
                    fired.join(", ")
                );
                ui.horizontal(|ui| {
                    ui.label(
                        RichText::new(format!("{:<6}", v.as_str().to_uppercase()))
                            .monospace()
                            .color(verdict_color(v)),
                    );
                    // The review mark: a label decided it (*), or the reviewers disagree (!).
                    let mark = match session.review_of(e.row) {
                        Some(r) if r.conflict => "!",
                        Some(r) if r.label.is_some() => "*",
                        _ => " ",
                    };
                    ui.label(RichText::new(mark).monospace())
                        .on_hover_text("* reviewed · ! reviewers disagree");
                    if ui.selectable_label(selected == Some(*e), RichText::new(text).monospace()).clicked() {
                        clicked = Some(*e);
                    }
                });
            }
        },
    );
    clicked
}

/// The next (or previous) flagged episode after `current` in `rows`.
pub fn next_flagged(
    session: &Session,
    rows: &[u32],
    current: Option<EpisodeRef>,
    forward: bool,
) -> Option<EpisodeRef> {
    next_where(session, rows, current, forward, |e| session.verdict(e) != Verdict::Keep)
}

/// The next (or previous) episode after `current` in `rows` that `wanted` accepts, wrapping
/// around; from the first row when `current` is not listed.
pub fn next_where(
    session: &Session,
    rows: &[u32],
    current: Option<EpisodeRef>,
    forward: bool,
    wanted: impl Fn(&EpisodeRef) -> bool,
) -> Option<EpisodeRef> {
    let episodes = session.episodes();
    let start = current.and_then(|c| rows.iter().position(|i| episodes[*i as usize] == c));
    let n = rows.len();
    (1..=n)
        .map(|k| match (start, forward) {
            (Some(s), true) => (s + k) % n,
            (Some(s), false) => (s + n - k % n) % n,
            (None, _) => k - 1,
        })
        .map(|i| episodes[rows[i] as usize])
        .find(|e| wanted(e))
}

#[cfg(test)]
mod tests {
    use super::stable_order;

    #[test]
    fn stable_order_is_a_stable_sort_by_total_order() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        // Many exact ties; values apart only past f32's precision; NaN of both signs,
        // infinities, signed zeros, f64 beyond f32's range; any bits at all.
        let specials = [f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0, 1e300, -1e-300];
        let cases: [&dyn Fn(u64) -> f64; 4] = [
            &|r| (r % 7) as f64,
            &|r| 1.0 + (r % 1000) as f64 * 1e-12,
            &|r| specials[(r % 8) as usize],
            &|r| f64::from_bits(r),
        ];
        for case in cases {
            let keys: Vec<f64> = (0..5000).map(|_| case(next())).collect();
            // One part, and one part per thread (a part of 1, 2 and many items).
            for (n, min_threaded) in [(5000, usize::MAX), (5000, 0), (3, 0), (1, 0), (0, 0)] {
                let keys = &keys[..n];
                let mut want: Vec<u32> = (0..n as u32).collect();
                want.sort_by(|a, b| keys[*a as usize].total_cmp(&keys[*b as usize]));
                assert_eq!(
                    stable_order(keys, |k| *k, min_threaded),
                    want,
                    "{n} keys, threaded from {min_threaded}"
                );
            }
        }
    }
}
