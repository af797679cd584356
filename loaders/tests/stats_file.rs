//! The statistics table as a file, and the scan that reuses it: a table read back gives the
//! same table as a fresh scan, bit for bit; touching one episode's file rescans exactly that
//! episode; a table of another version or mixture is refused; a damaged one is an error.
//! And the parallel scan equals the sequential one for any block size.

mod common;

use std::path::PathBuf;

use common::copy_dir;
use std::sync::Arc;

use acego_loaders::demo;
use acego_loaders::mixture::{Mixture, open_path};
use acego_loaders::scan::{ScanOptions, Scanned, scan, scan_incremental};
use acego_loaders::stats_file::{self, StoredStats};

/// Bit for bit: Debug prints every f64 so that it reads back to the same bits (NaN as NaN).
fn same(a: &acego_core::qc::StatsTable, b: &acego_core::qc::StatsTable) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

fn round_trip(m: &Mixture, options: &ScanOptions, scanned: &Scanned) -> StoredStats {
    let bytes = stats_file::encode(m, options, scanned).unwrap();
    stats_file::decode("stats.parquet", bytes::Bytes::from(bytes), m).unwrap()
}

fn scratch() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
}

fn demo_on_disk(tag: &str) -> PathBuf {
    let dir = scratch().join(format!("acego-stats-{tag}-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let built = demo::build().unwrap();
    acego_loaders::output::write_tree_atomic(&dir, &built.files).unwrap();
    dir
}

#[test]
fn a_table_read_back_gives_the_fresh_scan_bit_for_bit() {
    let dir = demo_on_disk("round-trip");
    let m = open_path(&dir.join("mixture.toml")).unwrap();
    let options = ScanOptions::default();
    let fresh = scan_incremental(&m, &options, None, &mut |_, _| {});
    assert_eq!(fresh.reused, 0);
    assert!(fresh.table.len() > 10);
    let stored = round_trip(&m, &options, &fresh);
    assert_eq!(stored.len(), fresh.table.len());
    assert!(same(&stored.clone().into_table(), &fresh.table), "the file's rows are the scan's table");
    let again = scan_incremental(&m, &options, Some(&stored), &mut |_, _| {});
    assert_eq!(again.reused, fresh.table.len(), "every episode comes from the table");
    assert!(same(&again.table, &fresh.table), "the reused table differs from the fresh scan");
    assert_eq!(again.stamps, fresh.stamps);
    // Bounded per episode: the in-memory row stays within 1.5 KB.
    let worst = (0..fresh.table.len()).map(|i| fresh.table.row_bytes(i)).max().unwrap();
    assert!(worst <= 1536, "a row takes {worst} bytes");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn touching_one_episodes_file_rescans_exactly_that_episode() {
    let Some(src) = common::shared("synthetic_bimanual_v21") else { return };
    let dir = scratch().join(format!("acego-stats-touch-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    copy_dir(&src, &dir);
    let m = open_path(&dir).unwrap();
    let options = ScanOptions::default();
    let first = scan_incremental(&m, &options, None, &mut |_, _| {});
    assert_eq!(first.table.len(), 3);
    let stored = round_trip(&m, &options, &first);
    // A new modification time on episode 1's parquet file, same bytes.
    let file = std::fs::File::options()
        .append(true)
        .open(dir.join("data/chunk-000/episode_000001.parquet"))
        .unwrap();
    file.set_modified(std::time::SystemTime::now() + std::time::Duration::from_secs(5)).unwrap();
    drop(file);
    let again = scan_incremental(&m, &options, Some(&stored), &mut |_, _| {});
    assert_eq!(again.reused, 2, "only episode 1 is read again");
    assert_ne!(again.stamps[1], first.stamps[1]);
    assert_eq!((again.stamps[0], again.stamps[2]), (first.stamps[0], first.stamps[2]));
    assert!(same(&again.table, &first.table), "same bytes, same statistics");
    // A video changed size: that episode again.
    let video = dir.join("videos/chunk-000/observation.images.cam_high/episode_000002.mp4");
    std::fs::OpenOptions::new().append(true).open(&video).unwrap();
    let mut bytes = std::fs::read(&video).unwrap();
    bytes.extend_from_slice(&[0; 8]);
    std::fs::write(&video, bytes).unwrap();
    let stored = round_trip(&m, &options, &again);
    let third = scan_incremental(&m, &options, Some(&stored), &mut |_, _| {});
    assert_eq!(third.reused, 2);
    // Another scan option (no video checks) reuses nothing, and says so.
    let no_video = ScanOptions { video_sync: false, ..options };
    let lines = stored.stale_sources(&m, &no_video);
    assert!(lines.len() == 1 && lines[0].contains("video checks"), "{lines:?}");
    assert_eq!(scan_incremental(&m, &no_video, Some(&stored), &mut |_, _| {}).reused, 0);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_sources_changed_config_rescans_that_source() {
    let dir = demo_on_disk("config");
    let m = open_path(&dir.join("mixture.toml")).unwrap();
    let options = ScanOptions::default();
    let first = scan_incremental(&m, &options, None, &mut |_, _| {});
    let stored = round_trip(&m, &options, &first);
    let mut changed = m.clone();
    let mut config = changed.sources[1].config.clone();
    config.weight *= 2.0;
    changed.sources[1] = changed.sources[1].reconfigured(config);
    let lines = stored.stale_sources(&changed, &options);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(lines[0].contains(&format!("`{}`", changed.sources[1].config.name)), "{lines:?}");
    let again = scan_incremental(&changed, &options, Some(&stored), &mut |_, _| {});
    let of_source0 = first.table.source.iter().filter(|s| **s == 0).count();
    assert_eq!(again.reused, of_source0);
    std::fs::remove_dir_all(&dir).ok();
}

/// Rewrite a table's file-level keys.
fn with_key(bytes: Vec<u8>, key: &str, value: &str) -> Vec<u8> {
    let builder =
        parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(bytes::Bytes::from(bytes))
            .unwrap();
    let mut meta = builder.schema().metadata().clone();
    meta.insert(key.into(), value.into());
    let schema = Arc::new(builder.schema().as_ref().clone().with_metadata(meta));
    let batches: Vec<_> = builder.build().unwrap().map(Result::unwrap).collect();
    let mut out = Vec::new();
    let mut w = parquet::arrow::ArrowWriter::try_new(&mut out, schema.clone(), None).unwrap();
    for b in batches {
        w.write(&b.with_schema(schema.clone()).unwrap()).unwrap();
    }
    w.close().unwrap();
    out
}

#[test]
fn a_table_of_another_version_or_mixture_is_refused_and_a_damaged_one_is_an_error() {
    let (_, files) = demo::in_memory().unwrap();
    let m = Mixture::open_config(Arc::new(files), "mixture.toml").unwrap();
    let options = ScanOptions { video_sync: false, ..ScanOptions::default() };
    let scanned = scan_incremental(&m, &options, None, &mut |_, _| {});
    let bytes = stats_file::encode(&m, &options, &scanned).unwrap();
    let decode = |b: Vec<u8>, m: &Mixture| {
        stats_file::decode("T.parquet", bytes::Bytes::from(b), m).map(|_| ()).unwrap_err().to_string()
    };

    let old = decode(with_key(bytes.clone(), "acego.tool", "0.0.1"), &m);
    assert!(old.starts_with("T.parquet") && old.contains("written by acego-view 0.0.1"), "{old}");
    let version = decode(with_key(bytes.clone(), "acego.stats_version", "999"), &m);
    assert!(version.contains("statistics version 999"), "{version}");

    let mut renamed = m.clone();
    for (i, s) in renamed.sources.iter_mut().enumerate() {
        s.config.name = format!("other{i}");
    }
    let foreign = decode(bytes.clone(), &renamed);
    assert!(foreign.contains("another mixture") && foreign.contains("other0"), "{foreign}");

    // A table holding an episode twice is an error naming it.
    let mut doubled = scanned.clone();
    let last = doubled.table.len() - 1;
    let (source, episode) = (doubled.table.source[last], doubled.table.episode_index[last]);
    doubled.table.push(source, episode, &doubled.table.row_stats(last));
    doubled.stamps.push(doubled.stamps[last]);
    let twice = decode(stats_file::encode(&m, &options, &doubled).unwrap(), &m);
    let name = &m.sources[usize::from(source)].config.name;
    assert!(
        twice.contains(&format!("episode {episode} of source `{name}` is in the table twice")),
        "{twice}"
    );

    let garbage = decode(b"PAR1 not really".to_vec(), &m);
    assert!(garbage.contains("not a statistics table"), "{garbage}");
    // Every truncation of the file is an error, never a panic.
    for cut in (0..bytes.len()).step_by(bytes.len() / 23 + 1) {
        assert!(
            stats_file::decode("T", bytes::Bytes::copy_from_slice(&bytes[..cut]), &m).is_err(),
            "cut at {cut}"
        );
    }
}

/// Sequential (one thread, one block) against several threads and block sizes.
fn parallel_equals_sequential(m: &Mixture) -> acego_core::qc::StatsTable {
    let one = ScanOptions { threads: Some(1), block_episodes: 1000, ..ScanOptions::default() };
    let sequential = scan(m, &one, &mut |_, _| {});
    for (threads, block) in [(2, 1), (2, 3), (3, 2), (1, 1)] {
        let options = ScanOptions { threads: Some(threads), block_episodes: block, ..one };
        let mut calls = Vec::new();
        let parallel = scan(m, &options, &mut |done, total| calls.push((done, total)));
        assert!(same(&parallel, &sequential), "{threads} threads, blocks of {block}");
        assert_eq!(calls.last(), Some(&(sequential.len(), sequential.len())));
        assert!(calls.windows(2).all(|w| w[0].0 <= w[1].0), "progress only grows");
    }
    sequential
}

/// Flipped bytes anywhere in the footer (offsets, lengths, types of every column chunk) are
/// the file's error, never a panic: the parquet reader asserts on negative offsets (found by
/// `fuzz/`'s `stats_file` target).
#[test]
fn a_table_with_a_damaged_footer_is_an_error_never_a_panic() {
    let (_, files) = demo::in_memory().unwrap();
    let m = Mixture::open_config(Arc::new(files), "mixture.toml").unwrap();
    let options = ScanOptions { video_sync: false, ..ScanOptions::default() };
    let scanned = scan_incremental(&m, &options, None, &mut |_, _| {});
    let bytes = stats_file::encode(&m, &options, &scanned).unwrap();
    let footer = u32::from_le_bytes(bytes[bytes.len() - 8..bytes.len() - 4].try_into().unwrap()) as usize;
    let start = bytes.len() - 8 - footer;
    let (mut errors, mut panics) = (0, Vec::new());
    for at in start..bytes.len() - 8 {
        let mut damaged = bytes.clone();
        damaged[at] ^= 0xFF;
        let decode = std::panic::AssertUnwindSafe(|| {
            stats_file::decode("T", bytes::Bytes::from(damaged), &m).map(|_| ())
        });
        match std::panic::catch_unwind(decode) {
            Ok(r) => errors += usize::from(r.is_err()),
            Err(_) => panics.push(at),
        }
    }
    assert!(panics.is_empty(), "panics at footer bytes {panics:?}");
    assert!(errors > footer / 4, "most damage is noticed ({errors} of {footer})");
    for (what, footer) in acego_testkit::CLAIMING_FOOTERS {
        let e =
            stats_file::decode("T", bytes::Bytes::from(acego_testkit::footer_only(footer)), &m).unwrap_err();
        assert!(e.to_string().contains("footer byte"), "{what}: {e}");
    }
}

#[test]
fn the_parallel_scan_equals_the_sequential_one_bit_for_bit() {
    let (_, files) = demo::in_memory().unwrap();
    let m = Mixture::open_config(Arc::new(files), "mixture.toml").unwrap();
    assert!(parallel_equals_sequential(&m).len() > 10);
}

/// The repeat check compares an episode's frames with its predecessor's: a block that starts
/// at the copy reads its predecessor first, so the finding does not depend on the blocks.
#[test]
fn a_repeated_video_is_found_whatever_the_blocks() {
    let Some(src) = common::shared("synthetic_bimanual_v21") else { return };
    let dir = scratch().join(format!("acego-stats-repeat-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    copy_dir(&src, &dir);
    let videos = dir.join("videos/chunk-000/observation.images.cam_high");
    std::fs::copy(videos.join("episode_000001.mp4"), videos.join("episode_000002.mp4")).unwrap();
    let m = open_path(&dir).unwrap();
    let table = parallel_equals_sequential(&m);
    let found = table.detail(2, acego_core::qc::Rule::SyncWindow).unwrap_or_default();
    assert!(found.contains("repeat those of episode 1"), "{found:?}");
    std::fs::remove_dir_all(&dir).ok();
}
