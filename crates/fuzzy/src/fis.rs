//! Import of MATLAB Fuzzy Logic Toolbox `.fis` text files onto the forcectl engine.
//!
//! Supported: `Type='mamdani'|'sugeno'`; `AndMethod` min | prod, `OrMethod`
//! max | probor, `ImpMethod` min | prod, `AggMethod` max, `DefuzzMethod`
//! centroid | bisector | mom | som | lom | wtaver; MFs trimf, trapmf, gaussmf
//! (`[sigma c]`), gauss2mf (`[sig1 c1 sig2 c2]`), gbellmf, sigmf, constant;
//! rules `i1 i2 ..., o1 ... (w) : c` (0 = don't care, negative = not, c = 1 and,
//! 2 or). MATLAB samples Mamdani outputs at 101 points over the range, which
//! is forcectl's grid. Anything else is an error naming its line; MATLAB's
//! `sum` aggregation (unbounded) is refused because forcectl's is bounded at 1.

use std::collections::HashMap;
use std::path::PathBuf;

use super::spec::{
    AggregationName, AndName, DefuzzifierName, FuzzySpec, ImplicationName, InputSpec, KindName,
    OrName, OutputSpec, RuleSpec, SetSpec,
};
use super::{rules::rule_text_from_indices, Origin, System};
use forcectl_config::{ConfigError, Place};

enum Section {
    None,
    System,
    Input(usize),
    Output(usize),
    Rules,
}

fn unquote(v: &str) -> &str {
    v.trim().trim_matches('\'')
}

fn numbers(v: &str) -> Option<Vec<f64>> {
    let inner = v.trim().strip_prefix('[')?.strip_suffix(']')?;
    inner
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().ok())
        .collect()
}

pub(super) fn import(text: &str, file: Option<PathBuf>) -> Result<System, ConfigError> {
    let fail = |line: usize, msg: String| ConfigError {
        place: Some(Place {
            file: file.clone(),
            line,
            column: 1,
        }),
        file: file.clone(),
        message: msg,
    };
    let mut places: HashMap<String, (usize, usize)> = HashMap::new();
    let mut kind = KindName::Mamdani;
    let (mut and, mut or, mut imp, mut defuzz) = (None, None, ImplicationName::Min, None);
    let mut inputs: Vec<InputSpec> = Vec::new();
    let mut outputs: Vec<OutputSpec> = Vec::new();
    let mut rule_lines: Vec<(usize, String)> = Vec::new();
    let mut section = Section::None;
    let mut agg: Option<(String, usize)> = None;
    // the counts the file declares (NumInputs=2 ...): what, declared, line
    let mut declared: Vec<(String, usize, usize)> = Vec::new();

    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        let t = strip_comment(raw).trim();
        if t.is_empty() {
            continue;
        }
        if t.starts_with('[') && t.ends_with(']') && !t.contains('=') {
            let name = &t[1..t.len() - 1];
            section = if name == "System" {
                Section::System
            } else if name == "Rules" {
                Section::Rules
            } else if let Some(k) = name
                .strip_prefix("Input")
                .and_then(|k| k.parse::<usize>().ok())
            {
                if k != inputs.len() + 1 {
                    return Err(fail(
                        line,
                        format!(
                            "[{name}] out of order: expected [Input{}]",
                            inputs.len() + 1
                        ),
                    ));
                }
                places.insert(format!("inputs[{}]", k - 1), (line, 1));
                inputs.push(InputSpec {
                    name: String::new(),
                    range: [f64::NAN, f64::NAN],
                    gain: 1.0,
                    sets: Vec::new(),
                });
                Section::Input(k - 1)
            } else if let Some(k) = name
                .strip_prefix("Output")
                .and_then(|k| k.parse::<usize>().ok())
            {
                if k != outputs.len() + 1 {
                    return Err(fail(
                        line,
                        format!(
                            "[{name}] out of order: expected [Output{}]",
                            outputs.len() + 1
                        ),
                    ));
                }
                places.insert(format!("outputs[{}]", k - 1), (line, 1));
                outputs.push(OutputSpec {
                    name: String::new(),
                    range: [f64::NAN, f64::NAN],
                    gain: 1.0,
                    default: 0.0,
                    sets: Vec::new(),
                    rules: Vec::new(),
                });
                Section::Output(k - 1)
            } else {
                return Err(fail(line, format!("unknown .fis section [{name}]")));
            };
            continue;
        }
        if let Section::Rules = section {
            rule_lines.push((line, t.to_string()));
            continue;
        }
        let Some((key, value)) = t.split_once('=') else {
            return Err(fail(
                line,
                format!("malformed .fis line `{t}`: expected Key=Value"),
            ));
        };
        let key = key.trim();
        let v = unquote(value);
        let bad = |what: &str| fail(line, format!(".fis {key}='{v}' is not supported: {what}"));
        match (&section, key) {
            (Section::System, "Name" | "Version") => {}
            (Section::System, "NumInputs" | "NumOutputs" | "NumRules") => {
                let n = v
                    .parse::<usize>()
                    .map_err(|_| bad("a count must be a whole number"))?;
                declared.push((key.to_string(), n, line));
            }
            (Section::System, "Type") => {
                kind = match v {
                    "mamdani" => KindName::Mamdani,
                    "sugeno" => KindName::Sugeno,
                    _ => return Err(bad("Type must be mamdani or sugeno")),
                }
            }
            (Section::System, "AndMethod") => {
                and = Some(match v {
                    "min" => AndName::Min,
                    "prod" => AndName::Product,
                    _ => return Err(bad("AndMethod must be min or prod")),
                })
            }
            (Section::System, "OrMethod") => {
                or = Some(match v {
                    "max" => OrName::Max,
                    "probor" => OrName::Probsum,
                    _ => return Err(bad("OrMethod must be max or probor")),
                })
            }
            (Section::System, "ImpMethod") => {
                imp = match v {
                    "min" => ImplicationName::Min,
                    "prod" => ImplicationName::Product,
                    _ => return Err(bad("ImpMethod must be min or prod")),
                }
            }
            (Section::System, "AggMethod") => agg = Some((v.to_string(), line)),
            (Section::System, "DefuzzMethod") => {
                places.insert("defuzzifier".into(), (line, 1));
                defuzz = Some(match v {
                    "centroid" => DefuzzifierName::Centroid,
                    "bisector" => DefuzzifierName::Bisector,
                    "mom" => DefuzzifierName::Mom,
                    "som" => DefuzzifierName::Som,
                    "lom" => DefuzzifierName::Lom,
                    "wtaver" => DefuzzifierName::WeightedAverage,
                    _ => {
                        return Err(bad(
                            "DefuzzMethod must be centroid, bisector, mom, som, lom or wtaver",
                        ))
                    }
                })
            }
            (Section::Input(_) | Section::Output(_), "Name") => match section {
                Section::Input(i) => {
                    places.insert(format!("inputs[{i}].name"), (line, 1));
                    inputs[i].name = v.to_string();
                }
                Section::Output(o) => {
                    places.insert(format!("outputs[{o}].name"), (line, 1));
                    outputs[o].name = v.to_string();
                }
                _ => {}
            },
            (Section::Input(_) | Section::Output(_), "Range") => {
                let Some(&[lo, hi]) = numbers(v).as_deref() else {
                    return Err(fail(
                        line,
                        format!("malformed .fis Range `{v}`: expected [lo hi]"),
                    ));
                };
                match section {
                    Section::Input(i) => {
                        places.insert(format!("inputs[{i}].range"), (line, 1));
                        inputs[i].range = [lo, hi];
                    }
                    Section::Output(o) => {
                        places.insert(format!("outputs[{o}].range"), (line, 1));
                        outputs[o].range = [lo, hi];
                    }
                    _ => {}
                }
            }
            (Section::Input(_) | Section::Output(_), "NumMFs") => {
                let n = v
                    .parse::<usize>()
                    .map_err(|_| bad("a count must be a whole number"))?;
                let what = match section {
                    Section::Input(i) => format!("Input{}.NumMFs", i + 1),
                    Section::Output(o) => format!("Output{}.NumMFs", o + 1),
                    _ => unreachable!(),
                };
                declared.push((what, n, line));
            }
            (Section::Input(_) | Section::Output(_), k) if k.starts_with("MF") => {
                let set = mf(value).map_err(|m| fail(line, m))?;
                let (base, sets) = match section {
                    Section::Input(i) => (format!("inputs[{i}]"), &mut inputs[i].sets),
                    Section::Output(o) => (format!("outputs[{o}]"), &mut outputs[o].sets),
                    _ => unreachable!(),
                };
                let k = sets.len();
                places.insert(format!("{base}.sets[{k}]"), (line, 1));
                sets.push(set);
            }
            _ => return Err(fail(line, format!("unexpected .fis key `{key}` here"))),
        }
    }

    // Sugeno's weighted average ignores the aggregation; Mamdani needs max.
    if let (KindName::Mamdani, Some((a, line))) = (kind, &agg) {
        match a.as_str() {
            "max" => {}
            "sum" => {
                return Err(fail(
                    *line,
                    ".fis AggMethod='sum' is not supported: MATLAB's sum is unbounded, forcectl's \
                     is bounded at 1 (write aggregation = \"sum\" in TOML if that is meant)"
                        .into(),
                ))
            }
            other => {
                return Err(fail(
                    *line,
                    format!(".fis AggMethod='{other}' is not supported (max)"),
                ))
            }
        }
    }
    // what the file says it holds must be what it holds
    for (what, n, line) in &declared {
        let (found, noun) = match what.as_str() {
            "NumInputs" => (inputs.len(), "[InputK] sections"),
            "NumOutputs" => (outputs.len(), "[OutputK] sections"),
            "NumRules" => (rule_lines.len(), "rules in [Rules]"),
            other => {
                let k: usize = other[other.find(|c: char| c.is_ascii_digit()).unwrap_or(0)..]
                    .split('.')
                    .next()
                    .and_then(|d| d.parse().ok())
                    .unwrap_or(1);
                let sets = if other.starts_with("Input") {
                    inputs.get(k - 1).map(|x| x.sets.len())
                } else {
                    outputs.get(k - 1).map(|x| x.sets.len())
                };
                (sets.unwrap_or(0), "MFk entries")
            }
        };
        if found != *n {
            return Err(fail(
                *line,
                format!(".fis {what}={n}, but the file defines {found} {noun}"),
            ));
        }
    }
    let ni = inputs.len();
    let no = outputs.len();
    let mut rules = Vec::new();
    for (line, t) in rule_lines {
        let malformed = || {
            fail(
                line,
                format!("malformed .fis rule `{t}`: expected `i1 i2, o1 (w) : c`"),
            )
        };
        // MATLAB writes `1 2, 1 (1) : 1`; tools write `1.000 2.000 , 1.000 (1.000) : 1`;
        // the comma, the weight and the spaces are optional as in MATLAB's reader.
        let (body, conn) = t.split_once(':').ok_or_else(malformed)?;
        let whole = |s: &str| -> Option<i64> {
            let x: f64 = s.trim().parse().ok()?;
            (x.fract() == 0.0 && x.abs() < 1e9).then_some(x as i64)
        };
        let conn = whole(conn).ok_or_else(|| {
            fail(
                line,
                format!(
                    "malformed .fis rule `{t}`: the connection after `:` must be 1 (and) or 2 (or)"
                ),
            )
        })? as i32;
        let (idx, weight) = match body.split_once('(') {
            Some((idx, w)) => {
                let w: f64 = w
                    .trim()
                    .trim_end_matches(')')
                    .trim()
                    .parse()
                    .map_err(|_| malformed())?;
                (idx.replace(',', " "), w)
            }
            None => (body.replace(',', " "), 1.0),
        };
        let idx: Vec<i64> = idx
            .split_whitespace()
            .map(|s| {
                whole(s).ok_or_else(|| {
                    fail(
                        line,
                        format!(
                            "malformed .fis rule `{t}`: `{s}` is not a whole MF index \
                             (0 = any, negative = NOT)"
                        ),
                    )
                })
            })
            .collect::<Result<_, _>>()?;
        if idx.len() != ni + no {
            return Err(fail(
                line,
                format!(
                    "the rule has {} indices, the system has {ni} inputs and {no} outputs",
                    idx.len()
                ),
            ));
        }
        let text = rule_text_from_indices(&idx[..ni], &idx[ni..], conn, weight, &inputs, &outputs)
            .map_err(|m| fail(line, m))?;
        places.insert(format!("rules[{}]", rules.len()), (line, 1));
        rules.push(RuleSpec::Text(text));
    }
    // A rule text built from indices has no column in the file: place at line start.
    let places_no_offset = places;
    let spec = FuzzySpec {
        kind,
        and,
        or,
        implication: imp,
        aggregation: AggregationName::Max,
        defuzzifier: defuzz,
        resolution: 101,
        inputs,
        outputs,
        rules,
    };
    System::build_with(
        &spec,
        &Origin::Lines {
            file: file.clone(),
            places: &places_no_offset,
        },
    )
    .map_err(|mut e| {
        if let Some(p) = e.place.as_mut() {
            p.column = 1;
        }
        e
    })
}

/// The line without its comment (`%` as MATLAB, `#` as fuzzylite and other
/// tools write them), outside quotes.
fn strip_comment(raw: &str) -> &str {
    let mut quoted = false;
    for (i, ch) in raw.char_indices() {
        match ch {
            '\'' => quoted = !quoted,
            '%' | '#' if !quoted => return &raw[..i],
            _ => {}
        }
    }
    raw
}

/// `'N':'trimf',[-1 -1 0]` → a set.
fn mf(value: &str) -> Result<SetSpec, String> {
    let mut parts = value.splitn(3, ':');
    let name = unquote(parts.next().unwrap_or(""));
    let rest = parts.next().unwrap_or("");
    let (ty, params) = rest.split_once(',').ok_or(format!(
        "malformed .fis MF `{value}`: expected 'NAME':'type',[params]"
    ))?;
    let ty = unquote(ty);
    let p = numbers(params).ok_or(format!("malformed .fis MF parameters `{params}`"))?;
    let arity = |n: usize| {
        if p.len() == n {
            Ok(())
        } else {
            Err(format!("`{ty}` takes {n} parameters, got {}", p.len()))
        }
    };
    let (mf, params) = match ty {
        "trimf" => (arity(3).map(|_| "triangle")?, p.clone()),
        "trapmf" => (arity(4).map(|_| "trapezoid")?, p.clone()),
        "gaussmf" => (arity(2).map(|_| "gaussian")?, vec![p[1], p[0]]),
        "gauss2mf" => (arity(4).map(|_| "gaussian2")?, vec![p[1], p[0], p[3], p[2]]),
        "gbellmf" => (arity(3).map(|_| "bell")?, p.clone()),
        "sigmf" => (arity(2).map(|_| "sigmoid")?, p.clone()),
        "constant" => (arity(1).map(|_| "constant")?, p.clone()),
        other => {
            return Err(format!(
                ".fis MF type `{other}` is not supported (trimf, trapmf, gaussmf, gauss2mf, gbellmf, sigmf, constant)"
            ))
        }
    };
    Ok(SetSpec {
        name: name.to_string(),
        mf: mf.to_string(),
        params,
    })
}
