//! Files on a static HTTP server behind the synchronous [`ByteSource`] trait.
//!
//! A browser can only fetch asynchronously, so reads are answered from a cache of fetched
//! byte ranges. A read the cache cannot answer records a [`Fetch`] and fails with
//! [`ByteError::Pending`]; whoever drives the source performs the recorded fetches (range
//! requests), hands the answers to [`HttpSource::complete`] and runs the whole operation
//! again. An attempt only counts when it ran without a single miss ([`HttpSource::attempt`]),
//! so no result ever rests on a file that was not fetched yet. Misses of one attempt are
//! all recorded (the readers go on past a failed episode), so an operation needs about as
//! many attempts as its longest chain of dependent reads (size → footer → column chunks).
//!
//! Memory is bounded: past `cap_bytes`, the ranges least recently used are dropped (never
//! those the current attempt read, so every attempt makes progress).

use std::collections::{HashMap, HashSet};
use std::ops::Range;
use std::sync::{Arc, Mutex, MutexGuard};

use crate::bytes_source::{ByteError, ByteSource, FileStamp};

/// The first request for a file asks for its last bytes: the size comes back in
/// `Content-Range`, and a parquet footer or a small JSON file comes with it.
pub const TAIL_BYTES: u64 = 64 * 1024;
/// Missing ranges are fetched in whole aligned blocks of this size.
pub const BLOCK_BYTES: u64 = 1 << 20;
/// Consecutive missing blocks of a file are fetched together, up to this many bytes.
pub const FETCH_BYTES: u64 = 8 << 20;
/// Default bound on cached bytes.
pub const DEFAULT_CAP_BYTES: u64 = 512 << 20;

/// A request the cache needs answered.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Fetch {
    /// The size of a file and its last [`TAIL_BYTES`] (`Range: bytes=-N`).
    Tail { path: String },
    /// Bytes of a file (`Range: bytes=a-b`).
    Range { path: String, range: Range<u64> },
    /// A folder's HTML index (static servers' autoindex), for [`ByteSource::list`].
    List { dir: String },
}

impl Fetch {
    /// The path relative to the source's root (a folder for [`Fetch::List`]).
    pub fn path(&self) -> &str {
        match self {
            Self::Tail { path } | Self::Range { path, .. } => path,
            Self::List { dir } => dir,
        }
    }

    /// The `Range` header to send, if any.
    pub fn range_header(&self) -> Option<String> {
        match self {
            Self::Tail { .. } => Some(format!("bytes=-{TAIL_BYTES}")),
            Self::Range { range, .. } => Some(format!("bytes={}-{}", range.start, range.end - 1)),
            Self::List { .. } => None,
        }
    }
}

/// What a fetch brought back.
#[derive(Debug, Clone, PartialEq)]
pub enum Fetched {
    /// Bytes from `start` of a file of `total` bytes. A server that ignores `Range`
    /// answers 200 with the whole file: `start` 0 and `total` the body's length.
    Bytes {
        start: u64,
        total: u64,
        body: Vec<u8>,
    },
    /// The HTML of a folder index.
    Listing(String),
    NotFound,
    /// Anything else (network error, HTTP 500...): reads of that path fail with it.
    Failed(String),
}

/// Parse the `Content-Range` value `bytes a-b/total` (or `bytes */total` of a 416) into
/// the start and total; `None` when the total is unknown (`*`).
pub fn parse_content_range(value: &str) -> Option<(u64, u64)> {
    let rest = value.trim().strip_prefix("bytes")?.trim();
    let (range, total) = rest.split_once('/')?;
    let total = total.trim().parse().ok()?;
    let start = if range.trim() == "*" { 0 } else { range.split_once('-')?.0.trim().parse().ok()? };
    Some((start, total))
}

/// Entry names of an autoindex page (nginx, Apache, `python -m http.server`...): the
/// relative `href`s one level down, without query links or parents.
pub fn parse_listing(html: &str) -> Vec<String> {
    let mut names: Vec<String> = html
        .split("href=\"")
        .skip(1)
        .filter_map(|rest| rest.split('"').next())
        .filter(|h| !h.starts_with(['?', '#', '/']) && !h.contains("://") && !h.starts_with(".."))
        .map(|h| percent_decode(h.trim_end_matches('/')))
        .filter(|n| !n.is_empty() && !n.contains('/') && n != ".")
        .collect();
    names.sort();
    names.dedup();
    names
}

/// Undo `%XX` escapes (invalid ones are kept as written).
pub fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = bytes.get(i + 1..i + 3).and_then(|h| std::str::from_utf8(h).ok());
        match (bytes[i], hex.and_then(|h| u8::from_str_radix(h, 16).ok())) {
            (b'%', Some(b)) => {
                out.push(b);
                i += 3;
            }
            (b, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[derive(Debug)]
struct Chunk {
    start: u64,
    bytes: Arc<Vec<u8>>,
    /// The attempt that last read it.
    used: u64,
}

#[derive(Debug, Default)]
enum FileState {
    #[default]
    Unknown,
    Sized {
        len: u64,
        chunks: Vec<Chunk>,
    },
    NotFound,
    Failed(String),
}

#[derive(Debug, Default)]
struct State {
    files: HashMap<String, FileState>,
    listings: HashMap<String, Result<Vec<String>, String>>,
    /// Recorded by reads, not yet handed out by `take_misses`.
    queued: Vec<Fetch>,
    in_flight: HashSet<Fetch>,
    missed: bool,
    epoch: u64,
    cached_bytes: u64,
    fetched_bytes: u64,
}

/// A dataset (or mixture folder) under a base URL.
#[derive(Debug)]
pub struct HttpSource {
    base_url: String,
    cap_bytes: u64,
    state: Mutex<State>,
}

impl HttpSource {
    pub fn new(base_url: &str) -> Self {
        Self::with_cap(base_url, DEFAULT_CAP_BYTES)
    }

    pub fn with_cap(base_url: &str, cap_bytes: u64) -> Self {
        Self { base_url: base_url.trim_end_matches('/').to_owned(), cap_bytes, state: Mutex::default() }
    }

    /// The URL of a path inside the source (a folder's URL ends in `/`).
    pub fn full_url(&self, path: &str) -> String {
        if path.is_empty() { format!("{}/", self.base_url) } else { format!("{}/{path}", self.base_url) }
    }

    /// The URL of what a fetch asks for.
    pub fn fetch_url(&self, fetch: &Fetch) -> String {
        match fetch {
            Fetch::List { dir } if !dir.is_empty() => format!("{}/", self.full_url(dir)),
            f => self.full_url(f.path()),
        }
    }

    fn state(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Run `op` as one attempt: `Some(result)` when every read it made was answered from
    /// the cache, `None` when it missed (then [`take_misses`](Self::take_misses) says what
    /// to fetch before trying again).
    pub fn attempt<T>(&self, op: impl FnOnce() -> T) -> Option<T> {
        self.begin();
        let result = op();
        (!self.missed()).then_some(result)
    }

    /// Start an attempt: forget the misses of the last one.
    pub fn begin(&self) {
        let mut s = self.state();
        s.missed = false;
        s.epoch += 1;
    }

    /// Whether a read since [`begin`](Self::begin) missed the cache.
    pub fn missed(&self) -> bool {
        self.state().missed
    }

    /// The fetches recorded since they were last taken; they count as in flight until
    /// [`complete`](Self::complete)d.
    /// Blocks of a file that follow each other go out as one fetch of at most
    /// [`FETCH_BYTES`].
    pub fn take_misses(&self) -> Vec<Fetch> {
        let mut s = self.state();
        let mut queued = std::mem::take(&mut s.queued);
        let key = |f: &Fetch| match f {
            Fetch::Range { path, range } => (0, path.clone(), range.start),
            _ => (1, String::new(), 0),
        };
        queued.sort_by_cached_key(key);
        let mut out: Vec<Fetch> = Vec::with_capacity(queued.len());
        for f in queued {
            if let (Some(Fetch::Range { path: p, range: r }), Fetch::Range { path: q, range: t }) =
                (out.last_mut(), &f)
                && p == q
                && r.end == t.start
                && t.end - r.start <= FETCH_BYTES
            {
                r.end = t.end;
                continue;
            }
            out.push(f);
        }
        s.in_flight.extend(out.iter().cloned());
        out
    }

    /// Fetches handed out and not completed yet.
    pub fn in_flight(&self) -> usize {
        self.state().in_flight.len()
    }

    /// Bytes held in the cache now.
    pub fn cached_bytes(&self) -> u64 {
        self.state().cached_bytes
    }

    /// Bytes received in all.
    pub fn fetched_bytes(&self) -> u64 {
        self.state().fetched_bytes
    }

    /// Hand over the answer to a fetch.
    pub fn complete(&self, fetch: &Fetch, fetched: Fetched) {
        let mut s = self.state();
        s.in_flight.remove(fetch);
        if let Fetched::Bytes { body, .. } = &fetched {
            s.fetched_bytes += body.len() as u64;
        }
        match (fetch, fetched) {
            (Fetch::List { dir }, Fetched::Listing(html)) => {
                s.listings.insert(dir.clone(), Ok(parse_listing(&html)));
            }
            (Fetch::List { dir }, Fetched::NotFound | Fetched::Bytes { .. }) => {
                s.listings.insert(dir.clone(), Ok(Vec::new()));
            }
            (Fetch::List { dir }, Fetched::Failed(m)) => {
                s.listings.insert(dir.clone(), Err(m));
            }
            (f, Fetched::Bytes { start, total, body }) => {
                let epoch = s.epoch;
                let end = start + body.len() as u64;
                let added = body.len() as u64;
                let file = s.files.entry(f.path().to_owned()).or_default();
                if !matches!(file, FileState::Sized { len, .. } if *len == total) {
                    *file = FileState::Sized { len: total, chunks: Vec::new() };
                }
                if let FileState::Sized { chunks, .. } = file
                    && end <= total
                {
                    // Ranges the new one covers are redundant.
                    let before: u64 = chunks.iter().map(|c| c.bytes.len() as u64).sum();
                    chunks.retain(|c| c.start < start || c.start + c.bytes.len() as u64 > end);
                    let after: u64 = chunks.iter().map(|c| c.bytes.len() as u64).sum();
                    chunks.push(Chunk { start, bytes: Arc::new(body), used: epoch });
                    s.cached_bytes = s.cached_bytes + added + after - before;
                }
                self.evict(&mut s);
            }
            (f, Fetched::NotFound) => {
                s.files.insert(f.path().to_owned(), FileState::NotFound);
            }
            (f, Fetched::Failed(m)) => {
                s.files.insert(f.path().to_owned(), FileState::Failed(m));
            }
            (f, Fetched::Listing(_)) => {
                s.files.insert(f.path().to_owned(), FileState::Failed("a folder, not a file".into()));
            }
        }
    }

    /// Drop least recently used ranges (not read by the current attempt) past the cap.
    fn evict(&self, s: &mut State) {
        while s.cached_bytes > self.cap_bytes {
            let epoch = s.epoch;
            let oldest = s
                .files
                .iter()
                .filter_map(|(path, f)| match f {
                    FileState::Sized { chunks, .. } => chunks
                        .iter()
                        .enumerate()
                        .filter(|(_, c)| c.used < epoch)
                        .min_by_key(|(_, c)| c.used)
                        .map(|(i, c)| (c.used, path.clone(), i)),
                    _ => None,
                })
                .min();
            let Some((_, path, i)) = oldest else { return };
            if let Some(FileState::Sized { chunks, .. }) = s.files.get_mut(&path) {
                let gone = chunks.swap_remove(i);
                s.cached_bytes -= gone.bytes.len() as u64;
            }
        }
    }

    fn miss(&self, s: &mut State, fetch: Fetch) -> ByteError {
        s.missed = true;
        let path = self.full_url(fetch.path());
        let covers = |f: &Fetch| match (f, &fetch) {
            (Fetch::Range { path: p, range: r }, Fetch::Range { path: q, range: t }) => {
                p == q && r.start <= t.start && t.end <= r.end
            }
            (f, fetch) => f == fetch,
        };
        if !s.in_flight.iter().any(covers) && !s.queued.iter().any(covers) {
            s.queued.push(fetch);
        }
        ByteError::Pending { path }
    }
}

/// Copy `range` out of the chunks if they cover it, marking the ones used; otherwise the
/// gaps, widened to whole blocks (clamped to `len`).
fn assemble(
    chunks: &mut [Chunk],
    range: &Range<u64>,
    len: u64,
    epoch: u64,
) -> Result<Vec<u8>, Vec<Range<u64>>> {
    let mut out = Vec::with_capacity((range.end - range.start) as usize);
    let mut gaps = Vec::new();
    let mut at = range.start;
    while at < range.end {
        // The chunk covering `at` that reaches furthest.
        let best = chunks
            .iter_mut()
            .filter(|c| c.start <= at && c.start + c.bytes.len() as u64 > at)
            .max_by_key(|c| c.start + c.bytes.len() as u64);
        match best {
            Some(c) => {
                c.used = epoch;
                let stop = (c.start + c.bytes.len() as u64).min(range.end);
                out.extend_from_slice(&c.bytes[(at - c.start) as usize..(stop - c.start) as usize]);
                at = stop;
            }
            None => {
                // Up to the next chunk start (or the end).
                let next = chunks.iter().map(|c| c.start).filter(|&s| s > at).min().unwrap_or(range.end);
                let stop = next.min(range.end);
                // Whole blocks, one by one: two reads sharing a block then fetch it once.
                let mut block = at / BLOCK_BYTES * BLOCK_BYTES;
                while block < stop {
                    gaps.push(block..(block + BLOCK_BYTES).min(len));
                    block += BLOCK_BYTES;
                }
                at = stop;
            }
        }
    }
    if gaps.is_empty() { Ok(out) } else { Err(gaps) }
}

impl ByteSource for HttpSource {
    fn len(&self, path: &str) -> Result<u64, ByteError> {
        let mut s = self.state();
        match s.files.get(path) {
            Some(FileState::Sized { len, .. }) => Ok(*len),
            Some(FileState::NotFound) => Err(ByteError::NotFound { path: self.full_url(path) }),
            Some(FileState::Failed(m)) => {
                Err(ByteError::Io { path: self.full_url(path), message: m.clone() })
            }
            Some(FileState::Unknown) | None => Err(self.miss(&mut s, Fetch::Tail { path: path.to_owned() })),
        }
    }

    /// The size alone: a server's times are not the files'. An unknown size costs one byte
    /// (`Range: bytes=0-0`, the total comes back in `Content-Range`), not the tail.
    fn stamp(&self, path: &str) -> Result<FileStamp, ByteError> {
        {
            let mut s = self.state();
            if matches!(s.files.get(path), None | Some(FileState::Unknown)) {
                return Err(self.miss(&mut s, Fetch::Range { path: path.to_owned(), range: 0..1 }));
            }
        }
        self.len(path).map(|len| FileStamp { len, modified_ns: None })
    }

    fn read_range(&self, path: &str, range: Range<u64>) -> Result<Vec<u8>, ByteError> {
        let len = self.len(path)?;
        if range.start > range.end || range.end > len {
            return Err(ByteError::OutOfRange {
                path: self.full_url(path),
                start: range.start,
                end: range.end,
                len,
            });
        }
        let mut s = self.state();
        let epoch = s.epoch;
        let Some(FileState::Sized { chunks, .. }) = s.files.get_mut(path) else {
            return Err(ByteError::Io {
                path: self.full_url(path),
                message: "forgotten while reading".into(),
            });
        };
        match assemble(chunks, &range, len, epoch) {
            Ok(bytes) => Ok(bytes),
            Err(gaps) => {
                let mut err = None;
                for range in gaps {
                    err = Some(self.miss(&mut s, Fetch::Range { path: path.to_owned(), range }));
                }
                Err(err.expect("at least one gap"))
            }
        }
    }

    fn list(&self, dir: &str) -> Result<Vec<String>, ByteError> {
        let mut s = self.state();
        match s.listings.get(dir) {
            Some(Ok(names)) => Ok(names.clone()),
            Some(Err(m)) => Err(ByteError::Io { path: self.full_url(dir), message: m.clone() }),
            None => Err(self.miss(&mut s, Fetch::List { dir: dir.to_owned() })),
        }
    }

    fn describe(&self, path: &str) -> String {
        self.full_url(path)
    }

    fn url(&self, path: &str) -> Option<String> {
        Some(self.full_url(path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn content_range_and_listing_parse() {
        assert_eq!(parse_content_range("bytes 100-199/1000"), Some((100, 1000)));
        assert_eq!(parse_content_range("bytes */0"), Some((0, 0)));
        assert_eq!(parse_content_range("bytes 0-9/*"), None);
        let html = r#"<a href="../">..</a><a href="?C=N">sort</a><a href="chunk-000/">chunk-000/</a>
            <a href="file%20one.parquet">x</a><a href="https://x.org/a">ext</a><a href="/abs">abs</a>"#;
        assert_eq!(parse_listing(html), ["chunk-000", "file one.parquet"]);
    }

    /// Reads of one attempt whose gaps share blocks fetch each block once, consecutive
    /// blocks as one range of at most FETCH_BYTES; a block in flight is not asked again.
    #[test]
    #[allow(clippy::single_range_in_vec_init)] // lists of reads, some of one
    fn missing_blocks_are_fetched_once_and_together() {
        let source = HttpSource::new("http://h");
        let n = FETCH_BYTES / BLOCK_BYTES;
        let len = (n + 8) * BLOCK_BYTES;
        let tail = Fetch::Tail { path: "f".into() };
        source.complete(&tail, Fetched::Bytes { start: len - 10, total: len, body: vec![0; 10] });
        let at = |blocks: f64| (blocks * BLOCK_BYTES as f64) as u64;
        let misses = |reads: &[Range<u64>]| {
            source.begin();
            for r in reads {
                assert!(matches!(source.read_range("f", r.clone()), Err(ByteError::Pending { .. })));
            }
            source.take_misses()
        };
        let range = |r: Range<u64>| Fetch::Range { path: "f".into(), range: r };
        assert_eq!(misses(&[at(0.5)..at(1.5), at(1.2)..at(2.5)]), [range(0..at(3.0))]);
        assert_eq!(misses(&[at(0.5)..at(2.8)]), [], "in flight already");
        let (from, to) = (3.0, 3.5 + n as f64);
        assert_eq!(
            misses(&[at(from)..at(to)]),
            [range(at(from)..at(from + n as f64)), range(at(from + n as f64)..at(4.0 + n as f64))]
        );
    }

    #[test]
    fn gaps_widen_to_blocks_and_covered_ranges_assemble() {
        let mut chunks = vec![Chunk { start: 10, bytes: Arc::new((10..20).collect()), used: 0 }];
        assert_eq!(assemble(&mut chunks, &(12..15), 3 * BLOCK_BYTES, 1), Ok(vec![12, 13, 14]));
        assert_eq!(chunks[0].used, 1);
        let far = BLOCK_BYTES + 5..BLOCK_BYTES + 9;
        let block = BLOCK_BYTES..2 * BLOCK_BYTES;
        assert_eq!(assemble(&mut chunks, &far, 3 * BLOCK_BYTES, 2), Err(vec![block]));
        assert_eq!(assemble(&mut chunks, &(5..25), 100, 2), Err(vec![0..100, 0..100]));
    }
}
