//! Rules of the fuzzylite engine as text: fuzzylite's rule grammar
//! (`if … then … [with w]`, hedges, `and` over `or`, parentheses) to postfix
//! tokens, and back.

use std::fmt::Write as _;

use forcectl_core::fuzzy::fl::{Conclusion, Hedge, LiteError, Rule, Token, Var, MAX_HEDGES};

use super::lite::{number, write_number, LiteNames};

fn lite_message(e: LiteError) -> String {
    e.to_string()
}

/// The shunting-yard of fuzzylite's `Function.infix_to_postfix` for rule
/// antecedents: `and` binds tighter than `or`, both left-associative.
fn postfix(tokens: &[(usize, &str)]) -> Result<Vec<(usize, String)>, (usize, String)> {
    let prec = |t: &str| match t {
        "and" => Some(2),
        "or" => Some(1),
        _ => None,
    };
    let mut out = Vec::new();
    let mut stack: Vec<(usize, &str)> = Vec::new();
    for &(at, t) in tokens {
        if t == "(" {
            stack.push((at, t));
        } else if t == ")" {
            loop {
                match stack.pop() {
                    Some((_, "(")) => break,
                    Some((a, op)) => out.push((a, op.to_string())),
                    None => return Err((at, "mismatched `)`".into())),
                }
            }
        } else if let Some(p) = prec(t) {
            while let Some(&(a, top)) = stack.last() {
                match prec(top) {
                    Some(q) if p <= q => {
                        out.push((a, top.to_string()));
                        stack.pop();
                    }
                    _ => break,
                }
            }
            stack.push((at, t));
        } else {
            out.push((at, t.to_string()));
        }
    }
    while let Some((a, t)) = stack.pop() {
        if t == "(" {
            return Err((a, "mismatched `(`".into()));
        }
        out.push((a, t.to_string()));
    }
    Ok(out)
}

/// Splits a rule text into tokens with their byte offsets, parentheses apart.
fn tokens(text: &str) -> Vec<(usize, &str)> {
    let mut v = Vec::new();
    let mut start: Option<usize> = None;
    for (i, ch) in text.char_indices() {
        if ch.is_whitespace() || ch == '(' || ch == ')' {
            if let Some(s) = start.take() {
                v.push((s, &text[s..i]));
            }
            if ch == '(' || ch == ')' {
                v.push((i, &text[i..i + 1]));
            }
        } else if start.is_none() {
            start = Some(i);
        }
    }
    if let Some(s) = start {
        v.push((s, &text[s..]));
    }
    v
}

/// Parses one rule (`if … then … [with w]`) against the names. Errors carry
/// the byte offset in `text`.
pub(crate) fn parse_rule(text: &str, names: &LiteNames) -> Result<Rule<f64, 4>, (usize, String)> {
    let text_nc = text.split('#').next().unwrap_or("");
    let toks = tokens(text_nc);
    let Some(&(_, "if")) = toks.first() else {
        return Err((
            toks.first().map_or(0, |t| t.0),
            "a rule starts with `if`".into(),
        ));
    };
    let then = toks
        .iter()
        .position(|t| t.1 == "then")
        .ok_or((text.len(), "the rule has no `then`".to_string()))?;
    // the weight follows the consequent: a `with` before `then` is a bad antecedent word
    let with = toks
        .iter()
        .skip(then + 1)
        .position(|t| t.1 == "with")
        .map(|p| p + then + 1);
    let ante = toks.get(1..then).unwrap_or_default();
    let cons_end = with.unwrap_or(toks.len());
    let cons = toks.get(then + 1..cons_end).unwrap_or_default();
    let mut weight = 1.0;
    if let Some(w) = with {
        let Some(&(at, s)) = toks.get(w + 1) else {
            return Err((text.len(), "`with` needs the rule weight".into()));
        };
        weight = number(s).ok_or((at, format!("malformed weight `{s}`")))?;
        if let Some(&(at, extra)) = toks.get(w + 2) {
            return Err((at, format!("unexpected `{extra}` after the weight")));
        }
    }
    if ante.is_empty() {
        return Err((toks[0].0, "the rule has no antecedent".into()));
    }
    if cons.is_empty() {
        return Err((toks[then].0, "the rule has no consequent".into()));
    }
    let mut rule = Rule::<f64, 4>::new(weight);
    let post = postfix(ante)?;
    // state machine over the postfix tokens (fuzzylite's Antecedent.load)
    let mut i = 0;
    let mut depth = 0usize;
    while i < post.len() {
        let (at, ref t) = post[i];
        if t == "and" || t == "or" {
            if depth < 2 {
                return Err((at, format!("`{t}` needs two propositions")));
            }
            depth -= 1;
            rule.push(if t == "and" { Token::And } else { Token::Or })
                .map_err(|e| (at, lite_message(e)))?;
            i += 1;
            continue;
        }
        let var = names.var(t).ok_or_else(|| {
            (
                at,
                format!(
                    "unknown variable `{t}` (inputs: {}; outputs: {})",
                    names.inputs.join(", "),
                    names.outputs.join(", ")
                ),
            )
        })?;
        i += 1;
        match post.get(i) {
            Some((_, s)) if s == "is" => i += 1,
            Some((a, s)) => return Err((*a, format!("expected `is` after `{t}`, found `{s}`"))),
            None => return Err((text.len(), format!("expected `is` after `{t}`"))),
        }
        let mut hedges = [Hedge::Not; MAX_HEDGES];
        let mut n = 0usize;
        let mut term = None;
        while let Some((a, s)) = post.get(i) {
            i += 1;
            if let Some(h) = Hedge::from_name(s) {
                let slot = hedges
                    .get_mut(n)
                    .ok_or((*a, format!("more than {MAX_HEDGES} hedges")))?;
                *slot = h;
                n += 1;
                if h == Hedge::Any {
                    break;
                }
                continue;
            }
            let terms = names.terms(var);
            let k = terms.iter().rposition(|x| x == s).ok_or_else(|| {
                (
                    *a,
                    format!(
                        "`{}` has no term `{s}` (it has {})",
                        names.var_name(var),
                        terms.join(", ")
                    ),
                )
            })?;
            term = Some(k);
            break;
        }
        let any = n > 0 && hedges[n - 1] == Hedge::Any;
        if term.is_none() && !any {
            return Err((at, format!("expected a hedge or term after `{t} is`")));
        }
        rule.push(Token::Is {
            var,
            term: term.unwrap_or(0) as u8,
            hedges,
            n_hedges: n as u8,
        })
        .map_err(|e| (at, lite_message(e)))?;
        depth += 1;
    }
    if depth != 1 {
        return Err((ante[0].0, "malformed antecedent".into()));
    }
    // consequent: out is [hedges] term [and out is term]…
    let mut j = 0;
    while j < cons.len() {
        let (at, t) = cons[j];
        let Some(Var::Output(o)) = names.var(t) else {
            return Err((
                at,
                format!(
                    "expected an output variable, found `{t}` (outputs: {})",
                    names.outputs.join(", ")
                ),
            ));
        };
        j += 1;
        match cons.get(j) {
            Some((_, "is")) => j += 1,
            Some((a, s)) => return Err((*a, format!("expected `is` after `{t}`, found `{s}`"))),
            None => return Err((text.len(), format!("expected `is` after `{t}`"))),
        }
        let mut hedges = [Hedge::Not; MAX_HEDGES];
        let mut n = 0usize;
        let mut term = None;
        while let Some(&(a, s)) = cons.get(j) {
            j += 1;
            if let Some(h) = Hedge::from_name(s) {
                if h == Hedge::Any {
                    return Err((a, "`any` has no place in a consequent".into()));
                }
                let slot = hedges
                    .get_mut(n)
                    .ok_or((a, format!("more than {MAX_HEDGES} hedges")))?;
                *slot = h;
                n += 1;
                continue;
            }
            let terms = names.terms(Var::Output(o));
            let k = terms.iter().rposition(|x| x == s).ok_or_else(|| {
                (
                    a,
                    format!("`{t}` has no term `{s}` (it has {})", terms.join(", ")),
                )
            })?;
            term = Some(k);
            break;
        }
        let Some(k) = term else {
            return Err((text.len(), format!("expected a term after `{t} is`")));
        };
        rule.conclude(Conclusion {
            output: o,
            term: k as u8,
            hedges,
            n_hedges: n as u8,
        })
        .map_err(|e| (at, lite_message(e)))?;
        match cons.get(j) {
            None => {}
            Some((_, "and")) => j += 1,
            Some((a, s)) => return Err((*a, format!("expected `and` or the end, found `{s}`"))),
        }
    }
    Ok(rule)
}

/// The text of a rule (infix, parentheses where needed, `with w` if w ≠ 1).
pub(crate) fn rule_text(rule: &Rule<f64, 4>, names: &LiteNames) -> String {
    let mut stack: Vec<(String, u8)> = Vec::new(); // (text, 0 prop / 1 or / 2 and)
    let prop = |var: Var, term: u8, hedges: &[Hedge]| {
        let mut s = format!("{} is", names.var_name(var));
        for h in hedges {
            s.push(' ');
            s.push_str(h.name());
        }
        if hedges.last() != Some(&Hedge::Any) {
            s.push(' ');
            s.push_str(
                names
                    .terms(var)
                    .get(term as usize)
                    .map_or("?", String::as_str),
            );
        }
        s
    };
    for t in rule.tokens() {
        match *t {
            Token::Is {
                var,
                term,
                hedges,
                n_hedges,
            } => stack.push((prop(var, term, &hedges[..n_hedges as usize]), 0)),
            Token::And | Token::Or => {
                let (b, bk) = stack.pop().unwrap_or_default();
                let (a, ak) = stack.pop().unwrap_or_default();
                let (op, k) = if *t == Token::And {
                    ("and", 2)
                } else {
                    ("or", 1)
                };
                // left-assoc: wrap the left side if it binds looser, the right if not tighter
                let a = if ak != 0 && ak < k {
                    format!("({a})")
                } else {
                    a
                };
                let b = if bk != 0 && bk <= k {
                    format!("({b})")
                } else {
                    b
                };
                stack.push((format!("{a} {op} {b}"), k));
            }
        }
    }
    let ante = stack.pop().map(|s| s.0).unwrap_or_default();
    let cons: Vec<String> = rule
        .conclusions()
        .iter()
        .map(|c| {
            let mut s = format!("{} is", names.var_name(Var::Output(c.output)));
            for h in &c.hedges[..c.n_hedges as usize] {
                s.push(' ');
                s.push_str(h.name());
            }
            s.push(' ');
            s.push_str(
                names
                    .terms(Var::Output(c.output))
                    .get(c.term as usize)
                    .map_or("?", String::as_str),
            );
            s
        })
        .collect();
    let mut text = format!("if {ante} then {}", cons.join(" and "));
    if rule.weight() != 1.0 {
        let _ = write!(text, " with {}", write_number(rule.weight()));
    }
    text
}
