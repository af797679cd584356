//! Metadata-first triage: what the rules can decide from an episode's index entry and the
//! feature statistics its dataset records (LeRobot's per-episode min/max), before any of
//! its rows are read. A rule is decided only where the metadata prove the outcome the full
//! scan will reach; everything else stays open until the scan lands.
//!
//! Decided here: `duration` and `caption` exactly (length, fps and narration are metadata),
//! `static` both ways from the position box of hands active on every step, and
//! `complete.contiguous` when the recorded frame_index or timestamp range cannot be that of
//! L contiguous steps.
//!
//! Two limits. An episode whose rows the scan cannot read gets `unreadable` alone there;
//! triage cannot know that, so its decided rules then differ from the scan's while the
//! verdict (reject) does not. And the ranges are taken to cover non-finite values the way
//! LeRobot's writer records them (NaN where the data has NaN); a writer that leaves them out
//! can make a decided `static` pass that the scan finds not applicable (the episode is then
//! rejected by `complete.finite`).

use super::narrations::Narrations;
use super::rules::{self, Check, Reason, Rule};
use super::thresholds::QcThresholds;

/// Relative margin kept on the energy bounds, so that rounding in the scan's own sum can
/// never flip a decided verdict.
/// It also covers a configured extrinsic off orthonormal by up to 1e-6 (the config's own
/// tolerance), which scales step lengths by as much.
const ENERGY_MARGIN: f64 = 1e-5;
/// Absolute margin (s) on the timestamp step bound, for the same reason.
const TIMESTAMP_MARGIN_S: f64 = 1e-9;

/// What the metadata say about one hand's camera-space positions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HandRecord {
    /// Never active: the hand has no speed (its columns are absent or it is never present).
    Idle,
    /// Active on every step, its positions inside an axis-aligned box (of some orthonormal
    /// frame: rigid transforms keep step lengths) with these side lengths, in metres.
    Active { box_m: [f64; 3] },
    /// The metadata do not say.
    Unknown,
}

/// One episode as its metadata describe it.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRecord {
    pub source: u16,
    pub episode_index: u32,
    pub length: u32,
    pub is_human: bool,
    /// Index into [`Triage::tasks`].
    pub task: u32,
    /// Recorded `[min, max]` of frame_index.
    pub frame_index: Option<[f64; 2]>,
    /// Recorded `[min, max]` of timestamp (s).
    pub timestamp_s: Option<[f64; 2]>,
    pub hands: [HandRecord; 2],
}

/// A rule's outcome from metadata alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Triaged {
    /// The full scan will reach this outcome (values of bounds may differ from the scan's
    /// measured values; the decision does not).
    Decided(Check),
    /// Only the episode's data can tell.
    Open,
}

/// An episode's verdict so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TriageVerdict {
    /// A decided rule rejects the episode: no scan can keep it.
    Reject,
    /// No decided rule rejects it; the open rules wait for the scan.
    Pending,
}

impl TriageVerdict {
    pub fn as_str(self) -> &'static str {
        match self {
            TriageVerdict::Reject => "reject",
            TriageVerdict::Pending => "pending",
        }
    }
}

/// Every episode of a mixture from metadata: the rows and the narrations they index.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Triage {
    /// Per source: control frequency.
    pub source_fps_hz: Vec<f64>,
    pub tasks: Narrations,
    pub rows: Vec<EpisodeRecord>,
}

/// The interval `[lo, hi]` of a hand's motion energy E_h = mean_t (f·‖Δp_t‖)²; `None`
/// without a speed. Over n = L − 1 steps inside a box of sides s: each ‖Δp‖ is at most the
/// box diagonal, and the path crosses every side, so Σ‖Δp‖² ≥ Σ_a s_a² / n (Cauchy–Schwarz).
fn energy_bounds(hand: HandRecord, length: u32, fps_hz: f64) -> Option<Option<[f64; 2]>> {
    match hand {
        HandRecord::Idle => Some(None),
        HandRecord::Unknown => None,
        HandRecord::Active { .. } if length < 2 => Some(None),
        HandRecord::Active { box_m } => {
            let diagonal2: f64 = box_m.iter().map(|s| s * s).sum();
            if !diagonal2.is_finite() {
                return None;
            }
            let n = f64::from(length - 1);
            let f2 = fps_hz * fps_hz;
            Some(Some([f2 * diagonal2 / (n * n), f2 * diagonal2]))
        }
    }
}

/// `static` from the hands' energy intervals: E = max over hands with a speed.
fn motion(hands: &[HandRecord; 2], length: u32, fps_hz: f64, t: &QcThresholds) -> Triaged {
    let bounds = hands.map(|h| energy_bounds(h, length, fps_hz));
    let lo = bounds.iter().flatten().flatten().map(|b| b[0]).fold(f64::NAN, f64::max);
    if lo * (1.0 - ENERGY_MARGIN) > t.static_energy {
        return Triaged::Decided(rules::motion(lo, t));
    }
    if bounds.iter().any(Option::is_none) {
        return Triaged::Open;
    }
    let hi = bounds.iter().flatten().flatten().map(|b| b[1]).fold(f64::NAN, f64::max);
    if hi.is_nan() {
        return Triaged::Decided(Check::NotApplicable);
    }
    if hi * (1.0 + ENERGY_MARGIN) <= t.static_energy {
        Triaged::Decided(rules::motion(hi, t))
    } else {
        Triaged::Open
    }
}

/// `complete.contiguous` from the recorded ranges: frame_index must span exactly 0..L−1;
/// timestamps spanning r over n = L − 1 steps have some step off 1/f by at least
/// |r/n − 1/f| (the steps sum to at most r in magnitude and cover at least r).
fn contiguous(row: &EpisodeRecord, fps_hz: f64, t: &QcThresholds) -> Triaged {
    if let Some([lo, hi]) = row.frame_index
        && lo.is_finite()
        && hi.is_finite()
        && (lo != 0.0 || hi != f64::from(row.length) - 1.0)
    {
        return Triaged::Decided(rules::FRAME_INDEX_BROKEN);
    }
    let Some([lo, hi]) = row.timestamp_s else { return Triaged::Open };
    // A span that overflows is no measurement: absurd metadata decides nothing.
    if row.length < 2 || !(hi - lo).is_finite() {
        return Triaged::Open;
    }
    let error_lo = ((hi - lo) / f64::from(row.length - 1) - 1.0 / fps_hz).abs() - TIMESTAMP_MARGIN_S;
    match rules::timestamp_steps(error_lo, t, fps_hz) {
        fire @ Check::Fire { .. } => Triaged::Decided(fire),
        _ => Triaged::Open,
    }
}

impl Triage {
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The id of a narration, added on first sight.
    pub fn task_id(&mut self, task: &str) -> u32 {
        self.tasks.id(task)
    }

    fn fps(&self, row: &EpisodeRecord) -> f64 {
        self.source_fps_hz.get(usize::from(row.source)).copied().unwrap_or(f64::NAN)
    }

    /// One rule on row `i` from metadata.
    pub fn check(&self, i: usize, rule: Rule, t: &QcThresholds) -> Triaged {
        let row = &self.rows[i];
        let fps = self.fps(row);
        match rule {
            Rule::Duration => Triaged::Decided(rules::duration(row.is_human, f64::from(row.length) / fps, t)),
            Rule::Caption => {
                let ok = self.tasks.get(row.task as usize).is_some_and(|task| rules::caption_ok(task, t));
                Triaged::Decided(rules::caption(ok, t))
            }
            Rule::Static => motion(&row.hands, row.length, fps, t),
            Rule::CompleteContiguous => contiguous(row, fps, t),
            _ => Triaged::Open,
        }
    }

    /// Row `i`'s verdict so far, the decided rules' reasons, and the rules still open.
    pub fn verdict(&self, i: usize, t: &QcThresholds) -> (TriageVerdict, Vec<Reason>, Vec<Rule>) {
        let (mut reasons, mut open) = (Vec::new(), Vec::new());
        for rule in Rule::ALL {
            match self.check(i, rule, t) {
                Triaged::Open => open.push(rule),
                Triaged::Decided(Check::Fire { value, threshold, detail }) => {
                    reasons.push(Reason { rule, value, threshold, detail });
                }
                Triaged::Decided(_) => {}
            }
        }
        let verdict = if reasons.iter().any(|r| !r.rule.is_fixup()) {
            TriageVerdict::Reject
        } else {
            TriageVerdict::Pending
        };
        (verdict, reasons, open)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random walk's motion energy, computed directly, against the box bounds.
    #[test]
    fn energy_bounds_hold_for_random_walks() {
        let mut rng = acego_testkit::Rng(7);
        let mut next = move || rng.unit() - 0.5;
        for trial in 0..200usize {
            let length = 2 + trial % 50;
            let step = if trial % 3 == 0 { 1e-4 } else { 0.02 };
            let mut p = [0.0f64; 3];
            let mut path = vec![p];
            for _ in 1..length {
                p = p.map(|c| c + step * next());
                path.push(p);
            }
            let energy = path
                .windows(2)
                .map(|w| (30.0f64.powi(2)) * (0..3).map(|a| (w[1][a] - w[0][a]).powi(2)).sum::<f64>())
                .sum::<f64>()
                / (length - 1) as f64;
            let side = |a: usize| {
                let (lo, hi) = path.iter().fold((f64::MAX, f64::MIN), |(l, h), q| (l.min(q[a]), h.max(q[a])));
                hi - lo
            };
            let hand = HandRecord::Active { box_m: [side(0), side(1), side(2)] };
            let [lo, hi] = energy_bounds(hand, length as u32, 30.0).unwrap().unwrap();
            assert!(lo <= energy * (1.0 + 1e-12) && energy <= hi * (1.0 + 1e-12), "{lo} {energy} {hi}");
        }
    }

    fn triage(hands: [HandRecord; 2], length: u32) -> Triage {
        Triage {
            source_fps_hz: vec![10.0],
            tasks: vec!["pick up the cup".to_owned()].into(),
            rows: vec![EpisodeRecord {
                source: 0,
                episode_index: 0,
                length,
                is_human: true,
                task: 0,
                frame_index: Some([0.0, f64::from(length) - 1.0]),
                timestamp_s: Some([0.0, f64::from(length - 1) / 10.0]),
                hands,
            }],
        }
    }

    #[test]
    fn static_is_decided_only_where_the_bounds_prove_it() {
        let t = QcThresholds::default();
        let still = HandRecord::Active { box_m: [1e-4, 0.0, 0.0] };
        let moving = HandRecord::Active { box_m: [0.5, 0.2, 0.0] };
        let fired = |c| matches!(c, Triaged::Decided(Check::Fire { .. }));
        let passed = |c| matches!(c, Triaged::Decided(Check::Pass { .. }));
        // (10 · 1e-4)² = 1e-6 ≤ 1e-4: no step can move the hand faster.
        assert!(fired(triage([still, HandRecord::Idle], 100).check(0, Rule::Static, &t)));
        // An unknown hand might move: open.
        assert_eq!(triage([still, HandRecord::Unknown], 100).check(0, Rule::Static, &t), Triaged::Open);
        // A hand crossing 0.54 m in 99 steps has E ≥ 100 · 0.29 / 99² > 1e-4, whatever the other.
        assert!(passed(triage([moving, HandRecord::Unknown], 100).check(0, Rule::Static, &t)));
        // A box too large for "still" and too small to prove motion at this threshold: open.
        let mut high = t.clone();
        high.static_energy = 1.0;
        assert_eq!(triage([moving, HandRecord::Idle], 100).check(0, Rule::Static, &high), Triaged::Open);
        assert_eq!(
            triage([HandRecord::Idle, HandRecord::Idle], 100).check(0, Rule::Static, &t),
            Triaged::Decided(Check::NotApplicable)
        );
        // A box whose diagonal overflows proves nothing.
        let absurd = HandRecord::Active { box_m: [f64::MAX, f64::MAX, 0.0] };
        assert_eq!(triage([absurd, HandRecord::Idle], 100).check(0, Rule::Static, &t), Triaged::Open);
    }

    #[test]
    fn contiguity_fires_on_impossible_ranges_only() {
        let t = QcThresholds::default();
        let mut tr = triage([HandRecord::Unknown; 2], 50);
        assert_eq!(tr.check(0, Rule::CompleteContiguous, &t), Triaged::Open);
        tr.rows[0].frame_index = Some([1.0, 49.0]);
        assert_eq!(tr.check(0, Rule::CompleteContiguous, &t), Triaged::Decided(rules::FRAME_INDEX_BROKEN));
        tr.rows[0].frame_index = Some([0.0, 49.0]);
        // 49 steps over 2.45 s average 0.05 s against 1/f = 0.1 s: some step is off by ≥ 0.05 s,
        // the tolerance (0.5/f) exactly, which does not exceed it; over 2.0 s it does.
        tr.rows[0].timestamp_s = Some([0.0, 2.45]);
        assert_eq!(tr.check(0, Rule::CompleteContiguous, &t), Triaged::Open);
        tr.rows[0].timestamp_s = Some([0.0, 2.0]);
        assert!(matches!(tr.check(0, Rule::CompleteContiguous, &t), Triaged::Decided(Check::Fire { .. })));
    }

    #[test]
    fn duration_and_caption_decide_the_verdict() {
        let t = QcThresholds::default();
        let tr = triage([HandRecord::Unknown; 2], 20);
        let (verdict, reasons, open) = tr.verdict(0, &t);
        assert_eq!(verdict, TriageVerdict::Reject);
        assert_eq!(reasons.iter().map(|r| r.rule).collect::<Vec<_>>(), [Rule::Duration]);
        assert!(open.contains(&Rule::Spike) && !open.contains(&Rule::Duration));
        let (verdict, reasons, _) = triage([HandRecord::Unknown; 2], 100).verdict(0, &t);
        assert_eq!((verdict, reasons.len()), (TriageVerdict::Pending, 0));
    }
}
