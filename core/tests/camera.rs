mod common;

use acego_core::camera::*;
use common::assert_close;
use nalgebra::Vector3;

fn model(distortion: Distortion) -> CameraModel {
    let intrinsics = Intrinsics { fx: 500.0, fy: 450.0, cx: 320.0, cy: 240.0, width: 640.0, height: 480.0 };
    CameraModel { distortion, ..CameraModel::pinhole(intrinsics) }
}

const POINTS: [[f64; 3]; 3] = [[0.1, -0.2, 1.0], [-0.3, 0.25, 2.0], [0.4, 0.3, 0.8]];

#[test]
fn pinhole_with_fx_different_from_fy() {
    let cam = model(Distortion::None);
    let p = cam.project(Vector3::new(0.1, -0.2, 1.0));
    assert_close(p.u, 500.0 * 0.1 + 320.0, 1e-12, "u");
    assert_close(p.v, 450.0 * -0.2 + 240.0, 1e-12, "v");
    assert!(p.valid);
}

#[test]
fn behind_camera_and_outside_image_are_invalid() {
    let cam = model(Distortion::None);
    assert!(!cam.project(Vector3::new(0.0, 0.0, 0.0)).valid, "Z = 0");
    assert!(!cam.project(Vector3::new(0.0, 0.0, -1.0)).valid, "Z < 0");
    assert!(!cam.project(Vector3::new(f64::NAN, 0.0, 1.0)).valid, "NaN");
    // u = 500·0.7 + 320 = 670 ≥ 640.
    let right = cam.project(Vector3::new(0.7, 0.0, 1.0));
    assert!(!right.valid && (right.u - 670.0).abs() < 1e-9);
    // u = 0 is inside, u = W is not: [0, W) × [0, H).
    assert!(cam.project(Vector3::new(-0.64, 0.0, 1.0)).valid);
    assert!(!cam.project(Vector3::new(0.64, 0.0, 1.0)).valid);
    let traj = cam.project_trajectory(&[Some(Vector3::new(0.0, 0.0, 1.0)), None]);
    assert!(traj[0].valid && !traj[1].valid);
}

#[test]
fn brown_conrady_matches_opencv_project_points() {
    // cv2.projectPoints with dist = [k1, k2, p1, p2, k3] — tests/golden/core_golden.txt.
    let cam = model(Distortion::BrownConrady { k1: -0.2, k2: 0.05, p1: 0.001, p2: -0.002, k3: 0.01 });
    let want = [
        (369.4163125, 150.9831375),
        (245.46450775494384, 295.8901816837921),
        (551.821985244751, 396.9192931652069),
    ];
    for (p, (u, v)) in POINTS.iter().zip(want) {
        let got = cam.project(Vector3::from(*p));
        assert_close(got.u, u, 1e-6, "u");
        assert_close(got.v, v, 1e-6, "v");
    }
}

#[test]
fn kannala_brandt_matches_opencv_fisheye() {
    // cv2.fisheye.projectPoints with D = [k1..k4] — tests/golden/core_golden.txt.
    let cam = model(Distortion::KannalaBrandt { k1: 0.1, k2: -0.05, k3: 0.01, k4: -0.002 });
    let want = [
        (369.42315950767767, 151.03831288618022),
        (245.66157070012946, 295.7538219749029),
        (549.3876769500494, 394.83668194128336),
    ];
    for (p, (u, v)) in POINTS.iter().zip(want) {
        let got = cam.project(Vector3::from(*p));
        assert_close(got.u, u, 1e-6, "u");
        assert_close(got.v, v, 1e-6, "v");
    }
}

#[test]
fn opengl_points_are_converted_to_opencv() {
    // OpenGL looks down −z with y up: (0.1, 0.2, −1) is 1 m ahead, above the centre.
    let cam = model(Distortion::None);
    let to_cv = |p: Vector3<f64>| CameraConvention::OpenGl.to_opencv(p);
    let p = cam.project(to_cv(Vector3::new(0.1, 0.2, -1.0)));
    assert!(p.valid);
    assert_close(p.u, 500.0 * 0.1 + 320.0, 1e-12, "u");
    assert_close(p.v, 450.0 * -0.2 + 240.0, 1e-12, "v (up is smaller v)");
    assert_eq!(
        CameraConvention::OpenGl.to_opencv(Vector3::new(1.0, 2.0, 3.0)),
        Vector3::new(1.0, -2.0, -3.0)
    );
    assert!(!cam.project(to_cv(Vector3::new(0.0, 0.0, 1.0))).valid, "behind an OpenGL camera");
    // Orientations turn by the same half turn about x, which stays a rotation.
    let r = CameraConvention::OpenGl.rotation_to_opencv(&nalgebra::Matrix3::identity());
    assert_eq!(r.determinant(), 1.0);
    assert_eq!(r * Vector3::new(0.0, 1.0, 0.0), Vector3::new(0.0, -1.0, 0.0));
}
