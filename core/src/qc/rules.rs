//! The rules of SPEC §9 over a [`StatsTable`]: each a stable id and version; each check
//! gives the measured value and the threshold it was held against.

use super::stats::StatsTable;
use super::thresholds::QcThresholds;

/// Every rule, in report order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Rule {
    Unreadable,
    Duration,
    CompleteFinite,
    CompleteContiguous,
    CompleteQuat,
    Static,
    Spike,
    Bimanual,
    GripperDegenerate,
    Projection,
    Sync,
    Caption,
    FaceConf,
}

impl Rule {
    pub const ALL: [Rule; 13] = [
        Rule::Unreadable,
        Rule::Duration,
        Rule::CompleteFinite,
        Rule::CompleteContiguous,
        Rule::CompleteQuat,
        Rule::Static,
        Rule::Spike,
        Rule::Bimanual,
        Rule::GripperDegenerate,
        Rule::Projection,
        Rule::Sync,
        Rule::Caption,
        Rule::FaceConf,
    ];

    /// Stable id used in manifests, `--fail-on` and the GUI.
    pub fn id(self) -> &'static str {
        match self {
            Rule::Unreadable => "unreadable",
            Rule::Duration => "duration",
            Rule::CompleteFinite => "complete.finite",
            Rule::CompleteContiguous => "complete.contiguous",
            Rule::CompleteQuat => "complete.quat",
            Rule::Static => "static",
            Rule::Spike => "spike",
            Rule::Bimanual => "bimanual",
            Rule::GripperDegenerate => "gripper_degenerate",
            Rule::Projection => "projection",
            Rule::Sync => "sync",
            Rule::Caption => "caption",
            Rule::FaceConf => "face_conf",
        }
    }

    /// Bumped whenever a rule's definition changes, so manifests say which one ran.
    pub fn version(self) -> u32 {
        1
    }

    pub fn from_id(id: &str) -> Option<Rule> {
        Rule::ALL.into_iter().find(|r| r.id() == id)
    }

    /// A fix-up changes the episode (gripper made neutral) instead of rejecting it.
    pub fn is_fixup(self) -> bool {
        self == Rule::GripperDegenerate
    }

    /// Needs the unified action (not applicable to sources without a layout).
    pub fn needs_layout(self) -> bool {
        matches!(
            self,
            Rule::CompleteQuat
                | Rule::Static
                | Rule::Spike
                | Rule::Bimanual
                | Rule::GripperDegenerate
                | Rule::Projection
        )
    }

    pub fn description(self) -> &'static str {
        match self {
            Rule::Unreadable => "the episode could not be read",
            Rule::Duration => "duration L/f within [min, max] s",
            Rule::CompleteFinite => "no NaN/Inf in channels of observed arms or in numeric columns",
            Rule::CompleteContiguous => "frame_index 0..L−1; timestamp steps 1/f ± tolerance",
            Rule::CompleteQuat => "quaternions unit and rot6d orthonormal within τ_quat",
            Rule::Static => "some hand's motion energy mean (f·Δp)² exceeds τ_static",
            Rule::Spike => "fraction of steps with v > μ + κσ at most ρ, per hand",
            Rule::Bimanual => "median inter-hand distance in range, hands not swapped, speeds correlated",
            Rule::GripperDegenerate => "gripper spread d90 − d10 at least τ_grip (else made neutral)",
            Rule::Projection => "fraction of active steps projecting into the image at least τ_proj",
            Rule::Sync => "video presentation times within 1/(2f) of the row timestamps",
            Rule::Caption => "narration has a manipulation verb and an object noun",
            Rule::FaceConf => "face-detection confidence at most the threshold",
        }
    }

    fn bit(self) -> u16 {
        1 << (self as u16)
    }
}

/// The outcome of one rule on one episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Check {
    NotApplicable,
    Pass { value: f64, threshold: f64 },
    Fire { value: f64, threshold: f64, detail: &'static str },
}

/// Why an episode was rejected or fixed up.
#[derive(Debug, Clone, PartialEq)]
pub struct Reason {
    pub rule: Rule,
    pub value: f64,
    pub threshold: f64,
    pub detail: &'static str,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Verdict {
    Keep,
    Reject,
    Fixup,
}

impl Verdict {
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Keep => "keep",
            Verdict::Reject => "reject",
            Verdict::Fixup => "fixup",
        }
    }
}

/// Per row: the verdict and which rules fired / did not apply, as bit sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RowVerdict {
    pub verdict: Verdict,
    pub fired: u16,
    pub not_applicable: u16,
}

impl RowVerdict {
    pub fn fired(&self, rule: Rule) -> bool {
        self.fired & rule.bit() != 0
    }

    pub fn applies(&self, rule: Rule) -> bool {
        self.not_applicable & rule.bit() == 0
    }

    pub fn fired_rules(&self) -> impl Iterator<Item = Rule> + '_ {
        Rule::ALL.into_iter().filter(|r| self.fired(*r))
    }
}

/// Whether a narration has a verb and a noun from the word lists (whole words, any case).
pub fn caption_ok(text: &str, t: &QcThresholds) -> bool {
    let words: Vec<String> =
        text.split(|c: char| !c.is_alphanumeric()).filter(|w| !w.is_empty()).map(str::to_lowercase).collect();
    let has = |list: &[String]| words.iter().any(|w| list.iter().any(|l| l == w));
    has(&t.caption_verbs) && has(&t.caption_nouns)
}

fn fire_if(bad: bool, value: f64, threshold: f64, detail: &'static str) -> Check {
    if bad { Check::Fire { value, threshold, detail } } else { Check::Pass { value, threshold } }
}

/// One rule on row `i`. `caption_ok` is the caption verdict of the row's task.
pub fn check(table: &StatsTable, i: usize, rule: Rule, t: &QcThresholds, caption_ok: bool) -> Check {
    let unreadable = table.unreadable[i].is_some();
    if unreadable {
        return if rule == Rule::Unreadable {
            fire_if(true, 1.0, 0.0, "unreadable")
        } else {
            Check::NotApplicable
        };
    }
    let fps = table.source_fps_hz.get(usize::from(table.source[i])).copied().unwrap_or(f64::NAN);
    let na = |v: f64| v.is_nan();
    match rule {
        Rule::Unreadable => Check::Pass { value: 0.0, threshold: 0.0 },
        Rule::Duration => {
            if !(table.is_human[i] || t.duration_applies_to_robots) {
                return Check::NotApplicable;
            }
            let d = table.duration_s[i];
            if d < t.duration_min_s {
                Check::Fire { value: d, threshold: t.duration_min_s, detail: "shorter than duration_min_s" }
            } else if d > t.duration_max_s {
                Check::Fire { value: d, threshold: t.duration_max_s, detail: "longer than duration_max_s" }
            } else {
                Check::Pass { value: d, threshold: t.duration_min_s }
            }
        }
        Rule::CompleteFinite => {
            let n = f64::from(table.nonfinite[i]);
            fire_if(n > 0.0, n, 0.0, "non-finite values")
        }
        Rule::CompleteContiguous => {
            if !table.frame_index_ok[i] {
                return Check::Fire {
                    value: 1.0,
                    threshold: 0.0,
                    detail: "frame_index is not 0..L−1 in steps of 1",
                };
            }
            let e = table.timestamp_step_error_s[i];
            if na(e) {
                return Check::Pass { value: 0.0, threshold: 0.0 };
            }
            let tol = t.timestamp_tolerance_frac / fps;
            fire_if(e > tol, e, tol, "timestamp step off 1/f by more than the tolerance (s)")
        }
        Rule::CompleteQuat => {
            let e = table.rotation_error[i];
            if na(e) {
                return Check::NotApplicable;
            }
            fire_if(e > t.quat_tolerance, e, t.quat_tolerance, "rotation not unit/orthonormal")
        }
        Rule::Static => {
            let e = table.motion_energy[i];
            if na(e) {
                return Check::NotApplicable;
            }
            fire_if(e <= t.static_energy, e, t.static_energy, "no hand moves: max motion energy (m²/s²)")
        }
        Rule::Spike => {
            if table.spike[i].iter().all(|h| h.2 < 2) {
                return Check::NotApplicable;
            }
            let f = table.spike_fraction(i, 0, t.spike_sigma).max(table.spike_fraction(i, 1, t.spike_sigma));
            fire_if(f > t.spike_fraction, f, t.spike_fraction, "fraction of steps with v > μ + κσ")
        }
        Rule::Bimanual => {
            let d = table.inter_hand_median_m[i];
            if na(d) {
                return Check::NotApplicable;
            }
            if d < t.bimanual_distance_min_m {
                return Check::Fire {
                    value: d,
                    threshold: t.bimanual_distance_min_m,
                    detail: "median inter-hand distance too small (m)",
                };
            }
            if d > t.bimanual_distance_max_m {
                return Check::Fire {
                    value: d,
                    threshold: t.bimanual_distance_max_m,
                    detail: "median inter-hand distance too large (m)",
                };
            }
            let o = table.order_fraction[i];
            if !na(o) && o < t.bimanual_order_fraction {
                return Check::Fire {
                    value: o,
                    threshold: t.bimanual_order_fraction,
                    detail: "left/right swapped: fraction with u_left < u_right",
                };
            }
            if let Some(min) = t.bimanual_speed_correlation_min {
                let c = table.speed_correlation[i];
                if !na(c) && c < min {
                    return Check::Fire {
                        value: c,
                        threshold: min,
                        detail: "speed profiles weakly correlated",
                    };
                }
            }
            Check::Pass { value: d, threshold: t.bimanual_distance_min_m }
        }
        Rule::GripperDegenerate => {
            let s = table.gripper_spread_m[i];
            if na(s) {
                return Check::NotApplicable;
            }
            fire_if(
                s < t.gripper_spread_min_m,
                s,
                t.gripper_spread_min_m,
                "gripper spread d90 − d10 (m); made neutral",
            )
        }
        Rule::Projection => {
            let p = table.projection_fraction[i];
            if na(p) {
                return Check::NotApplicable;
            }
            fire_if(
                p < t.projection_min_fraction,
                p,
                t.projection_min_fraction,
                "fraction of active steps inside the image",
            )
        }
        Rule::Sync => {
            let o = table.sync_offset_s[i];
            if na(o) {
                return Check::NotApplicable;
            }
            let max = t.sync_max_offset_frac / fps;
            fire_if(o > max, o, max, "largest |PTS − timestamp| (s)")
        }
        Rule::Caption => {
            if !t.caption_required {
                return Check::NotApplicable;
            }
            fire_if(!caption_ok, 0.0, 1.0, "narration lacks a manipulation verb or an object noun")
        }
        Rule::FaceConf => {
            let c = table.face_conf_max[i];
            if na(c) {
                return Check::NotApplicable;
            }
            fire_if(c > t.face_conf_max, c, t.face_conf_max, "face-detection confidence")
        }
    }
}

/// Verdict of row `i` under thresholds `t`.
pub fn evaluate_row(table: &StatsTable, i: usize, t: &QcThresholds, caption_ok: bool) -> RowVerdict {
    let (mut fired, mut not_applicable) = (0u16, 0u16);
    let (mut reject, mut fixup) = (false, false);
    for rule in Rule::ALL {
        match check(table, i, rule, t, caption_ok) {
            Check::NotApplicable => not_applicable |= rule.bit(),
            Check::Pass { .. } => {}
            Check::Fire { .. } => {
                fired |= rule.bit();
                if rule.is_fixup() { fixup = true } else { reject = true }
            }
        }
    }
    let verdict = if reject {
        Verdict::Reject
    } else if fixup {
        Verdict::Fixup
    } else {
        Verdict::Keep
    };
    RowVerdict { verdict, fired, not_applicable }
}

/// The reasons behind row `i`'s verdict, in rule order.
pub fn reasons(table: &StatsTable, i: usize, t: &QcThresholds, caption_ok: bool) -> Vec<Reason> {
    Rule::ALL
        .into_iter()
        .filter_map(|rule| match check(table, i, rule, t, caption_ok) {
            Check::Fire { value, threshold, detail } => Some(Reason { rule, value, threshold, detail }),
            _ => None,
        })
        .collect()
}

/// Per source: episodes, hours and what the rules did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SourceCounts {
    pub episodes: usize,
    pub hours: f64,
    pub kept: usize,
    pub rejected: usize,
    pub fixup: usize,
    pub kept_hours: f64,
    pub rejected_hours: f64,
    /// Episodes on which each rule fired, by `Rule as usize`.
    pub per_rule: [usize; 13],
    pub per_rule_hours: [f64; 13],
}

/// Verdicts of every row plus per-source counts.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub rows: Vec<RowVerdict>,
    pub sources: Vec<SourceCounts>,
}

impl Evaluation {
    /// Total episodes on which `rule` fired.
    pub fn fired(&self, rule: Rule) -> usize {
        self.sources.iter().map(|s| s.per_rule[rule as usize]).sum()
    }
}

/// The live re-verdict: every row under the thresholds of its source (`thresholds[source]`).
pub fn evaluate(table: &StatsTable, thresholds: &[QcThresholds]) -> Evaluation {
    let captions: Vec<Vec<bool>> =
        thresholds.iter().map(|t| table.tasks.iter().map(|task| caption_ok(task, t)).collect()).collect();
    let mut sources = vec![SourceCounts::default(); thresholds.len().max(table.source_fps_hz.len())];
    let rows = (0..table.len())
        .map(|i| {
            let s = usize::from(table.source[i]);
            let t = &thresholds[s.min(thresholds.len() - 1)];
            let caption =
                captions[s.min(captions.len() - 1)].get(table.task[i] as usize).copied().unwrap_or(false);
            let v = evaluate_row(table, i, t, caption);
            let c = &mut sources[s];
            let hours = table.duration_s[i] / 3600.0;
            c.episodes += 1;
            c.hours += hours;
            match v.verdict {
                Verdict::Keep => c.kept += 1,
                Verdict::Reject => c.rejected += 1,
                Verdict::Fixup => c.fixup += 1,
            }
            if v.verdict == Verdict::Reject {
                c.rejected_hours += hours;
            } else {
                c.kept_hours += hours;
            }
            for rule in v.fired_rules() {
                c.per_rule[rule as usize] += 1;
                c.per_rule_hours[rule as usize] += hours;
            }
            v
        })
        .collect();
    Evaluation { rows, sources }
}
