//! Per-episode statistics: everything a rule needs, computed in one pass over an episode's
//! unified actions and timing columns, stored column-wise (one row per episode).

use nalgebra::Vector3;

use super::narrations::Narrations;
use super::rules::Rule;
use crate::action::{Arm, UnifiedAction};
use crate::camera::CameraModel;
use crate::coverage;
use crate::reliability::StepDifferences;
use crate::reliability::percentile_of_sorted;
use crate::reliability::sketch::{Bin, Cell, Histogram, Scale, StepSketch};
use crate::rotation;

/// The largest spike fraction ρ the rule accepts (the threshold's valid range).
pub const SPIKE_FRACTION_CAP: f64 = 0.5;
/// The spike statistic keeps at most this many of a hand's largest z-scores, so its size
/// does not grow with the episode: the verdict is exact whenever ⌊ρ·n⌋ + 1 ≤ this (every ρ
/// for episodes of up to this many speeds), and read from [`Z_GRID`] counts beyond.
pub const SPIKE_KEPT: usize = 32;
/// z-score levels at which every hand also keeps the count of steps above: 1.0, 1.5, … 8.5.
pub const Z_GRID: usize = 16;
/// The z-score of grid level `k`.
pub fn z_grid(k: usize) -> f32 {
    1.0 + 0.5 * k as f32
}
/// Most hull vertices kept per episode and arm (the smallest-area vertices are dropped).
pub const HULL_KEPT: usize = 10;
/// Coverage points kept per episode and arm for plots.
pub const SAMPLE_POINTS: usize = 2;

/// What the statistics pass reads of one episode; plain slices so core stays I/O-free.
#[derive(Debug, Clone, Copy, Default)]
pub struct EpisodeInput<'a> {
    pub fps_hz: f64,
    pub length: usize,
    /// Human sources get the `duration` rule by default.
    pub is_human: bool,
    pub frame_index: Option<&'a [f64]>,
    pub timestamp_s: Option<&'a [f64]>,
    /// Unified actions (`None` for sources without a layout).
    pub actions: Option<&'a [UnifiedAction]>,
    /// Per step and arm: the source says the arm is there (hand presence ≥ threshold, or the
    /// arm's columns exist). Observed but non-finite is a `complete.finite` violation.
    pub observed: Option<&'a [[bool; 2]]>,
    /// Where quaternions are stored: |‖q‖ − 1| per step and arm.
    pub quat_norm_error: Option<&'a [[f64; 2]]>,
    /// d90 − d10 of the thumb–palm distance per hand (human layouts).
    pub gripper_spread_m: [Option<f64>; 2],
    pub camera: Option<&'a CameraModel>,
    /// Non-finite values in numeric columns the layout does not interpret.
    pub other_nonfinite: usize,
    /// Largest |PTS − timestamp| over the episode's video cameras.
    pub sync_offset_s: Option<f64>,
    /// Largest disagreement, in frames, of a video window with the metadata (`sync.window`).
    pub window_error_frames: Option<f64>,
    /// Largest value of a `face_conf` column.
    pub face_conf_max: Option<f64>,
    /// Index of the episode's narration in the table's task list.
    pub task: u32,
    /// c_task, the task cluster of its batch key (the task index unless a column says).
    pub task_cluster: u32,
    /// A digest of the episode's content (review labels are tied to it).
    pub fingerprint: u64,
}

/// Spike statistic of one hand.
///
/// The rule asks whether the fraction of steps with v_t > μ_v + κσ_v exceeds ρ. It is
/// evaluated on z-scores z_t = (v_t − μ_v)/σ_v rounded to f32, so "v_t > μ + κσ" is
/// "z_t > κ" — the same comparison the full recomputation makes. "More than ρ·n steps exceed
/// κ" holds exactly when the k-th largest z exceeds κ, k = ⌊ρ·n⌋ + 1; the largest
/// [`SPIKE_KEPT`] z-scores answer that exactly for every κ whenever k is within them. Past
/// them, the counts above the [`Z_GRID`] levels bracket the count above κ: the verdict is
/// exact when the bracket decides it, and interpolated between levels otherwise.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SpikeStat {
    /// Number of speeds (steps whose previous step is active too).
    pub steps: u32,
    /// The largest z-scores, descending.
    pub top_z: Vec<f32>,
    /// Steps with z above each grid level (saturating).
    pub above: [u16; Z_GRID],
}

/// The z-scores of one hand's speeds v_t = ‖p_t − p_{t−1}‖ (steps whose previous step is
/// active too), by step. The spike rule and the timeline's spike markers both read these.
pub fn speed_z_scores(actions: &[UnifiedAction], arm: Arm) -> Vec<(usize, f32)> {
    let speeds: Vec<(usize, f64)> = (1..actions.len())
        .filter_map(|t| {
            Some((t, (actions[t].active_position(arm)? - actions[t - 1].active_position(arm)?).norm()))
        })
        .collect();
    let n = speeds.len();
    if n < 2 {
        return speeds.into_iter().map(|(t, _)| (t, 0.0)).collect();
    }
    let mean = speeds.iter().map(|s| s.1).sum::<f64>() / n as f64;
    let var = speeds.iter().map(|s| (s.1 - mean).powi(2)).sum::<f64>() / n as f64;
    let sd = var.sqrt();
    speeds.into_iter().map(|(t, v)| (t, if sd > 0.0 { ((v - mean) / sd) as f32 } else { 0.0 })).collect()
}

impl SpikeStat {
    pub fn of_z_scores(z: &[(usize, f32)]) -> Self {
        let n = z.len();
        if n < 2 {
            return Self { steps: n as u32, ..Default::default() };
        }
        let mut above = [0u16; Z_GRID];
        for (_, v) in z {
            for (k, a) in above.iter_mut().enumerate() {
                if *v > z_grid(k) {
                    *a = a.saturating_add(1);
                }
            }
        }
        let mut top: Vec<f32> = z.iter().map(|(_, v)| *v).collect();
        top.sort_by(|a, b| b.total_cmp(a));
        top.truncate(SPIKE_KEPT);
        Self { steps: n as u32, top_z: top, above }
    }

    /// Fraction of steps with z > κ.
    pub fn fraction_above(&self, kappa: f64) -> f64 {
        count_above(&self.top_z, &self.above, self.steps, kappa) / f64::from(self.steps.max(1))
    }
}

/// Steps with z > κ: exact when the grid counts around κ agree (read first: they lie in one
/// cache line, the kept z-scores in two more) or while within the kept z-scores, else
/// interpolated between the grid counts.
fn count_above(top_z: &[f32], above: &[u16; Z_GRID], steps: u32, kappa: f64) -> f64 {
    let k = kappa as f32;
    let (lo, hi) = grid_bracket(above, steps, k);
    if lo == hi {
        return lo;
    }
    let kept = top_z.partition_point(|z| *z > k);
    if kept < top_z.len() || top_z.len() == steps as usize {
        return kept as f64;
    }
    let (lo, hi) = grid_bracket(above, steps, k);
    let (g_lo, g_hi) = grid_levels(k);
    let f = if g_hi > g_lo { f64::from((k - g_lo) / (g_hi - g_lo)) } else { 0.0 };
    (lo + (hi - lo) * (1.0 - f)).max(kept as f64)
}

/// The grid levels around κ (below, above); below the first level the lower end is −∞.
fn grid_levels(k: f32) -> (f32, f32) {
    let idx = (0..Z_GRID).position(|g| z_grid(g) > k);
    match idx {
        Some(0) => (f32::NEG_INFINITY, z_grid(0)),
        Some(g) => (z_grid(g - 1), z_grid(g)),
        None => (z_grid(Z_GRID - 1), f32::INFINITY),
    }
}

/// (fewest, most) steps that can have z > κ given the grid counts; on a grid level both
/// are that level's count.
fn grid_bracket(above: &[u16; Z_GRID], steps: u32, k: f32) -> (f64, f64) {
    let idx = (0..Z_GRID).position(|g| z_grid(g) > k);
    let at = |g: usize| f64::from(above[g]);
    match idx {
        Some(g) if g > 0 && z_grid(g - 1) == k => (at(g - 1), at(g - 1)),
        None if z_grid(Z_GRID - 1) == k => (at(Z_GRID - 1), at(Z_GRID - 1)),
        Some(0) => (at(0), f64::from(steps)),
        Some(g) => (at(g), at(g - 1)),
        None => (0.0, at(Z_GRID - 1)),
    }
}

/// Every statistic of one episode. NaN marks "not applicable" (e.g. no layout, no camera).
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeStats {
    pub length: u32,
    pub duration_s: f64,
    pub is_human: bool,
    /// frame_index is 0..L−1 in steps of 1.
    pub frame_index_ok: bool,
    /// max_t |ts_t − ts_{t−1} − 1/f| (s); NaN without timestamps.
    pub timestamp_step_error_s: f64,
    /// Non-finite channels of observed arms (step × arm) plus other non-finite values.
    pub nonfinite: u32,
    /// Largest rot6d orthonormality / quaternion norm error over active steps.
    pub rotation_error: f64,
    /// max over hands of E_h = mean (f·Δp)² (m²/s²).
    pub motion_energy: f64,
    pub spike: [SpikeStat; 2],
    pub inter_hand_median_m: f64,
    /// Fraction of both-visible steps with the left wrist left of the right one.
    pub order_fraction: f64,
    pub speed_correlation: f64,
    /// Smallest d90 − d10 over the hands that have one.
    pub gripper_spread_m: f64,
    pub projection_fraction: f64,
    pub sync_offset_s: f64,
    pub window_error_frames: f64,
    pub face_conf_max: f64,
    pub task: u32,
    pub task_cluster: u32,
    pub fingerprint: u64,
    /// Per hand: the step differences for the reliability summaries.
    pub steps: [StepSketch; 2],
    /// Per arm: convex hull of the EE positions on the camera x–z plane (at most
    /// [`HULL_KEPT`] vertices) and a few of the points, for the coverage summary.
    pub hull: [Vec<[f32; 2]>; 2],
    pub sample: [Vec<[f32; 2]>; 2],
}

fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() {
        b
    } else if b.is_nan() {
        a
    } else {
        a.max(b)
    }
}

impl EpisodeStats {
    /// The statistics an unreadable episode gets: defaults, no timing error.
    pub fn unreadable(fps_hz: f64, length: u32, is_human: bool) -> Self {
        let mut s =
            Self::compute(&EpisodeInput { fps_hz, length: length as usize, is_human, ..Default::default() });
        s.timestamp_step_error_s = f64::NAN;
        s
    }

    /// The one pass over an episode.
    pub fn compute(input: &EpisodeInput<'_>) -> Self {
        let f = input.fps_hz;
        let (frame_index_ok, timestamp_step_error_s) = timing(input);
        let mut s = Self {
            length: input.length as u32,
            duration_s: input.length as f64 / f,
            is_human: input.is_human,
            frame_index_ok,
            timestamp_step_error_s,
            nonfinite: input.other_nonfinite as u32,
            rotation_error: f64::NAN,
            motion_energy: f64::NAN,
            spike: Default::default(),
            inter_hand_median_m: f64::NAN,
            order_fraction: f64::NAN,
            speed_correlation: f64::NAN,
            gripper_spread_m: input
                .gripper_spread_m
                .iter()
                .flatten()
                .copied()
                .fold(f64::NAN, |a, b| if a.is_nan() || b < a { b } else { a }),
            projection_fraction: f64::NAN,
            sync_offset_s: input.sync_offset_s.unwrap_or(f64::NAN),
            window_error_frames: input.window_error_frames.unwrap_or(f64::NAN),
            face_conf_max: input.face_conf_max.unwrap_or(f64::NAN),
            task: input.task,
            task_cluster: input.task_cluster,
            fingerprint: input.fingerprint,
            steps: Default::default(),
            hull: Default::default(),
            sample: Default::default(),
        };
        if let Some(actions) = input.actions {
            s.action_stats(actions, input);
        }
        s
    }

    fn action_stats(&mut self, actions: &[UnifiedAction], input: &EpisodeInput<'_>) {
        let f = input.fps_hz;
        let mut rotation_error = 0.0f64;
        let mut any_active = false;
        let (mut projected, mut active_steps) = (0usize, 0usize);
        for (t, a) in actions.iter().enumerate() {
            for arm in Arm::BOTH {
                let block = a.arm(arm);
                let finite =
                    block.position.iter().chain(&block.rot6d).chain([&block.gripper]).all(|v| v.is_finite());
                let observed = input.observed.map_or(block.active, |o| o[t][arm.index()]);
                if observed && !finite {
                    self.nonfinite += 1;
                }
                if !block.active {
                    continue;
                }
                any_active = true;
                rotation_error = nan_max(rotation_error, rotation::rot6d_orthonormality_error(&block.rot6d));
                if let Some(q) = input.quat_norm_error {
                    rotation_error = nan_max(rotation_error, q[t][arm.index()]);
                }
                if let Some(cam) = input.camera {
                    active_steps += 1;
                    projected += usize::from(cam.project(a.position(arm)).valid);
                }
            }
        }
        if any_active {
            self.rotation_error = rotation_error;
        }
        if input.camera.is_some() && active_steps > 0 {
            self.projection_fraction = projected as f64 / active_steps as f64;
        }
        let mut per_hand: [Vec<Option<f64>>; 2] = Default::default();
        for arm in Arm::BOTH {
            let h = arm.index();
            let z = speed_z_scores(actions, arm);
            self.spike[h] = SpikeStat::of_z_scores(&z);
            let diffs = StepDifferences::of_arm(actions, arm);
            // Speeds are the jumps of steps whose previous step is active.
            let v: Vec<f64> = diffs.jump_m.iter().flatten().copied().collect();
            if !v.is_empty() {
                let energy = v.iter().map(|d| (f * d).powi(2)).sum::<f64>() / v.len() as f64;
                self.motion_energy = nan_max(self.motion_energy, energy);
            }
            let valid: Vec<bool> = actions
                .iter()
                .map(|a| a.is_active(arm) && input.camera.is_none_or(|c| c.project(a.position(arm)).valid))
                .collect();
            self.steps[h] = StepSketch::of(&diffs.jump_m, &diffs.jerk_m, &valid);
            let points: Vec<[f64; 2]> =
                actions.iter().filter_map(|a| a.active_position(arm)).map(|p| [p.x, p.z]).collect();
            self.hull[h] =
                coverage::bounded_hull(&points, HULL_KEPT).iter().map(|p| p.map(|c| c as f32)).collect();
            let stride = points.len().div_ceil(SAMPLE_POINTS).max(1);
            self.sample[h] = points.iter().step_by(stride).map(|p| p.map(|c| c as f32)).collect();
            per_hand[h] = diffs.jump_m;
        }
        self.bimanual_stats(actions, input.camera, &per_hand);
    }

    fn bimanual_stats(
        &mut self,
        actions: &[UnifiedAction],
        camera: Option<&CameraModel>,
        speeds: &[Vec<Option<f64>>; 2],
    ) {
        let mut distances = Vec::new();
        let (mut ordered, mut compared) = (0usize, 0usize);
        for a in actions {
            let (Some(l), Some(r)) = (a.active_position(Arm::Left), a.active_position(Arm::Right)) else {
                continue;
            };
            distances.push((l - r).norm());
            let horizontal = |p: Vector3<f64>| match camera {
                Some(c) => {
                    let q = c.project(p);
                    q.valid.then_some(q.u)
                }
                None => Some(p.x),
            };
            if let (Some(ul), Some(ur)) = (horizontal(l), horizontal(r)) {
                compared += 1;
                ordered += usize::from(ul < ur);
            }
        }
        if distances.is_empty() {
            return;
        }
        distances.sort_by(f64::total_cmp);
        self.inter_hand_median_m = percentile_of_sorted(&distances, 50.0);
        if compared > 0 {
            self.order_fraction = ordered as f64 / compared as f64;
        }
        let pairs: Vec<(f64, f64)> =
            speeds[0].iter().zip(&speeds[1]).filter_map(|(a, b)| Some(((*a)?, (*b)?))).collect();
        self.speed_correlation = pearson(&pairs);
    }
}

/// Pearson correlation; NaN with fewer than 3 pairs or a constant side.
fn pearson(pairs: &[(f64, f64)]) -> f64 {
    let n = pairs.len() as f64;
    if pairs.len() < 3 {
        return f64::NAN;
    }
    let (ma, mb) = (pairs.iter().map(|p| p.0).sum::<f64>() / n, pairs.iter().map(|p| p.1).sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (a, b) in pairs {
        sab += (a - ma) * (b - mb);
        saa += (a - ma).powi(2);
        sbb += (b - mb).powi(2);
    }
    if saa > 0.0 && sbb > 0.0 { sab / (saa * sbb).sqrt() } else { f64::NAN }
}

fn timing(input: &EpisodeInput<'_>) -> (bool, f64) {
    let frame_index_ok =
        input.frame_index.is_none_or(|fi| fi.iter().enumerate().all(|(t, v)| *v == t as f64));
    let step = 1.0 / input.fps_hz;
    let err = input.timestamp_s.map_or(f64::NAN, |ts| {
        ts.windows(2)
            .map(|w| (w[1] - w[0] - step).abs())
            .fold(0.0, |m: f64, e| if e.is_nan() { f64::INFINITY } else { m.max(e) })
    });
    (frame_index_ok, err)
}

/// Where a row's variable-length statistics sit in their arena.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Span {
    pub start: u32,
    pub len: u32,
}

impl Span {
    fn of<T: Clone>(arena: &mut Vec<T>, items: &[T]) -> Self {
        let start = arena.len() as u32;
        arena.extend_from_slice(items);
        Self { start, len: items.len() as u32 }
    }

    pub fn range(self) -> std::ops::Range<usize> {
        self.start as usize..(self.start + self.len) as usize
    }
}

/// Per row and hand, the spike statistic: the kept z-scores in `spike_z` and the step count
/// (the counts above the grid levels are in `spike_above`, off the live re-verdict's path).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SpikeRow {
    pub z: Span,
    pub steps: u32,
}

/// Per row and hand, the step sketch: its Δp and Δ²p histograms in `sketch_bins`, its joint
/// histogram in `sketch_cells`, and their levels.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SketchRow {
    pub jump: Span,
    pub jerk: Span,
    pub cells: Span,
    /// Scales of the jump, jerk and joint histograms.
    pub scales: [Scale; 3],
}

/// Statistics of many episodes, column-wise (struct of arrays): one entry per episode in
/// every vector, variable-length parts in arenas. Every part is bounded independently of
/// the episode's length, so the table grows with episodes, not frames.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StatsTable {
    /// Per source: control frequency.
    pub source_fps_hz: Vec<f64>,
    /// Narrations, indexed by `task`.
    pub tasks: Narrations,
    pub source: Vec<u16>,
    pub episode_index: Vec<u32>,
    /// The episode could not be read (its statistics are defaults); the error is in `errors`.
    pub unreadable: Vec<bool>,
    /// Row → why it could not be read (sparse: most rows read fine).
    pub errors: std::collections::BTreeMap<u32, String>,
    pub length: Vec<u32>,
    pub duration_s: Vec<f64>,
    pub is_human: Vec<bool>,
    pub frame_index_ok: Vec<bool>,
    pub timestamp_step_error_s: Vec<f64>,
    pub nonfinite: Vec<u32>,
    pub rotation_error: Vec<f64>,
    pub motion_energy: Vec<f64>,
    /// `[left, right]`.
    pub spike: Vec<[SpikeRow; 2]>,
    pub spike_z: Vec<f32>,
    /// Per row and hand: steps with z above each grid level.
    pub spike_above: Vec<[[u16; Z_GRID]; 2]>,
    pub inter_hand_median_m: Vec<f64>,
    pub order_fraction: Vec<f64>,
    pub speed_correlation: Vec<f64>,
    pub gripper_spread_m: Vec<f64>,
    pub projection_fraction: Vec<f64>,
    pub sync_offset_s: Vec<f64>,
    pub window_error_frames: Vec<f64>,
    /// Row → what the window check found, per camera (sparse: only disagreeing windows).
    pub window_findings: std::collections::BTreeMap<u32, String>,
    pub face_conf_max: Vec<f64>,
    pub task: Vec<u32>,
    pub task_cluster: Vec<u32>,
    pub fingerprint: Vec<u64>,
    /// Per hand: step sketches, in `sketch_bins` and `sketch_cells`.
    pub sketch: Vec<[SketchRow; 2]>,
    pub sketch_bins: Vec<Bin>,
    pub sketch_cells: Vec<Cell>,
    /// Per arm: coverage hull and sample points, in `points`.
    pub hull: Vec<[Span; 2]>,
    pub sample: Vec<[Span; 2]>,
    pub points: Vec<[f32; 2]>,
}

impl StatsTable {
    pub fn len(&self) -> usize {
        self.source.len()
    }

    pub fn is_empty(&self) -> bool {
        self.source.is_empty()
    }

    /// Index of a narration in `tasks`, adding it when new.
    pub fn task_id(&mut self, task: &str) -> u32 {
        self.tasks.id(task)
    }

    /// Room for `rows` more rows in every per-row column, taken once (where the count is
    /// known, e.g. from a file's footer): grown by doubling instead, the columns leave their
    /// outgrown copies behind as freed but resident memory (about a tenth of a large table's
    /// peak). A count the allocator refuses is ignored; the columns then grow as they go.
    pub fn reserve(&mut self, rows: usize) {
        macro_rules! each {
            ($($column:ident),*) => {
                $(if self.$column.try_reserve_exact(rows).is_err() {
                    return;
                })*
            };
        }
        each!(
            source,
            episode_index,
            unreadable,
            length,
            duration_s,
            is_human,
            frame_index_ok,
            timestamp_step_error_s,
            nonfinite,
            rotation_error,
            motion_energy,
            spike,
            spike_above,
            inter_hand_median_m,
            order_fraction,
            speed_correlation,
            gripper_spread_m,
            projection_fraction,
            sync_offset_s,
            window_error_frames,
            face_conf_max,
            task,
            task_cluster,
            fingerprint,
            sketch,
            hull,
            sample
        );
    }

    pub fn push(&mut self, source: u16, episode_index: u32, s: &EpisodeStats) {
        self.source.push(source);
        self.episode_index.push(episode_index);
        self.unreadable.push(false);
        self.length.push(s.length);
        self.duration_s.push(s.duration_s);
        self.is_human.push(s.is_human);
        self.frame_index_ok.push(s.frame_index_ok);
        self.timestamp_step_error_s.push(s.timestamp_step_error_s);
        self.nonfinite.push(s.nonfinite);
        self.rotation_error.push(s.rotation_error);
        self.motion_energy.push(s.motion_energy);
        let spike =
            s.spike.each_ref().map(|h| SpikeRow { z: Span::of(&mut self.spike_z, &h.top_z), steps: h.steps });
        self.spike.push(spike);
        self.spike_above.push(s.spike.each_ref().map(|h| h.above));
        self.inter_hand_median_m.push(s.inter_hand_median_m);
        self.order_fraction.push(s.order_fraction);
        self.speed_correlation.push(s.speed_correlation);
        self.gripper_spread_m.push(s.gripper_spread_m);
        self.projection_fraction.push(s.projection_fraction);
        self.sync_offset_s.push(s.sync_offset_s);
        self.window_error_frames.push(s.window_error_frames);
        self.face_conf_max.push(s.face_conf_max);
        self.task.push(s.task);
        self.task_cluster.push(s.task_cluster);
        self.fingerprint.push(s.fingerprint);
        let sketch = s.steps.each_ref().map(|k| SketchRow {
            jump: Span::of(&mut self.sketch_bins, &k.jump.bins),
            jerk: Span::of(&mut self.sketch_bins, &k.jerk.bins),
            cells: Span::of(&mut self.sketch_cells, &k.cells),
            scales: [k.jump.scale, k.jerk.scale, k.scale],
        });
        self.sketch.push(sketch);
        let hull = s.hull.each_ref().map(|h| Span::of(&mut self.points, h));
        self.hull.push(hull);
        let sample = s.sample.each_ref().map(|h| Span::of(&mut self.points, h));
        self.sample.push(sample);
    }

    /// Mark row `i` as unreadable for `error` — `reject` with rule `unreadable` — its
    /// statistics staying what was pushed ([`EpisodeStats::unreadable`] for a fresh one).
    pub fn set_unreadable(&mut self, i: usize, error: String) {
        if let Some(u) = self.unreadable.get_mut(i) {
            *u = true;
            self.errors.insert(i as u32, error);
        }
    }

    /// Row `i`'s statistics as [`EpisodeStats`]: pushing them gives row `i` back, bit for bit.
    pub fn row_stats(&self, i: usize) -> EpisodeStats {
        let sketch = |h: usize| {
            let row = &self.sketch[i][h];
            let (jump, jerk, cells) = self.sketch(i, h);
            StepSketch {
                jump: Histogram { scale: row.scales[0], bins: jump.to_vec() },
                jerk: Histogram { scale: row.scales[1], bins: jerk.to_vec() },
                scale: row.scales[2],
                cells: cells.to_vec(),
            }
        };
        EpisodeStats {
            length: self.length[i],
            duration_s: self.duration_s[i],
            is_human: self.is_human[i],
            frame_index_ok: self.frame_index_ok[i],
            timestamp_step_error_s: self.timestamp_step_error_s[i],
            nonfinite: self.nonfinite[i],
            rotation_error: self.rotation_error[i],
            motion_energy: self.motion_energy[i],
            spike: [self.spike(i, 0), self.spike(i, 1)],
            inter_hand_median_m: self.inter_hand_median_m[i],
            order_fraction: self.order_fraction[i],
            speed_correlation: self.speed_correlation[i],
            gripper_spread_m: self.gripper_spread_m[i],
            projection_fraction: self.projection_fraction[i],
            sync_offset_s: self.sync_offset_s[i],
            window_error_frames: self.window_error_frames[i],
            face_conf_max: self.face_conf_max[i],
            task: self.task[i],
            task_cluster: self.task_cluster[i],
            fingerprint: self.fingerprint[i],
            steps: [sketch(0), sketch(1)],
            hull: [self.hull(i, 0).to_vec(), self.hull(i, 1).to_vec()],
            sample: [self.sample(i, 0).to_vec(), self.sample(i, 1).to_vec()],
        }
    }

    fn top_z(&self, i: usize, h: usize) -> &[f32] {
        &self.spike_z[self.spike[i][h].z.range()]
    }

    /// Whether more than a fraction ρ of row `i`'s steps (hand `h`) have z > κ, i.e.
    /// count > ρ·n: that holds exactly when the k-th largest z exceeds κ with k = ⌊ρ·n⌋ + 1
    /// (an integer count exceeds ρ·n iff it reaches ⌊ρ·n⌋ + 1). Exact whenever k is within
    /// the kept z-scores; otherwise decided from the grid counts (see [`SpikeStat`]).
    #[inline]
    pub fn spike_exceeds(&self, i: usize, h: usize, kappa: f64, rho: f64) -> bool {
        let row = &self.spike[i][h];
        let k = spike_k(rho, row.steps);
        if k > row.steps as usize {
            return false;
        }
        match self.top_z(i, h).get(k - 1) {
            Some(zk) => *zk > kappa as f32,
            None => self.spike_beyond_kept(i, h, kappa, rho),
        }
    }

    /// The spike decision when k is past the kept z-scores: the grid bracket, else the
    /// interpolated count.
    pub fn spike_beyond_kept(&self, i: usize, h: usize, kappa: f64, rho: f64) -> bool {
        let row = &self.spike[i][h];
        count_above(self.top_z(i, h), &self.spike_above[i][h], row.steps, kappa) > rho * f64::from(row.steps)
    }

    /// Whether row `i`'s spike verdict at (κ, ρ) is interpolated rather than exact.
    pub fn spike_inexact(&self, i: usize, kappa: f64, rho: f64) -> bool {
        (0..2).any(|h| {
            let row = &self.spike[i][h];
            let k = spike_k(rho, row.steps);
            if k > row.steps as usize || k <= self.top_z(i, h).len() {
                return false;
            }
            let (lo, hi) = grid_bracket(&self.spike_above[i][h], row.steps, kappa as f32);
            let limit = rho * f64::from(row.steps);
            !(lo > limit || hi <= limit)
        })
    }

    /// The k-th largest z of row `i`, hand `h`, for fraction ρ (k = ⌊ρ·n⌋ + 1): −∞ when
    /// k > n (the rule cannot fire), NaN when k is past the kept z-scores.
    pub fn spike_kth(&self, i: usize, h: usize, rho: f64) -> f32 {
        let row = &self.spike[i][h];
        let k = spike_k(rho, row.steps);
        if k > row.steps as usize {
            return f32::NEG_INFINITY;
        }
        self.top_z(i, h).get(k - 1).copied().unwrap_or(f32::NAN)
    }

    /// Why row `i` could not be read.
    pub fn error(&self, i: usize) -> Option<&str> {
        self.errors.get(&(i as u32)).map(String::as_str)
    }

    /// What stands behind `rule`'s value on row `i`, in words (the read error, the window
    /// findings), when the table keeps one.
    pub fn detail(&self, i: usize, rule: Rule) -> Option<&str> {
        let map = match rule {
            Rule::SyncWindow => &self.window_findings,
            _ => &self.errors,
        };
        map.get(&(i as u32)).map(String::as_str)
    }

    /// The spike statistic of row `i`, hand `h`.
    pub fn spike(&self, i: usize, h: usize) -> SpikeStat {
        let row = &self.spike[i][h];
        SpikeStat { steps: row.steps, top_z: self.top_z(i, h).to_vec(), above: self.spike_above[i][h] }
    }

    /// Fraction of steps above κ for row `i`, hand `h`.
    pub fn spike_fraction(&self, i: usize, h: usize, kappa: f64) -> f64 {
        let row = &self.spike[i][h];
        count_above(self.top_z(i, h), &self.spike_above[i][h], row.steps, kappa) / f64::from(row.steps.max(1))
    }

    /// Row `i`'s step sketch of hand `h`: (jump bins, jerk bins, joint cells).
    pub fn sketch(&self, i: usize, h: usize) -> (&[Bin], &[Bin], &[Cell]) {
        let row = &self.sketch[i][h];
        (
            &self.sketch_bins[row.jump.range()],
            &self.sketch_bins[row.jerk.range()],
            &self.sketch_cells[row.cells.range()],
        )
    }

    /// Bytes of the statistics of row `i`: the fixed columns plus its arena entries.
    pub fn row_bytes(&self, i: usize) -> usize {
        // 11 f64, 1 u64 and 5 u32 columns, the u16 source, 3 flags, and the per-hand records.
        let fixed = 8 * 12
            + 4 * 5
            + 2
            + 3
            + size_of::<SpikeRow>() * 2
            + size_of::<[[u16; Z_GRID]; 2]>()
            + size_of::<SketchRow>() * 2
            + size_of::<Span>() * 4;
        let spans = self.spike[i].iter().map(|r| 4 * r.z.len as usize).sum::<usize>()
            + self.sketch[i]
                .iter()
                .map(|r| 3 * (r.jump.len + r.jerk.len) as usize + 6 * r.cells.len as usize)
                .sum::<usize>()
            + self.hull[i].iter().chain(&self.sample[i]).map(|r| 8 * r.len as usize).sum::<usize>();
        fixed + spans
    }

    /// Row `i`'s coverage hull of arm `h`.
    pub fn hull(&self, i: usize, h: usize) -> &[[f32; 2]] {
        &self.points[self.hull[i][h].range()]
    }

    /// Row `i`'s coverage sample points of arm `h`.
    pub fn sample(&self, i: usize, h: usize) -> &[[f32; 2]] {
        &self.points[self.sample[i][h].range()]
    }
}

/// k = ⌊ρ·n⌋ + 1; the saturating cast is the floor for ρ·n ≥ 0 (and 0 for NaN or < 0),
/// without a libm `floor` call in the live loop.
#[inline]
pub fn spike_k(rho: f64, steps: u32) -> usize {
    (rho * f64::from(steps)) as usize + 1
}
