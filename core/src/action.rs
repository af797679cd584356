//! The 22-D unified bimanual action (paper §3.1, SPEC §4) and the converters from the five
//! on-disk layouts of SPEC §3.2.
//!
//! Per arm, 11 channels `[px, py, pz, r1..r6, g, α]`: position in metres in the head-camera
//! frame (OpenCV axes), rot6d = the first two columns of R, gripper in [0, 1] (1 = open) and
//! the activity flag. Left arm first.

use nalgebra::{Matrix3, Vector3};

use crate::rotation::{self, EulerConvention, QuatOrder};
use crate::transform::CameraFromSource;

pub const ARM_DIM: usize = 11;
pub const ACTION_DIM: usize = 2 * ARM_DIM;
/// Offset of the position inside an arm block.
pub const POSITION: usize = 0;
/// Offset of the rot6d inside an arm block.
pub const ROT6D: usize = 3;
/// Offset of the gripper inside an arm block.
pub const GRIPPER: usize = 9;
/// Offset of the activity flag inside an arm block.
pub const ACTIVE: usize = 10;

/// One of the two arms (robot) or hands (human); left is first in the vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Arm {
    Left,
    Right,
}

impl Arm {
    pub const BOTH: [Arm; 2] = [Arm::Left, Arm::Right];

    /// Index of the arm's first channel in the 22-D vector.
    pub fn offset(self) -> usize {
        match self {
            Arm::Left => 0,
            Arm::Right => ARM_DIM,
        }
    }

    /// 0 for left, 1 for right: the index into per-arm pairs.
    pub fn index(self) -> usize {
        self as usize
    }

    pub fn name(self) -> &'static str {
        match self {
            Arm::Left => "left",
            Arm::Right => "right",
        }
    }

    /// The arm a unified channel belongs to (the paper's h(j)).
    pub fn of_channel(j: usize) -> Arm {
        if j < ARM_DIM { Arm::Left } else { Arm::Right }
    }
}

/// What a unified channel measures; the channel priors ρ_j are set per group.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ChannelGroup {
    Position,
    Rotation,
    Gripper,
    Active,
}

impl ChannelGroup {
    pub const ALL: [ChannelGroup; 4] =
        [ChannelGroup::Position, ChannelGroup::Rotation, ChannelGroup::Gripper, ChannelGroup::Active];

    pub fn of_channel(j: usize) -> ChannelGroup {
        match j % ARM_DIM {
            0..=2 => ChannelGroup::Position,
            3..=8 => ChannelGroup::Rotation,
            GRIPPER => ChannelGroup::Gripper,
            _ => ChannelGroup::Active,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            ChannelGroup::Position => "pos",
            ChannelGroup::Rotation => "rot6d",
            ChannelGroup::Gripper => "gripper",
            ChannelGroup::Active => "active",
        }
    }
}

/// Stable display name of channel j, e.g. `left.pos.x`, `right.rot6d.4`, `left.gripper`.
pub fn channel_name(j: usize) -> String {
    let arm = Arm::of_channel(j).name();
    let k = j % ARM_DIM;
    match ChannelGroup::of_channel(j) {
        ChannelGroup::Position => format!("{arm}.pos.{}", ["x", "y", "z"][k]),
        ChannelGroup::Rotation => format!("{arm}.rot6d.{}", k - ROT6D + 1),
        group => format!("{arm}.{}", group.name()),
    }
}

/// One arm's 11 channels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmBlock {
    pub position: [f64; 3],
    pub rot6d: [f64; 6],
    pub gripper: f64,
    pub active: bool,
}

impl ArmBlock {
    /// An arm that the source does not have or did not observe: NaN values, α = 0.
    pub const ABSENT: ArmBlock =
        ArmBlock { position: [f64::NAN; 3], rot6d: [f64::NAN; 6], gripper: f64::NAN, active: false };

    pub fn from_pose(position: Vector3<f64>, rotation: &Matrix3<f64>, gripper: f64) -> Self {
        Self {
            position: position.into(),
            rot6d: rotation::rot6d_from_matrix(rotation),
            gripper,
            active: true,
        }
    }
}

/// The 22-D unified action of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnifiedAction(pub [f64; ACTION_DIM]);

impl UnifiedAction {
    pub fn from_arms(left: &ArmBlock, right: &ArmBlock) -> Self {
        let mut a = [0.0; ACTION_DIM];
        for (arm, b) in [(Arm::Left, left), (Arm::Right, right)] {
            let o = arm.offset();
            a[o + POSITION..o + ROT6D].copy_from_slice(&b.position);
            a[o + ROT6D..o + GRIPPER].copy_from_slice(&b.rot6d);
            a[o + GRIPPER] = b.gripper;
            a[o + ACTIVE] = if b.active { 1.0 } else { 0.0 };
        }
        Self(a)
    }

    pub fn arm(&self, arm: Arm) -> ArmBlock {
        let s = &self.0[arm.offset()..arm.offset() + ARM_DIM];
        ArmBlock {
            position: [s[0], s[1], s[2]],
            rot6d: [s[3], s[4], s[5], s[6], s[7], s[8]],
            gripper: s[GRIPPER],
            active: s[ACTIVE] >= 0.5,
        }
    }

    pub fn position(&self, arm: Arm) -> Vector3<f64> {
        let o = arm.offset();
        Vector3::new(self.0[o], self.0[o + 1], self.0[o + 2])
    }

    pub fn rot6d(&self, arm: Arm) -> [f64; 6] {
        self.arm(arm).rot6d
    }

    pub fn gripper(&self, arm: Arm) -> f64 {
        self.0[arm.offset() + GRIPPER]
    }

    pub fn is_active(&self, arm: Arm) -> bool {
        self.0[arm.offset() + ACTIVE] >= 0.5
    }

    /// Position of an active arm, `None` when inactive.
    pub fn active_position(&self, arm: Arm) -> Option<Vector3<f64>> {
        self.is_active(arm).then(|| self.position(arm))
    }
}

/// `ace16` (paper §Stage 4): per hand `[x, y, z, ex, ey, ez, g, active]`, left first.
pub fn from_ace16(row: &[f64; 16], euler: &EulerConvention) -> UnifiedAction {
    let block = |s: &[f64]| {
        let r = euler.to_matrix([s[3], s[4], s[5]]);
        ArmBlock { active: s[7] >= 0.5, ..ArmBlock::from_pose(Vector3::new(s[0], s[1], s[2]), &r, s[6]) }
    };
    UnifiedAction::from_arms(&block(&row[0..8]), &block(&row[8..16]))
}

/// `arx20`: left xyz 0:3, rot6d 3:9, gripper 9, right xyz 10:13, rot6d 13:19, gripper 19.
pub fn from_arx20(row: &[f64; 20]) -> UnifiedAction {
    let block = |s: &[f64]| ArmBlock {
        position: [s[0], s[1], s[2]],
        rot6d: [s[3], s[4], s[5], s[6], s[7], s[8]],
        gripper: s[9],
        active: true,
    };
    UnifiedAction::from_arms(&block(&row[0..10]), &block(&row[10..20]))
}

/// `eef_cam`: one arm already in the camera frame; the stored rot6d is kept as it is so the
/// `complete.quat` rule can measure how far it is from orthonormal.
pub fn eef_cam_arm(position: [f64; 3], rot6d: [f64; 6], gripper: f64) -> ArmBlock {
    ArmBlock { position, rot6d, gripper, active: true }
}

/// How an `eef_pose` source stores an orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Orientation {
    Quat([f64; 4], QuatOrder),
    Rot6d([f64; 6]),
    Euler([f64; 3], EulerConvention),
    /// 3×3, row-major.
    Matrix([f64; 9]),
}

impl Orientation {
    /// The rotation matrix; `None` for a zero quaternion or a degenerate rot6d.
    pub fn to_matrix(&self) -> Option<Matrix3<f64>> {
        match self {
            Orientation::Quat(q, order) => rotation::matrix_from_quat(*q, *order),
            Orientation::Rot6d(r) => rotation::matrix_from_rot6d(r),
            Orientation::Euler(e, conv) => Some(conv.to_matrix(*e)),
            Orientation::Matrix(m) => Some(rotation::matrix_from_row_major(m)),
        }
    }
}

/// `eef_pose`: one arm in a source frame s, moved into the camera by `camera_from_source`.
/// An orientation that cannot be turned into a rotation yields NaN rot6d.
pub fn eef_pose_arm(
    position_s: [f64; 3],
    orientation: &Orientation,
    gripper: f64,
    camera_from_source: &CameraFromSource,
) -> ArmBlock {
    let p_cam = camera_from_source.position_to_camera(&Vector3::from(position_s));
    let rot6d = orientation
        .to_matrix()
        .map_or([f64::NAN; 6], |r| rotation::rot6d_from_matrix(&camera_from_source.rotation_to_camera(&r)));
    ArmBlock { position: p_cam.into(), rot6d, gripper, active: true }
}

/// A linear map from a robot's raw gripper value to openness in [0, 1] (1 = open):
/// `clip((raw − closed) / (open − closed), 0, 1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperMap {
    pub closed: f64,
    pub open: f64,
}

impl Default for GripperMap {
    /// Values already in [0, 1] with 1 = open.
    fn default() -> Self {
        Self { closed: 0.0, open: 1.0 }
    }
}

impl GripperMap {
    pub fn openness(&self, raw: f64) -> f64 {
        ((raw - self.closed) / (self.open - self.closed)).clamp(0.0, 1.0)
    }
}

pub mod hand;
