//! The robot registry (SPEC §8): ids and aliases → URDF, base and end-effector links; and the
//! robot loader: the URDF, its morphology graph and every visual with its mesh.
//!
//! Everything is read through [`ByteSource`], so this module builds for wasm32.
//!
//! # Mesh paths
//!
//! [`resolve_mesh_path`] maps a URDF `filename` to a path inside the source:
//! - `package://NAME/rest` (and `package:///NAME/rest`) → `ROOT/NAME/rest` for the first of the
//!   entry's `package_roots` where that file exists. `..` may not climb out of the root. With no
//!   roots configured, the folders from the URDF's own folder up to the source root are tried
//!   instead, each both as a root holding `NAME/` and, when its name is `NAME`, as the package
//!   itself.
//! - `file://...`, absolute paths and other URI schemes are refused.
//! - Anything else is relative to the URDF's folder. `..` is allowed as long as the path stays
//!   inside the source (the common `urdf/robot.urdf` + `../meshes/part.stl` layout).
//!
//! # Missing meshes
//!
//! A mesh that cannot be resolved or read or parsed is never an error: the visual becomes
//! [`VisualGeometry::Missing`] and [`LoadedRobot::warnings`] gets a line naming the link and the
//! filename, so the renderer draws that link as a skeleton.

mod gltf;
mod mesh;

use std::collections::HashMap;
use std::sync::Arc;

use acego_core::morphology::{ChainLinks, MorphologyError, MorphologyGraph};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

pub use self::gltf::GltfUp;
pub use self::mesh::{
    LoadedMesh, MeshOptions, MeshPart, SUPPORTED_EXTENSIONS, TriMesh, area_weighted_normals, load_mesh,
};
use crate::bytes_source::{ByteSource, join, parent};
use crate::error::LoadError;

/// One `[robots.NAME]` table of the mixture config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotEntry {
    /// URDF path, relative to the config file.
    pub urdf: String,
    /// Where the manipulation chains start; the URDF root link when absent.
    #[serde(default)]
    pub base_link: Option<String>,
    #[serde(default)]
    pub left_ee: Option<String>,
    #[serde(default)]
    pub right_ee: Option<String>,
    /// Other ids that name this robot (matched case- and punctuation-insensitively).
    #[serde(default)]
    pub aliases: Vec<String>,
    /// Folders (relative to the config file) under which `package://NAME/...` resolves.
    #[serde(default)]
    pub package_roots: Vec<String>,
    /// The up axis of the robot's glTF meshes: `"y"` (the glTF convention, turned to Z up)
    /// or `"z"` (files exported without the conversion).
    #[serde(default)]
    pub gltf_up: GltfUp,
}

/// The key robot ids are matched by: lowercase, every non-alphanumeric character dropped
/// (`"Fourier_GR-1"` → `"fouriergr1"`).
pub fn normalize_id(id: &str) -> String {
    id.chars().filter(|c| c.is_alphanumeric()).flat_map(char::to_lowercase).collect()
}

/// Robot ids and aliases → canonical name and [`RobotEntry`]; lookups are case- and
/// punctuation-insensitive (see [`normalize_id`]).
#[derive(Debug, Clone, Default)]
pub struct Registry {
    entries: Vec<(String, RobotEntry)>,
    by_key: HashMap<String, usize>,
}

impl Registry {
    /// Build the registry; two robots sharing a normalized id or alias is an error naming both.
    pub fn new(entries: impl IntoIterator<Item = (String, RobotEntry)>) -> Result<Self, LoadError> {
        Self::new_in_file("robot registry", entries)
    }

    /// As [`Registry::new`], with errors naming `file` (the mixture config the entries came from).
    pub fn new_in_file(
        file: &str,
        entries: impl IntoIterator<Item = (String, RobotEntry)>,
    ) -> Result<Self, LoadError> {
        let mut registry = Registry::default();
        for (name, entry) in entries {
            let index = registry.entries.len();
            let ids = std::iter::once((name.as_str(), "name"))
                .chain(entry.aliases.iter().map(|a| (a.as_str(), "alias")));
            for (id, role) in ids {
                let key = normalize_id(id);
                let field =
                    if role == "name" { format!("robots.{name}") } else { format!("robots.{name}.aliases") };
                if key.is_empty() {
                    return Err(LoadError::field(
                        file,
                        field,
                        format!("{role} `{id}` has no letters or digits"),
                    ));
                }
                match registry.by_key.get(&key) {
                    Some(&other) if other != index => {
                        let other_name = &registry.entries[other].0;
                        return Err(LoadError::field(
                            file,
                            field,
                            format!(
                                "{role} `{id}` of robot `{name}` and robot `{other_name}` both match `{key}` \
                                 (ids are compared lowercased without punctuation)"
                            ),
                        ));
                    }
                    Some(_) => {}
                    None => {
                        registry.by_key.insert(key, index);
                    }
                }
            }
            registry.entries.push((name, entry));
        }
        Ok(registry)
    }

    /// The canonical name and entry of the robot `id` names (its name or one of its aliases).
    pub fn lookup(&self, id: &str) -> Option<(&str, &RobotEntry)> {
        let &i = self.by_key.get(&normalize_id(id))?;
        let (name, entry) = &self.entries[i];
        Some((name.as_str(), entry))
    }

    /// Canonical names, in the order the entries were given.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|(n, _)| n.as_str())
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

/// What a `<visual>` draws.
#[derive(Debug, Clone, PartialEq)]
pub enum VisualGeometry {
    /// A mesh with the URDF `scale` already applied (shared between visuals using the same file
    /// and scale).
    Mesh(Arc<TriMesh>),
    Box {
        size: [f64; 3],
    },
    /// Along the visual frame's Z axis, centred on its origin.
    Cylinder {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    /// Along Z; `length` is the cylinder part between the two hemisphere centres.
    Capsule {
        radius: f64,
        length: f64,
    },
    /// A mesh that could not be resolved, read or parsed; drawn as a skeleton.
    Missing {
        reason: String,
    },
}

impl VisualGeometry {
    pub fn is_primitive(&self) -> bool {
        matches!(
            self,
            VisualGeometry::Box { .. }
                | VisualGeometry::Cylinder { .. }
                | VisualGeometry::Sphere { .. }
                | VisualGeometry::Capsule { .. }
        )
    }
}

/// The colour of a visual without a material, in a mesh file or the URDF.
pub const DEFAULT_RGBA: [f32; 4] = [0.7, 0.7, 0.7, 1.0];

/// One `<visual>` of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkVisual {
    pub link: String,
    /// The visual's `<origin>` in the link frame.
    pub origin: Isometry3<f64>,
    pub geometry: VisualGeometry,
    /// The URDF material's colour (inline, or a robot-level material by name), else the mesh
    /// file's own material colour, else [`DEFAULT_RGBA`].
    pub rgba: [f32; 4],
}

/// A parsed URDF with its graph and visuals.
#[derive(Debug, Clone)]
pub struct LoadedRobot {
    /// The URDF `<robot name>`, or the file stem when it has none.
    pub name: String,
    pub urdf: urdf_rs::Robot,
    pub graph: MorphologyGraph,
    /// Every `<visual>` of every link, in file order (a multi-material mesh gives one per
    /// material).
    pub visuals: Vec<LinkVisual>,
    /// Problems that did not stop the load (missing meshes, unknown materials...).
    pub warnings: Vec<String>,
}

impl LoadedRobot {
    /// Visuals whose mesh could not be loaded.
    pub fn missing(&self) -> impl Iterator<Item = &LinkVisual> {
        self.visuals.iter().filter(|v| matches!(v.geometry, VisualGeometry::Missing { .. }))
    }
}

/// Parse the URDF at `urdf_path` in `source`, build the morphology graph with the entry's links
/// and load every visual mesh (see the module docs for paths and missing meshes).
pub fn load_robot(
    source: &dyn ByteSource,
    urdf_path: &str,
    entry: &RobotEntry,
) -> Result<LoadedRobot, LoadError> {
    let shown = source.describe(urdf_path);
    let urdf = parse_urdf(source, urdf_path)?;
    let chains = ChainLinks {
        base_link: entry.base_link.as_deref(),
        left_ee: entry.left_ee.as_deref(),
        right_ee: entry.right_ee.as_deref(),
    };
    let graph = MorphologyGraph::build(&urdf, chains).map_err(|e| {
        let field = morphology_field(&e);
        LoadError::field(shown.clone(), field, e)
    })?;
    let urdf_dir = join("", urdf_path).map(|p| parent(&p).to_owned()).unwrap_or_default();
    let mut warnings = Vec::new();
    let mut meshes = MeshCache::default();
    let mut visuals = Vec::new();
    for link in &urdf.links {
        for visual in &link.visual {
            let origin = pose_to_isometry(&visual.origin);
            let parts: Vec<(VisualGeometry, Option<[f32; 4]>)> = match &visual.geometry {
                urdf_rs::Geometry::Box { size } => vec![(VisualGeometry::Box { size: **size }, None)],
                urdf_rs::Geometry::Cylinder { radius, length } => {
                    vec![(VisualGeometry::Cylinder { radius: *radius, length: *length }, None)]
                }
                urdf_rs::Geometry::Capsule { radius, length } => {
                    vec![(VisualGeometry::Capsule { radius: *radius, length: *length }, None)]
                }
                urdf_rs::Geometry::Sphere { radius } => {
                    vec![(VisualGeometry::Sphere { radius: *radius }, None)]
                }
                urdf_rs::Geometry::Mesh { filename, scale } => {
                    let scale = scale.map_or([1.0; 3], |s| *s);
                    let options = MeshOptions { gltf_up: entry.gltf_up };
                    match meshes.get(source, filename, scale, &urdf_dir, &entry.package_roots, &options) {
                        Ok((parts, notes)) => {
                            warnings.extend(notes.into_iter().map(|n| format!("link `{}`: {n}", link.name)));
                            parts.into_iter().map(|(mesh, rgba)| (VisualGeometry::Mesh(mesh), rgba)).collect()
                        }
                        Err(why) => {
                            let reason = format!("mesh `{filename}`: {why}");
                            warnings.push(format!("link `{}`: {reason}", link.name));
                            vec![(VisualGeometry::Missing { reason }, None)]
                        }
                    }
                }
            };
            let urdf_rgba = visual.material.as_ref().and_then(|m| {
                let found = material_rgba(m, &urdf.materials);
                if found.is_none() && m.texture.is_none() && !m.name.is_empty() {
                    warnings.push(format!(
                        "link `{}`: material `{}` has no colour and is not defined at robot level",
                        link.name, m.name
                    ));
                }
                found
            });
            // A multi-material mesh (glTF) is one visual per material.
            for (geometry, mesh_rgba) in parts {
                let rgba = urdf_rgba.or(mesh_rgba).unwrap_or(DEFAULT_RGBA);
                visuals.push(LinkVisual { link: link.name.clone(), origin, geometry, rgba });
            }
        }
    }
    let name = if urdf.name.is_empty() {
        let file = urdf_path.rsplit('/').next().unwrap_or(urdf_path);
        file.rsplit_once('.').map_or(file, |(stem, _)| stem).to_owned()
    } else {
        urdf.name.clone()
    };
    Ok(LoadedRobot { name, urdf, graph, visuals, warnings })
}

/// Read and parse a URDF (no graph, no meshes); errors name the file.
pub fn parse_urdf(source: &dyn ByteSource, urdf_path: &str) -> Result<urdf_rs::Robot, LoadError> {
    let shown = source.describe(urdf_path);
    let size = source.len(urdf_path)?;
    if size > MAX_URDF_BYTES {
        return Err(LoadError::file(shown, format!("{size} bytes: larger than {MAX_URDF_BYTES}, refused")));
    }
    let bytes = source.read_all(urdf_path)?;
    let text = String::from_utf8(bytes)
        .map_err(|e| LoadError::file(shown.clone(), format!("not UTF-8 text: {e}")))?;
    // The XML parser recurses per element: a hostile nesting must stop before it.
    if let Some(line) = too_deep(&text, MAX_URDF_DEPTH) {
        let message = format!("elements nest deeper than {MAX_URDF_DEPTH} (line {line}); refused");
        return Err(LoadError::file(shown, message));
    }
    let robot = urdf_rs::read_from_string(&text)
        .map_err(|e| LoadError::file(shown.clone(), format!("not a valid URDF: {e}")))?;
    if robot.links.is_empty() {
        return Err(LoadError::file(shown, "no <link> elements: not a URDF <robot>"));
    }
    check_finite(&robot).map_err(|(field, message)| LoadError::field(shown, field, message))?;
    Ok(robot)
}

/// URDFs larger than this are refused (the largest real ones are a few MB).
const MAX_URDF_BYTES: u64 = 64 << 20;
/// Element nesting deeper than this is refused (a URDF nests about 5 deep).
const MAX_URDF_DEPTH: usize = 128;

/// The line where XML elements first nest deeper than `max`, by a linear scan of the tags
/// (comments, declarations, CDATA and processing instructions do not nest).
pub(crate) fn too_deep(text: &str, max: usize) -> Option<usize> {
    let mut depth = 0usize;
    let mut rest = text;
    while let Some(open) = rest.find('<') {
        let tag = &rest[open..];
        let skip_to = |end: &str| tag.find(end).map_or(tag.len(), |i| i + end.len());
        let len = if tag.starts_with("<!--") {
            skip_to("-->")
        } else if tag.starts_with("<![CDATA[") {
            skip_to("]]>")
        } else if tag.starts_with("<?") || tag.starts_with("<!") {
            skip_to(">")
        } else {
            let len = skip_to(">");
            if tag.starts_with("</") {
                depth = depth.saturating_sub(1);
            } else if !tag[..len].ends_with("/>") {
                depth += 1;
                if depth > max {
                    return Some(text[..text.len() - rest.len() + open].matches('\n').count() + 1);
                }
            }
            len
        };
        rest = &tag[len..];
    }
    None
}

/// Every number that places or sizes something is finite (a NaN origin would poison forward
/// kinematics and never converge in rotation routines); `Err((field, reason))`.
fn check_finite(robot: &urdf_rs::Robot) -> Result<(), (String, String)> {
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let pose = |p: &urdf_rs::Pose, field: String| -> Result<(), (String, String)> {
        if finite(&*p.xyz) && finite(&*p.rpy) {
            Ok(())
        } else {
            Err((field, format!("xyz {:?} rpy {:?}: not finite", *p.xyz, *p.rpy)))
        }
    };
    for j in &robot.joints {
        pose(&j.origin, format!("joint[{}]/origin", j.name))?;
        if !finite(&*j.axis.xyz) {
            return Err((format!("joint[{}]/axis", j.name), format!("{:?}: not finite", *j.axis.xyz)));
        }
    }
    for l in &robot.links {
        for (k, v) in l.visual.iter().enumerate() {
            let at = |what: &str| format!("link[{}]/visual[{k}]/{what}", l.name);
            pose(&v.origin, at("origin"))?;
            let sizes: Vec<f64> = match &v.geometry {
                urdf_rs::Geometry::Box { size } => size.to_vec(),
                urdf_rs::Geometry::Cylinder { radius, length }
                | urdf_rs::Geometry::Capsule { radius, length } => {
                    vec![*radius, *length]
                }
                urdf_rs::Geometry::Sphere { radius } => vec![*radius],
                urdf_rs::Geometry::Mesh { scale, .. } => scale.map_or_else(Vec::new, |s| s.to_vec()),
            };
            if !finite(&sizes) {
                return Err((at("geometry"), format!("{sizes:?}: not finite")));
            }
        }
    }
    Ok(())
}

/// The URDF element or registry field a tree problem is about.
fn morphology_field(e: &MorphologyError) -> String {
    match e {
        MorphologyError::MissingParentLink { joint, .. } => format!("joint[{joint}]/parent"),
        MorphologyError::MissingChildLink { joint, .. } => format!("joint[{joint}]/child"),
        MorphologyError::TwoParents { second, .. } => format!("joint[{second}]/child"),
        MorphologyError::NoRoot | MorphologyError::SeveralRoots(_) => "robot".to_owned(),
        MorphologyError::UnknownLink { role, .. } => match *role {
            "base" => "base_link".to_owned(),
            "left end-effector" => "left_ee".to_owned(),
            "right end-effector" => "right_ee".to_owned(),
            other => other.to_owned(),
        },
        MorphologyError::NotBelowBase { .. } => "base_link".to_owned(),
    }
}

fn pose_to_isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = *pose.xyz;
    let [r, p, yaw] = *pose.rpy;
    // URDF rpy: extrinsic X-Y-Z, R = Rz(yaw)·Ry(pitch)·Rx(roll), as nalgebra's from_euler_angles.
    Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(r, p, yaw))
}

/// The colour of a visual's material: inline `<color>`, else the robot-level material of that name.
fn material_rgba(m: &urdf_rs::Material, robot_materials: &[urdf_rs::Material]) -> Option<[f32; 4]> {
    let to_f32 = |c: &urdf_rs::Color| c.rgba.map(|v| v as f32);
    if let Some(c) = &m.color {
        return Some(to_f32(c));
    }
    robot_materials.iter().find(|r| r.name == m.name).and_then(|r| r.color.as_ref()).map(to_f32)
}

/// A mesh file's parts (each with its own colour, if the file gives one) and its warnings.
type CachedMesh = Result<(Vec<(Arc<TriMesh>, Option<[f32; 4]>)>, Vec<String>), String>;

/// Meshes by resolved path (as loaded) and by (path, scale) (as drawn), so a file used by
/// several visuals is read and parsed once.
#[derive(Default)]
struct MeshCache {
    files: HashMap<String, CachedMesh>,
    scaled: HashMap<(String, usize, [u64; 3]), Arc<TriMesh>>,
}

impl MeshCache {
    fn get(
        &mut self,
        source: &dyn ByteSource,
        filename: &str,
        scale: [f64; 3],
        urdf_dir: &str,
        roots: &[String],
        options: &MeshOptions,
    ) -> CachedMesh {
        // `resolve_mesh_path` errors are about `filename` itself: keep only their message.
        let path = resolve_mesh_path(source, filename, urdf_dir, roots).map_err(|e| match e {
            LoadError::File { message, .. } => message,
            other => other.to_string(),
        })?;
        let loaded = self
            .files
            .entry(path.clone())
            .or_insert_with(|| {
                load_mesh(source, &path, options)
                    .map(|m| (m.parts.into_iter().map(|p| (Arc::new(p.mesh), p.rgba)).collect(), m.warnings))
                    .map_err(|e| e.to_string())
            })
            .clone();
        let (parts, notes) = loaded?;
        if scale == [1.0; 3] {
            return Ok((parts, notes));
        }
        let scaled = parts
            .into_iter()
            .enumerate()
            .map(|(i, (mesh, rgba))| {
                let key = (path.clone(), i, scale.map(f64::to_bits));
                (self.scaled.entry(key).or_insert_with(|| Arc::new(mesh.scaled(scale))).clone(), rgba)
            })
            .collect();
        Ok((scaled, notes))
    }
}

/// Resolve a URDF mesh `filename` to a path inside `source` (see the module docs). `Ok` means
/// the file exists; every error names `filename`.
pub fn resolve_mesh_path(
    source: &dyn ByteSource,
    filename: &str,
    urdf_dir: &str,
    package_roots: &[String],
) -> Result<String, LoadError> {
    let original = filename;
    let filename = filename.trim();
    let refuse = |msg: String| LoadError::file(original, msg);
    if let Some(rest) = filename.strip_prefix("package://") {
        let rest = rest.trim_start_matches('/').replace('\\', "/");
        let package = rest.split('/').next().unwrap_or_default();
        if package.is_empty() || package == "." || package == ".." {
            return Err(refuse("no package name after `package://`".to_owned()));
        }
        let rel = join("", &rest).map_err(|_| refuse("`..` climbs out of the package root".to_owned()))?;
        let mut tried = Vec::new();
        let candidates: Vec<String> = if package_roots.is_empty() {
            ancestor_candidates(urdf_dir, package, &rel)
        } else {
            let mut out = Vec::new();
            for root in package_roots {
                let root = join("", root)
                    .map_err(|_| refuse(format!("package root `{root}` climbs out of the source root")))?;
                out.push(
                    join(&root, &rel)
                        .map_err(|_| refuse("`..` climbs out of the package root".to_owned()))?,
                );
            }
            out
        };
        for path in candidates {
            if source.exists(&path) {
                return Ok(path);
            }
            tried.push(source.describe(&path));
        }
        let roots = if package_roots.is_empty() {
            "no package_roots configured; searched the URDF's folder and its parents".to_owned()
        } else {
            format!("package_roots {package_roots:?}")
        };
        return Err(refuse(format!("not found ({roots}; tried {})", tried.join(", "))));
    }
    if filename.starts_with("file://") {
        return Err(refuse(
            "absolute `file://` paths are refused; use `package://` or a path relative to the URDF"
                .to_owned(),
        ));
    }
    if let Some((scheme, _)) = filename.split_once("://") {
        return Err(refuse(format!("unsupported URI scheme `{scheme}://`")));
    }
    let rel = filename.replace('\\', "/");
    let drive_letter = rel.as_bytes().get(1) == Some(&b':') && rel.as_bytes()[0].is_ascii_alphabetic();
    if rel.starts_with('/') || drive_letter {
        return Err(refuse("absolute paths are refused; use a path relative to the URDF".to_owned()));
    }
    if rel.is_empty() {
        return Err(refuse("empty mesh filename".to_owned()));
    }
    let path = join(urdf_dir, &rel).map_err(|_| refuse("`..` climbs out of the source root".to_owned()))?;
    if source.exists(&path) {
        Ok(path)
    } else {
        Err(refuse(format!("not found ({})", source.describe(&path))))
    }
}

/// Without configured roots: every folder from `urdf_dir` up to the source root, first as a
/// root holding `PACKAGE/...`, then (when the folder is named `PACKAGE`) as the package itself.
/// `rel` is `PACKAGE/...` already normalized (no `..`), so every candidate stays in its folder.
fn ancestor_candidates(urdf_dir: &str, package: &str, rel: &str) -> Vec<String> {
    let in_package = rel.strip_prefix(package).and_then(|t| t.strip_prefix('/'));
    let mut dir = join("", urdf_dir).unwrap_or_default();
    let mut out = Vec::new();
    loop {
        out.extend(join(&dir, rel).ok());
        if let Some(tail) = in_package
            && dir.rsplit('/').next() == Some(package)
        {
            out.extend(join(&dir, tail).ok());
        }
        if dir.is_empty() {
            break;
        }
        dir = parent(&dir).to_owned();
    }
    out
}
