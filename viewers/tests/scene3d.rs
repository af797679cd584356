//! The 3D view's renderers: every WGSL shader validates with naga, and a shared URDF renders
//! offscreen through wgpu (Mesa lavapipe on CI) to a reviewed snapshot, and on the CPU to the
//! same picture.

use std::collections::HashMap;
use std::path::Path;

use acego_loaders::bytes_source::LocalSource;
use acego_loaders::robot::{RobotEntry, load_robot};
use acego_viewers::scene3d::{OrbitCamera, Primitives, Scene, SceneRenderer, add_frustum, robot_scene, soft};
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

use acego_testkit::skip;

/// The KUKA arm at a bent pose with a camera frustum on its flange, framed.
fn kuka_scene() -> Option<(Scene, OrbitCamera, usize)> {
    let root = acego_testkit::shared("data/urdf/kuka_iiwa_pybullet")?;
    let entry = RobotEntry {
        urdf: "kuka_iiwa/model.urdf".into(),
        base_link: None,
        left_ee: None,
        right_ee: Some("lbr_iiwa_link_7".into()),
        aliases: vec![],
        package_roots: vec![String::new()],
        gltf_up: Default::default(),
    };
    let robot = load_robot(&LocalSource::new(&root), "kuka_iiwa/model.urdf", &entry).unwrap();
    let values = HashMap::from([("lbr_iiwa_joint_2".to_owned(), 0.6), ("lbr_iiwa_joint_4".to_owned(), -1.0)]);
    let (mut scene, poses) = robot_scene(&robot, &values, &Primitives::default());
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
    Some((scene, camera, robot.visuals.len()))
}

/// What the render must show: the arm over a good part of the view, its light-blue link lit.
fn assert_kuka_pixels(rgba: &[u8]) {
    assert_eq!(rgba.len(), 480 * 360 * 4);
    let background = [rgba[0], rgba[1], rgba[2]];
    let robot_pixels = rgba.chunks(4).filter(|p| p[..3] != background).count();
    assert!(robot_pixels > 480 * 360 / 20, "the arm covers the view: {robot_pixels} pixels");
    // KUKA link 1 is light blue in its URDF material (0.5, 0.7, 1.0): bluish lit pixels exist.
    assert!(
        rgba.chunks(4).any(|p| p[2] > 120 && u16::from(p[2]) > u16::from(p[0]) + 30),
        "lit blue link pixels"
    );
}

fn gpu_render(scene: &Scene, camera: &OrbitCamera) -> Option<Vec<u8>> {
    let Some((device, queue)) = device() else {
        skip("no wgpu adapter (install Mesa's Vulkan drivers, mesa-vulkan-drivers, for lavapipe)");
        return None;
    };
    let mut renderer = SceneRenderer::new(&device);
    renderer.render(&device, &queue, scene, camera, [480, 360]);
    let (w, h, rgba) = renderer.read_back(&device, &queue).unwrap();
    assert_eq!((w, h), (480, 360));
    Some(rgba)
}

#[test]
fn kuka_renders_offscreen() {
    let Some((scene, camera, visuals)) = kuka_scene() else { return };
    assert_eq!(scene.meshes.len(), visuals);
    let Some(rgba) = gpu_render(&scene, &camera) else { return };
    assert_kuka_pixels(&rgba);
    egui_kittest::image_snapshot(&image::RgbaImage::from_raw(480, 360, rgba).unwrap(), "scene3d_kuka");
}

/// The CPU renderer (headless reports without an adapter) draws the same picture: the same
/// reviewed snapshot within a tolerance, and close to the GPU render pixel for pixel.
#[test]
fn kuka_renders_on_the_cpu() {
    let Some((scene, camera, _)) = kuka_scene() else { return };
    let cpu = soft::render(&scene, &camera, [480, 360]);
    assert_kuka_pixels(&cpu);
    let image = image::RgbaImage::from_raw(480, 360, cpu.clone()).unwrap();
    let options = egui_kittest::SnapshotOptions::new().threshold(1.0).max_failed_pixels(480 * 360 / 100);
    egui_kittest::image_snapshot_options(&image, "scene3d_kuka", &options);
    let Some(gpu) = gpu_render(&scene, &camera) else { return };
    let diff: Vec<u32> = cpu.iter().zip(&gpu).map(|(a, b)| u32::from(a.abs_diff(*b))).collect();
    let mean = f64::from(diff.iter().sum::<u32>()) / diff.len() as f64;
    let off = diff.chunks(4).filter(|d| d.iter().any(|&v| v > 32)).count();
    // Edges may land a pixel apart; the picture may not.
    assert!(mean < 1.0, "mean difference {mean} per channel");
    assert!(off < 480 * 360 / 100, "{off} pixels differ by more than 32");
}

/// A URDF whose visuals are glTF (`loaders/tests/data/glb_robot`) draws its meshes, not a
/// skeleton: the red cube and the green tab show, lit, on both renderers.
#[test]
fn gltf_visuals_render_as_meshes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../loaders/tests/data/glb_robot");
    let entry = RobotEntry {
        urdf: "glbbot/urdf/glbbot.urdf".into(),
        base_link: None,
        left_ee: None,
        right_ee: None,
        aliases: vec![],
        package_roots: vec![String::new()],
        gltf_up: Default::default(),
    };
    let robot = load_robot(&LocalSource::new(&root), "glbbot/urdf/glbbot.urdf", &entry).unwrap();
    assert!(robot.missing().next().is_none(), "{:?}", robot.warnings);
    let (scene, _) = robot_scene(&robot, &HashMap::new(), &Primitives::default());
    assert_eq!(scene.meshes.len(), 4, "two visuals of two materials");
    // From the +X, -Y side, where the green tabs stick out of the cubes.
    let camera = OrbitCamera { yaw: -2.2, ..OrbitCamera::framing(&scene, [0.0, 0.0, 1.0]) };
    let count = |rgba: &[u8], red: bool| {
        rgba.chunks(4)
            .filter(|p| {
                let (main, other) = if red { (p[0], p[1]) } else { (p[1], p[0]) };
                main > 60 && u16::from(main) > 2 * u16::from(other) && u16::from(main) > 2 * u16::from(p[2])
            })
            .count()
    };
    let mut renders = vec![("cpu", soft::render(&scene, &camera, [480, 360]))];
    renders.extend(gpu_render(&scene, &camera).map(|g| ("gpu", g)));
    for (name, rgba) in renders {
        let (red, green) = (count(&rgba, true), count(&rgba, false));
        assert!(red > 480 * 360 / 50, "{name}: {red} red cube pixels");
        assert!(green > 200, "{name}: {green} green tab pixels");
    }
}
