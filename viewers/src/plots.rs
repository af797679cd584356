//! Time series of the unified action (raw and smoothed) per channel, linked to the playhead;
//! for sources without a layout, the raw numeric columns.

use acego_core::action::{ACTION_DIM, channel_name};
use acego_core::reliability::smooth_window3;
use egui_plot::{Legend, Line, Plot, PlotPoints, PlotUi, VLine};

use crate::series::min_max_points;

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
                let raw: Vec<f64> = actions.iter().map(|a| a.0[j]).collect();
                let pts = aggregated(plot, &raw, 0.0, 1.0 / fps);
                plot.line(Line::new(channel_name(j), pts).width(1.5));
                if let Some(s) = &smoothed {
                    let y: Vec<f64> = s.iter().map(|a| a.0[j]).collect();
                    let pts = aggregated(plot, &y, 0.0, 1.0 / fps);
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
                let y: Vec<f64> = values.chunks(width).map(|row| row[d]).collect();
                plot.line(Line::new(format!("{current}[{d}]"), aggregated(plot, &y, 0.0, 1.0 / fps)));
            }
            plot.vline(VLine::new("playhead", frame as f64 / fps));
        },
    );
}

/// A uniformly sampled series (`y[k]` at `x0 + k·dx`) as the points this plot draws: min
/// and max per pixel column of the visible range. While the plot fits its bounds to the
/// data, the whole series is the view (the bounds are not known before the data).
pub fn aggregated(plot: &PlotUi<'_>, y: &[f64], x0: f64, dx: f64) -> PlotPoints<'static> {
    let transform = plot.transform();
    let view = if plot.auto_bounds().x {
        [f64::NAN; 2]
    } else {
        let b = transform.bounds();
        [b.min()[0], b.max()[0]]
    };
    let columns = transform.frame().width().max(1.0).ceil() as usize;
    PlotPoints::from(min_max_points(y, x0, dx, view, columns))
}
