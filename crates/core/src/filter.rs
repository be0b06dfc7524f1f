//! Low-pass filters for force signals.
//!
//! Each filter is a `Params` value (cut-off and sample rate, validated once)
//! and a `State`; `update(&params, &mut state, x)` returns the filtered sample.
//! A fresh state is primed with the first sample, so a filter started on a
//! constant signal returns that constant (no start-up transient from zero).

use crate::error::{check, ParamError};
use crate::real::{c, Real};

/// First-order low-pass `y[k] = y[k−1] + α·(x[k] − y[k−1])`, with
/// `α = 1 − exp(−2π·f_c·T)` (the exact discretisation of `1/(τs + 1)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass1<T: Real> {
    alpha: T,
}

/// Second-order Butterworth low-pass, bilinear transform with pre-warping so
/// that the −3 dB point is exactly at `f_c`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butterworth2<T: Real> {
    b: [T; 3],
    a: [T; 2],
}

/// State of a [`LowPass1`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass1State<T: Real> {
    y: T,
    primed: bool,
}

/// State of a [`Butterworth2`] (direct form I).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butterworth2State<T: Real> {
    x: [T; 2],
    y: [T; 2],
    primed: bool,
}

fn check_rates<T: Real>(cutoff: T, sample_rate: T) -> Result<(), ParamError> {
    check::positive(cutoff, "cutoff")?;
    check::positive(sample_rate, "sample_rate")?;
    if cutoff >= sample_rate / c::<T>(2.0) {
        return Err(ParamError::out_of_range("cutoff"));
    }
    Ok(())
}

impl<T: Real> LowPass1<T> {
    /// Cut-off `f_c` (Hz) and sample rate `f_s` (Hz), `0 < f_c < f_s/2`.
    pub fn new(cutoff: T, sample_rate: T) -> Result<Self, ParamError> {
        check_rates(cutoff, sample_rate)?;
        let alpha = T::one() - (-T::two_pi() * cutoff / sample_rate).exp();
        Ok(Self { alpha })
    }

    /// Filters one sample. A non-finite sample is ignored (the previous
    /// output is returned) so one bad reading cannot poison the state.
    #[inline]
    pub fn update(&self, state: &mut LowPass1State<T>, x: T) -> T {
        if !crate::real::is_finite(x) {
            return state.y;
        }
        if !state.primed {
            state.y = x;
            state.primed = true;
        } else {
            state.y += self.alpha * (x - state.y);
        }
        state.y
    }
}

impl<T: Real> Butterworth2<T> {
    /// Cut-off `f_c` (Hz) and sample rate `f_s` (Hz), `0 < f_c < f_s/2`.
    pub fn new(cutoff: T, sample_rate: T) -> Result<Self, ParamError> {
        check_rates(cutoff, sample_rate)?;
        let k = (T::pi() * cutoff / sample_rate).tan();
        let sqrt2 = c::<T>(2.0).sqrt();
        let k2 = k * k;
        let norm = T::one() / (T::one() + sqrt2 * k + k2);
        let b0 = k2 * norm;
        Ok(Self {
            b: [b0, c::<T>(2.0) * b0, b0],
            a: [
                c::<T>(2.0) * (k2 - T::one()) * norm,
                (T::one() - sqrt2 * k + k2) * norm,
            ],
        })
    }

    /// Filters one sample; a non-finite sample is ignored as in [`LowPass1`].
    #[inline]
    pub fn update(&self, s: &mut Butterworth2State<T>, x: T) -> T {
        if !crate::real::is_finite(x) {
            return s.y[0];
        }
        if !s.primed {
            s.x = [x, x];
            s.y = [x, x];
            s.primed = true;
            return x;
        }
        let y = self.b[0] * x + self.b[1] * s.x[0] + self.b[2] * s.x[1]
            - self.a[0] * s.y[0]
            - self.a[1] * s.y[1];
        s.x = [x, s.x[0]];
        s.y = [y, s.y[0]];
        y
    }
}

/// A choice of force filter, as an experiment configures it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Filter<T: Real> {
    /// No filtering.
    None,
    /// [`LowPass1`].
    FirstOrder(LowPass1<T>),
    /// [`Butterworth2`].
    Butterworth2(Butterworth2<T>),
}

/// State of a [`Filter`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterState<T: Real> {
    first: LowPass1State<T>,
    second: Butterworth2State<T>,
}

impl<T: Real> Default for LowPass1State<T> {
    fn default() -> Self {
        Self {
            y: T::zero(),
            primed: false,
        }
    }
}

impl<T: Real> Default for Butterworth2State<T> {
    fn default() -> Self {
        Self {
            x: [T::zero(); 2],
            y: [T::zero(); 2],
            primed: false,
        }
    }
}

impl<T: Real> Default for FilterState<T> {
    fn default() -> Self {
        Self {
            first: LowPass1State::default(),
            second: Butterworth2State::default(),
        }
    }
}

impl<T: Real> Filter<T> {
    /// Filters one sample.
    #[inline]
    pub fn update(&self, state: &mut FilterState<T>, x: T) -> T {
        match self {
            Filter::None => x,
            Filter::FirstOrder(f) => f.update(&mut state.first, x),
            Filter::Butterworth2(f) => f.update(&mut state.second, x),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steady-state gain of a sinusoid through the filter, measured.
    fn gain<F: FnMut(f64) -> f64>(mut f: F, freq: f64, fs: f64) -> f64 {
        let n = (fs * 20.0 / freq.min(1.0)) as usize + 20000;
        let mut peak: f64 = 0.0;
        for k in 0..n {
            let t = k as f64 / fs;
            let y = f((core::f64::consts::TAU * freq * t).sin());
            if k > n / 2 {
                peak = peak.max(y.abs());
            }
        }
        peak
    }

    #[test]
    fn butterworth_is_3db_at_cutoff_and_unity_at_dc() {
        let fs = 1000.0;
        let f = Butterworth2::new(20.0, fs).unwrap();
        let mut s = Butterworth2State::default();
        let g = gain(|x| f.update(&mut s, x), 20.0, fs);
        assert!((g - core::f64::consts::FRAC_1_SQRT_2).abs() < 2e-3, "{g}");
        let mut s = Butterworth2State::default();
        let mut y = 0.0;
        f.update(&mut s, 0.0);
        for _ in 0..2000 {
            y = f.update(&mut s, 3.0);
        }
        assert!((y - 3.0).abs() < 1e-9);
        // −40 dB/decade: at 10·f_c the gain is about 0.01
        let mut s = Butterworth2State::default();
        let g = gain(|x| f.update(&mut s, x), 200.0, fs);
        assert!(g < 0.012, "{g}");
    }

    #[test]
    fn first_order_step_response() {
        let f = LowPass1::new(10.0, 1000.0).unwrap();
        let mut s = LowPass1State::default();
        f.update(&mut s, 0.0);
        let mut y: f64 = 0.0;
        // after one time constant (1/(2π·10) s = 15.9 samples) ≈ 63 %
        let tau_samples = (1000.0 / (core::f64::consts::TAU * 10.0)).round() as usize;
        for _ in 0..tau_samples {
            y = f.update(&mut s, 1.0);
        }
        assert!((y - 0.632).abs() < 0.02, "{y}");
    }

    #[test]
    fn rejects_cutoff_above_nyquist_and_ignores_nan() {
        assert_eq!(
            Butterworth2::<f64>::new(600.0, 1000.0),
            Err(ParamError::out_of_range("cutoff"))
        );
        assert_eq!(
            LowPass1::<f64>::new(-1.0, 1000.0),
            Err(ParamError::not_positive("cutoff").got(-1.0))
        );
        let f = LowPass1::new(10.0, 1000.0).unwrap();
        let mut s = LowPass1State::default();
        f.update(&mut s, 2.0);
        assert_eq!(f.update(&mut s, f64::NAN), 2.0);
    }
}
