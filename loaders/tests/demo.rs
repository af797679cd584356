//! The demo mixture: written, re-read through the same loaders, and compared with what the
//! generator intended.

use std::sync::{Arc, OnceLock};

use acego_core::action::{ACTION_DIM, Arm};
use acego_loaders::MemorySource;
use acego_loaders::config::{LayoutName, SourceKind};
use acego_loaders::demo::{self, DEFECTS};
use acego_loaders::mixture::Mixture;

/// The defects the demo promises, written out independently of `demo::DEFECTS`.
const PROMISED: [(&str, usize, &str); 11] = [
    ("ego_demo", 3, "duration"),
    ("ego_demo", 4, "duration"),
    ("ego_demo", 5, "complete.finite"),
    ("ego_demo", 6, "static"),
    ("ego_demo", 7, "spike"),
    ("ego_demo", 8, "bimanual"),
    ("ego_demo", 9, "projection"),
    ("ego_demo", 10, "gripper_degenerate"),
    ("ego_demo", 11, "caption"),
    ("robot_demo", 2, "complete.quat"),
    ("robot_demo", 3, "complete.contiguous"),
];

/// Generated once for both tests (rendering ~3,000 frames takes a while in debug builds).
fn demo_files() -> &'static (demo::Demo, MemorySource) {
    static DEMO: OnceLock<(demo::Demo, MemorySource)> = OnceLock::new();
    DEMO.get_or_init(|| demo::in_memory().expect("demo builds"))
}

fn same(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || (a - b).abs() <= 1e-5
}

#[test]
fn demo_round_trips_through_the_loaders() {
    let (built, files) = demo_files();
    assert_eq!(DEFECTS, PROMISED);
    let toml =
        String::from_utf8(files.files().find(|(p, _)| *p == "mixture.toml").unwrap().1.to_vec()).unwrap();
    for (source, episode, rule) in PROMISED {
        let line = format!("#   {source} episode {episode:>2}: ");
        let listed =
            toml.lines().find(|l| l.starts_with(&line)).unwrap_or_else(|| panic!("{line} not in the TOML"));
        assert!(listed.ends_with(&format!("caught by `{rule}`")), "{listed}");
    }
    assert_eq!(toml.lines().filter(|l| l.contains("clean, kept")).count(), 4 + 2);

    let mixture = Mixture::open_config(Arc::new(files.clone()), "mixture.toml").expect("demo mixture opens");
    assert_eq!(mixture.sources.len(), 2);
    let human = mixture.source("ego_demo").unwrap();
    let robot = mixture.source("robot_demo").unwrap();
    assert_eq!((human.kind(), robot.kind()), (SourceKind::HumanVideo, SourceKind::Robot));
    assert_eq!(human.layout.as_ref().unwrap().name, LayoutName::HandPose);
    assert_eq!(robot.layout.as_ref().unwrap().name, LayoutName::EefCam);
    assert!(human.notices.is_empty() && robot.notices.is_empty(), "{:?} {:?}", human.notices, robot.notices);
    assert_eq!(human.dataset.as_ref().unwrap().episodes.len(), 13);
    assert_eq!(robot.dataset.as_ref().unwrap().episodes.len(), 4);
    assert_eq!(human.dataset.as_ref().unwrap().fps(), 30.0);
    assert_eq!(robot.dataset.as_ref().unwrap().fps(), 20.0);
    assert!(mixture.registry.lookup("Demo-Bimanual").is_some());

    for ep in &built.episodes {
        let source = mixture.source(ep.source).unwrap();
        let loaded = source
            .load_episode(ep.episode_index)
            .unwrap_or_else(|e| panic!("{} {}: {e}", ep.source, ep.name));
        let actions = loaded.actions.expect("layout converts");
        // The generator's intent includes the gripper fix-up, applied under the default τ_grip.
        let derived = acego_core::qc::derive_episode(
            &acego_core::qc::EpisodeActionsRef {
                actions: &actions.actions,
                observed: Some(&actions.observed),
                camera: loaded.camera.as_ref(),
                gripper_spread_m: actions.gripper_spread_m,
                neutral_gripper: 0.5,
            },
            &acego_core::qc::QcThresholds::default(),
            None,
            &Default::default(),
        );
        assert_eq!(
            derived.fixed_up.contains(&true),
            ep.expected_rule == Some("gripper_degenerate"),
            "{}",
            ep.name
        );
        assert_eq!(actions.actions.len(), ep.intended.len(), "{}", ep.name);
        for (t, (got, want)) in derived.actions.iter().zip(&ep.intended).enumerate() {
            for j in 0..ACTION_DIM {
                assert!(
                    same(got.0[j], want.0[j]),
                    "{} {} t={t} channel {j}: {} vs {}",
                    ep.source,
                    ep.name,
                    got.0[j],
                    want.0[j]
                );
            }
        }
        let camera = loaded.camera.expect("both demo sources have intrinsics");
        assert_eq!((camera.intrinsics.width, camera.intrinsics.height), (320.0, 240.0));
        if ep.expected_rule.is_none() {
            // Clean episodes: every active wrist projects inside the image.
            for a in &actions.actions {
                for arm in Arm::BOTH {
                    if let Some(p) = a.active_position(arm) {
                        assert!(
                            camera.project(p).valid,
                            "{} {}: {arm:?} at {p} projects outside",
                            ep.source,
                            ep.name
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn demo_frames_show_the_hands_where_they_project() {
    let (_, files) = demo_files();
    let mixture = Mixture::open_config(Arc::new(files.clone()), "mixture.toml").unwrap();
    let human = mixture.source("ego_demo").unwrap();
    let ep = human.load_episode(0).unwrap();
    let Some(acego_loaders::columns::Column::Image { bytes }) = ep.columns.get(demo::HUMAN_CAMERA) else {
        panic!("image column")
    };
    let frame = image::load_from_memory(bytes[10].as_ref().unwrap()).unwrap().to_rgb8();
    assert_eq!(frame.dimensions(), (320, 240));
    let camera = ep.camera.unwrap();
    let a = &ep.actions.unwrap().actions[10];
    for arm in Arm::BOTH {
        let p = camera.project(a.position(arm));
        let px = frame.get_pixel(p.u as u32, p.v as u32).0;
        // Skin tone at the wrist: red channel well above blue.
        assert!(
            px[0] > 150 && i32::from(px[0]) - i32::from(px[2]) > 50,
            "{arm:?} wrist pixel {px:?} at ({}, {})",
            p.u,
            p.v
        );
    }
}
