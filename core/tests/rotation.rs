mod common;

use acego_core::rotation::*;
use common::{Rng, assert_close, assert_matrix_close, random_rotation};

#[test]
fn rot6d_round_trip_on_random_rotations() {
    let mut rng = Rng(7);
    for _ in 0..1000 {
        let r = random_rotation(&mut rng);
        let r6 = rot6d_from_matrix(&r);
        assert_eq!(r6[0..3], [r[(0, 0)], r[(1, 0)], r[(2, 0)]], "first column");
        assert_eq!(r6[3..6], [r[(0, 1)], r[(1, 1)], r[(2, 1)]], "second column");
        let back = matrix_from_rot6d(&r6).expect("valid rot6d");
        assert!((back - r).abs().max() < 1e-9);
        assert!(rot6d_orthonormality_error(&r6) < 1e-12);
        assert!(matrix_orthonormality_error(&back) < 1e-12);
    }
}

#[test]
fn gram_schmidt_repairs_a_skewed_rot6d_and_rejects_degenerate_ones() {
    let r = matrix_from_rot6d(&[2.0, 0.0, 0.0, 1.0, 3.0, 0.0]).unwrap();
    assert_matrix_close(&r, &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], 1e-12);
    assert!(matrix_from_rot6d(&[1.0, 0.0, 0.0, 2.0, 0.0, 0.0]).is_none(), "parallel columns");
    assert!(matrix_from_rot6d(&[0.0; 6]).is_none());
    // A broken rot6d: second column scaled by 1.1 and tilted.
    let err = rot6d_orthonormality_error(&[1.0, 0.0, 0.0, 0.1, 1.1, 0.0]);
    assert_close(err, (0.01f64 + 1.21).sqrt() - 1.0, 1e-12, "norm error of column b");
    assert!(rot6d_orthonormality_error(&[f64::NAN, 0.0, 0.0, 0.0, 1.0, 0.0]).is_nan());
}

#[test]
fn quaternion_conventions_match_scipy() {
    // scipy Rotation.from_quat([0.1, -0.2, 0.3, 0.9]) (xyzw, normalized) — tests/golden.
    let want = [
        [0.7263157894736842, -0.6105263157894737, -0.31578947368421056],
        [0.5263157894736842, 0.7894736842105263, -0.3157894736842105],
        [0.4421052631578947, 0.06315789473684214, 0.8947368421052632],
    ];
    let xyzw = matrix_from_quat([0.1, -0.2, 0.3, 0.9], QuatOrder::Xyzw).unwrap();
    assert_matrix_close(&xyzw, &want, 1e-12);
    let wxyz = matrix_from_quat([0.9, 0.1, -0.2, 0.3], QuatOrder::Wxyz).unwrap();
    assert_matrix_close(&wxyz, &want, 1e-12);
    // Hand-checked: 90° about z, xyzw = [0, 0, sin45, cos45], maps x to y.
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let rz = matrix_from_quat([0.0, 0.0, s, s], QuatOrder::Xyzw).unwrap();
    assert_matrix_close(&rz, &[[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], 1e-12);
    assert_eq!(
        quat_from_matrix(&rz, QuatOrder::Wxyz).map(|c| (c * 1e9).round()),
        [s, 0.0, 0.0, s].map(|c| (c * 1e9).round())
    );
    assert!(matrix_from_quat([0.0; 4], QuatOrder::Xyzw).is_none());
    assert_close(quat_norm_error([0.0, 0.0, 0.0, 1.002]), 0.002, 1e-12, "norm error");
}

#[test]
fn euler_conventions_match_scipy_and_urdf_rpy() {
    let e = [0.3, -0.5, 1.2];
    // scipy from_euler("xyz") is extrinsic and equals URDF rpy.
    let extrinsic_xyz = [
        [0.31799884649448174, -0.9417497709439282, 0.10947192587708207],
        [0.8179412488450797, 0.2141223485536774, -0.533969786867767],
        [0.4794255386042029, 0.2593433800522307, 0.8383866435942033],
    ];
    assert_matrix_close(&EulerConvention::default().to_matrix(e), &extrinsic_xyz, 1e-12);
    let intrinsic = EulerConvention { axes: [Axis::X, Axis::Y, Axis::Z], extrinsic: false };
    let intrinsic_xyz = [
        [0.31799884649448174, -0.8179412488450797, -0.47942553860420295],
        [0.8390721252876092, 0.4782248213846897, -0.25934338005223073],
        [0.44140084072587943, -0.319801709891196, 0.8383866435942033],
    ];
    assert_matrix_close(&intrinsic.to_matrix(e), &intrinsic_xyz, 1e-12);
    let zyx = EulerConvention { axes: [Axis::Z, Axis::Y, Axis::X], extrinsic: true };
    let extrinsic_zyx = [
        [0.8383866435942033, -0.25934338005223073, -0.47942553860420295],
        [-0.319801709891196, 0.4782248213846897, -0.8179412488450797],
        [0.44140084072587943, 0.8390721252876092, 0.31799884649448174],
    ];
    assert_matrix_close(&zyx.to_matrix(e), &extrinsic_zyx, 1e-12);
    // URDF example: rpy = (0, 0, π/2) turns x into y; rpy = (π/2, 0, 0) turns y into z.
    let yaw = EulerConvention::default().to_matrix([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
    assert_matrix_close(&yaw, &[[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], 1e-12);
    let roll = EulerConvention::default().to_matrix([std::f64::consts::FRAC_PI_2, 0.0, 0.0]);
    assert_matrix_close(&roll, &[[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]], 1e-12);
}
