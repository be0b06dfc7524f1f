//! Rules as text: `if e is N and de is not ZE then u is NM and v is PS with 0.5`.
//!
//! One connective per rule (`and` or `or`, as MATLAB's rules have), each
//! input at most once, `is not` for a negated antecedent (`1 − μ`, as MATLAB's
//! negative indices and fuzzylite's `not` hedge), consequents joined by `and`,
//! an optional weight in `[0, 1]`. Keywords are case-insensitive, names are
//! not. Parentheses and hedges other than `not` are rejected with their place.

use forcectl_core::fuzzy::{Antecedent, Connective, Rule};

use super::spec::Names;

/// A rule that does not parse: the byte offset in the text and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RuleError {
    /// Byte offset of the offending token in the rule text.
    pub offset: usize,
    /// What is wrong.
    pub message: String,
}

fn err<T>(offset: usize, message: impl Into<String>) -> Result<T, RuleError> {
    Err(RuleError {
        offset,
        message: message.into(),
    })
}

const HEDGES: [&str; 6] = ["very", "somewhat", "seldom", "extremely", "any", "slightly"];

fn tokens(text: &str) -> Result<Vec<(usize, &str)>, RuleError> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, ch) in text.char_indices() {
        if ch == '(' || ch == ')' {
            return err(
                i,
                "parentheses are not supported: a rule has one connective (all `and` or all `or`)",
            );
        }
        if ch.is_whitespace() {
            if let Some(s) = start.take() {
                out.push((s, &text[s..i]));
            }
        } else if start.is_none() {
            start = Some(i);
        }
    }
    if let Some(s) = start {
        out.push((s, &text[s..]));
    }
    Ok(out)
}

fn kw(tok: &str, word: &str) -> bool {
    tok.eq_ignore_ascii_case(word)
}

/// Parses one rule against `names`.
pub fn parse_rule(text: &str, names: &Names) -> Result<Rule<f64, 4, 2>, RuleError> {
    let toks = tokens(text)?;
    let end = text.len();
    let mut pos = 0;
    let next = |pos: &mut usize| -> (usize, &str) {
        let t = toks.get(*pos).copied().unwrap_or((end, ""));
        *pos += 1;
        t
    };
    let (o, t) = next(&mut pos);
    if !kw(t, "if") {
        return err(o, format!("a rule starts with `if`, found `{t}`"));
    }
    let mut antecedents: Vec<(usize, Antecedent)> = Vec::new();
    let mut connective: Option<Connective> = None;
    loop {
        let (vo, var) = next(&mut pos);
        if var.is_empty() {
            return err(vo, "expected an input name after `if`/`and`/`or`");
        }
        let Some(i) = names.input(var) else {
            let hint = if names.output(var).is_some() {
                " (it is an output: outputs go after `then`)"
            } else {
                ""
            };
            return err(
                vo,
                format!(
                    "unknown input `{var}`{hint}; inputs are {}",
                    names.inputs.join(", ")
                ),
            );
        };
        if antecedents.iter().any(|(k, _)| *k == i) {
            return err(
                vo,
                format!("input `{var}` appears twice in one rule; not supported"),
            );
        }
        let (io, is) = next(&mut pos);
        if !kw(is, "is") {
            return err(io, format!("expected `is` after `{var}`, found `{is}`"));
        }
        let (mut so, mut set) = next(&mut pos);
        let mut negated = false;
        if kw(set, "not") {
            negated = true;
            (so, set) = next(&mut pos);
        }
        if HEDGES.iter().any(|h| kw(set, h)) && !names.input_sets[i].iter().any(|s| s == set) {
            return err(so, format!("hedge `{set}` is not supported (only `not`)"));
        }
        let Some(s) = names.input_sets[i].iter().position(|n| n == set) else {
            return err(
                so,
                format!(
                    "input `{var}` has no set `{set}`; its sets are {}",
                    names.input_sets[i].join(", ")
                ),
            );
        };
        let s = u8::try_from(s).unwrap_or(u8::MAX);
        antecedents.push((
            i,
            if negated {
                Antecedent::IsNot(s)
            } else {
                Antecedent::Is(s)
            },
        ));
        let (co, conn) = next(&mut pos);
        let c = if kw(conn, "and") {
            Connective::And
        } else if kw(conn, "or") {
            Connective::Or
        } else if kw(conn, "then") {
            break;
        } else {
            return err(
                co,
                format!("expected `and`, `or` or `then`, found `{conn}`"),
            );
        };
        match connective {
            Some(prev) if prev != c => {
                return err(
                    co,
                    "`and` and `or` mixed in one rule: not supported, split it into several rules",
                )
            }
            _ => connective = Some(c),
        }
    }
    let mut consequents: Vec<(usize, usize)> = Vec::new();
    let mut weight = 1.0;
    loop {
        let (vo, var) = next(&mut pos);
        if var.is_empty() {
            return err(vo, "expected an output name after `then`/`and`");
        }
        let Some(o) = names.output(var) else {
            return err(
                vo,
                format!(
                    "unknown output `{var}`; outputs are {}",
                    names.outputs.join(", ")
                ),
            );
        };
        if consequents.iter().any(|(k, _)| *k == o) {
            return err(vo, format!("output `{var}` appears twice in one rule"));
        }
        let (io, is) = next(&mut pos);
        if !kw(is, "is") {
            return err(io, format!("expected `is` after `{var}`, found `{is}`"));
        }
        let (so, set) = next(&mut pos);
        if kw(set, "not") || HEDGES.iter().any(|h| kw(set, h)) {
            return err(so, format!("`{set}` is not supported in a consequent"));
        }
        let Some(s) = names.output_sets[o].iter().position(|n| n == set) else {
            return err(
                so,
                format!(
                    "output `{var}` has no set `{set}`; its sets are {}",
                    names.output_sets[o].join(", ")
                ),
            );
        };
        consequents.push((o, s));
        let (ko, k) = next(&mut pos);
        if k.is_empty() {
            break;
        } else if kw(k, "and") {
            continue;
        } else if kw(k, "with") {
            let (wo, w) = next(&mut pos);
            match w.parse::<f64>() {
                Ok(v) if (0.0..=1.0).contains(&v) => weight = v,
                _ => {
                    return err(
                        wo,
                        format!("the weight after `with` must be a number in [0, 1], found `{w}`"),
                    )
                }
            }
            let (eo, e) = next(&mut pos);
            if !e.is_empty() {
                return err(eo, format!("unexpected `{e}` after the weight"));
            }
            break;
        } else {
            return err(
                ko,
                format!("expected `and`, `with` or the end of the rule, found `{k}`"),
            );
        }
    }
    let mut rule = Rule::new(connective.unwrap_or_default(), weight).map_err(|e| RuleError {
        offset: 0,
        message: e.to_string(),
    })?;
    let fail = |e: forcectl_core::fuzzy::FuzzyError| RuleError {
        offset: 0,
        message: format!("{e} (the capacity is 4 inputs, 2 outputs)"),
    };
    for (i, a) in antecedents {
        rule = rule.with_antecedent(i, a).map_err(fail)?;
    }
    for (o, s) in consequents {
        rule = rule.then(o, s).map_err(fail)?;
    }
    Ok(rule)
}

/// The text of a core rule, with `names`.
pub fn rule_text(rule: &Rule<f64, 4, 2>, names: &Names) -> String {
    let conn = match rule.connective() {
        Connective::And => " and ",
        Connective::Or => " or ",
    };
    let ante: Vec<String> = rule
        .antecedents()
        .iter()
        .enumerate()
        .filter_map(|(i, a)| {
            let (s, not) = match *a {
                Antecedent::Any => return None,
                Antecedent::Is(s) => (s, ""),
                Antecedent::IsNot(s) => (s, "not "),
            };
            let set = names.input_sets.get(i)?.get(s as usize)?;
            Some(format!("{} is {not}{set}", names.inputs.get(i)?))
        })
        .collect();
    let cons: Vec<String> = rule
        .consequents()
        .iter()
        .enumerate()
        .filter_map(|(o, c)| {
            let set = names.output_sets.get(o)?.get((*c)? as usize)?;
            Some(format!("{} is {set}", names.outputs.get(o)?))
        })
        .collect();
    let mut text = format!("if {} then {}", ante.join(conn), cons.join(" and "));
    if rule.weight() != 1.0 {
        text.push_str(&format!(" with {}", rule.weight()));
    }
    text
}

/// The text of a MATLAB-style rule given by 1-based set indices (0 = none,
/// negative = not) over named variables.
pub(crate) fn rule_text_from_indices(
    ante: &[i64],
    cons: &[i64],
    connection: i32,
    weight: f64,
    inputs: &[super::spec::InputSpec],
    outputs: &[super::spec::OutputSpec],
) -> Result<String, String> {
    let conn = match connection {
        1 => " and ",
        2 => " or ",
        c => {
            return Err(format!(
                "rule connection must be 1 (and) or 2 (or), got {c}"
            ))
        }
    };
    let mut a = Vec::new();
    for (i, &k) in ante.iter().enumerate() {
        if k == 0 {
            continue;
        }
        let v = &inputs[i];
        let set = v.sets.get(k.unsigned_abs() as usize - 1).ok_or(format!(
            "input `{}` has no MF number {}",
            v.name,
            k.abs()
        ))?;
        let not = if k < 0 { "not " } else { "" };
        a.push(format!("{} is {not}{}", v.name, set.name));
    }
    let mut c = Vec::new();
    for (o, &k) in cons.iter().enumerate() {
        if k == 0 {
            continue;
        }
        let v = &outputs[o];
        if k < 0 {
            return Err(format!(
                "a negated consequent on `{}` is not supported",
                v.name
            ));
        }
        let set = v
            .sets
            .get(k as usize - 1)
            .ok_or(format!("output `{}` has no MF number {k}", v.name))?;
        c.push(format!("{} is {}", v.name, set.name));
    }
    if a.is_empty() || c.is_empty() {
        return Err("a rule needs at least one antecedent and one consequent".into());
    }
    let mut text = format!("if {} then {}", a.join(conn), c.join(" and "));
    if weight != 1.0 {
        text.push_str(&format!(" with {weight}"));
    }
    Ok(text)
}
