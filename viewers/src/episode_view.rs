//! The camera frame with the episode's camera-space trajectories projected onto it: for each
//! active arm or hand the current position, the past trail and the future action chunk of
//! H_d steps, coloured by reliability W (human) or by arm (robot); invalid steps (M = 0)
//! hollow; the 21-joint hand skeleton where the layout has joints.

use acego_core::action::Arm;
use acego_core::action::hand::{BONES, HAND_JOINT_FLOATS, HAND_JOINTS};
use egui::{Color32, Pos2, Rect, Sense, Shape, Stroke, Vec2, pos2, vec2};

use crate::style::{arm_color, weight_color};
use acego_session::Episode;

/// Zoom and pan of the image (kept by the caller between frames).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageView {
    pub zoom: f32,
    pub pan: Vec2,
}

impl Default for ImageView {
    fn default() -> Self {
        Self { zoom: 1.0, pan: Vec2::ZERO }
    }
}

/// How many seconds of past trail to draw.
pub const TRAIL_S: f64 = 2.0;

/// Image size in pixels: the camera model's, else the texture's, else 320×240.
pub fn image_size(data: &Episode, texture: Option<&egui::TextureHandle>) -> Vec2 {
    if let Some(c) = &data.loaded.camera
        && c.intrinsics.width > 0.0
        && c.intrinsics.height > 0.0
    {
        return vec2(c.intrinsics.width as f32, c.intrinsics.height as f32);
    }
    texture.map_or(vec2(320.0, 240.0), egui::TextureHandle::size_vec2)
}

/// Where the image lands inside `rect` (fit, then zoom and pan).
pub fn image_rect(rect: Rect, size: Vec2, view: &ImageView) -> Rect {
    let fit = (rect.width() / size.x).min(rect.height() / size.y).max(1e-3) * view.zoom;
    Rect::from_center_size(rect.center() + view.pan, size * fit)
}

/// The overlay for step `t`, in screen coordinates of `image` (the image's screen rect).
pub fn overlay_shapes(data: &Episode, t: usize, image: Rect, size: Vec2) -> Vec<Shape> {
    let mut shapes = Vec::new();
    let Some(projections) = data.projections() else { return shapes };
    let scale = image.width() / size.x;
    let to_screen = |u: f64, v: f64| pos2(image.min.x + u as f32 * scale, image.min.y + v as f32 * scale);
    let human = data.w_step().is_some();
    let len = data.len();
    let trail = (TRAIL_S * data.fps_hz).round() as usize;
    for arm in Arm::BOTH {
        let p = &projections[arm.index()];
        let color_at = |k: usize| -> Color32 {
            match (data.weights(), human) {
                (Some(w), true) => weight_color(w[k][arm.offset()]),
                _ => arm_color(arm),
            }
        };
        let point = |k: usize| (p[k].u.is_finite() && p[k].v.is_finite()).then(|| to_screen(p[k].u, p[k].v));
        // Past trail: segments between consecutive drawable steps, fading out.
        let start = t.saturating_sub(trail);
        for k in start + 1..=t.min(len.saturating_sub(1)) {
            if let (Some(a), Some(b)) = (point(k - 1), point(k)) {
                let alpha = 0.25 + 0.75 * (k - start) as f32 / (t - start).max(1) as f32;
                shapes.push(Shape::line_segment([a, b], Stroke::new(2.0, color_at(k).gamma_multiply(alpha))));
            }
        }
        // A dot, filled where M = 1 and hollow where M = 0.
        let dot = |k: usize, radius: f32| {
            point(k).map(|q| {
                let c = color_at(k);
                if p[k].valid {
                    Shape::circle_filled(q, radius, c)
                } else {
                    Shape::circle_stroke(q, radius, Stroke::new(1.5, c))
                }
            })
        };
        // Future chunk: every step of the H_d-step chunk after the playhead.
        shapes.extend((t + 1..(t + 1 + data.horizon_steps).min(len)).filter_map(|k| dot(k, 2.5)));
        if let Some(current) = (t < len).then(|| dot(t, 6.0)).flatten() {
            shapes.push(current);
            if let Some(q) = point(t) {
                shapes.push(Shape::circle_stroke(q, 8.0, Stroke::new(2.0, arm_color(arm))));
            }
        }
        shapes.extend(skeleton(data, arm, t, &to_screen));
    }
    shapes
}

/// The 21-joint hand skeleton at step `t`, when the layout stores joints.
fn skeleton(data: &Episode, arm: Arm, t: usize, to_screen: &dyn Fn(f64, f64) -> Pos2) -> Vec<Shape> {
    let (Some(actions), Some(cam)) = (&data.loaded.actions, &data.loaded.camera) else { return Vec::new() };
    let Some(joints) = &actions.hand_joints[arm.index()] else { return Vec::new() };
    let Some(j) = joints.get(t * HAND_JOINT_FLOATS..(t + 1) * HAND_JOINT_FLOATS) else { return Vec::new() };
    if !actions.actions.get(t).is_some_and(|a| a.is_active(arm)) {
        return Vec::new();
    }
    let uv: Vec<Option<Pos2>> = (0..HAND_JOINTS)
        .map(|i| {
            let q = cam.project(acego_core::Vector3::new(j[3 * i], j[3 * i + 1], j[3 * i + 2]));
            (q.u.is_finite() && q.v.is_finite()).then(|| to_screen(q.u, q.v))
        })
        .collect();
    let stroke = Stroke::new(1.5, arm_color(arm).gamma_multiply(0.9));
    BONES.iter().filter_map(|(a, b)| Some(Shape::line_segment([uv[*a]?, uv[*b]?], stroke))).collect()
}

/// Draw the frame (or a placeholder) and the overlay; drag pans, scroll zooms.
pub fn show(
    ui: &mut egui::Ui,
    data: &Episode,
    t: usize,
    texture: Option<&egui::TextureHandle>,
    view: &mut ImageView,
) {
    let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
    if response.dragged() {
        view.pan += response.drag_delta();
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            view.zoom = (view.zoom * (1.0 + scroll * 0.002)).clamp(0.2, 20.0);
        }
    }
    if response.double_clicked() {
        *view = ImageView::default();
    }
    let size = image_size(data, texture);
    let image = image_rect(rect, size, view);
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, Color32::from_gray(20));
    match texture {
        Some(tex) => {
            painter.image(
                tex.id(),
                image,
                Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0)),
                Color32::WHITE,
            );
        }
        None => {
            painter.rect_filled(image, 0.0, Color32::from_gray(35));
            painter.text(
                image.center(),
                egui::Align2::CENTER_CENTER,
                "no camera frame",
                egui::FontId::proportional(14.0),
                Color32::GRAY,
            );
        }
    }
    painter.extend(overlay_shapes(data, t, image, size));
    legend(&painter, rect, data);
}

fn legend(painter: &egui::Painter, rect: Rect, data: &Episode) {
    let font = egui::FontId::proportional(12.0);
    let mut y = rect.min.y + 6.0;
    let x = rect.min.x + 8.0;
    // Wrapped to the view's width: a narrow camera view would clip a long line.
    let wrap_width = (rect.max.x - x - 16.0).max(40.0);
    let mut line = |text: String, color: Color32| {
        painter.rect_filled(Rect::from_min_size(pos2(x, y + 3.0), vec2(8.0, 8.0)), 1.0, color);
        let galley = painter.layout(text, font.clone(), color, wrap_width);
        let rows = galley.rows.len().max(1);
        painter.galley(pos2(x + 12.0, y), galley, color);
        y += 15.0 * rows as f32;
    };
    if data.projections().is_none() {
        line("no camera-space trajectories (no layout or no intrinsics)".into(), Color32::LIGHT_GRAY);
        return;
    }
    for arm in Arm::BOTH {
        line(
            format!("{} {}", arm.name(), if data.w_step().is_some() { "hand" } else { "arm" }),
            arm_color(arm),
        );
    }
    let colour = if data.w_step().is_some() { "colour = W (position)" } else { "colour = arm" };
    line(
        format!("trail {TRAIL_S:.0} s · chunk H_d = {} steps · hollow = M 0 · {colour}", data.horizon_steps),
        Color32::WHITE,
    );
}
