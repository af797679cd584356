//! egui's tessellated output rasterised on the CPU, following egui-wgpu's shader for the
//! targets the headless report uses (an `Rgba8Unorm` framebuffer, so colours and blending stay
//! in gamma space): vertex colours are premultiplied sRGBA, interpolated linearly in screen
//! space, multiplied by the texel, and blended with premultiplied "over". Textures are sampled
//! like egui-wgpu's predictable filtering (bilinear on the stored bytes, or nearest). Pixels
//! are sampled at their centres with a top-left rule, one sample per pixel, no culling.

use std::collections::HashMap;

use egui::epaint::{ClippedPrimitive, ImageDelta, Primitive, TextureId, Vertex};
use egui::{TextureFilter, TextureOptions, TextureWrapMode, TexturesDelta};

#[derive(Debug)]
struct Texture {
    size: [usize; 2],
    /// Premultiplied sRGBA, row-major.
    pixels: Vec<[u8; 4]>,
    options: TextureOptions,
}

impl Texture {
    fn texel(&self, x: i64, y: i64) -> [f32; 4] {
        let wrap = |v: i64, n: usize| -> usize {
            let n = n as i64;
            let v = match self.options.wrap_mode {
                TextureWrapMode::ClampToEdge => v.clamp(0, n - 1),
                TextureWrapMode::Repeat => v.rem_euclid(n),
                TextureWrapMode::MirroredRepeat => {
                    let m = v.rem_euclid(2 * n);
                    if m < n { m } else { 2 * n - 1 - m }
                }
            };
            v as usize
        };
        let p = self.pixels[wrap(y, self.size[1]) * self.size[0] + wrap(x, self.size[0])];
        p.map(|c| f32::from(c) / 255.0)
    }

    fn sample(&self, u: f32, v: f32) -> [f32; 4] {
        let (w, h) = (self.size[0] as f32, self.size[1] as f32);
        if self.options.magnification == TextureFilter::Nearest {
            return self.texel((u * w).floor() as i64, (v * h).floor() as i64);
        }
        let (x, y) = (u * w - 0.5, v * h - 0.5);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let (tl, tr, bl, br) =
            (self.texel(x0, y0), self.texel(x0 + 1, y0), self.texel(x0, y0 + 1), self.texel(x0 + 1, y0 + 1));
        std::array::from_fn(|c| {
            let top = tl[c] + (tr[c] - tl[c]) * fx;
            let bottom = bl[c] + (br[c] - bl[c]) * fx;
            top + (bottom - top) * fy
        })
    }
}

/// The textures egui has uploaded, and the painter.
#[derive(Debug, Default)]
pub struct EguiRaster {
    textures: HashMap<TextureId, Texture>,
}

impl EguiRaster {
    pub fn new() -> Self {
        Self::default()
    }

    /// Apply a frame's texture uploads and frees (then clear the delta, which egui requires).
    pub fn update_textures(&mut self, delta: &mut TexturesDelta) {
        for (id, deltas) in delta.set.drain() {
            for d in deltas {
                self.apply(id, &d);
            }
        }
        for id in delta.free.drain() {
            self.textures.remove(&id);
        }
    }

    fn apply(&mut self, id: TextureId, delta: &ImageDelta) {
        let egui::ImageData::Color(image) = &delta.image;
        let [w, h] = image.size;
        let pixels = image.pixels.iter().map(egui::Color32::to_array);
        match delta.pos {
            None => {
                self.textures
                    .insert(id, Texture { size: [w, h], pixels: pixels.collect(), options: delta.options });
            }
            Some([x0, y0]) => {
                let Some(t) = self.textures.get_mut(&id) else { return };
                for (k, p) in pixels.enumerate() {
                    let (x, y) = (x0 + k % w.max(1), y0 + k / w.max(1));
                    if x < t.size[0] && y < t.size[1] {
                        t.pixels[y * t.size[0] + x] = p;
                    }
                }
                t.options = delta.options;
            }
        }
    }

    /// Paint `primitives` into a transparent `size` (pixels) RGBA8 image.
    pub fn paint(&self, primitives: &[ClippedPrimitive], pixels_per_point: f32, size: [u32; 2]) -> Vec<u8> {
        let (w, h) = (size[0] as usize, size[1] as usize);
        let mut target = vec![[0.0f32; 4]; w * h];
        for p in primitives {
            let Primitive::Mesh(mesh) = &p.primitive else { continue };
            let Some(texture) = self.textures.get(&mesh.texture_id) else { continue };
            let ppp = pixels_per_point;
            let clip = [
                (p.clip_rect.min.x * ppp).round().clamp(0.0, w as f32) as usize,
                (p.clip_rect.min.y * ppp).round().clamp(0.0, h as f32) as usize,
                (p.clip_rect.max.x * ppp).round().clamp(0.0, w as f32) as usize,
                (p.clip_rect.max.y * ppp).round().clamp(0.0, h as f32) as usize,
            ];
            if clip[2] <= clip[0] || clip[3] <= clip[1] {
                continue;
            }
            for tri in mesh.indices.chunks_exact(3) {
                let v = |k: usize| mesh.vertices.get(tri[k] as usize).copied();
                let (Some(a), Some(b), Some(c)) = (v(0), v(1), v(2)) else { continue };
                triangle(&mut target, w, clip, ppp, [a, b, c], texture);
            }
        }
        target.iter().flat_map(|px| px.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8)).collect()
    }
}

/// Twice the signed area of (a, b, p): positive when p is left of a→b in y-down pixels.
fn edge(a: [f32; 2], b: [f32; 2], p: [f32; 2]) -> f32 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

/// Whether a pixel centre exactly on edge a→b belongs to this triangle: one of the two
/// triangles sharing an edge (which run it in opposite directions) owns it.
fn owns(a: [f32; 2], b: [f32; 2]) -> bool {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    dy < 0.0 || (dy == 0.0 && dx > 0.0)
}

fn triangle(
    target: &mut [[f32; 4]],
    w: usize,
    clip: [usize; 4],
    ppp: f32,
    v: [Vertex; 3],
    texture: &Texture,
) {
    let mut v = v;
    let pos = |v: &Vertex| [v.pos.x * ppp, v.pos.y * ppp];
    let mut p = [pos(&v[0]), pos(&v[1]), pos(&v[2])];
    let mut area = edge(p[0], p[1], p[2]);
    if !area.is_finite() || area == 0.0 {
        return;
    }
    if area < 0.0 {
        p.swap(1, 2);
        v.swap(1, 2);
        area = -area;
    }
    let lo = |k: usize| p.iter().map(|q| q[k]).fold(f32::INFINITY, f32::min);
    let hi = |k: usize| p.iter().map(|q| q[k]).fold(f32::NEG_INFINITY, f32::max);
    let x0 = (lo(0).floor().max(clip[0] as f32)) as usize;
    let x1 = (hi(0).ceil().min(clip[2] as f32)) as usize;
    let y0 = (lo(1).floor().max(clip[1] as f32)) as usize;
    let y1 = (hi(1).ceil().min(clip[3] as f32)) as usize;
    if x0 >= x1 || y0 >= y1 {
        return;
    }
    let colors = v.map(|v| v.color.to_array().map(|c| f32::from(c) / 255.0));
    let uniform_color = colors[0] == colors[1] && colors[1] == colors[2];
    let uv = v.map(|v| [v.uv.x, v.uv.y]);
    let uniform_uv = uv[0] == uv[1] && uv[1] == uv[2];
    let flat_texel = uniform_uv.then(|| texture.sample(uv[0][0], uv[0][1]));
    let edges = [(1, 2), (2, 0), (0, 1)];
    let owned = edges.map(|(i, j)| owns(p[i], p[j]));
    for y in y0..y1 {
        let py = y as f32 + 0.5;
        let row = &mut target[y * w..(y + 1) * w];
        for (x, dst) in row.iter_mut().enumerate().take(x1).skip(x0) {
            let q = [x as f32 + 0.5, py];
            let e = edges.map(|(i, j)| edge(p[i], p[j], q));
            if !(0..3).all(|k| e[k] > 0.0 || (e[k] == 0.0 && owned[k])) {
                continue;
            }
            let b = e.map(|e| e / area);
            let color = if uniform_color {
                colors[0]
            } else {
                std::array::from_fn(|c| b[0] * colors[0][c] + b[1] * colors[1][c] + b[2] * colors[2][c])
            };
            let texel = flat_texel.unwrap_or_else(|| {
                let u = b[0] * uv[0][0] + b[1] * uv[1][0] + b[2] * uv[2][0];
                let t = b[0] * uv[0][1] + b[1] * uv[1][1] + b[2] * uv[2][1];
                texture.sample(u, t)
            });
            let src: [f32; 4] = std::array::from_fn(|c| color[c] * texel[c]);
            let keep = 1.0 - src[3];
            // Stored as 8 bits after every draw, as in the GPU's framebuffer.
            *dst =
                std::array::from_fn(|c| ((src[c] + keep * dst[c]).clamp(0.0, 1.0) * 255.0).round() / 255.0);
        }
    }
}
