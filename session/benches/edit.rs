//! A threshold edit on a session of N episodes (default 100,000; `cargo bench -p
//! acego-session --bench edit -- 1000000` for a million): the time until every verdict and
//! every summary (τ, w_data, effective supervision, signal share, coverage hulls, chunking,
//! padding) is re-derived, and the bytes of statistics per episode. Target: < 100 ms.

use std::time::Instant;

use acego_core::qc::ThresholdValue;
use acego_session::{Scope, Session};

mod synthetic;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let [_, flag, file, digest] = args.as_slice()
        && flag == "--open"
    {
        return open_and_edit(std::path::Path::new(file), digest.parse().expect("a digest"));
    }
    let n: usize = args.iter().filter_map(|a| a.parse().ok()).next().unwrap_or(100_000);
    let t0 = Instant::now();
    let table = synthetic::table(n);
    let bytes: usize = (0..table.len()).map(|i| table.row_bytes(i)).sum();
    println!(
        "built {n} episodes in {:.1} s; statistics {:.0} bytes per episode on average (max {})",
        t0.elapsed().as_secs_f64(),
        bytes as f64 / n as f64,
        (0..table.len()).map(|i| table.row_bytes(i)).max().unwrap_or(0)
    );
    let mixture = synthetic::mixture();
    // The table as a file (`acego-view scan --out`), opened by a process of its own: its
    // peak RSS is the open's alone.
    let scanned =
        acego_loaders::scan::Scanned { stamps: vec![Default::default(); table.len()], table, reused: 0 };
    let options = acego_loaders::scan::ScanOptions::default();
    let bytes = acego_loaders::stats_file::encode(&mixture, &options, &scanned).expect("encode");
    let file = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("acego-edit-bench-{}.parquet", std::process::id()));
    std::fs::write(&file, &bytes).expect("write the table");
    println!("statistics file: {} bytes ({} per episode)", bytes.len(), bytes.len() / n);
    drop(bytes);
    let want = digest(&Session::new(mixture, scanned.table));
    let open_args = ["--open".to_owned(), file.display().to_string(), want.to_string()];
    let status =
        std::process::Command::new(std::env::current_exe().expect("this bench")).args(&open_args).status();
    // `ACEGO_BENCH_KEEP_TABLE=1` keeps the file, to profile the open alone with these arguments.
    if std::env::var_os("ACEGO_BENCH_KEEP_TABLE").is_some() {
        println!("kept the table: rerun the open with {}", open_args.join(" "));
    } else {
        std::fs::remove_file(&file).ok();
    }
    assert!(status.expect("run the open").success(), "the open failed");
}

/// The evaluation and summaries of a session, as a number (their Debug text hashed, so
/// that NaN fields compare equal to themselves).
fn digest(session: &Session) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::hash::DefaultHasher::new();
    format!("{:?}", (session.evaluation(), session.summary())).hash(&mut h);
    h.finish()
}

/// Open the session from the table's file alone (as `qc` and the GUI do: read as it
/// decodes), check it is the one of the scanned table, and time the edits.
fn open_and_edit(file: &std::path::Path, want: u64) {
    let t = Instant::now();
    let read = std::fs::File::open(file).expect("open the table");
    let stored =
        acego_loaders::stats_file::decode("stats.parquet", read, &synthetic::mixture()).expect("decode");
    let read_s = t.elapsed().as_secs_f64();
    let mut session = Session::new(synthetic::mixture(), stored.into_table());
    println!(
        "open from the file: read {:.0} ms, session (first evaluation and summaries) {:.0} ms, in all {:.0} ms; peak RSS {} kB",
        read_s * 1e3,
        (t.elapsed().as_secs_f64() - read_s) * 1e3,
        t.elapsed().as_secs_f64() * 1e3,
        status_kb("VmHWM"),
    );
    assert_eq!(digest(&session), want, "the session opened from the file is the one of the scanned table");
    let mut edit = |key: &str, scope: Scope, values: &[f64]| {
        let mut times = Vec::new();
        let mut flipped = 0;
        for v in values {
            let before: Vec<_> = session.evaluation().rows.iter().map(|r| r.verdict).collect();
            let t = Instant::now();
            session.set_threshold(scope, key, ThresholdValue::Number(*v)).expect("valid");
            times.push(t.elapsed().as_secs_f64() * 1e3);
            flipped +=
                before.iter().zip(&session.evaluation().rows).filter(|(a, b)| **a != b.verdict).count();
            std::hint::black_box(session.summary());
        }
        times.sort_by(f64::total_cmp);
        println!(
            "edit {key:<22} verdicts + all summaries: median {:>6.1} ms, max {:>6.1} ms ({} episodes changed verdict over {} edits)",
            times[times.len() / 2],
            times[times.len() - 1],
            flipped,
            values.len()
        );
    };
    edit("spike_sigma", Scope::Global, &[2.5, 2.8, 3.1, 3.4, 3.7, 4.0, 3.0]);
    edit("duration_min_s", Scope::Global, &[5.0, 6.0, 8.0, 10.0, 12.0, 4.0, 3.0]);
    edit("gripper_spread_min_m", Scope::Source(0), &[0.02, 0.03, 0.04, 0.015, 0.01, 0.025, 0.015]);
    edit("static_energy", Scope::Source(1), &[1e-3, 1e-2, 1e-1, 1e-4, 3e-2, 1e-3, 1e-4]);
}

/// A line of /proc/self/status in kB (VmRSS: now, VmHWM: the peak).
fn status_kb(key: &str) -> String {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let line = status.lines().find(|l| l.starts_with(key));
    line.and_then(|l| l.split_whitespace().nth(1)).unwrap_or("?").to_owned()
}
