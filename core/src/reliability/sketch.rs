//! Bounded, mergeable summaries of one hand's step differences over an episode, so that the
//! source-level reliability numbers (τ_jump, τ_jerk, the robot reference, the effective
//! supervision) can be re-derived for any set of kept episodes without reading frames.
//!
//! Differences are put on a fixed log grid of [`BINS_PER_OCTAVE`] bins per octave. Each
//! episode keeps, per hand, the histograms of Δp and of Δ²p (for the τ percentiles) and a
//! coarser joint histogram of (Δp, Δ²p, M) (for the effective supervision, which needs both
//! at once). A histogram that would need more than its cap of entries is coarsened by
//! powers of two (`level`), and counts are kept in a byte each, in units of 2^`shift` for
//! long episodes (rounded; < 0.4% off per bin), so a sketch's size does not grow with the
//! episode. Sketches merge by adding integer counts, so a merged result does not depend on
//! the order episodes were added or removed in; a coarse bin's count is read as spread
//! evenly over its log range.

/// Resolution of the finest grid.
pub const BINS_PER_OCTAVE: i32 = 16;
/// Smallest and largest representable difference: 2^-32 m and 2^8 m (values outside are
/// clamped into the first or last bin).
const MIN_EXP: i32 = -32;
const MAX_EXP: i32 = 8;
/// Number of bins of the finest grid.
pub const FINE_BINS: u16 = ((MAX_EXP - MIN_EXP) * BINS_PER_OCTAVE) as u16;
/// Most bins a Δp or Δ²p histogram keeps per episode and hand (3 bytes each).
pub const BIN_CAP: usize = 32;
/// Most cells the joint histogram keeps per episode and hand (6 bytes each).
pub const CELL_CAP: usize = 32;
/// Code of a difference that needs an absent neighbour (or is not finite).
pub const ABSENT: u16 = 0;
/// Code of an exact zero.
pub const ZERO: u16 = 1;
/// Codes of positive values start here (`FIRST + first fine bin of the coarse bin`).
const FIRST: u16 = 2;
/// Coarsest level: two coarse bins span the whole grid, so any histogram fits its cap.
pub const MAX_LEVEL: u8 = 9;

/// Steps of one episode and hand in one bin of a Δp or Δ²p histogram (count in units of
/// 2^shift). Packed to its 3 bytes: a million-episode table holds about 100M of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(C, packed)]
pub struct Bin {
    pub code: u16,
    pub count: u8,
}
const _: () = assert!(size_of::<Bin>() == 3);

/// Steps of one episode and hand sharing a (Δp bin, Δ²p bin) pair (counts in units of
/// 2^shift).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Cell {
    pub jump: u16,
    pub jerk: u16,
    pub steps: u8,
    /// Of those, steps whose validity mask M is 1.
    pub valid: u8,
}

/// How a histogram of one episode is binned and counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Scale {
    /// Values were binned 2^level fine bins at a time.
    pub level: u8,
    /// Counts are in units of 2^shift.
    pub shift: u8,
}

/// A histogram of one quantity (values never absent).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Histogram {
    pub scale: Scale,
    /// Sorted by code.
    pub bins: Vec<Bin>,
}

/// One hand of one episode.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepSketch {
    pub jump: Histogram,
    pub jerk: Histogram,
    /// Scale of the joint histogram.
    pub scale: Scale,
    /// Sorted by (jump, jerk).
    pub cells: Vec<Cell>,
}

fn fine_bin(x: f64) -> u16 {
    let b = (x.log2() * f64::from(BINS_PER_OCTAVE)).floor() - f64::from(MIN_EXP * BINS_PER_OCTAVE);
    b.clamp(0.0, f64::from(FINE_BINS - 1)) as u16
}

/// The code of a difference on the finest grid.
fn fine_code(x: Option<f64>) -> u16 {
    match x {
        Some(v) if v.is_finite() && v > 0.0 => FIRST + fine_bin(v),
        Some(0.0) => ZERO,
        _ => ABSENT,
    }
}

/// A fine code at `level`: the first fine bin of its coarse bin (the special codes stay).
fn at_level(code: u16, level: u8) -> u16 {
    if code < FIRST { code } else { FIRST + (((code - FIRST) >> level) << level) }
}

/// log2 of the lower edge of a positive code's bin, and the bin's width in log2 units.
fn log2_range(code: u16, level: u8) -> (f64, f64) {
    let lo = f64::from(i32::from(code - FIRST) + MIN_EXP * BINS_PER_OCTAVE) / f64::from(BINS_PER_OCTAVE);
    (lo, f64::from(1u32 << level) / f64::from(BINS_PER_OCTAVE))
}

/// Geometric centre of a code's bin at `level` (0 for [`ZERO`], `None` for [`ABSENT`]).
pub fn centre(code: u16, level: u8) -> Option<f64> {
    match code {
        ABSENT => None,
        ZERO => Some(0.0),
        _ => {
            let (lo, w) = log2_range(code, level);
            Some((lo + 0.5 * w).exp2())
        }
    }
}

/// Largest relative error of a percentile read from histograms of at most `level`: the
/// estimate and the exact value may sit at opposite ends of neighbouring bins.
pub fn relative_bound(level: u8) -> f64 {
    (2.0 * f64::from(1u32 << level) / f64::from(BINS_PER_OCTAVE)).exp2() - 1.0
}

/// Counts of `keys` into sorted entries of one byte each: the shift is the smallest that
/// fits the largest count, and counts round to the nearest unit (at least 1 when present).
fn counted<K: Ord + Copy>(keys: impl Iterator<Item = (K, bool)>) -> (u8, Vec<(K, u8, u8)>) {
    let mut map: std::collections::BTreeMap<K, (u32, u32)> = std::collections::BTreeMap::new();
    for (k, valid) in keys {
        let e = map.entry(k).or_default();
        e.0 += 1;
        e.1 += u32::from(valid);
    }
    let largest = map.values().map(|c| c.0).max().unwrap_or(0);
    let shift = (0..32u8).find(|s| (largest >> s) <= 255).unwrap_or(31);
    let unit =
        |n: u32| -> u8 { if n == 0 { 0 } else { ((n + ((1 << shift) >> 1)) >> shift).clamp(1, 255) as u8 } };
    (shift, map.into_iter().map(|(k, (n, v))| (k, unit(n), unit(v).min(unit(n)))).collect())
}

/// The finest level at which `keys_at(level)` has at most `cap` distinct entries.
fn level_for<K: Ord + Copy>(cap: usize, keys_at: impl Fn(u8) -> Vec<K>) -> u8 {
    (0..MAX_LEVEL)
        .find(|&l| {
            let mut k = keys_at(l);
            k.sort_unstable();
            k.dedup();
            k.len() <= cap
        })
        .unwrap_or(MAX_LEVEL)
}

impl Histogram {
    pub fn of(values: &[Option<f64>]) -> Self {
        let mut codes: Vec<u16> = values.iter().map(|v| fine_code(*v)).filter(|c| *c != ABSENT).collect();
        codes.sort_unstable();
        // Shifting keeps the order, so distinct codes at a level are runs of the sorted list.
        let distinct = |l: u8| {
            let mut n = 0;
            let mut last = None;
            for c in &codes {
                let k = at_level(*c, l);
                if last != Some(k) {
                    n += 1;
                    last = Some(k);
                }
            }
            n
        };
        let level = (0..MAX_LEVEL).find(|&l| distinct(l) <= BIN_CAP).unwrap_or(MAX_LEVEL);
        let (shift, counts) = counted(codes.iter().map(|c| (at_level(*c, level), false)));
        let bins = counts.into_iter().map(|(code, count, _)| Bin { code, count }).collect();
        Self { scale: Scale { level, shift }, bins }
    }
}

impl StepSketch {
    /// Sketch of one hand: Δp and Δ²p per step (`None` where a neighbour is absent) and M.
    pub fn of(jump_m: &[Option<f64>], jerk_m: &[Option<f64>], valid: &[bool]) -> Self {
        let steps = jump_m.len().min(jerk_m.len()).min(valid.len());
        let pairs: Vec<(u16, u16, bool)> = (0..steps)
            .filter(|&t| jump_m[t].is_some() || jerk_m[t].is_some())
            .map(|t| (fine_code(jump_m[t]), fine_code(jerk_m[t]), valid[t]))
            .collect();
        let level = level_for(CELL_CAP, |l| {
            pairs.iter().map(|(a, b, _)| (at_level(*a, l), at_level(*b, l))).collect()
        });
        let (shift, counts) =
            counted(pairs.iter().map(|(a, b, v)| ((at_level(*a, level), at_level(*b, level)), *v)));
        let cells = counts
            .into_iter()
            .map(|((jump, jerk), steps, valid)| Cell { jump, jerk, steps, valid })
            .collect();
        Self {
            jump: Histogram::of(jump_m),
            jerk: Histogram::of(jerk_m),
            scale: Scale { level, shift },
            cells,
        }
    }

    /// Bytes this sketch occupies in a statistics table.
    pub fn bytes(&self) -> usize {
        6 + 3 * (self.jump.bins.len() + self.jerk.bins.len()) + 6 * self.cells.len()
    }
}

/// Counts of many episodes merged (and un-merged) over a fixed set of keys known up front,
/// so adding or removing an episode is array arithmetic.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sum<K> {
    keys: KeySet<K>,
    counts: Vec<(u64, u64)>,
    /// Episodes contributing at each level.
    levels: [u64; MAX_LEVEL as usize + 1],
}

/// A key with a place in a dense table of every possible key, in key order, so a set of
/// keys is a bitmap over the places. Keys outside the grid (only a damaged table has them)
/// share the last place.
pub trait DenseKey: Ord + Copy {
    const SLOTS: usize;
    fn slot(&self) -> usize;
    /// The key at a place.
    fn at_slot(slot: usize) -> Self;
}

/// Codes a histogram can hold: the special ones and every fine bin.
const CODES: usize = FIRST as usize + FINE_BINS as usize;
const LEVELS: usize = MAX_LEVEL as usize + 1;

impl DenseKey for (u8, u16) {
    const SLOTS: usize = LEVELS * CODES;
    fn slot(&self) -> usize {
        (usize::from(self.0) * CODES + usize::from(self.1)).min(Self::SLOTS - 1)
    }
    fn at_slot(slot: usize) -> Self {
        ((slot / CODES) as u8, (slot % CODES) as u16)
    }
}

impl DenseKey for (u8, u16, u16) {
    const SLOTS: usize = LEVELS * CODES * CODES;
    fn slot(&self) -> usize {
        ((usize::from(self.0) * CODES + usize::from(self.1)) * CODES + usize::from(self.2))
            .min(Self::SLOTS - 1)
    }
    fn at_slot(slot: usize) -> Self {
        ((slot / (CODES * CODES)) as u8, (slot / CODES % CODES) as u16, (slot % CODES) as u16)
    }
}

/// A set of dense keys: per group of 32 places, one `u64` holding a bit per place (low
/// half) and the number of keys in the groups before it (high half), so a key's index
/// among the set's keys (in key order) is one load and a popcount. Groups come in pages of
/// [`PAGE`], and only pages some key falls in are kept: a source's sketches use a few
/// bands of the key space, so its set takes kilobytes, not the megabyte of the whole
/// joint-histogram space. A million episodes' entries are placed in one streaming pass.
#[derive(Clone, PartialEq)]
pub struct KeySet<K> {
    pages: Vec<Option<Box<[u64]>>>,
    len: usize,
    key: std::marker::PhantomData<K>,
}

/// Groups of 32 places per page of a [`KeySet`] (8 KB).
const PAGE: usize = 1024;

impl<K> std::fmt::Debug for KeySet<K> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "KeySet({} keys in {} bytes)", self.len, self.bytes())
    }
}

impl<K> Default for KeySet<K> {
    fn default() -> Self {
        Self { pages: Vec::new(), len: 0, key: std::marker::PhantomData }
    }
}

impl<K> KeySet<K> {
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Bytes the set holds: its kept pages and the page table.
    pub fn bytes(&self) -> usize {
        let kept = self.pages.iter().flatten().count();
        kept * PAGE * 8 + self.pages.len() * size_of::<Option<Box<[u64]>>>()
    }
}

impl<K: DenseKey> KeySet<K> {
    pub fn of(keys: impl Iterator<Item = K>) -> Self {
        let mut pages: Vec<Option<Box<[u64]>>> = vec![None; K::SLOTS.div_ceil(32 * PAGE)];
        keys.for_each(|k| {
            let slot = k.slot();
            let page = pages[slot / 32 / PAGE].get_or_insert_with(|| vec![0; PAGE].into_boxed_slice());
            page[slot / 32 % PAGE] |= 1 << (slot % 32);
        });
        let mut n = 0u64;
        for g in pages.iter_mut().flatten().flat_map(|page| page.iter_mut()) {
            let here = u64::from((*g as u32).count_ones());
            *g |= n << 32;
            n += here;
        }
        Self { pages, len: n as usize, key: std::marker::PhantomData }
    }

    /// The index of `key` among the set's keys; `None` when it is not in the set.
    #[inline]
    pub fn index(&self, key: K) -> Option<usize> {
        let slot = key.slot();
        let group = *self.pages.get(slot / 32 / PAGE)?.as_ref()?.get(slot / 32 % PAGE)?;
        let bit = 1u32 << (slot % 32);
        let bits = group as u32;
        (bits & bit != 0).then(|| ((group >> 32) as u32 + (bits & (bit - 1)).count_ones()) as usize)
    }

    /// The keys, in key order.
    pub fn keys(&self) -> impl Iterator<Item = K> + '_ {
        let pages = self.pages.iter().enumerate().filter_map(|(p, page)| Some((p, page.as_ref()?)));
        pages.flat_map(|(p, page)| {
            page.iter().enumerate().flat_map(move |(g, &group)| {
                let mut rest = group as u32;
                std::iter::from_fn(move || {
                    (rest != 0).then(|| {
                        let bit = rest.trailing_zeros() as usize;
                        rest &= rest - 1;
                        K::at_slot((p * PAGE + g) * 32 + bit)
                    })
                })
            })
        })
    }
}

impl<K: DenseKey> Sum<K> {
    /// An empty sum over the keys episodes may bring.
    pub fn over(keys: KeySet<K>) -> Self {
        Self { counts: vec![(0, 0); keys.len()], keys, levels: Default::default() }
    }

    /// Add or remove one episode's counts (`(key, count, second count)` in units of
    /// 2^shift), binned at `scale`; keys outside the sum's set are skipped.
    pub fn apply(&mut self, scale: Scale, entries: impl Iterator<Item = (K, u8, u8)>, add: bool) {
        let shift = u32::from(scale.shift.min(40));
        for (k, a, b) in entries {
            let Some(e) = self.keys.index(k).and_then(|i| self.counts.get_mut(i)) else { continue };
            let (a, b) = (u64::from(a) << shift, u64::from(b) << shift);
            *e = if add { (e.0 + a, e.1 + b) } else { (e.0.saturating_sub(a), e.1.saturating_sub(b)) };
        }
        let l = &mut self.levels[usize::from(scale.level.min(MAX_LEVEL))];
        *l = if add { *l + 1 } else { l.saturating_sub(1) };
    }

    /// The coarsest level among the contributing episodes.
    pub fn max_level(&self) -> u8 {
        self.levels.iter().rposition(|n| *n > 0).map_or(0, |l| l as u8)
    }

    /// The keys with their (first, second) counts, in key order.
    pub fn entries(&self) -> impl Iterator<Item = (K, (u64, u64))> + '_ {
        self.keys.keys().zip(self.counts.iter().copied()).filter(|(_, c)| c.0 > 0)
    }
}

/// A histogram merged over episodes: keys are (level, code).
pub type HistogramSum = Sum<(u8, u16)>;
/// A joint histogram merged over episodes: keys are (level, jump code, jerk code).
pub type CellSum = Sum<(u8, u16, u16)>;

/// Σ over valid steps of f(Δp, Δ²p) at the cell centres (`None` for absent), and the
/// number of valid steps; summed in key order, so the result is reproducible.
pub fn valid_sum(cells: &CellSum, f: impl Fn(Option<f64>, Option<f64>) -> f64) -> (f64, u64) {
    let mut sum = 0.0;
    let mut n = 0;
    for ((level, a, b), (_, v)) in cells.entries() {
        if v > 0 {
            sum += v as f64 * f(centre(a, level), centre(b, level));
            n += v;
        }
    }
    (sum, n)
}

/// The p-th percentile (0–100) of the values counted in merged histograms, each bin's count
/// spread evenly over its log range (zeros at 0); several histograms may be pooled, each
/// scaled by a factor (e.g. fps to turn m per step into m/s). NaN without values.
pub fn percentile(histograms: &[(&HistogramSum, f64)], p: f64) -> f64 {
    let entries =
        || histograms.iter().flat_map(|(h, scale)| h.entries().map(move |(k, (n, _))| (k, n, *scale)));
    let total: u64 = entries().map(|(_, n, _)| n).sum();
    if total == 0 {
        return f64::NAN;
    }
    let target = total as f64 * (p / 100.0).clamp(0.0, 1.0);
    let zeros: u64 = entries().filter(|((_, c), _, _)| *c == ZERO).map(|(_, n, _)| n).sum();
    if zeros as f64 >= target {
        return 0.0;
    }
    // Values ≤ 2^x, in log2 space.
    let below = |x: f64| -> f64 {
        let mut n = zeros as f64;
        for ((level, c), count, scale) in entries().filter(|((_, c), _, _)| *c >= FIRST) {
            let (lo, w) = log2_range(c, level);
            n += count as f64 * ((x - lo - scale.log2()) / w).clamp(0.0, 1.0);
        }
        n
    };
    let shifts = histograms.iter().map(|(_, s)| s.log2());
    let (mut lo, mut hi) = (
        f64::from(MIN_EXP) + shifts.clone().fold(f64::INFINITY, f64::min),
        f64::from(MAX_EXP) + shifts.fold(f64::NEG_INFINITY, f64::max),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A key set agrees with the sorted, deduplicated keys: `keys()` lists them, `index`
    /// is a key's position among them, and a key not in the set has none.
    fn check<K: DenseKey + std::fmt::Debug>(keys: Vec<K>, absent: &[K]) {
        let set = KeySet::of(keys.iter().copied());
        let mut want = keys;
        want.sort_unstable();
        want.dedup();
        assert_eq!(set.keys().collect::<Vec<_>>(), want);
        assert_eq!(set.len(), want.len());
        for (i, k) in want.iter().enumerate() {
            assert_eq!(set.index(*k), Some(i), "{k:?}");
            assert_eq!(K::at_slot(k.slot()), *k, "{k:?}");
        }
        absent.iter().for_each(|k| assert_eq!(set.index(*k), None, "{k:?}"));
    }

    #[test]
    fn a_key_set_indexes_its_keys_in_key_order() {
        let mut rng = acego_testkit::Rng(3);
        let mut next = |n: usize| rng.below(n);
        for size in [0, 1, 63, 64, 65, 500, 5000] {
            let bins: Vec<(u8, u16)> = (0..size).map(|_| (next(LEVELS) as u8, next(CODES) as u16)).collect();
            check(
                bins,
                &[(MAX_LEVEL, FIRST + FINE_BINS - 1)].into_iter().filter(|_| size == 0).collect::<Vec<_>>(),
            );
            let cells: Vec<(u8, u16, u16)> =
                (0..size).map(|_| (next(LEVELS) as u8, next(CODES) as u16, next(CODES) as u16)).collect();
            check(cells, &[]);
        }
        // Only the pages keys fall in are kept: a band of a source's cells, not the space.
        let band = KeySet::of((0..2000u16).map(|i| (0u8, 100 + i / 40, 200 + i % 40)));
        assert_eq!(band.len(), 2000);
        assert!(band.bytes() <= 4 * PAGE * 8 + 2048, "{} bytes", band.bytes());
        // Keys in the first and last groups and on group edges.
        check(
            vec![(0u8, 0u16), (0, 31), (0, 32), (0, 63), (0, 64), (MAX_LEVEL, FIRST + FINE_BINS - 1)],
            &[(0, 1), (0, 65)],
        );
    }
}
