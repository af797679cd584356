//! The browser's side of the [`Platform`] contract: video through `<video>`, remote reads
//! retried as their fetches land, saves as downloads, links copied to the clipboard.

use std::collections::HashMap;
use std::sync::Arc;

use acego_loaders::frames::{FrameLocation, RgbImage, locate};
use acego_loaders::http_source::HttpSource;
use acego_loaders::mixture::{LoadedEpisode, Source};
use acego_session::{Session, TOOL_VERSION};
use acego_viewers::workbench::{Platform, Workbench};

use crate::video::VideoFrames;
use crate::{fetch, page};

/// The last camera picture handed to the view, for `window.acegoState`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Shown {
    pub source: String,
    pub episode: usize,
    pub camera: String,
    pub row: usize,
    /// The picture averaged over a [`THUMB`] grid, RGB row-major: lets a test compare it
    /// with a reference decode of the same frame.
    pub thumb: Vec<u8>,
}

/// Columns and rows of [`Shown::thumb`].
pub const THUMB: [usize; 2] = [16, 12];

#[derive(Debug)]
pub struct Browser {
    pub ctx: egui::Context,
    /// The remote source being read, if the mixture is remote.
    pub http: Option<Arc<HttpSource>>,
    /// What the status bar says the mixture is.
    pub location: String,
    pub shown: Option<Shown>,
    videos: VideoFrames,
    /// Object URLs of videos held in memory, by path.
    object_urls: HashMap<String, String>,
    url_field: String,
}

impl Browser {
    /// Where this location's review lines are kept in the browser.
    pub fn review_key(&self) -> String {
        format!("acego-review:{}", self.location)
    }

    /// The review lines kept for this location.
    pub fn stored_reviews(&self) -> String {
        page::stored(&self.review_key()).unwrap_or_default()
    }

    pub fn new(ctx: egui::Context) -> Self {
        Self {
            ctx,
            http: None,
            location: String::new(),
            shown: None,
            videos: VideoFrames::default(),
            object_urls: HashMap::new(),
            url_field: String::new(),
        }
    }

    /// A URL the `<video>` element can load for `path` of `source`.
    fn video_url(&mut self, source: &Source, path: &str) -> Result<String, String> {
        let files = source.dataset.as_ref().map_err(ToString::to_string)?.source();
        if let Some(url) = files.url(path) {
            return Ok(url);
        }
        if let Some(url) = self.object_urls.get(path) {
            return Ok(url.clone());
        }
        let bytes = files.read_all(path).map_err(|e| e.to_string())?;
        let url = page::object_url(&bytes, "video/mp4")?;
        self.object_urls.insert(path.to_owned(), url.clone());
        Ok(url)
    }
}

/// Box-average the picture into a [`THUMB`] grid (cell = pixels whose `x * cols / width`
/// and `y * rows / height` fall in it).
fn thumb(image: &RgbImage) -> Vec<u8> {
    let [cols, rows] = THUMB;
    let (w, h) = (image.width as usize, image.height as usize);
    let mut sum = vec![[0u64; 4]; cols * rows];
    for (i, p) in image.rgb.chunks_exact(3).enumerate() {
        let cell = &mut sum[(i / w.max(1)) * rows / h.max(1) * cols + (i % w.max(1)) * cols / w.max(1)];
        for k in 0..3 {
            cell[k] += u64::from(p[k]);
        }
        cell[3] += 1;
    }
    sum.iter().flat_map(|c| (0..3).map(move |k| (c[k] / c[3].max(1)) as u8)).collect()
}

impl Platform for Browser {
    fn menu_bar(&mut self, ui: &mut egui::Ui, bench: &Workbench) {
        ui.menu_button("Open", |ui| {
            ui.label("URL of a LeRobot folder or a mixture TOML:");
            ui.text_edit_singleline(&mut self.url_field);
            if ui.button("Open URL").clicked() && !self.url_field.trim().is_empty() {
                page::open_url(self.url_field.trim());
            }
            if ui.button("Built-in demo").clicked() {
                page::open_url("");
            }
        });
        if ui.button("Copy link").on_hover_text("a link to this episode, frame and view").clicked() {
            let link = page::href_with_fragment(&bench.link().fragment());
            ui.ctx().copy_text(link);
        }
        ui.menu_button("Reviews", |ui| {
            ui.label("labels are kept in this browser; drop a .review.jsonl on the page to merge one");
            if ui.button("Download review file").clicked() {
                let name = bench
                    .session
                    .as_ref()
                    .and_then(|s| s.mixture().sources.first())
                    .map_or("mixture", |s| s.config.name.as_str());
                let text: String = bench.session.as_ref().map_or_else(String::new, |s| {
                    s.reviews().lines().iter().map(|l| format!("{}\n", l.to_json())).collect()
                });
                if let Err(e) =
                    page::download(&format!("{name}.review.jsonl"), "application/x-ndjson", text.as_bytes())
                {
                    web_sys_log(&e);
                }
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
        let image = match locate(source, episode, camera, row).map_err(|e| e.to_string())? {
            FrameLocation::Image(f) => Some(f.image),
            FrameLocation::Video { path, time_s } => {
                let fps_hz = source.dataset.as_ref().map_or(30.0, |d| d.info.fps);
                let url = self.video_url(source, &path)?;
                // The picture on screen at t + 0.45 frame is the frame nearest to t.
                self.videos.frame(&url, time_s + 0.45 / fps_hz, &self.ctx)?
            }
        };
        if let Some(image) = &image {
            self.shown = Some(Shown {
                source: source.config.name.clone(),
                episode: episode.meta.episode_index,
                camera: camera.to_owned(),
                row,
                thumb: thumb(image),
            });
        }
        Ok(image)
    }

    fn begin_reads(&mut self) {
        if let Some(h) = &self.http {
            h.begin();
        }
    }

    fn reads_pending(&mut self) -> bool {
        match &self.http {
            Some(h) if h.missed() => {
                fetch::spawn_misses(h, &self.ctx);
                true
            }
            _ => false,
        }
    }

    fn save_config(&mut self, session: &Session) -> Result<String, String> {
        let name = session.mixture().sources.first().map_or("mixture", |s| s.config.name.as_str());
        let file = format!("{name}.acego.toml");
        let text = session.save_text(Some(name)).map_err(|e| format!("not saved: {e}"))?;
        page::download(&file, "application/toml", text.as_bytes())?;
        Ok(format!("downloaded {file}"))
    }

    fn export_manifest(&mut self, session: &Session) -> Result<String, String> {
        let mut jsonl = Vec::new();
        acego_loaders::manifest::write_jsonl(
            &mut jsonl,
            &session.config_json(),
            session.manifest_rows(),
            TOOL_VERSION,
        )
        .map_err(|e| e.to_string())?;
        page::download("manifest.jsonl", "application/x-ndjson", &jsonl)?;
        Ok("downloaded manifest.jsonl".into())
    }

    fn now_unix_s(&self) -> f64 {
        page::now_unix_s()
    }

    /// Review lines stay in the browser (per opened location) until downloaded.
    fn save_review(
        &mut self,
        _session: &Session,
        line: &acego_loaders::review::ReviewLine,
    ) -> Result<(), String> {
        let key = self.review_key();
        let mut text = page::stored(&key).unwrap_or_default();
        text.push_str(&line.to_json());
        text.push('\n');
        page::store(&key, &text)
    }

    fn location(&self) -> String {
        match &self.http {
            Some(h) => format!("{} · {:.1} MB fetched", self.location, h.fetched_bytes() as f64 / 1e6),
            None => self.location.clone(),
        }
    }
}

/// A message for the browser console (downloads that fail have no other place to go).
fn web_sys_log(message: &str) {
    web_sys::console::warn_1(&message.into());
}
