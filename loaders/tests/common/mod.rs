//! Shared by the loaders' integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// A LeRobot-written dataset of `../shared/data/lerobot`, or `None` when absent (a skip with
/// a message, a failure under `ACEGO_STRICT=1`).
pub fn shared(name: &str) -> Option<PathBuf> {
    acego_testkit::shared_dataset(name)
}

/// Copy a folder tree (a dataset a test then changes or publishes beside).
pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), &target).unwrap();
        }
    }
}
