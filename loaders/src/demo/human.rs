//! The demo's human source: two hands built from a known pose (wrist, orientation, grip
//! opening) so the unified action the loaders recover can be checked against the intent.

use std::f64::consts::TAU;

use acego_core::action::hand::{BONES, HAND_JOINT_FLOATS, HAND_JOINTS, HandParams};
use acego_core::action::{Arm, ArmBlock, UnifiedAction};
use acego_core::camera::{CameraModel, Intrinsics};
use acego_core::rotation::rot6d_from_matrix;
use nalgebra::{Matrix3, Vector3};

use super::raster::Canvas;

/// The head camera of the human source (OpenCV, pixels of a 320×240 stream).
pub const INTRINSICS: Intrinsics =
    Intrinsics { fx: 250.0, fy: 250.0, cx: 160.0, cy: 120.0, width: 320.0, height: 240.0 };
pub const FPS: f64 = 30.0;

/// What is wrong with an episode, by design.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HumanDefect {
    None,
    /// The right hand is undetected (presence 0, NaN joints) for a while: not a defect.
    Undetected,
    TooShort,
    TooLong,
    /// NaN joints while presence says the hand is there.
    NanWhileActive,
    Static,
    Spikes,
    SwappedHands,
    OffImage,
    ClosedFist,
    NoCaption,
}

/// A hand's state at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandPose {
    pub wrist: Vector3<f64>,
    /// Columns: x wrist → palm, y, z back of the hand.
    pub rotation: Matrix3<f64>,
    /// Thumb tip to palm centroid (m).
    pub grip_m: f64,
    pub presence: f64,
    /// Joints stored as NaN.
    pub nan_joints: bool,
}

/// Joint positions in the hand frame (right hand; the left mirrors y). The index, middle and
/// ring tips are symmetric about the x axis at x = 0.16 m, so the palm centroid lies on x.
fn local_joints(grip_m: f64) -> [Vector3<f64>; HAND_JOINTS] {
    let palm = Vector3::new(0.16, 0.0, 0.0);
    let thumb_tip = palm + grip_m * Vector3::new(-0.5, 0.75f64.sqrt(), 0.0);
    let cmc = Vector3::new(0.03, 0.025, -0.01);
    let mut j = [Vector3::zeros(); HAND_JOINTS];
    for (k, f) in [0.0, 0.4, 0.7, 1.0].into_iter().enumerate() {
        j[1 + k] = cmc + (thumb_tip - cmc) * f;
    }
    let fingers = [(0.022, 0.16), (0.0, 0.16), (-0.022, 0.16), (-0.04, 0.14)];
    for (i, (y, tip_x)) in fingers.into_iter().enumerate() {
        for k in 0..4 {
            let x = 0.085 + (tip_x - 0.085) * k as f64 / 3.0;
            j[5 + 4 * i + k] = Vector3::new(x, y, 0.0);
        }
    }
    j
}

impl HandPose {
    /// The 21 joints in the camera frame, flattened (NaN when `nan_joints`).
    pub fn joints(&self, side: Arm) -> [f64; HAND_JOINT_FLOATS] {
        let mut out = [f64::NAN; HAND_JOINT_FLOATS];
        if self.nan_joints {
            return out;
        }
        for (i, p) in local_joints(self.grip_m).iter().enumerate() {
            let p = if side == Arm::Left { Vector3::new(p.x, -p.y, p.z) } else { *p };
            let c = self.wrist + self.rotation * p;
            out[3 * i..3 * i + 3].copy_from_slice(c.as_slice());
        }
        out
    }

    /// The arm block the loaders should recover.
    pub fn intended(&self, params: &HandParams, degenerate: bool) -> ArmBlock {
        let active = self.presence >= params.presence_min && !self.nan_joints;
        if !active && self.nan_joints {
            return ArmBlock::ABSENT;
        }
        let gripper = if !active {
            f64::NAN
        } else if degenerate {
            params.neutral_gripper
        } else {
            params.gripper_from_distance(self.grip_m)
        };
        ArmBlock { position: self.wrist.into(), rot6d: rot6d_from_matrix(&self.rotation), gripper, active }
    }
}

/// Orientation with the fingers along `forward` and the back of the hand turned up toward
/// the head camera, as an egocentric camera sees hands over a table.
fn orientation(forward: Vector3<f64>) -> Matrix3<f64> {
    let x = forward.normalize();
    let up = Vector3::new(0.0, -0.6, -0.8);
    let z = (up - x * x.dot(&up)).normalize();
    let y = z.cross(&x);
    Matrix3::from_columns(&[x, y, z])
}

/// Both hands of step `k` of an episode with the given defect.
pub fn hands_at(k: usize, defect: HumanDefect, phase: f64) -> [HandPose; 2] {
    let t = k as f64 / FPS;
    let amp = if defect == HumanDefect::Static { 0.0003 } else { 1.0 };
    // Wrist x of the left (sign −1) and right (+1) hand: both far right for off-image (still
    // a plausible 25 cm apart, so only `projection` fires), mirrored when swapped.
    let base_x = |sign: f64| match defect {
        HumanDefect::OffImage => 0.675 + sign * 0.125,
        HumanDefect::SwappedHands => -sign * 0.12,
        _ => sign * 0.12,
    };
    let spike = defect == HumanDefect::Spikes && k % 25 == 12;
    let pose = |sign: f64, arm: Arm| {
        let w = TAU * t;
        let mut wrist = Vector3::new(
            base_x(sign) + amp * 0.05 * (w / 3.1 + phase + sign).sin(),
            0.09 + amp * 0.025 * (w / 2.3 + 2.0 * phase).sin(),
            0.45 + amp * 0.04 * (w / 3.7 + phase * sign).sin(),
        );
        if spike {
            wrist.x += 0.15;
        }
        let forward = Vector3::new(-sign * 0.25 + 0.1 * (w / 4.1 + phase).sin(), -0.55, 0.8);
        let grip_m = match defect {
            HumanDefect::ClosedFist => 0.045 + 0.001 * (w / 1.7).sin(),
            _ => 0.07 + 0.022 * (w / 2.5 + phase + sign).sin(),
        };
        let right_gap = arm == Arm::Right && (60..76).contains(&k);
        let right_nan = arm == Arm::Right && (40..50).contains(&k);
        let (presence, nan_joints) = match defect {
            HumanDefect::Undetected if right_gap => (0.0, true),
            HumanDefect::NanWhileActive if right_nan => (1.0, true),
            _ => (1.0, false),
        };
        HandPose { wrist, rotation: orientation(forward), grip_m, presence, nan_joints }
    };
    [pose(-1.0, Arm::Left), pose(1.0, Arm::Right)]
}

/// Draw the hands that are present onto a scene.
pub fn render(hands: &[HandPose; 2]) -> Canvas {
    let cam = CameraModel::pinhole(INTRINSICS);
    let mut c = Canvas::scene(INTRINSICS.width as usize, INTRINSICS.height as usize, 95.0);
    // Farther hand first so the nearer one occludes it.
    let mut order = [(Arm::Left, &hands[0]), (Arm::Right, &hands[1])];
    order.sort_by(|a, b| b.1.wrist.z.total_cmp(&a.1.wrist.z));
    for (side, hand) in order {
        if hand.presence < 0.5 || hand.nan_joints {
            continue;
        }
        let j = hand.joints(side);
        let uv: Vec<[f64; 2]> = (0..HAND_JOINTS)
            .map(|i| {
                let p = cam.project(Vector3::new(j[3 * i], j[3 * i + 1], j[3 * i + 2]));
                [p.u, p.v]
            })
            .collect();
        let px_per_m = INTRINSICS.fx / hand.wrist.z;
        let skin = if side == Arm::Left { [222, 172, 140] } else { [214, 160, 128] };
        c.fill_convex(&[uv[0], uv[1], uv[5], uv[9], uv[13], uv[17]], skin);
        for (a, b) in BONES {
            c.line(uv[a], uv[b], 0.008 * px_per_m, skin);
        }
        for p in &uv {
            c.fill_disc(p[0], p[1], 0.006 * px_per_m, [176, 118, 92]);
        }
    }
    c
}

/// The hand-pose camera column: `[fx, fy, cx, cy, width, height]`.
pub fn camera_row() -> [f64; 6] {
    [INTRINSICS.fx, INTRINSICS.fy, INTRINSICS.cx, INTRINSICS.cy, INTRINSICS.width, INTRINSICS.height]
}

/// Intended unified actions of an episode.
pub fn intended(steps: &[[HandPose; 2]], params: &HandParams, degenerate: [bool; 2]) -> Vec<UnifiedAction> {
    steps
        .iter()
        .map(|h| {
            UnifiedAction::from_arms(
                &h[0].intended(params, degenerate[0]),
                &h[1].intended(params, degenerate[1]),
            )
        })
        .collect()
}
