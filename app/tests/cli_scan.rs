//! `acego-view scan` writes the statistics table; `qc` then opens the mixture with it and
//! reads only what changed, with the same results as a full scan.

use std::path::{Path, PathBuf};

mod common;

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn demo(tag: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cli-scan-{tag}"));
    std::fs::remove_dir_all(&dir).ok();
    let out = common::acego(&["demo", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    dir
}

#[test]
fn scan_writes_the_table_and_qc_reads_only_what_changed() {
    let dir = demo("table");
    let mixture = dir.join("mixture.toml");
    let m = mixture.to_str().unwrap();
    let full = common::acego(&["qc", m, "--json", "--no-stats"]);
    assert!(full.status.success(), "{}", text(&full.stderr));

    let first = common::acego(&["scan", m]);
    assert!(first.status.success(), "{}", text(&first.stderr));
    assert!(
        text(&first.stdout).contains("17 episodes (3270 frames): 0 taken from the table, 17 scanned"),
        "{}",
        text(&first.stdout)
    );
    let table = dir.join("mixture.acego-stats/stats.parquet");
    assert!(table.is_file(), "the table sits beside the mixture");
    let again = common::acego(&["scan", m]);
    assert!(text(&again.stdout).contains("17 taken from the table, 0 scanned"), "{}", text(&again.stdout));

    // qc with the table: nothing rescanned, the same JSON as the full scan, on 1 thread too.
    let with = common::acego(&["qc", m, "--json"]);
    assert!(with.status.success(), "{}", text(&with.stderr));
    assert!(text(&with.stderr).contains("17 of 17 episodes unchanged, 0 scanned"), "{}", text(&with.stderr));
    assert_eq!(text(&with.stdout), text(&full.stdout));
    let one = common::acego(&["qc", m, "--json", "--no-stats", "--threads", "1"]);
    assert_eq!(text(&one.stdout), text(&full.stdout));

    // The robot source's data file gets a new time: its 4 episodes are read again.
    let mut robot_files = Vec::new();
    common::walk(&dir.join("robot_demo/data"), &mut |p| robot_files.push(p.to_path_buf()));
    for p in robot_files {
        let f = std::fs::File::options().append(true).open(p).unwrap();
        f.set_modified(std::time::SystemTime::now() + std::time::Duration::from_secs(3)).unwrap();
    }
    let touched = common::acego(&["qc", m, "--json"]);
    assert!(
        text(&touched.stderr).contains("13 of 17 episodes unchanged, 4 scanned"),
        "{}",
        text(&touched.stderr)
    );
    assert_eq!(text(&touched.stdout), text(&full.stdout));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_foreign_table_is_refused_with_its_reason_and_a_table_never_goes_into_a_dataset() {
    let dir = demo("foreign");
    let other = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-scan-alignment");
    std::fs::remove_dir_all(&other).ok();
    let made = common::acego(&["demo", "--alignment", "--out", other.to_str().unwrap()]);
    assert!(made.status.success(), "{}", text(&made.stderr));
    let theirs = dir.join("theirs");
    let out = common::acego(&[
        "scan",
        other.join("mixture.toml").to_str().unwrap(),
        "--out",
        theirs.to_str().unwrap(),
        "--no-video",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));

    let m = dir.join("mixture.toml");
    let qc = common::acego(&["qc", m.to_str().unwrap(), "--stats", theirs.to_str().unwrap()]);
    assert!(qc.status.success() || qc.status.code() == Some(1), "{}", text(&qc.stderr));
    let err = text(&qc.stderr);
    assert!(
        err.contains("stats.parquet: written for another mixture")
            && err.contains("every episode is scanned"),
        "{err}"
    );

    // A damaged table, and a FIFO where the table should be: one line naming the file, and
    // the scan goes on without it.
    let damaged = dir.join("damaged");
    std::fs::create_dir_all(&damaged).unwrap();
    std::fs::write(damaged.join("stats.parquet"), b"PAR1 garbage").unwrap();
    let fifo = dir.join("fifo");
    std::fs::create_dir_all(&fifo).unwrap();
    let made = std::process::Command::new("mkfifo").arg(fifo.join("stats.parquet")).status().unwrap();
    assert!(made.success());
    for (table, why) in [(&damaged, "not a statistics table"), (&fifo, "not a regular file")] {
        let qc = common::acego(&["qc", m.to_str().unwrap(), "--stats", table.to_str().unwrap()]);
        let err = text(&qc.stderr);
        let line = err.lines().find(|l| l.contains("stats.parquet")).unwrap_or_default();
        assert!(line.contains(table.to_str().unwrap()) && line.contains(why), "{err}");
        assert!(qc.status.code().is_some_and(|c| c <= 1), "{err}");
    }

    let inside = dir.join("ego_demo/stats");
    let refused = common::acego(&["scan", m.to_str().unwrap(), "--out", inside.to_str().unwrap()]);
    assert_eq!(refused.status.code(), Some(2), "{}", text(&refused.stderr));
    assert!(text(&refused.stderr).contains("source dataset `ego_demo`"), "{}", text(&refused.stderr));
    assert!(!inside.exists(), "nothing was written inside the dataset");
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(&other).ok();
}
