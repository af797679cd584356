//! The timeline: a scrubber with the playhead, markers where rules fire, and a strip of the
//! per-step w_step of each hand; plus the playback controls and keys.

use acego_core::action::Arm;
use egui::{Color32, Rect, Sense, Stroke, pos2, vec2};

use crate::style::{rule_color, weight_color};
use acego_session::Episode;

/// Playback state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Playback {
    pub frame: usize,
    pub playing: bool,
    /// Playback speed relative to real time.
    pub speed: f32,
    /// Fractional frames accumulated while playing.
    pub carry: f64,
}

impl Default for Playback {
    fn default() -> Self {
        Self { frame: 0, playing: false, speed: 1.0, carry: 0.0 }
    }
}

impl Playback {
    /// Advance by the elapsed time `dt_s` when playing; stops at the end.
    pub fn tick(&mut self, dt_s: f64, fps_hz: f64, len: usize) {
        if !self.playing || len == 0 {
            return;
        }
        self.carry += dt_s * fps_hz * f64::from(self.speed);
        let step = self.carry.floor();
        self.carry -= step;
        self.frame = (self.frame + step as usize).min(len - 1);
        if self.frame == len - 1 {
            self.playing = false;
        }
    }

    /// The playback speeds the controls and keys step through.
    pub const SPEEDS: [f32; 6] = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0];

    /// One speed step slower (`faster = false`) or faster.
    pub fn step_speed(&mut self, faster: bool) {
        let i = Self::SPEEDS.iter().position(|s| *s >= self.speed).unwrap_or(2);
        let j = if faster { (i + 1).min(Self::SPEEDS.len() - 1) } else { i.saturating_sub(1) };
        self.speed = Self::SPEEDS[j];
    }

    /// Space plays/pauses, ←/→ step, Home/End jump, − / = slower / faster.
    pub fn keys(&mut self, ctx: &egui::Context, len: usize) {
        if ctx.egui_wants_keyboard_input() || len == 0 {
            return;
        }
        ctx.input(|i| {
            if i.key_pressed(egui::Key::Space) {
                self.playing = !self.playing;
            }
            if i.key_pressed(egui::Key::ArrowRight) {
                self.frame = (self.frame + 1).min(len - 1);
            }
            if i.key_pressed(egui::Key::ArrowLeft) {
                self.frame = self.frame.saturating_sub(1);
            }
            if i.key_pressed(egui::Key::Home) {
                self.frame = 0;
            }
            if i.key_pressed(egui::Key::End) {
                self.frame = len - 1;
            }
            if i.key_pressed(egui::Key::Minus) {
                self.step_speed(false);
            }
            if i.key_pressed(egui::Key::Equals) || i.key_pressed(egui::Key::Plus) {
                self.step_speed(true);
            }
        });
    }
}

/// Controls and the scrubber with markers and w_step strips.
pub fn show(ui: &mut egui::Ui, data: &Episode, playback: &mut Playback) {
    let len = data.len().max(1);
    ui.horizontal(|ui| {
        if ui.button(if playback.playing { "pause" } else { "play" }).clicked() {
            playback.playing = !playback.playing;
        }
        if ui.button("<").on_hover_text("previous frame (←)").clicked() {
            playback.frame = playback.frame.saturating_sub(1);
        }
        if ui.button(">").on_hover_text("next frame (→)").clicked() {
            playback.frame = (playback.frame + 1).min(len - 1);
        }
        egui::ComboBox::new("speed", "speed").selected_text(format!("{}×", playback.speed)).show_ui(
            ui,
            |ui| {
                for s in Playback::SPEEDS {
                    ui.selectable_value(&mut playback.speed, s, format!("{s}×"));
                }
            },
        );
        let t_s = playback.frame as f64 / data.fps_hz;
        ui.label(format!("frame {} / {}   t = {t_s:.2} s", playback.frame, len - 1));
    });
    let strips = if data.w_step().is_some() { 2 } else { 0 };
    let height = 26.0 + 8.0 * strips as f32;
    let (rect, response) =
        ui.allocate_exact_size(vec2(ui.available_width(), height), Sense::click_and_drag());
    let x_of = |k: usize| rect.min.x + rect.width() * (k as f32 + 0.5) / len as f32;
    if let Some(p) = response.interact_pointer_pos() {
        let k = ((p.x - rect.min.x) / rect.width() * len as f32).floor().clamp(0.0, (len - 1) as f32);
        playback.frame = k as usize;
        playback.playing = false;
    }
    let painter = ui.painter_at(rect);
    let bar = Rect::from_min_size(rect.min, vec2(rect.width(), 18.0));
    painter.rect_filled(bar, 3.0, Color32::from_gray(45));
    for m in data.markers() {
        let x = x_of(m.step);
        painter.line_segment([pos2(x, bar.min.y), pos2(x, bar.max.y)], Stroke::new(1.5, rule_color(m.rule)));
    }
    if let Some(w) = data.w_step() {
        for arm in Arm::BOTH {
            let y = bar.max.y + 4.0 + 8.0 * arm.index() as f32;
            for (k, v) in w[arm.index()].iter().enumerate() {
                let r = Rect::from_min_max(
                    pos2(x_of(k) - rect.width() / len as f32 / 2.0, y),
                    pos2(x_of(k) + rect.width() / len as f32 / 2.0, y + 6.0),
                );
                painter.rect_filled(r, 0.0, weight_color(*v));
            }
        }
    }
    let x = x_of(playback.frame.min(len - 1));
    painter.line_segment([pos2(x, rect.min.y), pos2(x, rect.max.y)], Stroke::new(2.0, Color32::WHITE));
    response
        .on_hover_text("markers: spike (pink), NaN (red), off-image (yellow); strips: w_step left / right");
}
