//! The reliability heatmap: the 22 unified channels (grouped: L/R position, rot6d, gripper,
//! active) × steps, value W_{t,j}, with the playhead as a cursor; hover shows ρ_j, w_data,
//! w_step, W and the raw value.

use acego_core::action::{ACTION_DIM, Arm, channel_name};
use acego_core::reliability::ReliabilityParams;
use egui::{Color32, ColorImage, Rect, Sense, Stroke, TextureOptions, pos2, vec2};

use crate::style::weight_color;
use acego_session::Episode;

/// W mapped to colour on a log scale, so ρ_low = 0.001 channels stay visible.
fn shade(w: f64) -> Color32 {
    if !w.is_finite() || w <= 0.0 {
        return Color32::from_gray(25);
    }
    weight_color(1.0 + w.log10() / 3.0)
}

/// The heatmap as an image: one pixel per (step, channel).
pub fn heatmap_image(weights: &[[f64; ACTION_DIM]]) -> ColorImage {
    let w = weights.len().max(1);
    let mut img = ColorImage::filled([w, ACTION_DIM], Color32::from_gray(25));
    for (t, row) in weights.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            img[(t, j)] = shade(*v);
        }
    }
    img
}

/// Draw the heatmap; `texture` caches the image between frames (rebuilt when `None`).
pub fn show(
    ui: &mut egui::Ui,
    data: &Episode,
    frame: usize,
    texture: &mut Option<egui::TextureHandle>,
    w_data: [f64; 2],
    params: &ReliabilityParams,
) {
    let Some(weights) = data.weights() else {
        ui.label("no unified action: reliability needs a layout");
        return;
    };
    let tex = texture.get_or_insert_with(|| {
        crate::texture::load(ui.ctx(), "heatmap", heatmap_image(weights), TextureOptions::NEAREST)
    });
    let label_w = 90.0;
    let row_h = 9.0;
    let (rect, response) =
        ui.allocate_exact_size(vec2(ui.available_width(), row_h * ACTION_DIM as f32 + 4.0), Sense::hover());
    let painter = ui.painter_at(rect);
    let map = Rect::from_min_max(
        pos2(rect.min.x + label_w, rect.min.y),
        pos2(rect.max.x, rect.min.y + row_h * ACTION_DIM as f32),
    );
    painter.image(tex.id(), map, Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0)), Color32::WHITE);
    for j in 0..ACTION_DIM {
        let y = map.min.y + row_h * j as f32;
        painter.text(
            pos2(rect.min.x + 2.0, y),
            egui::Align2::LEFT_TOP,
            channel_name(j),
            egui::FontId::monospace(8.0),
            Color32::LIGHT_GRAY,
        );
        if j % 11 == 0 && j > 0 {
            painter.line_segment([pos2(map.min.x, y), pos2(map.max.x, y)], Stroke::new(1.0, Color32::BLACK));
        }
    }
    let len = weights.len().max(1);
    let x = map.min.x + map.width() * (frame as f32 + 0.5) / len as f32;
    painter.line_segment([pos2(x, map.min.y), pos2(x, map.max.y)], Stroke::new(1.5, Color32::WHITE));
    if let Some(p) = response.hover_pos().filter(|p| map.contains(*p)) {
        let t = (((p.x - map.min.x) / map.width()) * len as f32) as usize;
        let j = (((p.y - map.min.y) / row_h) as usize).min(ACTION_DIM - 1);
        let h = Arm::of_channel(j).index();
        let w_step = data.w_step().map_or(1.0, |w| w[h].get(t).copied().unwrap_or(f64::NAN));
        let raw = data.actions().and_then(|a| a.get(t)).map_or(f64::NAN, |a| a.0[j]);
        let text = format!(
            "{} at step {t}\nρ_j = {}\nw_data = {:.3}\nw_step = {w_step:.3}\nW = {:.4}\nvalue = {raw:.4}",
            channel_name(j),
            params.rho(j),
            w_data[h],
            weights.get(t).map_or(f64::NAN, |r| r[j]),
        );
        response.on_hover_text_at_pointer(text);
    }
}
