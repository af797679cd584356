//! Plots keep spikes: a 200,000-sample series of zeros with one-sample spikes, drawn by the
//! action plots' aggregation into real pixels (egui tessellation, the CPU rasteriser) at
//! several zoom levels — every visible spike's extreme is painted, while the same plot fed
//! an evenly subsampled series loses them.

use acego_viewers::egui_raster::EguiRaster;
use acego_viewers::plots::aggregated;
use egui::Color32;
use egui_plot::{Line, Plot, PlotPoints};

const N: usize = 200_000;
const DX: f64 = 1.0 / 30.0;
const SIZE: [u32; 2] = [800, 300];
const RED: Color32 = Color32::from_rgb(255, 0, 0);

fn series() -> (Vec<f64>, Vec<(usize, f64)>) {
    let spikes = vec![(777usize, 1.0), (50_001, -1.0), (123_457, 0.8), (198_765, 1.0)];
    let mut y = vec![0.0; N];
    for (k, v) in &spikes {
        y[*k] = *v;
    }
    (y, spikes)
}

/// Draw the plot over x ∈ `view` (y fixed to ±1.2) and return the RGBA pixels and, per spike,
/// where its extreme lands on screen.
fn draw(
    y: &[f64],
    spikes: &[(usize, f64)],
    view: [f64; 2],
    subsample: Option<usize>,
) -> (Vec<u8>, Vec<egui::Pos2>) {
    let ctx = egui::Context::default();
    let mut raster = EguiRaster::new();
    let mut at = Vec::new();
    let mut pixels = Vec::new();
    // Three frames: the plot's transform (which the aggregation reads) is the previous
    // frame's, and the axes' widths settle after the first.
    for _ in 0..3 {
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(SIZE[0] as f32, SIZE[1] as f32),
            )),
            ..Default::default()
        };
        let mut out = ctx.run_ui(input, |ui| {
            Plot::new("spikes")
                .default_x_bounds(view[0], view[1])
                .default_y_bounds(-1.2, 1.2)
                .auto_bounds([false, false])
                .show_grid(false)
                .show(ui, |p| {
                    let points = match subsample {
                        None => aggregated(p, y, 0.0, DX),
                        Some(k) => PlotPoints::from(
                            y.iter()
                                .enumerate()
                                .step_by(k)
                                .map(|(i, v)| [i as f64 * DX, *v])
                                .collect::<Vec<_>>(),
                        ),
                    };
                    p.line(Line::new("y", points).color(RED).width(2.0));
                    at = spikes
                        .iter()
                        .map(|(k, v)| p.screen_from_plot(egui_plot::PlotPoint::new(*k as f64 * DX, *v)))
                        .collect();
                });
        });
        raster.update_textures(&mut out.textures_delta);
        let prims = ctx.tessellate(out.shapes, out.pixels_per_point);
        pixels = raster.paint(&prims, out.pixels_per_point, SIZE);
    }
    (pixels, at)
}

/// Whether a red pixel is painted within 3 px of `p` (a spike's tip is a sub-pixel wedge,
/// so its last pixels are only partly red over the dark background).
fn red_near(pixels: &[u8], p: egui::Pos2) -> bool {
    let (cx, cy) = (p.x.round() as i64, p.y.round() as i64);
    (-3..=3).any(|dy| {
        (-3..=3).any(|dx| {
            let (x, y) = (cx + dx, cy + dy);
            if x < 0 || y < 0 || x >= i64::from(SIZE[0]) || y >= i64::from(SIZE[1]) {
                return false;
            }
            let i = 4 * (y as usize * SIZE[0] as usize + x as usize);
            pixels[i] > pixels[i + 1] + 40 && pixels[i] > pixels[i + 2] + 40
        })
    })
}

#[test]
fn every_spike_is_painted_at_every_zoom() {
    let (y, spikes) = series();
    let end = DX * (N - 1) as f64;
    for view in [[0.0, end], [0.0, end / 2.0], [1660.0, 1680.0], [24.0, 28.0], [4115.0, 4116.0]] {
        let (pixels, at) = draw(&y, &spikes, view, None);
        let mut seen = 0;
        for ((k, v), p) in spikes.iter().zip(&at) {
            let x = *k as f64 * DX;
            if x < view[0] || x > view[1] {
                continue;
            }
            seen += 1;
            assert!(red_near(&pixels, *p), "view {view:?}: the spike at {k} ({v}) is painted at {p:?}");
        }
        assert!(seen > 0, "view {view:?} shows a spike");
    }
}

/// The same check fails for even subsampling: it is what the aggregation prevents.
#[test]
fn even_subsampling_would_lose_them() {
    let (y, spikes) = series();
    let end = DX * (N - 1) as f64;
    let (pixels, at) = draw(&y, &spikes, [0.0, end], Some(250));
    let painted = spikes.iter().zip(&at).filter(|(_, p)| red_near(&pixels, **p)).count();
    assert_eq!(painted, 0, "no spike index is a multiple of 250");
}
