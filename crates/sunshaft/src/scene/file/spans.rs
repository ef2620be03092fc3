//! Where each key of a scene file is written: dotted key → line and column, so that an error
//! about a key points at it (`scene.toml:7:1: camera.widht: unknown key`).
//!
//! The scene is walked as a plain [`toml::Table`] (which keeps no positions); this module
//! parses the same text once more with the toml crate's span-keeping [`DeTable`] and records
//! the position of every key, including tables (`[camera]` points at its header) and the
//! tables of arrays (`camera.keys[0].frame`).

use crate::error::Location;
use std::collections::HashMap;
use toml::de::{DeTable, DeValue};

/// The positions of the keys of one scene file.
#[derive(Debug, Default)]
pub(super) struct Spans {
    keys: HashMap<String, Location>,
}

impl Spans {
    /// The positions of every key in `text`; empty if `text` does not parse (its syntax
    /// error is reported on its own, with its position).
    pub(super) fn of(text: &str) -> Spans {
        let mut spans = Spans::default();
        if let Ok(root) = DeTable::parse(text) {
            let lines = LineIndex::new(text);
            spans.walk_table(root.get_ref(), "", &lines);
        }
        spans
    }

    /// Where `key` (dotted, as in errors) is written, if it is.
    pub(super) fn get(&self, key: &str) -> Option<Location> {
        self.keys.get(key).copied()
    }

    fn walk_table(&mut self, table: &DeTable<'_>, prefix: &str, lines: &LineIndex) {
        for (k, v) in table {
            let path = if prefix.is_empty() { k.get_ref().to_string() } else { format!("{prefix}.{}", k.get_ref()) };
            // The first time a key is seen is where it is defined (a table header comes
            // before its keys; a dotted key `a.b = 1` defines `a` at `a`).
            self.keys.entry(path.clone()).or_insert_with(|| lines.locate(k.span().start));
            self.walk_value(v.get_ref(), &path, lines);
        }
    }

    fn walk_value(&mut self, value: &DeValue<'_>, path: &str, lines: &LineIndex) {
        match value {
            DeValue::Table(t) => self.walk_table(t, path, lines),
            DeValue::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    let path = format!("{path}[{i}]");
                    self.keys.entry(path.clone()).or_insert_with(|| lines.locate(item.span().start));
                    self.walk_value(item.get_ref(), &path, lines);
                }
            }
            _ => {}
        }
    }
}

/// Byte offsets of line starts, to turn a byte offset into a line and column.
pub(super) struct LineIndex<'a> {
    text: &'a str,
    starts: Vec<usize>,
}

impl<'a> LineIndex<'a> {
    /// The line starts of `text`.
    pub(super) fn new(text: &'a str) -> Self {
        let starts = std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect();
        LineIndex { text, starts }
    }

    /// The line and column (both 1-based; the column counts characters) of byte `offset`.
    pub(super) fn locate(&self, offset: usize) -> Location {
        let offset = offset.min(self.text.len());
        let line = self.starts.partition_point(|&s| s <= offset).max(1);
        let start = self.starts[line - 1];
        let column = 1 + self.text.get(start..offset).map_or(offset - start, |s| s.chars().count());
        Location { line, column }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_tables_and_arrays_have_their_positions() {
        let text = "# c\n[camera]\nwidth = 3\n  height = 4\n\n[surface.ocean]\nresolution = 8\n\
                    [[camera.keys]]\nframe = 1\n[[camera.keys]]\nframe = 9\nsun.irradiance = 2\n";
        let s = Spans::of(text);
        let at = |k: &str| s.get(k).map(|l| (l.line, l.column));
        assert_eq!(at("camera"), Some((2, 2)));
        assert_eq!(at("camera.width"), Some((3, 1)));
        assert_eq!(at("camera.height"), Some((4, 3)));
        assert_eq!(at("surface"), Some((6, 2)));
        assert_eq!(at("surface.ocean.resolution"), Some((7, 1)));
        assert_eq!(at("camera.keys[0].frame"), Some((9, 1)));
        assert_eq!(at("camera.keys[1].frame"), Some((11, 1)));
        assert_eq!(at("camera.keys[1].sun.irradiance"), Some((12, 5)));
        assert_eq!(at("camera.depth"), None);
    }

    #[test]
    fn columns_count_characters_and_bad_text_has_no_spans() {
        let text = "[water]\n\"σ\" = 1\nior = 1.3 # é\n";
        let lines = LineIndex::new(text);
        let ior = text.find("ior").unwrap();
        assert_eq!(lines.locate(ior), Location { line: 3, column: 1 });
        assert_eq!(lines.locate(text.find("= 1\n").unwrap()).column, 5);
        assert!(Spans::of("[camera\nwidth = 3").get("camera.width").is_none());
        assert_eq!(lines.locate(10_000).line, 4);
    }
}
