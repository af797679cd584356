//! `acego-view qc` as a user and a CI job run it.

use std::process::{Command, Output};

mod common;

fn qc(args: &[&str]) -> Output {
    common::acego(&[&["qc"], args].concat())
}

#[test]
fn json_matches_the_summary_contract() {
    let out = qc(&["--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert!(v["tool_version"].as_str().unwrap().starts_with("acego-view "));
    assert_eq!(v["config"]["qc"]["spike_sigma"], 3.0);
    let sources = v["sources"].as_array().unwrap();
    assert_eq!(sources.len(), 2);
    for key in ["name", "kind", "episodes", "hours", "kept", "rejected", "fixup"] {
        assert!(sources.iter().all(|s| !s[key].is_null()), "{key}");
    }
    assert_eq!(
        (sources[0]["name"].as_str(), sources[0]["kind"].as_str()),
        (Some("ego_demo"), Some("human_video"))
    );
    assert_eq!(
        (sources[0]["kept"].as_u64(), sources[0]["rejected"].as_u64(), sources[0]["fixup"].as_u64()),
        (Some(4), Some(8), Some(1))
    );
    let episodes = v["episodes"].as_array().unwrap();
    assert_eq!(episodes.len(), 17);
    let spike = episodes.iter().find(|e| e["source"] == "ego_demo" && e["episode_index"] == 7).unwrap();
    assert_eq!(spike["verdict"], "reject");
    let reason = &spike["reasons"][0];
    assert_eq!(reason["rule"], "spike");
    assert!(reason["value"].as_f64().unwrap() > reason["threshold"].as_f64().unwrap());
    let fist = episodes.iter().find(|e| e["source"] == "ego_demo" && e["episode_index"] == 10).unwrap();
    assert_eq!(fist["verdict"], "fixup");
}

#[test]
fn table_gate_manifest_and_bad_input() {
    let out = qc(&[]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let header = text.lines().next().unwrap();
    for col in ["episodes", "hours", "kept", "rejected", "fixup", "spike", "duration"] {
        assert!(header.contains(col), "{header}");
    }
    assert!(text.lines().any(|l| l.starts_with("ego_demo ") && l.contains("human_video")));
    assert_eq!(qc(&["--fail-on", "spike"]).status.code(), Some(1));
    // A failed gate names each rule with the episodes that fail it, as `--json` lists them.
    let gated = qc(&["--fail-on", "spike", "duration", "sync"]);
    assert_eq!(gated.status.code(), Some(1));
    let json: serde_json::Value = serde_json::from_slice(&qc(&["--json"]).stdout).unwrap();
    let mut want = Vec::new();
    for rule in ["spike", "duration"] {
        let fired: Vec<String> = json["episodes"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|e| e["reasons"].as_array().unwrap().iter().any(|r| r["rule"] == rule))
            .map(|e| format!("{} {}", e["source"].as_str().unwrap(), e["episode_index"]))
            .collect();
        assert!(!fired.is_empty(), "{rule} fires in the demo");
        want.push(format!("gate: `{rule}` fired on {}", fired.join(", ")));
    }
    let err = String::from_utf8(gated.stderr).unwrap();
    assert_eq!(err.lines().filter(|l| l.starts_with("gate: ")).collect::<Vec<_>>(), want, "{err}");
    // `--threads` out of its range, and a `--stats` folder without a table, are said.
    assert_eq!(qc(&["--threads", "1000"]).status.code(), Some(2));
    let nowhere = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("qc-no-table-here");
    let out = qc(&["--stats", nowhere.to_str().unwrap()]);
    assert!(out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("no statistics table there; every episode is scanned"), "{err}");
    assert_eq!(qc(&["--fail-on", "sync"]).status.code(), Some(0), "sync never fires on image cameras");
    let bad_rule = qc(&["--fail-on", "nonsense"]);
    assert_eq!(bad_rule.status.code(), Some(2));
    assert_eq!(qc(&["--fail-on", "sync,spike"]).status.code(), Some(1), "a comma-separated list");
    let swallowed = qc(&["--fail-on", "spike", env!("CARGO_MANIFEST_DIR")]);
    assert!(String::from_utf8_lossy(&swallowed.stderr).contains("give PATH before --fail-on"));
    let missing = qc(&["/definitely/not/here"]);
    assert_eq!(missing.status.code(), Some(2));
    let err = String::from_utf8(missing.stderr).unwrap();
    assert!(err.contains("/definitely/not/here") && err.trim_end().lines().count() == 1, "{err}");

    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("qc-manifest");
    std::fs::create_dir_all(&dir).unwrap();
    let stem = dir.join("manifest");
    let out = qc(&["--manifest", stem.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let jsonl = std::fs::read_to_string(dir.join("manifest.jsonl")).unwrap();
    assert_eq!(jsonl.lines().count(), 18, "header + 17 episodes");
    assert!(std::fs::metadata(dir.join("manifest.parquet")).unwrap().len() > 100);
    // Never inside a source dataset.
    let demo = std::path::PathBuf::from(concat!(env!("CARGO_TARGET_TMPDIR"), "/acego-cache"));
    let inside = std::fs::read_dir(&demo).unwrap().next().unwrap().unwrap().path().join("ego_demo/manifest");
    let refused = qc(&["--manifest", inside.to_str().unwrap()]);
    assert_eq!(refused.status.code(), Some(2), "{}", String::from_utf8_lossy(&refused.stderr));
    assert!(!inside.with_extension("jsonl").exists());
}

#[test]
fn lerobot_written_datasets_pass_the_layout_independent_rules() {
    let Some(dir) = acego_testkit::shared_dataset("synthetic_bimanual_v21") else { return };
    let out = qc(&[dir.to_str().unwrap(), "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["sources"][0]["kept"], 3);
    assert!(v["episodes"].as_array().unwrap().iter().all(|e| e["reasons"].as_array().unwrap().is_empty()));
}

#[test]
fn summary_json_carries_the_live_numbers_and_config_equals_the_same_thresholds_written_in() {
    let out = qc(&["--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let human = &v["sources"][0];
    let r = &human["reliability"];
    for key in ["tau_jump_m", "tau_jerk_m", "w_data", "ratio_to_robot"] {
        let pair = r[key].as_array().unwrap_or_else(|| panic!("{key}: {r}"));
        assert!(pair.len() == 2 && pair.iter().all(|x| x.as_f64().unwrap() > 0.0), "{key}: {r}");
    }
    assert!(r["tau_bound_rel"].as_f64().unwrap() > 0.0);
    for g in ["pos", "rot6d", "gripper", "active"] {
        assert!(r["effective_supervision"][g].as_f64().unwrap() > 0.0, "{g}");
    }
    let share = |s: &serde_json::Value| s["reliability"]["signal_share"].as_f64().unwrap();
    assert!((share(human) + share(&v["sources"][1]) - 1.0).abs() < 1e-9, "shares add up");
    assert!(human["coverage"]["left_area_m2"].as_f64().unwrap() > 0.0);
    assert_eq!(human["chunking"]["horizon_steps"], 60);
    assert!(v["padding"]["grouped"].as_f64().unwrap() <= v["padding"]["naive"].as_f64().unwrap());
    assert!(v["coverage_ratio"]["left"].as_f64().unwrap() > 0.0);

    // --config FILE with other thresholds gives what the same thresholds written into the
    // mixture give, key for key.
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("qc-config");
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    let demo = std::fs::read_dir(concat!(env!("CARGO_TARGET_TMPDIR"), "/acego-cache"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let original = std::fs::read_to_string(demo.join("mixture.toml")).unwrap();
    let qc_table =
        "[qc]\nspike_sigma = 5.0\nduration_min_s = 2.5\n[qc.source.robot_demo]\nquat_tolerance = 0.1\n";
    let config = dir.join("other.toml");
    let sources = &original[..original.find("\n[qc]").unwrap()];
    std::fs::write(&config, format!("{sources}\n{qc_table}")).unwrap();
    let with_config = qc(&["--json", "--config", config.to_str().unwrap()]);
    assert!(with_config.status.success(), "{}", String::from_utf8_lossy(&with_config.stderr));
    let edited = demo.join("edited.toml");
    std::fs::write(&edited, format!("{sources}\n{qc_table}")).unwrap();
    let written = qc(&["--json", edited.to_str().unwrap()]);
    assert!(written.status.success(), "{}", String::from_utf8_lossy(&written.stderr));
    std::fs::remove_file(&edited).unwrap();
    let (a, b): (serde_json::Value, serde_json::Value) = (
        serde_json::from_slice(&with_config.stdout).unwrap(),
        serde_json::from_slice(&written.stdout).unwrap(),
    );
    assert_eq!(a, b);
    assert_eq!(a["config"]["qc_by_source"]["robot_demo"]["quat_tolerance"], 0.1);
    assert_ne!(a["sources"][0]["reliability"], v["sources"][0]["reliability"], "other thresholds, other τ");
}

#[test]
fn calibrate_prints_agreement_and_the_threshold_the_labels_ask_for() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("qc-calibrate");
    std::fs::remove_dir_all(&dir).ok();
    let demo = dir.join("demo");
    assert!(qc_demo(&demo));
    let toml = demo.join("mixture.toml");
    let m = acego_loaders::mixture::open_path(&toml).unwrap();
    let s = acego_session::Session::open(m, &acego_loaders::scan::ScanOptions::default(), &mut |_, _| {});
    // The static episode labelled keep, the others as the rules judge them.
    let lines: String = s
        .episodes()
        .iter()
        .filter(|e| e.source == 0)
        .map(|e| {
            let label = if e.position == 6 { "keep" } else { s.rule_verdict(e).as_str() };
            format!(
                "{}\n",
                serde_json::json!({"reviewer": "alice", "time": "2026-12-15T10:00:00Z", "source": "ego_demo",
                    "episode_index": e.position, "fingerprint": acego_session::fingerprint_hex(s.table(), e.row), "label": label})
            )
        })
        .collect();
    std::fs::write(demo.join("mixture.review.jsonl"), lines).unwrap();
    let out = qc(&[toml.to_str().unwrap(), "--calibrate"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("calibration against 13 labelled episodes"), "{text}");
    let static_line = text
        .lines()
        .find(|l| l.starts_with("ego_demo") && l.contains(" static "))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(static_line.contains("FP   1"), "{static_line}");
    assert!(text.contains("suggest [qc.source.ego_demo] static_energy = "), "{text}");
    assert!(text.contains("flips 1 episode(s), 0 disagreement(s) left"), "{text}");
    // Beside `--json` the calibration goes to stderr: stdout stays one JSON document.
    let out = qc(&[toml.to_str().unwrap(), "--calibrate", "--json"]);
    serde_json::from_slice::<serde_json::Value>(&out.stdout).expect("one JSON document");
    assert!(String::from_utf8(out.stderr).unwrap().contains("calibration against 13 labelled episodes"));
}

/// A source named longer than the table's usual column (the LeRobot-written dataset's folder
/// name, 22 characters) widens the column: every count ends under its heading's last letter.
#[test]
fn the_table_keeps_its_columns_under_a_long_source_name() {
    let Some(v30) = common::shared("synthetic_bimanual_v30") else { return };
    let out = qc(&[v30.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let header = text.lines().next().unwrap();
    let row =
        text.lines().find(|l| l.starts_with("synthetic_bimanual_v30 ")).unwrap_or_else(|| panic!("{text}"));
    for heading in ["episodes", "hours", "kept", "rejected", "fixup"] {
        let end = header.find(heading).unwrap() + heading.len();
        let (before, after) = row.split_at(end);
        assert!(before.ends_with(|c: char| c.is_ascii_digit()), "{heading}:\n{header}\n{row}");
        assert!(after.is_empty() || after.starts_with(' '), "{heading}:\n{header}\n{row}");
    }
}

/// Write the demo to `dir`.
fn qc_demo(dir: &std::path::Path) -> bool {
    Command::new(env!("CARGO_BIN_EXE_acego-view"))
        .args(["demo", "--out", dir.to_str().unwrap()])
        .status()
        .unwrap()
        .success()
}

/// Datasets written by the LeRobot library with broken video windows (tests/lerobot/windows.py
/// makes them): `sync.window` names exactly the episodes and cameras of each case, and the
/// library's own v2.1 → v3.0 conversion and the untouched datasets pass it.
#[test]
fn sync_window_names_every_broken_window_of_lerobot_datasets() {
    let Some(python) = common::lerobot_python() else { return };
    let Some(v30) = acego_testkit::shared_dataset("synthetic_bimanual_v30") else { return };
    let shared = v30.parent().unwrap();
    let out = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("windows");
    std::fs::remove_dir_all(&out).ok();
    std::fs::create_dir_all(&out).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/lerobot/windows.py");
    let made = Command::new(&python).args([script]).arg(shared).arg(&out).output().unwrap();
    assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    let cases: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("cases.json")).unwrap()).unwrap();
    let mut datasets: Vec<(String, std::path::PathBuf)> =
        cases.as_object().unwrap().keys().map(|k| (k.clone(), out.join(k))).collect();
    datasets.push(("untouched v3.0".into(), v30.clone()));
    datasets.push(("untouched v2.1".into(), shared.join("synthetic_bimanual_v21")));
    for (case, dir) in datasets {
        let run = qc(&[dir.to_str().unwrap(), "--json"]);
        let v: serde_json::Value = serde_json::from_slice(&run.stdout)
            .unwrap_or_else(|e| panic!("{case}: {e}: {}", String::from_utf8_lossy(&run.stderr)));
        let mut named = Vec::new();
        for e in v["episodes"].as_array().unwrap() {
            for r in e["reasons"].as_array().unwrap().iter().filter(|r| r["rule"] == "sync.window") {
                let detail = r["detail"].as_str().unwrap();
                assert!(r["value"].as_f64().unwrap() >= 1.0, "{case}: {r}");
                let camera = detail.split(':').next().unwrap();
                named.push(serde_json::json!([e["episode_index"], camera]));
            }
        }
        let expected = cases.get(&case).cloned().unwrap_or(serde_json::json!([]));
        assert_eq!(serde_json::Value::Array(named), expected, "{case}");
    }
}

/// A reader that is gone (`acego-view … | head -1` after its line) ends the command quietly:
/// no panic message about the closed pipe. The pipe is closed before the command prints.
#[test]
fn a_closed_pipe_ends_quietly() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_acego-view"))
        .args(["doctor", "projection", "--all"])
        .env("ACEGO_VIEW_CACHE", concat!(env!("CARGO_TARGET_TMPDIR"), "/acego-cache"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// The table's `unreadable` count comes with its causes: one line per distinct error,
/// naming the file and the episodes it failed (a LeRobot-written v2.1 dataset with one
/// episode's file truncated, another's a FIFO, and in v3.0 a folder where the data file was).
#[test]
fn unreadable_episodes_are_named_with_their_file_and_error() {
    let Some(v21) = common::shared("synthetic_bimanual_v21") else { return };
    let root = common::tmp("qc-unreadable");
    let ds = root.join("broken_v21");
    common::copy_dir(&v21, &ds);
    let chunk = ds.join("data/chunk-000");
    let bytes = std::fs::read(chunk.join("episode_000001.parquet")).unwrap();
    std::fs::write(chunk.join("episode_000001.parquet"), &bytes[..bytes.len() / 2]).unwrap();
    std::fs::remove_file(chunk.join("episode_000002.parquet")).unwrap();
    let fifo = Command::new("mkfifo").arg(chunk.join("episode_000002.parquet")).status();
    assert!(fifo.unwrap().success(), "mkfifo");
    let out = qc(&["--no-stats", ds.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split_whitespace().collect();
    let row: Vec<&str> =
        text.lines().find(|l| l.starts_with("broken_v21 ")).unwrap().split_whitespace().collect();
    let column = header.iter().position(|h| *h == "unreadable").unwrap_or_else(|| panic!("{text}"));
    assert_eq!(row[column], "2", "{text}");
    let lines: Vec<&str> = text.lines().filter(|l| l.starts_with("unreadable: ")).collect();
    assert_eq!(lines.len(), 2, "{text}");
    assert!(
        lines[0].starts_with("unreadable: `broken_v21` episode 1: ")
            && lines[0].contains("episode_000001.parquet"),
        "{text}"
    );
    assert!(
        lines[1].starts_with("unreadable: `broken_v21` episode 2: ")
            && lines[1].contains("episode_000002.parquet"),
        "{text}"
    );
    assert!(lines[1].contains("not a regular file"), "{text}");
    // `scan` says the same, and `qc` with the table it wrote again (the errors are stored).
    let stats = root.join("broken_v21.acego-stats");
    let scan = common::acego(&["scan", ds.to_str().unwrap(), "--out", stats.to_str().unwrap()]);
    let scanned = String::from_utf8(scan.stdout).unwrap();
    assert_eq!(scanned.lines().filter(|l| l.starts_with("unreadable: ")).collect::<Vec<_>>(), lines);
    let reopened = qc(&["--stats", stats.to_str().unwrap(), ds.to_str().unwrap()]);
    let reopened = String::from_utf8(reopened.stdout).unwrap();
    assert_eq!(reopened.lines().filter(|l| l.starts_with("unreadable: ")).collect::<Vec<_>>(), lines);
    // A v3.0 file holds several episodes: its error is one line naming all of them.
    let Some(v30) = common::shared("synthetic_bimanual_v30") else { return };
    let ds = root.join("broken_v30");
    common::copy_dir(&v30, &ds);
    let data = ds.join("data/chunk-000/file-000.parquet");
    std::fs::remove_file(&data).unwrap();
    std::fs::create_dir(&data).unwrap();
    let text = String::from_utf8(qc(&["--no-stats", ds.to_str().unwrap()]).stdout).unwrap();
    let lines: Vec<&str> = text.lines().filter(|l| l.starts_with("unreadable: ")).collect();
    assert_eq!(lines.len(), 1, "{text}");
    assert!(lines[0].starts_with("unreadable: `broken_v30` episodes 0, 1, 2: "), "{text}");
    assert!(lines[0].contains("file-000.parquet: not a regular file"), "{text}");
    // A hostile path template: its newline and terminal escape are printed escaped, on one line.
    let ds = root.join("hostile_v30");
    common::copy_dir(&v30, &ds);
    let info = ds.join("meta/info.json");
    let text = std::fs::read_to_string(&info).unwrap();
    assert!(text.contains("/file-{file_index"), "{text}");
    std::fs::write(&info, text.replace("/file-{file_index", "/fi\\nle\\u001b[31m-{file_index")).unwrap();
    let text = String::from_utf8(qc(&["--no-stats", ds.to_str().unwrap()]).stdout).unwrap();
    let lines: Vec<&str> = text.lines().filter(|l| l.starts_with("unreadable: ")).collect();
    assert_eq!(lines.len(), 1, "{text}");
    assert!(lines[0].contains("/fi\\nle\\u{1b}[31m-000.parquet: not found"), "{text}");
    assert!(!text.contains('\x1b'), "{text}");
}

/// A robot that does not load is said on the command line (only the report and the GUI said
/// it); its source is still audited.
#[test]
fn a_robot_that_does_not_load_is_a_note() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("qc-robot-missing");
    std::fs::remove_dir_all(&dir).ok();
    assert!(qc_demo(&dir));
    std::fs::remove_file(dir.join("robots/acego_bimanual/acego_bimanual.urdf")).unwrap();
    let out = qc(&[dir.join("mixture.toml").to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let note = text.lines().find(|l| l.starts_with("note: the robot of `robot_demo` did not load: "));
    assert!(note.is_some_and(|l| l.contains("acego_bimanual.urdf") && l.contains("not found")), "{text}");
    assert!(text.lines().any(|l| l.starts_with("robot_demo ")), "{text}");
}

/// Every command's help ends with the exit statuses scripts rely on, and a usage mistake
/// exits with the one it promises for it.
#[test]
fn every_help_names_the_exit_statuses() {
    for command in [
        &[][..],
        &["qc"],
        &["report"],
        &["scan"],
        &["export"],
        &["export-rrd"],
        &["graph"],
        &["demo"],
        &["doctor"],
        &["doctor", "projection"],
        &["doctor", "windows"],
    ] {
        let out = common::acego(&[command, &["--help"]].concat());
        assert!(out.status.success(), "{command:?}");
        let help = String::from_utf8_lossy(&out.stdout);
        assert!(help.trim_end().ends_with("nothing matched to export)."), "{command:?}: {help}");
        assert!(help.contains("Exit status: 0 done; 1 a quality gate failed"), "{command:?}");
    }
    assert_eq!(qc(&["--no-such-flag"]).status.code(), Some(2));
}
