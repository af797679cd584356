//! Threshold calibration from human labels: how each rule agrees with the reviewers, and the
//! threshold value that would agree best, searched on the per-episode statistics alone (so
//! it is instant).
//!
//! For a rule R and labelled episodes of one source: R firing on an episode the reviewer
//! rejected (fix-up rules: flagged for a fix-up) is a true positive, firing on a kept one a
//! false positive; not firing on a rejected one is a false negative only when no other rule
//! rejects it (it is another rule's catch otherwise), and a true negative on a kept one.

use super::rules::{Check, Rule, caption_ok, check};
use super::stats::StatsTable;
use super::thresholds::{QcThresholds, ThresholdSpec, ThresholdValue};

/// What a reviewer said of one episode, as calibration reads it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HumanLabel {
    Keep,
    Fixup,
    Reject,
}

/// Agreement of one rule with the labels.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Confusion {
    pub true_positive: usize,
    pub false_positive: usize,
    pub false_negative: usize,
    pub true_negative: usize,
}

impl Confusion {
    pub fn precision(&self) -> Option<f64> {
        let fired = self.true_positive + self.false_positive;
        (fired > 0).then(|| self.true_positive as f64 / fired as f64)
    }

    pub fn recall(&self) -> Option<f64> {
        let wanted = self.true_positive + self.false_negative;
        (wanted > 0).then(|| self.true_positive as f64 / wanted as f64)
    }

    pub fn disagreements(&self) -> usize {
        self.false_positive + self.false_negative
    }
}

/// A better value for one threshold.
#[derive(Debug, Clone, PartialEq)]
pub struct Suggestion {
    pub key: &'static str,
    pub current: f64,
    pub suggested: f64,
    /// Agreement at the suggested value.
    pub confusion: Confusion,
    /// Labelled rows whose verdict of this rule the suggestion flips.
    pub flips: Vec<usize>,
}

/// The threshold keys a rule's calibration searches, and the statistic (per row) at which
/// the rule's outcome changes as the key moves.
fn keys_of(rule: Rule) -> &'static [&'static str] {
    match rule {
        Rule::Duration => &["duration_min_s", "duration_max_s"],
        Rule::CompleteContiguous => &["timestamp_tolerance_frac"],
        Rule::CompleteQuat => &["quat_tolerance"],
        Rule::Static => &["static_energy"],
        Rule::Spike => &["spike_sigma"],
        Rule::Bimanual => &["bimanual_distance_min_m", "bimanual_distance_max_m", "bimanual_order_fraction"],
        Rule::GripperDegenerate => &["gripper_spread_min_m"],
        Rule::Projection => &["projection_min_fraction"],
        Rule::Sync => &["sync_max_offset_frac"],
        Rule::SyncWindow => &["sync_window_max_frames"],
        Rule::FaceConf => &["face_conf_max"],
        Rule::Unreadable | Rule::CompleteFinite | Rule::Caption => &[],
    }
}

/// The value of `key` at which row `i`'s outcome can change.
fn statistic(table: &StatsTable, i: usize, key: &str, t: &QcThresholds) -> f64 {
    let fps = table.source_fps_hz.get(usize::from(table.source[i])).copied().unwrap_or(f64::NAN);
    match key {
        "duration_min_s" | "duration_max_s" => table.duration_s[i],
        "timestamp_tolerance_frac" => table.timestamp_step_error_s[i] * fps,
        "quat_tolerance" => table.rotation_error[i],
        "static_energy" => table.motion_energy[i],
        "spike_sigma" => {
            f64::from(table.spike_kth(i, 0, t.spike_fraction).max(table.spike_kth(i, 1, t.spike_fraction)))
        }
        "bimanual_distance_min_m" | "bimanual_distance_max_m" => table.inter_hand_median_m[i],
        "bimanual_order_fraction" => table.order_fraction[i],
        "gripper_spread_min_m" => table.gripper_spread_m[i],
        "projection_min_fraction" => table.projection_fraction[i],
        "sync_max_offset_frac" => table.sync_offset_s[i] * fps,
        "sync_window_max_frames" => table.window_error_frames[i],
        "face_conf_max" => table.face_conf_max[i],
        _ => f64::NAN,
    }
}

fn fires(table: &StatsTable, i: usize, rule: Rule, t: &QcThresholds, tasks_ok: &[bool]) -> bool {
    let caption = tasks_ok.get(table.task[i] as usize).copied().unwrap_or(false);
    matches!(check(table, i, rule, t, caption), Check::Fire { .. })
}

/// Whether a rule other than `rule` rejects row `i` under `t`.
fn others_reject(table: &StatsTable, i: usize, rule: Rule, t: &QcThresholds, tasks_ok: &[bool]) -> bool {
    Rule::ALL.into_iter().filter(|r| *r != rule && !r.is_fixup()).any(|r| fires(table, i, r, t, tasks_ok))
}

/// The confusion of `rule` under `t` on the labelled rows.
pub fn confusion(
    table: &StatsTable,
    labelled: &[(usize, HumanLabel)],
    rule: Rule,
    t: &QcThresholds,
) -> Confusion {
    let tasks_ok: Vec<bool> = table.tasks.iter().map(|task| caption_ok(task, t)).collect();
    let mut c = Confusion::default();
    for &(i, label) in labelled {
        let wanted = if rule.is_fixup() { label == HumanLabel::Fixup } else { label == HumanLabel::Reject };
        match (fires(table, i, rule, t, &tasks_ok), wanted) {
            (true, true) => c.true_positive += 1,
            (true, false) => c.false_positive += 1,
            (false, true) if rule.is_fixup() || !others_reject(table, i, rule, t, &tasks_ok) => {
                c.false_negative += 1;
            }
            (false, true) => {}
            (false, false) => c.true_negative += 1,
        }
    }
    c
}

/// For each threshold key of `rule`, the value that agrees best with the labels (fewest
/// false positives plus false negatives; ties go to the value nearest the current one),
/// when it agrees better than the current value. Candidates lie halfway between
/// neighbouring statistics of the labelled rows (and just beyond the extremes), clamped to
/// the key's valid range.
pub fn suggest(
    table: &StatsTable,
    labelled: &[(usize, HumanLabel)],
    rule: Rule,
    t: &QcThresholds,
) -> Vec<Suggestion> {
    let now = confusion(table, labelled, rule, t);
    let mut out = Vec::new();
    for &key in keys_of(rule) {
        let (Some(spec), Some(ThresholdValue::Number(current))) = (ThresholdSpec::of(key), t.get(key)) else {
            continue;
        };
        let mut stats: Vec<f64> =
            labelled.iter().map(|(i, _)| statistic(table, *i, key, t)).filter(|v| v.is_finite()).collect();
        stats.sort_by(f64::total_cmp);
        stats.dedup();
        let Some((&lo, &hi)) = stats.first().zip(stats.last()) else { continue };
        let pad = |v: f64| (v.abs() * 1e-3).max(1e-9);
        let mut candidates: Vec<f64> = stats.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        candidates.extend([lo - pad(lo), hi + pad(hi)]);
        let mut best: Option<(usize, f64, f64, Confusion)> = None;
        for v in candidates.into_iter().map(|v| v.clamp(spec.min, spec.max)) {
            let mut tv = t.clone();
            if tv.set(key, ThresholdValue::Number(v)).is_err() || tv.validate().is_err() {
                continue;
            }
            let c = confusion(table, labelled, rule, &tv);
            let distance = (v - current).abs();
            let better = best.as_ref().is_none_or(|b| (c.disagreements(), distance) < (b.0, b.1));
            if better {
                best = Some((c.disagreements(), distance, v, c));
            }
        }
        let Some((d, _, v, c)) = best else { continue };
        if d >= now.disagreements() {
            continue;
        }
        let mut tv = t.clone();
        tv.set(key, ThresholdValue::Number(v)).ok();
        let tasks_ok: Vec<bool> = table.tasks.iter().map(|task| caption_ok(task, t)).collect();
        let flips = labelled
            .iter()
            .map(|(i, _)| *i)
            .filter(|&i| fires(table, i, rule, t, &tasks_ok) != fires(table, i, rule, &tv, &tasks_ok))
            .collect();
        out.push(Suggestion { key, current, suggested: v, confusion: c, flips });
    }
    out
}
