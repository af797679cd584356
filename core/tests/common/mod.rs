//! Test helpers shared by the core integration tests.
#![allow(dead_code)]

use acego_core::Matrix3;
use nalgebra::{Rotation3, Unit, Vector3};

/// A small deterministic generator (SplitMix64) so the "random" cases are reproducible.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    pub fn rotation(&mut self) -> Matrix3<f64> {
        let axis = Vector3::new(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
        let angle = self.range(-3.1, 3.1);
        *Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle).matrix()
    }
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
