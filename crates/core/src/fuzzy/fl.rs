//! Fuzzy inference with fuzzylite's semantics, allocation-free.
//!
//! [`FuzzySystem`](super::FuzzySystem) computes what MATLAB's Fuzzy Logic
//! Toolbox computes; this engine computes what fuzzylite (pyfuzzylite 8)
//! computes, so that fuzzylite FLL files and the `.fis` files fuzzylite reads
//! give their own numbers, NaN included. It holds everything FLL expresses
//! except `Function` terms: every term with its height (Triangle, Trapezoid,
//! Rectangle, Ramp, Sigmoid, SigmoidDifference, SigmoidProduct, Bell,
//! Gaussian, GaussianProduct, PiShape, SShape, ZShape, Spike, Cosine,
//! Concave, Binary, SemiEllipse, Arc, Discrete, Constant, Linear), hedges, the
//! t-norms and s-norms, the activation methods, several rule blocks, rules
//! whose antecedents are any and/or expression (also on output variables, for
//! chained systems), Mamdani, Takagi-Sugeno (zero and first order),
//! Tsukamoto and hybrid outputs, and the output options `default`
//! (NaN included), `lock-previous` and `lock-range`.
//!
//! Evaluation order and formulas are fuzzylite's (`Engine.process`):
//! inputs set (clipped to the range only with `lock_range`); the blocks
//! activated in order, each rule's degree `weight · antecedent`, triggered
//! rules appending `(term, degree)` to their outputs (degrees with NaN → 0,
//! −∞ → 0, +∞ → 1); each output defuzzified over fuzzylite's midpoint grid
//! `min + (i + ½)(max − min)/n`, or by weighted average / sum of the terms
//! grouped by name; then `lock-previous` (a NaN keeps the previous value),
//! `default` (a NaN becomes it unless it is NaN itself) and `lock-range`
//! (clipped). Nothing fired gives NaN (0/0), as in fuzzylite.
//!
//! The engine is built once (every `add_*` validates); [`Engine::evaluate`]
//! never allocates and never panics. State that lives from one evaluation
//! to the next (previous output values, for `lock-previous`) is in
//! [`State`], which the caller owns.

use core::fmt;

use crate::real::{c, Real};

/// Most hedges on one proposition.
pub const MAX_HEDGES: usize = 4;
/// Most tokens (propositions and operators) in one rule's antecedent.
pub const MAX_TOKENS: usize = 32;
/// Most rule blocks.
pub const MAX_BLOCKS: usize = 8;
/// Most points of an integral defuzzifier's grid.
pub const MAX_RESOLUTION: usize = 1_000_000;

#[allow(clippy::eq_op)]
#[inline(always)]
fn nan_q<T: Real>(x: T) -> bool {
    x != x
}

#[inline(always)]
fn nan<T: Real>() -> T {
    c::<T>(f64::NAN)
}

/// `numpy.minimum`: NaN if either is NaN.
#[inline(always)]
fn np_min<T: Real>(a: T, b: T) -> T {
    if nan_q(a) || nan_q(b) {
        nan()
    } else if b < a {
        b
    } else {
        a
    }
}

/// `numpy.maximum`: NaN if either is NaN.
#[inline(always)]
fn np_max<T: Real>(a: T, b: T) -> T {
    if nan_q(a) || nan_q(b) {
        nan()
    } else if b > a {
        b
    } else {
        a
    }
}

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

/// The kinds of term, by their FLL names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TermKind {
    /// `Triangle left top right`.
    Triangle,
    /// `Trapezoid bottomLeft topLeft topRight bottomRight`.
    Trapezoid,
    /// `Rectangle start end`.
    Rectangle,
    /// `Ramp start end` (monotonic).
    Ramp,
    /// `Sigmoid inflection slope` (monotonic).
    Sigmoid,
    /// `SigmoidDifference left rising falling right`.
    SigmoidDifference,
    /// `SigmoidProduct left rising falling right`.
    SigmoidProduct,
    /// `Bell center width slope`.
    Bell,
    /// `Gaussian mean standardDeviation`.
    Gaussian,
    /// `GaussianProduct meanA sdA meanB sdB`.
    GaussianProduct,
    /// `PiShape bottomLeft topLeft topRight bottomRight`.
    PiShape,
    /// `SShape start end` (monotonic).
    SShape,
    /// `ZShape start end` (monotonic).
    ZShape,
    /// `Spike center width`.
    Spike,
    /// `Cosine center width`.
    Cosine,
    /// `Concave inflection end` (monotonic).
    Concave,
    /// `Binary start direction`.
    Binary,
    /// `SemiEllipse start end`.
    SemiEllipse,
    /// `Arc start end` (monotonic).
    Arc,
    /// `Discrete x1 y1 x2 y2 …`, linear interpolation (`numpy.interp`).
    Discrete,
    /// `Constant value`.
    Constant,
    /// `Linear c1 … cn [k]`: `Σ c_i·x_i + k` over the inputs.
    Linear,
}

impl TermKind {
    /// Every kind.
    pub const ALL: [TermKind; 22] = [
        TermKind::Triangle,
        TermKind::Trapezoid,
        TermKind::Rectangle,
        TermKind::Ramp,
        TermKind::Sigmoid,
        TermKind::SigmoidDifference,
        TermKind::SigmoidProduct,
        TermKind::Bell,
        TermKind::Gaussian,
        TermKind::GaussianProduct,
        TermKind::PiShape,
        TermKind::SShape,
        TermKind::ZShape,
        TermKind::Spike,
        TermKind::Cosine,
        TermKind::Concave,
        TermKind::Binary,
        TermKind::SemiEllipse,
        TermKind::Arc,
        TermKind::Discrete,
        TermKind::Constant,
        TermKind::Linear,
    ];

    /// The FLL name.
    pub fn name(self) -> &'static str {
        match self {
            TermKind::Triangle => "Triangle",
            TermKind::Trapezoid => "Trapezoid",
            TermKind::Rectangle => "Rectangle",
            TermKind::Ramp => "Ramp",
            TermKind::Sigmoid => "Sigmoid",
            TermKind::SigmoidDifference => "SigmoidDifference",
            TermKind::SigmoidProduct => "SigmoidProduct",
            TermKind::Bell => "Bell",
            TermKind::Gaussian => "Gaussian",
            TermKind::GaussianProduct => "GaussianProduct",
            TermKind::PiShape => "PiShape",
            TermKind::SShape => "SShape",
            TermKind::ZShape => "ZShape",
            TermKind::Spike => "Spike",
            TermKind::Cosine => "Cosine",
            TermKind::Concave => "Concave",
            TermKind::Binary => "Binary",
            TermKind::SemiEllipse => "SemiEllipse",
            TermKind::Arc => "Arc",
            TermKind::Discrete => "Discrete",
            TermKind::Constant => "Constant",
            TermKind::Linear => "Linear",
        }
    }

    /// The kind of an FLL name.
    pub fn from_name(name: &str) -> Option<TermKind> {
        TermKind::ALL.iter().copied().find(|k| k.name() == name)
    }

    /// How many shape parameters the kind takes (without the height;
    /// `Discrete` and `Linear` take a list: `None`).
    pub fn arity(self) -> Option<usize> {
        Some(match self {
            TermKind::Constant => 1,
            TermKind::Rectangle
            | TermKind::Ramp
            | TermKind::Sigmoid
            | TermKind::Gaussian
            | TermKind::SShape
            | TermKind::ZShape
            | TermKind::Spike
            | TermKind::Cosine
            | TermKind::Concave
            | TermKind::Binary
            | TermKind::SemiEllipse
            | TermKind::Arc => 2,
            TermKind::Triangle | TermKind::Bell => 3,
            TermKind::Trapezoid
            | TermKind::SigmoidDifference
            | TermKind::SigmoidProduct
            | TermKind::GaussianProduct
            | TermKind::PiShape => 4,
            TermKind::Discrete | TermKind::Linear => return None,
        })
    }

    /// Whether fuzzylite can invert it (Tsukamoto).
    pub fn is_monotonic(self) -> bool {
        matches!(
            self,
            TermKind::Ramp
                | TermKind::Sigmoid
                | TermKind::SShape
                | TermKind::ZShape
                | TermKind::Concave
                | TermKind::Arc
        )
    }

    /// Whether it takes a height (all but `Constant` and `Linear`).
    pub fn has_height(self) -> bool {
        !matches!(self, TermKind::Constant | TermKind::Linear)
    }
}

/// A term: a kind, up to four parameters and a height. `Discrete` points and
/// `Linear` coefficients live in the engine's pool (`start..start + len`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Term<T> {
    kind: TermKind,
    p: [T; 4],
    height: T,
    start: u16,
    len: u16,
}

impl<T: Real> Term<T> {
    /// A term of `kind` (not `Discrete` or `Linear`: see
    /// [`Engine::add_discrete`], [`Engine::add_linear`]) with its parameters
    /// and height (ignored by `Constant`). Parameters may be ±∞ (fuzzylite's
    /// open shoulders), not NaN.
    pub fn new(kind: TermKind, params: &[T], height: T) -> Result<Self, LiteError> {
        let Some(n) = kind.arity() else {
            return Err(LiteError::Arity {
                kind,
                expected: 0,
                given: params.len(),
            });
        };
        if params.len() != n {
            return Err(LiteError::Arity {
                kind,
                expected: n,
                given: params.len(),
            });
        }
        if params.iter().any(|&x| nan_q(x)) || nan_q(height) {
            return Err(LiteError::NanParameter);
        }
        let mut p = [T::zero(); 4];
        for (d, s) in p.iter_mut().zip(params) {
            *d = *s;
        }
        Ok(Self {
            kind,
            p,
            height,
            start: 0,
            len: 0,
        })
    }

    /// The kind.
    pub fn kind(&self) -> TermKind {
        self.kind
    }
    /// The shape parameters (the first `arity` are used).
    pub fn params(&self) -> &[T] {
        let n = self.kind.arity().unwrap_or(0);
        self.p.get(..n).unwrap_or(&[])
    }
    /// The height.
    pub fn height(&self) -> T {
        self.height
    }
}

/// Fuzzy `and` / implication (t-norms).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TNorm {
    /// `min(a, b)`.
    Minimum,
    /// `a·b`.
    AlgebraicProduct,
    /// `max(0, a + b − 1)`.
    BoundedDifference,
    /// `min(a, b)` if `max(a, b) = 1`, else 0.
    DrasticProduct,
    /// `a·b / (2 − (a + b − a·b))`.
    EinsteinProduct,
    /// `a·b / (a + b − a·b)` (0 when `a + b = 0`).
    HamacherProduct,
    /// `min(a, b)` if `a + b > 1`, else 0.
    NilpotentMinimum,
}

impl TNorm {
    /// Every t-norm.
    pub const ALL: [TNorm; 7] = [
        TNorm::Minimum,
        TNorm::AlgebraicProduct,
        TNorm::BoundedDifference,
        TNorm::DrasticProduct,
        TNorm::EinsteinProduct,
        TNorm::HamacherProduct,
        TNorm::NilpotentMinimum,
    ];
    /// The FLL name.
    pub fn name(self) -> &'static str {
        match self {
            TNorm::Minimum => "Minimum",
            TNorm::AlgebraicProduct => "AlgebraicProduct",
            TNorm::BoundedDifference => "BoundedDifference",
            TNorm::DrasticProduct => "DrasticProduct",
            TNorm::EinsteinProduct => "EinsteinProduct",
            TNorm::HamacherProduct => "HamacherProduct",
            TNorm::NilpotentMinimum => "NilpotentMinimum",
        }
    }
    /// The t-norm of an FLL name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|k| k.name() == name)
    }
    /// `T(a, b)`, with numpy's NaN handling.
    #[inline]
    pub fn compute<T: Real>(self, a: T, b: T) -> T {
        let one = T::one();
        let zero = T::zero();
        match self {
            TNorm::Minimum => np_min(a, b),
            TNorm::AlgebraicProduct => a * b,
            TNorm::BoundedDifference => np_max(zero, a + b - one),
            TNorm::DrasticProduct => {
                if np_max(a, b) == one {
                    np_min(a, b)
                } else {
                    zero
                }
            }
            TNorm::EinsteinProduct => a * b / (c::<T>(2.0) - (a + b - a * b)),
            TNorm::HamacherProduct => {
                if a + b != zero {
                    a * b / (a + b - a * b)
                } else {
                    zero
                }
            }
            TNorm::NilpotentMinimum => {
                if a + b > one {
                    np_min(a, b)
                } else {
                    zero
                }
            }
        }
    }
}

/// Fuzzy `or` / aggregation (s-norms).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SNorm {
    /// `max(a, b)`.
    Maximum,
    /// `a + b − a·b` (MATLAB's `probor`).
    AlgebraicSum,
    /// `min(1, a + b)`.
    BoundedSum,
    /// `max(a, b)` if `min(a, b) = 0`, else 1.
    DrasticSum,
    /// `(a + b) / (1 + a·b)`.
    EinsteinSum,
    /// `(a + b − 2ab) / (1 − ab)` (1 when `ab = 1`).
    HamacherSum,
    /// `max(a, b)` if `a + b < 1`, else 1.
    NilpotentMaximum,
    /// `(a + b) / max(1, a + b)`.
    NormalizedSum,
    /// `a + b` (MATLAB's `sum`).
    UnboundedSum,
}

impl SNorm {
    /// Every s-norm.
    pub const ALL: [SNorm; 9] = [
        SNorm::Maximum,
        SNorm::AlgebraicSum,
        SNorm::BoundedSum,
        SNorm::DrasticSum,
        SNorm::EinsteinSum,
        SNorm::HamacherSum,
        SNorm::NilpotentMaximum,
        SNorm::NormalizedSum,
        SNorm::UnboundedSum,
    ];
    /// The FLL name.
    pub fn name(self) -> &'static str {
        match self {
            SNorm::Maximum => "Maximum",
            SNorm::AlgebraicSum => "AlgebraicSum",
            SNorm::BoundedSum => "BoundedSum",
            SNorm::DrasticSum => "DrasticSum",
            SNorm::EinsteinSum => "EinsteinSum",
            SNorm::HamacherSum => "HamacherSum",
            SNorm::NilpotentMaximum => "NilpotentMaximum",
            SNorm::NormalizedSum => "NormalizedSum",
            SNorm::UnboundedSum => "UnboundedSum",
        }
    }
    /// The s-norm of an FLL name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|k| k.name() == name)
    }
    /// `S(a, b)`, with numpy's NaN handling.
    #[inline]
    pub fn compute<T: Real>(self, a: T, b: T) -> T {
        let one = T::one();
        let zero = T::zero();
        match self {
            SNorm::Maximum => np_max(a, b),
            SNorm::AlgebraicSum => a + b - a * b,
            SNorm::BoundedSum => np_min(one, a + b),
            SNorm::DrasticSum => {
                if np_min(a, b) == zero {
                    np_max(a, b)
                } else {
                    one
                }
            }
            SNorm::EinsteinSum => (a + b) / (one + a * b),
            SNorm::HamacherSum => {
                if a * b != one {
                    (a + b - c::<T>(2.0) * a * b) / (one - a * b)
                } else {
                    one
                }
            }
            SNorm::NilpotentMaximum => {
                if a + b < one {
                    np_max(a, b)
                } else {
                    one
                }
            }
            SNorm::NormalizedSum => (a + b) / np_max(one, a + b),
            SNorm::UnboundedSum => a + b,
        }
    }
}

/// Hedges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Hedge {
    /// `any`: 1 (the proposition needs no term).
    Any,
    /// `extremely`.
    Extremely,
    /// `not`: `1 − x`.
    #[default]
    Not,
    /// `seldom`.
    Seldom,
    /// `somewhat`: `√x`.
    Somewhat,
    /// `very`: `x²`.
    Very,
}

impl Hedge {
    /// Every hedge.
    pub const ALL: [Hedge; 6] = [
        Hedge::Any,
        Hedge::Extremely,
        Hedge::Not,
        Hedge::Seldom,
        Hedge::Somewhat,
        Hedge::Very,
    ];
    /// The rule keyword.
    pub fn name(self) -> &'static str {
        match self {
            Hedge::Any => "any",
            Hedge::Extremely => "extremely",
            Hedge::Not => "not",
            Hedge::Seldom => "seldom",
            Hedge::Somewhat => "somewhat",
            Hedge::Very => "very",
        }
    }
    /// The hedge of a keyword.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|k| k.name() == name)
    }
    /// The hedged value.
    #[inline]
    pub fn hedge<T: Real>(self, x: T) -> T {
        let one = T::one();
        let two = c::<T>(2.0);
        let half = c::<T>(0.5);
        match self {
            Hedge::Any => one,
            Hedge::Extremely => {
                if x <= half {
                    two * x * x
                } else {
                    one - two * (one - x) * (one - x)
                }
            }
            Hedge::Not => one - x,
            Hedge::Seldom => {
                if x <= half {
                    (half * x).sqrt()
                } else {
                    one - (half * (one - x)).sqrt()
                }
            }
            Hedge::Somewhat => x.sqrt(),
            Hedge::Very => x * x,
        }
    }
}

/// Comparators of the `Threshold` activation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Comparator {
    /// `<`.
    Lt,
    /// `<=`.
    Le,
    /// `==`.
    Eq,
    /// `!=`.
    Ne,
    /// `>=`.
    Ge,
    /// `>`.
    Gt,
}

impl Comparator {
    /// Every comparator.
    pub const ALL: [Comparator; 6] = [
        Comparator::Lt,
        Comparator::Le,
        Comparator::Eq,
        Comparator::Ne,
        Comparator::Ge,
        Comparator::Gt,
    ];
    /// The symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            Comparator::Lt => "<",
            Comparator::Le => "<=",
            Comparator::Eq => "==",
            Comparator::Ne => "!=",
            Comparator::Ge => ">=",
            Comparator::Gt => ">",
        }
    }
    /// The comparator of a symbol.
    pub fn from_symbol(s: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|k| k.symbol() == s)
    }
    fn test<T: Real>(self, a: T, b: T) -> bool {
        match self {
            Comparator::Lt => a < b,
            Comparator::Le => a <= b,
            Comparator::Eq => a == b,
            Comparator::Ne => a != b,
            Comparator::Ge => a >= b,
            Comparator::Gt => a > b,
        }
    }
}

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
    tokens: [Token; MAX_TOKENS],
    n_tokens: usize,
    conclusions: [Conclusion; NO],
    n_conclusions: usize,
    weight: T,
    block: usize,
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

#[derive(Debug, Clone, Copy, PartialEq)]
struct TermList<T, const NT: usize> {
    terms: [Term<T>; NT],
    n_terms: usize,
}

impl<T: Real, const NT: usize> TermList<T, NT> {
    fn new() -> Self {
        let t = Term {
            kind: TermKind::Constant,
            p: [T::zero(); 4],
            height: T::one(),
            start: 0,
            len: 0,
        };
        Self {
            terms: [t; NT],
            n_terms: 0,
        }
    }
    fn terms(&self) -> &[Term<T>] {
        self.terms.get(..self.n_terms).unwrap_or(&[])
    }
}

/// One activated term on an output: (term, degree, implication).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Act<T> {
    term: u8,
    degree: T,
    imp: Option<TNorm>,
}

/// What lives from one evaluation to the next, and the scratch of one
/// evaluation: the output values (for `lock-previous`), the input values and
/// the activated terms of each output. Owned by the caller; one per engine.
#[derive(Debug, Clone)]
pub struct State<T, const NI: usize, const NO: usize, const NR: usize> {
    inputs: [T; NI],
    values: [T; NO],
    n_outputs: usize,
    acts: [[Act<T>; NR]; NO],
    n_acts: [usize; NO],
    degrees: [T; NR],
    fired: [bool; NR],
}

impl<T: Real, const NI: usize, const NO: usize, const NR: usize> State<T, NI, NO, NR> {
    /// A fresh state: every output value NaN (fuzzylite's `restart`).
    pub fn new() -> Self {
        Self {
            inputs: [nan(); NI],
            values: [nan(); NO],
            n_outputs: 0,
            acts: [[Act {
                term: 0,
                degree: T::zero(),
                imp: None,
            }; NR]; NO],
            n_acts: [0; NO],
            degrees: [T::zero(); NR],
            fired: [false; NR],
        }
    }
    /// Forgets the previous values (fuzzylite's `Engine.restart`).
    pub fn restart(&mut self) {
        self.values = [nan(); NO];
    }
    /// The output values of the last evaluation.
    pub fn values(&self) -> &[T] {
        self.values.get(..self.n_outputs).unwrap_or(&[])
    }
    /// Each rule's activation degree in the last evaluation (weight × antecedent).
    pub fn degrees(&self) -> &[T] {
        &self.degrees
    }
    /// Whether rule `r` was triggered in the last evaluation.
    pub fn triggered(&self, r: usize) -> bool {
        self.fired.get(r).copied().unwrap_or(false)
    }
    fn push_act(&mut self, o: usize, a: Act<T>) {
        if let (Some(row), Some(n)) = (self.acts.get_mut(o), self.n_acts.get_mut(o)) {
            if let Some(slot) = row.get_mut(*n) {
                *slot = a;
                *n += 1;
            }
        }
    }
    fn acts(&self, o: usize) -> &[Act<T>] {
        let n = self.n_acts.get(o).copied().unwrap_or(0);
        self.acts.get(o).and_then(|row| row.get(..n)).unwrap_or(&[])
    }
}

impl<T: Real, const NI: usize, const NO: usize, const NR: usize> Default for State<T, NI, NO, NR> {
    fn default() -> Self {
        Self::new()
    }
}

/// fuzzylite's `Activated` degree: NaN → 0, −∞ → 0, +∞ → 1.
#[inline(always)]
fn sanitise<T: Real>(x: T) -> T {
    if nan_q(x) {
        T::zero()
    } else if !x.is_finite() {
        if x > T::zero() {
            T::one()
        } else {
            T::zero()
        }
    } else {
        x
    }
}

/// A fuzzylite engine with capacity for `NI` inputs, `NO` outputs, `NT`
/// terms per variable, `NR` rules (over all blocks) and `NP` pool values
/// (two per `Discrete` point, one per `Linear` coefficient).
#[derive(Debug, Clone)]
pub struct Engine<
    T: Real,
    const NI: usize,
    const NO: usize,
    const NT: usize,
    const NR: usize,
    const NP: usize,
> {
    inputs: [Option<Input<T>>; NI],
    input_terms: [TermList<T, NT>; NI],
    n_inputs: usize,
    outputs: [Option<Output<T>>; NO],
    output_terms: [TermList<T, NT>; NO],
    /// per output: resolved weighted type (for weighted defuzzifiers)
    wtype: [WeightedType; NO],
    n_outputs: usize,
    blocks: [Option<Block<T>>; MAX_BLOCKS],
    n_blocks: usize,
    rules: [Option<Rule<T, NO>>; NR],
    n_rules: usize,
    pool: [T; NP],
    n_pool: usize,
}

/// The capacity that holds every system of fuzzylite's example suite: 8
/// inputs, 4 outputs, 64 terms per variable, 128 rules, 1024 pool values.
pub type Lite<T = f64> = Engine<T, 8, 4, 64, 128, 1024>;
/// The state that goes with [`Lite`].
pub type LiteState<T = f64> = State<T, 8, 4, 128>;

impl<
        T: Real,
        const NI: usize,
        const NO: usize,
        const NT: usize,
        const NR: usize,
        const NP: usize,
    > Default for Engine<T, NI, NO, NT, NR, NP>
{
    fn default() -> Self {
        Self::new()
    }
}

impl<
        T: Real,
        const NI: usize,
        const NO: usize,
        const NT: usize,
        const NR: usize,
        const NP: usize,
    > Engine<T, NI, NO, NT, NR, NP>
{
    const FITS_U8: () = assert!(
        NT <= 256 && NI <= 256 && NO <= 256 && NP <= 65535,
        "NT, NI and NO must be at most 256, NP at most 65535"
    );

    /// An empty engine.
    pub fn new() -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::FITS_U8;
        Self {
            inputs: [None; NI],
            input_terms: [TermList::new(); NI],
            n_inputs: 0,
            outputs: [None; NO],
            output_terms: [TermList::new(); NO],
            wtype: [WeightedType::Automatic; NO],
            n_outputs: 0,
            blocks: [None; MAX_BLOCKS],
            n_blocks: 0,
            rules: [None; NR],
            n_rules: 0,
            pool: [T::zero(); NP],
            n_pool: 0,
        }
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }
    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.n_outputs
    }
    /// Number of rules (all blocks).
    pub fn n_rules(&self) -> usize {
        self.n_rules
    }
    /// Number of blocks.
    pub fn n_blocks(&self) -> usize {
        self.n_blocks
    }
    /// Input `i`.
    pub fn input(&self, i: usize) -> Option<&Input<T>> {
        self.inputs.get(i).and_then(Option::as_ref)
    }
    /// Output `o`.
    pub fn output(&self, o: usize) -> Option<&Output<T>> {
        self.outputs.get(o).and_then(Option::as_ref)
    }
    /// Block `b`.
    pub fn block(&self, b: usize) -> Option<&Block<T>> {
        self.blocks.get(b).and_then(Option::as_ref)
    }
    /// Rule `r`.
    pub fn rule(&self, r: usize) -> Option<&Rule<T, NO>> {
        self.rules.get(r).and_then(Option::as_ref)
    }
    /// The terms of a variable.
    pub fn terms(&self, var: Var) -> &[Term<T>] {
        match var {
            Var::Input(i) => self
                .input_terms
                .get(i as usize)
                .map_or(&[], TermList::terms),
            Var::Output(o) => self
                .output_terms
                .get(o as usize)
                .map_or(&[], TermList::terms),
        }
    }
    /// The pooled values of a `Discrete` (x, y interleaved) or `Linear` (coefficients) term.
    pub fn pooled(&self, t: &Term<T>) -> &[T] {
        self.pool
            .get(t.start as usize..t.start as usize + t.len as usize)
            .unwrap_or(&[])
    }
    /// The weighted type output `o` resolved to (Automatic inferred from its rules).
    pub fn weighted_type(&self, o: usize) -> WeightedType {
        self.wtype.get(o).copied().unwrap_or_default()
    }

    /// Adds an input. Returns its index.
    pub fn add_input(&mut self, input: Input<T>) -> Result<usize, LiteError> {
        if nan_q(input.min) || nan_q(input.max) || input.min > input.max {
            return Err(LiteError::Range);
        }
        let i = self.n_inputs;
        let slot = self.inputs.get_mut(i).ok_or(LiteError::Capacity {
            what: "inputs",
            capacity: NI,
        })?;
        *slot = Some(input);
        self.n_inputs += 1;
        Ok(i)
    }

    /// Adds an output. Returns its index.
    pub fn add_output(&mut self, output: Output<T>) -> Result<usize, LiteError> {
        if nan_q(output.min) || nan_q(output.max) || output.min > output.max {
            return Err(LiteError::Range);
        }
        if let Some(n) = output.defuzzifier.resolution() {
            let least = if output.grid == Grid::Endpoints { 2 } else { 1 };
            if !(least..=MAX_RESOLUTION).contains(&n) {
                return Err(LiteError::Resolution);
            }
        }
        let o = self.n_outputs;
        let slot = self.outputs.get_mut(o).ok_or(LiteError::Capacity {
            what: "outputs",
            capacity: NO,
        })?;
        *slot = Some(output);
        if let (Defuzzifier::WeightedAverage(t) | Defuzzifier::WeightedSum(t), Some(w)) =
            (output.defuzzifier, self.wtype.get_mut(o))
        {
            *w = t;
        }
        self.n_outputs += 1;
        Ok(o)
    }

    fn var_mut(&mut self, var: Var) -> Result<&mut TermList<T, NT>, LiteError> {
        match var {
            Var::Input(i) if (i as usize) < self.n_inputs => self
                .input_terms
                .get_mut(i as usize)
                .ok_or(LiteError::NoSuch("input", i as usize)),
            Var::Output(o) if (o as usize) < self.n_outputs => self
                .output_terms
                .get_mut(o as usize)
                .ok_or(LiteError::NoSuch("output", o as usize)),
            Var::Input(i) => Err(LiteError::NoSuch("input", i as usize)),
            Var::Output(o) => Err(LiteError::NoSuch("output", o as usize)),
        }
    }

    fn push_term(&mut self, var: Var, t: Term<T>) -> Result<usize, LiteError> {
        let v = self.var_mut(var)?;
        let k = v.n_terms;
        let slot = v.terms.get_mut(k).ok_or(LiteError::Capacity {
            what: "terms in a variable",
            capacity: NT,
        })?;
        *slot = t;
        v.n_terms += 1;
        Ok(k)
    }

    fn pool_push(&mut self, values: impl Iterator<Item = T>) -> Result<(u16, u16), LiteError> {
        let start = self.n_pool;
        for x in values {
            let slot = self.pool.get_mut(self.n_pool).ok_or(LiteError::Capacity {
                what: "Discrete points and Linear coefficients (pool values)",
                capacity: NP,
            });
            match slot {
                Ok(s) => *s = x,
                Err(e) => {
                    self.n_pool = start;
                    return Err(e);
                }
            }
            self.n_pool += 1;
        }
        Ok((start as u16, (self.n_pool - start) as u16))
    }

    /// Adds a term (not `Discrete` or `Linear`) to a variable. Returns its index.
    pub fn add_term(&mut self, var: Var, term: Term<T>) -> Result<usize, LiteError> {
        self.var_mut(var)?;
        self.push_term(var, term)
    }

    /// Adds a `Discrete` term of `(x, y)` points (at least one) and a height.
    pub fn add_discrete(
        &mut self,
        var: Var,
        points: &[(T, T)],
        height: T,
    ) -> Result<usize, LiteError> {
        self.var_mut(var)?;
        if points.is_empty() {
            return Err(LiteError::Arity {
                kind: TermKind::Discrete,
                expected: 2,
                given: 0,
            });
        }
        if points.iter().any(|&(x, y)| nan_q(x) || nan_q(y)) || nan_q(height) {
            return Err(LiteError::NanParameter);
        }
        let (start, len) = self.pool_push(points.iter().flat_map(|&(x, y)| [x, y]))?;
        let t = Term {
            kind: TermKind::Discrete,
            p: [T::zero(); 4],
            height,
            start,
            len,
        };
        self.push_term(var, t)
    }

    /// Adds a `Linear` term to an output: one coefficient per input and an
    /// optional constant (checked when a rule concludes on it).
    pub fn add_linear(&mut self, var: Var, coefficients: &[T]) -> Result<usize, LiteError> {
        self.var_mut(var)?;
        if coefficients.iter().any(|&x| nan_q(x)) {
            return Err(LiteError::NanParameter);
        }
        let (start, len) = self.pool_push(coefficients.iter().copied())?;
        let t = Term {
            kind: TermKind::Linear,
            p: [T::zero(); 4],
            height: T::one(),
            start,
            len,
        };
        self.push_term(var, t)
    }

    /// Adds a rule block. Returns its index.
    pub fn add_block(&mut self, block: Block<T>) -> Result<usize, LiteError> {
        let b = self.n_blocks;
        let slot = self.blocks.get_mut(b).ok_or(LiteError::Capacity {
            what: "rule blocks",
            capacity: MAX_BLOCKS,
        })?;
        *slot = Some(block);
        self.n_blocks += 1;
        Ok(b)
    }

    fn check_term(&self, var: Var, term: u8) -> Result<&Term<T>, LiteError> {
        let what = match var {
            Var::Input(_) => "input term",
            Var::Output(_) => "output term",
        };
        match var {
            Var::Input(i) if (i as usize) >= self.n_inputs => {
                return Err(LiteError::NoSuch("input", i as usize))
            }
            Var::Output(o) if (o as usize) >= self.n_outputs => {
                return Err(LiteError::NoSuch("output", o as usize))
            }
            _ => {}
        }
        self.terms(var)
            .get(term as usize)
            .ok_or(LiteError::NoSuch(what, term as usize))
    }

    /// Adds a rule to block `block` (blocks in order: rules of block 1 after
    /// those of block 0). Checks the antecedent is a well-formed postfix
    /// expression over existing terms, that the block has the operators the
    /// rule needs, and the outputs' terms fit their defuzzifiers.
    pub fn add_rule(&mut self, block: usize, mut rule: Rule<T, NO>) -> Result<usize, LiteError> {
        let b = *self
            .block(block)
            .ok_or(LiteError::NoSuch("rule block", block))?;
        if let Some(last) = self.n_rules.checked_sub(1).and_then(|r| self.rule(r)) {
            if last.block > block {
                return Err(LiteError::BlockOrder);
            }
        }
        let mut depth = 0usize;
        for t in rule.tokens() {
            match *t {
                Token::Is {
                    var,
                    term,
                    hedges,
                    n_hedges,
                } => {
                    let any = n_hedges > 0
                        && hedges.get(n_hedges as usize - 1).copied() == Some(Hedge::Any);
                    if n_hedges as usize > MAX_HEDGES {
                        return Err(LiteError::Malformed);
                    }
                    if !any {
                        self.check_term(var, term)?;
                    } else if let Var::Output(o) = var {
                        if o as usize >= self.n_outputs {
                            return Err(LiteError::NoSuch("output", o as usize));
                        }
                    } else if let Var::Input(i) = var {
                        if i as usize >= self.n_inputs {
                            return Err(LiteError::NoSuch("input", i as usize));
                        }
                    }
                    depth += 1;
                }
                Token::And | Token::Or => {
                    if depth < 2 {
                        return Err(LiteError::Malformed);
                    }
                    if *t == Token::And && b.conjunction.is_none() {
                        return Err(LiteError::NoConjunction);
                    }
                    if *t == Token::Or && b.disjunction.is_none() {
                        return Err(LiteError::NoDisjunction);
                    }
                    depth -= 1;
                }
            }
        }
        if depth != 1 {
            return Err(LiteError::Malformed);
        }
        if rule.conclusions().is_empty() {
            return Err(LiteError::NoConclusion);
        }
        let mut seen = [false; NO];
        for cl in rule.conclusions() {
            let o = cl.output as usize;
            let out = *self.output(o).ok_or(LiteError::NoSuch("output", o))?;
            let term = *self.check_term(Var::Output(cl.output), cl.term)?;
            match seen.get_mut(o) {
                Some(s) if *s => return Err(LiteError::TwiceOnOutput(o)),
                Some(s) => *s = true,
                None => return Err(LiteError::NoSuch("output", o)),
            }
            if term.kind == TermKind::Linear {
                let n = self.pooled(&term).len();
                if n != self.n_inputs && n != self.n_inputs + 1 {
                    return Err(LiteError::LinearArity {
                        given: n,
                        inputs: self.n_inputs,
                    });
                }
            }
            match out.defuzzifier {
                Defuzzifier::WeightedAverage(_) | Defuzzifier::WeightedSum(_) => {
                    let this = if matches!(term.kind, TermKind::Constant | TermKind::Linear) {
                        WeightedType::TakagiSugeno
                    } else if term.kind.is_monotonic() {
                        WeightedType::Tsukamoto
                    } else {
                        WeightedType::Automatic
                    };
                    let declared = match out.defuzzifier {
                        Defuzzifier::WeightedAverage(t) | Defuzzifier::WeightedSum(t) => t,
                        _ => WeightedType::Automatic,
                    };
                    // inferred: the first rule on the output sets the type;
                    // the rest must agree (fuzzylite raises a TypeError).
                    let first = !self
                        .rule_list()
                        .any(|r| r.conclusions().iter().any(|c| c.output as usize == o));
                    let slot = self
                        .wtype
                        .get_mut(o)
                        .ok_or(LiteError::NoSuch("output", o))?;
                    match declared {
                        WeightedType::Automatic => {
                            if first {
                                *slot = this;
                            } else if *slot != this {
                                return Err(LiteError::MixedWeighted(o));
                            }
                        }
                        WeightedType::Tsukamoto => {
                            if !term.kind.is_monotonic() {
                                return Err(LiteError::NotMonotonic(term.kind));
                            }
                            *slot = declared;
                        }
                        WeightedType::TakagiSugeno => *slot = declared,
                    }
                }
                _ => {
                    if b.implication.is_none() {
                        return Err(LiteError::NoImplication);
                    }
                    if out.aggregation.is_none() {
                        return Err(LiteError::NoAggregation);
                    }
                    if matches!(term.kind, TermKind::Linear) {
                        return Err(LiteError::WrongTerm(term.kind));
                    }
                }
            }
        }
        rule.block = block;
        let r = self.n_rules;
        let slot = self.rules.get_mut(r).ok_or(LiteError::Capacity {
            what: "rules",
            capacity: NR,
        })?;
        *slot = Some(rule);
        self.n_rules += 1;
        Ok(r)
    }

    fn rules(&self) -> &[Option<Rule<T, NO>>] {
        self.rules.get(..self.n_rules).unwrap_or(&[])
    }

    /// Rules as a flat iterator.
    pub fn rule_list(&self) -> impl Iterator<Item = &Rule<T, NO>> {
        self.rules().iter().flatten()
    }

    /// μ of `t` at `x` (`Linear`: its value at the current inputs).
    #[inline]
    pub fn membership(&self, t: &Term<T>, x: T, inputs: &[T]) -> T {
        let one = T::one();
        let zero = T::zero();
        let two = c::<T>(2.0);
        let half = c::<T>(0.5);
        let h = t.height;
        let [a, b, cc, d] = t.p;
        match t.kind {
            TermKind::Constant => return a,
            TermKind::Linear => {
                let k = self.pooled(t);
                let n = self.n_inputs;
                let mut y = zero;
                for (ci, xi) in k.iter().zip(inputs.iter().take(n)) {
                    y += *ci * *xi;
                }
                let constant = if k.len() > n {
                    k.last().copied().unwrap_or(zero)
                } else {
                    zero
                };
                return y + constant;
            }
            _ => {}
        }
        if nan_q(x) {
            return nan();
        }
        let inf = c::<T>(f64::INFINITY);
        match t.kind {
            TermKind::Triangle => {
                let y = if x < a || x > cc {
                    zero
                } else if x == b || (a == -inf && x < b) || (cc == inf && x > b) {
                    one
                } else if x < b {
                    (x - a) / (b - a)
                } else if x > b {
                    (cc - x) / (cc - b)
                } else {
                    nan()
                };
                h * y
            }
            TermKind::Trapezoid => {
                let y = if x < a || x > d {
                    zero
                } else if (b <= x && x <= cc) || (a == -inf && x < b) || (d == inf && x > cc) {
                    one
                } else if x < b {
                    (x - a) / (b - a)
                } else if x > cc {
                    (d - x) / (d - cc)
                } else {
                    nan()
                };
                h * y
            }
            TermKind::Rectangle => {
                let (s, e) = if a <= b { (a, b) } else { (b, a) };
                if s <= x && x <= e {
                    h
                } else {
                    h * zero
                }
            }
            TermKind::Ramp => {
                let (s, e) = (a, b);
                let inc = s < e;
                let dec = s > e;
                if inc == dec {
                    return nan();
                }
                let y = if inc && e > x && x > s {
                    (x - s) / (e - s)
                } else if dec && e < x && x < s {
                    (s - x) / (s - e)
                } else if (inc && x >= e) || (dec && x <= e) {
                    one
                } else {
                    zero
                };
                h * y
            }
            TermKind::Sigmoid => h / (one + (-b * (x - a)).exp()),
            TermKind::SigmoidDifference => {
                let s1 = one / (one + (-b * (x - a)).exp());
                let s2 = one / (one + (-cc * (x - d)).exp());
                h * (s1 - s2).abs()
            }
            TermKind::SigmoidProduct => {
                let s1 = one / (one + (-b * (x - a)).exp());
                let s2 = one / (one + (-cc * (x - d)).exp());
                h * (s1 * s2)
            }
            TermKind::Bell => h * (one / (one + ((x - a) / b).abs().powf(two * cc))),
            TermKind::Gaussian => {
                let dx = x - a;
                h * (-(dx * dx) / (two * (b * b))).exp()
            }
            TermKind::GaussianProduct => {
                let ga = if x < a {
                    let dx = x - a;
                    (-(dx * dx) / (two * (b * b))).exp()
                } else {
                    one
                };
                let gb = if x > cc {
                    let dx = x - cc;
                    (-(dx * dx) / (two * (d * d))).exp()
                } else {
                    one
                };
                h * ga * gb
            }
            TermKind::PiShape => h * s_shape(x, a, b) * z_shape(x, cc, d),
            TermKind::SShape => h * s_shape(x, a, b),
            TermKind::ZShape => h * z_shape(x, a, b),
            TermKind::Spike => h * (-((c::<T>(10.0) / b) * (x - a)).abs()).exp(),
            TermKind::Cosine => {
                let within = x >= a - half * b && x <= a + half * b;
                if x.is_finite() && within {
                    h * (half * (one + (two / b * T::pi() * (x - a)).cos()))
                } else {
                    h * zero
                }
            }
            TermKind::Concave => {
                let (i, e) = (a, b);
                let y = if i <= e && x < e {
                    (e - i) / (two * e - i - x)
                } else if i >= e && x > e {
                    (i - e) / (i - two * e + x)
                } else {
                    one
                };
                h * y
            }
            TermKind::Binary => {
                let (s, dir) = (a, b);
                if (dir > s && x >= s) || (dir < s && x <= s) {
                    h
                } else {
                    h * zero
                }
            }
            TermKind::SemiEllipse => {
                let (s, e) = if a <= b { (a, b) } else { (b, a) };
                let r = (e - s) / two;
                let cx = s + r;
                if x >= s && x <= e {
                    let dx = x - cx;
                    h * ((r * r - dx * dx).sqrt() / r)
                } else {
                    h * zero
                }
            }
            TermKind::Arc => {
                let (s, e) = (a, b);
                let r = e - s;
                let cx = s + r;
                let left = s > e;
                let right = s < e;
                let y = if (left && cx <= x && x <= s) || (right && s <= x && x <= cx) {
                    let dx = x - cx;
                    (r * r - dx * dx).sqrt() / r.abs()
                } else if (left && x < e) || (right && x > e) {
                    one
                } else {
                    zero
                };
                h * y
            }
            TermKind::Discrete => h * interp(x, self.pooled(t)),
            TermKind::Constant | TermKind::Linear => nan(),
        }
    }

    /// fuzzylite's `tsukamoto(y)`: the inverse of a monotonic term (NaN for others).
    pub fn tsukamoto(&self, t: &Term<T>, y: T) -> T {
        let two = c::<T>(2.0);
        let one = T::one();
        let h = t.height;
        let [s, e, _, _] = t.p;
        match t.kind {
            TermKind::Arc => {
                let r = e - s;
                let cx = s + r;
                let sign = if s < e { -one } else { one };
                let q = y * r / h;
                cx + sign * (r * r - q * q).sqrt()
            }
            TermKind::Concave => h * (s - e) / y + two * e - s,
            TermKind::Ramp => s + (e - s) * y / h,
            TermKind::Sigmoid => s + (h / y - one).ln() / -e,
            TermKind::SShape => {
                if y <= h / two {
                    s + (e - s) * (y / (two * h)).sqrt()
                } else {
                    e - (e - s) * ((h - y) / (two * h)).sqrt()
                }
            }
            TermKind::ZShape => {
                if y <= h / two {
                    e - (e - s) * (y / (two * h)).sqrt()
                } else {
                    s + (e - s) * ((h - y) / (two * h)).sqrt()
                }
            }
            _ => nan(),
        }
    }

    /// Evaluates the engine (fuzzylite's `Engine.process` after setting the
    /// inputs): returns the output values, also kept in `state` for
    /// `lock-previous`. Missing inputs count as NaN. Never allocates.
    pub fn evaluate<'s>(&self, inputs: &[T], state: &'s mut State<T, NI, NO, NR>) -> &'s [T] {
        state.n_outputs = self.n_outputs;
        for (i, slot) in state.inputs.iter_mut().enumerate() {
            let raw = inputs.get(i).copied().unwrap_or_else(nan);
            *slot = match self.input(i) {
                Some(v) if v.lock_range => clip(raw, v.min, v.max),
                _ => raw,
            };
        }
        state.n_acts = [0; NO];
        for d in state.degrees.iter_mut() {
            *d = T::zero();
        }
        state.fired = [false; NR];

        let mut r0 = 0;
        for b in 0..self.n_blocks {
            let Some(block) = self.block(b) else { continue };
            let mut r1 = r0;
            while self.rule(r1).is_some_and(|r| r.block == b) {
                r1 += 1;
            }
            self.activate(block, r0, r1, state);
            r0 = r1;
        }

        for o in 0..self.n_outputs {
            let Some(out) = self.output(o) else { continue };
            let mut v = self.defuzzify(o, out, state);
            let prev = state.values.get(o).copied().unwrap_or_else(nan);
            if out.lock_previous && nan_q(v) {
                v = prev;
            }
            if !nan_q(out.default) && nan_q(v) {
                v = out.default;
            }
            if out.lock_range {
                v = clip(v, out.min, out.max);
            }
            if let Some(slot) = state.values.get_mut(o) {
                *slot = v;
            }
        }
        state.values()
    }

    fn activate(&self, block: &Block<T>, r0: usize, r1: usize, state: &mut State<T, NI, NO, NR>) {
        let zero = T::zero();
        // degrees first for every rule of the block (fuzzylite computes each
        // right before triggering it; with General activation the order
        // matters only for antecedents on outputs, handled below).
        match block.activation {
            Activation::General => {
                for r in r0..r1 {
                    let d = self.degree(r, block, state);
                    self.trigger(r, d, block, state);
                }
            }
            Activation::First { rules, threshold } => {
                let mut n = 0;
                for r in r0..r1 {
                    let d = self.degree(r, block, state);
                    if n < rules && d > zero && d >= threshold {
                        self.trigger(r, d, block, state);
                        n += 1;
                    }
                }
            }
            Activation::Last { rules, threshold } => {
                let mut n = 0;
                for r in (r0..r1).rev() {
                    let d = self.degree(r, block, state);
                    if n < rules && d > zero && d >= threshold {
                        self.trigger(r, d, block, state);
                        n += 1;
                    }
                }
            }
            Activation::Highest { rules } | Activation::Lowest { rules } => {
                let highest = matches!(block.activation, Activation::Highest { .. });
                for r in r0..r1 {
                    let d = self.degree(r, block, state);
                    if let Some(slot) = state.degrees.get_mut(r) {
                        *slot = d;
                    }
                }
                for _ in 0..rules {
                    let mut best: Option<(usize, T)> = None;
                    for r in r0..r1 {
                        let d = state.degrees.get(r).copied().unwrap_or(zero);
                        if state.triggered(r) || !(d > zero) {
                            continue;
                        }
                        let better = match best {
                            None => true,
                            Some((_, bd)) => {
                                if highest {
                                    d > bd
                                } else {
                                    d < bd
                                }
                            }
                        };
                        if better {
                            best = Some((r, d));
                        }
                    }
                    let Some((r, d)) = best else { break };
                    self.trigger(r, d, block, state);
                }
            }
            Activation::Proportional => {
                let mut sum = zero;
                for r in r0..r1 {
                    let d = self.degree(r, block, state);
                    if let Some(slot) = state.degrees.get_mut(r) {
                        *slot = d;
                    }
                    if d > zero {
                        sum += d;
                    }
                }
                for r in r0..r1 {
                    let d = state.degrees.get(r).copied().unwrap_or(zero);
                    if d > zero {
                        self.trigger(r, d / sum, block, state);
                    }
                }
            }
            Activation::Threshold {
                comparator,
                threshold,
            } => {
                for r in r0..r1 {
                    let d = self.degree(r, block, state);
                    if comparator.test(d, threshold) {
                        self.trigger(r, d, block, state);
                    }
                }
            }
        }
    }

    /// Rule `r`'s activation degree: weight × antecedent.
    fn degree(&self, r: usize, block: &Block<T>, state: &mut State<T, NI, NO, NR>) -> T {
        let Some(rule) = self.rule(r) else {
            return T::zero();
        };
        let mut stack = [T::zero(); MAX_TOKENS];
        let mut sp = 0usize;
        for t in rule.tokens() {
            match *t {
                Token::Is {
                    var,
                    term,
                    hedges,
                    n_hedges,
                } => {
                    let hs = hedges.get(..n_hedges as usize).unwrap_or(&[]);
                    let mut v = if hs.last() == Some(&Hedge::Any) {
                        nan()
                    } else {
                        match var {
                            Var::Input(i) => match self.terms(var).get(term as usize) {
                                Some(t) => {
                                    let x =
                                        state.inputs.get(i as usize).copied().unwrap_or_else(nan);
                                    self.membership(t, x, &state.inputs)
                                }
                                None => nan(),
                            },
                            Var::Output(o) => {
                                self.grouped_degree(o as usize, term, state.acts(o as usize))
                            }
                        }
                    };
                    for h in hs.iter().rev() {
                        v = h.hedge(v);
                    }
                    if let Some(slot) = stack.get_mut(sp) {
                        *slot = v;
                    }
                    sp += 1;
                }
                Token::And | Token::Or => {
                    let (Some(&b), Some(&a)) =
                        (stack.get(sp.wrapping_sub(1)), stack.get(sp.wrapping_sub(2)))
                    else {
                        return T::zero();
                    };
                    let v = if *t == Token::And {
                        block.conjunction.map_or_else(nan, |n| n.compute(a, b))
                    } else {
                        block.disjunction.map_or_else(nan, |n| n.compute(a, b))
                    };
                    sp -= 1;
                    if let Some(slot) = stack.get_mut(sp - 1) {
                        *slot = v;
                    }
                }
            }
        }
        let d = rule.weight * stack.first().copied().unwrap_or_else(nan);
        if let Some(slot) = state.degrees.get_mut(r) {
            *slot = d;
        }
        d
    }

    fn trigger(&self, r: usize, degree: T, block: &Block<T>, state: &mut State<T, NI, NO, NR>) {
        let Some(rule) = self.rule(r) else { return };
        if let Some(slot) = state.degrees.get_mut(r) {
            *slot = degree;
        }
        let mut d = degree;
        for cl in rule.conclusions() {
            for h in cl
                .hedges
                .get(..cl.n_hedges as usize)
                .unwrap_or(&[])
                .iter()
                .rev()
            {
                d = h.hedge(d);
            }
            state.push_act(
                cl.output as usize,
                Act {
                    term: cl.term,
                    degree: sanitise(d),
                    imp: block.implication,
                },
            );
        }
        if let Some(f) = state.fired.get_mut(r) {
            *f = degree > T::zero();
        }
    }

    /// fuzzylite's `Aggregated.activation_degree(term)`: the degrees of the
    /// activated `term` combined by the output's aggregation (sum without one).
    fn grouped_degree(&self, o: usize, term: u8, acts: &[Act<T>]) -> T {
        let agg = self
            .output(o)
            .and_then(|v| v.aggregation)
            .unwrap_or(SNorm::UnboundedSum);
        let mut acc: Option<T> = None;
        for a in acts.iter().filter(|a| a.term == term) {
            acc = Some(match acc {
                None => a.degree,
                Some(p) => sanitise(agg.compute(p, a.degree)),
            });
        }
        acc.unwrap_or_else(T::zero)
    }

    /// μ of output `o`'s aggregated fuzzy set at `x`.
    #[inline]
    fn aggregated(&self, o: usize, agg: SNorm, acts: &[Act<T>], x: T, inputs: &[T]) -> T {
        let terms = self.terms(Var::Output(o as u8));
        let mut y = T::zero();
        for a in acts {
            let Some(t) = terms.get(a.term as usize) else {
                continue;
            };
            let m = self.membership(t, x, inputs);
            let v = a.imp.map_or_else(nan, |imp| imp.compute(a.degree, m));
            y = agg.compute(y, v);
        }
        y
    }

    fn defuzzify(&self, o: usize, out: &Output<T>, state: &State<T, NI, NO, NR>) -> T {
        let acts = state.acts(o);
        let zero = T::zero();
        let inputs = &state.inputs;
        match out.defuzzifier {
            Defuzzifier::WeightedAverage(_) | Defuzzifier::WeightedSum(_) => {
                let tsukamoto = self.weighted_type(o) == WeightedType::Tsukamoto;
                let terms = self.terms(Var::Output(o as u8));
                let agg = out.aggregation.unwrap_or(SNorm::UnboundedSum);
                let mut sum = if acts.is_empty() { nan() } else { zero };
                let mut weights = zero;
                // groups in order of first appearance
                for (k, a) in acts.iter().enumerate() {
                    if acts
                        .get(..k)
                        .is_some_and(|before| before.iter().any(|b| b.term == a.term))
                    {
                        continue;
                    }
                    let mut w = a.degree;
                    for b in acts.iter().skip(k + 1).filter(|b| b.term == a.term) {
                        w = sanitise(agg.compute(w, b.degree));
                    }
                    let Some(t) = terms.get(a.term as usize) else {
                        continue;
                    };
                    let z = if tsukamoto {
                        self.tsukamoto(t, w)
                    } else {
                        self.membership(t, w, inputs)
                    };
                    sum += w * z;
                    weights += w;
                }
                let y = sum / weights;
                if matches!(out.defuzzifier, Defuzzifier::WeightedSum(_)) {
                    y * weights
                } else {
                    y
                }
            }
            _ => {
                let n = out.defuzzifier.resolution().unwrap_or(1000);
                let Some(agg) = out.aggregation else {
                    return nan();
                };
                let half = c::<T>(0.5);
                let endpoints = out.grid == Grid::Endpoints;
                let last = n.saturating_sub(1);
                let dx = if endpoints {
                    (out.max - out.min) / c::<T>(last.max(1) as f64)
                } else {
                    (out.max - out.min) / c::<T>(n as f64)
                };
                let x_at = |i: usize| {
                    if !endpoints {
                        out.min + (c::<T>(i as f64) + half) * dx
                    } else if i == last {
                        out.max
                    } else {
                        c::<T>(i as f64) * dx + out.min
                    }
                };
                let mu = |x: T| self.aggregated(o, agg, acts, x, inputs);
                match out.defuzzifier {
                    Defuzzifier::Centroid(_) => {
                        let (mut num, mut den) = (zero, zero);
                        for i in 0..n {
                            let x = x_at(i);
                            let y = mu(x);
                            num += x * y;
                            den += y;
                        }
                        num / den
                    }
                    Defuzzifier::Bisector(_) => {
                        // nancumsum, |area/total − ½|, mean of x at the minimum
                        let mut total = zero;
                        for i in 0..n {
                            let y = mu(x_at(i));
                            if !nan_q(y) {
                                total += y;
                            }
                        }
                        let mut run = zero;
                        let mut best = nan::<T>();
                        let (mut sum, mut count) = (zero, 0usize);
                        for i in 0..n {
                            let x = x_at(i);
                            let y = mu(x);
                            if !nan_q(y) {
                                run += y;
                            }
                            let a = (run / total - half).abs();
                            if nan_q(a) {
                                return nan();
                            }
                            if nan_q(best) || a < best {
                                best = a;
                                sum = x;
                                count = 1;
                            } else if a == best {
                                sum += x;
                                count += 1;
                            }
                        }
                        if count == 0 {
                            nan()
                        } else {
                            sum / c::<T>(count as f64)
                        }
                    }
                    _ => {
                        let mut ymax = nan::<T>();
                        for i in 0..n {
                            let y = mu(x_at(i));
                            if nan_q(y) {
                                return nan();
                            }
                            if nan_q(ymax) || y > ymax {
                                ymax = y;
                            }
                        }
                        if !(ymax > zero) {
                            return nan();
                        }
                        let (mut first, mut last, mut sum, mut count) = (zero, zero, zero, 0usize);
                        for i in 0..n {
                            let x = x_at(i);
                            if mu(x) == ymax {
                                if count == 0 {
                                    first = x;
                                }
                                last = x;
                                sum += x;
                                count += 1;
                            }
                        }
                        match out.defuzzifier {
                            Defuzzifier::SmallestOfMaximum(_) => first,
                            Defuzzifier::LargestOfMaximum(_) => last,
                            _ => sum / c::<T>(count as f64),
                        }
                    }
                }
            }
        }
    }
}

#[inline(always)]
fn clip<T: Real>(x: T, lo: T, hi: T) -> T {
    if nan_q(x) {
        x
    } else if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

#[inline(always)]
fn s_shape<T: Real>(x: T, s: T, e: T) -> T {
    let two = c::<T>(2.0);
    if x <= s {
        T::zero()
    } else if x <= c::<T>(0.5) * (s + e) {
        let q = (x - s) / (e - s);
        two * (q * q)
    } else if x < e {
        let q = (x - e) / (e - s);
        T::one() - two * (q * q)
    } else {
        T::one()
    }
}

#[inline(always)]
fn z_shape<T: Real>(x: T, s: T, e: T) -> T {
    let two = c::<T>(2.0);
    if x <= s {
        T::one()
    } else if x < c::<T>(0.5) * (s + e) {
        let q = (x - s) / (e - s);
        T::one() - two * (q * q)
    } else if x < e {
        let q = (x - e) / (e - s);
        two * (q * q)
    } else {
        T::zero()
    }
}

/// `numpy.interp(x, xs, ys)` over interleaved `[x0, y0, x1, y1, …]` (xs increasing).
fn interp<T: Real>(x: T, xy: &[T]) -> T {
    let n = xy.len() / 2;
    let px = |i: usize| xy.get(2 * i).copied().unwrap_or_else(T::zero);
    let py = |i: usize| xy.get(2 * i + 1).copied().unwrap_or_else(T::zero);
    if n == 0 {
        return nan();
    }
    if x <= px(0) {
        return py(0);
    }
    if x >= px(n - 1) {
        return py(n - 1);
    }
    // binary search for j with px(j) <= x < px(j + 1)
    let (mut lo, mut hi) = (0usize, n - 1);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if px(mid) <= x {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let slope = (py(hi) - py(lo)) / (px(hi) - px(lo));
    slope * (x - px(lo)) + py(lo)
}

#[cfg(test)]
mod tests {
    use super::*;

    type E = Engine<f64, 2, 2, 4, 8, 16>;
    type S = State<f64, 2, 2, 8>;

    fn tri(a: f64, b: f64, c: f64) -> Term<f64> {
        Term::new(TermKind::Triangle, &[a, b, c], 1.0).unwrap()
    }

    fn prop(var: Var, term: u8, hedges: &[Hedge]) -> Token {
        let mut h = [Hedge::Not; MAX_HEDGES];
        h[..hedges.len()].copy_from_slice(hedges);
        Token::Is {
            var,
            term,
            hedges: h,
            n_hedges: hedges.len() as u8,
        }
    }

    fn then(output: u8, term: u8) -> Conclusion {
        Conclusion {
            output,
            term,
            hedges: [Hedge::Not; MAX_HEDGES],
            n_hedges: 0,
        }
    }

    /// One input over [0, 1] with "low" (1 at 0) and "high" (1 at 1); a
    /// Takagi-Sugeno output with constants 10 and a Linear 2x + 1.
    fn sugeno(activation: Activation<f64>, default: f64) -> E {
        let mut e = E::new();
        e.add_input(Input {
            min: 0.0,
            max: 1.0,
            lock_range: false,
        })
        .unwrap();
        e.add_term(Var::Input(0), tri(-1.0, 0.0, 1.0)).unwrap();
        e.add_term(Var::Input(0), tri(0.0, 1.0, 2.0)).unwrap();
        e.add_output(Output {
            min: 0.0,
            max: 20.0,
            lock_range: false,
            lock_previous: false,
            default,
            aggregation: None,
            defuzzifier: Defuzzifier::WeightedAverage(WeightedType::Automatic),
            grid: Grid::Midpoints,
        })
        .unwrap();
        e.add_term(
            Var::Output(0),
            Term::new(TermKind::Constant, &[10.0], 1.0).unwrap(),
        )
        .unwrap();
        e.add_linear(Var::Output(0), &[2.0, 1.0]).unwrap();
        e.add_block(Block {
            conjunction: Some(TNorm::AlgebraicProduct),
            disjunction: Some(SNorm::Maximum),
            implication: None,
            activation,
        })
        .unwrap();
        for (t, c) in [(0u8, 0u8), (1, 1)] {
            let mut r = Rule::new(1.0);
            r.push(prop(Var::Input(0), t, &[])).unwrap();
            r.conclude(then(0, c)).unwrap();
            e.add_rule(0, r).unwrap();
        }
        e
    }

    #[test]
    fn first_order_sugeno_by_hand() {
        let e = sugeno(Activation::General, f64::NAN);
        let mut s = S::new();
        // x = 0.25: low .75 -> 10, high .25 -> 2·.25 + 1 = 1.5
        let y = e.evaluate(&[0.25], &mut s)[0];
        assert!((y - (0.75 * 10.0 + 0.25 * 1.5)).abs() < 1e-12);
        // outside both terms: nothing fires, 0/0 = NaN, as fuzzylite
        assert!(e.evaluate(&[3.0], &mut s)[0].is_nan());
        assert!(e.evaluate(&[f64::NAN], &mut s)[0].is_nan());
        let d = sugeno(Activation::General, 7.0);
        assert_eq!(d.evaluate(&[3.0], &mut s)[0], 7.0);
    }

    #[test]
    fn activations_by_hand() {
        let mut s = S::new();
        // x = 0.25: degrees .75 (rule 0) and .25 (rule 1)
        let only = |a| {
            let e = sugeno(a, f64::NAN);
            let mut s = S::new();
            e.evaluate(&[0.25], &mut s)[0]
        };
        assert_eq!(only(Activation::Highest { rules: 1 }), 10.0);
        assert_eq!(only(Activation::Lowest { rules: 1 }), 1.5);
        assert_eq!(
            only(Activation::First {
                rules: 1,
                threshold: 0.0
            }),
            10.0
        );
        assert_eq!(
            only(Activation::Last {
                rules: 1,
                threshold: 0.0
            }),
            1.5
        );
        assert_eq!(
            only(Activation::Threshold {
                comparator: Comparator::Lt,
                threshold: 0.5
            }),
            1.5
        );
        let p = only(Activation::Proportional);
        assert!((p - (0.75 * 10.0 + 0.25 * 1.5)).abs() < 1e-12);
        let e = sugeno(Activation::Highest { rules: 1 }, f64::NAN);
        e.evaluate(&[0.25], &mut s);
        assert!(s.triggered(0) && !s.triggered(1));
    }

    #[test]
    fn lock_previous_keeps_the_last_value() {
        let mut e = sugeno(Activation::General, f64::NAN);
        if let Some(o) = e.outputs[0].as_mut() {
            o.lock_previous = true;
        }
        let mut s = S::new();
        let a = e.evaluate(&[0.25], &mut s)[0];
        assert_eq!(e.evaluate(&[3.0], &mut s)[0], a);
        s.restart();
        assert!(e.evaluate(&[3.0], &mut s)[0].is_nan());
    }

    #[test]
    fn norms_hedges_and_nan() {
        let n = f64::NAN;
        assert!(TNorm::Minimum.compute(n, 0.5).is_nan());
        assert!(SNorm::Maximum.compute(0.5, n).is_nan());
        assert_eq!(TNorm::DrasticProduct.compute(1.0, 0.3), 0.3);
        assert_eq!(TNorm::DrasticProduct.compute(0.9, 0.3), 0.0);
        assert_eq!(SNorm::DrasticSum.compute(0.0, 0.3), 0.3);
        assert_eq!(SNorm::DrasticSum.compute(0.2, 0.3), 1.0);
        assert_eq!(TNorm::HamacherProduct.compute(0.0, 0.0), 0.0);
        assert_eq!(TNorm::NilpotentMinimum.compute(0.4, 0.5), 0.0);
        assert_eq!(TNorm::NilpotentMinimum.compute(0.6, 0.5), 0.5);
        assert_eq!(SNorm::NilpotentMaximum.compute(0.6, 0.5), 1.0);
        assert!((TNorm::EinsteinProduct.compute(0.5f64, 0.5) - 0.25 / 1.25).abs() < 1e-15);
        assert!((SNorm::EinsteinSum.compute(0.5f64, 0.5) - 0.8).abs() < 1e-15);
        assert_eq!(SNorm::BoundedSum.compute(0.7, 0.7), 1.0);
        assert_eq!(TNorm::BoundedDifference.compute(0.3, 0.3), 0.0);
        assert_eq!(Hedge::Very.hedge(0.5), 0.25);
        assert_eq!(Hedge::Somewhat.hedge(0.25), 0.5);
        assert_eq!(Hedge::Extremely.hedge(0.25), 0.125);
        assert_eq!(Hedge::Seldom.hedge(0.5), 0.5);
        assert_eq!(Hedge::Any.hedge(n), 1.0);
        assert_eq!(sanitise(n), 0.0);
        assert_eq!(sanitise(f64::INFINITY), 1.0);
        assert_eq!(sanitise(f64::NEG_INFINITY), 0.0);
    }

    #[test]
    fn terms_by_hand() {
        let e = E::new();
        let m = |k, p: &[f64], x| e.membership(&Term::new(k, p, 1.0).unwrap(), x, &[]);
        assert_eq!(m(TermKind::Ramp, &[0.0, 2.0], 1.0), 0.5);
        assert_eq!(m(TermKind::Ramp, &[2.0, 0.0], 0.5), 0.75);
        assert!(m(TermKind::Ramp, &[1.0, 1.0], 0.5).is_nan());
        assert_eq!(m(TermKind::SShape, &[0.0, 2.0], 0.5), 0.125);
        assert_eq!(m(TermKind::ZShape, &[0.0, 2.0], 0.5), 0.875);
        assert_eq!(m(TermKind::Rectangle, &[2.0, 1.0], 1.5), 1.0);
        assert_eq!(m(TermKind::Binary, &[1.0, f64::INFINITY], 1.0), 1.0);
        assert_eq!(m(TermKind::Binary, &[1.0, f64::NEG_INFINITY], 1.5), 0.0);
        assert!((m(TermKind::Cosine, &[0.0, 2.0], 0.5) - 0.5).abs() < 1e-15);
        assert_eq!(m(TermKind::Concave, &[0.0, 1.0], 0.0), 0.5);
        assert!((m(TermKind::Spike, &[0.0, 10.0], 1.0) - (-1.0f64).exp()).abs() < 1e-15);
        assert_eq!(
            m(TermKind::Triangle, &[f64::NEG_INFINITY, 0.0, 1.0], -5.0),
            1.0
        );
        assert!(m(TermKind::Gaussian, &[0.0, 1.0], f64::NAN).is_nan());
        let ramp = Term::new(TermKind::Ramp, &[0.0, 2.0], 1.0).unwrap();
        assert_eq!(e.tsukamoto(&ramp, 0.5), 1.0);
        let s = Term::new(TermKind::SShape, &[0.0, 2.0], 1.0).unwrap();
        assert!((e.tsukamoto(&s, e.membership(&s, 0.7, &[])) - 0.7).abs() < 1e-12);
        let mut d = E::new();
        d.add_input(Input {
            min: 0.0,
            max: 1.0,
            lock_range: false,
        })
        .unwrap();
        let k = d
            .add_discrete(Var::Input(0), &[(0.0, 0.0), (1.0, 1.0), (2.0, 0.0)], 0.5)
            .unwrap();
        let t = d.terms(Var::Input(0))[k];
        assert_eq!(d.membership(&t, 0.5, &[]), 0.25);
        assert_eq!(d.membership(&t, 9.0, &[]), 0.0);
    }

    #[test]
    fn construction_errors() {
        let mut e = sugeno(Activation::General, 0.0);
        let mut r = Rule::new(1.0);
        r.push(prop(Var::Input(0), 0, &[])).unwrap();
        r.push(prop(Var::Input(0), 1, &[])).unwrap();
        r.push(Token::Or).unwrap();
        r.push(Token::Or).unwrap();
        r.conclude(then(0, 0)).unwrap();
        assert_eq!(e.add_rule(0, r), Err(LiteError::Malformed));
        let mut r = Rule::new(1.0);
        r.push(prop(Var::Input(0), 3, &[])).unwrap();
        r.conclude(then(0, 0)).unwrap();
        assert_eq!(e.add_rule(0, r), Err(LiteError::NoSuch("input term", 3)));
        let mut r = Rule::new(1.0);
        r.push(prop(Var::Input(0), 0, &[Hedge::Any])).unwrap();
        assert_eq!(e.add_rule(0, r), Err(LiteError::NoConclusion));
        // a Linear term with 3 coefficients on a 1-input engine
        let k = e.add_linear(Var::Output(0), &[1.0, 2.0, 3.0]).unwrap();
        let mut r = Rule::new(1.0);
        r.push(prop(Var::Input(0), 0, &[])).unwrap();
        r.conclude(then(0, k as u8)).unwrap();
        assert_eq!(
            e.add_rule(0, r),
            Err(LiteError::LinearArity {
                given: 3,
                inputs: 1
            })
        );
        assert_eq!(
            Term::new(TermKind::Triangle, &[0.0, 1.0], 1.0),
            Err(LiteError::Arity {
                kind: TermKind::Triangle,
                expected: 3,
                given: 2
            })
        );
    }
}
