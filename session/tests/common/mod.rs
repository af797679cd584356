//! Mixtures the session tests share: the demo, and the demo plus a robot source stored in an
//! OpenGL camera frame (the demo robot's actions with y and z negated, rot6d turned alike).
#![allow(dead_code)]

use std::sync::{Arc, OnceLock};

use acego_core::action::Arm;
use acego_core::qc::StatsTable;
use acego_loaders::MemorySource;
use acego_loaders::lerobot::writer::{DatasetSpec, EpisodeRows, FeatureDef};
use acego_loaders::mixture::Mixture;
use acego_loaders::scan::{ScanOptions, scan};
use acego_session::Session;

pub fn demo_files() -> &'static MemorySource {
    static FILES: OnceLock<MemorySource> = OnceLock::new();
    FILES.get_or_init(|| acego_loaders::demo::in_memory().expect("demo builds").1)
}

/// The `[[source]]` of the OpenGL robot (intrinsics and image size of the demo robot).
pub const GL_SOURCE: &str = r#"
[[source]]
name = "gl_robot"
kind = "robot"
path = "gl_robot"
layout = "eef_cam"
weight = 0.5
[source.camera]
convention = "opengl"
fx = 240.0
fy = 240.0
cx = 160.0
cy = 120.0
width = 320.0
height = 240.0
"#;

/// An OpenGL-frame point (or rot6d column) from an OpenCV one: diag(1, −1, −1).
pub fn gl(v: [f64; 3]) -> [f64; 3] {
    [v[0], -v[1], -v[2]]
}

/// The demo robot's episodes re-expressed in OpenGL camera axes, plus one episode whose
/// EE stays 0.3 m in front of the camera with a known orientation.
pub fn gl_robot(files: &MemorySource) -> DatasetSpec {
    let m = Mixture::open_config(Arc::new(files.clone()), "mixture.toml").unwrap();
    let robot = m.source("robot_demo").unwrap();
    let mut features = Vec::new();
    for h in ["left", "right"] {
        features.push(FeatureDef::float(format!("action.{h}_eef_pos_cam"), 3));
        features.push(FeatureDef::float(format!("action.{h}_eef_rot6d_cam"), 6));
        features.push(FeatureDef::float(format!("action.{h}_gripper"), 1));
    }
    let mut episodes = Vec::new();
    let n = robot.dataset.as_ref().unwrap().episodes.len();
    let mut actions: Vec<(String, Vec<acego_core::action::UnifiedAction>)> = (0..n)
        .map(|p| {
            let ep = robot.load_episode(p).unwrap();
            (ep.meta.tasks[0].clone(), ep.actions.unwrap().actions)
        })
        .collect();
    let front = acego_core::action::UnifiedAction::from_arms(
        &acego_core::action::ArmBlock::from_pose([0.05, 0.02, 0.3].into(), &test_rotation(), 1.0),
        &acego_core::action::ArmBlock::from_pose([-0.05, 0.02, 0.3].into(), &test_rotation(), 0.0),
    );
    actions.push(("hold the cup in front of the camera".into(), vec![front; 100]));
    for (task, acts) in actions {
        let mut rows = EpisodeRows { task, length: acts.len(), ..Default::default() };
        for arm in Arm::BOTH {
            let o = arm.offset();
            let h = arm.name();
            let mut push = |name: String, values: Vec<f64>| {
                rows.floats.insert(name, values.into_iter().map(|v| v as f32).collect());
            };
            push(
                format!("action.{h}_eef_pos_cam"),
                acts.iter().flat_map(|a| gl([a.0[o], a.0[o + 1], a.0[o + 2]])).collect(),
            );
            push(
                format!("action.{h}_eef_rot6d_cam"),
                acts.iter()
                    .flat_map(|a| {
                        let c1 = gl([a.0[o + 3], a.0[o + 4], a.0[o + 5]]);
                        let c2 = gl([a.0[o + 6], a.0[o + 7], a.0[o + 8]]);
                        c1.into_iter().chain(c2)
                    })
                    .collect(),
            );
            push(
                format!("action.{h}_gripper"),
                acts.iter().map(|a| a.0[o + acego_core::action::GRIPPER]).collect(),
            );
        }
        episodes.push(rows);
    }
    DatasetSpec { fps: 20.0, robot_type: "gl_robot".into(), features, episodes }
}

/// A rotation that is not symmetric under the OpenGL flip (30° about z, then 20° about x).
pub fn test_rotation() -> nalgebra::Matrix3<f64> {
    let rz = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), 30f64.to_radians());
    let rx = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), 20f64.to_radians());
    (rz * rx).into_inner()
}

/// The demo with the OpenGL robot as a third source.
pub fn gl_files() -> &'static MemorySource {
    static FILES: OnceLock<MemorySource> = OnceLock::new();
    FILES.get_or_init(|| {
        let mut files = demo_files().clone();
        for (path, bytes) in gl_robot(&files).write().unwrap() {
            files.insert(&format!("gl_robot/{path}"), bytes);
        }
        let toml =
            String::from_utf8(acego_loaders::ByteSource::read_all(&files, "mixture.toml").unwrap()).unwrap();
        let qc = toml.find("\n[qc]").unwrap();
        files.insert("mixture.toml", format!("{}{GL_SOURCE}{}", &toml[..qc], &toml[qc..]).into_bytes());
        files
    })
}

/// A mixture of `files` with `mixture.toml` replaced by `text`.
pub fn with_config(files: &MemorySource, text: &str) -> Mixture {
    let mut f = files.clone();
    f.insert("mixture.toml", text.as_bytes().to_vec());
    Mixture::open_config(Arc::new(f), "mixture.toml").unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// A scanned mixture, cached per file set (the scan does not depend on thresholds).
pub fn scanned(files: &'static MemorySource) -> (Mixture, StatsTable) {
    static DEMO: OnceLock<StatsTable> = OnceLock::new();
    static GL: OnceLock<StatsTable> = OnceLock::new();
    let m = Mixture::open_config(Arc::new(files.clone()), "mixture.toml").unwrap();
    let cell = if std::ptr::eq(files, demo_files()) { &DEMO } else { &GL };
    let table = cell.get_or_init(|| scan(&m, &ScanOptions::default(), &mut |_, _| {})).clone();
    (m, table)
}

pub fn session(files: &'static MemorySource) -> Session {
    let (m, t) = scanned(files);
    Session::new(m, t)
}
