//! Reliability weights of human pseudo-actions (paper §3.2, appendix "Reliability-Aware Human
//! Auxiliary Loss"): W_{t,j} = ρ_j · w_data(d, h(j)) · w_step(t, h(j)).

use nalgebra::Vector3;

use crate::action::{ACTION_DIM, Arm, ChannelGroup, UnifiedAction};
use crate::rotation;

pub mod sketch;

/// Every reliability hyperparameter; defaults from the paper's table and SPEC §7.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReliabilityParams {
    /// ρ for the 6 wrist-position channels.
    pub rho_position: f64,
    /// ρ_low for rotation channels.
    pub rho_rotation: f64,
    /// ρ_low for gripper channels.
    pub rho_gripper: f64,
    /// ρ for the activity flags ([ours]).
    pub rho_active: f64,
    /// Attenuation sharpness α of w_step.
    pub alpha: f64,
    /// Floor w_min of w_step.
    pub w_min: f64,
    /// Percentile (0–100) that defines τ_jump and τ_jerk.
    pub tau_percentile: f64,
    /// Range that w_data is clamped into.
    pub w_data_min: f64,
    pub w_data_max: f64,
}

impl Default for ReliabilityParams {
    fn default() -> Self {
        Self {
            rho_position: 1.0,
            rho_rotation: 0.001,
            rho_gripper: 0.001,
            rho_active: 0.001,
            alpha: 1.5,
            w_min: 0.2,
            tau_percentile: 95.0,
            w_data_min: 0.25,
            w_data_max: 1.0,
        }
    }
}

impl ReliabilityParams {
    /// Every parameter within its meaningful range: `Err((key, reason))` for the first not.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let checks: [(&'static str, f64, f64, f64); 9] = [
            ("rho_position", self.rho_position, 0.0, 1e3),
            ("rho_rotation", self.rho_rotation, 0.0, 1e3),
            ("rho_gripper", self.rho_gripper, 0.0, 1e3),
            ("rho_active", self.rho_active, 0.0, 1e3),
            ("alpha", self.alpha, 0.0, 1e3),
            ("w_min", self.w_min, 0.0, 1.0),
            ("tau_percentile", self.tau_percentile, 0.0, 100.0),
            ("w_data_min", self.w_data_min, 0.0, 1.0),
            ("w_data_max", self.w_data_max, 0.0, 1.0),
        ];
        for (key, v, lo, hi) in checks {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err((
                    key,
                    format!("{} is outside the valid range [{lo}, {hi}]", crate::number::shown(v)),
                ));
            }
        }
        if self.w_data_min > self.w_data_max {
            return Err((
                "w_data_min",
                format!("{} is larger than w_data_max = {}", self.w_data_min, self.w_data_max),
            ));
        }
        Ok(())
    }

    /// Channel prior ρ_j.
    pub fn rho(&self, j: usize) -> f64 {
        match ChannelGroup::of_channel(j) {
            ChannelGroup::Position => self.rho_position,
            ChannelGroup::Rotation => self.rho_rotation,
            ChannelGroup::Gripper => self.rho_gripper,
            ChannelGroup::Active => self.rho_active,
        }
    }

    /// w_step = 1 for q ≤ 1, else max(w_min, exp(−α(q − 1))).
    pub fn w_step(&self, q: f64) -> f64 {
        if q <= 1.0 { 1.0 } else { self.w_min.max((-self.alpha * (q - 1.0)).exp()) }
    }

    /// w_data = clamp(s · min(1, 1/r), w_data_min, w_data_max), with s the fraction of frames
    /// surviving the sanity filters and r the jump/jerk ratio to the robot reference.
    pub fn w_data(&self, survival: f64, ratio: f64) -> f64 {
        let r = if ratio.is_finite() && ratio > 0.0 { ratio } else { 1.0 };
        (survival * (1.0 / r).min(1.0)).clamp(self.w_data_min, self.w_data_max)
    }
}

/// The q-th percentile (0–100) with linear interpolation between closest ranks, as numpy's
/// default `np.percentile`. NaN for an empty slice; NaN values sort last.
pub fn percentile(values: &[f64], q: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    percentile_of_sorted(&v, q)
}

/// [`percentile`] of values already sorted ascending.
pub fn percentile_of_sorted(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * (q / 100.0).clamp(0.0, 1.0);
    let (lo, frac) = (h.floor() as usize, h - h.floor());
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + frac * (sorted[hi] - sorted[lo])
}

/// Per-step first and second differences of one hand's positions (m per step, m per step²).
/// A step whose difference needs an absent neighbour has `None`; such steps contribute 0 to q
/// and are left out of the τ percentiles.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepDifferences {
    /// Δp_t = ‖p_t − p_{t−1}‖.
    pub jump_m: Vec<Option<f64>>,
    /// Δ²p_t = ‖p_{t+1} − 2p_t + p_{t−1}‖.
    pub jerk_m: Vec<Option<f64>>,
}

impl StepDifferences {
    /// Differences of a trajectory whose absent (inactive) steps are `None`.
    pub fn of(positions: &[Option<Vector3<f64>>]) -> Self {
        let at = |t: isize| -> Option<Vector3<f64>> {
            usize::try_from(t).ok().and_then(|t| positions.get(t).copied().flatten())
        };
        let n = positions.len() as isize;
        let jump_m = (0..n).map(|t| Some((at(t)? - at(t - 1)?).norm())).collect();
        let jerk_m = (0..n).map(|t| Some((at(t + 1)? - 2.0 * at(t)? + at(t - 1)?).norm())).collect();
        Self { jump_m, jerk_m }
    }

    /// Differences of one arm of an episode's unified actions.
    pub fn of_arm(actions: &[UnifiedAction], arm: Arm) -> Self {
        let positions: Vec<_> = actions.iter().map(|a| a.active_position(arm)).collect();
        Self::of(&positions)
    }

    /// q_t = max(Δp_t / τ_jump, Δ²p_t / τ_jerk), absent terms counting as 0.
    pub fn q(&self, t: usize, tau: &StepThresholds) -> f64 {
        let ratio = |x: Option<f64>, tau: f64| match x {
            None => 0.0,
            Some(0.0) => 0.0,
            Some(x) => x / tau,
        };
        ratio(self.jump_m[t], tau.jump_m).max(ratio(self.jerk_m[t], tau.jerk_m))
    }
}

/// τ_jump(d, h) and τ_jerk(d, h).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepThresholds {
    pub jump_m: f64,
    pub jerk_m: f64,
}

impl StepThresholds {
    /// The percentile of every present Δp and Δ²p across the given episodes' differences.
    pub fn from_differences<'a>(diffs: impl IntoIterator<Item = &'a StepDifferences>, pct: f64) -> Self {
        let (mut jumps, mut jerks) = (Vec::new(), Vec::new());
        for d in diffs {
            jumps.extend(d.jump_m.iter().flatten());
            jerks.extend(d.jerk_m.iter().flatten());
        }
        Self { jump_m: percentile(&jumps, pct), jerk_m: percentile(&jerks, pct) }
    }
}

/// r = max(jump ratio, jerk ratio) of a human source's q95 to the robot reference, both in
/// physical units (m/s, m/s²); 1 when there is no usable reference.
pub fn dataset_ratio(human: [f64; 2], robot: Option<[f64; 2]>) -> f64 {
    let Some(robot) = robot else { return 1.0 };
    let r = (human[0] / robot[0]).max(human[1] / robot[1]);
    if r.is_finite() && r > 0.0 { r } else { 1.0 }
}

/// W_{t,j} for every step and channel of one episode, and the w_step of each hand.
#[derive(Debug, Clone, PartialEq)]
pub struct ReliabilityMatrix {
    /// `w_step[arm][t]`, left first.
    pub w_step: [Vec<f64>; 2],
    /// `weights[t][j]` = ρ_j · w_data(h(j)) · w_step(t, h(j)).
    pub weights: Vec<[f64; ACTION_DIM]>,
}

/// W_{t,j} of a human episode from its (pre-smoothing) unified actions.
pub fn reliability_matrix(
    actions: &[UnifiedAction],
    tau: [StepThresholds; 2],
    w_data: [f64; 2],
    params: &ReliabilityParams,
) -> ReliabilityMatrix {
    let w_step = Arm::BOTH.map(|arm| {
        let diffs = StepDifferences::of_arm(actions, arm);
        (0..actions.len()).map(|t| params.w_step(diffs.q(t, &tau[arm.index()]))).collect::<Vec<_>>()
    });
    let weights = (0..actions.len())
        .map(|t| {
            std::array::from_fn(|j| {
                let h = Arm::of_channel(j).index();
                params.rho(j) * w_data[h] * w_step[h][t]
            })
        })
        .collect();
    ReliabilityMatrix { w_step, weights }
}

/// Robots: W = M, the validity mask, for every channel.
pub fn robot_weights(mask: &[[bool; 2]]) -> Vec<[f64; ACTION_DIM]> {
    mask.iter()
        .map(|m| std::array::from_fn(|j| if m[Arm::of_channel(j).index()] { 1.0 } else { 0.0 }))
        .collect()
}

/// Centred moving average of window 3 over positions and rot6d of active steps (absent
/// neighbours are left out of the mean, so edges average two steps); rot6d is then
/// re-orthonormalized by Gram–Schmidt. Gripper and activity are unchanged.
pub fn smooth_window3(actions: &[UnifiedAction]) -> Vec<UnifiedAction> {
    let mut out = actions.to_vec();
    for arm in Arm::BOTH {
        let o = arm.offset();
        for t in 0..actions.len() {
            if !actions[t].is_active(arm) {
                continue;
            }
            let neighbours: Vec<&UnifiedAction> = [t.checked_sub(1), Some(t), t.checked_add(1)]
                .into_iter()
                .flatten()
                .filter_map(|i| actions.get(i))
                .filter(|a| a.is_active(arm))
                .collect();
            let n = neighbours.len() as f64;
            for k in 0..9 {
                out[t].0[o + k] = neighbours.iter().map(|a| a.0[o + k]).sum::<f64>() / n;
            }
            let r6: [f64; 6] = std::array::from_fn(|k| out[t].0[o + 3 + k]);
            if let Some(r) = rotation::matrix_from_rot6d(&r6) {
                out[t].0[o + 3..o + 9].copy_from_slice(&rotation::rot6d_from_matrix(&r));
            }
        }
    }
    out
}
