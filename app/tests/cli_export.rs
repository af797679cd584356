//! `acego-view export`: the kept episodes as new LeRobot datasets, judged by the loaders (same
//! rows, same rule results, byte-identical frames, unified columns equal the session's) and
//! by the LeRobot library itself (every frame decoded, the right ones).

mod common;

use std::path::Path;
use std::process::Command;
use std::sync::Arc;

use acego_core::action::ACTION_DIM;
use acego_loaders::columns::Column;
use acego_loaders::frames::FrameReader;
use acego_loaders::mixture::{Mixture, open_path};
use acego_loaders::scan::ScanOptions;
use acego_session::Session;
use serde_json::Value;

use common::{acego, tmp};

fn ok(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Exported episode k of `source` ↔ (source episode index, first frame) from meta/acego.json.
fn mapping(export: &Path, source: &str) -> Vec<(usize, usize, usize)> {
    let v: Value =
        serde_json::from_slice(&std::fs::read(export.join(source).join("meta/acego.json")).unwrap()).unwrap();
    v["episodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["source_episode_index"].as_u64().unwrap() as usize,
                e["from_frame"].as_u64().unwrap() as usize,
                e["to_frame"].as_u64().unwrap() as usize,
            )
        })
        .collect()
}

fn session(path: &Path) -> Session {
    let m = open_path(path).unwrap();
    let mut s = Session::open(m, &ScanOptions::default(), &mut |_, _| {});
    let problems = acego_view::reviews::load(&mut s, path);
    assert!(problems.is_empty(), "{problems:?}");
    s
}

const RENUMBERED: [&str; 5] = ["episode_index", "index", "task_index", "frame_index", "timestamp"];

/// Every column of the exported episode equals the source's rows (renumbered columns aside;
/// compared by bits, so NaN equals NaN).
fn same_rows(
    exported: &acego_loaders::columns::EpisodeColumns,
    source: &acego_loaders::columns::EpisodeColumns,
    rows: std::ops::Range<usize>,
    what: &str,
) {
    for (name, col) in &source.columns {
        if RENUMBERED.contains(&name.as_str()) {
            continue;
        }
        let got = exported.get(name).unwrap_or_else(|| panic!("{what}: column {name} missing"));
        match (col, got) {
            (Column::Numeric { values, width }, Column::Numeric { values: v2, width: w2 }) => {
                assert_eq!(width, w2, "{what}: {name}");
                let want = &values[rows.start * width..rows.end * width];
                assert!(
                    want.iter().zip(v2).all(|(a, b)| a.to_bits() == b.to_bits()) && want.len() == v2.len(),
                    "{what}: {name}"
                );
            }
            (Column::Image { bytes }, Column::Image { bytes: b2 }) => {
                assert_eq!(&bytes[rows.clone()], &b2[..], "{what}: {name} (frames byte for byte)");
            }
            (Column::Text { values }, Column::Text { values: v2 }) => {
                assert_eq!(&values[rows.clone()], &v2[..], "{what}: {name}");
            }
            (Column::TextList { values }, Column::TextList { values: v2 }) => {
                assert_eq!(&values[rows.clone()], &v2[..], "{what}: {name}");
            }
            (a, b) => panic!("{what}: {name} changed kind: {a:?} vs {b:?}"),
        }
    }
}

/// The LeRobot library opens `dataset`, decodes every frame, and returns per episode the
/// per-channel means of each decoded frame.
fn lerobot_frames(dataset: &Path) -> Option<Value> {
    let python = common::lerobot_python()?;
    let out_json = dataset.with_extension("frames.json");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/lerobot/check.py");
    let out = Command::new(python).arg(script).arg(dataset).arg("--frames").arg(&out_json).output().unwrap();
    assert!(
        out.status.success(),
        "LeRobot on {}: {}{}",
        dataset.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    Some(serde_json::from_slice(&std::fs::read(&out_json).unwrap()).unwrap())
}

/// LeRobot decodes the frames we decoded: `ours[episode][frame]` per-channel means, equal
/// within decoder rounding (a wrong frame differs by far more).
fn lerobot_decodes_our_frames(dataset: &Path, ours: &[Vec<[f64; 3]>]) {
    let Some(frames) = lerobot_frames(dataset) else { return };
    for (k, means) in ours.iter().enumerate() {
        let theirs = frames[k.to_string()].as_array().unwrap();
        assert_eq!(theirs.len(), means.len(), "episode {k}");
        for (n, (a, b)) in means.iter().zip(theirs).enumerate() {
            for c in 0..3 {
                let d = (a[c] - b[c].as_f64().unwrap()).abs();
                assert!(d < 2.0, "episode {k} frame {n} channel {c}: ours {} LeRobot {}", a[c], b[c]);
            }
        }
    }
}

fn channel_means(rgb: &[u8]) -> [f64; 3] {
    let n = (rgb.len() / 3).max(1) as f64;
    let mut m = [0.0; 3];
    for px in rgb.chunks_exact(3) {
        for c in 0..3 {
            m[c] += f64::from(px[c]);
        }
    }
    m.map(|v| v / n)
}

#[test]
fn the_demo_exports_with_unified_columns_and_reopens_with_the_same_rows_and_rules() {
    let dir = tmp("export-demo");
    ok(&acego(&["demo", "--out", dir.join("demo").to_str().unwrap()]));
    let toml = dir.join("demo/mixture.toml");
    let out = dir.join("out");
    ok(&acego(&["export", toml.to_str().unwrap(), "--out", out.to_str().unwrap(), "--unified"]));
    let src = session(&toml);
    let exported = session(&out.join("mixture.toml"));
    // Only the kept and fixed-up episodes, renumbered from 0.
    for (s, name) in [(0, "ego_demo"), (1, "robot_demo")] {
        let want: Vec<usize> = src
            .episodes()
            .iter()
            .filter(|e| e.source == s && src.verdict(e) != acego_core::qc::Verdict::Reject)
            .map(|e| src.table().episode_index[e.row] as usize)
            .collect();
        let map = mapping(&out, name);
        assert_eq!(map.iter().map(|m| m.0).collect::<Vec<_>>(), want, "{name}");
        for (k, (source_index, from, to)) in map.iter().enumerate() {
            let se = *src
                .episodes()
                .iter()
                .find(|e| e.source == s && src.table().episode_index[e.row] as usize == *source_index)
                .unwrap();
            let ee = *exported.episodes().iter().find(|e| e.source == s && e.position == k).unwrap();
            let (a, b) = (src.load_episode(se).unwrap(), exported.load_episode(ee).unwrap());
            same_rows(&b.loaded.columns, &a.loaded.columns, *from..*to, &format!("{name} {k}"));
            // Every rule gives the same result on the exported episode.
            assert_eq!(
                exported.evaluation().rows[ee.row].fired,
                src.evaluation().rows[se.row].fired,
                "{name} {k}"
            );
            // The unified columns are the session's unified action (after fix-ups), M and W.
            let unified = |c: &str| b.loaded.columns.numeric(c).unwrap().0.to_vec();
            let d = a.derived().unwrap();
            for (t, action) in d.actions.iter().enumerate() {
                for j in 0..ACTION_DIM {
                    let want = if action.0[j].is_finite() { action.0[j] as f32 } else { 0.0 };
                    assert_eq!(
                        unified("action.unified")[t * ACTION_DIM + j] as f32,
                        want,
                        "{name} {k} t{t} ch{j}"
                    );
                    assert_eq!(
                        unified("action.unified_weight")[t * ACTION_DIM + j] as f32,
                        d.weights[t][j] as f32
                    );
                    let m = d.mask[t][acego_core::action::Arm::of_channel(j).index()];
                    assert_eq!(unified("action.unified_mask")[t * ACTION_DIM + j], f64::from(u8::from(m)));
                }
            }
        }
        let info: Value =
            serde_json::from_slice(&std::fs::read(out.join(name).join("meta/info.json")).unwrap()).unwrap();
        assert_eq!(info["features"]["action.unified"]["shape"], serde_json::json!([22]));
        assert_eq!(info["total_episodes"].as_u64().unwrap() as usize, want.len());
        let stats: Value =
            serde_json::from_slice(&std::fs::read(out.join(name).join("meta/stats.json")).unwrap()).unwrap();
        for key in ["min", "max", "mean", "std", "count", "q01", "q10", "q50", "q90", "q99"] {
            assert!(stats["action.unified"][key].is_array(), "stats {key}");
        }
    }
    assert!(out.join("ego_demo/meta/acego.json").exists());
    // The demo's source folders are untouched: exporting never writes there.
    assert!(std::fs::read_dir(dir.join("demo/ego_demo")).unwrap().count() == 2);
    // The LeRobot library reads the demo and the export, frame by frame.
    lerobot_frames(&dir.join("demo/ego_demo"));
    lerobot_frames(&dir.join("demo/robot_demo"));
    lerobot_frames(&out.join("ego_demo"));
    lerobot_frames(&out.join("robot_demo"));
    // Opened by a relative path, the export's robots still point at their files (they were
    // written relative to the current folder, which the exported TOML does not resolve from).
    let run = Command::new(env!("CARGO_BIN_EXE_acego-view"))
        .current_dir(&dir)
        .args(["export", "demo/mixture.toml", "--out", "out-relative"])
        .output()
        .unwrap();
    ok(&run);
    let text = std::fs::read_to_string(dir.join("out-relative/mixture.toml")).unwrap();
    let urdfs: Vec<&str> =
        text.lines().filter_map(|l| l.strip_prefix("urdf = \"").and_then(|l| l.strip_suffix('"'))).collect();
    assert!(!urdfs.is_empty(), "{text}");
    for urdf in urdfs {
        assert!(Path::new(urdf).is_absolute() && Path::new(urdf).is_file(), "{urdf}");
    }
}

#[test]
fn a_subset_of_a_shared_mp4_plays_the_right_frames_without_reencoding() {
    let Some(shared) = common::shared("synthetic_bimanual_v30") else { return };
    let dir = tmp("export-v30");
    let data = dir.join("synthetic_bimanual_v30");
    common::copy_dir(&shared, &data);
    // A reviewer rejects the middle episode (and bookmarks frames 20..80 of the last).
    let s = session(&data);
    let line = |e: usize, label: &str, ranges: Value| {
        let row = s.episodes().iter().find(|x| x.position == e).unwrap().row;
        serde_json::json!({"reviewer": "alice", "time": "2026-12-15T10:00:00Z", "source": "synthetic_bimanual_v30",
            "episode_index": e, "fingerprint": acego_session::fingerprint_hex(s.table(), row), "label": label, "ranges": ranges})
        .to_string()
    };
    std::fs::write(
        dir.join("synthetic_bimanual_v30.review.jsonl"),
        format!(
            "{}\n{}\n",
            line(1, "reject", serde_json::json!([])),
            line(2, "keep", serde_json::json!([{"start": 20, "end": 80}]))
        ),
    )
    .unwrap();
    let before = common::file_count(&data);
    for (out, extra) in [("whole", vec![]), ("trimmed", vec!["--trim"])] {
        let out = dir.join(out);
        let mut args = vec!["export", data.to_str().unwrap(), "--out", out.to_str().unwrap()];
        args.extend(extra.iter().copied());
        ok(&acego(&args));
        let exported = out.join("synthetic_bimanual_v30");
        let map = mapping(&out, "synthetic_bimanual_v30");
        let want =
            if extra.is_empty() { vec![(0, 0, 150), (2, 0, 164)] } else { vec![(0, 0, 150), (2, 20, 80)] };
        assert_eq!(map, want);
        // The mp4 is the source's, byte for byte (copied or hard-linked, never re-encoded).
        let src_mp4 = data.join("videos/observation.images.cam_high/chunk-000/file-000.mp4");
        assert_eq!(
            std::fs::read(exported.join("videos/observation.images.cam_high/chunk-000/file-000.mp4"))
                .unwrap(),
            std::fs::read(&src_mp4).unwrap()
        );
        // Frame N of an exported episode is frame N of its source range, decoded.
        let (src, got) = (open_path(&data).unwrap(), open_path(&exported).unwrap());
        let mut reader = FrameReader::new();
        let camera = "observation.images.cam_high";
        let mut ours = Vec::new();
        for (k, (source_index, from, to)) in map.iter().enumerate() {
            let (a, b) = (
                src.sources[0].load_episode(*source_index).unwrap(),
                got.sources[0].load_episode(k).unwrap(),
            );
            assert_eq!(b.meta.length, to - from);
            same_rows(&b.columns, &a.columns, *from..*to, &format!("episode {k}"));
            let mut means = Vec::new();
            for n in 0..b.meta.length {
                let x = reader.frame(&got.sources[0], &b, camera, n).unwrap().image.rgb;
                if n % 17 == 0 {
                    let y = reader.frame(&src.sources[0], &a, camera, from + n).unwrap().image.rgb;
                    assert!(x == y, "episode {k} frame {n} is source frame {}", from + n);
                }
                means.push(channel_means(&x));
            }
            ours.push(means);
        }
        lerobot_decodes_our_frames(&exported, &ours);
    }
    assert_eq!(common::file_count(&data), before, "the source dataset is untouched");
    // Writing inside the dataset is refused.
    let inside =
        acego(&["export", data.to_str().unwrap(), "--out", data.join("meta/export").to_str().unwrap()]);
    assert_eq!(inside.status.code(), Some(2));
    assert_eq!(common::file_count(&data), before);
}

#[test]
fn a_v21_dataset_exports_as_v30_and_as_v21() {
    let Some(shared) = common::shared("synthetic_bimanual_v21") else { return };
    let dir = tmp("export-v21");
    let data = dir.join("synthetic_bimanual_v21");
    common::copy_dir(&shared, &data);
    for format in ["v3.0", "v2.1"] {
        let out = dir.join(format);
        ok(&acego(&["export", data.to_str().unwrap(), "--out", out.to_str().unwrap(), "--format", format]));
        let exported = out.join("synthetic_bimanual_v21");
        let m =
            Mixture::open_folder(Arc::new(acego_loaders::bytes_source::LocalSource::new(&exported)), "", "x")
                .unwrap();
        let ds = m.sources[0].dataset.as_ref().unwrap();
        assert_eq!(ds.episodes.len(), 3);
        let src = open_path(&data).unwrap();
        let mut reader = FrameReader::new();
        for k in 0..3 {
            let (a, b) = (src.sources[0].load_episode(k).unwrap(), m.sources[0].load_episode(k).unwrap());
            same_rows(&b.columns, &a.columns, 0..a.meta.length, &format!("{format} episode {k}"));
            for n in [0, 7, a.meta.length - 1] {
                let x = reader.frame(&m.sources[0], &b, "observation.images.cam_high", n).unwrap().image.rgb;
                let y =
                    reader.frame(&src.sources[0], &a, "observation.images.cam_high", n).unwrap().image.rgb;
                assert!(x == y, "{format} episode {k} frame {n}");
            }
        }
        if format == "v3.0" {
            lerobot_frames(&exported);
        }
        // The folder's `robot_type` names no registered robot: the exported mixture leaves it
        // out rather than make every open of it say "not in [robots]".
        let mixture = open_path(&out.join("mixture.toml")).unwrap();
        assert_eq!(mixture.sources[0].config.robot, None);
        assert!(
            mixture.sources[0].notices.iter().all(|n| !n.contains("[robots]")),
            "{:?}",
            mixture.sources[0].notices
        );
    }
    // A misspelt `--source` is named as such (it said "no episode has one of the selected
    // verdicts"), and nothing is written.
    let out = dir.join("misspelt");
    let run = acego(&["export", data.to_str().unwrap(), "--out", out.to_str().unwrap(), "--source", "v21"]);
    assert_eq!(run.status.code(), Some(2));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("--source v21: no such source (sources: synthetic_bimanual_v21)"), "{err}");
    assert!(!out.exists(), "{err}");
}

/// The writer's `video` feature (the memory bench's datasets): the LeRobot library opens three
/// episodes that share the committed H.264 clip and decodes the frames acego-view decodes.
#[test]
fn a_written_video_dataset_loads_in_lerobot_with_our_frames() {
    use acego_loaders::lerobot::writer::{DatasetSpec, EpisodeRows, FeatureDef, FeatureKind, video_file};
    let dir = tmp("written-video").join("ds");
    let clip = concat!(env!("CARGO_MANIFEST_DIR"), "/../loaders/tests/data/h264_bframes.mp4");
    let camera = "observation.images.cam";
    let kind = FeatureKind::Video { height: 48, width: 64, codec: "h264" };
    let features = vec![
        FeatureDef::float("observation.state", 2),
        FeatureDef { name: camera.into(), kind, names: None },
    ];
    let episodes = (0..3)
        .map(|e| {
            let mut rows = EpisodeRows { task: "pick up the cube".into(), length: 10, ..Default::default() };
            rows.floats.insert("observation.state".into(), (0..20).map(|k| (e * 20 + k) as f32).collect());
            rows
        })
        .collect();
    let mut files = DatasetSpec { fps: 30.0, robot_type: "test".into(), features, episodes }.write().unwrap();
    files.push((video_file(camera), std::fs::read(clip).unwrap()));
    acego_loaders::output::write_tree_atomic(&dir, &files).unwrap();
    let m = open_path(&dir).unwrap();
    let mut reader = FrameReader::new();
    let mut ours: Vec<Vec<[f64; 3]>> = Vec::new();
    for k in 0..3 {
        let ep = m.sources[0].load_episode(k).unwrap();
        let mut means = Vec::new();
        for n in 0..10 {
            let rgb = reader.frame(&m.sources[0], &ep, camera, n).unwrap().image.rgb;
            // The clip's frame N has a flat top half of luma 20 + 7N (loaders/tests/data):
            // episode k's frame n is the clip's frame 10k + n.
            let top = rgb[2 * 64 * 3..20 * 64 * 3].iter().step_by(3).map(|v| f64::from(*v)).sum::<f64>()
                / (18.0 * 64.0);
            let want = f64::from(4 + 7 * (10 * k as u32 + n as u32)) * 255.0 / 219.0;
            assert!(
                (top - want).abs() < 3.0,
                "episode {k} frame {n}: top half {top}, the clip's frame {} is {want}",
                10 * k + n
            );
            means.push(channel_means(&rgb));
        }
        ours.push(means);
    }
    lerobot_decodes_our_frames(&dir, &ours);
}
