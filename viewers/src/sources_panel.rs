//! The sources: kind badge, robot id, fps, H_d, episodes, hours, kept / rejected / fix-up,
//! and the notices that say what a source lacks.

use acego_loaders::config::SourceKind;
use egui::{Color32, RichText};

use acego_session::Session;

pub fn show(ui: &mut egui::Ui, session: &Session) {
    for (s, source) in session.mixture().sources.iter().enumerate() {
        let summary = &session.summary().sources[s];
        let c = &session.counts()[s];
        ui.horizontal(|ui| {
            let (badge, color) = match source.kind() {
                SourceKind::Robot => ("robot", Color32::from_rgb(90, 140, 220)),
                SourceKind::HumanVideo => ("human", Color32::from_rgb(210, 140, 90)),
            };
            ui.label(RichText::new(badge).color(Color32::BLACK).background_color(color));
            ui.strong(&source.config.name);
            if let Some(robot) = &source.config.robot {
                ui.label(format!("({robot})"));
            }
        });
        ui.label(format!(
            "{} Hz · H_d {} · {} episodes · {:.3} h · kept {} · rejected {} · fix-up {}",
            summary.fps_hz, summary.horizon_steps, c.episodes, c.hours, c.kept, c.rejected, c.fixup
        ));
        for n in &source.notices {
            ui.label(RichText::new(n).small().color(Color32::from_rgb(230, 190, 90)));
        }
        ui.add_space(4.0);
    }
}
