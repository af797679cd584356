//! One episode prepared for the views: its unified actions, projections, reliability
//! weights and the steps where rules fire.

use acego_core::action::{ACTION_DIM, Arm, UnifiedAction};
use acego_core::camera::Projection;
use acego_core::qc::{QcThresholds, Rule};
use acego_loaders::mixture::LoadedEpisode;
use acego_loaders::summary::SourceSummary;

use crate::inspector::{EpisodeRef, Inspector};

/// A step where a rule fires (for timeline markers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    pub step: usize,
    pub rule: Rule,
    pub arm: Option<Arm>,
}

/// Everything the episode, timeline, heatmap and plot views draw.
#[derive(Debug, Clone)]
pub struct EpisodeData {
    pub reference: EpisodeRef,
    pub loaded: LoadedEpisode,
    pub fps_hz: f64,
    pub horizon_steps: usize,
    /// Camera keys of the episode (video and image features).
    pub cameras: Vec<String>,
    /// The camera the trajectories are drawn on.
    pub main_camera: Option<String>,
    /// Per arm and step; `None` without a camera model or a layout.
    pub projections: Option<[Vec<Projection>; 2]>,
    /// W_{t,j} (`None` without a layout).
    pub weights: Option<Vec<[f64; ACTION_DIM]>>,
    /// w_step per hand (human sources).
    pub w_step: Option<[Vec<f64>; 2]>,
    pub markers: Vec<Marker>,
}

impl EpisodeData {
    pub fn load(inspector: &Inspector, reference: EpisodeRef) -> Result<Self, String> {
        let source = &inspector.mixture.sources[reference.source];
        let loaded = source.load_episode(reference.position).map_err(|e| e.to_string())?;
        let summary = &inspector.summary.sources[reference.source];
        let fps_hz = summary.fps_hz;
        let dataset_cameras: Vec<String> = source
            .dataset
            .as_ref()
            .map(|d| d.info.cameras().map(|(k, _)| k.to_owned()).collect())
            .unwrap_or_default();
        let main_camera =
            source.camera.as_ref().map(|c| c.key.clone()).filter(|k| dataset_cameras.contains(k));
        let actions = loaded.actions.as_ref().map(|a| a.actions.as_slice());
        let projections = match (actions, &loaded.camera) {
            (Some(a), Some(cam)) => Some(Arm::BOTH.map(|arm| {
                a.iter()
                    .map(|x| match x.active_position(arm) {
                        Some(p) => cam.project(p),
                        None => Projection { u: f64::NAN, v: f64::NAN, valid: false },
                    })
                    .collect::<Vec<_>>()
            })),
            _ => None,
        };
        let mask: Vec<[bool; 2]> = (0..loaded.meta.length)
            .map(|t| {
                Arm::BOTH.map(|arm| {
                    let active = actions.is_some_and(|a| a[t].is_active(arm));
                    active && projections.as_ref().is_none_or(|p| p[arm.index()][t].valid)
                })
            })
            .collect();
        let params = &inspector.mixture.config.reliability;
        let weights = actions.map(|a| summary.weights(a, &mask, params));
        let w_step = match (actions, &summary.reliability) {
            (Some(a), Some(r)) if summary.kind == acego_loaders::config::SourceKind::HumanVideo => {
                Some(acego_core::reliability::reliability_matrix(a, r.tau, r.w_data, params).w_step)
            }
            _ => None,
        };
        let thresholds = &inspector.thresholds[reference.source];
        let markers = actions.map_or_else(Vec::new, |a| {
            markers(
                a,
                loaded.actions.as_ref().map(|x| x.observed.as_slice()),
                projections.as_ref(),
                thresholds,
            )
        });
        Ok(Self {
            reference,
            fps_hz,
            horizon_steps: summary.horizon_steps,
            cameras: dataset_cameras,
            main_camera,
            projections,
            weights,
            w_step,
            markers,
            loaded,
        })
    }

    pub fn len(&self) -> usize {
        self.loaded.meta.length
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn actions(&self) -> Option<&[UnifiedAction]> {
        self.loaded.actions.as_ref().map(|a| a.actions.as_slice())
    }

    /// Summary of the episode's source.
    pub fn source_summary<'a>(&self, inspector: &'a Inspector) -> &'a SourceSummary {
        &inspector.summary.sources[self.reference.source]
    }
}

/// Steps where the spike, finiteness and projection rules see a problem.
fn markers(
    actions: &[UnifiedAction],
    observed: Option<&[[bool; 2]]>,
    projections: Option<&[Vec<Projection>; 2]>,
    t: &QcThresholds,
) -> Vec<Marker> {
    let mut out = Vec::new();
    for arm in Arm::BOTH {
        // Spikes: v_t > μ + κσ over the hand's speeds (the rule's own definition).
        let speeds: Vec<(usize, f64)> = (1..actions.len())
            .filter_map(|k| {
                Some((k, (actions[k].active_position(arm)? - actions[k - 1].active_position(arm)?).norm()))
            })
            .collect();
        if speeds.len() >= 2 {
            let n = speeds.len() as f64;
            let mean = speeds.iter().map(|s| s.1).sum::<f64>() / n;
            let sd = (speeds.iter().map(|s| (s.1 - mean).powi(2)).sum::<f64>() / n).sqrt();
            for (k, v) in &speeds {
                if sd > 0.0 && ((v - mean) / sd) as f32 > t.spike_sigma as f32 {
                    out.push(Marker { step: *k, rule: Rule::Spike, arm: Some(arm) });
                }
            }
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
