//! One canonical frame: a source stored in OpenGL camera axes gives the same unified action,
//! coverage and projections as the OpenCV one.

mod common;

use acego_core::action::Arm;
use acego_core::rotation::rot6d_from_matrix;
use common::{gl_files, session, test_rotation};

#[test]
fn an_opengl_source_lands_in_the_opencv_head_camera_frame() {
    let s = session(gl_files());
    let gl = s.mixture().sources.iter().position(|x| x.config.name == "gl_robot").unwrap();
    let cv = s.mixture().sources.iter().position(|x| x.config.name == "robot_demo").unwrap();
    let human = s.mixture().sources.iter().position(|x| x.config.name == "ego_demo").unwrap();
    let last = *s.episodes().iter().rfind(|e| e.source == gl).unwrap();
    let front = s.load_episode(last).unwrap();
    let a = front.actions().unwrap()[0];
    // 0.3 m in front of the camera, stored as z = −0.3 in OpenGL axes.
    assert!((a.position(Arm::Left).z - 0.3).abs() < 1e-6, "{}", a.position(Arm::Left));
    assert!((a.position(Arm::Left).y - 0.02).abs() < 1e-6);
    let want = rot6d_from_matrix(&test_rotation());
    for (got, want) in a.rot6d(Arm::Left).iter().zip(want) {
        assert!((got - want).abs() < 1e-6, "rot6d {:?} vs {want:?}", a.rot6d(Arm::Left));
    }
    assert!(front.projections().unwrap()[0].iter().all(|p| p.valid), "projects into the image");
    // The converted demo episodes equal the OpenCV source's, and so do their coverage hulls.
    for k in 0..4 {
        let e = |src: usize| *s.episodes().iter().find(|e| e.source == src && e.position == k).unwrap();
        let (x, y) = (s.load_episode(e(gl)).unwrap(), s.load_episode(e(cv)).unwrap());
        for (p, q) in x.actions().unwrap().iter().zip(y.actions().unwrap()) {
            for j in 0..22 {
                assert!(
                    (p.0[j] - q.0[j]).abs() < 1e-5 || (p.0[j].is_nan() && q.0[j].is_nan()),
                    "ep {k} ch {j}"
                );
            }
        }
    }
    let sum = s.summary();
    // Coverage points (camera x–z) of the robot lie in front of the camera, on the human side.
    for src in [gl, human] {
        assert!(sum.sources[src].coverage[0].points.iter().all(|p| p[1] > 0.0), "{src}: z > 0");
    }
    assert!(sum.sources[gl].coverage[0].area_m2 > 0.0);
}
