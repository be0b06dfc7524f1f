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
        let value: toml_edit::Value = match raw.parse() {
            Ok(v) => v,
            // a number TOML cannot hold (1e400) is not a string either
            Err(_) if raw.parse::<f64>().is_ok_and(|x| !x.is_finite()) => {
                return Err(ConfigError::new(format!(
                    "--set {key}={raw}: `{raw}` is out of the range of a 64-bit number"
                )))
            }
            Err(_) => toml_edit::Value::from(raw.as_str()),
        };
        let parts: Vec<&str> = key.split('.').collect();
        let mut table = doc.as_table_mut() as &mut dyn toml_edit::TableLike;
        for (i, part) in parts.iter().enumerate() {
            if part.is_empty() {
                return Err(ConfigError::new(format!(
                    "--set {key}={raw}: empty key segment"
                )));
            }
            if i + 1 == parts.len() {
                match index(part) {
                    // `kd[0]=300`: one element of an array already there
                    Some((name, at)) => set_element(table, name, at, &value, key, raw)?,
                    None => {
                        table.insert(part, toml_edit::Item::Value(value.clone()));
                    }
                }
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

/// `name[i]` as `(name, i)`; `None` for a plain key.
fn index(part: &str) -> Option<(&str, &str)> {
    let (name, rest) = part.split_once('[')?;
    Some((name, rest.strip_suffix(']')?))
}

/// Sets element `at` of the array `name` of `table` (the last segment of
/// `KEY[i]=VALUE`): the array must exist and hold an element `i`.
fn set_element(
    table: &mut dyn toml_edit::TableLike,
    name: &str,
    at: &str,
    value: &toml_edit::Value,
    key: &str,
    raw: &str,
) -> Result<(), ConfigError> {
    let err = |m: String| ConfigError::new(format!("--set {key}={raw}: {m}"));
    let i: usize = at
        .parse()
        .map_err(|_| err(format!("`[{at}]` is not an index (0, 1, ...)")))?;
    let Some(item) = table.get_mut(name) else {
        return Err(err(format!(
            "`{name}` is not set, so it has no element {i}: set the whole array"
        )));
    };
    let Some(arr) = item.as_array_mut() else {
        return Err(err(format!("`{name}` is not an array")));
    };
    let n = arr.len();
    match arr.get_mut(i) {
        Some(slot) => {
            let decor = slot.decor().clone();
            *slot = value.clone();
            *slot.decor_mut() = decor;
            Ok(())
        }
        None => Err(err(format!("`{name}` has {n} element(s): no index {i}"))),
    }
}

/// For each line of `resolved` (the text after [`apply`]), the line of
/// `original` it is (1-based), or `None` for a line the overrides inserted or
/// changed: a longest common subsequence of the two texts' lines.
pub fn line_map(original: &str, resolved: &str) -> Vec<Option<usize>> {
    let a: Vec<&str> = original.lines().collect();
    let b: Vec<&str> = resolved.lines().collect();
    let (n, m) = (a.len(), b.len());
    // lcs[i][j]: the LCS length of a[i..] and b[j..]
    let mut lcs = vec![vec![0u32; m + 1]; n + 1];
    for i in (0..n).rev() {
        for j in (0..m).rev() {
            lcs[i][j] = if a[i] == b[j] {
                lcs[i + 1][j + 1] + 1
            } else {
                lcs[i + 1][j].max(lcs[i][j + 1])
            };
        }
    }
    let mut map = vec![None; m];
    let (mut i, mut j) = (0, 0);
    while i < n && j < m {
        if a[i] == b[j] {
            map[j] = Some(i + 1);
            i += 1;
            j += 1;
        } else if lcs[i + 1][j] >= lcs[i][j + 1] {
            i += 1;
        } else {
            j += 1;
        }
    }
    map
}

#[cfg(test)]
mod line_map_tests {
    use super::*;

    #[test]
    fn inserted_and_changed_lines_have_no_original() {
        let original = "[a]\nx = 1\n\n[b]\ny = 2\n";
        let resolved = apply(
            original,
            &[
                ("a.z".to_string(), "3".to_string()),
                ("b.y".to_string(), "5".to_string()),
            ],
        )
        .unwrap();
        let map = line_map(original, &resolved);
        let lines: Vec<&str> = resolved.lines().collect();
        for (k, l) in lines.iter().enumerate() {
            match map[k] {
                Some(o) => assert_eq!(original.lines().nth(o - 1), Some(*l)),
                None => assert!(l.contains("z = 3") || l.contains("y = 5"), "{l}"),
            }
        }
        assert!(map.iter().any(Option::is_none));
    }

    #[test]
    fn an_index_sets_one_element() {
        let text = "[pd]\nkd = [500.0, 500.0] # K_D\n";
        let out = apply(text, &[parse("pd.kd[1]=300.0").unwrap()]).unwrap();
        assert_eq!(out, "[pd]\nkd = [500.0, 300.0] # K_D\n");
        for (set, says) in [
            ("pd.kd[2]=1", "has 2 element(s): no index 2"),
            ("pd.kp[0]=1", "`kp` is not set"),
            ("pd.kd[x]=1", "is not an index"),
        ] {
            let e = apply(text, &[parse(set).unwrap()]).unwrap_err().to_string();
            assert!(e.contains(says), "{set}: {e}");
        }
        let e = apply("[pd]\nkd = 1.0\n", &[parse("pd.kd[0]=2").unwrap()]).unwrap_err();
        assert!(e.to_string().contains("not an array"), "{e}");
    }

    #[test]
    fn a_number_out_of_range_is_refused() {
        let e = apply(
            "[run]\nduration = 1.0\n",
            &[("run.duration".into(), "1e400".into())],
        )
        .unwrap_err();
        assert!(e.message.contains("out of the range"), "{}", e.message);
    }
}
