//! The five action layouts (SPEC §3.2): which columns of a source hold which arm quantity,
//! auto-detection from column names, and conversion of an episode's columns to unified
//! actions through the core converters.

use std::collections::BTreeMap;

use acego_core::action::hand::{self, HAND_JOINT_FLOATS, HandParams};
use acego_core::action::{self, Arm, ArmBlock, GripperMap, Orientation, UnifiedAction};
use acego_core::camera::{CameraConvention, Intrinsics};
use acego_core::rotation::{self, Axis, EulerConvention, QuatOrder};
use acego_core::transform::CameraFromSource;
use nalgebra::{Matrix3, Vector3};

use crate::columns::EpisodeColumns;
use crate::config::{
    ConventionName, EulerConfig, ExtrinsicConfig, LayoutName, OrientationFormat, SourceConfig,
};
use crate::lerobot::{BOOKKEEPING, DatasetInfo};

/// Roles each layout reads, with the preset column names.
pub fn preset_columns(layout: LayoutName) -> Vec<(String, String)> {
    let per_arm = |role: &str, pattern: &str| {
        ["left", "right"].map(|h| (format!("{h}_{role}"), pattern.replace("{h}", h)))
    };
    let mut out = Vec::new();
    match layout {
        LayoutName::Ace16 => out.push(("action".to_owned(), "action".to_owned())),
        LayoutName::Arx20 => out.push(("actions".to_owned(), "actions".to_owned())),
        LayoutName::HandPose => {
            out.extend(per_arm("joints", "action.hand_pose.{h}.joints_cam"));
            out.extend(per_arm("presence", "action.hand_pose.{h}.presence"));
            out.extend(per_arm("visible", "action.hand_pose.{h}.visible"));
            out.push(("camera".to_owned(), "action.hand_pose.camera".to_owned()));
        }
        LayoutName::EefCam => {
            out.extend(per_arm("position", "action.{h}_eef_pos_cam"));
            out.extend(per_arm("rot6d", "action.{h}_eef_rot6d_cam"));
            out.extend(per_arm("gripper", "action.{h}_gripper"));
        }
        LayoutName::EefPose => {
            out.extend(per_arm("position", "action.{h}_eef_pos"));
            out.extend(per_arm("orientation", "action.{h}_eef_quat"));
            out.extend(per_arm("gripper", "action.{h}_gripper"));
        }
    }
    out
}

/// Guess the layout of a bare LeRobot folder from its column names. Joint-space robots (an
/// `action` of joint angles) match nothing: `ace16` is only taken when the per-dimension names
/// say so.
pub fn detect_layout(info: &DatasetInfo) -> Option<LayoutName> {
    let has = |c: &str| info.feature(c).is_some();
    if has("action.hand_pose.left.joints_cam") || has("action.hand_pose.right.joints_cam") {
        return Some(LayoutName::HandPose);
    }
    if has("action.left_eef_pos_cam") || has("action.right_eef_pos_cam") {
        return Some(LayoutName::EefCam);
    }
    if has("action.left_eef_pos") || has("action.right_eef_pos") {
        return Some(LayoutName::EefPose);
    }
    if info.feature("actions").is_some_and(|f| f.width() == 20) {
        return Some(LayoutName::Arx20);
    }
    let ace16_names = |names: &[String]| names.iter().any(|n| n.to_lowercase().contains("active"));
    if info.feature("action").is_some_and(|f| f.width() == 16 && ace16_names(&f.names)) {
        return Some(LayoutName::Ace16);
    }
    None
}

/// The config keys to set when no layout matched (the GUI and report show this notice).
pub fn no_layout_notice(source: &str) -> String {
    format!(
        "source `{source}`: no action layout matches its columns, so camera-space trajectories, reliability and \
         the layout rules are not available; set `layout` (ace16 | hand_pose | eef_cam | eef_pose | arx20), \
         `[source.columns]` for non-preset column names and `[source.camera]` intrinsics (fx, fy, cx, cy or \
         intrinsics_column) in a mixture TOML"
    )
}

/// A source's layout with its column names resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub name: LayoutName,
    /// Role → column name (preset, overridden by `[source.columns]`).
    pub columns: BTreeMap<String, String>,
    pub euler: EulerConvention,
    pub orientation: OrientationFormat,
    pub extrinsic: Extrinsic,
    pub gripper: GripperMap,
    pub hand: HandParams,
    /// The source camera's axis convention: what the layout reads is converted from it to
    /// OpenCV, so the unified action is in the same frame for every source.
    pub convention: CameraConvention,
    /// The configured extrinsic is T_s←cam and is inverted before use.
    pub extrinsic_inverted: bool,
    /// Metres per unit of the stored positions.
    pub metres_per_unit: f64,
}

/// The camera extrinsic of an `eef_pose` source.
#[derive(Debug, Clone, PartialEq)]
pub enum Extrinsic {
    Static(CameraFromSource),
    /// Per-frame column of 12 or 16 row-major values.
    Column(String),
}

impl Layout {
    /// Resolve a source's layout; `Err(message)` names the offending config key.
    pub fn resolve(name: LayoutName, config: &SourceConfig) -> Result<Self, String> {
        let mut columns: BTreeMap<String, String> = preset_columns(name).into_iter().collect();
        for (role, column) in &config.columns {
            let Some(slot) = columns.get_mut(role.as_str()) else {
                let roles: Vec<&str> = columns.keys().map(String::as_str).collect();
                return Err(format!(
                    "columns.{role}: not a role of layout {} (roles: {})",
                    name.as_str(),
                    roles.join(", ")
                ));
            };
            *slot = column.clone();
        }
        let euler = match &config.euler {
            None => EulerConvention::default(),
            Some(e) => parse_euler(e)?,
        };
        let extrinsic = match &config.extrinsic {
            None => Extrinsic::Static(CameraFromSource::default()),
            Some(e) => parse_extrinsic(e)?,
        };
        let gripper = config
            .gripper
            .map_or_else(GripperMap::default, |g| GripperMap { closed: g.closed, open: g.open });
        Ok(Self {
            name,
            columns,
            euler,
            orientation: config.orientation.unwrap_or(OrientationFormat::QuatXyzw),
            extrinsic,
            gripper,
            hand: config.hand.unwrap_or_default(),
            convention: match config.camera.as_ref().map(|c| c.convention) {
                Some(ConventionName::Opengl) => CameraConvention::OpenGl,
                Some(ConventionName::Ros) => CameraConvention::RosBody,
                _ => CameraConvention::OpenCv,
            },
            extrinsic_inverted: config.extrinsic.as_ref().is_some_and(|e| e.invert),
            metres_per_unit: config.position_unit.unwrap_or_default().metres(),
        })
    }

    /// The columns this layout reads, for a projected episode read.
    pub fn column_names(&self) -> Vec<&str> {
        let mut v: Vec<&str> = self.columns.values().map(String::as_str).collect();
        if let Extrinsic::Column(c) = &self.extrinsic {
            v.push(c);
        }
        v
    }

    /// What this layout reads that `info` does not list, as one sentence, or `None` when
    /// it finds its columns: every episode would be unreadable, so the open says why once.
    pub fn missing_features(&self, info: &DatasetInfo) -> Option<String> {
        let has = |role: &str| self.columns.get(role).is_some_and(|c| info.feature(c).is_some());
        let name = |role: &str| format!("`{}`", self.columns[role]);
        let either =
            |role: &str| format!("{} or {}", name(&format!("left_{role}")), name(&format!("right_{role}")));
        let mut needs: Vec<String> = match self.name {
            LayoutName::Ace16 | LayoutName::Arx20 => {
                let role = if self.name == LayoutName::Ace16 { "action" } else { "actions" };
                if has(role) { vec![] } else { vec![name(role)] }
            }
            LayoutName::HandPose if has("left_joints") || has("right_joints") => vec![],
            LayoutName::HandPose => vec![either("joints")],
            LayoutName::EefCam | LayoutName::EefPose => {
                let rot = if self.name == LayoutName::EefCam { "rot6d" } else { "orientation" };
                let arms: Vec<&str> =
                    ["left", "right"].into_iter().filter(|h| has(&format!("{h}_position"))).collect();
                if arms.is_empty() {
                    vec![either("position")]
                } else {
                    arms.iter().map(|h| format!("{h}_{rot}")).filter(|r| !has(r)).map(|r| name(&r)).collect()
                }
            }
        };
        if let Extrinsic::Column(c) = &self.extrinsic
            && info.feature(c).is_none()
        {
            needs.push(format!("`{c}`"));
        }
        if needs.is_empty() {
            return None;
        }
        let features =
            info.features.iter().filter(|(n, f)| !f.is_camera() && !BOOKKEEPING.contains(&n.as_str()));
        let features: Vec<&str> = features.map(|(n, _)| n.as_str()).collect();
        let listed = match features.len() {
            0 => "none".to_owned(),
            n if n > 12 => format!("{}, … ({n} in all)", features[..12].join(", ")),
            _ => features.join(", "),
        };
        Some(format!(
            "layout {} reads {}, which the dataset does not have (its features: {listed}), so every episode is \
             unreadable; set `[source.columns]` for other names, or another `layout`",
            self.name.as_str(),
            needs.join(", ")
        ))
    }

    /// Convert one episode into the OpenCV head-camera frame. `Err((column, message))` when
    /// a required column is missing or has the wrong width.
    pub fn convert(&self, data: &EpisodeColumns) -> Result<EpisodeActions, (String, String)> {
        let mut converted = self.convert_in_source_convention(data)?;
        if self.convention != CameraConvention::OpenCv {
            converted.convert_to_opencv(self.convention);
        }
        Ok(converted)
    }

    fn convert_in_source_convention(
        &self,
        data: &EpisodeColumns,
    ) -> Result<EpisodeActions, (String, String)> {
        match self.name {
            LayoutName::Ace16 => {
                let rows = self.fixed::<16>(data, "action")?;
                let actions = rows.iter().map(|r| action::from_ace16(r, &self.euler));
                Ok(EpisodeActions::plain(actions.map(|a| self.in_metres(a)).collect()))
            }
            LayoutName::Arx20 => {
                let rows = self.fixed::<20>(data, "actions")?;
                Ok(EpisodeActions::plain(
                    rows.iter().map(|r| self.in_metres(action::from_arx20(r))).collect(),
                ))
            }
            LayoutName::HandPose => self.convert_hands(data),
            LayoutName::EefCam | LayoutName::EefPose => self.convert_arms(data),
        }
    }

    /// A camera-frame action with its positions turned from the stored unit into metres.
    fn in_metres(&self, mut a: UnifiedAction) -> UnifiedAction {
        if self.metres_per_unit != 1.0 {
            for arm in Arm::BOTH {
                let o = arm.offset();
                a.0[o..o + 3].iter_mut().for_each(|v| *v *= self.metres_per_unit);
            }
        }
        a
    }

    fn column<'a>(&self, data: &'a EpisodeColumns, role: &str) -> Option<(&'a str, &'a [f64], usize)> {
        let name = self.columns.get(role)?;
        let (values, width) = data.numeric(name)?;
        Some((data.columns.get_key_value(name.as_str())?.0.as_str(), values, width))
    }

    fn require<'a>(
        &self,
        data: &'a EpisodeColumns,
        role: &str,
        width: usize,
    ) -> Result<Option<&'a [f64]>, (String, String)> {
        let Some((name, values, w)) = self.column(data, role) else { return Ok(None) };
        if w != width {
            return Err((
                name.to_owned(),
                format!("layout {} needs {width} values per row, found {w}", self.name.as_str()),
            ));
        }
        Ok(Some(values))
    }

    fn fixed<const N: usize>(
        &self,
        data: &EpisodeColumns,
        role: &str,
    ) -> Result<Vec<[f64; N]>, (String, String)> {
        let values = self.require(data, role, N)?.ok_or_else(|| missing(&self.columns[role]))?;
        Ok(values.chunks_exact(N).map(|c| c.try_into().expect("chunks_exact")).collect())
    }

    fn convert_hands(&self, data: &EpisodeColumns) -> Result<EpisodeActions, (String, String)> {
        let len = data.len;
        let mut tracks = Vec::new();
        for (arm, h) in [(Arm::Left, "left"), (Arm::Right, "right")] {
            let joints = self.require(data, &format!("{h}_joints"), HAND_JOINT_FLOATS)?;
            let presence = self.require(data, &format!("{h}_presence"), 1)?;
            tracks.push(joints.map(|j| {
                let presence: Vec<f64> = presence.map_or_else(|| vec![1.0; len], <[f64]>::to_vec);
                let j: Vec<f64> = j.iter().map(|v| v * self.metres_per_unit).collect();
                (hand::hand_track(&j, &presence, arm, &self.hand), j)
            }));
        }
        if tracks.iter().all(Option::is_none) {
            return Err(missing(&self.columns["left_joints"]));
        }
        let block = |t: &Option<(hand::HandTrack, Vec<f64>)>, i: usize| {
            t.as_ref().map_or(ArmBlock::ABSENT, |(t, _)| t.blocks[i])
        };
        let actions = (0..len)
            .map(|i| UnifiedAction::from_arms(&block(&tracks[0], i), &block(&tracks[1], i)))
            .collect();
        let intrinsics = self.require(data, "camera", 6)?.and_then(|c| {
            let first: [f64; 6] = c.get(0..6)?.try_into().ok()?;
            first.iter().all(|v| v.is_finite()).then(|| Intrinsics::from_array(first))
        });
        let spread = |t: &Option<(hand::HandTrack, Vec<f64>)>| t.as_ref().map(|(t, _)| t.gripper_spread_m);
        let [left, right] = [spread(&tracks[0]), spread(&tracks[1])];
        let presence_of = |h: &str| self.require(data, &format!("{h}_presence"), 1);
        let (pl, pr) = (presence_of("left")?, presence_of("right")?);
        let seen = |present: bool, p: Option<&[f64]>, t: usize| {
            present && p.is_none_or(|p| p[t] >= self.hand.presence_min)
        };
        let (has_l, has_r) = (tracks[0].is_some(), tracks[1].is_some());
        let observed = (0..len).map(|t| [seen(has_l, pl, t), seen(has_r, pr, t)]).collect();
        let mut tracks = tracks.into_iter();
        let joints = [tracks.next().flatten().map(|t| t.1), tracks.next().flatten().map(|t| t.1)];
        Ok(EpisodeActions {
            actions,
            hand_joints: joints,
            gripper_spread_m: [left, right],
            intrinsics,
            quat_norm_error: None,
            observed,
        })
    }

    fn convert_arms(&self, data: &EpisodeColumns) -> Result<EpisodeActions, (String, String)> {
        let len = data.len;
        let extrinsic_rows = match &self.extrinsic {
            Extrinsic::Static(_) => None,
            Extrinsic::Column(c) => {
                let (values, width) = data.numeric(c).ok_or_else(|| missing(c))?;
                if width != 12 && width != 16 {
                    return Err((
                        c.clone(),
                        format!("an extrinsic column needs 12 or 16 values per row, found {width}"),
                    ));
                }
                Some((values, width))
            }
        };
        let given = |t: usize| match (&self.extrinsic, extrinsic_rows) {
            (Extrinsic::Static(e), _) => *e,
            (_, Some((v, w))) => extrinsic_from_row(&v[t * w..t * w + 12]),
            _ => CameraFromSource::default(),
        };
        let extrinsic_at = |t: usize| if self.extrinsic_inverted { given(t).inverse() } else { given(t) };
        let orientation_width = match self.orientation {
            OrientationFormat::QuatXyzw | OrientationFormat::QuatWxyz => 4,
            OrientationFormat::Rot6d => 6,
            OrientationFormat::Euler => 3,
            OrientationFormat::Matrix => 9,
        };
        let mut arms: [Option<Vec<ArmBlock>>; 2] = [None, None];
        let mut quat_err: Vec<[f64; 2]> = vec![[0.0; 2]; len];
        let is_quat = matches!(self.orientation, OrientationFormat::QuatXyzw | OrientationFormat::QuatWxyz);
        for (arm, h) in [(Arm::Left, "left"), (Arm::Right, "right")] {
            let Some(pos) = self.require(data, &format!("{h}_position"), 3)? else { continue };
            let grip = self.require(data, &format!("{h}_gripper"), 1)?;
            let rot = match self.name {
                LayoutName::EefCam => self.require(data, &format!("{h}_rot6d"), 6)?,
                _ => self.require(data, &format!("{h}_orientation"), orientation_width)?,
            };
            let rot_role = if self.name == LayoutName::EefCam {
                format!("{h}_rot6d")
            } else {
                format!("{h}_orientation")
            };
            let rot = rot.ok_or_else(|| missing(&self.columns[&rot_role]))?;
            let blocks = (0..len)
                .map(|t| {
                    let p = [0, 1, 2].map(|c| pos[3 * t + c] * self.metres_per_unit);
                    let g = grip.map_or(1.0, |g| self.gripper.openness(g[t]));
                    if self.name == LayoutName::EefCam {
                        let r6: [f64; 6] = rot[6 * t..6 * t + 6].try_into().expect("width 6");
                        return action::eef_cam_arm(p, r6, g);
                    }
                    let o = &rot[orientation_width * t..orientation_width * (t + 1)];
                    if is_quat {
                        quat_err[t][arm.index()] = rotation::quat_norm_error(o.try_into().expect("width 4"));
                    }
                    action::eef_pose_arm(p, &self.orientation_of(o), g, &extrinsic_at(t))
                })
                .collect();
            arms[arm.index()] = Some(blocks);
        }
        if arms.iter().all(Option::is_none) {
            return Err(missing(&self.columns["left_position"]));
        }
        let at = |a: &Option<Vec<ArmBlock>>, t: usize| a.as_ref().map_or(ArmBlock::ABSENT, |b| b[t]);
        let actions =
            (0..len).map(|t| UnifiedAction::from_arms(&at(&arms[0], t), &at(&arms[1], t))).collect();
        Ok(EpisodeActions { quat_norm_error: is_quat.then_some(quat_err), ..EpisodeActions::plain(actions) })
    }

    fn orientation_of(&self, o: &[f64]) -> Orientation {
        match self.orientation {
            OrientationFormat::QuatXyzw => Orientation::Quat([o[0], o[1], o[2], o[3]], QuatOrder::Xyzw),
            OrientationFormat::QuatWxyz => Orientation::Quat([o[0], o[1], o[2], o[3]], QuatOrder::Wxyz),
            OrientationFormat::Rot6d => Orientation::Rot6d(o.try_into().expect("width 6")),
            OrientationFormat::Euler => Orientation::Euler([o[0], o[1], o[2]], self.euler),
            OrientationFormat::Matrix => Orientation::Matrix(o.try_into().expect("width 9")),
        }
    }
}

fn missing(column: &str) -> (String, String) {
    (
        column.to_owned(),
        "column not found (set `[source.columns]` if the dataset names it differently)".to_owned(),
    )
}

fn extrinsic_from_row(v: &[f64]) -> CameraFromSource {
    CameraFromSource {
        rotation: Matrix3::new(v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10]),
        translation: Vector3::new(v[3], v[7], v[11]),
    }
}

fn parse_euler(e: &EulerConfig) -> Result<EulerConvention, String> {
    let axes: Vec<Axis> = e
        .axes
        .chars()
        .map(|c| match c.to_ascii_lowercase() {
            'x' => Ok(Axis::X),
            'y' => Ok(Axis::Y),
            'z' => Ok(Axis::Z),
            other => Err(format!("euler.axes: `{other}` is not x, y or z")),
        })
        .collect::<Result<_, _>>()?;
    let axes: [Axis; 3] =
        axes.try_into().map_err(|_| format!("euler.axes: `{}` needs three letters", e.axes))?;
    Ok(EulerConvention { axes, extrinsic: e.extrinsic })
}

fn parse_extrinsic(e: &ExtrinsicConfig) -> Result<Extrinsic, String> {
    if let Some(c) = &e.column {
        return Ok(Extrinsic::Column(c.clone()));
    }
    let euler = e.euler.as_ref().map(parse_euler).transpose()?.unwrap_or_default();
    let rotation = match (e.rotation, e.quat_xyzw, e.quat_wxyz, e.rpy) {
        (Some(r), None, None, None) => {
            let m = rotation::matrix_from_row_major(&r);
            let err = rotation::matrix_orthonormality_error(&m);
            if err > 1e-6 {
                return Err(format!("extrinsic.rotation: not a rotation (orthonormality error {err:.2e})"));
            }
            m
        }
        (None, Some(q), None, None) => {
            rotation::matrix_from_quat(q, QuatOrder::Xyzw).ok_or("extrinsic.quat_xyzw: zero quaternion")?
        }
        (None, None, Some(q), None) => {
            rotation::matrix_from_quat(q, QuatOrder::Wxyz).ok_or("extrinsic.quat_wxyz: zero quaternion")?
        }
        (None, None, None, Some(rpy)) => euler.to_matrix(rpy),
        (None, None, None, None) => Matrix3::identity(),
        _ => return Err("extrinsic: give one of rotation, quat_xyzw, quat_wxyz, rpy".to_owned()),
    };
    Ok(Extrinsic::Static(CameraFromSource { rotation, translation: Vector3::from(e.translation) }))
}

/// One episode in the unified representation, with what the views and rules need besides.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeActions {
    pub actions: Vec<UnifiedAction>,
    /// `hand_pose`: the raw joints per hand (L × 63, camera frame) for the skeleton.
    pub hand_joints: [Option<Vec<f64>>; 2],
    /// `hand_pose`: per hand the gripper spread d90 − d10 (the fix-up applies below τ_grip).
    pub gripper_spread_m: [Option<f64>; 2],
    /// Per-episode intrinsics from the layout's camera column.
    pub intrinsics: Option<Intrinsics>,
    /// Where quaternions are stored: |‖q‖ − 1| per step and arm.
    pub quat_norm_error: Option<Vec<[f64; 2]>>,
    /// Per step and arm: the source says the arm is there (hand presence ≥ threshold; the
    /// arm's columns exist; the stored activity flag). Observed but non-finite is a defect.
    pub observed: Vec<[bool; 2]>,
}

impl EpisodeActions {
    /// Turn positions, orientations and hand joints given in `from`'s camera axes into
    /// OpenCV's (a rotation, so rot6d stays orthonormal and the gripper spread unchanged).
    fn convert_to_opencv(&mut self, from: CameraConvention) {
        let r = from.opencv_from_this();
        for a in &mut self.actions {
            for arm in Arm::BOTH {
                let o = arm.offset();
                for k in [o, o + 3, o + 6] {
                    let v = r * Vector3::new(a.0[k], a.0[k + 1], a.0[k + 2]);
                    a.0[k..k + 3].copy_from_slice(v.as_slice());
                }
            }
        }
        for joints in self.hand_joints.iter_mut().flatten() {
            for j in joints.chunks_exact_mut(3) {
                let v = r * Vector3::new(j[0], j[1], j[2]);
                j.copy_from_slice(v.as_slice());
            }
        }
    }

    fn plain(actions: Vec<UnifiedAction>) -> Self {
        let observed = actions.iter().map(|a| [a.is_active(Arm::Left), a.is_active(Arm::Right)]).collect();
        Self {
            observed,
            actions,
            hand_joints: [None, None],
            gripper_spread_m: [None, None],
            intrinsics: None,
            quat_norm_error: None,
        }
    }
}
