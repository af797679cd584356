//! What a session hands on, read from its live state: the manifest rows, the `config`
//! object (the thresholds in force) and `summary.json` (the SPEC §11 contract plus the
//! reliability, coverage and chunking numbers the GUI shows).

use acego_core::action::ChannelGroup;
use acego_core::qc::{Rule, caption_ok, rules};
use acego_core::summary::SourceSummary;
use acego_loaders::manifest::{ManifestRow, ReasonRow, ReviewRow, episode_json};
use serde_json::{Value, json};

use crate::Session;

fn num(v: f64) -> Value {
    serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)
}

impl Session {
    /// The manifest row of statistics row `i` under the thresholds in force.
    pub fn manifest_row(&self, i: usize) -> ManifestRow {
        let table = self.table();
        let s = usize::from(table.source[i]);
        let t = self.thresholds(s);
        let caption = table.tasks.get(table.task[i] as usize).is_some_and(|task| caption_ok(task, t));
        let reasons = rules::reasons(table, i, t, caption)
            .into_iter()
            .map(|r| ReasonRow {
                rule: r.rule.id(),
                value: r.value,
                threshold: r.threshold,
                detail: table.detail(i, r.rule).map_or_else(|| r.detail.to_owned(), str::to_owned),
            })
            .collect();
        let e = self.episodes()[i];
        let review = self.review_of(i).map(|r| ReviewRow {
            label: r.label.map(acego_loaders::review::Label::as_str),
            conflict: r.conflict,
            reviewers: r
                .by
                .values()
                .map(|l| (l.reviewer.clone(), l.label.as_str(), l.note.clone()))
                .collect(),
            tags: r.tags.clone(),
        });
        let decided = self.review_of(i).and_then(crate::EpisodeReview::verdict).is_some();
        ManifestRow {
            source: self.mixture().sources.get(s).map_or_else(String::new, |x| x.config.name.clone()),
            episode_index: table.episode_index[i],
            verdict: self.verdict(&e).as_str(),
            rule_verdict: self.rule_verdict(&e).as_str(),
            verdict_source: if decided { "review" } else { "rules" },
            hours: table.duration_s[i] / 3600.0,
            reasons,
            review,
        }
    }

    /// Every manifest row, in table order, each made as it is read (a manifest streams).
    pub fn manifest_rows(&self) -> impl ExactSizeIterator<Item = ManifestRow> + '_ {
        (0..self.table().len()).map(|i| self.manifest_row(i))
    }

    /// The thresholds in force: `qc` (global, as written), `qc_by_source` (in force per
    /// source), reliability and chunking parameters, rule versions.
    pub fn config_json(&self) -> Value {
        let config = &self.mixture().config;
        let sources: serde_json::Map<String, Value> = (0..self.mixture().sources.len())
            .map(|s| {
                (
                    self.source_name(s).to_owned(),
                    serde_json::to_value(self.thresholds(s)).unwrap_or(Value::Null),
                )
            })
            .collect();
        json!({
            "qc": serde_json::to_value(&self.threshold_state().global).unwrap_or(Value::Null),
            "qc_by_source": sources,
            "reliability": serde_json::to_value(config.reliability).unwrap_or(Value::Null),
            "chunking": serde_json::to_value(config.chunking).unwrap_or(Value::Null),
            "rules": Rule::ALL.iter().map(|r| json!({"id": r.id(), "version": r.version()})).collect::<Vec<_>>(),
        })
    }

    /// `summary.json` as a value (see [`Session::summary_document`]).
    pub fn summary_json(&self) -> Value {
        serde_json::to_value(self.summary_document()).unwrap_or(Value::Null)
    }

    /// `summary.json`: `{tool_version, config, sources: [...], episodes: [...]}` (SPEC §11),
    /// with each source's reliability, coverage and chunking under the thresholds in force,
    /// and the mixture's padding and coverage ratio. Serialized, it writes the episodes one at
    /// a time: as a value they took ~4 KB each (200 MB at 50,000 episodes).
    pub fn summary_document(&self) -> SummaryDocument<'_> {
        let summary = self.summary();
        let over = self.over_flagging();
        let sources: Vec<Value> = self
            .mixture()
            .sources
            .iter()
            .zip(self.counts())
            .zip(&summary.sources)
            .enumerate()
            .map(|(i, ((s, c), sum))| {
                let per_rule: serde_json::Map<String, Value> = Rule::ALL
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
                    "reliability": reliability_json(sum),
                    "over_flagging": over.iter().filter(|o| o.source == i).map(|o| json!({"rule": o.rule.id(), "share": num(o.share)})).collect::<Vec<_>>(),
                    "coverage": {
                        "left_area_m2": num(sum.coverage[0].area_m2),
                        "right_area_m2": num(sum.coverage[1].area_m2),
                    },
                    "chunking": {
                        "fps_hz": num(sum.fps_hz),
                        "horizon_steps": sum.horizon_steps,
                        "batch_keys": sum.batch_keys.len(),
                        "chunk_starts": sum.batch_keys.values().sum::<usize>(),
                    },
                })
            })
            .collect();
        let reviews = self.reviews();
        let head = json!({
            "tool_version": crate::TOOL_VERSION,
            "reviews": {
                "labelled": reviews.labelled(),
                "conflicts": reviews.conflicts(),
                "stale": reviews.stale.len(),
                "unknown": reviews.unknown.len(),
            },
            "config": self.config_json(),
            "sources": sources,
            "padding": {"naive": num(summary.padding_naive), "grouped": num(summary.padding_grouped)},
            "coverage_ratio": {
                "left": summary.coverage_ratio[0].map_or(Value::Null, num),
                "right": summary.coverage_ratio[1].map_or(Value::Null, num),
            },
        });
        let Value::Object(head) = head else { unreachable!("built as an object above") };
        SummaryDocument { head, session: self }
    }
}

/// `summary.json` ready to serialize: everything but the episodes as a value, the episodes
/// read from the session as they are written.
#[derive(Debug)]
pub struct SummaryDocument<'a> {
    head: serde_json::Map<String, Value>,
    session: &'a Session,
}

/// The episodes' manifest rows, one at a time.
struct Episodes<'a>(&'a Session);

impl serde::Serialize for Episodes<'_> {
    fn serialize<S: serde::Serializer>(&self, out: S) -> Result<S::Ok, S::Error> {
        out.collect_seq((0..self.0.table().len()).map(|i| episode_json(&self.0.manifest_row(i))))
    }
}

impl serde::Serialize for SummaryDocument<'_> {
    /// Keys in sorted order, as a `serde_json` map keeps them, `episodes` among them.
    fn serialize<S: serde::Serializer>(&self, out: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        const EPISODES: &str = "episodes";
        let mut map = out.serialize_map(Some(self.head.len() + 1))?;
        let (before, after): (Vec<_>, Vec<_>) = self.head.iter().partition(|(k, _)| k.as_str() < EPISODES);
        for (k, v) in before {
            map.serialize_entry(k, v)?;
        }
        map.serialize_entry(EPISODES, &Episodes(self.session))?;
        for (k, v) in after {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

fn reliability_json(s: &SourceSummary) -> Value {
    let Some(r) = &s.reliability else { return Value::Null };
    let effective: serde_json::Map<String, Value> =
        ChannelGroup::ALL.iter().zip(r.effective).map(|(g, v)| (g.name().to_owned(), num(v))).collect();
    json!({
        "tau_jump_m": [num(r.tau[0].jump_m), num(r.tau[1].jump_m)],
        "tau_jerk_m": [num(r.tau[0].jerk_m), num(r.tau[1].jerk_m)],
        "tau_bound_rel": num(r.tau_bound_rel),
        "w_data": [num(r.w_data[0]), num(r.w_data[1])],
        "ratio_to_robot": [num(r.ratio[0]), num(r.ratio[1])],
        "survival": num(r.survival),
        "effective_supervision": effective,
        "signal_share": num(r.signal_share),
    })
}
