//! The mixture configuration file (SPEC §2): sources, cameras, robot registry, QC,
//! reliability and chunking. The keys are a contract; unknown keys are errors naming the key.

use std::collections::BTreeMap;

use acego_core::action::hand::HandParams;
use acego_core::chunking::ChunkingParams;
use acego_core::qc::{QcOverrides, QcThresholds};
use acego_core::reliability::ReliabilityParams;
use serde::{Deserialize, Serialize};

use crate::error::LoadError;
use crate::robot::RobotEntry;

/// The whole file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixtureConfig {
    #[serde(default, rename = "source", skip_serializing_if = "Vec::is_empty")]
    pub sources: Vec<SourceConfig>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub robots: BTreeMap<String, RobotEntry>,
    #[serde(default)]
    pub qc: QcConfig,
    #[serde(default)]
    pub reliability: ReliabilityParams,
    #[serde(default)]
    pub chunking: ChunkingConfig,
    #[serde(default)]
    pub review: ReviewConfig,
}

/// `[review]`: review and calibration settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReviewConfig {
    /// Warn when one rule rejects more than this share of a source's episodes ([ours] 0.5).
    pub over_flag_share: f64,
}

impl Default for ReviewConfig {
    fn default() -> Self {
        Self { over_flag_share: 0.5 }
    }
}

impl MixtureConfig {
    /// Parse TOML text; `file` names it in errors (toml's message names the key and line).
    /// Every threshold, weight and parameter is checked: a value outside its range is an
    /// error naming the key and its line.
    pub fn parse(file: &str, text: &str) -> Result<Self, LoadError> {
        let config: Self = toml::from_str(text).map_err(|e| {
            let mut message = e.message().to_owned();
            if message.contains("`tau_grip_m`") {
                message += " (τ_grip is the QC threshold `gripper_spread_min_m`: set it in [qc] or [qc.source.NAME])";
            }
            // A threshold table's own check reports at the table's header: the key it names,
            // in the table that holds it, at its own line.
            if let Some((path, why)) = key_in_table(text, &message) {
                return at_key(file, text, &path, why);
            }
            let at =
                e.span().map(|s| line_of(text, s.start)).map(|l| format!(" (line {l})")).unwrap_or_default();
            // toml names the expected type, not the key: the key written on that line.
            let key = e.span().and_then(|s| {
                let start = text.get(..s.start)?.rfind('\n').map_or(0, |i| i + 1);
                let line = text.get(start..)?.lines().next()?;
                let (key, _) = line.split_once('=')?;
                Some(key.trim().trim_matches('"').to_owned()).filter(|k| !k.is_empty() && !message.contains(k.as_str()))
            });
            match key {
                Some(key) => LoadError::field(file, key, format!("{message}{at}")),
                None => LoadError::file(file, format!("{message}{at}")),
            }
        })?;
        config.validate().map_err(|(path, message)| at_key(file, text, &path, message))?;
        let mut seen = std::collections::BTreeSet::new();
        for (i, s) in config.sources.iter().enumerate() {
            // A source's name is a folder and file name in every output (report pages, exports).
            let n = s.name.as_str();
            if n.is_empty()
                || n == "."
                || n == ".."
                || n.contains(['/', '\\'])
                || n.contains(char::is_control)
            {
                let path = [KeyPart::Key("source".into()), KeyPart::Index(i), KeyPart::Key("name".into())];
                let why = format!(
                    "{n:?} cannot name the source's output folders (not empty, `.` or `..`; no `/`, `\\` or control characters)"
                );
                return Err(at_key(file, text, &path, why));
            }
            if !seen.insert(s.name.as_str()) {
                return Err(LoadError::field(
                    file,
                    "source.name",
                    format!("`{}` is used by two sources", s.name),
                ));
            }
        }
        for name in config.qc.source.keys() {
            if !seen.contains(name.as_str()) {
                return Err(LoadError::field(file, format!("qc.source.{name}"), "names no source"));
            }
        }
        Ok(config)
    }

    /// Every value that has a valid range: `Err((key path, reason))` for the first outside.
    pub fn validate(&self) -> Result<(), (Vec<KeyPart>, String)> {
        let qc = |rest: &[&str]| -> Vec<KeyPart> {
            std::iter::once(KeyPart::Key("qc".into()))
                .chain(rest.iter().map(|k| KeyPart::Key((*k).into())))
                .collect()
        };
        self.qc.global.validate().map_err(|(key, m)| (qc(&[key]), m))?;
        for (name, o) in &self.qc.source {
            self.qc.global.with_overrides(o).validate().map_err(|(key, m)| {
                let path = if o.get(key).is_some() { qc(&["source", name, key]) } else { qc(&[key]) };
                (path, format!("{m} (in force for source `{name}`)"))
            })?;
        }
        for (i, s) in self.sources.iter().enumerate() {
            let at =
                |key: &str| vec![KeyPart::Key("source".into()), KeyPart::Index(i), KeyPart::Key(key.into())];
            in_range(s.weight, 0.0, 1e12).map_err(|m| (at("weight"), m))?;
            if let Some(w) = s.w_data {
                in_range(w, 0.0, 1.0).map_err(|m| (at("w_data"), m))?;
            }
            s.validate_paths().map_err(|m| (at("path"), m))?;
            let nested = |table: &str, key: &str| {
                vec![
                    KeyPart::Key("source".into()),
                    KeyPart::Index(i),
                    KeyPart::Key(table.into()),
                    KeyPart::Key(key.into()),
                ]
            };
            if let Some(c) = &s.camera {
                c.validate().map_err(|(key, m)| (nested("camera", key), m))?;
            }
            if let Some(e) = &s.extrinsic {
                e.validate().map_err(|(key, m)| (nested("extrinsic", key), m))?;
            }
            if let Some(g) = &s.gripper {
                in_range(g.closed, -1e6, 1e6).map_err(|m| (nested("gripper", "closed"), m))?;
                in_range(g.open, -1e6, 1e6).map_err(|m| (nested("gripper", "open"), m))?;
                if g.closed == g.open {
                    return Err((
                        nested("gripper", "open"),
                        format!("equals `closed` ({}): no stroke", g.open),
                    ));
                }
            }
            if let Some(h) = &s.hand {
                for (key, v, hi) in [
                    ("stroke_min_m", h.stroke_min_m, 1.0),
                    ("stroke_max_m", h.stroke_max_m, 1.0),
                    ("neutral_gripper", h.neutral_gripper, 1.0),
                    ("presence_min", h.presence_min, 1.0),
                ] {
                    in_range(v, 0.0, hi).map_err(|m| (nested("hand", key), m))?;
                }
                if h.stroke_min_m >= h.stroke_max_m {
                    let m = format!("{} is not above stroke_min_m ({})", h.stroke_max_m, h.stroke_min_m);
                    return Err((nested("hand", "stroke_max_m"), m));
                }
            }
        }
        self.reliability
            .validate()
            .map_err(|(key, m)| (vec![KeyPart::Key("reliability".into()), KeyPart::Key(key.into())], m))?;
        self.chunking
            .validate()
            .map_err(|(key, m)| (vec![KeyPart::Key("chunking".into()), KeyPart::Key(key.into())], m))?;
        in_range(self.review.over_flag_share, 0.0, 1.0)
            .map_err(|m| (vec![KeyPart::Key("review".into()), KeyPart::Key("over_flag_share".into())], m))?;
        Ok(())
    }

    /// Thresholds in force for a source: `[qc]` with `[qc.source.NAME]` applied.
    pub fn thresholds_for(&self, source: &str) -> QcThresholds {
        self.qc
            .source
            .get(source)
            .map_or_else(|| self.qc.global.clone(), |o| self.qc.global.with_overrides(o))
    }
}

/// For an error the threshold tables' check reports at a table's header (``qc.source:
/// unknown field `KEY`…`` or `qc: KEY: …`): the key's path, in the table the message names
/// (for `qc.source`, the first source's table that sets it), and what is wrong.
fn key_in_table(text: &str, message: &str) -> Option<(Vec<KeyPart>, String)> {
    let word = |w: &str| {
        !w.is_empty() && w.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_')
    };
    let (table, rest) = message.split_once(": ")?;
    let (named, why) = match rest.find("unknown field `") {
        Some(at) => (rest[at..].split('`').nth(1)?, &rest[at..]),
        None => rest.split_once(": ").filter(|(k, _)| word(k))?,
    };
    let key = |parts: &[&str]| parts.iter().map(|p| KeyPart::Key((*p).into())).collect::<Vec<_>>();
    let path = match table {
        "qc" => key(&["qc", named]),
        "qc.source" => {
            let doc = toml_edit::Document::parse(text).ok()?;
            let sources = doc.get("qc")?.get("source")?.as_table_like()?;
            let (source, _) = sources.iter().find(|(_, t)| t.get(named).is_some())?;
            key(&["qc", "source", source, named])
        }
        _ => return None,
    };
    key_line(text, &path)?;
    Some((path, why.to_owned()))
}

fn line_of(text: &str, offset: usize) -> usize {
    text.get(..offset.min(text.len())).unwrap_or(text).matches('\n').count() + 1
}

/// One step of a key path: a table key or an index into an array of tables.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum KeyPart {
    Key(String),
    Index(usize),
}

impl std::fmt::Display for KeyPart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            KeyPart::Key(k) => f.write_str(k),
            KeyPart::Index(i) => write!(f, "{i}"),
        }
    }
}

/// An error at `key` of the TOML file `file` (text `text`), with the key's line where it can
/// be found.
pub fn at_key(file: &str, text: &str, key: &[KeyPart], why: impl std::fmt::Display) -> LoadError {
    let at = key_line(text, key).map(|l| format!(" (line {l})")).unwrap_or_default();
    let field = key.iter().map(ToString::to_string).collect::<Vec<_>>().join(".");
    LoadError::field(file, field, format!("{why}{at}"))
}

/// The line of the value at `path` in TOML text (the key's own line when it is written).
pub fn key_line(text: &str, path: &[KeyPart]) -> Option<usize> {
    let doc = toml_edit::Document::parse(text).ok()?;
    let mut item = doc.as_item();
    let mut line = None;
    for part in path {
        item = match part {
            KeyPart::Key(k) => item.get(k.as_str())?,
            KeyPart::Index(i) => item.get(*i)?,
        };
        line = item.span().map(|s| line_of(text, s.start)).or(line);
    }
    line
}

/// `Ok` when `v` is a finite number in [lo, hi].
pub fn in_range(v: f64, lo: f64, hi: f64) -> Result<(), String> {
    if !v.is_finite() {
        Err(format!("{v} is not a finite number"))
    } else if !(lo..=hi).contains(&v) {
        Err(format!("{} is outside the valid range [{lo}, {hi}]", acego_core::number::shown(v)))
    } else {
        Ok(())
    }
}

/// `[qc]`: global thresholds plus `[qc.source.NAME]` overrides.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "toml::Table", into = "toml::Table")]
pub struct QcConfig {
    pub global: QcThresholds,
    pub source: BTreeMap<String, QcOverrides>,
}

impl TryFrom<toml::Table> for QcConfig {
    type Error = String;

    fn try_from(mut table: toml::Table) -> Result<Self, String> {
        let source = match table.remove("source") {
            None => BTreeMap::new(),
            Some(v) => v.try_into().map_err(|e: toml::de::Error| format!("qc.source: {}", e.message()))?,
        };
        let global = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| format!("qc: {}", e.message()))?;
        Ok(Self { global, source })
    }
}

impl From<QcConfig> for toml::Table {
    fn from(c: QcConfig) -> Self {
        let mut t = toml::Table::try_from(&c.global).unwrap_or_default();
        if !c.source.is_empty()
            && let Ok(s) = toml::Table::try_from(&c.source)
        {
            t.insert("source".into(), toml::Value::Table(s));
        }
        t
    }
}

/// `[chunking]`: the time-aligned chunking choices and the batch size used for the padding
/// summary.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ChunkingConfig {
    pub target_s: f64,
    pub phase_buckets: usize,
    pub horizon_bucket_steps: usize,
    pub batch_size: usize,
}

impl Default for ChunkingConfig {
    fn default() -> Self {
        let p = ChunkingParams::default();
        Self {
            target_s: p.target_s,
            phase_buckets: p.phase_buckets,
            horizon_bucket_steps: p.horizon_bucket_steps,
            batch_size: 64,
        }
    }
}

impl ChunkingConfig {
    /// T* up to an hour, at least one bucket and batch of one.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let count = |v: usize, hi: usize| {
            if v == 0 || v > hi { Err(format!("{v} is outside the valid range [1, {hi}]")) } else { Ok(()) }
        };
        if !(self.target_s > 0.0 && self.target_s <= 3600.0) {
            let shown = acego_core::number::shown(self.target_s);
            return Err(("target_s", format!("{shown} is outside the valid range (0, 3600] s")));
        }
        count(self.phase_buckets, 10_000).map_err(|m| ("phase_buckets", m))?;
        count(self.horizon_bucket_steps, 1_000_000).map_err(|m| ("horizon_bucket_steps", m))?;
        count(self.batch_size, 10_000_000).map_err(|m| ("batch_size", m))
    }

    pub fn params(&self) -> ChunkingParams {
        ChunkingParams {
            target_s: self.target_s,
            phase_buckets: self.phase_buckets,
            horizon_bucket_steps: self.horizon_bucket_steps,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SourceKind {
    HumanVideo,
    Robot,
}

impl SourceKind {
    pub fn as_str(self) -> &'static str {
        match self {
            SourceKind::HumanVideo => "human_video",
            SourceKind::Robot => "robot",
        }
    }
}

/// The five action layouts of SPEC §3.2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LayoutName {
    Ace16,
    HandPose,
    EefCam,
    EefPose,
    Arx20,
}

impl LayoutName {
    pub fn as_str(self) -> &'static str {
        match self {
            LayoutName::Ace16 => "ace16",
            LayoutName::HandPose => "hand_pose",
            LayoutName::EefCam => "eef_cam",
            LayoutName::EefPose => "eef_pose",
            LayoutName::Arx20 => "arx20",
        }
    }
}

/// One `[[source]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SourceConfig {
    pub name: String,
    pub kind: SourceKind,
    /// LeRobot folder, relative to the config file.
    pub path: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<LayoutName>,
    #[serde(default = "one")]
    pub weight: f64,
    /// Robots: an id or alias from `[robots]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<CameraConfig>,
    /// Overrides of the layout preset's column names, by role (e.g. `left_position`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub columns: BTreeMap<String, String>,
    /// `eef_pose`: how orientations are stored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<OrientationFormat>,
    /// Euler convention for `ace16` / `eef_pose` Euler angles (default extrinsic xyz).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub euler: Option<EulerConfig>,
    /// `eef_pose`: T_cam←s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extrinsic: Option<ExtrinsicConfig>,
    /// Robot gripper: linear map from the raw value to openness (1 = open).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gripper: Option<GripperConfig>,
    /// `hand_pose`: gripper stroke, τ_grip, neutral value, presence threshold.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hand: Option<HandParams>,
    /// Fixed w_data for this source, overriding the estimate (SPEC §7).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub w_data: Option<f64>,
    /// Integer column holding the task cluster c_task (default: the task string's index).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task_cluster_column: Option<String>,
    /// Unit of the positions in the dataset's columns (default metres); the extrinsic's
    /// translation in this file is in metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_unit: Option<PositionUnit>,
}

/// `position_unit`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PositionUnit {
    #[default]
    M,
    Cm,
    Mm,
}

impl PositionUnit {
    pub const ALL: [PositionUnit; 3] = [PositionUnit::M, PositionUnit::Cm, PositionUnit::Mm];

    /// Metres per stored unit.
    pub fn metres(self) -> f64 {
        match self {
            PositionUnit::M => 1.0,
            PositionUnit::Cm => 0.01,
            PositionUnit::Mm => 0.001,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            PositionUnit::M => "m",
            PositionUnit::Cm => "cm",
            PositionUnit::Mm => "mm",
        }
    }
}

fn one() -> f64 {
    1.0
}

impl SourceConfig {
    /// `path` names a folder beside (or under) the mixture file, not the file itself.
    fn validate_paths(&self) -> Result<(), String> {
        let p = self.path.trim_end_matches('/');
        if p.is_empty() || p == "." {
            return Err("names the mixture's own folder: point it at the dataset folder".into());
        }
        if p.ends_with(".toml") {
            return Err(format!("`{p}` is a TOML file: point it at the dataset folder"));
        }
        Ok(())
    }
}

impl CameraConfig {
    /// Focal lengths positive, principal point and size finite, distortion of the model's
    /// length: `Err((key, reason))`.
    fn validate(&self) -> Result<(), (&'static str, String)> {
        for (key, v, lo) in [
            ("fx", self.fx, 1e-6),
            ("fy", self.fy, 1e-6),
            ("width", self.width, 1.0),
            ("height", self.height, 1.0),
        ] {
            if let Some(v) = v {
                in_range(v, lo, 1e7).map_err(|m| (key, m))?;
            }
        }
        for (key, v) in [("cx", self.cx), ("cy", self.cy)] {
            if let Some(v) = v {
                in_range(v, -1e7, 1e7).map_err(|m| (key, m))?;
            }
        }
        if let Some(s) = self.intrinsics_scale {
            in_range(s, 1e-3, 1e3).map_err(|m| ("intrinsics_scale", m))?;
        }
        if let Some(k) = self.frame_offset
            && k.unsigned_abs() > 10_000
        {
            return Err(("frame_offset", format!("{k} is more than 10000 steps")));
        }
        if let Some(d) = &self.distortion {
            let n = match d.model {
                DistortionModel::BrownConrady => 5,
                DistortionModel::KannalaBrandt => 4,
            };
            if d.k.len() != n {
                return Err((
                    "distortion",
                    format!("`k` has {} coefficients, the model takes {n}", d.k.len()),
                ));
            }
            if let Some(bad) = d.k.iter().find(|k| !k.is_finite() || k.abs() > 1e6) {
                return Err(("distortion", format!("coefficient {bad} is not a finite number within ±1e6")));
            }
        }
        Ok(())
    }
}

impl ExtrinsicConfig {
    /// Finite numbers; a quaternion that can be normalised; a rotation matrix that is one.
    fn validate(&self) -> Result<(), (&'static str, String)> {
        let finite = |key: &'static str, v: &[f64]| match v.iter().find(|x| !x.is_finite() || x.abs() > 1e6) {
            Some(bad) => Err((key, format!("{bad} is not a finite number within ±1e6"))),
            None => Ok(()),
        };
        finite("translation", &self.translation)?;
        if let Some(r) = &self.rpy {
            finite("rpy", r)?;
        }
        for (key, q) in [("quat_xyzw", &self.quat_xyzw), ("quat_wxyz", &self.quat_wxyz)] {
            if let Some(q) = q {
                finite(key, q)?;
                if q.iter().map(|x| x * x).sum::<f64>() < 1e-12 {
                    return Err((key, "is zero: not a rotation".into()));
                }
            }
        }
        if let Some(r) = &self.rotation {
            finite("rotation", r)?;
            let m = nalgebra::Matrix3::from_row_slice(r);
            let off = (m * m.transpose() - nalgebra::Matrix3::identity()).abs().max();
            if off > 1e-3 || m.determinant() < 0.0 {
                return Err((
                    "rotation",
                    format!("is not a rotation (R·Rᵀ is off identity by {off:.3e}, or det < 0)"),
                ));
            }
        }
        Ok(())
    }
}

/// `[source.camera]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    /// Camera stream the trajectories are drawn on (default: the first camera feature).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub key: Option<String>,
    #[serde(default, skip_serializing_if = "ConventionName::is_opencv")]
    pub convention: ConventionName,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fx: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fy: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cx: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cy: Option<f64>,
    /// Image size when the camera feature does not declare one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    /// Per-episode `[fx, fy, cx, cy, width, height]` column.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intrinsics_column: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distortion: Option<DistortionConfig>,
    /// The intrinsics (static or per episode) were given for an image this many times the
    /// stream's size: fx, fy, cx, cy are multiplied by it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intrinsics_scale: Option<f64>,
    /// The stream runs this many steps behind the data: step t is shown with the frame of
    /// row t + frame_offset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame_offset: Option<i32>,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConventionName {
    /// Also ROS's optical frame.
    #[default]
    #[serde(alias = "ros_optical")]
    Opencv,
    Opengl,
    /// ROS body frame (REP 103): x forward, y left, z up.
    Ros,
}

impl ConventionName {
    pub const ALL: [ConventionName; 3] =
        [ConventionName::Opencv, ConventionName::Opengl, ConventionName::Ros];

    fn is_opencv(&self) -> bool {
        *self == ConventionName::Opencv
    }

    pub fn as_str(self) -> &'static str {
        match self {
            ConventionName::Opencv => "opencv",
            ConventionName::Opengl => "opengl",
            ConventionName::Ros => "ros",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistortionConfig {
    pub model: DistortionModel,
    /// brown_conrady: [k1, k2, p1, p2, k3]; kannala_brandt: [k1, k2, k3, k4].
    pub k: Vec<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DistortionModel {
    BrownConrady,
    KannalaBrandt,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OrientationFormat {
    QuatXyzw,
    QuatWxyz,
    Rot6d,
    Euler,
    /// 3×3 row-major.
    Matrix,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EulerConfig {
    /// Axis letters, e.g. "xyz" or "zyx".
    pub axes: String,
    #[serde(default = "yes")]
    pub extrinsic: bool,
}

fn yes() -> bool {
    true
}

/// `[source.extrinsic]`: a static T_cam←s, or a per-frame column.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExtrinsicConfig {
    /// Row-major 3×3 R_cam←s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<[f64; 9]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quat_xyzw: Option<[f64; 4]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quat_wxyz: Option<[f64; 4]>,
    /// Roll, pitch, yaw (URDF's extrinsic xyz unless `euler` says otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpy: Option<[f64; 3]>,
    /// Euler convention of `rpy`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub euler: Option<EulerConfig>,
    /// The transform given (static or per frame) is T_s←cam, not T_cam←s.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub invert: bool,
    #[serde(default)]
    pub translation: [f64; 3],
    /// Per-frame column of 12 (3×4) or 16 (4×4) row-major values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperConfig {
    /// Raw value of a closed gripper.
    pub closed: f64,
    /// Raw value of an open gripper.
    pub open: f64,
}
