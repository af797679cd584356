//! Workspace coverage (SPEC §10): end-effector positions on the horizontal plane (camera
//! x–z) and the area of their convex hull.

/// The order the hull needs its points in: by x, then y.
pub fn point_order(a: &[f64; 2], b: &[f64; 2]) -> std::cmp::Ordering {
    a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1]))
}

/// Convex hull (Andrew's monotone chain), counter-clockwise, without collinear points.
/// Non-finite points are ignored.
pub fn convex_hull(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p: Vec<[f64; 2]> =
        points.iter().copied().filter(|q| q[0].is_finite() && q[1].is_finite()).collect();
    p.sort_by(point_order);
    hull_of_sorted(p)
}

/// [`convex_hull`] of finite points already sorted by [`point_order`].
pub fn hull_of_sorted(p: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    tagged_hull_of_sorted(p.into_iter().map(|q| (q, ())).collect()).into_iter().map(|(q, ())| q).collect()
}

/// [`hull_of_sorted`] of points tagged with where each came from: each vertex keeps its
/// tag (the first one's, among equal points).
pub fn tagged_hull_of_sorted<T: Copy>(mut p: Vec<([f64; 2], T)>) -> Vec<([f64; 2], T)> {
    p.dedup_by(|q, kept| q.0 == kept.0);
    if p.len() < 3 {
        return p;
    }
    let mut hull = Vec::with_capacity(2 * p.len());
    chain(p.iter().copied(), &mut hull);
    chain(p.iter().rev().copied(), &mut hull);
    hull
}

/// One half of the monotone chain, appended to `hull`.
fn chain<T: Copy>(points: impl Iterator<Item = ([f64; 2], T)>, hull: &mut Vec<([f64; 2], T)>) {
    let cross =
        |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let start = hull.len();
    for q in points {
        while hull.len() >= start + 2 && cross(hull[hull.len() - 2].0, hull[hull.len() - 1].0, q.0) <= 0.0 {
            hull.pop();
        }
        hull.push(q);
    }
    hull.pop();
}

/// The hull of the points of a set's members (tagged `u32`), kept up to date as members
/// join and leave. A member leaving that holds no vertex leaves the hull as it was (every
/// vertex is still some kept member's point); joining members' points are merged with the
/// hull's vertices (the hull of a hull's vertices and more points is the hull of all). Only
/// a vertex holder leaving makes it recompute from every kept member. The result is the
/// hull a fresh computation gives wherever the orientation test is exact.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct LiveHull {
    hull: Vec<([f64; 2], u32)>,
    /// Members joined since the last refresh.
    joined: Vec<u32>,
    /// A vertex holder left: recompute from every kept member.
    stale: bool,
}

impl LiveHull {
    pub(crate) fn join(&mut self, member: u32) {
        self.joined.push(member);
    }

    pub(crate) fn leave(&mut self, member: u32) {
        if let Some(i) = self.joined.iter().position(|m| *m == member) {
            self.joined.swap_remove(i);
        } else {
            self.stale |= self.holds(member);
        }
    }

    /// A kept member's points changed: as leaving and joining again.
    pub(crate) fn replace(&mut self, member: u32) {
        self.stale |= self.holds(member);
        self.joined.push(member);
    }

    fn holds(&self, member: u32) -> bool {
        self.hull.iter().any(|v| v.1 == member)
    }

    /// Bring the hull up to date: `all()` gives every kept member's finite points sorted by
    /// [`point_order`], `points(m)` one member's. Returns whether it was out of date.
    pub(crate) fn refresh<P: IntoIterator<Item = [f64; 2]>>(
        &mut self,
        all: impl FnOnce() -> Vec<([f64; 2], u32)>,
        points: impl Fn(u32) -> P,
    ) -> bool {
        if self.stale {
            self.hull = tagged_hull_of_sorted(all());
        } else if !self.joined.is_empty() {
            let mut merged = std::mem::take(&mut self.hull);
            for &m in &self.joined {
                merged.extend(
                    points(m).into_iter().filter(|q| q[0].is_finite() && q[1].is_finite()).map(|q| (q, m)),
                );
            }
            merged.sort_by(|a, b| point_order(&a.0, &b.0));
            self.hull = tagged_hull_of_sorted(merged);
        } else {
            return false;
        }
        self.stale = false;
        self.joined.clear();
        true
    }

    pub(crate) fn vertices(&self) -> impl Iterator<Item = [f64; 2]> + '_ {
        self.hull.iter().map(|v| v.0)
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
