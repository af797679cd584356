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
pub fn hull_of_sorted(mut p: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross =
        |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> =
            if pass == 0 { Box::new(p.iter()) } else { Box::new(p.iter().rev()) };
        for &q in iter {
            while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0 {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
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
