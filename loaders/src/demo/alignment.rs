//! The alignment demo (`acego-view demo --alignment --out DIR`): a mixture of small sources
//! whose frames show the demo's true motion while each one's files or config carry one known
//! calibration mistake, the kind the projection doctor must name. Deterministic.

use acego_core::rotation::{EulerConvention, QuatOrder, quat_from_matrix};
use acego_core::transform::CameraFromSource;
use nalgebra::{Matrix3, Vector3};

use super::{HUMAN_CAMERA, HUMAN_EPISODES, ROBOT_CAMERA, ROBOT_EPISODES, ROBOT_URDF_PATH, Variant};
use super::{human_spec, robot, robot_spec};
use crate::lerobot::writer::DatasetSpec;

/// A source of the alignment demo: its name, the mistake in words, and the config key whose
/// change undoes it (`None`: the source is right as it is).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    pub source: &'static str,
    pub mistake: &'static str,
    pub fix: Option<&'static str>,
}

pub const CASES: [Case; 10] = [
    Case { source: "correct", mistake: "none: files and config agree", fix: None },
    Case {
        source: "opengl_as_opencv",
        mistake: "joints stored in OpenGL camera axes, config says OpenCV",
        fix: Some("camera.convention"),
    },
    Case {
        source: "ros_as_opencv",
        mistake: "joints stored in the ROS body frame, config says OpenCV",
        fix: Some("camera.convention"),
    },
    Case { source: "millimetres", mistake: "joints stored in millimetres", fix: Some("position_unit") },
    Case {
        source: "video_lags_3",
        mistake: "each row's frame shows the step 3 rows earlier",
        fix: Some("camera.frame_offset"),
    },
    Case {
        source: "intrinsics_2x",
        mistake: "intrinsics given for an image twice the stream's size",
        fix: Some("camera.intrinsics_scale"),
    },
    Case {
        source: "extrinsic_inverted",
        mistake: "extrinsic given as T_s←cam",
        fix: Some("extrinsic.invert"),
    },
    Case {
        source: "quat_wxyz_as_xyzw",
        mistake: "extrinsic quaternion written wxyz under quat_xyzw",
        fix: Some("extrinsic.quat_wxyz"),
    },
    Case {
        source: "rpy_intrinsic",
        mistake: "extrinsic rpy given as intrinsic x-y-z angles, read as URDF's extrinsic ones",
        fix: Some("extrinsic.euler.extrinsic"),
    },
    Case {
        source: "principal_point_zero",
        mistake: "principal point given as (0, 0) instead of the image centre",
        fix: Some("camera.cx"),
    },
];

/// Whether a case is one of the robot sources (the others are human hand-pose sources).
fn is_robot(source: &str) -> bool {
    matches!(
        source,
        "intrinsics_2x"
            | "extrinsic_inverted"
            | "quat_wxyz_as_xyzw"
            | "rpy_intrinsic"
            | "principal_point_zero"
    )
}

/// The rpy angles of the `rpy_intrinsic` source's extrinsic, as intrinsic x-y-z angles.
const RPY: [f64; 3] = [-1.9, 0.3, 0.5];

/// The robot's base frame seen from its head camera (an oblique view, so no reading of the
/// extrinsic but the right one lands the trail).
fn camera_from_base() -> CameraFromSource {
    let rotation = EulerConvention::default().to_matrix(RPY);
    CameraFromSource { rotation, translation: Vector3::new(0.1, 0.5, 0.9) }
}

/// The `rpy_intrinsic` source's base frame: the same angles composed intrinsically.
fn camera_from_base_intrinsic() -> CameraFromSource {
    let rotation = EulerConvention { extrinsic: false, ..EulerConvention::default() }.to_matrix(RPY);
    CameraFromSource { rotation, ..camera_from_base() }
}

fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

/// The files of the alignment demo, paths relative to its folder (`mixture.toml` at the top).
pub fn build() -> Result<Vec<(String, Vec<u8>)>, String> {
    let humans = &HUMAN_EPISODES[..2];
    let robots = &ROBOT_EPISODES[..2];
    let t = camera_from_base();
    let opengl = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
    let ros_from_opencv = acego_core::camera::CameraConvention::RosBody.opencv_from_this().transpose();
    let truth = Variant::TRUE;
    let base = Variant { base: Some(t), ..truth };
    let specs: Vec<(&str, DatasetSpec)> = vec![
        ("correct", human_spec(humans, &truth)?.0),
        ("opengl_as_opencv", human_spec(humans, &Variant { axes: opengl, ..truth })?.0),
        ("ros_as_opencv", human_spec(humans, &Variant { axes: ros_from_opencv, ..truth })?.0),
        ("millimetres", human_spec(humans, &Variant { units: 1000.0, ..truth })?.0),
        ("video_lags_3", human_spec(humans, &Variant { lag: 3, ..truth })?.0),
        ("intrinsics_2x", robot_spec(robots, &truth)?.0),
        ("extrinsic_inverted", robot_spec(robots, &base)?.0),
        ("quat_wxyz_as_xyzw", robot_spec(robots, &base)?.0),
        (
            "rpy_intrinsic",
            robot_spec(robots, &Variant { base: Some(camera_from_base_intrinsic()), ..truth })?.0,
        ),
        ("principal_point_zero", robot_spec(robots, &truth)?.0),
    ];
    let mut files = Vec::new();
    for (root, spec) in &specs {
        files.extend(spec.write()?.into_iter().map(|(p, b)| (format!("{root}/{p}"), b)));
    }
    files.push((ROBOT_URDF_PATH.to_owned(), robot::URDF.as_bytes().to_vec()));
    files.push(("mixture.toml".to_owned(), mixture_toml(&t).into_bytes()));
    Ok(files)
}

fn mixture_toml(t: &CameraFromSource) -> String {
    let mut out = String::from(
        "# acego-view alignment demo, written by `acego-view demo --alignment` (deterministic).\n\
         # Every source's frames show the true motion; all but `correct` carry one mistake:\n",
    );
    for c in CASES {
        out.push_str(&format!("#   {:<20} {}\n", c.source, c.mistake));
    }
    out.push_str("# `acego-view doctor projection` names each one.\n");
    let q = quat_from_matrix(&t.rotation, QuatOrder::Xyzw);
    let inverse = t.inverse();
    let qi = quat_from_matrix(&inverse.rotation, QuatOrder::Xyzw);
    let k = robot::INTRINSICS;
    for c in CASES {
        out.push_str(&format!("\n[[source]]\nname = \"{0}\"\npath = \"{0}\"\n", c.source));
        if !is_robot(c.source) {
            out.push_str(&format!(
                "kind = \"human_video\"\nlayout = \"hand_pose\"\n[source.camera]\nkey = \"{HUMAN_CAMERA}\"\nintrinsics_column = \"action.hand_pose.camera\"\n"
            ));
            continue;
        }
        let s = if c.source == "intrinsics_2x" { 2.0 } else { 1.0 };
        let (cx, cy) = if c.source == "principal_point_zero" { (0.0, 0.0) } else { (k.cx * s, k.cy * s) };
        let layout =
            if matches!(c.source, "intrinsics_2x" | "principal_point_zero") { "eef_cam" } else { "eef_pose" };
        out.push_str(&format!(
            "kind = \"robot\"\nlayout = \"{layout}\"\nrobot = \"acego_bimanual\"\n[source.camera]\nkey = \"{ROBOT_CAMERA}\"\nfx = {:?}\nfy = {:?}\ncx = {cx:?}\ncy = {cy:?}\n",
            k.fx * s,
            k.fy * s,
        ));
        let (quat, translation) = match c.source {
            "extrinsic_inverted" => (qi.to_vec(), inverse.translation),
            "quat_wxyz_as_xyzw" => (vec![q[3], q[0], q[1], q[2]], t.translation),
            _ => (Vec::new(), t.translation),
        };
        if !quat.is_empty() {
            out.push_str(&format!(
                "[source.extrinsic]\nquat_xyzw = {}\ntranslation = {}\n",
                list(&quat),
                list(translation.as_slice())
            ));
        } else if c.source == "rpy_intrinsic" {
            out.push_str(&format!(
                "[source.extrinsic]\nrpy = {}\ntranslation = {}\n",
                list(&RPY),
                list(translation.as_slice())
            ));
        }
    }
    out.push_str(&format!(
        "\n[robots.acego_bimanual]\nurdf = \"{ROBOT_URDF_PATH}\"\nbase_link = \"base_link\"\nleft_ee = \"left_hand_link\"\nright_ee = \"right_hand_link\"\npackage_roots = [\"robots\"]\n"
    ));
    out
}
