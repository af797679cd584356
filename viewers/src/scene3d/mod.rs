//! The 3D view: the robot URDF posed from the episode's joint columns (zero pose otherwise),
//! meshes with simple lighting, links without meshes as a skeleton, the head-camera frustum
//! and the camera-space trajectories; human sources show their hand skeletons instead.
//! Rendered by this project's own wgpu pipelines (WGSL in `shaders/`) into an offscreen
//! texture that egui shows, so the GUI, the tests and the report use the same code.

mod geometry;
pub mod panel;
mod renderer;
pub mod soft;

use std::collections::HashMap;
use std::sync::Arc;

use acego_core::action::hand::{BONES, HAND_JOINT_FLOATS};
use acego_core::action::{Arm, UnifiedAction};
use acego_core::camera::Intrinsics;
use acego_loaders::robot::{LoadedRobot, TriMesh, VisualGeometry};
use nalgebra::{Isometry3, Matrix4, Point3, Vector3};

pub use geometry::Primitives;
pub use renderer::{LineVertex, SceneRenderer};

/// The background, linear RGBA (both renderers write sRGB-encoded pixels).
pub const CLEAR_LINEAR: [f32; 4] = [0.08, 0.085, 0.1, 1.0];

/// One mesh drawn with a model matrix and a colour.
#[derive(Debug, Clone)]
pub struct MeshInstance {
    pub mesh: Arc<TriMesh>,
    pub model: Matrix4<f32>,
    pub color: [f32; 4],
}

/// What the 3D view draws, in one world frame.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    pub meshes: Vec<MeshInstance>,
    pub lines: Vec<LineVertex>,
    /// Axis-aligned bounds of everything, for framing the camera.
    pub bounds: Option<([f32; 3], [f32; 3])>,
}

impl Scene {
    fn grow(&mut self, p: Vector3<f32>) {
        if !p.iter().all(|c| c.is_finite()) {
            return;
        }
        let (mut lo, mut hi) = self.bounds.unwrap_or(([p.x, p.y, p.z], [p.x, p.y, p.z]));
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
        self.bounds = Some((lo, hi));
    }

    /// A line segment in world coordinates.
    pub fn line(&mut self, a: Vector3<f64>, b: Vector3<f64>, color: [f32; 4]) {
        let (a, b) = (a.cast::<f32>(), b.cast::<f32>());
        if !(a.iter().chain(b.iter()).all(|c| c.is_finite())) {
            return;
        }
        self.grow(a);
        self.grow(b);
        self.lines.push(LineVertex { position: a.into(), color });
        self.lines.push(LineVertex { position: b.into(), color });
    }
}

fn to_f32(iso: &Isometry3<f64>) -> Matrix4<f32> {
    iso.to_homogeneous().cast::<f32>()
}

/// The robot at the given joint values: every visual, and a skeleton (joint origins
/// connected) that is bold where a link's mesh is missing.
pub fn robot_scene(
    robot: &LoadedRobot,
    values: &HashMap<String, f64>,
    primitives: &Primitives,
) -> (Scene, HashMap<String, Isometry3<f64>>) {
    let poses = robot.graph.forward_kinematics(values);
    let mut scene = Scene::default();
    let missing: Vec<&str> = robot.missing().map(|v| v.link.as_str()).collect();
    for v in &robot.visuals {
        let Some(link) = poses.get(&v.link) else { continue };
        let base = to_f32(&(link * v.origin));
        let (mesh, scale) = match &v.geometry {
            VisualGeometry::Mesh(m) => (m.clone(), Vector3::new(1.0, 1.0, 1.0)),
            VisualGeometry::Box { size } => (primitives.cube.clone(), Vector3::from(*size).cast::<f32>()),
            VisualGeometry::Cylinder { radius, length } | VisualGeometry::Capsule { radius, length } => {
                (primitives.cylinder.clone(), Vector3::new(*radius, *radius, *length).cast::<f32>())
            }
            VisualGeometry::Sphere { radius } => (primitives.sphere.clone(), Vector3::repeat(*radius as f32)),
            VisualGeometry::Missing { .. } => continue,
        };
        let model = base * Matrix4::new_nonuniform_scaling(&scale);
        if let Some((lo, hi)) = mesh.bounds() {
            for corner in [lo, hi] {
                let p = model.transform_point(&Point3::from(corner));
                scene.grow(p.coords);
            }
        }
        scene.meshes.push(MeshInstance { mesh, model, color: v.rgba });
    }
    for n in &robot.graph.nodes {
        let (Some(a), Some(b)) = (poses.get(&n.parent_link), poses.get(&n.child_link)) else { continue };
        let bold = missing.contains(&n.child_link.as_str());
        let color = if bold { [1.0, 0.85, 0.2, 1.0] } else { [0.8, 0.8, 0.85, 0.6] };
        scene.line(a.translation.vector, b.translation.vector, color);
    }
    (scene, poses)
}

/// A camera frustum at `pose` (camera → world, OpenCV axes), `depth` metres deep.
pub fn add_frustum(scene: &mut Scene, pose: &Isometry3<f64>, k: &Intrinsics, depth: f64) {
    let corner =
        |u: f64, v: f64| pose * Point3::new((u - k.cx) / k.fx * depth, (v - k.cy) / k.fy * depth, depth);
    let c = [corner(0.0, 0.0), corner(k.width, 0.0), corner(k.width, k.height), corner(0.0, k.height)];
    let o = pose.translation.vector;
    let color = [0.9, 0.9, 0.9, 1.0];
    for i in 0..4 {
        scene.line(o, c[i].coords, color);
        scene.line(c[i].coords, c[(i + 1) % 4].coords, color);
    }
}

/// Camera-space trajectories (trail and future chunk) moved into the world by `camera`.
pub fn add_trajectories(
    scene: &mut Scene,
    actions: &[UnifiedAction],
    camera: &Isometry3<f64>,
    t: usize,
    trail: usize,
    chunk: usize,
) {
    for arm in Arm::BOTH {
        let c = crate::style::arm_color(arm);
        let color = [f32::from(c.r()) / 255.0, f32::from(c.g()) / 255.0, f32::from(c.b()) / 255.0, 1.0];
        let end = (t + chunk).min(actions.len().saturating_sub(1));
        for k in t.saturating_sub(trail) + 1..=end {
            if let (Some(a), Some(b)) = (actions[k - 1].active_position(arm), actions[k].active_position(arm))
            {
                let future = k > t;
                let col = if future { [color[0], color[1], color[2], 0.5] } else { color };
                scene.line((camera * Point3::from(a)).coords, (camera * Point3::from(b)).coords, col);
            }
        }
    }
}

/// Hand skeletons (21 joints per hand, camera frame) at step `t`.
pub fn add_hands(scene: &mut Scene, joints: &[Option<Vec<f64>>; 2], actions: &[UnifiedAction], t: usize) {
    for arm in Arm::BOTH {
        let (Some(j), Some(a)) = (&joints[arm.index()], actions.get(t)) else { continue };
        if !a.is_active(arm) {
            continue;
        }
        let Some(j) = j.get(t * HAND_JOINT_FLOATS..(t + 1) * HAND_JOINT_FLOATS) else { continue };
        let p = |i: usize| Vector3::new(j[3 * i], j[3 * i + 1], j[3 * i + 2]);
        let c = crate::style::arm_color(arm);
        let color = [f32::from(c.r()) / 255.0, f32::from(c.g()) / 255.0, f32::from(c.b()) / 255.0, 1.0];
        for (a, b) in BONES {
            scene.line(p(a), p(b), color);
        }
    }
}

/// An orbit camera around a target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    pub target: [f32; 3],
    pub yaw: f32,
    pub pitch: f32,
    pub distance: f32,
    /// World up axis (z for URDF robots, −y for OpenCV camera frames).
    pub up: [f32; 3],
}

impl OrbitCamera {
    /// Frame the scene's bounds.
    pub fn framing(scene: &Scene, up: [f32; 3]) -> Self {
        let (lo, hi) = scene.bounds.unwrap_or(([-0.5; 3], [0.5; 3]));
        let target = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0];
        let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.1f32, f32::max);
        Self { target, yaw: 0.8, pitch: 0.45, distance: size * 1.8, up }
    }

    /// Eye position in world coordinates.
    pub fn eye(&self) -> Vector3<f32> {
        let up = Vector3::from(self.up).normalize();
        // An orthonormal basis with `up` as the third axis.
        let helper = if up.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
        let e1 = up.cross(&helper).normalize();
        let e2 = up.cross(&e1);
        let dir = e1 * (self.yaw.cos() * self.pitch.cos())
            + e2 * (self.yaw.sin() * self.pitch.cos())
            + up * self.pitch.sin();
        Vector3::from(self.target) + dir * self.distance
    }

    /// The light both renderers shade with: xyz towards the light (from the eye, tilted up),
    /// w the ambient share (see `shaders/mesh.wgsl`).
    pub fn light(&self) -> [f32; 4] {
        let l = (self.eye() - Vector3::from(self.target)).normalize() + Vector3::from(self.up) * 0.5;
        [l.x, l.y, l.z, 0.35]
    }

    /// Perspective × view, with wgpu's depth range [0, 1].
    pub fn view_proj(&self, aspect: f32) -> Matrix4<f32> {
        let view = Matrix4::look_at_rh(
            &Point3::from(self.eye()),
            &Point3::from(self.target),
            &Vector3::from(self.up),
        );
        let (near, far) = (self.distance * 0.01, self.distance * 20.0);
        let f = 1.0 / (0.4f32).tan();
        #[rustfmt::skip]
        let proj = Matrix4::new(
            f / aspect, 0.0, 0.0, 0.0,
            0.0, f, 0.0, 0.0,
            0.0, 0.0, far / (near - far), near * far / (near - far),
            0.0, 0.0, -1.0, 0.0,
        );
        proj * view
    }

    /// Drag orbits, secondary drag pans, scroll zooms.
    pub fn interact(&mut self, response: &egui::Response, ui: &egui::Ui) {
        if response.dragged_by(egui::PointerButton::Primary) {
            let d = response.drag_delta();
            self.yaw -= d.x * 0.01;
            self.pitch = (self.pitch + d.y * 0.01).clamp(-1.5, 1.5);
        }
        if response.dragged_by(egui::PointerButton::Secondary) {
            let d = response.drag_delta() * self.distance * 0.002;
            let eye = self.eye();
            let fwd = (Vector3::from(self.target) - eye).normalize();
            let right = fwd.cross(&Vector3::from(self.up)).normalize();
            let up = right.cross(&fwd);
            let t = Vector3::from(self.target) - right * d.x + up * d.y;
            self.target = t.into();
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            self.distance = (self.distance * (1.0 - scroll * 0.002)).max(0.01);
        }
    }
}

/// The 3D scene of an episode at step `t` and the world's up axis: robots posed from the
/// dataset's joint columns (per-dimension names matching URDF joints; zero pose otherwise),
/// with the head-camera frustum and trajectories where a camera link is known; human
/// sources in the camera frame with their hand skeletons.
pub fn episode_scene(
    session: &acego_session::Session,
    data: &acego_session::Episode,
    t: usize,
    primitives: &Primitives,
) -> (Scene, [f32; 3]) {
    let source = data.reference.source;
    let trail = (crate::episode_view::TRAIL_S * data.fps_hz).round() as usize;
    let intrinsics = data.loaded.camera.map(|c| c.intrinsics);
    if let Some(Ok(robot)) = session.robot(source) {
        let values = joint_values(session, data, t, robot);
        let (mut scene, poses) = robot_scene(robot, &values, primitives);
        let camera_link = robot.graph.links.iter().find(|l| l.contains("camera") && l.contains("optical"));
        if let Some(pose) = camera_link.and_then(|l| poses.get(l)) {
            if let Some(k) = &intrinsics {
                add_frustum(&mut scene, pose, k, 0.12);
            }
            if let Some(a) = data.actions() {
                add_trajectories(&mut scene, a, pose, t, trail, data.horizon_steps);
            }
        }
        return (scene, [0.0, 0.0, 1.0]);
    }
    let mut scene = Scene::default();
    if let Some(k) = &intrinsics {
        add_frustum(&mut scene, &Isometry3::identity(), k, 0.1);
    }
    if let (Some(actions), Some(a)) = (&data.loaded.actions, data.actions()) {
        add_hands(&mut scene, &actions.hand_joints, a, t);
        add_trajectories(&mut scene, a, &Isometry3::identity(), t, trail, data.horizon_steps);
    }
    // OpenCV camera frame: y points down.
    (scene, [0.0, -1.0, 0.0])
}

/// Why [`episode_scene`] would draw nothing for this episode, if it would (no robot that
/// loaded, no camera intrinsics, no camera-space actions): a black panel would look like a
/// broken renderer.
pub fn nothing_to_draw(session: &acego_session::Session, data: &acego_session::Episode) -> Option<String> {
    let s = data.reference.source;
    let robot = session.robot(s);
    let actions = data.loaded.actions.is_some() && data.actions().is_some();
    if matches!(robot, Some(Ok(_))) || data.loaded.camera.is_some() || actions {
        return None;
    }
    let name = session.source_name(s);
    Some(match robot {
        Some(Err(e)) => format!("nothing to draw in 3D: the robot of `{name}` did not load: {e}"),
        _ => format!(
            "nothing to draw in 3D for `{name}`: no robot (`robot` in its mixture source), no camera \
             intrinsics and no camera-space trajectories (no action layout)"
        ),
    })
}

/// Joint values at step `t` from numeric columns whose per-dimension names are URDF joints
/// (absent joints stay at zero when posed).
pub fn joint_values(
    session: &acego_session::Session,
    data: &acego_session::Episode,
    t: usize,
    robot: &LoadedRobot,
) -> HashMap<String, f64> {
    let mut values = HashMap::new();
    let Ok(ds) = &session.mixture().sources[data.reference.source].dataset else { return values };
    for (name, spec) in &ds.info.features {
        let Some(row) = data.loaded.columns.get(name).and_then(|c| c.row(t)) else { continue };
        for (dim, joint) in spec.names.iter().enumerate() {
            if robot.graph.joint_index(joint).is_some()
                && let Some(v) = row.get(dim).filter(|v| v.is_finite())
            {
                values.entry(joint.clone()).or_insert(*v);
            }
        }
    }
    values
}
