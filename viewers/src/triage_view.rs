//! What a mixture's metadata decided while its episodes are scanned: per source the
//! episodes already rejected and those pending, and each rejection with its reason. The
//! session replaces it once the scan lands.

use acego_core::qc::TriageVerdict;
use acego_session::TriageReport;

/// Rejections listed at most (the rest are counted).
const LISTED: usize = 500;

/// Four decimals, or four significant digits for small values (a motion-energy bound).
fn short(v: f64) -> String {
    if v != 0.0 && v.abs() < 1e-3 { format!("{v:.3e}") } else { format!("{v:.4}") }
}

pub fn ui(ui: &mut egui::Ui, report: &TriageReport, progress: Option<(usize, usize)>) {
    ui.heading("triaged from metadata");
    let scanning = match progress {
        Some((done, total)) if total > 0 => format!("scanning the episodes' data: {done}/{total}"),
        _ => "scanning the episodes' data…".to_owned(),
    };
    ui.label(format!(
        "{scanning}; verdicts below come from the episode index and the recorded statistics alone"
    ));
    ui.add_space(6.0);
    egui::Grid::new("triage-sources").striped(true).show(ui, |ui| {
        for h in ["source", "episodes", "rejected", "pending"] {
            ui.strong(h);
        }
        ui.end_row();
        for (name, (episodes, rejected)) in report.sources.iter().zip(report.counts()) {
            ui.label(name);
            ui.label(episodes.to_string());
            ui.label(rejected.to_string());
            ui.label((episodes - rejected).to_string());
            ui.end_row();
        }
    });
    ui.add_space(6.0);
    let rejected: Vec<_> = report.rows.iter().filter(|r| r.verdict == TriageVerdict::Reject).collect();
    egui::ScrollArea::vertical().id_salt("triage-rejected").show(ui, |ui| {
        for r in rejected.iter().take(LISTED) {
            let reasons: Vec<String> = r
                .reasons
                .iter()
                .map(|x| {
                    format!("{}: {} vs {} ({})", x.rule.id(), short(x.value), short(x.threshold), x.detail)
                })
                .collect();
            ui.label(format!(
                "{} episode {}: reject — {}",
                report.sources[r.source],
                r.episode_index,
                reasons.join("; ")
            ));
        }
        if rejected.len() > LISTED {
            ui.label(format!("… and {} more", rejected.len() - LISTED));
        }
    });
}
