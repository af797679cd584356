//! Test support shared by every crate of the workspace, so that "skip here, fail in CI" is one
//! rule in one place: a test that needs something absent (the `../shared` data, a wgpu adapter,
//! the LeRobot library, the Rerun CLI, Python) skips with a message, unless `ACEGO_STRICT=1`
//! (set by `.ci/run`), where the skip is a failure.

use std::path::{Path, PathBuf};

/// Whether skips are failures (`ACEGO_STRICT=1`).
pub fn strict() -> bool {
    std::env::var("ACEGO_STRICT").is_ok_and(|v| v == "1")
}

/// Records that a test cannot run here: a message, or a panic under `ACEGO_STRICT=1`.
/// Returns `true` so callers can write `if absent && skip(..) { return; }`.
pub fn skip(what: &str) -> bool {
    assert!(!strict(), "ACEGO_STRICT=1 and {what}");
    eprintln!("skipping: {what}");
    true
}

/// The repository's root folder.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `../shared/<rel>` beside the repository, or `None` after [`skip`] when it is absent.
pub fn shared(rel: &str) -> Option<PathBuf> {
    let p = repo_root().join("../shared").join(rel);
    if p.exists() {
        return Some(p);
    }
    skip(&format!("../shared/{rel} is absent"));
    None
}

/// A LeRobot-written dataset of `../shared/data/lerobot`.
pub fn shared_dataset(name: &str) -> Option<PathBuf> {
    shared(&format!("data/lerobot/{name}"))
}

/// A program on PATH that runs (`PROGRAM --version` succeeds), or `None` after [`skip`].
pub fn program(name: &str, why: &str) -> Option<PathBuf> {
    let runs = std::process::Command::new(name).arg("--version").output().is_ok_and(|o| o.status.success());
    if runs {
        return Some(PathBuf::from(name));
    }
    skip(&format!("`{name}` is not on PATH ({why})"));
    None
}
