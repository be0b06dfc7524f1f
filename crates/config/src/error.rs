//! Errors of invalid input, placed in their file.

use std::fmt;
use std::path::PathBuf;

/// Where in a TOML text something is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Place {
    /// The file, or `None` for text given directly (`run_toml`).
    pub file: Option<PathBuf>,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in characters).
    pub column: usize,
}

/// An invalid experiment: bad TOML, an unknown key, a bad value, a missing
/// or unreadable file. The CLI maps it to exit code 2.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConfigError {
    /// Where the error is, when it has a place in a file.
    pub place: Option<Place>,
    /// The file the error concerns when it has no line (e.g. not found).
    pub file: Option<PathBuf>,
    /// What is wrong.
    pub message: String,
}

impl ConfigError {
    /// An error without a place.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            place: None,
            file: None,
            message: message.into(),
        }
    }

    /// An error at byte `offset` of `text`.
    pub fn at(
        text: &str,
        file: Option<PathBuf>,
        offset: usize,
        message: impl Into<String>,
    ) -> Self {
        let (line, column) = line_column(text, offset);
        Self {
            place: Some(Place {
                file: file.clone(),
                line,
                column,
            }),
            file,
            message: message.into(),
        }
    }
}

/// 1-based line and column of byte `offset` in `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..floor_char_boundary(text, offset)];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// Byte offset of 1-based `line` and `column` (in characters) in `text`:
/// the inverse of [`line_column`].
pub fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let mut off = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return off
                + l.char_indices()
                    .nth(column.saturating_sub(1))
                    .map_or(l.len(), |(b, _)| b);
        }
        off += l.len();
    }
    off
}

/// A serde error from the `toml` crate, placed in `text` (read from `file`).
pub fn toml_error(text: &str, file: Option<PathBuf>, e: &toml::de::Error) -> ConfigError {
    let message = readable(e.message().trim());
    match e.span() {
        Some(span) => ConfigError::at(text, file, span.start, message),
        None => ConfigError {
            place: None,
            file,
            message,
        },
    }
}

/// serde's words for a user: `expected struct RunSpec` names a Rust type the
/// user never wrote; a TOML user wrote (or should write) a table.
fn readable(message: &str) -> String {
    match message.find("expected struct ") {
        Some(i) => {
            let rest = &message[i + "expected struct ".len()..];
            let end = rest
                .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                .unwrap_or(rest.len());
            format!("{}expected a table{}", &message[..i], &rest[end..])
        }
        None => message.to_string(),
    }
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.place {
            Some(p) => {
                let file = p
                    .file
                    .as_ref()
                    .map_or_else(|| "<experiment>".to_string(), |f| f.display().to_string());
                write!(f, "{}:{}:{}: {}", file, p.line, p.column, self.message)
            }
            None => match &self.file {
                Some(file) => write!(f, "{}: {}", file.display(), self.message),
                None => write!(f, "{}", self.message),
            },
        }
    }
}

impl std::error::Error for ConfigError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_and_back() {
        let t = "a = 1\nbé = 2\n";
        assert_eq!(line_column(t, 0), (1, 1));
        assert_eq!(line_column(t, 6), (2, 1));
        // the byte after 'é' (2 bytes) is column 3
        assert_eq!(line_column(t, 9), (2, 3));
        assert_eq!(offset_of(t, 2, 3), 9);
        assert_eq!(offset_of(t, 1, 1), 0);
    }
}
