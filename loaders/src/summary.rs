//! Per-source summaries of a scanned mixture under a verdict set: reliability (SPEC §7),
//! time-aligned chunking (§6) and coverage (§10). Computed from the scan, never from frames.

use std::collections::BTreeMap;

use acego_core::action::UnifiedAction;
use acego_core::action::{ARM_DIM, ChannelGroup};
use acego_core::chunking::{BatchKey, padding_overhead_naive_vs_grouped};
use acego_core::coverage::HullAccumulator;
use acego_core::qc::{Evaluation, SourceCounts, Verdict};
use acego_core::reliability::{
    ReliabilityParams, StepThresholds, dataset_ratio, percentile, reliability_matrix, robot_weights,
};

use crate::config::SourceKind;
use crate::mixture::Mixture;
use crate::scan::MixtureScan;

/// λ_haux: weight of the human auxiliary loss relative to the robot loss.
pub const LAMBDA_HAUX: f64 = 0.1;
/// Chunk samples used for the padding estimate (strided over kept episodes).
const PADDING_SAMPLES: usize = 200_000;

/// Reliability of one source.
#[derive(Debug, Clone, PartialEq)]
pub struct ReliabilitySummary {
    /// τ_jump, τ_jerk per hand (m per step, m per step²), from clean steps.
    pub tau: [StepThresholds; 2],
    /// w_data per hand (1 for robots).
    pub w_data: [f64; 2],
    /// Fraction of frames in episodes that survive QC.
    pub survival: f64,
    /// Jump/jerk ratio to the robot reference per hand (1 without one).
    pub ratio: [f64; 2],
    /// Σ M·W / Σ M per channel group (position, rotation, gripper, active).
    pub effective: [f64; 4],
    /// Share of the mixture's training signal (sampling weight × λ × mean M·W).
    pub signal_share: f64,
}

/// Coverage of one arm of one source.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ArmCoverage {
    pub hull: Vec<[f64; 2]>,
    pub area_m2: f64,
    /// A subsample of the (x, z) points, for plots.
    pub points: Vec<[f64; 2]>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SourceSummary {
    pub name: String,
    pub kind: SourceKind,
    pub fps_hz: f64,
    pub horizon_steps: usize,
    pub counts: SourceCounts,
    pub reliability: Option<ReliabilitySummary>,
    pub coverage: [ArmCoverage; 2],
    /// Chunk starts of kept episodes per batch key.
    pub batch_keys: BTreeMap<BatchKey, usize>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct MixtureSummary {
    pub sources: Vec<SourceSummary>,
    /// Padding overhead Σ(H_max − H_i)/Σ H_i of naive vs key-grouped batches.
    pub padding_naive: f64,
    pub padding_grouped: f64,
    /// Per arm: pooled human hull area / pooled robot hull area.
    pub coverage_ratio: [Option<f64>; 2],
}

impl SourceSummary {
    /// W_{t,j} of one episode of this source, for the viewers: human sources from their
    /// τ and w_data, robots W = M (the validity mask per step and arm).
    pub fn weights(
        &self,
        actions: &[UnifiedAction],
        mask: &[[bool; 2]],
        params: &ReliabilityParams,
    ) -> Vec<[f64; 22]> {
        match (&self.reliability, self.kind) {
            (Some(r), SourceKind::HumanVideo) => reliability_matrix(actions, r.tau, r.w_data, params).weights,
            _ => robot_weights(mask),
        }
    }
}

/// Summaries of every source under `evaluation`'s verdicts.
pub fn summarize(mixture: &Mixture, scan: &MixtureScan, evaluation: &Evaluation) -> MixtureSummary {
    let params = mixture.config.reliability;
    let kept = |row: u32| evaluation.rows.get(row as usize).is_some_and(|v| v.verdict != Verdict::Reject);
    let fps = &scan.table.source_fps_hz;
    let is_robot = |i: usize| mixture.sources[i].kind() == SourceKind::Robot;
    // τ per source and hand over clean steps, and the pooled robot reference in m/s, m/s².
    let taus: Vec<[StepThresholds; 2]> = scan
        .sources
        .iter()
        .map(|s| {
            s.steps.each_ref().map(|steps| {
                let clean = steps.iter().filter(|r| kept(r.row));
                let jumps: Vec<f64> = clean.clone().filter_map(|r| r.jump_m.map(f64::from)).collect();
                let jerks: Vec<f64> = clean.filter_map(|r| r.jerk_m.map(f64::from)).collect();
                StepThresholds {
                    jump_m: percentile(&jumps, params.tau_percentile),
                    jerk_m: percentile(&jerks, params.tau_percentile),
                }
            })
        })
        .collect();
    let robot_reference = {
        let (mut jumps, mut jerks) = (Vec::new(), Vec::new());
        for (i, s) in scan.sources.iter().enumerate().filter(|(i, _)| is_robot(*i)) {
            for r in s.steps.iter().flatten().filter(|r| kept(r.row)) {
                jumps.extend(r.jump_m.map(|v| f64::from(v) * fps[i]));
                jerks.extend(r.jerk_m.map(|v| f64::from(v) * fps[i] * fps[i]));
            }
        }
        (!jumps.is_empty() && !jerks.is_empty()).then(|| [percentile(&jumps, 95.0), percentile(&jerks, 95.0)])
    };
    let mut sources: Vec<SourceSummary> = Vec::new();
    let mut masses = Vec::new();
    for (i, (source, s)) in mixture.sources.iter().zip(&scan.sources).enumerate() {
        let counts = evaluation.sources.get(i).cloned().unwrap_or_default();
        let has_actions = source.layout.is_some() && s.steps.iter().any(|v| !v.is_empty());
        let reliability = has_actions.then(|| {
            let frames = |keep_only: bool| -> f64 {
                (0..scan.table.len())
                    .filter(|&r| usize::from(scan.table.source[r]) == i && (!keep_only || kept(r as u32)))
                    .map(|r| f64::from(scan.table.length[r]))
                    .sum()
            };
            let survival = if frames(false) > 0.0 { frames(true) / frames(false) } else { 0.0 };
            reliability_of(
                source.kind(),
                source.config.w_data,
                &taus[i],
                robot_reference,
                fps[i],
                survival,
                s,
                &kept,
                &params,
            )
        });
        let mass = reliability.as_ref().map_or(0.0, |r| {
            let lambda = if source.kind() == SourceKind::Robot { 1.0 } else { LAMBDA_HAUX };
            let mean_w =
                (0..ARM_DIM * 2).map(|j| r.effective[group_index(ChannelGroup::of_channel(j))]).sum::<f64>()
                    / 22.0;
            source.config.weight * lambda * mean_w
        });
        masses.push(mass);
        let coverage = [0, 1].map(|h| {
            let mut acc = HullAccumulator::default();
            for (row, hull) in &s.hulls[h] {
                if kept(*row) {
                    acc.add(hull);
                }
            }
            ArmCoverage { hull: acc.hull().to_vec(), area_m2: acc.area(), points: s.plot_points[h].clone() }
        });
        let mut batch_keys = BTreeMap::new();
        for (row, keys) in &s.batch_keys {
            if kept(*row) {
                for (k, n) in keys {
                    *batch_keys.entry(*k).or_insert(0) += n;
                }
            }
        }
        sources.push(SourceSummary {
            name: source.config.name.clone(),
            kind: source.kind(),
            fps_hz: fps[i],
            horizon_steps: s.horizon_steps,
            counts,
            reliability,
            coverage,
            batch_keys,
        });
    }
    let total_mass: f64 = masses.iter().sum();
    for (s, m) in sources.iter_mut().zip(&masses) {
        if let Some(r) = s.reliability.as_mut() {
            r.signal_share = if total_mass > 0.0 { m / total_mass } else { 0.0 };
        }
    }
    let (padding_naive, padding_grouped) = padding(&sources, mixture.config.chunking.batch_size);
    let pooled = |kind: SourceKind, h: usize| {
        let mut acc = HullAccumulator::default();
        for s in sources.iter().filter(|s| s.kind == kind) {
            acc.add(&s.coverage[h].hull);
        }
        acc.area()
    };
    let coverage_ratio = [0, 1].map(|h| {
        let (human, robot) = (pooled(SourceKind::HumanVideo, h), pooled(SourceKind::Robot, h));
        (robot > 0.0 && human > 0.0).then(|| human / robot)
    });
    MixtureSummary { sources, padding_naive, padding_grouped, coverage_ratio }
}

fn group_index(g: ChannelGroup) -> usize {
    ChannelGroup::ALL.iter().position(|x| *x == g).unwrap_or(0)
}

#[allow(clippy::too_many_arguments)]
fn reliability_of(
    kind: SourceKind,
    w_data_override: Option<f64>,
    tau: &[StepThresholds; 2],
    robot_reference: Option<[f64; 2]>,
    fps: f64,
    survival: f64,
    s: &crate::scan::SourceScan,
    kept: &dyn Fn(u32) -> bool,
    params: &ReliabilityParams,
) -> ReliabilitySummary {
    if kind == SourceKind::Robot {
        return ReliabilitySummary {
            tau: *tau,
            w_data: [1.0; 2],
            survival,
            ratio: [1.0; 2],
            effective: [1.0; 4],
            signal_share: 0.0,
        };
    }
    let ratio = tau.map(|t| dataset_ratio([t.jump_m * fps, t.jerk_m * fps * fps], robot_reference));
    let w_data = ratio.map(|r| w_data_override.unwrap_or_else(|| params.w_data(survival, r)));
    // Σ M·W / Σ M per group: W = ρ_g · w_data(h) · w_step(t, h) on valid steps of kept episodes.
    let (mut sum_w, mut sum_m) = (0.0, 0.0);
    for (h, steps) in s.steps.iter().enumerate() {
        for r in steps.iter().filter(|r| r.valid && kept(r.row)) {
            let q = (r.jump_m.map_or(0.0, |v| f64::from(v) / tau[h].jump_m))
                .max(r.jerk_m.map_or(0.0, |v| f64::from(v) / tau[h].jerk_m));
            let q = if q.is_nan() { 0.0 } else { q };
            sum_w += w_data[h] * params.w_step(q);
            sum_m += 1.0;
        }
    }
    let base = if sum_m > 0.0 { sum_w / sum_m } else { 0.0 };
    let effective = ChannelGroup::ALL.map(|g| {
        let j = (0..2 * ARM_DIM).find(|j| ChannelGroup::of_channel(*j) == g).unwrap_or(0);
        params.rho(j) * base
    });
    ReliabilitySummary { tau: *tau, w_data, survival, ratio, effective, signal_share: 0.0 }
}

/// Padding of naive vs key-grouped batches over strided chunk samples of kept episodes.
fn padding(sources: &[SourceSummary], batch_size: usize) -> (f64, f64) {
    let total: usize = sources.iter().flat_map(|s| s.batch_keys.values()).sum();
    let stride = total.div_ceil(PADDING_SAMPLES).max(1);
    let mut samples: Vec<(u64, BatchKey, usize)> = Vec::new();
    for (si, s) in sources.iter().enumerate() {
        let mut k = 0usize;
        for (key, n) in &s.batch_keys {
            for _ in 0..*n {
                if k.is_multiple_of(stride) {
                    // A fixed pseudo-random order stands for a shuffled sampler.
                    let h = (si as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)
                        ^ (k as u64).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                    samples.push((h.rotate_left(17), *key, s.horizon_steps));
                }
                k += 1;
            }
        }
    }
    samples.sort_by_key(|s| s.0);
    let keyed: Vec<(BatchKey, usize)> = samples.into_iter().map(|(_, k, h)| (k, h)).collect();
    padding_overhead_naive_vs_grouped(&keyed, batch_size)
}
