//! What a QC run hands on: `summary.json` (the SPEC §11 contract, shared by `qc --json` and
//! the report) and the manifest (SPEC §9) as JSONL and Parquet, with the full threshold set
//! and the tool version.

use std::sync::Arc;

use acego_core::qc::{Evaluation, QcThresholds, StatsTable, caption_ok, rules};
use arrow_array::builder::{Float64Builder, ListBuilder, StringBuilder, StructBuilder};
use arrow_array::{ArrayRef, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Fields, Schema};
use parquet::arrow::ArrowWriter;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use serde_json::{Value, json};

use crate::mixture::Mixture;

/// One reason of a verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct ReasonRow {
    pub rule: &'static str,
    pub value: f64,
    pub threshold: f64,
    pub detail: String,
}

/// One episode of the manifest.
#[derive(Debug, Clone, PartialEq)]
pub struct ManifestRow {
    pub source: String,
    pub episode_index: u32,
    pub verdict: &'static str,
    pub hours: f64,
    pub reasons: Vec<ReasonRow>,
}

/// Thresholds in force per source (`[qc]` with `[qc.source.NAME]` applied).
pub fn thresholds(mixture: &Mixture) -> Vec<QcThresholds> {
    mixture.sources.iter().map(|s| mixture.config.thresholds_for(&s.config.name)).collect()
}

/// The manifest rows of an evaluation.
pub fn rows(
    mixture: &Mixture,
    table: &StatsTable,
    evaluation: &Evaluation,
    thresholds: &[QcThresholds],
) -> Vec<ManifestRow> {
    (0..table.len())
        .map(|i| {
            let s = usize::from(table.source[i]);
            let t = &thresholds[s];
            let caption = table.tasks.get(table.task[i] as usize).is_some_and(|task| caption_ok(task, t));
            let reasons = rules::reasons(table, i, t, caption)
                .into_iter()
                .map(|r| ReasonRow {
                    rule: r.rule.id(),
                    value: r.value,
                    threshold: r.threshold,
                    detail: table.error(i).map_or_else(|| r.detail.to_owned(), str::to_owned),
                })
                .collect();
            ManifestRow {
                source: mixture.sources.get(s).map_or_else(String::new, |x| x.config.name.clone()),
                episode_index: table.episode_index[i],
                verdict: evaluation.rows[i].verdict.as_str(),
                hours: table.duration_s[i] / 3600.0,
                reasons,
            }
        })
        .collect()
}

fn num(v: f64) -> Value {
    serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)
}

/// The thresholds in force, as the `config` object of summary.json and the manifest.
pub fn config_json(mixture: &Mixture) -> Value {
    let sources: serde_json::Map<String, Value> = mixture
        .sources
        .iter()
        .map(|s| {
            (
                s.config.name.clone(),
                serde_json::to_value(mixture.config.thresholds_for(&s.config.name)).unwrap_or(Value::Null),
            )
        })
        .collect();
    json!({
        "qc": serde_json::to_value(&mixture.config.qc.global).unwrap_or(Value::Null),
        "qc_by_source": sources,
        "reliability": serde_json::to_value(mixture.config.reliability).unwrap_or(Value::Null),
        "chunking": serde_json::to_value(mixture.config.chunking).unwrap_or(Value::Null),
        "rules": rules::Rule::ALL.iter().map(|r| json!({"id": r.id(), "version": r.version()})).collect::<Vec<_>>(),
    })
}

fn reason_json(r: &ReasonRow) -> Value {
    let mut v =
        json!({"rule": r.rule, "value": num(r.value), "threshold": num(r.threshold), "detail": r.detail});
    if r.rule == "unreadable" {
        v["value"] = Value::Null;
        v["threshold"] = Value::Null;
        v["error"] = Value::String(r.detail.clone());
    }
    v
}

/// `summary.json`: `{tool_version, config, sources: [...], episodes: [...]}` (SPEC §11).
pub fn summary_json(
    mixture: &Mixture,
    evaluation: &Evaluation,
    rows: &[ManifestRow],
    tool_version: &str,
) -> Value {
    let sources: Vec<Value> = mixture
        .sources
        .iter()
        .zip(&evaluation.sources)
        .map(|(s, c)| {
            let per_rule: serde_json::Map<String, Value> = rules::Rule::ALL
                .iter()
                .filter(|r| c.per_rule[**r as usize] > 0)
                .map(|r| (r.id().to_owned(), json!(c.per_rule[*r as usize])))
                .collect();
            json!({
                "name": s.config.name,
                "kind": s.kind().as_str(),
                "episodes": c.episodes,
                "hours": num(c.hours),
                "kept": c.kept,
                "rejected": c.rejected,
                "fixup": c.fixup,
                "kept_hours": num(c.kept_hours),
                "rejected_hours": num(c.rejected_hours),
                "per_rule": per_rule,
            })
        })
        .collect();
    let episodes: Vec<Value> = rows
        .iter()
        .map(|r| {
            json!({
                "source": r.source,
                "episode_index": r.episode_index,
                "verdict": r.verdict,
                "hours": num(r.hours),
                "reasons": r.reasons.iter().map(reason_json).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({"tool_version": tool_version, "config": config_json(mixture), "sources": sources, "episodes": episodes})
}

/// The manifest as JSON lines: a header line (`"type": "header"`, tool version, thresholds),
/// then one `"type": "episode"` line per episode.
pub fn manifest_jsonl(mixture: &Mixture, rows: &[ManifestRow], tool_version: &str) -> Vec<u8> {
    let mut out = Vec::new();
    let header = json!({"type": "header", "tool_version": tool_version, "config": config_json(mixture)});
    out.extend(serde_json::to_vec(&header).unwrap_or_default());
    out.push(b'\n');
    for r in rows {
        let line = json!({
            "type": "episode",
            "source": r.source,
            "episode_index": r.episode_index,
            "verdict": r.verdict,
            "hours": num(r.hours),
            "reasons": r.reasons.iter().map(reason_json).collect::<Vec<_>>(),
        });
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
pub fn manifest_parquet(
    mixture: &Mixture,
    rows: &[ManifestRow],
    tool_version: &str,
) -> Result<Vec<u8>, String> {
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
        KeyValue::new("acego_view.config".to_owned(), config_json(mixture).to_string()),
    ];
    let props = WriterProperties::builder().set_key_value_metadata(Some(metadata)).build();
    let mut buf = Vec::new();
    let mut w = ArrowWriter::try_new(&mut buf, schema, Some(props)).map_err(|e| e.to_string())?;
    w.write(&batch).map_err(|e| e.to_string())?;
    w.close().map_err(|e| e.to_string())?;
    Ok(buf)
}
