//! MATLAB `.fis` onto the fuzzylite engine ([`Lite`]): the reader takes the
//! files users have (first-order Sugeno from ANFIS with `linear` outputs,
//! every MATLAB membership function, `probor`/`sum` operators, comment lines,
//! decimal and negative rule indices, optional weights), the writer gives
//! them back.
//!
//! MATLAB's semantics on this engine: inputs clamped to their range; Mamdani
//! outputs sampled at `NumPoints` (default 101) points over the range, both
//! ends included ([`Grid::Endpoints`]); Sugeno `wtaver` / `wtsum` rule by
//! rule; an output on which no rule fires is the middle of its range (MATLAB
//! warns "Defuzzified output value set to its mean range value"). `bisector`,
//! `som` and `lom` are fuzzylite's (see the crate docs for how MATLAB's differ).
//!
//! What fuzzylite can say and `.fis` cannot (other defaults, `lock-previous`,
//! fuzzylite's midpoint grid, hedges other than NOT, several blocks, other
//! activations, nested and/or, outputs in antecedents) the writer refuses,
//! naming what does not fit. `NumPoints` (MATLAB's evalfis option) is written
//! and read as a `[System]` key when it is not 101. MATLAB's `dsigmf` is the
//! signed difference; fuzzylite's SigmoidDifference (used here) its absolute
//! value: they agree wherever the first sigmoid is the larger.

use std::fmt::Write as _;
use std::path::PathBuf;

use forcectl_config::{ConfigError, Place};
use forcectl_core::fuzzy::fl::{
    Activation, Block, Conclusion, Defuzzifier, Grid, Hedge, Input, Output, Rule, SNorm, TNorm,
    TermKind, Token, Var, WeightedType, MAX_HEDGES,
};

use super::lite::{write_number, Builder, Lite, TermSpec};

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

fn unquote(v: &str) -> &str {
    v.trim().trim_matches('\'').trim()
}

fn numbers(v: &str) -> Option<Vec<f64>> {
    let inner = v.trim().strip_prefix('[')?.strip_suffix(']')?;
    inner
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty())
        .map(super::lite::number)
        .collect()
}

/// MATLAB MF type and parameters → fuzzylite term.
fn mf(name: &str, ty: &str, p: &[f64]) -> Result<TermSpec, String> {
    let need = |n: usize| {
        if p.len() == n {
            Ok(())
        } else {
            Err(format!("`{ty}` takes {n} parameters, got {}", p.len()))
        }
    };
    let (kind, params) = match ty {
        "trimf" => (need(3).map(|_| TermKind::Triangle)?, p.to_vec()),
        "trapmf" => (need(4).map(|_| TermKind::Trapezoid)?, p.to_vec()),
        // gaussmf [sigma c]
        "gaussmf" => (need(2).map(|_| TermKind::Gaussian)?, vec![p[1], p[0]]),
        // gauss2mf [sig1 c1 sig2 c2]
        "gauss2mf" => (
            need(4).map(|_| TermKind::GaussianProduct)?,
            vec![p[1], p[0], p[3], p[2]],
        ),
        // gbellmf [a b c]: width, slope, center
        "gbellmf" => (need(3).map(|_| TermKind::Bell)?, vec![p[2], p[0], p[1]]),
        // sigmf [a c]: slope, inflection
        "sigmf" => (need(2).map(|_| TermKind::Sigmoid)?, vec![p[1], p[0]]),
        // dsigmf [a1 c1 a2 c2] = sig1 - sig2; psigmf = sig1 * sig2
        "dsigmf" => (
            need(4).map(|_| TermKind::SigmoidDifference)?,
            vec![p[1], p[0], p[2], p[3]],
        ),
        "psigmf" => (
            need(4).map(|_| TermKind::SigmoidProduct)?,
            vec![p[1], p[0], p[2], p[3]],
        ),
        "zmf" => (need(2).map(|_| TermKind::ZShape)?, p.to_vec()),
        "smf" => (need(2).map(|_| TermKind::SShape)?, p.to_vec()),
        "pimf" => (need(4).map(|_| TermKind::PiShape)?, p.to_vec()),
        "constant" => (need(1).map(|_| TermKind::Constant)?, p.to_vec()),
        "linear" => (TermKind::Linear, p.to_vec()),
        // fuzzylite's names for its own terms, as its FisExporter writes them
        other => match TermKind::ALL
            .iter()
            .find(|k| k.name().eq_ignore_ascii_case(other))
        {
            Some(&k) => (k, p.to_vec()),
            None => {
                return Err(format!(
                    "MF type `{other}` is not supported (trimf, trapmf, gaussmf, gauss2mf, \
                     gbellmf, sigmf, dsigmf, psigmf, zmf, smf, pimf, constant, linear)"
                ))
            }
        },
    };
    let mut params = params;
    let mut height = 1.0;
    if let Some(n) = kind.arity() {
        if kind.has_height() && params.len() == n + 1 {
            height = params.pop().unwrap_or(1.0);
        }
        if params.len() != n {
            return Err(format!("`{ty}` takes {n} parameters, got {}", p.len()));
        }
    } else if kind == TermKind::Discrete && params.len() % 2 == 1 {
        height = params.pop().unwrap_or(1.0);
    }
    Ok(TermSpec {
        name: name.to_string(),
        kind,
        params,
        height,
    })
}

/// fuzzylite term → MATLAB MF type and parameters (None: no MATLAB form).
fn mf_out(kind: TermKind, p: &[f64]) -> (String, Vec<f64>) {
    match kind {
        TermKind::Triangle => ("trimf".into(), p.to_vec()),
        TermKind::Trapezoid => ("trapmf".into(), p.to_vec()),
        TermKind::Gaussian => ("gaussmf".into(), vec![p[1], p[0]]),
        TermKind::GaussianProduct => ("gauss2mf".into(), vec![p[1], p[0], p[3], p[2]]),
        TermKind::Bell => ("gbellmf".into(), vec![p[1], p[2], p[0]]),
        TermKind::Sigmoid => ("sigmf".into(), vec![p[1], p[0]]),
        TermKind::SigmoidDifference => ("dsigmf".into(), vec![p[1], p[0], p[2], p[3]]),
        TermKind::SigmoidProduct => ("psigmf".into(), vec![p[1], p[0], p[2], p[3]]),
        TermKind::ZShape => ("zmf".into(), p.to_vec()),
        TermKind::SShape => ("smf".into(), p.to_vec()),
        TermKind::PiShape => ("pimf".into(), p.to_vec()),
        TermKind::Constant => ("constant".into(), p.to_vec()),
        TermKind::Linear => ("linear".into(), p.to_vec()),
        other => (other.name().to_ascii_lowercase(), p.to_vec()),
    }
}

fn tnorm(v: &str) -> Option<TNorm> {
    match v {
        "min" => Some(TNorm::Minimum),
        "prod" => Some(TNorm::AlgebraicProduct),
        other => TNorm::from_name(other),
    }
}

fn tnorm_out(t: TNorm) -> &'static str {
    match t {
        TNorm::Minimum => "min",
        TNorm::AlgebraicProduct => "prod",
        other => other.name(),
    }
}

fn snorm(v: &str) -> Option<SNorm> {
    match v {
        "max" => Some(SNorm::Maximum),
        "probor" => Some(SNorm::AlgebraicSum),
        "sum" => Some(SNorm::UnboundedSum),
        other => SNorm::from_name(other),
    }
}

fn snorm_out(s: SNorm) -> &'static str {
    match s {
        SNorm::Maximum => "max",
        SNorm::AlgebraicSum => "probor",
        SNorm::UnboundedSum => "sum",
        other => other.name(),
    }
}

struct Var_ {
    name: String,
    range: [f64; 2],
    terms: Vec<(usize, TermSpec)>,
    line: usize,
}

impl Lite {
    /// Reads a MATLAB Fuzzy Logic Toolbox `.fis` text onto the fuzzylite
    /// engine (`file` names it in errors; `None` is `<string>`).
    pub fn from_fis(text: &str, file: Option<PathBuf>) -> Result<Self, ConfigError> {
        let file = file.or_else(|| Some(PathBuf::from(super::STRING)));
        let fail = |line: usize, column: usize, message: String| ConfigError {
            place: Some(Place {
                file: file.clone(),
                line,
                column,
            }),
            file: file.clone(),
            message,
        };
        #[derive(Clone, Copy, PartialEq)]
        enum S {
            None,
            System,
            Input(usize),
            Output(usize),
            Rules,
        }
        let mut section = S::None;
        let mut kind = "mamdani".to_string();
        let (mut and, mut or, mut imp, mut agg) = (None, None, None, None);
        let mut defuzz = "centroid".to_string();
        let mut points = 101usize;
        let mut name = String::new();
        let mut inputs: Vec<Var_> = Vec::new();
        let mut outputs: Vec<Var_> = Vec::new();
        let mut rules: Vec<(usize, usize, String)> = Vec::new();
        let mut sys_line = 1;
        for (n, raw) in text.lines().enumerate() {
            let line = n + 1;
            let content = strip_comment(raw);
            let t = content.trim();
            if t.is_empty() {
                continue;
            }
            let col = content.len() - content.trim_start().len() + 1;
            if t.starts_with('[') && t.ends_with(']') && !t.contains('=') {
                let sec = t[1..t.len() - 1].trim();
                let idx = |prefix: &str| {
                    sec.strip_prefix(prefix)
                        .and_then(|k| k.trim().parse::<usize>().ok())
                };
                section = if sec == "System" {
                    sys_line = line;
                    S::System
                } else if sec == "Rules" {
                    S::Rules
                } else if let Some(k) = idx("Input") {
                    if k != inputs.len() + 1 {
                        return Err(fail(
                            line,
                            col,
                            format!("[{sec}] out of order: expected [Input{}]", inputs.len() + 1),
                        ));
                    }
                    inputs.push(Var_ {
                        name: String::new(),
                        range: [0.0, 1.0],
                        terms: Vec::new(),
                        line,
                    });
                    S::Input(k - 1)
                } else if let Some(k) = idx("Output") {
                    if k != outputs.len() + 1 {
                        return Err(fail(
                            line,
                            col,
                            format!(
                                "[{sec}] out of order: expected [Output{}]",
                                outputs.len() + 1
                            ),
                        ));
                    }
                    outputs.push(Var_ {
                        name: String::new(),
                        range: [0.0, 1.0],
                        terms: Vec::new(),
                        line,
                    });
                    S::Output(k - 1)
                } else {
                    return Err(fail(line, col, format!("unknown .fis section [{sec}]")));
                };
                continue;
            }
            if section == S::Rules {
                rules.push((line, col, t.to_string()));
                continue;
            }
            let Some((key, value)) = t.split_once('=') else {
                return Err(fail(
                    line,
                    col,
                    format!("malformed .fis line `{t}`: expected Key=Value"),
                ));
            };
            let key = key.trim();
            let v = unquote(value);
            let vcol = content.find('=').map_or(col, |i| i + 2);
            let bad = |what: String| fail(line, vcol, format!(".fis {key}={value}: {what}"));
            match (section, key) {
                (S::System, "Name") => name = v.to_string(),
                (S::System, "Version" | "NumInputs" | "NumOutputs" | "NumRules") => {}
                (S::System, "Type") => {
                    if !matches!(v, "mamdani" | "sugeno" | "tsukamoto") {
                        return Err(bad("Type is mamdani, sugeno or tsukamoto".into()));
                    }
                    kind = v.to_string();
                }
                (S::System, "AndMethod") => {
                    and = Some(tnorm(v).ok_or_else(|| {
                        bad("AndMethod is min, prod or a fuzzylite t-norm".into())
                    })?)
                }
                (S::System, "OrMethod") => {
                    or = Some(snorm(v).ok_or_else(|| {
                        bad("OrMethod is max, probor, sum or a fuzzylite s-norm".into())
                    })?)
                }
                (S::System, "ImpMethod") => {
                    imp = Some(tnorm(v).ok_or_else(|| {
                        bad("ImpMethod is min, prod or a fuzzylite t-norm".into())
                    })?)
                }
                (S::System, "AggMethod") => {
                    agg = Some(snorm(v).ok_or_else(|| {
                        bad("AggMethod is max, probor, sum or a fuzzylite s-norm".into())
                    })?)
                }
                (S::System, "DefuzzMethod") => defuzz = v.to_string(),
                (S::System, "NumPoints" | "Resolution") => {
                    points = v
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.fract() == 0.0 && *x >= 2.0)
                        .map(|x| x as usize)
                        .ok_or_else(|| bad("a whole number of points, at least 2".into()))?
                }
                (S::Input(i) | S::Output(i), "Name") => {
                    let vars = if matches!(section, S::Input(_)) {
                        &mut inputs
                    } else {
                        &mut outputs
                    };
                    vars[i].name = v.to_string();
                }
                (S::Input(i) | S::Output(i), "Range") => {
                    let Some(&[lo, hi]) = numbers(v).as_deref() else {
                        return Err(bad("expected [min max]".into()));
                    };
                    let vars = if matches!(section, S::Input(_)) {
                        &mut inputs
                    } else {
                        &mut outputs
                    };
                    vars[i].range = [lo, hi];
                }
                (S::Input(_) | S::Output(_), "NumMFs") => {}
                (S::Input(i) | S::Output(i), k) if k.starts_with("MF") => {
                    // 'NAME':'type',[params]
                    let mut parts = value.splitn(2, ':');
                    let tname = unquote(parts.next().unwrap_or(""));
                    let rest = parts.next().unwrap_or("");
                    let (ty, params) = rest
                        .split_once(',')
                        .ok_or_else(|| bad("expected 'NAME':'type',[params]".into()))?;
                    let p = numbers(params)
                        .ok_or_else(|| bad(format!("malformed parameters `{}`", params.trim())))?;
                    let spec = mf(tname, unquote(ty), &p).map_err(bad)?;
                    let vars = if matches!(section, S::Input(_)) {
                        &mut inputs
                    } else {
                        &mut outputs
                    };
                    vars[i].terms.push((line, spec));
                }
                _ => return Err(fail(line, col, format!("unexpected .fis key `{key}` here"))),
            }
        }
        let sugeno = kind != "mamdani";
        let defuzzifier = match defuzz.as_str() {
            "centroid" => Defuzzifier::Centroid(points),
            "bisector" => Defuzzifier::Bisector(points),
            "mom" => Defuzzifier::MeanOfMaximum(points),
            "som" => Defuzzifier::SmallestOfMaximum(points),
            "lom" => Defuzzifier::LargestOfMaximum(points),
            "wtaver" => Defuzzifier::WeightedAverage(if kind == "tsukamoto" {
                WeightedType::Tsukamoto
            } else {
                WeightedType::Automatic
            }),
            "wtsum" => Defuzzifier::WeightedSum(if kind == "tsukamoto" {
                WeightedType::Tsukamoto
            } else {
                WeightedType::Automatic
            }),
            other => {
                return Err(fail(
                    sys_line,
                    1,
                    format!(
                        ".fis DefuzzMethod `{other}` is not supported (centroid, bisector, mom, \
                         som, lom, wtaver, wtsum)"
                    ),
                ))
            }
        };
        let weighted = defuzzifier.resolution().is_none();
        let mut b = Builder::new();
        b.names.engine = name;
        for (i, v) in inputs.iter().enumerate() {
            b.names.inputs.push(v.name.clone());
            b.names.input_terms.push(Vec::new());
            b.engine
                .add_input(Input {
                    min: v.range[0],
                    max: v.range[1],
                    lock_range: true,
                })
                .map_err(|e| fail(v.line, 1, format!("input {}: {e}", i + 1)))?;
        }
        for (o, v) in outputs.iter().enumerate() {
            b.names.outputs.push(v.name.clone());
            b.names.output_terms.push(Vec::new());
            b.engine
                .add_output(Output {
                    min: v.range[0],
                    max: v.range[1],
                    lock_range: false,
                    lock_previous: false,
                    default: 0.5 * (v.range[0] + v.range[1]),
                    aggregation: if weighted {
                        None
                    } else {
                        Some(agg.unwrap_or(SNorm::Maximum))
                    },
                    defuzzifier,
                    grid: Grid::Endpoints,
                })
                .map_err(|e| fail(v.line, 1, format!("output {}: {e}", o + 1)))?;
        }
        for (i, v) in inputs.iter().enumerate() {
            for (line, t) in &v.terms {
                b.add_term(Var::Input(i as u8), t)
                    .map_err(|m| fail(*line, 1, m))?;
            }
        }
        for (o, v) in outputs.iter().enumerate() {
            for (line, t) in &v.terms {
                b.add_term(Var::Output(o as u8), t)
                    .map_err(|m| fail(*line, 1, m))?;
            }
        }
        let block = Block {
            conjunction: Some(and.unwrap_or(if sugeno {
                TNorm::AlgebraicProduct
            } else {
                TNorm::Minimum
            })),
            disjunction: Some(or.unwrap_or(if sugeno {
                SNorm::AlgebraicSum
            } else {
                SNorm::Maximum
            })),
            implication: if weighted {
                None
            } else {
                Some(imp.unwrap_or(TNorm::Minimum))
            },
            activation: Activation::General,
        };
        b.engine
            .add_block(block)
            .map_err(|e| fail(sys_line, 1, e.to_string()))?;
        b.names.blocks.push(String::new());
        let (ni, no) = (inputs.len(), outputs.len());
        for (line, col, t) in rules {
            let malformed = |m: String| fail(line, col, format!("malformed .fis rule `{t}`: {m}"));
            let (body, conn) = t
                .split_once(':')
                .ok_or_else(|| malformed("expected `i1 i2, o1 (w) : c`".into()))?;
            let whole = |s: &str| -> Option<i64> {
                let x: f64 = s.trim().parse().ok()?;
                (x.fract() == 0.0 && x.abs() < 1e9).then_some(x as i64)
            };
            let conn = whole(conn)
                .filter(|c| *c == 1 || *c == 2)
                .ok_or_else(|| malformed("the connection after `:` is 1 (and) or 2 (or)".into()))?;
            let (idx, weight) = match body.split_once('(') {
                Some((idx, w)) => (
                    idx.replace(',', " "),
                    w.trim()
                        .trim_end_matches(')')
                        .trim()
                        .parse::<f64>()
                        .map_err(|_| malformed(format!("weight `{}`", w.trim())))?,
                ),
                None => (body.replace(',', " "), 1.0),
            };
            let idx: Vec<i64> = idx
                .split_whitespace()
                .map(|s| {
                    whole(s).ok_or_else(|| {
                        malformed(format!(
                            "`{s}` is not a whole MF index (0 any, negative NOT)"
                        ))
                    })
                })
                .collect::<Result<_, _>>()?;
            if idx.len() != ni + no {
                return Err(malformed(format!(
                    "{} indices, the system has {ni} inputs and {no} outputs",
                    idx.len()
                )));
            }
            let mut rule = Rule::<f64, 4>::new(weight);
            let mut count = 0;
            for (i, &k) in idx[..ni].iter().enumerate() {
                if k == 0 {
                    continue;
                }
                let nterms = inputs[i].terms.len() as i64;
                if k.abs() > nterms {
                    return Err(malformed(format!(
                        "input {} has {nterms} MFs, not {}",
                        i + 1,
                        k.abs()
                    )));
                }
                let mut hedges = [Hedge::Not; MAX_HEDGES];
                hedges[0] = Hedge::Not;
                rule.push(Token::Is {
                    var: Var::Input(i as u8),
                    term: (k.abs() - 1) as u8,
                    hedges,
                    n_hedges: u8::from(k < 0),
                })
                .map_err(|e| malformed(e.to_string()))?;
                count += 1;
                if count > 1 {
                    rule.push(if conn == 1 { Token::And } else { Token::Or })
                        .map_err(|e| malformed(e.to_string()))?;
                }
            }
            if count == 0 {
                return Err(malformed("every antecedent index is 0".into()));
            }
            for (o, &k) in idx[ni..].iter().enumerate() {
                if k == 0 {
                    continue;
                }
                let nterms = outputs[o].terms.len() as i64;
                if k.abs() > nterms {
                    return Err(malformed(format!(
                        "output {} has {nterms} MFs, not {}",
                        o + 1,
                        k.abs()
                    )));
                }
                if k < 0 {
                    return Err(malformed(format!(
                        "a negative consequent index ({k}, NOT of an output MF) is not supported"
                    )));
                }
                rule.conclude(Conclusion {
                    output: o as u8,
                    term: (k - 1) as u8,
                    hedges: [Hedge::Not; MAX_HEDGES],
                    n_hedges: 0,
                })
                .map_err(|e| malformed(e.to_string()))?;
            }
            b.engine
                .add_rule(0, rule)
                .map_err(|e| malformed(e.to_string()))?;
        }
        Ok(b.finish())
    }

    /// Writes the system as MATLAB `.fis`, or says what `.fis` cannot express
    /// (reading the text back gives the same outputs).
    pub fn to_fis(&self) -> Result<String, String> {
        let e = self.core();
        let n = self.names();
        if e.n_blocks() != 1 {
            return Err(format!(
                "{} rule blocks: .fis has one rule list",
                e.n_blocks()
            ));
        }
        let Some(block) = e.block(0) else {
            return Err("no rule block".into());
        };
        if block.activation != Activation::General {
            return Err("only General activation has a .fis form".into());
        }
        let first = e.output(0).ok_or("no output")?;
        let weighted = first.defuzzifier.resolution().is_none();
        for o in 0..e.n_outputs() {
            let v = e.output(o).ok_or("no output")?;
            if v.defuzzifier != first.defuzzifier
                || v.aggregation != first.aggregation
                || v.grid != Grid::Endpoints
            {
                return Err(format!(
                    "output `{}`: .fis has one defuzzifier and aggregation for all outputs, \
                     over MATLAB's grid (this output is on fuzzylite's midpoint grid or differs)",
                    n.outputs[o]
                ));
            }
            if v.lock_previous || v.lock_range {
                return Err(format!(
                    "output `{}`: lock-previous / lock-range have no .fis form",
                    n.outputs[o]
                ));
            }
            let mid = 0.5 * (v.min + v.max);
            if v.default.to_bits() != mid.to_bits() {
                return Err(format!(
                    "output `{}`: default {} (a .fis output with no rule fired is the middle of \
                     its range, {})",
                    n.outputs[o],
                    write_number(v.default),
                    write_number(mid)
                ));
            }
        }
        for i in 0..e.n_inputs() {
            if !e.input(i).is_some_and(|v| v.lock_range) {
                return Err(format!(
                    "input `{}` is not clamped to its range (.fis inputs are)",
                    n.inputs[i]
                ));
            }
        }
        let kind = match first.defuzzifier {
            Defuzzifier::WeightedAverage(WeightedType::Tsukamoto)
            | Defuzzifier::WeightedSum(WeightedType::Tsukamoto) => "tsukamoto",
            Defuzzifier::WeightedAverage(_) | Defuzzifier::WeightedSum(_) => "sugeno",
            _ => "mamdani",
        };
        let defuzz = match first.defuzzifier {
            Defuzzifier::Centroid(_) => "centroid",
            Defuzzifier::Bisector(_) => "bisector",
            Defuzzifier::MeanOfMaximum(_) => "mom",
            Defuzzifier::SmallestOfMaximum(_) => "som",
            Defuzzifier::LargestOfMaximum(_) => "lom",
            Defuzzifier::WeightedAverage(_) => "wtaver",
            Defuzzifier::WeightedSum(_) => "wtsum",
        };
        // rules: flat and/or of inputs (NOT only), one term per output
        let mut rule_lines = Vec::new();
        let mut conn = None;
        for (r, rule) in e.rule_list().enumerate() {
            let mut idx = vec![0i64; e.n_inputs() + e.n_outputs()];
            let mut c = None;
            for t in rule.tokens() {
                match *t {
                    Token::Is {
                        var: Var::Input(i),
                        term,
                        hedges,
                        n_hedges,
                    } => {
                        let neg = match &hedges[..n_hedges as usize] {
                            [] => false,
                            [Hedge::Not] => true,
                            _ => {
                                return Err(format!(
                                    "rule {}: hedges other than a single `not` have no .fis form",
                                    r + 1
                                ))
                            }
                        };
                        let slot = &mut idx[i as usize];
                        if *slot != 0 {
                            return Err(format!(
                                "rule {}: input `{}` twice has no .fis form",
                                r + 1,
                                n.inputs[i as usize]
                            ));
                        }
                        *slot = (term as i64 + 1) * if neg { -1 } else { 1 };
                    }
                    Token::Is { .. } => {
                        return Err(format!(
                            "rule {}: a proposition on an output has no .fis form",
                            r + 1
                        ))
                    }
                    Token::And | Token::Or => {
                        let k = if *t == Token::And { 1 } else { 2 };
                        if c.is_some_and(|c| c != k) {
                            return Err(format!("rule {}: mixed and/or has no .fis form", r + 1));
                        }
                        c = Some(k);
                    }
                }
            }
            // flat postfix: a b op c op … (or a single proposition)
            let toks = rule.tokens();
            let flat = toks.len() == 1
                || (toks.len() >= 3
                    && !matches!(toks[0], Token::And | Token::Or)
                    && toks[1..].chunks(2).all(|w| {
                        w.len() == 2
                            && !matches!(w[0], Token::And | Token::Or)
                            && matches!(w[1], Token::And | Token::Or)
                    }));
            if !flat {
                return Err(format!("rule {}: nested and/or has no .fis form", r + 1));
            }
            for cl in rule.conclusions() {
                if cl.n_hedges > 0 {
                    return Err(format!(
                        "rule {}: hedges in the consequent have no .fis form",
                        r + 1
                    ));
                }
                idx[e.n_inputs() + cl.output as usize] = cl.term as i64 + 1;
            }
            let c = c.unwrap_or(1);
            conn = Some(c);
            let a: Vec<String> = idx[..e.n_inputs()].iter().map(|k| k.to_string()).collect();
            let z: Vec<String> = idx[e.n_inputs()..].iter().map(|k| k.to_string()).collect();
            rule_lines.push(format!(
                "{}, {} ({}) : {c}",
                a.join(" "),
                z.join(" "),
                write_number(rule.weight())
            ));
        }
        let _ = conn;
        let mut s = String::new();
        let _ = writeln!(s, "[System]");
        let _ = writeln!(s, "Name='{}'", n.engine);
        let _ = writeln!(s, "Type='{kind}'");
        let _ = writeln!(s, "Version=2.0");
        let _ = writeln!(s, "NumInputs={}", e.n_inputs());
        let _ = writeln!(s, "NumOutputs={}", e.n_outputs());
        let _ = writeln!(s, "NumRules={}", e.n_rules());
        let _ = writeln!(
            s,
            "AndMethod='{}'",
            block.conjunction.map_or("min", tnorm_out)
        );
        let _ = writeln!(
            s,
            "OrMethod='{}'",
            block.disjunction.map_or("max", snorm_out)
        );
        let _ = writeln!(
            s,
            "ImpMethod='{}'",
            block.implication.map_or("prod", tnorm_out)
        );
        let _ = writeln!(
            s,
            "AggMethod='{}'",
            first.aggregation.map_or("sum", snorm_out)
        );
        let _ = writeln!(s, "DefuzzMethod='{defuzz}'");
        if let Some(p) = first.defuzzifier.resolution() {
            if p != 101 {
                let _ = writeln!(s, "NumPoints={p}");
            }
        }
        let var = |s: &mut String, header: String, name: &str, lo: f64, hi: f64, v: Var| {
            let _ = writeln!(s, "\n{header}");
            let _ = writeln!(s, "Name='{name}'");
            let _ = writeln!(s, "Range=[{} {}]", write_number(lo), write_number(hi));
            let terms = e.terms(v);
            let _ = writeln!(s, "NumMFs={}", terms.len());
            for (k, t) in terms.iter().enumerate() {
                let p: Vec<f64> = match t.kind() {
                    TermKind::Discrete | TermKind::Linear => e.pooled(t).to_vec(),
                    _ => t.params().to_vec(),
                };
                let (ty, mut p) = mf_out(t.kind(), &p);
                if t.kind().has_height() && t.height() != 1.0 {
                    p.push(t.height());
                }
                let p: Vec<String> = p.iter().map(|&x| write_number(x)).collect();
                let _ = writeln!(
                    s,
                    "MF{}='{}':'{ty}',[{}]",
                    k + 1,
                    n.terms(v).get(k).map_or("?", String::as_str),
                    p.join(" ")
                );
            }
        };
        for i in 0..e.n_inputs() {
            let v = e.input(i).ok_or("no input")?;
            var(
                &mut s,
                format!("[Input{}]", i + 1),
                &n.inputs[i],
                v.min,
                v.max,
                Var::Input(i as u8),
            );
        }
        for o in 0..e.n_outputs() {
            let v = e.output(o).ok_or("no output")?;
            var(
                &mut s,
                format!("[Output{}]", o + 1),
                &n.outputs[o],
                v.min,
                v.max,
                Var::Output(o as u8),
            );
        }
        let _ = writeln!(s, "\n[Rules]");
        for l in rule_lines {
            let _ = writeln!(s, "{l}");
        }
        let _ = weighted;
        Ok(s)
    }
}
