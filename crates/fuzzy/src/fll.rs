//! Import of fuzzylite's FLL text format onto the forcectl engine.
//!
//! Supported: `InputVariable`/`OutputVariable` with `range`, `term`s of type
//! Triangle, Trapezoid, Gaussian, GaussianProduct (with `-inf`/`inf` means
//! for the one-sided Gaussians), Bell, Sigmoid, Constant (height 1 only);
//! `RuleBlock` with conjunction Minimum | AlgebraicProduct, disjunction
//! Maximum | AlgebraicSum, implication Minimum | AlgebraicProduct,
//! activation General/none; output aggregation Maximum | BoundedSum (Mamdani)
//! or none (Sugeno), defuzzifier Centroid | Bisector | MeanOfMaximum |
//! SmallestOfMaximum | LargestOfMaximum | WeightedAverage. Anything else is an
//! error that names its line. See the module docs of [`super`] for how
//! fuzzylite's midpoint grid is mapped onto forcectl's.

use std::collections::HashMap;
use std::path::PathBuf;

use super::spec::{
    AggregationName, AndName, DefuzzifierName, FuzzySpec, ImplicationName, InputSpec, KindName,
    OrName, OutputSpec, RuleSpec, SetSpec,
};
use super::{Origin, System};
use forcectl_config::{ConfigError, Place};

struct Out {
    spec: OutputSpec,
    line: usize,
    fll_range: Option<[f64; 2]>,
    aggregation: Option<(String, usize)>,
    defuzzifier: Option<(String, Option<usize>, usize)>,
}

enum Section {
    None,
    Engine,
    Input(usize),
    Output(usize),
    Rules,
}

fn num(s: &str) -> Option<f64> {
    s.parse::<f64>().ok()
}

pub(super) fn import(text: &str, file: Option<PathBuf>) -> Result<System, ConfigError> {
    let fail = |line: usize, column: usize, msg: String| ConfigError {
        place: Some(Place {
            file: file.clone(),
            line,
            column,
        }),
        file: file.clone(),
        message: msg,
    };
    let mut places: HashMap<String, (usize, usize)> = HashMap::new();
    let mut inputs: Vec<InputSpec> = Vec::new();
    let mut outputs: Vec<Out> = Vec::new();
    let mut rules: Vec<RuleSpec> = Vec::new();
    let mut and: Option<AndName> = None;
    let mut or: Option<OrName> = None;
    let mut implication: Option<ImplicationName> = None;
    let mut section = Section::None;
    let mut blocks = 0;

    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        let content = raw.split('#').next().unwrap_or("");
        let trimmed = content.trim();
        if trimmed.is_empty() {
            continue;
        }
        let indent = content.len() - content.trim_start().len();
        let col = indent + 1;
        let Some((key, value)) = trimmed.split_once(':') else {
            return Err(fail(
                line,
                col,
                format!("malformed FLL line `{trimmed}`: expected `key: value`"),
            ));
        };
        let key = key.trim();
        let value = value.trim();
        let vcol = if value.is_empty() {
            col
        } else {
            content.rfind(value).map_or(col, |i| i + 1)
        };
        match key {
            "Engine" => {
                section = Section::Engine;
                continue;
            }
            "InputVariable" => {
                let i = inputs.len();
                places.insert(format!("inputs[{i}]"), (line, col));
                places.insert(format!("inputs[{i}].name"), (line, col));
                inputs.push(InputSpec {
                    name: value.to_string(),
                    range: [f64::NAN, f64::NAN],
                    gain: 1.0,
                    sets: Vec::new(),
                });
                section = Section::Input(i);
                continue;
            }
            "OutputVariable" => {
                let o = outputs.len();
                places.insert(format!("outputs[{o}]"), (line, col));
                places.insert(format!("outputs[{o}].name"), (line, col));
                outputs.push(Out {
                    spec: OutputSpec {
                        name: value.to_string(),
                        range: [f64::NAN, f64::NAN],
                        gain: 1.0,
                        default: 0.0,
                        sets: Vec::new(),
                        rules: Vec::new(),
                    },
                    line,
                    fll_range: None,
                    aggregation: None,
                    defuzzifier: None,
                });
                section = Section::Output(o);
                continue;
            }
            "RuleBlock" => {
                blocks += 1;
                section = Section::Rules;
                continue;
            }
            _ => {}
        }
        let unsupported = |what: &str| {
            fail(
                line,
                col,
                format!("FLL `{key}: {value}` is not supported: {what}"),
            )
        };
        match (&section, key) {
            (_, "description") => {}
            (_, "enabled") => {
                if value != "true" {
                    return Err(unsupported("disabled components cannot be imported"));
                }
            }
            (Section::Input(_) | Section::Output(_), "range") => {
                let p: Vec<Option<f64>> = value.split_whitespace().map(num).collect();
                let [Some(lo), Some(hi)] = p[..] else {
                    return Err(fail(
                        line,
                        vcol,
                        format!("malformed FLL range `{value}`: expected two numbers"),
                    ));
                };
                match section {
                    Section::Input(i) => {
                        places.insert(format!("inputs[{i}].range"), (line, col));
                        inputs[i].range = [lo, hi];
                    }
                    Section::Output(o) => {
                        places.insert(format!("outputs[{o}].range"), (line, col));
                        outputs[o].fll_range = Some([lo, hi]);
                    }
                    _ => {}
                }
            }
            // forcectl always clamps inputs; a locked output range only
            // clamps a value that lies in it already (Mamdani) — accepted.
            (Section::Input(_) | Section::Output(_), "lock-range") => {}
            (Section::Output(_), "lock-previous") => {
                if value != "false" {
                    return Err(unsupported(
                        "forcectl outputs do not keep their previous value",
                    ));
                }
            }
            (Section::Output(o), "default") => {
                let d = if value.eq_ignore_ascii_case("nan") {
                    0.0
                } else {
                    num(value).ok_or_else(|| {
                        fail(line, vcol, format!("malformed FLL default `{value}`"))
                    })?
                };
                if !d.is_finite() {
                    return Err(unsupported(
                        "the default must be finite (or nan, imported as 0)",
                    ));
                }
                places.insert(format!("outputs[{o}].default"), (line, col));
                outputs[*o].spec.default = d;
            }
            (Section::Output(o), "aggregation") => {
                outputs[*o].aggregation = Some((value.to_string(), line));
            }
            (Section::Output(o), "defuzzifier") => {
                let mut parts = value.split_whitespace();
                let name = parts.next().unwrap_or("").to_string();
                let res = match parts.next() {
                    None => None,
                    Some(r)
                        if name == "WeightedAverage"
                            && (r == "Automatic" || r == "TakagiSugeno") =>
                    {
                        None
                    }
                    Some(r) => Some(r.parse::<usize>().map_err(|_| {
                        fail(
                            line,
                            vcol,
                            format!("malformed FLL defuzzifier resolution `{r}`"),
                        )
                    })?),
                };
                outputs[*o].defuzzifier = Some((name, res, line));
            }
            (Section::Input(_) | Section::Output(_), "term") => {
                let set = term(value).map_err(|m| fail(line, vcol, m))?;
                let (base, sets) = match section {
                    Section::Input(i) => (format!("inputs[{i}]"), &mut inputs[i].sets),
                    Section::Output(o) => (format!("outputs[{o}]"), &mut outputs[o].spec.sets),
                    _ => unreachable!(),
                };
                let k = sets.len();
                for suffix in ["", ".name", ".mf", ".params"] {
                    places.insert(format!("{base}.sets[{k}]{suffix}"), (line, vcol));
                }
                sets.push(set);
            }
            (Section::Rules, "conjunction") => {
                and = match value {
                    "Minimum" => Some(AndName::Min),
                    "AlgebraicProduct" => Some(AndName::Product),
                    "none" | "" => and,
                    _ => {
                        return Err(unsupported(
                            "conjunction must be Minimum or AlgebraicProduct",
                        ))
                    }
                };
            }
            (Section::Rules, "disjunction") => {
                or = match value {
                    "Maximum" => Some(OrName::Max),
                    "AlgebraicSum" => Some(OrName::Probsum),
                    "none" | "" => or,
                    _ => return Err(unsupported("disjunction must be Maximum or AlgebraicSum")),
                };
            }
            (Section::Rules, "implication") => {
                implication = match value {
                    "Minimum" => Some(ImplicationName::Min),
                    "AlgebraicProduct" => Some(ImplicationName::Product),
                    "none" | "" => implication,
                    _ => {
                        return Err(unsupported(
                            "implication must be Minimum or AlgebraicProduct",
                        ))
                    }
                };
            }
            (Section::Rules, "activation") => {
                if !(value == "none" || value == "General" || value.is_empty()) {
                    return Err(unsupported(
                        "only General activation (every rule) is supported",
                    ));
                }
            }
            (Section::Rules, "rule") => {
                let r = rules.len();
                let offset = raw.find(value).unwrap_or(0);
                places.insert(format!("rules[{r}]"), (line, offset + 1));
                rules.push(RuleSpec::Text(value.to_string()));
            }
            _ => {
                return Err(fail(line, col, format!("unexpected FLL key `{key}` here")));
            }
        }
    }
    if blocks > 1 {
        // One block's operators apply to all rules: refuse to merge blocks silently.
        return Err(ConfigError {
            place: None,
            file: file.clone(),
            message: "FLL files with more than one RuleBlock are not supported".into(),
        });
    }

    // Kind, defuzzifier and resolution are system-wide in forcectl.
    let mut kind: Option<(KindName, DefuzzifierName, Option<usize>, AggregationName)> = None;
    for out in &outputs {
        let Some((name, res, dline)) = out.defuzzifier.clone() else {
            return Err(fail(
                out.line,
                1,
                format!("output `{}` has no defuzzifier", out.spec.name),
            ));
        };
        let d = match name.as_str() {
            "Centroid" => DefuzzifierName::Centroid,
            "Bisector" => DefuzzifierName::Bisector,
            "MeanOfMaximum" => DefuzzifierName::Mom,
            "SmallestOfMaximum" => DefuzzifierName::Som,
            "LargestOfMaximum" => DefuzzifierName::Lom,
            "WeightedAverage" => DefuzzifierName::WeightedAverage,
            other => {
                return Err(fail(
                    dline,
                    1,
                    format!("FLL defuzzifier `{other}` is not supported"),
                ));
            }
        };
        let k = if d == DefuzzifierName::WeightedAverage {
            KindName::Sugeno
        } else {
            KindName::Mamdani
        };
        let (aname, aline) = out.aggregation.clone().unwrap_or(("none".into(), out.line));
        let agg = match (k, aname.as_str()) {
            (KindName::Mamdani, "Maximum") => AggregationName::Max,
            (KindName::Mamdani, "BoundedSum") => AggregationName::Sum,
            (KindName::Sugeno, "none" | "") => AggregationName::Max,
            (KindName::Sugeno, other) => {
                return Err(fail(
                    aline,
                    1,
                    format!(
                        "FLL aggregation `{other}` on a WeightedAverage output is not supported: fuzzylite 8 \
                         would group rules by term with it; forcectl averages rule by rule (use `aggregation: none`)"
                    ),
                ))
            }
            (KindName::Mamdani, other) => {
                return Err(fail(
                    aline,
                    1,
                    format!("FLL aggregation `{other}` is not supported (Maximum or BoundedSum)"),
                ))
            }
        };
        let here = (
            k,
            d,
            if k == KindName::Mamdani {
                res.or(Some(1000))
            } else {
                None
            },
            agg,
        );
        match kind {
            None => kind = Some(here),
            Some(prev) if prev != here => {
                return Err(fail(
                    dline,
                    1,
                    "all outputs must share defuzzifier, resolution and aggregation in forcectl"
                        .into(),
                ))
            }
            _ => {}
        }
        places.insert("defuzzifier".into(), (dline, 1));
        places.insert("resolution".into(), (dline, 1));
    }
    let Some((kind, defuzzifier, res, aggregation)) = kind else {
        return Err(ConfigError {
            place: None,
            file: file.clone(),
            message: "the FLL file has no OutputVariable".into(),
        });
    };
    let resolution = res.unwrap_or(101);
    let mut outs = Vec::new();
    for out in outputs {
        let [lo, hi] = out.fll_range.unwrap_or([f64::NAN, f64::NAN]);
        let mut spec = out.spec;
        spec.range = if kind == KindName::Mamdani && resolution >= 2 {
            // fuzzylite samples midpoints min + (i + ½)·dx, dx = (max − min)/n:
            // forcectl's grid over [min + dx/2, max − dx/2] has the same points.
            let dx = (hi - lo) / resolution as f64;
            [lo + 0.5 * dx, hi - 0.5 * dx]
        } else {
            [lo, hi]
        };
        outs.push(spec);
    }
    let spec = FuzzySpec {
        kind,
        and,
        or,
        implication: implication.unwrap_or_default(),
        aggregation,
        defuzzifier: Some(defuzzifier),
        resolution,
        inputs,
        outputs: outs,
        rules,
    };
    System::build_with(
        &spec,
        &Origin::Lines {
            file: file.clone(),
            places: &places,
        },
    )
}

/// `NAME Type p1 p2 …` → a set.
fn term(value: &str) -> Result<SetSpec, String> {
    let mut parts = value.split_whitespace();
    let name = parts
        .next()
        .ok_or("malformed FLL term: expected `NAME Type params…`")?;
    let ty = parts
        .next()
        .ok_or(format!("malformed FLL term `{value}`: no type"))?;
    let mut p = Vec::new();
    for s in parts {
        p.push(num(s).ok_or(format!(
            "malformed FLL term `{value}`: `{s}` is not a number"
        ))?);
    }
    let (mf, arity) = match ty {
        "Triangle" => ("triangle", 3),
        "Trapezoid" => ("trapezoid", 4),
        "Gaussian" => ("gaussian", 2),
        "GaussianProduct" => ("gaussian2", 4),
        "Bell" => ("bell", 3),
        "Sigmoid" => ("sigmoid", 2),
        "Constant" => ("constant", 1),
        other => {
            return Err(format!(
                "FLL term type `{other}` is not supported (Triangle, Trapezoid, Gaussian, \
                 GaussianProduct, Bell, Sigmoid, Constant)"
            ))
        }
    };
    if p.len() == arity + 1 && ty != "Constant" {
        if p[arity] != 1.0 {
            return Err(format!(
                "FLL term `{name}`: a height other than 1 is not supported"
            ));
        }
        p.pop();
    }
    if p.len() != arity {
        return Err(format!(
            "FLL term `{name}` of type {ty} takes {arity} parameters, got {}",
            p.len()
        ));
    }
    let (mf, params) = match ty {
        // Bell center width slope → bell [a = width, b = slope, c = center]
        "Bell" => (mf, vec![p[1], p[2], p[0]]),
        // Sigmoid inflection slope → sigmoid [slope, center]
        "Sigmoid" => (mf, vec![p[1], p[0]]),
        "GaussianProduct" if p[0] == f64::NEG_INFINITY && p[2] == f64::INFINITY => {
            return Err(format!(
                "FLL term `{name}`: GaussianProduct with both means infinite is not supported"
            ))
        }
        "GaussianProduct" if p[0] == f64::NEG_INFINITY => ("left_gaussian", vec![p[2], p[3]]),
        "GaussianProduct" if p[2] == f64::INFINITY => ("right_gaussian", vec![p[0], p[1]]),
        _ => (mf, p),
    };
    Ok(SetSpec {
        name: name.to_string(),
        mf: mf.to_string(),
        params,
    })
}
