//! The Python package (PyO3 wheel built by maturin) and its Ray job: `python -m
//! acego.ray_scan` on a local Ray cluster writes the same statistics table as `acego-view
//! scan`, byte for byte, and `acego.scan_batches` gives Arrow record batches of its rows.
//! Needs `$ACEGO_RAY_PYTHON`: a Python with ray and the built `acego` wheel (`.ci/run` makes
//! it; see py/README in the main README's "Clusters" section).

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

fn ray_python() -> Option<PathBuf> {
    let python = std::env::var_os("ACEGO_RAY_PYTHON").map(PathBuf::from);
    let ready = python.as_ref().is_some_and(|p| {
        Command::new(p).args(["-c", "import ray, acego"]).output().is_ok_and(|o| o.status.success())
    });
    if !ready {
        common::skip("no Python with ray and the acego wheel (set ACEGO_RAY_PYTHON; .ci/run builds it)");
        return None;
    }
    python
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn the_ray_job_writes_the_cli_table_byte_for_byte() {
    let Some(python) = ray_python() else { return };
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ray-scan");
    std::fs::remove_dir_all(&dir).ok();
    let demo = dir.join("demo");
    let made = common::acego(&["demo", "--out", demo.to_str().unwrap()]);
    assert!(made.status.success(), "{}", text(&made.stderr));
    let mixture = demo.join("mixture.toml");
    let (cli, ray) = (dir.join("cli-stats"), dir.join("ray-stats"));
    let out = common::acego(&["scan", mixture.to_str().unwrap(), "--out", cli.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));

    let job = Command::new(&python)
        .args(["-m", "acego.ray_scan", mixture.to_str().unwrap(), "--out", ray.to_str().unwrap()])
        .args(["--num-cpus", "2", "--block", "3"])
        .env("RAY_ENABLE_UV_RUN_RUNTIME_ENV", "0")
        .output()
        .expect("run python");
    assert!(job.status.success(), "{}\n{}", text(&job.stdout), text(&job.stderr));
    assert!(text(&job.stdout).contains("7 tasks, 17 episodes"), "{}", text(&job.stdout));
    let (a, b) = (
        std::fs::read(cli.join("stats.parquet")).unwrap(),
        std::fs::read(ray.join("stats.parquet")).unwrap(),
    );
    assert!(a == b, "the Ray job's table differs from the CLI's ({} vs {} bytes)", b.len(), a.len());

    // Every surface opens it: qc takes all 17 episodes from the Ray job's table.
    let qc = common::acego(&["qc", mixture.to_str().unwrap(), "--stats", ray.to_str().unwrap()]);
    assert!(text(&qc.stderr).contains("17 of 17 episodes unchanged, 0 scanned"), "{}", text(&qc.stderr));

    // The scan of a list of episodes as Arrow record batches.
    let batches = Command::new(&python)
        .args(["-c", "import sys, acego; b = acego.scan_batches(sys.argv[1], 0, 2, 6); print(sum(x.num_rows for x in b), 'motion_energy' in b[0].schema.names, b[0].column('episode_index').to_pylist())"])
        .arg(&mixture)
        .output()
        .expect("run python");
    assert_eq!(text(&batches.stdout).trim(), "4 True [2, 3, 4, 5]", "{}", text(&batches.stderr));

    // Never inside a dataset.
    let inside = demo.join("ego_demo/stats");
    let refused = Command::new(&python)
        .args([
            "-m",
            "acego.ray_scan",
            mixture.to_str().unwrap(),
            "--out",
            inside.to_str().unwrap(),
            "--num-cpus",
            "1",
        ])
        .output()
        .expect("run python");
    assert!(
        !refused.status.success() && text(&refused.stderr).contains("inside source dataset `ego_demo`"),
        "{}",
        text(&refused.stderr)
    );
    assert!(!inside.exists());
    std::fs::remove_dir_all(&dir).ok();
}
