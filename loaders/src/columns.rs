//! Episode columns as plain arrays: numeric features flattened row-major to f64 with their
//! per-row width, camera images as encoded bytes. Arrow stays inside the loaders.
#![warn(clippy::indexing_slicing, clippy::arithmetic_side_effects)]

use std::collections::BTreeMap;

use arrow_array::cast::AsArray;
use arrow_array::types::{
    Float32Type, Float64Type, Int8Type, Int16Type, Int32Type, Int64Type, UInt8Type, UInt16Type, UInt32Type,
    UInt64Type,
};
use arrow_array::{Array, ArrayRef, RecordBatch};
use arrow_schema::DataType;

/// One column of an episode.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// `values.len() == rows * width`; integers are exact up to 2^53.
    Numeric {
        values: Vec<f64>,
        width: usize,
    },
    /// Encoded image bytes (PNG/JPEG) per row, from LeRobot's `{bytes, path}` struct.
    Image {
        bytes: Vec<Option<Vec<u8>>>,
    },
    Text {
        values: Vec<Option<String>>,
    },
    /// A list of strings per row (v3.0 `tasks`).
    TextList {
        values: Vec<Vec<String>>,
    },
}

impl Column {
    /// What the column holds, for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Column::Numeric { .. } => "numbers",
            Column::Image { .. } => "images",
            Column::Text { .. } => "text",
            Column::TextList { .. } => "lists of text",
        }
    }

    pub fn rows(&self) -> usize {
        match self {
            Column::Numeric { values, width } => values.len().checked_div(*width).unwrap_or(0),
            Column::Image { bytes } => bytes.len(),
            Column::Text { values } => values.len(),
            Column::TextList { values } => values.len(),
        }
    }

    /// Row `t` of a numeric column.
    pub fn row(&self, t: usize) -> Option<&[f64]> {
        match self {
            Column::Numeric { values, width } => {
                values.get(t.checked_mul(*width)?..t.checked_add(1)?.checked_mul(*width)?)
            }
            _ => None,
        }
    }

    pub fn numeric(&self) -> Option<(&[f64], usize)> {
        match self {
            Column::Numeric { values, width } => Some((values, *width)),
            _ => None,
        }
    }
}

/// Columns of one episode by feature name, all with `len` rows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EpisodeColumns {
    pub len: usize,
    pub columns: BTreeMap<String, Column>,
}

impl EpisodeColumns {
    /// A digest of the episode's content: every numeric value (by its bits), every text and
    /// the size of every image, in column order. Labels made on other content do not match.
    pub fn fingerprint(&self) -> u64 {
        let mut d = crate::digest::Digest::with_seed(self.len as u64);
        let mut mix = |w: u64| d.u64(w);
        for (name, c) in &self.columns {
            name.bytes().for_each(|b| mix(u64::from(b)));
            match c {
                Column::Numeric { values, width } => {
                    mix(*width as u64);
                    values.iter().for_each(|v| mix(v.to_bits()));
                }
                Column::Image { bytes } => {
                    bytes.iter().for_each(|b| mix(b.as_ref().map_or(u64::MAX, |b| b.len() as u64)));
                }
                Column::Text { values } => {
                    values.iter().flatten().flat_map(|t| t.bytes()).for_each(|b| mix(u64::from(b)));
                }
                Column::TextList { values } => {
                    values.iter().flatten().flat_map(|t| t.bytes()).for_each(|b| mix(u64::from(b)));
                }
            }
        }
        d.finish()
    }

    pub fn get(&self, name: &str) -> Option<&Column> {
        self.columns.get(name)
    }

    /// A numeric column and its width.
    pub fn numeric(&self, name: &str) -> Option<(&[f64], usize)> {
        self.get(name).and_then(Column::numeric)
    }
}

/// Convert record batches to columns; `Err((field, message))` for a type this reader cannot
/// interpret or rows of uneven width.
pub fn from_batches(batches: &[RecordBatch]) -> Result<EpisodeColumns, (String, String)> {
    let mut out = EpisodeColumns::default();
    let Some(first) = batches.first() else { return Ok(out) };
    for (i, field) in first.schema().fields().iter().enumerate() {
        let arrays: Vec<ArrayRef> = batches.iter().map(|b| b.column(i).clone()).collect();
        let column = convert(&arrays).map_err(|m| (field.name().clone(), m))?;
        if let Some(column) = column {
            out.columns.insert(field.name().clone(), column);
        }
    }
    out.len = batches.iter().map(RecordBatch::num_rows).sum();
    Ok(out)
}

/// `Ok(None)` for columns of a kind the viewer has no use for (e.g. nested stats lists).
fn convert(arrays: &[ArrayRef]) -> Result<Option<Column>, String> {
    let Some(first) = arrays.first() else { return Ok(None) };
    let dt = first.data_type().clone();
    if let DataType::Struct(fields) = &dt {
        if fields.iter().any(|f| f.name() == "bytes") {
            let mut bytes = Vec::new();
            for a in arrays {
                let s = a.as_struct();
                let col = s.column_by_name("bytes").expect("checked above");
                for r in 0..s.len() {
                    bytes.push(binary_value(col.as_ref(), r).filter(|_| s.is_valid(r)));
                }
            }
            return Ok(Some(Column::Image { bytes }));
        }
        return Ok(None);
    }
    if matches!(dt, DataType::Utf8 | DataType::LargeUtf8 | DataType::Utf8View) {
        let mut values = Vec::new();
        for a in arrays {
            let a = arrow_cast_string(a.as_ref());
            values.extend(a);
        }
        return Ok(Some(Column::Text { values }));
    }
    if let DataType::List(inner) | DataType::LargeList(inner) = &dt
        && matches!(inner.data_type(), DataType::Utf8 | DataType::LargeUtf8 | DataType::Utf8View)
    {
        let mut values = Vec::new();
        for a in arrays {
            for r in 0..a.len() {
                let items = match a.data_type() {
                    DataType::List(_) => a.as_list::<i32>().value(r),
                    _ => a.as_list::<i64>().value(r),
                };
                values.push(arrow_cast_string(items.as_ref()).into_iter().flatten().collect());
            }
        }
        return Ok(Some(Column::TextList { values }));
    }
    if matches!(dt, DataType::Binary | DataType::LargeBinary | DataType::BinaryView) {
        let bytes = arrays.iter().flat_map(|a| (0..a.len()).map(|r| binary_value(a.as_ref(), r))).collect();
        return Ok(Some(Column::Image { bytes }));
    }
    if !numeric_leaf(&dt) {
        return Ok(None);
    }
    let mut values = Vec::new();
    let mut width = None;
    for a in arrays {
        if let Some(w) = append_flat(a.as_ref(), &mut values) {
            match width {
                Some(prev) if prev != w => return Err(format!("rows of {w} values after rows of {prev}")),
                _ => width = Some(w),
            }
            continue;
        }
        for r in 0..a.len() {
            let before = values.len();
            flatten_row(a.as_ref(), r, &mut values)?;
            let w = values.len().saturating_sub(before);
            match width {
                None => width = Some(w),
                Some(prev) if prev != w => {
                    return Err(format!("row {r} has {w} values, earlier rows {prev}"));
                }
                _ => {}
            }
        }
    }
    Ok(Some(Column::Numeric { values, width: width.unwrap_or(1) }))
}

fn binary_value(a: &dyn Array, r: usize) -> Option<Vec<u8>> {
    if a.is_null(r) {
        return None;
    }
    match a.data_type() {
        DataType::Binary => Some(a.as_binary::<i32>().value(r).to_vec()),
        DataType::LargeBinary => Some(a.as_binary::<i64>().value(r).to_vec()),
        DataType::BinaryView => Some(a.as_binary_view().value(r).to_vec()),
        _ => None,
    }
}

fn arrow_cast_string(a: &dyn Array) -> Vec<Option<String>> {
    let get = |r: usize| -> Option<String> {
        if a.is_null(r) {
            return None;
        }
        Some(match a.data_type() {
            DataType::Utf8 => a.as_string::<i32>().value(r).to_owned(),
            DataType::LargeUtf8 => a.as_string::<i64>().value(r).to_owned(),
            DataType::Utf8View => a.as_string_view().value(r).to_owned(),
            _ => return None,
        })
    };
    (0..a.len()).map(get).collect()
}

/// Numbers (or booleans), possibly in nested lists: what [`Column::Numeric`] holds. Other
/// column types (structs in lists, maps...) are skipped, never a reason to fail an episode.
fn numeric_leaf(dt: &DataType) -> bool {
    match dt {
        DataType::List(f) | DataType::LargeList(f) | DataType::FixedSizeList(f, _) => {
            numeric_leaf(f.data_type())
        }
        DataType::Boolean => true,
        d => {
            d.is_numeric()
                && !matches!(d, DataType::Float16 | DataType::Decimal128(..) | DataType::Decimal256(..))
        }
    }
}

/// Fast path for the common layouts (a float/int scalar, or a fixed-size list of floats)
/// without nulls: copy the whole buffer at once. Returns the row width, `None` when the
/// array needs the general row-by-row path.
fn append_flat(a: &dyn Array, out: &mut Vec<f64>) -> Option<usize> {
    fn scalars(a: &dyn Array, out: &mut Vec<f64>) -> bool {
        if a.null_count() > 0 {
            return false;
        }
        match a.data_type() {
            DataType::Float32 => {
                out.extend(a.as_primitive::<Float32Type>().values().iter().map(|v| f64::from(*v)));
            }
            DataType::Float64 => out.extend_from_slice(a.as_primitive::<Float64Type>().values()),
            DataType::Int64 => out.extend(a.as_primitive::<Int64Type>().values().iter().map(|v| *v as f64)),
            DataType::Int32 => {
                out.extend(a.as_primitive::<Int32Type>().values().iter().map(|v| f64::from(*v)));
            }
            _ => return false,
        }
        true
    }
    match a.data_type() {
        DataType::FixedSizeList(_, w) => {
            let l = a.as_fixed_size_list();
            let w = usize::try_from(*w).ok()?;
            let inner = l.values().slice(l.offset().checked_mul(w)?, l.len().checked_mul(w)?);
            (l.null_count() == 0 && scalars(inner.as_ref(), out)).then_some(w)
        }
        _ => scalars(a, out).then_some(1),
    }
}

/// Append row `r` of a (possibly nested list) numeric array; nulls become NaN.
fn flatten_row(a: &dyn Array, r: usize, out: &mut Vec<f64>) -> Result<(), String> {
    macro_rules! prim {
        ($t:ty) => {{
            let p = a.as_primitive::<$t>();
            // One macro for every width: i64/u64 may round above 2^53, fine for dataset values.
            #[allow(clippy::cast_lossless)]
            out.push(if p.is_null(r) { f64::NAN } else { p.value(r) as f64 });
        }};
    }
    match a.data_type() {
        DataType::Float32 => prim!(Float32Type),
        DataType::Float64 => prim!(Float64Type),
        DataType::Int8 => prim!(Int8Type),
        DataType::Int16 => prim!(Int16Type),
        DataType::Int32 => prim!(Int32Type),
        DataType::Int64 => prim!(Int64Type),
        DataType::UInt8 => prim!(UInt8Type),
        DataType::UInt16 => prim!(UInt16Type),
        DataType::UInt32 => prim!(UInt32Type),
        DataType::UInt64 => prim!(UInt64Type),
        DataType::Boolean => {
            let b = a.as_boolean();
            out.push(if b.is_null(r) {
                f64::NAN
            } else if b.value(r) {
                1.0
            } else {
                0.0
            });
        }
        DataType::FixedSizeList(_, _) => {
            let l = a.as_fixed_size_list();
            let inner = l.value(r);
            for k in 0..inner.len() {
                flatten_row(inner.as_ref(), k, out)?;
            }
        }
        DataType::List(_) => {
            let inner = a.as_list::<i32>().value(r);
            for k in 0..inner.len() {
                flatten_row(inner.as_ref(), k, out)?;
            }
        }
        DataType::LargeList(_) => {
            let inner = a.as_list::<i64>().value(r);
            for k in 0..inner.len() {
                flatten_row(inner.as_ref(), k, out)?;
            }
        }
        other => return Err(format!("unsupported column type {other}")),
    }
    Ok(())
}
