//! What the fuzz targets share: inputs made of several files, framed as a sequence of
//! little-endian u32 lengths each followed by that many bytes (`fuzz/seeds.py` writes seeds in
//! this form from the shared data); a short or missing part reads as empty.

use std::sync::Arc;

use acego_loaders::bytes_source::{ByteSource, MemorySource};

/// Splits a framed input into `n` parts.
pub fn parts(mut data: &[u8], n: usize) -> Vec<&[u8]> {
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let Some((len, rest)) = data.split_first_chunk::<4>() else {
            out.push(&[][..]);
            continue;
        };
        let len = (u32::from_le_bytes(*len) as usize).min(rest.len());
        let (part, rest) = rest.split_at(len);
        out.push(part);
        data = rest;
    }
    out
}

/// An in-memory file tree.
pub fn tree(files: &[(&str, &[u8])]) -> Arc<dyn ByteSource> {
    let mut m = MemorySource::new();
    for (path, bytes) in files {
        m.insert(path, bytes.to_vec());
    }
    Arc::new(m)
}
