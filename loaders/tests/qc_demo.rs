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

/// SplitMix64 for reproducible random threshold sets.
struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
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
fn live_reverdict_equals_full_recomputation() {
    let (m, s) = scanned();
    let mut rng = Rng(42);
    let loaded: Vec<_> = (0..s.table.len())
        .map(|i| {
            m.sources[usize::from(s.table.source[i])].load_episode(s.table.episode_index[i] as usize).unwrap()
        })
        .collect();
    for round in 0..60 {
        let per_source: Vec<QcThresholds> = m.sources.iter().map(|_| random_thresholds(&mut rng)).collect();
        let live = evaluate(&s.table, &per_source);
        // Full recomputation: every episode read and its statistics computed again.
        let fresh = scan(m, &ScanOptions::default(), &mut |_, _| {});
        // Debug text compares NaN ("not applicable") fields as equal, unlike `==`.
        assert!(
            format!("{:?}", fresh.table) == format!("{:?}", s.table),
            "statistics do not depend on thresholds"
        );
        assert_eq!(evaluate(&fresh.table, &per_source), live, "round {round}");
        // And the spike rule against its definition on the raw actions.
        for (i, ep) in loaded.iter().enumerate() {
            let t = &per_source[usize::from(s.table.source[i])];
            let (fires, fraction) =
                spike_direct(&ep.actions.as_ref().unwrap().actions, t.spike_sigma, t.spike_fraction);
            let cached =
                s.table.spike_fraction(i, 0, t.spike_sigma).max(s.table.spike_fraction(i, 1, t.spike_sigma));
            assert_eq!(fires, live.rows[i].fired(Rule::Spike), "round {round}, row {i}");
            if cached < 0.5 {
                assert_eq!(fraction, cached, "round {round}, row {i}");
            }
        }
        if round >= 3 {
            break; // re-scanning is the slow part; the cheap checks below cover many more sets
        }
    }
    let (mut incremental, _) = acego_core::qc::LiveEvaluation::new(&s.table, &thresholds(m));
    for round in 0..500 {
        let mut per_source: Vec<QcThresholds> =
            m.sources.iter().map(|_| random_thresholds(&mut rng)).collect();
        if round % 2 == 1 {
            // One threshold at a time, as a curator drags a slider.
            per_source = thresholds(m);
            per_source[round % 2].spike_sigma = rng.range(1.0, 5.0);
        }
        let live = evaluate(&s.table, &per_source);
        assert_eq!(incremental.update(&s.table, &per_source), live, "incremental update, round {round}");
        // Verdict bits and reasons come from the same checks.
        let eval_reasons = acego_loaders::manifest::rows(m, &s.table, &live, &per_source);
        for (i, r) in eval_reasons.iter().enumerate() {
            let fired: Vec<&str> = live.rows[i].fired_rules().map(Rule::id).collect();
            assert_eq!(fired, r.reasons.iter().map(|x| x.rule).collect::<Vec<_>>(), "round {round}, row {i}");
        }
        for (i, ep) in loaded.iter().enumerate() {
            let t = &per_source[usize::from(s.table.source[i])];
            let (fires, _) =
                spike_direct(&ep.actions.as_ref().unwrap().actions, t.spike_sigma, t.spike_fraction);
            assert_eq!(fires, live.rows[i].fired(Rule::Spike), "round {round}, row {i}");
            let d = s.table.duration_s[i];
            let duration_bad = s.table.is_human[i] && (d < t.duration_min_s || d > t.duration_max_s);
            assert_eq!(duration_bad, live.rows[i].fired(Rule::Duration));
        }
    }
}

#[test]
fn manifest_round_trips_through_parquet_and_jsonl() {
    use acego_loaders::manifest;
    let (m, s) = scanned();
    let t = thresholds(m);
    let eval = evaluate(&s.table, &t);
    let rows = manifest::rows(m, &s.table, &eval, &t);
    let jsonl = manifest::manifest_jsonl(m, &rows, "acego-view test");
    let lines: Vec<serde_json::Value> =
        String::from_utf8(jsonl).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), rows.len() + 1);
    assert_eq!(lines[0]["type"], "header");
    assert_eq!(lines[0]["config"]["qc"]["spike_sigma"], 3.0);
    assert_eq!(lines[8]["source"], "ego_demo");
    assert_eq!(lines[8]["episode_index"], 7);
    assert_eq!(lines[8]["reasons"][0]["rule"], "spike");
    let bytes = manifest::manifest_parquet(m, &rows, "acego-view test").unwrap();
    let reader =
        parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(bytes::Bytes::from(bytes))
            .unwrap();
    let kv = reader.metadata().file_metadata().key_value_metadata().unwrap().clone();
    assert!(
        kv.iter()
            .any(|k| k.key == "acego_view.tool_version" && k.value.as_deref() == Some("acego-view test"))
    );
    let batches: Vec<_> = reader.build().unwrap().collect::<Result<_, _>>().unwrap();
    let data = acego_loaders::columns::from_batches(&batches).unwrap();
    assert_eq!(data.len, rows.len());
    assert!(data.get("reasons").is_none(), "list<struct> columns are skipped, not an error");
    let (hours, _) = data.numeric("hours").unwrap();
    assert!(hours.iter().zip(&rows).all(|(h, r)| *h == r.hours));
    let Some(acego_loaders::columns::Column::Text { values }) = data.get("verdict") else { panic!() };
    let verdicts: Vec<&str> = values.iter().map(|v| v.as_deref().unwrap()).collect();
    assert_eq!(verdicts, rows.iter().map(|r| r.verdict).collect::<Vec<_>>());
}

#[test]
fn lerobot_written_datasets_scan_without_errors() {
    for name in ["synthetic_bimanual_v21", "synthetic_bimanual_v30"] {
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/lerobot").join(name);
        if !dir.exists() {
            eprintln!("skipping: {} is absent", dir.display());
            return;
        }
        let m = acego_loaders::mixture::open_path(&dir).unwrap();
        let s = scan(&m, &ScanOptions::default(), &mut |_, _| {});
        assert_eq!(s.table.len(), 3);
        assert!(s.table.errors.is_empty(), "{:?}", s.table.errors);
        // Layout-independent rules ran: the AV1 video is in sync with the rows.
        assert!(s.table.sync_offset_s.iter().all(|o| *o < 1.0 / 60.0), "{:?}", s.table.sync_offset_s);
        let eval = evaluate(&s.table, &thresholds(&m));
        assert!(eval.rows.iter().all(|r| !r.applies(Rule::Spike) && r.applies(Rule::Sync)));
        assert_eq!(eval.sources[0].kept, 3);
    }
}

#[test]
fn an_unreadable_episode_is_rejected_and_the_scan_goes_on() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/data/lerobot/synthetic_bimanual_v21");
    if !dir.exists() {
        eprintln!("skipping: {} is absent", dir.display());
        return;
    }
    let mut files =
        MemorySource::copy_tree(&acego_loaders::bytes_source::LocalSource::new(&dir), "").unwrap();
    let broken = "data/chunk-000/episode_000001.parquet";
    let bytes = acego_loaders::ByteSource::read_all(&files, broken).unwrap();
    files.insert(broken, bytes[..bytes.len() / 3].to_vec());
    let m = Mixture::open_folder(Arc::new(files), "", "broken").unwrap();
    let s = scan(&m, &ScanOptions::default(), &mut |_, _| {});
    assert_eq!(s.table.len(), 3);
    let error = s.table.error(1).expect("episode 1 is unreadable");
    assert!(error.contains("episode_000001.parquet"), "{error}");
    assert!(s.table.error(0).is_none() && s.table.error(2).is_none());
    let eval = evaluate(&s.table, &thresholds(&m));
    assert_eq!(eval.rows[1].verdict, Verdict::Reject);
    assert_eq!(eval.rows[1].fired_rules().collect::<Vec<_>>(), [Rule::Unreadable]);
    let rows = acego_loaders::manifest::rows(&m, &s.table, &eval, &thresholds(&m));
    let json = acego_loaders::manifest::summary_json(&m, &eval, &rows, "t");
    assert_eq!(json["episodes"][1]["reasons"][0]["rule"], "unreadable");
    assert!(json["episodes"][1]["reasons"][0]["error"].as_str().unwrap().contains("episode_000001.parquet"));
}

#[test]
fn reliability_weights_for_the_viewers() {
    let (m, s) = scanned();
    let t = thresholds(m);
    let eval = evaluate(&s.table, &t);
    let summary = acego_loaders::summary::summarize(m, s, &eval);
    let human = &summary.sources[0];
    let r = human.reliability.as_ref().unwrap();
    assert!(r.tau.iter().all(|t| t.jump_m > 0.0 && t.jerk_m > 0.0));
    assert!(r.w_data.iter().all(|w| (0.25..=1.0).contains(w)));
    let ep = m.sources[0].load_episode(7).unwrap(); // the spike episode
    let actions = &ep.actions.unwrap().actions;
    let mask: Vec<[bool; 2]> = actions
        .iter()
        .map(|a| [a.is_active(acego_core::action::Arm::Left), a.is_active(acego_core::action::Arm::Right)])
        .collect();
    let w = human.weights(actions, &mask, &m.config.reliability);
    assert_eq!(w.len(), actions.len());
    // The glitch steps (every 25th frame from 12) are down-weighted, ordinary ones are not.
    assert!(w[12][0] < w[5][0] && w[12][0] >= 0.2 * r.w_data[0] - 1e-12, "{} vs {}", w[12][0], w[5][0]);
    assert!((w[5][0] - r.w_data[0]).abs() < 1e-12, "ρ = 1 · w_data · w_step = 1");
    assert!((w[5][3] - 0.001 * r.w_data[0]).abs() < 1e-12, "rotation channels get ρ_low");
    let robot = &summary.sources[1];
    assert_eq!(robot.weights(actions, &mask, &m.config.reliability)[5][0], 1.0, "robots: W = M");
    assert_eq!(robot.horizon_steps, 40);
    assert_eq!(human.horizon_steps, 60);
    assert!(summary.padding_grouped <= summary.padding_naive);
    assert!(human.coverage[0].area_m2 > 0.0 && summary.coverage_ratio[0].is_some());
}
