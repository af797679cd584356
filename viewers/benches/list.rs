//! The episode list at a million rows (default; `cargo bench -p acego-viewers --bench list
//! -- N`): filtering by rule and by verdict, and sorting by a statistic, as the list does
//! on every change of its filter — first with nothing kept (a new mixture, a new sort key,
//! an edit of what the key reads), then with the sort key's order kept from the change
//! before. Prints milliseconds (min and median of 5); target < 50 ms.

use std::time::Instant;

use acego_core::qc::{Rule, Verdict};
use acego_session::Session;
use acego_viewers::episode_list::{ListFilter, SortCache, SortKey, filtered};

#[path = "../../session/benches/synthetic.rs"]
mod synthetic;

fn main() {
    let n: usize = std::env::args().filter_map(|a| a.parse().ok()).next().unwrap_or(1_000_000);
    let t = Instant::now();
    let session = Session::new(synthetic::mixture(), synthetic::table(n));
    println!("{n} episodes built and opened in {:.1} s", t.elapsed().as_secs_f64());
    let cases = [
        ("everything, by index", ListFilter::default()),
        ("rule spike", ListFilter { rule: Some(Rule::Spike), ..Default::default() }),
        (
            "rejected, by duration",
            ListFilter { verdict: Some(Verdict::Reject), sort: SortKey::Duration, ..Default::default() },
        ),
        (
            "everything, by spike fraction",
            ListFilter { sort: SortKey::SpikeFraction, descending: true, ..Default::default() },
        ),
        (
            "source 0, by motion energy",
            ListFilter { source: Some(0), sort: SortKey::MotionEnergy, ..Default::default() },
        ),
        (
            "rule static, by inter-hand distance",
            ListFilter { rule: Some(Rule::Static), sort: SortKey::InterHandDistance, ..Default::default() },
        ),
    ];
    for (what, filter) in cases {
        let mut rows = 0;
        let mut time = |kept: &mut dyn FnMut() -> SortCache| {
            let mut times: Vec<f64> = (0..5)
                .map(|_| {
                    let mut orders = kept();
                    let t = Instant::now();
                    rows = std::hint::black_box(filtered(&session, &filter, &mut orders)).len();
                    t.elapsed().as_secs_f64() * 1e3
                })
                .collect();
            times.sort_by(f64::total_cmp);
            (times[0], times[2])
        };
        let (cold_min, cold_median) = time(&mut SortCache::default);
        // The order of the same key, kept from a filter change before (everything listed).
        let mut after_change = || {
            let mut orders = SortCache::default();
            filtered(&session, &ListFilter { sort: filter.sort, ..Default::default() }, &mut orders);
            orders
        };
        let (kept_min, kept_median) = time(&mut after_change);
        println!(
            "filter + sort {what:<38} {rows:>8} rows: min {cold_min:>6.1} ms, median {cold_median:>6.1} ms; \
             order kept: min {kept_min:>5.1} ms, median {kept_median:>5.1} ms"
        );
    }
}
