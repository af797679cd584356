//! `Read + Seek` over a [`ByteSource`] file, for the mp4 demuxer: it reads only the boxes it
//! parses and seeks past `mdat`, so the reads go through a small read-ahead block instead of
//! fetching the whole file (which for a remote source would be the whole video).
#![warn(clippy::indexing_slicing, clippy::arithmetic_side_effects)]

use std::io::{self, Read, Seek, SeekFrom};

use crate::bytes_source::ByteSource;

/// Bytes fetched per read (one range request for HTTP sources).
const BLOCK: u64 = 256 << 10;
/// A demux reads each box once; a box tree that points back at itself (a child of size 0
/// inside `moov` makes re_mp4 read the same header forever: the `mp4` fuzz target's find)
/// reads without end. Past this many times the file's size, reading stops with an error.
const READ_BUDGET_FACTOR: u64 = 4;

#[derive(Debug)]
pub(super) struct SourceReader<'a> {
    source: &'a dyn ByteSource,
    path: &'a str,
    len: u64,
    pos: u64,
    block_start: u64,
    block: Vec<u8>,
    /// Bytes handed out so far, against [`READ_BUDGET_FACTOR`].
    delivered: u64,
}

impl<'a> SourceReader<'a> {
    pub(super) fn new(source: &'a dyn ByteSource, path: &'a str, len: u64) -> Self {
        SourceReader { source, path, len, pos: 0, block_start: 0, block: Vec::new(), delivered: 0 }
    }
}

impl Read for SourceReader<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if self.pos >= self.len || buf.is_empty() {
            return Ok(0);
        }
        if self.delivered > self.len.saturating_mul(READ_BUDGET_FACTOR).saturating_add(1 << 20) {
            return Err(io::Error::other(format!(
                "its boxes loop (read {} bytes of a {}-byte file); refused",
                self.delivered, self.len
            )));
        }
        let block_end = self.block_start.saturating_add(self.block.len() as u64);
        if !(self.block_start..block_end).contains(&self.pos) {
            // Large reads (a big `moov`) go straight through; small ones fill a block.
            let want = (buf.len() as u64).max(BLOCK).min(self.len.saturating_sub(self.pos));
            self.block = self
                .source
                .read_range(self.path, self.pos..self.pos.saturating_add(want))
                .map_err(|e| io::Error::other(e.to_string()))?;
            self.block_start = self.pos;
            if self.block.is_empty() {
                return Ok(0);
            }
        }
        let offset = usize::try_from(self.pos.saturating_sub(self.block_start)).unwrap_or(usize::MAX);
        let held = self.block.get(offset..).unwrap_or_default();
        let n = buf.len().min(held.len());
        if let (Some(dst), Some(src)) = (buf.get_mut(..n), held.get(..n)) {
            dst.copy_from_slice(src);
        }
        self.pos = self.pos.saturating_add(n as u64);
        self.delivered = self.delivered.saturating_add(n as u64);
        Ok(n)
    }
}

impl Seek for SourceReader<'_> {
    fn seek(&mut self, to: SeekFrom) -> io::Result<u64> {
        let target = match to {
            SeekFrom::Start(p) => Some(p),
            SeekFrom::End(d) => self.len.checked_add_signed(d),
            SeekFrom::Current(d) => self.pos.checked_add_signed(d),
        };
        self.pos =
            target.ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "seek before the start"))?;
        Ok(self.pos)
    }
}
