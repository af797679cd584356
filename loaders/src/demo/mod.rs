//! The built-in demo mixture (`acego-view demo --out DIR`): a LeRobot v3.0 human source
//! (layout `hand_pose`, 30 fps, camera frames as `image` features) and a robot source (layout
//! `eef_cam`, 20 fps) of the project's bimanual robot, plus `mixture.toml`. Deterministic.
//! Some episodes carry one known, injected defect each (see [`DEFECTS`]); the others are clean,
//! including one whose right hand is legitimately undetected for a while.

pub mod alignment;
mod human;
pub mod raster;
mod robot;

use std::collections::BTreeMap;

use acego_core::action::UnifiedAction;
use acego_core::action::hand::HandParams;

use crate::lerobot::writer::{DatasetSpec, EpisodeRows, FeatureDef, FeatureKind};
use human::HumanDefect;

pub const HUMAN_SOURCE: &str = "ego_demo";
pub const ROBOT_SOURCE: &str = "robot_demo";
pub const HUMAN_CAMERA: &str = "observation.images.ego";
pub const ROBOT_CAMERA: &str = "observation.images.head";
pub const ROBOT_URDF_PATH: &str = "robots/acego_bimanual/acego_bimanual.urdf";

/// `(source, episode_index, rule that must catch it)` for every injected defect. Every
/// other episode is clean and must be kept.
pub const DEFECTS: [(&str, usize, &str); 11] = [
    (HUMAN_SOURCE, 3, "duration"),
    (HUMAN_SOURCE, 4, "duration"),
    (HUMAN_SOURCE, 5, "complete.finite"),
    (HUMAN_SOURCE, 6, "static"),
    (HUMAN_SOURCE, 7, "spike"),
    (HUMAN_SOURCE, 8, "bimanual"),
    (HUMAN_SOURCE, 9, "projection"),
    (HUMAN_SOURCE, 10, "gripper_degenerate"),
    (HUMAN_SOURCE, 11, "caption"),
    (ROBOT_SOURCE, 2, "complete.quat"),
    (ROBOT_SOURCE, 3, "complete.contiguous"),
];

/// The human episodes: (name, narration, seconds, defect).
const HUMAN_EPISODES: [(&str, &str, f64, HumanDefect); 13] = [
    ("clean pick", "pick up the red cube", 5.0, HumanDefect::None),
    ("clean pour", "pour water into the cup", 6.0, HumanDefect::None),
    ("right hand undetected for 0.5 s (not a defect)", "fold the towel", 5.0, HumanDefect::Undetected),
    ("too short (3 s)", "pick up the red cube", 3.0, HumanDefect::TooShort),
    ("too long (31 s)", "wipe the table with the sponge", 31.0, HumanDefect::TooLong),
    ("NaN joints while the hand is present", "open the drawer", 5.0, HumanDefect::NanWhileActive),
    ("static: the hands do not move", "pick up the red cube", 5.0, HumanDefect::Static),
    ("tracking spikes on 4% of frames", "put the cup on the plate", 6.0, HumanDefect::Spikes),
    ("left and right hands swapped", "fold the towel", 5.0, HumanDefect::SwappedHands),
    ("hands outside the image", "pick up the red cube", 5.0, HumanDefect::OffImage),
    ("closed fist: degenerate gripper", "hold the bottle", 5.0, HumanDefect::ClosedFist),
    ("narration without verb or object", "clip 0042", 5.0, HumanDefect::NoCaption),
    ("clean stack", "stack the blue block on the red cube", 7.0, HumanDefect::None),
];

/// The robot episodes: (name, task, defect).
const ROBOT_EPISODES: [(&str, &str, RobotDefect); 4] = [
    ("clean pick", "pick up the red cube", RobotDefect::None),
    ("clean place", "put the blue block in the box", RobotDefect::None),
    ("rot6d columns not orthonormal (second column ×1.05)", "pick up the red cube", RobotDefect::BrokenRot6d),
    ("timestamps jump by 0.25 s at frame 60", "open the drawer", RobotDefect::TimeJump),
];
const ROBOT_SECONDS: f64 = 6.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RobotDefect {
    None,
    BrokenRot6d,
    TimeJump,
}

/// One generated episode and what the loaders must recover from it.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoEpisode {
    pub source: &'static str,
    pub episode_index: usize,
    pub name: &'static str,
    /// The rule that must catch it (`None`: clean, must be kept).
    pub expected_rule: Option<&'static str>,
    /// The unified actions the generator intended.
    pub intended: Vec<UnifiedAction>,
}

/// The demo's files (paths relative to the output folder) and its episodes.
#[derive(Debug, Clone)]
pub struct Demo {
    pub files: Vec<(String, Vec<u8>)>,
    pub episodes: Vec<DemoEpisode>,
}

fn expected(source: &str, episode: usize) -> Option<&'static str> {
    DEFECTS.iter().find(|(s, e, _)| *s == source && *e == episode).map(|d| d.2)
}

fn push_f32(rows: &mut EpisodeRows, name: &str, values: impl IntoIterator<Item = f64>) {
    rows.floats.entry(name.to_owned()).or_default().extend(values.into_iter().map(|v| v as f32));
}

/// How a generated source's files depart from the truth its frames show (the alignment
/// demo's injected mistakes; the main demo uses [`Variant::TRUE`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Variant {
    /// Stored positions (and hand joints) are `axes · p · units` of the true camera-frame `p`.
    pub axes: nalgebra::Matrix3<f64>,
    pub units: f64,
    /// Row t holds the frame of step t − lag (the video runs behind the data).
    pub lag: usize,
    /// Robots: positions and orientations stored in a base frame s, T_cam←s given.
    pub base: Option<acego_core::transform::CameraFromSource>,
}

impl Variant {
    pub const TRUE: Variant = Variant {
        axes: nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        units: 1.0,
        lag: 0,
        base: None,
    };

    fn store(&self, p: [f64; 3]) -> [f64; 3] {
        let v = self.axes * nalgebra::Vector3::from(p) * self.units;
        [v.x, v.y, v.z]
    }

    /// Frames of `items` with the variant's lag.
    fn frames<T: Sync>(
        &self,
        items: &[T],
        frame: impl Fn(&T) -> raster::Canvas + Sync,
    ) -> (Vec<Vec<u8>>, crate::lerobot::stats::FeatureStats) {
        let shown: Vec<&T> = (0..items.len()).map(|t| &items[t.saturating_sub(self.lag)]).collect();
        raster::encode_frames(&shown, |i| frame(i))
    }
}

fn human_source() -> Result<(DatasetSpec, Vec<DemoEpisode>), String> {
    human_spec(&HUMAN_EPISODES, &Variant::TRUE)
}

fn human_spec(
    list: &[(&'static str, &'static str, f64, HumanDefect)],
    variant: &Variant,
) -> Result<(DatasetSpec, Vec<DemoEpisode>), String> {
    let params = HandParams::default();
    let mut features = crate::lerobot::writer::hand_pose_features();
    let camera_names = ["fx", "fy", "cx", "cy", "width", "height"].map(str::to_owned).to_vec();
    features.push(FeatureDef {
        name: "action.hand_pose.camera".into(),
        kind: FeatureKind::Float32(6),
        names: Some(camera_names),
    });
    features.push(FeatureDef {
        name: HUMAN_CAMERA.into(),
        kind: FeatureKind::Image { height: 240, width: 320 },
        names: None,
    });
    let mut episodes = Vec::new();
    let mut demo = Vec::new();
    for (i, &(name, task, seconds, defect)) in list.iter().enumerate() {
        let len = (seconds * human::FPS).round() as usize;
        let steps: Vec<[human::HandPose; 2]> =
            (0..len).map(|k| human::hands_at(k, defect, 0.7 * i as f64)).collect();
        let mut rows = EpisodeRows { task: task.to_owned(), length: len, ..Default::default() };
        for (side, h) in [(acego_core::action::Arm::Left, "left"), (acego_core::action::Arm::Right, "right")]
        {
            let hands = || steps.iter().map(|s| &s[side.index()]);
            push_f32(
                &mut rows,
                &format!("action.hand_pose.{h}.joints_cam"),
                hands().flat_map(|p| {
                    p.joints(side)
                        .chunks_exact(3)
                        .flat_map(|j| variant.store([j[0], j[1], j[2]]))
                        .collect::<Vec<_>>()
                }),
            );
            push_f32(&mut rows, &format!("action.hand_pose.{h}.presence"), hands().map(|p| p.presence));
            push_f32(
                &mut rows,
                &format!("action.hand_pose.{h}.visible"),
                hands().map(|p| if p.nan_joints { 0.0 } else { 1.0 }),
            );
        }
        push_f32(&mut rows, "action.hand_pose.camera", steps.iter().flat_map(|_| human::camera_row()));
        let (frames, stats) = variant.frames(&steps, human::render);
        rows.images.insert(HUMAN_CAMERA.into(), frames);
        rows.camera_stats.insert(HUMAN_CAMERA.into(), stats);
        let degenerate = defect == HumanDefect::ClosedFist;
        demo.push(DemoEpisode {
            source: HUMAN_SOURCE,
            episode_index: i,
            name,
            expected_rule: expected(HUMAN_SOURCE, i),
            intended: human::intended(&steps, &params, [degenerate; 2]),
        });
        episodes.push(rows);
    }
    Ok((DatasetSpec { fps: human::FPS, robot_type: "human".into(), features, episodes }, demo))
}

fn robot_source() -> Result<(DatasetSpec, Vec<DemoEpisode>), String> {
    robot_spec(&ROBOT_EPISODES, &Variant::TRUE)
}

/// Column names of a robot arm's position and orientation: camera frame (`eef_cam`), or a
/// base frame with quaternions (`eef_pose`).
fn robot_columns(h: &str, variant: &Variant) -> [(String, usize); 2] {
    match variant.base {
        None => [(format!("action.{h}_eef_pos_cam"), 3), (format!("action.{h}_eef_rot6d_cam"), 6)],
        Some(_) => [(format!("action.{h}_eef_pos"), 3), (format!("action.{h}_eef_quat"), 4)],
    }
}

fn robot_spec(
    list: &[(&'static str, &'static str, RobotDefect)],
    variant: &Variant,
) -> Result<(DatasetSpec, Vec<DemoEpisode>), String> {
    let g = robot::graph();
    let mut features = Vec::new();
    for h in ["left", "right"] {
        for (name, width) in robot_columns(h, variant) {
            features.push(FeatureDef { name, kind: FeatureKind::Float32(width), names: None });
        }
        features.push(FeatureDef {
            name: format!("action.{h}_gripper"),
            kind: FeatureKind::Float32(1),
            names: None,
        });
    }
    let joint_names = robot::STATE_JOINTS.map(str::to_owned).to_vec();
    features.push(FeatureDef {
        name: "observation.state".into(),
        kind: FeatureKind::Float32(12),
        names: Some(joint_names),
    });
    features.push(FeatureDef {
        name: ROBOT_CAMERA.into(),
        kind: FeatureKind::Image { height: 240, width: 320 },
        names: None,
    });
    let len = (ROBOT_SECONDS * robot::FPS).round() as usize;
    let mut episodes = Vec::new();
    let mut demo = Vec::new();
    for (i, &(name, task, defect)) in list.iter().enumerate() {
        let mut rows = EpisodeRows { task: task.to_owned(), length: len, ..Default::default() };
        let mut intended = Vec::with_capacity(len);
        let mut all_poses = Vec::with_capacity(len);
        for k in 0..len {
            let joints = robot::joints_at(k, 0.9 * i as f64);
            let poses = robot::link_poses(&g, &joints);
            let mut a = robot::action_of(&poses, &joints);
            if defect == RobotDefect::BrokenRot6d {
                for arm_offset in [0, acego_core::action::ARM_DIM] {
                    for c in 6..9 {
                        a.0[arm_offset + c] *= 1.05;
                    }
                }
            }
            push_f32(&mut rows, "observation.state", joints);
            all_poses.push(poses);
            intended.push(a);
        }
        for arm in acego_core::action::Arm::BOTH {
            let h = arm.name();
            let [(position, _), (orientation, _)] = robot_columns(h, variant);
            let stored = |a: &UnifiedAction| -> ([f64; 3], Vec<f64>) {
                let block = a.arm(arm);
                let Some(t) = variant.base else {
                    return (variant.store(block.position), block.rot6d.to_vec());
                };
                let p_s = t.position_to_source(&nalgebra::Vector3::from(block.position));
                let r = acego_core::rotation::matrix_from_rot6d(&block.rot6d)
                    .unwrap_or_else(nalgebra::Matrix3::identity);
                let q = acego_core::rotation::quat_from_matrix(
                    &t.rotation_to_source(&r),
                    acego_core::rotation::QuatOrder::Xyzw,
                );
                (variant.store([p_s.x, p_s.y, p_s.z]), q.to_vec())
            };
            push_f32(&mut rows, &position, intended.iter().flat_map(|a| stored(a).0));
            push_f32(&mut rows, &orientation, intended.iter().flat_map(|a| stored(a).1));
            push_f32(&mut rows, &format!("action.{h}_gripper"), intended.iter().map(|a| a.gripper(arm)));
        }
        if defect == RobotDefect::TimeJump {
            let ts = (0..len).map(|k| k as f64 / robot::FPS + if k >= 60 { 0.25 } else { 0.0 });
            rows.timestamps = Some(ts.map(|t| t as f32).collect());
        }
        let (frames, stats) = variant.frames(&all_poses, robot::render);
        rows.images.insert(ROBOT_CAMERA.into(), frames);
        rows.camera_stats.insert(ROBOT_CAMERA.into(), stats);
        demo.push(DemoEpisode {
            source: ROBOT_SOURCE,
            episode_index: i,
            name,
            expected_rule: expected(ROBOT_SOURCE, i),
            intended,
        });
        episodes.push(rows);
    }
    Ok((DatasetSpec { fps: robot::FPS, robot_type: "acego_bimanual".into(), features, episodes }, demo))
}

/// The demo's `mixture.toml`, with the injected defects listed as comments.
pub fn mixture_toml() -> String {
    let mut defects = String::new();
    let names: BTreeMap<(&str, usize), &str> = HUMAN_EPISODES
        .iter()
        .enumerate()
        .map(|(i, e)| ((HUMAN_SOURCE, i), e.0))
        .chain(ROBOT_EPISODES.iter().enumerate().map(|(i, e)| ((ROBOT_SOURCE, i), e.0)))
        .collect();
    for ((source, episode), name) in &names {
        let rule = expected(source, *episode)
            .map_or_else(|| "clean, kept".to_owned(), |r| format!("caught by `{r}`"));
        defects.push_str(&format!("#   {source} episode {episode:>2}: {name} — {rule}\n"));
    }
    let t = acego_core::qc::QcThresholds::default();
    format!(
        r#"# acego-view demo mixture, written by `acego-view demo` (deterministic).
#
# Episodes and their injected defects:
{defects}
[[source]]
name = "{HUMAN_SOURCE}"
kind = "human_video"
path = "{HUMAN_SOURCE}"
layout = "hand_pose"
weight = 0.3
[source.camera]
key = "{HUMAN_CAMERA}"
convention = "opencv"
intrinsics_column = "action.hand_pose.camera"

[[source]]
name = "{ROBOT_SOURCE}"
kind = "robot"
path = "{ROBOT_SOURCE}"
layout = "eef_cam"
weight = 0.7
robot = "acego_bimanual"
[source.camera]
key = "{ROBOT_CAMERA}"
convention = "opencv"
fx = {fx:.1}
fy = {fy:.1}
cx = {cx:.1}
cy = {cy:.1}

[robots.acego_bimanual]
urdf = "{ROBOT_URDF_PATH}"
base_link = "base_link"
left_ee = "left_hand_link"
right_ee = "right_hand_link"
aliases = ["acego-bimanual", "demo_bimanual"]
package_roots = ["robots"]

[qc]
duration_min_s = {dmin:.1}
duration_max_s = {dmax:.1}
spike_sigma = {ks:.1}
spike_fraction = {rs}
static_energy = {es:e}
projection_min_fraction = {pm}
"#,
        fx = robot::INTRINSICS.fx,
        fy = robot::INTRINSICS.fy,
        cx = robot::INTRINSICS.cx,
        cy = robot::INTRINSICS.cy,
        dmin = t.duration_min_s,
        dmax = t.duration_max_s,
        ks = t.spike_sigma,
        rs = t.spike_fraction,
        es = t.static_energy,
        pm = t.projection_min_fraction,
    )
}

/// The demo and its files as an in-memory byte source (tests, the web build).
pub fn in_memory() -> Result<(Demo, crate::MemorySource), String> {
    let demo = build()?;
    let mut files = crate::MemorySource::new();
    for (path, bytes) in &demo.files {
        files.insert(path, bytes.clone());
    }
    Ok((demo, files))
}

/// Generate the whole demo in memory.
pub fn build() -> Result<Demo, String> {
    let (human, mut episodes) = human_source()?;
    let (robot, robot_episodes) = robot_source()?;
    episodes.extend(robot_episodes);
    let mut files = Vec::new();
    for (root, spec) in [(HUMAN_SOURCE, &human), (ROBOT_SOURCE, &robot)] {
        files.extend(spec.write()?.into_iter().map(|(p, b)| (format!("{root}/{p}"), b)));
    }
    files.push((ROBOT_URDF_PATH.to_owned(), robot::URDF.as_bytes().to_vec()));
    files.push(("mixture.toml".to_owned(), mixture_toml().into_bytes()));
    Ok(Demo { files, episodes })
}
