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

/// Files whose footer a [`FooterCache`] keeps: a scan in file order needs the file it reads
/// and, at a boundary, the one before.
const FOOTERS_KEPT: usize = 2;

/// The most row groups one parsed footer may hold: the parquet crate numbers them in an `i16`
/// and refuses a footer of more.
const GROUPS_PER_PARSE: usize = i16::MAX as usize;

/// Parquet footers read once per file and kept, the least recently used dropped past
/// [`FOOTERS_KEPT`] files: a v3.0 data file holds thousands of episodes, each a row group,
/// so its footer grows with them, and reading it again for every episode made a scan
/// quadratic in the episodes per file. Keyed by path within one byte source.
#[derive(Debug, Clone, Default)]
pub struct FooterCache(Arc<Mutex<Vec<FooterEntry>>>);

/// A file's path and its footer.
type FooterEntry = (String, Arc<Footer>);

impl FooterCache {
    /// The footer is read under the lock, so workers that reach a new file together read
    /// it once (the others wait for it instead of each reading their own copy).
    fn get_or_load(&self, file: &SourceFile, path: &str) -> Result<Arc<Footer>, ParquetError> {
        let mut kept = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(i) = kept.iter().position(|(p, _)| p == path) {
            let entry = kept.remove(i);
            let footer = Arc::clone(&entry.1);
            kept.push(entry);
            return Ok(footer);
        }
        if kept.len() >= FOOTERS_KEPT {
            kept.remove(0); // before the read, so at most FOOTERS_KEPT are held at once
        }
        let footer = Arc::new(Footer::read(file)?);
        kept.push((path.to_owned(), Arc::clone(&footer)));
        Ok(footer)
    }
}

/// A file's footer as its bytes, its Thrift walked by [`crate::thrift_check`], with where
/// each row group lies in them. The bytes take about a third of what the parsed footer does
/// (4.6 KB a row group, most of it the column chunks' metadata), so a read parses only the
/// footer of the row groups it decodes.
#[derive(Debug)]
struct Footer {
    bytes: Bytes,
    layout: crate::thrift_check::Layout,
    /// The first row of each row group, then the file's rows.
    starts: Vec<usize>,
}

impl Footer {
    fn read(file: &impl ChunkReader) -> Result<Self, ParquetError> {
        let len = file.len();
        let tail_at =
            len.checked_sub(8).ok_or_else(|| ParquetError::General(format!("{len} bytes, no footer")))?;
        let tail = FooterTail::try_from(file.get_bytes(tail_at, 8)?.as_ref())?;
        let footer_len = tail.metadata_length() as u64;
        let footer_at = tail_at.checked_sub(footer_len).ok_or_else(|| {
            ParquetError::General(format!("a footer of {footer_len} bytes in a file of {len}"))
        })?;
        let bytes = file.get_bytes(footer_at, footer_len as usize)?;
        let layout = crate::thrift_check::check(&bytes).map_err(ParquetError::General)?;
        let mut starts = Vec::with_capacity(layout.groups.len() + 1);
        starts.push(0usize);
        for (g, (_, rows)) in layout.groups.iter().enumerate() {
            let end = usize::try_from(*rows).ok().and_then(|n| starts[g].checked_add(n));
            let end = end.ok_or_else(|| ParquetError::General(format!("row group {g} has {rows} rows")))?;
            starts.push(end);
        }
        Ok(Self { bytes, layout, starts })
    }

    /// The footer of row groups `groups` alone (at most [`GROUPS_PER_PARSE`]), parsed; the
    /// row groups are numbered from 0 in it.
    fn metadata(&self, groups: Range<usize>) -> Result<ArrowReaderMetadata, ParquetError> {
        let spliced;
        let bytes = if groups == (0..self.layout.groups.len()) {
            &self.bytes[..]
        } else {
            spliced = self.layout.splice(&self.bytes, groups);
            &spliced[..]
        };
        // Column and size statistics are never read here, and they are most of a footer of
        // thousands of row groups (one per episode in a v3.0 file).
        let skip = ParquetMetaDataOptions::new()
            .with_column_stats_policy(ParquetStatisticsPolicy::SkipAll)
            .with_size_stats_policy(ParquetStatisticsPolicy::SkipAll);
        let meta = ParquetMetaDataReader::decode_metadata_with_options(bytes, Some(&skip))?;
        ArrowReaderMetadata::try_new(Arc::new(meta), ArrowReaderOptions::default())
    }
}

/// A file's whole footer, parsed.
pub(crate) fn load_footer(file: &impl ChunkReader) -> Result<ArrowReaderMetadata, ParquetError> {
    let footer = Footer::read(file)?;
    footer.metadata(0..footer.layout.groups.len())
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
    let file = SourceFile::open(Arc::clone(source), path)?;
    let footer = footers.get_or_load(&file, path).map_err(bad)?;
    let (starts, groups_in_file) = (&footer.starts, footer.layout.groups.len());
    let total = starts[groups_in_file];
    let rows = rows.unwrap_or(0..total);
    if rows.end > total {
        return Err(LoadError::file(
            &describe,
            format!("rows {}..{} requested but the file has {total}", rows.start, rows.end),
        ));
    }
    let groups = overlapping_row_groups(starts, &rows);
    if groups.is_empty() {
        // Nothing to decode (a file without row groups), but the footer must still parse.
        footer.metadata(0..groups_in_file).map_err(bad)?;
    }
    let mut batches = Vec::new();
    let mut next = groups.start;
    while next < groups.end {
        let run = next..groups.end.min(next + GROUPS_PER_PARSE);
        next = run.end;
        let (first, end) = (starts[run.start], starts[run.end]);
        let wanted = rows.start.max(first) - first..rows.end.min(end).max(rows.start.max(first)) - first;
        let meta = footer.metadata(run.clone()).map_err(bad)?;
        let reader = run_reader(file.clone(), meta, columns, run.len(), wanted).map_err(bad)?;
        for batch in reader {
            batches.push(
                batch.map_err(|e| LoadError::file(&describe, format!("not a readable parquet file: {e}")))?,
            );
        }
    }
    Ok(batches)
}

/// A reader of the `columns` of rows `rows` of a footer's `groups` row groups (all of them),
/// their column chunks fetched first.
fn run_reader(
    mut file: SourceFile,
    meta: ArrowReaderMetadata,
    columns: Option<&[&str]>,
    groups: usize,
    rows: Range<usize>,
) -> Result<parquet::arrow::arrow_reader::ParquetRecordBatchReader, ParquetError> {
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
    let schema = parquet_meta.file_metadata().schema_descr();
    let leaves: Vec<usize> =
        (0..schema.num_columns()).filter(|&l| roots.contains(&schema.get_column_root_idx(l))).collect();
    let ranges = (0..groups)
        .flat_map(|g| leaves.iter().map(move |&l| (g, l)))
        .map(|(g, l)| {
            let (start, len) = parquet_meta.row_group(g).column(l).byte_range();
            start..start + len
        })
        .collect();
    file.prefetch(ranges)?;
    let selected: usize = parquet_meta.row_groups().iter().map(|g| g.num_rows() as usize).sum();
    let selection = RowSelection::from(vec![
        RowSelector::skip(rows.start),
        RowSelector::select(rows.len()),
        RowSelector::skip(selected.saturating_sub(rows.end)),
    ]);
    let mask = ProjectionMask::roots(schema, roots);
    ParquetRecordBatchReaderBuilder::new_with_metadata(file, meta)
        .with_projection(mask)
        .with_row_groups((0..groups).collect())
        .with_row_selection(selection)
        .with_batch_size(8192)
        .build()
}

/// The row groups (given each one's first row, then the file's rows) overlapping `rows`; an
/// empty range of rows overlaps the group holding its start.
fn overlapping_row_groups(starts: &[usize], rows: &Range<usize>) -> Range<usize> {
    let groups = starts.len().saturating_sub(1);
    let first = starts[1..].partition_point(|&end| end <= rows.start);
    let hi = rows.end.max(rows.start.saturating_add(1));
    first..starts[..groups].partition_point(|&start| start < hi).max(first)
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

    /// A file of `groups` row groups of 1, 2, 3, 1, 2, 3, ... rows: columns `i` (the row) and
    /// `x` (a list of two floats, so a column of two leaves), in memory.
    fn grouped_file(groups: usize) -> (std::sync::Arc<dyn crate::ByteSource>, Vec<i64>) {
        use arrow_array::{ArrayRef, Int64Array, builder::FixedSizeListBuilder};
        use std::sync::Arc;
        let rows: usize = (0..groups).map(|g| g % 3 + 1).sum();
        let i: Vec<i64> = (0..rows as i64).collect();
        let mut x = FixedSizeListBuilder::new(arrow_array::builder::Float32Builder::new(), 2);
        for &r in &i {
            x.values().append_slice(&[r as f32 * 0.5, -(r as f32)]);
            x.append(true);
        }
        let batch = super::RecordBatch::try_from_iter([
            ("i", Arc::new(Int64Array::from(i.clone())) as ArrayRef),
            ("x", Arc::new(x.finish()) as ArrayRef),
        ])
        .unwrap();
        let mut file = Vec::new();
        let mut w = parquet::arrow::ArrowWriter::try_new(&mut file, batch.schema(), None).unwrap();
        let mut at = 0;
        for g in 0..groups {
            let n = g % 3 + 1;
            w.write(&batch.slice(at, n)).unwrap();
            w.flush().unwrap();
            at += n;
        }
        w.close().unwrap();
        let mut source = crate::MemorySource::new();
        source.insert("t.parquet", file);
        (Arc::new(source), i)
    }

    fn column_i(batches: &[super::RecordBatch]) -> Vec<i64> {
        use arrow_array::cast::AsArray;
        batches
            .iter()
            .flat_map(|b| {
                b.column_by_name("i")
                    .unwrap()
                    .as_primitive::<arrow_array::types::Int64Type>()
                    .values()
                    .to_vec()
            })
            .collect()
    }

    /// A read parses the footer of the row groups it decodes alone (spliced from the file's
    /// footer): every range, within a group, across groups, at either end, gives the rows
    /// the parquet crate's own reader of the whole file gives.
    #[test]
    fn reads_of_a_few_row_groups_equal_the_whole_files_rows() {
        let (source, written) = grouped_file(40);
        let bytes = bytes::Bytes::from(source.read_all("t.parquet").unwrap());
        let whole: Vec<super::RecordBatch> =
            parquet::arrow::arrow_reader::ParquetRecordBatchReader::try_new(bytes, 1 << 20)
                .unwrap()
                .collect::<Result<_, _>>()
                .unwrap();
        let whole = arrow_select::concat::concat_batches(&whole[0].schema(), &whole).unwrap();
        assert_eq!(column_i(std::slice::from_ref(&whole)), written);
        let footers = super::FooterCache::default();
        let n = written.len();
        assert_eq!(n, 79);
        for rows in [0..1, 0..3, 2..3, 5..17, 17..18, 40..77, 77..n, 0..n, 30..30] {
            let got = read_rows(&footers, &source, "t.parquet", None, Some(rows.clone())).unwrap();
            let got = arrow_select::concat::concat_batches(&whole.schema(), &got).unwrap();
            assert_eq!(got, whole.slice(rows.start, rows.len()), "rows {rows:?}");
            let i = read_rows(&footers, &source, "t.parquet", Some(&["i"]), Some(rows.clone())).unwrap();
            assert_eq!(column_i(&i), written[rows.clone()], "rows {rows:?}");
            assert!(i.iter().all(|b| b.num_columns() == 1));
        }
        let e = read_rows(&footers, &source, "t.parquet", None, Some(78..80)).unwrap_err();
        assert!(e.to_string().contains("rows 78..80 requested but the file has 79"), "{e}");
    }

    /// The parquet crate refuses a footer of more than 32,767 row groups (it numbers them in
    /// an i16; its writer writes no more, but the format has no such limit and a v3.0 file
    /// of many short episodes can hold more): such a file reads whole (in runs of row groups)
    /// and in ranges. The file is a small one whose footer lists its 3 row groups 11,000
    /// times over (a row group's chunks give their offsets in the file, so the copies read
    /// the same pages).
    #[test]
    fn files_of_more_row_groups_than_an_i16_numbers_read() {
        let (small, written) = grouped_file(3);
        let small = small.read_all("t.parquet").unwrap();
        let footer_len =
            u32::from_le_bytes(small[small.len() - 8..small.len() - 4].try_into().unwrap()) as usize;
        let footer_at = small.len() - 8 - footer_len;
        let footer = &small[footer_at..small.len() - 8];
        let groups = crate::thrift_check::check(footer).unwrap().groups;
        let (first, last) = (groups[0].0.clone(), groups[2].0.clone());
        assert_eq!(footer[first.start - 1], 0x3c, "a short list header: 3 structs");
        let copies = 11_000;
        let mut big = small[..footer_at].to_vec();
        let big_footer_at = big.len();
        big.extend_from_slice(&footer[..first.start - 1]);
        big.extend_from_slice(&[0xfc, 0xe8, 0x81, 0x02]); // a list of 33,000 structs
        for _ in 0..copies {
            big.extend_from_slice(&footer[first.start..last.end]);
        }
        big.extend_from_slice(&footer[last.end..]);
        let big_len = (big.len() - big_footer_at) as u32;
        big.extend_from_slice(&big_len.to_le_bytes());
        big.extend_from_slice(b"PAR1");
        let e = parquet::file::metadata::ParquetMetaDataReader::new()
            .parse_and_finish(&bytes::Bytes::from(big.clone()))
            .unwrap_err();
        assert!(e.to_string().contains("exceeds i16"), "{e}");

        let mut source = crate::MemorySource::new();
        source.insert("t.parquet", big);
        let source: std::sync::Arc<dyn crate::ByteSource> = std::sync::Arc::new(source);
        let footers = super::FooterCache::default();
        let expected: Vec<i64> = (0..copies).flat_map(|_| written.iter().copied()).collect();
        assert_eq!(expected.len(), 66_000);
        let all = read_rows(&footers, &source, "t.parquet", Some(&["i"]), None).unwrap();
        assert_eq!(column_i(&all), expected);
        for rows in [65_995..66_000, 65_530..65_540, 0..2] {
            let got = read_rows(&footers, &source, "t.parquet", None, Some(rows.clone())).unwrap();
            assert_eq!(column_i(&got), expected[rows.clone()], "rows {rows:?}");
        }
    }

    #[test]
    fn row_group_overlap() {
        let starts = [0, 150, 307, 307, 471];
        assert_eq!(overlapping_row_groups(&starts, &(150..307)), 1..2);
        assert_eq!(overlapping_row_groups(&starts, &(100..200)), 0..2);
        assert_eq!(overlapping_row_groups(&starts, &(306..308)), 1..4, "the empty group between");
        assert_eq!(overlapping_row_groups(&starts, &(0..471)), 0..4);
        assert_eq!(overlapping_row_groups(&starts, &(470..470)), 3..4);
        assert_eq!(overlapping_row_groups(&starts, &(471..471)), 4..4, "past the last row");
        assert_eq!(overlapping_row_groups(&[0], &(0..0)), 0..0, "no row groups");
    }
}
