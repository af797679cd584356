//! LeRobot datasets, v2.0/v2.1 (one parquet and one mp4 per episode) and v3.0 (consolidated
//! files shared by many episodes). Opening reads metadata only and yields the episode index;
//! an episode's rows are read on demand (SPEC §3.1).

#[cfg(feature = "native")]
pub mod export;
mod info;
pub mod recorded;
pub mod stats;
pub mod write;
pub mod writer;

use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::Arc;

pub use info::{BOOKKEEPING, CodebaseVersion, DatasetInfo, FeatureSpec, TemplateValue, expand_template};
use serde_json::Value;

use crate::bytes_source::{ByteSource, join};
use crate::columns::{self, Column, EpisodeColumns};
use crate::error::LoadError;
use crate::parquet_io;

/// Where one camera stream of an episode lives.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoWindow {
    /// Path of the mp4 inside the byte source (shared by the episodes of a file).
    pub path: Arc<str>,
    /// Start of the episode in that file (v3.0 files hold many episodes; 0 in v2.x).
    pub from_timestamp_s: f64,
    pub to_timestamp_s: f64,
}

/// One entry of the episode index.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeMeta {
    pub episode_index: usize,
    pub length: usize,
    pub tasks: Vec<String>,
    /// Index of the first task in the dataset's task table (the batch key's c_task).
    pub task_index: Option<usize>,
    /// Parquet file holding the rows, inside the byte source (shared by its episodes).
    pub data_path: Arc<str>,
    /// Rows of that file that belong to the episode.
    pub file_rows: Range<usize>,
    /// Global `index` range (`dataset_from_index..dataset_to_index`).
    pub dataset_rows: Range<usize>,
    /// `video` features by key.
    pub videos: Cameras,
}

/// An episode's video windows by camera key, sorted by key: a vector, since an episode has a
/// few cameras and a dataset millions of episodes (a map's smallest node was ~0.7 KB).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Cameras(Vec<(Arc<str>, VideoWindow)>);

impl Cameras {
    pub fn get(&self, key: &str) -> Option<&VideoWindow> {
        self.0.binary_search_by(|(k, _)| (**k).cmp(key)).ok().map(|i| &self.0[i].1)
    }

    pub fn keys(&self) -> impl Iterator<Item = &str> {
        self.0.iter().map(|(k, _)| &**k)
    }

    pub fn values(&self) -> impl Iterator<Item = &VideoWindow> {
        self.0.iter().map(|(_, w)| w)
    }

    pub fn iter(&self) -> impl Iterator<Item = (&str, &VideoWindow)> {
        self.into_iter()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }
}

/// Later windows of a key replace earlier ones, as in a map.
impl FromIterator<(Arc<str>, VideoWindow)> for Cameras {
    fn from_iter<I: IntoIterator<Item = (Arc<str>, VideoWindow)>>(windows: I) -> Self {
        let mut all: Vec<_> = windows.into_iter().collect();
        all.reverse();
        all.sort_by(|a, b| a.0.cmp(&b.0)); // stable: the last of a key comes first
        all.dedup_by(|later, first| later.0 == first.0);
        all.shrink_to_fit();
        Self(all)
    }
}

impl<'a> IntoIterator for &'a Cameras {
    type Item = (&'a str, &'a VideoWindow);
    type IntoIter = std::iter::Map<
        std::slice::Iter<'a, (Arc<str>, VideoWindow)>,
        fn(&'a (Arc<str>, VideoWindow)) -> (&'a str, &'a VideoWindow),
    >;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter().map(|(k, w)| (&**k, w))
    }
}

impl std::ops::Index<&str> for Cameras {
    type Output = VideoWindow;
    fn index(&self, key: &str) -> &VideoWindow {
        self.get(key).unwrap_or_else(|| panic!("no camera `{key}`"))
    }
}

/// One shared copy of each path (or camera key) of an episode index.
#[derive(Debug, Default)]
struct Interned(std::collections::HashSet<Arc<str>>);

impl Interned {
    fn get(&mut self, text: &str) -> Arc<str> {
        if let Some(kept) = self.0.get(text) {
            return Arc::clone(kept);
        }
        let kept: Arc<str> = text.into();
        self.0.insert(Arc::clone(&kept));
        kept
    }
}

/// An opened dataset: metadata and the episode index, rows read lazily.
#[derive(Debug, Clone)]
pub struct Dataset {
    source: Arc<dyn ByteSource>,
    root: String,
    pub info: DatasetInfo,
    pub episodes: Vec<EpisodeMeta>,
    /// `(task_index, task)` sorted by index.
    pub tasks: Vec<(usize, String)>,
    /// Inconsistencies that do not stop the dataset from opening (e.g. `total_frames`
    /// disagreeing with the episode lengths), each naming the file and field.
    pub problems: Vec<LoadError>,
    /// The data files' footers, parsed once (see [`parquet_io::FooterCache`]).
    footers: parquet_io::FooterCache,
}

impl Dataset {
    /// Open the dataset whose root folder is `root` inside `source` ("" for the source root).
    pub fn open(source: Arc<dyn ByteSource>, root: &str) -> Result<Self, LoadError> {
        let path = |rel: &str| join(root, rel);
        let info_path = path("meta/info.json")?;
        let info_file = source.describe(&info_path);
        let info = DatasetInfo::parse(&info_file, &source.read_all(&info_path)?)?;
        let tasks = match info.codebase_version {
            CodebaseVersion::V3_0 => read_tasks_parquet(&source, &path("meta/tasks.parquet")?),
            _ => read_tasks_jsonl(source.as_ref(), &path("meta/tasks.jsonl")?),
        };
        // Read even when the tasks failed, so a remote source asks for both files at once.
        let episodes = match info.codebase_version {
            CodebaseVersion::V3_0 => read_episodes_v3(&source, root, &info),
            _ => read_episodes_v2(source.as_ref(), root, &info),
        };
        let (tasks, mut episodes) = (tasks?, episodes?);
        episodes.sort_by_key(|e| e.episode_index);
        let index_file = match info.codebase_version {
            CodebaseVersion::V3_0 => source.describe(&path("meta/episodes")?),
            _ => source.describe(&path("meta/episodes.jsonl")?),
        };
        if episodes.is_empty() && info.total_episodes > 0 {
            let message =
                format!("lists no episode, but info.json declares total_episodes = {}", info.total_episodes);
            return Err(LoadError::file(index_file, message));
        }
        if let Some(w) = episodes.windows(2).find(|w| w[0].episode_index == w[1].episode_index) {
            let message = format!("episode {} is listed twice", w[0].episode_index);
            return Err(LoadError::field(index_file, "episode_index", message));
        }
        for e in &mut episodes {
            e.task_index = e.tasks.first().and_then(|t| tasks.iter().find(|(_, s)| s == t)).map(|(i, _)| *i);
        }
        let mut problems = Vec::new();
        let frames = episodes.iter().fold(0usize, |n, e| n.saturating_add(e.length));
        if frames != info.total_frames {
            problems.push(LoadError::field(
                &info_file,
                "total_frames",
                format!("says {} but the episode lengths add up to {frames}", info.total_frames),
            ));
        }
        if episodes.len() != info.total_episodes {
            problems.push(LoadError::field(
                &info_file,
                "total_episodes",
                format!("says {} but the episode index lists {}", info.total_episodes, episodes.len()),
            ));
        }
        Ok(Self {
            source,
            root: root.to_owned(),
            info,
            episodes,
            tasks,
            problems,
            footers: Default::default(),
        })
    }

    pub fn source(&self) -> &Arc<dyn ByteSource> {
        &self.source
    }

    pub fn root(&self) -> &str {
        &self.root
    }

    pub fn fps(&self) -> f64 {
        self.info.fps
    }

    /// Position in [`Self::episodes`] of an `episode_index`.
    pub fn position(&self, episode_index: usize) -> Option<usize> {
        self.episodes.binary_search_by_key(&episode_index, |e| e.episode_index).ok()
    }

    /// The episode's rows as stored (every column, its own arrow types), for writers that
    /// must keep the columns intact.
    pub fn read_episode_batches(&self, position: usize) -> Result<Vec<arrow_array::RecordBatch>, LoadError> {
        let ep = self.episodes.get(position).ok_or_else(|| {
            LoadError::file(self.source.describe(&self.root), format!("no episode at position {position}"))
        })?;
        let rows = match self.info.codebase_version {
            CodebaseVersion::V3_0 => Some(ep.file_rows.clone()),
            _ => None,
        };
        parquet_io::read_rows(&self.footers, &self.source, &ep.data_path, None, rows)
    }

    /// Read the rows of the episode at `position` (all columns, or the named ones), decoding
    /// only the row groups that overlap it; checks every column against its declared shape.
    pub fn read_episode(
        &self,
        position: usize,
        columns: Option<&[&str]>,
    ) -> Result<EpisodeColumns, LoadError> {
        let ep = self.episodes.get(position).ok_or_else(|| {
            LoadError::file(self.source.describe(&self.root), format!("no episode at position {position}"))
        })?;
        let file = self.source.describe(&ep.data_path);
        let rows = match self.info.codebase_version {
            CodebaseVersion::V3_0 => Some(ep.file_rows.clone()),
            _ => None,
        };
        let batches = parquet_io::read_rows(&self.footers, &self.source, &ep.data_path, columns, rows)?;
        let data = columns::from_batches(&batches).map_err(|(field, m)| LoadError::field(&file, field, m))?;
        if data.len != ep.length {
            return Err(LoadError::field(
                &file,
                "length",
                format!(
                    "episode {} should have {} rows, the file has {}",
                    ep.episode_index, ep.length, data.len
                ),
            ));
        }
        if let Some(Column::Numeric { values, .. }) = data.get("episode_index")
            && let Some(bad) = values.iter().find(|v| **v != ep.episode_index as f64)
        {
            return Err(LoadError::field(
                &file,
                "episode_index",
                format!("rows of episode {} hold episode_index {bad}", ep.episode_index),
            ));
        }
        for (name, column) in &data.columns {
            let Some(spec) = self.info.feature(name) else { continue };
            let numeric = matches!(
                spec.dtype.as_str(),
                "float16"
                    | "float32"
                    | "float64"
                    | "int8"
                    | "int16"
                    | "int32"
                    | "int64"
                    | "uint8"
                    | "uint16"
                    | "uint32"
                    | "uint64"
                    | "bool"
            );
            if numeric && !matches!(column, Column::Numeric { .. }) {
                let message = format!(
                    "declared {} {:?} but the column holds {}",
                    spec.dtype,
                    spec.shape,
                    column.kind()
                );
                return Err(LoadError::field(&file, name, message));
            }
            if let Column::Numeric { width, .. } = column
                && !spec.is_camera()
                && *width != spec.width()
            {
                let (shape, declared) = (&spec.shape, spec.width());
                let message = format!("declared shape {shape:?} ({declared} values) but rows hold {width}");
                return Err(LoadError::field(&file, name, message));
            }
        }
        Ok(data)
    }
}

fn read_tasks_jsonl(source: &dyn ByteSource, path: &str) -> Result<Vec<(usize, String)>, LoadError> {
    let file = source.describe(path);
    let mut tasks = Vec::new();
    for (line_no, v) in jsonl(source, path)? {
        let index = v.get("task_index").and_then(Value::as_u64);
        let task = v.get("task").and_then(Value::as_str);
        match (index, task) {
            (Some(i), Some(t)) => tasks.push((i as usize, t.to_owned())),
            _ => {
                return Err(LoadError::field(
                    &file,
                    format!("line {line_no}"),
                    "needs `task_index` and `task`",
                ));
            }
        }
    }
    tasks.sort();
    Ok(tasks)
}

/// `tasks.parquet`: not ordered by `task_index`; the text may sit in a pandas index column.
fn read_tasks_parquet(source: &Arc<dyn ByteSource>, path: &str) -> Result<Vec<(usize, String)>, LoadError> {
    let file = source.describe(path);
    let batches = parquet_io::read_rows(&Default::default(), source, path, None, None)?;
    let data = columns::from_batches(&batches).map_err(|(f, m)| LoadError::field(&file, f, m))?;
    let (index, _) = data
        .numeric("task_index")
        .ok_or_else(|| LoadError::field(&file, "task_index", "missing or not numeric"))?;
    let text = ["task", "__index_level_0__"]
        .iter()
        .find_map(|k| data.get(k))
        .or_else(|| data.columns.values().find(|c| matches!(c, Column::Text { .. })));
    let Some(Column::Text { values }) = text else {
        return Err(LoadError::field(&file, "task", "no text column with the task strings"));
    };
    let mut tasks: Vec<(usize, String)> =
        index.iter().zip(values).map(|(i, t)| (*i as usize, t.clone().unwrap_or_default())).collect();
    tasks.sort();
    Ok(tasks)
}

/// Parsed lines of a JSON-lines file with their 1-based line numbers.
fn jsonl(source: &dyn ByteSource, path: &str) -> Result<Vec<(usize, Value)>, LoadError> {
    let file = source.describe(path);
    let bytes = source.read_all(path)?;
    let text = std::str::from_utf8(&bytes).map_err(|e| LoadError::file(&file, format!("not UTF-8: {e}")))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map(|v| (i + 1, v)).map_err(|e| {
                LoadError::field(&file, format!("line {}", i + 1), format!("not valid JSON: {e}"))
            })
        })
        .collect()
}

fn read_episodes_v2(
    source: &dyn ByteSource,
    root: &str,
    info: &DatasetInfo,
) -> Result<Vec<EpisodeMeta>, LoadError> {
    let path = join(root, "meta/episodes.jsonl")?;
    let file = source.describe(&path);
    let info_file = source.describe(&join(root, "meta/info.json")?);
    let (mut out, mut interned) = (Vec::new(), Interned::default());
    for (line_no, v) in jsonl(source, &path)? {
        let field = |k: &str| format!("line {line_no}: {k}");
        let episode_index = v
            .get("episode_index")
            .and_then(Value::as_u64)
            .ok_or_else(|| LoadError::field(&file, field("episode_index"), "missing or not an integer"))?
            as usize;
        let length = v
            .get("length")
            .and_then(Value::as_u64)
            .ok_or_else(|| LoadError::field(&file, field("length"), "missing or not an integer"))?
            as usize;
        let tasks = v
            .get("tasks")
            .and_then(Value::as_array)
            .map(|t| t.iter().filter_map(Value::as_str).map(str::to_owned).collect())
            .unwrap_or_default();
        let chunk = episode_index / info.chunks_size;
        let template = |t: &str, key: &str| {
            let values = BTreeMap::from([
                ("episode_chunk", TemplateValue::Int(chunk)),
                ("episode_index", TemplateValue::Int(episode_index)),
                ("video_key", TemplateValue::Text(key)),
            ]);
            expand_template(t, &values).map_err(|m| LoadError::field(&info_file, "data_path/video_path", m))
        };
        let data_path = join(root, &template(&info.data_path, "")?)?.into();
        let mut videos = Vec::new();
        if let Some(vp) = &info.video_path {
            for (key, _) in info.cameras().filter(|(_, s)| s.dtype == "video") {
                let window = VideoWindow {
                    path: join(root, &template(vp, key)?)?.into(),
                    from_timestamp_s: 0.0,
                    to_timestamp_s: length as f64 / info.fps,
                };
                videos.push((interned.get(key), window));
            }
        }
        let videos = videos.into_iter().collect();
        out.push(EpisodeMeta {
            episode_index,
            length,
            tasks,
            task_index: None,
            data_path,
            file_rows: 0..length,
            dataset_rows: 0..0,
            videos,
        });
    }
    // Global row ranges follow episode order, as LeRobot assigns `index`.
    out.sort_by_key(|e| e.episode_index);
    let mut start = 0usize;
    for e in &mut out {
        let end = start.checked_add(e.length).ok_or_else(|| {
            LoadError::field(&file, "length", format!("episode {}: lengths overflow", e.episode_index))
        })?;
        e.dataset_rows = start..end;
        start = end;
    }
    Ok(out)
}

/// The files of a v3.0 `meta/episodes/chunk-*/file-*.parquet` tree, in order.
fn episode_meta_files(source: &dyn ByteSource, root: &str) -> Result<Vec<String>, LoadError> {
    let dir = join(root, "meta/episodes")?;
    let listed = (|| {
        let mut files = Vec::new();
        for chunk in source.list(&dir)?.into_iter().filter(|c| c.starts_with("chunk-")) {
            let chunk_dir = join(&dir, &chunk)?;
            for f in source.list(&chunk_dir)?.into_iter().filter(|f| f.ends_with(".parquet")) {
                files.push(join(&chunk_dir, &f)?);
            }
        }
        Ok::<_, LoadError>(files)
    })();
    let mut files = match listed {
        Ok(files) => files,
        Err(e) => {
            // A listing a remote source has not fetched yet: the probe asks for its names
            // in the same round.
            probe_numbered_files(source, &dir).ok();
            return Err(e);
        }
    };
    if files.is_empty() {
        files = probe_numbered_files(source, &dir)?;
    }
    if files.is_empty() {
        return Err(LoadError::file(source.describe(&dir), "no episode metadata (chunk-*/file-*.parquet)"));
    }
    Ok(files)
}

/// `chunk-000/file-000.parquet`, `file-001`... found by trying names in order: for servers
/// that list no folders (object stores, dataset hubs).
fn probe_numbered_files(source: &dyn ByteSource, dir: &str) -> Result<Vec<String>, LoadError> {
    let mut files = Vec::new();
    let name = |chunk: usize, file: usize| join(dir, &format!("chunk-{chunk:03}/file-{file:03}.parquet"));
    for chunk in 0.. {
        let before = files.len();
        for file in 0.. {
            let path = name(chunk, file)?;
            // The names that could come next are asked too: a remote source fetches them
            // with this one instead of one round each.
            source.exists(&name(chunk, file + 1)?);
            source.exists(&name(chunk + 1, 0)?);
            if !source.exists(&path) {
                break;
            }
            files.push(path);
        }
        if files.len() == before {
            break;
        }
    }
    Ok(files)
}

fn read_episodes_v3(
    source: &Arc<dyn ByteSource>,
    root: &str,
    info: &DatasetInfo,
) -> Result<Vec<EpisodeMeta>, LoadError> {
    let video_keys: Vec<&str> = info.cameras().filter(|(_, s)| s.dtype == "video").map(|(k, _)| k).collect();
    let mut wanted: Vec<String> = [
        "episode_index",
        "tasks",
        "length",
        "data/chunk_index",
        "data/file_index",
        "dataset_from_index",
        "dataset_to_index",
    ]
    .iter()
    .map(|s| (*s).to_owned())
    .collect();
    for key in &video_keys {
        for part in ["chunk_index", "file_index", "from_timestamp", "to_timestamp"] {
            wanted.push(format!("videos/{key}/{part}"));
        }
    }
    let wanted_refs: Vec<&str> = wanted.iter().map(String::as_str).collect();
    let info_file = source.describe(&join(root, "meta/info.json")?);
    let (mut out, mut interned) = (Vec::new(), Interned::default());
    // A dataset created and not yet filled has no episode files at all.
    let files = match episode_meta_files(source.as_ref(), root) {
        Err(_) if info.total_episodes == 0 => Vec::new(),
        files => files?,
    };
    for path in files {
        let file = source.describe(&path);
        let batches = parquet_io::read_rows(&Default::default(), source, &path, Some(&wanted_refs), None)?;
        let data = columns::from_batches(&batches).map_err(|(f, m)| LoadError::field(&file, f, m))?;
        let ints = |name: &str| -> Result<Vec<usize>, LoadError> {
            let (v, _) =
                data.numeric(name).ok_or_else(|| LoadError::field(&file, name, "missing or not numeric"))?;
            v.iter()
                .map(|x| (x.is_finite() && *x >= 0.0).then_some(*x as usize))
                .collect::<Option<Vec<_>>>()
                .ok_or_else(|| LoadError::field(&file, name, "negative or non-finite value"))
        };
        let floats = |name: &str| -> Result<Vec<f64>, LoadError> {
            data.numeric(name)
                .map(|(v, _)| v.to_vec())
                .ok_or_else(|| LoadError::field(&file, name, "missing or not numeric"))
        };
        let (index, length) = (ints("episode_index")?, ints("length")?);
        let (chunk, file_idx) = (ints("data/chunk_index")?, ints("data/file_index")?);
        let (from, to) = (ints("dataset_from_index")?, ints("dataset_to_index")?);
        let mut tasks = match data.get("tasks") {
            Some(Column::TextList { values }) => values.clone(),
            Some(Column::Text { values }) => values.iter().map(|t| t.iter().cloned().collect()).collect(),
            _ => vec![Vec::new(); index.len()],
        };
        let mut video_cols = Vec::new();
        for key in &video_keys {
            let col = |p: &str| format!("videos/{key}/{p}");
            video_cols.push((
                *key,
                ints(&col("chunk_index"))?,
                ints(&col("file_index"))?,
                floats(&col("from_timestamp"))?,
                floats(&col("to_timestamp"))?,
            ));
        }
        for r in 0..index.len() {
            let values = BTreeMap::from([
                ("chunk_index", TemplateValue::Int(chunk[r])),
                ("file_index", TemplateValue::Int(file_idx[r])),
            ]);
            let data_rel = expand_template(&info.data_path, &values)
                .map_err(|m| LoadError::field(&info_file, "data_path", m))?;
            let mut videos = Vec::new();
            if let Some(vp) = &info.video_path {
                for (key, vc, vf, vfrom, vto) in &video_cols {
                    let values = BTreeMap::from([
                        ("video_key", TemplateValue::Text(key)),
                        ("chunk_index", TemplateValue::Int(vc[r])),
                        ("file_index", TemplateValue::Int(vf[r])),
                    ]);
                    let rel = expand_template(vp, &values)
                        .map_err(|m| LoadError::field(&info_file, "video_path", m))?;
                    // NaN or reversed windows reached the doctor's arithmetic ("spans NaN
                    // frames", a 300-digit offset).
                    if !(vfrom[r].is_finite() && vto[r].is_finite() && 0.0 <= vfrom[r] && vfrom[r] <= vto[r])
                    {
                        return Err(LoadError::field(
                            &file,
                            format!("videos/{key}/from_timestamp"),
                            format!(
                                "episode {}: window {}–{} s is not a finite, non-negative, ordered range",
                                index[r], vfrom[r], vto[r]
                            ),
                        ));
                    }
                    let window = VideoWindow {
                        path: interned.get(&join(root, &rel)?),
                        from_timestamp_s: vfrom[r],
                        to_timestamp_s: vto[r],
                    };
                    videos.push((interned.get(key), window));
                }
            }
            if to[r] < from[r] || to[r] - from[r] != length[r] {
                return Err(LoadError::field(
                    &file,
                    "dataset_to_index",
                    format!(
                        "episode {}: {}..{} does not span its length {}",
                        index[r], from[r], to[r], length[r]
                    ),
                ));
            }
            out.push(EpisodeMeta {
                episode_index: index[r],
                length: length[r],
                tasks: tasks.get_mut(r).map(std::mem::take).unwrap_or_default(),
                task_index: None,
                data_path: interned.get(&join(root, &data_rel)?),
                file_rows: 0..0,
                dataset_rows: from[r]..to[r],
                videos: videos.into_iter().collect(),
            });
        }
    }
    // Rows inside a consolidated file: episodes are stored in global-index order, so a file's
    // first row is the smallest `dataset_from_index` among the episodes it holds.
    let mut file_start: BTreeMap<Arc<str>, usize> = BTreeMap::new();
    for e in &out {
        let s = file_start.entry(e.data_path.clone()).or_insert(e.dataset_rows.start);
        *s = (*s).min(e.dataset_rows.start);
    }
    for e in &mut out {
        let s = file_start[&e.data_path];
        e.file_rows = e.dataset_rows.start - s..e.dataset_rows.end - s;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::{Arc, Cameras, VideoWindow};

    #[test]
    fn cameras_are_a_sorted_map_whose_later_windows_win() {
        let window = |path: &str, from_timestamp_s: f64| VideoWindow {
            path: path.into(),
            from_timestamp_s,
            to_timestamp_s: from_timestamp_s + 1.0,
        };
        let cameras: Cameras = [("wrist", window("a.mp4", 0.0)), ("high", window("b.mp4", 1.0))]
            .into_iter()
            .chain([("wrist", window("c.mp4", 2.0))])
            .map(|(k, w)| (Arc::<str>::from(k), w))
            .collect();
        assert_eq!(cameras.keys().collect::<Vec<_>>(), ["high", "wrist"]);
        assert_eq!(cameras.len(), 2);
        assert_eq!(&*cameras["wrist"].path, "c.mp4");
        assert_eq!(cameras.get("high"), Some(&window("b.mp4", 1.0)));
        assert_eq!(cameras.get("side"), None);
        assert!(Cameras::default().is_empty());
    }
}
