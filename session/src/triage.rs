//! Metadata-first triage of a mixture under the thresholds its config writes (the ones a
//! session starts from): what `qc --triage` prints before, or instead of, a scan.

use acego_core::qc::{QcThresholds, Reason, Rule, TriageVerdict};
use acego_loaders::manifest::{ReasonRow, reason_json};
use acego_loaders::mixture::Mixture;
use serde_json::{Value, json};

/// One episode's triage.
#[derive(Debug, Clone, PartialEq)]
pub struct TriageRow {
    pub source: usize,
    pub episode_index: u32,
    pub verdict: TriageVerdict,
    /// The decided rules that fired.
    pub reasons: Vec<Reason>,
    /// The rules only a scan can decide.
    pub open: Vec<Rule>,
}

/// Every episode of a mixture, triaged.
#[derive(Debug, Clone, PartialEq)]
pub struct TriageReport {
    pub sources: Vec<String>,
    pub rows: Vec<TriageRow>,
    /// Sources whose recorded statistics could not be read, one line each.
    pub problems: Vec<String>,
}

impl TriageReport {
    /// Triage `mixture` under `thresholds` (per source).
    pub fn of(mixture: &Mixture, thresholds: &[QcThresholds]) -> Self {
        let (triage, problems) = acego_loaders::triage::triage(mixture);
        let rows = (0..triage.len())
            .map(|i| {
                let row = &triage.rows[i];
                let source = usize::from(row.source);
                let (verdict, reasons, open) = triage.verdict(i, &thresholds[source]);
                TriageRow { source, episode_index: row.episode_index, verdict, reasons, open }
            })
            .collect();
        let sources = mixture.sources.iter().map(|s| s.config.name.clone()).collect();
        Self { sources, rows, problems }
    }

    /// Per source: `(episodes, rejected)`.
    pub fn counts(&self) -> Vec<(usize, usize)> {
        let mut counts = vec![(0, 0); self.sources.len()];
        for r in &self.rows {
            counts[r.source].0 += 1;
            counts[r.source].1 += usize::from(r.verdict == TriageVerdict::Reject);
        }
        counts
    }

    /// Per source: episodes on which `rule` was decided to fire.
    pub fn fired(&self, rule: Rule) -> Vec<usize> {
        let mut counts = vec![0; self.sources.len()];
        for r in self.rows.iter().filter(|r| r.reasons.iter().any(|x| x.rule == rule)) {
            counts[r.source] += 1;
        }
        counts
    }

    pub fn json(&self) -> Value {
        let rows: Vec<Value> = self
            .rows
            .iter()
            .map(|r| {
                let reasons: Vec<Value> = r
                    .reasons
                    .iter()
                    .map(|x| {
                        reason_json(&ReasonRow {
                            rule: x.rule.id(),
                            value: x.value,
                            threshold: x.threshold,
                            detail: x.detail.to_owned(),
                        })
                    })
                    .collect();
                json!({
                    "source": self.sources[r.source],
                    "episode_index": r.episode_index,
                    "verdict": r.verdict.as_str(),
                    "reasons": reasons,
                    "open": r.open.iter().map(|x| x.id()).collect::<Vec<_>>(),
                })
            })
            .collect();
        let sources: Vec<Value> = self
            .sources
            .iter()
            .zip(self.counts())
            .map(|(name, (episodes, rejected))| {
                json!({"name": name, "episodes": episodes, "rejected": rejected, "pending": episodes - rejected})
            })
            .collect();
        json!({
            "tool": crate::TOOL_VERSION,
            "sources": sources,
            "episodes": rows,
            "problems": self.problems,
        })
    }
}
