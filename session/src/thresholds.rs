//! The thresholds as the user wrote them: `[qc]` plus each source's `[qc.source.NAME]`
//! overrides, kept apart (never flattened), with the edits that change them.

use acego_core::qc::{QcOverrides, QcThresholds, THRESHOLDS, ThresholdValue};

/// Where an edit applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Scope {
    /// `[qc]`: every source without an override of the key.
    Global,
    /// `[qc.source.NAME]` of source `i`.
    Source(usize),
}

/// Global thresholds and per-source overrides.
#[derive(Debug, Clone, PartialEq)]
pub struct ThresholdState {
    pub global: QcThresholds,
    /// Per source, by index.
    pub overrides: Vec<QcOverrides>,
}

/// One threshold that differs between two states.
#[derive(Debug, Clone, PartialEq)]
pub struct DiffRow {
    pub scope: Scope,
    pub key: &'static str,
    /// `None`: not written (no override).
    pub before: Option<ThresholdValue>,
    pub after: Option<ThresholdValue>,
}

impl ThresholdState {
    /// The thresholds in force for source `s`.
    pub fn in_force(&self, s: usize) -> QcThresholds {
        self.overrides.get(s).map_or_else(|| self.global.clone(), |o| self.global.with_overrides(o))
    }

    /// The value of `key` as written at `scope` (`None` for a source without an override).
    pub fn written(&self, scope: Scope, key: &str) -> Option<ThresholdValue> {
        match scope {
            Scope::Global => self.global.get(key),
            Scope::Source(s) => self.overrides.get(s)?.get(key),
        }
    }

    /// Set `key` at `scope`: checked against its declaration, and the thresholds in force
    /// of every affected source must stay valid (e.g. duration_min_s ≤ duration_max_s).
    pub fn set(&mut self, scope: Scope, key: &str, value: ThresholdValue) -> Result<(), String> {
        let mut next = self.clone();
        match scope {
            Scope::Global => next.global.set(key, value)?,
            Scope::Source(s) => next.overrides.get_mut(s).ok_or("no such source")?.set(key, value)?,
        }
        next.check(scope)?;
        *self = next;
        Ok(())
    }

    /// Drop source `s`'s override of `key`; whether there was one.
    pub fn clear_override(&mut self, s: usize, key: &str) -> Result<bool, String> {
        let mut next = self.clone();
        let had = next.overrides.get_mut(s).is_some_and(|o| o.clear(key));
        next.check(Scope::Source(s))?;
        *self = next;
        Ok(had)
    }

    fn check(&self, scope: Scope) -> Result<(), String> {
        let sources: Vec<usize> = match scope {
            Scope::Global => (0..self.overrides.len()).collect(),
            Scope::Source(s) => vec![s],
        };
        self.global.validate().map_err(|(k, m)| format!("{k}: {m}"))?;
        for s in sources {
            self.in_force(s).validate().map_err(|(k, m)| format!("{k}: {m}"))?;
        }
        Ok(())
    }

    /// Every threshold written differently in `self` and `other`, global first.
    pub fn diff(&self, other: &ThresholdState) -> Vec<DiffRow> {
        let scopes = std::iter::once(Scope::Global).chain((0..self.overrides.len()).map(Scope::Source));
        let mut out = Vec::new();
        for scope in scopes {
            for spec in THRESHOLDS {
                let (before, after) = (self.written(scope, spec.key), other.written(scope, spec.key));
                if before != after {
                    out.push(DiffRow { scope, key: spec.key, before, after });
                }
            }
        }
        out
    }
}
