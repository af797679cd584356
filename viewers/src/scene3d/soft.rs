//! The 3D view rendered on the CPU, for machines without a wgpu adapter (the headless report):
//! the same scene, camera and shading as `renderer.rs` and `shaders/mesh.wgsl` / `line.wgsl`
//! — clipped against the near and far planes, a depth buffer with `Less`, two-sided Lambert,
//! alpha blending in linear light, sRGB-encoded output — with one sample per pixel centre.

use nalgebra::{Matrix4, Vector3, Vector4};

use super::{CLEAR_LINEAR, OrbitCamera, Scene};

/// A vertex after the vertex stage: clip position and what the fragment stage reads.
#[derive(Debug, Clone, Copy)]
struct ClipVertex {
    clip: Vector4<f32>,
    /// World normal (meshes) or unused (lines).
    normal: Vector3<f32>,
}

impl ClipVertex {
    fn lerp(&self, o: &ClipVertex, t: f32) -> ClipVertex {
        ClipVertex { clip: self.clip.lerp(&o.clip, t), normal: self.normal.lerp(&o.normal, t) }
    }
}

/// A vertex in pixels: x, y, depth in [0, 1], 1/w (for perspective-correct interpolation).
#[derive(Debug, Clone, Copy)]
struct ScreenVertex {
    x: f32,
    y: f32,
    z: f32,
    inv_w: f32,
    normal: Vector3<f32>,
}

struct Target {
    w: usize,
    h: usize,
    /// Linear RGBA.
    color: Vec<[f32; 4]>,
    depth: Vec<f32>,
}

impl Target {
    fn to_screen(&self, v: &ClipVertex) -> ScreenVertex {
        let inv_w = 1.0 / v.clip.w;
        ScreenVertex {
            x: (v.clip.x * inv_w + 1.0) * 0.5 * self.w as f32,
            y: (1.0 - v.clip.y * inv_w) * 0.5 * self.h as f32,
            z: v.clip.z * inv_w,
            inv_w,
            normal: v.normal,
        }
    }

    /// Depth test (`Less`, with write) and alpha blending of one fragment.
    fn fragment(&mut self, x: usize, y: usize, z: f32, rgba: [f32; 4]) {
        let i = y * self.w + x;
        if !(0.0..=1.0).contains(&z) || z >= self.depth[i] {
            return;
        }
        self.depth[i] = z;
        let dst = self.color[i];
        let a = rgba[3];
        self.color[i] = [
            rgba[0] * a + dst[0] * (1.0 - a),
            rgba[1] * a + dst[1] * (1.0 - a),
            rgba[2] * a + dst[2] * (1.0 - a),
            a + dst[3] * (1.0 - a),
        ];
    }
}

/// Clip a polygon against 0 <= z <= w (wgpu's depth range) and w > 0.
fn clip_polygon(poly: Vec<ClipVertex>) -> Vec<ClipVertex> {
    let planes: [fn(&Vector4<f32>) -> f32; 2] = [|c| c.z, |c| c.w - c.z];
    let mut out = poly;
    for plane in planes {
        let input = std::mem::take(&mut out);
        for (k, a) in input.iter().enumerate() {
            let b = &input[(k + 1) % input.len()];
            let (da, db) = (plane(&a.clip), plane(&b.clip));
            if da >= 0.0 {
                out.push(*a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                out.push(a.lerp(b, da / (da - db)));
            }
        }
        if out.is_empty() {
            break;
        }
    }
    out
}

/// The two-sided Lambert of `mesh.wgsl`.
fn shade(normal: &Vector3<f32>, light: &[f32; 4], color: [f32; 4]) -> [f32; 4] {
    let n = normal.try_normalize(1e-12).unwrap_or_else(Vector3::z);
    let l = Vector3::new(light[0], light[1], light[2]).normalize();
    let s = light[3] + (1.0 - light[3]) * n.dot(&l).abs();
    [color[0] * s, color[1] * s, color[2] * s, color[3]]
}

fn edge(a: &ScreenVertex, b: &ScreenVertex, x: f32, y: f32) -> f32 {
    (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x)
}

fn triangle(t: &mut Target, v: [ScreenVertex; 3], light: &[f32; 4], color: [f32; 4]) {
    let area = edge(&v[0], &v[1], v[2].x, v[2].y);
    if !area.is_finite() || area == 0.0 {
        return;
    }
    let lo_x = v.iter().map(|p| p.x).fold(f32::INFINITY, f32::min).floor().max(0.0) as usize;
    let hi_x = v.iter().map(|p| p.x).fold(f32::NEG_INFINITY, f32::max).ceil().min(t.w as f32) as usize;
    let lo_y = v.iter().map(|p| p.y).fold(f32::INFINITY, f32::min).floor().max(0.0) as usize;
    let hi_y = v.iter().map(|p| p.y).fold(f32::NEG_INFINITY, f32::max).ceil().min(t.h as f32) as usize;
    for y in lo_y..hi_y {
        let py = y as f32 + 0.5;
        for x in lo_x..hi_x {
            let px = x as f32 + 0.5;
            // Barycentrics, either winding (no culling).
            let b = [
                edge(&v[1], &v[2], px, py) / area,
                edge(&v[2], &v[0], px, py) / area,
                edge(&v[0], &v[1], px, py) / area,
            ];
            if b.iter().any(|&b| b < 0.0) {
                continue;
            }
            let z = b[0] * v[0].z + b[1] * v[1].z + b[2] * v[2].z;
            // Perspective-correct normal.
            let wsum = b[0] * v[0].inv_w + b[1] * v[1].inv_w + b[2] * v[2].inv_w;
            let n = (v[0].normal * (b[0] * v[0].inv_w)
                + v[1].normal * (b[1] * v[1].inv_w)
                + v[2].normal * (b[2] * v[2].inv_w))
                / wsum;
            t.fragment(x, y, z, shade(&n, light, color));
        }
    }
}

/// A one-pixel line, stepped along its major axis through pixel centres.
fn line(t: &mut Target, a: &ScreenVertex, b: &ScreenVertex, color: [f32; 4]) {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let steps = dx.abs().max(dy.abs()).ceil().max(1.0);
    if !steps.is_finite() || steps > 1e5 {
        return;
    }
    for k in 0..=steps as usize {
        let s = k as f32 / steps;
        let (x, y) = (a.x + dx * s, a.y + dy * s);
        if x < 0.0 || y < 0.0 || x >= t.w as f32 || y >= t.h as f32 {
            continue;
        }
        t.fragment(x as usize, y as usize, a.z + (b.z - a.z) * s, color);
    }
}

fn linear_to_srgb(c: f32) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0).round() as u8
}

/// Render `scene` from `camera` into `size` pixels: RGBA8, sRGB-encoded like the GPU target.
pub fn render(scene: &Scene, camera: &OrbitCamera, size: [u32; 2]) -> Vec<u8> {
    let (w, h) = (size[0].max(1) as usize, size[1].max(1) as usize);
    let mut t = Target { w, h, color: vec![CLEAR_LINEAR; w * h], depth: vec![1.0; w * h] };
    let view_proj = camera.view_proj(w as f32 / h as f32);
    let light = camera.light();
    for m in &scene.meshes {
        let model: Matrix4<f32> = m.model;
        let mvp = view_proj * model;
        let vertex = |i: u32| -> Option<ClipVertex> {
            let p = m.mesh.positions.get(i as usize)?;
            let n = m.mesh.normals.get(i as usize).copied().unwrap_or([0.0, 0.0, 1.0]);
            let normal = (model * Vector4::new(n[0], n[1], n[2], 0.0)).xyz();
            Some(ClipVertex { clip: mvp * Vector4::new(p[0], p[1], p[2], 1.0), normal })
        };
        for tri in m.mesh.indices.chunks_exact(3) {
            let (Some(a), Some(b), Some(c)) = (vertex(tri[0]), vertex(tri[1]), vertex(tri[2])) else {
                continue;
            };
            let poly = clip_polygon(vec![a, b, c]);
            let screen: Vec<ScreenVertex> = poly.iter().map(|v| t.to_screen(v)).collect();
            for k in 1..screen.len().saturating_sub(1) {
                triangle(&mut t, [screen[0], screen[k], screen[k + 1]], &light, m.color);
            }
        }
    }
    for pair in scene.lines.chunks_exact(2) {
        let at = |p: [f32; 3]| ClipVertex {
            clip: view_proj * Vector4::new(p[0], p[1], p[2], 1.0),
            normal: Vector3::zeros(),
        };
        let clipped = clip_polygon(vec![at(pair[0].position), at(pair[1].position)]);
        if clipped.len() < 2 {
            continue;
        }
        // A two-point "polygon" clips to its visible segment (the closing edge repeats it).
        let (a, b) = (t.to_screen(&clipped[0]), t.to_screen(&clipped[1]));
        line(&mut t, &a, &b, pair[0].color);
    }
    t.color
        .iter()
        .flat_map(|c| {
            [
                linear_to_srgb(c[0]),
                linear_to_srgb(c[1]),
                linear_to_srgb(c[2]),
                (c[3].clamp(0.0, 1.0) * 255.0).round() as u8,
            ]
        })
        .collect()
}
