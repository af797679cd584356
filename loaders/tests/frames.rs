//! Camera frames and mixture opening on the LeRobot-written datasets and on broken copies.

mod common;

use std::path::Path;

use common::shared;
use std::sync::Arc;

use acego_loaders::bytes_source::LocalSource;
use acego_loaders::frames::{FrameReader, SharedIndexes};
use acego_loaders::mixture::Mixture;
use acego_loaders::{LoadError, MemorySource};

const CAM: &str = "observation.images.cam_high";

fn folder(name: &str) -> Option<Mixture> {
    Some(Mixture::open_folder(Arc::new(LocalSource::new(shared(name)?)), "", name).expect("opens"))
}

fn mean_abs_diff(a: &[u8], b: &[u8]) -> f64 {
    a.iter().zip(b).map(|(x, y)| f64::from(x.abs_diff(*y))).sum::<f64>() / a.len() as f64
}

#[test]
fn av1_frames_of_both_versions_decode_and_agree() {
    let (Some(v21), Some(v30)) = (folder("synthetic_bimanual_v21"), folder("synthetic_bimanual_v30")) else {
        return;
    };
    let mut frames100 = Vec::new();
    for m in [&v21, &v30] {
        let source = &m.sources[0];
        let ep = source.load_episode(1).unwrap();
        let mut reader = FrameReader::new();
        let f0 = reader.frame(source, &ep, CAM, 0).unwrap();
        let f100 = reader.frame(source, &ep, CAM, 100).unwrap();
        for f in [&f0, &f100] {
            assert_eq!((f.image.width, f.image.height, f.image.rgb.len()), (320, 240, 320 * 240 * 3));
        }
        assert!(mean_abs_diff(&f0.image.rgb, &f100.image.rgb) > 5.0, "frames 0 and 100 differ");
        // Frame 100 of episode 1 is at 100/30 s into the episode: +5 s in the shared v3.0 file.
        let from = ep.meta.videos[CAM].from_timestamp_s;
        assert!((f100.time_s - (from + 100.0 / 30.0)).abs() < 1e-3, "{}", f100.time_s);
        let sync = reader.sync(source, &ep, CAM).unwrap().expect("a video camera");
        assert_eq!(sync.offsets_s.len(), 157);
        assert!(sync.max_abs_offset_s < 1.0 / 60.0, "{}", sync.max_abs_offset_s);
        frames100.push(f100.image.rgb);
    }
    // The same content encoded twice (per-episode file vs shared file): close, not equal.
    assert!(mean_abs_diff(&frames100[0], &frames100[1]) < 5.0);
}

#[test]
fn a_folder_without_a_layout_still_opens_with_a_notice() {
    let Some(m) = folder("synthetic_bimanual_v30") else { return };
    let s = &m.sources[0];
    assert!(s.layout.is_none(), "joint-space actions match no layout");
    let notice = s.notices.join("\n");
    assert!(
        notice.contains("`layout`") && notice.contains("[source.camera]") && notice.contains("fx"),
        "{notice}"
    );
    let camera = s.camera.as_ref().expect("the camera is still known");
    assert_eq!((camera.key.as_str(), camera.image_size), (CAM, Some((320.0, 240.0))));
    let ep = s.load_episode(2).unwrap();
    assert!(ep.actions.is_none());
    assert_eq!(ep.columns.numeric("action").unwrap().1, 16, "raw columns are there");
}

fn memory_copy(dir: &Path) -> MemorySource {
    MemorySource::copy_tree(&LocalSource::new(dir), "").unwrap()
}

#[test]
fn missing_and_corrupt_videos_fail_only_their_episode() {
    let Some(dir) = shared("synthetic_bimanual_v21") else { return };
    let base = memory_copy(&dir);
    let ep1 = "videos/chunk-000/observation.images.cam_high/episode_000001.mp4";
    let mut missing = MemorySource::new();
    for (p, b) in base.files().filter(|(p, _)| *p != ep1) {
        missing.insert(p, b.to_vec());
    }
    let mut corrupt = base.clone();
    corrupt.insert(ep1, b"\0\0\0\x18ftypisom this is not a video".to_vec());
    for (files, needle) in [(missing, "not found"), (corrupt, "episode_000001.mp4")] {
        let m = Mixture::open_folder(Arc::new(files), "", "broken").unwrap();
        let s = &m.sources[0];
        let mut reader = FrameReader::new();
        let bad = s.load_episode(1).unwrap();
        let e = reader.frame(s, &bad, CAM, 0).unwrap_err().to_string();
        assert!(e.contains("episode_000001.mp4") && e.contains(needle), "{e}");
        let good = s.load_episode(0).unwrap();
        assert!(reader.frame(s, &good, CAM, 10).is_ok(), "other episodes still decode");
    }
}

#[test]
fn one_reader_keeps_equal_paths_of_two_datasets_apart() {
    let Some(dir) = shared("synthetic_bimanual_v21") else { return };
    let a = memory_copy(&dir);
    let mut b = a.clone();
    let ep1 = "videos/chunk-000/observation.images.cam_high/episode_000001.mp4";
    let ep2 = "videos/chunk-000/observation.images.cam_high/episode_000002.mp4";
    b.insert(ep1, a.files().find(|(p, _)| *p == ep2).unwrap().1.to_vec());
    let (ma, mb) = (
        Mixture::open_folder(Arc::new(a), "", "a").unwrap(),
        Mixture::open_folder(Arc::new(b), "", "b").unwrap(),
    );
    let (sa, sb) = (&ma.sources[0], &mb.sources[0]);
    let mut reader = FrameReader::new();
    let fa = reader.frame(sa, &sa.load_episode(1).unwrap(), CAM, 10).unwrap();
    let fb = reader.frame(sb, &sb.load_episode(1).unwrap(), CAM, 10).unwrap();
    assert_eq!(reader.open_streams(), 2);
    assert!(mean_abs_diff(&fa.image.rgb, &fb.image.rgb) > 5.0, "source b got source a's cached frame");
    let alone = FrameReader::new().frame(sb, &sb.load_episode(1).unwrap(), CAM, 10).unwrap();
    assert_eq!(fb, alone);
}

#[test]
fn readers_sharing_indexes_hold_one_index_per_file_while_they_read_it() {
    let Some(m) = folder("synthetic_bimanual_v30") else { return };
    let source = &m.sources[0];
    let indexes = SharedIndexes::default();
    let (mut a, mut b) = (FrameReader::sharing(&indexes), FrameReader::sharing(&indexes));
    let (ep0, ep2) = (source.load_episode(0).unwrap(), source.load_episode(2).unwrap());
    // Every episode's frames lie in one mp4: two readers, two streams, one index.
    let fa = a.frame(source, &ep0, CAM, 5).unwrap();
    let fb = b.frame(source, &ep2, CAM, 50).unwrap();
    assert_eq!((a.open_streams(), b.open_streams(), indexes.held()), (1, 1, 1));
    assert_eq!(b.sync(source, &ep2, CAM).unwrap(), FrameReader::new().sync(source, &ep2, CAM).unwrap());
    // Each stream decodes on its own: the frames are those a reader alone gets.
    assert_eq!(fa, FrameReader::new().frame(source, &ep0, CAM, 5).unwrap());
    assert_eq!(fb, FrameReader::new().frame(source, &ep2, CAM, 50).unwrap());
    drop(a);
    assert_eq!(indexes.held(), 1, "b still reads the file");
    drop(b);
    assert_eq!(indexes.held(), 0, "no reader left: the index is gone");
}

#[test]
fn mixture_keys_are_a_contract() {
    let parse = |text: &str| acego_loaders::config::MixtureConfig::parse("mix.toml", text);
    let source = "[[source]]\nname = \"a\"\nkind = \"robot\"\npath = \"a\"\n";
    assert!(parse(source).is_ok());
    for (text, key) in [
        (format!("{source}colour = \"red\"\n"), "colour"),
        (format!("{source}[source.camera]\nfx = 1.0\nfocal = 2.0\n"), "focal"),
        (format!("{source}[qc]\nspike_sigmaa = 3.0\n"), "spike_sigmaa"),
        (format!("{source}[qc.source.a]\nstatic_energyy = 1.0\n"), "static_energyy"),
        (format!("{source}[robots.r]\nurdf = \"r.urdf\"\nleft_hand = \"x\"\n"), "left_hand"),
        (format!("{source}[chunking]\ntarget = 2.0\n"), "target"),
        ("[mixture]\nname = \"x\"\n".to_owned(), "mixture"),
    ] {
        let e = parse(&text).unwrap_err();
        let (LoadError::File { file, message } | LoadError::Field { file, message, .. }) = &e else {
            panic!("{e:?}")
        };
        assert_eq!(file, "mix.toml");
        assert!(message.contains(key), "{key}: {message}");
    }
    let e = parse(&format!("{source}[qc.source.b]\nspike_sigma = 2.0\n")).unwrap_err().to_string();
    assert!(e.contains("qc.source.b") && e.contains("names no source"), "{e}");
    let c =
        parse(&format!("{source}[qc]\nspike_sigma = 2.5\n[qc.source.a]\nspike_fraction = 0.1\n")).unwrap();
    let t = c.thresholds_for("a");
    assert_eq!((t.spike_sigma, t.spike_fraction, t.duration_min_s), (2.5, 0.1, 4.0));
}

#[test]
fn absurd_values_are_refused_with_the_key_and_its_line() {
    let parse = |text: &str| acego_loaders::config::MixtureConfig::parse("mix.toml", text);
    let source = "[[source]]\nname = \"a\"\nkind = \"robot\"\npath = \"a\"\n";
    for (text, key, line, words) in [
        (format!("{source}[qc]\nspike_fraction = 0.7\n"), "qc.spike_fraction", 6, "valid range [0, 0.5]"),
        (format!("{source}[qc]\nstatic_energy = -1.0\n"), "qc.static_energy", 6, "valid range"),
        (format!("{source}[qc]\nspike_sigma = nan\n"), "qc.spike_sigma", 6, "not a finite number"),
        (
            format!("{source}[qc]\nduration_min_s = 40.0\n"),
            "qc.duration_min_s",
            6,
            "larger than duration_max_s",
        ),
        (
            format!("{source}[qc.source.a]\nprojection_min_fraction = 2.0\n"),
            "qc.source.a.projection_min_fraction",
            6,
            "in force for source `a`",
        ),
        (format!("{source}[qc]\ndupe = 1\n[qc.source.a]\n"), "`qc.dupe`", 6, "unknown field"),
        // The threshold tables' own errors at the key's line, in the table that holds it (they
        // were reported at the `[qc]` header, as `qc` or `qc.source`).
        (
            format!("{source}[qc]\nspike_sigma = 3.0\n\n[qc.source.a]\nduration_min_s = 2.0\nstatik = 3\n"),
            "`qc.source.a.statik`",
            10,
            "unknown field `statik`",
        ),
        (format!("{source}[qc]\n\nspike_sigma = \"x\"\n"), "`qc.spike_sigma`", 7, "expected a number"),
        // The same key valid in [qc] and mistyped in a source's table: the source's line.
        (
            format!("{source}[qc]\nspike_sigma = 3.0\n[qc.source.a]\nspike_sigma = \"x\"\n"),
            "`qc.source.a.spike_sigma`",
            8,
            "expected a number",
        ),
        (format!("{source}weight = -0.5\n"), "source.0.weight", 5, "valid range"),
        (source.replace("name = \"a\"", "name = \"a b/c\""), "source.0.name", 2, "\"a b/c\" cannot name"),
        (source.replace("name = \"a\"", "name = \"..\""), "source.0.name", 2, "\"..\" cannot name"),
        (source.replace("name = \"a\"", "name = \"\""), "source.0.name", 2, "\"\" cannot name"),
        (format!("{source}\n[chunking]\ntarget_s = 1e308\n"), "chunking.target_s", 7, "valid range"),
        (format!("{source}[chunking]\nphase_buckets = 0\n"), "chunking.phase_buckets", 6, "valid range"),
        (format!("{source}[reliability]\nw_min = 1.5\n"), "reliability.w_min", 6, "valid range"),
        (format!("{source}[source.hand]\ntau_grip_m = 0.02\n"), "tau_grip_m", 0, "gripper_spread_min_m"),
    ] {
        let e = parse(&text).unwrap_err().to_string();
        assert!(e.starts_with("mix.toml"), "{e}");
        assert!(e.contains(key), "{key}: {e}");
        assert!(e.contains(words), "{words}: {e}");
        if line > 0 {
            assert!(e.contains(&format!("(line {line})")), "line {line}: {e}");
        }
    }
    // An optional threshold turned off for one source only.
    let c = parse(&format!(
        "{source}[qc]\nbimanual_speed_correlation_min = 0.3\n[qc.source.a]\nbimanual_speed_correlation_min = \"off\"\n"
    ))
    .unwrap();
    assert_eq!(c.qc.global.bimanual_speed_correlation_min, Some(0.3));
    assert_eq!(c.thresholds_for("a").bimanual_speed_correlation_min, None);
}

/// The notices of the first source of a mixture TOML `text`, written as `FOLDER/mix.toml`.
fn first_source_notices(folder: &str, text: &str) -> Vec<String> {
    let at = Path::new(env!("CARGO_TARGET_TMPDIR")).join(folder);
    std::fs::create_dir_all(&at).unwrap();
    std::fs::write(at.join("mix.toml"), text).unwrap();
    acego_loaders::mixture::open_path(&at.join("mix.toml")).unwrap().sources.swap_remove(0).notices
}

/// A `camera.key` the dataset lacks is a notice that lists the cameras it has, so a typo is
/// seen before the projection rule rejects every episode for it.
#[test]
fn a_misspelt_camera_key_names_the_cameras_there_are() {
    let Some(dir) = shared("synthetic_bimanual_v30") else { return };
    let text = format!(
        "[[source]]\nname = \"v30\"\nkind = \"robot\"\npath = \"{}\"\n[source.camera]\nkey = \"observation.images.cam_hgh\"\n",
        dir.display()
    );
    let notice = first_source_notices("camera-typo", &text).join("\n");
    assert!(
        notice.contains(&format!(
            "camera.key `observation.images.cam_hgh` is not a camera feature of the dataset (its cameras: {CAM})"
        )),
        "{notice}"
    );
}

/// A layout whose columns the dataset lacks is one notice naming them and the features there
/// are, instead of only the same "column not found" for every episode; a layout that finds
/// its columns says nothing of the kind.
#[test]
fn a_layout_the_dataset_cannot_feed_names_what_it_lacks() {
    let Some(dir) = shared("synthetic_bimanual_v30") else { return };
    let source = format!("[[source]]\nname = \"v30\"\nkind = \"robot\"\npath = \"{}\"\n", dir.display());
    for (extra, lacks) in [
        ("layout = \"eef_cam\"\n", "`action.left_eef_pos_cam` or `action.right_eef_pos_cam`"),
        ("layout = \"ace16\"\n[source.columns]\naction = \"act\"\n", "`act`"),
        ("layout = \"eef_pose\"\n[source.columns]\nleft_position = \"action\"\n", "`action.left_eef_quat`"),
    ] {
        let notice = first_source_notices("layout-lacks", &format!("{source}{extra}")).join("\n");
        assert!(
            notice.contains(&format!("reads {lacks}, which the dataset does not have")),
            "{extra}: {notice}"
        );
        assert!(notice.contains("(its features: action, observation.state), so every episode"), "{notice}");
    }
    let notices = first_source_notices("layout-lacks", &format!("{source}layout = \"ace16\"\n"));
    assert!(notices.iter().all(|n| !n.contains("does not have")), "{notices:?}");
}

/// A relative `path` climbing out of the mixture's folder is refused with the way out (it said
/// "`/../x`: escapes the dataset root").
#[test]
fn a_path_above_the_mixture_names_the_absolute_way() {
    let at = Path::new(env!("CARGO_TARGET_TMPDIR")).join("path-above/configs");
    std::fs::create_dir_all(&at).unwrap();
    let toml = at.join("mix.toml");
    std::fs::write(&toml, "[[source]]\nname = \"v30\"\nkind = \"robot\"\npath = \"../data/v30\"\n").unwrap();
    let m = acego_loaders::mixture::open_path(&toml).unwrap();
    let e = m.sources[0].dataset.as_ref().unwrap_err().to_string();
    assert!(
        e.contains(
            "`source.0.path`: `../data/v30` climbs out of the mixture's folder; give an absolute path"
        ),
        "{e}"
    );
}
