//! Review files: a curator's labels, one JSON line per edit, appended beside the mixture TOML
//! (`NAME.review.jsonl`; more reviewers' files as `NAME.review.*.jsonl`), never inside a
//! dataset. Each line is the reviewer's whole review of one episode at that time, tied to the
//! episode's content fingerprint so it never lands on another episode after the data changes.

use serde::{Deserialize, Serialize};

/// What a reviewer decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Label {
    Keep,
    /// Fix-up / flag: keep the episode, but it needs attention.
    Fixup,
    Reject,
    /// Takes back this reviewer's earlier label.
    Clear,
}

impl Label {
    pub fn as_str(self) -> &'static str {
        match self {
            Label::Keep => "keep",
            Label::Fixup => "fixup",
            Label::Reject => "reject",
            Label::Clear => "clear",
        }
    }
}

/// A time range of an episode a reviewer bookmarked, in steps (end exclusive).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bookmark {
    pub start: u32,
    pub end: u32,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub label: String,
}

/// One line of a review file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReviewLine {
    pub reviewer: String,
    /// UTC, RFC 3339 (`2026-12-15T09:30:00Z`).
    pub time: String,
    pub source: String,
    pub episode_index: u32,
    /// The episode's content fingerprint (16 hex digits) when the label was made.
    pub fingerprint: String,
    pub label: Label,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tags: Vec<String>,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub note: String,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ranges: Vec<Bookmark>,
}

impl ReviewLine {
    /// The line as written (no newline).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }
}

/// Parse a review file; a line that does not parse is reported as `file:line: reason` and
/// skipped, the others still count (a crash may leave a torn last line).
pub fn parse(file: &str, text: &str) -> (Vec<ReviewLine>, Vec<String>) {
    let mut lines = Vec::new();
    let mut problems = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<ReviewLine>(line) {
            Ok(l) => lines.push(l),
            Err(e) => problems.push(format!("{file}:{}: not a review line ({e}); skipped", n + 1)),
        }
    }
    (lines, problems)
}

/// The review file beside a mixture TOML or bare folder: `mixture.toml` → `mixture.review.jsonl`.
pub fn review_file_name(config_or_folder: &str) -> String {
    let stem = config_or_folder.strip_suffix(".toml").unwrap_or(config_or_folder);
    format!("{stem}.review.jsonl")
}

/// Whether a file name is a review file of `stem` (`stem.review.jsonl` or `stem.review.*.jsonl`).
pub fn is_review_file(stem: &str, name: &str) -> bool {
    name.strip_prefix(stem)
        .and_then(|r| r.strip_prefix(".review"))
        .is_some_and(|r| r == ".jsonl" || (r.starts_with('.') && r.ends_with(".jsonl") && r.len() > 7))
}

/// UTC time as RFC 3339 from seconds since the Unix epoch.
pub fn rfc3339(unix_s: f64) -> String {
    let secs = unix_s.max(0.0).floor() as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z", rem / 3600, rem % 3600 / 60, rem % 60)
}
