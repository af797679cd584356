mod common;

use acego_core::action::hand::{self, HandParams};
use acego_core::action::*;
use acego_core::rotation::{self, EulerConvention, QuatOrder, matrix_orthonormality_error};
use acego_core::transform::CameraFromSource;
use common::{Rng, assert_close, random_rotation};
use nalgebra::{Matrix3, Vector3};

#[test]
fn camera_from_source_round_trips_and_places_a_base_pose() {
    let mut rng = Rng(11);
    for _ in 0..200 {
        let t = CameraFromSource {
            rotation: random_rotation(&mut rng),
            translation: Vector3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)),
        };
        let p = Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let r = random_rotation(&mut rng);
        assert!((t.position_to_source(&t.position_to_camera(&p)) - p).norm() < 1e-9);
        let back = t.rotation_to_source(&t.rotation_to_camera(&r));
        assert!((back - r).abs().max() < 1e-9);
    }
    // Camera 1.5 m above the base looking straight down (camera z = base −z, x = base x):
    // a gripper on the table 0.4 m in front of the base lands 1.5 m ahead, 0.4 m to the side.
    let down = CameraFromSource {
        rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0),
        translation: Vector3::new(0.0, 0.0, 1.5),
    };
    assert_eq!(down.position_to_camera(&Vector3::new(0.4, 0.0, 0.0)), Vector3::new(0.4, 0.0, 1.5));
    assert_eq!(down.position_to_camera(&Vector3::new(0.0, 0.2, 0.1)), Vector3::new(0.0, -0.2, 1.4));
}

#[test]
fn eef_pose_applies_the_extrinsic_to_position_and_rotation() {
    let r_cs = EulerConvention::default().to_matrix([0.2, -0.4, 0.9]);
    let t = CameraFromSource { rotation: r_cs, translation: Vector3::new(0.1, -0.2, 0.8) };
    let q = [0.1, -0.2, 0.3, 0.9];
    let block = eef_pose_arm([0.3, 0.1, 0.2], &Orientation::Quat(q, QuatOrder::Xyzw), 0.7, &t);
    let want_p = r_cs * Vector3::new(0.3, 0.1, 0.2) + Vector3::new(0.1, -0.2, 0.8);
    assert!((Vector3::from(block.position) - want_p).norm() < 1e-12);
    let want_r = r_cs * rotation::matrix_from_quat(q, QuatOrder::Xyzw).unwrap();
    assert_eq!(block.rot6d, rotation::rot6d_from_matrix(&want_r));
    assert!(block.active && block.gripper == 0.7);
    let bad = eef_pose_arm([0.0; 3], &Orientation::Quat([0.0; 4], QuatOrder::Xyzw), 0.0, &t);
    assert!(bad.rot6d.iter().all(|c| c.is_nan()));
}

#[test]
fn ace16_converts_euler_to_rot6d_and_keeps_layout() {
    let row = [0.1, 0.2, 0.5, 0.3, -0.5, 1.2, 0.25, 1.0, -0.1, 0.0, 0.6, 0.0, 0.0, 0.0, 0.75, 0.0];
    let a = from_ace16(&row, &EulerConvention::default());
    assert_eq!(a.position(Arm::Left), Vector3::new(0.1, 0.2, 0.5));
    // First two columns of scipy's from_euler("xyz", [0.3, -0.5, 1.2]).
    let want = [
        0.31799884649448174,
        0.8179412488450797,
        0.4794255386042029,
        -0.9417497709439282,
        0.2141223485536774,
        0.2593433800522307,
    ];
    for (got, want) in a.rot6d(Arm::Left).iter().zip(want) {
        assert_close(*got, want, 1e-12, "rot6d from scipy");
    }
    assert_eq!(a.rot6d(Arm::Right), [1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    assert!(a.is_active(Arm::Left) && !a.is_active(Arm::Right));
    assert_eq!((a.gripper(Arm::Left), a.gripper(Arm::Right)), (0.25, 0.75));
    assert_eq!(a.0[ACTIVE], 1.0);
    assert_eq!(a.0[ARM_DIM + ACTIVE], 0.0);
}

#[test]
fn arx20_and_eef_cam_slices() {
    let row: [f64; 20] = std::array::from_fn(|i| i as f64);
    let a = from_arx20(&row);
    assert_eq!(a.position(Arm::Left), Vector3::new(0.0, 1.0, 2.0));
    assert_eq!(a.rot6d(Arm::Left), [3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
    assert_eq!(a.gripper(Arm::Left), 9.0);
    assert_eq!(a.position(Arm::Right), Vector3::new(10.0, 11.0, 12.0));
    assert_eq!(a.rot6d(Arm::Right), [13.0, 14.0, 15.0, 16.0, 17.0, 18.0]);
    assert_eq!(a.gripper(Arm::Right), 19.0);
    let b = eef_cam_arm([1.0, 2.0, 3.0], [1.0, 0.0, 0.0, 0.0, 1.1, 0.0], 0.5);
    assert_eq!(b.rot6d[4], 1.1, "stored rot6d is kept for the orthonormality rule");
    let names: Vec<String> = (0..ACTION_DIM).map(channel_name).collect();
    assert_eq!(names[0], "left.pos.x");
    assert_eq!(names[8], "left.rot6d.6");
    assert_eq!(names[9], "left.gripper");
    assert_eq!(names[21], "right.active");
    assert_eq!(GripperMap { closed: 0.08, open: 0.0 }.openness(0.02), 0.75);
}

/// A right hand lying palm-down in a y-left, z-up world: fingers along +x, thumb toward +y
/// (the left side of a right hand seen from above), back of the hand facing +z.
fn right_hand(thumb_palm_m: f64) -> Vec<f64> {
    let mut j = vec![[0.0f64; 3]; hand::HAND_JOINTS];
    for (finger, y) in [(1usize, 0.03), (2, 0.01), (3, 0.0), (4, -0.015)] {
        for k in 0..4 {
            j[1 + 4 * finger + k] = [0.05 + 0.03 * k as f64, y, 0.0];
        }
    }
    let palm: [f64; 3] = std::array::from_fn(|c| {
        (j[hand::INDEX_TIP][c] + j[hand::MIDDLE_TIP][c] + j[hand::RING_TIP][c]) / 3.0
    });
    for k in 0..4 {
        j[1 + k] = [0.02 + 0.01 * k as f64, 0.02 + 0.01 * k as f64, 0.0];
    }
    // Put the thumb tip at the requested distance from the palm, toward +y.
    j[hand::THUMB_TIP] = [palm[0], palm[1] + thumb_palm_m, 0.0];
    j.into_iter().flatten().collect()
}

fn mirror_left(right: &[f64]) -> Vec<f64> {
    right.chunks(3).flat_map(|p| [p[0], -p[1], p[2]]).collect()
}

#[test]
fn hand_frame_is_a_proper_rotation_pointing_the_right_ways() {
    let right = right_hand(0.07);
    let left = mirror_left(&right);
    for (joints, side) in [(&right, Arm::Right), (&left, Arm::Left)] {
        let r = hand::hand_frame(joints, side).expect("non-degenerate hand");
        assert!(matrix_orthonormality_error(&r) < 1e-12, "{side:?}");
        assert_close(r.determinant(), 1.0, 1e-12, "det");
        let palm = hand::palm_center(joints);
        let wrist = Vector3::new(joints[0], joints[1], joints[2]);
        assert!((r.column(0) - (palm - wrist).normalize()).norm() < 1e-12, "{side:?}: x = wrist → palm");
        assert!(r.column(2).dot(&Vector3::z()) > 0.99, "{side:?}: z is the back of the hand (+z)");
    }
    let collapsed = vec![0.0; hand::HAND_JOINT_FLOATS];
    assert!(hand::hand_frame(&collapsed, Arm::Right).is_none());
}

#[test]
fn gripper_proxy_and_degeneracy() {
    let p = HandParams::default();
    for (d, g) in [(0.04, 0.0), (0.07, 0.5), (0.10, 1.0), (0.13, 1.0), (0.0, 0.0)] {
        let joints = right_hand(d);
        assert_close(hand::thumb_palm_distance_m(&joints), d, 1e-12, "distance");
        assert_close(p.gripper_from_distance(d), g, 1e-12, &format!("g at d = {d}"));
    }
    // d90 − d10 of a linear ramp from 0.05 to 0.05 + s over 11 steps is 0.8 s.
    let ramp = |s: f64| (0..11).map(|i| 0.05 + s * f64::from(i) / 10.0).collect::<Vec<_>>();
    assert_close(HandParams::gripper_spread(&ramp(0.0186)), 0.8 * 0.0186, 1e-12, "spread");
    assert_close(HandParams::gripper_spread(&ramp(0.019)), 0.8 * 0.019, 1e-12, "spread");
    assert!(HandParams::gripper_spread(&[f64::NAN, f64::NAN]).is_nan(), "never-seen hand: no spread");
}

#[test]
fn hand_track_activity_from_presence_and_finite_joints() {
    let p = HandParams::default();
    let mut joints = Vec::new();
    let steps = [0.04, 0.10, 0.06, 0.08];
    for d in steps {
        joints.extend(right_hand(d));
    }
    joints[2 * hand::HAND_JOINT_FLOATS + 5] = f64::NAN; // step 2: a NaN joint
    let presence = [1.0, 0.9, 1.0, 0.4]; // step 3: presence below 0.5
    let track = hand::hand_track(&joints, &presence, Arm::Right, &p);
    let active: Vec<bool> = track.blocks.iter().map(|b| b.active).collect();
    assert_eq!(active, [true, true, false, false]);
    assert_eq!(track.blocks[0].gripper, 0.0);
    assert_eq!(track.blocks[1].gripper, 1.0);
    assert!(track.blocks[2].gripper.is_nan());
    // A clenched fist the whole episode: constant distance, zero spread; the raw gripper is
    // kept (the fix-up happens under the τ_grip in force, see the episode derivation).
    let fist: Vec<f64> = (0..5).flat_map(|_| right_hand(0.045)).collect();
    let t = hand::hand_track(&fist, &[1.0; 5], Arm::Right, &p);
    assert_eq!(t.gripper_spread_m, 0.0);
    assert!(t.blocks.iter().all(|b| (b.gripper - p.gripper_from_distance(0.045)).abs() < 1e-12));
    let a = UnifiedAction::from_arms(&ArmBlock::ABSENT, &t.blocks[0]);
    assert_eq!(a.position(Arm::Right), Vector3::zeros());
    assert!(!a.is_active(Arm::Left) && a.is_active(Arm::Right));
}
