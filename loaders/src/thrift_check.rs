//! A walk over a parquet footer's Thrift compact encoding, run before the parquet crate
//! decodes it. The crate sizes a vector from a list's claimed length before reading any
//! item (a 24-byte file claiming 2³¹ schema elements asked for 25 GB and aborted), skips a
//! list of unknown booleans without consuming a byte per item (2³¹ turns of a loop for
//! nothing), and reads a known field by its id whatever type the bytes declare (an `i64`
//! where it expects a list became a list header claiming 2³¹ items). So the walk follows
//! the crate's schema of the footer ([`FILE_META_DATA`]): a known field must have the type
//! the crate reads it as, other fields are walked by their declared type, and since every
//! item takes at least one byte, a list, map or string claiming more items than bytes
//! remain is refused. The walk is linear in the footer's size.
//!
//! The walk also notes where each row group's struct lies and how many rows it declares
//! ([`Layout`]), so a reader can decode the footer of a few row groups instead of the
//! whole file's (see [`Layout::splice`]).

use std::ops::Range;

/// Nesting deeper than this is refused (the parquet crate's own skip limit).
const MAX_DEPTH: u32 = 64;

/// How the parquet crate reads a field: its Thrift type, and a struct's known fields.
#[derive(Debug, Clone, Copy)]
enum Kind {
    /// i16, i32, i64 and enums: a zigzag varint.
    Int,
    Byte,
    Bool,
    Double,
    /// Strings and binaries.
    Binary,
    Struct(Fields),
    List(&'static Kind),
    /// A row group's `num_rows`: an integer the walk keeps.
    Rows,
    /// The file's list of row groups, whose items' spans the walk keeps.
    RowGroups,
}

type Fields = &'static [(i16, Kind)];

use Kind::{Binary, Bool, Byte, Double, Int, List, RowGroups, Rows, Struct};

// parquet-format's FileMetaData as parquet 58 reads it (unions are structs of one field;
// the encryption fields are not read without the crate's `encryption` feature).
const EMPTY: Fields = &[];
const KEY_VALUE: Fields = &[(1, Binary), (2, Binary)];
const TIME_UNIT: Fields = &[(1, Struct(EMPTY)), (2, Struct(EMPTY)), (3, Struct(EMPTY))];
const TIMESTAMP: Fields = &[(1, Bool), (2, Struct(TIME_UNIT))];
const LOGICAL_TYPE: Fields = &[
    (1, Struct(EMPTY)),
    (2, Struct(EMPTY)),
    (3, Struct(EMPTY)),
    (4, Struct(EMPTY)),
    (5, Struct(&[(1, Int), (2, Int)])),
    (6, Struct(EMPTY)),
    (7, Struct(TIMESTAMP)),
    (8, Struct(TIMESTAMP)),
    (10, Struct(&[(1, Byte), (2, Bool)])),
    (11, Struct(EMPTY)),
    (12, Struct(EMPTY)),
    (13, Struct(EMPTY)),
    (14, Struct(EMPTY)),
    (15, Struct(EMPTY)),
    (16, Struct(&[(1, Byte)])),
    (17, Struct(&[(1, Binary)])),
    (18, Struct(&[(1, Binary), (2, Int)])),
];
const SCHEMA_ELEMENT: Fields = &[
    (1, Int),
    (2, Int),
    (3, Int),
    (4, Binary),
    (5, Int),
    (6, Int),
    (7, Int),
    (8, Int),
    (9, Int),
    (10, Struct(LOGICAL_TYPE)),
];
const STATISTICS: Fields =
    &[(1, Binary), (2, Binary), (3, Int), (4, Int), (5, Binary), (6, Binary), (7, Bool), (8, Bool)];
const BOUNDING_BOX: Fields =
    &[(1, Double), (2, Double), (3, Double), (4, Double), (5, Double), (6, Double), (7, Double), (8, Double)];
const COLUMN_META_DATA: Fields = &[
    (1, Int),
    (2, List(&Int)),
    (3, List(&Binary)),
    (4, Int),
    (5, Int),
    (6, Int),
    (7, Int),
    (8, List(&Struct(KEY_VALUE))),
    (9, Int),
    (10, Int),
    (11, Int),
    (12, Struct(STATISTICS)),
    (13, List(&Struct(&[(1, Int), (2, Int), (3, Int)]))),
    (14, Int),
    (15, Int),
    (16, Struct(&[(1, Int), (2, List(&Int)), (3, List(&Int))])),
    (17, Struct(&[(1, Struct(BOUNDING_BOX)), (2, List(&Int))])),
];
const COLUMN_CHUNK: Fields =
    &[(1, Binary), (2, Int), (3, Struct(COLUMN_META_DATA)), (4, Int), (5, Int), (6, Int), (7, Int)];
const ROW_GROUP: Fields = &[
    (1, List(&Struct(COLUMN_CHUNK))),
    (2, Int),
    (3, Rows),
    (4, List(&Struct(&[(1, Int), (2, Bool), (3, Bool)]))),
    (5, Int),
    (6, Int),
    (7, Int),
];
const FILE_META_DATA: Fields = &[
    (1, Int),
    (2, List(&Struct(SCHEMA_ELEMENT))),
    (3, Int),
    (4, RowGroups),
    (5, List(&Struct(KEY_VALUE))),
    (6, Binary),
    (7, List(&Struct(&[(1, Struct(EMPTY))]))),
];

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Int | Rows => "an integer",
            Byte => "a byte",
            Bool => "a boolean",
            Double => "a double",
            Binary => "a string",
            Struct(_) => "a struct",
            List(_) | RowGroups => "a list",
        }
    }

    /// Whether Thrift type `ty` is read the way this kind is.
    fn is(self, ty: u8) -> bool {
        match self {
            Int | Rows => matches!(ty, 4..=6),
            Byte => ty == 3,
            Bool => matches!(ty, 1 | 2),
            Double => ty == 7,
            Binary => ty == 8,
            Struct(_) => ty == 12,
            List(_) | RowGroups => ty == 9,
        }
    }
}

/// Where a footer's row groups lie in its bytes.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Layout {
    /// The bytes of the row group list's header (empty when the footer has no list).
    list_header: Range<usize>,
    /// Each row group's struct and the rows it declares.
    pub groups: Vec<(Range<usize>, i64)>,
}

impl Layout {
    /// A footer equal to `footer` but for its row group list, which holds only `groups`
    /// (consecutive, at most `i16::MAX` of them: the parquet crate numbers a footer's row
    /// groups in an `i16`). A group's column chunks give their offsets in the file, so the
    /// spliced footer reads the file's own bytes.
    pub fn splice(&self, footer: &[u8], groups: Range<usize>) -> Vec<u8> {
        let items = match (self.groups.get(groups.start), groups.end.checked_sub(1)) {
            (Some(first), Some(last)) if groups.start < groups.end => first.0.start..self.groups[last].0.end,
            _ => self.list_header.end..self.list_header.end,
        };
        let after = self.groups.last().map_or(self.list_header.end, |g| g.0.end);
        let mut out = Vec::with_capacity(self.list_header.start + items.len() + footer.len() - after + 10);
        out.extend_from_slice(&footer[..self.list_header.start]);
        let n = groups.len();
        if n < 15 {
            out.push((n as u8) << 4 | 12);
        } else {
            out.push(0xfc);
            let mut v = n as u64;
            while v >= 0x80 {
                out.push(v as u8 | 0x80);
                v >>= 7;
            }
            out.push(v as u8);
        }
        out.extend_from_slice(&footer[items]);
        out.extend_from_slice(&footer[after..]);
        out
    }
}

/// `Err` names what is wrong and at which byte.
pub(crate) fn check(footer: &[u8]) -> Result<Layout, String> {
    let mut walk = Walk { buf: footer, at: 0, rows: None, layout: None };
    walk.fields(FILE_META_DATA, 0)?;
    Ok(walk.layout.unwrap_or_default())
}

struct Walk<'a> {
    buf: &'a [u8],
    at: usize,
    /// The `num_rows` of the row group being walked.
    rows: Option<i64>,
    layout: Option<Layout>,
}

impl Walk<'_> {
    fn remaining(&self) -> usize {
        self.buf.len() - self.at
    }

    fn fail<T>(&self, what: &str) -> Result<T, String> {
        Err(format!("footer byte {}: {what}", self.at))
    }

    fn byte(&mut self) -> Result<u8, String> {
        let Some(&b) = self.buf.get(self.at) else { return self.fail("ends inside a value") };
        self.at += 1;
        Ok(b)
    }

    fn varint(&mut self) -> Result<u64, String> {
        let mut value = 0u64;
        for shift in (0..70).step_by(7) {
            let b = self.byte()?;
            value |= u64::from(b & 0x7f).checked_shl(shift).unwrap_or(0);
            if b & 0x80 == 0 {
                return Ok(value);
            }
        }
        self.fail("a varint longer than 10 bytes")
    }

    /// A length claim of `n` items, each at least one byte.
    fn claim(&self, n: u64, what: &str) -> Result<usize, String> {
        match usize::try_from(n) {
            Ok(n) if n <= self.remaining() => Ok(n),
            _ => self.fail(&format!("{what} of {n} items in the {} bytes left", self.remaining())),
        }
    }

    /// A struct's fields up to its stop byte; `known` ones must have the type the parquet
    /// crate reads them as.
    fn fields(&mut self, known: Fields, depth: u32) -> Result<(), String> {
        let mut last_id = 0i16;
        loop {
            let header = self.byte()?;
            if header == 0 {
                return Ok(());
            }
            let ty = header & 0x0f;
            let id = match header >> 4 {
                0 => {
                    let zigzag = self.varint()?;
                    i16::try_from((zigzag >> 1) as i64 ^ -((zigzag & 1) as i64))
                        .or_else(|_| self.fail("a field id beyond i16"))?
                }
                delta => last_id
                    .checked_add(i16::from(delta))
                    .map_or_else(|| self.fail("a field id beyond i16"), Ok)?,
            };
            last_id = id;
            match known.iter().find(|(k, _)| *k == id) {
                Some((_, kind)) if !kind.is(ty) => {
                    return self
                        .fail(&format!("field {id} of type {ty} where parquet reads {}", kind.name()));
                }
                Some((_, Bool)) => {}
                Some((_, kind)) => self.typed(*kind, ty, depth)?,
                None if matches!(ty, 1 | 2) => {}
                None => self.value(ty, depth)?,
            }
        }
    }

    /// A value of a known kind, of Thrift type `ty` (checked by the caller to read as it).
    fn typed(&mut self, kind: Kind, ty: u8, depth: u32) -> Result<(), String> {
        if depth >= MAX_DEPTH {
            return self.fail(&format!("nested deeper than {MAX_DEPTH}"));
        }
        match kind {
            Struct(known) => self.fields(known, depth + 1),
            List(item) => {
                let (n, ty) = self.list_header()?;
                if n > 0 && !item.is(ty) {
                    return self.fail(&format!("a list of type {ty} where parquet reads {}", item.name()));
                }
                (0..n).try_for_each(|_| self.typed(*item, ty, depth + 1))
            }
            Rows => {
                let zigzag = self.varint()?;
                self.rows = Some((zigzag >> 1) as i64 ^ -((zigzag & 1) as i64));
                Ok(())
            }
            RowGroups => self.row_groups(depth),
            Int | Byte | Bool | Double | Binary => self.value(ty, depth),
        }
    }

    /// The file's row groups, each walked as the crate reads it and its span kept.
    fn row_groups(&mut self, depth: u32) -> Result<(), String> {
        if self.layout.is_some() {
            return self.fail("a second list of row groups");
        }
        let start = self.at;
        let (n, ty) = self.list_header()?;
        if n > 0 && ty != 12 {
            return self.fail(&format!("a list of type {ty} where parquet reads a struct"));
        }
        let mut layout = Layout { list_header: start..self.at, groups: Vec::with_capacity(n) };
        for _ in 0..n {
            let (start, rows) = (self.at, self.rows.take());
            self.typed(Struct(ROW_GROUP), 12, depth + 1)?;
            let rows = std::mem::replace(&mut self.rows, rows);
            let Some(rows) = rows else { return self.fail("a row group without `num_rows`") };
            layout.groups.push((start..self.at, rows));
        }
        self.layout = Some(layout);
        Ok(())
    }

    /// A list's length (checked against the bytes left) and item type.
    fn list_header(&mut self) -> Result<(usize, u8), String> {
        let header = self.byte()?;
        let n = match header >> 4 {
            15 => self.varint()?,
            n => u64::from(n),
        };
        Ok((self.claim(n, "a list")?, header & 0x0f))
    }

    fn value(&mut self, ty: u8, depth: u32) -> Result<(), String> {
        if depth >= MAX_DEPTH {
            return self.fail(&format!("nested deeper than {MAX_DEPTH}"));
        }
        match ty {
            1..=3 => self.byte().map(drop), // a byte, or a boolean inside a list
            4..=6 => self.varint().map(drop),
            7 => self.skip(8),
            8 => {
                let n = self.varint()?;
                let n = self.claim(n, "a string")?;
                self.skip(n)
            }
            9 | 10 => {
                let (n, item) = self.list_header()?;
                if n > 0 && item == 0 {
                    return self.fail("a list of items of type 0");
                }
                (0..n).try_for_each(|_| self.value(item, depth + 1))
            }
            11 => {
                let n = self.varint()?;
                let n = self.claim(n, "a map")?;
                if n == 0 {
                    return Ok(());
                }
                let types = self.byte()?;
                let (key, value) = (types >> 4, types & 0x0f);
                if key == 0 || value == 0 {
                    return self.fail("a map of items of type 0");
                }
                (0..n).try_for_each(|_| {
                    self.value(key, depth + 1)?;
                    self.value(value, depth + 1)
                })
            }
            12 => self.fields(EMPTY, depth + 1),
            other => self.fail(&format!("unknown type {other}")),
        }
    }

    fn skip(&mut self, n: usize) -> Result<(), String> {
        if n > self.remaining() {
            return self.fail("ends inside a value");
        }
        self.at += n;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{Layout, check};

    #[test]
    fn claims_beyond_the_bytes_and_wrong_types_are_refused() {
        // field 2 (the schema), a list of structs claiming 2^31-1 items, in 7 bytes.
        let e = check(&[0x29, 0xfc, 0xff, 0xff, 0xff, 0xff, 0x07]).unwrap_err();
        assert!(e.contains("a list of 2147483647 items"), "{e}");
        // field 100 (unknown), a list of 3 booleans in 3 bytes, then stop: fine.
        assert_eq!(check(&[0x09, 0xc8, 0x01, 0x31, 1, 2, 1, 0]), Ok(Layout::default()));
        // the same claiming 4 booleans with 3 bytes left.
        assert!(check(&[0x09, 0xc8, 0x01, 0x41, 1, 2, 1]).unwrap_err().contains("a list of 4 items"));
        // field 6 (created_by), a string longer than what is left.
        assert!(check(&[0x68, 0x7f, b'a']).unwrap_err().contains("a string of 127 items"));
        // field 5 (key-value metadata, a list) declared an i64: parquet would read the
        // varint's bytes as a list header.
        let e = check(&[0x56, 0xfb, 0xff, 0xff, 0xff, 0xff, 0x05, 0x00]).unwrap_err();
        assert!(e.contains("field 5 of type 6"), "{e}");
        // a list of schema elements whose items are strings.
        assert!(check(&[0x29, 0x18, 0x00]).unwrap_err().contains("a list of type 8"));
        // nesting: unknown structs inside structs, 100 deep.
        let mut deep = vec![0x0c, 0xc8, 0x01];
        deep.extend(vec![0x1c; 100]);
        deep.extend(vec![0; 102]);
        assert!(check(&deep).unwrap_err().contains("nested deeper"));
        assert!(check(&[0x15]).unwrap_err().contains("ends inside"));
    }

    #[test]
    fn row_groups_are_located_and_spliced() {
        // field 4, a list of 2 structs: num_rows (field 3, i64) 5, then 10.
        let footer = [0x49, 0x2c, 0x36, 0x0a, 0x00, 0x36, 0x14, 0x00, 0x00];
        let layout = check(&footer).unwrap();
        assert_eq!(layout.groups, vec![(2..5, 5), (5..8, 10)]);
        let second = layout.splice(&footer, 1..2);
        assert_eq!(second, [0x49, 0x1c, 0x36, 0x14, 0x00, 0x00]);
        assert_eq!(check(&second).unwrap().groups, vec![(2..5, 10)]);
        assert_eq!(layout.splice(&footer, 0..2), footer);
        assert_eq!(layout.splice(&footer, 0..0), [0x49, 0x0c, 0x00]);
        // The list twice (field 4 again, in the long form), and a group without its rows.
        let e = check(&[0x49, 0x0c, 0x09, 0x08, 0x0c, 0x00]).unwrap_err();
        assert!(e.contains("a second list of row groups"), "{e}");
        let e = check(&[0x49, 0x1c, 0x00, 0x00]).unwrap_err();
        assert!(e.contains("a row group without `num_rows`"), "{e}");
    }
}
