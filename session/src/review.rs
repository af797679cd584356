//! Reviewers' labels merged per episode.
//!
//! Policy (documented in the README): each reviewer's latest line for an episode is their
//! review (lines ordered by time, then by the order they were read). A line whose fingerprint
//! is not the episode's current one is stale: reported, never applied. When the reviewers'
//! labels agree, that is the episode's label; when they disagree it is a conflict, shown as
//! such, and the most cautious label wins (reject over fix-up over keep). Tags are the union,
//! notes are kept per reviewer, bookmarks are the union.

use std::collections::{BTreeMap, HashMap};

use acego_core::qc::{StatsTable, Verdict};
use acego_loaders::review::{Bookmark, Label, ReviewLine};

/// An episode's reviews, merged.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeReview {
    /// The label that decides the verdict (`None`: every reviewer cleared theirs).
    pub label: Option<Label>,
    /// The reviewers disagree.
    pub conflict: bool,
    /// Each reviewer's current line, by reviewer.
    pub by: BTreeMap<String, ReviewLine>,
    pub tags: Vec<String>,
    pub ranges: Vec<Bookmark>,
}

impl EpisodeReview {
    pub fn verdict(&self) -> Option<Verdict> {
        match self.label? {
            Label::Keep => Some(Verdict::Keep),
            Label::Fixup => Some(Verdict::Fixup),
            Label::Reject => Some(Verdict::Reject),
            Label::Clear => None,
        }
    }
}

/// How severe a label is, for the conflict policy.
fn severity(l: Label) -> u8 {
    match l {
        Label::Clear => 0,
        Label::Keep => 1,
        Label::Fixup => 2,
        Label::Reject => 3,
    }
}

/// The 16 hex digits a review line stores for a row's fingerprint.
pub fn fingerprint_hex(table: &StatsTable, row: usize) -> String {
    format!("{:016x}", table.fingerprint.get(row).copied().unwrap_or(0))
}

/// All review lines of a mixture, merged per statistics row.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Reviews {
    lines: Vec<ReviewLine>,
    source_names: Vec<String>,
    /// (source, episode index) → row; built when the first line comes (most sessions have
    /// none, and a million rows would cost a map of a million entries).
    rows: HashMap<(u16, u32), usize>,
    /// Row → its merged reviews, for the few rows that have any.
    merged: BTreeMap<usize, EpisodeReview>,
    /// Lines made on other content than the episode has now.
    pub stale: Vec<ReviewLine>,
    /// Lines naming an episode the mixture does not have.
    pub unknown: Vec<ReviewLine>,
}

impl Reviews {
    pub fn new(lines: Vec<ReviewLine>, table: &StatsTable, source_names: &[String]) -> Self {
        let mut r = Self { lines, source_names: source_names.to_vec(), ..Default::default() };
        r.remerge(table, None);
        r
    }

    /// Build the row map (called when there is a line to place).
    fn index_rows(&mut self, table: &StatsTable) {
        if self.rows.is_empty() {
            self.rows = (0..table.len()).map(|i| ((table.source[i], table.episode_index[i]), i)).collect();
        }
    }

    /// The row a line is for, if the mixture has its episode.
    fn row_of(&self, line: &ReviewLine) -> Option<usize> {
        let source = self.source_names.iter().position(|n| *n == line.source)?;
        self.rows.get(&(u16::try_from(source).ok()?, line.episode_index)).copied()
    }

    /// Merge again: every row, or the one row a new line is for.
    fn remerge(&mut self, table: &StatsTable, only: Option<usize>) {
        let mut per_row: BTreeMap<usize, Vec<(usize, &ReviewLine)>> = BTreeMap::new();
        if only.is_none() {
            self.stale.clear();
            self.unknown.clear();
        }
        if !self.lines.is_empty() {
            self.index_rows(table);
        }
        for (order, line) in self.lines.iter().enumerate() {
            let Some(row) = self.row_of(line) else {
                if only.is_none() {
                    self.unknown.push(line.clone());
                }
                continue;
            };
            if only.is_some_and(|o| o != row) {
                continue;
            }
            if line.fingerprint != fingerprint_hex(table, row) {
                if only.is_none() {
                    self.stale.push(line.clone());
                }
                continue;
            }
            per_row.entry(row).or_default().push((order, line));
        }
        if let Some(o) = only {
            self.merged.remove(&o);
        } else {
            self.merged.clear();
        }
        for (row, mut lines) in per_row {
            lines.sort_by(|a, b| a.1.time.cmp(&b.1.time).then(a.0.cmp(&b.0)));
            let mut by: BTreeMap<String, ReviewLine> = BTreeMap::new();
            for (_, l) in lines {
                by.insert(l.reviewer.clone(), l.clone());
            }
            let labels: Vec<Label> = by.values().map(|l| l.label).filter(|l| *l != Label::Clear).collect();
            let label = labels.iter().copied().max_by_key(|l| severity(*l));
            let conflict = labels.windows(2).any(|w| w[0] != w[1]);
            let mut tags: Vec<String> = by.values().flat_map(|l| l.tags.iter().cloned()).collect();
            tags.sort();
            tags.dedup();
            let mut ranges: Vec<Bookmark> = by.values().flat_map(|l| l.ranges.iter().cloned()).collect();
            ranges.sort_by_key(|b| (b.start, b.end));
            ranges.dedup();
            self.merged.insert(row, EpisodeReview { label, conflict, by, tags, ranges });
        }
    }

    /// Add a line (a new edit) and merge its episode again.
    pub fn push(&mut self, line: ReviewLine, table: &StatsTable) {
        self.index_rows(table);
        let row = self.row_of(&line);
        self.lines.push(line);
        match row {
            Some(r) => self.remerge(table, Some(r)),
            None => self.remerge(table, None),
        }
    }

    pub fn of(&self, row: usize) -> Option<&EpisodeReview> {
        self.merged.get(&row)
    }

    /// The rows whose reviewers decided a verdict, with it.
    pub fn decided(&self) -> impl Iterator<Item = (usize, Verdict)> + '_ {
        self.merged.iter().filter_map(|(row, r)| Some((*row, r.verdict()?)))
    }

    pub fn lines(&self) -> &[ReviewLine] {
        &self.lines
    }

    /// Rows whose reviewers disagree.
    pub fn conflicts(&self) -> usize {
        self.merged.values().filter(|m| m.conflict).count()
    }

    /// Rows with a label.
    pub fn labelled(&self) -> usize {
        self.merged.values().filter(|m| m.label.is_some()).count()
    }
}
