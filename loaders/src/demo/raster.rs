//! A tiny rasterizer for the demo's synthetic camera frames: a table scene, hands and robot
//! arms drawn where their 3D points project.

pub type Rgb = [u8; 3];

/// An RGB8 image, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<u8>,
}

impl Canvas {
    /// The demo scene: a wall, a table edge at `table_v`, and two objects on the table.
    pub fn scene(width: usize, height: usize, table_v: f64) -> Self {
        let mut c = Self { width, height, pixels: vec![0; width * height * 3] };
        for (y, row) in c.pixels.chunks_exact_mut(width * 3).enumerate() {
            let t = y as f64 / height as f64;
            let color: Rgb = if (y as f64) < table_v {
                [(200.0 - 30.0 * t) as u8, (205.0 - 30.0 * t) as u8, (215.0 - 25.0 * t) as u8]
            } else {
                [(150.0 - 40.0 * t) as u8, (110.0 - 30.0 * t) as u8, (75.0 - 20.0 * t) as u8]
            };
            for px in row.chunks_exact_mut(3) {
                px.copy_from_slice(&color);
            }
        }
        let (w, h) = (width as f64, height as f64);
        c.fill_rect(0.42 * w, 0.62 * h, 0.52 * w, 0.72 * h, [200, 40, 40]);
        c.fill_rect(0.62 * w, 0.58 * h, 0.70 * w, 0.70 * h, [60, 90, 200]);
        c
    }

    fn put(&mut self, x: usize, y: usize, color: Rgb) {
        let i = (y * self.width + x) * 3;
        self.pixels[i..i + 3].copy_from_slice(&color);
    }

    pub fn get(&self, x: usize, y: usize) -> Rgb {
        let i = (y * self.width + x) * 3;
        [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]]
    }

    /// Pixels inside the clipped box [x0, x1) × [y0, y1).
    fn each_in_box(
        &self,
        x0: f64,
        y0: f64,
        x1: f64,
        y1: f64,
    ) -> impl Iterator<Item = (usize, usize)> + use<> {
        let clamp = |v: f64, max: usize| v.floor().clamp(0.0, max as f64) as usize;
        let (xa, xb) = (clamp(x0, self.width), clamp(x1 + 1.0, self.width));
        let (ya, yb) = (clamp(y0, self.height), clamp(y1 + 1.0, self.height));
        (ya..yb).flat_map(move |y| (xa..xb).map(move |x| (x, y)))
    }

    pub fn fill_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, color: Rgb) {
        for (x, y) in self.each_in_box(x0, y0, x1 - 1.0, y1 - 1.0) {
            self.put(x, y, color);
        }
    }

    pub fn fill_disc(&mut self, cx: f64, cy: f64, r: f64, color: Rgb) {
        if !(cx.is_finite() && cy.is_finite()) {
            return;
        }
        for (x, y) in self.each_in_box(cx - r, cy - r, cx + r, cy + r) {
            let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
            if dx * dx + dy * dy <= r * r {
                self.put(x, y, color);
            }
        }
    }

    /// A segment of the given half-width with round caps.
    pub fn line(&mut self, a: [f64; 2], b: [f64; 2], half_width: f64, color: Rgb) {
        if !a.iter().chain(&b).all(|v| v.is_finite()) {
            return;
        }
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len2 = (dx * dx + dy * dy).max(1e-12);
        let r = half_width;
        let boxed =
            self.each_in_box(a[0].min(b[0]) - r, a[1].min(b[1]) - r, a[0].max(b[0]) + r, a[1].max(b[1]) + r);
        for (x, y) in boxed {
            let (px, py) = (x as f64 + 0.5 - a[0], y as f64 + 0.5 - a[1]);
            let t = ((px * dx + py * dy) / len2).clamp(0.0, 1.0);
            let (ex, ey) = (px - t * dx, py - t * dy);
            if ex * ex + ey * ey <= r * r {
                self.put(x, y, color);
            }
        }
    }

    /// A convex polygon.
    pub fn fill_convex(&mut self, points: &[[f64; 2]], color: Rgb) {
        if points.len() < 3 || !points.iter().flatten().all(|v| v.is_finite()) {
            return;
        }
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in points {
            (x0, y0, x1, y1) = (x0.min(p[0]), y0.min(p[1]), x1.max(p[0]), y1.max(p[1]));
        }
        let n = points.len();
        for (x, y) in self.each_in_box(x0, y0, x1, y1) {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            let sides = (0..n).map(|i| {
                let (a, b) = (points[i], points[(i + 1) % n]);
                (b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0])
            });
            let (mut pos, mut neg) = (false, false);
            for s in sides {
                pos |= s > 0.0;
                neg |= s < 0.0;
            }
            if !(pos && neg) {
                self.put(x, y, color);
            }
        }
    }

    /// PNG bytes.
    pub fn png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        let encoder = image::codecs::png::PngEncoder::new_with_quality(
            &mut out,
            image::codecs::png::CompressionType::Fast,
            image::codecs::png::FilterType::Sub,
        );
        image::ImageEncoder::write_image(
            encoder,
            &self.pixels,
            self.width as u32,
            self.height as u32,
            image::ExtendedColorType::Rgb8,
        )
        .expect("encoding an in-memory RGB8 buffer cannot fail");
        out
    }
}

/// Encode one frame per item, on every core natively (the demo renders ~3,000 frames), and
/// the camera statistics of the frames LeRobot would sample for them.
pub fn encode_frames<T: Sync>(
    items: &[T],
    frame: impl Fn(&T) -> Canvas + Sync,
) -> (Vec<Vec<u8>>, crate::lerobot::stats::FeatureStats) {
    let sampled = crate::lerobot::stats::sample_indices(items.len());
    let encode = |(k, item): (usize, &T)| {
        let c = frame(item);
        let rgb = sampled.binary_search(&k).is_ok().then(|| c.pixels.clone());
        (c.png(), rgb)
    };
    #[cfg(feature = "native")]
    let frames: Vec<(Vec<u8>, Option<Vec<u8>>)> = {
        let threads = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
        let chunk = items.len().div_ceil(threads).max(1);
        std::thread::scope(|s| {
            let handles: Vec<_> = items
                .chunks(chunk)
                .enumerate()
                .map(|(c, part)| {
                    s.spawn(move || {
                        part.iter().enumerate().map(|(k, i)| encode((c * chunk + k, i))).collect::<Vec<_>>()
                    })
                })
                .collect();
            handles.into_iter().flat_map(|h| h.join().expect("frame rendering does not panic")).collect()
        })
    };
    #[cfg(not(feature = "native"))]
    let frames: Vec<(Vec<u8>, Option<Vec<u8>>)> = items.iter().enumerate().map(encode).collect();
    let stats = crate::lerobot::stats::FeatureStats::of_frames(frames.iter().filter_map(|f| f.1.as_deref()));
    (frames.into_iter().map(|f| f.0).collect(), stats)
}
