//! # forcectl-fuzzy
//!
//! Fuzzy systems from files, onto the one engine of [`forcectl_core::fuzzy`]:
//! the TOML/dict schema of `INTERFACE.md` ("Fuzzy systems"), rules from text
//! and from fuzzy associative memory tables, import of fuzzylite FLL and
//! MATLAB `.fis` files, and [`sample`]: the control surface or curve and the
//! membership functions of a system, ready to draw.
//!
//! ```
//! let mut fis = forcectl_fuzzy::System::from_toml(r#"
//! kind = "sugeno"
//! [[inputs]]
//! name = "e"
//! range = [-1.0, 1.0]
//! sets = [ { name = "N", mf = "triangle", params = [-1.0, -1.0, 1.0] },
//!          { name = "P", mf = "triangle", params = [-1.0, 1.0, 1.0] } ]
//! [[outputs]]
//! name = "u"
//! range = [-1.0, 1.0]
//! sets = [ { name = "NB", mf = "constant", params = [-1.0] },
//!          { name = "PB", mf = "constant", params = [1.0] } ]
//! rules = [ "if e is N then u is NB", "if e is P then u is PB" ]
//! "#)?;
//! assert!((fis.eval(&[0.5])? - 0.5).abs() < 1e-12);
//! assert_eq!(fis.fired().len(), 2);
//! # Ok::<(), forcectl_config::ConfigError>(())
//! ```
//!
//! [`Lite`] is the other engine, [`forcectl_core::fuzzy::fl`]: fuzzylite's
//! semantics for FLL files (every term, hedge, norm, activation, rule blocks,
//! first-order Sugeno, Tsukamoto, NaN defaults, `lock-previous`) and MATLAB's
//! for `.fis` files onto it (`linear` outputs, every MATLAB MF), with writers
//! for both. The conventions below are those of [`System`].
//!
//! # Conventions (where the reference implementations differ)
//!
//! - **Grid.** Mamdani outputs are sampled at `x_i = lo + i·(hi − lo)/(n − 1)`,
//!   both ends included (MATLAB, and `numpy.linspace`). fuzzylite samples the
//!   midpoints `min + (i + ½)·(max − min)/n`; an FLL file is imported onto the
//!   same points by narrowing the output range by half a step at each end, so
//!   that forcectl and fuzzylite evaluate the same samples.
//! - **Centroid** is the discrete `Σ x_i μ_i / Σ μ_i` (MATLAB, fuzzylite);
//!   scikit-fuzzy's `defuzz` integrates the piecewise-linear μ instead.
//! - **Bisector** is MATLAB's: the first `x_k` whose running sum reaches half
//!   of `Σ μ_i`. fuzzylite takes the sample whose normalised running sum is
//!   nearest ½; scikit-fuzzy interpolates the area. FLL `Bisector` is mapped
//!   onto forcectl's (they can differ by a grid step).
//! - **som / lom** are the smallest / largest `x_i` at the maximum (fuzzylite,
//!   scikit-fuzzy); MATLAB's pick the one of smallest / largest |x|.
//! - **Sugeno** averages rule by rule, `Σ w_r z_r / Σ w_r`. fuzzylite 8 first
//!   groups the rules that share an output term with the output's
//!   aggregation operator (`none` = unbounded sum, which is the same thing for
//!   constant terms); an FLL Sugeno output with another aggregation is refused.
//! - **Clamping.** Inputs are always clamped to their range (fuzzylite only with
//!   `lock-range: true`).
//! - **Default.** An output's `default` is returned as is (not times the gain)
//!   when nothing fires; fuzzylite's `default: nan` imports as 0 ([`Lite`]
//!   keeps fuzzylite's NaN).
//! - **NaN input.** Any NaN input: no rule fires and every output is its default.

mod fis;
mod fll;
mod lite;
mod lite_fis;
mod lite_rules;
mod rules;
pub mod sample;
mod spec;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use forcectl_core::fuzzy::{Fis, FisFiring};
use rayon::prelude::*;

use forcectl_config::Locator;
use forcectl_config::{toml_error, ConfigError, Place};

pub use lite::{Lite, LiteNames};
pub use rules::{parse_rule, rule_text, RuleError};
pub use spec::{
    build, AggregationName, AndName, BuildError, DefuzzifierName, FuzzySpec, ImplicationName,
    InputSpec, KindName, Names, OrName, OutputSpec, RuleSpec, SetSpec, TableSpec,
};

/// What errors in a text without a file name it (`<string>:LINE:COL: …`).
pub const STRING: &str = "<string>";

/// [`System::eval_many`] spreads this many rows or more over every core.
const PARALLEL_ROWS: usize = 4096;

/// A fuzzy system ready to evaluate: the core engine, its last firing record
/// and the names of its variables and sets. What the Python binding wraps.
#[derive(Debug, Clone)]
pub struct System {
    fis: Box<Fis<f64>>,
    firing: Box<FisFiring<f64>>,
    names: Names,
}

/// Where build errors are placed.
pub(crate) enum Origin<'a> {
    /// No text (a dict): the message names the key path.
    Plain,
    /// A TOML text; `prefix` is the dotted path of the spec inside it.
    Toml {
        text: &'a str,
        locator: &'a Locator<'a>,
        prefix: &'a str,
    },
    /// A line-oriented file (FLL, .fis): key paths mapped to (line, column).
    Lines {
        file: Option<PathBuf>,
        places: &'a HashMap<String, (usize, usize)>,
    },
}

fn parent(path: &str) -> Option<&str> {
    let cut = path.rfind(['.', '['])?;
    Some(&path[..cut])
}

impl Origin<'_> {
    pub(crate) fn error(&self, e: BuildError) -> ConfigError {
        match self {
            Origin::Plain => ConfigError::new(format!("`{}`: {}", e.path, e.message)),
            Origin::Toml {
                text,
                locator,
                prefix,
            } => {
                let full = if prefix.is_empty() {
                    e.path.clone()
                } else {
                    format!("{prefix}.{}", e.path)
                };
                let Some(span) = locator.span(&full) else {
                    return locator.error(&full, &e.message);
                };
                let mut at = span.start;
                if let (Some(off), Some(raw)) = (e.offset, text.get(span.clone())) {
                    // A plain string literal maps byte for byte after its quote.
                    if (raw.starts_with('"') || raw.starts_with('\'')) && !raw.contains('\\') {
                        at = span.start + 1 + off;
                    }
                }
                ConfigError::at(
                    text,
                    locator.file().cloned(),
                    at,
                    format!("`{full}`: {}", e.message),
                )
            }
            Origin::Lines { file, places } => {
                let mut p = Some(e.path.as_str());
                while let Some(path) = p {
                    if let Some(&(line, col)) = places.get(path) {
                        let column = if path == e.path {
                            col + e.offset.unwrap_or(0)
                        } else {
                            col
                        };
                        return ConfigError {
                            place: Some(Place {
                                file: file.clone(),
                                line,
                                column,
                            }),
                            file: file.clone(),
                            message: e.message,
                        };
                    }
                    p = parent(path);
                }
                ConfigError {
                    place: None,
                    file: file.clone(),
                    message: e.message,
                }
            }
        }
    }
}

impl System {
    fn from_parts(fis: Fis<f64>, names: Names) -> Self {
        Self {
            fis: Box::new(fis),
            firing: Box::new(FisFiring::new()),
            names,
        }
    }

    pub(crate) fn build_with(spec: &FuzzySpec, origin: &Origin<'_>) -> Result<Self, ConfigError> {
        let (fis, names) = build(spec).map_err(|e| origin.error(e))?;
        Ok(Self::from_parts(fis, names))
    }

    /// Builds a system from a spec (a dict from Python); errors name the key path.
    pub fn from_spec(spec: &FuzzySpec) -> Result<Self, ConfigError> {
        Self::build_with(spec, &Origin::Plain)
    }

    /// Builds a system from a spec that was read from a TOML text, placing
    /// errors at their line and column; `prefix` is the spec's dotted path in
    /// that text (`"controller.fuzzy"`, or `""` for a file of its own).
    pub fn from_spec_located(
        spec: &FuzzySpec,
        text: &str,
        locator: &Locator<'_>,
        prefix: &str,
    ) -> Result<Self, ConfigError> {
        Self::build_with(
            spec,
            &Origin::Toml {
                text,
                locator,
                prefix,
            },
        )
    }

    /// Builds a system from a TOML text of the schema.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        Self::from_toml_in(text, Some(PathBuf::from(STRING)))
    }

    /// Like [`from_toml`](Self::from_toml), naming `file` in errors.
    pub fn from_toml_in(text: &str, file: Option<PathBuf>) -> Result<Self, ConfigError> {
        let spec: FuzzySpec =
            toml::from_str(text).map_err(|e| toml_error(text, file.clone(), &e))?;
        let locator = Locator::new(text, file);
        Self::from_spec_located(&spec, text, &locator, "")
    }

    /// Builds a system from the schema as JSON (how Python's `from_dict` can
    /// pass a dict through `json.dumps`).
    pub fn from_json(text: &str) -> Result<Self, ConfigError> {
        let spec: FuzzySpec = serde_json::from_str(text)
            .map_err(|e| ConfigError::new(format!("invalid fuzzy system: {e}")))?;
        Self::from_spec(&spec)
    }

    /// Imports a fuzzylite FLL text.
    /// Errors name `file`, or `<string>` when it is `None`.
    pub fn from_fll(text: &str, file: Option<PathBuf>) -> Result<Self, ConfigError> {
        fll::import(text, file.or_else(|| Some(PathBuf::from(STRING))))
    }

    /// Imports a MATLAB Fuzzy Logic Toolbox `.fis` text.
    /// Errors name `file`, or `<string>` when it is `None`.
    pub fn from_fis(text: &str, file: Option<PathBuf>) -> Result<Self, ConfigError> {
        fis::import(text, file.or_else(|| Some(PathBuf::from(STRING))))
    }

    /// Reads a file: `.toml` (the schema), `.fll` (fuzzylite) or `.fis` (MATLAB), by extension.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        let read = || {
            std::fs::read_to_string(path).map_err(|e| ConfigError {
                place: None,
                file: Some(path.to_path_buf()),
                message: format!("cannot read fuzzy system: {e}"),
            })
        };
        let file = Some(path.to_path_buf());
        match ext.as_str() {
            "toml" => Self::from_toml_in(&read()?, file),
            "fll" => Self::from_fll(&read()?, file),
            "fis" => Self::from_fis(&read()?, file),
            _ => Err(ConfigError {
                place: None,
                file,
                message: "unknown fuzzy-system format: expected a .toml, .fll or .fis file".into(),
            }),
        }
    }

    fn check_arity(&self, n: usize) -> Result<(), ConfigError> {
        let k = self.fis.n_inputs();
        if n != k {
            return Err(ConfigError::new(format!(
                "expected {k} input value(s) ({}), got {n}",
                self.names.inputs.join(", ")
            )));
        }
        Ok(())
    }

    /// Evaluates the system and returns its first output. `inputs` must hold
    /// one value per input, in order. See [`fired`](Self::fired).
    pub fn eval(&mut self, inputs: &[f64]) -> Result<f64, ConfigError> {
        self.check_arity(inputs.len())?;
        Ok(self.fis.evaluate(inputs, &mut self.firing).first())
    }

    /// Evaluates the system and returns every output.
    pub fn eval_outputs(&mut self, inputs: &[f64]) -> Result<Vec<f64>, ConfigError> {
        self.check_arity(inputs.len())?;
        Ok(self
            .fis
            .evaluate(inputs, &mut self.firing)
            .as_slice()
            .to_vec())
    }

    /// Evaluates `rows` (row-major, `k` = number of inputs values per row) and
    /// returns the first output of each. [`fired`](Self::fired) then describes the last row.
    /// From 4096 rows on, the rows are spread over every core (rayon; `RAYON_NUM_THREADS`
    /// sets how many); the values are the same on any number of threads.
    pub fn eval_many(&mut self, rows: &[f64], k: usize) -> Result<Vec<f64>, ConfigError> {
        self.check_arity(k)?;
        if k == 0 || rows.len() % k != 0 {
            return Err(ConfigError::new(format!(
                "{} values do not make rows of {k}",
                rows.len()
            )));
        }
        let n = rows.len() / k;
        if n < PARALLEL_ROWS {
            return Ok(rows
                .chunks_exact(k)
                .map(|row| self.fis.evaluate(row, &mut self.firing).first())
                .collect());
        }
        // Every core (rayon's pool), in blocks of rows, each with its own firing record: a
        // row's value does not depend on the others, so the result is the same, to the bit, on
        // any number of threads. `fired` then reports the last row, as in the serial loop.
        let fis = &self.fis;
        let mut out = vec![0.0; n];
        out.par_chunks_mut(PARALLEL_ROWS / 4)
            .zip(rows.par_chunks(k * (PARALLEL_ROWS / 4)))
            .for_each_init(
                || Box::new(FisFiring::<f64>::new()),
                |firing, (out, rows)| {
                    for (y, row) in out.iter_mut().zip(rows.chunks_exact(k)) {
                        *y = fis.evaluate(row, firing).first();
                    }
                },
            );
        if let Some(last) = rows.chunks_exact(k).last() {
            self.fis.evaluate(last, &mut self.firing);
        }
        Ok(out)
    }

    /// `(rule index, strength)` of every rule that fired in the last evaluation.
    pub fn fired(&self) -> &[(usize, f64)] {
        self.firing.as_slice()
    }

    /// The text of rule `r` (for reports of `fired`).
    pub fn rule_text(&self, r: usize) -> Option<String> {
        self.fis.rule(r).map(|rule| rule_text(rule, &self.names))
    }

    /// The core engine (for a control loop: `evaluate` it with your own `Firing`).
    pub fn core(&self) -> &Fis<f64> {
        &self.fis
    }

    /// The core engine, mutable: shift output sets and rule consequents
    /// ([MarquesFuzzyAdaptive] eq. (10)) without rebuilding.
    pub fn core_mut(&mut self) -> &mut Fis<f64> {
        &mut self.fis
    }

    /// The names of variables and sets.
    pub fn names(&self) -> &Names {
        &self.names
    }

    /// Moves set `set` of output `output` (both by name) by `delta`.
    pub fn shift_output_set(
        &mut self,
        output: &str,
        set: &str,
        delta: f64,
    ) -> Result<(), ConfigError> {
        let o = self
            .names
            .output(output)
            .ok_or_else(|| ConfigError::new(format!("unknown output `{output}`")))?;
        let s = self.names.output_sets[o]
            .iter()
            .position(|n| n == set)
            .ok_or_else(|| ConfigError::new(format!("output `{output}` has no set `{set}`")))?;
        self.fis
            .shift_output_set(o, s, delta)
            .map_err(|e| ConfigError::new(e.to_string()))
    }
}
