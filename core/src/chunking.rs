//! Time-aligned action chunking (paper §3.1.3, SPEC §6): chunks span a physical duration T*,
//! and batches group samples by (task cluster, phase bucket, horizon bucket).

/// Chunking choices; defaults are the paper's T* = 2 s and SPEC's [ours] bucket sizes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ChunkingParams {
    /// T*, the physical duration every chunk covers (s).
    pub target_s: f64,
    /// B_φ, number of phase buckets.
    pub phase_buckets: usize,
    /// w_H, width of a horizon bucket in steps.
    pub horizon_bucket_steps: usize,
}

impl Default for ChunkingParams {
    fn default() -> Self {
        Self { target_s: 2.0, phase_buckets: 10, horizon_bucket_steps: 10 }
    }
}

/// H_d = round(f_d · T*), rounding half away from zero.
pub fn horizon_steps(fps_hz: f64, target_s: f64) -> usize {
    (fps_hz * target_s).round().max(0.0) as usize
}

/// φ = clip((t + H_d/2) / L_e, 0, 1); an empty episode has phase 0.
pub fn phase(start_step: usize, horizon_steps: usize, episode_len: usize) -> f64 {
    if episode_len == 0 {
        return 0.0;
    }
    ((start_step as f64 + horizon_steps as f64 / 2.0) / episode_len as f64).clamp(0.0, 1.0)
}

/// The step whose φ is nearest to `phase` (the inverse of [`phase`] where φ is not clipped):
/// t = round(φ · L_e − H_d/2), within the episode.
pub fn step_at_phase(phase: f64, horizon_steps: usize, episode_len: usize) -> usize {
    let last = episode_len.saturating_sub(1);
    if !phase.is_finite() {
        return 0;
    }
    let t = (phase * episode_len as f64 - horizon_steps as f64 / 2.0).round();
    if t <= 0.0 { 0 } else { (t as usize).min(last) }
}

/// b_φ = min(floor(φ · B_φ), B_φ − 1).
pub fn phase_bucket(phase: f64, buckets: usize) -> usize {
    ((phase * buckets as f64).floor() as usize).min(buckets.saturating_sub(1))
}

/// b_φ of the chunk starting at `start_step`, in exact integer arithmetic:
/// min(floor(B_φ · (2t + H_d) / (2 L_e)), B_φ − 1) (the clip of φ at 1 is the `min`).
pub fn phase_bucket_at(start_step: usize, horizon_steps: usize, episode_len: usize, buckets: usize) -> usize {
    if episode_len == 0 {
        return 0;
    }
    let num = buckets as u128 * (2 * start_step as u128 + horizon_steps as u128);
    ((num / (2 * episode_len as u128)) as usize).min(buckets.saturating_sub(1))
}

/// How many of an episode's chunk starts t = 0..L_e fall in each phase bucket (what
/// [`phase_bucket_at`] gives step by step, in O(B_φ)), bucket by bucket.
pub fn phase_bucket_counts(
    horizon_steps: usize,
    episode_len: usize,
    buckets: usize,
) -> impl Iterator<Item = usize> {
    let buckets = buckets.max(1);
    let (l, h, b) = (episode_len as i128, horizon_steps as i128, buckets as i128);
    // First step whose bucket is ≥ k: the smallest t with B(2t + H) ≥ 2kL. Divided in
    // 64 bits whenever that holds it (a 128-bit division is a slow library call).
    let first = move |k: i128| -> usize {
        let (num, den) = (2 * k * l - b * h + 2 * b - 1, 2 * b);
        let t = match (i64::try_from(num), i64::try_from(den)) {
            (Ok(n), Ok(d)) => i128::from(n.div_euclid(d)),
            _ => num.div_euclid(den),
        };
        t.clamp(0, l) as usize
    };
    (0..buckets).map(move |k| {
        let start = first(k as i128);
        let end = if k + 1 == buckets { episode_len } else { first(k as i128 + 1) };
        end.saturating_sub(start)
    })
}

/// b_H = floor(H_d / w_H).
pub fn horizon_bucket(horizon_steps: usize, bucket_steps: usize) -> usize {
    horizon_steps / bucket_steps.max(1)
}

/// The batch key k = (c_task, b_φ, b_H).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BatchKey {
    pub task_cluster: usize,
    pub phase_bucket: usize,
    pub horizon_bucket: usize,
}

impl ChunkingParams {
    pub fn batch_key(
        &self,
        task_cluster: usize,
        start_step: usize,
        horizon: usize,
        episode_len: usize,
    ) -> BatchKey {
        BatchKey {
            task_cluster,
            phase_bucket: phase_bucket_at(start_step, horizon, episode_len, self.phase_buckets),
            horizon_bucket: horizon_bucket(horizon, self.horizon_bucket_steps),
        }
    }
}

/// Σ(H_max,batch − H_i) / Σ H_i over batches of chunk horizons; 0 for no samples.
pub fn padding_overhead<B: AsRef<[usize]>>(batches: impl IntoIterator<Item = B>) -> f64 {
    let (mut pad, mut total) = (0usize, 0usize);
    for batch in batches {
        let batch = batch.as_ref();
        let max = batch.iter().copied().max().unwrap_or(0);
        pad += batch.iter().map(|h| max - h).sum::<usize>();
        total += batch.iter().sum::<usize>();
    }
    if total == 0 { 0.0 } else { pad as f64 / total as f64 }
}

/// Padding overhead of naive batching (samples in the given order, `batch_size` at a time)
/// and of key-grouped batching (the same samples grouped by key first).
pub fn padding_overhead_naive_vs_grouped(samples: &[(BatchKey, usize)], batch_size: usize) -> (f64, f64) {
    let batch_size = batch_size.max(1);
    let horizons: Vec<usize> = samples.iter().map(|s| s.1).collect();
    let naive = padding_overhead(horizons.chunks(batch_size));
    // Grouped by key, each group in sample order (a stable sort), batched within the group.
    let mut by_key: Vec<(BatchKey, usize)> = samples.to_vec();
    by_key.sort_by_key(|s| s.0);
    let grouped = padding_overhead(
        by_key.chunk_by(|a, b| a.0 == b.0).flat_map(|g| g.chunks(batch_size)).map(|batch| {
            let horizons: Vec<usize> = batch.iter().map(|s| s.1).collect();
            horizons
        }),
    );
    (naive, grouped)
}
