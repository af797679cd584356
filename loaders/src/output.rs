//! Writing results without ever leaving a half-written file or folder behind: files go to a
//! temporary sibling and are renamed into place; output folders are swapped whole.

use std::path::{Path, PathBuf};

use crate::error::LoadError;
use crate::mixture::Mixture;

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

/// What writes an output's bytes, buffered (`Send`, so a Parquet writer can own it).
pub type Writer<'a> = &'a mut (dyn std::io::Write + Send);

/// Create `path` and write it through `write`, buffered.
fn write_buffered(path: &Path, write: impl FnOnce(Writer) -> std::io::Result<()>) -> std::io::Result<()> {
    use std::io::Write;
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    write(&mut out).and_then(|()| out.flush())
}

/// Write a file atomically (temp file in the same folder, then rename).
pub fn write_file_atomic(path: &Path, bytes: &[u8]) -> Result<(), LoadError> {
    write_file_atomic_with(path, |out| out.write_all(bytes))
}

/// Write a file atomically through `write`: for outputs too large to build in memory first.
/// A failed write removes its temporary file.
pub fn write_file_atomic_with(
    path: &Path,
    write: impl FnOnce(Writer) -> std::io::Result<()>,
) -> Result<(), LoadError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| io(dir, &e))?;
    }
    let tmp = sibling(path, "tmp");
    write_buffered(&tmp, write).and_then(|()| std::fs::rename(&tmp, path)).map_err(|e| {
        std::fs::remove_file(&tmp).ok();
        io(path, &e)
    })
}

/// Write a whole folder of files atomically: build it beside `dir`, then swap it in. An
/// existing `dir` is replaced only when it is empty or was written by acego-view (it holds
/// [`MARKER`]), so a user's own folder is never deleted.
pub fn write_tree_atomic(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<(), LoadError> {
    let mut tree = TreeWriter::new(dir)?;
    for (rel, bytes) in files {
        tree.add(rel, bytes)?;
    }
    tree.finish()
}

/// A folder written file by file into a temporary sibling and swapped into place by
/// [`TreeWriter::finish`], so large outputs (report PNGs) stream to disk instead of
/// accumulating in memory, and a failed run leaves the previous output untouched.
#[derive(Debug)]
pub struct TreeWriter {
    dir: PathBuf,
    tmp: PathBuf,
    done: bool,
}

impl TreeWriter {
    /// Refuses (before writing anything) a `dir` that exists, is not empty and was not
    /// written by acego-view.
    pub fn new(dir: &Path) -> Result<Self, LoadError> {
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
        std::fs::remove_dir_all(&tmp).ok();
        // Named by the folder asked for: the temporary sibling is ours, not the user's.
        std::fs::create_dir_all(&tmp).map_err(|e| io(dir, &e))?;
        Ok(Self { dir: dir.to_path_buf(), tmp, done: false })
    }

    /// Write one file (a relative `/`-separated path inside the output).
    pub fn add(&mut self, rel: &str, bytes: &[u8]) -> Result<(), LoadError> {
        let path = self.path_of(rel)?;
        std::fs::write(&path, bytes).map_err(|e| io(&path, &e))
    }

    /// Write one file through `write`, buffered: for outputs too large to build in memory first.
    pub fn add_written(
        &mut self,
        rel: &str,
        write: impl FnOnce(Writer) -> std::io::Result<()>,
    ) -> Result<(), LoadError> {
        let path = self.path_of(rel)?;
        write_buffered(&path, write).map_err(|e| io(&path, &e))
    }

    /// Put a copy of a file (a hard link where the filesystem allows, else a copy) at `rel`;
    /// the original is never written to.
    pub fn add_copy(&mut self, rel: &str, from: &Path) -> Result<(), LoadError> {
        let path = self.path_of(rel)?;
        if std::fs::hard_link(from, &path).is_ok() {
            return Ok(());
        }
        std::fs::copy(from, &path).map(|_| ()).map_err(|e| io(from, &e))
    }

    /// The temporary location of `rel`, with its folder created.
    fn path_of(&self, rel: &str) -> Result<PathBuf, LoadError> {
        if rel.split('/').any(|p| p == ".." || p.is_empty()) {
            return Err(LoadError::file(rel.to_owned(), "not a relative path inside the output"));
        }
        let path = self.tmp.join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|e| io(parent, &e))?;
        }
        Ok(path)
    }

    /// Mark the folder as acego-view's and swap it in place of `dir`.
    pub fn finish(mut self) -> Result<(), LoadError> {
        self.add(MARKER, b"written by acego-view; safe to replace\n")?;
        let dir = self.dir.clone();
        if dir.exists() {
            let old = sibling(&dir, "old");
            std::fs::rename(&dir, &old).map_err(|e| io(&dir, &e))?;
            std::fs::rename(&self.tmp, &dir).map_err(|e| io(&dir, &e))?;
            std::fs::remove_dir_all(&old).ok();
        } else {
            if let Some(parent) = dir.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(parent).map_err(|e| io(parent, &e))?;
            }
            std::fs::rename(&self.tmp, &dir).map_err(|e| io(&dir, &e))?;
        }
        self.done = true;
        Ok(())
    }
}

impl Drop for TreeWriter {
    /// An unfinished output is removed, never half-swapped in.
    fn drop(&mut self) {
        if !self.done {
            std::fs::remove_dir_all(&self.tmp).ok();
        }
    }
}

/// Refuse an output (a file, or a folder it replaces whole) that would land inside a source
/// dataset or a robot's package root, or that is or holds one of them, the mixture's TOML or
/// its review files. The target is resolved through symlinks: its deepest existing ancestor
/// canonicalized, the rest appended, so neither a link in the path nor a folder not created
/// yet gets around it.
pub fn ensure_outside_sources(mixture: &Mixture, out: &Path) -> Result<(), LoadError> {
    check_outside(mixture, out, true)
}

/// [`ensure_outside_sources`] for the one output that is also an input: the reviewers' file
/// beside the mixture, which the GUI appends to (still never inside a dataset or package).
pub fn ensure_review_file_outside_sources(mixture: &Mixture, out: &Path) -> Result<(), LoadError> {
    check_outside(mixture, out, false)
}

fn check_outside(mixture: &Mixture, out: &Path, with_own_files: bool) -> Result<(), LoadError> {
    let target = resolve(out);
    let mut protected: Vec<(String, PathBuf)> = Vec::new();
    for s in &mixture.sources {
        let Ok(ds) = &s.dataset else { continue };
        // The dataset's own tree: a source may live anywhere (an absolute `path`).
        let root = PathBuf::from(ds.source().describe(ds.root()));
        protected.push((format!("source dataset `{}`", s.config.name), root));
    }
    let config_dir = mixture.config_path.as_deref().map_or("", crate::bytes_source::parent);
    let workspace = std::fs::canonicalize(mixture.files.describe(config_dir)).ok();
    for (name, robot) in &mixture.config.robots {
        for r in &robot.package_roots {
            let Ok(rel) = crate::bytes_source::join(config_dir, r) else { continue };
            let root = PathBuf::from(mixture.files.describe(&rel));
            // A package root at or above the mixture's own folder is the user's workspace.
            let holds_mixture = std::fs::canonicalize(&root)
                .is_ok_and(|root| workspace.as_ref().is_some_and(|w| w.starts_with(&root)));
            if !holds_mixture {
                protected.push((format!("package root of robot `{name}`"), root));
            }
        }
    }
    if with_own_files {
        protected.extend(own_files(mixture));
    }
    for (what, root) in protected {
        // Only trees on disk can be written into.
        let Ok(root) = std::fs::canonicalize(&root) else { continue };
        let clash = if target == root {
            format!("is {what}")
        } else if target.starts_with(&root) {
            format!("inside {what} ({})", root.display())
        } else if root.starts_with(&target) {
            format!("holds {what} ({}), which writing it would replace", root.display())
        } else {
            continue;
        };
        return Err(LoadError::file(out.display().to_string(), format!("{clash}; write outputs elsewhere")));
    }
    Ok(())
}

/// The mixture's own files on disk: its TOML and the reviewers' files beside it (for a bare
/// dataset folder, `FOLDER.review*.jsonl` beside the folder).
fn own_files(mixture: &Mixture) -> Vec<(String, PathBuf)> {
    let opened = PathBuf::from(mixture.files.describe(mixture.config_path.as_deref().unwrap_or("")));
    let mut files = Vec::new();
    if mixture.config_path.is_some() {
        files.push(("the mixture file".to_owned(), opened.clone()));
    }
    let (Some(dir), Some(name)) = (opened.parent(), opened.file_name().and_then(|n| n.to_str())) else {
        return files;
    };
    let stem = name.strip_suffix(".toml").unwrap_or(name);
    let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        if entry.file_name().to_str().is_some_and(|n| crate::review::is_review_file(stem, n)) {
            files.push((format!("review file {}", entry.file_name().to_string_lossy()), entry.path()));
        }
    }
    files
}

/// `p` made absolute and free of symlinks as far as it exists.
fn resolve(p: &Path) -> PathBuf {
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let mut existing = abs.as_path();
    let mut rest = Vec::new();
    loop {
        if let Ok(real) = std::fs::canonicalize(existing) {
            return rest.iter().rev().fold(real, |acc, part| acc.join(part));
        }
        match (existing.parent(), existing.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_owned());
                existing = parent;
            }
            _ => return abs,
        }
    }
}
