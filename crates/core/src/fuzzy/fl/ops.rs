//! Norms, hedges and comparators, with numpy's NaN handling (fuzzylite's `norm.py`, `hedge.py`).

use crate::real::{c, Real};

#[allow(clippy::eq_op)]
#[inline(always)]
pub(super) fn nan_q<T: Real>(x: T) -> bool {
    x != x
}

#[inline(always)]
pub(super) fn nan<T: Real>() -> T {
    c::<T>(f64::NAN)
}

/// `numpy.minimum`: NaN if either is NaN.
#[inline(always)]
pub(super) fn np_min<T: Real>(a: T, b: T) -> T {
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
pub(super) fn np_max<T: Real>(a: T, b: T) -> T {
    if nan_q(a) || nan_q(b) {
        nan()
    } else if b > a {
        b
    } else {
        a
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
    pub(super) fn test<T: Real>(self, a: T, b: T) -> bool {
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
