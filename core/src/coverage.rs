//! Workspace coverage (SPEC §10): end-effector positions on the horizontal plane (camera
//! x–z) and the area of their convex hull.

use std::ops::Range;

/// The order the hull needs its points in: by x, then y.
pub fn point_order(a: &[f64; 2], b: &[f64; 2]) -> std::cmp::Ordering {
    a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1]))
}

/// Convex hull (Andrew's monotone chain), counter-clockwise from the first point in
/// [`point_order`], without collinear points. Non-finite points are ignored.
pub fn convex_hull(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p: Vec<[f64; 2]> =
        points.iter().copied().filter(|q| q[0].is_finite() && q[1].is_finite()).collect();
    p.sort_by(point_order);
    let (mut lower, mut upper) = (Vec::new(), Vec::new());
    chain(p.iter().map(|q| (*q, ())), &mut lower);
    chain(p.iter().rev().map(|q| (*q, ())), &mut upper);
    counter_clockwise(&lower, &upper).map(|q| q.0).collect()
}

/// A hull's vertices counter-clockwise from its two chains (the upper one from the last
/// point back to the first).
fn counter_clockwise<'a, P>(lower: &'a [P], upper: &'a [P]) -> impl Iterator<Item = &'a P> {
    let (lower, upper) = if lower.len() < 2 {
        (lower, &[][..])
    } else {
        (&lower[..lower.len() - 1], &upper[..upper.len() - 1])
    };
    lower.iter().chain(upper)
}

/// A point the monotone chain can take.
trait Point: Copy + PartialEq {
    fn xy(self) -> [f64; 2];
}

impl Point for [f64; 2] {
    fn xy(self) -> [f64; 2] {
        self
    }
}

impl Point for [f32; 2] {
    fn xy(self) -> [f64; 2] {
        self.map(f64::from)
    }
}

/// Rows per block of [`LiveCoverage`]: a block's kept rows are the bits of a `u64`.
const BLOCK_ROWS: usize = 64;

/// Joins into one block between two refreshes that grow its hull in place.
const GROWS: u8 = 4;

/// Joins between two refreshes that grow the nodes above their block at once; later ones
/// leave the nodes above to the refresh, which merges each parent once for all its children.
const CLIMBS: usize = 8192;

/// A hull as its two monotone chains, each in [`point_order`]: the lower one and the upper
/// one, both from the first point to the last. A point on a chain of a union lies on that
/// chain of the part it comes from, so the chains of a union are the chains of its parts'
/// chains merged: no sort, and nothing but the parts' vertices is read.
#[derive(Debug, Clone, Default, PartialEq)]
struct Chains {
    lower: Vec<[f32; 2]>,
    upper: Vec<[f32; 2]>,
}

impl Chains {
    /// Whether every finite point of `points` is inside the hull or on its boundary, so
    /// that adding them leaves the hull as it is (the orientation test of [`chain`]); a
    /// hull of fewer than three vertices holds nothing.
    fn holds(&self, points: &[[f32; 2]]) -> bool {
        if self.lower.len() + self.upper.len() < 5 {
            return false;
        }
        // Counter-clockwise: the lower chain left to right, the upper one right to left.
        let edges =
            self.lower.windows(2).map(|w| (w[0], w[1])).chain(self.upper.windows(2).map(|w| (w[1], w[0])));
        let left_of_all = |p: [f64; 2]| {
            edges.clone().all(|(o, a)| {
                let (o, a) = (o.xy(), a.xy());
                (a[0] - o[0]) * (p[1] - o[1]) - (a[1] - o[1]) * (p[0] - o[0]) >= 0.0
            })
        };
        points.iter().filter(|q| q.iter().all(|v| v.is_finite())).all(|q| left_of_all(q.xy()))
    }

    /// Grow the hull by `points` (finite, in [`point_order`], −0 as +0) in place; returns
    /// those of them that are its vertices now (the only points by which a hull over it
    /// can grow in turn). Each point is put on a chain it lies outside of, found by binary
    /// search, and takes off the vertices it hides: a join costs a few vertices, not the hull.
    fn grow(&mut self, points: &[[f32; 2]]) -> Vec<[f32; 2]> {
        for p in points {
            insert(&mut self.lower, *p, false);
            insert(&mut self.upper, *p, true);
        }
        let on = |c: &[[f32; 2]], p: &[f32; 2]| c.binary_search_by(|q| order(q, p)).is_ok();
        points.iter().filter(|p| on(&self.lower, p) || on(&self.upper, p)).copied().collect()
    }
}

/// Whether `y` stays on a chain between `x` and `z` (in [`point_order`]): the orientation
/// test of [`chain`], with its arguments in the order [`chain`] gives them (the upper chain
/// is walked from its last point back), so that both decide alike.
fn keeps(x: [f32; 2], y: [f32; 2], z: [f32; 2], upper: bool) -> bool {
    let (o, a, b) = if upper { (z.xy(), y.xy(), x.xy()) } else { (x.xy(), y.xy(), z.xy()) };
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]) > 0.0
}

/// Put `p` on the monotone chain `c` (in [`point_order`]) when it lies outside it, taking
/// off the vertices on either side that it leaves short of a strict turn.
fn insert(c: &mut Vec<[f32; 2]>, p: [f32; 2], upper: bool) {
    let Err(i) = c.binary_search_by(|q| order(q, &p)) else { return };
    if i > 0 && i < c.len() && !keeps(c[i - 1], p, c[i], upper) {
        return;
    }
    let mut from = i;
    while from >= 2 && !keeps(c[from - 2], c[from - 1], p, upper) {
        from -= 1;
    }
    let mut to = i;
    while to + 1 < c.len() && !keeps(p, c[to], c[to + 1], upper) {
        to += 1;
    }
    c.splice(from..to, [p]);
}

/// One chain side of every block: the points on that chain of each row's own hull (the
/// only points that can be on that chain of any set of its rows), in [`point_order`],
/// block after block, with each point's row within its block; block `b`'s are at
/// `starts[b]..starts[b + 1]`. A point is kept as its index in the points it was built
/// from (4 bytes, not 8: at a million rows the points themselves took ~0.2 GB here).
#[derive(Debug, Clone, Default, PartialEq)]
struct Side {
    at: Vec<u32>,
    row: Vec<u8>,
    starts: Vec<u32>,
}

/// A point of a row's own chain: where it is, its index in the points, its row in the block.
type Tagged = ([f32; 2], (u32, u8));

impl Side {
    /// Append the next block's points, sorted.
    fn close(&mut self, block: &mut [Tagged]) {
        block.sort_unstable_by(|a, b| order(&a.0, &b.0).then(a.1.1.cmp(&b.1.1)));
        self.at.extend(block.iter().map(|p| p.1.0));
        self.row.extend(block.iter().map(|p| p.1.1));
        self.starts.push(self.at.len() as u32);
    }

    /// The chain of block `b`'s kept rows (`mask`) into `out`: its points gathered without a
    /// branch per point into `kept` first.
    fn chain(
        &self,
        b: usize,
        mask: u64,
        upper: bool,
        points: &[[f32; 2]],
        kept: &mut Vec<([f32; 2], u8)>,
        out: &mut Vec<([f32; 2], u8)>,
    ) {
        let (from, to) = (self.starts[b] as usize, self.starts[b + 1] as usize);
        kept.clear();
        kept.resize(to - from, ([0.0; 2], 0));
        let mut n = 0;
        for (at, row) in self.at[from..to].iter().zip(&self.row[from..to]) {
            kept[n] = (points[*at as usize].map(|v| v + 0.0), *row);
            n += (mask >> row & 1) as usize;
        }
        kept.truncate(n);
        if upper { chain(kept.iter().rev().copied(), out) } else { chain(kept.iter().copied(), out) }
    }
}

/// The coverage hull of the kept rows of a set, kept up to date as rows are kept and
/// dropped. Rows are grouped in blocks of [`BLOCK_ROWS`]; a block's points are sorted once,
/// so its hull is one filtered pass; the blocks are the leaves of a binary tree whose
/// nodes hold the hull of their leaves, so a change re-merges only the nodes above the
/// blocks it touched, up to the first that stays the same. A row leaving that holds none
/// of its block's vertices changes nothing. The result is the hull a fresh computation
/// gives wherever the orientation test is exact.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct LiveCoverage {
    lower: Side,
    upper: Side,
    /// Per block: its kept rows, and the kept rows holding a vertex of its hull.
    kept: Vec<u64>,
    holders: Vec<u64>,
    /// Blocks whose hull may have changed since the last refresh, as a list and a bitmap.
    dirty: Vec<u32>,
    dirty_blocks: Vec<u64>,
    /// Per block, the joins that grew it in place since the last refresh (past
    /// [`GROWS`], a join makes the block dirty: many joins cost one walk of its points, not
    /// a growth each); the joins that grew the nodes above at once, and the grown blocks'
    /// nodes whose parents wait for the refresh (past [`CLIMBS`] joins, one merge of a
    /// parent serves all its grown children).
    grows: Vec<u8>,
    climbs: usize,
    climb_limit: usize,
    grown: Vec<usize>,
    /// The tree, heap order (node 1 the root, node `width + b` block `b`'s hull).
    nodes: Vec<Chains>,
    width: usize,
}

impl LiveCoverage {
    /// No row kept yet; row `k`'s points are `points[span(k)]`, for `rows` rows. Later
    /// refreshes read the same `points`.
    pub(crate) fn new(rows: usize, points: &[[f32; 2]], span: impl Fn(usize) -> Range<usize>) -> Self {
        let blocks = rows.div_ceil(BLOCK_ROWS);
        // Room for every point once, so that the sides never grow by copying (their outgrown
        // copies would stay resident in the heap of the thread that built them); a side keeps
        // at most all of a row's points.
        let most: usize = (0..rows).map(|k| span(k).len()).sum();
        let side = || {
            let mut starts = Vec::with_capacity(blocks + 1);
            starts.push(0);
            Side { at: Vec::with_capacity(most), row: Vec::with_capacity(most), starts }
        };
        let mut out = Self { lower: side(), upper: side(), ..Default::default() };
        let (mut lower, mut upper, mut row, mut scratch) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for b in 0..blocks {
            lower.clear();
            upper.clear();
            for k in b * BLOCK_ROWS..rows.min((b + 1) * BLOCK_ROWS) {
                let tag = (k - b * BLOCK_ROWS) as u8;
                row.clear();
                // −0 becomes +0, so that point order and equality agree (`replace` looks
                // points up by order).
                let span = span(k);
                let at = span.start as u32..span.end as u32;
                let finite = points[span].iter().zip(at).filter(|(q, _)| q.iter().all(|v| v.is_finite()));
                row.extend(finite.map(|(q, at)| (q.map(|v| v + 0.0), (at, tag))));
                row.sort_unstable_by(|a, b| order(&a.0, &b.0));
                chain(row.iter().copied(), &mut scratch);
                lower.extend_from_slice(&scratch);
                chain(row.iter().rev().copied(), &mut scratch);
                upper.extend_from_slice(&scratch);
            }
            out.lower.close(&mut lower);
            out.upper.close(&mut upper);
        }
        out.kept = vec![0; blocks];
        out.holders = vec![0; blocks];
        out.dirty_blocks = vec![0; blocks.div_ceil(64)];
        out.grows = vec![0; blocks];
        out.climb_limit = CLIMBS;
        out.width = blocks.next_power_of_two();
        out.nodes = vec![Chains::default(); 2 * out.width];
        out
    }

    /// Row `k` (whose points are `points`, as given to [`new`](Self::new)) is kept now, or
    /// not. A row joining a block whose hull is current and already holds its points, or a
    /// row leaving that holds none of the block's vertices, leaves the block's hull as it is;
    /// a row joining outside a current hull grows it in place.
    pub(crate) fn set(&mut self, k: usize, kept: bool, points: &[[f32; 2]]) {
        let (b, bit) = (k / BLOCK_ROWS, 1u64 << (k % BLOCK_ROWS));
        let Some(mask) = self.kept.get_mut(b) else { return };
        let (word, flag) = (b / 64, 1u64 << (b % 64));
        if self.dirty_blocks[word] & flag != 0 {
            *mask = if kept { *mask | bit } else { *mask & !bit };
            return;
        }
        let changes = if kept {
            let grows = *mask != 0 && self.grows[b] < GROWS;
            *mask |= bit;
            if !grows {
                !self.nodes[self.width + b].holds(points)
            } else {
                self.grows[b] += 1;
                self.grow(b, bit, points);
                false
            }
        } else {
            *mask &= !bit;
            self.holders[b] & bit != 0
        };
        if changes {
            self.dirty_blocks[word] |= flag;
            self.dirty.push(b as u32);
        }
    }

    /// Row `bit` of block `b` joins with `points`: the block's hull grows by them in place,
    /// then each node above by the points that became vertices below it, up to the first
    /// that none of them moves (or the refresh merges its parent). A node grown while a
    /// dirty block waits stays the hull of its children as they are, so the refresh's
    /// comparisons with it hold.
    fn grow(&mut self, b: usize, bit: u64, points: &[[f32; 2]]) {
        let mut row: Vec<[f32; 2]> =
            points.iter().filter(|q| q.iter().all(|v| v.is_finite())).map(|q| q.map(|v| v + 0.0)).collect();
        row.sort_unstable_by(order);
        row.dedup();
        let mut n = self.width + b;
        let mut gained = self.nodes[n].grow(&row);
        if gained.is_empty() {
            return;
        }
        // A superset of the holders: a row whose points the join covered only makes its
        // leaving walk the block's points.
        self.holders[b] |= bit;
        if self.climbs >= self.climb_limit {
            if n > 1 {
                self.grown.push(n);
            }
            return;
        }
        self.climbs += 1;
        while n > 1 && !gained.is_empty() {
            n /= 2;
            gained = self.nodes[n].grow(&gained);
        }
    }

    /// Bring the hull up to the rows kept now (`points` as given to [`new`](Self::new)).
    pub(crate) fn refresh(&mut self, points: &[[f32; 2]]) {
        // The joins since the last refresh grew the tree in place: each limit starts again.
        self.grows.iter_mut().for_each(|g| *g = 0);
        self.climbs = 0;
        if self.dirty.is_empty() && self.grown.is_empty() {
            return;
        }
        let mut dirty = std::mem::take(&mut self.dirty);
        dirty.sort_unstable();
        dirty.dedup();
        let (mut kept, mut scratch) = (Vec::new(), Vec::new());
        // Nodes whose new chains may change their parent's, in node order.
        let mut changed: Vec<usize> = Vec::with_capacity(dirty.len());
        for &b in &dirty {
            let b = b as usize;
            let mask = self.kept[b];
            self.lower.chain(b, mask, false, points, &mut kept, &mut scratch);
            let mut holders = scratch.iter().fold(0u64, |m, p| m | 1 << p.1);
            let lower: Vec<[f32; 2]> = scratch.iter().map(|p| p.0).collect();
            self.upper.chain(b, mask, true, points, &mut kept, &mut scratch);
            holders |= scratch.iter().fold(0u64, |m, p| m | 1 << p.1);
            let upper: Vec<[f32; 2]> = scratch.iter().rev().map(|p| p.0).collect();
            self.holders[b] = holders;
            self.replace(self.width + b, Chains { lower, upper }, &mut changed);
        }
        self.dirty_blocks.iter_mut().for_each(|w| *w = 0);
        changed.append(&mut self.grown);
        changed.sort_unstable();
        changed.dedup();
        self.dirty = dirty;
        self.dirty.clear();
        let (mut merged, mut lower, mut upper) = (Vec::new(), Vec::new(), Vec::new());
        while !changed.is_empty() {
            let mut parents: Vec<usize> = changed.iter().map(|n| n / 2).collect();
            parents.dedup();
            changed.clear();
            for n in parents {
                let (left, right) = (&self.nodes[2 * n], &self.nodes[2 * n + 1]);
                merge(&left.lower, &right.lower, &mut merged);
                chain(merged.iter().map(|p| (*p, ())), &mut lower);
                merge(&left.upper, &right.upper, &mut merged);
                chain(merged.iter().rev().map(|p| (*p, ())), &mut upper);
                let new = Chains {
                    lower: lower.iter().map(|p| p.0).collect(),
                    upper: upper.iter().rev().map(|p| p.0).collect(),
                };
                self.replace(n, new, &mut changed);
            }
        }
    }

    /// Node `n`'s chains are `new` now; `n` joins `changed` when its parent's may change
    /// with them. They cannot when none of the points `n` lost is a vertex of the parent
    /// and every point it gained is inside the parent's hull or on it: the parent keeps
    /// every vertex, and gains no point outside. A change then climbs only as far as it shows.
    fn replace(&mut self, n: usize, new: Chains, changed: &mut Vec<usize>) {
        if self.nodes[n] == new {
            return;
        }
        if n > 1 {
            let (old, parent) = (&self.nodes[n], &self.nodes[n / 2]);
            let is_vertex = |p: &[f32; 2]| {
                [&parent.lower, &parent.upper].iter().any(|c| c.binary_search_by(|q| order(q, p)).is_ok())
            };
            let moves_parent = parent.lower.is_empty()
                || [(&old.lower, &new.lower), (&old.upper, &new.upper)].iter().any(|(old, new)| {
                    difference(old, new).any(&is_vertex)
                        || difference(new, old).any(|p| !parent.holds(std::slice::from_ref(p)))
                });
            if moves_parent {
                changed.push(n);
            }
        }
        self.nodes[n] = new;
    }

    /// The hull of the kept rows' points, counter-clockwise from the first in
    /// [`point_order`] (as [`convex_hull`] gives it).
    pub(crate) fn vertices(&self) -> Vec<[f64; 2]> {
        let Some(root) = self.nodes.get(1) else { return Vec::new() };
        let upper: Vec<[f32; 2]> = root.upper.iter().rev().copied().collect();
        counter_clockwise(&root.lower, &upper).map(|p| p.xy()).collect()
    }
}

/// [`point_order`] of f32 points (the same order: widening keeps it).
fn order(a: &[f32; 2], b: &[f32; 2]) -> std::cmp::Ordering {
    a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1]))
}

/// The points of `a` that are not in `b`, both runs of distinct points in [`point_order`].
fn difference<'a>(a: &'a [[f32; 2]], b: &'a [[f32; 2]]) -> impl Iterator<Item = &'a [f32; 2]> {
    let mut j = 0;
    a.iter().filter(move |p| {
        while j < b.len() && order(&b[j], p).is_lt() {
            j += 1;
        }
        !(j < b.len() && b[j] == **p)
    })
}

/// Two runs in [`point_order`] merged into `out`.
fn merge(a: &[[f32; 2]], b: &[[f32; 2]], out: &mut Vec<[f32; 2]>) {
    out.clear();
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        if order(&b[j], &a[i]).is_lt() {
            out.push(b[j]);
            j += 1;
        } else {
            out.push(a[i]);
            i += 1;
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
}

/// One monotone chain (the lower one for points in [`point_order`], the upper one for them
/// reversed) into `out`, both ends included; equal points count once (the first's tag).
fn chain<P: Point, T: Copy>(points: impl Iterator<Item = (P, T)>, out: &mut Vec<(P, T)>) {
    out.clear();
    for q in points {
        if out.last().is_some_and(|p| p.0 == q.0) {
            continue;
        }
        let b = q.0.xy();
        while let [.., o, a] = out.as_slice() {
            let (o, a) = (o.0.xy(), a.0.xy());
            if (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]) > 0.0 {
                break;
            }
            out.pop();
        }
        out.push(q);
    }
}

/// Area of a simple polygon (shoelace), in the square of the points' unit.
pub fn polygon_area(poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    if n < 3 {
        return 0.0;
    }
    (0..n).map(|i| poly[i][0] * poly[(i + 1) % n][1] - poly[(i + 1) % n][0] * poly[i][1]).sum::<f64>().abs()
        / 2.0
}

/// Streams points into a hull without keeping them all: per batch (an episode) only the
/// hull survives, and the hull of hulls is the hull of all points, so the area is exact.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HullAccumulator {
    hull: Vec<[f64; 2]>,
}

impl HullAccumulator {
    pub fn add(&mut self, points: &[[f64; 2]]) {
        let mut all = std::mem::take(&mut self.hull);
        all.extend_from_slice(points);
        self.hull = convex_hull(&all);
    }

    pub fn hull(&self) -> &[[f64; 2]] {
        &self.hull
    }

    pub fn area(&self) -> f64 {
        polygon_area(&self.hull)
    }
}

/// The convex hull of `points` with at most `cap` vertices: while it has more, the vertex
/// spanning the smallest triangle with its neighbours is dropped (an inner approximation,
/// exact whenever the hull has at most `cap` vertices).
pub fn bounded_hull(points: &[[f64; 2]], cap: usize) -> Vec<[f64; 2]> {
    let mut hull = convex_hull(points);
    let cap = cap.max(3);
    while hull.len() > cap {
        let n = hull.len();
        let area = |i: usize| {
            let (a, b, c) = (hull[(i + n - 1) % n], hull[i], hull[(i + 1) % n]);
            ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs()
        };
        let smallest = (0..n).min_by(|&i, &j| area(i).total_cmp(&area(j))).unwrap_or(0);
        hull.remove(smallest);
    }
    hull
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rng(seed: u64) -> impl FnMut() -> f64 {
        let mut rng = acego_testkit::Rng(seed);
        move || rng.unit()
    }

    /// Twice the signed area of (o, a, b): exact for the small integers used here.
    fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    }

    /// Checked from the definition, not from another hull algorithm: the vertices are
    /// distinct input points, start at the first in point order, turn strictly left, and
    /// leave every point on their left or on their edges; a set on one line gives its ends.
    fn assert_is_hull(points: &[[f64; 2]], hull: &[[f64; 2]]) {
        let mut sorted = points.to_vec();
        sorted.sort_by(point_order);
        sorted.dedup();
        let (first, last) = (sorted[0], sorted[sorted.len() - 1]);
        let collinear = sorted.iter().all(|p| cross(first, last, *p) == 0.0);
        if collinear {
            let want = if first == last { vec![first] } else { vec![first, last] };
            assert_eq!(hull, want, "collinear {sorted:?}");
            return;
        }
        assert_eq!(hull[0], first);
        let n = hull.len();
        for i in 0..n {
            let (a, b, c) = (hull[i], hull[(i + 1) % n], hull[(i + 2) % n]);
            assert!(sorted.contains(&a), "{a:?} is not an input point");
            assert!(cross(a, b, c) > 0.0, "no strict left turn at {b:?}");
            for p in &sorted {
                assert!(cross(a, b, *p) >= 0.0, "{p:?} is right of the edge {a:?} → {b:?}");
            }
        }
    }

    fn grid_points(n: usize, side: f64, rng: &mut impl FnMut() -> f64) -> Vec<[f64; 2]> {
        (0..n).map(|_| [(rng() * side).floor(), (rng() * side).floor()]).collect()
    }

    #[test]
    fn the_hull_meets_its_definition() {
        let mut rng = rng(5);
        for round in 0..400 {
            let side = [2.0, 5.0, 1e6][round % 3];
            let n = 1 + round % 40;
            let mut points = grid_points(n, side, &mut rng);
            if round % 7 == 0 {
                points.push([f64::NAN, 1.0]);
                points.push([f64::INFINITY, 0.0]);
            }
            let finite: Vec<[f64; 2]> =
                points.iter().copied().filter(|p| p.iter().all(|v| v.is_finite())).collect();
            assert_is_hull(&finite, &convex_hull(&points));
        }
    }

    /// Rows' points one after another (as the statistics table keeps them), and their spans.
    fn arena<R: AsRef<[[f32; 2]]>>(rows: &[R]) -> (Vec<[f32; 2]>, Vec<Range<usize>>) {
        let mut arena = Vec::new();
        let spans = rows
            .iter()
            .map(|r| {
                let start = arena.len();
                arena.extend_from_slice(r.as_ref());
                start..arena.len()
            })
            .collect();
        (arena, spans)
    }

    /// After a refresh, the live hull is the one of every kept row's points.
    fn assert_refreshed_to_kept(
        live: &mut LiveCoverage,
        arena: &[[f32; 2]],
        points: &[Vec<[f32; 2]>],
        kept: &[bool],
        (round, step): (usize, usize),
    ) {
        live.refresh(arena);
        let all: Vec<[f64; 2]> = (0..points.len())
            .filter(|&k| kept[k])
            .flat_map(|k| points[k].iter().map(|p| p.map(f64::from)))
            .collect();
        assert_eq!(live.vertices(), convex_hull(&all), "round {round}, step {step}");
    }

    #[test]
    fn the_live_hull_follows_any_edits() {
        let mut rng = rng(9);
        for round in 0..12 {
            let rows = [1, 63, 64, 65, 300, 1000][round % 6];
            let side = if round < 6 { 4.0 } else { 1e5 };
            let points: Vec<Vec<[f32; 2]>> = (0..rows)
                .map(|k| {
                    let mut row: Vec<[f32; 2]> =
                        grid_points(k % 6, side, &mut rng).iter().map(|p| p.map(|v| v as f32)).collect();
                    if k % 11 == 5 {
                        row.push([f32::NAN, 0.0]);
                    }
                    row
                })
                .collect();
            let (arena, spans) = arena(&points);
            let mut live = LiveCoverage::new(rows, &arena, |k| spans[k].clone());
            let mut kept = vec![false; rows];
            for step in 0..30 {
                let share = rng() * rng();
                for (k, on) in kept.iter_mut().enumerate() {
                    if rng() < share {
                        *on = !*on;
                        live.set(k, *on, &points[k]);
                    }
                }
                if step % 3 == 2 {
                    continue; // several edits between two refreshes
                }
                assert_refreshed_to_kept(&mut live, &arena, &points, &kept, (round, step));
            }
        }
    }

    /// Rows joining one or a few at a time, each into a block whose hull is current (the
    /// path that grows the hulls in place, up the tree), with a leaving row now and then:
    /// after every refresh the hull is the one of all kept points.
    #[test]
    fn single_joins_grow_the_hull_exactly() {
        let mut rng = rng(21);
        for round in 0..16 {
            let rows = [2, 65, 300, 2000][round % 4];
            let side = if round % 8 < 4 { 6.0 } else { 1e5 };
            let points: Vec<Vec<[f32; 2]>> = (0..rows)
                .map(|_| {
                    let n = 1 + (rng() * 6.0) as usize;
                    grid_points(n, side, &mut rng).iter().map(|p| p.map(|v| v as f32)).collect()
                })
                .collect();
            let (arena, spans) = arena(&points);
            let mut live = LiveCoverage::new(rows, &arena, |k| spans[k].clone());
            // Half the rounds leave every grown parent to the refresh.
            live.climb_limit = if round < 8 { CLIMBS } else { 0 };
            let mut kept: Vec<bool> = (0..rows).map(|_| rng() < 0.3).collect();
            (0..rows).filter(|&k| kept[k]).for_each(|k| live.set(k, true, &points[k]));
            live.refresh(&arena);
            for step in 0..300 {
                for _ in 0..1 + (rng() * 3.0) as usize {
                    let k = (rng() * rows as f64) as usize;
                    let join = !kept[k] || rng() < 0.1;
                    kept[k] = join;
                    live.set(k, join, &points[k]);
                }
                assert_refreshed_to_kept(&mut live, &arena, &points, &kept, (round, step));
            }
        }
    }

    /// Rows joining a block whose hull is current: one inside or on the hull changes
    /// nothing, one just outside it (or past the end of a segment's line) changes it.
    #[test]
    fn a_joining_row_moves_the_hull_exactly_when_it_leaves_it() {
        let square: Vec<[f32; 2]> = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        type Points<'a> = &'a [[f32; 2]];
        let cases: [(Points, Points); 6] = [
            (&square, &[[0.5, 0.5], [1.0, 0.5], [0.0, 0.0]]),
            (&square, &[[1.0 + 1e-6, 0.5]]),
            (&square, &[[0.5, -1e-6]]),
            (&[[0.0, 0.0], [1.0, 0.0]], &[[2.0, 0.0]]),
            (&[[0.0, 0.0], [1.0, 0.0]], &[[0.5, 0.0]]),
            (&[[0.0, 0.0]], &[[0.0, 0.0]]),
        ];
        for (first, second) in cases {
            let rows = [first, second];
            let (arena, spans) = arena(&rows);
            let mut live = LiveCoverage::new(2, &arena, |k| spans[k].clone());
            live.set(0, true, first);
            live.refresh(&arena);
            live.set(1, true, second);
            live.refresh(&arena);
            let all: Vec<[f64; 2]> = rows.iter().flat_map(|r| r.iter().map(|p| p.map(f64::from))).collect();
            assert_eq!(live.vertices(), convex_hull(&all), "{first:?} then {second:?}");
        }
    }
}
