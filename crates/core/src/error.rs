//! The error of invalid parameters.

use core::fmt;

use crate::real::{to_f64, Real};

/// What is wrong with a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ParamErrorKind {
    /// The value must be strictly positive.
    NotPositive,
    /// The value must be zero or positive.
    Negative,
    /// The value is NaN or infinite.
    NotFinite,
    /// The value lies outside its admissible range.
    OutOfRange,
    /// A matrix that must be invertible is singular (or nearly so).
    Singular,
}

impl ParamErrorKind {
    /// What the value must be, as a message: "must be greater than zero".
    pub fn requirement(self) -> &'static str {
        match self {
            ParamErrorKind::NotPositive => "must be greater than zero",
            ParamErrorKind::Negative => "must not be negative",
            ParamErrorKind::NotFinite => "must be a finite number",
            ParamErrorKind::OutOfRange => "is out of its admissible range",
            ParamErrorKind::Singular => "is singular",
        }
    }
}

/// A parameter failed validation: which field (its name in the code: the
/// paper's symbol, e.g. `m_d`), which element of it (for vectors), what is
/// wrong, and the value when there is one. `Copy`, so embedded code can
/// return it without allocation; a configuration layer maps `field` and
/// `index` onto the key the user wrote.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct ParamError {
    kind: ParamErrorKind,
    field: &'static str,
    index: Option<usize>,
    /// The value's bits (so that the error is `Eq`).
    value: Option<u64>,
}

impl ParamError {
    /// `field` is not of `kind`.
    pub const fn new(kind: ParamErrorKind, field: &'static str) -> Self {
        Self {
            kind,
            field,
            index: None,
            value: None,
        }
    }

    /// `field` must be greater than zero.
    pub const fn not_positive(field: &'static str) -> Self {
        Self::new(ParamErrorKind::NotPositive, field)
    }

    /// `field` must not be negative.
    pub const fn negative(field: &'static str) -> Self {
        Self::new(ParamErrorKind::Negative, field)
    }

    /// `field` must be finite.
    pub const fn not_finite(field: &'static str) -> Self {
        Self::new(ParamErrorKind::NotFinite, field)
    }

    /// `field` is out of its admissible range.
    pub const fn out_of_range(field: &'static str) -> Self {
        Self::new(ParamErrorKind::OutOfRange, field)
    }

    /// `field` (a matrix) is singular.
    pub const fn singular(field: &'static str) -> Self {
        Self::new(ParamErrorKind::Singular, field)
    }

    /// The error concerns element `index` of the field.
    pub const fn at(mut self, index: usize) -> Self {
        self.index = Some(index);
        self
    }

    /// The offending value.
    pub fn got<T: Real>(mut self, value: T) -> Self {
        self.value = Some(to_f64(value).to_bits());
        self
    }

    /// What is wrong.
    pub fn kind(&self) -> ParamErrorKind {
        self.kind
    }

    /// The name of the offending field.
    pub fn field(&self) -> &'static str {
        self.field
    }

    /// The element of the field, for vectors.
    pub fn index(&self) -> Option<usize> {
        self.index
    }

    /// The offending value, when there is one.
    pub fn value(&self) -> Option<f64> {
        self.value.map(f64::from_bits)
    }

    /// The message without the field's name: "must not be negative, got -2".
    pub fn reason(&self) -> Reason {
        Reason(*self)
    }
}

impl fmt::Debug for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ParamError")
            .field("kind", &self.kind)
            .field("field", &self.field)
            .field("index", &self.index)
            .field("value", &self.value())
            .finish()
    }
}

/// [`ParamError::reason`]: displays what is wrong, without the field.
#[derive(Debug, Clone, Copy)]
pub struct Reason(ParamError);

impl fmt::Display for Reason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0.kind.requirement())?;
        match self.0.value() {
            Some(v) => write!(f, ", got {v}"),
            None => Ok(()),
        }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.index {
            Some(i) => write!(f, "`{}[{i}]` {}", self.field, self.reason()),
            None => write!(f, "`{}` {}", self.field, self.reason()),
        }
    }
}

impl core::error::Error for ParamError {}

/// Checks shared by every `Params::new`.
pub(crate) mod check {
    use super::ParamError;
    use crate::real::{is_finite, Real};
    use nalgebra::SVector;

    pub fn finite<T: Real>(x: T, name: &'static str) -> Result<T, ParamError> {
        if is_finite(x) {
            Ok(x)
        } else {
            Err(ParamError::not_finite(name).got(x))
        }
    }

    pub fn positive<T: Real>(x: T, name: &'static str) -> Result<T, ParamError> {
        finite(x, name)?;
        if x > T::zero() {
            Ok(x)
        } else {
            Err(ParamError::not_positive(name).got(x))
        }
    }

    pub fn non_negative<T: Real>(x: T, name: &'static str) -> Result<T, ParamError> {
        finite(x, name)?;
        if x >= T::zero() {
            Ok(x)
        } else {
            Err(ParamError::negative(name).got(x))
        }
    }

    /// Every element by `f`, the failing one's index in the error.
    pub fn each<T: Real, const N: usize>(
        v: &SVector<T, N>,
        name: &'static str,
        f: fn(T, &'static str) -> Result<T, ParamError>,
    ) -> Result<(), ParamError> {
        for (i, x) in v.iter().enumerate() {
            f(*x, name).map_err(|e| e.at(i))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages() {
        let e = ParamError::negative("k_d").at(1).got(-2.5);
        assert_eq!(e.field(), "k_d");
        assert_eq!(e.index(), Some(1));
        extern crate std;
        use std::string::ToString;
        assert_eq!(e.to_string(), "`k_d[1]` must not be negative, got -2.5");
        assert_eq!(ParamError::singular("M_T").to_string(), "`M_T` is singular");
        assert_eq!(e.reason().to_string(), "must not be negative, got -2.5");
    }
}
