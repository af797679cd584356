//! `meta/info.json`: version, fps, features with shapes and per-dimension names, path
//! templates.

use std::collections::BTreeMap;

use serde_json::Value;

use crate::error::LoadError;

/// The LeRobot on-disk layouts this reader understands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum CodebaseVersion {
    V2_0,
    V2_1,
    V3_0,
}

impl CodebaseVersion {
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "v2.0" => Some(Self::V2_0),
            "v2.1" => Some(Self::V2_1),
            "v3.0" => Some(Self::V3_0),
            _ => None,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Self::V2_0 => "v2.0",
            Self::V2_1 => "v2.1",
            Self::V3_0 => "v3.0",
        }
    }
}

/// A declared feature (column or camera stream).
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureSpec {
    pub dtype: String,
    pub shape: Vec<usize>,
    /// Per-dimension names (flattened), empty when none are declared. Camera features keep
    /// their axis names (`height`, `width`, `channels`) here.
    pub names: Vec<String>,
}

impl FeatureSpec {
    /// `video` or `image`: a camera stream.
    pub fn is_camera(&self) -> bool {
        self.dtype == "video" || self.dtype == "image"
    }

    /// Values per row: the product of the shape.
    pub fn width(&self) -> usize {
        self.shape.iter().product::<usize>().max(1)
    }

    /// (height, width) of a camera feature, from its shape and axis names (HWC or CHW).
    pub fn image_size(&self) -> Option<(u32, u32)> {
        if self.shape.len() != 3 {
            return None;
        }
        let at = |name: &str| self.names.iter().position(|n| n == name).map(|i| self.shape[i] as u32);
        match (at("height"), at("width")) {
            (Some(h), Some(w)) => Some((h, w)),
            _ if self.shape[0] <= 4 => Some((self.shape[1] as u32, self.shape[2] as u32)),
            _ => Some((self.shape[0] as u32, self.shape[1] as u32)),
        }
    }
}

/// The fields of `meta/info.json` the viewer uses.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetInfo {
    pub codebase_version: CodebaseVersion,
    pub fps: f64,
    pub robot_type: Option<String>,
    pub total_episodes: usize,
    pub total_frames: usize,
    pub chunks_size: usize,
    pub data_path: String,
    pub video_path: Option<String>,
    /// Features in file order.
    pub features: Vec<(String, FeatureSpec)>,
}

impl DatasetInfo {
    /// Parse `info.json` text; `file` names it in errors.
    pub fn parse(file: &str, text: &[u8]) -> Result<Self, LoadError> {
        let v: Value = serde_json::from_slice(text)
            .map_err(|e| LoadError::file(file, format!("not valid JSON: {e}")))?;
        let field = |k: &str| v.get(k).ok_or_else(|| LoadError::field(file, k, "missing"));
        let version_text = field("codebase_version")?
            .as_str()
            .ok_or_else(|| LoadError::field(file, "codebase_version", "not a string"))?;
        let codebase_version = CodebaseVersion::parse(version_text).ok_or_else(|| {
            LoadError::field(
                file,
                "codebase_version",
                format!("unknown version `{version_text}` (supported: v2.0, v2.1, v3.0)"),
            )
        })?;
        let number = |k: &str| -> Result<f64, LoadError> {
            field(k)?.as_f64().ok_or_else(|| LoadError::field(file, k, "not a number"))
        };
        let count = |k: &str| -> Result<usize, LoadError> {
            field(k)?
                .as_u64()
                .map(|n| n as usize)
                .ok_or_else(|| LoadError::field(file, k, "not a non-negative integer"))
        };
        let fps = number("fps")?;
        if !(fps.is_finite() && fps > 0.0) {
            return Err(LoadError::field(file, "fps", format!("must be positive, got {fps}")));
        }
        let string = |k: &str| -> Result<String, LoadError> {
            field(k)?.as_str().map(str::to_owned).ok_or_else(|| LoadError::field(file, k, "not a string"))
        };
        let features_obj = field("features")?
            .as_object()
            .ok_or_else(|| LoadError::field(file, "features", "not an object"))?;
        let mut features = Vec::new();
        for (name, spec) in features_obj {
            features.push((name.clone(), parse_feature(file, name, spec)?));
        }
        Ok(Self {
            codebase_version,
            fps,
            robot_type: v.get("robot_type").and_then(Value::as_str).map(str::to_owned),
            total_episodes: count("total_episodes")?,
            total_frames: count("total_frames")?,
            chunks_size: v.get("chunks_size").and_then(Value::as_u64).map_or(1000, |n| n.max(1) as usize),
            data_path: string("data_path")?,
            video_path: v.get("video_path").and_then(Value::as_str).map(str::to_owned),
            features,
        })
    }

    pub fn feature(&self, name: &str) -> Option<&FeatureSpec> {
        self.features.iter().find(|(n, _)| n == name).map(|(_, f)| f)
    }

    /// Camera features (`video` and `image`), in file order.
    pub fn cameras(&self) -> impl Iterator<Item = (&str, &FeatureSpec)> {
        self.features.iter().filter(|(_, f)| f.is_camera()).map(|(n, f)| (n.as_str(), f))
    }
}

fn parse_feature(file: &str, name: &str, spec: &Value) -> Result<FeatureSpec, LoadError> {
    let key = |k: &str| format!("features.{name}.{k}");
    let dtype = spec
        .get("dtype")
        .and_then(Value::as_str)
        .ok_or_else(|| LoadError::field(file, key("dtype"), "missing or not a string"))?
        .to_owned();
    let shape = match spec.get("shape") {
        None => vec![1],
        Some(Value::Array(dims)) => dims
            .iter()
            .map(|d| d.as_u64().map(|d| d as usize))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| LoadError::field(file, key("shape"), "not a list of non-negative integers"))?,
        Some(_) => return Err(LoadError::field(file, key("shape"), "not a list")),
    };
    let mut names = Vec::new();
    if let Some(n) = spec.get("names") {
        flatten_names(n, &mut names);
    }
    Ok(FeatureSpec { dtype, shape, names })
}

/// `names` comes as a list, a nested list, or an object such as `{"motors": [...]}`.
fn flatten_names(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::String(s) => out.push(s.clone()),
        Value::Array(items) => items.iter().for_each(|i| flatten_names(i, out)),
        Value::Object(map) => map.values().for_each(|i| flatten_names(i, out)),
        _ => {}
    }
}

/// Expand a LeRobot path template such as `data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet`.
/// Supports `{name}` and `{name:0Nd}`; an unknown name is an error naming the template.
pub fn expand_template(template: &str, values: &BTreeMap<&str, TemplateValue<'_>>) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = template;
    while let Some(open) = rest.find('{') {
        out.push_str(&rest[..open]);
        let close = rest[open..].find('}').ok_or_else(|| format!("unclosed `{{` in `{template}`"))? + open;
        let inner = &rest[open + 1..close];
        let (name, format) = inner.split_once(':').unwrap_or((inner, ""));
        let value =
            values.get(name).ok_or_else(|| format!("unknown placeholder `{name}` in `{template}`"))?;
        match value {
            TemplateValue::Int(n) => {
                let width: usize = format.trim_start_matches('0').trim_end_matches('d').parse().unwrap_or(0);
                out.push_str(&format!("{n:0width$}"));
            }
            TemplateValue::Text(s) => out.push_str(s),
        }
        rest = &rest[close + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// A value substituted into a path template.
#[derive(Debug, Clone, Copy)]
pub enum TemplateValue<'a> {
    Int(usize),
    Text(&'a str),
}
