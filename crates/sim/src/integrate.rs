//! Fixed-step integration.

use nalgebra::SVector;

/// One classical fourth-order Runge-Kutta step of `ẋ = f(t, x)` from `(t, x)`
/// over `h`.
#[inline]
pub fn rk4<const S: usize>(
    f: &mut impl FnMut(f64, &SVector<f64, S>) -> SVector<f64, S>,
    t: f64,
    x: &SVector<f64, S>,
    h: f64,
) -> SVector<f64, S> {
    let k1 = f(t, x);
    rk4_from(k1, f, t, x, h)
}

/// [`rk4`] with its first stage `k1 = f(t, x)` given (computed by the
/// caller, which had what it takes at hand): the same operations.
#[inline]
pub fn rk4_from<const S: usize>(
    k1: SVector<f64, S>,
    f: &mut impl FnMut(f64, &SVector<f64, S>) -> SVector<f64, S>,
    t: f64,
    x: &SVector<f64, S>,
    h: f64,
) -> SVector<f64, S> {
    let k2 = f(t + 0.5 * h, &(x + k1 * (0.5 * h)));
    let k3 = f(t + 0.5 * h, &(x + k2 * (0.5 * h)));
    let k4 = f(t + h, &(x + k3 * h));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn fourth_order_on_harmonic_oscillator() {
        // ẍ = −x: error after 1 s scales as h⁴.
        let mut f = |_t: f64, s: &Vector2<f64>| Vector2::new(s[1], -s[0]);
        let mut err = |h: f64| {
            let n = (1.0 / h).round() as usize;
            let mut s = Vector2::new(1.0, 0.0);
            for i in 0..n {
                s = rk4(&mut f, i as f64 * h, &s, h);
            }
            (s[0] - 1f64.cos()).abs()
        };
        let ratio = err(0.02) / err(0.01);
        assert!((ratio - 16.0).abs() < 1.0, "{ratio}");
    }
}
