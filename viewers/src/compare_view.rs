//! Compare mode: 2–4 pinned episodes (any sources) on one clock — their cameras side by
//! side, their trajectories overlaid in the canonical camera frame with a colour each, and
//! their QC verdicts rule by rule. The clock and its alignments are the session's
//! ([`acego_session::Alignment`]); this module only draws and steps them.

use acego_core::action::{ACTION_DIM, ACTIVE, Arm, POSITION, channel_name};
use acego_session::{Alignment, Episode, EpisodeRef, MAX_COMPARED, Session};
use egui::{Color32, RichText};
use egui_plot::{Legend, Line, Plot, PlotPoints, Points, VLine};

use crate::episode_view::{self, ImageView};
use crate::plots::aggregated;
use crate::style::verdict_color;

/// One pinned episode: loaded on a later frame (remote bytes may still be fetching).
#[derive(Debug)]
pub struct Pinned {
    pub reference: EpisodeRef,
    pub episode: Option<Episode>,
    pub view: ImageView,
}

/// The pinned episodes and their shared clock.
#[derive(Debug, Default)]
pub struct CompareState {
    pub pinned: Vec<Pinned>,
    pub alignment: Alignment,
    /// The shared clock: a step, seconds or φ, as `alignment` says.
    pub clock: f64,
    pub playing: bool,
    /// The channel the trajectory plot shows over the clock.
    pub channel: usize,
}

/// What the compare views ask the workbench to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CompareAction {
    Pin(EpisodeRef),
    Unpin(EpisodeRef),
    Select(EpisodeRef),
}

/// A colour per pinned episode (also in the legends and the table).
pub fn pin_color(k: usize) -> Color32 {
    const COLORS: [Color32; MAX_COMPARED] = [
        Color32::from_rgb(90, 170, 255),
        Color32::from_rgb(255, 150, 60),
        Color32::from_rgb(120, 220, 120),
        Color32::from_rgb(230, 110, 230),
    ];
    COLORS[k % MAX_COMPARED]
}

impl CompareState {
    /// Two or more episodes pinned: the compare views have something to compare.
    pub fn is_active(&self) -> bool {
        self.pinned.len() >= 2
    }

    pub fn is_pinned(&self, e: EpisodeRef) -> bool {
        self.pinned.iter().any(|p| p.reference == e)
    }

    /// Pin `e`; `false` when it already is or [`MAX_COMPARED`] are pinned.
    pub fn pin(&mut self, e: EpisodeRef) -> bool {
        if self.is_pinned(e) || self.pinned.len() >= MAX_COMPARED {
            return false;
        }
        self.pinned.push(Pinned { reference: e, episode: None, view: ImageView::default() });
        true
    }

    pub fn unpin(&mut self, e: EpisodeRef) {
        self.pinned.retain(|p| p.reference != e);
    }

    pub fn references(&self) -> Vec<EpisodeRef> {
        self.pinned.iter().map(|p| p.reference).collect()
    }

    /// Per pinned episode, the step the clock shows (`None` while it loads).
    pub fn steps(&self) -> Vec<Option<usize>> {
        self.pinned
            .iter()
            .map(|p| p.episode.as_ref().map(|e| e.pace().step_at(self.alignment, self.clock)))
            .collect()
    }

    /// The clock's end: the latest end of the loaded episodes.
    pub fn clock_end(&self) -> f64 {
        self.loaded().map(|e| e.pace().clock_end(self.alignment)).fold(0.0, f64::max)
    }

    fn loaded(&self) -> impl Iterator<Item = &Episode> {
        self.pinned.iter().filter_map(|p| p.episode.as_ref())
    }

    /// The first loaded episode's pace: it sets the rate of playing and stepping.
    fn first_pace(&self) -> Option<acego_session::Pace> {
        self.loaded().next().map(Episode::pace)
    }

    /// Change the alignment, keeping the first episode at the step it shows.
    pub fn set_alignment(&mut self, alignment: Alignment) {
        if let Some(pace) = self.first_pace() {
            self.clock = pace.clock_at(alignment, pace.step_at(self.alignment, self.clock));
        }
        self.alignment = alignment;
    }

    /// One step of the first episode forward or back; the others follow the clock.
    pub fn step(&mut self, forward: bool) {
        let Some(pace) = self.first_pace() else { return };
        let now = pace.step_at(self.alignment, self.clock);
        let next = if forward { (now + 1).min(pace.len.saturating_sub(1)) } else { now.saturating_sub(1) };
        self.clock = pace.clock_at(self.alignment, next);
    }

    /// Advance by `dt_s` of real time while playing (at the first episode's rate), stopping
    /// at the end.
    pub fn tick(&mut self, dt_s: f64) {
        let Some(pace) = self.first_pace() else { return };
        if !self.playing {
            return;
        }
        let per_s = match self.alignment {
            Alignment::Frame => pace.fps_hz,
            Alignment::Time => 1.0,
            Alignment::Phase => pace.fps_hz / pace.len.max(1) as f64,
        };
        let end = self.clock_end();
        self.clock = (self.clock + dt_s * per_s).min(end);
        if self.clock >= end {
            self.playing = false;
        }
    }

    /// Space, ←/→, Home/End drive the shared clock (not while typing).
    pub fn keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let [space, right, left, home, end] = ctx.input(|i| {
            use egui::Key;
            [Key::Space, Key::ArrowRight, Key::ArrowLeft, Key::Home, Key::End].map(|k| i.key_pressed(k))
        });
        if space {
            self.playing = !self.playing;
        }
        if right || left {
            self.step(right);
        }
        if home {
            self.clock = 0.0;
        }
        if end {
            self.clock = self.clock_end();
        }
    }

    /// The episode caption used by every compare view.
    fn caption(session: &Session, e: EpisodeRef) -> String {
        format!("{} #{}", session.source_name(e.source), session.table().episode_index[e.row])
    }
}

/// The clock's unit, for labels.
fn unit(alignment: Alignment) -> &'static str {
    match alignment {
        Alignment::Frame => "step",
        Alignment::Time => "s",
        Alignment::Phase => "φ",
    }
}

/// The compare timeline: alignment, play, the shared scrubber and each episode's step.
pub fn timeline(ui: &mut egui::Ui, session: &Session, state: &mut CompareState) -> Option<CompareAction> {
    let mut action = None;
    ui.horizontal(|ui| {
        ui.label("align by");
        let mut alignment = state.alignment;
        for a in Alignment::ALL {
            ui.selectable_value(&mut alignment, a, a.key());
        }
        if alignment != state.alignment {
            state.set_alignment(alignment);
        }
        if ui.button(if state.playing { "pause" } else { "play" }).clicked() {
            state.playing = !state.playing;
        }
        if ui.button("<").clicked() {
            state.step(false);
        }
        if ui.button(">").clicked() {
            state.step(true);
        }
        let end = state.clock_end().max(f64::EPSILON);
        ui.spacing_mut().slider_width = (ui.available_width() - 160.0).max(120.0);
        ui.add(egui::Slider::new(&mut state.clock, 0.0..=end).text(unit(state.alignment)));
    });
    ui.horizontal_wrapped(|ui| {
        for ((k, p), step) in state.pinned.iter().enumerate().zip(state.steps()) {
            let caption = CompareState::caption(session, p.reference);
            let at = step.map_or_else(|| "loading".to_owned(), |s| format!("step {s}"));
            ui.label(RichText::new(format!("{caption} · {at}")).color(pin_color(k)));
            if ui.small_button("×").on_hover_text("unpin").clicked() {
                action = Some(CompareAction::Unpin(p.reference));
            }
        }
    });
    action
}

/// The pinned episodes' cameras side by side, each at the step the clock gives it.
pub fn cameras(
    ui: &mut egui::Ui,
    session: &Session,
    state: &mut CompareState,
    textures: &[Option<egui::TextureHandle>],
) {
    let steps = state.steps();
    let n = state.pinned.len().max(1);
    ui.columns(n, |cols| {
        for (k, ((col, p), step)) in cols.iter_mut().zip(&mut state.pinned).zip(steps).enumerate() {
            let texture = textures.get(k).and_then(Option::as_ref);
            camera_column(col, session, k, p.reference, p.episode.as_ref().zip(step), texture, &mut p.view);
        }
    });
}

/// One compared episode's column: caption, verdict, the step shown and the overlay view.
pub fn camera_column(
    ui: &mut egui::Ui,
    session: &Session,
    k: usize,
    e: EpisodeRef,
    shown: Option<(&Episode, usize)>,
    texture: Option<&egui::TextureHandle>,
    view: &mut ImageView,
) {
    let verdict = session.verdict(&e);
    ui.horizontal(|ui| {
        ui.label(RichText::new(CompareState::caption(session, e)).color(pin_color(k)).strong());
        ui.label(RichText::new(format!("{verdict:?}").to_uppercase()).color(verdict_color(verdict)));
    });
    let Some((ep, t)) = shown else {
        ui.label("loading…");
        return;
    };
    ui.label(format!("step {t} / {}  ·  t = {:.2} s", ep.len().saturating_sub(1), t as f64 / ep.fps_hz));
    episode_view::show(ui, ep, t, texture, view);
}

/// The trajectories overlaid: one channel over the clock, and both hands' positions on the
/// canonical camera frame's x–z plane (seen from above), a colour per episode.
pub fn trajectories(ui: &mut egui::Ui, session: &Session, state: &mut CompareState) {
    egui::ComboBox::new("compare-channel", "channel").selected_text(channel_name(state.channel)).show_ui(
        ui,
        |ui| {
            for j in 0..ACTION_DIM {
                ui.selectable_value(&mut state.channel, j, channel_name(j));
            }
        },
    );
    let height = ui.available_height().max(120.0);
    let width = ui.available_width() / 2.0 - 6.0;
    let (alignment, clock, channel) = (state.alignment, state.clock, state.channel);
    ui.horizontal(|ui| {
        Plot::new("compare-channel-plot").legend(Legend::default()).width(width).height(height).show(
            ui,
            |plot| {
                for (k, p) in state.pinned.iter().enumerate() {
                    let Some(actions) = p.episode.as_ref().and_then(Episode::actions) else { continue };
                    let Some(ep) = &p.episode else { continue };
                    let pace = ep.pace();
                    // Uniform in the clock for frame and time; phase is affine in the step too.
                    let (x0, dx) = (pace.clock_at(alignment, 0), clock_step(&pace, alignment));
                    let y: Vec<f64> = actions.iter().map(|a| a.0[channel]).collect();
                    let pts = aggregated(plot, &y, x0, dx);
                    plot.line(
                        Line::new(CompareState::caption(session, p.reference), pts).color(pin_color(k)),
                    );
                }
                plot.vline(VLine::new("clock", clock));
            },
        );
        Plot::new("compare-xz-plot").data_aspect(1.0).width(width).height(height).show(ui, |plot| {
            for ((k, p), step) in state.pinned.iter().enumerate().zip(state.steps()) {
                let Some(actions) = p.episode.as_ref().and_then(Episode::actions) else { continue };
                for arm in Arm::BOTH {
                    let o = arm.offset();
                    let xz: Vec<[f64; 2]> = actions
                        .iter()
                        .filter(|a| a.0[o + ACTIVE] > 0.5)
                        .map(|a| [a.0[o + POSITION], a.0[o + POSITION + 2]])
                        .collect();
                    let name = format!("{} {}", CompareState::caption(session, p.reference), arm.name());
                    plot.line(Line::new(name.clone(), PlotPoints::from(xz)).color(pin_color(k)));
                    if let Some(a) = step.and_then(|t| actions.get(t)).filter(|a| a.0[o + ACTIVE] > 0.5) {
                        let at = [a.0[o + POSITION], a.0[o + POSITION + 2]];
                        plot.points(Points::new(name, vec![at]).radius(4.0).color(pin_color(k)));
                    }
                }
            }
        });
    });
}

/// The clock's increment per step of an episode (constant in every alignment).
fn clock_step(pace: &acego_session::Pace, alignment: Alignment) -> f64 {
    match alignment {
        Alignment::Frame => 1.0,
        Alignment::Time => 1.0 / pace.fps_hz,
        Alignment::Phase => 1.0 / pace.len.max(1) as f64,
    }
}

/// The verdicts rule by rule (rows where the episodes disagree are marked), then pairing
/// suggestions for the first pinned episode.
pub fn verdicts(ui: &mut egui::Ui, session: &Session, state: &CompareState) -> Option<CompareAction> {
    let mut action = None;
    let refs = state.references();
    let diff = session.verdict_diff(&refs);
    egui::ScrollArea::vertical().show(ui, |ui| {
        egui::Grid::new("compare-diff").striped(true).show(ui, |ui| {
            ui.strong("rule");
            for (k, e) in refs.iter().enumerate() {
                if ui.link(RichText::new(CompareState::caption(session, *e)).color(pin_color(k))).clicked() {
                    action = Some(CompareAction::Select(*e));
                }
            }
            ui.end_row();
            ui.label("verdict");
            for v in &diff.verdicts {
                ui.label(RichText::new(format!("{v:?}").to_uppercase()).color(verdict_color(*v)));
            }
            ui.end_row();
            for row in &diff.rows {
                let name = if row.differs {
                    format!("{} (differs)", row.rule.id())
                } else {
                    row.rule.id().to_owned()
                };
                ui.label(if row.differs { RichText::new(name).strong() } else { RichText::new(name) });
                for cell in &row.cells {
                    match cell {
                        None => ui.label("n/a"),
                        Some(c) => {
                            let text = format!(
                                "{} {:.4} vs {:.4}",
                                if c.fired { "fires" } else { "ok" },
                                c.value,
                                c.threshold
                            );
                            ui.label(if c.fired {
                                RichText::new(text).color(Color32::from_rgb(230, 90, 90))
                            } else {
                                RichText::new(text)
                            })
                        }
                    };
                }
                ui.end_row();
            }
        });
        if let Some(first) = refs.first() {
            ui.separator();
            if let Some(a) = suggestions(ui, session, state, *first) {
                action = Some(a);
            }
        }
    });
    action
}

/// "Same task" and "nearest in the coverage plane" episodes for `e`, each with a pin button.
pub fn suggestions(
    ui: &mut egui::Ui,
    session: &Session,
    state: &CompareState,
    e: EpisodeRef,
) -> Option<CompareAction> {
    let mut action = None;
    let mut row = |ui: &mut egui::Ui, o: EpisodeRef, extra: String| {
        ui.horizontal(|ui| {
            let pinned = state.is_pinned(o);
            if ui.add_enabled(!pinned, egui::Button::new("compare").small()).clicked() {
                action = Some(CompareAction::Pin(o));
            }
            let v = session.verdict(&o);
            ui.label(RichText::new(format!("{v:?}").to_uppercase()).color(verdict_color(v)));
            ui.label(format!("{}{extra}", CompareState::caption(session, o)));
        });
    };
    let caption = CompareState::caption(session, e);
    ui.strong(format!("same task as {caption}"));
    let same = session.same_task(e);
    if same.is_empty() {
        ui.label("none");
    }
    for o in same.into_iter().take(6) {
        row(ui, o, String::new());
    }
    ui.strong(format!("nearest to {caption} in the coverage plane"));
    let near = session.nearest_in_coverage(e, 4);
    if near.is_empty() {
        ui.label("no coverage samples");
    }
    for (o, d) in near {
        row(ui, o, format!(" · {d:.3} m"));
    }
    action
}
