//! Fuzzy inference: Mamdani and zero-order Sugeno systems, allocation-free.
//!
//! One engine serves every fuzzy system of the papers: [BaptistaPredictive]'s fuzzy
//! scaling machine, [MarquesFuzzyAdaptive]'s direct fuzzy controller and fuzzy inverse model
//! (Gaussian sets, product inference, centre-average defuzzifier, eqs
//! (11)-(13); consequent centres shifted by eq. (10)), [PositionInterface]'s 7×7 Mamdani
//! fuzzy PI (eqs (8)-(11)) and [LlamaPA10]'s gain supervisor (eqs (7.2), (7.3),
//! (7.27)). The semantics are those of `INTERFACE.md` ("Fuzzy systems"), as
//! MATLAB's Fuzzy Logic Toolbox computes them.
//!
//! Shapes are const generics, counts are runtime values: a
//! [`FuzzySystem<T, NI, NO, NS, NR>`](FuzzySystem) holds up to `NI` inputs,
//! `NO` outputs, `NS` sets per variable and `NR` rules, so one type holds any
//! system loaded from a file. [`Fis`] is the default capacity (4 inputs, 2
//! outputs, 11 sets, 128 rules).
//!
//! The system is built once (every `add_*` validates and returns
//! [`FuzzyError`]); [`FuzzySystem::evaluate`] never fails, never panics and
//! never allocates. Mamdani aggregation is computed point by point over the
//! output grid, without a buffer, so the resolution costs time, not memory.
//!
//! ```
//! use forcectl_core::fuzzy::*;
//! // [LlamaPA10] eq. (7.27): one input, Gaussian sets, singleton consequents.
//! let mut fis = Fis::<f64>::new(Kind::Sugeno, Operators::sugeno())?;
//! let e = fis.add_input(0.0, 100.0, 1.0)?;
//! let small = fis.add_input_set(e, Mf::gaussian(0.0, 20.0)?)?;
//! let large = fis.add_input_set(e, Mf::gaussian(100.0, 20.0)?)?;
//! let k = fis.add_output(0.0, 10.0, 1.0, 0.0)?;
//! let lo = fis.add_output_set(k, Mf::constant(1.0)?)?;
//! let hi = fis.add_output_set(k, Mf::constant(5.0)?)?;
//! fis.add_rule(Rule::new(Connective::And, 1.0)?.when(e, small)?.then(k, lo)?)?;
//! fis.add_rule(Rule::new(Connective::And, 1.0)?.when(e, large)?.then(k, hi)?)?;
//! let mut firing = Firing::new();
//! let k_pf = fis.evaluate(&[50.0], &mut firing).first();
//! assert!((k_pf - 3.0).abs() < 1e-12); // halfway: equal strengths
//! assert_eq!(firing.as_slice().len(), 2);
//! # Ok::<(), FuzzyError>(())
//! ```

pub mod fl;
mod mf;
mod system;

pub use mf::{Mf, MfKind};
pub use system::{
    Aggregation, AndOp, Antecedent, Connective, Defuzzifier, Firing, FuzzySystem, Implication,
    Kind, Operators, OrOp, Outputs, Rule, Variable, MAX_RESOLUTION,
};

use core::fmt;

use crate::error::ParamError;

/// NaN is the one value unequal to itself.
#[allow(clippy::eq_op)]
#[inline(always)]
pub(crate) fn is_nan<T: PartialEq + Copy>(x: T) -> bool {
    x != x
}

/// A fuzzy system with the default capacity: 4 inputs, 2 outputs, 11 sets
/// per variable, 128 rules (enough for every system of the papers:
/// [PositionInterface]'s 7×7 table is 49 rules).
pub type Fis<T = f64> = FuzzySystem<T, 4, 2, 11, 128>;

/// The firing record that goes with [`Fis`].
pub type FisFiring<T = f64> = Firing<T, 128>;

/// Why a fuzzy system could not be built or changed. `Copy`, no allocation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum FuzzyError {
    /// A parameter failed validation (not finite, `sigma <= 0`, unordered points…).
    Param(ParamError),
    /// A membership function got the wrong number of parameters.
    Arity {
        /// The kind of membership function.
        kind: MfKind,
        /// How many parameters were given.
        given: usize,
    },
    /// More inputs, outputs, sets or rules than the type's capacity.
    Capacity {
        /// `"inputs"`, `"outputs"`, `"sets"` or `"rules"`.
        what: &'static str,
        /// The capacity.
        capacity: usize,
    },
    /// A range `[lo, hi]` with `lo >= hi` (or not finite).
    EmptyRange,
    /// An input index that does not exist.
    NoSuchInput(usize),
    /// An output index that does not exist.
    NoSuchOutput(usize),
    /// A set index that does not exist in its variable.
    NoSuchSet(usize),
    /// A rule index that does not exist.
    NoSuchRule(usize),
    /// A rule without antecedents or without consequents.
    EmptyRule,
    /// The membership function does not fit the system: Sugeno outputs must
    /// be `constant`; inputs and Mamdani outputs must not be.
    WrongSetKind(MfKind),
    /// The defuzzifier does not fit the kind (`weighted_average` is for Sugeno
    /// systems, the others for Mamdani).
    WrongDefuzzifier,
    /// The Mamdani resolution must lie in `2..=MAX_RESOLUTION`.
    Resolution,
}

impl From<ParamError> for FuzzyError {
    fn from(e: ParamError) -> Self {
        FuzzyError::Param(e)
    }
}

impl fmt::Display for FuzzyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FuzzyError::Param(e) => write!(f, "{e}"),
            FuzzyError::Arity { kind, given } => write!(
                f,
                "`{}` takes {} parameters {:?}, got {given}",
                kind.name(),
                kind.arity(),
                kind.param_names()
            ),
            FuzzyError::Capacity { what, capacity } => {
                write!(f, "too many {what}: the capacity is {capacity}")
            }
            FuzzyError::EmptyRange => {
                write!(f, "range must be [lo, hi] with finite lo < hi")
            }
            FuzzyError::NoSuchInput(i) => write!(f, "no input number {i}"),
            FuzzyError::NoSuchOutput(i) => write!(f, "no output number {i}"),
            FuzzyError::NoSuchSet(i) => write!(f, "no set number {i}"),
            FuzzyError::NoSuchRule(i) => write!(f, "no rule number {i}"),
            FuzzyError::EmptyRule => {
                write!(f, "a rule needs at least one antecedent and one consequent")
            }
            FuzzyError::WrongSetKind(k) => write!(
                f,
                "a `{}` set does not fit here: sugeno outputs take `constant` sets, \
                 inputs and mamdani outputs take the other shapes",
                k.name()
            ),
            FuzzyError::WrongDefuzzifier => write!(
                f,
                "defuzzifier does not fit the kind: sugeno takes `weighted_average`, \
                 mamdani takes centroid | bisector | mom | som | lom"
            ),
            FuzzyError::Resolution => {
                write!(f, "resolution must be between 2 and {MAX_RESOLUTION}")
            }
        }
    }
}

impl core::error::Error for FuzzyError {}
