//! The demo's robot source: the project's bimanual robot (`assets/robots/acego_bimanual`)
//! following smooth joint trajectories; end-effector poses come from forward kinematics and
//! are expressed in the head camera (layout `eef_cam`).

use std::collections::HashMap;
use std::f64::consts::TAU;

use acego_core::action::{Arm, UnifiedAction, eef_cam_arm};
use acego_core::camera::{CameraModel, Intrinsics};
use acego_core::morphology::{ChainLinks, MorphologyGraph};
use acego_core::rotation::rot6d_from_matrix;
use nalgebra::{Isometry3, Point3};

use super::raster::Canvas;

pub const URDF: &str = include_str!("../../../assets/robots/acego_bimanual/acego_bimanual.urdf");
pub const FPS: f64 = 20.0;
pub const INTRINSICS: Intrinsics =
    Intrinsics { fx: 260.0, fy: 260.0, cx: 160.0, cy: 120.0, width: 320.0, height: 240.0 };
pub const CAMERA_LINK: &str = "head_camera_optical_link";
/// Joints stored in `observation.state`, in this order (URDF names, so the 3D view can pose
/// the robot from the dataset).
pub const STATE_JOINTS: [&str; 12] = [
    "left_shoulder_pan",
    "left_shoulder_lift",
    "left_elbow",
    "left_wrist_pitch",
    "left_wrist_roll",
    "left_finger",
    "right_shoulder_pan",
    "right_shoulder_lift",
    "right_elbow",
    "right_wrist_pitch",
    "right_wrist_roll",
    "right_finger",
];
const FINGER_STROKE_M: f64 = 0.04;

pub fn graph() -> MorphologyGraph {
    let robot = urdf_rs::read_from_string(URDF).expect("the bundled URDF parses");
    MorphologyGraph::build(
        &robot,
        ChainLinks { left_ee: Some("left_hand_link"), right_ee: Some("right_hand_link"), base_link: None },
    )
    .expect("the bundled URDF is a tree with both hands")
}

/// Joint values at step `k`.
pub fn joints_at(k: usize, phase: f64) -> [f64; 12] {
    let w = TAU * k as f64 / FPS;
    let arm = |s: f64, p: f64| {
        [
            s * (-0.1 + 0.1 * (w / 3.3 + p).sin()),
            0.35 + 0.15 * (w / 2.7 + p).sin(),
            -0.2 + 0.3 * (w / 3.9 + p).sin(),
            0.35 * (w / 2.9 + p).sin(),
            0.6 * (w / 4.3 + p).sin(),
            0.02 + 0.018 * (w / 2.1 + p).sin(),
        ]
    };
    let (l, r) = (arm(1.0, phase), arm(-1.0, phase + 1.3));
    std::array::from_fn(|i| if i < 6 { l[i] } else { r[i - 6] })
}

/// Link poses of a joint configuration.
pub fn link_poses(g: &MorphologyGraph, joints: &[f64; 12]) -> HashMap<String, Isometry3<f64>> {
    let values: HashMap<String, f64> =
        STATE_JOINTS.iter().zip(joints).map(|(n, v)| ((*n).to_owned(), *v)).collect();
    g.forward_kinematics(&values)
}

/// The unified action of a configuration: both hands in the head-camera frame.
pub fn action_of(poses: &HashMap<String, Isometry3<f64>>, joints: &[f64; 12]) -> UnifiedAction {
    let cam_inv = poses[CAMERA_LINK].inverse();
    let block = |arm: Arm| {
        let ee = cam_inv * poses[&format!("{}_hand_link", arm.name())];
        let finger = joints[6 * arm.index() + 5];
        let r = ee.rotation.to_rotation_matrix();
        eef_cam_arm(ee.translation.vector.into(), rot6d_from_matrix(r.matrix()), finger / FINGER_STROKE_M)
    };
    UnifiedAction::from_arms(&block(Arm::Left), &block(Arm::Right))
}

/// Draw both arms where their links project.
pub fn render(poses: &HashMap<String, Isometry3<f64>>) -> Canvas {
    let cam = CameraModel::pinhole(INTRINSICS);
    let cam_inv = poses[CAMERA_LINK].inverse();
    let mut c = Canvas::scene(INTRINSICS.width as usize, INTRINSICS.height as usize, 40.0);
    let project = |link: &str, local: [f64; 3]| {
        let p = cam_inv * poses[link] * Point3::from(local);
        let q = cam.project(p.coords);
        ([q.u, q.v], p.z)
    };
    for (arm, color) in [(Arm::Left, [40, 90, 220]), (Arm::Right, [230, 110, 40])] {
        let s = arm.name();
        let chain = [
            project(&format!("{s}_shoulder_link"), [0.0; 3]),
            project(&format!("{s}_forearm_link"), [0.0; 3]),
            project(&format!("{s}_wrist_link"), [0.0; 3]),
            project(&format!("{s}_hand_link"), [0.06, 0.0, 0.0]),
        ];
        for pair in chain.windows(2) {
            let depth = (pair[0].1 + pair[1].1) / 2.0;
            c.line(pair[0].0, pair[1].0, 0.03 * INTRINSICS.fx / depth.max(0.05), color);
        }
        let (finger, depth) = project(&format!("{s}_finger_link"), [0.05, 0.0, 0.0]);
        c.line(chain[3].0, finger, 0.008 * INTRINSICS.fx / depth.max(0.05), [70, 70, 80]);
        for (p, depth) in &chain {
            c.fill_disc(p[0], p[1], 0.035 * INTRINSICS.fx / depth.max(0.05), [80, 80, 90]);
        }
    }
    c
}
