//! Saving edits into the user's mixture TOML in place: only the edited keys change; comments,
//! ordering and formatting of everything else stay as they were.

use acego_core::qc::{OFF, ThresholdValue};
use toml_edit::{DocumentMut, Item, Table, Value};

use crate::thresholds::{Scope, ThresholdState};

/// Why the config could not be written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SaveError {
    #[error("the config is not valid TOML any more: {0}")]
    Parse(String),
    #[error("`{0}` is not a table in the config file")]
    NotATable(String),
    #[error("the saved text does not read back: {0}")]
    Roundtrip(String),
}

/// `text` with the thresholds changed from `saved` to `now` (`names[i]` is source i's name).
/// The result is parsed back before it is returned, so a text that would not open again is
/// an error, never a file.
pub fn apply_edits(
    text: &str,
    saved: &ThresholdState,
    now: &ThresholdState,
    names: &[String],
) -> Result<String, SaveError> {
    let mut doc: DocumentMut =
        text.parse().map_err(|e: toml_edit::TomlError| SaveError::Parse(e.to_string()))?;
    for row in saved.diff(now) {
        match row.scope {
            Scope::Global => {
                let qc = table_at(doc.as_table_mut(), &["qc"])?;
                write(qc, row.key, row.after.as_ref(), true);
            }
            Scope::Source(s) => {
                let Some(name) = names.get(s) else { continue };
                let source = table_at(doc.as_table_mut(), &["qc", "source", name])?;
                write(source, row.key, row.after.as_ref(), false);
            }
        }
    }
    // Tables this save created and emptied again go away; ones the user wrote stay.
    let original: DocumentMut =
        text.parse().map_err(|e: toml_edit::TomlError| SaveError::Parse(e.to_string()))?;
    if let Some(sources) = doc.get_mut("qc").and_then(|q| q.get_mut("source")).and_then(Item::as_table_mut) {
        let had =
            |name: &str| original.get("qc").and_then(|q| q.get("source")).and_then(|s| s.get(name)).is_some();
        let empty: Vec<String> = sources
            .iter()
            .filter(|(name, item)| item.as_table().is_some_and(Table::is_empty) && !had(name))
            .map(|(name, _)| name.to_owned())
            .collect();
        for name in empty {
            sources.remove(&name);
        }
    }
    let out = doc.to_string();
    acego_loaders::config::MixtureConfig::parse("saved config", &out)
        .map_err(|e| SaveError::Roundtrip(e.to_string()))?;
    Ok(out)
}

/// The table at `path`, created (implicit for intermediate levels) where missing.
fn table_at<'a>(root: &'a mut Table, path: &[&str]) -> Result<&'a mut Table, SaveError> {
    let mut t = root;
    for (depth, key) in path.iter().enumerate() {
        let last = depth + 1 == path.len();
        let item = t.entry(key).or_insert_with(|| {
            let mut table = Table::new();
            table.set_implicit(!last);
            Item::Table(table)
        });
        t = item.as_table_mut().ok_or_else(|| SaveError::NotATable(path[..=depth].join(".")))?;
    }
    Ok(t)
}

/// Write one threshold into its table, keeping the decor (comments) around an existing value.
/// `None` removes the key; an optional threshold that is off is removed from `[qc]` (off is
/// the default) and written as `"off"` in an override.
fn write(table: &mut Table, key: &str, value: Option<&ThresholdValue>, global: bool) {
    let raw = match value {
        None => None,
        Some(ThresholdValue::Optional(None)) if global => None,
        Some(v) => Some(to_value(v)),
    };
    let Some(mut new) = raw else {
        table.remove(key);
        return;
    };
    if let Some(old) = table.get(key).and_then(Item::as_value) {
        *new.decor_mut() = old.decor().clone();
    }
    // An existing key keeps its place; a new one goes after the table's last key.
    table.insert(key, Item::Value(new));
}

fn to_value(v: &ThresholdValue) -> Value {
    match v {
        ThresholdValue::Number(x) | ThresholdValue::Optional(Some(x)) => Value::from(*x),
        ThresholdValue::Optional(None) => Value::from(OFF),
        ThresholdValue::Flag(b) => Value::from(*b),
        ThresholdValue::Words(w) => Value::Array(w.iter().map(String::as_str).collect()),
    }
}

/// One key of a `[[source]]` table set (or removed, `None`), by its dotted path below it.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyEdit {
    pub path: Vec<String>,
    pub value: Option<toml::Value>,
}

impl KeyEdit {
    /// `camera.convention = "opengl"`, or `extrinsic.quat_xyzw` removed.
    pub fn display(&self) -> String {
        match &self.value {
            Some(v) => format!("{} = {v}", self.path.join(".")),
            None => format!("{} removed", self.path.join(".")),
        }
    }
}

/// The keys that differ between two configs of one source, leaf by leaf.
pub fn source_edits(
    before: &acego_loaders::config::SourceConfig,
    after: &acego_loaders::config::SourceConfig,
) -> Vec<KeyEdit> {
    let table = |c| toml::Value::try_from(c).ok().and_then(|v| v.as_table().cloned()).unwrap_or_default();
    let mut out = Vec::new();
    diff_tables(&table(before), &table(after), &mut Vec::new(), &mut out);
    out
}

fn diff_tables(a: &toml::Table, b: &toml::Table, at: &mut Vec<String>, out: &mut Vec<KeyEdit>) {
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    for key in keys {
        at.push(key.clone());
        match (a.get(key), b.get(key)) {
            (Some(toml::Value::Table(x)), Some(toml::Value::Table(y))) => diff_tables(x, y, at, out),
            (Some(x), Some(y)) if x == y => {}
            (_, Some(toml::Value::Table(y))) => diff_tables(&toml::Table::new(), y, at, out),
            (_, y) => out.push(KeyEdit { path: at.clone(), value: y.cloned() }),
        }
        at.pop();
    }
}

/// `text` with the edits made in the `[[source]]` named `name`, parsed back before it is
/// returned (as [`apply_edits`]).
pub fn apply_source_edits(text: &str, name: &str, edits: &[KeyEdit]) -> Result<String, SaveError> {
    let mut doc: DocumentMut =
        text.parse().map_err(|e: toml_edit::TomlError| SaveError::Parse(e.to_string()))?;
    let sources = doc
        .get_mut("source")
        .and_then(Item::as_array_of_tables_mut)
        .ok_or_else(|| SaveError::NotATable("source".into()))?;
    let source = sources
        .iter_mut()
        .find(|t| t.get("name").and_then(Item::as_str) == Some(name))
        .ok_or_else(|| SaveError::NotATable(format!("source `{name}`")))?;
    for edit in edits {
        let Some((key, parents)) = edit.path.split_last() else { continue };
        let parents: Vec<&str> = parents.iter().map(String::as_str).collect();
        let table = table_at(source, &parents)?;
        match &edit.value {
            None => {
                table.remove(key);
            }
            Some(v) => {
                let mut new: Value = v
                    .to_string()
                    .parse()
                    .map_err(|e: toml_edit::TomlError| SaveError::Roundtrip(e.to_string()))?;
                if let Some(old) = table.get(key).and_then(Item::as_value) {
                    *new.decor_mut() = old.decor().clone();
                }
                table.insert(key, Item::Value(new));
            }
        }
    }
    let out = doc.to_string();
    acego_loaders::config::MixtureConfig::parse("saved config", &out)
        .map_err(|e| SaveError::Roundtrip(e.to_string()))?;
    Ok(out)
}
