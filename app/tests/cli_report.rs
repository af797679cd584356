//! `acego-view --headless report` as CI runs it: files, contract, pictures, exit codes.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn acego(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_acego-view"))
        .args(args)
        .env("ACEGO_VIEW_CACHE", concat!(env!("CARGO_TARGET_TMPDIR"), "/acego-cache"))
        // As on a CI runner: no desktop session (Mesa's device-select layer complained here).
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("NODEVICE_SELECT")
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
    // Flagged episodes whose task a kept episode also does get a compare strip: in the demo,
    // "pick up the red cube" (kept: ego #0, robot #0) and "fold the towel" (kept: ego #2).
    let strips: Vec<String> = std::fs::read_dir(out.join("episodes"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with("_compare.png"))
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let want =
        ["ego_demo_000003", "ego_demo_000006", "ego_demo_000008", "ego_demo_000009", "robot_demo_000002"];
    assert_eq!(strips, want.map(|s| format!("{s}_compare.png")));
    for s in &strips {
        assert!(variance(&out.join("episodes").join(s)) > 50.0, "{s} is blank");
        assert!(html.contains(&format!("episodes/{s}")));
    }
    assert!(
        html.contains("compared with ego_demo episode 2 (kept, same task, nearest in the coverage plane)")
    );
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

/// Pictures are bounded: with `--pages-per-rule 1` a flagged episode has pictures only when
/// it is the first of its source to fire one of its rules; the others are in the table
/// without a link, and the page says how many.
#[test]
fn flagged_pictures_are_capped_per_source_and_rule() {
    let out = out_dir("report-capped");
    let dir = out.to_str().unwrap();
    let run = acego(&["--headless", "report", "--out", dir, "--pages-per-rule", "1", "--kept-samples", "0"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let mut seen = std::collections::BTreeSet::new();
    let (mut paged, mut unpaged) = (0, 0);
    for e in summary["episodes"].as_array().unwrap() {
        let source = e["source"].as_str().unwrap();
        let stem = format!("episodes/{source}_{:06}", e["episode_index"].as_u64().unwrap());
        let rules: Vec<&str> =
            e["reasons"].as_array().unwrap().iter().map(|r| r["rule"].as_str().unwrap()).collect();
        let first = e["verdict"] != "keep" && rules.iter().any(|r| !seen.contains(&(source, *r)));
        seen.extend(rules.iter().map(|r| (source, *r)));
        assert_eq!(out.join(format!("{stem}_sheet.png")).is_file(), first, "{stem}'s pictures");
        assert_eq!(html.contains(&format!("href=\"#{stem}\"")), first, "{stem}'s link");
        if e["verdict"] != "keep" {
            if first { paged += 1 } else { unpaged += 1 }
        }
    }
    assert!(paged > 0 && unpaged > 0, "the demo has flagged episodes on both sides of the cap");
    let what = if unpaged == 1 { "episode has" } else { "episodes have" };
    assert!(html.contains(&format!("{unpaged} more flagged {what} no pictures")), "the page counts them");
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
    let Some(dir) = common::shared("synthetic_bimanual_v30") else { return };
    let out = out_dir("report-lerobot");
    let run = acego(&["--headless", "report", dir.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let sheet = out.join("episodes/synthetic_bimanual_v30_000000_sheet.png");
    assert!(variance(&sheet) > 50.0, "AV1 frames in the kept sample's contact sheet");
}

#[test]
fn reviews_carry_into_the_report_summary_and_gate() {
    let dir = out_dir("report-review");
    std::fs::remove_dir_all(&dir).ok();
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

/// Every PNG of a report folder, by path inside it.
fn pngs(dir: &Path) -> BTreeMap<String, image::RgbaImage> {
    let mut out = BTreeMap::new();
    common::walk(dir, &mut |p| {
        if p.extension().is_some_and(|e| e == "png") {
            let name = p.strip_prefix(dir).unwrap().display().to_string();
            out.insert(name, image::open(p).unwrap().to_rgba8());
        }
    });
    out
}

const FEW: &str = "ego_demo:7 robot_demo:0";

/// The CPU renderer writes every picture, none blank; where an adapter exists they agree
/// with the GPU's pixel for pixel within a bound: mean difference under 0.5 per channel and
/// under 0.5 % of pixels off by more than 32 (measured on the demo: 0.001..0.010, and none).
#[test]
fn cpu_report_matches_the_gpu_report() {
    let cpu = out_dir("report-cpu");
    let run = acego(&[
        "--headless",
        "report",
        "--out",
        cpu.to_str().unwrap(),
        "--renderer",
        "cpu",
        "--episodes",
        FEW,
    ]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let cpu_pngs = pngs(&cpu);
    for name in [
        "coverage.png",
        "qc_counts.png",
        "chunking.png",
        "robot_robot_demo.png",
        "episodes/ego_demo_000007_sheet.png",
        "episodes/ego_demo_000007_heatmap.png",
        "episodes/robot_demo_000000_sheet.png",
    ] {
        assert!(cpu_pngs.contains_key(name), "{name} in {:?}", cpu_pngs.keys());
        assert!(variance(&cpu.join(name)) > 10.0, "{name} is blank");
    }
    if common::cpu_rendering() {
        return;
    }
    let gpu = out_dir("report-gpu");
    let run = acego(&[
        "--headless",
        "report",
        "--out",
        gpu.to_str().unwrap(),
        "--renderer",
        "gpu",
        "--episodes",
        FEW,
    ]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.lines().all(|l| l.starts_with("report: ")),
        "a report that worked says only where it is: {err}"
    );
    let gpu_pngs = pngs(&gpu);
    assert_eq!(cpu_pngs.keys().collect::<Vec<_>>(), gpu_pngs.keys().collect::<Vec<_>>());
    for (name, a) in &cpu_pngs {
        let b = &gpu_pngs[name];
        assert_eq!(a.dimensions(), b.dimensions(), "{name}");
        let (mut sum, mut off) = (0u64, 0usize);
        for (p, q) in a.pixels().zip(b.pixels()) {
            let d: Vec<u8> = (0..3).map(|c| p.0[c].abs_diff(q.0[c])).collect();
            sum += d.iter().map(|&v| u64::from(v)).sum::<u64>();
            off += usize::from(d.iter().any(|&v| v > 32));
        }
        let n = u64::from(a.width() * a.height());
        let mean = sum as f64 / (3 * n) as f64;
        assert!(mean < 0.5, "{name}: mean difference {mean}");
        assert!((off as f64) < 0.005 * n as f64, "{name}: {off} pixels off by more than 32");
    }
}

/// With no adapter (the Vulkan loader pointed at nothing), the default renderer falls back
/// to the CPU with one notice; `--renderer gpu` fails naming the way out.
#[test]
fn without_an_adapter_the_report_renders_on_the_cpu() {
    let no_gpu = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_acego-view"))
            .args(args)
            .env("ACEGO_VIEW_CACHE", concat!(env!("CARGO_TARGET_TMPDIR"), "/acego-cache"))
            .env("WGPU_BACKEND", "vulkan")
            .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
            .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
            .output()
            .unwrap()
    };
    let out = out_dir("report-no-gpu");
    let run = no_gpu(&["--headless", "report", "--out", out.to_str().unwrap(), "--episodes", "ego_demo:7"]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    assert_eq!(err.matches("rendering on the CPU").count(), 1, "{err}");
    assert!(variance(&out.join("episodes/ego_demo_000007_sheet.png")) > 50.0);
    let run = no_gpu(&["--headless", "report", "--out", out.to_str().unwrap(), "--renderer", "gpu"]);
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("--renderer cpu"));
}

/// `--episodes` is checked before any work: a malformed item or a source the mixture lacks is
/// exit 2 naming it (all were taken silently, as if they named nothing); a spec that matches
/// no episode is said.
#[test]
fn a_bad_episodes_spec_is_named() {
    let out = out_dir("report-bad-episodes");
    std::fs::remove_dir_all(&out).ok();
    let report = |spec: &str| {
        acego(&[
            "--headless",
            "report",
            "--out",
            out.to_str().unwrap(),
            "--renderer",
            "cpu",
            "--episodes",
            spec,
        ])
    };
    for (spec, words) in [
        ("garbage", "--episodes garbage: `garbage` is not I,J-K or SOURCE:I,J-K"),
        ("ego_demo:1-x", "`ego_demo:1-x` is not"),
        ("ego_demo:9-3", "`ego_demo:9-3` is not"),
        (
            "ego_demo:3 nope:1",
            "--episodes ego_demo:3 nope:1: `nope`: no such source (sources: ego_demo, robot_demo)",
        ),
    ] {
        let run = report(spec);
        assert_eq!(run.status.code(), Some(2), "{spec}");
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(err.contains(words) && err.lines().count() == 1, "{spec}: {err}");
        assert!(!out.exists(), "{spec}: nothing written");
    }
    let run = report("ego_demo:99");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("warning: --episodes ego_demo:99: no episode of the mixture matches"), "{err}");
}
