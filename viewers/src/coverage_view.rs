//! Workspace coverage (SPEC §10): end-effector positions on the camera x–z plane, robot vs
//! human, with their convex hulls and areas.

use egui::Color32;
use egui_plot::{Legend, Plot, PlotPoints, Points, Polygon};

use acego_session::Session;

pub fn show(ui: &mut egui::Ui, session: &Session) {
    let s = session.summary();
    ui.label(match s.coverage_ratio {
        [Some(l), Some(r)] => format!("human / robot hull area: left {l:.2}×, right {r:.2}×"),
        _ => "human / robot ratio needs both kinds of sources".to_owned(),
    });
    for src in &s.sources {
        ui.label(format!(
            "{}: hull area left {:.5} m², right {:.5} m² (kept episodes)",
            src.name, src.coverage[0].area_m2, src.coverage[1].area_m2
        ));
    }
    Plot::new("coverage")
        .legend(Legend::default())
        .data_aspect(1.0)
        .x_axis_label("x (m)")
        .y_axis_label("z (m)")
        .show(ui, |plot| {
            for src in &s.sources {
                let base = if src.is_robot {
                    Color32::from_rgb(70, 130, 230)
                } else {
                    Color32::from_rgb(230, 130, 60)
                };
                for (h, arm) in src.coverage.iter().zip(["left", "right"]) {
                    let name = format!("{} {arm} ({:.4} m²)", src.name, h.area_m2);
                    plot.points(
                        Points::new(name.clone(), PlotPoints::from(h.points.clone()))
                            .radius(1.0)
                            .color(base.gamma_multiply(0.5)),
                    );
                    if h.hull.len() >= 3 {
                        plot.polygon(
                            Polygon::new(name, PlotPoints::from(h.hull.clone()))
                                .stroke(egui::Stroke::new(1.5, base))
                                .fill_color(base.gamma_multiply(0.1)),
                        );
                    }
                }
            }
        });
}
