//! `acego-view export-rrd`: the file is read back with re_log_encoding (the SDK's own
//! decoder); entity paths, frame counts and values match the source. When the Rerun CLI is
//! installed (`pip install rerun-sdk==0.36.3`), `rerun rrd verify` must accept the file.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

use re_sdk::log::{Chunk, LogMsg};

use common::acego;

/// Every chunk of the file.
fn chunks(path: &Path) -> Vec<Chunk> {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    re_log_encoding::Decoder::<LogMsg>::decode_eager(file)
        .expect("an .rrd file")
        .filter_map(|msg| match msg.expect("decodes") {
            LogMsg::ArrowMsg(_, arrow) => Some(Chunk::from_arrow_msg(&arrow).unwrap()),
            _ => None,
        })
        .collect()
}

/// Entity path → total rows.
fn read_back(path: &Path) -> BTreeMap<String, usize> {
    let mut rows = BTreeMap::new();
    for chunk in chunks(path) {
        *rows.entry(chunk.entity_path().to_string()).or_insert(0) += chunk.num_rows();
    }
    rows
}

/// Every scalar logged at `entity`.
fn scalars(path: &Path, entity: &str) -> Vec<f64> {
    let id = re_sdk_types::archetypes::Scalars::descriptor_scalars().component;
    chunks(path)
        .iter()
        .filter(|c| c.entity_path().to_string() == entity)
        .flat_map(|c| {
            c.iter_component::<re_sdk_types::components::Scalar>(id)
                .flat_map(|s| s.iter().map(|x| x.0.0).collect::<Vec<_>>())
                .collect::<Vec<_>>()
        })
        .collect()
}

/// `rerun rrd verify` and `rerun rrd stats` accept the file (when the Rerun CLI is installed).
fn rerun_verify(path: &Path) {
    for cmd in ["verify", "stats"] {
        match Command::new("rerun").args(["rrd", cmd]).arg(path).output() {
            Ok(out) => {
                assert!(out.status.success(), "rerun rrd {cmd}: {}", String::from_utf8_lossy(&out.stderr));
            }
            Err(_) => {
                common::skip(&format!(
                    "`rerun rrd {cmd}` cannot run: the Rerun CLI is not installed (pip install rerun-sdk==0.36.3)"
                ));
            }
        }
    }
}

#[test]
fn demo_export_reads_back() {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("demo.rrd");
    let run =
        acego(&["export-rrd", "--out", out.to_str().unwrap(), "--source", "ego_demo", "--episodes", "7"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let rows = read_back(&out);
    let base = "/ego_demo/episode_000007";
    let paths: BTreeSet<&str> = rows.keys().map(String::as_str).collect();
    for p in [
        "/qc",
        "/camera",
        "/camera/image",
        "/camera/image/ee",
        "/trajectory/left",
        "/ee",
        "/action/left.pos.x",
        "/reliability/right.pos.z",
    ] {
        assert!(paths.contains(format!("{base}{p}").as_str()), "{base}{p} in {paths:?}");
    }
    // The spike episode is 6 s at 30 fps: one image and one scalar per frame.
    assert_eq!(rows[&format!("{base}/camera/image")], 180);
    assert_eq!(rows[&format!("{base}/action/left.pos.x")], 180);
    assert!(!paths.iter().any(|p| p.contains("episode_000006")), "only the requested episode");
    // The values are the episode's unified actions.
    let (_, files) = acego_loaders::demo::in_memory().unwrap();
    let m = acego_loaders::mixture::Mixture::open_config(std::sync::Arc::new(files), "mixture.toml").unwrap();
    let actions = m.source("ego_demo").unwrap().load_episode(7).unwrap().actions.unwrap().actions;
    let mut want: Vec<f64> = actions.iter().map(|a| a.0[0]).collect();
    let mut got = scalars(&out, &format!("{base}/action/left.pos.x"));
    want.sort_by(f64::total_cmp);
    got.sort_by(f64::total_cmp);
    assert_eq!(got, want);
    rerun_verify(&out);
}

#[test]
fn robot_links_are_posed_and_meshed() {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("robot.rrd");
    let run =
        acego(&["export-rrd", "--out", out.to_str().unwrap(), "--source", "robot_demo", "--episodes", "0"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let rows = read_back(&out);
    let base = "/robot_demo/episode_000000/robot";
    // A transform per frame (120) for each link, and static meshes for its visuals.
    assert_eq!(rows[&format!("{base}/left_hand_link")], 120);
    assert!(
        rows.keys().any(|k| k.starts_with(&format!("{base}/left_forearm_link/visual_"))),
        "{:?}",
        rows.keys().collect::<Vec<_>>()
    );
    rerun_verify(&out);
}

#[test]
fn lerobot_export_reads_back() {
    let Some(dir) = common::shared("synthetic_bimanual_v21") else { return };
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lerobot.rrd");
    let run =
        acego(&["export-rrd", dir.to_str().unwrap(), "--out", out.to_str().unwrap(), "--episodes", "1"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let rows = read_back(&out);
    // Episode 1 has 157 frames of AV1 video: a frame reference per row, the mp4 once.
    assert_eq!(rows["/synthetic_bimanual_v21/episode_000001/camera/image"], 157);
    let asset = "/synthetic_bimanual_v21/videos/chunk-000/observation.images.cam_high/episode_000001.mp4";
    assert_eq!(rows[asset], 1);
    assert!(!rows.keys().any(|k| k.contains("episode_000000")), "only the requested episode");
    assert!(rows.contains_key("/synthetic_bimanual_v21/episode_000001/qc"));
    rerun_verify(&out);
}

/// Every value of one component at `entity`, row by row.
fn components<C: re_sdk_types::Component + Clone>(
    path: &Path,
    entity: &str,
    id: re_sdk_types::ComponentIdentifier,
) -> Vec<C> {
    chunks(path)
        .iter()
        .filter(|c| c.entity_path().to_string() == entity)
        .flat_map(|c| c.iter_component::<C>(id).flat_map(|v| v.to_vec()).collect::<Vec<_>>())
        .collect()
}

#[test]
fn videos_stay_encoded_once_per_file() {
    use re_sdk_types::archetypes::{AssetVideo, VideoFrameReference};
    use re_sdk_types::components::{Blob, EntityPath, VideoTimestamp};
    let Some(v30) = common::shared("synthetic_bimanual_v30") else { return };
    let shared = v30.parent().unwrap().canonicalize().unwrap();
    // Both LeRobot datasets by absolute path, from a mixture file elsewhere.
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("rrd-video");
    std::fs::create_dir_all(&dir).unwrap();
    let mut toml = String::new();
    for v in ["v21", "v30"] {
        let root = shared.join(format!("synthetic_bimanual_{v}"));
        toml += &format!(
            "[[source]]\nname = \"{v}\"\nkind = \"robot\"\npath = {:?}\n\n",
            root.display().to_string()
        );
    }
    std::fs::write(dir.join("mix.toml"), toml).unwrap();
    let out = dir.join("mix.rrd");
    let run = acego(&["export-rrd", dir.join("mix.toml").to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(String::from_utf8_lossy(&run.stderr).contains("exported 6 episodes"));

    // The size: the mp4 bytes plus a little (measured 1.02 on these 6 episodes).
    let mut video_bytes = 0;
    for v in ["v21", "v30"] {
        common::walk(&shared.join(format!("synthetic_bimanual_{v}/videos")), &mut |p| {
            video_bytes += std::fs::metadata(p).unwrap().len();
        });
    }
    let size = std::fs::metadata(&out).unwrap().len();
    let ratio = size as f64 / video_bytes as f64;
    println!("rrd {size} bytes for {video_bytes} bytes of mp4: ratio {ratio:.3}");
    assert!((1.0..1.1).contains(&ratio), "ratio {ratio}");

    // The shared v3.0 file is logged once, byte for byte.
    let rows = read_back(&out);
    let file = "videos/observation.images.cam_high/chunk-000/file-000.mp4";
    let asset = format!("/v30/{file}");
    assert_eq!(rows.keys().filter(|k| k.starts_with("/v30/videos/")).count(), 1, "{rows:?}");
    let blobs: Vec<Blob> = components(&out, &asset, AssetVideo::descriptor_blob().component);
    let original = std::fs::read(shared.join("synthetic_bimanual_v30").join(file)).unwrap();
    assert_eq!(blobs.len(), 1);
    assert_eq!(blobs[0].0.0.as_ref(), original.as_slice());

    // Episode 1 starts 5 s into the file: its rows reference the frames at 5 + k/30 s.
    let image = "/v30/episode_000001/camera/image";
    let stamps: Vec<VideoTimestamp> =
        components(&out, image, VideoFrameReference::descriptor_timestamp().component);
    assert_eq!(stamps.len(), 157);
    let mut got: Vec<i64> = stamps.iter().map(|t| t.0.0).collect();
    got.sort_unstable();
    for (k, ns) in got.iter().enumerate() {
        let want = ((5.0 + k as f64 / 30.0) * 1e9).round() as i64;
        assert!((ns - want).abs() < 1_000, "row {k}: {ns} ns, want {want}");
    }
    let refs: Vec<EntityPath> =
        components(&out, image, VideoFrameReference::descriptor_video_reference().component);
    let names: BTreeSet<&str> = refs.iter().map(|r| r.0.0.as_str().trim_start_matches('/')).collect();
    assert_eq!((refs.len(), names), (157, BTreeSet::from([&asset[1..]])));
    rerun_verify(&out);
}

#[test]
fn an_unreadable_episode_is_skipped_with_a_warning() {
    let Some(src) = common::shared("synthetic_bimanual_v21") else { return };
    let copy = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("rrd-broken/synthetic_bimanual_v21");
    std::fs::remove_dir_all(&copy).ok();
    common::copy_dir(&src, &copy);
    let broken = copy.join("data/chunk-000/episode_000001.parquet");
    let bytes = std::fs::read(&broken).unwrap();
    std::fs::write(&broken, &bytes[..bytes.len() / 3]).unwrap();
    let out = copy.with_extension("rrd");
    let run = acego(&["export-rrd", copy.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.contains("skipping synthetic_bimanual_v21 episode 1") && err.contains("episode_000001.parquet"),
        "{err}"
    );
    let rows = read_back(&out);
    assert!(rows.contains_key("/synthetic_bimanual_v21/episode_000000/qc"));
    assert!(rows.contains_key("/synthetic_bimanual_v21/episode_000002/qc"));
    assert!(!rows.keys().any(|k| k.contains("episode_000001")));
    assert!(!out.with_extension("rrd.partial").exists(), "written atomically");
    // Nothing to export is an error that leaves no file: a misspelt source (before any scan),
    // episodes that match nothing, and a selection that could not be read.
    let none = copy.with_extension("none.rrd");
    let only = |extra: &[&str]| {
        let mut args = vec!["export-rrd", copy.to_str().unwrap(), "--out", none.to_str().unwrap()];
        args.extend(extra);
        let run = acego(&args);
        assert_eq!(run.status.code(), Some(2), "{extra:?}");
        assert!(!none.exists(), "{extra:?} left a file");
        String::from_utf8_lossy(&run.stderr).into_owned()
    };
    let err = only(&["--source", "synthetic_bimanual"]);
    assert!(
        err.contains("--source synthetic_bimanual: no such source (sources: synthetic_bimanual_v21)"),
        "{err}"
    );
    let err = only(&["--episodes", "7,9"]);
    assert!(err.contains("no episode matches --source/--episodes; nothing exported"), "{err}");
    let err = only(&["--episodes", "1"]);
    assert!(err.contains("none of the 1 selected episodes could be read; nothing exported"), "{err}");
    // `--episodes` takes report's grammar: a source's ranges, checked before the scan.
    let err = only(&["--episodes", "synthetic_bimanual_v21:1-x"]);
    assert!(err.contains("`synthetic_bimanual_v21:1-x` is not I,J-K or SOURCE:I,J-K"), "{err}");
    let err = only(&["--episodes", "v21:0"]);
    assert!(
        err.contains("--episodes v21:0: `v21`: no such source (sources: synthetic_bimanual_v21)"),
        "{err}"
    );
    let picked = copy.with_extension("picked.rrd");
    let run = acego(&[
        "export-rrd",
        copy.to_str().unwrap(),
        "--out",
        picked.to_str().unwrap(),
        "--episodes",
        "synthetic_bimanual_v21:0-2",
    ]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(String::from_utf8_lossy(&run.stderr).contains("exported 2 episodes"));
    let rows = read_back(&picked);
    assert!(rows.contains_key("/synthetic_bimanual_v21/episode_000000/qc"));
    assert!(rows.contains_key("/synthetic_bimanual_v21/episode_000002/qc"));
}
