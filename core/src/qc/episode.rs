//! What one episode looks like under the thresholds in force: its unified actions after the
//! fix-ups, the validity mask M, the reliability weights W_{t,j} and the steps where rules
//! see a problem. Every surface (views, report, exports) takes these from here, next to the
//! statistics the rules read, so a marker or a weight cannot disagree with a verdict.

use crate::action::{ACTION_DIM, Arm, UnifiedAction};
use crate::camera::{CameraModel, Projection};
use crate::reliability::{ReliabilityParams, StepThresholds, reliability_matrix, robot_weights};

use super::rules::Rule;
use super::stats::speed_z_scores;
use super::thresholds::QcThresholds;

/// A step where a rule sees a problem (timeline markers, contact sheets).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    pub step: usize,
    pub rule: Rule,
    pub arm: Option<Arm>,
}

/// One loaded episode, as the layout converted it.
#[derive(Debug, Clone, Copy)]
pub struct EpisodeActionsRef<'a> {
    pub actions: &'a [UnifiedAction],
    /// Per step and arm: the source says the arm is there.
    pub observed: Option<&'a [[bool; 2]]>,
    pub camera: Option<&'a CameraModel>,
    /// Per hand: the gripper spread d90 − d10 (human layouts), for the fix-up.
    pub gripper_spread_m: [Option<f64>; 2],
    /// The gripper value a degenerate hand gets.
    pub neutral_gripper: f64,
}

/// The source-level reliability numbers an episode's weights need (human sources).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SourceReliability {
    pub tau: [StepThresholds; 2],
    pub w_data: [f64; 2],
}

/// An episode under the thresholds in force.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeDerived {
    /// The unified actions after fix-ups (a degenerate hand's gripper made neutral).
    pub actions: Vec<UnifiedAction>,
    /// Per hand: whether the `gripper_degenerate` fix-up changed it.
    pub fixed_up: [bool; 2],
    /// Per arm and step; `None` without a camera model.
    pub projections: Option<[Vec<Projection>; 2]>,
    /// M per step and arm: active and, with a camera, projecting inside the image.
    pub mask: Vec<[bool; 2]>,
    /// W_{t,j}: human sources ρ_j · w_data · w_step, robots M.
    pub weights: Vec<[f64; ACTION_DIM]>,
    /// w_step per hand (human sources).
    pub w_step: Option<[Vec<f64>; 2]>,
    pub markers: Vec<Marker>,
}

/// Derive an episode under `thresholds`; `reliability` is `Some` for human sources.
pub fn derive_episode(
    ep: &EpisodeActionsRef<'_>,
    thresholds: &QcThresholds,
    reliability: Option<&SourceReliability>,
    params: &ReliabilityParams,
) -> EpisodeDerived {
    let mut actions = ep.actions.to_vec();
    let fixed_up =
        ep.gripper_spread_m.map(|s| s.is_some_and(|s| s.is_finite() && s < thresholds.gripper_spread_min_m));
    for arm in Arm::BOTH.into_iter().filter(|a| fixed_up[a.index()]) {
        for a in actions.iter_mut().filter(|a| a.is_active(arm)) {
            a.0[arm.offset() + crate::action::GRIPPER] = ep.neutral_gripper;
        }
    }
    let projections = ep.camera.map(|cam| {
        Arm::BOTH.map(|arm| {
            actions
                .iter()
                .map(|x| match x.active_position(arm) {
                    Some(p) => cam.project(p),
                    None => Projection { u: f64::NAN, v: f64::NAN, valid: false },
                })
                .collect::<Vec<_>>()
        })
    });
    let mask: Vec<[bool; 2]> = (0..actions.len())
        .map(|t| {
            Arm::BOTH.map(|arm| {
                actions[t].is_active(arm) && projections.as_ref().is_none_or(|p| p[arm.index()][t].valid)
            })
        })
        .collect();
    let (weights, w_step) = match reliability {
        Some(r) => {
            let m = reliability_matrix(&actions, r.tau, r.w_data, params);
            (m.weights, Some(m.w_step))
        }
        None => (robot_weights(&mask), None),
    };
    let markers = markers(&actions, ep.observed, projections.as_ref(), thresholds);
    EpisodeDerived { actions, fixed_up, projections, mask, weights, w_step, markers }
}

/// Steps where the spike, finiteness and projection rules see a problem, by the rules' own
/// definitions (spikes: z > κ on the same z-scores the spike statistic keeps).
fn markers(
    actions: &[UnifiedAction],
    observed: Option<&[[bool; 2]]>,
    projections: Option<&[Vec<Projection>; 2]>,
    t: &QcThresholds,
) -> Vec<Marker> {
    let mut out = Vec::new();
    for arm in Arm::BOTH {
        let z = speed_z_scores(actions, arm);
        if z.len() >= 2 {
            let kappa = t.spike_sigma as f32;
            out.extend(z.iter().filter(|(_, z)| *z > kappa).map(|(step, _)| Marker {
                step: *step,
                rule: Rule::Spike,
                arm: Some(arm),
            }));
        }
        for (k, a) in actions.iter().enumerate() {
            let block = a.arm(arm);
            let finite =
                block.position.iter().chain(&block.rot6d).chain([&block.gripper]).all(|v| v.is_finite());
            let seen = observed.map_or(block.active, |o| o[k][arm.index()]);
            if seen && !finite {
                out.push(Marker { step: k, rule: Rule::CompleteFinite, arm: Some(arm) });
            }
            if block.active && projections.is_some_and(|p| !p[arm.index()][k].valid) {
                out.push(Marker { step: k, rule: Rule::Projection, arm: Some(arm) });
            }
        }
    }
    out.sort_by_key(|m| m.step);
    out
}
