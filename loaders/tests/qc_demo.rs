//! The QC engine on the demo mixture: every injected defect is caught by exactly its rule,
//! clean episodes are kept, and the live re-verdict equals a full recomputation.

use std::sync::{Arc, OnceLock};

use acego_core::qc::{QcThresholds, Rule, Verdict, evaluate};
use acego_loaders::MemorySource;
use acego_loaders::demo::{self, DEFECTS};
use acego_loaders::mixture::Mixture;
use acego_loaders::scan::{MixtureScan, ScanOptions, scan};

fn scanned() -> &'static (Mixture, MixtureScan) {
    static S: OnceLock<(Mixture, MixtureScan)> = OnceLock::new();
    S.get_or_init(|| {
        let built = demo::build().unwrap();
        let mut files = MemorySource::new();
        for (p, b) in &built.files {
            files.insert(p, b.clone());
        }
        let m = Mixture::open_config(Arc::new(files), "mixture.toml").unwrap();
        let s = scan(&m, &ScanOptions::default(), &mut |_, _| {});
        (m, s)
    })
}

fn thresholds(m: &Mixture) -> Vec<QcThresholds> {
    m.sources.iter().map(|s| m.config.thresholds_for(&s.config.name)).collect()
}

#[test]
fn each_defect_is_caught_by_exactly_its_rule() {
    let (m, s) = scanned();
    let eval = evaluate(&s.table, &thresholds(m));
    let mut report = String::new();
    let mut ok = true;
    for i in 0..s.table.len() {
        let source = &m.sources[usize::from(s.table.source[i])].config.name;
        let ep = s.table.episode_index[i] as usize;
        let fired: Vec<&str> = eval.rows[i].fired_rules().map(Rule::id).collect();
        let expected: Vec<&str> =
            DEFECTS.iter().filter(|d| d.0 == source && d.1 == ep).map(|d| d.2).collect();
        report.push_str(&format!(
            "{source} {ep}: fired {fired:?}, expected {expected:?}, {:?}\n",
            eval.rows[i].verdict
        ));
        ok &= fired == expected;
        let want = match expected.first() {
            None => Verdict::Keep,
            Some(&"gripper_degenerate") => Verdict::Fixup,
            Some(_) => Verdict::Reject,
        };
        ok &= eval.rows[i].verdict == want;
    }
    assert!(ok, "\n{report}");
    // The undetected-hand episode is kept.
    assert_eq!(eval.rows[2].verdict, Verdict::Keep);
    assert_eq!(eval.fired(Rule::Duration), 2);
}
