//! `acego-view doctor` as a user runs it: the alignment demo's mistakes named, the fixed
//! config written beside it and passing `projection`; the window check's exit status.

use std::path::PathBuf;
use std::process::Command;

use acego_loaders::demo::alignment::CASES;

mod common;
use common::lerobot_python;

use common::acego as run;

fn tmp(name: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::remove_dir_all(&p).ok();
    p
}

#[test]
fn doctor_names_every_mistake_of_the_alignment_demo_and_writes_the_fixed_config() {
    let dir = tmp("alignment");
    let made = run(&["demo", "--alignment", "--out", dir.to_str().unwrap()]);
    assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    let mixture = dir.join("mixture.toml");
    let fixed = dir.join("fixed.toml");
    let out = run(&[
        "doctor",
        "projection",
        mixture.to_str().unwrap(),
        "--all",
        "--json",
        "--write-config",
        fixed.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "a source needs a change: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let sources = v["sources"].as_array().unwrap();
    assert_eq!(sources.len(), CASES.len());
    for (d, case) in sources.iter().zip(CASES) {
        assert_eq!(d["source"], case.source);
        let best = &d["candidates"][0];
        let edits: Vec<&str> =
            best["edits"].as_array().unwrap().iter().map(|e| e.as_str().unwrap()).collect();
        match case.fix {
            None => assert_eq!(best["change"], "no change", "{d}"),
            Some(key) => assert!(
                edits.iter().any(|e| e.starts_with(&format!("{key} ="))),
                "{}: {edits:?}",
                case.source
            ),
        }
        assert!(d["candidates"].as_array().unwrap().len() > 1);
        assert!(best["motion"].as_f64().unwrap() > 0.8, "the frames back the answer: {best}");
    }
    // The written config opens, and with it every source projects and the doctor is content.
    let qc = run(&["qc", fixed.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&qc.stdout).unwrap();
    for e in v["episodes"].as_array().unwrap() {
        assert!(e["reasons"].as_array().unwrap().iter().all(|r| r["rule"] != "projection"), "{e}");
    }
    let again = run(&["doctor", "projection", fixed.to_str().unwrap(), "--all"]);
    assert_eq!(again.status.code(), Some(0), "{}", String::from_utf8_lossy(&again.stdout));
    // The dataset folders were not written to.
    assert!(!dir.join("correct/mixture.toml").exists());
}

#[test]
fn doctor_windows_passes_the_demo_and_refuses_outputs_inside_a_dataset() {
    let out = run(&["doctor", "windows"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("every video window matches"));
    // A video that does not open leaves its windows unchecked: said, and exit 1 (it said
    // every window matched).
    if let Some(shared) = common::shared("synthetic_bimanual_v21") {
        let copy = tmp("windows-unreadable").join("v21");
        common::copy_dir(&shared, &copy);
        std::fs::write(copy.join("videos/chunk-000/observation.images.cam_high/episode_000001.mp4"), b"")
            .unwrap();
        let out = run(&["doctor", "windows", copy.to_str().unwrap()]);
        let text = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(1), "{text}");
        assert!(!text.contains("every video window matches"), "{text}");
        assert!(text.contains("1 episode could not be read, so their windows are unchecked:"), "{text}");
        assert!(text.contains("unreadable: `v21` episode 1: camera"), "{text}");
        let json = run(&["doctor", "windows", copy.to_str().unwrap(), "--json"]);
        let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
        assert_eq!(v["unreadable_episodes"], 1);
    }
    let dir = tmp("alignment-inside");
    assert!(run(&["demo", "--alignment", "--out", dir.to_str().unwrap()]).status.success());
    let inside = dir.join("correct/meta/fixed.toml");
    let refused = run(&[
        "doctor",
        "projection",
        dir.join("mixture.toml").to_str().unwrap(),
        "--all",
        "--write-config",
        inside.to_str().unwrap(),
    ]);
    assert_eq!(refused.status.code(), Some(2), "{}", String::from_utf8_lossy(&refused.stderr));
    assert!(!inside.exists());
}

/// A hand-pose source with 640x480 AV1 video written by the LeRobot library, its video three
/// steps behind the data: the doctor, decoding the AV1 frames, names the offset.
#[test]
fn doctor_finds_a_lagging_av1_video_written_by_lerobot() {
    let Some(python) = lerobot_python() else { return };
    let demo = tmp("doctor-demo");
    assert!(run(&["demo", "--out", demo.to_str().unwrap()]).status.success());
    let out = tmp("ego-av1-lag3");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/lerobot/video_source.py");
    let made = Command::new(python)
        .arg(script)
        .arg(demo.join("ego_demo"))
        .arg(&out)
        .args(["2", "3"])
        .output()
        .unwrap();
    assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    let v = run(&["doctor", "projection", out.to_str().unwrap(), "--all", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&v.stdout).unwrap();
    let best = &v["sources"][0]["candidates"][0];
    assert_eq!(best["edits"], serde_json::json!(["camera.frame_offset = 3"]), "{v}");
    assert!(v["sources"][0]["frames_decoded"].as_u64().unwrap() > 100);
}

/// A dataset whose columns match no action layout (the LeRobot-written one) has nothing
/// projected: the doctor says so instead of "the rule passes", `--all` or not, and `qc`
/// prints its coverage as n/a rather than 0 m².
#[test]
fn a_source_without_a_layout_is_named_as_such() {
    let Some(v30) = common::shared("synthetic_bimanual_v30") else { return };
    let path = v30.to_str().unwrap();
    let unlaid = "without an action layout, nothing is projected for synthetic_bimanual_v30";
    for (args, first) in [
        (vec!["doctor", "projection", path], "no source to diagnose: the projection rule rejects no episode"),
        (vec!["doctor", "projection", path, "--all"], "no source could be diagnosed (see the warnings)"),
    ] {
        let out = run(&args);
        assert_eq!(out.status.code(), Some(0), "{args:?}");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.starts_with(first) && text.contains(unlaid), "{args:?}: {text}");
    }
    let qc = String::from_utf8(run(&["qc", path]).stdout).unwrap();
    assert!(
        qc.contains("synthetic_bimanual_v30 f = 30 Hz, H_d = 60 steps, coverage n/a (no action layout)"),
        "{qc}"
    );
    assert!(
        String::from_utf8(run(&["qc"]).stdout).unwrap().contains("coverage L/R = "),
        "the demo has layouts"
    );
}
