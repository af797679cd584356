//! Shared by the loaders' integration tests.

use std::path::PathBuf;

/// A LeRobot-written dataset of `../shared/data/lerobot`, or `None` when absent (a skip with
/// a message, a failure under `ACEGO_STRICT=1`).
pub fn shared(name: &str) -> Option<PathBuf> {
    acego_testkit::shared_dataset(name)
}
