//! Test helpers shared by the core integration tests.
#![allow(dead_code)]

use acego_core::Matrix3;
use nalgebra::{Rotation3, Unit, Vector3};

pub use acego_testkit::Rng;

/// A rotation about a random axis by a random angle in (-3.1, 3.1) rad.
pub fn random_rotation(rng: &mut Rng) -> Matrix3<f64> {
    let axis = Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
    let angle = rng.range(-3.1, 3.1);
    *Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle).matrix()
}

pub fn assert_close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b} (tol {tol})");
}

pub fn assert_matrix_close(a: &Matrix3<f64>, b: &[[f64; 3]; 3], tol: f64) {
    for r in 0..3 {
        for c in 0..3 {
            assert_close(a[(r, c)], b[r][c], tol, &format!("R[{r},{c}]"));
        }
    }
}
