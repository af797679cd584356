//! The QC engine on the demo mixture: every injected defect is caught by exactly its rule,
//! clean episodes are kept, the rules agree with their definitions on the raw actions for
//! random thresholds, and the live re-verdict equals a full evaluation.

use std::sync::{Arc, OnceLock};

use acego_core::qc::StatsTable;
use acego_core::qc::{QcThresholds, Rule, Verdict, evaluate};
use acego_loaders::MemorySource;
use acego_loaders::demo::{self, DEFECTS};
use acego_loaders::mixture::Mixture;
use acego_loaders::scan::{ScanOptions, scan};
use acego_testkit::Rng;

fn scanned() -> &'static (Mixture, StatsTable) {
    static S: OnceLock<(Mixture, StatsTable)> = OnceLock::new();
    S.get_or_init(|| {
        let (_, files) = demo::in_memory().unwrap();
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
    let eval = evaluate(s, &thresholds(m));
    let mut report = String::new();
    let mut ok = true;
    for i in 0..s.len() {
        let source = &m.sources[usize::from(s.source[i])].config.name;
        let ep = s.episode_index[i] as usize;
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

fn random_thresholds(rng: &mut Rng) -> QcThresholds {
    QcThresholds {
        duration_min_s: rng.range(2.0, 6.0),
        duration_max_s: rng.range(10.0, 40.0),
        static_energy: 10f64.powf(rng.range(-7.0, -1.0)),
        spike_sigma: rng.range(1.0, 5.0),
        spike_fraction: rng.range(0.0, 0.2),
        bimanual_distance_min_m: rng.range(0.0, 0.3),
        bimanual_distance_max_m: rng.range(0.3, 1.5),
        bimanual_order_fraction: rng.range(0.0, 1.0),
        gripper_spread_min_m: rng.range(0.0, 0.05),
        projection_min_fraction: rng.range(0.0, 1.0),
        quat_tolerance: 10f64.powf(rng.range(-4.0, -0.5)),
        timestamp_tolerance_frac: rng.range(0.1, 6.0),
        ..QcThresholds::default()
    }
}

/// The spike rule straight from the definition, on the episode's own actions: v_t = ‖Δp_t‖
/// over steps with an active predecessor, z_t = (v_t − μ)/σ as f32, count z_t > κ.
/// Returns whether count > ρ·n for either hand, and the larger fraction count / n.
fn spike_direct(actions: &[acego_core::action::UnifiedAction], kappa: f64, rho: f64) -> (bool, f64) {
    let (mut fires, mut worst) = (false, 0.0f64);
    for arm in acego_core::action::Arm::BOTH {
        let v: Vec<f64> = (1..actions.len())
            .filter_map(|t| {
                Some((actions[t].active_position(arm)? - actions[t - 1].active_position(arm)?).norm())
            })
            .collect();
        if v.len() < 2 {
            continue;
        }
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
        let count = v.iter().filter(|x| sd > 0.0 && (((*x - mean) / sd) as f32) > kappa as f32).count();
        fires |= count as f64 > rho * n;
        worst = worst.max(count as f64 / n);
    }
    (fires, worst)
}

#[test]
fn rules_agree_with_their_definitions_and_live_updates_with_full_evaluation() {
    let (m, s) = scanned();
    let mut rng = Rng(42);
    let loaded: Vec<_> = (0..s.len())
        .map(|i| m.sources[usize::from(s.source[i])].load_episode(s.episode_index[i] as usize).unwrap())
        .collect();
    let (mut incremental, _) = acego_core::qc::LiveEvaluation::new(s, &thresholds(m));
    let mut per_source = thresholds(m);
    let (mut exact, mut inexact) = (0, 0);
    for round in 0..500 {
        // Whole random sets on every source, or one threshold of one source at a time (as a
        // curator drags a slider), alternating between the sources.
        if round % 3 == 0 {
            per_source = m.sources.iter().map(|_| random_thresholds(&mut rng)).collect();
        } else {
            let k = round % per_source.len();
            match round % 4 {
                0 | 1 => per_source[k].spike_sigma = rng.range(1.0, 5.0),
                2 => per_source[k].spike_fraction = rng.range(0.0, 0.3),
                _ => per_source[k].duration_min_s = rng.range(2.0, 6.0),
            }
        }
        let full = evaluate(s, &per_source);
        assert_eq!(incremental.update(s, &per_source), full, "incremental update, round {round}");
        for (i, ep) in loaded.iter().enumerate() {
            let t = &per_source[usize::from(s.source[i])];
            let (fires, fraction) =
                spike_direct(&ep.actions.as_ref().unwrap().actions, t.spike_sigma, t.spike_fraction);
            // Exact unless the stored statistic says it interpolated (ρ·n past the kept z).
            if s.spike_inexact(i, t.spike_sigma, t.spike_fraction) {
                inexact += 1;
            } else {
                exact += 1;
                assert_eq!(fires, full.rows[i].fired(Rule::Spike), "round {round}, row {i}");
            }
            let cached = s.spike_fraction(i, 0, t.spike_sigma).max(s.spike_fraction(i, 1, t.spike_sigma));
            if cached * f64::from(s.spike[i][0].steps.max(s.spike[i][1].steps))
                < acego_core::qc::SPIKE_KEPT as f64
            {
                assert!((fraction - cached).abs() < 1e-12, "round {round}, row {i}: {fraction} vs {cached}");
            }
            let d = s.duration_s[i];
            let duration_bad = s.is_human[i] && (d < t.duration_min_s || d > t.duration_max_s);
            assert_eq!(duration_bad, full.rows[i].fired(Rule::Duration));
        }
    }
    assert!(inexact * 20 < exact, "interpolated spike verdicts are rare: {inexact} of {}", exact + inexact);
}

#[test]
fn lerobot_written_datasets_scan_without_errors() {
    for name in ["synthetic_bimanual_v21", "synthetic_bimanual_v30"] {
        let Some(dir) = acego_testkit::shared_dataset(name) else { return };
        let m = acego_loaders::mixture::open_path(&dir).unwrap();
        let s = scan(&m, &ScanOptions::default(), &mut |_, _| {});
        assert_eq!(s.len(), 3);
        assert!(s.errors.is_empty(), "{:?}", s.errors);
        // Layout-independent rules ran: the AV1 video is in sync with the rows.
        assert!(s.sync_offset_s.iter().all(|o| *o < 1.0 / 60.0), "{:?}", s.sync_offset_s);
        let eval = evaluate(&s, &thresholds(&m));
        assert!(eval.rows.iter().all(|r| !r.applies(Rule::Spike) && r.applies(Rule::Sync)));
        assert_eq!(eval.sources[0].kept, 3);
    }
}

#[test]
fn an_unreadable_episode_is_rejected_and_the_scan_goes_on() {
    let Some(dir) = acego_testkit::shared_dataset("synthetic_bimanual_v21") else { return };
    let mut files =
        MemorySource::copy_tree(&acego_loaders::bytes_source::LocalSource::new(&dir), "").unwrap();
    let broken = "data/chunk-000/episode_000001.parquet";
    let bytes = acego_loaders::ByteSource::read_all(&files, broken).unwrap();
    files.insert(broken, bytes[..bytes.len() / 3].to_vec());
    let m = Mixture::open_folder(Arc::new(files), "", "broken").unwrap();
    let s = scan(&m, &ScanOptions::default(), &mut |_, _| {});
    assert_eq!(s.len(), 3);
    let error = s.error(1).expect("episode 1 is unreadable");
    assert!(error.contains("episode_000001.parquet"), "{error}");
    assert!(s.error(0).is_none() && s.error(2).is_none());
    let eval = evaluate(&s, &thresholds(&m));
    assert_eq!(eval.rows[1].verdict, Verdict::Reject);
    assert_eq!(eval.rows[1].fired_rules().collect::<Vec<_>>(), [Rule::Unreadable]);
}
