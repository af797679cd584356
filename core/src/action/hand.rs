//! The `hand_pose` layout: 21 hand joints (OpenPose order) per hand → one arm block per step
//! (SPEC §4, paper appendix "Human Hand-Centric Frame Derivation").

use nalgebra::{Matrix3, Vector3};

use super::{Arm, ArmBlock};
use crate::reliability::percentile;

pub const HAND_JOINTS: usize = 21;
/// Floats per hand per step in `joints_cam`: 21 joints × xyz.
pub const HAND_JOINT_FLOATS: usize = 3 * HAND_JOINTS;
pub const WRIST: usize = 0;
pub const THUMB_TIP: usize = 4;
pub const INDEX_TIP: usize = 8;
pub const MIDDLE_TIP: usize = 12;
pub const RING_TIP: usize = 16;
/// Bones of the 21-joint skeleton, for drawing.
pub const BONES: [(usize, usize); 20] = [
    (0, 1),
    (1, 2),
    (2, 3),
    (3, 4),
    (0, 5),
    (5, 6),
    (6, 7),
    (7, 8),
    (0, 9),
    (9, 10),
    (10, 11),
    (11, 12),
    (0, 13),
    (13, 14),
    (14, 15),
    (15, 16),
    (0, 17),
    (17, 18),
    (18, 19),
    (19, 20),
];

/// Thresholds of the hand parameterization (paper Table "Egocentric pipeline hyperparameters").
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HandParams {
    /// Thumb–palm distance mapped to g = 0 (m).
    pub stroke_min_m: f64,
    /// Thumb–palm distance mapped to g = 1 (m).
    pub stroke_max_m: f64,
    /// Constant gripper value given to an episode whose gripper is degenerate ([ours] 0.5);
    /// τ_grip itself is the QC threshold `gripper_spread_min_m`.
    pub neutral_gripper: f64,
    /// A hand is active when presence ≥ this and its joints are finite ([ours] 0.5).
    pub presence_min: f64,
}

impl Default for HandParams {
    fn default() -> Self {
        Self { stroke_min_m: 0.04, stroke_max_m: 0.10, neutral_gripper: 0.5, presence_min: 0.5 }
    }
}

fn joint(joints: &[f64], i: usize) -> Vector3<f64> {
    Vector3::new(joints[3 * i], joints[3 * i + 1], joints[3 * i + 2])
}

/// Palm centroid: mean of the index, middle and ring fingertips.
pub fn palm_center(joints: &[f64]) -> Vector3<f64> {
    (joint(joints, INDEX_TIP) + joint(joints, MIDDLE_TIP) + joint(joints, RING_TIP)) / 3.0
}

/// d = ‖thumb tip − palm‖, the gripper proxy (m).
pub fn thumb_palm_distance_m(joints: &[f64]) -> f64 {
    (joint(joints, THUMB_TIP) - palm_center(joints)).norm()
}

/// Hand orientation `R = [x y z]` in the camera frame. x: wrist → palm; z: normal of the
/// (wrist, thumb tip, middle tip) plane pointing to the back of the hand (the sign flips for
/// the left hand, whose thumb is on the other side); y = z × x, then z = x × y so R ∈ SO(3).
/// `None` when the points are degenerate (coincident or collinear) or not finite.
pub fn hand_frame(joints: &[f64], side: Arm) -> Option<Matrix3<f64>> {
    let wrist = joint(joints, WRIST);
    let x = (palm_center(joints) - wrist).try_normalize(1e-9)?;
    let n = (joint(joints, MIDDLE_TIP) - wrist).cross(&(joint(joints, THUMB_TIP) - wrist));
    let z = match side {
        Arm::Right => n,
        Arm::Left => -n,
    }
    .try_normalize(1e-12)?;
    let y = z.cross(&x).try_normalize(1e-9)?;
    let z = x.cross(&y);
    let r = Matrix3::from_columns(&[x, y, z]);
    r.iter().all(|c| c.is_finite()).then_some(r)
}

impl HandParams {
    /// g = clip((d − d_min)/(d_max − d_min), 0, 1).
    pub fn gripper_from_distance(&self, d_m: f64) -> f64 {
        ((d_m - self.stroke_min_m) / (self.stroke_max_m - self.stroke_min_m)).clamp(0.0, 1.0)
    }

    /// The spread d90 − d10 of the distances; only finite distances count (NaN without any:
    /// nothing to judge or fix).
    pub fn gripper_spread(distances_m: &[f64]) -> f64 {
        let finite: Vec<f64> = distances_m.iter().copied().filter(|d| d.is_finite()).collect();
        if finite.is_empty() {
            return f64::NAN;
        }
        percentile(&finite, 90.0) - percentile(&finite, 10.0)
    }

    /// Whether one step's observation makes the hand active: presence ≥ threshold and every
    /// joint coordinate finite.
    pub fn is_active(&self, joints: &[f64], presence: f64) -> bool {
        presence >= self.presence_min && joints.iter().all(|c| c.is_finite())
    }
}

/// One hand over an episode, converted.
#[derive(Debug, Clone, PartialEq)]
pub struct HandTrack {
    pub blocks: Vec<ArmBlock>,
    /// Thumb–palm distance per step (NaN where inactive).
    pub distance_m: Vec<f64>,
    /// d90 − d10 over the active steps (the `gripper_degenerate` rule and its fix-up read it).
    pub gripper_spread_m: f64,
}

/// Convert one hand of an episode. `joints_cam` holds L × 63 floats (metres, camera frame),
/// `presence` L values. Inactive steps keep the values that could be computed, with α = 0.
/// The gripper is the raw mapping: the `gripper_degenerate` fix-up (neutral gripper) is
/// applied later, under the τ_grip in force.
pub fn hand_track(joints_cam: &[f64], presence: &[f64], side: Arm, params: &HandParams) -> HandTrack {
    let steps = presence.len().min(joints_cam.len() / HAND_JOINT_FLOATS);
    let frames = || (0..steps).map(|t| &joints_cam[t * HAND_JOINT_FLOATS..(t + 1) * HAND_JOINT_FLOATS]);
    let active: Vec<bool> = frames().zip(presence).map(|(j, &p)| params.is_active(j, p)).collect();
    let distance_m: Vec<f64> =
        frames().zip(&active).map(|(j, &a)| if a { thumb_palm_distance_m(j) } else { f64::NAN }).collect();
    let gripper_spread_m = HandParams::gripper_spread(&distance_m);
    let blocks = frames()
        .zip(&active)
        .zip(&distance_m)
        .map(|((j, &active), &d)| {
            let rot6d = hand_frame(j, side).map_or([f64::NAN; 6], |r| crate::rotation::rot6d_from_matrix(&r));
            let gripper = if active { params.gripper_from_distance(d) } else { f64::NAN };
            ArmBlock { position: joint(j, WRIST).into(), rot6d, gripper, active }
        })
        .collect();
    HandTrack { blocks, distance_m, gripper_spread_m }
}
