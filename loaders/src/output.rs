//! Writing results without ever leaving a half-written file or folder behind: files go to a
//! temporary sibling and are renamed into place; output folders are swapped whole.

use std::path::{Path, PathBuf};

use crate::error::LoadError;

/// Name of the marker file in every folder acego-view writes; only such folders are ever
/// replaced.
pub const MARKER: &str = ".acego-view-output";

fn io(path: &Path, e: &std::io::Error) -> LoadError {
    LoadError::file(path.display().to_string(), e.to_string())
}

fn sibling(path: &Path, tag: &str) -> PathBuf {
    let name = path.file_name().map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.{tag}-{}", std::process::id()))
}

/// Write a file atomically (temp file in the same folder, then rename).
pub fn write_file_atomic(path: &Path, bytes: &[u8]) -> Result<(), LoadError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| io(dir, &e))?;
    }
    let tmp = sibling(path, "tmp");
    std::fs::write(&tmp, bytes).map_err(|e| io(&tmp, &e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(path, &e)
    })
}

/// Write a whole folder of files atomically: build it beside `dir`, then swap it in. An
/// existing `dir` is replaced only when it is empty or was written by acego-view (it holds
/// [`MARKER`]), so a user's own folder is never deleted.
pub fn write_tree_atomic(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<(), LoadError> {
    if dir.exists() {
        let empty = std::fs::read_dir(dir).map_err(|e| io(dir, &e))?.next().is_none();
        if !empty && !dir.join(MARKER).exists() {
            return Err(LoadError::file(
                dir.display().to_string(),
                "exists and was not written by acego-view; refusing to replace it (choose another --out)",
            ));
        }
    }
    let tmp = sibling(dir, "tmp");
    let _ = std::fs::remove_dir_all(&tmp);
    let build = || -> Result<(), LoadError> {
        for (rel, bytes) in files {
            if rel.split('/').any(|p| p == ".." || p.is_empty()) {
                return Err(LoadError::file(rel.clone(), "not a relative path inside the output"));
            }
            let path = tmp.join(rel);
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent).map_err(|e| io(parent, &e))?;
            }
            std::fs::write(&path, bytes).map_err(|e| io(&path, &e))?;
        }
        let marker = tmp.join(MARKER);
        std::fs::write(&marker, b"written by acego-view; safe to replace\n").map_err(|e| io(&marker, &e))
    };
    if let Err(e) = build() {
        let _ = std::fs::remove_dir_all(&tmp);
        return Err(e);
    }
    if dir.exists() {
        let old = sibling(dir, "old");
        std::fs::rename(dir, &old).map_err(|e| io(dir, &e))?;
        std::fs::rename(&tmp, dir).map_err(|e| io(dir, &e))?;
        let _ = std::fs::remove_dir_all(&old);
    } else {
        if let Some(parent) = dir.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| io(parent, &e))?;
        }
        std::fs::rename(&tmp, dir).map_err(|e| io(dir, &e))?;
    }
    Ok(())
}
