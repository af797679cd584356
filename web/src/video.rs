//! Video frames from the browser's own decoder: one hidden `<video>` per file, seeked to
//! the frame's presentation time, drawn into a canvas and read back as RGB. The browser
//! fetches the file itself with range requests, so memory stays bounded; AV1 and H.264
//! play wherever the browser plays them. Seeks are asynchronous: a frame not decoded yet
//! answers `None` and the page repaints when it lands.

use std::cell::RefCell;
use std::collections::{HashMap, VecDeque};
use std::rc::Rc;

use acego_loaders::frames::RgbImage;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::Closure;

/// How many video files stay open (a v2.1 dataset has one file per episode and camera).
const OPEN_FILES: usize = 8;
/// Times waiting for a seek, per file: the view's playhead and one other reader's (the
/// doctor's); older requests give way, so the playhead is chased, never queued behind.
const QUEUED: usize = 2;
/// Pictures kept per file after their seek, so two readers of one file each find theirs.
const KEPT: usize = 4;

/// Frames decoded per file, by URL; the least recently used files are closed.
#[derive(Default)]
pub struct VideoFrames {
    players: HashMap<String, Player>,
    clock: u64,
}

impl std::fmt::Debug for VideoFrames {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VideoFrames").field("files", &self.players.len()).finish()
    }
}

#[derive(Default)]
struct State {
    ready: bool,
    /// The time a seek is under way to.
    seeking: Option<f64>,
    /// Times asked for and not sought yet, oldest first (at most [`QUEUED`]).
    wanted: VecDeque<f64>,
    /// The last pictures grabbed, newest last (at most [`KEPT`]).
    shown: VecDeque<(f64, RgbImage)>,
    error: Option<String>,
}

impl State {
    /// Start the seek to the oldest wanted time, when none is under way.
    fn next_seek(&mut self, element: &web_sys::HtmlVideoElement) {
        if self.ready
            && self.seeking.is_none()
            && let Some(t) = self.wanted.pop_front()
        {
            self.seeking = Some(t);
            element.set_current_time(t);
        }
    }
}

/// An element's event listener.
type Listener = (&'static str, Closure<dyn FnMut()>);

struct Player {
    element: web_sys::HtmlVideoElement,
    state: Rc<RefCell<State>>,
    /// `(event, listener)`, kept alive as long as the element listens.
    listeners: Vec<Listener>,
    /// When it was last asked for a frame.
    used: u64,
}

impl Drop for Player {
    /// Stop listening and let the browser release the decoder and the buffered bytes.
    fn drop(&mut self) {
        for (event, listener) in &self.listeners {
            self.element.remove_event_listener_with_callback(event, listener.as_ref().unchecked_ref()).ok();
        }
        self.element.remove_attribute("src").ok();
        self.element.load();
    }
}

impl VideoFrames {
    /// The frame shown at `time_s` of the video at `url`: `Ok(None)` while decoding.
    pub fn frame(&mut self, url: &str, time_s: f64, ctx: &egui::Context) -> Result<Option<RgbImage>, String> {
        self.clock += 1;
        if !self.players.contains_key(url) {
            if self.players.len() >= OPEN_FILES
                && let Some(oldest) = self.players.iter().min_by_key(|(_, p)| p.used).map(|(u, _)| u.clone())
            {
                self.players.remove(&oldest);
            }
            let player = Player::open(url, ctx).map_err(|e| format!("{url}: cannot open video: {e:?}"))?;
            self.players.insert(url.to_owned(), player);
        }
        let player = self.players.get_mut(url).expect("inserted above");
        player.used = self.clock;
        let mut s = player.state.borrow_mut();
        if let Some(e) = &s.error {
            return Err(format!("{url}: {e}"));
        }
        let same = |t: &f64| (t - time_s).abs() < 1e-6;
        if let Some((_, image)) = s.shown.iter().find(|(t, _)| same(t)) {
            return Ok(Some(image.clone()));
        }
        if !s.wanted.iter().any(same) && !s.seeking.as_ref().is_some_and(same) {
            if s.wanted.len() >= QUEUED {
                s.wanted.pop_front();
            }
            s.wanted.push_back(time_s);
        }
        s.next_seek(&player.element);
        Ok(None)
    }
}

impl Player {
    fn open(url: &str, ctx: &egui::Context) -> Result<Self, wasm_bindgen::JsValue> {
        let document = crate::page::document()?;
        let element: web_sys::HtmlVideoElement = document.create_element("video")?.dyn_into()?;
        element.set_muted(true);
        element.set_preload("auto");
        element.set_cross_origin(Some("anonymous"));
        let state = Rc::new(RefCell::new(State::default()));
        let on_ready = {
            let (state, element, ctx) = (state.clone(), element.clone(), ctx.clone());
            Closure::<dyn FnMut()>::new(move || {
                let mut s = state.borrow_mut();
                s.ready = true;
                s.next_seek(&element);
                ctx.request_repaint();
            })
        };
        let canvas: web_sys::HtmlCanvasElement = document.create_element("canvas")?.dyn_into()?;
        let on_seeked = {
            let (state, element, ctx) = (state.clone(), element.clone(), ctx.clone());
            Closure::<dyn FnMut()>::new(move || {
                let mut s = state.borrow_mut();
                let Some(t) = s.seeking.take() else { return };
                match grab(&element, &canvas) {
                    Ok(image) => {
                        if s.shown.len() >= KEPT {
                            s.shown.pop_front();
                        }
                        s.shown.push_back((t, image));
                    }
                    Err(e) => s.error = Some(format!("cannot read the decoded frame: {e:?}")),
                }
                // Times asked for while this seek ran.
                s.next_seek(&element);
                ctx.request_repaint();
            })
        };
        let on_error = {
            let (state, element, ctx) = (state.clone(), element.clone(), ctx.clone());
            Closure::<dyn FnMut()>::new(move || {
                let message = element.error().map_or_else(|| "unknown error".to_owned(), |e| e.message());
                state.borrow_mut().error = Some(format!("the browser cannot play it ({message})"));
                ctx.request_repaint();
            })
        };
        let listeners = vec![("loadeddata", on_ready), ("seeked", on_seeked), ("error", on_error)];
        for (event, listener) in &listeners {
            element.add_event_listener_with_callback(event, listener.as_ref().unchecked_ref())?;
        }
        element.set_src(url);
        Ok(Self { element, state, listeners, used: 0 })
    }
}

/// The element's current picture, as RGB.
fn grab(
    element: &web_sys::HtmlVideoElement,
    canvas: &web_sys::HtmlCanvasElement,
) -> Result<RgbImage, wasm_bindgen::JsValue> {
    let (w, h) = (element.video_width(), element.video_height());
    canvas.set_width(w);
    canvas.set_height(h);
    // Read back on every seek: a canvas kept in main memory answers `getImageData` without
    // a round trip to the GPU process (one that never answered hung a CI run's page).
    let settings = web_sys::ContextAttributes2d::new();
    settings.set_will_read_frequently(true);
    let g: web_sys::CanvasRenderingContext2d =
        canvas.get_context_with_context_options("2d", &settings)?.ok_or("no 2d context")?.dyn_into()?;
    g.draw_image_with_html_video_element(element, 0.0, 0.0)?;
    let rgba = g.get_image_data(0.0, 0.0, f64::from(w), f64::from(h))?.data().0;
    let rgb = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    Ok(RgbImage { width: w, height: h, rgb })
}
