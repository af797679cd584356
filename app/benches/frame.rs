//! CPU cost of one GUI frame on the demo (`cargo bench -p acego-view --bench frame`): egui
//! layout of the whole window plus tessellation, without a GPU, for the single-episode
//! presets and for compare mode with two and four pinned episodes. Median of 30 frames, the
//! playhead moving every frame (so pictures are decoded and drawn anew); budget 16.7 ms.

use std::sync::Arc;
use std::time::Instant;

use acego_loaders::mixture::Mixture;
use acego_loaders::scan::{ScanOptions, scan};
use acego_session::Session;
use acego_view::gui::GuiApp;
use egui_kittest::Harness;

fn app() -> GuiApp {
    let (_, files) = acego_loaders::demo::in_memory().expect("the demo");
    let m = Mixture::open_config(Arc::new(files), "mixture.toml").expect("the demo mixture");
    let s = scan(&m, &ScanOptions::default(), &mut |_, _| {});
    GuiApp::with_session(Session::new(m, s))
}

fn median_frame_ms(h: &mut Harness<'_, GuiApp>, compare: bool) -> f64 {
    let mut times: Vec<f64> = (0..30)
        .map(|k| {
            let b = &mut h.state_mut().bench;
            if compare {
                b.compare.clock = 10.0 + k as f64;
            } else {
                b.playback.frame = 10 + k;
            }
            let t0 = Instant::now();
            h.step();
            let out = h.output();
            std::hint::black_box(h.ctx.tessellate(out.shapes.clone(), out.pixels_per_point));
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn main() {
    let mut h = Harness::builder()
        .with_size([1600.0, 1000.0])
        .build_ui_state(|ui, app: &mut GuiApp| app.ui(ui), app());
    h.ctx.set_missing_glyph_policy(egui::epaint::text::MissingGlyphPolicy::Tofu);
    let find = |h: &Harness<'_, GuiApp>, source: usize, position: usize| {
        let s = h.state().bench.session.as_ref().expect("open");
        *s.episodes().iter().find(|e| e.source == source && e.position == position).expect("episode")
    };
    for (name, source) in [("human episode (camera + heatmap)", 0), ("robot episode (camera + 3D)", 1)] {
        let e = find(&h, source, 0);
        h.state_mut().bench.select(e);
        h.run();
        println!("{name}: {:.2} ms per frame", median_frame_ms(&mut h, false));
    }
    for n in [2, 4] {
        let b = &mut h.state_mut().bench;
        b.compare = Default::default();
        for (source, position) in [(0, 0), (1, 0), (0, 2), (1, 1)].into_iter().take(n) {
            let e = find(&h, source, position);
            h.state_mut().bench.toggle_pin(e);
        }
        h.run();
        println!("compare, {n} episodes: {:.2} ms per frame", median_frame_ms(&mut h, true));
    }
}
