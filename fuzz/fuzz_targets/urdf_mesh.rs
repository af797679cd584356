//! A URDF with its meshes: the URDF is the first part; the second is served under every mesh
//! format's name (STL, OBJ, COLLADA, glTF, GLB) and loaded directly and through the robot.
#![no_main]

use acego_loaders::robot::{MeshOptions, RobotEntry, load_mesh, load_robot};
use libfuzzer_sys::fuzz_target;

const MESHES: [&str; 5] = ["r/meshes/m.stl", "r/meshes/m.obj", "r/meshes/m.dae", "r/meshes/m.gltf", "r/meshes/m.glb"];

fuzz_target!(|data: &[u8]| {
    let p = acego_fuzz::parts(data, 2);
    let mut files = vec![("r/robot.urdf", p[0])];
    files.extend(MESHES.iter().map(|m| (*m, p[1])));
    let source = acego_fuzz::tree(&files);
    for mesh in MESHES {
        let _ = load_mesh(source.as_ref(), mesh, &MeshOptions::default());
    }
    let entry = RobotEntry {
        urdf: "r/robot.urdf".into(),
        base_link: None,
        left_ee: None,
        right_ee: None,
        aliases: Vec::new(),
        package_roots: vec!["r".into()],
        gltf_up: Default::default(),
    };
    let _ = load_robot(source.as_ref(), "r/robot.urdf", &entry);
});
