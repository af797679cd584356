//! Per-source summaries of a statistics table under a verdict set: reliability (SPEC §7),
//! time-aligned chunking (§6) and coverage (§10).
//!
//! They depend on which episodes are kept, so [`SummaryState`] keeps per-source sums of the
//! per-episode structures (step sketches, frame counts, chunk-start counts, block hulls)
//! and updates them by adding and removing only the episodes whose verdict changed. Every
//! sum is of integers or a hull of a point set, so the result equals a fresh computation
//! under the same verdicts exactly, whatever the order of edits.

use std::collections::BTreeMap;

use crate::action::{ARM_DIM, ChannelGroup};
use crate::chunking::{
    BatchKey, ChunkingParams, horizon_bucket, horizon_steps, padding_overhead_naive_vs_grouped,
};
use crate::coverage::{LiveCoverage, convex_hull, polygon_area};
use crate::parallel::{Job, run_all};
use crate::qc::episode::SourceReliability;
use crate::qc::{SourceCounts, StatsTable};
use crate::reliability::sketch::{self, CellSum, HistogramSum, KeySet};
use crate::reliability::{ReliabilityParams, StepThresholds, dataset_ratio};

/// λ_haux: weight of the human auxiliary loss relative to the robot loss.
pub const LAMBDA_HAUX: f64 = 0.1;
/// Chunk samples used for the padding estimate (strided over kept episodes).
const PADDING_SAMPLES: usize = 50_000;
/// Coverage points per source and arm for plots.
pub const MAX_PLOT_POINTS: usize = 4000;

/// What the summaries need to know of a source besides its statistics rows.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceInfo {
    pub name: String,
    pub is_robot: bool,
    /// The source has a layout (unified actions).
    pub has_layout: bool,
    /// Sampling weight in the mixture.
    pub weight: f64,
    /// A fixed w_data from the config, overriding the estimate.
    pub w_data_override: Option<f64>,
}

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
    /// τ is within this relative error of the exact percentile (the step sketches' bound).
    pub tau_bound_rel: f64,
}

/// Coverage of one arm of one source.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ArmCoverage {
    pub hull: Vec<[f64; 2]>,
    pub area_m2: f64,
    /// A subsample of the (x, z) points of kept episodes, for plots.
    pub points: Vec<[f64; 2]>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SourceSummary {
    pub name: String,
    pub is_robot: bool,
    pub fps_hz: f64,
    pub horizon_steps: usize,
    pub counts: SourceCounts,
    pub reliability: Option<ReliabilitySummary>,
    pub coverage: [ArmCoverage; 2],
    /// Chunk starts of kept episodes per batch key.
    pub batch_keys: BTreeMap<BatchKey, usize>,
}

impl SourceSummary {
    /// What a human episode's weights need; `None` for robots (W = M).
    pub fn episode_reliability(&self) -> Option<SourceReliability> {
        if self.is_robot {
            return None;
        }
        self.reliability.as_ref().map(|r| SourceReliability { tau: r.tau, w_data: r.w_data })
    }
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

/// One hand's merged sketches.
#[derive(Debug, Clone, Default, PartialEq)]
struct HandSums {
    jump: HistogramSum,
    jerk: HistogramSum,
    cells: CellSum,
}

#[derive(Debug, Clone, Default, PartialEq)]
struct SourceState {
    rows: Vec<u32>,
    /// Some row has step differences (the source has unified actions).
    has_steps: bool,
    hands: [HandSums; 2],
    frames_all: u64,
    frames_kept: u64,
    horizon_steps: usize,
    /// Task cluster → chunk starts per phase bucket, of kept rows.
    chunk_starts: BTreeMap<u32, Vec<u64>>,
    /// Per arm: the hull of the kept rows' hulls.
    cover: [LiveCoverage; 2],
    /// Per arm: sample points of kept rows.
    samples_kept: [usize; 2],
}

/// The per-source sums behind the summaries, for the verdicts last applied.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryState {
    chunking: ChunkingParams,
    kept: Vec<bool>,
    /// Per row: its place among its source's rows.
    place: Vec<u32>,
    sources: Vec<SourceState>,
}

impl SummaryState {
    /// The sums over no kept episode; [`apply`](Self::apply) brings in a verdict set.
    pub fn new(table: &StatsTable, sources: usize, chunking: ChunkingParams) -> Self {
        let n_sources = sources.max(table.source_fps_hz.len());
        let mut states: Vec<SourceState> = (0..n_sources)
            .map(|s| SourceState {
                horizon_steps: horizon_steps(
                    table.source_fps_hz.get(s).copied().unwrap_or(1.0),
                    chunking.target_s,
                ),
                ..Default::default()
            })
            .collect();
        for i in 0..table.len() {
            let st = &mut states[usize::from(table.source[i])];
            st.rows.push(i as u32);
            st.frames_all += u64::from(table.length[i]);
            st.has_steps |= table.sketch[i].iter().any(|k| k.cells.len > 0);
        }
        let mut place = vec![0u32; table.len()];
        for st in &states {
            for (k, &r) in st.rows.iter().enumerate() {
                place[r as usize] = k as u32;
            }
        }
        // Per source and arm, its sums' key sets and its hull blocks, each on a thread.
        let mut jobs: Vec<Job<'_>> = Vec::new();
        for st in &mut states {
            let SourceState { rows, hands, cover, .. } = st;
            let rows = &*rows;
            for (h, (hand, cover)) in hands.iter_mut().zip(cover.iter_mut()).enumerate() {
                jobs.push(Box::new(move || {
                    let sketches = || rows.iter().map(|&r| (r as usize, table.sketch[r as usize][h]));
                    *hand = HandSums {
                        jump: HistogramSum::over(KeySet::of(sketches().flat_map(|(r, row)| {
                            table.sketch(r, h).0.iter().map(move |b| (row.scales[0].level, b.code))
                        }))),
                        jerk: HistogramSum::over(KeySet::of(sketches().flat_map(|(r, row)| {
                            table.sketch(r, h).1.iter().map(move |b| (row.scales[1].level, b.code))
                        }))),
                        cells: CellSum::over(KeySet::of(sketches().flat_map(|(r, row)| {
                            table.sketch(r, h).2.iter().map(move |c| (row.scales[2].level, c.jump, c.jerk))
                        }))),
                    };
                }));
                jobs.push(Box::new(move || {
                    *cover = LiveCoverage::new(rows.len(), &table.points, |k| {
                        table.hull[rows[k] as usize][h].range()
                    });
                }));
            }
        }
        run_all(jobs);
        Self { chunking, kept: vec![false; table.len()], place, sources: states }
    }

    /// Bring the sums to the rows kept now (`kept[row]`), touching only rows whose kept
    /// status changed; returns how many did.
    pub fn apply(&mut self, table: &StatsTable, kept: &[bool]) -> usize {
        let mut changed: Vec<Vec<(usize, bool)>> = vec![Vec::new(); self.sources.len()];
        for i in 0..table.len() {
            let kept = kept.get(i).copied().unwrap_or(false);
            if kept != self.kept[i] {
                self.kept[i] = kept;
                if let Some(rows) = changed.get_mut(usize::from(table.source[i])) {
                    rows.push((i, kept));
                }
            }
        }
        let place = &self.place;
        let buckets = self.chunking.phase_buckets;
        let mut jobs: Vec<Job<'_>> = Vec::new();
        for (st, rows) in self.sources.iter_mut().zip(&changed).filter(|(_, rows)| !rows.is_empty()) {
            let SourceState { hands, cover, samples_kept, frames_kept, chunk_starts, horizon_steps, .. } = st;
            let arms = hands.iter_mut().zip(cover.iter_mut()).zip(samples_kept.iter_mut()).enumerate();
            for (h, ((hand, cover), samples_kept)) in arms {
                jobs.push(Box::new(move || {
                    for &(i, add) in rows {
                        let row = table.sketch[i][h];
                        let (jump, jerk, cells) = table.sketch(i, h);
                        let [jump_level, jerk_level, level] = row.scales.map(|s| s.level);
                        let jump = jump.iter().map(|b| ((jump_level, b.code), b.count, 0));
                        hand.jump.apply(row.scales[0], jump, add);
                        let jerk = jerk.iter().map(|b| ((jerk_level, b.code), b.count, 0));
                        hand.jerk.apply(row.scales[1], jerk, add);
                        let cells = cells.iter().map(|c| ((level, c.jump, c.jerk), c.steps, c.valid));
                        hand.cells.apply(row.scales[2], cells, add);
                        cover.set(place[i] as usize, add, table.hull(i, h));
                        let samples = table.sample(i, h).len();
                        *samples_kept =
                            if add { *samples_kept + samples } else { samples_kept.saturating_sub(samples) };
                    }
                }));
            }
            let horizon_steps = *horizon_steps;
            jobs.push(Box::new(move || {
                for &(i, add) in rows {
                    let frames = u64::from(table.length[i]);
                    *frames_kept =
                        if add { *frames_kept + frames } else { frames_kept.saturating_sub(frames) };
                    let counts = crate::chunking::phase_bucket_counts(
                        horizon_steps,
                        table.length[i] as usize,
                        buckets,
                    );
                    let slot =
                        chunk_starts.entry(table.task_cluster[i]).or_insert_with(|| vec![0; buckets.max(1)]);
                    for (s, c) in slot.iter_mut().zip(counts) {
                        *s = if add { *s + c as u64 } else { s.saturating_sub(c as u64) };
                    }
                }
            }));
        }
        run_all(jobs);
        changed.iter().map(Vec::len).sum()
    }

    /// The summaries under the verdicts last applied; `counts` per source are the verdict
    /// counts to report with them.
    pub fn summary(
        &mut self,
        table: &StatsTable,
        sources: &[SourceInfo],
        counts: &[SourceCounts],
        params: &ReliabilityParams,
        batch_size: usize,
    ) -> MixtureSummary {
        self.refresh_hulls(table);
        let fps = |s: usize| table.source_fps_hz.get(s).copied().unwrap_or(1.0);
        let taus: Vec<([StepThresholds; 2], f64)> = self
            .sources
            .iter()
            .map(|st| {
                let tau = st.hands.each_ref().map(|hand| StepThresholds {
                    jump_m: sketch::percentile(&[(&hand.jump, 1.0)], params.tau_percentile),
                    jerk_m: sketch::percentile(&[(&hand.jerk, 1.0)], params.tau_percentile),
                });
                let level = st
                    .hands
                    .iter()
                    .flat_map(|hand| [hand.jump.max_level(), hand.jerk.max_level()])
                    .max()
                    .unwrap_or(0);
                (tau, sketch::relative_bound(level))
            })
            .collect();
        let robot_reference = self.robot_reference(sources, &fps);
        // Each source's and arm's plot points on a thread: each reads every row of its source.
        let mut plot: Vec<[Vec<[f64; 2]>; 2]> = vec![Default::default(); self.sources.len()];
        let this = &*self;
        let jobs = plot.iter_mut().zip(&this.sources).flat_map(|(arms, st)| {
            let arms = arms.iter_mut().enumerate();
            arms.map(move |(h, out)| Box::new(move || *out = this.plot_points(table, st, h)) as Job<'_>)
        });
        run_all(jobs.collect());
        let mut out = Vec::with_capacity(self.sources.len());
        let mut masses = Vec::new();
        for (s, st) in self.sources.iter().enumerate() {
            let info = sources.get(s);
            let is_robot = info.is_some_and(|i| i.is_robot);
            let counts = counts.get(s).cloned().unwrap_or_default();
            let has_actions = info.is_some_and(|i| i.has_layout) && st.has_steps;
            let reliability = has_actions.then(|| {
                let survival =
                    if st.frames_all > 0 { st.frames_kept as f64 / st.frames_all as f64 } else { 0.0 };
                let (tau, bound) = taus[s];
                reliability_of(
                    is_robot,
                    info.and_then(|i| i.w_data_override),
                    tau,
                    bound,
                    robot_reference,
                    fps(s),
                    survival,
                    st,
                    params,
                )
            });
            let mass = reliability.as_ref().map_or(0.0, |r| {
                let lambda = if is_robot { 1.0 } else { LAMBDA_HAUX };
                let mean_w = (0..ARM_DIM * 2)
                    .map(|j| r.effective[group_index(ChannelGroup::of_channel(j))])
                    .sum::<f64>()
                    / (2 * ARM_DIM) as f64;
                info.map_or(1.0, |i| i.weight) * lambda * mean_w
            });
            masses.push(mass);
            let coverage = [0, 1].map(|h| {
                let hull = st.cover[h].vertices();
                let area_m2 = polygon_area(&hull);
                ArmCoverage { hull, area_m2, points: std::mem::take(&mut plot[s][h]) }
            });
            let hb = horizon_bucket(st.horizon_steps, self.chunking.horizon_bucket_steps);
            let mut batch_keys = BTreeMap::new();
            for (task, per_bucket) in &st.chunk_starts {
                for (b, n) in per_bucket.iter().enumerate().filter(|(_, n)| **n > 0) {
                    let key = BatchKey { task_cluster: *task as usize, phase_bucket: b, horizon_bucket: hb };
                    batch_keys.insert(key, *n as usize);
                }
            }
            out.push(SourceSummary {
                name: info.map_or_else(String::new, |i| i.name.clone()),
                is_robot,
                fps_hz: fps(s),
                horizon_steps: st.horizon_steps,
                counts,
                reliability,
                coverage,
                batch_keys,
            });
        }
        let total_mass: f64 = masses.iter().sum();
        for (s, m) in out.iter_mut().zip(&masses) {
            if let Some(r) = s.reliability.as_mut() {
                r.signal_share = if total_mass > 0.0 { m / total_mass } else { 0.0 };
            }
        }
        let (padding_naive, padding_grouped) = padding(&out, batch_size);
        let pooled = |robot: bool, h: usize| {
            let points: Vec<[f64; 2]> = out
                .iter()
                .filter(|s| s.is_robot == robot)
                .flat_map(|s| s.coverage[h].hull.iter().copied())
                .collect();
            polygon_area(&convex_hull(&points))
        };
        let coverage_ratio = [0, 1].map(|h| {
            let (human, robot) = (pooled(false, h), pooled(true, h));
            (robot > 0.0 && human > 0.0).then(|| human / robot)
        });
        MixtureSummary { sources: out, padding_naive, padding_grouped, coverage_ratio }
    }

    /// The pooled robot sources' q95 of Δp·f and Δ²p·f² over kept steps (m/s, m/s²).
    fn robot_reference(&self, sources: &[SourceInfo], fps: &dyn Fn(usize) -> f64) -> Option<[f64; 2]> {
        let robots: Vec<usize> =
            (0..self.sources.len()).filter(|&s| sources.get(s).is_some_and(|i| i.is_robot)).collect();
        let reference = |jerk: bool| {
            let histograms: Vec<(&HistogramSum, f64)> = robots
                .iter()
                .flat_map(|&s| {
                    let f = fps(s);
                    self.sources[s]
                        .hands
                        .iter()
                        .map(move |h| if jerk { (&h.jerk, f * f) } else { (&h.jump, f) })
                })
                .collect();
            sketch::percentile(&histograms, 95.0)
        };
        let (jump, jerk) = (reference(false), reference(true));
        (jump.is_finite() && jerk.is_finite()).then_some([jump, jerk])
    }

    /// Every MAX_PLOT_POINTS-th sample point of the kept rows, in row order: the points at
    /// the multiples of the stride, found per row without gathering the others.
    fn plot_points(&self, table: &StatsTable, st: &SourceState, h: usize) -> Vec<[f64; 2]> {
        let stride = st.samples_kept[h].div_ceil(MAX_PLOT_POINTS).max(1);
        let mut points = Vec::with_capacity(st.samples_kept[h].div_ceil(stride));
        let mut k = 0usize;
        for &r in st.rows.iter().filter(|&&r| self.kept[r as usize]) {
            let sample = table.sample(r as usize, h);
            points.extend(
                (k.div_ceil(stride) * stride..k + sample.len())
                    .step_by(stride)
                    .map(|m| sample[m - k].map(f64::from)),
            );
            k += sample.len();
        }
        points
    }

    /// Bring each source's hulls up to the kept rows.
    fn refresh_hulls(&mut self, table: &StatsTable) {
        let covers = self.sources.iter_mut().flat_map(|st| st.cover.iter_mut());
        run_all(covers.map(|c| Box::new(move || c.refresh(&table.points)) as Job<'_>).collect());
    }
}

fn group_index(g: ChannelGroup) -> usize {
    ChannelGroup::ALL.iter().position(|x| *x == g).unwrap_or(0)
}

#[allow(clippy::too_many_arguments)]
fn reliability_of(
    is_robot: bool,
    w_data_override: Option<f64>,
    tau: [StepThresholds; 2],
    tau_bound_rel: f64,
    robot_reference: Option<[f64; 2]>,
    fps: f64,
    survival: f64,
    st: &SourceState,
    params: &ReliabilityParams,
) -> ReliabilitySummary {
    if is_robot {
        return ReliabilitySummary {
            tau,
            w_data: [1.0; 2],
            survival,
            ratio: [1.0; 2],
            effective: [1.0; 4],
            signal_share: 0.0,
            tau_bound_rel,
        };
    }
    let ratio = tau.map(|t| dataset_ratio([t.jump_m * fps, t.jerk_m * fps * fps], robot_reference));
    let w_data = ratio.map(|r| w_data_override.unwrap_or_else(|| params.w_data(survival, r)));
    // Σ M·W / Σ M: W = ρ_g · w_data(h) · w_step(t, h) over valid steps of kept episodes.
    let (mut sum_w, mut sum_m) = (0.0, 0u64);
    for h in 0..2 {
        let t = tau[h];
        let (w, n) = sketch::valid_sum(&st.hands[h].cells, |jump, jerk| {
            let ratio = |x: Option<f64>, tau: f64| match x {
                None => 0.0,
                Some(0.0) => 0.0,
                Some(v) => v / tau,
            };
            let q = ratio(jump, t.jump_m).max(ratio(jerk, t.jerk_m));
            params.w_step(if q.is_nan() { 0.0 } else { q })
        });
        sum_w += w_data[h] * w;
        sum_m += n;
    }
    let base = if sum_m > 0 { sum_w / sum_m as f64 } else { 0.0 };
    let effective = ChannelGroup::ALL.map(|g| {
        let j = (0..2 * ARM_DIM).find(|j| ChannelGroup::of_channel(*j) == g).unwrap_or(0);
        params.rho(j) * base
    });
    ReliabilitySummary { tau, w_data, survival, ratio, effective, signal_share: 0.0, tau_bound_rel }
}

/// Padding of naive vs key-grouped batches over strided chunk samples of kept episodes: the
/// k-th chunk start (in key order) is sampled when k is a multiple of the stride, and a
/// fixed pseudo-random order of the samples stands for a shuffled sampler.
fn padding(sources: &[SourceSummary], batch_size: usize) -> (f64, f64) {
    let total: usize = sources.iter().flat_map(|s| s.batch_keys.values()).sum();
    let stride = total.div_ceil(PADDING_SAMPLES).max(1);
    let mut samples: Vec<(u64, BatchKey, usize)> = Vec::new();
    for (si, s) in sources.iter().enumerate() {
        let mut k = 0usize;
        for (key, n) in &s.batch_keys {
            // The multiples of the stride in [k, k + n).
            let mut m = k.div_ceil(stride) * stride;
            while m < k + n {
                let h = (si as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    ^ (m as u64).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                samples.push((h.rotate_left(17), *key, s.horizon_steps));
                m += stride;
            }
            k += n;
        }
    }
    samples.sort_unstable_by_key(|s| s.0);
    let keyed: Vec<(BatchKey, usize)> = samples.into_iter().map(|(_, k, h)| (k, h)).collect();
    padding_overhead_naive_vs_grouped(&keyed, batch_size)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qc::EpisodeStats;

    /// A table of `n` rows over two sources whose hulls and samples are random points, on a
    /// coarse grid (duplicates and collinear points) or anywhere.
    fn table(n: usize, rng: &mut impl FnMut() -> f64) -> StatsTable {
        let mut t = StatsTable { source_fps_hz: vec![30.0, 20.0], ..Default::default() };
        for k in 0..n {
            let mut s = EpisodeStats::unreadable(30.0, 10 + (rng() * 90.0) as u32, true);
            let grid = k % 3 == 0;
            let spread = if rng() < 0.05 { 4.0 } else { 1.0 };
            let mut point = || {
                let mut c = || if grid { (rng() * 8.0).floor() / 8.0 } else { rng() * spread };
                [c() as f32, c() as f32]
            };
            for h in 0..2 {
                let pts: Vec<[f64; 2]> = (0..1 + k % 9).map(|_| point().map(f64::from)).collect();
                s.hull[h] = convex_hull(&pts).iter().map(|p| p.map(|x| x as f32)).collect();
                s.sample[h] = (0..(k % 7) * 3).map(|_| point()).collect();
            }
            t.push(u16::from(k % 4 == 3), k as u32, &s);
        }
        t
    }

    #[test]
    fn coverage_after_any_edits_equals_a_fresh_computation() {
        let mut generator = acego_testkit::Rng(11);
        let mut rng = move || generator.unit();
        let t = table(900, &mut rng);
        let infos: Vec<SourceInfo> = (0..2)
            .map(|s| SourceInfo {
                name: format!("s{s}"),
                is_robot: s == 1,
                has_layout: true,
                weight: 0.5,
                w_data_override: None,
            })
            .collect();
        let counts = vec![SourceCounts::default(); 2];
        let params = ReliabilityParams::default();
        let summarize = |state: &mut SummaryState| state.summary(&t, &infos, &counts, &params, 32);
        let mut live = SummaryState::new(&t, 2, ChunkingParams::default());
        let mut kept = vec![false; t.len()];
        for round in 0..40 {
            // Flip a random share of rows, sometimes only rows that hold hull vertices, or
            // several times between two summaries.
            for _ in 0..1 + round % 3 {
                let share = rng() * rng();
                for k in &mut kept {
                    if rng() < share {
                        *k = !*k;
                    }
                }
                live.apply(&t, &kept);
            }
            let mut fresh = SummaryState::new(&t, 2, ChunkingParams::default());
            fresh.apply(&t, &kept);
            let (a, b) = (summarize(&mut live), summarize(&mut fresh));
            assert!(a == b, "round {round}: the live summary differs from a fresh one");
            let direct: Vec<[f64; 2]> = (0..t.len())
                .filter(|&r| kept[r] && t.source[r] == 0)
                .flat_map(|r| t.hull(r, 1).iter().map(|p| p.map(f64::from)))
                .collect();
            assert_eq!(
                a.sources[0].coverage[1].hull,
                convex_hull(&direct),
                "round {round}: the hull of all points"
            );
            let samples: Vec<[f64; 2]> = (0..t.len())
                .filter(|&r| kept[r] && t.source[r] == 1)
                .flat_map(|r| t.sample(r, 0).iter().map(|p| p.map(f64::from)))
                .collect();
            let stride = samples.len().div_ceil(MAX_PLOT_POINTS).max(1);
            let every: Vec<[f64; 2]> = samples.into_iter().step_by(stride).collect();
            assert_eq!(a.sources[1].coverage[0].points, every, "round {round}: the plot points");
        }
    }
}
