//! Quality control (SPEC §9): per-episode statistics computed once, rules that turn them
//! into verdicts for any thresholds, and the live re-verdict used by the GUI.
//!
//! The split is the live-editing contract: [`stats`] reads an episode's data once; [`rules`]
//! never sees frames, so changing a threshold re-derives every verdict from the statistics
//! alone, and that equals a full recomputation exactly.

pub mod calibrate;
pub mod episode;
mod narrations;
pub mod rules;
pub mod stats;
mod thresholds;
pub mod triage;

pub use episode::{EpisodeActionsRef, EpisodeDerived, Marker, SourceReliability, derive_episode};
pub use narrations::Narrations;
pub use rules::{
    Check, Evaluation, LiveEvaluation, Reason, RowVerdict, Rule, SourceCounts, Verdict, caption_ok,
    counts_of, evaluate,
};
pub use stats::{EpisodeInput, EpisodeStats, SPIKE_FRACTION_CAP, SPIKE_KEPT, SpikeStat, StatsTable};
pub use thresholds::{
    OFF, QcOverrides, QcThresholds, RawValue, THRESHOLDS, ThresholdKind, ThresholdSpec, ThresholdValue,
    value_of,
};
pub use triage::{EpisodeRecord, HandRecord, Triage, TriageVerdict, Triaged};
