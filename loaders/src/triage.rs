//! Metadata-first triage of a mixture ([`acego_core::qc::triage`]): each source's episode
//! index and the feature ranges its metadata record become triage rows. No episode data is
//! read: v3.0 reads `meta/episodes` (the statistics columns), v2.x `episodes_stats.jsonl`.

use std::collections::BTreeMap;

use acego_core::qc::{EpisodeRecord, HandRecord, Triage};

use crate::config::{LayoutName, SourceKind};
use crate::layout::{Extrinsic, Layout};
use crate::lerobot::Dataset;
use crate::lerobot::recorded::Range;
use crate::mixture::Mixture;

/// Where a layout keeps one hand's position and how its activity shows in the metadata.
struct HandColumns<'a> {
    /// Feature holding the position; its dimensions `offset..offset + 3`.
    feature: &'a str,
    offset: usize,
    activity: Activity<'a>,
}

enum Activity<'a> {
    /// Active on every step (robot arms whose columns exist).
    Always,
    /// Active where dimension `dim` of `feature` is ≥ 0.5 (`ace16`'s α).
    Flag { feature: &'a str, dim: usize },
    /// Active where presence ≥ `min` and every joint is finite (`hand_pose`).
    Presence { feature: Option<&'a str>, min: f64 },
}

/// Per hand, what the layout reads; `None` for a hand it has no columns for (idle), and
/// `Err(())` where positions cannot be bounded from metadata (a per-frame extrinsic).
#[allow(clippy::type_complexity)]
fn hand_columns<'a>(layout: &'a Layout, dataset: &Dataset) -> [Result<Option<HandColumns<'a>>, ()>; 2] {
    let column = |role: String| layout.columns.get(&role).map(String::as_str);
    let present = |name: Option<&'a str>| name.filter(|n| dataset.info.feature(n).is_some());
    ["left", "right"].map(|h| {
        let side = usize::from(h == "right");
        Ok(match layout.name {
            LayoutName::Ace16 => present(column("action".into())).map(|f| HandColumns {
                feature: f,
                offset: 8 * side,
                activity: Activity::Flag { feature: f, dim: 8 * side + 7 },
            }),
            LayoutName::Arx20 => present(column("actions".into())).map(|f| HandColumns {
                feature: f,
                offset: 10 * side,
                activity: Activity::Always,
            }),
            LayoutName::EefCam | LayoutName::EefPose => {
                if matches!(layout.extrinsic, Extrinsic::Column(_)) {
                    return Err(());
                }
                present(column(format!("{h}_position"))).map(|f| HandColumns {
                    feature: f,
                    offset: 0,
                    activity: Activity::Always,
                })
            }
            LayoutName::HandPose => present(column(format!("{h}_joints"))).map(|f| HandColumns {
                feature: f,
                offset: 0,
                activity: Activity::Presence {
                    feature: present(column(format!("{h}_presence"))),
                    min: layout.hand.presence_min,
                },
            }),
        })
    })
}

/// One hand of one episode from its recorded ranges.
fn hand_record(hand: &HandColumns<'_>, ranges: &BTreeMap<String, Range>, metres_per_unit: f64) -> HandRecord {
    let Some(position) = ranges.get(hand.feature) else { return HandRecord::Unknown };
    let always = match &hand.activity {
        Activity::Always => true,
        Activity::Flag { feature, dim } => match ranges.get(*feature).and_then(|r| r.get(*dim)) {
            Some([lo, _]) if *lo >= 0.5 => true,
            Some([_, hi]) if *hi < 0.5 => return HandRecord::Idle,
            _ => false,
        },
        Activity::Presence { feature, min } => {
            let presence =
                feature.map_or(Some([1.0, 1.0]), |f| ranges.get(f).and_then(|r| r.first().copied()));
            match presence {
                Some([_, hi]) if hi < *min => return HandRecord::Idle,
                Some([lo, _]) => lo >= *min && position.iter().flatten().all(|v| v.is_finite()),
                None => false,
            }
        }
    };
    let Some(axes) = position.get(hand.offset..hand.offset + 3) else { return HandRecord::Unknown };
    if !always || !axes.iter().flatten().all(|v| v.is_finite()) {
        return HandRecord::Unknown;
    }
    HandRecord::Active { box_m: [0, 1, 2].map(|a| (axes[a][1] - axes[a][0]) * metres_per_unit.abs()) }
}

/// Every episode of `mixture` as its metadata describe it, and one line per source whose
/// recorded statistics could not be read (its rows then decide only what the index says).
pub fn triage(mixture: &Mixture) -> (Triage, Vec<String>) {
    let mut out = Triage { source_fps_hz: crate::scan::source_fps(mixture), ..Default::default() };
    let mut problems = Vec::new();
    for (s, source) in mixture.sources.iter().enumerate() {
        let Ok(dataset) = &source.dataset else { continue };
        let hands = source.layout.as_ref().map(|l| hand_columns(l, dataset));
        let mut features = vec!["frame_index", "timestamp"];
        for hand in hands.iter().flatten().flatten().flatten() {
            features.push(hand.feature);
            match &hand.activity {
                Activity::Flag { feature, .. } | Activity::Presence { feature: Some(feature), .. } => {
                    features.push(*feature);
                }
                _ => {}
            }
        }
        let ranges = dataset.recorded_ranges(&features).unwrap_or_else(|e| {
            problems.push(format!("{}: {e}", source.config.name));
            vec![BTreeMap::new(); dataset.episodes.len()]
        });
        let metres_per_unit = source.layout.as_ref().map_or(1.0, |l| l.metres_per_unit);
        let is_human = source.kind() == SourceKind::HumanVideo;
        for (meta, ranges) in dataset.episodes.iter().zip(&ranges) {
            let first = |f: &str| ranges.get(f).and_then(|r| r.first().copied());
            let record = |h: usize| match &hands {
                None => HandRecord::Idle,
                Some(hands) => match &hands[h] {
                    Err(()) => HandRecord::Unknown,
                    Ok(None) => HandRecord::Idle,
                    Ok(Some(columns)) => hand_record(columns, ranges, metres_per_unit),
                },
            };
            let task = out.task_id(meta.tasks.first().map_or("", String::as_str));
            out.rows.push(EpisodeRecord {
                source: s as u16,
                episode_index: meta.episode_index as u32,
                length: u32::try_from(meta.length).unwrap_or(u32::MAX),
                is_human,
                task,
                frame_index: first("frame_index"),
                timestamp_s: first("timestamp"),
                hands: [record(0), record(1)],
            });
        }
    }
    (out, problems)
}
