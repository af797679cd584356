//! Long series drawn by min/max aggregation per pixel column, never by even subsampling:
//! every column keeps its extremes, so a one-sample spike stays visible at any zoom.

/// The points to draw for `y[k]` at `x = x0 + k·dx` over `columns` pixel columns spanning
/// `view` (`[x_min, x_max]`). With at most two samples per column the visible samples are
/// returned as they are; otherwise each column gives its minimum and maximum, in the order
/// they occur. One sample either side of the view is kept so the line reaches the edges.
/// Non-finite samples are left out; an invalid view means the whole series.
pub fn min_max_points(y: &[f64], x0: f64, dx: f64, view: [f64; 2], columns: usize) -> Vec<[f64; 2]> {
    let n = y.len();
    if n == 0 || !(dx > 0.0 && dx.is_finite() && x0.is_finite()) {
        return Vec::new();
    }
    let last = n - 1;
    let whole = [x0, x0 + dx * last as f64];
    let view = if view[0].is_finite() && view[1].is_finite() && view[1] > view[0] { view } else { whole };
    let index = |x: f64| ((x - x0) / dx).clamp(0.0, last as f64);
    let lo = (index(view[0]).floor() as usize).saturating_sub(1);
    let hi = (index(view[1]).ceil() as usize + 1).min(last);
    let columns = columns.max(1);
    let x_of = |k: usize| x0 + dx * k as f64;
    if hi + 1 - lo <= 2 * columns {
        return (lo..=hi).filter(|k| y[*k].is_finite()).map(|k| [x_of(k), y[k]]).collect();
    }
    let col_w = (view[1] - view[0]) / columns as f64;
    let mut out = Vec::with_capacity(2 * columns + 4);
    // Column by column: each is the index range of the samples left of its right edge, so
    // the inner loop is a plain scan of a slice.
    let mut column = ((x_of(lo) - view[0]) / col_w).floor();
    let mut k = lo;
    while k <= hi {
        let edge = view[0] + (column + 1.0) * col_w;
        let end = (((edge - x0) / dx).ceil().max(0.0) as usize).clamp(k + 1, hi + 1);
        if let Some((a, b)) = extremes(&y[k..end]) {
            let (first, second) = if a <= b { (k + a, k + b) } else { (k + b, k + a) };
            out.push([x_of(first), y[first]]);
            if second != first {
                out.push([x_of(second), y[second]]);
            }
        }
        k = end;
        column += 1.0;
    }
    out
}

/// Indices of the minimum and the maximum finite value (the first of equals).
fn extremes(y: &[f64]) -> Option<(usize, usize)> {
    let (mut min, mut max) = (None::<usize>, None::<usize>);
    for (i, v) in y.iter().enumerate() {
        if !v.is_finite() {
            continue;
        }
        match (min, max) {
            (Some(a), Some(b)) => {
                if *v < y[a] {
                    min = Some(i);
                }
                if *v > y[b] {
                    max = Some(i);
                }
            }
            _ => (min, max) = (Some(i), Some(i)),
        }
    }
    min.zip(max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Zeros with one-sample spikes (up and down): every zoom keeps each visible spike's
    /// extreme, and no column's range grows or shrinks.
    #[test]
    fn spikes_survive_every_zoom() {
        let n = 1_000_000;
        let mut y = vec![0.0; n];
        let spikes = [(1234usize, 5.0), (500_001, -3.0), (999_998, 7.5), (77_777, 2.0)];
        for (k, v) in spikes {
            y[k] = v;
        }
        let (x0, dx) = (0.0, 1.0 / 30.0);
        let end = dx * (n - 1) as f64;
        for (view, columns) in [
            ([0.0, end], 800usize),
            ([0.0, end], 3),
            ([40.0, 41.5], 640),
            ([16_666.0, 16_668.0], 1000),
            ([-100.0, end + 100.0], 512),
            ([f64::NAN, 1.0], 300),
        ] {
            let pts = min_max_points(&y, x0, dx, view, columns);
            assert!(pts.len() <= 2 * columns + 4, "{view:?}: {} points", pts.len());
            for (k, v) in spikes {
                let x = x0 + dx * k as f64;
                let shown = !(view[0].is_finite()) || (view[0]..=view[1]).contains(&x);
                // A spike is its column's extreme unless a bigger one shares the column.
                let alone = columns >= 300;
                if shown && alone {
                    assert!(
                        pts.iter().any(|p| p[1] == v && (p[0] - x).abs() < 1e-9),
                        "{view:?}: spike at {k}"
                    );
                }
            }
            let (lo, hi) = pts.iter().fold((0.0f64, 0.0f64), |(a, b), p| (a.min(p[1]), b.max(p[1])));
            let visible =
                |k: usize| !(view[0].is_finite()) || (view[0]..=view[1]).contains(&(x0 + dx * k as f64));
            let want_hi = spikes.iter().filter(|s| visible(s.0)).map(|s| s.1).fold(0.0, f64::max);
            let want_lo = spikes.iter().filter(|s| visible(s.0)).map(|s| s.1).fold(0.0, f64::min);
            assert_eq!((lo, hi), (want_lo, want_hi), "{view:?} at {columns} columns: the extremes are kept");
            assert!(pts.windows(2).all(|w| w[0][0] < w[1][0]), "x increases");
        }
    }

    #[test]
    fn few_samples_are_drawn_as_they_are_and_nan_is_skipped() {
        let y = [1.0, f64::NAN, 3.0, 4.0];
        assert_eq!(min_max_points(&y, 10.0, 0.5, [10.0, 11.5], 100), [[10.0, 1.0], [11.0, 3.0], [11.5, 4.0]]);
        assert!(min_max_points(&[], 0.0, 1.0, [0.0, 1.0], 10).is_empty());
        assert!(min_max_points(&y, 0.0, 0.0, [0.0, 1.0], 10).is_empty());
    }
}
