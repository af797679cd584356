//! The whole inspector window — episode list, camera view, timeline, tabs, QC panel — as
//! one widget the native window and the browser both draw. What differs between them
//! (decoding video, saving files, fetching remote bytes, their menu entries) comes in
//! through [`Platform`].

use std::collections::HashMap;

use acego_loaders::frames::RgbImage;
use acego_loaders::mixture::{LoadedEpisode, Source};
use egui::RichText;

use acego_core::qc::StatsTable;
use acego_session::{Episode, EpisodeRef, Session};

use crate::compare_view::{self, CompareAction, CompareState};
use crate::deep_link::DeepLink;
use crate::episode_list::{self, ListFilter};
use crate::episode_view::ImageView;
use crate::layout::{Layouts, Preset, View};
use crate::panes::Panes;
use crate::plots::PlotSelection;
use crate::qc_panel::{self, QcAction, QcScope};
use crate::review_panel::{self, ReviewAction, ReviewUi};
use crate::scene3d::panel::ScenePanel;
use crate::sources_panel;
use crate::timeline::{self, Playback};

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

/// The UI state kept between runs (the window's storage, the browser's local storage):
/// layout choices, not data.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UiState {
    pub layouts: Layouts,
    pub preset: Option<Preset>,
    pub all_cameras: bool,
    pub speed: f32,
    pub smoothed: bool,
}

/// The inspector's UI state.
pub struct Workbench {
    pub session: Option<Session>,
    /// Opening in progress: (done, total) of the scan, or `None` when idle.
    pub progress: Option<(usize, usize)>,
    /// What the metadata decided while the scan runs (shown until the session lands).
    pub triage: Option<acego_session::TriageReport>,
    /// Errors and warnings; a bad episode lands here, never a crash.
    pub messages: Vec<String>,
    pub show_messages: bool,
    filter: ListFilter,
    /// The listed episodes, as positions in the session's episodes.
    rows: Vec<u32>,
    /// The session generation `rows` was filtered at.
    rows_generation: u64,
    /// The list's sort order over every episode, kept between filter changes.
    orders: episode_list::SortCache,
    pub selected: Option<EpisodeRef>,
    pub episode: Option<Episode>,
    /// The frame to show once the selected episode has loaded (deep links).
    wanted_frame: usize,
    pub playback: Playback,
    view: ImageView,
    /// Decoded frame per (episode, camera), with the step it shows.
    frame_textures: HashMap<(EpisodeRef, String), (usize, egui::TextureHandle)>,
    heatmap_texture: Option<egui::TextureHandle>,
    qc_scope: QcScope,
    /// Review mode: the reviewer, the bookmark being made, the help overlay.
    pub review: ReviewUi,
    /// The views' arrangement per preset, as the user left it.
    pub layouts: Layouts,
    /// The preset the user chose; `None` follows the episode (compare, robot or human).
    pub preset: Option<Preset>,
    /// The view a link or the user last brought to the front.
    focus: Option<View>,
    /// The pinned episodes and their shared clock.
    pub compare: CompareState,
    pub plot_selection: PlotSelection,
    /// Show every camera stream side by side (in sync) instead of the overlay camera only.
    pub all_cameras: bool,
    /// The window's wgpu device (absent in tests without a window): the 3D view needs it.
    pub render_state: Option<egui_wgpu::RenderState>,
    scene: Option<ScenePanel>,
    pub doctor: crate::doctor_view::DoctorState,
}

impl std::fmt::Debug for Workbench {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workbench")
            .field("selected", &self.selected)
            .field("playback", &self.playback)
            .field("preset", &self.active_preset())
            .finish_non_exhaustive()
    }
}

impl Default for Workbench {
    fn default() -> Self {
        Self {
            session: None,
            progress: None,
            triage: None,
            messages: Vec::new(),
            show_messages: false,
            filter: ListFilter::default(),
            rows: Vec::new(),
            rows_generation: 0,
            orders: episode_list::SortCache::default(),
            selected: None,
            episode: None,
            wanted_frame: 0,
            playback: Playback::default(),
            view: ImageView::default(),
            frame_textures: HashMap::new(),
            heatmap_texture: None,
            qc_scope: QcScope::default(),
            review: ReviewUi::new("reviewer".to_owned()),
            layouts: Layouts::default(),
            preset: None,
            focus: None,
            compare: CompareState::default(),
            plot_selection: PlotSelection::default(),
            all_cameras: false,
            render_state: None,
            scene: None,
            doctor: Default::default(),
        }
    }
}

impl Workbench {
    /// What is kept between runs.
    pub fn ui_state(&self) -> UiState {
        UiState {
            layouts: self.layouts.clone(),
            preset: self.preset,
            all_cameras: self.all_cameras,
            speed: self.playback.speed,
            smoothed: self.plot_selection.smoothed,
        }
    }

    pub fn restore_ui_state(&mut self, s: UiState) {
        self.layouts = s.layouts;
        self.preset = s.preset;
        self.all_cameras = s.all_cameras;
        self.playback.speed = s.speed;
        self.plot_selection.smoothed = s.smoothed;
    }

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
        self.triage = None;
        self.episode = None;
        // Pins name rows of the previous mixture.
        self.compare = CompareState::default();
        self.rows = episode_list::filtered(&session, &self.filter, &mut self.orders);
        self.selected = self.rows.first().map(|i| session.episodes()[*i as usize]);
        self.rows_generation = session.generation();
        self.session = Some(session);
        self.reset_episode_view(0);
    }

    /// Take a table with more of the same mixture's episodes scanned (`progress` says how
    /// far the scan is): what is selected, loaded and pinned stays, its rows renumbered.
    pub fn grow(&mut self, table: StatsTable, progress: Option<(usize, usize)>) {
        let Some(session) = &mut self.session else { return };
        session.grow(table);
        let renumber = |e: EpisodeRef| {
            session.episodes().iter().copied().find(|n| (n.source, n.position) == (e.source, e.position))
        };
        self.selected = self.selected.and_then(renumber);
        match self.episode.as_mut().map(|ep| (renumber(ep.reference), ep)) {
            Some((Some(e), ep)) => ep.reference = e,
            Some((None, _)) => self.episode = None,
            None => {}
        }
        self.compare.pinned.retain_mut(|p| renumber(p.reference).map(|e| p.reference = e).is_some());
        self.frame_textures.clear();
        self.progress = progress;
    }

    /// Whether the session holds the episode `link` names (a scan in steps may not yet).
    pub fn holds(&self, link: &DeepLink) -> bool {
        link.episode.is_none_or(|i| self.find(link.source.as_deref(), i).is_ok())
    }

    /// Forget what is shown (a new mixture is being opened).
    pub fn clear(&mut self) {
        self.session = None;
        self.triage = None;
        self.episode = None;
        self.selected = None;
        self.rows.clear();
        self.orders = episode_list::SortCache::default();
        self.compare = CompareState::default();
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

    /// Load pinned episodes not loaded yet (again on later frames while bytes are fetching);
    /// re-derive loaded ones whose thresholds changed.
    fn load_pinned(&mut self, platform: &mut dyn Platform) {
        let Some(session) = &self.session else { return };
        // (episode, source name, error) of pins that cannot load.
        let mut failed = Vec::new();
        for p in &mut self.compare.pinned {
            match &mut p.episode {
                Some(ep) => {
                    session.refresh(ep);
                }
                None => {
                    platform.begin_reads();
                    let loaded = session.load_episode(p.reference);
                    if platform.reads_pending() {
                        continue;
                    }
                    match loaded {
                        Ok(ep) => p.episode = Some(ep),
                        Err(e) => {
                            let name = session.source_name(p.reference.source).to_owned();
                            failed.push((p.reference, name, e.to_string()));
                        }
                    }
                }
            }
        }
        for (e, name, err) in failed {
            self.compare.unpin(e);
            self.error(format!("compare: {name} episode {}: {err}", e.position));
        }
    }

    /// The preset in force: the user's choice, else compare mode, else the selected
    /// episode's kind.
    pub fn active_preset(&self) -> Preset {
        if let Some(p) = self.preset {
            return p;
        }
        if self.compare.is_active() {
            return Preset::Compare;
        }
        let robot = self.session.as_ref().zip(self.selected).is_some_and(|(s, e)| {
            s.mixture().sources[e.source].config.kind == acego_loaders::config::SourceKind::Robot
        });
        if robot { Preset::Robot } else { Preset::Human }
    }

    /// Bring a view to the front of the layout in force (adding it back if it was closed).
    pub fn show_view(&mut self, view: View) {
        let preset = self.active_preset();
        self.layouts.show(preset, view);
        self.focus = Some(view);
    }

    /// Pin an episode for comparing, or unpin it if it is pinned.
    pub fn toggle_pin(&mut self, e: EpisodeRef) {
        let action = if self.compare.is_pinned(e) { CompareAction::Unpin(e) } else { CompareAction::Pin(e) };
        self.apply_compare(action);
    }

    /// Where the view is, as a deep link.
    pub fn link(&self) -> DeepLink {
        let Some(session) = &self.session else { return DeepLink::default() };
        let preset = self.active_preset();
        let visible = self.layouts.visible(preset);
        let view = self.focus.filter(|v| visible.contains(v)).or_else(|| visible.last().copied());
        let compare: Vec<(String, usize)> = self
            .compare
            .pinned
            .iter()
            .map(|p| {
                let e = p.reference;
                (session.source_name(e.source).to_owned(), session.table().episode_index[e.row] as usize)
            })
            .collect();
        let active = !compare.is_empty();
        let mut link = DeepLink {
            view,
            layout: self.preset,
            align: active.then_some(self.compare.alignment),
            at: active.then_some(self.compare.clock),
            compare,
            ..Default::default()
        };
        if let Some(e) = self.selected {
            link.source = Some(session.source_name(e.source).to_owned());
            link.episode = Some(session.table().episode_index[e.row] as usize);
            link.frame = Some(if self.episode.is_some() { self.playback.frame } else { self.wanted_frame });
        }
        link
    }

    /// The episode a link names by source name and `episode_index`.
    fn find(&self, source: Option<&str>, index: usize) -> Result<EpisodeRef, String> {
        let Some(session) = &self.session else { return Err("nothing open".into()) };
        let source = match source {
            Some(name) => match session.mixture().sources.iter().position(|s| s.config.name == name) {
                Some(s) => Some(s),
                None => return Err(format!("link: no source `{name}` in this mixture")),
            },
            None => None,
        };
        session
            .episodes()
            .iter()
            .copied()
            .find(|e| {
                source.is_none_or(|s| e.source == s) && session.table().episode_index[e.row] as usize == index
            })
            .ok_or_else(|| {
                format!(
                    "link: no episode {index} in {}",
                    source.map_or("the mixture", |s| session.source_name(s))
                )
            })
    }

    /// Go where a deep link says; what it names and this mixture lacks is reported.
    pub fn follow(&mut self, link: &DeepLink) {
        if self.session.is_none() {
            return;
        }
        if link.layout.is_some() {
            self.preset = link.layout;
        }
        if !link.compare.is_empty() {
            let mut set =
                CompareState { alignment: link.align.unwrap_or_default(), ..CompareState::default() };
            for (name, index) in &link.compare {
                match self.find(Some(name), *index) {
                    Ok(e) => {
                        set.pin(e);
                    }
                    Err(m) => self.error(m),
                }
            }
            set.channel = self.compare.channel;
            self.compare = set;
        } else if let Some(a) = link.align {
            self.compare.set_alignment(a);
        }
        if let Some(at) = link.at {
            self.compare.clock = at;
        }
        if let Some(index) = link.episode {
            match self.find(link.source.as_deref(), index) {
                Err(m) => self.error(m),
                Ok(e) => {
                    let frame = link.frame.unwrap_or(0);
                    if self.selected == Some(e) && self.episode.is_some() {
                        let len = self.episode.as_ref().map_or(1, Episode::len);
                        self.playback.frame = frame.min(len.saturating_sub(1));
                    } else {
                        self.selected = Some(e);
                        self.reset_episode_view(frame);
                    }
                }
            }
        }
        if let Some(v) = link.view {
            self.show_view(v);
        }
    }

    /// The frame of `camera` of `episode` at `step`, decoded once per step.
    fn texture_of(
        &mut self,
        ctx: &egui::Context,
        platform: &mut dyn Platform,
        episode: &Episode,
        camera: &str,
        step: usize,
    ) -> Option<egui::TextureHandle> {
        let session = self.session.as_ref()?;
        let key = (episode.reference, camera.to_owned());
        let cached = self.frame_textures.get(&key);
        if let Some((f, tex)) = cached
            && *f == step
        {
            return Some(tex.clone());
        }
        let source = &session.mixture().sources[episode.reference.source];
        match platform.frame(source, &episode.loaded, camera, step) {
            Ok(Some(f)) => {
                let image = egui::ColorImage::from_rgb([f.width as usize, f.height as usize], &f.rgb);
                let name = format!("camera-{}-{}-{camera}", episode.reference.source, episode.reference.row);
                let tex = crate::texture::load(ctx, name, image, egui::TextureOptions::LINEAR);
                self.frame_textures.insert(key, (step, tex.clone()));
                Some(tex)
            }
            // Still decoding: keep showing the last picture of this episode meanwhile.
            Ok(None) => cached.map(|(_, t)| t.clone()),
            Err(msg) => {
                if !self.messages.contains(&msg) {
                    self.messages.push(msg);
                }
                None
            }
        }
    }

    /// The selected episode's cameras (the overlay camera only, unless all are asked for)
    /// with their pictures at the playhead.
    fn camera_textures(
        &mut self,
        ctx: &egui::Context,
        platform: &mut dyn Platform,
    ) -> Vec<(String, Option<egui::TextureHandle>)> {
        let Some(ep) = self.episode.take() else { return Vec::new() };
        let names: Vec<String> = if self.all_cameras {
            ep.cameras.clone()
        } else {
            ep.overlay_camera().map(str::to_owned).into_iter().collect()
        };
        let step = self.playback.frame.min(ep.len().saturating_sub(1));
        let out = names
            .into_iter()
            .map(|c| {
                let t = self.texture_of(ctx, platform, &ep, &c, step);
                (c, t)
            })
            .collect();
        self.episode = Some(ep);
        out
    }

    /// Each pinned episode's main camera at the step the compare clock gives it.
    fn compare_textures(
        &mut self,
        ctx: &egui::Context,
        platform: &mut dyn Platform,
    ) -> Vec<Option<egui::TextureHandle>> {
        let steps = self.compare.steps();
        let mut pinned = std::mem::take(&mut self.compare.pinned);
        let out = pinned
            .iter_mut()
            .zip(steps)
            .map(|(p, step)| {
                let (ep, step) = (p.episode.as_ref()?, step?);
                self.texture_of(ctx, platform, ep, ep.overlay_camera()?, step)
            })
            .collect();
        self.compare.pinned = pinned;
        // Pictures of episodes no longer shown are dropped.
        let (selected, pins) = (self.selected, self.compare.references());
        self.frame_textures.retain(|(e, _), _| Some(*e) == selected || pins.contains(e));
        out
    }

    /// Draw one frame of the whole UI into the root `Ui`.
    pub fn ui(&mut self, root: &mut egui::Ui, platform: &mut dyn Platform) {
        let ctx = &root.ctx().clone();
        self.load_selected(platform);
        self.load_pinned(platform);
        if crate::doctor_view::advance(&mut self.doctor, self.session.as_ref(), platform) {
            ctx.request_repaint();
        }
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
        let comparing = self.active_preset() == Preset::Compare && self.compare.is_active();
        if comparing {
            self.compare.keys(ctx);
            self.compare.tick(dt);
            if self.compare.playing {
                ctx.request_repaint();
            }
        } else if let Some(ep) = &self.episode {
            self.playback.keys(ctx, ep.len());
            self.playback.tick(dt, ep.fps_hz, ep.len());
            if self.playback.playing {
                ctx.request_repaint();
            }
        }
        let (next, prev, pin) = ctx.input(|i| {
            (i.key_pressed(egui::Key::N), i.key_pressed(egui::Key::P), i.key_pressed(egui::Key::V))
        });
        if !ctx.egui_wants_keyboard_input() {
            if (next || prev)
                && let Some(session) = &self.session
                && let Some(e) = episode_list::next_flagged(session, &self.rows, self.selected, next)
            {
                self.select(e);
            }
            if pin && let Some(e) = self.selected {
                self.toggle_pin(e);
            }
        }
        self.menu_and_status(root, platform);
        if self.session.is_none() {
            egui::CentralPanel::default().show(root, |ui| match &self.triage {
                Some(report) => crate::triage_view::ui(ui, report, self.progress),
                None => {
                    ui.centered_and_justified(|ui| {
                        ui.heading(if self.progress.is_some() { "loading…" } else { "nothing open" })
                    });
                }
            });
            return;
        }
        self.left_panel(root);
        self.right_panel(root, platform);
        self.timeline_panel(root, comparing);
        let cameras = self.camera_textures(ctx, platform);
        let compare_textures = self.compare_textures(ctx, platform);
        let preset = self.active_preset();
        let Some(session) = &self.session else { return };
        let mut panes = Panes {
            session,
            episode: self.episode.as_ref(),
            frame: self.playback.frame,
            cameras: &cameras,
            all_cameras: &mut self.all_cameras,
            image_view: &mut self.view,
            heatmap_texture: &mut self.heatmap_texture,
            plot_selection: &mut self.plot_selection,
            render_state: self.render_state.as_ref(),
            scene: &mut self.scene,
            compare: &mut self.compare,
            compare_textures: &compare_textures,
            actions: Vec::new(),
            doctor: &mut self.doctor,
            doctor_action: None,
        };
        let tree = self.layouts.tree_mut(preset);
        egui::CentralPanel::default().show(root, |ui| tree.ui(&mut panes, ui));
        let actions = std::mem::take(&mut panes.actions);
        let doctor = panes.doctor_action.take();
        for a in actions {
            self.apply_compare(a);
        }
        if let Some(a) = doctor {
            self.apply_doctor(a);
        }
    }

    /// A doctor's change applied through the session: every verdict follows, and the shown
    /// episodes are read again under the new config.
    pub fn apply_doctor(&mut self, action: crate::doctor_view::DoctorAction) {
        let Some(session) = self.session.as_mut() else { return };
        let crate::doctor_view::DoctorAction::Apply { source, config } = action;
        match session.apply_source_config(source, *config) {
            Ok(keys) => {
                self.doctor.request(source);
                self.doctor.applied = Some(keys.join(", "));
                // Read again at the step shown (not the one it was first opened at).
                self.reset_episode_view(self.playback.frame);
                for p in &mut self.compare.pinned {
                    p.episode = None;
                }
            }
            Err(m) => self.error(format!("doctor: {m}")),
        }
    }

    fn apply_compare(&mut self, action: CompareAction) {
        match action {
            CompareAction::Pin(e) => {
                if !self.compare.pin(e) {
                    self.error(format!("compare: at most {} episodes", acego_session::MAX_COMPARED));
                }
            }
            CompareAction::Unpin(e) => self.compare.unpin(e),
            CompareAction::Select(e) => self.select(e),
        }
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
                self.layout_menu(ui);
                ui.toggle_value(&mut self.show_messages, format!("messages ({})", self.messages.len()));
            });
        });
        egui::Panel::bottom("status").show(root, |ui| {
            ui.horizontal(|ui| {
                if let Some((done, total)) = self.progress {
                    let fraction = if total == 0 { 0.0 } else { done as f32 / total as f32 };
                    ui.add(egui::ProgressBar::new(fraction).desired_width(200.0));
                    ui.label(format!("scanning {done}/{total}"));
                }
                if let Some(s) = &self.session {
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
                self.rows = episode_list::filtered(session, &self.filter, &mut self.orders);
            }
            ui.label("N / P: next / previous flagged episode · V: pin for compare");
            clicked = episode_list::list(ui, session, &self.rows, self.selected);
        });
        if let Some(e) = clicked {
            self.select(e);
        }
    }

    /// Layout: the preset in force, reset, and which views the layout holds.
    fn layout_menu(&mut self, ui: &mut egui::Ui) {
        ui.menu_button("Layout", |ui| {
            let mut preset = self.preset;
            ui.radio_value(&mut preset, None, "automatic (by source kind, compare when pinned)");
            for p in Preset::ALL {
                ui.radio_value(&mut preset, Some(p), format!("{} layout", p.key()));
            }
            self.preset = preset;
            ui.separator();
            let active = self.active_preset();
            if ui.button(format!("reset the {} layout", active.key())).clicked() {
                self.layouts.reset(active);
            }
            ui.separator();
            for v in View::ALL {
                let mut shown = self.layouts.contains(active, v);
                if ui.checkbox(&mut shown, v.label()).changed() {
                    if shown {
                        self.show_view(v);
                    } else {
                        self.layouts.close(active, v);
                    }
                }
            }
        });
    }

    fn right_panel(&mut self, root: &mut egui::Ui, platform: &mut dyn Platform) {
        let mut action = None;
        let mut review = None;
        let mut compare = None;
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
                    ui.separator();
                    egui::CollapsingHeader::new("compare with…").default_open(false).show(ui, |ui| {
                        compare = compare_view::suggestions(ui, session, &self.compare, e);
                    });
                }
            });
        });
        // Verdicts changed: refilter once (a verdict or rule filter may now match differently).
        if let Some(session) = &self.session
            && session.generation() != self.rows_generation
        {
            self.rows_generation = session.generation();
            self.rows = episode_list::filtered(session, &self.filter, &mut self.orders);
        }
        if let Some(edit) = review {
            self.apply_review(ReviewAction::Edit(edit), platform);
        }
        // "compare" beside a suggestion pins the selected episode and the suggestion.
        if let (Some(CompareAction::Pin(o)), Some(e)) = (compare, self.selected) {
            self.compare.pin(e);
            self.apply_compare(CompareAction::Pin(o));
        }
        let Some(session) = &mut self.session else { return };
        let result = match action {
            Some(QcAction::Save) => platform.save_config(session).inspect(|_| session.mark_saved()),
            Some(QcAction::ExportManifest) => platform.export_manifest(session),
            None => return,
        };
        self.messages.push(result.unwrap_or_else(|e| e));
    }

    /// The timeline under the views: the selected episode's, or the compare clock.
    fn timeline_panel(&mut self, root: &mut egui::Ui, comparing: bool) {
        let Some(session) = &self.session else { return };
        let mut action = None;
        egui::Panel::bottom("timeline").show(root, |ui| {
            if comparing {
                action = compare_view::timeline(ui, session, &mut self.compare);
            } else if let Some(ep) = &self.episode {
                timeline::show(ui, ep, &mut self.playback);
            } else {
                ui.label(if self.selected.is_some() {
                    "loading the episode…"
                } else {
                    "select an episode"
                });
            }
        });
        if let Some(a) = action {
            self.apply_compare(a);
        }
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
