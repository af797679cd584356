//! Review mode: label episodes with the keyboard (keep, reject, fix-up, clear), tag them,
//! note them and bookmark time ranges at the playhead, and move to the next unreviewed or
//! flagged episode. Every edit goes through the session, which merges all reviewers' lines.

use acego_core::qc::Verdict;
use acego_loaders::review::{Bookmark, Label};
use acego_session::{EpisodeRef, ReviewEdit, Session};
use egui::{Color32, RichText};

use crate::episode_list::next_where;

/// The keys of review mode, for the help overlay (and the README).
pub const KEYS: [(&str, &str); 14] = [
    ("K", "keep"),
    ("X", "reject"),
    ("F", "fix-up / flag"),
    ("C", "clear my label"),
    ("[", "start a bookmark at the playhead"),
    ("]", "end the bookmark at the playhead"),
    ("U / Shift+U", "next / previous unreviewed episode"),
    ("N / P", "next / previous flagged episode"),
    ("Space", "play / pause"),
    ("← / →", "previous / next frame"),
    ("- / =", "slower / faster playback"),
    ("Ctrl+Z / Ctrl+Shift+Z", "undo / redo a threshold edit"),
    ("H", "this help"),
    ("Esc", "close the help"),
];

/// Review mode's UI state.
#[derive(Debug, Clone, PartialEq)]
pub struct ReviewUi {
    /// Who the labels are from.
    pub reviewer: String,
    /// A bookmark being made: its start step.
    pub range_start: Option<usize>,
    /// The label the next bookmark gets.
    pub range_label: String,
    pub show_help: bool,
    /// The text fields, for the episode they were loaded for.
    tags: String,
    note: String,
    loaded_for: Option<(EpisodeRef, u64)>,
}

impl ReviewUi {
    pub fn new(reviewer: String) -> Self {
        Self {
            reviewer,
            range_start: None,
            range_label: String::new(),
            show_help: false,
            tags: String::new(),
            note: String::new(),
            loaded_for: None,
        }
    }
}

/// What a key or control asked for.
#[derive(Debug, Clone, PartialEq)]
pub enum ReviewAction {
    /// The reviewer's new review of the selected episode.
    Edit(ReviewEdit),
    Select(EpisodeRef),
}

/// The next (or previous) episode in `rows` after `current` that no reviewer has labelled.
pub fn next_unreviewed(
    session: &Session,
    rows: &[u32],
    current: Option<EpisodeRef>,
    forward: bool,
) -> Option<EpisodeRef> {
    next_where(session, rows, current, forward, |e| {
        session.review_of(e.row).is_none_or(|r| r.label.is_none())
    })
}

fn with_label(session: &Session, ui: &ReviewUi, e: &EpisodeRef, label: Label) -> ReviewEdit {
    ReviewEdit { label, ..session.own_review(e, &ui.reviewer) }
}

/// The review keys (not while a text field has the keyboard).
pub fn keys(
    ctx: &egui::Context,
    state: &mut ReviewUi,
    session: &Session,
    selected: Option<EpisodeRef>,
    frame: usize,
    rows: &[u32],
) -> Option<ReviewAction> {
    if ctx.input(|i| i.key_pressed(egui::Key::Escape)) {
        state.show_help = false;
    }
    if ctx.egui_wants_keyboard_input() {
        return None;
    }
    let pressed = |k: egui::Key| ctx.input(|i| i.key_pressed(k));
    let shift = ctx.input(|i| i.modifiers.shift);
    if pressed(egui::Key::H) {
        state.show_help = !state.show_help;
    }
    if pressed(egui::Key::U) {
        return next_unreviewed(session, rows, selected, !shift).map(ReviewAction::Select);
    }
    let e = selected?;
    for (key, label) in [
        (egui::Key::K, Label::Keep),
        (egui::Key::X, Label::Reject),
        (egui::Key::F, Label::Fixup),
        (egui::Key::C, Label::Clear),
    ] {
        if pressed(key) {
            return Some(ReviewAction::Edit(with_label(session, state, &e, label)));
        }
    }
    if pressed(egui::Key::OpenBracket) {
        state.range_start = Some(frame);
    }
    if pressed(egui::Key::CloseBracket)
        && let Some(start) = state.range_start.take()
    {
        let (start, end) = (start.min(frame), start.max(frame) + 1);
        let mut edit = session.own_review(&e, &state.reviewer);
        edit.ranges.push(Bookmark { start: start as u32, end: end as u32, label: state.range_label.clone() });
        return Some(ReviewAction::Edit(edit));
    }
    None
}

fn label_color(l: Label) -> Color32 {
    match l {
        Label::Keep => crate::style::verdict_color(Verdict::Keep),
        Label::Reject => crate::style::verdict_color(Verdict::Reject),
        Label::Fixup => crate::style::verdict_color(Verdict::Fixup),
        Label::Clear => Color32::GRAY,
    }
}

/// The review panel of the selected episode; the edit it asks for, if any.
pub fn panel(
    ui: &mut egui::Ui,
    state: &mut ReviewUi,
    session: &Session,
    e: EpisodeRef,
) -> Option<ReviewEdit> {
    let own = session.own_review(&e, &state.reviewer);
    if state.loaded_for != Some((e, session.generation())) {
        state.tags = own.tags.join(", ");
        state.note = own.note.clone();
        state.loaded_for = Some((e, session.generation()));
    }
    let mut edit = None;
    ui.horizontal(|ui| {
        let id = ui.label("reviewer").id;
        ui.add(egui::TextEdit::singleline(&mut state.reviewer).desired_width(120.0)).labelled_by(id);
        if ui.small_button("keys (H)").clicked() {
            state.show_help = !state.show_help;
        }
    });
    let merged = session.review_of(e.row);
    let rules = session.rule_verdict(&e);
    ui.horizontal(|ui| {
        ui.label(format!("rules: {}", rules.as_str()));
        match merged.and_then(|m| m.label) {
            Some(l) => {
                ui.label(RichText::new(format!("review: {}", l.as_str())).color(label_color(l)).strong());
            }
            None => {
                ui.label("review: —");
            }
        }
        if merged.is_some_and(|m| m.conflict) {
            ui.label(RichText::new("conflict").color(Color32::from_rgb(240, 120, 60)).strong())
                .on_hover_text(
                    "the reviewers disagree; the most cautious label (reject > fix-up > keep) decides",
                );
        }
    });
    if let Some(m) = merged {
        for l in m.by.values() {
            let note = if l.note.is_empty() { String::new() } else { format!(" — {}", l.note) };
            ui.label(RichText::new(format!("{}: {}{note}", l.reviewer, l.label.as_str())).small());
        }
    }
    ui.horizontal(|ui| {
        for (label, key) in
            [(Label::Keep, "K"), (Label::Reject, "X"), (Label::Fixup, "F"), (Label::Clear, "C")]
        {
            let text = RichText::new(format!("{} ({key})", label.as_str())).color(label_color(label));
            if ui.selectable_label(own.label == label && label != Label::Clear, text).clicked() {
                edit = Some(ReviewEdit { label, ..own.clone() });
            }
        }
    });
    ui.horizontal(|ui| {
        ui.label("tags");
        let r = ui.add(
            egui::TextEdit::singleline(&mut state.tags).hint_text("comma separated").desired_width(180.0),
        );
        if r.lost_focus() {
            let tags: Vec<String> =
                state.tags.split(',').map(|t| t.trim().to_lowercase()).filter(|t| !t.is_empty()).collect();
            if tags != own.tags {
                edit = Some(ReviewEdit { tags, ..own.clone() });
            }
        }
    });
    let r = ui.add(
        egui::TextEdit::multiline(&mut state.note)
            .hint_text("note")
            .desired_rows(2)
            .desired_width(f32::INFINITY),
    );
    if r.lost_focus() && state.note != own.note {
        edit = Some(ReviewEdit { note: state.note.clone(), ..own.clone() });
    }
    ui.horizontal(|ui| {
        let id = ui.label("bookmark label").id;
        ui.add(egui::TextEdit::singleline(&mut state.range_label).desired_width(120.0)).labelled_by(id);
        if let Some(s) = state.range_start {
            ui.label(RichText::new(format!("from step {s} (] ends it)")).color(Color32::LIGHT_BLUE));
        }
    });
    for (k, b) in own.ranges.iter().enumerate() {
        ui.horizontal(|ui| {
            ui.label(format!("steps {}–{} {}", b.start, b.end, b.label));
            if ui.small_button("x").on_hover_text("remove this bookmark").clicked() {
                let mut ranges = own.ranges.clone();
                ranges.remove(k);
                edit = Some(ReviewEdit { ranges, ..own.clone() });
            }
        });
    }
    let reviews = session.reviews();
    if !reviews.stale.is_empty() {
        ui.label(
            RichText::new(format!(
                "{} label(s) were made on other content and are not applied",
                reviews.stale.len()
            ))
            .small()
            .color(Color32::from_rgb(230, 190, 90)),
        );
    }
    edit
}

/// The key help overlay.
pub fn help(ctx: &egui::Context, show: &mut bool) {
    egui::Window::new("Review keys").open(show).collapsible(false).resizable(false).show(ctx, |ui| {
        egui::Grid::new("review-keys").num_columns(2).striped(true).show(ui, |ui| {
            for (k, what) in KEYS {
                ui.monospace(k);
                ui.label(what);
                ui.end_row();
            }
        });
    });
}
