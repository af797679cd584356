//! Byte access behind one small trait, so parsing never touches `std::fs` and the same
//! readers work on local folders, in-memory trees (tests, drag-and-drop, zip) and HTTP.
//!
//! Paths are always `/`-separated and relative to the source's root.

use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::Arc;

/// A failure to read bytes, naming the path.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum ByteError {
    #[error("{path}: not found")]
    NotFound { path: String },
    #[error("{path}: bytes {start}..{end} requested but the file has {len}")]
    OutOfRange { path: String, start: u64, end: u64, len: u64 },
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    #[error("{path}: escapes the dataset root")]
    Escapes { path: String },
    /// A directory, FIFO, socket or device where a file should be: reading it could block
    /// forever or never end.
    #[error("{path}: not a regular file (a directory, FIFO or device); refused")]
    NotRegular { path: String },
    /// Not fetched yet (remote sources): the read is retried once it arrives.
    #[error("{path}: still being fetched")]
    Pending { path: String },
}

/// A file's size and, where known, its modification time (ns since the Unix epoch).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FileStamp {
    pub len: u64,
    pub modified_ns: Option<i128>,
}

/// Read-only access to a tree of files.
pub trait ByteSource: Send + Sync + std::fmt::Debug {
    /// Size of a file in bytes.
    fn len(&self, path: &str) -> Result<u64, ByteError>;
    /// Bytes `range` of a file.
    fn read_range(&self, path: &str, range: Range<u64>) -> Result<Vec<u8>, ByteError>;
    /// Names (not paths) of the entries directly inside a folder, sorted; empty if none.
    fn list(&self, dir: &str) -> Result<Vec<String>, ByteError>;

    /// The whole file.
    fn read_all(&self, path: &str) -> Result<Vec<u8>, ByteError> {
        let len = self.len(path)?;
        self.read_range(path, 0..len)
    }

    fn exists(&self, path: &str) -> bool {
        self.len(path).is_ok()
    }

    /// Where a browser can fetch the file itself (remote sources), e.g. for a `<video>`.
    fn url(&self, _path: &str) -> Option<String> {
        None
    }

    /// A human-readable location of a path, for error messages (e.g. the full local path).
    fn describe(&self, path: &str) -> String {
        path.to_owned()
    }

    /// What identifies this version of a file without reading it: its size, and its
    /// modification time where the source knows one (a statistics table's per-episode
    /// fingerprint is made of these). Sources without times give the size alone.
    fn stamp(&self, path: &str) -> Result<FileStamp, ByteError> {
        Ok(FileStamp { len: self.len(path)?, modified_ns: None })
    }

    /// The tree at an absolute location a config names (`path = "/data/ego"`), for sources
    /// on a filesystem; `None` where an absolute path means nothing (memory, HTTP).
    fn absolute(&self, _path: &str) -> Option<Arc<dyn ByteSource>> {
        None
    }
}

/// `/data/x`, `C:\data\x` or `C:/data/x`: a path that does not hang off the config's folder.
pub fn is_absolute(path: &str) -> bool {
    let b = path.as_bytes();
    path.starts_with('/')
        || (b.len() > 2 && b[0].is_ascii_alphabetic() && b[1] == b':' && matches!(b[2], b'/' | b'\\'))
}

/// Join `/`-separated path pieces, refusing `..` that would climb out of the root.
pub fn join(base: &str, rel: &str) -> Result<String, ByteError> {
    let mut parts: Vec<&str> = base.split('/').filter(|p| !p.is_empty() && *p != ".").collect();
    for p in rel.split('/') {
        match p {
            "" | "." => {}
            ".." => {
                if parts.pop().is_none() {
                    let path = if base.is_empty() { rel.to_owned() } else { format!("{base}/{rel}") };
                    return Err(ByteError::Escapes { path });
                }
            }
            p => parts.push(p),
        }
    }
    Ok(parts.join("/"))
}

/// Folder part of a path (`a/b/c.txt` → `a/b`).
pub fn parent(path: &str) -> &str {
    path.rfind('/').map_or("", |i| &path[..i])
}

/// A source holding every file in memory.
#[derive(Debug, Clone, Default)]
pub struct MemorySource {
    files: BTreeMap<String, Arc<Vec<u8>>>,
}

impl MemorySource {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn insert(&mut self, path: &str, bytes: Vec<u8>) {
        self.files.insert(path.trim_start_matches('/').to_owned(), Arc::new(bytes));
    }

    /// Everything under `root` in `source`, in memory (paths relative to `root`): a copy a
    /// test can break, or a dropped folder held without touching the disk again.
    pub fn copy_tree(source: &dyn ByteSource, root: &str) -> Result<Self, ByteError> {
        let mut out = Self::new();
        let mut stack = vec![String::new()];
        while let Some(dir) = stack.pop() {
            for name in source.list(&join(root, &dir)?)? {
                let rel = if dir.is_empty() { name } else { format!("{dir}/{name}") };
                let path = join(root, &rel)?;
                // Folders are what `len` cannot size (not regular on a disk, absent in memory);
                // listing anything else that is not regular (a FIFO) fails.
                match source.len(&path) {
                    Ok(_) => out.insert(&rel, source.read_all(&path)?),
                    Err(ByteError::NotFound { .. } | ByteError::NotRegular { .. }) => stack.push(rel),
                    Err(e) => return Err(e),
                }
            }
        }
        Ok(out)
    }

    /// Every file and its bytes, in path order.
    pub fn files(&self) -> impl Iterator<Item = (&str, &[u8])> {
        self.files.iter().map(|(k, v)| (k.as_str(), v.as_slice()))
    }
}

impl ByteSource for MemorySource {
    fn len(&self, path: &str) -> Result<u64, ByteError> {
        self.files
            .get(path)
            .map(|b| b.len() as u64)
            .ok_or_else(|| ByteError::NotFound { path: path.to_owned() })
    }

    fn read_range(&self, path: &str, range: Range<u64>) -> Result<Vec<u8>, ByteError> {
        let bytes = self.files.get(path).ok_or_else(|| ByteError::NotFound { path: path.to_owned() })?;
        let len = bytes.len() as u64;
        if range.start > range.end || range.end > len {
            return Err(ByteError::OutOfRange {
                path: path.to_owned(),
                start: range.start,
                end: range.end,
                len,
            });
        }
        Ok(bytes[range.start as usize..range.end as usize].to_vec())
    }

    fn list(&self, dir: &str) -> Result<Vec<String>, ByteError> {
        let prefix = if dir.is_empty() { String::new() } else { format!("{}/", dir.trim_end_matches('/')) };
        let mut names: Vec<String> = self
            .files
            .keys()
            .filter_map(|k| k.strip_prefix(&prefix))
            .map(|rest| rest.split('/').next().unwrap_or(rest).to_owned())
            .collect();
        names.dedup();
        Ok(names)
    }
}

#[cfg(feature = "native")]
pub use local::LocalSource;

/// A local file the user named (a config, a review file, a statistics table), opened:
/// refused unless it is a regular file, so a FIFO or a device cannot block or flood the
/// reader.
#[cfg(feature = "native")]
pub fn open_regular_file(path: &std::path::Path) -> std::io::Result<std::fs::File> {
    if !std::fs::metadata(path)?.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file (a directory, FIFO or device)",
        ));
    }
    std::fs::File::open(path)
}

/// [`open_regular_file`], read whole.
#[cfg(feature = "native")]
pub fn read_regular_file(path: &std::path::Path) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut open_regular_file(path)?, &mut bytes)?;
    Ok(bytes)
}

#[cfg(feature = "native")]
mod local {
    use std::io::{Read, Seek, SeekFrom};
    use std::ops::Range;
    use std::path::{Path, PathBuf};

    use super::{ByteError, ByteSource};

    /// Files under a local folder.
    #[derive(Debug, Clone)]
    pub struct LocalSource {
        root: PathBuf,
    }

    impl LocalSource {
        pub fn new(root: impl Into<PathBuf>) -> Self {
            Self { root: root.into() }
        }

        pub fn root(&self) -> &Path {
            &self.root
        }

        fn full(&self, path: &str) -> PathBuf {
            self.root.join(path)
        }

        fn io(&self, path: &str, e: &std::io::Error) -> ByteError {
            if e.kind() == std::io::ErrorKind::NotFound {
                ByteError::NotFound { path: self.describe(path) }
            } else {
                ByteError::Io { path: self.describe(path), message: e.to_string() }
            }
        }
    }

    impl LocalSource {
        /// A regular file's metadata (a folder, FIFO or device is not regular: "not found"
        /// would send the user looking for a file that is there).
        fn file_metadata(&self, path: &str) -> Result<std::fs::Metadata, ByteError> {
            let meta = std::fs::metadata(self.full(path)).map_err(|e| self.io(path, &e))?;
            if meta.is_file() { Ok(meta) } else { Err(ByteError::NotRegular { path: self.describe(path) }) }
        }

        /// Open a regular file (checked before opening: opening a FIFO blocks) and its size.
        fn open_regular(&self, path: &str) -> Result<(std::fs::File, u64), ByteError> {
            self.file_metadata(path)?;
            let f = std::fs::File::open(self.full(path)).map_err(|e| self.io(path, &e))?;
            let len = f.metadata().map_err(|e| self.io(path, &e))?.len();
            Ok((f, len))
        }
    }

    impl ByteSource for LocalSource {
        fn len(&self, path: &str) -> Result<u64, ByteError> {
            Ok(self.file_metadata(path)?.len())
        }

        fn stamp(&self, path: &str) -> Result<super::FileStamp, ByteError> {
            let meta = self.file_metadata(path)?;
            let len = meta.len();
            let modified_ns = meta
                .modified()
                .ok()
                .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                .map(|d| d.as_nanos() as i128);
            Ok(super::FileStamp { len, modified_ns })
        }

        fn read_range(&self, path: &str, range: Range<u64>) -> Result<Vec<u8>, ByteError> {
            let (mut f, len) = self.open_regular(path)?;
            if range.start > range.end || range.end > len {
                return Err(ByteError::OutOfRange {
                    path: self.describe(path),
                    start: range.start,
                    end: range.end,
                    len,
                });
            }
            let mut buf = vec![0; (range.end - range.start) as usize];
            f.seek(SeekFrom::Start(range.start)).map_err(|e| self.io(path, &e))?;
            f.read_exact(&mut buf).map_err(|e| self.io(path, &e))?;
            Ok(buf)
        }

        fn read_all(&self, path: &str) -> Result<Vec<u8>, ByteError> {
            let (mut f, len) = self.open_regular(path)?;
            let mut buf = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
            f.read_to_end(&mut buf).map_err(|e| self.io(path, &e))?;
            Ok(buf)
        }

        fn list(&self, dir: &str) -> Result<Vec<String>, ByteError> {
            let entries = match std::fs::read_dir(self.full(dir)) {
                Ok(entries) => entries,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
                Err(e) => return Err(self.io(dir, &e)),
            };
            let mut names: Vec<String> = entries
                .filter_map(Result::ok)
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect();
            names.sort();
            Ok(names)
        }

        fn describe(&self, path: &str) -> String {
            self.full(path).display().to_string()
        }

        fn absolute(&self, path: &str) -> Option<std::sync::Arc<dyn ByteSource>> {
            Path::new(path).is_absolute().then(|| std::sync::Arc::new(LocalSource::new(path)) as _)
        }
    }
}
