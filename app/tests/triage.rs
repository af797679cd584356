//! Metadata-first triage (`qc --triage`) against the full scan: every rule the metadata
//! decide must come out as the scan decides it, under a sweep of thresholds, on the demo
//! and on datasets written by the LeRobot library (v2.1 and v3.0).

mod common;

use std::process::Command;

use acego_core::qc::rules::check;
use acego_core::qc::{Check, QcThresholds, Rule, Triaged, caption_ok};
use acego_loaders::mixture::{Mixture, open_path};
use acego_loaders::scan::{ScanOptions, scan};
use common::{acego, copy_dir, lerobot_python, tmp};

const DECIDED: [Rule; 4] = [Rule::Duration, Rule::Caption, Rule::Static, Rule::CompleteContiguous];

/// Threshold sets around the defaults: each key swept on its own.
fn sweep(base: &QcThresholds) -> Vec<QcThresholds> {
    let mut out = vec![base.clone()];
    let mut with = |edit: &dyn Fn(&mut QcThresholds)| {
        let mut t = base.clone();
        edit(&mut t);
        out.push(t);
    };
    for d in [1.0, 4.0, 5.0, 5.2, 5.3, 6.0, 8.0, 12.0] {
        with(&|t| t.duration_min_s = d);
        with(&|t| {
            t.duration_applies_to_robots = true;
            t.duration_max_s = d;
            t.duration_min_s = t.duration_min_s.min(d);
        });
    }
    for e in [0.0, 1e-9, 1e-6, 1e-4, 1e-2, 1.0, 10.0, 100.0, 1e3, 1e4, 1e6] {
        with(&|t| t.static_energy = e);
    }
    for f in [0.0, 1e-3, 0.01, 0.1, 0.5, 2.0] {
        with(&|t| t.timestamp_tolerance_frac = f);
    }
    with(&|t| t.caption_required = !t.caption_required);
    out
}

fn kind(c: Check) -> &'static str {
    match c {
        Check::NotApplicable => "not applicable",
        Check::Pass { .. } => "pass",
        Check::Fire { .. } => "fire",
    }
}

/// Compare triage with a scan of `mixture` over the sweep; returns, per rule of
/// [`DECIDED`], how often triage decided it to fire and to pass (or not apply).
fn agreement(mixture: &Mixture) -> [[usize; 2]; 4] {
    let table = scan(mixture, &ScanOptions { video_sync: false, ..Default::default() }, &mut |_, _| {});
    let (triage, problems) = acego_loaders::triage::triage(mixture);
    assert!(problems.is_empty(), "{problems:?}");
    assert_eq!(triage.len(), table.len());
    let base = acego_session::thresholds_in_force(mixture);
    let mut decided = [[0usize; 2]; 4];
    for (s, base) in base.iter().enumerate() {
        for t in sweep(base) {
            for (i, row) in triage.rows.iter().enumerate().filter(|(_, r)| usize::from(r.source) == s) {
                let j = (0..table.len())
                    .find(|&j| table.source[j] == row.source && table.episode_index[j] == row.episode_index)
                    .expect("the scan has the episode");
                assert!(table.error(j).is_none(), "{:?}", table.error(j));
                let caption = caption_ok(&table.tasks[table.task[j] as usize], &t);
                for (k, rule) in DECIDED.into_iter().enumerate() {
                    let Triaged::Decided(triaged) = triage.check(i, rule, &t) else { continue };
                    let scanned = check(&table, j, rule, &t, caption);
                    assert_eq!(
                        kind(triaged),
                        kind(scanned),
                        "{} episode {}, {}: triage {triaged:?}, scan {scanned:?}",
                        mixture.sources[s].config.name,
                        row.episode_index,
                        rule.id()
                    );
                    decided[k][usize::from(!matches!(triaged, Check::Fire { .. }))] += 1;
                }
            }
        }
    }
    decided
}

#[test]
fn triage_agrees_with_the_scan_on_the_demo() {
    let dir = tmp("triage-demo");
    assert!(acego(&["demo", "--out", dir.to_str().unwrap()]).status.success());
    let decided = agreement(&open_path(&dir.join("mixture.toml")).unwrap());
    // Every covered rule is decided both ways somewhere in the sweep (the demo plants a
    // short, a long, a static, an uncaptioned and a timestamp-gap episode).
    for (rule, [fire, other]) in DECIDED.iter().zip(decided) {
        assert!(fire > 0, "{} never decided to fire", rule.id());
        if *rule != Rule::CompleteContiguous {
            assert!(other > 0, "{} never decided to pass", rule.id());
        }
    }
}

/// The shared LeRobot-written datasets (v2.1 by lerobot 0.3.3, v3.0 by 0.6.1) read as a
/// human `ace16` source, and the demo's sources rewritten by LeRobot 0.6.1 itself (its own
/// per-episode statistics, NaN where the data has NaN).
#[test]
fn triage_agrees_with_the_scan_on_lerobot_written_datasets() {
    let Some(v21) = common::shared("synthetic_bimanual_v21") else { return };
    let Some(v30) = common::shared("synthetic_bimanual_v30") else { return };
    let dir = tmp("triage-lerobot");
    let mut toml = String::new();
    for (name, path) in [("v21", &v21), ("v30", &v30)] {
        toml += &format!(
            "[[source]]\nname = \"{name}\"\nkind = \"human_video\"\npath = \"{}\"\nlayout = \"ace16\"\n\n",
            path.display()
        );
    }
    std::fs::write(dir.join("mixture.toml"), &toml).unwrap();
    let decided = agreement(&open_path(&dir.join("mixture.toml")).unwrap());
    // 157-frame episodes at 30 fps (5.2 s): the duration sweep crosses them.
    assert!(decided[0][0] > 0 && decided[0][1] > 0, "{decided:?}");
    // Their α channels cross 0.5 within each episode, so whether a hand has a speed at all
    // is for the scan to say: `static` stays open.
    assert_eq!(decided[2], [0, 0], "{decided:?}");

    let Some(python) = lerobot_python() else { return };
    let demo = tmp("triage-lerobot-demo");
    assert!(acego(&["demo", "--out", demo.to_str().unwrap()]).status.success());
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/lerobot/rewrite.py");
    for (from, to) in [("ego_demo", "ego"), ("robot_demo", "robot")] {
        let made = Command::new(&python).arg(script).arg(demo.join(from)).arg(dir.join(to)).output().unwrap();
        assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    }
    let toml = "[[source]]\nname = \"ego\"\nkind = \"human_video\"\npath = \"ego\"\nlayout = \"hand_pose\"\n\n\
                [[source]]\nname = \"robot\"\nkind = \"robot\"\npath = \"robot\"\nlayout = \"eef_cam\"\n";
    std::fs::write(dir.join("rewritten.toml"), toml).unwrap();
    let mixture = open_path(&dir.join("rewritten.toml")).unwrap();
    let decided = agreement(&mixture);
    assert!(decided[2][0] > 0 && decided[2][1] > 0, "static decided both ways: {decided:?}");
    // Under the defaults: the short and the long episode, the static one, the uncaptioned one.
    let report = acego_session::TriageReport::of(&mixture, &acego_session::thresholds_in_force(&mixture));
    let rejected: Vec<(usize, u32, &str)> = report
        .rows
        .iter()
        .flat_map(|r| r.reasons.iter().map(move |x| (r.source, r.episode_index, x.rule.id())))
        .collect();
    assert_eq!(rejected, [(0, 3, "duration"), (0, 4, "duration"), (0, 6, "static"), (0, 11, "caption")]);
}

/// `qc --triage` reads no episode data: with every data and video file gone it says what it
/// says with them, and `--fail-on` gates on decided rules.
#[test]
fn qc_triage_reads_metadata_only() {
    let dir = tmp("triage-cli");
    assert!(acego(&["demo", "--out", dir.join("demo").to_str().unwrap()]).status.success());
    let intact = acego(&["qc", "--triage", "--json", dir.join("demo/mixture.toml").to_str().unwrap()]);
    assert!(intact.status.success(), "{}", String::from_utf8_lossy(&intact.stderr));
    let v: serde_json::Value = serde_json::from_slice(&intact.stdout).unwrap();
    let ego = &v["episodes"].as_array().unwrap()[6];
    assert_eq!((ego["episode_index"].as_u64(), ego["verdict"].as_str()), (Some(6), Some("reject")));
    assert_eq!(ego["reasons"][0]["rule"], "static");
    assert!(ego["open"].as_array().unwrap().iter().any(|r| r == "spike"));

    copy_dir(&dir.join("demo"), &dir.join("bare"));
    for source in ["ego_demo", "robot_demo"] {
        std::fs::remove_dir_all(dir.join("bare").join(source).join("data")).unwrap();
        std::fs::remove_dir_all(dir.join("bare").join(source).join("videos")).ok();
    }
    let bare = acego(&["qc", "--triage", "--json", dir.join("bare/mixture.toml").to_str().unwrap()]);
    assert!(bare.status.success(), "{}", String::from_utf8_lossy(&bare.stderr));
    assert_eq!(bare.stdout, intact.stdout);

    let gated =
        acego(&["qc", dir.join("bare/mixture.toml").to_str().unwrap(), "--triage", "--fail-on", "static"]);
    assert_eq!(gated.status.code(), Some(1));
    let text = String::from_utf8_lossy(&gated.stdout);
    assert!(text.contains("ego_demo") && text.contains("no episode data read"), "{text}");
    let spike =
        acego(&["qc", dir.join("bare/mixture.toml").to_str().unwrap(), "--triage", "--fail-on", "spike"]);
    assert_eq!(spike.status.code(), Some(0), "spike is never decided from metadata");
}

/// Hostile recorded statistics (a LeRobot-written v2.1 dataset with its episodes_stats.jsonl
/// replaced): bare NaN, wrong types, ragged and absurd ranges, deep nesting, an episode that
/// does not exist. Triage still answers, decides nothing from them, and never panics.
#[test]
fn hostile_recorded_statistics_decide_nothing() {
    let Some(v21) = common::shared("synthetic_bimanual_v21") else { return };
    let dir = tmp("triage-hostile");
    copy_dir(&v21, &dir.join("v21"));
    let deep = format!("{}1{}", "[".repeat(10_000), "]".repeat(10_000));
    let lines = [
        r#"{"episode_index": 0, "stats": {"frame_index": {"min": [NaN], "max": [3]}}}"#.to_owned(),
        r#"{"episode_index": 1, "stats": {"frame_index": {"min": "zero", "max": [1e308, 2]}, "timestamp": {"min": [0], "max": []}}}"#.to_owned(),
        r#"{"episode_index": 2, "stats": {"action": {"min": [1, 2], "max": [0]}, "timestamp": {"min": [-1e308], "max": [1e308]}}}"#.to_owned(),
        format!(r#"{{"episode_index": 2, "stats": {deep}}}"#),
        r#"{"episode_index": 18446744073709551615, "stats": {}}"#.to_owned(),
        "not json at all".to_owned(),
    ];
    std::fs::write(dir.join("v21/meta/episodes_stats.jsonl"), lines.join("\n")).unwrap();
    let toml = "[[source]]\nname = \"v21\"\nkind = \"human_video\"\npath = \"v21\"\nlayout = \"ace16\"\n";
    std::fs::write(dir.join("mixture.toml"), toml).unwrap();
    let out = acego(&["qc", "--triage", "--json", dir.join("mixture.toml").to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for e in v["episodes"].as_array().unwrap() {
        let open: Vec<&str> = e["open"].as_array().unwrap().iter().filter_map(|r| r.as_str()).collect();
        assert!(open.contains(&"static") && open.contains(&"complete.contiguous"), "{e}");
    }
    // Only the index decides: episode lengths and narrations are fine, so nothing is rejected.
    assert_eq!(v["sources"][0]["rejected"], 0, "{v}");
}
