//! A bounded, mergeable summary of one hand's step differences over an episode, so that the
//! source-level reliability numbers (τ_jump, τ_jerk, the robot reference, the effective
//! supervision) can be re-derived for any set of kept episodes without reading frames.
//!
//! Each step's (Δp, Δ²p) pair is put on a fixed log grid of [`BINS_PER_OCTAVE`] bins per
//! octave. An episode keeps at most [`CELL_CAP`] cells: when its pairs spread over more, the
//! grid is coarsened by powers of two (`level`) and each value is recorded at the centre of
//! its coarse bin. Sketches of different episodes merge by adding counts, and the merged
//! counts are integers, so the result does not depend on the order episodes were added or
//! removed in. A percentile read from the merged counts lies within [`relative_bound`] of the
//! exact one for the coarsest level that contributed.

use std::collections::BTreeMap;

/// Resolution of the finest grid.
pub const BINS_PER_OCTAVE: i32 = 16;
/// Smallest and largest representable difference: 2^-32 m and 2^8 m (values outside are
/// clamped into the first or last bin).
const MIN_EXP: i32 = -32;
const MAX_EXP: i32 = 8;
/// Number of bins of the finest grid.
pub const FINE_BINS: u16 = ((MAX_EXP - MIN_EXP) * BINS_PER_OCTAVE) as u16;
/// Most cells an episode keeps per hand (each 8 bytes).
pub const CELL_CAP: usize = 48;
/// Code of a difference that needs an absent neighbour (or is not finite).
pub const ABSENT: u16 = 0;
/// Code of an exact zero.
pub const ZERO: u16 = 1;
/// Codes of positive values start here (`FIRST + fine bin`).
const FIRST: u16 = 2;
/// Coarsest level: two coarse bins span the whole grid, so any episode fits the cap.
const MAX_LEVEL: u8 = 9;

/// Steps of one episode and hand sharing a (Δp code, Δ²p code) pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Cell {
    pub jump: u16,
    pub jerk: u16,
    /// Steps with this pair.
    pub steps: u16,
    /// Of those, steps whose validity mask M is 1.
    pub valid: u16,
}

/// One hand of one episode.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepSketch {
    /// Coarsening level: values were binned 2^level fine bins at a time.
    pub level: u8,
    /// Sorted by (jump, jerk); a pair may repeat when its count exceeds u16.
    pub cells: Vec<Cell>,
}

fn fine_bin(x: f64) -> u16 {
    let b = (x.log2() * f64::from(BINS_PER_OCTAVE)).floor() - f64::from(MIN_EXP * BINS_PER_OCTAVE);
    b.clamp(0.0, f64::from(FINE_BINS - 1)) as u16
}

/// The code of a difference at `level`: the centre fine bin of its coarse bin.
fn code(x: Option<f64>, level: u8) -> u16 {
    match x {
        Some(v) if v.is_finite() && v > 0.0 => {
            let b = fine_bin(v);
            let coarse = (b >> level) << level;
            FIRST + (coarse + ((1u16 << level) >> 1)).min(FINE_BINS - 1)
        }
        Some(0.0) => ZERO,
        _ => ABSENT,
    }
}

/// log2 of the lower edge of a positive code's fine bin.
fn log2_low(code: u16) -> f64 {
    f64::from(i32::from(code - FIRST) + MIN_EXP * BINS_PER_OCTAVE) / f64::from(BINS_PER_OCTAVE)
}

/// Geometric centre of a code's fine bin (0 for [`ZERO`]).
pub fn centre(code: u16) -> f64 {
    if code < FIRST { 0.0 } else { (log2_low(code) + 0.5 / f64::from(BINS_PER_OCTAVE)).exp2() }
}

/// Largest relative error of a percentile read from sketches of at most `level`: two coarse
/// bins (the estimate and the exact value may sit in neighbouring bins).
pub fn relative_bound(level: u8) -> f64 {
    (2.0 * f64::from(1u32 << level) / f64::from(BINS_PER_OCTAVE)).exp2() - 1.0
}

impl StepSketch {
    /// Sketch of one hand: Δp and Δ²p per step (`None` where a neighbour is absent) and M.
    pub fn of(jump_m: &[Option<f64>], jerk_m: &[Option<f64>], valid: &[bool]) -> Self {
        let steps = jump_m.len().min(jerk_m.len()).min(valid.len());
        for level in 0..=MAX_LEVEL {
            let mut map: BTreeMap<(u16, u16), (u32, u32)> = BTreeMap::new();
            for t in 0..steps {
                if jump_m[t].is_none() && jerk_m[t].is_none() {
                    continue;
                }
                let e = map.entry((code(jump_m[t], level), code(jerk_m[t], level))).or_default();
                e.0 += 1;
                e.1 += u32::from(valid[t]);
            }
            if map.len() <= CELL_CAP || level == MAX_LEVEL {
                let mut cells = Vec::with_capacity(map.len());
                for ((jump, jerk), (mut n, mut v)) in map {
                    // Counts past u16 continue in another cell with the same pair.
                    while n > 0 {
                        let (a, b) = (n.min(u32::from(u16::MAX)), v.min(u32::from(u16::MAX)));
                        cells.push(Cell { jump, jerk, steps: a as u16, valid: b as u16 });
                        (n, v) = (n - a, v - b);
                    }
                }
                return Self { level, cells };
            }
        }
        Self::default()
    }

    /// Bytes this sketch occupies in a statistics table.
    pub fn bytes(&self) -> usize {
        1 + 8 * self.cells.len()
    }
}

/// Sketches of many episodes merged (and un-merged) by counts, over a fixed set of
/// (jump code, jerk code) pairs known up front, so adding or removing an episode is array
/// arithmetic: cells are mapped to pair indices once ([`SketchSum::index`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SketchSum {
    /// The pairs, sorted.
    keys: Vec<(u16, u16)>,
    /// Per pair: (steps, valid steps).
    counts: Vec<(u64, u64)>,
    /// Episodes contributing at each level.
    levels: [u64; MAX_LEVEL as usize + 1],
}

impl SketchSum {
    /// An empty sum over every pair the given cells use.
    pub fn over<'a>(cells: impl IntoIterator<Item = &'a Cell>) -> Self {
        let mut keys: Vec<(u16, u16)> = cells.into_iter().map(|c| (c.jump, c.jerk)).collect();
        keys.sort_unstable();
        keys.dedup();
        Self { counts: vec![(0, 0); keys.len()], keys, levels: Default::default() }
    }

    /// The index of a cell's pair (the cell must be among those given to [`over`](Self::over)).
    pub fn index(&self, c: &Cell) -> u32 {
        self.keys.binary_search(&(c.jump, c.jerk)).unwrap_or(0) as u32
    }

    /// Add (`sign` = true) or remove an episode's cells, given their pair indices.
    pub fn apply(&mut self, level: u8, cells: &[Cell], index: &[u32], add: bool) {
        for (c, &k) in cells.iter().zip(index) {
            let Some(e) = self.counts.get_mut(k as usize) else { continue };
            if add {
                e.0 += u64::from(c.steps);
                e.1 += u64::from(c.valid);
            } else {
                e.0 = e.0.saturating_sub(u64::from(c.steps));
                e.1 = e.1.saturating_sub(u64::from(c.valid));
            }
        }
        let l = &mut self.levels[usize::from(level.min(MAX_LEVEL))];
        *l = if add { *l + 1 } else { l.saturating_sub(1) };
    }

    /// The coarsest level among the contributing episodes.
    pub fn max_level(&self) -> u8 {
        self.levels.iter().rposition(|n| *n > 0).map_or(0, |l| l as u8)
    }

    /// Steps per code of Δp (`jerk = false`) or Δ²p, absent ones left out, ascending.
    pub fn marginal(&self, jerk: bool) -> Vec<(u16, u64)> {
        let mut m: BTreeMap<u16, u64> = BTreeMap::new();
        for ((a, b), (n, _)) in self.keys.iter().zip(&self.counts) {
            let c = if jerk { *b } else { *a };
            if c != ABSENT && *n > 0 {
                *m.entry(c).or_default() += n;
            }
        }
        m.into_iter().collect()
    }

    /// Σ over valid steps of f(Δp, Δ²p) at the cell centres (`None` for absent), and the
    /// number of valid steps; summed in pair order, so the result is reproducible.
    pub fn valid_sum(&self, f: impl Fn(Option<f64>, Option<f64>) -> f64) -> (f64, u64) {
        let value = |c: u16| (c != ABSENT).then(|| centre(c));
        let mut sum = 0.0;
        let mut n = 0;
        for ((a, b), (_, v)) in self.keys.iter().zip(&self.counts) {
            if *v > 0 {
                sum += *v as f64 * f(value(*a), value(*b));
                n += v;
            }
        }
        (sum, n)
    }
}

/// The p-th percentile (0–100) of values given as counts per code, each fine bin's count
/// spread evenly over its log range (zeros at 0); several marginals may be pooled, each
/// scaled by a factor (e.g. fps to turn m per step into m/s). NaN without values.
pub fn percentile(marginals: &[(&[(u16, u64)], f64)], p: f64) -> f64 {
    let total: u64 = marginals.iter().flat_map(|(m, _)| m.iter()).map(|(_, n)| n).sum();
    if total == 0 {
        return f64::NAN;
    }
    let target = total as f64 * (p / 100.0).clamp(0.0, 1.0);
    let zeros: u64 =
        marginals.iter().flat_map(|(m, _)| m.iter()).filter(|(c, _)| *c == ZERO).map(|(_, n)| n).sum();
    if zeros as f64 >= target {
        return 0.0;
    }
    let width = 1.0 / f64::from(BINS_PER_OCTAVE);
    // Values ≤ 2^x, in log2 space.
    let below = |x: f64| -> f64 {
        let mut n = zeros as f64;
        for (m, scale) in marginals {
            let shift = scale.log2();
            for (c, count) in m.iter().filter(|(c, _)| *c >= FIRST) {
                let lo = log2_low(*c) + shift;
                n += *count as f64 * ((x - lo) / width).clamp(0.0, 1.0);
            }
        }
        n
    };
    let shifts = marginals.iter().map(|(_, s)| s.log2());
    let (mut lo, mut hi) = (
        f64::from(MIN_EXP) + shifts.clone().fold(f64::INFINITY, f64::min),
        f64::from(MAX_EXP) + shifts.fold(f64::NEG_INFINITY, f64::max) + width,
    );
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if below(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi.exp2()
}
