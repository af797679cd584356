//! The QC panel: every threshold of the typed table as a control (`[qc]` for all sources, or
//! one source's overrides), with its unit, valid range and doc line; edits go through the
//! session, which refuses invalid values with the reason and re-derives everything else.
//! Verdict counts, the diff against disk, undo/redo, Revert, Save and Export.

use acego_core::qc::{Rule, THRESHOLDS, ThresholdKind, ThresholdSpec, ThresholdValue};
use acego_session::{Scope, Session};
use egui::{Color32, RichText};

/// What the user asked for that needs the application (file I/O).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QcAction {
    Save,
    ExportManifest,
}

/// Which thresholds the controls edit, and the last refusal.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct QcScope {
    /// `None`: `[qc]`, every source without an override.
    pub source: Option<usize>,
    /// Why the last edit was refused.
    pub error: Option<String>,
}

impl QcScope {
    fn scope(&self) -> Scope {
        self.source.map_or(Scope::Global, Scope::Source)
    }
}

/// An edit asked for by a control.
enum Edit {
    Set(&'static str, ThresholdValue),
    Clear(&'static str),
}

fn tooltip(spec: &ThresholdSpec) -> String {
    let range = match spec.kind {
        ThresholdKind::Number | ThresholdKind::Optional => {
            format!("\nvalid range [{}, {}] {}", spec.min, spec.max, spec.unit)
        }
        _ => String::new(),
    };
    format!("{}\nrule `{}`{range}", spec.doc, spec.rule.id())
}

fn number(ui: &mut egui::Ui, spec: &ThresholdSpec, v: &mut f64, label: egui::Id) -> bool {
    let speed = (v.abs() * 0.01).max(1e-6);
    let unit = if spec.unit.is_empty() { String::new() } else { format!(" {}", spec.unit) };
    ui.add(egui::DragValue::new(v).speed(speed).max_decimals(6).range(spec.min..=spec.max).suffix(unit))
        .labelled_by(label)
        .changed()
}

/// One threshold's control (labelled by `label`); the edit it asks for, if any.
fn control(
    ui: &mut egui::Ui,
    spec: &ThresholdSpec,
    value: ThresholdValue,
    label: egui::Id,
) -> Option<ThresholdValue> {
    match value {
        ThresholdValue::Number(mut v) => number(ui, spec, &mut v, label).then_some(ThresholdValue::Number(v)),
        ThresholdValue::Flag(mut b) => {
            ui.checkbox(&mut b, "").labelled_by(label).changed().then_some(ThresholdValue::Flag(b))
        }
        ThresholdValue::Optional(current) => {
            let mut on = current.is_some();
            // Turned on, it starts mid-range; the user sets it from there.
            let mut v = current.unwrap_or(0.5 * (spec.min + spec.max));
            let mut changed = ui
                .checkbox(&mut on, "on")
                .labelled_by(label)
                .on_hover_text("off: the check does not run")
                .changed();
            if on {
                changed |= number(ui, spec, &mut v, label);
            }
            changed.then_some(ThresholdValue::Optional(on.then_some(v)))
        }
        ThresholdValue::Words(words) => {
            let mut text = words.join(" ");
            let edit = ui.add(egui::TextEdit::singleline(&mut text).desired_width(160.0)).labelled_by(label);
            edit.changed()
                .then(|| ThresholdValue::Words(text.split_whitespace().map(str::to_lowercase).collect()))
        }
    }
}

/// The controls of every threshold at the panel's scope.
fn threshold_grid(ui: &mut egui::Ui, session: &Session, scope: &QcScope) -> Option<Edit> {
    let mut edit = None;
    let state = session.threshold_state();
    egui::Grid::new("qc-thresholds").num_columns(3).striped(true).show(ui, |ui| {
        for spec in THRESHOLDS {
            let overridden = scope.source.and_then(|s| state.overrides.get(s)?.get(spec.key));
            let label = match (scope.source, &overridden) {
                (Some(_), Some(_)) => RichText::new(spec.key).strong().color(Color32::from_rgb(240, 200, 90)),
                _ => RichText::new(spec.key),
            };
            let id = ui.label(label).on_hover_text(tooltip(spec)).id;
            // A source's scope shows what is in force there; editing it writes an override.
            let value = match scope.source {
                Some(s) => session.thresholds(s).get(spec.key),
                None => state.global.get(spec.key),
            };
            let Some(value) = value else { continue };
            let changed = ui.horizontal(|ui| control(ui, spec, value, id)).inner;
            if let Some(v) = changed {
                edit = Some(Edit::Set(spec.key, v));
            }
            match (scope.source, overridden) {
                (Some(_), Some(_)) => {
                    if ui.small_button("× override").on_hover_text("use the [qc] value again").clicked() {
                        edit = Some(Edit::Clear(spec.key));
                    }
                }
                (None, _) => {
                    let n = state.overrides.iter().filter(|o| o.get(spec.key).is_some()).count();
                    ui.label(if n > 0 { format!("{n} override(s)") } else { String::new() });
                }
                _ => {
                    ui.label("");
                }
            }
            ui.end_row();
        }
    });
    edit
}

/// The whole panel; returns an action for the application, if any.
pub fn show(ui: &mut egui::Ui, session: &mut Session, scope: &mut QcScope) -> Option<QcAction> {
    let mut action = None;
    egui::ComboBox::new("qc-scope", "edit")
        .selected_text(
            scope
                .source
                .map_or("[qc] all sources".to_owned(), |s| format!("override: {}", session.source_name(s))),
        )
        .show_ui(ui, |ui| {
            ui.selectable_value(&mut scope.source, None, "[qc] all sources");
            for s in 0..session.mixture().sources.len() {
                ui.selectable_value(
                    &mut scope.source,
                    Some(s),
                    format!("override: {}", session.source_name(s)),
                );
            }
        });
    if let Some(edit) = threshold_grid(ui, session, scope) {
        let result = match edit {
            Edit::Set(key, v) => session.set_threshold(scope.scope(), key, v),
            Edit::Clear(key) => match scope.source {
                Some(s) => session.clear_override(s, key).map(|_| ()),
                None => Ok(()),
            },
        };
        scope.error = result.err();
    }
    if let Some(e) = &scope.error {
        ui.colored_label(Color32::from_rgb(240, 90, 90), format!("refused: {e}"));
    }
    ui.separator();
    verdict_counts(ui, session);
    calibration(ui, session, scope);
    let diff = session.diff();
    ui.separator();
    ui.label(format!("changes vs. disk: {}", diff.len()));
    let shown = |v: &Option<ThresholdValue>| v.as_ref().map_or("—".to_owned(), ThresholdValue::display);
    for row in diff.iter().take(12) {
        let at = match row.scope {
            Scope::Global => "qc".to_owned(),
            Scope::Source(s) => format!("qc.source.{}", session.source_name(s)),
        };
        ui.monospace(format!("{at}.{}: {} → {}", row.key, shown(&row.before), shown(&row.after)));
    }
    ui.horizontal(|ui| {
        if ui.add_enabled(session.can_undo(), egui::Button::new("Undo")).on_hover_text("Ctrl+Z").clicked() {
            session.undo();
        }
        if ui
            .add_enabled(session.can_redo(), egui::Button::new("Redo"))
            .on_hover_text("Ctrl+Shift+Z")
            .clicked()
        {
            session.redo();
        }
        if ui.add_enabled(!diff.is_empty(), egui::Button::new("Revert")).clicked() {
            session.revert();
        }
        if ui
            .button("Save")
            .on_hover_text(
                "write the edited thresholds into the mixture TOML, keeping its comments (atomically)",
            )
            .clicked()
        {
            action = Some(QcAction::Save);
        }
        if ui.button("Export manifest").clicked() {
            action = Some(QcAction::ExportManifest);
        }
    });
    action
}

fn percent(v: Option<f64>) -> String {
    v.map_or("—".to_owned(), |x| format!("{:.0}%", 100.0 * x))
}

/// Rules against the reviewers' labels, with one-click suggestions (written as the source's
/// override), and the rules that reject too much of a source.
fn calibration(ui: &mut egui::Ui, session: &mut Session, scope: &mut QcScope) {
    let over = session.over_flagging();
    for o in &over {
        ui.colored_label(
            Color32::from_rgb(240, 150, 60),
            format!(
                "`{}` rejects {:.0}% of {} (more than {:.0}%): calibrate it",
                o.rule.id(),
                100.0 * o.share,
                session.source_name(o.source),
                100.0 * session.mixture().config.review.over_flag_share
            ),
        );
    }
    let rows = session.calibration();
    if rows.is_empty() {
        return;
    }
    let mut apply = None;
    egui::CollapsingHeader::new("Calibration against the labels").default_open(true).show(ui, |ui| {
        for r in &rows {
            let c = r.confusion;
            ui.label(format!(
                "{} {}: TP {} FP {} FN {} TN {} · precision {} recall {}",
                session.source_name(r.source),
                r.rule.id(),
                c.true_positive,
                c.false_positive,
                c.false_negative,
                c.true_negative,
                percent(c.precision()),
                percent(c.recall())
            ));
            for sug in &r.suggestions {
                // Wrapped, so a long line never widens the panel.
                ui.horizontal_wrapped(|ui| {
                    if ui.small_button("apply").on_hover_text("write it as this source's override").clicked()
                    {
                        apply = Some((r.source, sug.key, sug.suggested));
                    }
                    ui.label(format!(
                        "{}: {:.4} -> {:.4} ({} flip, {} disagree)",
                        sug.key,
                        sug.current,
                        sug.suggested,
                        sug.flips.len(),
                        sug.confusion.disagreements()
                    ));
                });
            }
        }
    });
    if let Some((s, key, v)) = apply {
        scope.error = session.set_threshold(Scope::Source(s), key, ThresholdValue::Number(v)).err();
    }
}

/// Kept / rejected / fix-up and hours per source, and episodes per rule.
pub fn verdict_counts(ui: &mut egui::Ui, session: &Session) {
    let evaluation = session.evaluation();
    egui::Grid::new("qc-counts").num_columns(6).striped(true).show(ui, |ui| {
        for h in ["source", "episodes", "kept", "rejected", "fixup", "kept h / rejected h"] {
            ui.strong(h);
        }
        ui.end_row();
        for (s, c) in session.counts().iter().enumerate() {
            ui.label(session.source_name(s));
            ui.label(c.episodes.to_string());
            ui.label(c.kept.to_string());
            ui.label(c.rejected.to_string());
            ui.label(c.fixup.to_string());
            ui.label(format!("{:.3} / {:.3}", c.kept_hours, c.rejected_hours));
            ui.end_row();
        }
    });
    egui::Grid::new("qc-rules").num_columns(3).striped(true).show(ui, |ui| {
        ui.strong("rule");
        ui.strong("episodes");
        ui.strong("hours");
        ui.end_row();
        for r in Rule::ALL {
            let n = evaluation.fired(r);
            let hours: f64 = evaluation.sources.iter().map(|s| s.per_rule_hours[r as usize]).sum();
            ui.label(r.id()).on_hover_text(r.description());
            ui.label(n.to_string());
            ui.label(format!("{hours:.3}"));
            ui.end_row();
        }
    });
}
