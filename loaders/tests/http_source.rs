//! The HTTP source's cache-and-retry protocol, driven the way the browser drives it, with
//! the answers of a static server emulated over the LeRobot-written datasets (range
//! requests honoured or ignored, folder listings or none, failing files).

mod common;

use std::path::Path;

use common::{copy_dir, shared};
use std::sync::Arc;

use acego_loaders::bytes_source::LocalSource;
use acego_loaders::http_source::{Fetch, Fetched, HttpSource, TAIL_BYTES};
use acego_loaders::mixture::Mixture;
use acego_loaders::scan::{ScanOptions, Scanned, Steps, scan, scan_incremental, stat_files};
use acego_loaders::stats_file;
use acego_loaders::{ByteError, ByteSource};

/// A static file server's answers.
struct Server {
    files: LocalSource,
    ranges: bool,
    listings: bool,
    /// Paths answered with HTTP 500.
    broken: Vec<String>,
    requests: usize,
    /// Every file fetch: the path and the bytes sent.
    log: Vec<(String, usize)>,
    /// Every byte range asked for.
    asked: Vec<(String, std::ops::Range<u64>)>,
}

impl Server {
    fn new(root: &Path) -> Self {
        Self {
            files: LocalSource::new(root),
            ranges: true,
            listings: false,
            broken: Vec::new(),
            requests: 0,
            log: Vec::new(),
            asked: Vec::new(),
        }
    }

    fn answer(&mut self, fetch: &Fetch) -> Fetched {
        self.requests += 1;
        if self.broken.iter().any(|b| b == fetch.path()) {
            return Fetched::Failed("HTTP 500".into());
        }
        let path = fetch.path();
        let body = |start: u64, end: u64| self.files.read_range(path, start..end).unwrap();
        match fetch {
            Fetch::List { dir } => match self.files.list(dir).unwrap() {
                names if self.listings && !names.is_empty() => Fetched::Listing(
                    names.iter().map(|n| format!("<a href=\"{n}/\">{n}</a>\n")).collect::<String>(),
                ),
                _ => Fetched::NotFound,
            },
            Fetch::Tail { .. } | Fetch::Range { .. } => {
                let Ok(total) = self.files.len(path) else { return Fetched::NotFound };
                let (start, end) = match fetch {
                    _ if !self.ranges => (0, total),
                    Fetch::Tail { .. } => (total.saturating_sub(TAIL_BYTES), total),
                    Fetch::Range { range, .. } => {
                        self.asked.push((path.to_owned(), range.clone()));
                        (range.start, range.end.min(total))
                    }
                    Fetch::List { .. } => unreachable!(),
                };
                let body = body(start, end);
                self.log.push((path.to_owned(), body.len()));
                Fetched::Bytes { start, total, body }
            }
        }
    }
}

/// Run `op` until an attempt needs nothing it does not have, answering the fetches in
/// between; returns the result and the number of attempts.
fn drive<T>(source: &HttpSource, server: &mut Server, mut op: impl FnMut() -> T) -> (T, usize) {
    for attempts in 1..100 {
        if let Some(result) = source.attempt(&mut op) {
            return (result, attempts);
        }
        let misses = source.take_misses();
        assert!(!misses.is_empty(), "a missed attempt records what it needs");
        for m in &misses {
            source.complete(m, server.answer(m));
        }
        assert_eq!(source.in_flight(), 0);
    }
    panic!("no progress after 100 attempts");
}

fn open_and_scan(files: Arc<dyn ByteSource>) -> Result<(Mixture, String), String> {
    let m = Mixture::open_folder(files, "", "remote").map_err(|e| e.to_string())?;
    let s = scan(&m, &ScanOptions::default(), &mut |_, _| {});
    let table = format!("{s:?}");
    Ok((m, table))
}

fn same_as_local(name: &str, configure: impl Fn(&mut Server)) {
    let Some(root) = shared(name) else { return };
    let local = open_and_scan(Arc::new(LocalSource::new(&root))).unwrap();
    let http = Arc::new(HttpSource::new("http://127.0.0.1:1/data"));
    let mut server = Server::new(&root);
    configure(&mut server);
    let files: Arc<dyn ByteSource> = http.clone();
    let (remote, attempts) = drive(&http, &mut server, || open_and_scan(files.clone()));
    let remote = remote.unwrap();
    assert!(attempts <= 12, "{name}: {attempts} attempts (dependent reads, not one per file)");
    assert_eq!(remote.1, local.1, "{name}: the QC statistics match a local read");
    let (lm, rm) = (&local.0.sources[0], &remote.0.sources[0]);
    let (ld, rd) = (lm.dataset.as_ref().unwrap(), rm.dataset.as_ref().unwrap());
    assert_eq!(format!("{:?}", rd.episodes), format!("{:?}", ld.episodes));
    for position in 0..ld.episodes.len() {
        let want = lm.load_episode(position).unwrap();
        let (got, _) = drive(&http, &mut server, || rm.load_episode(position));
        let got = got.unwrap();
        assert_eq!(format!("{:?}", got.columns), format!("{:?}", want.columns), "{name} episode {position}");
    }
    let video = &ld.episodes[0].videos.values().next().unwrap().path;
    assert_eq!(ByteSource::url(http.as_ref(), video).unwrap(), format!("http://127.0.0.1:1/data/{video}"));
}

#[test]
fn lerobot_datasets_over_range_requests_without_listings() {
    same_as_local("synthetic_bimanual_v30", |_| {});
    same_as_local("synthetic_bimanual_v21", |_| {});
}

#[test]
fn servers_that_ignore_ranges_and_list_folders() {
    same_as_local("synthetic_bimanual_v30", |s| {
        s.ranges = false;
        s.listings = true;
    });
}

/// The web page's scan in steps over HTTP: each step reads only its own episodes, no byte
/// range is fetched twice, and the last step's table is a local scan's.
#[test]
fn a_scan_in_steps_fetches_each_range_once() {
    for name in ["synthetic_bimanual_v30", "synthetic_bimanual_v21"] {
        let Some(root) = shared(name) else { return };
        let options = ScanOptions::default();
        let local = Mixture::open_folder(Arc::new(LocalSource::new(&root)), "", "remote").unwrap();
        let whole = scan_incremental(&local, &options, None, &mut |_, _| {});
        let http = Arc::new(HttpSource::new("http://h/d"));
        let mut server = Server::new(&root);
        let files: Arc<dyn ByteSource> = http.clone();
        let (m, _) = drive(&http, &mut server, || Mixture::open_folder(files.clone(), "", "remote"));
        let m = m.unwrap();
        let mut steps = Steps::new(&m, &options, 1);
        let mut last = None;
        while !steps.finished() {
            let (scanned, _) = drive(&http, &mut server, || steps.next(&m));
            assert_eq!(scanned.reused, steps.progress().0, "{name}: earlier rows are not read again");
            steps.take(&m, &scanned);
            last = Some(scanned);
        }
        let last = last.unwrap();
        assert_eq!(format!("{:?}", last.table), format!("{:?}", whole.table), "{name}");
        let sized = |s: &Scanned| s.stamps.iter().map(|s| s.sized).collect::<Vec<_>>();
        assert_eq!(sized(&last), sized(&whole), "{name}: the files' fingerprints");
        // A file's size costs its first byte (`stamp`); every other range comes once.
        let asked: Vec<_> = server.asked.iter().filter(|(_, r)| *r != (0..1)).collect();
        assert!(asked.len() > 2, "{name}: {asked:?}");
        for (i, (p, a)) in asked.iter().enumerate() {
            for (q, b) in &asked[i + 1..] {
                assert!(
                    p != q || a.end <= b.start || b.end <= a.start,
                    "{name}: {p} {a:?} and {b:?} overlap"
                );
            }
        }
    }
}

/// Reads that do not depend on each other go out in the same round: on a server without
/// folder listings a v3.0 dataset opens after `info.json`, then the tasks, the listing and
/// the probed index names together (each dependent read used to cost its own round).
#[test]
fn a_remote_dataset_opens_in_few_rounds() {
    let Some(root) = shared("synthetic_bimanual_v30") else { return };
    let http = Arc::new(HttpSource::new("http://h/d"));
    let mut server = Server::new(&root);
    let files: Arc<dyn ByteSource> = http.clone();
    let (m, attempts) = drive(&http, &mut server, || Mixture::open_folder(files.clone(), "", "r"));
    assert_eq!(m.unwrap().sources[0].dataset.as_ref().unwrap().episodes.len(), 3);
    assert!(attempts <= 4, "{attempts} attempts");
}

#[test]
fn fetched_ranges_stay_under_the_cap() {
    let Some(root) = shared("synthetic_bimanual_v30") else { return };
    let cap = 32 * 1024;
    let http = Arc::new(HttpSource::with_cap("http://h/d", cap));
    let mut server = Server::new(&root);
    let files: Arc<dyn ByteSource> = http.clone();
    let (m, _) = drive(&http, &mut server, || Mixture::open_folder(files.clone(), "", "r"));
    let m = m.unwrap();
    let mut peak = 0;
    for position in 0..3 {
        let (e, _) = drive(&http, &mut server, || m.sources[0].load_episode(position));
        assert_eq!(e.unwrap().meta.episode_index, position);
        // One episode's reads at most beyond the cap.
        peak = peak.max(http.cached_bytes());
    }
    let data = std::fs::metadata(root.join("data/chunk-000/file-000.parquet")).unwrap().len();
    assert!(peak <= cap + data, "cache {peak} B for a cap of {cap} B");
    assert!(http.fetched_bytes() > http.cached_bytes(), "older ranges were dropped");
}

#[test]
fn a_failing_file_is_an_error_naming_its_url_not_a_hang() {
    let Some(root) = shared("synthetic_bimanual_v21") else { return };
    let http = Arc::new(HttpSource::new("http://h/d"));
    let mut server = Server::new(&root);
    server.broken.push("data/chunk-000/episode_000001.parquet".into());
    let files: Arc<dyn ByteSource> = http.clone();
    let (m, _) = drive(&http, &mut server, || Mixture::open_folder(files.clone(), "", "r"));
    let m = m.unwrap();
    let (bad, _) = drive(&http, &mut server, || m.sources[0].load_episode(1));
    let message = bad.unwrap_err().to_string();
    assert!(message.contains("http://h/d/data/chunk-000/episode_000001.parquet"), "{message}");
    assert!(message.contains("HTTP 500"), "{message}");
    let (good, _) = drive(&http, &mut server, || m.sources[0].load_episode(2));
    assert!(good.is_ok(), "the other episodes still load");
    assert!(matches!(http.len("nope.json"), Err(ByteError::Pending { .. })));
}

/// A statistics table published beside a remote dataset (where `acego-view scan` puts it):
/// the mixture opens with every episode from the table and no byte of episode data (one
/// byte per data and video file, for its size); an episode whose file changed size is
/// rescanned, and only that one.
#[test]
fn a_published_table_opens_a_remote_dataset_without_its_data() {
    for name in ["synthetic_bimanual_v30", "synthetic_bimanual_v21"] {
        let Some(src) = shared(name) else { return };
        let root = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("published-{name}"));
        std::fs::remove_dir_all(&root).ok();
        copy_dir(&src, &root.join(name));
        let options = ScanOptions::default();
        let local = Mixture::open_folder(Arc::new(LocalSource::new(&root)), name, name).unwrap();
        let fresh = scan_incremental(&local, &options, None, &mut |_, _| {});
        let table = root.join(stats_file::table_dir_name(name, true)).join(stats_file::STATS_FILE);
        std::fs::create_dir_all(table.parent().unwrap()).unwrap();
        std::fs::write(&table, stats_file::encode(&local, &options, &fresh).unwrap()).unwrap();
        let table_path = format!("{}/{}", stats_file::table_dir_name(name, true), stats_file::STATS_FILE);

        let open = |server: &mut Server| -> Scanned {
            let http = Arc::new(HttpSource::new("http://h/d"));
            let files: Arc<dyn ByteSource> = http.clone();
            let (scanned, _) = drive(&http, server, || {
                let m = Mixture::open_folder(files.clone(), name, name).map_err(|e| e.to_string())?;
                let stored =
                    stats_file::read_from(files.as_ref(), &table_path, &m).map_err(|e| e.to_string())?;
                stat_files(&m).map_err(|e| e.to_string())?;
                Ok::<_, String>(scan_incremental(&m, &options, stored.as_ref(), &mut |_, _| {}))
            });
            scanned.unwrap()
        };
        let mut server = Server::new(&root);
        let remote = open(&mut server);
        assert_eq!(remote.reused, fresh.table.len(), "{name}: every episode from the table");
        assert_eq!(format!("{:?}", remote.table), format!("{:?}", fresh.table), "{name}");
        let episode_files: Vec<&(String, usize)> =
            server.log.iter().filter(|(p, _)| p.contains("/data/") || p.contains("/videos/")).collect();
        assert!(
            !episode_files.is_empty() && episode_files.iter().all(|(_, n)| *n == 1),
            "{name}: {episode_files:?}"
        );
        let fetched: usize = server.log.iter().map(|(_, n)| n).sum();
        let table_bytes = std::fs::metadata(&table).unwrap().len() as usize;
        eprintln!("{name}: opened with its table, {fetched} bytes fetched ({table_bytes} of them the table)");

        if name.ends_with("v21") {
            // A video of episode 1 cut short: its size changed, so episode 1 alone is rescanned.
            let video =
                root.join(name).join("videos/chunk-000/observation.images.cam_high/episode_000001.mp4");
            let bytes = std::fs::read(&video).unwrap();
            std::fs::write(&video, &bytes[..bytes.len() - 100]).unwrap();
            let changed = open(&mut Server::new(&root));
            assert_eq!(changed.reused, fresh.table.len() - 1, "{name}: only the changed episode rescans");
            // A video gone (404): its episode is rescanned (and unreadable), the open goes on.
            std::fs::remove_file(video.with_file_name("episode_000002.mp4")).unwrap();
            let gone = open(&mut Server::new(&root));
            assert_eq!(gone.reused, fresh.table.len() - 2, "{name}: episodes 1 and 2 rescan");
            assert!(
                gone.table.error(2).is_some_and(|e| e.contains("episode_000002.mp4")),
                "{:?}",
                gone.table.error(2)
            );
        }
    }
}
