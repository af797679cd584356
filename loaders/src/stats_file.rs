//! The statistics table as a file: one Parquet row per episode with everything the rules
//! and the live summaries need (the scalar statistics as columns, the bounded per-hand
//! structures — spike z-scores, step sketches, coverage points — in one binary column), the
//! fingerprint of the files each row was computed from, and what the table was made by.
//! Re-opening a mixture with its table rescans only the episodes whose fingerprint changed;
//! a table from another version or another mixture is refused, never silently used.

use std::collections::HashMap;
use std::sync::Arc;

use acego_core::qc::{EpisodeStats, StatsTable};
use acego_core::reliability::sketch::{Bin, Cell, Scale};
use arrow_array::builder::{BinaryBuilder, StringBuilder};
use arrow_array::{
    Array, ArrayRef, BinaryArray, BooleanArray, Float64Array, RecordBatch, StringArray, UInt32Array,
    UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::file::reader::ChunkReader;

use crate::bytes_source::{ByteError, ByteSource};
use crate::error::LoadError;
use crate::mixture::{Mixture, Source};
use crate::scan::{EpisodeStamp, ScanOptions, Scanned, ScannedRow};

/// Version of the statistics a table holds; a table of another version is refused.
pub const STATS_VERSION: u32 = 2;
/// The table's file inside its folder (`NAME.acego-stats/`).
pub const STATS_FILE: &str = "stats.parquet";
const TOOL: &str = env!("CARGO_PKG_VERSION");

/// The table's folder beside what was opened: `mix.toml` → `mix.acego-stats`, a dataset
/// folder `d` → `d.acego-stats` (never inside a dataset).
pub fn table_dir_name(opened: &str, is_dir: bool) -> String {
    let stem = match opened.rsplit_once('.') {
        Some((stem, _)) if !is_dir && !stem.is_empty() => stem,
        _ => opened,
    };
    format!("{stem}.acego-stats")
}

/// The table at `path` inside `files` (e.g. published beside a dataset on a web server) for
/// `mixture`: `Ok(None)` when there is none.
pub fn read_from(
    files: &dyn ByteSource,
    path: &str,
    mixture: &Mixture,
) -> Result<Option<StoredStats>, LoadError> {
    match files.read_all(path) {
        Err(ByteError::NotFound { .. }) => Ok(None),
        Err(e) => Err(e.into()),
        Ok(bytes) => decode(&files.describe(path), bytes::Bytes::from(bytes), mixture).map(Some),
    }
}

/// A digest of everything in a source's config the statistics depend on (layout, columns,
/// camera, units): a source whose config changed is rescanned.
pub fn source_digest(source: &Source) -> u64 {
    let mut d = crate::digest::Digest::new();
    d.text(&format!("{:?}", source.config));
    d.finish()
}

/// A table read back: its rows as one statistics table, with their files' fingerprints.
#[derive(Debug, Clone)]
pub struct StoredStats {
    file: String,
    video_sync: bool,
    sources: Vec<StoredSource>,
    /// The rows in the file's order; `source` indexes `sources`.
    rows: StatsTable,
    stamps: Vec<EpisodeStamp>,
    /// Per row: its task cluster was read from a column (else it is its task's id).
    own_cluster: Vec<bool>,
}

/// One source of a stored table.
#[derive(Debug, Clone)]
pub struct StoredSource {
    pub name: String,
    config: u64,
    /// (episode index, its row), by episode index.
    rows: Vec<(u32, u32)>,
}

impl StoredSource {
    /// Sort the rows by episode; an episode in the table twice is an error.
    fn index(&mut self) -> Result<(), String> {
        self.rows.sort_unstable();
        match self.rows.windows(2).find(|w| w[0].0 == w[1].0) {
            Some(w) => Err(format!("episode {} of source `{}` is in the table twice", w[0].0, self.name)),
            None => Ok(()),
        }
    }
}

/// The rows of a stored table usable for one source of a mixture.
#[derive(Debug, Clone, Copy)]
pub struct Reuse<'a> {
    stored: &'a StoredStats,
    source: &'a StoredSource,
}

impl Reuse<'_> {
    /// The stored row of an episode, when its files still match `stamp`.
    pub fn row(&self, episode_index: usize, stamp: &EpisodeStamp) -> Option<usize> {
        let episode = u32::try_from(episode_index).ok()?;
        let at = self.source.rows.binary_search_by_key(&episode, |r| r.0).ok()?;
        let row = self.source.rows[at].1 as usize;
        stamp.matches(&self.stored.stamps[row]).then_some(row)
    }
}

impl StoredStats {
    /// A scan's rows held as a table read back holds them (`file` names it in messages): a
    /// scan that goes on in steps takes the rows of its earlier steps from it.
    pub fn of_scanned(file: &str, mixture: &Mixture, options: &ScanOptions, scanned: &Scanned) -> Self {
        let t = &scanned.table;
        let mut sources: Vec<StoredSource> = mixture
            .sources
            .iter()
            .map(|s| StoredSource { name: s.config.name.clone(), config: source_digest(s), rows: Vec::new() })
            .collect();
        for i in 0..t.len() {
            sources[usize::from(t.source[i])].rows.push((t.episode_index[i], i as u32));
        }
        // A scan has each episode once.
        sources.iter_mut().for_each(|s| s.rows.sort_unstable());
        let own_cluster = (0..t.len()).map(|i| clusters_from_column(mixture, t, i)).collect();
        Self {
            file: file.to_owned(),
            video_sync: options.video_sync,
            sources,
            rows: t.clone(),
            stamps: scanned.stamps[..t.len()].to_vec(),
            own_cluster,
        }
    }

    /// The rows usable for mixture source `s`: those of the source of the same name, when
    /// its config and the scan's options are what they were.
    pub fn source_rows(&self, mixture: &Mixture, s: usize, options: &ScanOptions) -> Option<Reuse<'_>> {
        let source = mixture.sources.get(s)?;
        let stored = self.sources.iter().find(|t| t.name == source.config.name)?;
        (stored.config == source_digest(source) && self.video_sync == options.video_sync)
            .then_some(Reuse { stored: self, source: stored })
    }

    /// The rows in the file's order, their `source` indexing the table's sources (the
    /// mixture's, in its order, for a table [`encode`] wrote for it): what a tool that
    /// reads a table without its datasets works on.
    pub fn into_table(self) -> StatsTable {
        self.rows
    }

    /// Append stored row `i` to `table` as a row of source `source`.
    pub fn push_row(&self, i: usize, table: &mut StatsTable, source: u16) {
        stored_row(&self.rows, i, self.own_cluster[i]).push_into(table, source);
    }

    /// Rows in the table.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn file(&self) -> &str {
        &self.file
    }

    /// Why rows of the mixture's sources cannot be taken from this table (a source's config
    /// changed, another scan option), one line each; empty when all can.
    pub fn stale_sources(&self, mixture: &Mixture, options: &ScanOptions) -> Vec<String> {
        let mut out = Vec::new();
        if self.video_sync != options.video_sync {
            out.push(format!(
                "{}: scanned {} the video checks; every episode is rescanned",
                self.file,
                if self.video_sync { "with" } else { "without" }
            ));
            return out;
        }
        for (s, source) in mixture.sources.iter().enumerate() {
            let name = &source.config.name;
            match self.sources.iter().find(|t| &t.name == name) {
                None => out.push(format!("{}: no rows of source `{name}`; it is scanned", self.file)),
                Some(_) if self.source_rows(mixture, s, options).is_none() => out.push(format!(
                    "{}: source `{name}`'s config changed since the table was written; it is rescanned",
                    self.file
                )),
                Some(_) => {}
            }
        }
        out
    }
}

fn schema() -> Schema {
    let f = |name: &str, t: DataType, nullable: bool| Field::new(name, t, nullable);
    let mut fields = vec![
        f("source", DataType::Utf8, false),
        f("episode_index", DataType::UInt32, false),
        f("files_fingerprint", DataType::UInt64, false),
        f("sizes_fingerprint", DataType::UInt64, false),
        f("unreadable", DataType::Boolean, false),
        f("error", DataType::Utf8, true),
        f("length", DataType::UInt32, false),
        f("is_human", DataType::Boolean, false),
        f("frame_index_ok", DataType::Boolean, false),
        f("nonfinite", DataType::UInt32, false),
    ];
    fields.extend(FLOATS.iter().map(|(name, _)| f(name, DataType::Float64, false)));
    fields.extend([
        f("window_findings", DataType::Utf8, true),
        f("task", DataType::Utf8, true),
        f("task_cluster", DataType::UInt32, true),
        f("content_fingerprint", DataType::UInt64, false),
        f("sketches", DataType::Binary, false),
    ]);
    Schema::new(fields)
}

type FloatField = fn(&mut EpisodeStats) -> &mut f64;

/// The f64 statistics, by column name.
const FLOATS: [(&str, FloatField); 12] = [
    ("duration_s", |s| &mut s.duration_s),
    ("timestamp_step_error_s", |s| &mut s.timestamp_step_error_s),
    ("rotation_error", |s| &mut s.rotation_error),
    ("motion_energy", |s| &mut s.motion_energy),
    ("inter_hand_median_m", |s| &mut s.inter_hand_median_m),
    ("order_fraction", |s| &mut s.order_fraction),
    ("speed_correlation", |s| &mut s.speed_correlation),
    ("gripper_spread_m", |s| &mut s.gripper_spread_m),
    ("projection_fraction", |s| &mut s.projection_fraction),
    ("sync_offset_s", |s| &mut s.sync_offset_s),
    ("window_error_frames", |s| &mut s.window_error_frames),
    ("face_conf_max", |s| &mut s.face_conf_max),
];

/// Whether row `i`'s task cluster comes from its source's column.
fn clusters_from_column(mixture: &Mixture, t: &StatsTable, i: usize) -> bool {
    mixture.sources.get(usize::from(t.source[i])).is_some_and(|s| s.config.task_cluster_column.is_some())
}

/// Row `i` of a table as a row to push into another (its task as text, its cluster kept
/// only when `own_cluster`).
fn stored_row(t: &StatsTable, i: usize, own_cluster: bool) -> ScannedRow {
    ScannedRow {
        episode_index: t.episode_index[i],
        stats: t.row_stats(i),
        task: (!t.unreadable[i]).then(|| t.tasks[t.task[i] as usize].clone()),
        cluster: own_cluster.then_some(t.task_cluster[i]),
        error: t.error(i).map(str::to_owned),
        window_text: t.detail(i, acego_core::qc::Rule::SyncWindow).map(str::to_owned),
    }
}

/// The table of a scan as Parquet bytes.
pub fn encode(mixture: &Mixture, options: &ScanOptions, scanned: &Scanned) -> Result<Vec<u8>, String> {
    let t = &scanned.table;
    let n = t.len();
    let mut rows: Vec<ScannedRow> =
        (0..n).map(|i| stored_row(t, i, clusters_from_column(mixture, t, i))).collect();
    let name =
        |i: usize| mixture.sources.get(usize::from(t.source[i])).map_or("", |s| s.config.name.as_str());
    let text = |f: &dyn Fn(usize) -> Option<String>| {
        let mut b = StringBuilder::new();
        (0..n).for_each(|i| b.append_option(f(i)));
        Arc::new(b.finish()) as ArrayRef
    };
    let mut columns: Vec<ArrayRef> = vec![
        text(&|i| Some(name(i).to_owned())),
        Arc::new(UInt32Array::from(t.episode_index.clone())),
        Arc::new(UInt64Array::from_iter_values(scanned.stamps.iter().map(|s| s.timed))),
        Arc::new(UInt64Array::from_iter_values(scanned.stamps.iter().map(|s| s.sized))),
        Arc::new(BooleanArray::from(t.unreadable.clone())),
        text(&|i| rows[i].error.clone()),
        Arc::new(UInt32Array::from(t.length.clone())),
        Arc::new(BooleanArray::from(t.is_human.clone())),
        Arc::new(BooleanArray::from(t.frame_index_ok.clone())),
        Arc::new(UInt32Array::from(t.nonfinite.clone())),
    ];
    for (_, field) in FLOATS {
        columns.push(Arc::new(Float64Array::from_iter_values(rows.iter_mut().map(|r| *field(&mut r.stats)))));
    }
    columns.push(text(&|i| rows[i].window_text.clone()));
    columns.push(text(&|i| rows[i].task.clone()));
    columns.push(Arc::new(UInt32Array::from_iter(rows.iter().map(|r| r.cluster))));
    columns.push(Arc::new(UInt64Array::from(t.fingerprint.clone())));
    let mut blobs = BinaryBuilder::new();
    for r in &rows {
        blobs.append_value(encode_sketches(&r.stats));
    }
    columns.push(Arc::new(blobs.finish()));
    let sources: Vec<serde_json::Value> = mixture
        .sources
        .iter()
        .enumerate()
        .map(|(i, s)| {
            serde_json::json!({
                "name": s.config.name,
                "config": format!("{:016x}", source_digest(s)),
                "fps_hz": t.source_fps_hz.get(i).copied().unwrap_or(1.0),
            })
        })
        .collect();
    let meta = HashMap::from([
        ("acego.stats_version".to_owned(), STATS_VERSION.to_string()),
        ("acego.tool".to_owned(), TOOL.to_owned()),
        ("acego.sources".to_owned(), serde_json::Value::from(sources).to_string()),
        ("acego.video_sync".to_owned(), options.video_sync.to_string()),
    ]);
    let schema = Arc::new(schema().with_metadata(meta));
    let batch = RecordBatch::try_new(schema.clone(), columns).map_err(|e| e.to_string())?;
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::SNAPPY)
        .build();
    let mut buf = Vec::new();
    let mut w =
        parquet::arrow::ArrowWriter::try_new(&mut buf, schema, Some(props)).map_err(|e| e.to_string())?;
    w.write(&batch).map_err(|e| e.to_string())?;
    w.close().map_err(|e| e.to_string())?;
    Ok(buf)
}

/// One table of the parts' rows in their order (each part a table of some of `mixture`'s
/// episodes, e.g. one per cluster task), as [`encode`] writes it: the same bytes as one
/// scan of the same episodes in that order.
pub fn merge(mixture: &Mixture, options: &ScanOptions, parts: &[bytes::Bytes]) -> Result<Vec<u8>, LoadError> {
    let mut scanned = Scanned::default();
    scanned.table.source_fps_hz = crate::scan::source_fps(mixture);
    for (k, bytes) in parts.iter().enumerate() {
        let file = format!("part {k}");
        let part = decode(&file, bytes.clone(), mixture)?;
        if part.video_sync != options.video_sync {
            return Err(LoadError::file(&file, "scanned with other options (video checks) than the merge"));
        }
        for i in 0..part.len() {
            let stored = &part.sources[usize::from(part.rows.source[i])];
            let source =
                mixture.sources.iter().position(|m| m.config.name == stored.name).ok_or_else(|| {
                    LoadError::file(&file, format!("source `{}` is not in the mixture", stored.name))
                })?;
            part.push_row(i, &mut scanned.table, source as u16);
            scanned.stamps.push(part.stamps[i]);
        }
    }
    encode(mixture, options, &scanned).map_err(|e| LoadError::file("merged table", e))
}

/// Read a table (`file` names it in messages) for `mixture`: refused when another version
/// of acego-view wrote it, or it holds none of the mixture's sources. A panic of the parquet
/// reader on a damaged footer is this file's error.
pub fn decode<R: ChunkReader + 'static>(
    file: &str,
    reader: R,
    mixture: &Mixture,
) -> Result<StoredStats, LoadError> {
    crate::guard::guarded(|| decode_unguarded(file, reader, mixture)).unwrap_or_else(|panic| {
        Err(LoadError::file(file, format!("not a statistics table (the parquet reader gave up: {panic})")))
    })
}

fn decode_unguarded<R: ChunkReader + 'static>(
    file: &str,
    reader: R,
    mixture: &Mixture,
) -> Result<StoredStats, LoadError> {
    let fail = |m: String| LoadError::file(file, m);
    let file_bytes = reader.len();
    let meta =
        crate::parquet_io::load_footer(&reader).map_err(|e| fail(format!("not a statistics table: {e}")))?;
    let builder =
        parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::new_with_metadata(reader, meta);
    let kv = builder.schema().metadata().clone();
    let key = |k: &str| kv.get(k).map(String::as_str);
    let (Some(version), Some(tool)) = (key("acego.stats_version"), key("acego.tool")) else {
        return Err(fail("not an acego-view statistics table (no `acego.stats_version` key)".into()));
    };
    if version != STATS_VERSION.to_string() || tool != TOOL {
        return Err(fail(format!(
            "written by acego-view {tool} (statistics version {version}); this is acego-view {TOOL} \
             (version {STATS_VERSION}): rescan with `acego-view scan --out`"
        )));
    }
    let sources: Vec<(String, u64, f64)> = key("acego.sources")
        .and_then(|s| serde_json::from_str::<serde_json::Value>(s).ok())
        .and_then(|v| {
            v.as_array()?
                .iter()
                .map(|s| {
                    Some((
                        s["name"].as_str()?.to_owned(),
                        u64::from_str_radix(s["config"].as_str()?, 16).ok()?,
                        s["fps_hz"].as_f64().filter(|f| f.is_finite() && *f > 0.0)?,
                    ))
                })
                .collect()
        })
        .ok_or_else(|| fail("key `acego.sources` is not a list of {name, config, fps_hz}".into()))?;
    let ours: Vec<&str> = mixture.sources.iter().map(|s| s.config.name.as_str()).collect();
    if !sources.iter().any(|(n, ..)| ours.contains(&n.as_str())) {
        let theirs: Vec<&str> = sources.iter().map(|(n, ..)| n.as_str()).collect();
        return Err(fail(format!(
            "written for another mixture (sources {}; this one has {}): not used",
            theirs.join(", "),
            ours.join(", ")
        )));
    }
    let mut rows = StatsTable { source_fps_hz: sources.iter().map(|s| s.2).collect(), ..Default::default() };
    // A row takes at least a byte of the file: a footer claiming more is not believed.
    let claimed =
        builder.metadata().file_metadata().num_rows().clamp(0, i64::try_from(file_bytes).unwrap_or(i64::MAX));
    rows.reserve(usize::try_from(claimed).unwrap_or(0));
    let out = StoredStats {
        file: file.to_owned(),
        video_sync: key("acego.video_sync") == Some("true"),
        rows,
        sources: sources
            .into_iter()
            .map(|(name, config, _)| StoredSource { name, config, rows: Vec::new() })
            .collect(),
        stamps: Vec::new(),
        own_cluster: Vec::new(),
    };
    let reader = builder.build().map_err(|e| fail(e.to_string()))?;
    let batches = reader.map(|b| b.map_err(|e| e.to_string()));
    let mut out = read_batches(batches, out).map_err(fail)?;
    out.sources.iter_mut().try_for_each(StoredSource::index).map_err(fail)?;
    Ok(out)
}

/// The decoded batches' rows into `out`: where there are threads, the rows are read on one
/// while the parquet reader decompresses and decodes the next batches on this one (each
/// about half of a large table's read).
fn read_batches(
    batches: impl Iterator<Item = Result<RecordBatch, String>>,
    mut out: StoredStats,
) -> Result<StoredStats, String> {
    #[cfg(not(target_arch = "wasm32"))]
    return std::thread::scope(|scope| {
        let (send, receive) = std::sync::mpsc::sync_channel::<RecordBatch>(2);
        let rows = scope.spawn(move || {
            receive.into_iter().try_for_each(|batch| read_batch(&batch, &mut out)).map(|()| out)
        });
        for batch in batches {
            // A closed channel: the rows' thread stopped at an error, which `join` gives.
            if send.send(batch?).is_err() {
                break;
            }
        }
        drop(send);
        rows.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    });
    #[cfg(target_arch = "wasm32")]
    {
        for batch in batches {
            read_batch(&batch?, &mut out)?;
        }
        Ok(out)
    }
}

fn read_batch(batch: &RecordBatch, out: &mut StoredStats) -> Result<(), String> {
    fn col<'a, T: 'static>(b: &'a RecordBatch, name: &str) -> Result<&'a T, String> {
        b.column_by_name(name)
            .and_then(|c| c.as_any().downcast_ref::<T>())
            .ok_or_else(|| format!("column `{name}` is missing or of another type"))
    }
    let source = col::<StringArray>(batch, "source")?;
    let episode = col::<UInt32Array>(batch, "episode_index")?;
    let timed = col::<UInt64Array>(batch, "files_fingerprint")?;
    let sized = col::<UInt64Array>(batch, "sizes_fingerprint")?;
    let error = col::<StringArray>(batch, "error")?;
    let length = col::<UInt32Array>(batch, "length")?;
    let is_human = col::<BooleanArray>(batch, "is_human")?;
    let frame_index_ok = col::<BooleanArray>(batch, "frame_index_ok")?;
    let nonfinite = col::<UInt32Array>(batch, "nonfinite")?;
    let floats: Vec<&Float64Array> =
        FLOATS.iter().map(|(name, _)| col::<Float64Array>(batch, name)).collect::<Result<_, _>>()?;
    let window = col::<StringArray>(batch, "window_findings")?;
    let task = col::<StringArray>(batch, "task")?;
    let cluster = col::<UInt32Array>(batch, "task_cluster")?;
    let content = col::<UInt64Array>(batch, "content_fingerprint")?;
    let sketches = col::<BinaryArray>(batch, "sketches")?;
    // One row's statistics, refilled for every row (its vectors keep their capacity).
    let mut stats = EpisodeStats::unreadable(1.0, 0, false);
    for i in 0..batch.num_rows() {
        let at = |m: String| format!("row {i}: {m}");
        let name = source.value(i);
        let s = out
            .sources
            .iter()
            .position(|s| s.name == name)
            .ok_or_else(|| at(format!("source `{name}` is not in `acego.sources`")))?;
        let row = out.rows.len() as u32;
        out.sources[s].rows.push((episode.value(i), row));
        stats.length = length.value(i);
        stats.is_human = is_human.value(i);
        stats.frame_index_ok = frame_index_ok.value(i);
        stats.nonfinite = nonfinite.value(i);
        for ((_, field), values) in FLOATS.iter().zip(&floats) {
            *field(&mut stats) = values.value(i);
        }
        stats.fingerprint = content.value(i);
        stats.task = if task.is_valid(i) { out.rows.task_id(task.value(i)) } else { 0 };
        let own_cluster = cluster.is_valid(i);
        stats.task_cluster = if own_cluster { cluster.value(i) } else { stats.task };
        decode_sketches(sketches.value(i), &mut stats).map_err(at)?;
        out.rows.push(s as u16, episode.value(i), &stats);
        if error.is_valid(i) {
            out.rows.set_unreadable(row as usize, error.value(i).to_owned());
        }
        if window.is_valid(i) {
            out.rows.window_findings.insert(row, window.value(i).to_owned());
        }
        out.own_cluster.push(own_cluster);
        out.stamps.push(EpisodeStamp { timed: timed.value(i), sized: sized.value(i), has_times: false });
    }
    Ok(())
}

/// The bounded per-hand structures of a row, little-endian, counts before their items.
fn encode_sketches(s: &EpisodeStats) -> Vec<u8> {
    let mut b = Vec::with_capacity(512);
    let count = |b: &mut Vec<u8>, n: usize| b.extend_from_slice(&(n as u16).to_le_bytes());
    for h in &s.spike {
        b.extend_from_slice(&h.steps.to_le_bytes());
        count(&mut b, h.top_z.len());
        h.top_z.iter().for_each(|z| b.extend_from_slice(&z.to_le_bytes()));
        h.above.iter().for_each(|a| b.extend_from_slice(&a.to_le_bytes()));
    }
    for k in &s.steps {
        for hist in [&k.jump, &k.jerk] {
            b.extend_from_slice(&[hist.scale.level, hist.scale.shift]);
            count(&mut b, hist.bins.len());
            for bin in &hist.bins {
                b.extend_from_slice(&bin.code.to_le_bytes());
                b.push(bin.count);
            }
        }
        b.extend_from_slice(&[k.scale.level, k.scale.shift]);
        count(&mut b, k.cells.len());
        for c in &k.cells {
            b.extend_from_slice(&c.jump.to_le_bytes());
            b.extend_from_slice(&c.jerk.to_le_bytes());
            b.extend_from_slice(&[c.steps, c.valid]);
        }
    }
    for points in s.hull.iter().chain(&s.sample) {
        count(&mut b, points.len());
        points.iter().flatten().for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
    }
    b
}

/// Reads what [`encode_sketches`] wrote; a short or long blob is an error.
struct Blob<'a>(&'a [u8]);

impl Blob<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let (head, rest) = self.0.split_first_chunk::<N>().ok_or("`sketches` ends early")?;
        self.0 = rest;
        Ok(*head)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take::<1>()?[0])
    }
    fn u16(&mut self) -> Result<u16, String> {
        self.take().map(u16::from_le_bytes)
    }
    /// A count, then that many items of `N` bytes each, into `out` (cleared first).
    fn list<T, const N: usize>(
        &mut self,
        out: &mut Vec<T>,
        item: impl Fn(&[u8; N]) -> T,
    ) -> Result<(), String> {
        let n = usize::from(self.u16()?);
        let bytes = self.0.get(..n * N).ok_or("`sketches` ends early")?;
        self.0 = &self.0[n * N..];
        out.clear();
        out.extend(bytes.as_chunks::<N>().0.iter().map(item));
        Ok(())
    }
    fn scale(&mut self) -> Result<Scale, String> {
        Ok(Scale { level: self.u8()?, shift: self.u8()? })
    }
}

/// Fill `s`'s bounded structures from a blob, reusing their vectors.
fn decode_sketches(bytes: &[u8], s: &mut EpisodeStats) -> Result<(), String> {
    let mut b = Blob(bytes);
    let u16_at = |c: &[u8], i: usize| u16::from_le_bytes([c[i], c[i + 1]]);
    let f32_at = |c: &[u8], i: usize| f32::from_le_bytes([c[i], c[i + 1], c[i + 2], c[i + 3]]);
    for h in &mut s.spike {
        h.steps = u32::from_le_bytes(b.take()?);
        b.list(&mut h.top_z, |c: &[u8; 4]| f32::from_le_bytes(*c))?;
        for a in &mut h.above {
            *a = b.u16()?;
        }
    }
    for k in &mut s.steps {
        for hist in [&mut k.jump, &mut k.jerk] {
            hist.scale = b.scale()?;
            b.list(&mut hist.bins, |c: &[u8; 3]| Bin { code: u16_at(c, 0), count: c[2] })?;
        }
        k.scale = b.scale()?;
        b.list(&mut k.cells, |c: &[u8; 6]| Cell {
            jump: u16_at(c, 0),
            jerk: u16_at(c, 2),
            steps: c[4],
            valid: c[5],
        })?;
    }
    for points in s.hull.iter_mut().chain(&mut s.sample) {
        b.list(points, |c: &[u8; 8]| [f32_at(c, 0), f32_at(c, 4)])?;
    }
    if b.0.is_empty() { Ok(()) } else { Err(format!("`sketches` has {} bytes too many", b.0.len())) }
}
