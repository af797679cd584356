//! Helpers shared by the app's integration tests.
#![allow(dead_code)]

use std::path::Path;

/// Copy a folder tree (a dataset a test may then break or save next to).
pub fn copy_dir(src: &Path, dst: &Path) {
    let mut stack = vec![src.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let to = dst.join(p.strip_prefix(src).unwrap());
            if p.is_dir() {
                stack.push(p);
            } else {
                std::fs::create_dir_all(to.parent().unwrap()).unwrap();
                std::fs::copy(&p, &to).unwrap();
            }
        }
    }
}

/// An empty folder of the test target's temp dir, named `name` (emptied if it was there).
pub fn tmp(name: &str) -> std::path::PathBuf {
    let p = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::remove_dir_all(&p).ok();
    std::fs::create_dir_all(&p).unwrap();
    p
}

/// Call `f` with every file under a folder.
pub fn walk(dir: &Path, f: &mut dyn FnMut(&Path)) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() { walk(&p, f) } else { f(&p) }
    }
}

/// Number of files under a folder.
pub fn file_count(dir: &Path) -> usize {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .map(|p| if p.is_dir() { file_count(&p) } else { 1 })
        .sum()
}

pub use acego_testkit::skip;

/// Run the built binary, the demo cached per target dir (not in the user's cache).
pub fn acego(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_acego-view"))
        .args(args)
        .env("ACEGO_VIEW_CACHE", concat!(env!("CARGO_TARGET_TMPDIR"), "/acego-cache"))
        .output()
        .expect("run acego-view")
}

/// A dataset of `../shared/data/lerobot`, or `None` when absent (a failure under ACEGO_STRICT).
pub fn shared(name: &str) -> Option<std::path::PathBuf> {
    acego_testkit::shared_dataset(name)
}

/// The Python of a virtual environment with the LeRobot library: `$ACEGO_LEROBOT_PYTHON`,
/// else `~/.cache/acego-view-lerobot/bin/python` (what tests/lerobot/install.sh makes).
pub fn lerobot_python() -> Option<std::path::PathBuf> {
    let candidates = [
        std::env::var_os("ACEGO_LEROBOT_PYTHON").map(std::path::PathBuf::from),
        std::env::var_os("HOME")
            .map(|h| std::path::PathBuf::from(h).join(".cache/acego-view-lerobot/bin/python")),
    ];
    let found = candidates.into_iter().flatten().find(|p| {
        std::process::Command::new(p)
            .args(["-c", "import lerobot"])
            .output()
            .is_ok_and(|o| o.status.success())
    });
    if found.is_none() {
        skip("the LeRobot library is not installed (tests/lerobot/install.sh)");
    }
    found
}

/// Whether a wgpu adapter exists (probed once per test binary).
fn gpu_available() -> bool {
    static AVAILABLE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *AVAILABLE.get_or_init(|| match acego_view::render::gpu() {
        Ok(_) => true,
        Err(e) => !skip(&format!("no wgpu adapter ({e}): the CPU renderer draws instead")),
    })
}

/// Whether pixel tests draw on the CPU: where no adapter exists (a failure under
/// `ACEGO_STRICT=1`, so CI never silently drops the wgpu variants), or with
/// `ACEGO_TEST_RENDERER=cpu`.
pub fn cpu_rendering() -> bool {
    std::env::var("ACEGO_TEST_RENDERER").is_ok_and(|v| v == "cpu") || !gpu_available()
}

/// The renderer for tests that need pixels: a fresh wgpu device, or the CPU rasteriser.
pub fn renderer() -> acego_view::render::Renderer {
    use acego_view::render::Renderer;
    if cpu_rendering() {
        return Renderer::Cpu;
    }
    Renderer::Gpu(acego_view::render::gpu().expect("probed above"))
}

/// The CPU rasteriser matches the lavapipe snapshots to within kittest's threshold 1.0 but
/// for a few pixels (measured: at most 13 of 1.36 M above 1.0, on the morphology tab, none
/// above 3.0); wgpu is held to the default.
pub fn cpu_snapshot_options() -> egui_kittest::SnapshotOptions {
    egui_kittest::SnapshotOptions::new().threshold(1.0).max_failed_pixels(32)
}

/// Compare with the reviewed snapshot `name`, with the renderer's tolerance.
pub fn snapshot<S>(h: &mut egui_kittest::Harness<'_, S>, name: &str) {
    if cpu_rendering() {
        h.snapshot_options(name, &cpu_snapshot_options());
    } else {
        h.snapshot(name);
    }
}
