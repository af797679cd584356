//! A LeRobot v3.0 writer, used for the demo mixture and the large synthetic benchmark
//! datasets. It writes what the LeRobot library writes and reads (meta/info.json,
//! meta/tasks.parquet, meta/episodes/chunk-000/file-000.parquet with per-episode statistics,
//! meta/stats.json, data/chunk-000/file-NNN.parquet with one row group per episode and
//! 10,000 episodes a file), camera frames as `image` features in the `{bytes, path}` struct
//! layout, or as `video` features whose one mp4 per camera ([`video_file`], written by the
//! caller) holds every episode's frames back to back.

use std::collections::BTreeMap;
use std::sync::Arc;

use arrow_array::builder::{BinaryBuilder, StringBuilder};
use arrow_array::{ArrayRef, Float32Array, Int64Array, RecordBatch, StructArray};
use arrow_schema::{DataType, Field, Fields, Schema};
use serde_json::{Value, json};

use super::stats::FeatureStats;
use super::write::{self, EpisodeEntry, InfoTotals, float_column, float_type};
use acego_core::qc::Narrations;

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
    /// Frames of this (height, width) in the camera's mp4 ([`video_file`]), `codec` as
    /// LeRobot names it (`av1`, `h264`).
    Video { height: usize, width: usize, codec: &'static str },
}

/// Episodes per data file: each is a row group, and Parquet allows 32,767 per file.
const EPISODES_PER_DATA_FILE: usize = 10_000;

/// Where a `video` feature's frames are: one file, every episode in order at the
/// dataset's fps.
pub fn video_file(key: &str) -> String {
    format!("videos/{key}/chunk-000/file-000.mp4")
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
    /// Camera statistics per image feature (of the frames LeRobot samples).
    pub camera_stats: BTreeMap<String, FeatureStats>,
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

impl DatasetSpec {
    fn data_schema(&self) -> Arc<Schema> {
        let mut fields: Vec<Field> = Vec::new();
        for f in &self.features {
            fields.push(match f.kind {
                FeatureKind::Float32(w) => Field::new(&f.name, float_type(w), true),
                FeatureKind::Image { .. } => Field::new(&f.name, DataType::Struct(image_fields()), true),
                FeatureKind::Video { .. } => continue,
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
        // Task strings in first-seen order; their position is the task_index.
        let mut tasks = Narrations::default();
        let schema = self.data_schema();
        let mut batches = Vec::new();
        let mut entries = Vec::new();
        let mut start = 0usize;
        for (ep, e) in self.episodes.iter().enumerate() {
            let mut cols: Vec<ArrayRef> = Vec::new();
            let mut stats = BTreeMap::new();
            let mut videos = BTreeMap::new();
            for f in &self.features {
                // A camera's statistics are the caller's (of the frames LeRobot samples).
                if let (FeatureKind::Image { .. } | FeatureKind::Video { .. }, Some(s)) =
                    (f.kind, e.camera_stats.get(&f.name))
                {
                    stats.insert(f.name.clone(), s.clone());
                }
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
                        let values: Vec<f64> = v.iter().map(|x| f64::from(*x)).collect();
                        stats.insert(f.name.clone(), FeatureStats::of_rows(&values, w));
                        float_column(v.clone(), w)?
                    }
                    FeatureKind::Image { .. } => {
                        let frames = e
                            .images
                            .get(&f.name)
                            .ok_or_else(|| format!("episode {ep}: no frames for `{}`", f.name))?;
                        image_struct(frames, &f.name, ep)?
                    }
                    FeatureKind::Video { .. } => {
                        let at = |frame: usize| frame as f64 / self.fps;
                        let (from_timestamp, to_timestamp) = (at(start), at(start + e.length));
                        let window =
                            write::VideoRef { chunk_index: 0, file_index: 0, from_timestamp, to_timestamp };
                        videos.insert(f.name.clone(), window);
                        continue;
                    }
                });
            }
            let ts: Vec<f32> = e
                .timestamps
                .clone()
                .unwrap_or_else(|| (0..e.length).map(|k| (k as f64 / self.fps) as f32).collect());
            let fi: Vec<i64> = e.frame_indices.clone().unwrap_or_else(|| (0..e.length as i64).collect());
            let task_index = i64::from(tasks.id(&e.task));
            let index: Vec<i64> = (start as i64..(start + e.length) as i64).collect();
            let as_f64 = |v: &[i64]| v.iter().map(|x| *x as f64).collect::<Vec<_>>();
            stats.insert(
                "timestamp".into(),
                FeatureStats::of_rows(&ts.iter().map(|x| f64::from(*x)).collect::<Vec<_>>(), 1),
            );
            stats.insert("frame_index".into(), FeatureStats::of_rows(&as_f64(&fi), 1));
            stats.insert("episode_index".into(), FeatureStats::of_rows(&vec![ep as f64; e.length], 1));
            stats.insert("index".into(), FeatureStats::of_rows(&as_f64(&index), 1));
            stats.insert("task_index".into(), FeatureStats::of_rows(&vec![task_index as f64; e.length], 1));
            cols.push(Arc::new(Float32Array::from(ts)));
            cols.push(Arc::new(Int64Array::from(fi)));
            cols.push(Arc::new(Int64Array::from(vec![ep as i64; e.length])));
            cols.push(Arc::new(Int64Array::from(index)));
            cols.push(Arc::new(Int64Array::from(vec![task_index; e.length])));
            batches.push(RecordBatch::try_new(schema.clone(), cols).map_err(|e| e.to_string())?);
            entries.push(EpisodeEntry {
                episode_index: ep as i64,
                tasks: vec![e.task.clone()],
                length: e.length as i64,
                data_file: (0, (ep / EPISODES_PER_DATA_FILE) as i64),
                dataset_from_index: start as i64,
                dataset_to_index: (start + e.length) as i64,
                videos,
                stats,
            });
            start += e.length;
        }
        let feature_names: Vec<String> = self
            .features
            .iter()
            .map(|f| f.name.clone())
            .chain(write::index_features().into_iter().map(|(n, _)| n))
            .collect();
        let mut files = Vec::new();
        for (k, part) in batches.chunks(EPISODES_PER_DATA_FILE).enumerate() {
            files.push((
                format!("data/chunk-000/file-{k:03}.parquet"),
                write::parquet_bytes(part, schema.clone())?,
            ));
        }
        files.extend([
            (
                "meta/episodes/chunk-000/file-000.parquet".to_owned(),
                write::episodes_parquet(&entries, &feature_names, &self.video_keys())?,
            ),
            ("meta/tasks.parquet".to_owned(), write::tasks_parquet(&tasks)?),
            (
                "meta/info.json".to_owned(),
                serde_json::to_vec_pretty(&self.info_json(tasks.len(), start)).map_err(|e| e.to_string())?,
            ),
            (
                "meta/stats.json".to_owned(),
                serde_json::to_vec_pretty(&write::stats_json(&entries, &feature_names))
                    .map_err(|e| e.to_string())?,
            ),
        ]);
        Ok(files)
    }

    fn video_keys(&self) -> Vec<String> {
        let videos = self.features.iter().filter(|f| matches!(f.kind, FeatureKind::Video { .. }));
        videos.map(|f| f.name.clone()).collect()
    }

    fn info_json(&self, total_tasks: usize, total_frames: usize) -> Value {
        let mut features = serde_json::Map::new();
        for f in &self.features {
            let v = match f.kind {
                FeatureKind::Float32(w) => json!({"dtype": "float32", "shape": [w], "names": f.names}),
                FeatureKind::Image { height, width } => {
                    json!({"dtype": "image", "shape": [height, width, 3], "names": ["height", "width", "channels"]})
                }
                FeatureKind::Video { height, width, codec } => json!({
                    "dtype": "video",
                    "shape": [height, width, 3],
                    "names": ["height", "width", "channels"],
                    "info": {
                        "video.height": height,
                        "video.width": width,
                        "video.codec": codec,
                        "video.pix_fmt": "yuv420p",
                        "video.is_depth_map": false,
                        "video.fps": self.fps,
                        "video.channels": 3,
                        "has_audio": false,
                    },
                }),
            };
            features.insert(f.name.clone(), v);
        }
        features.extend(write::index_features());
        let totals = InfoTotals {
            fps: self.fps,
            robot_type: Some(self.robot_type.clone()),
            total_episodes: self.episodes.len(),
            total_frames,
            total_tasks,
            has_video: !self.video_keys().is_empty(),
        };
        write::info_json(&totals, &features)
    }
}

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
