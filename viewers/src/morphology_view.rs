//! The morphology: the joint-centric graph (nodes coloured by chain, end-effector joints
//! marked) and its 29-feature table; human sources show their surrogate identity instead.

use acego_core::morphology::{FEATURE_NAMES, MorphologyGraph};
use egui::{Color32, Sense, Stroke, pos2, vec2};

use crate::style::arm_color;

/// Node positions: depth to the right, siblings stacked (a tidy tree layout by leaf order).
fn layout(g: &MorphologyGraph) -> Vec<[f32; 2]> {
    let n = g.nodes.len();
    let mut pos = vec![[0.0f32; 2]; n];
    let mut next_row = 0.0f32;
    fn place(g: &MorphologyGraph, i: usize, depth: f32, next_row: &mut f32, pos: &mut [[f32; 2]]) -> f32 {
        let kids = &g.children[i];
        let row = if kids.is_empty() {
            *next_row += 1.0;
            *next_row - 1.0
        } else {
            let rows: Vec<f32> = kids.iter().map(|&k| place(g, k, depth + 1.0, next_row, pos)).collect();
            rows.iter().sum::<f32>() / rows.len() as f32
        };
        pos[i] = [depth, row];
        row
    }
    for root in (0..n).filter(|&i| g.parent[i].is_none()) {
        place(g, root, 0.0, &mut next_row, &mut pos);
    }
    pos
}

pub fn show(ui: &mut egui::Ui, name: &str, graph: Option<&MorphologyGraph>) {
    let Some(g) = graph else {
        ui.label(format!(
            "`{name}` has no URDF: a human source is conditioned on its learned per-source surrogate embedding e_d (paper §3.1.2)"
        ));
        return;
    };
    ui.label(format!(
        "{}: {} joints, {} actuated · left chain {} · right chain {}",
        g.robot,
        g.nodes.len(),
        g.actuated_joints().count(),
        g.left_chain.len(),
        g.right_chain.len()
    ));
    let pos = layout(g);
    let (cols, rows) = pos.iter().fold((1.0f32, 1.0f32), |(c, r), p| (c.max(p[0] + 1.0), r.max(p[1] + 1.0)));
    let (rect, response) =
        ui.allocate_exact_size(vec2(ui.available_width(), (rows * 14.0).clamp(80.0, 260.0)), Sense::hover());
    let painter = ui.painter_at(rect);
    let at = |i: usize| {
        pos2(
            rect.min.x + 20.0 + pos[i][0] / cols * (rect.width() - 40.0),
            rect.min.y + 8.0 + pos[i][1] / rows * (rect.height() - 16.0),
        )
    };
    for (i, p) in g.parent.iter().enumerate() {
        if let Some(p) = p {
            painter.line_segment([at(*p), at(i)], Stroke::new(1.0, Color32::GRAY));
        }
    }
    let ends = [g.left_chain.last().copied(), g.right_chain.last().copied()];
    let mut hovered = None;
    for i in 0..g.nodes.len() {
        let color = match (g.left_chain.contains(&i), g.right_chain.contains(&i)) {
            (true, _) => arm_color(acego_core::action::Arm::Left),
            (_, true) => arm_color(acego_core::action::Arm::Right),
            _ if g.nodes[i].is_actuated() => Color32::LIGHT_GRAY,
            _ => Color32::DARK_GRAY,
        };
        painter.circle_filled(at(i), 4.0, color);
        if ends.contains(&Some(i)) {
            painter.circle_stroke(at(i), 7.0, Stroke::new(2.0, Color32::WHITE));
        }
        if response.hover_pos().is_some_and(|h| h.distance(at(i)) < 6.0) {
            hovered = Some(i);
        }
    }
    if let Some(i) = hovered {
        let n = &g.nodes[i];
        response.on_hover_text(format!(
            "{} ({}) {} → {}",
            n.name,
            n.kind.name(),
            n.parent_link,
            n.child_link
        ));
    }
    egui::ScrollArea::both().max_height(ui.available_height()).show(ui, |ui| {
        egui::Grid::new("features").striped(true).show(ui, |ui| {
            ui.strong("joint");
            for f in FEATURE_NAMES {
                ui.strong(f);
            }
            ui.end_row();
            for (node, row) in g.nodes.iter().zip(&g.features) {
                ui.label(&node.name);
                for v in row {
                    ui.monospace(format!("{v:.2}"));
                }
                ui.end_row();
            }
        });
    });
}
