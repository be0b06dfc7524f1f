//! Finds the place of a dotted key path (`controller.impedance.stiffness[1]`)
//! in a TOML text, for validation errors that arise after deserialisation.

use std::path::PathBuf;

use toml_edit::{Document, Item, Table, Value};

use crate::error::ConfigError;

/// One step of a key path.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

fn parse_path(path: &str) -> Vec<Step<'_>> {
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !key.is_empty() {
            steps.push(Step::Key(key));
        }
        while let Some(stripped) = rest.strip_prefix('[') {
            match stripped.find(']') {
                Some(end) => {
                    if let Ok(i) = stripped[..end].parse() {
                        steps.push(Step::Index(i));
                    }
                    rest = &stripped[end + 1..];
                }
                None => break,
            }
        }
    }
    steps
}

/// Locates key paths in one TOML text.
pub struct Locator<'a> {
    text: &'a str,
    file: Option<PathBuf>,
    doc: Option<Document<&'a str>>,
}

impl<'a> Locator<'a> {
    /// A locator over `text` (read from `file`, if any).
    pub fn new(text: &'a str, file: Option<PathBuf>) -> Self {
        Self {
            text,
            file,
            doc: Document::parse(text).ok(),
        }
    }

    /// The file name used in messages.
    pub fn file(&self) -> Option<&PathBuf> {
        self.file.as_ref()
    }

    /// Byte range of the value at `path`, or of its nearest existing parent.
    pub fn span(&self, path: &str) -> Option<std::ops::Range<usize>> {
        self.find(path).map(|(span, _)| span)
    }

    /// The text has a value at exactly `path` (not just a parent of it).
    pub fn has(&self, path: &str) -> bool {
        self.find(path).is_some_and(|(_, exact)| exact)
    }

    /// The span of `path` or its nearest parent, and whether it was `path` itself.
    fn find(&self, path: &str) -> Option<(std::ops::Range<usize>, bool)> {
        enum Node<'d> {
            Item(&'d Item),
            Table(&'d Table),
            Value(&'d Value),
        }
        let doc = self.doc.as_ref()?;
        let mut node = Node::Table(doc.as_table());
        let mut best = None;
        for step in parse_path(path) {
            let next = match (&node, step) {
                (Node::Table(t), Step::Key(k)) => t.get(k).map(Node::Item),
                (Node::Item(Item::Table(t)), Step::Key(k)) => t.get(k).map(Node::Item),
                (Node::Item(Item::ArrayOfTables(a)), Step::Index(i)) => a.get(i).map(Node::Table),
                (Node::Item(Item::Value(v)), step) | (&Node::Value(v), step) => match (v, step) {
                    (Value::Array(a), Step::Index(i)) => a.get(i).map(Node::Value),
                    (Value::InlineTable(t), Step::Key(k)) => t.get(k).map(Node::Value),
                    _ => None,
                },
                _ => None,
            };
            let Some(n) = next else {
                return best.map(|b| (b, false));
            };
            let span = match &n {
                Node::Item(i) => i.span(),
                Node::Table(t) => t.span(),
                Node::Value(v) => v.span(),
            };
            best = span.or(best);
            node = n;
        }
        best.map(|b| (b, true))
    }

    /// A [`ConfigError`] at `path` (`"{path}: {message}"`), placed in the
    /// file when the path is found.
    pub fn error(&self, path: &str, message: impl std::fmt::Display) -> ConfigError {
        let msg = format!("`{path}`: {message}");
        match self.span(path) {
            Some(span) => ConfigError::at(self.text, self.file.clone(), span.start, msg),
            None => ConfigError {
                place: None,
                file: self.file.clone(),
                message: msg,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nested_values() {
        let text = "[run]\nduration = 3\n[c.imp]\nk = [1, -2]\nt = { a = 5 }\n[[s]]\nx = 1\n[[s]]\nx = 2\n";
        let l = Locator::new(text, Some("e.toml".into()));
        let e = l.error("c.imp.k[1]", "must not be negative");
        assert_eq!(
            e.to_string(),
            "e.toml:4:9: `c.imp.k[1]`: must not be negative"
        );
        assert_eq!(l.error("run.duration", "x").place.unwrap().line, 2);
        assert_eq!(l.error("c.imp.t.a", "x").place.unwrap().column, 11);
        assert_eq!(l.error("s[1].x", "x").place.unwrap().line, 9);
        assert!(l.has("c.imp.k[1]") && !l.has("c.imp.k[2]") && !l.has("run.duration[0]"));
    }
}
