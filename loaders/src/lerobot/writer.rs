//! A LeRobot v3.0 writer, used for the demo mixture and the large synthetic benchmark
//! datasets. It writes what the LeRobot library writes (meta/info.json, meta/tasks.parquet,
//! meta/episodes/chunk-000/file-000.parquet, meta/stats.json, data/chunk-000/file-000.parquet
//! with one row group per episode), camera frames as `image` features in the
//! `{bytes, path}` struct layout.

use std::collections::BTreeMap;
use std::sync::Arc;

use arrow_array::builder::{BinaryBuilder, Int64Builder, ListBuilder, StringBuilder};
use arrow_array::{ArrayRef, FixedSizeListArray, Float32Array, Int64Array, RecordBatch, StructArray};
use arrow_schema::{DataType, Field, Fields, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use serde_json::{Value, json};

/// A feature of the dataset besides the five bookkeeping columns the writer adds.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureDef {
    pub name: String,
    pub kind: FeatureKind,
    /// Per-dimension names (numeric features).
    pub names: Option<Vec<String>>,
}

impl FeatureDef {
    /// A float32 feature of `width` values per row, without per-dimension names.
    pub fn float(name: impl Into<String>, width: usize) -> Self {
        Self { name: name.into(), kind: FeatureKind::Float32(width), names: None }
    }
}

/// The `hand_pose` layout's preset columns for both hands (joints, presence, visible).
pub fn hand_pose_features() -> Vec<FeatureDef> {
    ["left", "right"]
        .iter()
        .flat_map(|h| {
            [
                FeatureDef::float(format!("action.hand_pose.{h}.joints_cam"), 63),
                FeatureDef::float(format!("action.hand_pose.{h}.presence"), 1),
                FeatureDef::float(format!("action.hand_pose.{h}.visible"), 1),
            ]
        })
        .collect()
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FeatureKind {
    /// float32 with this many values per row.
    Float32(usize),
    /// PNG/JPEG frames of this (height, width).
    Image { height: usize, width: usize },
}

/// One episode's rows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EpisodeRows {
    pub task: String,
    pub length: usize,
    /// float32 features, row-major.
    pub floats: BTreeMap<String, Vec<f32>>,
    /// Encoded frames per image feature.
    pub images: BTreeMap<String, Vec<Vec<u8>>>,
    /// Overrides of the default `timestamp` (k / fps) and `frame_index` (k), for datasets
    /// that must carry timing defects.
    pub timestamps: Option<Vec<f32>>,
    pub frame_indices: Option<Vec<i64>>,
}

/// A whole dataset to write.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetSpec {
    pub fps: f64,
    pub robot_type: String,
    pub features: Vec<FeatureDef>,
    pub episodes: Vec<EpisodeRows>,
}

fn parquet_bytes(batches: &[RecordBatch], schema: Arc<Schema>) -> Result<Vec<u8>, String> {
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

fn fixed_list(values: &[f32], width: usize) -> Result<ArrayRef, String> {
    let item = Arc::new(Field::new("item", DataType::Float32, true));
    let arr =
        FixedSizeListArray::try_new(item, width as i32, Arc::new(Float32Array::from(values.to_vec())), None)
            .map_err(|e| e.to_string())?;
    Ok(Arc::new(arr))
}

impl DatasetSpec {
    /// Task strings in first-seen order; their position is the task_index.
    fn tasks(&self) -> Vec<&str> {
        let mut tasks: Vec<&str> = Vec::new();
        for e in &self.episodes {
            if !tasks.contains(&e.task.as_str()) {
                tasks.push(&e.task);
            }
        }
        tasks
    }

    fn data_schema(&self) -> Arc<Schema> {
        let mut fields: Vec<Field> = Vec::new();
        for f in &self.features {
            fields.push(match f.kind {
                FeatureKind::Float32(w) => Field::new(
                    &f.name,
                    DataType::FixedSizeList(Arc::new(Field::new("item", DataType::Float32, true)), w as i32),
                    true,
                ),
                FeatureKind::Image { .. } => Field::new(&f.name, DataType::Struct(image_fields()), true),
            });
        }
        fields.push(Field::new("timestamp", DataType::Float32, true));
        for name in ["frame_index", "episode_index", "index", "task_index"] {
            fields.push(Field::new(name, DataType::Int64, true));
        }
        Arc::new(Schema::new(fields))
    }

    /// Every file of the dataset as `(relative path, bytes)`.
    pub fn write(&self) -> Result<Vec<(String, Vec<u8>)>, String> {
        let tasks = self.tasks();
        let schema = self.data_schema();
        let mut batches = Vec::new();
        let mut start = 0usize;
        for (ep, e) in self.episodes.iter().enumerate() {
            let mut cols: Vec<ArrayRef> = Vec::new();
            for f in &self.features {
                cols.push(match f.kind {
                    FeatureKind::Float32(w) => {
                        let v = e
                            .floats
                            .get(&f.name)
                            .ok_or_else(|| format!("episode {ep}: no values for `{}`", f.name))?;
                        if v.len() != e.length * w {
                            return Err(format!(
                                "episode {ep}: `{}` has {} values, expected {}",
                                f.name,
                                v.len(),
                                e.length * w
                            ));
                        }
                        fixed_list(v, w)?
                    }
                    FeatureKind::Image { .. } => {
                        let frames = e
                            .images
                            .get(&f.name)
                            .ok_or_else(|| format!("episode {ep}: no frames for `{}`", f.name))?;
                        image_struct(frames, &f.name, ep)?
                    }
                });
            }
            let ts: Vec<f32> = e
                .timestamps
                .clone()
                .unwrap_or_else(|| (0..e.length).map(|k| (k as f64 / self.fps) as f32).collect());
            let fi: Vec<i64> = e.frame_indices.clone().unwrap_or_else(|| (0..e.length as i64).collect());
            let task_index = tasks.iter().position(|t| *t == e.task).unwrap_or(0) as i64;
            cols.push(Arc::new(Float32Array::from(ts)));
            cols.push(Arc::new(Int64Array::from(fi)));
            cols.push(Arc::new(Int64Array::from(vec![ep as i64; e.length])));
            cols.push(Arc::new(Int64Array::from(
                (start as i64..(start + e.length) as i64).collect::<Vec<_>>(),
            )));
            cols.push(Arc::new(Int64Array::from(vec![task_index; e.length])));
            batches.push(RecordBatch::try_new(schema.clone(), cols).map_err(|e| e.to_string())?);
            start += e.length;
        }
        let mut files =
            vec![("data/chunk-000/file-000.parquet".to_owned(), parquet_bytes(&batches, schema)?)];
        files.push(("meta/episodes/chunk-000/file-000.parquet".to_owned(), self.episodes_parquet(&tasks)?));
        files.push(("meta/tasks.parquet".to_owned(), tasks_parquet(&tasks)?));
        files.push((
            "meta/info.json".to_owned(),
            serde_json::to_vec_pretty(&self.info_json(tasks.len())).unwrap_or_default(),
        ));
        files.push((
            "meta/stats.json".to_owned(),
            serde_json::to_vec_pretty(&self.stats_json()).unwrap_or_default(),
        ));
        Ok(files)
    }

    fn episodes_parquet(&self, tasks: &[&str]) -> Result<Vec<u8>, String> {
        let n = self.episodes.len();
        let mut task_lists = ListBuilder::new(StringBuilder::new());
        for e in &self.episodes {
            task_lists.values().append_value(tasks.iter().find(|t| **t == e.task).copied().unwrap_or(""));
            task_lists.append(true);
        }
        let mut from = Vec::with_capacity(n);
        let mut s = 0i64;
        for e in &self.episodes {
            from.push(s);
            s += e.length as i64;
        }
        let to: Vec<i64> = from.iter().zip(&self.episodes).map(|(f, e)| f + e.length as i64).collect();
        let zeros = || Arc::new(Int64Array::from(vec![0i64; n])) as ArrayRef;
        let columns: Vec<(&str, ArrayRef)> = vec![
            ("episode_index", Arc::new(Int64Array::from((0..n as i64).collect::<Vec<_>>()))),
            ("tasks", Arc::new(task_lists.finish())),
            (
                "length",
                Arc::new(Int64Array::from(self.episodes.iter().map(|e| e.length as i64).collect::<Vec<_>>())),
            ),
            ("data/chunk_index", zeros()),
            ("data/file_index", zeros()),
            ("dataset_from_index", Arc::new(Int64Array::from(from))),
            ("dataset_to_index", Arc::new(Int64Array::from(to))),
            ("meta/episodes/chunk_index", zeros()),
            ("meta/episodes/file_index", zeros()),
        ];
        let fields: Vec<Field> =
            columns.iter().map(|(n, a)| Field::new(*n, a.data_type().clone(), true)).collect();
        let schema = Arc::new(Schema::new(fields));
        let batch = RecordBatch::try_new(schema.clone(), columns.into_iter().map(|c| c.1).collect())
            .map_err(|e| e.to_string())?;
        parquet_bytes(&[batch], schema)
    }

    fn info_json(&self, total_tasks: usize) -> Value {
        let mut features = serde_json::Map::new();
        for f in &self.features {
            let v = match f.kind {
                FeatureKind::Float32(w) => json!({"dtype": "float32", "shape": [w], "names": f.names}),
                FeatureKind::Image { height, width } => {
                    json!({"dtype": "image", "shape": [height, width, 3], "names": ["height", "width", "channels"]})
                }
            };
            features.insert(f.name.clone(), v);
        }
        features.insert("timestamp".into(), json!({"dtype": "float32", "shape": [1], "names": null}));
        for name in ["frame_index", "episode_index", "index", "task_index"] {
            features.insert(name.into(), json!({"dtype": "int64", "shape": [1], "names": null}));
        }
        let frames: usize = self.episodes.iter().map(|e| e.length).sum();
        json!({
            "codebase_version": "v3.0",
            "robot_type": self.robot_type,
            "total_episodes": self.episodes.len(),
            "total_frames": frames,
            "total_tasks": total_tasks,
            "chunks_size": 1000,
            "data_files_size_in_mb": 100,
            "video_files_size_in_mb": 200,
            "fps": self.fps,
            "splits": {"train": format!("0:{}", self.episodes.len())},
            "data_path": "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
            "video_path": null,
            "features": features,
        })
    }

    /// min / max / mean / std / count per dimension of every float feature.
    fn stats_json(&self) -> Value {
        let mut out = serde_json::Map::new();
        for f in &self.features {
            let FeatureKind::Float32(w) = f.kind else { continue };
            let mut acc: Vec<Moments> = vec![(f64::INFINITY, f64::NEG_INFINITY, 0.0, 0.0, 0); w];
            for e in &self.episodes {
                for row in e.floats.get(&f.name).map(|v| v.chunks_exact(w)).into_iter().flatten() {
                    for (a, v) in acc.iter_mut().zip(row) {
                        let v = f64::from(*v);
                        if v.is_finite() {
                            *a = (a.0.min(v), a.1.max(v), a.2 + v, a.3 + v * v, a.4 + 1);
                        }
                    }
                }
            }
            let col = |g: &dyn Fn(&Moments) -> f64| acc.iter().map(g).collect::<Vec<_>>();
            let mean = |a: &Moments| if a.4 == 0 { 0.0 } else { a.2 / a.4 as f64 };
            out.insert(
                f.name.clone(),
                json!({
                    "min": col(&|a| if a.4 == 0 { 0.0 } else { a.0 }),
                    "max": col(&|a| if a.4 == 0 { 0.0 } else { a.1 }),
                    "mean": col(&mean),
                    "std": col(&|a| if a.4 == 0 { 0.0 } else { (a.3 / a.4 as f64 - mean(a).powi(2)).max(0.0).sqrt() }),
                    "count": [acc.first().map_or(0, |a| a.4)],
                }),
            );
        }
        Value::Object(out)
    }
}

/// Running (min, max, sum, sum of squares, count) of one dimension.
type Moments = (f64, f64, f64, f64, usize);

fn image_fields() -> Fields {
    Fields::from(vec![Field::new("bytes", DataType::Binary, true), Field::new("path", DataType::Utf8, true)])
}

fn image_struct(frames: &[Vec<u8>], key: &str, episode: usize) -> Result<ArrayRef, String> {
    let mut bytes = BinaryBuilder::new();
    let mut paths = StringBuilder::new();
    for (k, f) in frames.iter().enumerate() {
        bytes.append_value(f);
        paths.append_value(format!("{key}/episode_{episode:06}/frame_{k:06}.png"));
    }
    let arr =
        StructArray::try_new(image_fields(), vec![Arc::new(bytes.finish()), Arc::new(paths.finish())], None)
            .map_err(|e| e.to_string())?;
    Ok(Arc::new(arr))
}

/// `tasks.parquet` as pandas writes it from LeRobot: rows sorted by task text, so not by
/// `task_index` (a trap readers must handle).
fn tasks_parquet(tasks: &[&str]) -> Result<Vec<u8>, String> {
    let mut order: Vec<usize> = (0..tasks.len()).collect();
    order.sort_by_key(|&i| tasks[i]);
    let mut idx = Int64Builder::new();
    let mut text = StringBuilder::new();
    for i in order {
        idx.append_value(i as i64);
        text.append_value(tasks[i]);
    }
    let schema = Arc::new(Schema::new(vec![
        Field::new("task_index", DataType::Int64, true),
        Field::new("task", DataType::Utf8, true),
    ]));
    let batch = RecordBatch::try_new(schema.clone(), vec![Arc::new(idx.finish()), Arc::new(text.finish())])
        .map_err(|e| e.to_string())?;
    parquet_bytes(&[batch], schema)
}
