//! The whole inspector window — episode list, camera view, timeline, tabs, QC panel — as
//! one widget the native window and the browser both draw. What differs between them
//! (decoding video, saving files, fetching remote bytes, their menu entries) comes in
//! through [`Platform`].

use std::collections::HashMap;

use acego_loaders::frames::RgbImage;
use acego_loaders::mixture::{LoadedEpisode, Source};
use egui::RichText;

use acego_session::{Episode, EpisodeRef, Session};

use crate::deep_link::{BottomTab, DeepLink};
use crate::episode_list::{self, ListFilter};
use crate::episode_view::{self, ImageView};
use crate::plots::PlotSelection;
use crate::qc_panel::{self, QcAction, QcScope};
use crate::review_panel::{self, ReviewAction, ReviewUi};
use crate::scene3d::panel::ScenePanel;
use crate::timeline::{self, Playback};
use crate::{coverage_view, heatmap, morphology_view, plots, sources_panel};

/// What the native window and the browser do differently.
pub trait Platform {
    /// Extra entries of the menu bar (open a folder, a URL; copy a link).
    fn menu_bar(&mut self, ui: &mut egui::Ui, bench: &Workbench);
    /// The picture of `camera` at `row`; `Ok(None)` while it is still being decoded
    /// (the platform asks for a repaint when it is ready).
    fn frame(
        &mut self,
        source: &Source,
        episode: &LoadedEpisode,
        camera: &str,
        row: usize,
    ) -> Result<Option<RgbImage>, String>;
    /// Start an attempt at reading (remote sources retry reads that are still fetching).
    fn begin_reads(&mut self) {}
    /// Whether the reads since [`begin_reads`](Self::begin_reads) waited on the network:
    /// then the result is discarded and the attempt is made again on a later frame.
    fn reads_pending(&mut self) -> bool {
        false
    }
    /// Save the edited QC settings; the message says where.
    fn save_config(&mut self, session: &Session) -> Result<String, String>;
    /// Write the episode manifest (JSONL + Parquet); the message says where.
    fn export_manifest(&mut self, session: &Session) -> Result<String, String>;
    /// Where the mixture came from, for the status bar.
    fn location(&self) -> String;
    /// Seconds since the Unix epoch (review lines are stamped with it).
    fn now_unix_s(&self) -> f64;
    /// Keep a new review line (append it to the review file, the browser's storage).
    fn save_review(
        &mut self,
        session: &Session,
        line: &acego_loaders::review::ReviewLine,
    ) -> Result<(), String>;
}

/// The inspector's UI state.
pub struct Workbench {
    pub session: Option<Session>,
    /// Opening in progress: (done, total) of the scan, or `None` when idle.
    pub progress: Option<(usize, usize)>,
    /// Errors and warnings; a bad episode lands here, never a crash.
    pub messages: Vec<String>,
    pub show_messages: bool,
    filter: ListFilter,
    rows: Vec<EpisodeRef>,
    /// The session generation `rows` was filtered at.
    rows_generation: u64,
    pub selected: Option<EpisodeRef>,
    pub episode: Option<Episode>,
    /// The frame to show once the selected episode has loaded (deep links).
    wanted_frame: usize,
    pub playback: Playback,
    view: ImageView,
    /// Decoded frame per camera, with the episode and step it shows.
    frame_textures: HashMap<String, (EpisodeRef, usize, egui::TextureHandle)>,
    heatmap_texture: Option<egui::TextureHandle>,
    qc_scope: QcScope,
    /// Review mode: the reviewer, the bookmark being made, the help overlay.
    pub review: ReviewUi,
    pub bottom_tab: BottomTab,
    pub plot_selection: PlotSelection,
    /// Show every camera stream side by side (in sync) instead of the overlay camera only.
    pub all_cameras: bool,
    /// The window's wgpu device (absent in tests without a window): the 3D view needs it.
    pub render_state: Option<egui_wgpu::RenderState>,
    scene: Option<ScenePanel>,
}

impl std::fmt::Debug for Workbench {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workbench")
            .field("selected", &self.selected)
            .field("playback", &self.playback)
            .field("bottom_tab", &self.bottom_tab)
            .finish_non_exhaustive()
    }
}

impl Default for Workbench {
    fn default() -> Self {
        Self {
            session: None,
            progress: None,
            messages: Vec::new(),
            show_messages: false,
            filter: ListFilter::default(),
            rows: Vec::new(),
            rows_generation: 0,
            selected: None,
            episode: None,
            wanted_frame: 0,
            playback: Playback::default(),
            view: ImageView::default(),
            frame_textures: HashMap::new(),
            heatmap_texture: None,
            qc_scope: QcScope::default(),
            review: ReviewUi::new("reviewer".to_owned()),
            bottom_tab: BottomTab::Heatmap,
            plot_selection: PlotSelection::default(),
            all_cameras: false,
            render_state: None,
            scene: None,
        }
    }
}

impl Workbench {
    /// Show a freshly opened mixture: its notices go to the messages, its first episode
    /// is selected.
    pub fn install(&mut self, session: Session) {
        for s in &session.mixture().sources {
            self.messages.extend(s.notices.iter().cloned());
            if let Err(e) = &s.dataset {
                self.messages.push(format!("source `{}`: {e}", s.config.name));
            }
        }
        self.progress = None;
        self.episode = None;
        self.rows = episode_list::filtered(&session, &self.filter);
        self.selected = self.rows.first().copied();
        self.rows_generation = session.generation();
        self.session = Some(session);
        self.reset_episode_view(0);
    }

    /// Forget what is shown (a new mixture is being opened).
    pub fn clear(&mut self) {
        self.session = None;
        self.episode = None;
        self.selected = None;
        self.rows.clear();
    }

    /// Report an error in the messages panel.
    pub fn error(&mut self, message: String) {
        if !self.messages.contains(&message) {
            self.messages.push(message);
        }
        self.show_messages = true;
    }

    fn reset_episode_view(&mut self, frame: usize) {
        self.episode = None;
        self.wanted_frame = frame;
        self.playback = Playback { frame, speed: self.playback.speed, ..Playback::default() };
        self.heatmap_texture = None;
        self.frame_textures.clear();
    }

    /// Select an episode; it loads on the next frame (an error goes to the messages).
    pub fn select(&mut self, e: EpisodeRef) {
        self.selected = Some(e);
        self.reset_episode_view(0);
    }

    /// Load the selected episode if it is not loaded yet (again on later frames while its
    /// bytes are still being fetched).
    pub fn load_selected(&mut self, platform: &mut dyn Platform) {
        let (Some(session), Some(e)) = (&self.session, self.selected) else { return };
        if self.episode.is_some() {
            return;
        }
        platform.begin_reads();
        let loaded = session.load_episode(e).map_err(|e| e.to_string());
        if platform.reads_pending() {
            return;
        }
        match loaded {
            Ok(d) => {
                self.playback.frame = self.wanted_frame.min(d.len().saturating_sub(1));
                self.episode = Some(d);
            }
            Err(err) => {
                let name = session.source_name(e.source).to_owned();
                self.error(format!("{name} episode {}: {err}", e.position));
                // Not retried: the selection stays, shown empty.
                self.selected = None;
            }
        }
    }

    /// Where the view is, as a deep link.
    pub fn link(&self) -> DeepLink {
        let Some(session) = &self.session else { return DeepLink::default() };
        let Some(e) = self.selected else {
            return DeepLink { view: Some(self.bottom_tab), ..Default::default() };
        };
        DeepLink {
            source: Some(session.source_name(e.source).to_owned()),
            episode: Some(session.table().episode_index[e.row] as usize),
            frame: Some(if self.episode.is_some() { self.playback.frame } else { self.wanted_frame }),
            view: Some(self.bottom_tab),
        }
    }

    /// Go where a deep link says; what it names and this mixture lacks is reported.
    pub fn follow(&mut self, link: &DeepLink) {
        if let Some(v) = link.view {
            self.bottom_tab = v;
        }
        let Some(session) = &self.session else { return };
        let source = match &link.source {
            Some(name) => match session.mixture().sources.iter().position(|s| &s.config.name == name) {
                Some(s) => Some(s),
                None => return self.error(format!("link: no source `{name}` in this mixture")),
            },
            None => None,
        };
        let Some(index) = link.episode else { return };
        let found = session.episodes().iter().copied().find(|e| {
            source.is_none_or(|s| e.source == s) && session.table().episode_index[e.row] as usize == index
        });
        let Some(e) = found else {
            return self.error(format!(
                "link: no episode {index} in {}",
                link.source.as_deref().unwrap_or("the mixture")
            ));
        };
        let frame = link.frame.unwrap_or(0);
        if self.selected == Some(e) && self.episode.is_some() {
            let len = self.episode.as_ref().map_or(1, Episode::len);
            self.playback.frame = frame.min(len.saturating_sub(1));
        } else {
            self.selected = Some(e);
            self.reset_episode_view(frame);
        }
    }

    /// The frame of `camera` at the playhead, decoded once per step.
    fn frame_texture(
        &mut self,
        ctx: &egui::Context,
        platform: &mut dyn Platform,
        camera: &str,
    ) -> Option<egui::TextureHandle> {
        let (session, episode) = (self.session.as_ref()?, self.episode.as_ref()?);
        let frame = self.playback.frame.min(episode.len().saturating_sub(1));
        let cached = self.frame_textures.get(camera);
        if let Some((e, f, tex)) = cached
            && *e == episode.reference
            && *f == frame
        {
            return Some(tex.clone());
        }
        let source = &session.mixture().sources[episode.reference.source];
        match platform.frame(source, &episode.loaded, camera, frame) {
            Ok(Some(f)) => {
                let image = egui::ColorImage::from_rgb([f.width as usize, f.height as usize], &f.rgb);
                let tex = ctx.load_texture(format!("camera-{camera}"), image, egui::TextureOptions::LINEAR);
                self.frame_textures.insert(camera.to_owned(), (episode.reference, frame, tex.clone()));
                Some(tex)
            }
            // Still decoding: keep showing the last picture of this episode meanwhile.
            Ok(None) => cached.filter(|(e, _, _)| *e == episode.reference).map(|(_, _, t)| t.clone()),
            Err(msg) => {
                if !self.messages.contains(&msg) {
                    self.messages.push(msg);
                }
                None
            }
        }
    }

    /// Draw one frame of the whole UI into the root `Ui`.
    pub fn ui(&mut self, root: &mut egui::Ui, platform: &mut dyn Platform) {
        let ctx = &root.ctx().clone();
        self.load_selected(platform);
        self.shortcuts(ctx);
        if let Some(session) = &self.session
            && let Some(a) = review_panel::keys(
                ctx,
                &mut self.review,
                session,
                self.selected,
                self.playback.frame,
                &self.rows,
            )
        {
            self.apply_review(a, platform);
        }
        review_panel::help(ctx, &mut self.review.show_help);
        // Thresholds changed since the episode was derived: re-derive it before drawing, so
        // no view shows weights or markers of other thresholds than those on screen.
        if let (Some(session), Some(ep)) = (&self.session, &mut self.episode)
            && session.refresh(ep)
        {
            self.heatmap_texture = None;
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
            && let Some(session) = &self.session
            && let Some(e) = episode_list::next_flagged(session, &self.rows, self.selected, next)
        {
            self.select(e);
        }
        self.menu_and_status(root, platform);
        if self.session.is_none() {
            egui::CentralPanel::default().show(root, |ui| {
                ui.centered_and_justified(|ui| {
                    ui.heading(if self.progress.is_some() { "loading…" } else { "nothing open" })
                });
            });
            return;
        }
        self.left_panel(root);
        self.right_panel(root, platform);
        self.bottom_panel(root);
        let cameras: Vec<String> = self.episode.as_ref().map_or_else(Vec::new, |ep| {
            let main = ep.main_camera.clone().or_else(|| ep.cameras.first().cloned());
            if self.all_cameras { ep.cameras.clone() } else { main.into_iter().collect() }
        });
        let textures: Vec<Option<egui::TextureHandle>> =
            cameras.iter().map(|c| self.frame_texture(ctx, platform, c)).collect();
        egui::CentralPanel::default().show(root, |ui| {
            let Some(ep) = &self.episode else {
                ui.label(if self.selected.is_some() {
                    "loading the episode…"
                } else {
                    "select an episode"
                });
                return;
            };
            if ep.cameras.len() > 1 {
                ui.checkbox(&mut self.all_cameras, format!("all {} cameras side by side", ep.cameras.len()));
            }
            if textures.len() <= 1 {
                let tex = textures.first().and_then(Option::as_ref);
                episode_view::show(ui, ep, self.playback.frame, tex, &mut self.view);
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

    /// A review edit of the selected episode (kept by the platform), or a selection.
    fn apply_review(&mut self, action: ReviewAction, platform: &mut dyn Platform) {
        match action {
            ReviewAction::Select(e) => self.select(e),
            ReviewAction::Edit(edit) => {
                let (Some(session), Some(e)) = (&mut self.session, self.selected) else { return };
                let line = session.review(&e, &self.review.reviewer, platform.now_unix_s(), edit);
                if let Err(m) = platform.save_review(session, &line) {
                    self.error(format!("review not saved: {m}"));
                }
            }
        }
    }

    /// Ctrl+Z / Ctrl+Shift+Z: undo and redo threshold edits (not while typing).
    fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let Some(session) = &mut self.session else { return };
        let (undo, redo) = ctx.input_mut(|i| {
            let redo = i.consume_key(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::Z);
            (!redo && i.consume_key(egui::Modifiers::COMMAND, egui::Key::Z), redo)
        });
        if undo {
            session.undo();
        } else if redo {
            session.redo();
        }
    }

    fn menu_and_status(&mut self, root: &mut egui::Ui, platform: &mut dyn Platform) {
        egui::Panel::top("menu").show(root, |ui| {
            egui::MenuBar::new().ui(ui, |ui| {
                platform.menu_bar(ui, self);
                ui.toggle_value(&mut self.show_messages, format!("messages ({})", self.messages.len()));
            });
        });
        egui::Panel::bottom("status").show(root, |ui| {
            ui.horizontal(|ui| {
                if let Some((done, total)) = self.progress {
                    let fraction = if total == 0 { 0.0 } else { done as f32 / total as f32 };
                    ui.add(egui::ProgressBar::new(fraction).desired_width(200.0));
                    ui.label(format!("scanning {done}/{total}"));
                } else if let Some(s) = &self.session {
                    let kept: usize = s.counts().iter().map(|c| c.kept).sum();
                    let rejected: usize = s.counts().iter().map(|c| c.rejected).sum();
                    ui.label(format!("{} episodes · kept {kept} · rejected {rejected}", s.episodes().len()));
                }
                ui.label(platform.location());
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
        let Some(session) = &self.session else { return };
        let mut clicked = None;
        egui::Panel::left("episodes").default_size(420.0).show(root, |ui| {
            ui.heading("Sources");
            sources_panel::show(ui, session);
            ui.separator();
            ui.heading(format!("Episodes ({})", self.rows.len()));
            if episode_list::filter_bar(ui, session, &mut self.filter) {
                self.rows = episode_list::filtered(session, &self.filter);
            }
            ui.label("N / P: next / previous flagged episode");
            clicked = episode_list::list(ui, session, &self.rows, self.selected);
        });
        if let Some(e) = clicked {
            self.select(e);
        }
    }

    fn right_panel(&mut self, root: &mut egui::Ui, platform: &mut dyn Platform) {
        let mut action = None;
        let mut review = None;
        egui::Panel::right("qc").default_size(330.0).show(root, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                let Some(session) = &mut self.session else { return };
                if let Some(e) = self.selected {
                    egui::CollapsingHeader::new(RichText::new("Review").heading()).default_open(true).show(
                        ui,
                        |ui| {
                            review = review_panel::panel(ui, &mut self.review, session, e);
                        },
                    );
                    ui.separator();
                }
                ui.heading("QC thresholds");
                action = qc_panel::show(ui, session, &mut self.qc_scope);
                if let Some(e) = self.selected {
                    ui.separator();
                    selected_reasons(ui, session, e);
                }
            });
        });
        // Verdicts changed: refilter once (a verdict or rule filter may now match differently).
        if let Some(session) = &self.session
            && session.generation() != self.rows_generation
        {
            self.rows_generation = session.generation();
            self.rows = episode_list::filtered(session, &self.filter);
        }
        if let Some(edit) = review {
            self.apply_review(ReviewAction::Edit(edit), platform);
        }
        let Some(session) = &mut self.session else { return };
        let result = match action {
            Some(QcAction::Save) => platform.save_config(session).inspect(|_| session.mark_saved()),
            Some(QcAction::ExportManifest) => platform.export_manifest(session),
            None => return,
        };
        self.messages.push(result.unwrap_or_else(|e| e));
    }

    fn bottom_panel(&mut self, root: &mut egui::Ui) {
        let (Some(session), Some(ep)) = (&self.session, &self.episode) else { return };
        egui::Panel::bottom("timeline").resizable(true).default_size(300.0).show(root, |ui| {
            timeline::show(ui, ep, &mut self.playback);
            ui.horizontal(|ui| {
                for tab in BottomTab::ALL {
                    ui.selectable_value(&mut self.bottom_tab, tab, tab.label());
                }
            });
            match self.bottom_tab {
                BottomTab::Heatmap => {
                    let w_data = session.summary().sources[ep.reference.source]
                        .reliability
                        .as_ref()
                        .map_or([1.0; 2], |r| r.w_data);
                    let params = &session.mixture().config.reliability;
                    heatmap::show(ui, ep, self.playback.frame, &mut self.heatmap_texture, w_data, params);
                }
                BottomTab::Plots => plots::show(ui, ep, self.playback.frame, &mut self.plot_selection),
                BottomTab::Coverage => coverage_view::show(ui, session),
                BottomTab::Scene3d => match &self.render_state {
                    Some(rs) => {
                        let scene = self.scene.get_or_insert_with(|| ScenePanel::new(&rs.device));
                        scene.show(ui, rs, session, ep, self.playback.frame);
                    }
                    None => {
                        ui.label("the 3D view needs the window's wgpu renderer");
                    }
                },
                BottomTab::Morphology => {
                    let s = ep.reference.source;
                    let name = session.source_name(s);
                    match session.robot(s) {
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

/// The selected episode's caption and the rules it fails, with values and thresholds.
fn selected_reasons(ui: &mut egui::Ui, session: &Session, e: EpisodeRef) {
    ui.strong("selected episode");
    let t = session.thresholds(e.source);
    let table = session.table();
    let caption = table.tasks.get(table.task[e.row] as usize);
    let ok = caption.is_some_and(|c| acego_core::qc::caption_ok(c, t));
    ui.label(format!("“{}”", caption.map_or("", String::as_str)));
    for r in acego_core::qc::rules::reasons(table, e.row, t, ok) {
        ui.label(format!("{}: {:.4} vs {:.4} — {}", r.rule.id(), r.value, r.threshold, r.detail));
    }
}
