//! The page's app: opens the target (demo, `?url=`, a dropped zip), keeps the address bar's
//! fragment and the view in step, and publishes its state.

use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Arc;

use acego_loaders::http_source::HttpSource;
use acego_loaders::mixture::{EntryPoint, Mixture, find_entry_point};
use acego_loaders::scan::{ScanOptions, Steps, scan, scan_incremental, stat_files};
use acego_loaders::stats_file::{self, STATS_FILE, table_dir_name};
use acego_loaders::{ByteError, ByteSource, LoadError};
use acego_session::{Session, TriageReport, thresholds_in_force};
use acego_viewers::deep_link::DeepLink;
use acego_viewers::workbench::Workbench;

use crate::browser::Browser;
use crate::drop::{Dropped, Drops};
use crate::target::{Target, target};
use crate::{fetch, page};

/// What to open inside a target's files. A folder is opened from its parent, where its
/// published statistics table sits beside it.
fn entry(target: &Target) -> EntryPoint {
    match target {
        Target::Mixture { config, .. } => EntryPoint::Config(config.clone()),
        Target::Folder { name, .. } => EntryPoint::Folder { root: name.clone(), name: name.clone() },
        Target::Demo => EntryPoint::Config("mixture.toml".into()),
    }
}

/// The URL the target's files are read under: a folder's parent, a mixture's folder.
fn files_url(target: &Target) -> Option<&str> {
    match target {
        Target::Folder { base_url, .. } => {
            Some(base_url.rsplit_once('/').map_or(base_url.as_str(), |(p, _)| p))
        }
        Target::Mixture { base_url, .. } => Some(base_url),
        Target::Demo => None,
    }
}

/// Where `acego-view scan` puts the target's statistics table, inside its files.
fn table_path(target: &Target) -> Option<String> {
    let dir = match target {
        Target::Folder { name, .. } => table_dir_name(name, true),
        Target::Mixture { config, .. } => table_dir_name(config, false),
        Target::Demo => return None,
    };
    Some(format!("{dir}/{STATS_FILE}"))
}

/// The metadata's triage of the mixture at `entry`: what the page lists while it scans,
/// and the mixture, which the open then starts from instead of reading it again.
fn triage_of(files: &Arc<dyn ByteSource>, entry: &EntryPoint) -> Result<(TriageReport, Mixture), String> {
    let mixture = Mixture::open_entry(files.clone(), entry).map_err(|e| e.to_string())?;
    Ok((TriageReport::of(&mixture, &thresholds_in_force(&mixture)), mixture))
}

/// The metadata's triage as it lands: the report with its mixture, and the bytes fetched
/// by then.
type Triaged = (Result<(TriageReport, Mixture), String>, u64);

/// The metadata's triage of a remote target as a task of its own, started with the page:
/// each round of fetches follows the last as soon as its bytes land, where one attempt per
/// frame waited for the next frame (a software-rendered frame takes a fifth of a second)
/// and the first for the page's first frames. The published table is asked for in the same
/// rounds, so the open after the triage finds it (or its absence) fetched.
fn spawn_triage(
    http: &Arc<HttpSource>,
    target: &Target,
    ctx: &egui::Context,
) -> Rc<RefCell<Option<Triaged>>> {
    let out: Rc<RefCell<Option<Triaged>>> = Rc::default();
    let (http, ctx, done) = (http.clone(), ctx.clone(), Rc::clone(&out));
    let (entry, table) = (entry(target), table_path(target));
    wasm_bindgen_futures::spawn_local(async move {
        let files: Arc<dyn ByteSource> = http.clone();
        let report = loop {
            if Rc::strong_count(&done) == 1 {
                // The page opened something else (a drop) and let go of this triage.
                return;
            }
            let attempt = || {
                if let Some(path) = &table {
                    files.exists(path);
                }
                triage_of(&files, &entry)
            };
            if let Some(report) = http.attempt(attempt) {
                break report;
            }
            fetch::fetch_misses(&http).await;
        };
        *done.borrow_mut() = Some((report, http.fetched_bytes()));
        ctx.request_repaint();
    });
    out
}

/// Open a mixture with its statistics table at `table` (when published): the session, its
/// episodes the table does not hold for their current file sizes scanned (with an
/// up-to-date table no episode data is fetched), or, without a table, the mixture to scan.
/// Also returns what was wrong with the table.
fn open_mixture(
    files: &Arc<dyn ByteSource>,
    entry: &EntryPoint,
    triaged: Option<&Mixture>,
    table: Option<&str>,
) -> Result<(Result<Session, Mixture>, Vec<String>), String> {
    let mixture = match triaged {
        Some(m) => m.clone(),
        None => Mixture::open_entry(files.clone(), entry).map_err(|e| e.to_string())?,
    };
    let options = ScanOptions::default();
    let mut warnings = Vec::new();
    let stored = match table.map(|path| stats_file::read_from(files.as_ref(), path, &mixture)) {
        None | Some(Ok(None)) => None,
        Some(Ok(Some(stored))) => Some(stored),
        // Not fetched yet: this attempt ends here, before it scans what the table may hold.
        Some(Err(e @ LoadError::Bytes(ByteError::Pending { .. }))) => return Err(e.to_string()),
        Some(Err(e)) => {
            warnings.push(format!("{e}; every episode is scanned"));
            None
        }
    };
    let Some(stored) = stored else { return Ok((Err(mixture), warnings)) };
    warnings.extend(stored.stale_sources(&mixture, &options));
    // Every file's size before the scan compares them, so no episode is read for want of one.
    stat_files(&mixture).map_err(|e| e.to_string())?;
    let scanned = scan_incremental(&mixture, &options, Some(&stored), &mut |_, _| {});
    Ok((Ok(Session::scanned(mixture, &options, scanned.table)), warnings))
}

/// A session over every episode of a mixture held in memory (the demo, a dropped zip).
fn open_in_memory(files: Arc<dyn ByteSource>, entry: &EntryPoint) -> Result<Session, String> {
    let mixture = Mixture::open_entry(files, entry).map_err(|e| e.to_string())?;
    let options = ScanOptions::default();
    let table = scan(&mixture, &options, &mut |_, _| {});
    Ok(Session::scanned(mixture, &options, table))
}

/// Episodes the scan of a remote mixture without a table adds per step, at most: a step is
/// one frame's work once its bytes are in, and the page shows the table after each.
const STEP_EPISODES: usize = 256;

pub struct WebApp {
    bench: Workbench,
    browser: Browser,
    /// What is being opened; `None` once shown (or failed).
    opening: Option<Target>,
    /// The scan in steps of a remote mixture without a table, once it is open.
    steps: Option<(Mixture, Steps)>,
    /// Whether the link the page was opened with has been followed (a scan in steps
    /// follows it once the episode it names is in).
    followed: bool,
    /// Frames drawn while opening (the demo is generated after the first, so the page
    /// shows "loading" instead of a blank canvas).
    opening_frames: usize,
    /// The metadata's triage while its task runs (remote targets; started with the page).
    triage: Option<Rc<RefCell<Option<Triaged>>>>,
    /// The mixture the triage read, where the open starts.
    triaged_mixture: Option<Mixture>,
    /// When the metadata's triage was in (it is tried once per opening): its episodes,
    /// rejections and the bytes fetched by then, for `window.acegoState`.
    triaged: Option<serde_json::Value>,
    /// The link the page was opened with, followed once the mixture is in.
    initial_link: DeepLink,
    typed_fragment: Rc<RefCell<Option<String>>>,
    drops: Drops,
    /// The graphics backend wgpu picked (WebGPU, or WebGL2 through GL).
    renderer: String,
    /// The fragment last written to the address bar.
    written: String,
    published: String,
}

impl WebApp {
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let (search, href, hash) = page::address();
        let mut bench = Workbench::default();
        bench.render_state = cc.wgpu_render_state.clone();
        // The layout this browser kept (its local storage); a deep link's preset wins later.
        if let Some(state) = cc.storage.and_then(|s| eframe::get_value(s, eframe::APP_KEY)) {
            bench.restore_ui_state(state);
        }
        let mut browser = Browser::new(cc.egui_ctx.clone());
        let opening = match target(&search, &href) {
            Ok(t) => Some(t),
            Err(e) => {
                bench.error(e);
                None
            }
        };
        browser.location = match &opening {
            Some(Target::Folder { base_url, .. }) => base_url.clone(),
            Some(Target::Mixture { base_url, config }) => format!("{base_url}/{config}"),
            _ => "built-in demo (generated in this page)".into(),
        };
        if let Some(url) = opening.as_ref().and_then(files_url) {
            browser.http = Some(Arc::new(HttpSource::new(url)));
        }
        // Before the first frame: its fetches overlap the page's first (slow) frames.
        let triage =
            opening.as_ref().zip(browser.http.as_ref()).map(|(t, http)| spawn_triage(http, t, &cc.egui_ctx));
        bench.progress = opening.as_ref().map(|_| (0, 0));
        Self {
            bench,
            browser,
            opening,
            steps: None,
            followed: false,
            opening_frames: 0,
            triage,
            triaged_mixture: None,
            triaged: None,
            initial_link: DeepLink::parse(&hash),
            typed_fragment: page::watch_fragment(&cc.egui_ctx),
            drops: Drops::new(&cc.egui_ctx),
            renderer: cc
                .wgpu_render_state
                .as_ref()
                .map_or_else(|| "none".into(), |rs| format!("{:?}", rs.adapter.get_info().backend)),
            written: String::new(),
            published: String::new(),
        }
    }

    /// One step of opening: the demo in one go; a remote mixture as one attempt, with its
    /// misses fetched before the next.
    fn open_step(&mut self) {
        let Some(t) = &self.opening else { return };
        self.opening_frames += 1;
        if self.opening_frames < 2 {
            self.browser.ctx.request_repaint();
            return;
        }
        let result = match (t, &self.browser.http) {
            (Target::Demo, _) => acego_loaders::demo::in_memory()
                .and_then(|(_, files)| open_in_memory(Arc::new(files), &entry(t)))
                .map(|s| (s, Vec::new())),
            (_, Some(http)) => {
                if http.in_flight() > 0 {
                    // A scan in steps shows its own progress beside its session.
                    if self.bench.session.is_none() {
                        self.bench.progress = Some((0, http.in_flight()));
                    }
                    return;
                }
                let files: Arc<dyn ByteSource> = http.clone();
                if self.triaged.is_none() {
                    // The triage first (its own task): it lists the episodes from metadata
                    // alone, then the open and the scan's fetches run.
                    let triage = self.triage.get_or_insert_with(|| spawn_triage(http, t, &self.browser.ctx));
                    let Some((triaged, fetched_bytes)) = triage.borrow_mut().take() else { return };
                    let (report, mixture) = triaged.ok().unzip();
                    self.triaged = Some(serde_json::json!({
                        "episodes": report.as_ref().map(|r| r.rows.len()),
                        "rejected": report.as_ref().map(|r| r.counts().iter().map(|c| c.1).sum::<usize>()),
                        "fetched_bytes": fetched_bytes,
                    }));
                    self.bench.triage = report;
                    self.triaged_mixture = mixture;
                    // The list shows this frame; the open starts with the next.
                    self.browser.ctx.request_repaint();
                    return;
                }
                if self.steps.is_some() {
                    let http = http.clone();
                    return self.scan_step(&http);
                }
                let (triaged, table) = (self.triaged_mixture.as_ref(), table_path(t));
                let opened = http.attempt(|| open_mixture(&files, &entry(t), triaged, table.as_deref()));
                if opened.is_some() {
                    // The session or the scan holds the mixture now.
                    self.triaged_mixture = None;
                }
                match opened {
                    Some(Ok((Err(mixture), warnings))) => {
                        self.bench.messages.extend(warnings);
                        let steps = Steps::new(&mixture, &ScanOptions::default(), STEP_EPISODES);
                        self.steps = Some((mixture, steps));
                        self.browser.ctx.request_repaint();
                        return;
                    }
                    Some(Ok((Ok(session), warnings))) => Ok((session, warnings)),
                    Some(Err(e)) => Err(e),
                    None => {
                        fetch::spawn_misses(http, &self.browser.ctx);
                        return;
                    }
                }
            }
            (_, None) => Err("no source to read".into()),
        };
        self.opening = None;
        match result {
            Ok((session, warnings)) => {
                self.bench.messages.extend(warnings);
                self.install(session);
                self.bench.follow(&self.initial_link);
                self.followed = true;
            }
            Err(e) => {
                self.bench.progress = None;
                self.bench.triage = None;
                self.bench.error(e);
            }
        }
    }

    /// One step of a scan in steps, once its bytes are in: the table so far is shown, and
    /// the opening link followed once its episode is in.
    fn scan_step(&mut self, http: &Arc<HttpSource>) {
        let Some((mixture, steps)) = &mut self.steps else { return };
        let Some(scanned) = http.attempt(|| steps.next(mixture)) else {
            fetch::spawn_misses(http, &self.browser.ctx);
            return;
        };
        steps.take(mixture, &scanned);
        let table = scanned.table;
        let progress = (!steps.finished()).then(|| steps.progress());
        if self.bench.session.is_none() {
            let session = Session::scanned(mixture.clone(), &ScanOptions::default(), table);
            self.install(session);
            self.bench.progress = progress;
        } else {
            self.bench.grow(table, progress);
        }
        if progress.is_none() {
            self.steps = None;
            self.opening = None;
        }
        if !self.followed && (progress.is_none() || self.bench.holds(&self.initial_link)) {
            self.bench.follow(&self.initial_link);
            self.followed = true;
        }
        self.browser.ctx.request_repaint();
    }

    /// Show a session, with the review lines this browser keeps for its location.
    fn install(&mut self, mut session: Session) {
        let text = self.browser.stored_reviews();
        if !text.is_empty() {
            let (lines, problems) = acego_loaders::review::parse("stored reviews", &text);
            session.set_reviews(lines);
            self.bench.messages.extend(problems);
        }
        self.bench.install(session);
    }

    /// Merge a dropped review file: its lines join the session's and this browser's.
    fn merge_reviews(&mut self, name: &str, text: &str) {
        let Some(session) = &mut self.bench.session else { return };
        let (lines, problems) = acego_loaders::review::parse(name, text);
        let mut all = session.reviews().lines().to_vec();
        all.extend(lines);
        let stored: String = all.iter().map(|l| format!("{}\n", l.to_json())).collect();
        session.set_reviews(all);
        self.bench.messages.extend(problems);
        if let Err(e) = page::store(&self.browser.review_key(), &stored) {
            self.bench.error(e);
        }
    }

    /// Open a dropped zip or folder in place of what is shown.
    fn open_dropped(&mut self, dropped: Dropped) {
        let dropped = match dropped {
            Ok(crate::drop::Drop::Reviews(name, text)) => return self.merge_reviews(&name, &text),
            Ok(crate::drop::Drop::Tree(name, files)) => Ok((name, files)),
            Err(e) => Err(e),
        };
        let opened = dropped.and_then(|(name, files)| {
            let entry = find_entry_point(files.files().map(|(p, _)| p), &name).ok_or_else(|| {
                format!("{name}: no mixture TOML and no LeRobot folder (meta/info.json) in it")
            })?;
            open_in_memory(Arc::new(files), &entry).map(|s| (name, s))
        });
        match opened {
            Ok((name, session)) => {
                self.opening = None;
                self.steps = None;
                // A triage still fetching ends at its next round.
                (self.triage, self.triaged_mixture) = (None, None);
                self.browser.http = None;
                self.browser.location = format!("{name} (dropped, in memory)");
                self.bench.clear();
                self.install(session);
            }
            Err(e) => self.bench.error(e),
        }
    }

    /// Keep the address bar's fragment on what is shown; follow fragments typed into it.
    fn sync_address(&mut self) {
        if let Some(typed) = self.typed_fragment.borrow_mut().take() {
            let link = DeepLink::parse(&typed);
            self.bench.follow(&link);
        }
        if self.opening.is_some() || self.bench.session.is_none() {
            return;
        }
        let fragment = self.bench.link().fragment();
        if fragment != self.written {
            page::replace_fragment(&fragment);
            self.written = fragment;
        }
    }

    /// `window.acegoState`: the link, whether the episode is loaded, the picture shown.
    fn publish(&mut self, cpu_s: Option<f32>) {
        let b = &self.bench;
        let state = serde_json::json!({
            "opening": self.opening.is_some(),
            "scanned": self.steps.as_ref().map(|(_, s)| s.progress()),
            "fragment": self.written,
            "episode_loaded": b.episode.is_some(),
            "frame": b.episode.as_ref().map(|_| b.playback.frame),
            "layout": b.active_preset().key(),
            "views": b.layouts.visible(b.active_preset()).iter().map(|v| {
                let r = b.layouts.rect(b.active_preset(), *v);
                let rect = r.map(|r| [r.min.x, r.min.y, r.width(), r.height()].map(f32::round));
                (v.key().to_owned(), serde_json::json!(rect))
            }).collect::<serde_json::Map<_, _>>(),
            "compare": b.compare.pinned.iter().zip(b.compare.steps()).map(|(p, step)| serde_json::json!({
                "source": b.session.as_ref().map(|s| s.source_name(p.reference.source)),
                "episode_index": b.session.as_ref().map(|s| s.table().episode_index[p.reference.row]),
                "step": step,
            })).collect::<Vec<_>>(),
            "doctor": b.doctor.diagnosis.as_ref().map(|d| match d {
                Ok(d) => serde_json::json!({
                    "source": b.session.as_ref().map(|s| s.source_name(d.source)),
                    "best": d.best().map(acego_session::Candidate::describe),
                    "motion": d.best().and_then(|c| c.evidence.motion),
                    "frames_decoded": d.frames_decoded,
                }),
                Err(e) => serde_json::json!({ "error": e }),
            }),
            "doctor_pending": b.doctor.job.as_ref().map(acego_session::DoctorJob::pending),
            "shown": self.browser.shown,
            "episodes": b.session.as_ref().map(|s| s.episodes().len()),
            "triaged": self.triaged,
            "reviews": b.session.as_ref().map(|s| s.reviews().labelled()),
            "messages": b.messages,
            "frame_cpu_ms": cpu_s.map(|s| (s * 1000.0).round()),
            "renderer": self.renderer,
        })
        .to_string();
        if state != self.published {
            page::publish(&state);
            self.published = state;
        }
    }
}

impl eframe::App for WebApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.open_step();
        self.drops.collect(ui.ctx());
        if let Some(dropped) = self.drops.take() {
            self.open_dropped(dropped);
        }
        self.sync_address();
        self.bench.ui(ui, &mut self.browser);
        self.publish(frame.info().cpu_usage);
    }

    /// The layout lands in the browser's storage within seconds of a change (eframe's default
    /// is every 30 s, and it does not save when the page is closed).
    fn auto_save_interval(&self) -> std::time::Duration {
        std::time::Duration::from_secs(2)
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, eframe::APP_KEY, &self.bench.ui_state());
    }
}
