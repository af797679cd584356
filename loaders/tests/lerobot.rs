//! The LeRobot reader on the datasets written by the LeRobot library itself.

mod common;

use std::path::Path;

use common::shared;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use acego_loaders::bytes_source::LocalSource;
use acego_loaders::columns::Column;
use acego_loaders::lerobot::{CodebaseVersion, Dataset};
use acego_loaders::{ByteError, ByteSource, LoadError, MemorySource};

fn open(name: &str) -> Option<Dataset> {
    let root = shared(name)?;
    Some(Dataset::open(Arc::new(LocalSource::new(root)), "").expect("dataset opens"))
}

/// Every file of a folder, in memory, so a test can break a copy.
fn in_memory(dir: &Path) -> MemorySource {
    MemorySource::copy_tree(&LocalSource::new(dir), "").unwrap()
}

#[test]
fn both_versions_list_the_same_episodes() {
    for (name, version) in
        [("synthetic_bimanual_v21", CodebaseVersion::V2_1), ("synthetic_bimanual_v30", CodebaseVersion::V3_0)]
    {
        let Some(ds) = open(name) else { return };
        assert_eq!(ds.info.codebase_version, version);
        assert_eq!(ds.info.fps, 30.0);
        assert_eq!(ds.episodes.len(), 3, "{name}");
        assert_eq!(ds.info.total_frames, 471);
        assert_eq!(ds.episodes.iter().map(|e| e.length).collect::<Vec<_>>(), [150, 157, 164], "{name}");
        assert_eq!(ds.episodes.iter().map(|e| e.length).sum::<usize>(), 471);
        assert_eq!(ds.episodes[0].tasks, ["pick up the red cube"]);
        assert_eq!(ds.episodes[1].tasks, ["fold the towel"]);
        assert_eq!(ds.episodes[2].tasks, ["pick up the red cube"]);
        assert_eq!(ds.tasks, [(0, "pick up the red cube".to_owned()), (1, "fold the towel".to_owned())]);
        assert_eq!(ds.episodes[1].task_index, Some(1));
        assert_eq!(ds.episodes[1].dataset_rows, 150..307);
        assert!(ds.problems.is_empty(), "{:?}", ds.problems);
        let state = ds.info.feature("observation.state").unwrap();
        assert_eq!((state.dtype.as_str(), state.shape.as_slice()), ("float32", &[16usize][..]));
        assert_eq!(state.names[0], "left_joint_0");
        assert_eq!(state.names[7], "left_gripper");
        assert_eq!(state.names[15], "right_gripper");
        let cams: Vec<&str> = ds.info.cameras().map(|(k, _)| k).collect();
        assert_eq!(cams, ["observation.images.cam_high"]);
        assert_eq!(ds.info.feature("observation.images.cam_high").unwrap().image_size(), Some((240, 320)));
        let video = &ds.episodes[1].videos["observation.images.cam_high"];
        match version {
            CodebaseVersion::V3_0 => {
                assert_eq!(&*video.path, "videos/observation.images.cam_high/chunk-000/file-000.mp4");
                assert_eq!(video.from_timestamp_s, 5.0);
                assert!((video.to_timestamp_s - 10.233333).abs() < 1e-5);
            }
            _ => {
                assert_eq!(&*video.path, "videos/chunk-000/observation.images.cam_high/episode_000001.mp4");
                assert_eq!(video.from_timestamp_s, 0.0);
            }
        }
    }
}

#[test]
fn episode_rows_are_identical_across_versions() {
    let (Some(v21), Some(v30)) = (open("synthetic_bimanual_v21"), open("synthetic_bimanual_v30")) else {
        return;
    };
    for pos in 0..3 {
        let a = v21.read_episode(pos, None).unwrap();
        let b = v30.read_episode(pos, None).unwrap();
        assert_eq!(a.len, v21.episodes[pos].length);
        for name in [
            "observation.state",
            "action",
            "timestamp",
            "frame_index",
            "episode_index",
            "index",
            "task_index",
        ] {
            assert_eq!(a.get(name), b.get(name), "episode {pos}, column {name}");
        }
        let (state, width) = b.numeric("observation.state").unwrap();
        assert_eq!((state.len(), width), (b.len * 16, 16));
        let (frames, _) = b.numeric("frame_index").unwrap();
        assert!(frames.iter().enumerate().all(|(i, f)| *f == i as f64));
        let (index, _) = b.numeric("index").unwrap();
        assert_eq!(index[0] as usize, v30.episodes[pos].dataset_rows.start);
    }
    let only = v30.read_episode(2, Some(&["timestamp"])).unwrap();
    assert_eq!(only.columns.keys().collect::<Vec<_>>(), ["timestamp"]);
    let Some(Column::Numeric { values, .. }) = only.get("timestamp") else { panic!() };
    assert!((values[163] - 163.0 / 30.0).abs() < 1e-5);
}

/// Counts the bytes read from parquet data files.
#[derive(Debug)]
struct Counting<S> {
    inner: S,
    data_bytes: AtomicU64,
}

impl<S: ByteSource> ByteSource for Counting<S> {
    fn len(&self, path: &str) -> Result<u64, ByteError> {
        self.inner.len(path)
    }
    fn read_range(&self, path: &str, range: std::ops::Range<u64>) -> Result<Vec<u8>, ByteError> {
        if path.starts_with("data/") {
            self.data_bytes.fetch_add(range.end - range.start, Ordering::Relaxed);
        }
        self.inner.read_range(path, range)
    }
    fn list(&self, dir: &str) -> Result<Vec<String>, ByteError> {
        self.inner.list(dir)
    }
}

#[test]
fn opening_reads_no_rows_and_an_episode_reads_only_its_row_group() {
    let Some(root) = shared("synthetic_bimanual_v30") else { return };
    let counting = Arc::new(Counting { inner: LocalSource::new(&root), data_bytes: AtomicU64::new(0) });
    let ds = Dataset::open(counting.clone(), "").unwrap();
    assert_eq!(counting.data_bytes.load(Ordering::Relaxed), 0, "open touches metadata only");
    ds.read_episode(1, None).unwrap();
    let read = counting.data_bytes.load(Ordering::Relaxed);
    let file_len = std::fs::metadata(root.join("data/chunk-000/file-000.parquet")).unwrap().len();
    // Footer + one of three row groups: well under the whole file.
    assert!(read < file_len * 3 / 4, "read {read} of {file_len} bytes");
}

fn broken(name: &str, edit: impl FnOnce(&mut MemorySource)) -> Option<Result<Dataset, LoadError>> {
    let mut m = in_memory(&shared(name)?);
    edit(&mut m);
    Some(Dataset::open(Arc::new(m), ""))
}

fn edit_info(m: &mut MemorySource, f: impl FnOnce(&mut serde_json::Value)) {
    let bytes = m.read_all("meta/info.json").unwrap();
    let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
    f(&mut v);
    m.insert("meta/info.json", serde_json::to_vec(&v).unwrap());
}

#[test]
fn bad_metadata_gives_errors_naming_file_and_field() {
    let Some(missing) = broken("synthetic_bimanual_v30", |m| m.insert("meta/info.json", Vec::new())) else {
        return;
    };
    let e = missing.unwrap_err().to_string();
    assert!(e.contains("meta/info.json") && e.contains("not valid JSON"), "{e}");

    let empty = Dataset::open(Arc::new(MemorySource::new()), "").unwrap_err();
    assert_eq!(empty, LoadError::Bytes(ByteError::NotFound { path: "meta/info.json".into() }));

    let version =
        broken("synthetic_bimanual_v30", |m| edit_info(m, |v| v["codebase_version"] = "v9.9".into()))
            .unwrap();
    let e = version.unwrap_err().to_string();
    assert!(e.contains("meta/info.json") && e.contains("`codebase_version`") && e.contains("v9.9"), "{e}");

    let frames = broken("synthetic_bimanual_v21", |m| edit_info(m, |v| v["total_frames"] = 500.into()))
        .unwrap()
        .unwrap();
    let p = frames.problems.iter().map(ToString::to_string).collect::<Vec<_>>().join("; ");
    assert!(p.contains("meta/info.json") && p.contains("`total_frames`") && p.contains("471"), "{p}");
    assert_eq!(frames.episodes.len(), 3, "a metadata mismatch does not refuse the dataset");
}

#[test]
fn bad_data_files_fail_only_their_episode() {
    let data = "data/chunk-000/file-000.parquet";
    let Some(truncated) = broken("synthetic_bimanual_v30", |m| {
        let bytes = m.read_all(data).unwrap();
        m.insert(data, bytes[..bytes.len() / 2].to_vec());
    }) else {
        return;
    };
    let ds = truncated.unwrap();
    let e = ds.read_episode(0, None).unwrap_err().to_string();
    assert!(e.contains(data) && e.contains("parquet"), "{e}");

    let shape = broken("synthetic_bimanual_v21", |m| {
        edit_info(m, |v| v["features"]["action"]["shape"] = serde_json::json!([15]));
    })
    .unwrap()
    .unwrap();
    let e = shape.read_episode(1, None).unwrap_err().to_string();
    assert!(
        e.contains("episode_000001.parquet")
            && e.contains("`action`")
            && e.contains("[15]")
            && e.contains("16"),
        "{e}"
    );

    let gone = broken("synthetic_bimanual_v21", |m| {
        let mut kept = MemorySource::new();
        for (p, b) in m.files().filter(|(p, _)| !p.ends_with("episode_000002.parquet")) {
            kept.insert(p, b.to_vec());
        }
        *m = kept;
    })
    .unwrap()
    .unwrap();
    assert!(gone.read_episode(0, None).is_ok(), "other episodes still read");
    let e = gone.read_episode(2, None).unwrap_err().to_string();
    assert!(e.contains("episode_000002.parquet") && e.contains("not found"), "{e}");
}

/// `sync.window` runs on every video episode of the LeRobot-written datasets and finds them
/// frame-exact: each window holds its `length` frames, back to back with its neighbours in
/// v3.0's shared file.
#[test]
fn lerobot_windows_are_frame_exact() {
    use acego_loaders::mixture::open_path;
    use acego_loaders::scan::{ScanOptions, scan};
    for name in ["synthetic_bimanual_v30", "synthetic_bimanual_v21"] {
        let Some(dir) = shared(name) else { return };
        let m = open_path(&dir).unwrap();
        let table = scan(&m, &ScanOptions::default(), &mut |_, _| {});
        assert_eq!(table.len(), 3, "{name}");
        assert_eq!(table.window_error_frames, vec![0.0; 3], "{name}: {:?}", table.window_findings);
        assert!(table.window_findings.is_empty(), "{name}");
        let metas = &m.sources[0].dataset.as_ref().unwrap().episodes;
        let neighbours = acego_loaders::window::Neighbours::of(metas);
        let camera = "observation.images.cam_high";
        let expect = if name.ends_with("v30") { [None, Some(1)] } else { [None, None] };
        assert_eq!(neighbours.of_episode(camera, 0), expect, "{name}");
    }
}

/// Episode `e` of a `hand_pose` dataset: `length` steps of both hands.
fn hand_rows(e: usize, length: usize) -> acego_loaders::lerobot::writer::EpisodeRows {
    let mut rows = acego_loaders::lerobot::writer::EpisodeRows {
        task: "pick up the cube".into(),
        length,
        ..Default::default()
    };
    for h in ["left", "right"] {
        let joints: Vec<f32> = (0..length * 63).map(|k| ((k + e) % 97) as f32 * 0.001).collect();
        rows.floats.insert(format!("action.hand_pose.{h}.joints_cam"), joints);
        rows.floats.insert(format!("action.hand_pose.{h}.presence"), vec![1.0; length]);
        rows.floats.insert(format!("action.hand_pose.{h}.visible"), vec![1.0; length]);
    }
    rows
}

/// Reading every episode of a v3.0 file that holds many (one row group each) reads the file
/// about once: its footer, which grows with the episodes, is parsed once, not per episode.
#[test]
fn reading_every_episode_of_a_consolidated_file_reads_it_about_once() {
    use acego_loaders::lerobot::writer::{DatasetSpec, hand_pose_features};
    const EPISODES: usize = 300;
    let episodes = (0..EPISODES).map(|e| hand_rows(e, 10)).collect();
    let spec = DatasetSpec { fps: 30.0, robot_type: "test".into(), features: hand_pose_features(), episodes };
    let mut files = MemorySource::new();
    for (path, bytes) in spec.write().unwrap() {
        files.insert(&path, bytes);
    }
    let file_len = files.len("data/chunk-000/file-000.parquet").unwrap();
    let counting = Arc::new(Counting { inner: files, data_bytes: AtomicU64::new(0) });
    let ds = Dataset::open(counting.clone(), "").unwrap();
    assert_eq!(ds.episodes.len(), EPISODES);
    for pos in 0..EPISODES {
        assert_eq!(ds.read_episode(pos, None).unwrap().len, 10);
    }
    let read = counting.data_bytes.load(Ordering::Relaxed);
    assert!(read < 2 * file_len, "read {read} bytes for a {file_len}-byte file");
}

/// A `video` feature from the writer: the episodes' windows in the camera's one mp4 follow
/// each other, and the scan's sync check finds every episode's frames where its rows are.
#[test]
fn a_written_video_feature_gives_each_episode_its_window() {
    use acego_loaders::lerobot::writer::{
        DatasetSpec, FeatureDef, FeatureKind, hand_pose_features, video_file,
    };
    use acego_loaders::mixture::Mixture;
    use acego_loaders::scan::{ScanOptions, scan};
    // The committed H.264 clip: 30 frames of 64x48 at 30 fps, for three episodes of 10.
    let clip =
        std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/h264_bframes.mp4")).unwrap();
    let camera = "observation.images.cam";
    let mut features = hand_pose_features();
    let kind = FeatureKind::Video { height: 48, width: 64, codec: "h264" };
    features.push(FeatureDef { name: camera.into(), kind, names: None });
    let episodes = (0..3).map(|e| hand_rows(e, 10)).collect();
    let spec = DatasetSpec { fps: 30.0, robot_type: "test".into(), features, episodes };
    let mut files = MemorySource::new();
    for (path, bytes) in spec.write().unwrap() {
        files.insert(&format!("ds/{path}"), bytes);
    }
    files.insert(&format!("ds/{}", video_file(camera)), clip);
    let config =
        "[[source]]\nname = \"hands\"\nkind = \"human_video\"\npath = \"ds\"\nlayout = \"hand_pose\"\n";
    files.insert("mixture.toml", config.as_bytes().to_vec());
    let m = Mixture::open_config(Arc::new(files), "mixture.toml").unwrap();
    let ds = m.sources[0].dataset.as_ref().unwrap();
    assert!(ds.info.features.iter().any(|(k, f)| k == camera && f.dtype == "video"));
    for (k, ep) in ds.episodes.iter().enumerate() {
        let w = &ep.videos[camera];
        assert_eq!(*w.path, format!("ds/{}", video_file(camera)));
        assert_eq!(
            (w.from_timestamp_s, w.to_timestamp_s),
            (k as f64 / 3.0, (k + 1) as f64 / 3.0),
            "episode {k}"
        );
    }
    let table = scan(&m, &ScanOptions::default(), &mut |_, _| {});
    assert_eq!(table.len(), 3);
    for i in 0..3 {
        assert!(!table.unreadable[i], "episode {i}: {:?}", table.error(i));
        let offset_s = table.sync_offset_s[i];
        assert!(offset_s.abs() < 0.5 / 30.0, "episode {i}: video {offset_s} s off its data");
    }
}

/// Past 10,000 episodes the writer starts a new data file (Parquet allows 32,767 row groups
/// a file, one per episode), and each episode is read from its own file.
#[test]
fn a_large_written_dataset_spans_several_data_files() {
    use acego_loaders::lerobot::writer::{DatasetSpec, EpisodeRows, FeatureDef};
    let episodes = (0..10_001)
        .map(|e| {
            let mut rows = EpisodeRows { task: "pick up the cube".into(), length: 1, ..Default::default() };
            rows.floats.insert("observation.state".into(), vec![e as f32]);
            rows
        })
        .collect();
    let features = vec![FeatureDef::float("observation.state", 1)];
    let spec = DatasetSpec { fps: 30.0, robot_type: "test".into(), features, episodes };
    let mut files = MemorySource::new();
    for (path, bytes) in spec.write().unwrap() {
        files.insert(&path, bytes);
    }
    let ds = Dataset::open(Arc::new(files), "").unwrap();
    assert!(ds.problems.is_empty(), "{:?}", ds.problems);
    assert_eq!(&*ds.episodes[9_999].data_path, "data/chunk-000/file-000.parquet");
    assert_eq!(&*ds.episodes[10_000].data_path, "data/chunk-000/file-001.parquet");
    // One copy of a path for all the episodes of its file.
    assert!(Arc::ptr_eq(&ds.episodes[0].data_path, &ds.episodes[9_999].data_path));
    for pos in [0, 9_999, 10_000] {
        let ep = ds.read_episode(pos, None).unwrap();
        assert_eq!(ep.len, 1);
        let Some(Column::Numeric { values, .. }) = ep.columns.get("observation.state") else {
            panic!("episode {pos}: no state")
        };
        assert_eq!(values, &[pos as f64], "episode {pos}");
    }
}

/// A v3.0 video window that is not a finite, non-negative, ordered range is refused with the
/// column and the episode (NaN reached the doctor as "spans NaN frames").
#[test]
fn absurd_video_windows_are_refused_with_their_episode() {
    use arrow_array::{Array, Float64Array, RecordBatch};
    let Some(dir) = shared("synthetic_bimanual_v30") else { return };
    let episodes = "meta/episodes/chunk-000/file-000.parquet";
    let column = "videos/observation.images.cam_high/from_timestamp";
    let bytes = bytes::Bytes::from(std::fs::read(dir.join(episodes)).unwrap());
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(bytes)
        .unwrap()
        .build()
        .unwrap();
    let batches: Vec<RecordBatch> = reader.map(Result::unwrap).collect();
    assert_eq!(batches.len(), 1);
    let batch = &batches[0];
    let at = batch.schema().index_of(column).unwrap();
    for bad in [f64::NAN, f64::INFINITY, -1.0, 1e9] {
        let old = batch.column(at).as_any().downcast_ref::<Float64Array>().unwrap();
        let values: Float64Array =
            (0..old.len()).map(|r| Some(if r == 1 { bad } else { old.value(r) })).collect();
        let mut columns = batch.columns().to_vec();
        columns[at] = Arc::new(values);
        let changed = RecordBatch::try_new(batch.schema(), columns).unwrap();
        let mut out = Vec::new();
        let mut writer = parquet::arrow::ArrowWriter::try_new(&mut out, batch.schema(), None).unwrap();
        writer.write(&changed).unwrap();
        writer.close().unwrap();
        let mut files = in_memory(&dir);
        files.insert(episodes, out);
        let e = Dataset::open(Arc::new(files), "").unwrap_err().to_string();
        assert!(e.contains(column) && e.contains("episode 1: window"), "{bad}: {e}");
        assert!(e.contains("is not a finite, non-negative, ordered range"), "{bad}: {e}");
    }
}
