//! What an export takes from the live session: the episodes whose verdict in force is
//! selected (whole, or their bookmarked ranges), the unified action after fix-ups with its
//! mask M and weights W as columns, and the provenance (thresholds, reviews, mapping).

use acego_core::action::{ACTION_DIM, Arm, channel_name};
use acego_core::qc::Verdict;
use acego_loaders::LoadError;
#[cfg(feature = "native")]
use acego_loaders::lerobot::export::Mapped;
#[cfg(feature = "native")]
use serde_json::{Value, json};

use crate::Session;

/// Which episodes to export, and how.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportRequest {
    /// Verdicts in force to export (default keep and fix-up).
    pub verdicts: Vec<Verdict>,
    /// Add `action.unified`, `action.unified_mask`, `action.unified_weight`.
    pub unified: bool,
    /// Export each episode's bookmarked ranges (as episodes of their own) where it has any.
    pub trim: bool,
    /// Only these sources (all when empty).
    pub sources: Vec<String>,
}

/// One episode (or range) to export, with its unified columns when asked.
#[derive(Debug, Clone, PartialEq)]
pub struct Selected {
    pub row: usize,
    pub position: usize,
    pub rows: std::ops::Range<usize>,
    /// action.unified, action.unified_mask, action.unified_weight (row-major, 22 per row).
    pub unified: Option<[Vec<f32>; 3]>,
}

/// The unified features an export declares.
pub const UNIFIED_FEATURES: [&str; 3] = ["action.unified", "action.unified_mask", "action.unified_weight"];

impl Session {
    /// Per source to export: its index and the selected episodes in order.
    pub fn export_selection(&self, req: &ExportRequest) -> Result<Vec<(usize, Vec<Selected>)>, LoadError> {
        let mut out = Vec::new();
        for (s, source) in self.mixture().sources.iter().enumerate() {
            if !req.sources.is_empty() && !req.sources.contains(&source.config.name) {
                continue;
            }
            if source.dataset.is_err() {
                continue;
            }
            let unified = req.unified && source.layout.is_some();
            let mut selected = Vec::new();
            for e in self.episodes().iter().filter(|e| e.source == s) {
                if self.table().unreadable[e.row] || !req.verdicts.contains(&self.verdict(e)) {
                    continue;
                }
                let length = self.table().length[e.row] as usize;
                let ranges: Vec<std::ops::Range<usize>> = match self.review_of(e.row) {
                    Some(r) if req.trim && !r.ranges.is_empty() => r
                        .ranges
                        .iter()
                        .map(|b| (b.start as usize).min(length)..(b.end as usize).min(length))
                        .filter(|r| !r.is_empty())
                        .collect(),
                    _ => std::iter::once(0..length).collect(),
                };
                let columns = if unified { Some(self.unified_columns(e)?) } else { None };
                for rows in ranges {
                    let unified = columns.as_ref().map(|c| {
                        c.each_ref().map(|v| v[rows.start * ACTION_DIM..rows.end * ACTION_DIM].to_vec())
                    });
                    selected.push(Selected { row: e.row, position: e.position, rows, unified });
                }
            }
            out.push((s, selected));
        }
        Ok(out)
    }

    /// The unified action after fix-ups, its mask M (per channel, the arm's M) and W, as
    /// float32 rows of 22. Channels without a value (an absent arm) are written as 0, with
    /// M = 0: training data holds no NaN.
    fn unified_columns(&self, e: &crate::EpisodeRef) -> Result<[Vec<f32>; 3], LoadError> {
        let ep = self.load_episode(*e)?;
        let d =
            ep.derived().ok_or_else(|| LoadError::file(self.source_name(e.source), "no unified action"))?;
        let actions = d.actions.iter().flat_map(|a| a.0.map(|v| if v.is_finite() { v as f32 } else { 0.0 }));
        let mask = d
            .mask
            .iter()
            .flat_map(|m| (0..ACTION_DIM).map(move |j| f32::from(u8::from(m[Arm::of_channel(j).index()]))));
        let weights = d.weights.iter().flat_map(|w| w.map(|v| v as f32));
        Ok([actions.collect(), mask.collect(), weights.collect()])
    }

    /// `meta/acego.json` of an exported source: tool, thresholds in force, reviews, the
    /// selection and where every exported episode came from.
    #[cfg(feature = "native")]
    pub fn provenance(
        &self,
        s: usize,
        req: &ExportRequest,
        selected: &[Selected],
        mapping: &[Mapped],
    ) -> Value {
        let source = &self.mixture().sources[s];
        let reviews: String = self.reviews().lines().iter().map(|l| format!("{}\n", l.to_json())).collect();
        let episodes: Vec<Value> = mapping
            .iter()
            .zip(selected)
            .map(|(m, sel)| {
                let e = self.episodes()[sel.row];
                json!({
                    "episode_index": m.episode_index,
                    "source_episode_index": m.source_episode_index,
                    "from_frame": m.from_frame,
                    "to_frame": m.to_frame,
                    "verdict": self.verdict(&e).as_str(),
                    "rule_verdict": self.rule_verdict(&e).as_str(),
                })
            })
            .collect();
        json!({
            "tool_version": crate::TOOL_VERSION,
            "source": {
                "name": source.config.name,
                "path": source.dataset.as_ref().map(|d| d.source().describe(d.root())).unwrap_or_default(),
                "kind": source.kind().as_str(),
            },
            "config": self.config_json(),
            "reviews": {
                "lines": self.reviews().lines().len(),
                "digest": format!("{:016x}", digest(reviews.as_bytes())),
            },
            "selection": {
                "verdicts": req.verdicts.iter().map(|v| v.as_str()).collect::<Vec<_>>(),
                "unified": req.unified && source.layout.is_some(),
                "trim": req.trim,
            },
            "unified_features": if req.unified && source.layout.is_some() { json!(UNIFIED_FEATURES) } else { json!([]) },
            "episodes": episodes,
        })
    }

    /// The channel names of the unified features.
    pub fn unified_channel_names() -> Vec<String> {
        (0..ACTION_DIM).map(channel_name).collect()
    }

    /// A mixture TOML for exported sources (`folders[i]` = (source index, folder name)): the
    /// sources as configured, pointing at their exported folders; robots with absolute URDF
    /// paths; the thresholds in force.
    pub fn exported_mixture(&self, folders: &[(usize, String)]) -> Result<String, String> {
        let mut config = self.mixture().config.clone();
        let base = self
            .mixture()
            .files
            .describe(self.mixture().config_path.as_deref().map_or("", acego_loaders::bytes_source::parent));
        config.sources = folders
            .iter()
            .map(|(s, folder)| {
                let mut c = self.mixture().sources[*s].config.clone();
                c.path.clone_from(folder);
                // A bare folder's `robot_type` names a robot no `[robots]` holds: written
                // out, it would be a notice on every open of the export.
                c.robot = c.robot.filter(|id| self.mixture().registry.lookup(id).is_some());
                c
            })
            .collect();
        let used: Vec<&str> = config.sources.iter().filter_map(|s| s.robot.as_deref()).collect();
        config.robots.retain(|id, e| used.iter().any(|u| *u == id || e.aliases.iter().any(|a| a == u)));
        // Absolute even when the mixture was opened by a relative path (`demo/mixture.toml`),
        // which the exported TOML, read from its own folder, would resolve elsewhere.
        let absolute = |p: &str| {
            let joined = std::path::Path::new(&base).join(p);
            std::path::absolute(&joined).unwrap_or(joined).display().to_string()
        };
        for e in config.robots.values_mut() {
            e.urdf = absolute(&e.urdf);
            e.package_roots = e.package_roots.iter().map(|r| absolute(r)).collect();
        }
        let state = self.threshold_state();
        config.qc.global = state.global.clone();
        config.qc.source = folders
            .iter()
            .filter(|(s, _)| state.overrides.get(*s).is_some_and(|o| !o.is_empty()))
            .map(|(s, _)| (self.source_name(*s).to_owned(), state.overrides[*s].clone()))
            .collect();
        let body = toml::to_string_pretty(&config).map_err(|e| e.to_string())?;
        Ok(format!(
            "# Written by {} (`acego-view export`): the exported sources with the thresholds in force.\n\n{body}",
            crate::TOOL_VERSION
        ))
    }
}

/// A 64-bit digest of bytes (FNV-1a).
#[cfg(feature = "native")]
fn digest(bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(0xCBF2_9CE4_8422_2325u64, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01B3))
}
