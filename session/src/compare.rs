//! Comparing episodes: one clock that steps 2–4 episodes together (by frame, by time or by
//! the paper's phase φ), the differences of their QC verdicts rule by rule, and the pairing
//! suggestions (same narration, nearest in the coverage plane). Pure over the session, so
//! the GUI, the web build and the report compare the same way.

use acego_core::chunking::{phase, step_at_phase};
use acego_core::qc::rules::check;
use acego_core::qc::{Check, Rule, Verdict, caption_ok};

use crate::{EpisodeRef, Session};

/// At most this many episodes are compared at once.
pub const MAX_COMPARED: usize = 4;

/// How the shared clock maps onto each episode's steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
pub enum Alignment {
    /// The clock is a step index: every episode shows the same step (clamped to its end).
    #[default]
    Frame,
    /// The clock is seconds from the start: each episode at its own control frequency.
    Time,
    /// The clock is φ ∈ [0, 1] (SPEC §8): each episode at the same fraction of its length.
    Phase,
}

impl Alignment {
    pub const ALL: [Self; 3] = [Self::Frame, Self::Time, Self::Phase];

    /// The name in links and on the command line.
    pub fn key(self) -> &'static str {
        match self {
            Self::Frame => "frame",
            Self::Time => "time",
            Self::Phase => "phase",
        }
    }

    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.key() == key)
    }
}

/// What the clock needs to know of one episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pace {
    pub len: usize,
    pub fps_hz: f64,
    pub horizon_steps: usize,
}

impl Pace {
    /// The step this episode shows when the shared clock reads `clock`.
    pub fn step_at(&self, alignment: Alignment, clock: f64) -> usize {
        let last = self.len.saturating_sub(1);
        let clock = if clock.is_finite() { clock.max(0.0) } else { 0.0 };
        match alignment {
            Alignment::Frame => (clock.round() as usize).min(last),
            Alignment::Time => ((clock * self.fps_hz).round() as usize).min(last),
            Alignment::Phase => step_at_phase(clock, self.horizon_steps, self.len),
        }
    }

    /// The clock reading at which this episode shows `step` (scrubbing one pane moves all).
    pub fn clock_at(&self, alignment: Alignment, step: usize) -> f64 {
        match alignment {
            Alignment::Frame => step as f64,
            Alignment::Time => step as f64 / self.fps_hz,
            Alignment::Phase => phase(step, self.horizon_steps, self.len),
        }
    }

    /// The clock's reading at this episode's last step.
    pub fn clock_end(&self, alignment: Alignment) -> f64 {
        self.clock_at(alignment, self.len.saturating_sub(1))
    }
}

/// One rule across the compared episodes.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleRow {
    pub rule: Rule,
    /// Per episode: whether it fires, its value and threshold; `None` where it does not apply.
    pub cells: Vec<Option<RuleCell>>,
    /// The episodes disagree (one fires, another passes).
    pub differs: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RuleCell {
    pub fired: bool,
    pub value: f64,
    pub threshold: f64,
}

/// The verdict differences of compared episodes: their verdicts, then every rule that
/// applies to any of them, each under its own source's thresholds.
#[derive(Debug, Clone, PartialEq)]
pub struct VerdictDiff {
    pub verdicts: Vec<Verdict>,
    pub rows: Vec<RuleRow>,
}

impl Session {
    /// Rule by rule, how the episodes' QC verdicts differ.
    pub fn verdict_diff(&self, episodes: &[EpisodeRef]) -> VerdictDiff {
        let table = self.table();
        let cell = |e: &EpisodeRef, rule: Rule| {
            let t = self.thresholds(e.source);
            let ok = table.tasks.get(table.task[e.row] as usize).is_some_and(|c| caption_ok(c, t));
            match check(table, e.row, rule, t, ok) {
                Check::NotApplicable => None,
                Check::Pass { value, threshold } => Some(RuleCell { fired: false, value, threshold }),
                Check::Fire { value, threshold, .. } => Some(RuleCell { fired: true, value, threshold }),
            }
        };
        let rows = Rule::ALL
            .into_iter()
            .filter_map(|rule| {
                let cells: Vec<Option<RuleCell>> = episodes.iter().map(|e| cell(e, rule)).collect();
                let fired: Vec<bool> = cells.iter().flatten().map(|c| c.fired).collect();
                (!fired.is_empty()).then(|| RuleRow {
                    rule,
                    differs: fired.iter().any(|f| *f) && fired.iter().any(|f| !*f),
                    cells,
                })
            })
            .collect();
        VerdictDiff { verdicts: episodes.iter().map(|e| self.verdict(e)).collect(), rows }
    }

    /// Other episodes with the same narration as `e`, in list order.
    pub fn same_task(&self, e: EpisodeRef) -> Vec<EpisodeRef> {
        let task = self.table().task[e.row];
        self.episodes()
            .iter()
            .copied()
            .filter(|o| o.row != e.row && self.table().task[o.row] == task)
            .collect()
    }

    /// The `k` episodes nearest to `e` in the coverage plane (distance between the centroids
    /// of their end-effector samples on camera x–z, in metres), nearest first.
    pub fn nearest_in_coverage(&self, e: EpisodeRef, k: usize) -> Vec<(EpisodeRef, f64)> {
        let Some(at) = self.coverage_centroid(e.row) else { return Vec::new() };
        let mut near: Vec<(EpisodeRef, f64)> = self
            .episodes()
            .iter()
            .filter(|o| o.row != e.row)
            .filter_map(|o| self.coverage_centroid(o.row).map(|c| (*o, (c[0] - at[0]).hypot(c[1] - at[1]))))
            .collect();
        near.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.row.cmp(&b.0.row)));
        near.truncate(k);
        near
    }

    /// What a flagged episode is best compared with: the kept episode of the same narration
    /// nearest in the coverage plane (the first kept one where coverage is unknown).
    pub fn nearest_kept_same_task(&self, e: EpisodeRef) -> Option<EpisodeRef> {
        let kept: Vec<EpisodeRef> =
            self.same_task(e).into_iter().filter(|o| self.verdict(o) == Verdict::Keep).collect();
        let at = self.coverage_centroid(e.row);
        let distance = |o: &EpisodeRef| match (at, self.coverage_centroid(o.row)) {
            (Some(a), Some(c)) => (c[0] - a[0]).hypot(c[1] - a[1]),
            _ => f64::INFINITY,
        };
        kept.into_iter().min_by(|a, b| distance(a).total_cmp(&distance(b)).then(a.row.cmp(&b.row)))
    }

    /// Mean of an episode's coverage samples over both arms; `None` without samples.
    fn coverage_centroid(&self, row: usize) -> Option<[f64; 2]> {
        let table = self.table();
        let points = (0..2).flat_map(|h| table.sample(row, h).iter());
        let (n, sum) = points
            .filter(|p| p[0].is_finite() && p[1].is_finite())
            .fold((0usize, [0.0f64; 2]), |(n, s), p| {
                (n + 1, [s[0] + f64::from(p[0]), s[1] + f64::from(p[1])])
            });
        (n > 0).then(|| sum.map(|c| c / n as f64))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_follow_the_clock_in_each_alignment() {
        let a = Pace { len: 100, fps_hz: 10.0, horizon_steps: 0 };
        let b = Pace { len: 50, fps_hz: 30.0, horizon_steps: 0 };
        assert_eq!((a.step_at(Alignment::Frame, 30.0), b.step_at(Alignment::Frame, 30.0)), (30, 30));
        assert_eq!(b.step_at(Alignment::Frame, 70.0), 49, "clamped to the last step");
        // 1.5 s: step 15 at 10 Hz, step 45 at 30 Hz.
        assert_eq!((a.step_at(Alignment::Time, 1.5), b.step_at(Alignment::Time, 1.5)), (15, 45));
        // φ = 0.5: the middle of each.
        assert_eq!((a.step_at(Alignment::Phase, 0.5), b.step_at(Alignment::Phase, 0.5)), (50, 25));
        for align in Alignment::ALL {
            for step in [0, 7, 49] {
                assert_eq!(b.step_at(align, b.clock_at(align, step)), step, "{align:?} round trip");
            }
            assert_eq!(a.step_at(align, f64::NAN), 0);
            assert_eq!(Alignment::from_key(align.key()), Some(align));
        }
    }
}
