//! Quality-control thresholds (SPEC §9, paper tables of hyperparameters). The rules and the
//! per-episode statistics they read come with the QC engine; the thresholds live here so the
//! mixture config, the GUI and the report share one definition.

use serde::{Deserialize, Serialize};

/// Generates the threshold set and its per-source override twin from one field list, so a
/// new threshold cannot be added to one and forgotten in the other.
macro_rules! thresholds {
    ($( $(#[doc = $doc:literal])* $name:ident : $ty:ty = $default:expr ),* $(,)?) => {
        /// Every QC threshold in force for one source.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct QcThresholds {
            $( $(#[doc = $doc])* pub $name: $ty, )*
        }

        impl Default for QcThresholds {
            fn default() -> Self {
                Self { $( $name: $default, )* }
            }
        }

        /// `[qc.source.NAME]`: any subset of the thresholds, overriding the global ones.
        #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct QcOverrides {
            $( #[serde(skip_serializing_if = "Option::is_none")] pub $name: Option<$ty>, )*
        }

        impl QcThresholds {
            /// These thresholds with a source's overrides applied.
            pub fn with_overrides(&self, o: &QcOverrides) -> Self {
                Self { $( $name: o.$name.clone().unwrap_or_else(|| self.$name.clone()), )* }
            }

            /// `(key, value)` of every threshold, for manifests and the config diff.
            pub fn entries(&self) -> Vec<(&'static str, String)> {
                vec![ $( (stringify!($name), format!("{:?}", self.$name)), )* ]
            }
        }
    };
}

thresholds! {
    /// `duration`: shortest accepted episode (s).
    duration_min_s: f64 = 4.0,
    /// `duration`: longest accepted episode (s).
    duration_max_s: f64 = 30.0,
    /// Whether `duration` applies to robot sources too (the paper applies it to human clips).
    duration_applies_to_robots: bool = false,
    /// `complete.contiguous`: allowed timestamp step error, as a fraction of 1/f.
    timestamp_tolerance_frac: f64 = 0.5,
    /// `complete.quat`: τ_quat for quaternion norms and rot6d orthonormality.
    quat_tolerance: f64 = 1e-3,
    /// `static`: τ_static on E_h = mean (f·Δp)² (m²/s²).
    static_energy: f64 = 1e-4,
    /// `spike`: κ, the σ multiplier.
    spike_sigma: f64 = 3.0,
    /// `spike`: ρ_spike, the largest accepted fraction of spike frames.
    spike_fraction: f64 = 0.05,
    /// `bimanual`: smallest accepted median inter-hand distance (m).
    bimanual_distance_min_m: f64 = 0.05,
    /// `bimanual`: largest accepted median inter-hand distance (m).
    bimanual_distance_max_m: f64 = 1.0,
    /// `bimanual`: the left wrist must be left of the right one (u_left < u_right) on at
    /// least this fraction of frames where both project.
    bimanual_order_fraction: f64 = 0.5,
    /// `bimanual`: smallest accepted correlation of the two hands' speed profiles; off when
    /// absent.
    bimanual_speed_correlation_min: Option<f64> = None,
    /// `gripper_degenerate`: τ_grip on d90 − d10 (m).
    gripper_spread_min_m: f64 = 0.015,
    /// `projection`: τ_proj, smallest fraction of active frames projecting into the image.
    projection_min_fraction: f64 = 0.5,
    /// `sync`: largest accepted |PTS − timestamp|, as a fraction of 1/f (½ → 1/(2f)).
    sync_max_offset_frac: f64 = 0.5,
    /// `caption`: whether the rule runs.
    caption_required: bool = true,
    /// `caption`: manipulation verbs (lowercase words).
    caption_verbs: Vec<String> = default_verbs(),
    /// `caption`: object nouns (lowercase words).
    caption_nouns: Vec<String> = default_nouns(),
    /// `face_conf` column, when present: largest accepted face-detection confidence.
    face_conf_max: f64 = 0.5,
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
