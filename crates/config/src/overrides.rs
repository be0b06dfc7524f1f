//! `--set KEY=VALUE`: one TOML value overridden by its dotted path.
//!
//! ```
//! let text = "[controller.pd]\nkd = 500.0\n";
//! let kv = forcectl_config::overrides::parse("controller.pd.kd=300")?;
//! let out = forcectl_config::overrides::apply(text, &[kv])?;
//! assert!(out.contains("kd = 300"));
//! # Ok::<(), forcectl_config::ConfigError>(())
//! ```

use crate::error::ConfigError;

/// Parses `KEY=VALUE` (as given to `--set`).
pub fn parse(s: &str) -> Result<(String, String), ConfigError> {
    match s.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(ConfigError::new(format!(
            "--set {s}: expected KEY=VALUE with a dotted key, e.g. controller.pd.kd=300"
        ))),
    }
}

/// Applies `--set` overrides to a TOML text.
pub fn apply(text: &str, overrides: &[(String, String)]) -> Result<String, ConfigError> {
    if overrides.is_empty() {
        return Ok(text.to_string());
    }
    let mut doc: toml_edit::DocumentMut = text
        .parse()
        .map_err(|e: toml_edit::TomlError| ConfigError::new(format!("invalid TOML: {e}")))?;
    for (key, raw) in overrides {
        // A TOML value (number, bool, array, quoted string); anything else is a bare string.
        let value: toml_edit::Value = raw
            .parse()
            .unwrap_or_else(|_| toml_edit::Value::from(raw.as_str()));
        let parts: Vec<&str> = key.split('.').collect();
        let mut table = doc.as_table_mut() as &mut dyn toml_edit::TableLike;
        for (i, part) in parts.iter().enumerate() {
            if part.is_empty() {
                return Err(ConfigError::new(format!(
                    "--set {key}={raw}: empty key segment"
                )));
            }
            if i + 1 == parts.len() {
                table.insert(part, toml_edit::Item::Value(value.clone()));
                break;
            }
            if table.get(part).is_none() {
                table.insert(part, toml_edit::Item::Table(toml_edit::Table::new()));
            }
            let next = table.get_mut(part).and_then(|it| it.as_table_like_mut());
            table = match next {
                Some(t) => t,
                None => {
                    return Err(ConfigError::new(format!(
                        "--set {key}={raw}: `{}` is not a table",
                        parts[..=i].join(".")
                    )))
                }
            };
        }
    }
    Ok(doc.to_string())
}
