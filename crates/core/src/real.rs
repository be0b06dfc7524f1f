//! The one float trait used across the core.

use nalgebra::RealField;

/// The scalar type of every control law: `f64` by default, `f32` on small
/// microcontrollers. Blanket-implemented for every nalgebra [`RealField`]
/// that is `Copy`.
pub trait Real: RealField + Copy {}

impl<T: RealField + Copy> Real for T {}

/// Converts an `f64` constant into `T` (exact for `f64`, rounded for `f32`).
///
/// ```
/// let half: f32 = forcectl_core::real::c(0.5);
/// assert_eq!(half, 0.5);
/// ```
#[inline(always)]
pub fn c<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}

/// Converts `T` back to `f64` (for logging and display).
#[inline(always)]
pub fn to_f64<T: Real>(x: T) -> f64 {
    nalgebra::try_convert(x).unwrap_or(f64::NAN)
}

/// `true` when `x` is neither NaN nor infinite.
#[inline(always)]
pub fn is_finite<T: Real>(x: T) -> bool {
    x.is_finite()
}

/// Smooth sign: `tanh(x / eps)`, which is `sgn(x)` away from zero and passes
/// through 0 continuously. `eps <= 0` gives the hard sign (with `sgn(0) = 0`).
#[inline]
pub fn smooth_sign<T: Real>(x: T, eps: T) -> T {
    if eps > T::zero() {
        (x / eps).tanh()
    } else if x > T::zero() {
        T::one()
    } else if x < T::zero() {
        -T::one()
    } else {
        T::zero()
    }
}
