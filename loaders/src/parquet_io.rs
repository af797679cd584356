//! Parquet through a [`ByteSource`]: only the footer and the column chunks of the row groups
//! that overlap a requested row range are fetched, so opening one episode of a consolidated
//! v3.0 file reads that episode's bytes, not the file's.

use std::io::Read;
use std::ops::Range;
use std::sync::{Arc, Mutex, PoisonError};

use arrow_array::RecordBatch;
use bytes::Bytes;
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::{
    ArrowReaderMetadata, ArrowReaderOptions, ParquetRecordBatchReaderBuilder, RowSelection, RowSelector,
};
use parquet::errors::ParquetError;
use parquet::file::metadata::{
    FooterTail, ParquetMetaDataOptions, ParquetMetaDataReader, ParquetStatisticsPolicy,
};
use parquet::file::reader::{ChunkReader, Length};

use crate::bytes_source::{ByteError, ByteSource};
use crate::error::LoadError;

/// Block size of the sequential reader parquet uses for page headers.
const READ_BLOCK: u64 = 64 * 1024;

/// One parquet file in a byte source, with the column chunks about to be decoded fetched
/// up front (one read per contiguous run) so page reads never go back to the source.
#[derive(Debug, Clone)]
pub struct SourceFile {
    source: Arc<dyn ByteSource>,
    path: String,
    len: u64,
    prefetched: Arc<Vec<(u64, Bytes)>>,
}

impl SourceFile {
    pub fn open(source: Arc<dyn ByteSource>, path: &str) -> Result<Self, LoadError> {
        let len = source.len(path)?;
        Ok(Self { source, path: path.to_owned(), len, prefetched: Arc::default() })
    }

    /// Fetch `ranges` (merged where they touch) and serve later reads inside them from memory.
    /// A remote source that has a range still to fetch is asked for every other range too
    /// before the read gives up, so they all arrive in one round instead of one each.
    fn prefetch(&mut self, mut ranges: Vec<Range<u64>>) -> Result<(), ParquetError> {
        ranges.sort_by_key(|r| r.start);
        let mut merged: Vec<Range<u64>> = Vec::new();
        for r in ranges {
            match merged.last_mut() {
                Some(last) if r.start <= last.end => last.end = last.end.max(r.end),
                _ => merged.push(r),
            }
        }
        let mut chunks = Vec::with_capacity(merged.len());
        let mut pending = None;
        for r in merged {
            match self.source.read_range(&self.path, r.clone()) {
                Ok(bytes) => chunks.push((r.start, Bytes::from(bytes))),
                Err(e @ ByteError::Pending { .. }) => pending = pending.or(Some(e)),
                Err(e) => return Err(ParquetError::External(Box::new(e))),
            }
        }
        if let Some(e) = pending {
            return Err(ParquetError::External(Box::new(e)));
        }
        self.prefetched = Arc::new(chunks);
        Ok(())
    }

    /// The prefetched bytes from `start` to the end of the chunk holding it.
    fn cached_from(&self, start: u64) -> Option<Bytes> {
        self.prefetched.iter().find_map(|(s, b)| {
            (start >= *s && start < s + b.len() as u64).then(|| b.slice((start - s) as usize..))
        })
    }

    fn fetch(&self, range: Range<u64>) -> Result<Vec<u8>, ParquetError> {
        self.source.read_range(&self.path, range).map_err(|e| ParquetError::External(Box::new(e)))
    }
}

impl Length for SourceFile {
    fn len(&self) -> u64 {
        self.len
    }
}

/// Sequential reads fetched block by block.
pub struct BlockReader {
    file: SourceFile,
    pos: u64,
    buf: Vec<u8>,
    buf_pos: usize,
}

impl Read for BlockReader {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        if self.buf_pos == self.buf.len() {
            if self.pos >= self.file.len {
                return Ok(0);
            }
            let end = (self.pos + READ_BLOCK).min(self.file.len);
            self.buf = self.file.fetch(self.pos..end).map_err(std::io::Error::other)?;
            self.buf_pos = 0;
            self.pos = end;
        }
        let n = out.len().min(self.buf.len() - self.buf_pos);
        out[..n].copy_from_slice(&self.buf[self.buf_pos..self.buf_pos + n]);
        self.buf_pos += n;
        Ok(n)
    }
}

impl ChunkReader for SourceFile {
    type T = BlockReader;

    fn get_read(&self, start: u64) -> parquet::errors::Result<BlockReader> {
        let (buf, pos) = match self.cached_from(start) {
            Some(b) => {
                let end = start + b.len() as u64;
                (b.to_vec(), end)
            }
            None => (Vec::new(), start),
        };
        Ok(BlockReader { file: self.clone(), pos, buf, buf_pos: 0 })
    }

    fn get_bytes(&self, start: u64, length: usize) -> parquet::errors::Result<Bytes> {
        let end = start + length as u64;
        if end > self.len {
            return Err(ParquetError::EOF(format!(
                "{}: bytes {start}..{end} past the end ({})",
                self.path, self.len
            )));
        }
        if let Some(b) = self.cached_from(start).filter(|b| b.len() >= length) {
            return Ok(b.slice(..length));
        }
        Ok(Bytes::from(self.fetch(start..end)?))
    }
}

/// Files whose parsed footer a [`FooterCache`] keeps: a scan in file order needs the file it
/// reads and, at a boundary, the one before. A parsed footer costs about 4.6 KB per row
/// group, so a 10,000-episode v3.0 file's is 46 MB; a file of few episodes, which could
/// need more at a boundary, has a footer that is cheap to parse again.
const FOOTERS_KEPT: usize = 2;

/// Parquet footers parsed once per file and kept, the least recently used dropped past
/// [`FOOTERS_KEPT`] files: a v3.0 data file holds thousands of episodes, each a row group,
/// so its footer grows with them, and parsing it again for every episode made a scan
/// quadratic in the episodes per file. Keyed by path within one byte source.
#[derive(Debug, Clone, Default)]
pub struct FooterCache(Arc<Mutex<Vec<(String, ArrowReaderMetadata)>>>);

impl FooterCache {
    /// The footer is parsed under the lock, so workers that reach a new file together
    /// parse it once (the others wait for it instead of each parsing their own copy).
    fn get_or_load(&self, file: &SourceFile, path: &str) -> Result<ArrowReaderMetadata, ParquetError> {
        let mut kept = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(i) = kept.iter().position(|(p, _)| p == path) {
            let entry = kept.remove(i);
            let meta = entry.1.clone();
            kept.push(entry);
            return Ok(meta);
        }
        if kept.len() >= FOOTERS_KEPT {
            kept.remove(0); // before the parse, so at most FOOTERS_KEPT are held at once
        }
        let meta = load_footer(file)?;
        kept.push((path.to_owned(), meta.clone()));
        Ok(meta)
    }
}

/// A file's footer, its Thrift walked by [`crate::thrift_check`] before the parquet crate
/// decodes it.
pub(crate) fn load_footer(file: &impl ChunkReader) -> Result<ArrowReaderMetadata, ParquetError> {
    let len = file.len();
    let tail_at =
        len.checked_sub(8).ok_or_else(|| ParquetError::General(format!("{len} bytes, no footer")))?;
    let tail = FooterTail::try_from(file.get_bytes(tail_at, 8)?.as_ref())?;
    let footer_len = tail.metadata_length() as u64;
    let footer_at = tail_at
        .checked_sub(footer_len)
        .ok_or_else(|| ParquetError::General(format!("a footer of {footer_len} bytes in a file of {len}")))?;
    let footer = file.get_bytes(footer_at, footer_len as usize)?;
    crate::thrift_check::check(&footer).map_err(ParquetError::General)?;
    // Column and size statistics are never read here, and they are most of a footer of
    // thousands of row groups (one per episode in a v3.0 file).
    let skip = ParquetMetaDataOptions::new()
        .with_column_stats_policy(ParquetStatisticsPolicy::SkipAll)
        .with_size_stats_policy(ParquetStatisticsPolicy::SkipAll);
    let meta = ParquetMetaDataReader::decode_metadata_with_options(&footer, Some(&skip))?;
    ArrowReaderMetadata::try_new(Arc::new(meta), ArrowReaderOptions::default())
}

/// Read the named top-level columns (all when `columns` is `None`; names not in the file are
/// skipped) of rows `rows` (all when `None`), decoding only the row groups that overlap; the
/// footer comes from `footers` when it holds the file's. The parquet reader asserts on some
/// hostile footers (a negative column offset): such a panic is this file's error.
pub fn read_rows(
    footers: &FooterCache,
    source: &Arc<dyn ByteSource>,
    path: &str,
    columns: Option<&[&str]>,
    rows: Option<Range<usize>>,
) -> Result<Vec<RecordBatch>, LoadError> {
    crate::guard::guarded(|| read_rows_unguarded(footers, source, path, columns, rows)).unwrap_or_else(
        |panic| {
            Err(LoadError::file(
                source.describe(path),
                format!("not a readable parquet file (the reader gave up: {panic})"),
            ))
        },
    )
}

fn read_rows_unguarded(
    footers: &FooterCache,
    source: &Arc<dyn ByteSource>,
    path: &str,
    columns: Option<&[&str]>,
    rows: Option<Range<usize>>,
) -> Result<Vec<RecordBatch>, LoadError> {
    let describe = source.describe(path);
    let bad = |e: ParquetError| LoadError::file(&describe, format!("not a readable parquet file: {e}"));
    let mut file = SourceFile::open(Arc::clone(source), path)?;
    let meta = footers.get_or_load(&file, path).map_err(bad)?;
    let parquet_meta = meta.metadata().clone();
    let roots: Vec<usize> = match columns {
        Some(columns) => meta
            .schema()
            .fields()
            .iter()
            .enumerate()
            .filter(|(_, f)| columns.contains(&f.name().as_str()))
            .map(|(i, _)| i)
            .collect(),
        None => (0..meta.schema().fields().len()).collect(),
    };
    let total = parquet_meta.file_metadata().num_rows() as usize;
    let rows = rows.unwrap_or(0..total);
    if rows.end > total {
        return Err(LoadError::file(
            &describe,
            format!("rows {}..{} requested but the file has {total}", rows.start, rows.end),
        ));
    }
    let (groups, first_row) =
        overlapping_row_groups(parquet_meta.row_groups().iter().map(|g| g.num_rows() as usize), &rows);
    let schema = parquet_meta.file_metadata().schema_descr();
    let leaves: Vec<usize> =
        (0..schema.num_columns()).filter(|&l| roots.contains(&schema.get_column_root_idx(l))).collect();
    let ranges = groups
        .iter()
        .flat_map(|&g| leaves.iter().map(move |&l| (g, l)))
        .map(|(g, l)| {
            let (start, len) = parquet_meta.row_group(g).column(l).byte_range();
            start..start + len
        })
        .collect();
    file.prefetch(ranges).map_err(bad)?;
    let selected: usize = groups.iter().map(|&g| parquet_meta.row_group(g).num_rows() as usize).sum();
    let skip = rows.start - first_row;
    let take = rows.end - rows.start;
    let selection = RowSelection::from(vec![
        RowSelector::skip(skip),
        RowSelector::select(take),
        RowSelector::skip(selected - skip - take),
    ]);
    let mask = ProjectionMask::roots(schema, roots);
    let reader = ParquetRecordBatchReaderBuilder::new_with_metadata(file, meta)
        .with_projection(mask)
        .with_row_groups(groups)
        .with_row_selection(selection)
        .with_batch_size(8192)
        .build()
        .map_err(bad)?;
    reader
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| LoadError::file(&describe, format!("not a readable parquet file: {e}")))
}

/// Indices of the row groups (given their sizes) overlapping `rows`, and the first row of the
/// first of them.
fn overlapping_row_groups(sizes: impl Iterator<Item = usize>, rows: &Range<usize>) -> (Vec<usize>, usize) {
    let (mut groups, mut first_row, mut start) = (Vec::new(), None, 0);
    for (i, n) in sizes.enumerate() {
        let end = start + n;
        if end > rows.start && start < rows.end.max(rows.start + 1) {
            groups.push(i);
            first_row.get_or_insert(start);
        }
        start = end;
    }
    (groups, first_row.unwrap_or(rows.start))
}

#[cfg(test)]
mod tests {
    use super::{overlapping_row_groups, read_rows};

    /// The column chunks one read needs go out in one round however far apart they lie
    /// in the file (each merged range used to cost a round of its own: a 10,000-episode
    /// `meta/episodes` file's statistics columns took five).
    #[test]
    fn distant_column_chunks_arrive_in_one_round() {
        use crate::http_source::{Fetch, Fetched, HttpSource, TAIL_BYTES};
        use arrow_array::{ArrayRef, Float64Array};
        use std::sync::Arc;
        // Four columns of 1.6 MB each: plain encoding, no compression (the writer's default).
        let column = |k: u32| -> ArrayRef {
            Arc::new(Float64Array::from_iter_values((0..200_000u32).map(|i| f64::from(i * 4 + k))))
        };
        let batch = super::RecordBatch::try_from_iter([
            ("a", column(0)),
            ("b", column(1)),
            ("c", column(2)),
            ("d", column(3)),
        ])
        .unwrap();
        let plain =
            parquet::file::properties::WriterProperties::builder().set_dictionary_enabled(false).build();
        let mut file = Vec::new();
        let mut w = parquet::arrow::ArrowWriter::try_new(&mut file, batch.schema(), Some(plain)).unwrap();
        w.write(&batch).unwrap();
        w.close().unwrap();

        let http = Arc::new(HttpSource::new("http://h/d"));
        let files: Arc<dyn crate::ByteSource> = http.clone();
        let footers = Default::default();
        let total = file.len() as u64;
        let mut attempts = 0;
        let batches = loop {
            attempts += 1;
            let read = || read_rows(&footers, &files, "t.parquet", Some(&["a", "c", "d"]), None);
            if let Some(batches) = http.attempt(read) {
                break batches.unwrap();
            }
            for fetch in http.take_misses() {
                let (start, end) = match &fetch {
                    Fetch::Tail { .. } => (total - TAIL_BYTES.min(total), total),
                    Fetch::Range { range, .. } => (range.start, range.end.min(total)),
                    Fetch::List { .. } => unreachable!("no listing is read"),
                };
                let body = file[start as usize..end as usize].to_vec();
                http.complete(&fetch, Fetched::Bytes { start, total, body });
            }
            assert!(attempts < 10, "no progress");
        };
        assert!(file.len() > 6_000_000, "the columns lie megabytes apart ({} bytes)", file.len());
        assert_eq!(batches.iter().map(super::RecordBatch::num_rows).sum::<usize>(), 200_000);
        assert_eq!(batches[0].column(1).as_ref(), &*batch.column(2).slice(0, batches[0].num_rows()));
        // The file's tail (its size and footer), then every column chunk together, then done.
        assert_eq!(attempts, 3);
    }

    #[test]
    fn row_group_overlap() {
        let sizes = [150usize, 157, 164];
        assert_eq!(overlapping_row_groups(sizes.into_iter(), &(150..307)), (vec![1], 150));
        assert_eq!(overlapping_row_groups(sizes.into_iter(), &(100..200)), (vec![0, 1], 0));
        assert_eq!(overlapping_row_groups(sizes.into_iter(), &(306..308)), (vec![1, 2], 150));
        assert_eq!(overlapping_row_groups(sizes.into_iter(), &(0..471)), (vec![0, 1, 2], 0));
    }
}
