//! Pinhole camera with optional lens distortion (SPEC §5).
//!
//! The camera frame is OpenCV's (x right, y down, z forward) for every source: a source that
//! declares OpenGL (x right, y up, z backward) is converted with diag(1, −1, −1) once, where
//! its layout builds the unified action, so projection never needs to know the convention.

use nalgebra::{Matrix3, Vector3};

/// Axis convention of a camera frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CameraConvention {
    #[default]
    OpenCv,
    OpenGl,
    /// ROS body frame (REP 103 `camera_link`): x forward, y left, z up. ROS's optical frame
    /// is OpenCV's.
    RosBody,
}

impl CameraConvention {
    /// `R_opencv←this`: diag(1, −1, −1) for OpenGL (a half turn about x, so it is a rotation
    /// and keeps handedness), the identity for OpenCV; for the ROS body frame OpenCV's right
    /// is −y, down is −z and forward is x.
    pub fn opencv_from_this(self) -> Matrix3<f64> {
        match self {
            CameraConvention::OpenCv => Matrix3::identity(),
            CameraConvention::OpenGl => Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0)),
            CameraConvention::RosBody => Matrix3::new(0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0),
        }
    }

    /// Express a point given in this convention in the OpenCV frame.
    pub fn to_opencv(self, p: Vector3<f64>) -> Vector3<f64> {
        self.opencv_from_this() * p
    }

    /// Express an orientation given in this convention in the OpenCV frame.
    pub fn rotation_to_opencv(self, r: &Matrix3<f64>) -> Matrix3<f64> {
        self.opencv_from_this() * r
    }
}

/// Pinhole intrinsics in pixels of one camera stream, and that stream's image size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub width: f64,
    pub height: f64,
}

impl Intrinsics {
    /// From the `[fx, fy, cx, cy, width, height]` layout of `intrinsics_column`.
    pub fn from_array(a: [f64; 6]) -> Self {
        Self { fx: a[0], fy: a[1], cx: a[2], cy: a[3], width: a[4], height: a[5] }
    }

    /// The focal lengths and principal point scaled by `s` (intrinsics given for an image `s`
    /// times the size of this one), the image size kept.
    pub fn scaled(self, s: f64) -> Self {
        Self { fx: self.fx * s, fy: self.fy * s, cx: self.cx * s, cy: self.cy * s, ..self }
    }
}

/// Lens distortion, applied to normalized coordinates after the pinhole division.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Distortion {
    #[default]
    None,
    /// Brown–Conrady (OpenCV's plumb bob): radial k1, k2, k3 and tangential p1, p2.
    BrownConrady { k1: f64, k2: f64, p1: f64, p2: f64, k3: f64 },
    /// Kannala–Brandt fisheye (OpenCV `fisheye`): θ_d = θ(1 + k1θ² + k2θ⁴ + k3θ⁶ + k4θ⁸).
    KannalaBrandt { k1: f64, k2: f64, k3: f64, k4: f64 },
}

impl Distortion {
    /// Distort normalized image coordinates `(x, y) = (X/Z, Y/Z)`.
    pub fn apply(&self, x: f64, y: f64) -> (f64, f64) {
        match *self {
            Distortion::None => (x, y),
            Distortion::BrownConrady { k1, k2, p1, p2, k3 } => {
                let r2 = x * x + y * y;
                let radial = 1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
                let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
                let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
                (xd, yd)
            }
            Distortion::KannalaBrandt { k1, k2, k3, k4 } => {
                let r = (x * x + y * y).sqrt();
                if r < 1e-12 {
                    return (x, y);
                }
                let theta = r.atan();
                let t2 = theta * theta;
                let theta_d = theta * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))));
                let s = theta_d / r;
                (x * s, y * s)
            }
        }
    }
}

/// Where a camera-space point lands, and whether it counts as valid (M = 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Pixel coordinates; NaN when the point is not finite or Z ≤ 0.
    pub u: f64,
    pub v: f64,
    /// Z > 0 and (u, v) inside [0, W) × [0, H).
    pub valid: bool,
}

/// A camera stream's model: intrinsics and distortion, in the OpenCV frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraModel {
    pub intrinsics: Intrinsics,
    pub distortion: Distortion,
}

impl CameraModel {
    pub fn pinhole(intrinsics: Intrinsics) -> Self {
        Self { intrinsics, distortion: Distortion::None }
    }

    /// Project a point of the (OpenCV) camera frame.
    pub fn project(&self, p: Vector3<f64>) -> Projection {
        let k = &self.intrinsics;
        if p.z <= 0.0 || !p.iter().all(|c| c.is_finite()) {
            return Projection { u: f64::NAN, v: f64::NAN, valid: false };
        }
        let (xd, yd) = self.distortion.apply(p.x / p.z, p.y / p.z);
        let u = k.fx * xd + k.cx;
        let v = k.fy * yd + k.cy;
        let valid = (0.0..k.width).contains(&u) && (0.0..k.height).contains(&v);
        Projection { u, v, valid }
    }

    /// Project a whole trajectory; `None` entries (inactive steps) project as invalid.
    pub fn project_trajectory(&self, points: &[Option<Vector3<f64>>]) -> Vec<Projection> {
        points
            .iter()
            .map(|p| match p {
                Some(p) => self.project(*p),
                None => Projection { u: f64::NAN, v: f64::NAN, valid: false },
            })
            .collect()
    }
}
