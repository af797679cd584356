//! A 1,000,000-sample series redrawn (`cargo bench -p acego-viewers --bench plot`): the
//! min/max aggregation alone, and whole egui frames (layout + tessellation) of a plot fitting
//! all samples and of a zoomed one, next to the same plot given every sample (what drawing
//! without aggregation costs). Median of 15 frames each; the frame budget is 16.7 ms.

use std::time::Instant;

use acego_viewers::plots::aggregated;
use acego_viewers::series::min_max_points;
use egui_plot::{Line, Plot, PlotPoints};

const SAMPLES: usize = 1_000_000;

fn series() -> Vec<f64> {
    (0..SAMPLES).map(|k| (k as f64 * 1e-3).sin() + if k % 99_991 == 0 { 4.0 } else { 0.0 }).collect()
}

fn median_ms(mut run: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..15)
        .map(|_| {
            let t0 = Instant::now();
            run();
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// One egui frame of a 1200×400 window holding the plot, tessellated.
fn frame(ctx: &egui::Context, y: &[f64], zoom: Option<[f64; 2]>, every_sample: bool) -> usize {
    let input = egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(1200.0, 400.0))),
        ..Default::default()
    };
    let out = ctx.run_ui(input, |ui| {
        let mut plot = Plot::new("bench");
        if let Some([a, b]) = zoom {
            plot = plot.default_x_bounds(a, b).auto_bounds([false, true]);
        }
        plot.show(ui, |p| {
            let points = if every_sample {
                PlotPoints::from(y.iter().enumerate().map(|(k, v)| [k as f64 / 30.0, *v]).collect::<Vec<_>>())
            } else {
                aggregated(p, y, 0.0, 1.0 / 30.0)
            };
            p.line(Line::new("series", points));
        });
    });
    ctx.tessellate(out.shapes, out.pixels_per_point).len()
}

fn main() {
    let y = series();
    let full = median_ms(|| {
        std::hint::black_box(min_max_points(&y, 0.0, 1.0 / 30.0, [f64::NAN; 2], 1200));
    });
    let zoomed = median_ms(|| {
        std::hint::black_box(min_max_points(&y, 0.0, 1.0 / 30.0, [10_000.0, 10_100.0], 1200));
    });
    println!(
        "{SAMPLES} samples, 1200 columns: aggregation {full:.2} ms (whole series), {zoomed:.3} ms (zoomed to 100 s)"
    );
    for (name, zoom, every) in [
        ("fit all, aggregated", None, false),
        ("zoomed to 100 s, aggregated", Some([10_000.0, 10_100.0]), false),
        ("fit all, every sample", None, true),
    ] {
        let ctx = egui::Context::default();
        frame(&ctx, &y, zoom, every);
        let ms = median_ms(|| {
            frame(&ctx, &y, zoom, every);
        });
        println!("egui frame, {name}: {ms:.1} ms (budget 16.7 ms)");
    }
}
