//! Quality-control thresholds (SPEC §9, paper tables of hyperparameters), declared once.
//!
//! One field list generates the threshold set, its per-source override twin and the typed
//! table [`THRESHOLDS`] (key, rule, unit, valid range, doc line, default). Config parsing,
//! validation, the GUI controls, the diff and the overrides all go through that table, so
//! a threshold cannot be added to one of them and forgotten in another.

use serde::{Deserialize, Serialize};

use super::rules::Rule;

/// A threshold's value, whatever its kind.
#[derive(Debug, Clone, PartialEq)]
pub enum ThresholdValue {
    Number(f64),
    Flag(bool),
    /// An optional number: `None` is "off" (the check does not run).
    Optional(Option<f64>),
    Words(Vec<String>),
}

impl ThresholdValue {
    /// Short display form ("off" for an optional threshold that is off).
    pub fn display(&self) -> String {
        match self {
            ThresholdValue::Number(v) | ThresholdValue::Optional(Some(v)) => format!("{v:?}"),
            ThresholdValue::Optional(None) => "off".to_owned(),
            ThresholdValue::Flag(b) => b.to_string(),
            ThresholdValue::Words(w) => format!("{} words", w.len()),
        }
    }
}

/// A value as a config file writes it: a number, a boolean or a list of words.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RawValue {
    Flag(bool),
    Integer(i64),
    Number(f64),
    Words(Vec<String>),
    /// `"off"` for an optional threshold.
    Text(String),
}

impl ThresholdValue {
    /// The value as written in a config (an optional threshold that is off is `"off"`).
    pub fn raw(&self) -> Option<RawValue> {
        match self {
            ThresholdValue::Number(v) | ThresholdValue::Optional(Some(v)) => Some(RawValue::Number(*v)),
            ThresholdValue::Optional(None) => Some(RawValue::Text(OFF.to_owned())),
            ThresholdValue::Flag(b) => Some(RawValue::Flag(*b)),
            ThresholdValue::Words(w) => Some(RawValue::Words(w.clone())),
        }
    }
}

/// What kind of value a threshold holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ThresholdKind {
    Number,
    Flag,
    Optional,
    Words,
}

/// One threshold's declaration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThresholdSpec {
    /// The config key under `[qc]` / `[qc.source.NAME]`.
    pub key: &'static str,
    /// The rule that reads it.
    pub rule: Rule,
    pub kind: ThresholdKind,
    /// Unit of numbers ("" when dimensionless).
    pub unit: &'static str,
    /// Valid range of numbers (inclusive); values outside are refused.
    pub min: f64,
    pub max: f64,
    /// One line for tooltips and `--help`-style listings.
    pub doc: &'static str,
}

impl ThresholdSpec {
    /// The declaration of `key`, if it is a threshold.
    pub fn of(key: &str) -> Option<&'static ThresholdSpec> {
        THRESHOLDS.iter().find(|s| s.key == key)
    }

    /// Check a value against this declaration; the error says why (without the key).
    pub fn check(&self, value: &ThresholdValue) -> Result<(), String> {
        let number = match (self.kind, value) {
            (ThresholdKind::Number, ThresholdValue::Number(v)) => Some(*v),
            (ThresholdKind::Optional, ThresholdValue::Optional(v)) => *v,
            (ThresholdKind::Flag, ThresholdValue::Flag(_)) => None,
            (ThresholdKind::Words, ThresholdValue::Words(words)) => {
                if let Some(w) = words.iter().find(|w| w.is_empty() || w.chars().any(char::is_whitespace)) {
                    return Err(format!("`{w}` is not a single word"));
                }
                None
            }
            (kind, v) => return Err(format!("expected a {kind:?} value, got {v:?}")),
        };
        match number {
            Some(v) if !v.is_finite() => Err(format!("{v} is not a finite number")),
            Some(v) if !(self.min..=self.max).contains(&v) => Err(format!(
                "{} is outside the valid range [{}, {}]{}",
                crate::number::shown(v),
                self.min,
                self.max,
                self.unit_suffix()
            )),
            _ => Ok(()),
        }
    }

    fn unit_suffix(&self) -> String {
        if self.unit.is_empty() { String::new() } else { format!(" {}", self.unit) }
    }
}

/// A Rust type a threshold field can have, with its [`ThresholdValue`] form.
trait Field: Sized {
    const KIND: ThresholdKind;
    fn to_value(&self) -> ThresholdValue;
    fn from_value(v: ThresholdValue) -> Option<Self>;
}

impl Field for f64 {
    const KIND: ThresholdKind = ThresholdKind::Number;
    fn to_value(&self) -> ThresholdValue {
        ThresholdValue::Number(*self)
    }
    fn from_value(v: ThresholdValue) -> Option<Self> {
        match v {
            ThresholdValue::Number(x) => Some(x),
            _ => None,
        }
    }
}

impl Field for bool {
    const KIND: ThresholdKind = ThresholdKind::Flag;
    fn to_value(&self) -> ThresholdValue {
        ThresholdValue::Flag(*self)
    }
    fn from_value(v: ThresholdValue) -> Option<Self> {
        match v {
            ThresholdValue::Flag(x) => Some(x),
            _ => None,
        }
    }
}

impl Field for Option<f64> {
    const KIND: ThresholdKind = ThresholdKind::Optional;
    fn to_value(&self) -> ThresholdValue {
        ThresholdValue::Optional(*self)
    }
    fn from_value(v: ThresholdValue) -> Option<Self> {
        match v {
            ThresholdValue::Optional(x) => Some(x),
            _ => None,
        }
    }
}

impl Field for Vec<String> {
    const KIND: ThresholdKind = ThresholdKind::Words;
    fn to_value(&self) -> ThresholdValue {
        ThresholdValue::Words(self.clone())
    }
    fn from_value(v: ThresholdValue) -> Option<Self> {
        match v {
            ThresholdValue::Words(x) => Some(x),
            _ => None,
        }
    }
}

/// Generates the threshold set, its per-source override twin and the typed table from one
/// field list.
macro_rules! thresholds {
    ($( #[doc = $doc:literal] $name:ident : $ty:ty = $default:expr,
        rule $rule:ident, unit $unit:literal, range $min:literal ..= $max:literal; )*) => {
        /// Every QC threshold in force for one source.
        #[derive(Debug, Clone, PartialEq, Serialize)]
        pub struct QcThresholds {
            $( #[doc = $doc] pub $name: $ty, )*
        }

        impl Default for QcThresholds {
            fn default() -> Self {
                Self { $( $name: $default, )* }
            }
        }

        /// `[qc.source.NAME]`: any subset of the thresholds, overriding the global ones.
        /// An optional threshold overridden to "off" is `Some(None)`.
        #[derive(Debug, Clone, Default, PartialEq)]
        pub struct QcOverrides {
            $( pub $name: Option<$ty>, )*
        }

        /// Every threshold's declaration, in config order.
        pub const THRESHOLDS: &[ThresholdSpec] = &[
            $( ThresholdSpec {
                key: stringify!($name),
                rule: Rule::$rule,
                kind: <$ty as Field>::KIND,
                unit: $unit,
                min: $min,
                max: $max,
                doc: $doc,
            }, )*
        ];

        impl QcThresholds {
            /// These thresholds with a source's overrides applied.
            pub fn with_overrides(&self, o: &QcOverrides) -> Self {
                Self { $( $name: o.$name.clone().unwrap_or_else(|| self.$name.clone()), )* }
            }

            /// The value of threshold `key`.
            pub fn get(&self, key: &str) -> Option<ThresholdValue> {
                match key {
                    $( stringify!($name) => Some(self.$name.to_value()), )*
                    _ => None,
                }
            }

            /// Set threshold `key` after checking it against its declaration.
            pub fn set(&mut self, key: &str, value: ThresholdValue) -> Result<(), String> {
                let spec = ThresholdSpec::of(key).ok_or_else(|| format!("`{key}` is not a QC threshold"))?;
                spec.check(&value)?;
                self.assign(key, value)
            }

            /// Set threshold `key`, checking only the kind of value (ranges: [`Self::validate`]).
            fn assign(&mut self, key: &str, value: ThresholdValue) -> Result<(), String> {
                match key {
                    $( stringify!($name) => {
                        self.$name = <$ty as Field>::from_value(value).ok_or("wrong kind of value")?;
                    } )*
                    _ => return Err(format!("`{key}` is not a QC threshold")),
                }
                Ok(())
            }
        }

        impl QcOverrides {
            /// The override of `key`, if this source has one.
            pub fn get(&self, key: &str) -> Option<ThresholdValue> {
                match key {
                    $( stringify!($name) => self.$name.as_ref().map(Field::to_value), )*
                    _ => None,
                }
            }

            /// Override `key` (checked against its declaration).
            pub fn set(&mut self, key: &str, value: ThresholdValue) -> Result<(), String> {
                let spec = ThresholdSpec::of(key).ok_or_else(|| format!("`{key}` is not a QC threshold"))?;
                spec.check(&value)?;
                self.assign(key, value)
            }

            /// Override `key`, checking only the kind of value (ranges are checked on the
            /// thresholds in force, [`QcThresholds::validate`]).
            fn assign(&mut self, key: &str, value: ThresholdValue) -> Result<(), String> {
                match key {
                    $( stringify!($name) => {
                        self.$name = Some(<$ty as Field>::from_value(value).ok_or("wrong kind of value")?);
                    } )*
                    _ => return Err(format!("`{key}` is not a QC threshold")),
                }
                Ok(())
            }

            /// Drop the override of `key`; whether there was one.
            pub fn clear(&mut self, key: &str) -> bool {
                match key {
                    $( stringify!($name) => self.$name.take().is_some(), )*
                    _ => false,
                }
            }

            /// Keys this source overrides, in table order.
            pub fn keys(&self) -> Vec<&'static str> {
                let mut out = Vec::new();
                $( if self.$name.is_some() { out.push(stringify!($name)); } )*
                out
            }

            pub fn is_empty(&self) -> bool {
                self.keys().is_empty()
            }
        }
    };
}

thresholds! {
    /// shortest accepted episode
    duration_min_s: f64 = 4.0, rule Duration, unit "s", range 0.0 ..= 1e6;
    /// longest accepted episode
    duration_max_s: f64 = 30.0, rule Duration, unit "s", range 0.0 ..= 1e6;
    /// whether `duration` applies to robot sources too (the paper applies it to human clips)
    duration_applies_to_robots: bool = false, rule Duration, unit "", range 0.0 ..= 0.0;
    /// allowed timestamp step error, as a fraction of 1/f
    timestamp_tolerance_frac: f64 = 0.5, rule CompleteContiguous, unit "× 1/f", range 0.0 ..= 1e3;
    /// τ_quat for quaternion norms and rot6d orthonormality
    quat_tolerance: f64 = 1e-3, rule CompleteQuat, unit "", range 0.0 ..= 10.0;
    /// τ_static on the motion energy mean (f·Δp)²
    static_energy: f64 = 1e-4, rule Static, unit "m²/s²", range 0.0 ..= 1e6;
    /// κ, the σ multiplier of a spike (v > μ + κσ)
    spike_sigma: f64 = 3.0, rule Spike, unit "σ", range 0.0 ..= 1e3;
    /// ρ_spike, the largest accepted fraction of spike steps (answered exactly up to 0.5)
    spike_fraction: f64 = 0.05, rule Spike, unit "", range 0.0 ..= 0.5;
    /// smallest accepted median inter-hand distance
    bimanual_distance_min_m: f64 = 0.05, rule Bimanual, unit "m", range 0.0 ..= 100.0;
    /// largest accepted median inter-hand distance
    bimanual_distance_max_m: f64 = 1.0, rule Bimanual, unit "m", range 0.0 ..= 100.0;
    /// the left wrist must be left of the right one on at least this fraction of frames
    bimanual_order_fraction: f64 = 0.5, rule Bimanual, unit "", range 0.0 ..= 1.0;
    /// smallest accepted correlation of the two hands' speed profiles (off when absent)
    bimanual_speed_correlation_min: Option<f64> = None, rule Bimanual, unit "", range -1.0 ..= 1.0;
    /// τ_grip on the gripper spread d90 − d10; below it the gripper is made neutral
    gripper_spread_min_m: f64 = 0.015, rule GripperDegenerate, unit "m", range 0.0 ..= 1.0;
    /// τ_proj, smallest fraction of active steps projecting into the image
    projection_min_fraction: f64 = 0.5, rule Projection, unit "", range 0.0 ..= 1.0;
    /// largest accepted |PTS − timestamp|, as a fraction of 1/f
    sync_max_offset_frac: f64 = 0.5, rule Sync, unit "× 1/f", range 0.0 ..= 1e3;
    /// largest accepted disagreement of a video window with its metadata (frames missing, overlapping a neighbour or repeated)
    sync_window_max_frames: f64 = 0.5, rule SyncWindow, unit "frames", range 0.0 ..= 1e6;
    /// whether the caption rule runs
    caption_required: bool = true, rule Caption, unit "", range 0.0 ..= 0.0;
    /// manipulation verbs (lowercase words)
    caption_verbs: Vec<String> = default_verbs(), rule Caption, unit "", range 0.0 ..= 0.0;
    /// object nouns (lowercase words)
    caption_nouns: Vec<String> = default_nouns(), rule Caption, unit "", range 0.0 ..= 0.0;
    /// largest accepted face-detection confidence (`face_conf` column)
    face_conf_max: f64 = 0.5, rule FaceConf, unit "", range 0.0 ..= 1.0;
}

/// Pairs of thresholds where the first must not exceed the second.
const ORDERED: [(&str, &str); 2] =
    [("duration_min_s", "duration_max_s"), ("bimanual_distance_min_m", "bimanual_distance_max_m")];

impl QcThresholds {
    /// Check every threshold against its declaration and the pairs that must be ordered.
    /// `Err((key, reason))` names the first offending key.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        for spec in THRESHOLDS {
            if let Some(v) = self.get(spec.key) {
                spec.check(&v).map_err(|m| (spec.key, m))?;
            }
        }
        for (lo, hi) in ORDERED {
            let (Some(ThresholdValue::Number(a)), Some(ThresholdValue::Number(b))) =
                (self.get(lo), self.get(hi))
            else {
                continue;
            };
            if a > b {
                return Err((lo, format!("{a} is larger than {hi} = {b}")));
            }
        }
        Ok(())
    }
}

/// How a config turns an optional threshold off.
pub const OFF: &str = "off";

/// Set every key of a config table, each as the kind its declaration says; an unknown key or
/// a value of the wrong kind is an error naming the key. Ranges are checked afterwards, on
/// the thresholds in force, where the error can name the key's line.
fn set_all<E: serde::de::Error>(
    table: std::collections::BTreeMap<String, RawValue>,
    mut set: impl FnMut(&str, ThresholdValue) -> Result<(), String>,
) -> Result<(), E> {
    for (key, value) in table {
        let spec = ThresholdSpec::of(&key)
            .ok_or_else(|| E::custom(format!("unknown field `{key}`, expected a QC threshold")))?;
        let v = value_of(spec, value).map_err(|m| E::custom(format!("{key}: {m}")))?;
        set(&key, v).map_err(|m| E::custom(format!("{key}: {m}")))?;
    }
    Ok(())
}

impl<'de> Deserialize<'de> for QcThresholds {
    /// The defaults with every key of the table set (each checked against its declaration).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let table = std::collections::BTreeMap::<String, RawValue>::deserialize(d)?;
        let mut t = QcThresholds::default();
        set_all::<D::Error>(table, |k, v| t.assign(k, v))?;
        Ok(t)
    }
}

impl Serialize for QcOverrides {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = s.serialize_map(None)?;
        for key in self.keys() {
            if let Some(v) = self.get(key).and_then(|v| v.raw()) {
                map.serialize_entry(key, &v)?;
            }
        }
        map.end()
    }
}

impl<'de> Deserialize<'de> for QcOverrides {
    /// Any subset of the threshold keys, each checked; an unknown key is an error naming it.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let table = std::collections::BTreeMap::<String, RawValue>::deserialize(d)?;
        let mut o = QcOverrides::default();
        set_all::<D::Error>(table, |k, v| o.assign(k, v))?;
        Ok(o)
    }
}

/// A config value as the kind its declaration says.
pub fn value_of(spec: &ThresholdSpec, value: RawValue) -> Result<ThresholdValue, String> {
    let found = match &value {
        RawValue::Flag(_) => "a boolean",
        RawValue::Integer(_) | RawValue::Number(_) => "a number",
        RawValue::Words(_) => "a list",
        RawValue::Text(_) => "a string",
    };
    let number = match value {
        RawValue::Integer(i) => Some(i as f64),
        RawValue::Number(f) => Some(f),
        _ => None,
    };
    match (spec.kind, value) {
        (ThresholdKind::Number, _) if number.is_some() => number.map(ThresholdValue::Number),
        (ThresholdKind::Optional, _) if number.is_some() => Some(ThresholdValue::Optional(number)),
        (ThresholdKind::Optional, RawValue::Text(t)) if t == OFF => Some(ThresholdValue::Optional(None)),
        (ThresholdKind::Flag, RawValue::Flag(b)) => Some(ThresholdValue::Flag(b)),
        (ThresholdKind::Words, RawValue::Words(w)) => Some(ThresholdValue::Words(w)),
        _ => None,
    }
    .ok_or_else(|| format!("expected {}, found {found}", kind_name(spec.kind)))
}

fn kind_name(kind: ThresholdKind) -> &'static str {
    match kind {
        ThresholdKind::Number | ThresholdKind::Optional => "a number",
        ThresholdKind::Flag => "true or false",
        ThresholdKind::Words => "a list of words",
    }
}

fn words(s: &str) -> Vec<String> {
    s.split_whitespace().map(str::to_owned).collect()
}

fn default_verbs() -> Vec<String> {
    words(
        "pick picks picking place places placing put puts putting grab grabs grasp grasps grasping hold holds holding \
         open opens opening close closes closing push pushes pushing pull pulls pulling lift lifts lifting move moves \
         moving pour pours pouring cut cuts cutting fold folds folding wipe wipes wiping stir stirs stirring insert \
         inserts remove removes take takes taking turn turns rotate rotates press presses drop drops stack stacks \
         throw hand hands wash washes peel peels slide slides twist twists fill fills scoop scoops",
    )
}

fn default_nouns() -> Vec<String> {
    words(
        "cube block box cup mug bottle bowl plate drawer door lid towel cloth sponge knife spoon fork pan pot jar can \
         ball toy book bag apple banana orange carrot bread phone pen marker paper tray basket shelf cabinet microwave \
         fridge kettle glass dish vegetable fruit tomato onion potato egg cap container handle button switch faucet \
         sink table object item",
    )
}
