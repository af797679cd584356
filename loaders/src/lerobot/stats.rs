//! Feature statistics in LeRobot's format (`meta/stats.json`, the `stats/*` columns of
//! `meta/episodes`): min, max, mean, std, count and the quantiles q01, q10, q50, q90, q99 per
//! dimension; camera features per channel in [0, 1] with shape (3, 1, 1). Dataset statistics
//! aggregate episode statistics the way LeRobot does (count-weighted mean, parallel variance,
//! count-weighted quantiles).

use serde_json::{Value, json};

/// The quantiles LeRobot keeps, and their keys.
pub const QUANTILES: [(f64, &str); 5] =
    [(0.01, "q01"), (0.10, "q10"), (0.50, "q50"), (0.90, "q90"), (0.99, "q99")];

/// Statistics of one feature, one value per dimension (per channel for cameras).
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureStats {
    pub min: Vec<f64>,
    pub max: Vec<f64>,
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
    /// Rows (numeric features) or sampled frames (cameras).
    pub count: u64,
    /// Per quantile of [`QUANTILES`], per dimension.
    pub quantiles: [Vec<f64>; 5],
    /// A camera feature: written as (3, 1, 1) nested lists.
    pub camera: bool,
}

/// The q-quantile (0–1) of sorted values, linearly interpolated (numpy's default).
fn quantile_of_sorted(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let h = (sorted.len() - 1) as f64 * q;
    let (lo, frac) = (h.floor() as usize, h - h.floor());
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + frac * (sorted[hi] - sorted[lo])
}

impl FeatureStats {
    /// Statistics of a numeric feature: `values` row-major with `width` values per row
    /// (non-finite values are left out of that dimension).
    pub fn of_rows(values: &[f64], width: usize) -> Self {
        let width = width.max(1);
        let rows = values.len() / width;
        let mut out = Self::empty(width, rows as u64, false);
        for d in 0..width {
            let mut col: Vec<f64> =
                values.iter().skip(d).step_by(width).copied().filter(|v| v.is_finite()).collect();
            col.sort_by(f64::total_cmp);
            if col.is_empty() {
                continue;
            }
            let n = col.len() as f64;
            let mean = col.iter().sum::<f64>() / n;
            let var = col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
            out.min[d] = col[0];
            out.max[d] = col[col.len() - 1];
            out.mean[d] = mean;
            out.std[d] = var.max(0.0).sqrt();
            for (k, (q, _)) in QUANTILES.iter().enumerate() {
                out.quantiles[k][d] = quantile_of_sorted(&col, *q);
            }
        }
        out
    }

    /// Statistics of camera frames (RGB, 8 bits per channel), per channel in [0, 1]; `count`
    /// is the number of frames, as LeRobot counts sampled frames.
    pub fn of_frames<'a>(frames: impl IntoIterator<Item = &'a [u8]>) -> Self {
        let mut hist = [[0u64; 256]; 3];
        let mut count = 0u64;
        for rgb in frames {
            count += 1;
            for px in rgb.chunks_exact(3) {
                for c in 0..3 {
                    hist[c][usize::from(px[c])] += 1;
                }
            }
        }
        let mut out = Self::empty(3, count, true);
        for (c, h) in hist.iter().enumerate() {
            let n: u64 = h.iter().sum();
            if n == 0 {
                continue;
            }
            let value = |v: usize| v as f64 / 255.0;
            let mean = h.iter().enumerate().map(|(v, k)| value(v) * *k as f64).sum::<f64>() / n as f64;
            let var = h.iter().enumerate().map(|(v, k)| (value(v) - mean).powi(2) * *k as f64).sum::<f64>()
                / n as f64;
            out.min[c] = value(h.iter().position(|k| *k > 0).unwrap_or(0));
            out.max[c] = value(h.iter().rposition(|k| *k > 0).unwrap_or(0));
            out.mean[c] = mean;
            out.std[c] = var.sqrt();
            // Quantiles of the pixel values with numpy's interpolation between ranks.
            let at_rank = |r: u64| -> f64 {
                let mut seen = 0;
                for (v, k) in h.iter().enumerate() {
                    seen += k;
                    if seen > r {
                        return value(v);
                    }
                }
                value(255)
            };
            for (k, (q, _)) in QUANTILES.iter().enumerate() {
                let pos = (n - 1) as f64 * q;
                let (lo, frac) = (pos.floor() as u64, pos - pos.floor());
                out.quantiles[k][c] = at_rank(lo) + frac * (at_rank((lo + 1).min(n - 1)) - at_rank(lo));
            }
        }
        out
    }

    fn empty(width: usize, count: u64, camera: bool) -> Self {
        let z = vec![0.0; width];
        Self {
            min: z.clone(),
            max: z.clone(),
            mean: z.clone(),
            std: z.clone(),
            count,
            quantiles: [z.clone(), z.clone(), z.clone(), z.clone(), z],
            camera,
        }
    }

    /// Dataset statistics from episode statistics, as LeRobot's `aggregate_stats`.
    pub fn aggregate(parts: &[FeatureStats]) -> Option<Self> {
        let first = parts.first()?;
        let width = first.mean.len();
        let total: u64 = parts.iter().map(|p| p.count).sum();
        let mut out = Self::empty(width, total, first.camera);
        if total == 0 {
            return Some(out);
        }
        let w = |p: &FeatureStats| p.count as f64 / total as f64;
        for d in 0..width {
            out.min[d] = parts.iter().map(|p| p.min[d]).fold(f64::INFINITY, f64::min);
            out.max[d] = parts.iter().map(|p| p.max[d]).fold(f64::NEG_INFINITY, f64::max);
            out.mean[d] = parts.iter().map(|p| w(p) * p.mean[d]).sum();
            let var: f64 =
                parts.iter().map(|p| w(p) * (p.std[d].powi(2) + (p.mean[d] - out.mean[d]).powi(2))).sum();
            out.std[d] = var.max(0.0).sqrt();
            for k in 0..QUANTILES.len() {
                out.quantiles[k][d] = parts.iter().map(|p| w(p) * p.quantiles[k][d]).sum();
            }
        }
        Some(out)
    }

    /// One statistic's values as LeRobot writes them: a list per dimension, or (3, 1, 1)
    /// nested lists for cameras.
    pub fn values_json(&self, values: &[f64]) -> Value {
        if self.camera { Value::Array(values.iter().map(|v| json!([[v]])).collect()) } else { json!(values) }
    }

    /// `{min, max, mean, std, count, q01, …}` as in `meta/stats.json`.
    pub fn to_json(&self) -> Value {
        let mut m = serde_json::Map::new();
        m.insert("min".into(), self.values_json(&self.min));
        m.insert("max".into(), self.values_json(&self.max));
        m.insert("mean".into(), self.values_json(&self.mean));
        m.insert("std".into(), self.values_json(&self.std));
        m.insert("count".into(), json!([self.count]));
        for (k, (_, key)) in QUANTILES.iter().enumerate() {
            m.insert((*key).into(), self.values_json(&self.quantiles[k]));
        }
        Value::Object(m)
    }

    /// The named statistic's values (`min`, `max`, `mean`, `std`, a quantile key).
    pub fn get(&self, stat: &str) -> Option<&[f64]> {
        match stat {
            "min" => Some(&self.min),
            "max" => Some(&self.max),
            "mean" => Some(&self.mean),
            "std" => Some(&self.std),
            q => QUANTILES.iter().position(|(_, k)| *k == q).map(|i| self.quantiles[i].as_slice()),
        }
    }
}

/// The frames LeRobot samples from an episode of `n` frames for camera statistics: k evenly
/// spaced indices, k = max(min(100, n), min(⌊n^0.75⌋, 10000)).
pub fn sample_indices(n: usize) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    let k = n.min(100).max(((n as f64).powf(0.75) as usize).min(10_000)).min(n);
    if k <= 1 {
        return vec![0];
    }
    let mut v: Vec<usize> =
        (0..k).map(|i| ((i as f64) * (n - 1) as f64 / (k - 1) as f64).round() as usize).collect();
    v.dedup();
    v
}

/// The statistic keys in LeRobot's column order (count after std).
pub const STAT_KEYS: [&str; 10] = ["min", "max", "mean", "std", "count", "q01", "q10", "q50", "q90", "q99"];
