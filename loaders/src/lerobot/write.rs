//! The LeRobot v3.0 metadata files as the LeRobot library (0.6.1) writes and reads them:
//! `meta/info.json`, `meta/tasks.parquet` (rows in `task_index` order, with the pandas
//! metadata that makes the task text the index), `meta/episodes/chunk-000/file-000.parquet`
//! (rows in `episode_index` order, with the per-episode statistics) and `meta/stats.json`.
//! Lists name their item `element`, as pyarrow does; shape-[1] features are scalar columns.

use std::collections::BTreeMap;
use std::sync::Arc;

use arrow_array::builder::{Float64Builder, Int64Builder, ListBuilder, StringBuilder};
use arrow_array::{ArrayRef, FixedSizeListArray, Float32Array, Float64Array, Int64Array, RecordBatch};
use arrow_schema::{DataType, Field, FieldRef, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use serde_json::{Value, json};

use super::stats::{FeatureStats, STAT_KEYS};

/// The item field of list columns (pyarrow's name).
pub fn item_field(dt: DataType) -> FieldRef {
    Arc::new(Field::new("element", dt, true))
}

/// `width` float32 values per row as a fixed-size list, or a scalar column when `width` is 1
/// (what LeRobot expects of a shape-[1] feature).
pub fn float_column(values: Vec<f32>, width: usize) -> Result<ArrayRef, String> {
    if width == 1 {
        return Ok(Arc::new(Float32Array::from(values)));
    }
    let arr = FixedSizeListArray::try_new(
        item_field(DataType::Float32),
        width as i32,
        Arc::new(Float32Array::from(values)),
        None,
    )
    .map_err(|e| e.to_string())?;
    Ok(Arc::new(arr))
}

/// The arrow type of [`float_column`].
pub fn float_type(width: usize) -> DataType {
    if width == 1 {
        DataType::Float32
    } else {
        DataType::FixedSizeList(item_field(DataType::Float32), width as i32)
    }
}

/// Parquet bytes of `batches` (snappy; one row group per batch, as LeRobot writes one per
/// episode).
pub fn parquet_bytes(batches: &[RecordBatch], schema: Arc<Schema>) -> Result<Vec<u8>, String> {
    let props = WriterProperties::builder().set_compression(Compression::SNAPPY).build();
    let mut buf = Vec::new();
    let mut w = ArrowWriter::try_new(&mut buf, schema, Some(props)).map_err(|e| e.to_string())?;
    for b in batches {
        w.write(b).map_err(|e| e.to_string())?;
        w.flush().map_err(|e| e.to_string())?;
    }
    w.close().map_err(|e| e.to_string())?;
    Ok(buf)
}

/// `meta/tasks.parquet`: rows in `task_index` order (LeRobot looks tasks up by position) and
/// pandas metadata naming `task` the index (else LeRobot reads the row number as the task).
pub fn tasks_parquet(tasks: &[String]) -> Result<Vec<u8>, String> {
    let mut idx = Int64Builder::new();
    let mut text = StringBuilder::new();
    for (i, t) in tasks.iter().enumerate() {
        idx.append_value(i as i64);
        text.append_value(t);
    }
    let pandas = json!({
        "index_columns": ["task"],
        "column_indexes": [],
        "columns": [
            {"name": "task_index", "field_name": "task_index", "pandas_type": "int64", "numpy_type": "int64", "metadata": null},
            {"name": "task", "field_name": "task", "pandas_type": "unicode", "numpy_type": "object", "metadata": null},
        ],
        "creator": {"library": "acego-view", "version": env!("CARGO_PKG_VERSION")},
    });
    let schema = Arc::new(
        Schema::new(vec![
            Field::new("task_index", DataType::Int64, true),
            Field::new("task", DataType::Utf8, true),
        ])
        .with_metadata([("pandas".to_owned(), pandas.to_string())].into()),
    );
    let batch = RecordBatch::try_new(schema.clone(), vec![Arc::new(idx.finish()), Arc::new(text.finish())])
        .map_err(|e| e.to_string())?;
    parquet_bytes(&[batch], schema)
}

/// Where one camera's frames of an episode are in a shared mp4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VideoRef {
    pub chunk_index: i64,
    pub file_index: i64,
    pub from_timestamp: f64,
    pub to_timestamp: f64,
}

/// One row of `meta/episodes`.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeEntry {
    pub episode_index: i64,
    pub tasks: Vec<String>,
    pub length: i64,
    /// (chunk, file) of the data parquet.
    pub data_file: (i64, i64),
    pub dataset_from_index: i64,
    pub dataset_to_index: i64,
    pub videos: BTreeMap<String, VideoRef>,
    /// Per feature, in `features` order.
    pub stats: BTreeMap<String, FeatureStats>,
}

fn list_f64(rows: impl Iterator<Item = Vec<f64>>) -> ArrayRef {
    let mut b = ListBuilder::new(Float64Builder::new()).with_field(item_field(DataType::Float64));
    for r in rows {
        b.values().append_slice(&r);
        b.append(true);
    }
    Arc::new(b.finish())
}

/// Camera statistics as (3, 1, 1) nested lists per row.
fn list3_f64(rows: impl Iterator<Item = Vec<f64>>) -> ArrayRef {
    let inner = || ListBuilder::new(Float64Builder::new()).with_field(item_field(DataType::Float64));
    let mid =
        || ListBuilder::new(inner()).with_field(item_field(DataType::List(item_field(DataType::Float64))));
    let mut b = ListBuilder::new(mid())
        .with_field(item_field(DataType::List(item_field(DataType::List(item_field(DataType::Float64))))));
    for r in rows {
        for v in r {
            let m = b.values();
            m.values().values().append_value(v);
            m.values().append(true);
            m.append(true);
        }
        b.append(true);
    }
    Arc::new(b.finish())
}

fn list_i64(rows: impl Iterator<Item = i64>) -> ArrayRef {
    let mut b = ListBuilder::new(Int64Builder::new()).with_field(item_field(DataType::Int64));
    for r in rows {
        b.values().append_value(r);
        b.append(true);
    }
    Arc::new(b.finish())
}

/// `meta/episodes/chunk-000/file-000.parquet`; `features` gives the order of the statistics
/// columns and `video_keys` the cameras stored as video.
pub fn episodes_parquet(
    entries: &[EpisodeEntry],
    features: &[String],
    video_keys: &[String],
) -> Result<Vec<u8>, String> {
    let ints = |f: &dyn Fn(&EpisodeEntry) -> i64| -> ArrayRef {
        Arc::new(Int64Array::from(entries.iter().map(f).collect::<Vec<_>>()))
    };
    let floats = |f: &dyn Fn(&EpisodeEntry) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from(entries.iter().map(f).collect::<Vec<_>>()))
    };
    let mut tasks = ListBuilder::new(StringBuilder::new()).with_field(item_field(DataType::Utf8));
    for e in entries {
        for t in &e.tasks {
            tasks.values().append_value(t);
        }
        tasks.append(true);
    }
    let mut columns: Vec<(String, ArrayRef)> = vec![
        ("episode_index".into(), ints(&|e| e.episode_index)),
        ("tasks".into(), Arc::new(tasks.finish())),
        ("length".into(), ints(&|e| e.length)),
        ("data/chunk_index".into(), ints(&|e| e.data_file.0)),
        ("data/file_index".into(), ints(&|e| e.data_file.1)),
        ("dataset_from_index".into(), ints(&|e| e.dataset_from_index)),
        ("dataset_to_index".into(), ints(&|e| e.dataset_to_index)),
    ];
    for key in video_keys {
        let v = |e: &EpisodeEntry| e.videos.get(key).copied();
        let missing = || format!("an episode has no video reference for `{key}`");
        if entries.iter().any(|e| v(e).is_none()) {
            return Err(missing());
        }
        let get = |e: &EpisodeEntry| {
            v(e).unwrap_or(VideoRef { chunk_index: 0, file_index: 0, from_timestamp: 0.0, to_timestamp: 0.0 })
        };
        columns.push((format!("videos/{key}/chunk_index"), ints(&|e| get(e).chunk_index)));
        columns.push((format!("videos/{key}/file_index"), ints(&|e| get(e).file_index)));
        columns.push((format!("videos/{key}/from_timestamp"), floats(&|e| get(e).from_timestamp)));
        columns.push((format!("videos/{key}/to_timestamp"), floats(&|e| get(e).to_timestamp)));
    }
    for f in features {
        let Some(first) = entries.iter().find_map(|e| e.stats.get(f)) else { continue };
        if entries.iter().any(|e| !e.stats.contains_key(f)) {
            continue;
        }
        let camera = first.camera;
        for stat in STAT_KEYS {
            let name = format!("stats/{f}/{stat}");
            if stat == "count" {
                columns.push((name, list_i64(entries.iter().map(|e| e.stats[f].count as i64))));
                continue;
            }
            let rows = entries.iter().map(|e| e.stats[f].get(stat).map(<[f64]>::to_vec).unwrap_or_default());
            columns.push((name, if camera { list3_f64(rows) } else { list_f64(rows) }));
        }
    }
    columns.push(("meta/episodes/chunk_index".into(), ints(&|_| 0)));
    columns.push(("meta/episodes/file_index".into(), ints(&|_| 0)));
    let fields: Vec<Field> =
        columns.iter().map(|(n, a)| Field::new(n, a.data_type().clone(), true)).collect();
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), columns.into_iter().map(|c| c.1).collect())
        .map_err(|e| e.to_string())?;
    parquet_bytes(&[batch], schema)
}

/// Dataset-level statistics from the episodes', as `meta/stats.json`.
pub fn stats_json(entries: &[EpisodeEntry], features: &[String]) -> Value {
    let mut out = serde_json::Map::new();
    for f in features {
        let parts: Vec<FeatureStats> = entries.iter().filter_map(|e| e.stats.get(f).cloned()).collect();
        if let Some(s) = FeatureStats::aggregate(&parts) {
            out.insert(f.clone(), s.to_json());
        }
    }
    Value::Object(out)
}

/// The dataset-wide keys of `meta/info.json` around a features map.
#[derive(Debug, Clone, PartialEq)]
pub struct InfoTotals {
    pub fps: f64,
    pub robot_type: Option<String>,
    pub total_episodes: usize,
    pub total_frames: usize,
    pub total_tasks: usize,
    pub has_video: bool,
}

/// `meta/info.json` of a v3.0 dataset.
pub fn info_json(totals: &InfoTotals, features: &serde_json::Map<String, Value>) -> Value {
    json!({
        "codebase_version": "v3.0",
        "robot_type": totals.robot_type,
        "total_episodes": totals.total_episodes,
        "total_frames": totals.total_frames,
        "total_tasks": totals.total_tasks,
        "chunks_size": 1000,
        "data_files_size_in_mb": 100,
        "video_files_size_in_mb": 200,
        "fps": totals.fps,
        "splits": {"train": format!("0:{}", totals.total_episodes)},
        "data_path": "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
        "video_path": if totals.has_video {
            json!("videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4")
        } else {
            Value::Null
        },
        "features": features,
    })
}

/// The five bookkeeping features every LeRobot dataset declares.
pub fn index_features() -> Vec<(String, Value)> {
    let mut out = vec![("timestamp".to_owned(), json!({"dtype": "float32", "shape": [1], "names": null}))];
    for name in ["frame_index", "episode_index", "index", "task_index"] {
        out.push((name.to_owned(), json!({"dtype": "int64", "shape": [1], "names": null})));
    }
    out
}
