//! `acego-view --headless report` as CI runs it: files, contract, pictures, exit codes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn acego(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_acego-view"))
        .args(args)
        .env("ACEGO_VIEW_CACHE", concat!(env!("CARGO_TARGET_TMPDIR"), "/acego-cache"))
        .output()
        .expect("run acego-view")
}

fn out_dir(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name)
}

/// Pixel variance of a PNG: 0 for a blank image.
fn variance(path: &Path) -> f64 {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_luma8();
    let n = f64::from(img.width() * img.height());
    let mean = img.pixels().map(|p| f64::from(p.0[0])).sum::<f64>() / n;
    img.pixels().map(|p| (f64::from(p.0[0]) - mean).powi(2)).sum::<f64>() / n
}

#[test]
fn report_on_the_demo() {
    let out = out_dir("report-demo");
    let sarif = out_dir("report-demo.sarif");
    let run =
        acego(&["--headless", "report", "--out", out.to_str().unwrap(), "--sarif", sarif.to_str().unwrap()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    for f in [
        "index.html",
        "summary.json",
        "manifest.jsonl",
        "manifest.parquet",
        "coverage.png",
        "qc_counts.png",
        "chunking.png",
        "robot_robot_demo.png",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // summary.json is the same contract as `qc --json`, with the same verdicts.
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let qc = acego(&["qc", "--json"]);
    let qc: serde_json::Value = serde_json::from_slice(&qc.stdout).unwrap();
    assert_eq!(summary["episodes"], qc["episodes"]);
    assert_eq!(summary["sources"], qc["sources"]);
    // Every flagged episode has its contact sheet and heatmap, and they are not blank.
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    for e in summary["episodes"].as_array().unwrap().iter().filter(|e| e["verdict"] != "keep") {
        let stem =
            format!("episodes/{}_{:06}", e["source"].as_str().unwrap(), e["episode_index"].as_u64().unwrap());
        for suffix in ["sheet", "heatmap"] {
            let png = out.join(format!("{stem}_{suffix}.png"));
            assert!(variance(&png) > 50.0, "{} is blank", png.display());
            assert!(html.contains(&format!("{stem}_{suffix}.png")), "index.html links {stem}_{suffix}.png");
        }
        for r in e["reasons"].as_array().unwrap() {
            assert!(html.contains(&format!("<td>{}</td>", r["rule"].as_str().unwrap())));
        }
    }
    for png in ["coverage.png", "chunking.png", "robot_robot_demo.png"] {
        assert!(variance(&out.join(png)) > 10.0, "{png} is blank");
    }
    assert!(html.contains("robot_robot_demo.png") && html.contains("chunking.png"));
    let sarif: serde_json::Value = serde_json::from_slice(&std::fs::read(&sarif).unwrap()).unwrap();
    assert_eq!(sarif["version"], "2.1.0");
    assert_eq!(sarif["runs"][0]["results"].as_array().unwrap().len(), 11, "one finding per injected defect");
    // Re-running into the same folder replaces it cleanly.
    std::fs::write(out.join("stale.png"), b"x").unwrap();
    let again = acego(&["--headless", "report", "--out", out.to_str().unwrap(), "--fail-on", "spike"]);
    assert_eq!(again.status.code(), Some(1), "the demo's spike episode fails the gate");
    assert!(!out.join("stale.png").exists());
}

#[test]
fn report_bad_input_and_lerobot_datasets() {
    let bad = acego(&[
        "--headless",
        "report",
        "/no/such/dataset",
        "--out",
        out_dir("report-bad").to_str().unwrap(),
    ]);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.starts_with("error: ") && err.contains("/no/such/dataset"), "{err}");
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/data/lerobot/synthetic_bimanual_v30");
    if !Path::new(dir).exists() {
        eprintln!("skipping: {dir} is absent");
        return;
    }
    let out = out_dir("report-lerobot");
    let run = acego(&["--headless", "report", dir, "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let sheet = out.join("episodes/synthetic_bimanual_v30_000000_sheet.png");
    assert!(variance(&sheet) > 50.0, "AV1 frames in the kept sample's contact sheet");
}

#[test]
fn reviews_carry_into_the_report_summary_and_gate() {
    let dir = out_dir("report-review");
    let _ = std::fs::remove_dir_all(&dir);
    assert!(acego(&["demo", "--out", dir.join("demo").to_str().unwrap()]).status.success());
    let toml = dir.join("demo/mixture.toml");
    // Fingerprints from the session the commands open.
    let m = acego_loaders::mixture::open_path(&toml).unwrap();
    let s = acego_session::Session::open(m, &acego_loaders::scan::ScanOptions::default(), &mut |_, _| {});
    let fp = |position: usize| {
        let e = s.episodes().iter().find(|e| e.source == 0 && e.position == position).unwrap();
        acego_session::fingerprint_hex(s.table(), e.row)
    };
    let line = |e: usize, label: &str, note: &str| {
        serde_json::json!({"reviewer": "alice", "time": "2026-12-15T10:00:00Z", "source": "ego_demo",
            "episode_index": e, "fingerprint": fp(e), "label": label, "note": note, "tags": ["checked"]})
        .to_string()
    };
    // The spike episode kept on review; a clean one rejected.
    let text = format!("{}\n{}\n", line(7, "keep", "one-frame glitch"), line(1, "reject", "camera bumped"));
    std::fs::write(dir.join("demo/mixture.review.jsonl"), text).unwrap();
    let out = dir.join("report");
    let run = acego(&[
        "--headless",
        "report",
        toml.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--fail-on",
        "spike",
    ]);
    assert_eq!(
        run.status.code(),
        Some(0),
        "the reviewer kept the only spike episode: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let ep = |i: u64| {
        summary["episodes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["source"] == "ego_demo" && e["episode_index"] == i)
            .unwrap()
            .clone()
    };
    assert_eq!(
        (ep(7)["verdict"].as_str(), ep(7)["rule_verdict"].as_str(), ep(7)["verdict_source"].as_str()),
        (Some("keep"), Some("reject"), Some("review"))
    );
    assert_eq!(ep(7)["reasons"][0]["rule"], "spike", "the rule reasons stay");
    assert_eq!(ep(1)["verdict"], "reject");
    assert_eq!(summary["sources"][0]["kept"], 4, "4 kept by the rules, +1 on review, −1 on review");
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(
        html.contains("camera bumped") && html.contains("one-frame glitch"),
        "the reviewers' notes are in the report"
    );
    assert!(html.contains("(the verdict comes from the review; the rules said reject)"));
    let manifest = std::fs::read_to_string(out.join("manifest.jsonl")).unwrap();
    assert!(manifest.lines().any(|l| l.contains("\"verdict_source\":\"review\"")));
    // Without the reviews the gate fails on the spike.
    std::fs::remove_file(dir.join("demo/mixture.review.jsonl")).unwrap();
    let run = acego(&["qc", toml.to_str().unwrap(), "--fail-on", "spike"]);
    assert_eq!(run.status.code(), Some(1));
}
