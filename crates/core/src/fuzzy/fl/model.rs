//! The parts an engine is built from: errors, blocks, activations, outputs, rules.

use core::fmt;

use super::ops::{Comparator, Hedge, SNorm, TNorm};
use super::term::TermKind;
use super::{MAX_HEDGES, MAX_RESOLUTION, MAX_TOKENS};
use crate::real::Real;

/// Why an engine could not be built. `Copy`, no allocation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum LiteError {
    /// More inputs, outputs, terms, rules, blocks, points or tokens than the capacity.
    Capacity {
        /// What ran out.
        what: &'static str,
        /// The capacity.
        capacity: usize,
    },
    /// A term got the wrong number of parameters.
    Arity {
        /// The term.
        kind: TermKind,
        /// How many it takes.
        expected: usize,
        /// How many were given.
        given: usize,
    },
    /// A parameter is NaN.
    NanParameter,
    /// A range with `min > max` or a NaN end.
    Range,
    /// An index that does not exist (`what` names the kind).
    NoSuch(&'static str, usize),
    /// A `Linear` term's coefficients do not match the inputs (n or n + 1).
    LinearArity {
        /// Coefficients given.
        given: usize,
        /// Inputs of the engine.
        inputs: usize,
    },
    /// A rule antecedent that is not a well-formed and/or expression.
    Malformed,
    /// A rule uses `and` in a block without conjunction.
    NoConjunction,
    /// A rule uses `or` in a block without disjunction.
    NoDisjunction,
    /// A rule concludes on an integral (Mamdani) output in a block without implication.
    NoImplication,
    /// An integral (Mamdani) output concluded on has no aggregation.
    NoAggregation,
    /// A rule concludes twice on the same output.
    TwiceOnOutput(usize),
    /// A rule without conclusion.
    NoConclusion,
    /// Rules must be added block by block.
    BlockOrder,
    /// A resolution outside `1..=MAX_RESOLUTION`.
    Resolution,
    /// The terms of a weighted output are of mixed types (Takagi-Sugeno,
    /// Tsukamoto, other), so its type cannot be inferred.
    MixedWeighted(usize),
    /// A Tsukamoto output concludes on a term that is not monotonic.
    NotMonotonic(TermKind),
    /// A `Linear` or `Constant` term used where a membership is needed under an integral defuzzifier.
    WrongTerm(TermKind),
}

impl fmt::Display for LiteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LiteError::Capacity { what, capacity } => {
                write!(f, "too many {what}: the capacity is {capacity}")
            }
            LiteError::Arity {
                kind,
                expected,
                given,
            } => write!(
                f,
                "`{}` takes {expected} parameters (or {} with the height), got {given}",
                kind.name(),
                expected + 1
            ),
            LiteError::NanParameter => write!(f, "a parameter is NaN"),
            LiteError::Range => write!(f, "range must be [min, max] with min <= max"),
            LiteError::NoSuch(what, i) => write!(f, "no {what} number {i}"),
            LiteError::LinearArity { given, inputs } => write!(
                f,
                "a Linear term takes one coefficient per input ({inputs}) and an optional constant, got {given}"
            ),
            LiteError::Malformed => write!(f, "malformed antecedent"),
            LiteError::NoConjunction => {
                write!(f, "the rule uses `and` but its block has no conjunction")
            }
            LiteError::NoDisjunction => {
                write!(f, "the rule uses `or` but its block has no disjunction")
            }
            LiteError::NoImplication => write!(
                f,
                "the rule concludes on an output with an integral defuzzifier but its block has no implication"
            ),
            LiteError::NoAggregation => write!(
                f,
                "an output with an integral defuzzifier needs an aggregation"
            ),
            LiteError::TwiceOnOutput(o) => {
                write!(f, "the rule concludes twice on output number {o}")
            }
            LiteError::NoConclusion => write!(f, "a rule needs a consequent"),
            LiteError::BlockOrder => write!(f, "rules must be added block by block"),
            LiteError::Resolution => {
                write!(f, "resolution must be between 1 and {MAX_RESOLUTION}")
            }
            LiteError::MixedWeighted(o) => write!(
                f,
                "output number {o}: the terms of a weighted defuzzifier must all be \
                 Constant/Linear (Takagi-Sugeno) or all monotonic (Tsukamoto)"
            ),
            LiteError::NotMonotonic(k) => write!(
                f,
                "a Tsukamoto output needs monotonic terms (Ramp, Sigmoid, SShape, ZShape, Concave, Arc), not `{}`",
                k.name()
            ),
            LiteError::WrongTerm(k) => write!(
                f,
                "a `{}` term has no membership function: it belongs to a weighted (Takagi-Sugeno) output",
                k.name()
            ),
        }
    }
}

impl core::error::Error for LiteError {}

/// How a rule block decides which rules fire.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Activation<T> {
    /// Every rule.
    General,
    /// The first `rules` rules with degree > 0 and ≥ `threshold`, in order.
    First {
        /// How many.
        rules: usize,
        /// Least degree.
        threshold: T,
    },
    /// The same from the last rule backwards.
    Last {
        /// How many.
        rules: usize,
        /// Least degree.
        threshold: T,
    },
    /// The `rules` rules of highest degree (> 0).
    Highest {
        /// How many.
        rules: usize,
    },
    /// The `rules` rules of lowest degree (> 0).
    Lowest {
        /// How many.
        rules: usize,
    },
    /// The rules with degree > 0, each degree divided by their sum.
    Proportional,
    /// The rules whose degree compares true with `threshold`.
    Threshold {
        /// The comparison.
        comparator: Comparator,
        /// The threshold.
        threshold: T,
    },
}

/// A rule block: its operators, its activation, its rules.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block<T> {
    /// `and` (None: the rules may not use `and`).
    pub conjunction: Option<TNorm>,
    /// `or` (None: the rules may not use `or`).
    pub disjunction: Option<SNorm>,
    /// Implication onto the output terms (None: only weighted outputs).
    pub implication: Option<TNorm>,
    /// Activation method.
    pub activation: Activation<T>,
}

impl<T: Real> Block<T> {
    /// fuzzylite's defaults for a Mamdani block: Minimum, Maximum, Minimum, General.
    pub fn mamdani() -> Self {
        Self {
            conjunction: Some(TNorm::Minimum),
            disjunction: Some(SNorm::Maximum),
            implication: Some(TNorm::Minimum),
            activation: Activation::General,
        }
    }
}

/// How an output's value is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Defuzzifier {
    /// `Σ x·μ / Σ μ` over the midpoint grid.
    Centroid(usize),
    /// The grid point(s) where the normalised running sum is nearest ½ (their mean).
    Bisector(usize),
    /// Mean of the grid points at the maximum.
    MeanOfMaximum(usize),
    /// Smallest grid point at the maximum.
    SmallestOfMaximum(usize),
    /// Largest grid point at the maximum.
    LargestOfMaximum(usize),
    /// `Σ w·z / Σ w` over the terms grouped by name.
    WeightedAverage(WeightedType),
    /// `Σ w·z` over the terms grouped by name.
    WeightedSum(WeightedType),
}

impl Defuzzifier {
    /// The grid resolution of an integral defuzzifier.
    pub fn resolution(self) -> Option<usize> {
        match self {
            Defuzzifier::Centroid(n)
            | Defuzzifier::Bisector(n)
            | Defuzzifier::MeanOfMaximum(n)
            | Defuzzifier::SmallestOfMaximum(n)
            | Defuzzifier::LargestOfMaximum(n) => Some(n),
            _ => None,
        }
    }
    /// The FLL name.
    pub fn name(self) -> &'static str {
        match self {
            Defuzzifier::Centroid(_) => "Centroid",
            Defuzzifier::Bisector(_) => "Bisector",
            Defuzzifier::MeanOfMaximum(_) => "MeanOfMaximum",
            Defuzzifier::SmallestOfMaximum(_) => "SmallestOfMaximum",
            Defuzzifier::LargestOfMaximum(_) => "LargestOfMaximum",
            Defuzzifier::WeightedAverage(_) => "WeightedAverage",
            Defuzzifier::WeightedSum(_) => "WeightedSum",
        }
    }
}

/// How a weighted defuzzifier reads its terms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WeightedType {
    /// Inferred from the terms the rules conclude on.
    #[default]
    Automatic,
    /// `z = term(w)`: the value of a Constant/Linear term.
    TakagiSugeno,
    /// `z = term⁻¹(w)`: monotonic terms inverted.
    Tsukamoto,
}

impl WeightedType {
    /// The FLL name.
    pub fn name(self) -> &'static str {
        match self {
            WeightedType::Automatic => "Automatic",
            WeightedType::TakagiSugeno => "TakagiSugeno",
            WeightedType::Tsukamoto => "Tsukamoto",
        }
    }
}

/// An input variable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Input<T> {
    /// Range minimum.
    pub min: T,
    /// Range maximum.
    pub max: T,
    /// Clip the value to the range.
    pub lock_range: bool,
}

/// An output variable's options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output<T> {
    /// Range minimum (the integral defuzzifiers' grid starts here).
    pub min: T,
    /// Range maximum.
    pub max: T,
    /// Clip the value to the range.
    pub lock_range: bool,
    /// A NaN value keeps the previous value.
    pub lock_previous: bool,
    /// The value when the defuzzifier gives NaN (NaN: keep NaN).
    pub default: T,
    /// How the rules' activated terms combine (None: only for weighted outputs,
    /// where grouping then sums).
    pub aggregation: Option<SNorm>,
    /// The defuzzifier.
    pub defuzzifier: Defuzzifier,
    /// Where integral defuzzifiers sample the range.
    pub grid: Grid,
}

/// Where an integral defuzzifier samples the output range with resolution `n`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Grid {
    /// fuzzylite: the midpoints `min + (i + ½)(max − min)/n`, `i < n`.
    #[default]
    Midpoints,
    /// MATLAB (and `numpy.linspace`): `min + i(max − min)/(n − 1)`, both ends
    /// included (`n ≥ 2`).
    Endpoints,
}

/// A variable a proposition names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Var {
    /// Input `i`.
    Input(u8),
    /// Output `o` (its activation so far: chained systems).
    Output(u8),
}

/// One token of an antecedent in postfix order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Token {
    /// `var is [hedges] term` (with `any` as the last hedge there is no term).
    Is {
        /// The variable.
        var: Var,
        /// The term index in the variable.
        term: u8,
        /// Hedges as written (applied last to first).
        hedges: [Hedge; MAX_HEDGES],
        /// How many hedges.
        n_hedges: u8,
    },
    /// `and` of the two values on top.
    And,
    /// `or` of the two values on top.
    Or,
}

/// `output is [hedges] term`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conclusion {
    /// The output.
    pub output: u8,
    /// The term index in the output.
    pub term: u8,
    /// Hedges as written (applied last to first).
    pub hedges: [Hedge; MAX_HEDGES],
    /// How many hedges.
    pub n_hedges: u8,
}

/// A rule: an antecedent in postfix order, conclusions and a weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rule<T, const NO: usize> {
    pub(super) tokens: [Token; MAX_TOKENS],
    pub(super) n_tokens: usize,
    pub(super) conclusions: [Conclusion; NO],
    pub(super) n_conclusions: usize,
    pub(super) weight: T,
    pub(super) block: usize,
}

impl<T: Real, const NO: usize> Rule<T, NO> {
    /// An empty rule with `weight` (any finite number, as fuzzylite).
    pub fn new(weight: T) -> Self {
        Self {
            tokens: [Token::And; MAX_TOKENS],
            n_tokens: 0,
            conclusions: [Conclusion {
                output: 0,
                term: 0,
                hedges: [Hedge::Not; MAX_HEDGES],
                n_hedges: 0,
            }; NO],
            n_conclusions: 0,
            weight,
            block: 0,
        }
    }
    /// Appends an antecedent token (postfix order).
    pub fn push(&mut self, t: Token) -> Result<(), LiteError> {
        let slot = self
            .tokens
            .get_mut(self.n_tokens)
            .ok_or(LiteError::Capacity {
                what: "tokens in an antecedent",
                capacity: MAX_TOKENS,
            })?;
        *slot = t;
        self.n_tokens += 1;
        Ok(())
    }
    /// Appends a conclusion.
    pub fn conclude(&mut self, c: Conclusion) -> Result<(), LiteError> {
        let slot = self
            .conclusions
            .get_mut(self.n_conclusions)
            .ok_or(LiteError::Capacity {
                what: "conclusions in a rule",
                capacity: NO,
            })?;
        *slot = c;
        self.n_conclusions += 1;
        Ok(())
    }
    /// The antecedent tokens, postfix.
    pub fn tokens(&self) -> &[Token] {
        self.tokens.get(..self.n_tokens).unwrap_or(&[])
    }
    /// The conclusions.
    pub fn conclusions(&self) -> &[Conclusion] {
        self.conclusions.get(..self.n_conclusions).unwrap_or(&[])
    }
    /// The weight.
    pub fn weight(&self) -> T {
        self.weight
    }
    /// The block it belongs to.
    pub fn block(&self) -> usize {
        self.block
    }
}
