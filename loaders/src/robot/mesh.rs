//! Triangle meshes from STL (binary and ASCII), Wavefront OBJ (with its `.mtl` material
//! libraries) and COLLADA `.dae`, read through [`ByteSource`] and parsed by `mesh-loader`, and
//! glTF 2.0 (`.glb`, `.gltf`; see [`super::gltf`]).
//!
//! # What each format gives
//!
//! - **STL**: one mesh, three vertices per facet (not welded). The facet normals of the file
//!   are used when every one is a usable unit vector, otherwise normals are recomputed.
//! - **OBJ**: every `o`/`usemtl` group becomes part of one merged mesh. `mtllib` files are read
//!   through the same source (relative to the `.obj`, never outside the source); the diffuse
//!   colour (`Kd`, alpha from `d`) of the group with the most triangles becomes
//!   [`LoadedMesh::rgba`]. A material library that cannot be read is a warning.
//! - **COLLADA**: every `<geometry>` is merged into one mesh. `mesh-loader` applies the
//!   `<asset><unit meter="..."/>` scale and each instancing node's transform, and ignores
//!   `<up_axis>`; we deliberately leave it ignored too. The only real DAE files we have
//!   (TIAGo's collision meshes, exported by MeshLab) all say `Y_UP` while their vertices are in
//!   the same Z-up frame as the matching STL visuals: rotating them would misplace every one.
//!   The diffuse colour of the largest geometry's effect becomes [`LoadedMesh::rgba`].
//!
//! - **glTF**: see [`super::gltf`] (node transforms, Y-up to Z-up, base colour factor).
//!
//! Anything else (`.ply`, `.fbx`, ...) is an error naming the file; the robot loader turns it
//! into a missing visual.

use std::io;
use std::path::Path;

use super::gltf::{GltfUp, load_gltf};
use crate::bytes_source::{ByteSource, join};
use crate::error::LoadError;

/// An indexed triangle mesh in the mesh file's own frame and units (times the URDF scale once
/// it sits in a [`super::VisualGeometry::Mesh`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    pub positions: Vec<[f32; 3]>,
    /// One unit normal per vertex (from the file, or area-weighted face normals).
    pub normals: Vec<[f32; 3]>,
    /// Three indices per triangle, counter-clockwise seen from outside.
    pub indices: Vec<u32>,
}

/// A mesh file as loaded: its parts, and what went wrong on the way without stopping the load
/// (e.g. an unreadable `.mtl`).
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedMesh {
    /// One part for STL, OBJ and DAE (merged); one per material for glTF.
    pub parts: Vec<MeshPart>,
    pub warnings: Vec<String>,
}

/// Geometry drawn in one colour.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshPart {
    pub mesh: TriMesh,
    /// Colour from the file's material (OBJ `.mtl`, COLLADA effect, glTF base colour), if any.
    pub rgba: Option<[f32; 4]>,
}

/// Mesh formats this module reads, by lowercase file extension.
pub const SUPPORTED_EXTENSIONS: [&str; 5] = ["stl", "obj", "dae", "glb", "gltf"];

/// How to read formats that leave a choice open (per robot, from the mixture's `[robots]`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MeshOptions {
    pub gltf_up: GltfUp,
}

impl TriMesh {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Axis-aligned bounds `(min, max)`; `None` for an empty mesh.
    pub fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        let first = *self.positions.first()?;
        let mut lo = first;
        let mut hi = first;
        for p in &self.positions {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        Some((lo, hi))
    }

    /// The mesh scaled per axis (URDF `<mesh scale>`). Normals follow the inverse transpose of
    /// the scale; a mirroring scale (odd number of negative factors) also reverses every
    /// triangle so that the winding stays counter-clockwise seen from outside.
    pub fn scaled(&self, scale: [f64; 3]) -> TriMesh {
        if scale == [1.0, 1.0, 1.0] {
            return self.clone();
        }
        let s = scale.map(|v| v as f32);
        let positions = self.positions.iter().map(|p| [p[0] * s[0], p[1] * s[1], p[2] * s[2]]).collect();
        let mut indices = self.indices.clone();
        if s[0] * s[1] * s[2] < 0.0 {
            for tri in indices.chunks_exact_mut(3) {
                tri.swap(1, 2);
            }
        }
        let mut out = TriMesh { positions, normals: Vec::new(), indices };
        if s.iter().all(|v| *v != 0.0) {
            out.normals =
                self.normals.iter().map(|n| normalize([n[0] / s[0], n[1] / s[1], n[2] / s[2]])).collect();
        }
        if out.normals.len() != out.positions.len() || out.normals.contains(&[0.0; 3]) {
            out.normals = area_weighted_normals(&out.positions, &out.indices);
        }
        out
    }

    /// Check that the mesh has triangles and that every index points at a vertex.
    pub fn validate(&self) -> Result<(), String> {
        if self.positions.is_empty() || self.indices.is_empty() {
            return Err("the file holds no triangles".to_owned());
        }
        if !self.indices.len().is_multiple_of(3) {
            return Err(format!("{} indices is not a whole number of triangles", self.indices.len()));
        }
        let n = self.positions.len();
        if let Some(bad) = self.indices.iter().find(|&&i| i as usize >= n) {
            return Err(format!("index {bad} is past the {n} vertices"));
        }
        if self.normals.len() != n {
            return Err(format!("{} normals for {n} vertices", self.normals.len()));
        }
        if self.positions.iter().flatten().any(|v| !v.is_finite()) {
            return Err("a vertex coordinate is not finite".to_owned());
        }
        Ok(())
    }
}

/// Per-vertex normals as the normalized sum of the (unnormalized, hence area-weighted) normals
/// of the triangles around each vertex; `+Z` where that sum vanishes.
pub fn area_weighted_normals(positions: &[[f32; 3]], indices: &[u32]) -> Vec<[f32; 3]> {
    let mut acc = vec![[0.0f32; 3]; positions.len()];
    for tri in indices.chunks_exact(3) {
        let [a, b, c] = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        if a >= positions.len() || b >= positions.len() || c >= positions.len() {
            continue;
        }
        let n = cross(sub(positions[b], positions[a]), sub(positions[c], positions[a]));
        for v in [a, b, c] {
            for k in 0..3 {
                acc[v][k] += n[k];
            }
        }
    }
    acc.into_iter()
        .map(|n| {
            let u = normalize(n);
            if u == [0.0; 3] { [0.0, 0.0, 1.0] } else { u }
        })
        .collect()
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Unit vector, or zero when `v` is zero or not finite.
fn normalize(v: [f32; 3]) -> [f32; 3] {
    let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if len.is_finite() && len > 1e-20 { [v[0] / len, v[1] / len, v[2] / len] } else { [0.0; 3] }
}

/// Lowercase extension of a `/`-separated path (`""` when it has none).
pub fn extension(path: &str) -> String {
    let name = path.rsplit('/').next().unwrap_or(path);
    name.rsplit_once('.').map(|(_, e)| e.to_ascii_lowercase()).unwrap_or_default()
}

/// Read and parse the mesh file at `path` in `source` (STL, OBJ with `.mtl`, DAE, glTF).
pub fn load_mesh(
    source: &dyn ByteSource,
    path: &str,
    options: &MeshOptions,
) -> Result<LoadedMesh, LoadError> {
    let shown = source.describe(path);
    let ext = extension(path);
    if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
        let what = if ext.is_empty() { "a file without extension".to_owned() } else { format!("`.{ext}`") };
        return Err(LoadError::file(
            shown,
            format!("unsupported mesh format {what} (supported: STL, OBJ, DAE, glTF/GLB)"),
        ));
    }
    let bytes = source.read_all(path)?;
    let gave_up =
        |m: String| LoadError::file(shown.clone(), format!("malformed mesh (the parser gave up: {m})"));
    if ext == "glb" || ext == "gltf" {
        let parsed =
            crate::guard::guarded(|| load_gltf(source, path, &bytes, options.gltf_up)).map_err(gave_up)?;
        let (parts, notes) = parsed.map_err(|m| LoadError::file(shown.clone(), m))?;
        if parts.is_empty() {
            return Err(LoadError::file(shown, "the file holds no triangles"));
        }
        for p in &parts {
            p.mesh.validate().map_err(|m| LoadError::file(shown.clone(), m))?;
        }
        let warnings = notes.into_iter().map(|n| format!("{shown}: {n}")).collect();
        return Ok(LoadedMesh { parts, warnings });
    }
    bounded_for_the_parser(&ext, &bytes).map_err(|m| LoadError::file(shown.clone(), m))?;
    let loader = mesh_loader::Loader::default();
    let mut warnings = Vec::new();
    let scene = crate::guard::guarded(|| match ext.as_str() {
        "stl" => loader.load_stl_from_slice(&bytes, path),
        "dae" => loader.load_collada_from_slice(&bytes, path),
        _ => loader.load_obj_from_slice_with_reader(&bytes, path, |p: &Path| {
            read_companion(source, p).inspect_err(|e| warnings.push(format!("{shown}: {e}")))
        }),
    })
    .map_err(gave_up)?
    .map_err(|e| LoadError::file(shown.clone(), format!("cannot parse the mesh: {e}")))?;
    // STL facet normals are often zero or sloppy: only near-unit ones are trusted.
    let (mesh, rgba) = convert_scene(&scene, ext == "stl");
    mesh.validate().map_err(|m| LoadError::file(shown, m))?;
    Ok(LoadedMesh { parts: vec![MeshPart { mesh, rgba }], warnings })
}

/// COLLADA elements nesting deeper than this are refused: the XML parser recurses per
/// element, and 2,000 levels overflowed the stack (real scene graphs nest a few dozen).
const MAX_DAE_DEPTH: usize = 256;
/// `mtllib` statements an OBJ may hold: the parser reads and keeps the library again for
/// each (a 13 KB file naming one 450 KB library 1,000 times grew past 7 GB).
const MAX_OBJ_MTLLIBS: usize = 16;
/// Largest `<input offset>` taken (inputs per primitive: a handful in real files); the parser
/// reserves `count` × 3 × (offset + 1) indices before reading them.
const MAX_DAE_INPUTS: u64 = 64;

/// What the mesh parser would not survive, checked before it runs: an abort (stack
/// overflow, a failed allocation) cannot be caught as a panic is.
fn bounded_for_the_parser(ext: &str, bytes: &[u8]) -> Result<(), String> {
    match ext {
        "dae" => {
            let text = xml_text(bytes)?;
            let text = text.as_str();
            if let Some(line) = super::too_deep(text, MAX_DAE_DEPTH) {
                return Err(format!("elements nest deeper than {MAX_DAE_DEPTH} (line {line}); refused"));
            }
            // Every counted item takes at least two bytes of the file ("0 "); an `<input>`'s
            // offset is its place among a handful of inputs.
            let len = bytes.len() as u64;
            for name in ["count", "offset", "stride"] {
                let pattern = format!(" {name}=\"");
                for (at, _) in text.match_indices(&pattern) {
                    let tag = text[..at].rfind('<').map_or("", |open| &text[open + 1..at]);
                    let (limit, what) = if name == "offset" && tag.starts_with("input") {
                        (MAX_DAE_INPUTS, format!("the {MAX_DAE_INPUTS} inputs a primitive may have"))
                    } else {
                        (len / 2, format!("what a {len}-byte file can hold"))
                    };
                    let value = &text[at + pattern.len()..];
                    let digits = value.find('"').map_or(value, |end| &value[..end]).trim();
                    if digits.parse::<u64>().is_ok_and(|v| v > limit) {
                        let line = text[..at].matches('\n').count() + 1;
                        return Err(format!(
                            "{name}=\"{digits}\" (line {line}) is more than {what}; refused"
                        ));
                    }
                }
            }
            Ok(())
        }
        "obj" => {
            let libs =
                bytes.split(|b| *b == b'\n').filter(|l| l.trim_ascii_start().starts_with(b"mtllib")).count();
            if libs > MAX_OBJ_MTLLIBS {
                return Err(format!(
                    "{libs} `mtllib` statements (at most {MAX_OBJ_MTLLIBS} are read); refused"
                ));
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// A COLLADA file's text as the parser reads it: UTF-8, or UTF-16 after its byte-order mark.
fn xml_text(bytes: &[u8]) -> Result<String, String> {
    let utf16 = |rest: &[u8], unit: fn([u8; 2]) -> u16| {
        let units: Vec<u16> = rest.chunks_exact(2).map(|c| unit([c[0], c[1]])).collect();
        String::from_utf16(&units).map_err(|e| format!("not UTF-16 XML: {e}"))
    };
    match bytes {
        [0xFF, 0xFE, rest @ ..] => utf16(rest, u16::from_le_bytes),
        [0xFE, 0xFF, rest @ ..] => utf16(rest, u16::from_be_bytes),
        _ => String::from_utf8(bytes.to_vec()).map_err(|e| format!("not UTF-8 XML: {e}")),
    }
}

/// A file an OBJ refers to (its `.mtl`), read through the source and never outside it.
fn read_companion(source: &dyn ByteSource, p: &Path) -> io::Result<Vec<u8>> {
    let text = p.to_str().ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "not UTF-8"))?;
    let text = text.replace('\\', "/");
    if text.starts_with('/') {
        return Err(io::Error::new(
            io::ErrorKind::PermissionDenied,
            format!("material library `{text}`: absolute paths are refused"),
        ));
    }
    let path = join("", &text).map_err(|_| {
        io::Error::new(
            io::ErrorKind::PermissionDenied,
            format!("material library `{text}` escapes the source root"),
        )
    })?;
    source
        .read_all(&path)
        .map_err(|e| io::Error::new(io::ErrorKind::NotFound, format!("material library {e}")))
}

/// Merge every mesh of a scene into one [`TriMesh`]; the colour of the largest part's material.
fn convert_scene(scene: &mesh_loader::Scene, check_file_normals: bool) -> (TriMesh, Option<[f32; 4]>) {
    let mut out = TriMesh::default();
    let mut best: Option<(usize, [f32; 4])> = None;
    for (i, m) in scene.meshes.iter().enumerate() {
        if m.faces.is_empty() || m.vertices.is_empty() {
            continue;
        }
        let base = out.positions.len() as u32;
        out.positions.extend_from_slice(&m.vertices);
        let file_normals_ok = m.normals.len() == m.vertices.len()
            && m.normals.iter().all(|n| {
                let len2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
                len2.is_finite() && (!check_file_normals || (len2 - 1.0).abs() < 1e-2) && len2 > 1e-12
            });
        let indices: Vec<u32> = m.faces.iter().flatten().copied().collect();
        if file_normals_ok {
            out.normals.extend(m.normals.iter().map(|n| normalize(*n)));
        } else {
            out.normals.extend(area_weighted_normals(&m.vertices, &indices));
        }
        out.indices.extend(indices.iter().map(|i| i + base));
        let colour = scene.materials.get(i).and_then(|mat| {
            let d = mat.color.diffuse?;
            let alpha = mat.opacity.unwrap_or(d[3]);
            Some([d[0], d[1], d[2], alpha])
        });
        if let Some(c) = colour
            && best.is_none_or(|(n, _)| m.faces.len() > n)
        {
            best = Some((m.faces.len(), c));
        }
    }
    (out, best.map(|(_, c)| c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn area_weighting_prefers_the_larger_face() {
        // Two triangles sharing vertex 0: a big one in the XY plane, a small one in the XZ plane.
        let positions =
            vec![[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 10.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]];
        let indices = vec![0, 1, 2, 0, 3, 4];
        let n = area_weighted_normals(&positions, &indices);
        // Cross products: (10,0,0)×(0,10,0) = (0,0,100) and (0,0,1)×(1,0,0) = (0,1,0).
        let expected = normalize([0.0, 1.0, 100.0]);
        for k in 0..3 {
            assert!((n[0][k] - expected[k]).abs() < 1e-6, "{:?} vs {expected:?}", n[0]);
        }
        assert_eq!(n[1], [0.0, 0.0, 1.0]);
        assert_eq!(n[3], [0.0, 1.0, 0.0]);
    }

    #[test]
    fn mirroring_scale_flips_winding_and_keeps_normals_outward() {
        let m = TriMesh {
            positions: vec![[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]],
            normals: vec![[0.0, 0.0, 1.0]; 3],
            indices: vec![0, 1, 2],
        };
        let s = m.scaled([1.0, 1.0, -2.0]);
        assert_eq!(s.positions[1], [1.0, 0.0, -2.0]);
        assert_eq!(s.indices, vec![0, 2, 1]);
        assert_eq!(s.normals[0], [0.0, 0.0, -1.0]);
        let geometric = area_weighted_normals(&s.positions, &s.indices);
        assert_eq!(geometric[0], [0.0, 0.0, -1.0]);
    }

    #[test]
    fn what_would_abort_the_parser_is_refused_before_it() {
        let deep = format!("<COLLADA>{}{}</COLLADA>", "<node>".repeat(300), "</node>".repeat(300));
        let e = bounded_for_the_parser("dae", deep.as_bytes()).unwrap_err();
        assert!(e.contains("nest deeper than 256 (line 1)"), "{e}");
        let shallow = format!("<COLLADA>{}{}</COLLADA>", "<node>".repeat(200), "</node>".repeat(200));
        assert_eq!(bounded_for_the_parser("dae", shallow.as_bytes()), Ok(()));
        // UTF-16 with its byte-order mark, which the parser reads too.
        let utf16 = |text: &str| {
            [0xFF, 0xFE]
                .into_iter()
                .chain(text.encode_utf16().flat_map(u16::to_le_bytes))
                .collect::<Vec<u8>>()
        };
        assert_eq!(bounded_for_the_parser("dae", &utf16(&shallow)), Ok(()));
        let e = bounded_for_the_parser("dae", &utf16(&deep)).unwrap_err();
        assert!(e.contains("nest deeper than 256"), "{e}");
        let counted = "<COLLADA>\n<triangles count=\"4000000000\"><p>0 1 2</p></triangles></COLLADA>";
        let e = bounded_for_the_parser("dae", counted.as_bytes()).unwrap_err();
        assert!(
            e.contains("count=\"4000000000\" (line 2) is more than what a 74-byte file can hold; refused"),
            "{e}"
        );
        let input = "<triangles count=\"1\"><input semantic=\"VERTEX\" offset=\"4000000000\"/></triangles>";
        let e = bounded_for_the_parser("dae", input.as_bytes()).unwrap_err();
        assert!(
            e.contains("offset=\"4000000000\" (line 1) is more than the 64 inputs a primitive may have"),
            "{e}"
        );
        // An accessor's offset into a shared array may be large; an input's may not.
        let accessor = format!("<accessor source=\"#a\" offset=\"90\" count=\"3\"/>{}", " ".repeat(200));
        assert_eq!(bounded_for_the_parser("dae", accessor.as_bytes()), Ok(()));
        let obj = format!("{}v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "mtllib m.mtl\n".repeat(17));
        let e = bounded_for_the_parser("obj", obj.as_bytes()).unwrap_err();
        assert_eq!(e, "17 `mtllib` statements (at most 16 are read); refused");
        assert_eq!(bounded_for_the_parser("obj", b"mtllib m.mtl\nv 0 0 0\n"), Ok(()));
    }

    #[test]
    fn extension_is_lowercased_and_taken_from_the_file_name() {
        assert_eq!(extension("a.b/c/Link.STL"), "stl");
        assert_eq!(extension("a.b/c/noext"), "");
    }
}
