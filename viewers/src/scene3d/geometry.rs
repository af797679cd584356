//! Unit primitives for URDF `<box>`, `<cylinder>`, `<sphere>` visuals, scaled per instance.

use std::f32::consts::{PI, TAU};
use std::sync::Arc;

use acego_loaders::robot::TriMesh;

/// Unit box ([-½, ½]³), cylinder (radius 1, length 1 along z, centred) and sphere (radius 1).
#[derive(Debug, Clone)]
pub struct Primitives {
    pub cube: Arc<TriMesh>,
    pub cylinder: Arc<TriMesh>,
    pub sphere: Arc<TriMesh>,
}

impl Default for Primitives {
    fn default() -> Self {
        Self { cube: Arc::new(cube()), cylinder: Arc::new(cylinder(24)), sphere: Arc::new(sphere(12, 24)) }
    }
}

fn cube() -> TriMesh {
    let mut m = TriMesh { positions: Vec::new(), normals: Vec::new(), indices: Vec::new() };
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut n = [0.0; 3];
            n[axis] = sign;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = m.positions.len() as u32;
            for (a, b) in [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)] {
                let mut p = [0.0; 3];
                p[axis] = 0.5 * sign;
                p[u] = a;
                p[v] = b;
                m.positions.push(p);
                m.normals.push(n);
            }
            let quad = if sign > 0.0 { [0, 1, 2, 0, 2, 3] } else { [0, 2, 1, 0, 3, 2] };
            m.indices.extend(quad.iter().map(|i| base + i));
        }
    }
    m
}

fn cylinder(segments: u32) -> TriMesh {
    let mut m = TriMesh { positions: Vec::new(), normals: Vec::new(), indices: Vec::new() };
    for s in 0..=segments {
        let a = TAU * s as f32 / segments as f32;
        let (x, y) = (a.cos(), a.sin());
        for z in [-0.5f32, 0.5] {
            m.positions.push([x, y, z]);
            m.normals.push([x, y, 0.0]);
        }
    }
    for s in 0..segments {
        let i = 2 * s;
        m.indices.extend([i, i + 2, i + 1, i + 1, i + 2, i + 3]);
    }
    for z in [-0.5f32, 0.5] {
        let centre = m.positions.len() as u32;
        m.positions.push([0.0, 0.0, z]);
        m.normals.push([0.0, 0.0, 2.0 * z]);
        for s in 0..=segments {
            let a = TAU * s as f32 / segments as f32;
            m.positions.push([a.cos(), a.sin(), z]);
            m.normals.push([0.0, 0.0, 2.0 * z]);
        }
        for s in 0..segments {
            let (a, b) = (centre + 1 + s, centre + 2 + s);
            if z > 0.0 { m.indices.extend([centre, a, b]) } else { m.indices.extend([centre, b, a]) }
        }
    }
    m
}

fn sphere(rings: u32, segments: u32) -> TriMesh {
    let mut m = TriMesh { positions: Vec::new(), normals: Vec::new(), indices: Vec::new() };
    for r in 0..=rings {
        let theta = PI * r as f32 / rings as f32;
        for s in 0..=segments {
            let phi = TAU * s as f32 / segments as f32;
            let p = [theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos()];
            m.positions.push(p);
            m.normals.push(p);
        }
    }
    let row = segments + 1;
    for r in 0..rings {
        for s in 0..segments {
            let (a, b) = (r * row + s, (r + 1) * row + s);
            m.indices.extend([a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    m
}
