//! The error of invalid parameters.

use core::fmt;

/// A parameter failed validation. Carries the field's name; `Copy`, so it can
/// be returned from embedded code without allocation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ParamError {
    /// The value must be strictly positive.
    NotPositive(&'static str),
    /// The value must be zero or positive.
    Negative(&'static str),
    /// The value is NaN or infinite.
    NotFinite(&'static str),
    /// The value lies outside its admissible range.
    OutOfRange(&'static str),
    /// A matrix that must be invertible is singular (or nearly so).
    Singular(&'static str),
}

impl ParamError {
    /// The name of the offending field.
    pub fn field(&self) -> &'static str {
        match *self {
            ParamError::NotPositive(f)
            | ParamError::Negative(f)
            | ParamError::NotFinite(f)
            | ParamError::OutOfRange(f)
            | ParamError::Singular(f) => f,
        }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamError::NotPositive(n) => write!(f, "`{n}` must be greater than zero"),
            ParamError::Negative(n) => write!(f, "`{n}` must not be negative"),
            ParamError::NotFinite(n) => write!(f, "`{n}` must be a finite number"),
            ParamError::OutOfRange(n) => write!(f, "`{n}` is out of its admissible range"),
            ParamError::Singular(n) => write!(f, "`{n}` is singular"),
        }
    }
}

impl core::error::Error for ParamError {}

/// Checks shared by every `Params::new`.
pub(crate) mod check {
    use super::ParamError;
    use crate::real::{is_finite, Real};

    pub fn finite<T: Real>(x: T, name: &'static str) -> Result<T, ParamError> {
        if is_finite(x) {
            Ok(x)
        } else {
            Err(ParamError::NotFinite(name))
        }
    }

    pub fn positive<T: Real>(x: T, name: &'static str) -> Result<T, ParamError> {
        finite(x, name)?;
        if x > T::zero() {
            Ok(x)
        } else {
            Err(ParamError::NotPositive(name))
        }
    }

    pub fn non_negative<T: Real>(x: T, name: &'static str) -> Result<T, ParamError> {
        finite(x, name)?;
        if x >= T::zero() {
            Ok(x)
        } else {
            Err(ParamError::Negative(name))
        }
    }
}
