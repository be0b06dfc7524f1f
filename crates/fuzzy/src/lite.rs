//! fuzzylite's FLL (and the `.fis` files fuzzylite reads and writes) onto
//! [`forcectl_core::fuzzy::fl`], the engine with fuzzylite's semantics:
//! reader, writer, and the system that evaluates.
//!
//! [`Lite::from_fll`] reads everything fuzzylite's `FllImporter` reads except
//! `Function` terms (refused with their line): every other term with its
//! height, hedges, every t-norm and s-norm, every activation method, several
//! rule blocks, rules with `and`/`or`/parentheses/`with` weights, and the
//! output options. [`Lite::to_fll`] writes it back so that reading the text
//! gives the same engine (numbers in shortest round-trip form).
//! [`Lite::from_fis`] / [`Lite::to_fis`] do the same for MATLAB's `.fis` as
//! fuzzylite's `FisImporter` / `FisExporter` map it.

use std::fmt::Write as _;
use std::path::PathBuf;

use forcectl_config::{ConfigError, Place};

use super::lite_rules::{parse_rule, rule_text};
use forcectl_core::fuzzy::fl::{
    Activation, Block, Comparator, Defuzzifier, Grid, Input, Lite as Engine, LiteState, Output,
    SNorm, TNorm, Term, TermKind, Var, WeightedType,
};

/// Names and texts that go with an engine (the core holds indices only).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LiteNames {
    /// The engine's name.
    pub engine: String,
    /// Description lines of the engine.
    pub description: String,
    /// Input names.
    pub inputs: Vec<String>,
    /// Term names of each input.
    pub input_terms: Vec<Vec<String>>,
    /// Output names.
    pub outputs: Vec<String>,
    /// Term names of each output.
    pub output_terms: Vec<Vec<String>>,
    /// Rule block names.
    pub blocks: Vec<String>,
}

impl LiteNames {
    pub(crate) fn var(&self, name: &str) -> Option<Var> {
        if let Some(i) = self.inputs.iter().position(|n| n == name) {
            return Some(Var::Input(i as u8));
        }
        self.outputs
            .iter()
            .position(|n| n == name)
            .map(|o| Var::Output(o as u8))
    }
    pub(crate) fn terms(&self, v: Var) -> &[String] {
        match v {
            Var::Input(i) => self.input_terms.get(i as usize).map_or(&[], Vec::as_slice),
            Var::Output(o) => self.output_terms.get(o as usize).map_or(&[], Vec::as_slice),
        }
    }
    pub(crate) fn var_name(&self, v: Var) -> &str {
        match v {
            Var::Input(i) => self.inputs.get(i as usize).map_or("?", String::as_str),
            Var::Output(o) => self.outputs.get(o as usize).map_or("?", String::as_str),
        }
    }
}

/// A fuzzy system with fuzzylite's semantics: engine, state (previous values
/// for `lock-previous`) and names.
#[derive(Debug, Clone)]
pub struct Lite {
    engine: Box<Engine<f64>>,
    state: Box<LiteState<f64>>,
    names: LiteNames,
}

fn placed(file: &Option<PathBuf>, line: usize, column: usize, message: String) -> ConfigError {
    ConfigError {
        place: Some(Place {
            file: file.clone(),
            line,
            column,
        }),
        file: file.clone(),
        message,
    }
}

/// A number as fuzzylite's `to_float` reads it (`nan`, `inf`, `-inf` too).
pub(crate) fn number(s: &str) -> Option<f64> {
    match s.to_ascii_lowercase().as_str() {
        "nan" | "-nan" => Some(f64::NAN),
        "inf" | "+inf" | "infinity" => Some(f64::INFINITY),
        "-inf" | "-infinity" => Some(f64::NEG_INFINITY),
        _ => s.parse::<f64>().ok(),
    }
}

/// A number written so that [`number`] reads it back exactly.
pub(crate) fn write_number(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x == f64::INFINITY {
        "inf".into()
    } else if x == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        format!("{x}")
    }
}

/// A term as read from a file, before it is put in the engine.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TermSpec {
    pub name: String,
    pub kind: TermKind,
    pub params: Vec<f64>,
    pub height: f64,
}

/// Parses FLL's `TYPE p1 p2 … [height]` for a term.
pub(crate) fn term_spec(name: &str, ty: &str, params: &[&str]) -> Result<TermSpec, String> {
    if ty == "Function" {
        return Err(format!(
            "term `{name}`: fuzzylite's `Function` terms (formulas evaluated at run time) are not \
             supported: forcectl's engine evaluates without allocating and has no expression \
             interpreter; write the formula as a Discrete or Linear term"
        ));
    }
    let kind = TermKind::from_name(ty).ok_or_else(|| {
        let all: Vec<&str> = TermKind::ALL.iter().map(|k| k.name()).collect();
        format!(
            "unknown term type `{ty}` (term `{name}`), expected one of {}",
            all.join(", ")
        )
    })?;
    let mut p = Vec::with_capacity(params.len());
    for s in params {
        p.push(number(s).ok_or_else(|| format!("malformed number `{s}` in term `{name}`"))?);
    }
    let mut height = 1.0;
    match kind.arity() {
        Some(n) => {
            if kind.has_height() && p.len() == n + 1 {
                height = p.pop().unwrap_or(1.0);
            }
            if p.len() != n {
                return Err(format!(
                    "term `{name}`: `{ty}` takes {n} parameters{}, got {}",
                    if kind.has_height() {
                        format!(" (or {} with the height)", n + 1)
                    } else {
                        String::new()
                    },
                    params.len()
                ));
            }
        }
        None if kind == TermKind::Discrete => {
            if p.len() % 2 == 1 {
                height = p.pop().unwrap_or(1.0);
            }
            if p.is_empty() {
                return Err(format!("term `{name}`: Discrete needs x y pairs"));
            }
        }
        None => {}
    }
    Ok(TermSpec {
        name: name.to_string(),
        kind,
        params: p,
        height,
    })
}

/// A system under construction, shared by the FLL and .fis readers.
pub(crate) struct Builder {
    pub engine: Box<Engine<f64>>,
    pub names: LiteNames,
}

impl Builder {
    pub fn new() -> Self {
        Self {
            engine: Box::new(Engine::new()),
            names: LiteNames::default(),
        }
    }

    pub fn add_term(&mut self, var: Var, t: &TermSpec) -> Result<(), String> {
        // fuzzylite accepts two terms of one name (juggler.fll has nine);
        // rules then name the last, as fuzzylite's rule loader finds it.
        match t.kind {
            TermKind::Discrete => {
                let pts: Vec<(f64, f64)> = t.params.chunks(2).map(|p| (p[0], p[1])).collect();
                self.engine.add_discrete(var, &pts, t.height)
            }
            TermKind::Linear => self.engine.add_linear(var, &t.params),
            k => Term::new(k, &t.params, t.height).and_then(|term| self.engine.add_term(var, term)),
        }
        .map_err(|e| format!("term `{}`: {e}", t.name))?;
        match var {
            Var::Input(i) => self.names.input_terms[i as usize].push(t.name.clone()),
            Var::Output(o) => self.names.output_terms[o as usize].push(t.name.clone()),
        }
        Ok(())
    }

    pub fn finish(self) -> Lite {
        Lite {
            engine: self.engine,
            state: Box::new(LiteState::new()),
            names: self.names,
        }
    }
}

fn tnorm(v: &str) -> Result<Option<TNorm>, String> {
    if v == "none" || v.is_empty() {
        return Ok(None);
    }
    TNorm::from_name(v).map(Some).ok_or_else(|| {
        let all: Vec<&str> = TNorm::ALL.iter().map(|k| k.name()).collect();
        format!(
            "unknown t-norm `{v}`, expected none or one of {}",
            all.join(", ")
        )
    })
}

fn snorm(v: &str) -> Result<Option<SNorm>, String> {
    if v == "none" || v.is_empty() {
        return Ok(None);
    }
    SNorm::from_name(v).map(Some).ok_or_else(|| {
        let all: Vec<&str> = SNorm::ALL.iter().map(|k| k.name()).collect();
        format!(
            "unknown s-norm `{v}`, expected none or one of {}",
            all.join(", ")
        )
    })
}

fn defuzzifier(v: &str) -> Result<Option<Defuzzifier>, String> {
    let mut parts = v.split_whitespace();
    let name = parts.next().unwrap_or("none");
    let arg = parts.next();
    if parts.next().is_some() {
        return Err(format!("malformed defuzzifier `{v}`"));
    }
    let res = || -> Result<usize, String> {
        match arg {
            None => Ok(1000),
            Some(r) => r
                .parse::<usize>()
                .map_err(|_| format!("malformed defuzzifier resolution `{r}`")),
        }
    };
    let wt = || -> Result<WeightedType, String> {
        match arg {
            None | Some("Automatic") => Ok(WeightedType::Automatic),
            Some("TakagiSugeno") => Ok(WeightedType::TakagiSugeno),
            Some("Tsukamoto") => Ok(WeightedType::Tsukamoto),
            Some(o) => Err(format!(
                "unknown weighted type `{o}` (Automatic, TakagiSugeno, Tsukamoto)"
            )),
        }
    };
    Ok(Some(match name {
        "none" => return Ok(None),
        "Centroid" => Defuzzifier::Centroid(res()?),
        "Bisector" => Defuzzifier::Bisector(res()?),
        "MeanOfMaximum" => Defuzzifier::MeanOfMaximum(res()?),
        "SmallestOfMaximum" => Defuzzifier::SmallestOfMaximum(res()?),
        "LargestOfMaximum" => Defuzzifier::LargestOfMaximum(res()?),
        "WeightedAverage" => Defuzzifier::WeightedAverage(wt()?),
        "WeightedSum" => Defuzzifier::WeightedSum(wt()?),
        other => {
            return Err(format!(
                "unknown defuzzifier `{other}` (Centroid, Bisector, MeanOfMaximum, \
                 SmallestOfMaximum, LargestOfMaximum, WeightedAverage, WeightedSum)"
            ))
        }
    }))
}

fn activation(v: &str) -> Result<Activation<f64>, String> {
    let parts: Vec<&str> = v.split_whitespace().collect();
    let int = |s: Option<&&str>, d: usize| -> Result<usize, String> {
        s.map_or(Ok(d), |s| {
            s.parse()
                .map_err(|_| format!("malformed rule count `{s}` in activation `{v}`"))
        })
    };
    let num = |s: Option<&&str>, d: f64| -> Result<f64, String> {
        s.map_or(Ok(d), |s| {
            number(s).ok_or_else(|| format!("malformed threshold `{s}` in activation `{v}`"))
        })
    };
    Ok(match parts.first().copied().unwrap_or("none") {
        "none" | "General" => Activation::General,
        "First" => Activation::First {
            rules: int(parts.get(1), 1)?,
            threshold: num(parts.get(2), 0.0)?,
        },
        "Last" => Activation::Last {
            rules: int(parts.get(1), 1)?,
            threshold: num(parts.get(2), 0.0)?,
        },
        "Highest" => Activation::Highest {
            rules: int(parts.get(1), 1)?,
        },
        "Lowest" => Activation::Lowest {
            rules: int(parts.get(1), 1)?,
        },
        "Proportional" => Activation::Proportional,
        "Threshold" => Activation::Threshold {
            comparator: match parts.get(1) {
                None => Comparator::Gt,
                Some(s) => Comparator::from_symbol(s)
                    .ok_or_else(|| format!("unknown comparator `{s}` (<, <=, ==, !=, >=, >)"))?,
            },
            threshold: num(parts.get(2), 0.0)?,
        },
        other => {
            return Err(format!(
                "unknown activation `{other}` (General, First, Last, Highest, Lowest, \
                 Proportional, Threshold)"
            ))
        }
    })
}

fn activation_text(a: &Activation<f64>) -> String {
    match *a {
        Activation::General => "General".into(),
        Activation::First { rules, threshold } => {
            format!("First {rules} {}", write_number(threshold))
        }
        Activation::Last { rules, threshold } => {
            format!("Last {rules} {}", write_number(threshold))
        }
        Activation::Highest { rules } => format!("Highest {rules}"),
        Activation::Lowest { rules } => format!("Lowest {rules}"),
        Activation::Proportional => "Proportional".into(),
        Activation::Threshold {
            comparator,
            threshold,
        } => format!(
            "Threshold {} {}",
            comparator.symbol(),
            write_number(threshold)
        ),
    }
}

#[derive(Clone, Copy)]
enum Section {
    None,
    Engine,
    Input(usize),
    Output(usize),
    Block(usize),
}

struct PendingOutput {
    out: Output<f64>,
    has_defuzzifier: bool,
    line: usize,
}

impl Lite {
    /// Reads a fuzzylite FLL text (`file` names it in errors; `None` is `<string>`).
    pub fn from_fll(text: &str, file: Option<PathBuf>) -> Result<Self, ConfigError> {
        let file = file.or_else(|| Some(PathBuf::from(super::STRING)));
        let fail = |line: usize, col: usize, m: String| placed(&file, line, col, m);
        let mut b = Builder::new();
        let mut section = Section::None;
        let mut inputs: Vec<Input<f64>> = Vec::new();
        let mut outputs: Vec<PendingOutput> = Vec::new();
        let mut blocks: Vec<Block<f64>> = Vec::new();
        // (block, line, column of the text, text)
        let mut rules: Vec<(usize, usize, usize, String)> = Vec::new();
        // terms: (var, line, col, spec) added once all variables are known
        let mut terms: Vec<(Var, usize, usize, TermSpec)> = Vec::new();

        for (n, raw) in text.lines().enumerate() {
            let line = n + 1;
            let content = match raw.find('#') {
                Some(i) => &raw[..i],
                None => raw,
            };
            let trimmed = content.trim();
            if trimmed.is_empty() {
                continue;
            }
            let col = content.len() - content.trim_start().len() + 1;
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
                let after = content.find(':').map_or(0, |i| i + 1);
                after + content[after..].find(value).unwrap_or(0) + 1
            };
            let bad = |m: String| fail(line, vcol, m);
            match key {
                "Engine" => {
                    b.names.engine = value.to_string();
                    section = Section::Engine;
                    continue;
                }
                "InputVariable" => {
                    if b.names.var(value).is_some() {
                        return Err(bad(format!("variable `{value}` is defined twice")));
                    }
                    inputs.push(Input {
                        min: f64::NEG_INFINITY,
                        max: f64::INFINITY,
                        lock_range: false,
                    });
                    b.names.inputs.push(value.to_string());
                    b.names.input_terms.push(Vec::new());
                    section = Section::Input(inputs.len() - 1);
                    continue;
                }
                "OutputVariable" => {
                    if b.names.var(value).is_some() {
                        return Err(bad(format!("variable `{value}` is defined twice")));
                    }
                    outputs.push(PendingOutput {
                        out: Output {
                            min: f64::NEG_INFINITY,
                            max: f64::INFINITY,
                            lock_range: false,
                            lock_previous: false,
                            default: f64::NAN,
                            aggregation: None,
                            defuzzifier: Defuzzifier::Centroid(1000),
                            grid: Grid::Midpoints,
                        },
                        has_defuzzifier: false,
                        line,
                    });
                    b.names.outputs.push(value.to_string());
                    b.names.output_terms.push(Vec::new());
                    section = Section::Output(outputs.len() - 1);
                    continue;
                }
                "RuleBlock" => {
                    blocks.push(Block {
                        conjunction: None,
                        disjunction: None,
                        implication: None,
                        activation: Activation::General,
                    });
                    b.names.blocks.push(value.to_string());
                    section = Section::Block(blocks.len() - 1);
                    continue;
                }
                _ => {}
            }
            let boolean = |v: &str| match v {
                "true" => Ok(true),
                "false" => Ok(false),
                _ => Err(bad(format!("`{key}` is true or false, not `{v}`"))),
            };
            match (section, key) {
                (Section::Engine, "description") => b.names.description = value.to_string(),
                (_, "description") => {}
                (_, "enabled") => {
                    if !boolean(value)? {
                        return Err(bad(
                            "disabled components (`enabled: false`) are not supported: \
                             remove the component instead"
                                .into(),
                        ));
                    }
                }
                (Section::Input(_) | Section::Output(_), "range") => {
                    let p: Vec<Option<f64>> = value.split_whitespace().map(number).collect();
                    let [Some(lo), Some(hi)] = p[..] else {
                        return Err(bad(format!(
                            "malformed FLL range `{value}`: expected two numbers"
                        )));
                    };
                    if lo.is_nan() || hi.is_nan() || lo > hi {
                        return Err(bad(format!("range `{value}`: need min <= max, not NaN")));
                    }
                    match section {
                        Section::Input(i) => {
                            inputs[i].min = lo;
                            inputs[i].max = hi;
                        }
                        Section::Output(o) => {
                            outputs[o].out.min = lo;
                            outputs[o].out.max = hi;
                        }
                        _ => {}
                    }
                }
                (Section::Input(i), "lock-range") => inputs[i].lock_range = boolean(value)?,
                (Section::Output(o), "lock-range") => outputs[o].out.lock_range = boolean(value)?,
                (Section::Output(o), "lock-previous" | "lock-valid") => {
                    outputs[o].out.lock_previous = boolean(value)?
                }
                (Section::Output(o), "default") => {
                    outputs[o].out.default =
                        number(value).ok_or_else(|| bad(format!("malformed default `{value}`")))?;
                }
                (Section::Output(o), "aggregation") => {
                    outputs[o].out.aggregation = snorm(value).map_err(bad)?;
                }
                (Section::Output(o), "defuzzifier") => match defuzzifier(value).map_err(bad)? {
                    Some(d) => {
                        outputs[o].out.defuzzifier = d;
                        outputs[o].has_defuzzifier = true;
                    }
                    None => outputs[o].has_defuzzifier = false,
                },
                (Section::Input(_) | Section::Output(_), "term") => {
                    let parts: Vec<&str> = value.split_whitespace().collect();
                    let (Some(name), Some(ty)) = (parts.first(), parts.get(1)) else {
                        return Err(bad(format!(
                            "malformed term `{value}`: expected `NAME TYPE parameters`"
                        )));
                    };
                    let spec = term_spec(name, ty, &parts[2..]).map_err(bad)?;
                    let var = match section {
                        Section::Input(i) => Var::Input(i as u8),
                        Section::Output(o) => Var::Output(o as u8),
                        _ => unreachable!(),
                    };
                    terms.push((var, line, vcol, spec));
                }
                (Section::Block(k), "conjunction") => {
                    blocks[k].conjunction = tnorm(value).map_err(bad)?
                }
                (Section::Block(k), "disjunction") => {
                    blocks[k].disjunction = snorm(value).map_err(bad)?
                }
                (Section::Block(k), "implication") => {
                    blocks[k].implication = tnorm(value).map_err(bad)?
                }
                (Section::Block(k), "activation") => {
                    blocks[k].activation = activation(value).map_err(bad)?
                }
                (Section::Block(k), "rule") => rules.push((k, line, vcol, value.to_string())),
                _ => {
                    return Err(fail(line, col, format!("unexpected FLL key `{key}` here")));
                }
            }
        }
        for (i, v) in inputs.into_iter().enumerate() {
            b.engine
                .add_input(v)
                .map_err(|e| fail(1, 1, format!("input `{}`: {e}", b.names.inputs[i])))?;
        }
        for (o, p) in outputs.iter().enumerate() {
            if !p.has_defuzzifier {
                return Err(fail(
                    p.line,
                    1,
                    format!(
                        "output `{}` has no defuzzifier (fuzzylite cannot compute it either)",
                        b.names.outputs[o]
                    ),
                ));
            }
            b.engine
                .add_output(p.out)
                .map_err(|e| fail(p.line, 1, format!("output `{}`: {e}", b.names.outputs[o])))?;
        }
        for (var, line, col, spec) in &terms {
            b.add_term(*var, spec).map_err(|m| fail(*line, *col, m))?;
        }
        for blk in &blocks {
            b.engine
                .add_block(*blk)
                .map_err(|e| fail(1, 1, e.to_string()))?;
        }
        for (k, line, col, text) in &rules {
            let rule = parse_rule(text, &b.names).map_err(|(off, m)| fail(*line, col + off, m))?;
            b.engine
                .add_rule(*k, rule)
                .map_err(|e| fail(*line, *col, format!("rule `{text}`: {e}")))?;
        }
        Ok(b.finish())
    }

    /// Reads a `.fll` or `.fis` file, by extension.
    pub fn from_file(path: &std::path::Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
            place: None,
            file: Some(path.to_path_buf()),
            message: format!("cannot read fuzzy system: {e}"),
        })?;
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("fll") => {
                Self::from_fll(&text, Some(path.to_path_buf()))
            }
            Some(e) if e.eq_ignore_ascii_case("fis") => {
                Self::from_fis(&text, Some(path.to_path_buf()))
            }
            _ => Err(ConfigError {
                place: None,
                file: Some(path.to_path_buf()),
                message: "expected a .fll (fuzzylite) or .fis (MATLAB) file".into(),
            }),
        }
    }

    /// Writes the system as FLL (reading it back gives the same engine), or
    /// says why FLL cannot express it (MATLAB's endpoint grid, from a `.fis`).
    pub fn to_fll(&self) -> Result<String, String> {
        let e = &*self.engine;
        let n = &self.names;
        for o in 0..e.n_outputs() {
            if e.output(o)
                .is_some_and(|v| v.grid == Grid::Endpoints && v.defuzzifier.resolution().is_some())
            {
                return Err(format!(
                    "output `{}` is sampled on MATLAB's grid (both ends of the range), which FLL                      cannot express: fuzzylite samples midpoints",
                    n.outputs[o]
                ));
            }
        }
        let mut s = String::new();
        let _ = writeln!(s, "Engine: {}", n.engine);
        if !n.description.is_empty() {
            let _ = writeln!(s, "  description: {}", n.description);
        }
        let bool_s = |b: bool| if b { "true" } else { "false" };
        let term_line = |s: &mut String, var: Var, k: usize, t: &Term<f64>| {
            let name = n.terms(var).get(k).map_or("?", String::as_str);
            let mut p: Vec<String> = match t.kind() {
                TermKind::Discrete | TermKind::Linear => {
                    e.pooled(t).iter().map(|&x| write_number(x)).collect()
                }
                _ => t.params().iter().map(|&x| write_number(x)).collect(),
            };
            if t.kind().has_height() && t.height() != 1.0 {
                p.push(write_number(t.height()));
            }
            let _ = writeln!(s, "  term: {name} {} {}", t.kind().name(), p.join(" "));
        };
        for i in 0..e.n_inputs() {
            let Some(v) = e.input(i) else { continue };
            let _ = writeln!(s, "InputVariable: {}", n.inputs[i]);
            let _ = writeln!(s, "  enabled: true");
            let _ = writeln!(
                s,
                "  range: {} {}",
                write_number(v.min),
                write_number(v.max)
            );
            let _ = writeln!(s, "  lock-range: {}", bool_s(v.lock_range));
            for (k, t) in e.terms(Var::Input(i as u8)).iter().enumerate() {
                term_line(&mut s, Var::Input(i as u8), k, t);
            }
        }
        for o in 0..e.n_outputs() {
            let Some(v) = e.output(o) else { continue };
            let _ = writeln!(s, "OutputVariable: {}", n.outputs[o]);
            let _ = writeln!(s, "  enabled: true");
            let _ = writeln!(
                s,
                "  range: {} {}",
                write_number(v.min),
                write_number(v.max)
            );
            let _ = writeln!(s, "  lock-range: {}", bool_s(v.lock_range));
            let _ = writeln!(
                s,
                "  aggregation: {}",
                v.aggregation.map_or("none", SNorm::name)
            );
            let d = match v.defuzzifier {
                Defuzzifier::WeightedAverage(t) | Defuzzifier::WeightedSum(t) => {
                    if t == WeightedType::Automatic {
                        v.defuzzifier.name().to_string()
                    } else {
                        format!("{} {}", v.defuzzifier.name(), t.name())
                    }
                }
                other => format!("{} {}", other.name(), other.resolution().unwrap_or(1000)),
            };
            let _ = writeln!(s, "  defuzzifier: {d}");
            let _ = writeln!(s, "  default: {}", write_number(v.default));
            let _ = writeln!(s, "  lock-previous: {}", bool_s(v.lock_previous));
            for (k, t) in e.terms(Var::Output(o as u8)).iter().enumerate() {
                term_line(&mut s, Var::Output(o as u8), k, t);
            }
        }
        for bk in 0..e.n_blocks() {
            let Some(blk) = e.block(bk) else { continue };
            let _ = writeln!(
                s,
                "RuleBlock: {}",
                n.blocks.get(bk).map_or("", String::as_str)
            );
            let _ = writeln!(s, "  enabled: true");
            let _ = writeln!(
                s,
                "  conjunction: {}",
                blk.conjunction.map_or("none", TNorm::name)
            );
            let _ = writeln!(
                s,
                "  disjunction: {}",
                blk.disjunction.map_or("none", SNorm::name)
            );
            let _ = writeln!(
                s,
                "  implication: {}",
                blk.implication.map_or("none", TNorm::name)
            );
            let _ = writeln!(s, "  activation: {}", activation_text(&blk.activation));
            for r in e.rule_list().filter(|r| r.block() == bk) {
                let _ = writeln!(s, "  rule: {}", rule_text(r, n));
            }
        }
        Ok(s)
    }

    /// Evaluates: one value per input in order (missing ones count as NaN),
    /// returns every output. The previous values stay for `lock-previous`.
    pub fn eval(&mut self, inputs: &[f64]) -> Vec<f64> {
        self.engine.evaluate(inputs, &mut self.state).to_vec()
    }

    /// Forgets the previous output values (fuzzylite's `Engine.restart`).
    pub fn restart(&mut self) {
        self.state.restart();
    }

    /// The core engine (evaluate it with your own [`LiteState`]).
    pub fn core(&self) -> &Engine<f64> {
        &self.engine
    }

    /// Names of the variables, terms and blocks.
    pub fn names(&self) -> &LiteNames {
        &self.names
    }

    /// The text of rule `r`.
    pub fn rule_text(&self, r: usize) -> Option<String> {
        self.engine.rule(r).map(|rule| rule_text(rule, &self.names))
    }
}
