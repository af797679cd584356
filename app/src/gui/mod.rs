//! The native window: eframe on wgpu around the shared [`Workbench`], with what only a
//! desktop has — local files, the file dialog, native video decoding, saving beside the data.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, channel};

use acego_loaders::frames::{FrameReader, RgbImage};
use acego_loaders::mixture::{LoadedEpisode, Source};
use acego_loaders::output::write_file_atomic;
use acego_loaders::scan::ScanOptions;
use acego_session::Session;
use acego_viewers::workbench::{Platform, UiState, Workbench};

pub use acego_viewers::layout::{Layouts, Preset, View};

/// A scanned session with what was opened and the review-file problems (boxed: a session
/// is large and crosses the channel once).
pub type Loaded = Result<Box<(Session, PathBuf, Vec<String>)>, String>;

/// What the loading thread reports: the metadata's triage first, then the scanned session.
#[derive(Debug)]
pub enum Loading {
    Triaged(acego_session::TriageReport),
    Done(Loaded),
}

/// Open (or generate the demo) and scan on a worker thread, reporting the triage of the
/// metadata and the scan's progress; merge the review files beside what was opened.
pub fn start_loading(path: Option<PathBuf>, progress: Arc<[AtomicUsize; 2]>) -> Receiver<Loading> {
    let (tx, rx) = channel();
    let failed = tx.clone();
    let spawned = std::thread::Builder::new().name("open-and-scan".into()).spawn(move || {
        let open = || -> anyhow::Result<(Session, PathBuf, Vec<String>)> {
            let path = crate::open::resolve(path.as_deref())?;
            let mixture = crate::open::open(Some(&path), None)?;
            let thresholds = acego_session::thresholds_in_force(&mixture);
            tx.send(Loading::Triaged(acego_session::TriageReport::of(&mixture, &thresholds))).ok();
            let stats = crate::cli::StatsArgs::default();
            let (session, _, problems) = crate::stats::open_session(
                mixture,
                &ScanOptions::default(),
                &stats,
                &path,
                &mut |done, total| {
                    progress[0].store(done, Ordering::Relaxed);
                    progress[1].store(total, Ordering::Relaxed);
                },
            );
            Ok((session, path, problems))
        };
        // The window may be gone already; nobody is left to tell.
        let loaded = open().map(Box::new).map_err(|e| format!("{e:#}"));
        tx.send(Loading::Done(loaded)).ok();
    });
    if let Err(e) = spawned {
        failed.send(Loading::Done(Err(format!("cannot start the loading thread: {e}")))).ok();
    }
    rx
}

/// The desktop's side of the [`Platform`] contract.
#[derive(Debug, Default)]
pub struct Desktop {
    /// Where the shown mixture came from (what Save writes next to).
    pub path: Option<PathBuf>,
    /// What was opened (the demo's mixture file when `path` is `None`): review files sit
    /// beside it.
    pub opened: Option<PathBuf>,
    frames: FrameReader,
    /// A folder or TOML picked in the File menu, opened after this frame.
    open_request: Option<PathBuf>,
}

impl Platform for Desktop {
    fn menu_bar(&mut self, ui: &mut egui::Ui, _bench: &Workbench) {
        ui.menu_button("File", |ui| {
            if ui.button("Open folder…").clicked() {
                self.open_request = rfd::FileDialog::new().pick_folder();
            }
            if ui.button("Open mixture TOML…").clicked() {
                self.open_request = rfd::FileDialog::new().add_filter("mixture", &["toml"]).pick_file();
            }
        });
    }

    fn frame(
        &mut self,
        source: &Source,
        episode: &LoadedEpisode,
        camera: &str,
        row: usize,
    ) -> Result<Option<RgbImage>, String> {
        self.frames.frame(source, episode, camera, row).map(|f| Some(f.image)).map_err(|e| e.to_string())
    }

    fn save_config(&mut self, session: &Session) -> Result<String, String> {
        let (target, text) = match &session.mixture().config_path {
            Some(p) => (PathBuf::from(session.mixture().files.describe(p)), session.save_text(None)),
            // A bare dataset folder: a new mixture TOML beside it, never inside the dataset.
            None => {
                let folder = self.path.clone().unwrap_or_default();
                let name =
                    folder.file_name().map_or_else(|| "dataset".into(), |n| n.to_string_lossy().into_owned());
                (folder.with_file_name(format!("{name}.acego.toml")), session.save_text(Some(&name)))
            }
        };
        let text = text.map_err(|e| format!("not saved: {e}"))?;
        write_file_atomic(&target, text.as_bytes()).map_err(|e| format!("not saved: {e}"))?;
        Ok(format!("saved thresholds to {}", target.display()))
    }

    fn export_manifest(&mut self, session: &Session) -> Result<String, String> {
        let Some(out) = rfd::FileDialog::new().set_file_name("manifest.jsonl").save_file() else {
            return Ok("export cancelled".into());
        };
        let (jsonl, _) =
            crate::commands::qc::write_manifest_files(session, &out).map_err(|e| e.to_string())?;
        Ok(format!("manifest written to {}", jsonl.display()))
    }

    fn location(&self) -> String {
        self.path.as_ref().map_or_else(|| "built-in demo".into(), |p| p.display().to_string())
    }

    fn now_unix_s(&self) -> f64 {
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64())
    }

    fn save_review(
        &mut self,
        session: &Session,
        line: &acego_loaders::review::ReviewLine,
    ) -> Result<(), String> {
        let opened = self.opened.as_ref().ok_or("nothing is open")?;
        let (file, _) = crate::reviews::review_file(opened);
        acego_loaders::output::ensure_review_file_outside_sources(session.mixture(), &file)
            .map_err(|e| e.to_string())?;
        crate::reviews::append(&file, line)
    }
}

/// The application: the workbench, the desktop platform and the background loading.
pub struct GuiApp {
    pub bench: Workbench,
    pub desktop: Desktop,
    loading: Option<Receiver<Loading>>,
    progress: Arc<[AtomicUsize; 2]>,
}

impl GuiApp {
    pub fn new(path: Option<PathBuf>) -> Self {
        let mut app = Self::new_empty();
        app.open(path);
        app
    }

    /// An app already holding a session (tests).
    pub fn with_session(session: Session) -> Self {
        let mut app = Self::new_empty();
        app.bench.install(session);
        app
    }

    fn new_empty() -> Self {
        let mut bench = Workbench::default();
        bench.review.reviewer = crate::reviews::reviewer();
        Self {
            bench,
            desktop: Desktop::default(),
            loading: None,
            progress: Arc::new([AtomicUsize::new(0), AtomicUsize::new(0)]),
        }
    }

    fn open(&mut self, path: Option<PathBuf>) {
        self.desktop.path.clone_from(&path);
        self.desktop.frames = FrameReader::new();
        self.bench.clear();
        self.bench.progress = Some((0, 0));
        self.loading = Some(start_loading(path, self.progress.clone()));
    }

    fn poll_loading(&mut self, ctx: &egui::Context) {
        let Some(rx) = &self.loading else { return };
        match rx.try_recv() {
            Ok(Loading::Triaged(report)) => {
                self.bench.triage = Some(report);
                ctx.request_repaint();
            }
            Ok(Loading::Done(Ok(loaded))) => {
                let (session, opened, problems) = *loaded;
                self.loading = None;
                self.desktop.opened = Some(opened);
                self.bench.install(session);
                self.bench.messages.extend(problems);
            }
            Ok(Loading::Done(Err(e))) => {
                self.loading = None;
                self.bench.progress = None;
                self.bench.triage = None;
                self.bench.error(e);
            }
            Err(_) => {
                let p = &self.progress;
                self.bench.progress = Some((p[0].load(Ordering::Relaxed), p[1].load(Ordering::Relaxed)));
                ctx.request_repaint_after(std::time::Duration::from_millis(100));
            }
        }
    }

    /// Draw one frame of the UI into the root `Ui` (also driven by the kittest harness).
    pub fn ui(&mut self, root: &mut egui::Ui) {
        let ctx = root.ctx().clone();
        self.poll_loading(&ctx);
        if let Some(path) = ctx.input(|i| i.raw.dropped_files.first().map(|f| f.path().to_path_buf())) {
            self.open(Some(path));
        }
        self.bench.ui(root, &mut self.desktop);
        if let Some(path) = self.desktop.open_request.take() {
            self.open(Some(path));
        }
    }
}

impl GuiApp {
    /// The UI state a previous run saved (nothing when absent or unreadable).
    pub fn load_ui_state(&mut self, storage: &dyn eframe::Storage) {
        if let Some(p) = eframe::get_value::<UiState>(storage, eframe::APP_KEY) {
            self.bench.restore_ui_state(p);
        }
    }
}

impl std::fmt::Debug for GuiApp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GuiApp")
            .field("desktop", &self.desktop)
            .field("bench", &self.bench)
            .finish_non_exhaustive()
    }
}

impl eframe::App for GuiApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        if self.bench.render_state.is_none() {
            self.bench.render_state = frame.wgpu_render_state().cloned();
        }
        GuiApp::ui(self, ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, eframe::APP_KEY, &self.bench.ui_state());
    }
}

/// `acego-view [PATH]`: the GUI window.
pub fn run(path: Option<PathBuf>) -> anyhow::Result<ExitCode> {
    // Said before a window is tried: winit's own errors name its source files, not the fix.
    if let Some(p) = path.as_ref().filter(|p| std::fs::metadata(p).is_err()) {
        anyhow::bail!("{}: not found (a LeRobot folder or a mixture TOML)", p.display());
    }
    #[cfg(target_os = "linux")]
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        anyhow::bail!(
            "no display (neither DISPLAY nor WAYLAND_DISPLAY is set) for the GUI; `acego-view qc` \
             and `acego-view --headless report --out DIR` need none"
        );
    }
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
            if let Some(storage) = cc.storage {
                app.load_ui_state(storage);
            }
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot start the GUI: {e}"))?;
    Ok(ExitCode::SUCCESS)
}
