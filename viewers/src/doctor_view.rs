//! The projection doctor's panel: run it on the selected episode's source, see its best
//! readings side by side on the current frame with their scores, and apply one (through the
//! session, so every verdict and view follows). The `sync.window` findings of the source are
//! listed below.

use acego_core::action::Arm;
use acego_core::camera::Projection;
use acego_session::{Candidate, Diagnosis, DoctorJob, Episode, Session};
use egui::{Color32, Rect, Sense, Stroke, pos2};

use crate::style::arm_color;

/// Candidates drawn side by side.
const SHOWN: usize = 3;
/// Frames asked of the platform per UI frame while a diagnosis decodes (natively a request
/// decodes; in the browser it starts a seek).
const FRAMES_PER_UI_FRAME: usize = 24;

/// What the panel keeps between frames.
#[derive(Debug, Default)]
pub struct DoctorState {
    pub diagnosis: Option<Result<Diagnosis, String>>,
    /// What the last apply changed.
    pub applied: Option<String>,
    /// A diagnosis asked for (the source), not started yet.
    pub requested: Option<usize>,
    /// A diagnosis under way, its frames arriving.
    pub job: Option<DoctorJob>,
    /// The source all of the above is about.
    pub source: Option<usize>,
}

impl DoctorState {
    /// Diagnose source `s` (from scratch).
    pub fn request(&mut self, s: usize) {
        *self = Self { requested: Some(s), source: Some(s), ..Self::default() };
    }
}

/// Move a diagnosis along: read its episodes (again on later frames while bytes are still
/// fetching), then its frames through the platform, then score. Whether it is still going.
pub fn advance(
    state: &mut DoctorState,
    session: Option<&Session>,
    platform: &mut dyn crate::workbench::Platform,
) -> bool {
    let Some(session) = session else { return false };
    if let Some(s) = state.requested {
        platform.begin_reads();
        let job = session.doctor_job(s);
        if platform.reads_pending() {
            return true;
        }
        state.requested = None;
        match job {
            Ok(job) => state.job = Some(job),
            Err(e) => state.diagnosis = Some(Err(e)),
        }
    }
    let Some(job) = &mut state.job else { return false };
    job.fetch_frames(FRAMES_PER_UI_FRAME, &mut |source, ep, camera, row| {
        platform.frame(source, ep, camera, row)
    });
    if job.pending() > 0 {
        return true;
    }
    state.diagnosis = Some(Ok(job.finish(session)));
    state.job = None;
    false
}

/// What the panel asks the workbench to do.
#[derive(Debug, Clone, PartialEq)]
pub enum DoctorAction {
    Apply { source: usize, config: Box<acego_loaders::config::SourceConfig> },
}

pub fn show(
    ui: &mut egui::Ui,
    session: &Session,
    state: &mut DoctorState,
    ep: &Episode,
    frame: usize,
    texture: Option<&egui::TextureHandle>,
) -> Option<DoctorAction> {
    egui::ScrollArea::vertical()
        .auto_shrink([false, false])
        .show(ui, |ui| panel(ui, session, state, ep, frame, texture))
        .inner
}

fn panel(
    ui: &mut egui::Ui,
    session: &Session,
    state: &mut DoctorState,
    ep: &Episode,
    frame: usize,
    texture: Option<&egui::TextureHandle>,
) -> Option<DoctorAction> {
    let s = ep.reference.source;
    let mut action = None;
    ui.horizontal(|ui| {
        let busy = state.requested.is_some() || state.job.is_some();
        // Shown for a source it has not diagnosed: it starts by itself.
        if state.source != Some(s) && !busy {
            state.request(s);
        }
        let button = ui.add_enabled(!busy, egui::Button::new("Diagnose again"));
        if button.on_hover_text("search the likely calibration mistakes of this source").clicked() {
            state.request(s);
        }
        ui.label(format!("source {}", session.source_name(s)));
        if let Some(a) = &state.applied {
            ui.label(format!("applied: {a}"));
        }
    });
    if let Some(job) = &state.job {
        ui.label(format!("decoding frames: {} of {}", job.wanted() - job.pending(), job.wanted()));
    }
    match &state.diagnosis {
        None if state.requested.is_some() => {
            ui.label("reading episodes…");
        }
        None => {}
        Some(Err(e)) => {
            ui.colored_label(Color32::from_rgb(240, 90, 90), e);
        }
        Some(Ok(d)) => {
            ui.label(format!(
                "projection rejects {:.0}% of episodes · {} readings scored on {} episodes · {} frames",
                100.0 * d.projection_failing,
                d.evaluated,
                d.episodes.len(),
                d.frames_decoded
            ));
            let current = &session.mixture().sources[s].config;
            let tiles: Vec<&Candidate> = d.candidates.iter().take(SHOWN).collect();
            ui.columns(tiles.len().max(1), |cols| {
                for (col, c) in cols.iter_mut().zip(&tiles) {
                    tile(col, session, ep, frame, texture, c);
                    if !c.is_no_change()
                        && col.button("Apply").on_hover_text(c.edits(current).join(", ")).clicked()
                    {
                        action = Some(DoctorAction::Apply { source: s, config: Box::new(c.config.clone()) });
                    }
                }
            });
            for n in &d.notes {
                ui.label(format!("note: {n}"));
            }
        }
    }
    let windows: Vec<_> = session.window_findings().into_iter().filter(|f| f.episode.source == s).collect();
    if !windows.is_empty() {
        ui.separator();
        ui.label(format!("video windows off their metadata ({}):", windows.len()));
        for f in windows.iter().take(8) {
            ui.label(format!("episode {}: {:.1} frames: {}", f.episode_index, f.frames, f.what));
        }
    }
    action
}

/// One candidate: its scores, and its trails on the current frame.
fn tile(
    ui: &mut egui::Ui,
    session: &Session,
    ep: &Episode,
    frame: usize,
    texture: Option<&egui::TextureHandle>,
    c: &Candidate,
) {
    let e = &c.evidence;
    ui.strong(c.describe());
    let motion = e.motion.map_or("-".to_owned(), |m| format!("{m:.2}"));
    ui.label(format!(
        "rank {:.3} · in image {:.0}% · depth {:.0}% · motion {motion}",
        c.rank,
        100.0 * e.in_image,
        100.0 * e.plausible_depth
    ));
    let size = ep
        .loaded
        .camera
        .as_ref()
        .map_or([320.0, 240.0], |m| [m.intrinsics.width as f32, m.intrinsics.height as f32]);
    let w = ui.available_width().max(40.0);
    let h = w * size[1] / size[0].max(1.0);
    let (rect, _) = ui.allocate_exact_size(egui::vec2(w, h), Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, Color32::from_gray(20));
    if let Some(t) = texture {
        painter.image(t.id(), rect, Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0)), Color32::WHITE);
    }
    let Some(trails) = session.projections_under(ep.reference.source, &c.config, &ep.loaded) else { return };
    let to_screen = |p: &Projection| {
        pos2(rect.min.x + (p.u as f32) * w / size[0], rect.min.y + (p.v as f32) * h / size[1])
    };
    // The frame shown is the current config's: under a candidate with another frame offset
    // it belongs to a step that many steps away.
    let shift = c.config.camera.as_ref().and_then(|k| k.frame_offset).unwrap_or(0)
        - session.mixture().sources[ep.reference.source]
            .config
            .camera
            .as_ref()
            .and_then(|k| k.frame_offset)
            .unwrap_or(0);
    let at = (frame as i64 - i64::from(shift)).max(0) as usize;
    for arm in Arm::BOTH {
        let trail = &trails[arm.index()];
        let color = arm_color(arm);
        for pair in trail.windows(2) {
            if pair[0].valid && pair[1].valid {
                painter.line_segment([to_screen(&pair[0]), to_screen(&pair[1])], Stroke::new(1.5, color));
            }
        }
        if let Some(p) = trail.get(at).filter(|p| p.valid) {
            painter.circle_filled(to_screen(p), 4.0, color);
        }
    }
}
