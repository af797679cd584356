//! The manifest (SPEC §9) as JSONL and Parquet, with the full threshold set and the tool
//! version; the rows themselves come from the live session.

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
/// then one `"type": "episode"` line per episode.
pub fn manifest_jsonl(config: &Value, rows: &[ManifestRow], tool_version: &str) -> Vec<u8> {
    let mut out = Vec::new();
    let header = json!({"type": "header", "tool_version": tool_version, "config": config});
    out.extend(serde_json::to_vec(&header).unwrap_or_default());
    out.push(b'\n');
    for r in rows {
        let mut line = json!({"type": "episode"});
        if let (Some(l), Value::Object(e)) = (line.as_object_mut(), episode_json(r)) {
            l.extend(e);
        }
        out.extend(serde_json::to_vec(&line).unwrap_or_default());
        out.push(b'\n');
    }
    out
}

fn reason_fields() -> Fields {
    Fields::from(vec![
        Field::new("rule", DataType::Utf8, false),
        Field::new("value", DataType::Float64, true),
        Field::new("threshold", DataType::Float64, true),
        Field::new("detail", DataType::Utf8, true),
    ])
}

/// The manifest as Parquet: one row per episode (`reasons` a list of structs); the tool
/// version and the thresholds (JSON) in the file's key-value metadata.
pub fn manifest_parquet(config: &Value, rows: &[ManifestRow], tool_version: &str) -> Result<Vec<u8>, String> {
    let mut reasons = ListBuilder::new(StructBuilder::from_fields(reason_fields(), rows.len()));
    for r in rows {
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
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), columns.into_iter().map(|c| c.1).collect())
        .map_err(|e| e.to_string())?;
    let metadata = vec![
        KeyValue::new("acego_view.tool_version".to_owned(), tool_version.to_owned()),
        KeyValue::new("acego_view.config".to_owned(), config.to_string()),
    ];
    let props = WriterProperties::builder().set_key_value_metadata(Some(metadata)).build();
    let mut buf = Vec::new();
    let mut w = ArrowWriter::try_new(&mut buf, schema, Some(props)).map_err(|e| e.to_string())?;
    w.write(&batch).map_err(|e| e.to_string())?;
    w.close().map_err(|e| e.to_string())?;
    Ok(buf)
}
