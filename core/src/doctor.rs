//! Evidence for the projection doctor: how well one reading of a source's calibration explains
//! its episodes. Three measures need only the trajectories — the share of active steps that
//! project into the image in front of the camera (the `projection` rule's measure), the share
//! at a plausible depth (a pinhole cannot see units: positions in millimetres read as metres
//! project to the same pixels, a thousand times farther away), and the smoothness of the
//! projected trail — and one needs frames: whether the image moved the way the projection
//! says, by block matching at the projected point.

use nalgebra::Vector3;

use crate::camera::CameraModel;

/// Depths (m) at which a hand or end effector is plausibly seen by a head camera: within
/// arm's reach **[ours]**. Tight enough that centimetres read as millimetres (or metres)
/// leave it.
pub const PLAUSIBLE_DEPTH_M: (f64, f64) = (0.05, 2.5);
/// A projected step is a jump when its second difference exceeds this share of the image
/// diagonal.
pub const JUMP_SHARE: f64 = 0.05;
/// Half the side of the block matched around a projected point (pixels): 21×21 blocks.
pub const BLOCK_RADIUS: i64 = 10;
/// Image motions shorter than this (pixels) say nothing about a projection.
pub const MIN_MOTION_PX: f64 = 2.0;

/// Counts behind the trajectory measures, summed over episodes and arms.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tally {
    pub active: usize,
    pub in_image: usize,
    pub plausible: usize,
    pub triples: usize,
    pub jumps: usize,
    /// Trails (episode × arm with any step in the image) and those that move: whose
    /// in-image extent reaches [`MIN_EXTENT_SHARE`] of the image diagonal.
    pub trails: usize,
    pub moving: usize,
}

/// A trail that stays within this share of the image diagonal does not move on screen: a
/// reading that collapses the motion (a unit shrinking positions next to a translation, say)
/// cannot be told from the truth by where it lands.
pub const MIN_EXTENT_SHARE: f64 = 0.02;

impl Tally {
    /// Add one arm's trajectory (`None` = inactive step) as `camera` sees it.
    pub fn add(&mut self, points: &[Option<Vector3<f64>>], camera: &CameraModel) {
        let k = &camera.intrinsics;
        let diagonal = k.width.hypot(k.height).max(1.0);
        let mut last: [Option<(f64, f64)>; 2] = [None, None];
        let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
        for p in points {
            let Some(p) = p.filter(|p| p.iter().all(|c| c.is_finite())) else {
                last = [None, None];
                continue;
            };
            self.active += 1;
            if (PLAUSIBLE_DEPTH_M.0..=PLAUSIBLE_DEPTH_M.1).contains(&p.z) {
                self.plausible += 1;
            }
            let q = camera.project(p);
            if !q.valid {
                last = [None, None];
                continue;
            }
            self.in_image += 1;
            (lo, hi) = ((lo.0.min(q.u), lo.1.min(q.v)), (hi.0.max(q.u), hi.1.max(q.v)));
            if let [Some(a), Some(b)] = last {
                self.triples += 1;
                let (du, dv) = (q.u - 2.0 * b.0 + a.0, q.v - 2.0 * b.1 + a.1);
                if du.hypot(dv) > JUMP_SHARE * diagonal {
                    self.jumps += 1;
                }
            }
            last = [last[1], Some((q.u, q.v))];
        }
        if lo.0.is_finite() {
            self.trails += 1;
            if (hi.0 - lo.0).hypot(hi.1 - lo.1) >= MIN_EXTENT_SHARE * diagonal {
                self.moving += 1;
            }
        }
    }
}

/// What one candidate reading scored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evidence {
    /// Share of active steps projecting into the image with Z > 0.
    pub in_image: f64,
    /// Share of active steps at a depth within [`PLAUSIBLE_DEPTH_M`].
    pub plausible_depth: f64,
    /// Share of consecutive in-image triples without a jump.
    pub smooth: f64,
    /// Share of trails that move on screen (1 without any trail in the image).
    pub moving: f64,
    /// Mean block-matching agreement in [0, 1] (0.5: the image says nothing either way, as
    /// when the trail never moves far enough to judge); `None` without frames.
    pub motion: Option<f64>,
    /// Active steps the trajectory measures counted.
    pub steps: usize,
}

impl Evidence {
    pub fn of(t: &Tally, motion: Option<f64>) -> Self {
        let share = |n: usize, of: usize| if of == 0 { 0.0 } else { n as f64 / of as f64 };
        Self {
            in_image: share(t.in_image, t.active),
            plausible_depth: share(t.plausible, t.active),
            smooth: if t.triples == 0 { 1.0 } else { 1.0 - share(t.jumps, t.triples) },
            moving: if t.trails == 0 { 1.0 } else { share(t.moving, t.trails) },
            motion,
            steps: t.active,
        }
    }

    /// One number to rank by: the product of the shares, the motion agreement included when
    /// measured (so a reading the frames contradict loses to one they support).
    pub fn score(&self) -> f64 {
        self.in_image * self.plausible_depth * self.smooth * self.moving * self.motion.unwrap_or(1.0)
    }
}

/// An 8-bit grey picture for block matching.
#[derive(Debug, Clone, PartialEq)]
pub struct Grey {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<u8>,
}

impl Grey {
    /// Luma of an RGB8 picture (BT.601 weights).
    pub fn from_rgb(width: usize, height: usize, rgb: &[u8]) -> Self {
        let pixels = rgb
            .chunks_exact(3)
            .take(width * height)
            .map(|p| ((u32::from(p[0]) * 299 + u32::from(p[1]) * 587 + u32::from(p[2]) * 114) / 1000) as u8)
            .collect();
        Self { width, height, pixels }
    }

    fn at(&self, x: i64, y: i64) -> Option<i64> {
        let inside = (0..self.width as i64).contains(&x) && (0..self.height as i64).contains(&y);
        inside.then(|| i64::from(self.pixels[y as usize * self.width + x as usize]))
    }

    /// Sum of squared differences between the block of `self` centred at `a` and the block of
    /// `other` centred at `b`; `None` when either block leaves its picture.
    pub fn block_ssd(&self, a: (f64, f64), other: &Grey, b: (f64, f64)) -> Option<i64> {
        let (ax, ay) = (a.0.round() as i64, a.1.round() as i64);
        let (bx, by) = (b.0.round() as i64, b.1.round() as i64);
        let mut sum = 0;
        for dy in -BLOCK_RADIUS..=BLOCK_RADIUS {
            for dx in -BLOCK_RADIUS..=BLOCK_RADIUS {
                let d = self.at(ax + dx, ay + dy)? - other.at(bx + dx, by + dy)?;
                sum += d * d;
            }
        }
        Some(sum)
    }
}

/// How well the image motion between `before` and `after` agrees with a projected point
/// moving from `from` to `to`: the block around `from` in `before` is matched at the
/// predicted place `to` in `after` and at the place it started (no motion). Agreement is
/// (cost_still − cost_moved)/(cost_still + cost_moved), in [−1, 1]: 1 when the block went
/// where the projection says, −1 when staying put explains the image better. `None` when the
/// motion is too short to tell, or a block leaves the picture.
pub fn motion_agreement(before: &Grey, after: &Grey, from: (f64, f64), to: (f64, f64)) -> Option<f64> {
    if (to.0 - from.0).hypot(to.1 - from.1) < MIN_MOTION_PX {
        return None;
    }
    let moved = before.block_ssd(from, after, to)? as f64;
    let still = before.block_ssd(from, after, from)? as f64;
    if moved + still == 0.0 {
        return None;
    }
    Some((still - moved) / (still + moved))
}

/// Mean agreement over samples, mapped to [0, 1]; `None` without any sample.
pub fn motion_score(agreements: &[f64]) -> Option<f64> {
    if agreements.is_empty() {
        return None;
    }
    let mean = agreements.iter().sum::<f64>() / agreements.len() as f64;
    Some(0.5 * (1.0 + mean))
}
