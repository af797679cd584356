//! A table's narrations (task texts), each stored once and found by text in constant time:
//! egocentric sources often narrate every clip differently, so a table can hold as many
//! narrations as episodes, and a search through them per row would make a scan quadratic.

use std::collections::HashMap;
use std::hash::{Hash, Hasher};

/// Narrations in first-seen order; a narration's id is its position.
#[derive(Clone, Default)]
pub struct Narrations {
    texts: Vec<String>,
    /// A text's hash → the id of the first text with that hash (a second text with the
    /// same hash, never seen in practice, is found by a search).
    by_hash: HashMap<u64, u32>,
}

fn hash_of(text: &str) -> u64 {
    let mut h = std::hash::DefaultHasher::new();
    text.hash(&mut h);
    h.finish()
}

impl Narrations {
    /// The id of `text`, added when new.
    pub fn id(&mut self, text: &str) -> u32 {
        let next = self.texts.len() as u32;
        let slot = *self.by_hash.entry(hash_of(text)).or_insert(next);
        let found = if slot == next {
            None
        } else if self.texts[slot as usize] == text {
            Some(slot)
        } else {
            self.texts.iter().position(|t| t == text).map(|i| i as u32)
        };
        found.unwrap_or_else(|| {
            self.texts.push(text.to_owned());
            next
        })
    }
}

impl std::ops::Deref for Narrations {
    type Target = [String];
    fn deref(&self) -> &[String] {
        &self.texts
    }
}

impl From<Vec<String>> for Narrations {
    /// The texts as given, ids their positions (a repeated text keeps the first id for lookups).
    fn from(texts: Vec<String>) -> Self {
        let mut by_hash = HashMap::with_capacity(texts.len());
        for (i, t) in texts.iter().enumerate() {
            by_hash.entry(hash_of(t)).or_insert(i as u32);
        }
        Self { texts, by_hash }
    }
}

impl PartialEq for Narrations {
    fn eq(&self, other: &Self) -> bool {
        self.texts == other.texts
    }
}

impl std::fmt::Debug for Narrations {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.texts.fmt(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_text_keeps_its_first_id() {
        let mut n = Narrations::default();
        assert_eq!([n.id("pick"), n.id("fold"), n.id("pick"), n.id(""), n.id("fold")], [0, 1, 0, 2, 1]);
        assert_eq!(&*n, ["pick", "fold", ""]);
        let mut m = Narrations::from(vec!["a".into(), "b".into(), "a".into()]);
        assert_eq!([m.id("a"), m.id("b"), m.id("c")], [0, 1, 3]);
    }

    #[test]
    fn texts_that_share_a_hash_get_ids_of_their_own() {
        let mut n = Narrations::from(vec!["a".into()]);
        // As if "b" hashed like "a": its slot names a text that is not it.
        n.by_hash.insert(hash_of("b"), 0);
        assert_eq!([n.id("b"), n.id("b"), n.id("a")], [1, 1, 0]);
        assert_eq!(&*n, ["a", "b"]);
    }
}
