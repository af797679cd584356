//! Time-aligned chunking (SPEC §6): per source H_d, the batch-key histogram of chunk starts,
//! and the padding overhead of naive vs key-grouped batches.

use egui_plot::{Bar, BarChart, Legend, Plot};

use acego_session::Session;

pub fn show(ui: &mut egui::Ui, session: &Session) {
    let s = session.summary();
    ui.label(format!(
        "padding overhead: naive batches {:.1}%, key-grouped {:.1}% · key = (task, phase bucket, horizon bucket)",
        100.0 * s.padding_naive,
        100.0 * s.padding_grouped
    ));
    Plot::new("batch-keys").legend(Legend::default()).y_axis_label("chunk starts").show(ui, |plot| {
        let mut x = 0.0;
        for src in &s.sources {
            let bars: Vec<Bar> = src
                .batch_keys
                .iter()
                .map(|(k, n)| {
                    x += 1.0;
                    Bar::new(x, *n as f64).name(format!(
                        "{} task {} φ{} H{}",
                        src.name, k.task_cluster, k.phase_bucket, k.horizon_bucket
                    ))
                })
                .collect();
            x += 2.0;
            plot.bar_chart(
                BarChart::new(format!("{} (H_d = {})", src.name, src.horizon_steps), bars).width(0.8),
            );
        }
    });
}
