//! The five layouts through the loaders: small LeRobot v3.0 datasets written with the
//! project's writer, opened bare (auto-detection) or through a mixture TOML.

use std::sync::Arc;

use acego_core::action::Arm;
use acego_core::rotation::{EulerConvention, QuatOrder, matrix_from_quat, rot6d_from_matrix};
use acego_loaders::MemorySource;
use acego_loaders::config::LayoutName;
use acego_loaders::lerobot::writer::{DatasetSpec, EpisodeRows, FeatureDef, FeatureKind};
use acego_loaders::mixture::Mixture;
use nalgebra::{Matrix3, Vector3};

fn dataset(
    features: Vec<(&str, usize, Option<Vec<&str>>)>,
    rows: &[(&str, Vec<f32>)],
    len: usize,
) -> DatasetSpec {
    let features = features
        .into_iter()
        .map(|(name, w, names)| FeatureDef {
            name: name.into(),
            kind: FeatureKind::Float32(w),
            names: names.map(|n| n.into_iter().map(str::to_owned).collect()),
        })
        .collect();
    let floats = rows.iter().map(|(k, v)| ((*k).to_owned(), v.clone())).collect();
    DatasetSpec {
        fps: 10.0,
        robot_type: "test".into(),
        features,
        episodes: vec![EpisodeRows {
            task: "pick up the cube".into(),
            length: len,
            floats,
            ..Default::default()
        }],
    }
}

fn files(root: &str, spec: &DatasetSpec, extra: &[(&str, &str)]) -> MemorySource {
    let mut m = MemorySource::new();
    for (p, b) in spec.write().unwrap() {
        m.insert(&format!("{root}{p}"), b);
    }
    for (p, text) in extra {
        m.insert(p, text.as_bytes().to_vec());
    }
    m
}

#[test]
fn ace16_is_detected_from_names_and_converts_euler() {
    let names = ["x", "y", "z", "ex", "ey", "ez", "g", "active"];
    let all: Vec<String> =
        ["left", "right"].iter().flat_map(|h| names.iter().map(move |n| format!("{h}_{n}"))).collect();
    let row: Vec<f32> =
        vec![0.1, 0.2, 0.5, 0.3, -0.5, 1.2, 0.25, 1.0, -0.1, 0.0, 0.6, 0.0, 0.0, 0.0, 0.75, 0.0];
    let spec = dataset(
        vec![("action", 16, Some(all.iter().map(String::as_str).collect()))],
        &[("action", row.repeat(3))],
        3,
    );
    let m = Mixture::open_folder(Arc::new(files("", &spec, &[])), "", "ace").unwrap();
    let s = &m.sources[0];
    assert_eq!(s.layout.as_ref().unwrap().name, LayoutName::Ace16);
    let a = s.load_episode(0).unwrap().actions.unwrap().actions;
    let want = rot6d_from_matrix(&EulerConvention::default().to_matrix([
        f64::from(0.3f32),
        f64::from(-0.5f32),
        f64::from(1.2f32),
    ]));
    for (g, w) in a[1].rot6d(Arm::Left).iter().zip(want) {
        assert!((g - w).abs() < 1e-12);
    }
    assert!(a[2].is_active(Arm::Left) && !a[2].is_active(Arm::Right));
}

#[test]
fn arx20_is_detected_and_sliced() {
    let row: Vec<f32> = (0..20).map(|i| i as f32 / 10.0).collect();
    let spec = dataset(vec![("actions", 20, None)], &[("actions", row.repeat(2))], 2);
    let m = Mixture::open_folder(Arc::new(files("", &spec, &[])), "", "arx").unwrap();
    assert_eq!(m.sources[0].layout.as_ref().unwrap().name, LayoutName::Arx20);
    let a = m.sources[0].load_episode(0).unwrap().actions.unwrap().actions;
    assert!((a[0].position(Arm::Right) - Vector3::new(1.0, 1.1, 1.2)).norm() < 1e-6);
    assert!((a[0].gripper(Arm::Right) - 1.9).abs() < 1e-6);
}

#[test]
fn eef_pose_applies_the_configured_extrinsic_and_gripper_map() {
    let q = [0.1f32, -0.2, 0.3, 0.9];
    let spec = dataset(
        vec![
            ("action.left_eef_pos", 3, None),
            ("action.left_eef_quat", 4, None),
            ("action.left_gripper", 1, None),
        ],
        &[
            ("action.left_eef_pos", [0.3f32, 0.1, 0.2].repeat(2)),
            ("action.left_eef_quat", q.repeat(2)),
            ("action.left_gripper", vec![0.02, 0.06]),
        ],
        2,
    );
    let toml = r#"
[[source]]
name = "arm"
kind = "robot"
path = "arm"
layout = "eef_pose"
orientation = "quat_xyzw"
gripper = { closed = 0.08, open = 0.0 }
[source.extrinsic]
rpy = [0.2, -0.4, 0.9]
translation = [0.1, -0.2, 0.8]
[source.camera]
fx = 100.0
fy = 100.0
cx = 50.0
cy = 50.0
width = 100.0
height = 100.0
"#;
    let m = Mixture::open_config(Arc::new(files("arm/", &spec, &[("mixture.toml", toml)])), "mixture.toml")
        .unwrap();
    let ep = m.sources[0].load_episode(0).unwrap();
    let acts = ep.actions.unwrap();
    let r_cs: Matrix3<f64> = EulerConvention::default().to_matrix([0.2, -0.4, 0.9]);
    let p = r_cs * Vector3::new(f64::from(0.3f32), f64::from(0.1f32), f64::from(0.2f32))
        + Vector3::new(0.1, -0.2, 0.8);
    assert!((acts.actions[0].position(Arm::Left) - p).norm() < 1e-12);
    let r = r_cs * matrix_from_quat(q.map(f64::from), QuatOrder::Xyzw).unwrap();
    for (g, w) in acts.actions[0].rot6d(Arm::Left).iter().zip(rot6d_from_matrix(&r)) {
        assert!((g - w).abs() < 1e-9);
    }
    assert!(!acts.actions[0].is_active(Arm::Right), "a single-arm robot");
    // closed 0.08 → 0, open 0.0 → 1: raw 0.02 is 75% open, 0.06 is 25%.
    assert!((acts.actions[0].gripper(Arm::Left) - 0.75).abs() < 1e-6);
    assert!((acts.actions[1].gripper(Arm::Left) - 0.25).abs() < 1e-6);
    let norm = (q.iter().map(|c| f64::from(*c).powi(2)).sum::<f64>()).sqrt();
    assert!((acts.quat_norm_error.unwrap()[0][0] - (norm - 1.0).abs()).abs() < 1e-6);
    assert_eq!(ep.camera.unwrap().intrinsics.width, 100.0);
}

#[test]
fn column_names_can_be_overridden_and_unknown_roles_are_named() {
    let spec = dataset(
        vec![("obs.left_xyz", 3, None), ("obs.left_r6", 6, None)],
        &[("obs.left_xyz", vec![0.0, 0.0, 1.0]), ("obs.left_r6", vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0])],
        1,
    );
    let toml = |role: &str| {
        format!(
            "[[source]]\nname = \"a\"\nkind = \"robot\"\npath = \"a\"\nlayout = \"eef_cam\"\n[source.columns]\n{role} = \"obs.left_xyz\"\nleft_rot6d = \"obs.left_r6\"\n"
        )
    };
    let ok =
        Mixture::open_config(Arc::new(files("a/", &spec, &[("m.toml", &toml("left_position"))])), "m.toml")
            .unwrap();
    let a = ok.sources[0].load_episode(0).unwrap().actions.unwrap().actions;
    assert_eq!(a[0].position(Arm::Left), Vector3::new(0.0, 0.0, 1.0));
    assert_eq!(a[0].gripper(Arm::Left), 1.0, "no gripper column: open");
    let bad = Mixture::open_config(Arc::new(files("a/", &spec, &[("m.toml", &toml("left_pos"))])), "m.toml")
        .unwrap();
    let notice = bad.sources[0].notices.join(" ");
    assert!(notice.contains("columns.left_pos") && notice.contains("left_position"), "{notice}");
}
