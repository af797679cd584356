//! Time series of the unified action (raw and smoothed) per channel, linked to the playhead;
//! for sources without a layout, the raw numeric columns.

use acego_core::action::{ACTION_DIM, channel_name};
use acego_core::reliability::smooth_window3;
use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};

use acego_session::Episode;

/// Which channels are plotted (kept by the caller).
#[derive(Debug, Clone, PartialEq)]
pub struct PlotSelection {
    pub channels: [bool; ACTION_DIM],
    pub smoothed: bool,
    /// Raw column shown for sources without a layout.
    pub raw_column: Option<String>,
}

impl Default for PlotSelection {
    fn default() -> Self {
        let mut channels = [false; ACTION_DIM];
        for j in [0, 1, 2, 11, 12, 13] {
            channels[j] = true;
        }
        Self { channels, smoothed: true, raw_column: None }
    }
}

pub fn show(ui: &mut egui::Ui, data: &Episode, frame: usize, sel: &mut PlotSelection) {
    let fps = data.fps_hz;
    let Some(actions) = data.actions() else {
        raw_columns(ui, data, frame, sel);
        return;
    };
    ui.horizontal_wrapped(|ui| {
        for j in 0..ACTION_DIM {
            ui.toggle_value(&mut sel.channels[j], channel_name(j));
        }
        ui.checkbox(&mut sel.smoothed, "smoothed (window 3)");
    });
    let smoothed = sel.smoothed.then(|| smooth_window3(actions));
    Plot::new("action-plot").legend(Legend::default()).height(ui.available_height().max(120.0)).show(
        ui,
        |plot| {
            for j in (0..ACTION_DIM).filter(|j| sel.channels[*j]) {
                let raw: PlotPoints =
                    actions.iter().enumerate().map(|(t, a)| [t as f64 / fps, a.0[j]]).collect();
                plot.line(Line::new(channel_name(j), raw).width(1.5));
                if let Some(s) = &smoothed {
                    let pts: PlotPoints =
                        s.iter().enumerate().map(|(t, a)| [t as f64 / fps, a.0[j]]).collect();
                    plot.line(Line::new(format!("{} (smoothed)", channel_name(j)), pts).width(1.0));
                }
            }
            plot.vline(VLine::new("playhead", frame as f64 / fps));
        },
    );
}

fn raw_columns(ui: &mut egui::Ui, data: &Episode, frame: usize, sel: &mut PlotSelection) {
    let columns: Vec<&String> =
        data.loaded.columns.columns.iter().filter(|(_, c)| c.numeric().is_some()).map(|(k, _)| k).collect();
    let Some(first) = columns.first() else {
        ui.label("no numeric columns");
        return;
    };
    let current = sel.raw_column.clone().unwrap_or_else(|| (*first).clone());
    egui::ComboBox::new("raw-column", "column").selected_text(&current).show_ui(ui, |ui| {
        for c in &columns {
            ui.selectable_value(&mut sel.raw_column, Some((*c).clone()), c.as_str());
        }
    });
    let Some((values, width)) = data.loaded.columns.numeric(&current) else { return };
    let fps = data.fps_hz;
    Plot::new("raw-plot").legend(Legend::default()).height(ui.available_height().max(120.0)).show(
        ui,
        |plot| {
            for d in 0..width.min(32) {
                let pts: PlotPoints =
                    values.chunks(width).enumerate().map(|(t, row)| [t as f64 / fps, row[d]]).collect();
                plot.line(Line::new(format!("{current}[{d}]"), pts));
            }
            plot.vline(VLine::new("playhead", frame as f64 / fps));
        },
    );
}
