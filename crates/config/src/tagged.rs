//! TOML tables that choose their kind by a tag key, deserialised with the
//! places of their errors intact.
//!
//! An experiment writes a controller as one table with a tag,
//!
//! ```toml
//! [controller]
//! kind = "icft"
//! force_axis = "x"
//! surface_estimate = 0.5
//! ```
//!
//! which reads best as a serde enum with one struct per kind. Serde's
//! internally tagged enums buffer the table before they look at the tag, and
//! the `toml` crate then places every error inside it at the table's header:
//! an unknown or misspelt key would be reported a dozen lines above where it
//! is. This module rewrites each tagged table, before serde sees it, into the
//! externally tagged form (`{ icft = { force_axis = "x", ... } }`), which
//! serde reads without buffering: every value keeps its own place, an
//! unknown key is reported at the key, an unknown kind at the tag's value.
//!
//! A [`Rule`] says where a tagged table is, what its tag is called, what
//! kind it is when the tag is missing, and which keys stay beside the kind
//! (shared by every kind; the kind then goes under a key of its own).

use std::borrow::Cow;
use std::ops::Range;
use std::path::PathBuf;

use serde::de::DeserializeOwned;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use crate::error::{toml_error, ConfigError};

/// Where a tagged table is and how it is read.
#[derive(Debug, Clone, Copy)]
pub struct Rule {
    /// Dotted path of the table from the document root; a segment ending in
    /// `[]` is an array whose elements are each a tagged table
    /// (`"faults[]"`). Paths that are absent, or hold a value that is not a
    /// table, are left alone (serde then reports what it expected).
    pub path: &'static str,
    /// The tag key (`"kind"`).
    pub tag: &'static str,
    /// Keys every kind shares: they stay in the table, and the kind goes
    /// under [`wrap`](Self::wrap).
    pub shared: &'static [&'static str],
    /// With shared keys, the key the kind goes under (`"law"`): the table
    /// becomes `{ <shared keys>, law = { <kind> = { <the rest> } } }`.
    pub wrap: &'static str,
    /// What the kind is when the tag is missing.
    pub missing: Missing,
}

impl Rule {
    /// A table at `path` whose kind is its `tag` key, required.
    pub const fn new(path: &'static str, tag: &'static str) -> Self {
        Self {
            path,
            tag,
            shared: &[],
            wrap: "",
            missing: Missing::Required,
        }
    }

    /// The kind when the tag is missing.
    pub const fn or(mut self, kind: &'static str) -> Self {
        self.missing = Missing::Default(kind);
        self
    }

    /// The kind when the table is empty (a table with keys but no tag
    /// needs the tag: its keys say it is not the default).
    pub const fn or_if_empty(mut self, kind: &'static str) -> Self {
        self.missing = Missing::DefaultIfEmpty(kind);
        self
    }

    /// The kind when the tag is missing, inferred from the other keys.
    pub const fn infer(mut self, f: fn(&Keys<'_, '_>) -> Option<&'static str>) -> Self {
        self.missing = Missing::Infer(f);
        self
    }

    /// Keys shared by every kind, which stay beside the kind; the kind goes
    /// under `wrap`.
    pub const fn shared(mut self, keys: &'static [&'static str], wrap: &'static str) -> Self {
        self.shared = keys;
        self.wrap = wrap;
        self
    }
}

/// The kind of a table without its tag.
#[derive(Debug, Clone, Copy)]
pub enum Missing {
    /// The tag is required.
    Required,
    /// This kind.
    Default(&'static str),
    /// This kind when the table is empty; else required.
    DefaultIfEmpty(&'static str),
    /// Inferred from the other keys (`None`: required after all).
    Infer(fn(&Keys<'_, '_>) -> Option<&'static str>),
}

/// The keys of a table whose tag is missing, for [`Missing::Infer`].
pub struct Keys<'a, 'i> {
    table: &'a DeTable<'i>,
}

impl Keys<'_, '_> {
    /// The table has `key`.
    pub fn has(&self, key: &str) -> bool {
        self.table.contains_key(key)
    }

    /// The string value of `key`, if it is a string.
    pub fn string(&self, key: &str) -> Option<&str> {
        match self.table.get(key).map(Spanned::get_ref) {
            Some(DeValue::String(s)) => Some(s),
            _ => None,
        }
    }
}

/// Marks the kind of a table whose tag was missing, so that serde's
/// "unknown variant" error can be told apart and reworded.
const MISSING: char = '\u{1}';

/// Deserialises `text` (read from `file`, for messages) into `T`, with the
/// tagged tables of `rules` rewritten first (see the module docs). Rules
/// apply in order: give a table inside a tagged table before its parent.
pub fn from_str<T: DeserializeOwned>(
    text: &str,
    file: Option<PathBuf>,
    rules: &[Rule],
) -> Result<T, ConfigError> {
    let mut root = DeTable::parse(text).map_err(|e| toml_error(text, file.clone(), &e))?;
    for rule in rules {
        let segments: Vec<&str> = rule.path.split('.').collect();
        let span = root.span();
        let mut value = Spanned::new(span.clone(), DeValue::Table(std::mem::take(root.get_mut())));
        let result = visit(&mut value, &segments, rule);
        if let DeValue::Table(t) = value.into_inner() {
            root = Spanned::new(span, t);
        }
        result.map_err(|(at, message)| ConfigError::at(text, file.clone(), at, message))?;
    }
    T::deserialize(toml::de::Deserializer::from(root)).map_err(|e| {
        let mut err = toml_error(text, file.clone(), &e);
        err.message = reword_missing(&err.message);
        err
    })
}

/// "unknown variant `\u{1}kind`, expected `a` or `b`" → "missing `kind`: expected `a` or `b`".
fn reword_missing(message: &str) -> String {
    let Some(start) = message.find(MISSING) else {
        return message.to_string();
    };
    let tag = &message[start + MISSING.len_utf8()..];
    let tag = tag.split('`').next().unwrap_or(tag);
    match message.split_once(", expected ") {
        Some((_, expected)) => format!("missing `{tag}`: expected {expected}"),
        None => format!("missing `{tag}`"),
    }
}

type Failure = (usize, String);

fn visit(value: &mut Spanned<DeValue<'_>>, segments: &[&str], rule: &Rule) -> Result<(), Failure> {
    let Some((first, rest)) = segments.split_first() else {
        return retag(value, rule);
    };
    let (name, each) = match first.strip_suffix("[]") {
        Some(n) => (n, true),
        None => (*first, false),
    };
    let DeValue::Table(table) = value.get_mut() else {
        return Ok(());
    };
    let Some(child) = table.get_mut(name) else {
        return Ok(());
    };
    if !each {
        return visit(child, rest, rule);
    }
    if let DeValue::Array(items) = child.get_mut() {
        for item in items.iter_mut() {
            visit(item, rest, rule)?;
        }
    }
    Ok(())
}

fn retag(value: &mut Spanned<DeValue<'_>>, rule: &Rule) -> Result<(), Failure> {
    let span: Range<usize> = value.span();
    let DeValue::Table(table) = value.get_mut() else {
        return Ok(());
    };
    let (kind, kind_span): (String, Range<usize>) = match table.remove_entry(rule.tag) {
        Some((key, v)) => match v.get_ref() {
            DeValue::String(s) => (s.to_string(), v.span()),
            _ => {
                return Err((
                    key.span().start,
                    format!("`{}` must be a string naming the kind", rule.tag),
                ))
            }
        },
        None => {
            let inferred = match rule.missing {
                Missing::Required => None,
                Missing::Default(k) => Some(k),
                Missing::DefaultIfEmpty(k) => table.is_empty().then_some(k),
                Missing::Infer(f) => f(&Keys { table }),
            };
            match inferred {
                Some(k) => (k.to_string(), span.clone()),
                None => (format!("{MISSING}{}", rule.tag), span.clone()),
            }
        }
    };
    let mut kept = DeTable::new();
    let mut body = DeTable::new();
    for (k, v) in std::mem::take(table) {
        if rule.shared.contains(&k.get_ref().as_ref()) {
            kept.insert(k, v);
        } else {
            body.insert(k, v);
        }
    }
    let mut variant = DeTable::new();
    variant.insert(
        Spanned::new(kind_span, Cow::Owned(kind)),
        Spanned::new(span.clone(), DeValue::Table(body)),
    );
    if rule.wrap.is_empty() {
        *table = variant;
    } else {
        kept.insert(
            Spanned::new(span.clone(), Cow::Borrowed(rule.wrap)),
            Spanned::new(span, DeValue::Table(variant)),
        );
        *table = kept;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Doc {
        run: f64,
        controller: Controller,
        #[serde(default)]
        faults: Vec<Fault>,
        #[serde(default)]
        filter: Option<Filter>,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Controller {
        #[serde(default)]
        axis: Option<String>,
        law: Law,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(rename_all = "snake_case", deny_unknown_fields)]
    enum Law {
        Icft(Icft),
        Mpa { horizon: usize },
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Icft {
        gain: f64,
        #[serde(default)]
        imp: Option<Imp>,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Imp {
        mass: f64,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(rename_all = "snake_case", deny_unknown_fields)]
    enum Fault {
        Spike { start: f64 },
        Nan { start: f64 },
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(rename_all = "snake_case", deny_unknown_fields)]
    enum Filter {
        None,
        FirstOrder { cutoff: f64 },
    }

    const RULES: &[Rule] = &[
        Rule::new("controller", "kind").shared(&["axis"], "law"),
        Rule::new("faults[]", "kind"),
        Rule::new("filter", "kind").or_if_empty("none"),
    ];

    fn load(text: &str) -> Result<Doc, String> {
        from_str::<Doc>(text, Some("e.toml".into()), RULES).map_err(|e| e.to_string())
    }

    #[test]
    fn reads_the_tagged_forms() {
        let d = load(
            "run = 1\n[controller]\nkind = \"icft\"\naxis = \"x\"\ngain = 2\n[controller.imp]\nmass = 3\n\
             [[faults]]\nkind = \"nan\"\nstart = 1\n[[faults]]\nkind = \"spike\"\nstart = 2\n\
             [filter]\nkind = \"first_order\"\ncutoff = 5\n",
        )
        .unwrap();
        assert_eq!(d.controller.axis.as_deref(), Some("x"));
        assert_eq!(
            d.controller.law,
            Law::Icft(Icft {
                gain: 2.0,
                imp: Some(Imp { mass: 3.0 })
            })
        );
        assert_eq!(
            d.faults,
            vec![Fault::Nan { start: 1.0 }, Fault::Spike { start: 2.0 }]
        );
        assert_eq!(d.filter, Some(Filter::FirstOrder { cutoff: 5.0 }));
        // a missing tag with a default, and a unit kind
        let d = load("run = 1\nfilter = {}\n[controller]\nkind = \"mpa\"\nhorizon = 2\n").unwrap();
        assert_eq!(d.filter, Some(Filter::None));
        assert_eq!(d.controller.law, Law::Mpa { horizon: 2 });
    }

    #[test]
    fn errors_keep_their_places() {
        // an unknown key inside a kind: at the key, not at the table header
        let e = load("run = 1\n[controller]\nkind = \"icft\"\ngain = 2\nbogus = 3\n").unwrap_err();
        assert!(e.starts_with("e.toml:5:1: unknown field `bogus`"), "{e}");
        // a bad value inside a nested table of a kind
        let e = load("run = 1\n[controller]\nkind = \"icft\"\ngain = 2\n[controller.imp]\nmass = \"heavy\"\n")
            .unwrap_err();
        assert!(
            e.starts_with("e.toml:6:8: invalid type: string \"heavy\""),
            "{e}"
        );
        // an unknown kind: at the tag's value
        let e = load("run = 1\n[controller]\nkind = \"nope\"\ngain = 1\n").unwrap_err();
        assert!(e.starts_with("e.toml:3:8: unknown variant `nope`"), "{e}");
        // a missing tag, in an array element
        let e = load("run = 1\n[controller]\nkind = \"mpa\"\nhorizon = 2\n[[faults]]\nstart = 1\n")
            .unwrap_err();
        assert!(
            e.contains("missing `kind`: expected `spike` or `nan`"),
            "{e}"
        );
        // a default kind only for an empty table: keys of another kind need the tag
        let e =
            load("run = 1\nfilter = { cutoff = 5 }\n[controller]\nkind = \"mpa\"\nhorizon = 2\n")
                .unwrap_err();
        assert!(
            e.contains("missing `kind`: expected `none` or `first_order`"),
            "{e}"
        );
        // a tag that is not a string
        let e = load("run = 1\n[controller]\nkind = 3\n").unwrap_err();
        assert!(e.starts_with("e.toml:3:1: `kind` must be a string"), "{e}");
        // plain TOML errors are placed as before
        let e = load("run = \n").unwrap_err();
        assert!(e.starts_with("e.toml:1:"), "{e}");
    }
}
