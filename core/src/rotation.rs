//! Rotation parameterizations: quaternions, Euler angles, the continuous 6D form and checks.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

/// Component order of a stored quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QuatOrder {
    /// `[x, y, z, w]` (ROS, scipy).
    #[default]
    Xyzw,
    /// `[w, x, y, z]` (MuJoCo, Eigen constructor order).
    Wxyz,
}

/// Rotation matrix of a (not necessarily unit) quaternion; `None` when its norm is ~0.
pub fn matrix_from_quat(q: [f64; 4], order: QuatOrder) -> Option<Matrix3<f64>> {
    let (w, x, y, z) = match order {
        QuatOrder::Xyzw => (q[3], q[0], q[1], q[2]),
        QuatOrder::Wxyz => (q[0], q[1], q[2], q[3]),
    };
    let quat = Quaternion::new(w, x, y, z);
    if quat.norm().is_nan() || quat.norm() <= 1e-12 {
        return None;
    }
    Some(*UnitQuaternion::from_quaternion(quat).to_rotation_matrix().matrix())
}

/// Quaternion of a rotation matrix in the requested order, with w ≥ 0.
pub fn quat_from_matrix(r: &Matrix3<f64>, order: QuatOrder) -> [f64; 4] {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    let (w, x, y, z) = (s * q.w, s * q.i, s * q.j, s * q.k);
    match order {
        QuatOrder::Xyzw => [x, y, z, w],
        QuatOrder::Wxyz => [w, x, y, z],
    }
}

/// `| ‖q‖ − 1 |`, the quantity the `complete.quat` rule bounds by τ_quat.
pub fn quat_norm_error(q: [f64; 4]) -> f64 {
    (q.iter().map(|c| c * c).sum::<f64>().sqrt() - 1.0).abs()
}

/// A principal axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    fn unit(self) -> Vector3<f64> {
        match self {
            Axis::X => Vector3::x(),
            Axis::Y => Vector3::y(),
            Axis::Z => Vector3::z(),
        }
    }
}

/// How three stored angles compose into a rotation.
///
/// `angles[i]` rotates about `axes[i]`. Extrinsic: rotations about the fixed frame's axes,
/// applied in sequence, so `R = R(a2)·R(a1)·R(a0)`. Intrinsic: about the moving axes, so
/// `R = R(a0)·R(a1)·R(a2)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EulerConvention {
    pub axes: [Axis; 3],
    pub extrinsic: bool,
}

impl Default for EulerConvention {
    /// Extrinsic X-Y-Z, `R = Rz(ez)·Ry(ey)·Rx(ex)`: the URDF `rpy` convention (SPEC §3.2 [ours]).
    fn default() -> Self {
        Self { axes: [Axis::X, Axis::Y, Axis::Z], extrinsic: true }
    }
}

impl EulerConvention {
    /// Rotation matrix of three angles in radians.
    pub fn to_matrix(&self, angles: [f64; 3]) -> Matrix3<f64> {
        let r = |i: usize| {
            *Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(self.axes[i].unit()), angles[i])
                .matrix()
        };
        if self.extrinsic { r(2) * r(1) * r(0) } else { r(0) * r(1) * r(2) }
    }
}

/// The continuous 6D representation: first two columns of R, `[R[:,0]; R[:,1]]`.
pub fn rot6d_from_matrix(r: &Matrix3<f64>) -> [f64; 6] {
    [r[(0, 0)], r[(1, 0)], r[(2, 0)], r[(0, 1)], r[(1, 1)], r[(2, 1)]]
}

/// Rotation from a 6D vector by Gram–Schmidt (third column = cross product).
/// `None` when the two columns are (nearly) zero or parallel.
pub fn matrix_from_rot6d(r6: &[f64; 6]) -> Option<Matrix3<f64>> {
    let a = Vector3::new(r6[0], r6[1], r6[2]);
    let b = Vector3::new(r6[3], r6[4], r6[5]);
    let x = a.try_normalize(1e-12)?;
    let y = (b - x * x.dot(&b)).try_normalize(1e-12)?;
    let z = x.cross(&y);
    Some(Matrix3::from_columns(&[x, y, z]))
}

/// Largest deviation of the two stored 6D columns from orthonormality:
/// `max(|‖a‖−1|, |‖b‖−1|, |a·b|)`. NaN input gives NaN.
pub fn rot6d_orthonormality_error(r6: &[f64; 6]) -> f64 {
    let a = Vector3::new(r6[0], r6[1], r6[2]);
    let b = Vector3::new(r6[3], r6[4], r6[5]);
    let errs = [(a.norm() - 1.0).abs(), (b.norm() - 1.0).abs(), a.dot(&b).abs()];
    if errs.iter().any(|e| e.is_nan()) { f64::NAN } else { errs.into_iter().fold(0.0, f64::max) }
}

/// Largest entry of `|RᵀR − I|` plus `|det R − 1|`: zero exactly for a proper rotation.
pub fn matrix_orthonormality_error(r: &Matrix3<f64>) -> f64 {
    let e = (r.transpose() * r - Matrix3::identity()).abs().max();
    e.max((r.determinant() - 1.0).abs())
}

/// Read a row-major 3×3 matrix from nine numbers.
pub fn matrix_from_row_major(m: &[f64; 9]) -> Matrix3<f64> {
    Matrix3::from_row_slice(m)
}
