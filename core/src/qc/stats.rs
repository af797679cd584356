//! Per-episode statistics: everything a rule needs, computed in one pass over an episode's
//! unified actions and timing columns, stored column-wise (one row per episode).

use nalgebra::Vector3;

use crate::action::{Arm, UnifiedAction};
use crate::camera::CameraModel;
use crate::reliability::percentile_of_sorted;
use crate::rotation;

/// The spike statistic keeps the largest z-scores up to this fraction of steps (see
/// [`SpikeStat`]); spike-fraction thresholds up to the cap are answered exactly.
pub const SPIKE_FRACTION_CAP: f64 = 0.5;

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
    /// Largest value of a `face_conf` column.
    pub face_conf_max: Option<f64>,
    /// Index of the episode's narration in the table's task list.
    pub task: u32,
}

/// Spike statistic of one hand.
///
/// The rule asks whether the fraction of steps with v_t > μ_v + κσ_v exceeds ρ. It is
/// evaluated on z-scores z_t = (v_t − μ_v)/σ_v rounded to f32, so "v_t > μ + κσ" is
/// "z_t > κ" — the same comparison the full recomputation makes. Keeping the z-scores
/// sorted makes the count for any κ a binary search, and exact. Only the largest
/// ⌊cap·n⌋ + 1 are kept: if all of them exceed κ the fraction is at least that many over n,
/// above the cap and so above any ρ ≤ cap — the verdict stays exact for every κ and every
/// ρ ≤ [`SPIKE_FRACTION_CAP`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SpikeStat {
    /// Number of speeds (steps whose previous step is active too).
    pub steps: u32,
    /// The largest z-scores, descending.
    pub top_z: Vec<f32>,
}

impl SpikeStat {
    pub fn of_speeds(speeds: &[f64]) -> Self {
        let n = speeds.len();
        if n < 2 {
            return Self { steps: n as u32, top_z: Vec::new() };
        }
        let mean = speeds.iter().sum::<f64>() / n as f64;
        let var = speeds.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        let sd = var.sqrt();
        let mut z: Vec<f32> =
            speeds.iter().map(|v| if sd > 0.0 { ((v - mean) / sd) as f32 } else { 0.0 }).collect();
        z.sort_by(|a, b| b.total_cmp(a));
        z.truncate(((SPIKE_FRACTION_CAP * n as f64).floor() as usize + 1).min(n));
        Self { steps: n as u32, top_z: z }
    }

    /// Fraction of steps with z > κ (a lower bound, above the cap, when truncated).
    pub fn fraction_above(&self, kappa: f64) -> f64 {
        fraction_above(&self.top_z, self.steps, kappa)
    }
}

/// Fraction of `steps` whose z-score exceeds κ, from the descending top z-scores.
fn fraction_above(top_z: &[f32], steps: u32, kappa: f64) -> f64 {
    if steps == 0 {
        return 0.0;
    }
    let k = kappa as f32;
    top_z.partition_point(|z| *z > k) as f64 / f64::from(steps)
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
    pub face_conf_max: f64,
    pub task: u32,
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
            face_conf_max: input.face_conf_max.unwrap_or(f64::NAN),
            task: input.task,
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
        // Speeds: steps whose previous step is active for that hand.
        let speeds = |arm: Arm| -> Vec<Option<f64>> {
            (0..actions.len())
                .map(|t| {
                    let p = actions[t].active_position(arm)?;
                    let q = actions[t.checked_sub(1)?].active_position(arm)?;
                    Some((p - q).norm())
                })
                .collect()
        };
        let per_hand = [speeds(Arm::Left), speeds(Arm::Right)];
        for (h, sp) in per_hand.iter().enumerate() {
            let v: Vec<f64> = sp.iter().flatten().copied().collect();
            if !v.is_empty() {
                let energy = v.iter().map(|d| (f * d).powi(2)).sum::<f64>() / v.len() as f64;
                self.motion_energy = nan_max(self.motion_energy, energy);
            }
            self.spike[h] = SpikeStat::of_speeds(&v);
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

/// Statistics of many episodes, column-wise (struct of arrays): one entry per episode in
/// every vector, spike z-scores in one arena.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StatsTable {
    /// Per source: control frequency.
    pub source_fps_hz: Vec<f64>,
    /// Narrations, indexed by `task`.
    pub tasks: Vec<String>,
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
    /// `[left, right]` (start, len, steps) into `spike_z`.
    pub spike: Vec<[(u32, u32, u32); 2]>,
    pub spike_z: Vec<f32>,
    pub inter_hand_median_m: Vec<f64>,
    pub order_fraction: Vec<f64>,
    pub speed_correlation: Vec<f64>,
    pub gripper_spread_m: Vec<f64>,
    pub projection_fraction: Vec<f64>,
    pub sync_offset_s: Vec<f64>,
    pub face_conf_max: Vec<f64>,
    pub task: Vec<u32>,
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
        match self.tasks.iter().position(|t| t == task) {
            Some(i) => i as u32,
            None => {
                self.tasks.push(task.to_owned());
                (self.tasks.len() - 1) as u32
            }
        }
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
        let spike = s.spike.each_ref().map(|h| {
            let start = self.spike_z.len() as u32;
            self.spike_z.extend_from_slice(&h.top_z);
            (start, h.top_z.len() as u32, h.steps)
        });
        self.spike.push(spike);
        self.inter_hand_median_m.push(s.inter_hand_median_m);
        self.order_fraction.push(s.order_fraction);
        self.speed_correlation.push(s.speed_correlation);
        self.gripper_spread_m.push(s.gripper_spread_m);
        self.projection_fraction.push(s.projection_fraction);
        self.sync_offset_s.push(s.sync_offset_s);
        self.face_conf_max.push(s.face_conf_max);
        self.task.push(s.task);
    }

    /// An episode that could not be read: `reject` with rule `unreadable` and the error.
    pub fn push_unreadable(
        &mut self,
        source: u16,
        episode_index: u32,
        length: u32,
        is_human: bool,
        error: String,
    ) {
        let fps = self.source_fps_hz.get(usize::from(source)).copied().unwrap_or(1.0);
        let mut s = EpisodeStats::compute(&EpisodeInput {
            fps_hz: fps,
            length: length as usize,
            is_human,
            ..Default::default()
        });
        s.timestamp_step_error_s = f64::NAN;
        self.push(source, episode_index, &s);
        *self.unreadable.last_mut().expect("just pushed") = true;
        self.errors.insert((self.len() - 1) as u32, error);
    }

    /// Whether more than a fraction ρ of row `i`'s steps (hand `h`) have z > κ, i.e.
    /// count > ρ·n, in O(1): that holds exactly when the k-th largest z exceeds κ with
    /// k = ⌊ρ·n⌋ + 1 (an integer count exceeds ρ·n iff it reaches ⌊ρ·n⌋ + 1). Exact for every
    /// κ and every ρ ≤ [`SPIKE_FRACTION_CAP`] (then k ≤ the kept count).
    #[inline]
    pub fn spike_exceeds(&self, i: usize, h: usize, kappa: f64, rho: f64) -> bool {
        let (start, len, steps) = self.spike[i][h];
        // ⌊ρ·n⌋ + 1 (the saturating cast floors ρ·n ≥ 0 and maps NaN or negatives to 0).
        let k = (rho * f64::from(steps)) as usize + 1;
        if k > steps as usize {
            return false;
        }
        let z = &self.spike_z[start as usize..(start + len) as usize];
        // k beyond the kept z-scores only when ρ > cap: then "all kept exceed κ" is the bound.
        z.get(k - 1).or(z.last()).is_some_and(|zk| *zk > kappa as f32)
    }

    /// Number of row `i`'s steps (hand `h`) with z > κ, and the step count.
    pub fn spike_count(&self, i: usize, h: usize, kappa: f64) -> (usize, u32) {
        let (start, len, steps) = self.spike[i][h];
        let k = kappa as f32;
        (self.spike_z[start as usize..(start + len) as usize].partition_point(|v| *v > k), steps)
    }

    /// Why row `i` could not be read.
    pub fn error(&self, i: usize) -> Option<&str> {
        self.errors.get(&(i as u32)).map(String::as_str)
    }

    /// The spike statistic of row `i`, hand `h`.
    pub fn spike(&self, i: usize, h: usize) -> SpikeStat {
        let (start, len, steps) = self.spike[i][h];
        SpikeStat { steps, top_z: self.spike_z[start as usize..(start + len) as usize].to_vec() }
    }

    /// Fraction of steps above κ for row `i`, hand `h`, without copying.
    pub fn spike_fraction(&self, i: usize, h: usize, kappa: f64) -> f64 {
        let (start, len, steps) = self.spike[i][h];
        fraction_above(&self.spike_z[start as usize..(start + len) as usize], steps, kappa)
    }
}
