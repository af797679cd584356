//! The rules of SPEC §9 over a [`StatsTable`]: each a stable id and version; each check
//! gives the measured value and the threshold it was held against.

use super::stats::{StatsTable, spike_k};
use super::thresholds::{QcThresholds, THRESHOLDS};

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
    SyncWindow,
    Caption,
    FaceConf,
}

impl Rule {
    pub const ALL: [Rule; 14] = [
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
        Rule::SyncWindow,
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
            Rule::SyncWindow => "sync.window",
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
            Rule::SyncWindow => {
                "each video window holds exactly its frames: no missing, overlapping or repeated frames"
            }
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

/// The spike decision alone (no measured fraction), as the live passes need it.
#[inline]
fn spike_fires(table: &StatsTable, i: usize, t: &QcThresholds) -> bool {
    table.spike_exceeds(i, 0, t.spike_sigma, t.spike_fraction)
        | table.spike_exceeds(i, 1, t.spike_sigma, t.spike_fraction)
}

/// A measured statistic against its threshold: NaN (the statistic does not exist for this
/// episode) is "not applicable", otherwise the rule fires when `fires(value, threshold)`.
fn judge(value: f64, threshold: f64, fires: fn(&f64, &f64) -> bool, detail: &'static str) -> Check {
    if value.is_nan() {
        Check::NotApplicable
    } else {
        fire_if(fires(&value, &threshold), value, threshold, detail)
    }
}

fn fire_if(bad: bool, value: f64, threshold: f64, detail: &'static str) -> Check {
    if bad { Check::Fire { value, threshold, detail } } else { Check::Pass { value, threshold } }
}

/// `duration` on an episode of `duration_s` (human sources, robots only when configured).
pub(crate) fn duration(is_human: bool, duration_s: f64, t: &QcThresholds) -> Check {
    if !(is_human || t.duration_applies_to_robots) {
        return Check::NotApplicable;
    }
    if duration_s < t.duration_min_s {
        Check::Fire { value: duration_s, threshold: t.duration_min_s, detail: "shorter than duration_min_s" }
    } else if duration_s > t.duration_max_s {
        Check::Fire { value: duration_s, threshold: t.duration_max_s, detail: "longer than duration_max_s" }
    } else {
        Check::Pass { value: duration_s, threshold: t.duration_min_s }
    }
}

/// `complete.contiguous` when frame_index is not 0..L−1.
pub(crate) const FRAME_INDEX_BROKEN: Check =
    Check::Fire { value: 1.0, threshold: 0.0, detail: "frame_index is not 0..L−1 in steps of 1" };

/// `complete.contiguous` on the largest timestamp step error `error_s`.
pub(crate) fn timestamp_steps(error_s: f64, t: &QcThresholds, fps_hz: f64) -> Check {
    let tol = t.timestamp_tolerance_frac / fps_hz;
    fire_if(error_s > tol, error_s, tol, "timestamp step off 1/f by more than the tolerance (s)")
}

/// `static` on the largest motion energy over the hands (NaN: no hand has a speed).
pub(crate) fn motion(energy: f64, t: &QcThresholds) -> Check {
    judge(energy, t.static_energy, f64::le, "no hand moves: max motion energy (m²/s²)")
}

/// `caption` on whether the narration passes the word lists.
pub(crate) fn caption(ok: bool, t: &QcThresholds) -> Check {
    if !t.caption_required {
        return Check::NotApplicable;
    }
    fire_if(!ok, 0.0, 1.0, "narration lacks a manipulation verb or an object noun")
}

/// One rule on row `i`. `caption_ok` is the caption verdict of the row's task.
#[inline(always)]
pub fn check(table: &StatsTable, i: usize, rule: Rule, t: &QcThresholds, caption_ok: bool) -> Check {
    let unreadable = table.unreadable[i];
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
        Rule::Duration => duration(table.is_human[i], table.duration_s[i], t),
        Rule::CompleteFinite => {
            let n = f64::from(table.nonfinite[i]);
            fire_if(n > 0.0, n, 0.0, "non-finite values")
        }
        Rule::CompleteContiguous => {
            if !table.frame_index_ok[i] {
                return FRAME_INDEX_BROKEN;
            }
            let e = table.timestamp_step_error_s[i];
            if na(e) {
                return Check::Pass { value: 0.0, threshold: 0.0 };
            }
            timestamp_steps(e, t, fps)
        }
        Rule::CompleteQuat => {
            judge(table.rotation_error[i], t.quat_tolerance, f64::gt, "rotation not unit/orthonormal")
        }
        Rule::Static => motion(table.motion_energy[i], t),
        Rule::Spike => {
            if table.spike[i].iter().all(|h| h.steps < 2) {
                return Check::NotApplicable;
            }
            let f = table.spike_fraction(i, 0, t.spike_sigma).max(table.spike_fraction(i, 1, t.spike_sigma));
            fire_if(spike_fires(table, i, t), f, t.spike_fraction, "fraction of steps with v > μ + κσ")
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
        Rule::GripperDegenerate => judge(
            table.gripper_spread_m[i],
            t.gripper_spread_min_m,
            f64::lt,
            "gripper spread d90 − d10 (m); made neutral",
        ),
        Rule::Projection => judge(
            table.projection_fraction[i],
            t.projection_min_fraction,
            f64::lt,
            "fraction of active steps inside the image",
        ),
        Rule::Sync => {
            let max = t.sync_max_offset_frac / fps;
            judge(table.sync_offset_s[i], max, f64::gt, "largest |PTS − timestamp| (s)")
        }
        Rule::SyncWindow => judge(
            table.window_error_frames[i],
            t.sync_window_max_frames,
            f64::gt,
            "video window off its metadata (frames)",
        ),
        Rule::Caption => caption(caption_ok, t),
        Rule::FaceConf => {
            judge(table.face_conf_max[i], t.face_conf_max, f64::gt, "face-detection confidence")
        }
    }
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
    pub per_rule: [usize; 14],
    pub per_rule_hours: [f64; 14],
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

/// The rules whose outcome a change from `a` to `b` can change: those that read a threshold
/// whose value differs (each threshold declares its rule).
fn rules_changed(a: &QcThresholds, b: &QcThresholds) -> u16 {
    THRESHOLDS
        .iter()
        .filter(|spec| a.get(spec.key) != b.get(spec.key))
        .fold(0, |bits, spec| bits | spec.rule.bit())
}

/// One rule over every row, writing its bit. Monomorphized per rule (`R` constant), so
/// `check` folds to that rule's branch; the spike pass uses the O(1) decision alone.
fn pass<const R: usize>(
    table: &StatsTable,
    thresholds: &[QcThresholds],
    captions: &[Vec<bool>],
    bits: &mut Bits,
) {
    let rule = Rule::ALL[R];
    let bit = rule.bit();
    let last = thresholds.len().saturating_sub(1);
    for i in 0..table.len() {
        let s = usize::from(table.source[i]).min(last);
        let t = &thresholds[s];
        let (na, fire) = if R == Rule::Spike as usize {
            let na = table.unreadable[i] || table.spike[i].iter().all(|h| h.steps < 2);
            (na, !na && spike_fires(table, i, t))
        } else {
            let caption = R == Rule::Caption as usize
                && captions[s].get(table.task[i] as usize).copied().unwrap_or(false);
            match check(table, i, rule, t, caption) {
                Check::NotApplicable => (true, false),
                Check::Pass { .. } => (false, false),
                Check::Fire { .. } => (false, true),
            }
        };
        bits.fired[i] = (bits.fired[i] & !bit) | if fire { bit } else { 0 };
        bits.not_applicable[i] = (bits.not_applicable[i] & !bit) | if na { bit } else { 0 };
    }
}

#[derive(Debug, Clone, Default, PartialEq)]
struct Bits {
    fired: Vec<u16>,
    not_applicable: Vec<u16>,
}

/// Re-run `rules` (a bit set) over every row.
fn run_rules(table: &StatsTable, thresholds: &[QcThresholds], rules: u16, bits: &mut Bits) {
    let captions: Vec<Vec<bool>> = if rules & Rule::Caption.bit() != 0 {
        thresholds.iter().map(|t| table.tasks.iter().map(|task| caption_ok(task, t)).collect()).collect()
    } else {
        vec![Vec::new(); thresholds.len()]
    };
    macro_rules! passes {
        ($($r:literal)*) => { $( if rules & (1 << $r) != 0 { pass::<$r>(table, thresholds, &captions, bits); } )* };
    }
    passes!(0 1 2 3 4 5 6 7 8 9 10 11 12 13);
}

/// Verdicts and per-source counts from the rule bits. Rows are counted per (source,
/// fired-bit pattern) — at most 2^14 patterns, a table that stays in cache — and the
/// patterns are expanded into per-rule counts once at the end.
fn tally(table: &StatsTable, sources_len: usize, bits: &Bits) -> Evaluation {
    const PATTERNS: usize = 1 << Rule::ALL.len();
    let fixup_bits = Rule::GripperDegenerate.bit();
    let verdict_of = |f: u16| {
        if f & !fixup_bits != 0 {
            Verdict::Reject
        } else if f != 0 {
            Verdict::Fixup
        } else {
            Verdict::Keep
        }
    };
    let n_sources = sources_len.max(table.source_fps_hz.len());
    let mut count = vec![0u32; n_sources * PATTERNS];
    let mut seconds = vec![0.0f64; n_sources * PATTERNS];
    let mut rows = Vec::with_capacity(table.len());
    for i in 0..table.len() {
        let f = bits.fired[i];
        let slot = usize::from(table.source[i]) * PATTERNS + usize::from(f);
        count[slot] += 1;
        seconds[slot] += table.duration_s[i];
        rows.push(RowVerdict { verdict: verdict_of(f), fired: f, not_applicable: bits.not_applicable[i] });
    }
    let sources = (0..n_sources)
        .map(|s| {
            let mut c = SourceCounts::default();
            for f in 0..PATTERNS {
                let (n, secs) = (count[s * PATTERNS + f] as usize, seconds[s * PATTERNS + f]);
                if n == 0 {
                    continue;
                }
                let hours = secs / 3600.0;
                c.episodes += n;
                c.hours += hours;
                match verdict_of(f as u16) {
                    Verdict::Keep => c.kept += n,
                    Verdict::Reject => c.rejected += n,
                    Verdict::Fixup => c.fixup += n,
                }
                if verdict_of(f as u16) == Verdict::Reject {
                    c.rejected_hours += hours;
                } else {
                    c.kept_hours += hours;
                }
                for r in 0..Rule::ALL.len() {
                    if f & (1 << r) != 0 {
                        c.per_rule[r] += n;
                        c.per_rule_hours[r] += hours;
                    }
                }
            }
            c
        })
        .collect();
    Evaluation { rows, sources }
}

/// Every row under the thresholds of its source (`thresholds[source]`).
///
/// Rule-major: each rule runs over every row in its own pass, reading one or two statistics
/// columns (the table is a struct of arrays). It uses the same [`check`] as [`reasons`], so
/// verdicts and reasons cannot disagree.
pub fn evaluate(table: &StatsTable, thresholds: &[QcThresholds]) -> Evaluation {
    LiveEvaluation::new(table, thresholds).1
}

/// The live re-verdict for the GUI: keeps every rule's bits, so a threshold change re-runs
/// only the rules that read the changed thresholds and then re-counts. The result equals
/// [`evaluate`] with the new thresholds exactly (tested).
#[derive(Debug, Clone, PartialEq)]
pub struct LiveEvaluation {
    thresholds: Vec<QcThresholds>,
    bits: Bits,
    /// Per row and hand: the k-th largest z for the row's current ρ (k = ⌊ρ·n⌋ + 1; −∞ when
    /// k > n; NaN past the kept z-scores). A κ change then compares one number per hand
    /// instead of reading the z-scores.
    spike_kth: Vec<[f32; 2]>,
}

impl LiveEvaluation {
    pub fn new(table: &StatsTable, thresholds: &[QcThresholds]) -> (Self, Evaluation) {
        let mut bits = Bits { fired: vec![0; table.len()], not_applicable: vec![0; table.len()] };
        run_rules(table, thresholds, u16::MAX, &mut bits);
        let evaluation = tally(table, thresholds.len(), &bits);
        let rho =
            |i: usize| thresholds[usize::from(table.source[i]).min(thresholds.len() - 1)].spike_fraction;
        let spike_kth = (0..table.len()).map(|i| [0, 1].map(|h| table.spike_kth(i, h, rho(i)))).collect();
        (Self { thresholds: thresholds.to_vec(), bits, spike_kth }, evaluation)
    }

    /// The spike pass from the cached k-th z-scores: rows whose k did not change keep their
    /// cached value; the others read their z-scores again.
    fn spike_pass(&mut self, table: &StatsTable, thresholds: &[QcThresholds]) {
        let bit = Rule::Spike.bit();
        let last = thresholds.len() - 1;
        // Per source: (ρ before, ρ now, κ as the rule compares it).
        let per_source: Vec<(f64, f64, f32)> = self
            .thresholds
            .iter()
            .zip(thresholds)
            .map(|(a, b)| (a.spike_fraction, b.spike_fraction, b.spike_sigma as f32))
            .collect();
        for i in 0..table.len() {
            let s = usize::from(table.source[i]).min(last);
            let (old, new, kappa) = per_source[s];
            let kth = &mut self.spike_kth[i];
            if old != new {
                for (h, z) in kth.iter_mut().enumerate() {
                    let steps = table.spike[i][h].steps;
                    if spike_k(old, steps) != spike_k(new, steps) {
                        *z = table.spike_kth(i, h, new);
                    }
                }
            }
            // NaN (k past the kept z-scores) compares false here and is decided below.
            let mut fire = (kth[0] > kappa) | (kth[1] > kappa);
            if !fire && (kth[0].is_nan() || kth[1].is_nan()) {
                let kappa = thresholds[s].spike_sigma;
                fire = (0..2).any(|h| kth[h].is_nan() && table.spike_beyond_kept(i, h, kappa, new));
            }
            let na = self.bits.not_applicable[i] & bit != 0;
            self.bits.fired[i] = (self.bits.fired[i] & !bit) | if fire && !na { bit } else { 0 };
        }
    }

    /// Re-verdict under new thresholds (same table).
    pub fn update(&mut self, table: &StatsTable, thresholds: &[QcThresholds]) -> Evaluation {
        if thresholds.len() != self.thresholds.len() || self.bits.fired.len() != table.len() {
            let (fresh, evaluation) = Self::new(table, thresholds);
            *self = fresh;
            return evaluation;
        }
        let changed =
            self.thresholds.iter().zip(thresholds).fold(0, |bits, (a, b)| bits | rules_changed(a, b));
        if changed & Rule::Spike.bit() != 0 {
            self.spike_pass(table, thresholds);
        }
        run_rules(table, thresholds, changed & !Rule::Spike.bit(), &mut self.bits);
        self.thresholds = thresholds.to_vec();
        tally(table, thresholds.len(), &self.bits)
    }
}

/// Per-source counts of the verdicts in force (`verdicts[row]`: the rules', or a reviewer's
/// where one decided), with the rules' per-rule counts kept as they are.
pub fn counts_of(table: &StatsTable, evaluation: &Evaluation, verdicts: &[Verdict]) -> Vec<SourceCounts> {
    let mut out: Vec<SourceCounts> = evaluation
        .sources
        .iter()
        .map(|c| SourceCounts {
            per_rule: c.per_rule,
            per_rule_hours: c.per_rule_hours,
            ..Default::default()
        })
        .collect();
    for (i, v) in verdicts.iter().enumerate().take(table.len()) {
        let Some(c) = out.get_mut(usize::from(table.source[i])) else { continue };
        let hours = table.duration_s[i] / 3600.0;
        c.episodes += 1;
        c.hours += hours;
        match v {
            Verdict::Keep => c.kept += 1,
            Verdict::Reject => c.rejected += 1,
            Verdict::Fixup => c.fixup += 1,
        }
        if *v == Verdict::Reject {
            c.rejected_hours += hours;
        } else {
            c.kept_hours += hours;
        }
    }
    out
}
