//! The per-episode feature statistics a dataset records in its metadata (v3.0: the
//! `stats/<feature>/min|max` columns of `meta/episodes`; v2.x: `meta/episodes_stats.jsonl`),
//! read for the asked features only: metadata-first triage reads these, not the rows.

use std::collections::BTreeMap;

use serde_json::Value;

use super::{CodebaseVersion, Dataset, episode_meta_files};
use crate::bytes_source::join;
use crate::columns;
use crate::error::LoadError;
use crate::parquet_io;

/// Per dimension `[min, max]` of one feature over one episode.
pub type Range = Vec<[f64; 2]>;

/// Recorded ranges by episode position (the order of [`Dataset::episodes`]), then feature.
pub type RecordedRanges = Vec<BTreeMap<String, Range>>;

fn zip_ranges(min: &[f64], max: &[f64]) -> Option<Range> {
    (min.len() == max.len() && !min.is_empty()).then(|| min.iter().zip(max).map(|(a, b)| [*a, *b]).collect())
}

impl Dataset {
    /// The recorded `[min, max]` of `features` per episode. A feature or episode the
    /// metadata do not cover is absent from its map; a dataset without per-episode
    /// statistics gives empty maps. Unreadable metadata is an error naming the file.
    pub fn recorded_ranges(&self, features: &[&str]) -> Result<RecordedRanges, LoadError> {
        let mut out = vec![BTreeMap::new(); self.episodes.len()];
        let by_index = |index: f64| -> Option<usize> {
            (index.is_finite() && index >= 0.0).then_some(index as usize).and_then(|i| self.position(i))
        };
        match self.info.codebase_version {
            CodebaseVersion::V3_0 => {
                let mut wanted = vec!["episode_index".to_owned()];
                for f in features {
                    wanted.extend(["min", "max"].map(|s| format!("stats/{f}/{s}")));
                }
                let wanted: Vec<&str> = wanted.iter().map(String::as_str).collect();
                for path in episode_meta_files(self.source.as_ref(), &self.root)? {
                    let file = self.source.describe(&path);
                    let batches =
                        parquet_io::read_rows(&Default::default(), &self.source, &path, Some(&wanted), None)?;
                    let data =
                        columns::from_batches(&batches).map_err(|(f, m)| LoadError::field(&file, f, m))?;
                    let Some((index, 1)) = data.numeric("episode_index") else {
                        let why = "missing or not one number per row";
                        return Err(LoadError::field(&file, "episode_index", why));
                    };
                    for f in features {
                        let (Some((min, w)), Some((max, w_max))) = (
                            data.numeric(&format!("stats/{f}/min")),
                            data.numeric(&format!("stats/{f}/max")),
                        ) else {
                            continue;
                        };
                        if w != w_max {
                            continue;
                        }
                        for (r, i) in index.iter().enumerate() {
                            let rows = r * w..(r + 1) * w;
                            let (Some(lo), Some(hi)) = (min.get(rows.clone()), max.get(rows)) else { break };
                            if let (Some(p), Some(range)) = (by_index(*i), zip_ranges(lo, hi)) {
                                out[p].insert((*f).to_owned(), range);
                            }
                        }
                    }
                }
            }
            _ => {
                let path = join(&self.root, "meta/episodes_stats.jsonl")?;
                if !self.source.exists(&path) {
                    return Ok(out);
                }
                let bytes = self.source.read_all(&path)?;
                // Line by line: Python writes NaN statistics as a bare `NaN`, which is not
                // JSON; such a line records nothing usable and is skipped.
                let lines = String::from_utf8_lossy(&bytes);
                for line in lines.lines().filter_map(|l| serde_json::from_str::<Value>(l).ok()) {
                    let Some(p) = line.get("episode_index").and_then(Value::as_f64).and_then(by_index) else {
                        continue;
                    };
                    let Some(stats) = line.get("stats") else { continue };
                    for f in features {
                        let numbers = |stat: &str| -> Option<Vec<f64>> {
                            stats.get(*f)?.get(stat)?.as_array()?.iter().map(Value::as_f64).collect()
                        };
                        if let Some(range) =
                            numbers("min").zip(numbers("max")).and_then(|(a, b)| zip_ranges(&a, &b))
                        {
                            out[p].insert((*f).to_owned(), range);
                        }
                    }
                }
            }
        }
        Ok(out)
    }
}
