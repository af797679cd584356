//! Shared by the loaders' integration tests.

use std::path::{Path, PathBuf};

/// A LeRobot-written dataset of `../shared/data/lerobot`, or `None` (with a message saying
/// the test skips) when that folder is absent.
pub fn shared(name: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/lerobot").join(name);
    p.exists().then_some(p).or_else(|| {
        eprintln!("skipping: ../shared/data/lerobot/{name} is absent");
        None
    })
}
