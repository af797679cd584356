//! The camera extrinsic `camera_from_source` (SPEC §4): robot poses in a source frame s
//! (base, torso, world) into the head-camera frame, and back for deployment checks.

use nalgebra::{Matrix3, Vector3};

/// `T_cam←s`: rotation `R_cam←s` and translation `t_cam←s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraFromSource {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

impl Default for CameraFromSource {
    /// The identity: the source already stores camera-frame actions.
    fn default() -> Self {
        Self { rotation: Matrix3::identity(), translation: Vector3::zeros() }
    }
}

impl CameraFromSource {
    /// `p_cam = R p_s + t`.
    pub fn position_to_camera(&self, p_s: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p_s + self.translation
    }

    /// `R_cam,ee = R R_s,ee`.
    pub fn rotation_to_camera(&self, r_s: &Matrix3<f64>) -> Matrix3<f64> {
        self.rotation * r_s
    }

    /// `T_s←cam`: the same transform the other way round (`Rᵀ`, `−Rᵀt`).
    pub fn inverse(&self) -> Self {
        let rotation = self.rotation.transpose();
        Self { rotation, translation: -(rotation * self.translation) }
    }

    /// Deployment inverse `p_s = Rᵀ(p_cam − t)`.
    pub fn position_to_source(&self, p_cam: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.transpose() * (p_cam - self.translation)
    }

    /// Deployment inverse `R_s = Rᵀ R_cam`.
    pub fn rotation_to_source(&self, r_cam: &Matrix3<f64>) -> Matrix3<f64> {
        self.rotation.transpose() * r_cam
    }
}
