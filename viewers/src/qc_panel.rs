//! The QC panel: every threshold of SPEC §9 as an editable control (all sources, or one
//! source's override), verdict counts and kept/rejected hours per rule updating on every
//! edit through the live re-verdict, the diff against the thresholds on disk, Save and Export.

use acego_core::qc::{QcThresholds, Rule};

use crate::inspector::Inspector;

/// What the user asked for that needs the application (file I/O).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QcAction {
    Save,
    ExportManifest,
}

/// Which thresholds the controls edit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct QcScope {
    /// `None`: every source at once.
    pub source: Option<usize>,
}

/// Edit one threshold set through its TOML table, so every field gets a control without a
/// second list of fields: numbers as drag values, flags as checkboxes, word lists as text.
/// Returns the edited set when something changed.
pub fn threshold_controls(ui: &mut egui::Ui, t: &QcThresholds) -> Option<QcThresholds> {
    let Ok(mut table) = toml::Table::try_from(t) else { return None };
    let mut changed = false;
    egui::Grid::new("qc-thresholds").num_columns(2).striped(true).show(ui, |ui| {
        for (key, _) in QcThresholds::default().entries() {
            let label = ui.label(key).id;
            match table.get_mut(key) {
                Some(toml::Value::Float(v)) => {
                    let speed = (v.abs() * 0.01).max(1e-6);
                    changed |= ui
                        .add(egui::DragValue::new(v).speed(speed).max_decimals(6))
                        .labelled_by(label)
                        .changed();
                }
                Some(toml::Value::Integer(v)) => {
                    changed |= ui.add(egui::DragValue::new(v)).labelled_by(label).changed();
                }
                Some(toml::Value::Boolean(b)) => changed |= ui.checkbox(b, "").labelled_by(label).changed(),
                Some(toml::Value::Array(words)) => {
                    let mut text: String =
                        words.iter().filter_map(toml::Value::as_str).collect::<Vec<_>>().join(" ");
                    if ui
                        .add(egui::TextEdit::singleline(&mut text).desired_width(160.0))
                        .labelled_by(label)
                        .changed()
                    {
                        *words =
                            text.split_whitespace().map(|w| toml::Value::String(w.to_lowercase())).collect();
                        changed = true;
                    }
                }
                // An optional threshold that is off: a button turns it on.
                None => {
                    if ui.button("off — enable").clicked() {
                        table.insert(key.to_owned(), toml::Value::Float(0.3));
                        changed = true;
                    }
                }
                Some(_) => {
                    ui.label("—");
                }
            }
            ui.end_row();
        }
    });
    if !changed {
        return None;
    }
    toml::Value::Table(table).try_into().ok()
}

/// The whole panel; returns an action for the application, if any.
pub fn show(ui: &mut egui::Ui, inspector: &mut Inspector, scope: &mut QcScope) -> Option<QcAction> {
    let mut action = None;
    egui::ComboBox::new("qc-scope", "edit")
        .selected_text(
            scope
                .source
                .map_or("all sources".to_owned(), |s| format!("override: {}", inspector.source_name(s))),
        )
        .show_ui(ui, |ui| {
            ui.selectable_value(&mut scope.source, None, "all sources");
            for s in 0..inspector.mixture.sources.len() {
                ui.selectable_value(
                    &mut scope.source,
                    Some(s),
                    format!("override: {}", inspector.source_name(s)),
                );
            }
        });
    let shown = inspector.thresholds[scope.source.unwrap_or(0)].clone();
    if let Some(edited) = threshold_controls(ui, &shown) {
        let mut all = inspector.thresholds.clone();
        match scope.source {
            Some(s) => all[s] = edited,
            None => all.iter_mut().for_each(|t| *t = edited.clone()),
        }
        inspector.set_thresholds(all);
    }
    ui.separator();
    verdict_counts(ui, inspector);
    let diff = inspector.threshold_diff();
    ui.separator();
    ui.label(format!("changes vs. disk: {}", diff.len()));
    for (key, disk, now) in diff.iter().take(12) {
        ui.monospace(format!("{key}: {disk} → {now}"));
    }
    ui.horizontal(|ui| {
        if ui.add_enabled(!diff.is_empty(), egui::Button::new("Revert")).clicked() {
            let disk = inspector.thresholds_on_disk.clone();
            inspector.set_thresholds(disk);
        }
        if ui
            .button("Save")
            .on_hover_text("write the thresholds into the mixture TOML (atomically)")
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

/// Kept / rejected / fix-up and hours per source, and episodes per rule.
pub fn verdict_counts(ui: &mut egui::Ui, inspector: &Inspector) {
    egui::Grid::new("qc-counts").num_columns(6).striped(true).show(ui, |ui| {
        for h in ["source", "episodes", "kept", "rejected", "fixup", "kept h / rejected h"] {
            ui.strong(h);
        }
        ui.end_row();
        for (s, c) in inspector.evaluation.sources.iter().enumerate() {
            ui.label(inspector.source_name(s));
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
            let n = inspector.evaluation.fired(r);
            let hours: f64 = inspector.evaluation.sources.iter().map(|s| s.per_rule_hours[r as usize]).sum();
            ui.label(r.id()).on_hover_text(r.description());
            ui.label(n.to_string());
            ui.label(format!("{hours:.3}"));
            ui.end_row();
        }
    });
}
