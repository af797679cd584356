//! A new LeRobot dataset from selected episodes (or time ranges) of a source: the rows as
//! stored, every original column intact, renumbered from 0 (`episode_index`, `index`,
//! `task_index`; `frame_index` and `timestamp` from 0 for a trimmed range), optional extra
//! feature columns; videos never re-encoded (the mp4 files the kept episodes use are copied,
//! each episode pointing at its time range in them); metadata and statistics recomputed over
//! the kept frames in LeRobot's format.

use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::Arc;

use arrow_array::cast::AsArray;
use arrow_array::types::{Float32Type, Float64Type, Int32Type, Int64Type};
use arrow_array::{
    Array, ArrayRef, FixedSizeListArray, Float32Array, Float64Array, Int32Array, Int64Array, RecordBatch,
};
use arrow_schema::{DataType, Field, Schema};
use serde_json::{Value, json};

use super::stats::{FeatureStats, sample_indices};
use super::write::{self, EpisodeEntry, InfoTotals, VideoRef};
use super::{BOOKKEEPING, CodebaseVersion, Dataset};
use crate::columns::{self, Column};
use crate::error::LoadError;
use crate::mixture::{LoadedEpisode, Source};

/// The dataset version to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    V30,
    V21,
}

/// An extra float32 feature written beside the original columns.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtraFeature {
    pub name: String,
    pub width: usize,
    pub names: Vec<String>,
}

/// One episode (or a range of it) to export.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportEpisode {
    /// Position in the source dataset's episode index.
    pub position: usize,
    /// Rows of the episode to keep (end exclusive).
    pub rows: Range<usize>,
    /// Per extra feature, its values for these rows, row-major.
    pub extra: Vec<Vec<f32>>,
}

/// A file of the export: bytes, or a file of the source dataset to copy as it is.
#[derive(Debug, Clone, PartialEq)]
pub enum OutFile {
    Bytes(Vec<u8>),
    /// A path inside the source's byte source.
    Copy(String),
}

/// Where an exported episode came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mapped {
    pub episode_index: usize,
    pub source_episode_index: usize,
    pub from_frame: usize,
    pub to_frame: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Exported {
    /// Paths relative to the new dataset's root.
    pub files: Vec<(String, OutFile)>,
    pub mapping: Vec<Mapped>,
}

/// A column like `template` (Int64, Int32, or a one-item list of them) holding `values`.
fn int_column(template: &dyn Array, values: &[i64], file: &str, name: &str) -> Result<ArrayRef, LoadError> {
    let bad =
        || LoadError::field(file, name, format!("cannot renumber a column of type {}", template.data_type()));
    Ok(match template.data_type() {
        DataType::Int64 => Arc::new(Int64Array::from(values.to_vec())),
        DataType::Int32 => Arc::new(Int32Array::from(values.iter().map(|v| *v as i32).collect::<Vec<_>>())),
        DataType::FixedSizeList(item, 1) => {
            let inner = int_column(template.as_fixed_size_list().values().as_ref(), values, file, name)?;
            Arc::new(FixedSizeListArray::try_new(item.clone(), 1, inner, None).map_err(|_| bad())?)
        }
        _ => return Err(bad()),
    })
}

/// A float column like `template` (Float32, Float64, or a one-item list) holding `values`.
fn float_like(template: &dyn Array, values: &[f64], file: &str, name: &str) -> Result<ArrayRef, LoadError> {
    let bad =
        || LoadError::field(file, name, format!("cannot renumber a column of type {}", template.data_type()));
    Ok(match template.data_type() {
        DataType::Float32 => {
            Arc::new(Float32Array::from(values.iter().map(|v| *v as f32).collect::<Vec<_>>()))
        }
        DataType::Float64 => Arc::new(Float64Array::from(values.to_vec())),
        DataType::FixedSizeList(item, 1) => {
            let inner = float_like(template.as_fixed_size_list().values().as_ref(), values, file, name)?;
            Arc::new(FixedSizeListArray::try_new(item.clone(), 1, inner, None).map_err(|_| bad())?)
        }
        _ => return Err(bad()),
    })
}

/// The first value per row of a numeric column (scalars or one-item lists).
fn first_values(a: &dyn Array) -> Option<Vec<f64>> {
    match a.data_type() {
        DataType::Float32 => {
            Some(a.as_primitive::<Float32Type>().values().iter().map(|v| f64::from(*v)).collect())
        }
        DataType::Float64 => Some(a.as_primitive::<Float64Type>().values().to_vec()),
        DataType::Int64 => Some(a.as_primitive::<Int64Type>().values().iter().map(|v| *v as f64).collect()),
        DataType::Int32 => {
            Some(a.as_primitive::<Int32Type>().values().iter().map(|v| f64::from(*v)).collect())
        }
        DataType::FixedSizeList(_, 1) => first_values(a.as_fixed_size_list().values().as_ref()),
        _ => None,
    }
}

/// The rows `range` of an episode's batches as one batch.
fn slice_rows(batches: &[RecordBatch], range: &Range<usize>) -> Vec<RecordBatch> {
    let mut out = Vec::new();
    let mut start = 0;
    for b in batches {
        let (lo, hi) = (range.start.max(start), range.end.min(start + b.num_rows()));
        if lo < hi {
            out.push(b.slice(lo - start, hi - lo));
        }
        start += b.num_rows();
    }
    out
}

/// The raw `features` object of the source's `meta/info.json`.
fn source_features(ds: &Dataset) -> Result<serde_json::Map<String, Value>, LoadError> {
    let path = crate::bytes_source::join(ds.root(), "meta/info.json")?;
    let file = ds.source().describe(&path);
    let v: Value = serde_json::from_slice(&ds.source().read_all(&path)?)
        .map_err(|e| LoadError::file(&file, format!("not valid JSON: {e}")))?;
    v.get("features")
        .and_then(Value::as_object)
        .cloned()
        .ok_or_else(|| LoadError::field(&file, "features", "missing"))
}

/// Export `episodes` of `source` (in the given order) as a new dataset.
pub fn export(
    source: &Source,
    episodes: &[ExportEpisode],
    extra: &[ExtraFeature],
    format: Format,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Exported, LoadError> {
    let ds = source.dataset.as_ref().map_err(Clone::clone)?;
    let mut features = source_features(ds)?;
    let video_keys: Vec<String> =
        ds.info.features.iter().filter(|(_, f)| f.dtype == "video").map(|(k, _)| k.clone()).collect();
    let trimmed =
        episodes.iter().any(|e| ds.episodes.get(e.position).is_some_and(|m| e.rows != (0..m.length)));
    if format == Format::V21
        && !video_keys.is_empty()
        && (ds.info.codebase_version == CodebaseVersion::V3_0 || trimmed)
    {
        return Err(LoadError::file(
            ds.source().describe(ds.root()),
            "a v2.1 export with videos needs each exported episode's frames in an mp4 of their own (v2.1 has no \
             time ranges), which cannot be made without re-encoding from a v3.0 source or a trimmed range; \
             export as --format v3.0",
        ));
    }
    for f in extra {
        features.insert(f.name.clone(), json!({"dtype": "float32", "shape": [f.width], "names": f.names}));
    }
    let feature_names: Vec<String> = features.keys().cloned().collect();
    let mut tasks = acego_core::qc::Narrations::default();
    let mut entries = Vec::new();
    let mut groups: Vec<Vec<RecordBatch>> = Vec::new();
    let mut schema: Option<Arc<Schema>> = None;
    let mut files: Vec<(String, OutFile)> = Vec::new();
    // Per camera: source mp4 → its file index in the export.
    let mut copied: BTreeMap<String, BTreeMap<String, i64>> = BTreeMap::new();
    let mut mapping = Vec::new();
    let mut frames_reader = crate::frames::FrameReader::new();
    let mut next_index = 0i64;
    for (k, e) in episodes.iter().enumerate() {
        let meta = ds.episodes.get(e.position).ok_or_else(|| {
            LoadError::file(ds.source().describe(ds.root()), format!("no episode at position {}", e.position))
        })?;
        let file = ds.source().describe(&meta.data_path);
        let rows = e.rows.start.min(meta.length)..e.rows.end.min(meta.length);
        let len = rows.len();
        let batches = slice_rows(&ds.read_episode_batches(e.position)?, &rows);
        let task = meta.tasks.first().cloned().unwrap_or_default();
        let task_index = i64::from(tasks.id(&task));
        let mut out_batches = Vec::new();
        let mut done = 0usize;
        let mut first_ts = None;
        for b in &batches {
            let n = b.num_rows();
            let mut cols: Vec<(Field, ArrayRef)> = Vec::new();
            for (field, col) in b.schema().fields().iter().zip(b.columns()) {
                let name = field.name().as_str();
                let renumbered: Option<ArrayRef> = match name {
                    "episode_index" => Some(int_column(col.as_ref(), &vec![k as i64; n], &file, name)?),
                    "task_index" => Some(int_column(col.as_ref(), &vec![task_index; n], &file, name)?),
                    "index" => {
                        let v: Vec<i64> = (0..n as i64).map(|i| next_index + done as i64 + i).collect();
                        Some(int_column(col.as_ref(), &v, &file, name)?)
                    }
                    "frame_index" => {
                        let v: Vec<i64> = (0..n as i64).map(|i| done as i64 + i).collect();
                        Some(int_column(col.as_ref(), &v, &file, name)?)
                    }
                    "timestamp" => {
                        let ts = first_values(col.as_ref())
                            .ok_or_else(|| LoadError::field(&file, name, "not a numeric column"))?;
                        let t0 = *first_ts.get_or_insert(ts.first().copied().unwrap_or(0.0));
                        let v: Vec<f64> = ts.iter().map(|t| t - t0).collect();
                        Some(float_like(col.as_ref(), &v, &file, name)?)
                    }
                    _ => None,
                };
                let field = Field::new(name, col.data_type().clone(), true);
                cols.push((field, renumbered.unwrap_or_else(|| col.clone())));
            }
            for (f, values) in extra.iter().zip(&e.extra) {
                let part = values.get(done * f.width..(done + n) * f.width).ok_or_else(|| {
                    LoadError::field(&file, &f.name, format!("{} values for {len} rows", values.len()))
                })?;
                let col = write::float_column(part.to_vec(), f.width)
                    .map_err(|m| LoadError::field(&file, &f.name, m))?;
                cols.push((Field::new(&f.name, col.data_type().clone(), true), col));
            }
            let s = schema.get_or_insert_with(|| {
                Arc::new(Schema::new(cols.iter().map(|c| c.0.clone()).collect::<Vec<_>>()))
            });
            let batch =
                RecordBatch::try_new(s.clone(), cols.into_iter().map(|c| c.1).collect()).map_err(|err| {
                    LoadError::file(
                        &file,
                        format!("its columns differ from the first exported episode's: {err}"),
                    )
                })?;
            out_batches.push(batch);
            done += n;
        }
        // Statistics over the kept rows, in LeRobot's format.
        let data = columns::from_batches(&out_batches).map_err(|(f, m)| LoadError::field(&file, f, m))?;
        let mut stats = BTreeMap::new();
        for name in &feature_names {
            if let Some(Column::Numeric { values, width }) = data.get(name) {
                stats.insert(name.clone(), FeatureStats::of_rows(values, *width));
            }
        }
        let loaded_all = LoadedEpisode {
            meta: meta.clone(),
            columns: columns::from_batches(&batches).map_err(|(f, m)| LoadError::field(&file, f, m))?,
            actions: None,
            camera: None,
        };
        for (key, spec) in ds.info.features.iter().filter(|(_, f)| f.is_camera()) {
            let sampled: Vec<Vec<u8>> = sample_indices(len)
                .into_iter()
                .filter_map(|i| frames_reader.frame(source, &loaded_all, key, i).ok())
                .map(|f| f.image.rgb)
                .collect();
            if !sampled.is_empty() {
                stats.insert(key.clone(), FeatureStats::of_frames(sampled.iter().map(Vec::as_slice)));
            } else if spec.dtype == "image" {
                return Err(LoadError::field(&file, key, "no frame could be decoded for the statistics"));
            }
        }
        let fps = ds.fps();
        let mut videos = BTreeMap::new();
        for key in &video_keys {
            let w = meta
                .videos
                .get(key)
                .ok_or_else(|| LoadError::field(&file, key, "the episode has no video window"))?;
            let per_key = copied.entry(key.clone()).or_default();
            let next = per_key.len() as i64;
            let file_index = *per_key.entry(w.path.to_string()).or_insert(next);
            let from = w.from_timestamp_s + rows.start as f64 / fps;
            let to = if rows.end == meta.length && rows.start == 0 {
                w.to_timestamp_s
            } else {
                from + len as f64 / fps
            };
            videos.insert(
                key.clone(),
                VideoRef { chunk_index: 0, file_index, from_timestamp: from, to_timestamp: to },
            );
        }
        entries.push(EpisodeEntry {
            episode_index: k as i64,
            tasks: vec![task],
            length: len as i64,
            data_file: (0, 0),
            dataset_from_index: next_index,
            dataset_to_index: next_index + len as i64,
            videos,
            stats,
        });
        mapping.push(Mapped {
            episode_index: k,
            source_episode_index: meta.episode_index,
            from_frame: rows.start,
            to_frame: rows.end,
        });
        next_index += len as i64;
        groups.push(out_batches);
        progress(k + 1, episodes.len());
    }
    let schema =
        schema.ok_or_else(|| LoadError::file(ds.source().describe(ds.root()), "no episode to export"))?;
    // The bookkeeping features must be declared even when the source left one out.
    for (name, decl) in write::index_features() {
        if BOOKKEEPING.contains(&name.as_str()) && schema.field_with_name(&name).is_ok() {
            features.entry(name).or_insert(decl);
        }
    }
    let totals = InfoTotals {
        fps: ds.fps(),
        robot_type: ds.info.robot_type.clone(),
        total_episodes: entries.len(),
        total_frames: next_index as usize,
        total_tasks: tasks.len(),
        has_video: !video_keys.is_empty(),
    };
    match format {
        Format::V30 => {
            let batches: Vec<RecordBatch> = groups.into_iter().flat_map(|g| concat(&schema, g)).collect();
            files.push((
                "data/chunk-000/file-000.parquet".into(),
                OutFile::Bytes(
                    write::parquet_bytes(&batches, schema.clone()).map_err(|m| LoadError::file("data", m))?,
                ),
            ));
            files.push((
                "meta/episodes/chunk-000/file-000.parquet".into(),
                OutFile::Bytes(
                    write::episodes_parquet(&entries, &feature_names, &video_keys)
                        .map_err(|m| LoadError::file("meta/episodes", m))?,
                ),
            ));
            files.push((
                "meta/tasks.parquet".into(),
                OutFile::Bytes(
                    write::tasks_parquet(&tasks).map_err(|m| LoadError::file("meta/tasks.parquet", m))?,
                ),
            ));
            files.push((
                "meta/info.json".into(),
                OutFile::Bytes(pretty(&write::info_json(&totals, &features))),
            ));
            for (key, per_key) in &copied {
                for (path, index) in per_key {
                    files.push((
                        format!("videos/{key}/chunk-000/file-{index:03}.mp4"),
                        OutFile::Copy(path.clone()),
                    ));
                }
            }
        }
        Format::V21 => {
            for (k, g) in groups.into_iter().enumerate() {
                let batches = concat(&schema, g);
                files.push((
                    format!("data/chunk-000/episode_{k:06}.parquet"),
                    OutFile::Bytes(
                        write::parquet_bytes(&batches, schema.clone())
                            .map_err(|m| LoadError::file("data", m))?,
                    ),
                ));
            }
            // v2.1 keeps one mp4 per episode, starting at the episode's first frame.
            for (k, e) in entries.iter().enumerate() {
                for (key, v) in &e.videos {
                    let path = copied
                        .get(key)
                        .and_then(|m| m.iter().find(|(_, i)| **i == v.file_index))
                        .map(|(p, _)| p.clone());
                    if let Some(path) = path {
                        files.push((
                            format!("videos/chunk-000/{key}/episode_{k:06}.mp4"),
                            OutFile::Copy(path),
                        ));
                    }
                }
            }
            files.extend(v21_meta(&totals, &features, &entries, &tasks));
        }
    }
    files.push((
        "meta/stats.json".into(),
        OutFile::Bytes(pretty(&write::stats_json(&entries, &feature_names))),
    ));
    Ok(Exported { files, mapping })
}

/// An episode's batches as one row group (they share `schema`).
fn concat(schema: &Arc<Schema>, batches: Vec<RecordBatch>) -> Vec<RecordBatch> {
    arrow_select::concat::concat_batches(schema, &batches).map_or(batches, |b| vec![b])
}

fn pretty(v: &Value) -> Vec<u8> {
    serde_json::to_vec_pretty(v).unwrap_or_default()
}

/// The v2.1 metadata files: info.json, episodes.jsonl, tasks.jsonl, episodes_stats.jsonl.
fn v21_meta(
    totals: &InfoTotals,
    features: &serde_json::Map<String, Value>,
    entries: &[EpisodeEntry],
    tasks: &[String],
) -> Vec<(String, OutFile)> {
    let mut info = write::info_json(totals, features);
    info["codebase_version"] = json!("v2.1");
    info["data_path"] = json!("data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet");
    info["video_path"] = if totals.has_video {
        json!("videos/chunk-{episode_chunk:03d}/{video_key}/episode_{episode_index:06d}.mp4")
    } else {
        Value::Null
    };
    info["total_chunks"] = json!(1);
    let lines = |f: &dyn Fn(&EpisodeEntry) -> Value| -> Vec<u8> {
        entries.iter().flat_map(|e| format!("{}\n", f(e)).into_bytes()).collect()
    };
    let episodes =
        lines(&|e| json!({"episode_index": e.episode_index, "tasks": e.tasks, "length": e.length}));
    let stats = lines(&|e| {
        let s: serde_json::Map<String, Value> =
            e.stats.iter().map(|(k, v)| (k.clone(), v.to_json())).collect();
        json!({"episode_index": e.episode_index, "stats": s})
    });
    let task_lines: Vec<u8> = tasks
        .iter()
        .enumerate()
        .flat_map(|(i, t)| format!("{}\n", json!({"task_index": i, "task": t})).into_bytes())
        .collect();
    vec![
        ("meta/info.json".into(), OutFile::Bytes(pretty(&info))),
        ("meta/episodes.jsonl".into(), OutFile::Bytes(episodes)),
        ("meta/episodes_stats.jsonl".into(), OutFile::Bytes(stats)),
        ("meta/tasks.jsonl".into(), OutFile::Bytes(task_lines)),
    ]
}
