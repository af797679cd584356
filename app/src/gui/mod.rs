//! The interactive inspector: eframe on wgpu, the views of `acego-viewers` in fixed panels.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, channel};

use acego_loaders::frames::FrameReader;
use acego_loaders::mixture::Mixture;
use acego_loaders::output::write_file_atomic;
use acego_loaders::scan::{MixtureScan, ScanOptions, scan};
use acego_viewers::episode::EpisodeData;
use acego_viewers::episode_list::{self, ListFilter};
use acego_viewers::episode_view::{self, ImageView};
use acego_viewers::inspector::{EpisodeRef, Inspector};
use acego_viewers::plots::PlotSelection;
use acego_viewers::qc_panel::{self, QcAction, QcScope};
use acego_viewers::timeline::{self, Playback};
use acego_viewers::{coverage_view, heatmap, morphology_view, plots, sources_panel};

type Loaded = Result<(Mixture, MixtureScan), String>;

/// Open (or generate the demo) and scan on a worker thread, reporting progress.
fn start_loading(path: Option<PathBuf>, progress: Arc<[AtomicUsize; 2]>) -> Receiver<Loaded> {
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        let result = crate::open::open(path.as_deref(), None).map_err(|e| format!("{e:#}")).map(|mixture| {
            let s = scan(&mixture, &ScanOptions::default(), &mut |done, total| {
                progress[0].store(done, Ordering::Relaxed);
                progress[1].store(total, Ordering::Relaxed);
            });
            (mixture, s)
        });
        let _ = tx.send(result);
    });
    rx
}

/// The application state.
pub struct GuiApp {
    path: Option<PathBuf>,
    loading: Option<Receiver<Loaded>>,
    progress: Arc<[AtomicUsize; 2]>,
    pub inspector: Option<Inspector>,
    /// Errors and warnings; a bad episode lands here, never a crash.
    pub messages: Vec<String>,
    filter: ListFilter,
    rows: Vec<EpisodeRef>,
    /// The inspector generation `rows` was filtered at.
    rows_generation: u64,
    pub selected: Option<EpisodeRef>,
    pub episode: Option<EpisodeData>,
    pub playback: Playback,
    view: ImageView,
    frames: FrameReader,
    /// Decoded frame per camera, with the episode and step it shows.
    frame_textures: std::collections::HashMap<String, (EpisodeRef, usize, egui::TextureHandle)>,
    heatmap_texture: Option<egui::TextureHandle>,
    qc_scope: QcScope,
    show_messages: bool,
    pub bottom_tab: BottomTab,
    plot_selection: PlotSelection,
    /// Show every camera stream side by side (in sync) instead of the overlay camera only.
    all_cameras: bool,
    /// The window's wgpu device (absent in tests without a window): the 3D view needs it.
    render_state: Option<egui_wgpu::RenderState>,
    scene: Option<Scene3d>,
}

/// The 3D view's renderer, its egui texture and the orbit camera.
struct Scene3d {
    renderer: acego_viewers::scene3d::SceneRenderer,
    texture: Option<egui::TextureId>,
    camera: Option<acego_viewers::scene3d::OrbitCamera>,
    primitives: acego_viewers::scene3d::Primitives,
    /// The episode the camera was framed for.
    framed: Option<EpisodeRef>,
}

/// The views under the timeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum BottomTab {
    Heatmap,
    Plots,
    Coverage,
    Morphology,
    Scene3d,
}

impl GuiApp {
    pub fn new(path: Option<PathBuf>) -> Self {
        let progress = Arc::new([AtomicUsize::new(0), AtomicUsize::new(0)]);
        Self {
            loading: Some(start_loading(path.clone(), progress.clone())),
            path,
            progress,
            inspector: None,
            messages: Vec::new(),
            filter: ListFilter::default(),
            rows: Vec::new(),
            rows_generation: 0,
            selected: None,
            episode: None,
            playback: Playback::default(),
            view: ImageView::default(),
            frames: FrameReader::new(),
            frame_textures: Default::default(),
            heatmap_texture: None,
            qc_scope: QcScope::default(),
            show_messages: false,
            bottom_tab: BottomTab::Heatmap,
            plot_selection: PlotSelection::default(),
            all_cameras: false,
            render_state: None,
            scene: None,
        }
    }

    /// An app already holding a scanned mixture (tests, the headless report).
    pub fn with_inspector(inspector: Inspector) -> Self {
        let mut app = Self::new_empty();
        app.install(inspector);
        app
    }

    /// Where the shown mixture came from (what Save writes next to).
    pub fn set_path(&mut self, path: PathBuf) {
        self.path = Some(path);
    }

    fn new_empty() -> Self {
        let mut app = Self::new(None);
        app.loading = None;
        app
    }

    fn install(&mut self, inspector: Inspector) {
        for s in &inspector.mixture.sources {
            self.messages.extend(s.notices.iter().cloned());
            if let Err(e) = &s.dataset {
                self.messages.push(format!("source `{}`: {e}", s.config.name));
            }
        }
        self.rows = episode_list::filtered(&inspector, &self.filter);
        let first = self.rows.first().copied();
        self.inspector = Some(inspector);
        if let Some(e) = first {
            self.select(e);
        }
    }

    fn open(&mut self, path: PathBuf) {
        self.path = Some(path.clone());
        self.inspector = None;
        self.episode = None;
        self.selected = None;
        self.frames = FrameReader::new();
        self.loading = Some(start_loading(Some(path), self.progress.clone()));
    }

    /// Select an episode: load its rows (an error goes to the messages panel).
    pub fn select(&mut self, e: EpisodeRef) {
        let Some(inspector) = &self.inspector else { return };
        self.selected = Some(e);
        self.playback = Playback::default();
        self.heatmap_texture = None;
        self.frame_textures.clear();
        match EpisodeData::load(inspector, e) {
            Ok(d) => self.episode = Some(d),
            Err(err) => {
                self.episode = None;
                self.messages.push(format!(
                    "{} episode {}: {err}",
                    inspector.source_name(e.source),
                    e.position
                ));
                self.show_messages = true;
            }
        }
    }

    fn poll_loading(&mut self) {
        let Some(rx) = &self.loading else { return };
        if let Ok(result) = rx.try_recv() {
            self.loading = None;
            match result {
                Ok((mixture, s)) => self.install(Inspector::new(mixture, s)),
                Err(e) => {
                    self.messages.push(e);
                    self.show_messages = true;
                }
            }
        }
    }

    /// The frame of `camera` at the playhead, decoded once per step (errors go to messages).
    fn frame_texture(&mut self, ctx: &egui::Context, camera: &str) -> Option<egui::TextureHandle> {
        let (inspector, episode) = (self.inspector.as_ref()?, self.episode.as_ref()?);
        let frame = self.playback.frame.min(episode.len().saturating_sub(1));
        if let Some((e, f, tex)) = self.frame_textures.get(camera)
            && *e == episode.reference
            && *f == frame
        {
            return Some(tex.clone());
        }
        let source = &inspector.mixture.sources[episode.reference.source];
        match self.frames.frame(source, &episode.loaded, camera, frame) {
            Ok(f) => {
                let image = egui::ColorImage::from_rgb(
                    [f.image.width as usize, f.image.height as usize],
                    &f.image.rgb,
                );
                let tex = ctx.load_texture(format!("camera-{camera}"), image, egui::TextureOptions::LINEAR);
                self.frame_textures.insert(camera.to_owned(), (episode.reference, frame, tex.clone()));
                Some(tex)
            }
            Err(e) => {
                let msg = e.to_string();
                if !self.messages.contains(&msg) {
                    self.messages.push(msg);
                }
                None
            }
        }
    }

    fn save_thresholds(&mut self) {
        let Some(inspector) = &mut self.inspector else { return };
        let mut config = inspector.config_with_edits();
        let target = match &inspector.mixture.config_path {
            Some(p) => PathBuf::from(inspector.mixture.files.describe(p)),
            // A bare dataset folder: a new mixture TOML beside it, never inside the dataset.
            None => {
                let folder = self.path.clone().unwrap_or_default();
                let name =
                    folder.file_name().map_or_else(|| "dataset".into(), |n| n.to_string_lossy().into_owned());
                for s in &mut config.sources {
                    s.path.clone_from(&name);
                }
                folder.with_file_name(format!("{name}.acego.toml"))
            }
        };
        match write_file_atomic(&target, config.to_toml().as_bytes()) {
            Ok(()) => {
                inspector.thresholds_on_disk = inspector.thresholds.clone();
                self.messages.push(format!("saved thresholds to {}", target.display()));
            }
            Err(e) => self.messages.push(e.to_string()),
        }
    }

    fn export_manifest(&mut self) {
        let Some(inspector) = &self.inspector else { return };
        let Some(out) = rfd::FileDialog::new().set_file_name("manifest.jsonl").save_file() else { return };
        let rows = inspector.manifest_rows();
        let version = crate::commands::qc::TOOL_VERSION;
        let jsonl = acego_loaders::manifest::manifest_jsonl(&inspector.mixture, &rows, version);
        let result = write_file_atomic(&out.with_extension("jsonl"), &jsonl).and_then(|()| {
            let pq = acego_loaders::manifest::manifest_parquet(&inspector.mixture, &rows, version)
                .map_err(|e| acego_loaders::LoadError::file(out.display().to_string(), e))?;
            write_file_atomic(&out.with_extension("parquet"), &pq)
        });
        self.messages.push(match result {
            Ok(()) => format!("manifest written to {}", out.with_extension("jsonl").display()),
            Err(e) => e.to_string(),
        });
    }

    /// Draw one frame of the UI into the root `Ui` (also driven by the kittest harness).
    pub fn ui(&mut self, root: &mut egui::Ui) {
        let ctx = &root.ctx().clone();
        self.poll_loading();
        if let Some(path) = ctx.input(|i| i.raw.dropped_files.first().map(|f| f.path().to_path_buf())) {
            self.open(path);
        }
        let dt = f64::from(ctx.input(|i| i.stable_dt));
        if let Some(ep) = &self.episode {
            self.playback.keys(ctx, ep.len());
            self.playback.tick(dt, ep.fps_hz, ep.len());
            if self.playback.playing {
                ctx.request_repaint();
            }
        }
        let (next, prev) = ctx.input(|i| (i.key_pressed(egui::Key::N), i.key_pressed(egui::Key::P)));
        if (next || prev)
            && !ctx.egui_wants_keyboard_input()
            && let Some(inspector) = &self.inspector
            && let Some(e) = episode_list::next_flagged(inspector, &self.rows, self.selected, next)
        {
            self.select(e);
        }
        self.menu_and_status(root);
        if self.inspector.is_none() {
            egui::CentralPanel::default().show(root, |ui| {
                ui.centered_and_justified(|ui| {
                    ui.heading(if self.loading.is_some() { "loading…" } else { "nothing open" })
                });
            });
            if self.loading.is_some() {
                ctx.request_repaint_after(std::time::Duration::from_millis(100));
            }
            return;
        }
        self.left_panel(root);
        self.right_panel(root);
        self.bottom_panel(root);
        let cameras: Vec<String> = self.episode.as_ref().map_or_else(Vec::new, |ep| {
            let main = ep.main_camera.clone().or_else(|| ep.cameras.first().cloned());
            if self.all_cameras { ep.cameras.clone() } else { main.into_iter().collect() }
        });
        let textures: Vec<Option<egui::TextureHandle>> =
            cameras.iter().map(|c| self.frame_texture(ctx, c)).collect();
        egui::CentralPanel::default().show(root, |ui| {
            let Some(ep) = &self.episode else {
                ui.label("select an episode");
                return;
            };
            if ep.cameras.len() > 1 {
                ui.checkbox(&mut self.all_cameras, format!("all {} cameras side by side", ep.cameras.len()));
            }
            if textures.len() <= 1 {
                episode_view::show(
                    ui,
                    ep,
                    self.playback.frame,
                    textures.first().and_then(Option::as_ref),
                    &mut self.view,
                );
                return;
            }
            ui.columns(textures.len(), |cols| {
                for ((col, tex), name) in cols.iter_mut().zip(&textures).zip(&cameras) {
                    col.label(name);
                    if Some(name) == ep.main_camera.as_ref() {
                        episode_view::show(col, ep, self.playback.frame, tex.as_ref(), &mut self.view);
                    } else if let Some(t) = tex {
                        col.add(egui::Image::new(t).shrink_to_fit());
                    }
                }
            });
        });
    }

    fn menu_and_status(&mut self, root: &mut egui::Ui) {
        egui::Panel::top("menu").show(root, |ui| {
            egui::MenuBar::new().ui(ui, |ui| {
                ui.menu_button("File", |ui| {
                    if ui.button("Open folder…").clicked()
                        && let Some(p) = rfd::FileDialog::new().pick_folder()
                    {
                        self.open(p);
                    }
                    if ui.button("Open mixture TOML…").clicked()
                        && let Some(p) = rfd::FileDialog::new().add_filter("mixture", &["toml"]).pick_file()
                    {
                        self.open(p);
                    }
                });
                ui.toggle_value(&mut self.show_messages, format!("messages ({})", self.messages.len()));
            });
        });
        egui::Panel::bottom("status").show(root, |ui| {
            ui.horizontal(|ui| {
                if self.loading.is_some() {
                    let (done, total) =
                        (self.progress[0].load(Ordering::Relaxed), self.progress[1].load(Ordering::Relaxed));
                    ui.add(
                        egui::ProgressBar::new(if total == 0 { 0.0 } else { done as f32 / total as f32 })
                            .desired_width(200.0),
                    );
                    ui.label(format!("scanning {done}/{total}"));
                } else if let Some(i) = &self.inspector {
                    let kept: usize = i.evaluation.sources.iter().map(|s| s.kept).sum();
                    let rejected: usize = i.evaluation.sources.iter().map(|s| s.rejected).sum();
                    ui.label(format!("{} episodes · kept {kept} · rejected {rejected}", i.episodes.len()));
                }
                if let Some(p) = &self.path {
                    ui.label(p.display().to_string());
                } else {
                    ui.label("built-in demo");
                }
            });
        });
        if self.show_messages {
            egui::Panel::bottom("messages").resizable(true).show(root, |ui| {
                egui::ScrollArea::vertical().max_height(120.0).show(ui, |ui| {
                    for m in &self.messages {
                        ui.label(m);
                    }
                });
            });
        }
    }

    fn left_panel(&mut self, root: &mut egui::Ui) {
        let Some(inspector) = &self.inspector else { return };
        let mut clicked = None;
        egui::Panel::left("episodes").default_size(420.0).show(root, |ui| {
            ui.heading("Sources");
            sources_panel::show(ui, inspector);
            ui.separator();
            ui.heading(format!("Episodes ({})", self.rows.len()));
            if episode_list::filter_bar(ui, inspector, &mut self.filter) {
                self.rows = episode_list::filtered(inspector, &self.filter);
            }
            ui.label("N / P: next / previous flagged episode");
            clicked = episode_list::list(ui, inspector, &self.rows, self.selected);
        });
        if let Some(e) = clicked {
            self.select(e);
        }
    }

    fn right_panel(&mut self, root: &mut egui::Ui) {
        let mut action = None;
        egui::Panel::right("qc").default_size(330.0).show(root, |ui| {
            ui.heading("QC thresholds");
            egui::ScrollArea::vertical().show(ui, |ui| {
                if let Some(inspector) = &mut self.inspector {
                    action = qc_panel::show(ui, inspector, &mut self.qc_scope);
                    if let Some(e) = self.selected {
                        ui.separator();
                        ui.strong("selected episode");
                        let t = &inspector.thresholds[e.source];
                        let caption =
                            inspector.scan.table.tasks.get(inspector.scan.table.task[e.row] as usize);
                        let ok = caption.is_some_and(|c| acego_core::qc::caption_ok(c, t));
                        ui.label(format!("“{}”", caption.map_or("", String::as_str)));
                        for r in acego_core::qc::rules::reasons(&inspector.scan.table, e.row, t, ok) {
                            ui.label(format!(
                                "{}: {:.4} vs {:.4} — {}",
                                r.rule.id(),
                                r.value,
                                r.threshold,
                                r.detail
                            ));
                        }
                    }
                }
            });
        });
        // Verdicts changed: refilter once (a verdict or rule filter may now match differently).
        if let Some(inspector) = &self.inspector
            && inspector.generation != self.rows_generation
        {
            self.rows_generation = inspector.generation;
            if self.filter.verdict.is_some() || self.filter.rule.is_some() {
                self.rows = episode_list::filtered(inspector, &self.filter);
            }
        }
        match action {
            Some(QcAction::Save) => self.save_thresholds(),
            Some(QcAction::ExportManifest) => self.export_manifest(),
            None => {}
        }
    }

    fn bottom_panel(&mut self, root: &mut egui::Ui) {
        let (Some(inspector), Some(ep)) = (&self.inspector, &self.episode) else { return };
        egui::Panel::bottom("timeline").resizable(true).default_size(300.0).show(root, |ui| {
            timeline::show(ui, ep, &mut self.playback);
            ui.horizontal(|ui| {
                for (tab, label) in [
                    (BottomTab::Heatmap, "reliability heatmap"),
                    (BottomTab::Plots, "action plots"),
                    (BottomTab::Coverage, "coverage"),
                    (BottomTab::Morphology, "morphology"),
                    (BottomTab::Scene3d, "3D"),
                ] {
                    ui.selectable_value(&mut self.bottom_tab, tab, label);
                }
            });
            match self.bottom_tab {
                BottomTab::Heatmap => {
                    let w_data =
                        ep.source_summary(inspector).reliability.as_ref().map_or([1.0; 2], |r| r.w_data);
                    let params = &inspector.mixture.config.reliability;
                    heatmap::show(ui, ep, self.playback.frame, &mut self.heatmap_texture, w_data, params);
                }
                BottomTab::Plots => plots::show(ui, ep, self.playback.frame, &mut self.plot_selection),
                BottomTab::Coverage => coverage_view::show(ui, inspector),
                BottomTab::Scene3d => match &self.render_state {
                    Some(rs) => {
                        let scene = self.scene.get_or_insert_with(|| Scene3d {
                            renderer: acego_viewers::scene3d::SceneRenderer::new(&rs.device),
                            texture: None,
                            camera: None,
                            primitives: Default::default(),
                            framed: None,
                        });
                        show_scene(ui, rs, scene, inspector, ep, self.playback.frame);
                    }
                    None => {
                        ui.label("the 3D view needs the window's wgpu renderer");
                    }
                },
                BottomTab::Morphology => {
                    let s = ep.reference.source;
                    let name = inspector.source_name(s);
                    match &inspector.robots[s] {
                        Some(Ok(robot)) => morphology_view::show(ui, name, Some(&robot.graph)),
                        Some(Err(e)) => {
                            ui.label(format!("robot of `{name}` did not load: {e}"));
                        }
                        None => morphology_view::show(ui, name, None),
                    }
                }
            }
        });
    }
}

/// The UI state kept between runs (eframe storage): layout choices, not data.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
struct Persisted {
    bottom_tab: BottomTab,
    all_cameras: bool,
    speed: f32,
    smoothed: bool,
}

impl GuiApp {
    fn persisted(&self) -> Persisted {
        Persisted {
            bottom_tab: self.bottom_tab,
            all_cameras: self.all_cameras,
            speed: self.playback.speed,
            smoothed: self.plot_selection.smoothed,
        }
    }

    fn restore(&mut self, p: Persisted) {
        self.bottom_tab = p.bottom_tab;
        self.all_cameras = p.all_cameras;
        self.playback.speed = p.speed;
        self.plot_selection.smoothed = p.smoothed;
    }
}

impl std::fmt::Debug for GuiApp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GuiApp")
            .field("path", &self.path)
            .field("selected", &self.selected)
            .finish_non_exhaustive()
    }
}

impl eframe::App for GuiApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        if self.render_state.is_none() {
            self.render_state = frame.wgpu_render_state().cloned();
        }
        GuiApp::ui(self, ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, eframe::APP_KEY, &self.persisted());
    }
}

/// Render the episode's 3D scene offscreen and show it; drag orbits, right-drag pans,
/// scroll zooms.
fn show_scene(
    ui: &mut egui::Ui,
    rs: &egui_wgpu::RenderState,
    s: &mut Scene3d,
    inspector: &Inspector,
    ep: &EpisodeData,
    frame: usize,
) {
    let (scene, up) = acego_viewers::scene3d::episode_scene(inspector, ep, frame, &s.primitives);
    if s.framed != Some(ep.reference) || s.camera.is_none() {
        s.camera = Some(acego_viewers::scene3d::OrbitCamera::framing(&scene, up));
        s.framed = Some(ep.reference);
    }
    let size = ui.available_size().max(egui::vec2(64.0, 64.0));
    let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
    let camera = s.camera.as_mut().expect("framed above");
    camera.interact(&response, ui);
    let ppp = ui.ctx().pixels_per_point();
    let px = [(rect.width() * ppp) as u32, (rect.height() * ppp) as u32];
    let view = s.renderer.render(&rs.device, &rs.queue, &scene, camera, px);
    let mut renderer = rs.renderer.write();
    let id = match s.texture {
        Some(id) => {
            renderer.update_egui_texture_from_wgpu_texture(
                &rs.device,
                &view,
                egui_wgpu::wgpu::FilterMode::Linear,
                id,
            );
            id
        }
        None => {
            let id = renderer.register_native_texture(&rs.device, &view, egui_wgpu::wgpu::FilterMode::Linear);
            s.texture = Some(id);
            id
        }
    };
    ui.painter().image(
        id,
        rect,
        egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
        egui::Color32::WHITE,
    );
}

/// `acego-view [PATH]`: the GUI window.
pub fn run(path: Option<PathBuf>) -> anyhow::Result<ExitCode> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_inner_size([1480.0, 920.0]).with_title("acego-view"),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        "acego-view",
        options,
        Box::new(move |cc| {
            let mut app = GuiApp::new(path);
            if let Some(p) = cc.storage.and_then(|s| eframe::get_value::<Persisted>(s, eframe::APP_KEY)) {
                app.restore(p);
            }
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot start the GUI: {e}"))?;
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Default)]
    struct MemoryStorage(std::collections::HashMap<String, String>);

    impl eframe::Storage for MemoryStorage {
        fn get_string(&self, key: &str) -> Option<String> {
            self.0.get(key).cloned()
        }
        fn set_string(&mut self, key: &str, value: String) {
            self.0.insert(key.to_owned(), value);
        }
        fn remove_string(&mut self, key: &str) {
            self.0.remove(key);
        }
        fn flush(&mut self) {}
    }

    #[test]
    fn ui_state_survives_a_restart() {
        let mut app = GuiApp::new_empty();
        app.bottom_tab = BottomTab::Coverage;
        app.all_cameras = true;
        app.playback.speed = 2.0;
        let mut storage = MemoryStorage::default();
        eframe::App::save(&mut app, &mut storage);
        let mut fresh = GuiApp::new_empty();
        fresh.restore(eframe::get_value(&storage, eframe::APP_KEY).expect("saved"));
        assert_eq!(fresh.persisted(), app.persisted());
        assert_eq!(fresh.bottom_tab, BottomTab::Coverage);
    }
}
