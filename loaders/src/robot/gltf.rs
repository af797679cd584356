//! glTF 2.0 meshes (`.glb`, and `.gltf` with external or `data:` buffers) for URDF visuals,
//! parsed by the `gltf` crate.
//!
//! The triangle primitives of the default scene, placed by their nodes' transforms (so a file
//! that rigs its parts with nodes draws as authored), are merged into one part per material,
//! drawn in that material's base colour factor (textures are not read). glTF is +Y
//! up; URDF link frames are +Z up, so by default the mesh is turned +90° about X (what Drake
//! does), which `[robots.NAME] gltf_up = "z"` turns off for files exported without the
//! conversion. External buffers are read through the same source, relative to the `.gltf`,
//! and never outside it.

use base64::Engine as _;
use nalgebra::{Matrix3, Matrix4, Point3, Vector3};

use super::mesh::{MeshPart, TriMesh, area_weighted_normals};
use crate::bytes_source::{ByteSource, join, parent};

/// How deep a node hierarchy may nest: a hostile file cannot recurse without end.
const MAX_DEPTH: usize = 64;
/// At most this many vertices in all (a hostile accessor count cannot exhaust memory).
const MAX_VERTICES: usize = 20_000_000;

/// Which axis the file's "up" is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum GltfUp {
    /// The glTF convention: rotate +Y up to the URDF's +Z up.
    #[default]
    Y,
    /// Already Z up: use the coordinates as stored.
    Z,
}

/// A GLB's declared length, checked before the crate reads it: its subtraction of the 12-byte
/// header overflows on a shorter length (found by the `urdf_mesh` fuzz target).
fn check_glb_header(bytes: &[u8]) -> Result<(), String> {
    if bytes.get(..4) != Some(b"glTF".as_slice()) {
        return Ok(());
    }
    let declared = bytes.get(8..12).and_then(|b| b.try_into().ok()).map(u32::from_le_bytes);
    let declared = declared.ok_or("truncated GLB header")? as usize;
    if declared < 12 || declared > bytes.len() {
        return Err(format!("the GLB header declares {declared} bytes; the file has {}", bytes.len()));
    }
    Ok(())
}

/// One part per material (in the order materials are first used), and warnings.
pub fn load_gltf(
    source: &dyn ByteSource,
    path: &str,
    bytes: &[u8],
    up: GltfUp,
) -> Result<(Vec<MeshPart>, Vec<String>), String> {
    check_glb_header(bytes)?;
    let doc = gltf::Gltf::from_slice(bytes).map_err(|e| format!("not a readable glTF file: {e}"))?;
    let mut buffers = Vec::new();
    for b in doc.buffers() {
        let data = match b.source() {
            gltf::buffer::Source::Bin => doc.blob.clone().ok_or("the GLB has no binary chunk")?,
            gltf::buffer::Source::Uri(uri) => buffer_uri(source, path, uri)?,
        };
        if data.len() < b.length() {
            return Err(format!("buffer {} holds {} bytes, {} declared", b.index(), data.len(), b.length()));
        }
        buffers.push(data);
    }
    let scene = doc.default_scene().or_else(|| doc.scenes().next()).ok_or("the file has no scene")?;
    let root = match up {
        // +90° about X: glTF (x, y, z) → URDF (x, -z, y).
        GltfUp::Y => {
            Matrix4::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
        }
        GltfUp::Z => Matrix4::identity(),
    };
    let mut parts: Vec<(Option<usize>, MeshPart)> = Vec::new();
    let mut vertices = 0;
    let mut warnings = Vec::new();
    let mut stack: Vec<(gltf::Node<'_>, Matrix4<f32>, usize)> = scene.nodes().map(|n| (n, root, 0)).collect();
    while let Some((node, parent_world, depth)) = stack.pop() {
        if depth >= MAX_DEPTH {
            return Err(format!("nodes nest deeper than {MAX_DEPTH}"));
        }
        let world = parent_world * Matrix4::from(node.transform().matrix());
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                if prim.mode() != gltf::mesh::Mode::Triangles {
                    warnings.push(format!("mesh {}: a {:?} primitive is skipped", mesh.index(), prim.mode()));
                    continue;
                }
                let material = prim.material();
                let i = match parts.iter().position(|(m, _)| *m == material.index()) {
                    Some(i) => i,
                    None => {
                        let rgba = Some(material.pbr_metallic_roughness().base_color_factor());
                        parts.push((material.index(), MeshPart { mesh: TriMesh::default(), rgba }));
                        parts.len() - 1
                    }
                };
                vertices += add_primitive(&mut parts[i].1.mesh, &prim, &buffers, &world)?;
                if vertices > MAX_VERTICES {
                    return Err(format!("more than {MAX_VERTICES} vertices"));
                }
            }
        }
        stack.extend(node.children().map(|c| (c, world, depth + 1)));
    }
    let parts = parts.into_iter().map(|(_, p)| p).filter(|p| p.mesh.triangle_count() > 0).collect();
    Ok((parts, warnings))
}

/// Append one primitive, transformed to world; returns its vertex count.
fn add_primitive(
    out: &mut TriMesh,
    prim: &gltf::Primitive<'_>,
    buffers: &[Vec<u8>],
    world: &Matrix4<f32>,
) -> Result<usize, String> {
    let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
    let positions: Vec<[f32; 3]> = reader
        .read_positions()
        .ok_or("a primitive without readable POSITION")?
        .take(MAX_VERTICES + 1)
        .collect();
    if positions.len() > MAX_VERTICES {
        return Err(format!("more than {MAX_VERTICES} vertices"));
    }
    let n = positions.len() as u32;
    let indices: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..n).collect(),
    };
    if let Some(bad) = indices.iter().find(|&&i| i >= n) {
        return Err(format!("index {bad} is past the primitive's {n} vertices"));
    }
    let base = out.positions.len() as u32;
    out.positions.extend(
        positions.iter().map(|p| -> [f32; 3] { world.transform_point(&Point3::from(*p)).coords.into() }),
    );
    let normal_matrix: Matrix3<f32> =
        world.fixed_view::<3, 3>(0, 0).try_inverse().map_or_else(Matrix3::identity, |m| m.transpose());
    let mirrored = world.fixed_view::<3, 3>(0, 0).determinant() < 0.0;
    let mut tri: Vec<u32> = indices.iter().map(|i| i + base).collect();
    if mirrored {
        for t in tri.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
    }
    match reader.read_normals().map(Iterator::collect::<Vec<[f32; 3]>>) {
        Some(normals) if normals.len() == positions.len() => {
            out.normals.extend(normals.iter().map(|v| -> [f32; 3] {
                let m = normal_matrix * Vector3::from(*v);
                m.try_normalize(1e-20).unwrap_or_else(Vector3::z).into()
            }));
        }
        _ => {
            let local: Vec<u32> = tri.iter().map(|i| i - base).collect();
            out.normals.extend(area_weighted_normals(&out.positions[base as usize..], &local));
        }
    }
    out.indices.extend(tri);
    Ok(positions.len())
}

/// The bytes of a `.gltf` buffer: a `data:` URI, or a file beside the `.gltf`.
fn buffer_uri(source: &dyn ByteSource, path: &str, uri: &str) -> Result<Vec<u8>, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, payload) = rest.split_once(";base64,").ok_or("a data: buffer that is not base64")?;
        return base64::engine::general_purpose::STANDARD
            .decode(payload)
            .map_err(|e| format!("a data: buffer is not valid base64: {e}"));
    }
    if uri.contains("://") || uri.starts_with('/') {
        return Err(format!("buffer `{uri}`: only paths beside the file are read"));
    }
    let file = join(parent(path), uri).map_err(|_| format!("buffer `{uri}` escapes the source root"))?;
    source.read_all(&file).map_err(|e| format!("buffer {e}"))
}
