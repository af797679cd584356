//! The manifest (SPEC §9) as JSONL and Parquet, with the full threshold set and the tool
//! version; the rows themselves come from the live session.

use std::borrow::Borrow;
use std::io::Write;
use std::sync::Arc;

use arrow_array::builder::{Float64Builder, ListBuilder, StringBuilder, StructBuilder};
use arrow_array::{ArrayRef, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Fields, Schema};
use parquet::arrow::ArrowWriter;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use serde_json::{Value, json};

/// One reason of a verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct ReasonRow {
    pub rule: &'static str,
    pub value: f64,
    pub threshold: f64,
    pub detail: String,
}

/// What the reviewers said of an episode.
#[derive(Debug, Clone, PartialEq)]
pub struct ReviewRow {
    /// The merged label (`None`: every reviewer cleared theirs).
    pub label: Option<&'static str>,
    pub conflict: bool,
    /// Each reviewer with their label and note.
    pub reviewers: Vec<(String, &'static str, String)>,
    pub tags: Vec<String>,
}

/// One episode of the manifest.
#[derive(Debug, Clone, PartialEq)]
pub struct ManifestRow {
    pub source: String,
    pub episode_index: u32,
    /// The verdict in force (SPEC §11's `verdict`).
    pub verdict: &'static str,
    /// The rules' verdict, and whether `verdict` came from the rules or a review.
    pub rule_verdict: &'static str,
    pub verdict_source: &'static str,
    pub hours: f64,
    pub reasons: Vec<ReasonRow>,
    pub review: Option<ReviewRow>,
}

fn num(v: f64) -> Value {
    serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)
}

/// A reason as summary.json and the manifest write it: `unreadable` carries its error
/// instead of a value and threshold.
pub fn reason_json(r: &ReasonRow) -> Value {
    let mut v =
        json!({"rule": r.rule, "value": num(r.value), "threshold": num(r.threshold), "detail": r.detail});
    if r.rule == "unreadable" {
        v["value"] = Value::Null;
        v["threshold"] = Value::Null;
        v["error"] = Value::String(r.detail.clone());
    }
    v
}

/// One episode as summary.json and the manifest write it.
pub fn episode_json(r: &ManifestRow) -> Value {
    let mut v = json!({
        "source": r.source,
        "episode_index": r.episode_index,
        "verdict": r.verdict,
        "verdict_source": r.verdict_source,
        "rule_verdict": r.rule_verdict,
        "hours": num(r.hours),
        "reasons": r.reasons.iter().map(reason_json).collect::<Vec<_>>(),
    });
    if let Some(review) = &r.review {
        v["review"] = json!({
            "label": review.label,
            "conflict": review.conflict,
            "reviewers": review.reviewers.iter().map(|(who, label, note)| json!({"reviewer": who, "label": label, "note": note})).collect::<Vec<_>>(),
            "tags": review.tags,
        });
    }
    v
}

/// The manifest as JSON lines: a header line (`"type": "header"`, tool version, thresholds),
/// then one `"type": "episode"` line per episode, each written as it comes.
pub fn write_jsonl(
    out: &mut dyn Write,
    config: &Value,
    rows: impl IntoIterator<Item = impl Borrow<ManifestRow>>,
    tool_version: &str,
) -> std::io::Result<()> {
    let header = json!({"type": "header", "tool_version": tool_version, "config": config});
    serde_json::to_writer(&mut *out, &header)?;
    out.write_all(b"\n")?;
    for r in rows {
        let mut line = json!({"type": "episode"});
        if let (Some(l), Value::Object(e)) = (line.as_object_mut(), episode_json(r.borrow())) {
            l.extend(e);
        }
        serde_json::to_writer(&mut *out, &line)?;
        out.write_all(b"\n")?;
    }
    Ok(())
}

fn reason_fields() -> Fields {
    Fields::from(vec![
        Field::new("rule", DataType::Utf8, false),
        Field::new("value", DataType::Float64, true),
        Field::new("threshold", DataType::Float64, true),
        Field::new("detail", DataType::Utf8, true),
    ])
}

/// Rows per Parquet row group: the writer holds one group's rows, so a manifest of a
/// million episodes streams.
const GROUP_ROWS: usize = 65_536;

/// The manifest as Parquet: one row per episode (`reasons` a list of structs), in row groups
/// of [`GROUP_ROWS`]; the tool version and the thresholds (JSON) in the file's key-value
/// metadata.
pub fn write_parquet<W: Write + Send>(
    out: W,
    config: &Value,
    rows: impl IntoIterator<Item = impl Borrow<ManifestRow>>,
    tool_version: &str,
) -> std::io::Result<()> {
    write_parquet_grouped(out, config, rows, tool_version, GROUP_ROWS)
}

fn write_parquet_grouped<W: Write + Send>(
    out: W,
    config: &Value,
    rows: impl IntoIterator<Item = impl Borrow<ManifestRow>>,
    tool_version: &str,
    group_rows: usize,
) -> std::io::Result<()> {
    let metadata = vec![
        KeyValue::new("acego_view.tool_version".to_owned(), tool_version.to_owned()),
        KeyValue::new("acego_view.config".to_owned(), config.to_string()),
    ];
    let props = WriterProperties::builder()
        .set_key_value_metadata(Some(metadata))
        .set_max_row_group_row_count(Some(group_rows))
        .build();
    let schema = batch::<ManifestRow>(&[]).map_err(std::io::Error::other)?.schema();
    let mut w = ArrowWriter::try_new(out, schema, Some(props)).map_err(std::io::Error::other)?;
    let mut rows = rows.into_iter();
    loop {
        let group: Vec<_> = rows.by_ref().take(group_rows).collect();
        if group.is_empty() {
            break;
        }
        w.write(&batch(&group).map_err(std::io::Error::other)?).map_err(std::io::Error::other)?;
    }
    w.close().map_err(std::io::Error::other)?;
    Ok(())
}

/// One row group's rows as a record batch.
fn batch<B: Borrow<ManifestRow>>(rows: &[B]) -> Result<RecordBatch, arrow_schema::ArrowError> {
    let rows: Vec<&ManifestRow> = rows.iter().map(Borrow::borrow).collect();
    let mut reasons = ListBuilder::new(StructBuilder::from_fields(reason_fields(), rows.len()));
    for r in &rows {
        let b = reasons.values();
        for reason in &r.reasons {
            b.field_builder::<StringBuilder>(0).expect("rule").append_value(reason.rule);
            let opt = |v: f64| v.is_finite().then_some(v);
            b.field_builder::<Float64Builder>(1).expect("value").append_option(opt(reason.value));
            b.field_builder::<Float64Builder>(2).expect("threshold").append_option(opt(reason.threshold));
            b.field_builder::<StringBuilder>(3).expect("detail").append_value(&reason.detail);
            b.append(true);
        }
        reasons.append(true);
    }
    let columns: Vec<(&str, ArrayRef)> = vec![
        ("source", Arc::new(StringArray::from_iter_values(rows.iter().map(|r| r.source.as_str())))),
        (
            "episode_index",
            Arc::new(Int64Array::from_iter_values(rows.iter().map(|r| i64::from(r.episode_index)))),
        ),
        ("verdict", Arc::new(StringArray::from_iter_values(rows.iter().map(|r| r.verdict)))),
        ("verdict_source", Arc::new(StringArray::from_iter_values(rows.iter().map(|r| r.verdict_source)))),
        ("rule_verdict", Arc::new(StringArray::from_iter_values(rows.iter().map(|r| r.rule_verdict)))),
        (
            "review_label",
            Arc::new(StringArray::from_iter(rows.iter().map(|r| r.review.as_ref().and_then(|v| v.label)))),
        ),
        (
            "review_conflict",
            Arc::new(arrow_array::BooleanArray::from(
                rows.iter().map(|r| r.review.as_ref().map(|v| v.conflict)).collect::<Vec<_>>(),
            )),
        ),
        (
            "review_tags",
            Arc::new(StringArray::from_iter(
                rows.iter().map(|r| r.review.as_ref().map(|v| v.tags.join(","))),
            )),
        ),
        ("hours", Arc::new(Float64Array::from_iter_values(rows.iter().map(|r| r.hours)))),
        ("reasons", Arc::new(reasons.finish())),
    ];
    let fields: Vec<Field> =
        columns.iter().map(|(n, a)| Field::new(*n, a.data_type().clone(), true)).collect();
    RecordBatch::try_new(Arc::new(Schema::new(fields)), columns.into_iter().map(|c| c.1).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use arrow_array::Array;
    use arrow_array::cast::AsArray;
    use arrow_array::types::{Float64Type, Int64Type};
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

    /// Episode `i`: `i % 3` reasons (the second without a threshold), a review on episode 4.
    fn row(i: u32) -> ManifestRow {
        let reason = |k: u32| ReasonRow {
            rule: "spike",
            value: f64::from(k),
            threshold: if k == 1 { f64::NAN } else { 3.0 },
            detail: format!("d{k}"),
        };
        ManifestRow {
            source: format!("s{}", i % 2),
            episode_index: i,
            verdict: if i.is_multiple_of(3) { "keep" } else { "reject" },
            rule_verdict: "keep",
            verdict_source: "rules",
            hours: f64::from(i) / 3600.0,
            reasons: (0..i % 3).map(reason).collect(),
            review: (i == 4).then(|| ReviewRow {
                label: Some("keep"),
                conflict: true,
                reviewers: vec![("ann".into(), "keep", "fine".into())],
                tags: vec!["a".into(), "b".into()],
            }),
        }
    }

    #[test]
    fn the_parquet_manifest_is_written_in_row_groups_holding_every_row() {
        let rows: Vec<ManifestRow> = (0..7).map(row).collect();
        let config = json!({"spike_sigma": 3.0});
        let mut bytes = Vec::new();
        write_parquet_grouped(&mut bytes, &config, &rows, "v9", 3).unwrap();
        let reader = ParquetRecordBatchReaderBuilder::try_new(bytes::Bytes::from(bytes)).unwrap();
        let meta = reader.metadata().clone();
        let groups: Vec<i64> =
            meta.row_groups().iter().map(parquet::file::metadata::RowGroupMetaData::num_rows).collect();
        assert_eq!(groups, [3, 3, 1]);
        let kv: Vec<(String, Option<String>)> = meta
            .file_metadata()
            .key_value_metadata()
            .unwrap()
            .iter()
            .map(|k| (k.key.clone(), k.value.clone()))
            .collect();
        assert!(kv.contains(&("acego_view.tool_version".into(), Some("v9".into()))), "{kv:?}");
        assert!(kv.contains(&("acego_view.config".into(), Some(r#"{"spike_sigma":3.0}"#.into()))), "{kv:?}");
        let batches: Vec<RecordBatch> = reader.build().unwrap().collect::<Result<_, _>>().unwrap();
        let all = arrow_select::concat::concat_batches(&batches[0].schema(), &batches).unwrap();
        let index: Vec<i64> = all["episode_index"].as_primitive::<Int64Type>().values().to_vec();
        assert_eq!(index, [0, 1, 2, 3, 4, 5, 6]);
        let verdicts: Vec<&str> = all["verdict"].as_string::<i32>().iter().map(Option::unwrap).collect();
        assert_eq!(verdicts, ["keep", "reject", "reject", "keep", "reject", "reject", "keep"]);
        let reasons = all["reasons"].as_list::<i32>();
        let counts: Vec<usize> = (0..7).map(|i| reasons.value(i).len()).collect();
        assert_eq!(counts, [0, 1, 2, 0, 1, 2, 0]);
        let threshold = reasons.value(5);
        let threshold = threshold.as_struct().column(2).as_primitive::<Float64Type>();
        assert_eq!((threshold.value(0), threshold.is_null(1)), (3.0, true), "NaN is written as null");
        let tags = all["review_tags"].as_string::<i32>();
        assert_eq!((tags.value(4), tags.is_null(3)), ("a,b", true));
        // The same rows in one group: the same table.
        let mut one = Vec::new();
        write_parquet(&mut one, &config, &rows, "v9").unwrap();
        let one = ParquetRecordBatchReaderBuilder::try_new(bytes::Bytes::from(one)).unwrap();
        assert_eq!(one.metadata().num_row_groups(), 1);
        assert_eq!(one.build().unwrap().next().unwrap().unwrap(), all);
        // No rows: a readable file of the same columns.
        let mut empty = Vec::new();
        write_parquet(&mut empty, &config, std::iter::empty::<ManifestRow>(), "v9").unwrap();
        let empty = ParquetRecordBatchReaderBuilder::try_new(bytes::Bytes::from(empty)).unwrap();
        assert_eq!((empty.metadata().file_metadata().num_rows(), empty.schema().fields().len()), (0, 10));
    }

    #[test]
    fn the_jsonl_manifest_is_a_header_then_a_line_per_episode() {
        let mut out = Vec::new();
        write_jsonl(&mut out, &json!({"spike_sigma": 3.0}), (0..5).map(row), "v9").unwrap();
        let lines: Vec<Value> =
            String::from_utf8(out).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
        assert_eq!(lines.len(), 6);
        assert_eq!(lines[0], json!({"type": "header", "tool_version": "v9", "config": {"spike_sigma": 3.0}}));
        assert_eq!(
            (lines[3]["type"].as_str(), lines[3]["episode_index"].as_u64()),
            (Some("episode"), Some(2))
        );
        assert_eq!(lines[3]["reasons"][1]["threshold"], Value::Null);
        assert_eq!(lines[5]["review"]["tags"], json!(["a", "b"]));
        assert!(lines[4].get("review").is_none());
    }
}
