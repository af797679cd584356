//! A `.zip` (a dataset or an episode dropped on the web page) read into a [`MemorySource`].
//! The central directory is the index, as every zip tool writes it; entries are stored or
//! deflated and checked against their CRC-32. Zip64 and encrypted archives are refused
//! with a message saying so.
//!
//! A zip bomb cannot allocate more than [`MAX_UNPACKED`]: declared sizes are checked against
//! that cap and against deflate's largest ratio before anything is allocated, and inflating
//! stops one byte past the declared size.
#![warn(clippy::indexing_slicing, clippy::arithmetic_side_effects)]

use std::io::Read;

use crate::bytes_source::{MemorySource, join};
use crate::error::LoadError;

/// Most bytes all entries of one archive may unpack to (the web page holds them in memory).
pub const MAX_UNPACKED: u64 = 4 << 30;
/// Deflate cannot expand more than 1032:1.
const MAX_RATIO: u64 = 1032;

const EOCD: u32 = 0x0605_4b50;
const CENTRAL: u32 = 0x0201_4b50;
const LOCAL: u32 = 0x0403_4b50;

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(at..at.checked_add(2)?)?.try_into().ok()?))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at.checked_add(4)?)?.try_into().ok()?))
}

/// Every file of the archive `bytes` (called `name` in errors), by its path inside.
pub fn read_zip(name: &str, bytes: &[u8]) -> Result<MemorySource, LoadError> {
    let bad = |what: String| LoadError::file(name, what);
    let truncated = || bad("truncated zip archive".into());
    let search_from = bytes.len().saturating_sub(22 + 0xFFFF);
    let eocd = (search_from..=bytes.len().saturating_sub(22))
        .rev()
        .find(|&i| u32_at(bytes, i) == Some(EOCD))
        .ok_or_else(|| bad("not a zip archive (no end-of-central-directory record)".into()))?;
    let entries = u16_at(bytes, eocd.saturating_add(10)).ok_or_else(truncated)?;
    let offset = u32_at(bytes, eocd.saturating_add(16)).ok_or_else(truncated)?;
    if entries == 0xFFFF || offset == 0xFFFF_FFFF {
        return Err(bad("zip64 archives are not supported; zip it without zip64 (under 4 GiB)".into()));
    }
    let mut files = MemorySource::new();
    let mut unpacked = 0u64;
    let mut at = offset as usize;
    for _ in 0..entries {
        if u32_at(bytes, at) != Some(CENTRAL) {
            return Err(bad(format!("corrupt central directory at byte {at}")));
        }
        let field = |o: usize| u16_at(bytes, at.saturating_add(o)).map(usize::from).ok_or_else(truncated);
        let (flags, method) = (field(8)?, field(10)?);
        let crc = u32_at(bytes, at.saturating_add(16)).ok_or_else(truncated)?;
        let packed = u32_at(bytes, at.saturating_add(20)).ok_or_else(truncated)? as usize;
        let size = u32_at(bytes, at.saturating_add(24)).ok_or_else(truncated)? as usize;
        let (name_len, extra_len, comment_len) = (field(28)?, field(30)?, field(32)?);
        let local = u32_at(bytes, at.saturating_add(42)).ok_or_else(truncated)? as usize;
        let name_at = at.saturating_add(46);
        let path_bytes = bytes.get(name_at..name_at.saturating_add(name_len)).ok_or_else(truncated)?;
        let path = String::from_utf8_lossy(path_bytes).replace('\\', "/");
        at = name_at.saturating_add(name_len).saturating_add(extra_len).saturating_add(comment_len);
        if path.ends_with('/') {
            continue;
        }
        let entry = |what: &str| bad(format!("{path}: {what}"));
        if flags & 1 != 0 {
            return Err(entry("encrypted entries are not supported"));
        }
        let safe = join("", &path).map_err(|e| entry(&e.to_string()))?;
        unpacked = unpacked.saturating_add(size as u64);
        if unpacked > MAX_UNPACKED {
            return Err(entry(&format!(
                "the archive unpacks to more than {} GiB; refused",
                MAX_UNPACKED >> 30
            )));
        }
        if method == 8 && size as u64 > (packed as u64).saturating_mul(MAX_RATIO).saturating_add(64) {
            return Err(entry(&format!(
                "declares {size} bytes from {packed} compressed: impossible for deflate"
            )));
        }
        if u32_at(bytes, local) != Some(LOCAL) {
            return Err(entry("corrupt local header"));
        }
        let start = local
            .saturating_add(30)
            .saturating_add(usize::from(u16_at(bytes, local.saturating_add(26)).ok_or_else(truncated)?))
            .saturating_add(usize::from(u16_at(bytes, local.saturating_add(28)).ok_or_else(truncated)?));
        let data = bytes.get(start..start.saturating_add(packed)).ok_or_else(truncated)?;
        let content = match method {
            0 => data.to_vec(),
            8 => {
                let mut out = Vec::with_capacity(size);
                flate2::read::DeflateDecoder::new(data)
                    .take((size as u64).saturating_add(1))
                    .read_to_end(&mut out)
                    .map_err(|e| entry(&format!("cannot inflate: {e}")))?;
                out
            }
            m => {
                return Err(entry(&format!(
                    "compression method {m} is not supported (only stored and deflate)"
                )));
            }
        };
        if content.len() != size || crc32fast::hash(&content) != crc {
            return Err(entry("damaged (size or CRC-32 does not match)"));
        }
        files.insert(&safe, content);
    }
    Ok(files)
}
