//! QC scan throughput on a synthetic `hand_pose` mixture (no camera frames; 5 sources ×
//! 2,000 episodes × 300 steps = 3M frames by default, `ACEGO_BENCH_EPISODES` per source to
//! change it), at 1, 2 and all threads, next to the limit: one arrow-rs pass over every data
//! file decoding the same columns (an independent reader, not the scan's own per-episode
//! read), and the yardstick `numpy_rules.py`: the same rules in vectorised numpy. Then the
//! re-open of the unchanged mixture with its statistics table, and the bytes it reads.
//! Prints frames/s.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use acego_loaders::bytes_source::{ByteError, ByteSource, FileStamp, LocalSource};
use acego_loaders::mixture::Mixture;
use acego_loaders::scan::{ScanOptions, scan, scan_incremental};
use acego_loaders::stats_file;
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

mod synthetic_hands;

const SOURCES: usize = 5;
const STEPS: usize = 300;

/// Local files, counting the bytes read.
#[derive(Debug)]
struct Counting(LocalSource, AtomicU64);

impl ByteSource for Counting {
    fn len(&self, path: &str) -> Result<u64, ByteError> {
        self.0.len(path)
    }
    fn read_range(&self, path: &str, range: std::ops::Range<u64>) -> Result<Vec<u8>, ByteError> {
        let b = self.0.read_range(path, range)?;
        self.1.fetch_add(b.len() as u64, Ordering::Relaxed);
        Ok(b)
    }
    fn list(&self, dir: &str) -> Result<Vec<String>, ByteError> {
        self.0.list(dir)
    }
    fn stamp(&self, path: &str) -> Result<FileStamp, ByteError> {
        self.0.stamp(path)
    }
    fn describe(&self, path: &str) -> String {
        self.0.describe(path)
    }
}

/// One pass of arrow-rs over every data file, decoding only `columns` (all with `None`):
/// rows read.
fn raw_decode(dir: &Path, columns: Option<&[&str]>) -> usize {
    let mut rows = 0;
    for s in 0..SOURCES {
        let file =
            std::fs::File::open(dir.join(format!("src{s}/data/chunk-000/file-000.parquet"))).expect("data");
        let builder = ParquetRecordBatchReaderBuilder::try_new(file).expect("parquet");
        let schema = builder.parquet_schema();
        let leaves: Vec<usize> = (0..schema.num_columns())
            .filter(|&i| {
                let path = schema.column(i).path().string();
                columns.is_none_or(|cs| cs.iter().any(|c| path == *c || path.starts_with(&format!("{c}."))))
            })
            .collect();
        let mask = ProjectionMask::leaves(schema, leaves);
        let reader = builder.with_projection(mask).with_batch_size(8192).build().expect("reader");
        rows += reader.map(|b| b.expect("batch").num_rows()).sum::<usize>();
    }
    rows
}

/// A Python with numpy and pyarrow: `$ACEGO_BENCH_PYTHON`, the LeRobot venv's, or `python3`.
fn numpy_python() -> Option<std::path::PathBuf> {
    let home = std::env::var_os("HOME").map(|h| Path::new(&h).join(".cache/acego-view-lerobot/bin/python"));
    [std::env::var_os("ACEGO_BENCH_PYTHON").map(Into::into), home, Some("python3".into())]
        .into_iter()
        .flatten()
        .find(|p| {
            std::process::Command::new(p)
                .args(["-c", "import numpy, pyarrow"])
                .output()
                .is_ok_and(|o| o.status.success())
        })
}

/// Seconds the numpy yardstick (`numpy_rules.py`) takes over every data file.
fn numpy_rules(python: &Path, dir: &Path, frames: usize) -> f64 {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/numpy_rules.py");
    let files = (0..SOURCES).map(|s| dir.join(format!("src{s}/data/chunk-000/file-000.parquet")));
    let out = std::process::Command::new(python).arg(script).arg("30").args(files).output().expect("python");
    let text = String::from_utf8_lossy(&out.stdout);
    let fields: Vec<&str> = text.split_whitespace().collect();
    assert!(
        out.status.success() && fields.len() == 3,
        "numpy_rules.py: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(fields[0].parse::<usize>().ok(), Some(frames), "numpy read every frame");
    fields[2].parse().expect("seconds")
}

fn best_s(runs: usize, mut f: impl FnMut()) -> f64 {
    (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let per_source: usize =
        std::env::var("ACEGO_BENCH_EPISODES").ok().and_then(|v| v.parse().ok()).unwrap_or(2000);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("acego-bench-scan-{}", std::process::id()));
    let t = Instant::now();
    let mut toml = String::new();
    for s in 0..SOURCES {
        synthetic_hands::write_source(&dir.join(format!("src{s}")), per_source, STEPS, s * 7, None);
        toml.push_str(&format!(
            "[[source]]\nname = \"src{s}\"\nkind = \"human_video\"\npath = \"src{s}\"\nlayout = \"hand_pose\"\n\n"
        ));
    }
    std::fs::write(dir.join("mixture.toml"), toml).expect("mixture");
    let episodes = SOURCES * per_source;
    let frames = (episodes * STEPS) as f64;
    println!(
        "{SOURCES} sources × {per_source} episodes × {STEPS} steps = {frames:.0} frames, hand_pose, written in {:.0} s",
        t.elapsed().as_secs_f64()
    );
    let files = Arc::new(Counting(LocalSource::new(&dir), AtomicU64::new(0)));
    let mixture = Mixture::open_config(files.clone(), "mixture.toml").expect("open");
    let columns: Vec<&str> = mixture.sources[0].layout.as_ref().expect("hand_pose").column_names();
    let runs = 3;
    let layout = best_s(runs, || assert_eq!(raw_decode(&dir, Some(&columns)), episodes * STEPS));
    println!(
        "raw decode (arrow-rs, one pass per file), the {} layout columns: {:>9.0} frames/s",
        columns.len(),
        frames / layout
    );
    // The rules read timing and every numeric column too (non-finite values anywhere).
    let raw = best_s(runs, || assert_eq!(raw_decode(&dir, None), episodes * STEPS));
    println!(
        "raw decode (arrow-rs, one pass per file), every column the scan reads: {:>9.0} frames/s",
        frames / raw
    );
    // The script's own time: interpreter start-up and imports left out.
    let numpy = numpy_python().map(|py| numpy_rules(&py, &dir, episodes * STEPS));
    match numpy {
        Some(secs) => println!(
            "vectorised numpy + pyarrow, the same rules (numpy_rules.py): {:>9.0} frames/s",
            frames / secs
        ),
        None => {
            println!("vectorised numpy yardstick: no Python with numpy and pyarrow (set ACEGO_BENCH_PYTHON)");
        }
    }
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let mut one_thread = 0.0;
    let mut counts = vec![1, 2, cores];
    counts.dedup();
    for threads in counts {
        let options = ScanOptions { threads: Some(threads), ..ScanOptions::default() };
        let secs = best_s(runs, || assert_eq!(scan(&mixture, &options, &mut |_, _| {}).len(), episodes));
        if threads == 1 {
            one_thread = secs;
        }
        let vs_numpy = numpy.map_or_else(String::new, |n| format!(", {:.1}× numpy", n / secs));
        println!(
            "full QC scan, {threads} of {cores} threads: {:>9.0} frames/s = {:.0}% of raw decode, {:.2}× one thread{vs_numpy}",
            frames / secs,
            100.0 * raw / secs,
            one_thread / secs
        );
    }
    // The statistics table: written, then the unchanged mixture re-opened with it.
    let options = ScanOptions::default();
    let scanned = scan_incremental(&mixture, &options, None, &mut |_, _| {});
    let bytes = stats_file::encode(&mixture, &options, &scanned).expect("encode");
    let table = dir.join("stats.parquet");
    std::fs::write(&table, &bytes).expect("table");
    let counted = Arc::new(Counting(LocalSource::new(&dir), AtomicU64::new(0)));
    let t = Instant::now();
    let reopened = Mixture::open_config(counted.clone(), "mixture.toml").expect("reopen");
    let metadata = counted.1.load(Ordering::Relaxed);
    let stored = stats_file::decode("stats.parquet", std::fs::File::open(&table).expect("open"), &reopened)
        .expect("decode");
    let again = scan_incremental(&reopened, &options, Some(&stored), &mut |_, _| {});
    let secs = t.elapsed().as_secs_f64();
    assert_eq!(again.reused, episodes);
    println!(
        "re-open with the table ({} bytes, {} per episode): {:.0} ms; read {} bytes of metadata, {} of episode data",
        bytes.len(),
        bytes.len() / episodes,
        secs * 1e3,
        metadata,
        counted.1.load(Ordering::Relaxed) - metadata
    );
    std::fs::remove_dir_all(&dir).ok();
}
