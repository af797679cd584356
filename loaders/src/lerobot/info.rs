//! `meta/info.json`: version, fps, features with shapes and per-dimension names, path
//! templates.
#![warn(clippy::indexing_slicing, clippy::arithmetic_side_effects)]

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

    /// Values per row: the product of the shape (bounded at parse time).
    pub fn width(&self) -> usize {
        self.shape.iter().product::<usize>().max(1)
    }

    /// (height, width) of a camera feature, from its shape and axis names (HWC or CHW).
    pub fn image_size(&self) -> Option<(u32, u32)> {
        let &[a, b, c] = self.shape.as_slice() else { return None };
        let at = |name: &str| {
            let i = self.names.iter().position(|n| n == name)?;
            self.shape.get(i).map(|&v| v as u32)
        };
        match (at("height"), at("width")) {
            (Some(h), Some(w)) => Some((h, w)),
            _ if a <= 4 => Some((b as u32, c as u32)),
            _ => Some((a as u32, b as u32)),
        }
    }
}

/// Frame rates outside this range are typos or hostile (loops and durations derive from it).
/// Columns LeRobot writes itself in every dataset (the export renumbers them).
pub const BOOKKEEPING: [&str; 5] = ["timestamp", "frame_index", "episode_index", "index", "task_index"];

pub const MIN_FPS: f64 = 1e-3;
pub const MAX_FPS: f64 = 1e5;
/// Values per row of one feature at most (2^28: a 16K x 16K RGB frame fits).
pub const MAX_FEATURE_WIDTH: usize = 1 << 28;
/// Widest `{name:0Nd}` padding a path template may ask for.
pub const MAX_PAD_WIDTH: usize = 32;

/// A path template must stay inside the dataset: relative, no `..`, padding in bounds.
fn template(file: &str, key: &str, t: &str) -> Result<String, LoadError> {
    let bad = |why: String| Err(LoadError::field(file, key, format!("`{t}`: {why}")));
    if crate::bytes_source::is_absolute(t) || t.contains('\\') {
        return bad("must be a relative path inside the dataset".into());
    }
    if t.split('/').any(|part| part == "..") {
        return bad("`..` would leave the dataset".into());
    }
    let mut rest = t;
    while let Some((_, after)) = rest.split_once('{') {
        let Some((inner, tail)) = after.split_once('}') else { return bad("unclosed `{`".into()) };
        if let Some((_, format)) = inner.split_once(':') {
            let width = format.trim_start_matches('0').trim_end_matches('d');
            if width.parse::<usize>().map_or(!width.is_empty(), |w| w > MAX_PAD_WIDTH) {
                return bad(format!("padding `{format}` (at most {MAX_PAD_WIDTH} digits)"));
            }
        }
        rest = tail;
    }
    Ok(t.to_owned())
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
        if !(MIN_FPS..=MAX_FPS).contains(&fps) {
            let shown = acego_core::number::shown(fps);
            return Err(LoadError::field(file, "fps", format!("{shown} is outside [{MIN_FPS}, {MAX_FPS}]")));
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
            chunks_size: match v.get("chunks_size") {
                None => 1000,
                Some(c) => c.as_u64().filter(|&n| n > 0 && n <= u64::from(u32::MAX)).ok_or_else(|| {
                    LoadError::field(file, "chunks_size", format!("{c} is not a positive integer"))
                })? as usize,
            },
            data_path: template(file, "data_path", &string("data_path")?)?,
            video_path: match v.get("video_path") {
                None | Some(Value::Null) => None,
                Some(Value::String(t)) => Some(template(file, "video_path", t)?),
                Some(_) => return Err(LoadError::field(file, "video_path", "not a string")),
            },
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
    let product = shape.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d));
    if product.is_none_or(|p| p > MAX_FEATURE_WIDTH) || shape.len() > 8 {
        return Err(LoadError::field(
            file,
            key("shape"),
            format!("{shape:?} is too large (at most 8 axes and {MAX_FEATURE_WIDTH} values a row)"),
        ));
    }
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
    while let Some((before, after)) = rest.split_once('{') {
        out.push_str(before);
        let (inner, tail) = after.split_once('}').ok_or_else(|| format!("unclosed `{{` in `{template}`"))?;
        let (name, format) = inner.split_once(':').unwrap_or((inner, ""));
        let value =
            values.get(name).ok_or_else(|| format!("unknown placeholder `{name}` in `{template}`"))?;
        match value {
            TemplateValue::Int(n) => {
                let width: usize = format.trim_start_matches('0').trim_end_matches('d').parse().unwrap_or(0);
                let width = width.min(MAX_PAD_WIDTH);
                out.push_str(&format!("{n:0width$}"));
            }
            TemplateValue::Text(s) => out.push_str(s),
        }
        rest = tail;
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
