//! The fuzzy-system schema of `INTERFACE.md` ("Fuzzy systems") as serde
//! types, and how a spec becomes a core [`Fis`].

use std::fmt;

use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};

use forcectl_core::error::ParamErrorKind;
use forcectl_core::fuzzy::{
    Aggregation, AndOp, Connective, Defuzzifier, Fis, FuzzyError, Implication, Kind, Mf, MfKind,
    Operators, OrOp, Rule,
};

use super::rules::{parse_rule, RuleError};

/// `kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum KindName {
    /// Mamdani.
    #[default]
    Mamdani,
    /// Zero-order Sugeno.
    Sugeno,
}

/// `and`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AndName {
    /// `min`.
    Min,
    /// `product`.
    Product,
}

/// `or`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OrName {
    /// `max`.
    Max,
    /// `probsum`.
    Probsum,
}

/// `implication`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ImplicationName {
    /// `min`.
    #[default]
    Min,
    /// `product`.
    Product,
}

/// `aggregation`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AggregationName {
    /// `max`.
    #[default]
    Max,
    /// `sum` (bounded at 1).
    Sum,
}

/// `defuzzifier`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DefuzzifierName {
    /// `centroid`.
    Centroid,
    /// `bisector`.
    Bisector,
    /// `mom`.
    Mom,
    /// `som`.
    Som,
    /// `lom`.
    Lom,
    /// `weighted_average`.
    WeightedAverage,
}

fn one() -> f64 {
    1.0
}

fn default_resolution() -> usize {
    101
}

/// One fuzzy set: `{ name = "N", mf = "triangle", params = [...] }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetSpec {
    /// The label.
    pub name: String,
    /// The membership function's name (`triangle`, `gaussian`, …).
    pub mf: String,
    /// Its parameters, in the order of `INTERFACE.md`.
    pub params: Vec<f64>,
}

/// An `[[inputs]]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputSpec {
    /// The name rules use.
    pub name: String,
    /// `[lo, hi]`, `lo < hi`: the input (× gain) is clamped to it.
    pub range: [f64; 2],
    /// The input is multiplied by it first (default 1).
    #[serde(default = "one")]
    pub gain: f64,
    /// The sets.
    pub sets: Vec<SetSpec>,
}

/// An `[[outputs]]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// The name rules use.
    pub name: String,
    /// `[lo, hi]`: the Mamdani grid spans it, both ends included.
    pub range: [f64; 2],
    /// The defuzzified value is multiplied by it (default 1).
    #[serde(default = "one")]
    pub gain: f64,
    /// Returned (not multiplied by the gain) when no rule fires (default 0).
    #[serde(default)]
    pub default: f64,
    /// The sets (`constant` for Sugeno).
    pub sets: Vec<SetSpec>,
    /// Rules written after an `[[outputs]]` header land in that table in TOML
    /// (as in the example of `INTERFACE.md`): they are accepted here and
    /// appended to the system's rules, in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rules: Vec<RuleSpec>,
}

/// A fuzzy associative memory: `cells[i][j]` is the output set of the rule
/// `if ROWS is row_sets[i] and COLS is col_sets[j]`, `"-"` for none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSpec {
    /// The input whose sets label the rows.
    pub rows: String,
    /// The input whose sets label the columns.
    pub cols: String,
    /// The output the cells name sets of.
    pub output: String,
    /// The cells, one row per row set.
    pub cells: Vec<Vec<String>>,
    /// The row labels in table order (default: the row input's sets in order).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub row_sets: Option<Vec<String>>,
    /// The column labels in table order (default: the column input's sets in order).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub col_sets: Option<Vec<String>>,
    /// The weight of every rule of the table (default 1).
    #[serde(default = "one")]
    pub weight: f64,
}

/// One entry of `rules`: a rule as text or a table of rules.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum RuleSpec {
    /// `"if e is N and de is ZE then u is NM with 0.5"`.
    Text(String),
    /// `{ table = { rows = "de", cols = "e", output = "u", cells = [...] } }`.
    Table {
        /// The table.
        table: TableSpec,
    },
}

impl<'de> Deserialize<'de> for RuleSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Wrapped {
            table: TableSpec,
        }
        impl<'de> Visitor<'de> for V {
            type Value = RuleSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a rule as text (\"if e is N then u is P\") or { table = { ... } }")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<RuleSpec, E> {
                Ok(RuleSpec::Text(v.to_string()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<RuleSpec, A::Error> {
                let w = Wrapped::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(RuleSpec::Table { table: w.table })
            }
        }
        d.deserialize_any(V)
    }
}

/// A fuzzy system as the schema writes it (TOML, or the dict of
/// `forcectl.fuzzy.System.from_dict`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzySpec {
    /// `mamdani` (default) or `sugeno`.
    #[serde(default)]
    pub kind: KindName,
    /// Default `min` (mamdani) or `product` (sugeno: product inference).
    #[serde(default, rename = "and", skip_serializing_if = "Option::is_none")]
    pub and: Option<AndName>,
    /// Default `max` (mamdani) or `probsum` (sugeno).
    #[serde(default, rename = "or", skip_serializing_if = "Option::is_none")]
    pub or: Option<OrName>,
    /// Mamdani: `min` (default) or `product`.
    #[serde(default)]
    pub implication: ImplicationName,
    /// Mamdani: `max` (default) or `sum` (bounded at 1).
    #[serde(default)]
    pub aggregation: AggregationName,
    /// Default `centroid` (mamdani) or `weighted_average` (sugeno).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub defuzzifier: Option<DefuzzifierName>,
    /// Mamdani grid points over each output range, both ends included (default 101, MATLAB's).
    #[serde(default = "default_resolution")]
    pub resolution: usize,
    /// The inputs.
    pub inputs: Vec<InputSpec>,
    /// The outputs.
    pub outputs: Vec<OutputSpec>,
    /// The rules: text or tables.
    #[serde(default)]
    pub rules: Vec<RuleSpec>,
}

/// A build error: where (a key path under the spec, and a byte offset inside
/// that value when it is a rule text) and what.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BuildError {
    /// Key path, e.g. `inputs[0].sets[2].params[1]` or `rules[3]`.
    pub path: String,
    /// Byte offset inside the string value at `path` (rule texts).
    pub offset: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl BuildError {
    fn at(path: impl Into<String>, message: impl fmt::Display) -> Self {
        Self {
            path: path.into(),
            offset: None,
            message: message.to_string(),
        }
    }
}

/// The names that go with a built system (the core holds indices only).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Names {
    /// Input names.
    pub inputs: Vec<String>,
    /// Set labels of each input.
    pub input_sets: Vec<Vec<String>>,
    /// Output names.
    pub outputs: Vec<String>,
    /// Set labels of each output.
    pub output_sets: Vec<Vec<String>>,
}

impl Names {
    pub(crate) fn input(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|n| n == name)
    }
    pub(crate) fn output(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|n| n == name)
    }
}

/// The path of the parameter a `ParamError` names, when it names one.
fn param_path(base: &str, kind: MfKind, e: &FuzzyError) -> String {
    if let FuzzyError::Param(p) = e {
        let field = p.field();
        if let Some(i) = kind.param_names().iter().position(|n| *n == field) {
            return format!("{base}.params[{i}]");
        }
    }
    format!("{base}.params")
}

fn mf_message(kind: MfKind, e: &FuzzyError) -> String {
    match e {
        FuzzyError::Param(p) if p.kind() == ParamErrorKind::NotPositive => {
            format!(
                "`{}`: `{}` must be greater than zero",
                kind.name(),
                p.field()
            )
        }
        other => format!("`{}`: {other}", kind.name()),
    }
}

fn build_sets(
    base: &str,
    sets: &[SetSpec],
    mut add: impl FnMut(Mf<f64>) -> Result<usize, FuzzyError>,
) -> Result<Vec<String>, BuildError> {
    let mut names: Vec<String> = Vec::new();
    for (k, s) in sets.iter().enumerate() {
        let here = format!("{base}.sets[{k}]");
        if names.contains(&s.name) {
            return Err(BuildError::at(
                format!("{here}.name"),
                format!("set `{}` is defined twice", s.name),
            ));
        }
        let kind = MfKind::from_name(&s.mf).ok_or_else(|| {
            let all: Vec<&str> = MfKind::ALL.iter().map(|k| k.name()).collect();
            BuildError::at(
                format!("{here}.mf"),
                format!(
                    "unknown membership function `{}`, expected one of {}",
                    s.mf,
                    all.join(", ")
                ),
            )
        })?;
        let mf = Mf::new(kind, &s.params)
            .map_err(|e| BuildError::at(param_path(&here, kind, &e), mf_message(kind, &e)))?;
        add(mf).map_err(|e| match e {
            FuzzyError::Capacity { .. } => {
                BuildError::at(here.clone(), format!("{e} (set `{}`)", s.name))
            }
            _ => BuildError::at(format!("{here}.mf"), e),
        })?;
        names.push(s.name.clone());
    }
    Ok(names)
}

/// Builds the core system of `spec`, with the names that go with it.
pub fn build(spec: &FuzzySpec) -> Result<(Fis<f64>, Names), BuildError> {
    let kind = match spec.kind {
        KindName::Mamdani => Kind::Mamdani,
        KindName::Sugeno => Kind::Sugeno,
    };
    let sugeno = kind == Kind::Sugeno;
    let defuzzifier = match spec.defuzzifier {
        None if sugeno => Defuzzifier::WeightedAverage,
        None | Some(DefuzzifierName::Centroid) => Defuzzifier::Centroid,
        Some(DefuzzifierName::Bisector) => Defuzzifier::Bisector,
        Some(DefuzzifierName::Mom) => Defuzzifier::Mom,
        Some(DefuzzifierName::Som) => Defuzzifier::Som,
        Some(DefuzzifierName::Lom) => Defuzzifier::Lom,
        Some(DefuzzifierName::WeightedAverage) => Defuzzifier::WeightedAverage,
    };
    let ops = Operators {
        and: match spec.and {
            Some(AndName::Min) => AndOp::Min,
            Some(AndName::Product) => AndOp::Product,
            None if sugeno => AndOp::Product,
            None => AndOp::Min,
        },
        or: match spec.or {
            Some(OrName::Max) => OrOp::Max,
            Some(OrName::Probsum) => OrOp::ProbSum,
            None if sugeno => OrOp::ProbSum,
            None => OrOp::Max,
        },
        implication: match spec.implication {
            ImplicationName::Min => Implication::Min,
            ImplicationName::Product => Implication::Product,
        },
        aggregation: match spec.aggregation {
            AggregationName::Max => Aggregation::Max,
            AggregationName::Sum => Aggregation::Sum,
        },
        defuzzifier,
        resolution: spec.resolution,
    };
    let mut fis = Fis::<f64>::new(kind, ops).map_err(|e| match e {
        FuzzyError::Resolution => BuildError::at("resolution", e),
        _ => BuildError::at(
            "defuzzifier",
            format!(
                "{e} (this system is {})",
                if sugeno { "sugeno" } else { "mamdani" }
            ),
        ),
    })?;
    let mut names = Names::default();
    if spec.inputs.is_empty() {
        return Err(BuildError::at(
            "inputs",
            "a fuzzy system needs at least one input",
        ));
    }
    if spec.outputs.is_empty() {
        return Err(BuildError::at(
            "outputs",
            "a fuzzy system needs at least one output",
        ));
    }
    for (i, v) in spec.inputs.iter().enumerate() {
        let base = format!("inputs[{i}]");
        if names.input(&v.name).is_some() {
            return Err(BuildError::at(
                format!("{base}.name"),
                format!("input `{}` is defined twice", v.name),
            ));
        }
        let idx = fis
            .add_input(v.range[0], v.range[1], v.gain)
            .map_err(|e| match e {
                FuzzyError::EmptyRange => BuildError::at(
                    format!("{base}.range"),
                    format!(
                        "empty or reversed range [{}, {}]: need lo < hi",
                        v.range[0], v.range[1]
                    ),
                ),
                FuzzyError::Capacity { .. } => BuildError::at(base.clone(), e),
                _ => BuildError::at(format!("{base}.gain"), e),
            })?;
        let sets = build_sets(&base, &v.sets, |mf| fis.add_input_set(idx, mf))?;
        names.inputs.push(v.name.clone());
        names.input_sets.push(sets);
    }
    for (o, v) in spec.outputs.iter().enumerate() {
        let base = format!("outputs[{o}]");
        if names.output(&v.name).is_some() || names.input(&v.name).is_some() {
            return Err(BuildError::at(
                format!("{base}.name"),
                format!("variable `{}` is defined twice", v.name),
            ));
        }
        let idx = fis
            .add_output(v.range[0], v.range[1], v.gain, v.default)
            .map_err(|e| match e {
                FuzzyError::EmptyRange => BuildError::at(
                    format!("{base}.range"),
                    format!(
                        "empty or reversed range [{}, {}]: need lo < hi",
                        v.range[0], v.range[1]
                    ),
                ),
                FuzzyError::Capacity { .. } => BuildError::at(base.clone(), e),
                FuzzyError::Param(p)
                    if p.kind() == ParamErrorKind::NotFinite && p.field() == "default" =>
                {
                    BuildError::at(format!("{base}.default"), e)
                }
                _ => BuildError::at(format!("{base}.gain"), e),
            })?;
        let sets = build_sets(&base, &v.sets, |mf| fis.add_output_set(idx, mf))?;
        names.outputs.push(v.name.clone());
        names.output_sets.push(sets);
    }
    let all = spec
        .rules
        .iter()
        .enumerate()
        .map(|(r, rule)| (format!("rules[{r}]"), rule))
        .chain(spec.outputs.iter().enumerate().flat_map(|(o, out)| {
            out.rules
                .iter()
                .enumerate()
                .map(move |(r, rule)| (format!("outputs[{o}].rules[{r}]"), rule))
        }));
    for (base, rule) in all {
        match rule {
            RuleSpec::Text(text) => {
                let parsed =
                    parse_rule(text, &names).map_err(|RuleError { offset, message }| {
                        BuildError {
                            path: base.clone(),
                            offset: Some(offset),
                            message,
                        }
                    })?;
                fis.add_rule(parsed)
                    .map_err(|e| BuildError::at(base.clone(), e))?;
            }
            RuleSpec::Table { table } => {
                add_table(&mut fis, &names, table, &format!("{base}.table"))?
            }
        }
    }
    Ok((fis, names))
}

fn add_table(
    fis: &mut Fis<f64>,
    names: &Names,
    t: &TableSpec,
    base: &str,
) -> Result<(), BuildError> {
    let var = |name: &str, key: &str| {
        names.input(name).ok_or_else(|| {
            BuildError::at(format!("{base}.{key}"), format!("unknown input `{name}`"))
        })
    };
    let ri = var(&t.rows, "rows")?;
    let ci = var(&t.cols, "cols")?;
    if ri == ci {
        return Err(BuildError::at(
            format!("{base}.cols"),
            "rows and cols name the same input",
        ));
    }
    let oi = names.output(&t.output).ok_or_else(|| {
        BuildError::at(
            format!("{base}.output"),
            format!("unknown output `{}`", t.output),
        )
    })?;
    let labels =
        |given: &Option<Vec<String>>, input: usize, key: &str| -> Result<Vec<usize>, BuildError> {
            let sets = &names.input_sets[input];
            match given {
                None => Ok((0..sets.len()).collect()),
                Some(list) => list
                    .iter()
                    .enumerate()
                    .map(|(k, l)| {
                        sets.iter().position(|s| s == l).ok_or_else(|| {
                            BuildError::at(
                                format!("{base}.{key}[{k}]"),
                                format!(
                                    "input `{}` has no set `{l}` (it has {})",
                                    names.inputs[input],
                                    sets.join(", ")
                                ),
                            )
                        })
                    })
                    .collect(),
            }
        };
    let rows = labels(&t.row_sets, ri, "row_sets")?;
    let cols = labels(&t.col_sets, ci, "col_sets")?;
    if t.cells.len() != rows.len() {
        return Err(BuildError::at(
            format!("{base}.cells"),
            format!(
                "{} rows given, `{}` has {} row labels",
                t.cells.len(),
                t.rows,
                rows.len()
            ),
        ));
    }
    let out_sets = &names.output_sets[oi];
    for (i, row) in t.cells.iter().enumerate() {
        if row.len() != cols.len() {
            return Err(BuildError::at(
                format!("{base}.cells[{i}]"),
                format!(
                    "{} cells given, `{}` has {} column labels",
                    row.len(),
                    t.cols,
                    cols.len()
                ),
            ));
        }
        for (j, cell) in row.iter().enumerate() {
            let here = format!("{base}.cells[{i}][{j}]");
            if cell.trim() == "-" {
                continue;
            }
            let s = out_sets
                .iter()
                .position(|s| s == cell.trim())
                .ok_or_else(|| {
                    BuildError::at(
                        here.clone(),
                        format!(
                            "output `{}` has no set `{cell}` (it has {})",
                            t.output,
                            out_sets.join(", ")
                        ),
                    )
                })?;
            let rule = Rule::new(Connective::And, t.weight)
                .and_then(|r| r.when(ri, rows[i]))
                .and_then(|r| r.when(ci, cols[j]))
                .and_then(|r| r.then(oi, s))
                .map_err(|e| BuildError::at(format!("{base}.weight"), e))?;
            fis.add_rule(rule)
                .map_err(|e| BuildError::at(here.clone(), e))?;
        }
    }
    Ok(())
}
