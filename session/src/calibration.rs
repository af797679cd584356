//! Calibration against the reviewers' labels: per source and rule, how the rule agrees with
//! them and the threshold that would agree best; and rules that reject more than the
//! configured share of a source.

use acego_core::qc::Rule;
use acego_core::qc::calibrate::{self, Confusion, HumanLabel, Suggestion};
use acego_loaders::review::Label;

use crate::Session;

/// One rule of one source against the labels.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleCalibration {
    pub source: usize,
    pub rule: Rule,
    /// Labelled episodes of the source.
    pub labelled: usize,
    pub confusion: Confusion,
    pub suggestions: Vec<Suggestion>,
}

/// A rule rejecting more of a source than `[review] over_flag_share`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OverFlagging {
    pub source: usize,
    pub rule: Rule,
    /// Share of the source's episodes it fires on.
    pub share: f64,
}

impl Session {
    /// Rows of source `s` that a reviewer labelled, with the label in force.
    pub fn labelled_rows(&self, s: usize) -> Vec<(usize, HumanLabel)> {
        self.episodes()
            .iter()
            .filter(|e| e.source == s)
            .filter_map(|e| {
                let label = match self.review_of(e.row)?.label? {
                    Label::Keep => HumanLabel::Keep,
                    Label::Fixup => HumanLabel::Fixup,
                    Label::Reject => HumanLabel::Reject,
                    Label::Clear => return None,
                };
                Some((e.row, label))
            })
            .collect()
    }

    /// Every (source, rule) with labels to compare against, with its suggestions.
    pub fn calibration(&self) -> Vec<RuleCalibration> {
        let mut out = Vec::new();
        for s in 0..self.mixture().sources.len() {
            let labelled = self.labelled_rows(s);
            if labelled.is_empty() {
                continue;
            }
            let t = self.thresholds(s);
            for rule in Rule::ALL {
                let confusion = calibrate::confusion(self.table(), &labelled, rule, t);
                if confusion == Confusion::default() {
                    continue;
                }
                let suggestions = calibrate::suggest(self.table(), &labelled, rule, t);
                out.push(RuleCalibration {
                    source: s,
                    rule,
                    labelled: labelled.len(),
                    confusion,
                    suggestions,
                });
            }
        }
        out
    }

    /// Rules that reject more than `[review] over_flag_share` of a source's episodes.
    pub fn over_flagging(&self) -> Vec<OverFlagging> {
        let limit = self.mixture().config.review.over_flag_share;
        let mut out = Vec::new();
        for (s, c) in self.evaluation().sources.iter().enumerate() {
            if c.episodes == 0 {
                continue;
            }
            for rule in Rule::ALL.into_iter().filter(|r| !r.is_fixup()) {
                let share = c.per_rule[rule as usize] as f64 / c.episodes as f64;
                if share > limit {
                    out.push(OverFlagging { source: s, rule, share });
                }
            }
        }
        out
    }
}
