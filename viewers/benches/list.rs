//! The episode list at a million rows (default; `cargo bench -p acego-viewers --bench list
//! -- N`): filtering by rule and by verdict, and sorting by a statistic, as the list does
//! on every change of its filter. Prints milliseconds (min and median of 5); target < 50 ms.

use std::time::Instant;

use acego_core::qc::{Rule, Verdict};
use acego_session::Session;
use acego_viewers::episode_list::{ListFilter, SortKey, filtered};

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
        let mut times = Vec::new();
        let mut rows = 0;
        for _ in 0..5 {
            let t = Instant::now();
            rows = std::hint::black_box(filtered(&session, &filter)).len();
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(f64::total_cmp);
        println!(
            "filter + sort {what:<38} {rows:>8} rows: min {:>6.1} ms, median {:>6.1} ms",
            times[0], times[2]
        );
    }
}
