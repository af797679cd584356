//! The robot registry and loader against real URDFs with their meshes (`../shared/data/urdf`),
//! the bundled bimanual robot, and broken inputs.

use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use acego_loaders::LoadError;
use acego_loaders::bytes_source::{ByteError, ByteSource, LocalSource, MemorySource};
use acego_loaders::robot::{
    DEFAULT_RGBA, LoadedRobot, Registry, RobotEntry, TriMesh, VisualGeometry, load_mesh, load_robot,
    normalize_id, parse_urdf, resolve_mesh_path,
};

fn urdf_data() -> Option<PathBuf> {
    acego_testkit::shared("data/urdf")
}

fn entry(urdf: &str) -> RobotEntry {
    RobotEntry {
        urdf: urdf.to_owned(),
        base_link: None,
        left_ee: None,
        right_ee: None,
        aliases: Vec::new(),
        package_roots: vec![String::new()],
        gltf_up: Default::default(),
    }
}

/// `<visual>` elements in the text, not counting commented-out ones.
fn count_visual_elements(text: &str) -> usize {
    let mut rest = text;
    let mut uncommented = String::new();
    while let Some(start) = rest.find("<!--") {
        uncommented.push_str(&rest[..start]);
        rest = rest[start..].find("-->").map_or("", |end| &rest[start + end + 3..]);
    }
    uncommented.push_str(rest);
    uncommented
        .match_indices("<visual")
        .filter(|(i, m)| {
            let next = uncommented[i + m.len()..].chars().next();
            matches!(next, Some('>' | '/' | ' ' | '\t' | '\n' | '\r'))
        })
        .count()
}

/// Mesh filenames of every `<visual>`, with the link.
fn visual_mesh_filenames(robot: &urdf_rs::Robot) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for link in &robot.links {
        for v in &link.visual {
            if let urdf_rs::Geometry::Mesh { filename, .. } = &v.geometry {
                out.push((link.name.clone(), filename.clone()));
            }
        }
    }
    out
}

fn assert_mesh_sane(m: &TriMesh, what: &str) {
    assert!(!m.positions.is_empty(), "{what}: no vertices");
    assert_eq!(m.indices.len() % 3, 0, "{what}: indices not triangles");
    assert!(!m.indices.is_empty(), "{what}: no triangles");
    assert_eq!(m.normals.len(), m.positions.len(), "{what}: normals per vertex");
    assert!(m.indices.iter().all(|&i| (i as usize) < m.positions.len()), "{what}: index out of range");
    for n in &m.normals {
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        assert!((len - 1.0).abs() < 1e-3, "{what}: normal {n:?} is not unit");
    }
}

struct Checked {
    robot: LoadedRobot,
    meshes: usize,
    primitives: usize,
}

/// Load a robot from one of the data folders and check what every real robot must satisfy.
fn load_and_check(folder: &Path, urdf_rel: &str) -> Checked {
    let source = LocalSource::new(folder);
    let robot = load_robot(&source, urdf_rel, &entry(urdf_rel)).unwrap_or_else(|e| panic!("{e}"));
    let text = std::fs::read_to_string(folder.join(urdf_rel)).unwrap();
    assert_eq!(robot.visuals.len(), count_visual_elements(&text), "{urdf_rel}: one LinkVisual per <visual>");
    let urdf_dir = Path::new(urdf_rel).parent().unwrap().to_str().unwrap();
    for (link, filename) in visual_mesh_filenames(&robot.urdf) {
        let path = resolve_mesh_path(&source, &filename, urdf_dir, &[String::new()])
            .unwrap_or_else(|e| panic!("link {link}: {e}"));
        assert!(folder.join(&path).is_file(), "{filename} resolved to {path}, which is not a file");
    }
    let missing: Vec<_> = robot.missing().collect();
    assert!(missing.is_empty(), "{urdf_rel}: missing meshes {missing:?}; warnings {:?}", robot.warnings);
    let mut meshes = 0;
    let mut primitives = 0;
    for v in &robot.visuals {
        match &v.geometry {
            VisualGeometry::Mesh(m) => {
                meshes += 1;
                assert_mesh_sane(m, &v.link);
            }
            g => {
                assert!(g.is_primitive(), "{g:?}");
                primitives += 1;
            }
        }
        assert!(v.rgba.iter().all(|c| (0.0..=1.0).contains(c)), "{}: rgba {:?}", v.link, v.rgba);
    }
    println!("{urdf_rel}: {} visuals, {meshes} meshes, {primitives} primitives", robot.visuals.len());
    Checked { robot, meshes, primitives }
}

fn binary_stl_triangles(path: &Path) -> usize {
    let bytes = std::fs::read(path).unwrap();
    let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
    assert_eq!(bytes.len(), 84 + 50 * n, "{} is a binary STL", path.display());
    n
}

fn mesh_of<'a>(robot: &'a LoadedRobot, link: &str, index: usize) -> &'a TriMesh {
    let v = robot.visuals.iter().filter(|v| v.link == link).nth(index).unwrap();
    match &v.geometry {
        VisualGeometry::Mesh(m) => m,
        g => panic!("{link}: {g:?}"),
    }
}

#[test]
fn so100_binary_stl() {
    let Some(data) = urdf_data() else { return };
    let folder = data.join("so100");
    let urdf = "example-robot-data/robots/so_arm_description/urdf/so100.urdf";
    let c = load_and_check(&folder, urdf);
    assert_eq!((c.meshes, c.primitives), (13, 0));
    // Independent count: the triangle count in bytes 80..84 of the binary STL.
    let base = c.robot.urdf.links.iter().find(|l| !l.visual.is_empty()).unwrap();
    let urdf_rs::Geometry::Mesh { filename, .. } = &base.visual[0].geometry else { panic!() };
    let rel = filename.strip_prefix("package://").unwrap();
    let triangles = binary_stl_triangles(&folder.join(rel));
    assert!(triangles > 1000, "{rel}: {triangles}");
    let m = mesh_of(&c.robot, &base.name, 0);
    assert_eq!(m.triangle_count(), triangles);
    assert_eq!(m.positions.len(), 3 * triangles, "STL facets are not welded");
    // Colour from the robot-level material the visual names.
    let name = &base.visual[0].material.as_ref().unwrap().name;
    let defined = c.robot.urdf.materials.iter().find(|m| &m.name == name).unwrap();
    let rgba = defined.color.as_ref().unwrap().rgba.map(|v| v as f32);
    assert_eq!(c.robot.visuals.iter().find(|v| v.link == base.name).unwrap().rgba, rgba);
    assert_ne!(rgba, DEFAULT_RGBA);
}

#[test]
fn tiago_dual_binary_stl_primitives_and_mirroring_scales() {
    let Some(data) = urdf_data() else { return };
    let folder = data.join("tiago_dual");
    let urdf = "example-robot-data/robots/tiago_description/robots/tiago_dual.urdf";
    let c = load_and_check(&folder, urdf);
    assert_eq!((c.meshes, c.primitives), (70, 41));
    assert_eq!(c.robot.graph.links.len(), 130);

    // Visuals with scales such as "1 -1 -1" (a rotation) and "1 1 -1" (a mirror): the loaded
    // mesh is the file's mesh times the scale, and a mirror also reverses the triangles so that
    // the normals still point the way the winding says.
    let source = LocalSource::new(&folder);
    let mut mirrors = 0;
    let mut checked = 0;
    for link in &c.robot.urdf.links {
        let Some(urdf_rs::Geometry::Mesh { filename, scale: Some(s) }) =
            link.visual.first().map(|v| &v.geometry)
        else {
            continue;
        };
        if **s == [1.0; 3] {
            continue;
        }
        let s = s.map(|v| v as f32);
        let raw = load_mesh(&source, filename.strip_prefix("package://").unwrap(), &Default::default())
            .unwrap()
            .parts
            .remove(0)
            .mesh;
        let scaled = mesh_of(&c.robot, &link.name, 0);
        assert_eq!(scaled.positions.len(), raw.positions.len());
        for (p, r) in scaled.positions.iter().zip(&raw.positions) {
            assert_eq!(*p, [r[0] * s[0], r[1] * s[1], r[2] * s[2]]);
        }
        let mirror = s[0] * s[1] * s[2] < 0.0;
        mirrors += usize::from(mirror);
        let expected = if mirror {
            [raw.indices[0], raw.indices[2], raw.indices[1]]
        } else {
            [0, 1, 2].map(|i| raw.indices[i])
        };
        assert_eq!(scaled.indices[..3], expected, "{} scale {s:?}", link.name);
        let agree = |m: &TriMesh| {
            m.indices
                .chunks_exact(3)
                .filter(|t| {
                    let [a, b, c] = [t[0], t[1], t[2]].map(|i| m.positions[i as usize]);
                    let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                    let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
                    let n = [
                        e1[1] * e2[2] - e1[2] * e2[1],
                        e1[2] * e2[0] - e1[0] * e2[2],
                        e1[0] * e2[1] - e1[1] * e2[0],
                    ];
                    let vn = m.normals[t[0] as usize];
                    n[0] * vn[0] + n[1] * vn[1] + n[2] * vn[2] > 0.0
                })
                .count()
        };
        // As consistent after scaling as the file itself was.
        assert_eq!(agree(scaled), agree(&raw), "{} scale {s:?}", link.name);
        assert!(agree(&raw) * 100 >= raw.triangle_count() * 90, "{}", link.name);
        checked += 1;
    }
    assert!(checked >= 10 && mirrors >= 3, "{checked} scaled visuals, {mirrors} mirrors");
}

#[test]
fn tiago_collada_collision_meshes() {
    let Some(data) = urdf_data() else { return };
    let folder = data.join("tiago_dual");
    let source = LocalSource::new(&folder);
    let urdf_path = "example-robot-data/robots/tiago_description/robots/tiago_dual.urdf";
    let robot = parse_urdf(&source, urdf_path).unwrap();
    let mut daes: Vec<String> = robot
        .links
        .iter()
        .flat_map(|l| &l.collision)
        .filter_map(|c| match &c.geometry {
            urdf_rs::Geometry::Mesh { filename, .. } if filename.ends_with(".dae") => Some(filename.clone()),
            _ => None,
        })
        .collect();
    daes.sort();
    daes.dedup();
    assert!(daes.len() >= 10, "{daes:?}");
    for filename in &daes {
        let path = resolve_mesh_path(&source, filename, "", &[String::new()]).unwrap();
        let loaded = load_mesh(&source, &path, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(loaded.parts.len(), 1, "{filename}");
        assert_mesh_sane(&loaded.parts[0].mesh, filename);
        // Independent count: the `count` of every <triangles> element in the file.
        let text = std::fs::read_to_string(folder.join(&path)).unwrap();
        let triangles: usize = text
            .match_indices("<triangles ")
            .map(|(i, _)| {
                let tag = &text[i..i + text[i..].find('>').unwrap()];
                let c = tag.split("count=\"").nth(1).unwrap();
                c[..c.find('"').unwrap()].parse::<usize>().unwrap()
            })
            .sum();
        assert_eq!(loaded.parts[0].mesh.triangle_count(), triangles, "{filename}");
    }
    // These files say <up_axis>Y_UP</up_axis> but hold Z-up vertices, like the STL visuals:
    // the loader keeps them as they are, so each lines up with its STL.
    let dir = "example-robot-data/robots/tiago_description/meshes/arm";
    for part in ["arm_1", "arm_2", "arm_3", "arm_4"] {
        let dae = load_mesh(&source, &format!("{dir}/{part}_collision.dae"), &Default::default())
            .unwrap()
            .parts
            .remove(0)
            .mesh;
        let stl = load_mesh(&source, &format!("{dir}/{part}.stl"), &Default::default())
            .unwrap()
            .parts
            .remove(0)
            .mesh;
        let text = std::fs::read_to_string(folder.join(format!("{dir}/{part}_collision.dae"))).unwrap();
        assert!(text.contains("<up_axis>Y_UP</up_axis>"));
        let (dlo, dhi) = dae.bounds().unwrap();
        let (slo, shi) = stl.bounds().unwrap();
        for k in 0..3 {
            assert!((dlo[k] - slo[k]).abs() < 0.01 && (dhi[k] - shi[k]).abs() < 0.01, "{part} axis {k}");
        }
    }
}

#[test]
fn simple_humanoid_ascii_stl() {
    let Some(data) = urdf_data() else { return };
    let folder = data.join("simple_humanoid_ascii_stl");
    let urdf = "example-robot-data/robots/simple_humanoid_description/urdf/simple_humanoid.urdf";
    let c = load_and_check(&folder, urdf);
    // The file has no <visual> at all (checked against the text in load_and_check); its only
    // mesh is a collision mesh, the ASCII STL.
    assert_eq!(c.robot.visuals.len(), 0);
    assert!(c.robot.graph.nodes.len() >= 29, "{}", c.robot.graph.nodes.len());
    let filename = c
        .robot
        .urdf
        .links
        .iter()
        .flat_map(|l| &l.collision)
        .find_map(|col| match &col.geometry {
            urdf_rs::Geometry::Mesh { filename, .. } => Some(filename.clone()),
            _ => None,
        })
        .unwrap();
    let source = LocalSource::new(&folder);
    let urdf_dir = "example-robot-data/robots/simple_humanoid_description/urdf";
    let path = resolve_mesh_path(&source, &filename, urdf_dir, &[String::new()]).unwrap();
    let text = std::fs::read_to_string(folder.join(&path)).unwrap();
    assert!(text.trim_start().starts_with("solid"), "ASCII STL");
    let facets = text.lines().filter(|l| l.trim_start().starts_with("facet normal")).count();
    let m = load_mesh(&source, &path, &Default::default()).unwrap().parts.remove(0).mesh;
    assert_mesh_sane(&m, &path);
    assert_eq!(facets, 12);
    assert_eq!(m.triangle_count(), facets);
    assert_eq!(m.positions.len(), 3 * facets);
    // A unit cube: bounds ±0.5, and the file's facet normals are axis-aligned unit vectors.
    assert_eq!(m.bounds().unwrap(), ([-0.5; 3], [0.5; 3]));
    assert!(m.normals.iter().all(|n| n.iter().filter(|c| c.abs() == 1.0).count() == 1));
}

const KUKA_URDF: &str = "kuka_iiwa/model.urdf";

#[test]
fn kuka_obj_with_mtl_and_relative_paths() {
    let Some(data) = urdf_data() else { return };
    let folder = data.join("kuka_iiwa_pybullet");
    let c = load_and_check(&folder, KUKA_URDF);
    assert_eq!((c.meshes, c.primitives), (8, 0));
    assert!(c.robot.warnings.is_empty(), "{:?}", c.robot.warnings);
    // Independent count: `f` lines of the OBJ (all triangles).
    let obj = std::fs::read_to_string(folder.join("kuka_iiwa/meshes/link_0.obj")).unwrap();
    let faces: Vec<&str> = obj.lines().filter(|l| l.starts_with("f ")).collect();
    assert!(faces.iter().all(|f| f.split_whitespace().count() == 4), "triangles only");
    let m = mesh_of(&c.robot, "lbr_iiwa_link_0", 0);
    println!("link_0.obj: {} f lines, {} vertices loaded", faces.len(), m.positions.len());
    assert_eq!(faces.len(), 3038);
    assert_eq!(m.triangle_count(), faces.len());
    // mesh-loader gives every face corner its own vertex (OBJ `v/vt/vn` triples are not shared).
    assert_eq!(m.positions.len(), 3 * faces.len());
    // The URDF's own material wins over the .mtl: link 0 names robot-level "Grey" (0.2 0.2 0.2 1),
    // link 1 "Blue" (0.5 0.7 1.0 1).
    let rgba = |link: &str| c.robot.visuals.iter().find(|v| v.link == link).unwrap().rgba;
    assert_eq!(rgba("lbr_iiwa_link_0"), [0.2, 0.2, 0.2, 1.0]);
    assert_eq!(rgba("lbr_iiwa_link_1"), [0.5, 0.7, 1.0, 1.0]);
}

/// The KUKA folder in memory, with the URDF edited by `edit` and files removed by `drop`.
fn kuka_in_memory(folder: &Path, edit: fn(String) -> String, drop: &[&str]) -> MemorySource {
    let mut mem = MemorySource::new();
    let meshes = folder.join("kuka_iiwa/meshes");
    for f in std::fs::read_dir(&meshes).unwrap() {
        let name = f.unwrap().file_name().into_string().unwrap();
        if !drop.contains(&name.as_str()) {
            mem.insert(&format!("kuka_iiwa/meshes/{name}"), std::fs::read(meshes.join(&name)).unwrap());
        }
    }
    let text = std::fs::read_to_string(folder.join(KUKA_URDF)).unwrap();
    mem.insert(KUKA_URDF, edit(text).into_bytes());
    mem
}

fn strip_visual_materials(text: String) -> String {
    ["Grey", "Blue", "Orange"].iter().fold(text, |t, n| t.replace(&format!("<material name=\"{n}\"/>"), ""))
}

#[test]
fn kuka_colour_comes_from_the_mtl_when_the_urdf_gives_none() {
    let Some(data) = urdf_data() else { return };
    let folder = data.join("kuka_iiwa_pybullet");
    let mtl = std::fs::read_to_string(folder.join("kuka_iiwa/meshes/link_0.mtl")).unwrap();
    assert!(mtl.lines().any(|l| l.trim() == "Kd 0.8 0.8 0.8") && mtl.lines().any(|l| l.trim() == "d 1"));
    let mem = kuka_in_memory(&folder, strip_visual_materials, &[]);
    let robot = load_robot(&mem, KUKA_URDF, &entry(KUKA_URDF)).unwrap();
    assert_eq!(robot.visuals.len(), 8);
    for v in &robot.visuals {
        assert_eq!(v.rgba, [0.8, 0.8, 0.8, 1.0], "{}", v.link);
    }
    // Without the .mtl file: a warning naming it, the default colour, the mesh still loads.
    let mem = kuka_in_memory(&folder, strip_visual_materials, &["link_3.mtl"]);
    let robot = load_robot(&mem, KUKA_URDF, &entry(KUKA_URDF)).unwrap();
    assert_eq!(robot.missing().count(), 0);
    assert_eq!(robot.visuals.iter().find(|v| v.link == "lbr_iiwa_link_3").unwrap().rgba, DEFAULT_RGBA);
    println!("{:#?}", robot.warnings);
    assert_eq!(robot.warnings.len(), 1, "{:?}", robot.warnings);
    assert!(robot.warnings[0].contains("lbr_iiwa_link_3") && robot.warnings[0].contains("link_3.mtl"));
}

#[test]
fn bimanual_primitives_and_six_joint_chains() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/robots/acego_bimanual");
    let source = LocalSource::new(&dir);
    let mut e = entry("acego_bimanual.urdf");
    e.left_ee = Some("left_hand_link".into());
    e.right_ee = Some("right_hand_link".into());
    let robot = load_robot(&source, "acego_bimanual.urdf", &e).unwrap();
    let text = std::fs::read_to_string(dir.join("acego_bimanual.urdf")).unwrap();
    assert_eq!(robot.visuals.len(), count_visual_elements(&text));
    assert_eq!(robot.visuals.len(), 15);
    assert!(robot.visuals.iter().all(|v| v.geometry.is_primitive()), "{:?}", robot.visuals);
    let kinds = |f: fn(&VisualGeometry) -> bool| robot.visuals.iter().filter(|v| f(&v.geometry)).count();
    assert_eq!(kinds(|g| matches!(g, VisualGeometry::Box { .. })), 7);
    assert_eq!(kinds(|g| matches!(g, VisualGeometry::Cylinder { .. })), 4);
    assert_eq!(kinds(|g| matches!(g, VisualGeometry::Sphere { .. })), 4);
    assert_eq!(robot.graph.left_chain.len(), 6);
    assert_eq!(robot.graph.right_chain.len(), 6);
    assert!(robot.warnings.is_empty(), "{:?}", robot.warnings);
    // First visual: <origin xyz="0 0 0.05"/>, box 0.3 0.4 0.1, robot-level material body_grey.
    let first = &robot.visuals[0];
    assert_eq!(first.geometry, VisualGeometry::Box { size: [0.3, 0.4, 0.1] });
    assert_eq!(first.origin.translation.vector.z, 0.05);
    assert_eq!(first.rgba, [0.55, 0.57, 0.6, 1.0]);
    // A cylinder laid along X by rpy="0 pi/2 0": its Z axis maps to +X.
    let cyl = robot.visuals.iter().find(|v| matches!(v.geometry, VisualGeometry::Cylinder { .. })).unwrap();
    let z = cyl.origin.rotation * nalgebra::Vector3::z();
    assert!((z - nalgebra::Vector3::x()).norm() < 1e-9, "{z}");
}

fn registry() -> Result<Registry, LoadError> {
    let mut gr1 = entry("gr1.urdf");
    gr1.aliases = vec!["gr1".into(), "Fourier_GR1".into()];
    let mut so100 = entry("so100.urdf");
    so100.aliases = vec!["SO-ARM100".into()];
    Registry::new([("fourier_gr1".to_owned(), gr1), ("so100".to_owned(), so100)])
}

#[test]
fn registry_lookup_by_name_alias_case_and_punctuation() {
    let r = registry().unwrap();
    assert_eq!(r.names().collect::<Vec<_>>(), ["fourier_gr1", "so100"]);
    assert_eq!(r.lookup("fourier_gr1").unwrap().0, "fourier_gr1");
    assert_eq!(r.lookup("gr1").unwrap().1.urdf, "gr1.urdf");
    assert_eq!(r.lookup("GR-1").unwrap().0, "fourier_gr1");
    assert_eq!(r.lookup("Fourier GR1").unwrap().0, "fourier_gr1");
    assert_eq!(r.lookup("so_arm_100").unwrap().0, "so100");
    assert_eq!(r.lookup("SO100").unwrap().0, "so100");
    assert!(r.lookup("gr2").is_none());
    assert!(r.lookup("").is_none());
    assert_eq!(normalize_id("Fourier_GR-1"), "fouriergr1");
}

#[test]
fn registry_duplicate_alias_across_robots_names_both() {
    let mut a = entry("a.urdf");
    a.aliases = vec!["gr1".into()];
    let mut b = entry("b.urdf");
    b.aliases = vec!["GR-1".into()];
    let err = Registry::new([("robot_a".to_owned(), a), ("robot_b".to_owned(), b)]).unwrap_err().to_string();
    assert!(err.contains("robot_a") && err.contains("robot_b") && err.contains("GR-1"), "{err}");
    // A robot whose own name and alias normalize alike is fine.
    let mut c = entry("c.urdf");
    c.aliases = vec!["Robot-C".into()];
    assert!(Registry::new([("robot_c".to_owned(), c)]).is_ok());
    // Two robot names that collide.
    let err =
        Registry::new_in_file("mix.toml", [("gr1".to_owned(), entry("x")), ("GR_1".to_owned(), entry("y"))])
            .unwrap_err()
            .to_string();
    assert!(err.starts_with("mix.toml:") && err.contains("`gr1`") && err.contains("`GR_1`"), "{err}");
}

const LINKS: &str = r#"<link name="base"/><link name="arm"/>"#;

fn urdf_with(body: &str) -> Vec<u8> {
    format!(r#"<?xml version="1.0"?><robot name="test">{body}</robot>"#).into_bytes()
}

#[test]
fn joint_with_a_missing_parent_link_names_file_and_joint() {
    let mut mem = MemorySource::new();
    mem.insert(
        "robots/bad.urdf",
        urdf_with(&format!(
            r#"{LINKS}<joint name="elbow_joint" type="revolute"><parent link="forearm"/><child link="arm"/>
               <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
        )),
    );
    let err = load_robot(&mem, "robots/bad.urdf", &entry("robots/bad.urdf")).unwrap_err();
    println!("{err}");
    let LoadError::Field { file, field, message } = &err else { panic!("{err:?}") };
    assert_eq!(file, "robots/bad.urdf");
    assert!(field.contains("elbow_joint"), "{field}");
    assert!(message.contains("elbow_joint") && message.contains("forearm"), "{message}");
}

#[test]
fn non_xml_and_unreadable_urdf_name_the_file() {
    let mut mem = MemorySource::new();
    mem.insert("junk.urdf", b"this is { not xml".to_vec());
    mem.insert("binary.urdf", vec![0xff, 0xfe, 0x00, 0x80]);
    mem.insert("other.xml", b"<?xml version=\"1.0\"?><config><a/></config>".to_vec());
    for path in ["junk.urdf", "binary.urdf", "other.xml"] {
        let err = load_robot(&mem, path, &entry(path)).unwrap_err();
        println!("{err}");
        assert!(matches!(err, LoadError::File { ref file, .. } if file == path), "{err:?}");
    }
    let err = load_robot(&mem, "absent.urdf", &entry("absent.urdf")).unwrap_err();
    assert!(err.to_string().contains("absent.urdf"), "{err}");
}

/// A source that records every path it is asked about.
#[derive(Debug)]
struct Recording<S> {
    inner: S,
    asked: Mutex<Vec<String>>,
}

impl<S: ByteSource> Recording<S> {
    fn new(inner: S) -> Self {
        Self { inner, asked: Mutex::new(Vec::new()) }
    }
    fn note(&self, path: &str) {
        self.asked.lock().unwrap().push(path.to_owned());
    }
}

impl<S: ByteSource> ByteSource for Recording<S> {
    fn len(&self, path: &str) -> Result<u64, ByteError> {
        self.note(path);
        self.inner.len(path)
    }
    fn read_range(&self, path: &str, range: Range<u64>) -> Result<Vec<u8>, ByteError> {
        self.note(path);
        self.inner.read_range(path, range)
    }
    fn list(&self, dir: &str) -> Result<Vec<String>, ByteError> {
        self.note(dir);
        self.inner.list(dir)
    }
    fn describe(&self, path: &str) -> String {
        self.inner.describe(path)
    }
}

/// A binary STL with one triangle.
fn one_triangle_stl() -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend(1u32.to_le_bytes());
    for v in [[0.0f32, 0.0, 1.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in v {
            b.extend(c.to_le_bytes());
        }
    }
    b.extend([0, 0]);
    b
}

#[test]
fn escaping_package_path_is_refused_and_never_read() {
    let mut mem = MemorySource::new();
    mem.insert("x/meshes/ok.stl", one_triangle_stl());
    let err = resolve_mesh_path(&mem, "package://x/../../etc/passwd", "", &[String::new()]).unwrap_err();
    assert!(err.to_string().contains("package://x/../../etc/passwd"), "{err}");
    // Inside the root is fine even when it leaves the package folder.
    assert_eq!(
        resolve_mesh_path(&mem, "package://y/../x/meshes/ok.stl", "", &[String::new()]).unwrap(),
        "x/meshes/ok.stl"
    );

    // On disk: a real STL just outside the source root, which a naive join would load.
    let dir =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("acego_robot_escape_{}", std::process::id()));
    let root = dir.join("root");
    std::fs::create_dir_all(root.join("x/meshes")).unwrap();
    std::fs::write(dir.join("secret.stl"), one_triangle_stl()).unwrap();
    std::fs::write(root.join("x/meshes/ok.stl"), one_triangle_stl()).unwrap();
    let visual = |f: &str| format!(r#"<visual><geometry><mesh filename="{f}"/></geometry></visual>"#);
    let urdf = format!(
        r#"<?xml version="1.0"?><robot name="esc"><link name="base">{}{}{}{}</link></robot>"#,
        visual("package://x/../../secret.stl"),
        visual("package://x/meshes/ok.stl"),
        visual("../secret.stl"),
        visual("file:///etc/passwd"),
    );
    std::fs::write(root.join("esc.urdf"), urdf).unwrap();
    let source = Recording::new(LocalSource::new(&root));
    let robot = load_robot(&source, "esc.urdf", &entry("esc.urdf")).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let geometry: Vec<bool> =
        robot.visuals.iter().map(|v| matches!(v.geometry, VisualGeometry::Missing { .. })).collect();
    assert_eq!(geometry, [true, false, true, true]);
    println!("{:#?}", robot.warnings);
    assert_eq!(robot.warnings.len(), 3, "{:?}", robot.warnings);
    assert!(robot.warnings[0].contains("base") && robot.warnings[0].contains("package://x/../../secret.stl"));
    assert!(robot.warnings[1].contains("../secret.stl") && robot.warnings[2].contains("file:///etc/passwd"));
    let asked = source.asked.lock().unwrap();
    assert!(
        asked.iter().all(|p| !p.contains("..") && !p.contains("secret") && !p.contains("etc")),
        "{asked:?}"
    );
}

#[test]
fn unsupported_and_missing_meshes_become_missing_visuals() {
    let mut mem = MemorySource::new();
    mem.insert("pkg/meshes/ok.stl", one_triangle_stl());
    mem.insert("pkg/meshes/model.glb", b"glTF\x02\x00\x00\x00".to_vec());
    mem.insert("pkg/meshes/broken.dae", b"<COLLADA><library_geometries>".to_vec());
    let urdf = urdf_with(
        r#"<link name="base">
             <visual><geometry><mesh filename="package://pkg/meshes/model.glb"/></geometry></visual>
             <visual><geometry><box size="1 2 3"/></geometry></visual>
           </link>
           <link name="arm">
             <visual><geometry><mesh filename="package://pkg/meshes/gone.stl"/></geometry></visual>
             <visual><origin xyz="1 0 0"/><geometry><mesh filename="package://pkg/meshes/ok.stl" scale="2 2 2"/></geometry>
               <material name="red"><color rgba="1 0 0 1"/></material></visual>
             <visual><geometry><mesh filename="package://pkg/meshes/broken.dae"/></geometry></visual>
           </link>
           <joint name="j" type="fixed"><parent link="base"/><child link="arm"/></joint>"#,
    );
    mem.insert("pkg/urdf/r.urdf", urdf);
    let robot = load_robot(&mem, "pkg/urdf/r.urdf", &entry("pkg/urdf/r.urdf")).unwrap();
    println!("{:#?}", robot.warnings);
    assert_eq!(robot.visuals.len(), 5);
    let missing: Vec<(&str, &str)> = robot
        .visuals
        .iter()
        .filter_map(|v| match &v.geometry {
            VisualGeometry::Missing { reason } => Some((v.link.as_str(), reason.as_str())),
            _ => None,
        })
        .collect();
    assert_eq!(missing.len(), 3, "{missing:?}");
    assert!(missing[0].1.contains(".glb"), "{missing:?}");
    assert!(missing[1].1.contains("not found"), "{missing:?}");
    assert!(missing[2].1.contains("broken.dae"), "{missing:?}");
    assert_eq!(robot.warnings.len(), 3);
    assert!(
        robot.warnings[0].contains("`base`") && robot.warnings[0].contains("model.glb"),
        "{:?}",
        robot.warnings
    );
    assert!(
        robot.warnings[1].contains("`arm`") && robot.warnings[1].contains("gone.stl"),
        "{:?}",
        robot.warnings
    );
    assert!(
        robot.warnings[2].contains("`arm`") && robot.warnings[2].contains("broken.dae"),
        "{:?}",
        robot.warnings
    );
    // The others load: the box, and the STL scaled by 2 with the inline red material.
    assert_eq!(robot.visuals[1].geometry, VisualGeometry::Box { size: [1.0, 2.0, 3.0] });
    let ok = &robot.visuals[3];
    let VisualGeometry::Mesh(m) = &ok.geometry else { panic!("{:?}", ok.geometry) };
    assert_eq!(m.positions, vec![[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]]);
    assert_eq!(m.normals, vec![[0.0, 0.0, 1.0]; 3]);
    assert_eq!(ok.rgba, [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(ok.origin.translation.vector.x, 1.0);
}

#[test]
fn resolve_package_forms_roots_and_refusals() {
    let mut mem = MemorySource::new();
    mem.insert("second/pkg/m.stl", one_triangle_stl());
    mem.insert("third/pkg/m.stl", one_triangle_stl());
    mem.insert("robots/pkg/urdf/r.urdf", Vec::new());
    mem.insert("robots/pkg/meshes/a.stl", one_triangle_stl());
    mem.insert("robots/meshes/b.stl", one_triangle_stl());
    let roots = ["first".to_owned(), "second".to_owned(), "third".to_owned()];
    // First root where the file exists; three-slash form.
    assert_eq!(resolve_mesh_path(&mem, "package://pkg/m.stl", "", &roots).unwrap(), "second/pkg/m.stl");
    assert_eq!(resolve_mesh_path(&mem, "package:///pkg/m.stl", "", &roots).unwrap(), "second/pkg/m.stl");
    let err = resolve_mesh_path(&mem, "package://pkg/none.stl", "", &roots).unwrap_err().to_string();
    assert!(err.contains("package://pkg/none.stl") && err.contains("third/pkg/none.stl"), "{err}");
    // No roots configured: the URDF's folder and its parents, also as the package itself.
    let dir = "robots/pkg/urdf";
    assert_eq!(
        resolve_mesh_path(&mem, "package://pkg/meshes/a.stl", dir, &[]).unwrap(),
        "robots/pkg/meshes/a.stl"
    );
    // Relative paths: under the URDF folder; `..` is fine inside the source, not above it.
    assert_eq!(resolve_mesh_path(&mem, "../meshes/a.stl", dir, &[]).unwrap(), "robots/pkg/meshes/a.stl");
    assert_eq!(resolve_mesh_path(&mem, "..\\..\\meshes\\b.stl", dir, &[]).unwrap(), "robots/meshes/b.stl");
    for bad in [
        "../../../../x.stl",
        "file:///robots/meshes/b.stl",
        "/robots/meshes/b.stl",
        "https://h/x.stl",
        "C:/x.stl",
    ] {
        let err = resolve_mesh_path(&mem, bad, dir, &roots).unwrap_err().to_string();
        assert!(err.contains(bad), "{err}");
    }
}

#[test]
fn collada_unit_is_applied() {
    let dae = |unit: &str| {
        format!(
            r##"<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset>{unit}<up_axis>Z_UP</up_axis></asset>
  <library_geometries><geometry id="g"><mesh>
    <source id="p"><float_array id="pa" count="9">0 0 0 1000 0 0 0 1000 0</float_array>
      <technique_common><accessor source="#pa" count="3" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>"##
        )
    };
    let mut mem = MemorySource::new();
    mem.insert("mm.dae", dae(r#"<unit meter="0.001" name="millimeter"/>"#).into_bytes());
    mem.insert("m.dae", dae("").into_bytes());
    let mm = load_mesh(&mem, "mm.dae", &Default::default()).unwrap().parts.remove(0).mesh;
    let m = load_mesh(&mem, "m.dae", &Default::default()).unwrap().parts.remove(0).mesh;
    assert_eq!(mm.bounds().unwrap().1, [1.0, 1.0, 0.0]);
    assert_eq!(m.bounds().unwrap().1, [1000.0, 1000.0, 0.0]);
    // No normals in the file: computed from the winding.
    assert_eq!(mm.normals, vec![[0.0, 0.0, 1.0]; 3]);
}

#[test]
fn mesh_counts_per_robot_for_the_record() {
    let Some(data) = urdf_data() else { return };
    let robots = [
        ("so100", "example-robot-data/robots/so_arm_description/urdf/so100.urdf"),
        ("tiago_dual", "example-robot-data/robots/tiago_description/robots/tiago_dual.urdf"),
        (
            "simple_humanoid_ascii_stl",
            "example-robot-data/robots/simple_humanoid_description/urdf/simple_humanoid.urdf",
        ),
        ("kuka_iiwa_pybullet", KUKA_URDF),
    ];
    let mut counts = HashMap::new();
    for (folder, urdf) in robots {
        let source = LocalSource::new(data.join(folder));
        let robot = load_robot(&source, urdf, &entry(urdf)).unwrap();
        let triangles: usize = robot
            .visuals
            .iter()
            .filter_map(|v| match &v.geometry {
                VisualGeometry::Mesh(m) => Some(m.triangle_count()),
                _ => None,
            })
            .sum();
        println!("{folder}: {} visuals, {triangles} mesh triangles", robot.visuals.len());
        counts.insert(folder, robot.visuals.len());
    }
    assert_eq!(counts["so100"], 13);
    assert_eq!(counts["tiago_dual"], 111);
    assert_eq!(counts["simple_humanoid_ascii_stl"], 0);
    assert_eq!(counts["kuka_iiwa_pybullet"], 8);
}

// ---------------------------------------------------------------- glTF / GLB

fn glb_robot() -> LocalSource {
    LocalSource::new(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/glb_robot"))
}

fn bounds(m: &TriMesh) -> ([f32; 3], [f32; 3]) {
    m.bounds().unwrap()
}

fn assert_close(got: [f32; 3], want: [f32; 3]) {
    for k in 0..3 {
        assert!((got[k] - want[k]).abs() < 1e-6, "{got:?} vs {want:?}");
    }
}

/// The scene of tests/data/glb_robot/make_meshes.py (written with Python's standard library):
/// a red 0.2 m cube at glTF (0, 0.1, 0) and a green quad on a child node 0.15 further along X.
#[test]
fn gltf_meshes_follow_their_nodes_turn_z_up_and_keep_the_base_colour() {
    let source = glb_robot();
    let glb = load_mesh(&source, "glbbot/meshes/parts.glb", &Default::default()).unwrap();
    // One part per material, each in its base colour.
    assert_eq!(glb.parts.len(), 2);
    let (cube, tab) = (&glb.parts[0], &glb.parts[1]);
    assert_eq!((cube.mesh.triangle_count(), cube.rgba), (12, Some([0.8, 0.1, 0.1, 1.0])));
    assert_eq!((tab.mesh.triangle_count(), tab.rgba), (2, Some([0.1, 0.8, 0.1, 1.0])));
    // glTF (x, y, z) -> URDF (x, -z, y): the cube spans z 0..0.2 (it sat on glTF y = 0); the
    // tab, on a child node 0.15 along X, spans x 0.1..0.2 and z 0.05..0.15 at y = 0.
    let (lo, hi) = bounds(&cube.mesh);
    assert_close(lo, [-0.1, -0.1, 0.0]);
    assert_close(hi, [0.1, 0.1, 0.2]);
    let (lo, hi) = bounds(&tab.mesh);
    assert_close(lo, [0.1, 0.0, 0.05]);
    assert_close(hi, [0.2, 0.0, 0.15]);
    // The quad faced glTF +Z: now -Y.
    assert_close(tab.mesh.normals[0], [0.0, -1.0, 0.0]);

    // The same scene as .gltf with a data: buffer reads the same.
    let gltf = load_mesh(&source, "glbbot/meshes/parts.gltf", &Default::default()).unwrap();
    assert_eq!(gltf.parts, glb.parts);

    // Files exported Z up keep their coordinates.
    let options = acego_loaders::robot::MeshOptions { gltf_up: acego_loaders::robot::GltfUp::Z };
    let raw = load_mesh(&source, "glbbot/meshes/parts.glb", &options).unwrap();
    let (lo, hi) = bounds(&raw.parts[0].mesh);
    assert_close(lo, [-0.1, 0.0, -0.1]);
    assert_close(hi, [0.1, 0.2, 0.1]);
}

#[test]
fn a_urdf_with_gltf_visuals_loads_them_as_meshes() {
    let robot =
        load_robot(&glb_robot(), "glbbot/urdf/glbbot.urdf", &entry("glbbot/urdf/glbbot.urdf")).unwrap();
    assert!(robot.missing().next().is_none(), "{:?}", robot.warnings);
    // Two <visual>s of two materials each.
    let got: Vec<(&str, usize, [f32; 4])> = robot
        .visuals
        .iter()
        .map(|v| {
            let VisualGeometry::Mesh(m) = &v.geometry else { panic!("{}: not a mesh", v.link) };
            (v.link.as_str(), m.triangle_count(), v.rgba)
        })
        .collect();
    let (red, green) = ([0.8, 0.1, 0.1, 1.0], [0.1, 0.8, 0.1, 1.0]);
    assert_eq!(
        got,
        [("base_link", 12, red), ("base_link", 2, green), ("arm_link", 12, red), ("arm_link", 2, green)]
    );
    // The arm's visual is scaled 2x.
    let VisualGeometry::Mesh(arm) = &robot.visuals[2].geometry else { unreachable!() };
    assert_close(bounds(arm).1, [0.2, 0.2, 0.4]);
}

#[test]
fn broken_and_escaping_gltf_files_are_errors_naming_them() {
    let base = glb_robot();
    let glb = base.read_all("glbbot/meshes/parts.glb").unwrap();
    let gltf = String::from_utf8(base.read_all("glbbot/meshes/parts.gltf").unwrap()).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&gltf).unwrap();
    let with_uri = |uri: &str| {
        let mut d = doc.clone();
        d["buffers"][0]["uri"] = uri.into();
        d.to_string().into_bytes()
    };
    let mut deep = doc.clone();
    // A node that is its own child: the walk must stop.
    deep["nodes"][1]["children"] = serde_json::json!([1]);
    let mut mem = MemorySource::new();
    mem.insert("m/cut.glb", glb[..glb.len() / 2].to_vec());
    mem.insert("m/garbage.glb", b"glTF\x02\0\0\0garbage".to_vec());
    // A declared length under the header's own 12 bytes (the fuzzer's find: the gltf crate
    // subtracts without a check).
    mem.insert("m/short.glb", b"glTF\x02\0\0\0\x04\0\0\0JSON".to_vec());
    mem.insert("m/escape.gltf", with_uri("../../secret.bin"));
    mem.insert("m/absolute.gltf", with_uri("/etc/passwd"));
    mem.insert("m/remote.gltf", with_uri("https://example.com/a.bin"));
    mem.insert("m/missing.gltf", with_uri("nowhere.bin"));
    mem.insert("m/cycle.gltf", deep.to_string().into_bytes());
    mem.insert("secret.bin", vec![0; 4096]);
    for (name, needle) in [
        ("m/cut.glb", ""),
        ("m/garbage.glb", ""),
        ("m/short.glb", "declares 4 bytes"),
        ("m/escape.gltf", "escapes"),
        ("m/absolute.gltf", "beside"),
        ("m/remote.gltf", "beside"),
        ("m/missing.gltf", "nowhere.bin"),
        ("m/cycle.gltf", ""),
    ] {
        let e = load_mesh(&mem, name, &Default::default()).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains(needle), "{name}: {e}");
    }
}

/// A GLB the `urdf_mesh` fuzz target found (gltf-json indexes an attribute past its end):
/// an error naming the file, not a panic.
#[test]
fn a_mesh_that_panics_its_parser_is_an_error_naming_it() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz");
    let e =
        load_mesh(&LocalSource::new(dir), "gltf_attribute_past_end.glb", &Default::default()).unwrap_err();
    let e = e.to_string();
    assert!(e.contains("gltf_attribute_past_end.glb") && e.contains("parser gave up"), "{e}");
}
