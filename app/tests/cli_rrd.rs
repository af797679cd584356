//! `acego-view export-rrd`: the file is read back with re_log_encoding (the SDK's own
//! decoder); entity paths, frame counts and values match the source. When the Rerun CLI is
//! installed (`pip install rerun-sdk==0.36.3`), `rerun rrd verify` must accept the file.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

use re_sdk::log::{Chunk, LogMsg};

fn acego(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_acego-view"))
        .args(args)
        .env("ACEGO_VIEW_CACHE", concat!(env!("CARGO_TARGET_TMPDIR"), "/acego-cache"))
        .output()
        .unwrap()
}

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
            Err(_) => eprintln!(
                "skipping `rerun rrd {cmd}`: the Rerun CLI is not installed (pip install rerun-sdk==0.36.3)"
            ),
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
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/data/lerobot/synthetic_bimanual_v21");
    if !Path::new(dir).exists() {
        eprintln!("skipping: {dir} is absent");
        return;
    }
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lerobot.rrd");
    let run = acego(&["export-rrd", dir, "--out", out.to_str().unwrap(), "--episodes", "1"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let rows = read_back(&out);
    // Episode 1 has 157 frames of AV1 video, decoded and logged as RGB.
    assert_eq!(rows["/synthetic_bimanual_v21/episode_000001/camera/image"], 157);
    assert!(rows.contains_key("/synthetic_bimanual_v21/episode_000001/qc"));
    rerun_verify(&out);
}

#[test]
fn an_unreadable_episode_is_skipped_with_a_warning() {
    let src =
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/data/lerobot/synthetic_bimanual_v21"));
    if !src.exists() {
        eprintln!("skipping: {} is absent", src.display());
        return;
    }
    let copy = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("rrd-broken/synthetic_bimanual_v21");
    let _ = std::fs::remove_dir_all(&copy);
    common::copy_dir(src, &copy);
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
}
