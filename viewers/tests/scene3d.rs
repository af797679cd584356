//! The 3D view's renderer: every WGSL shader validates with naga, and a shared URDF renders
//! offscreen through wgpu (Mesa lavapipe on CI) to a reviewed snapshot.

use std::collections::HashMap;
use std::path::Path;

use acego_loaders::bytes_source::LocalSource;
use acego_loaders::robot::{RobotEntry, load_robot};
use acego_viewers::scene3d::{OrbitCamera, Primitives, SceneRenderer, add_frustum, robot_scene};
use egui_wgpu::wgpu;

#[test]
fn every_wgsl_file_validates() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shaders");
    // The shared declarations go in front of every shader, as the renderer puts them.
    let globals = std::fs::read_to_string(dir.join("globals.wgsl")).unwrap();
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "wgsl") && !path.ends_with("globals.wgsl") {
            let source = globals.clone() + &std::fs::read_to_string(&path).unwrap();
            let module = naga::front::wgsl::parse_str(&source)
                .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&source)));
            naga::valid::Validator::new(
                naga::valid::ValidationFlags::all(),
                naga::valid::Capabilities::all(),
            )
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}: {e:?}", path.display()));
            assert!(
                module.entry_points.iter().any(|e| e.name == "vs_main")
                    && module.entry_points.iter().any(|e| e.name == "fs_main")
            );
            n += 1;
        }
    }
    assert_eq!(n, 2, "mesh.wgsl and line.wgsl (after globals.wgsl)");
}

fn device() -> Option<(wgpu::Device, wgpu::Queue)> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())).ok()?;
    pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).ok()
}

#[test]
fn kuka_renders_offscreen() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/urdf/kuka_iiwa_pybullet");
    if !root.exists() {
        eprintln!("skipping: {} is absent", root.display());
        return;
    }
    let Some((device, queue)) = device() else {
        panic!("no wgpu adapter: install Mesa's Vulkan drivers (mesa-vulkan-drivers) for lavapipe");
    };
    let entry = RobotEntry {
        urdf: "kuka_iiwa/model.urdf".into(),
        base_link: None,
        left_ee: None,
        right_ee: Some("lbr_iiwa_link_7".into()),
        aliases: vec![],
        package_roots: vec![String::new()],
    };
    let robot = load_robot(&LocalSource::new(&root), "kuka_iiwa/model.urdf", &entry).unwrap();
    let values = HashMap::from([("lbr_iiwa_joint_2".to_owned(), 0.6), ("lbr_iiwa_joint_4".to_owned(), -1.0)]);
    let (mut scene, poses) = robot_scene(&robot, &values, &Primitives::default());
    assert_eq!(scene.meshes.len(), robot.visuals.len());
    let k = acego_core::camera::Intrinsics {
        fx: 250.0,
        fy: 250.0,
        cx: 160.0,
        cy: 120.0,
        width: 320.0,
        height: 240.0,
    };
    add_frustum(&mut scene, &poses["lbr_iiwa_link_7"], &k, 0.15);
    let camera = OrbitCamera::framing(&scene, [0.0, 0.0, 1.0]);
    let mut renderer = SceneRenderer::new(&device);
    renderer.render(&device, &queue, &scene, &camera, [480, 360]);
    let (w, h, rgba) = renderer.read_back(&device, &queue).unwrap();
    assert_eq!((w, h, rgba.len()), (480, 360, 480 * 360 * 4));
    let background = [rgba[0], rgba[1], rgba[2]];
    let robot_pixels = rgba.chunks(4).filter(|p| p[..3] != background).count();
    assert!(robot_pixels > 480 * 360 / 20, "the arm covers the view: {robot_pixels} pixels");
    // KUKA link 1 is light blue in its URDF material (0.5, 0.7, 1.0): bluish lit pixels exist.
    assert!(
        rgba.chunks(4).any(|p| p[2] > 120 && u16::from(p[2]) > u16::from(p[0]) + 30),
        "lit blue link pixels"
    );
    let image = image::RgbaImage::from_raw(w, h, rgba).unwrap();
    egui_kittest::image_snapshot(&image, "scene3d_kuka");
}
