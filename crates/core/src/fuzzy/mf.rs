//! Membership functions, with the formulas and edge conventions of MATLAB's
//! Fuzzy Logic Toolbox (`trimf`, `trapmf`, `gaussmf`, `gauss2mf`, `sigmf`,
//! `gbellmf`), which scikit-fuzzy and fuzzylite share.
//!
//! Parameters follow `INTERFACE.md` ("Fuzzy systems"), which differs from
//! MATLAB only for the Gaussians: `gaussian [mean, sigma]` where MATLAB writes
//! `gaussmf [sigma, c]`. The Gaussian is `exp(−(x − m)² / (2σ²))`; [LlamaPA10]
//! (sec. 7.1.2.2) writes `exp(−((x − ρ)/σ)²)`, i.e. its σ is this σ·√2.

use super::FuzzyError;
use crate::error::{check, ParamError};
use crate::real::{c, Real};

/// The shapes of membership function, by their schema names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MfKind {
    /// `triangle [a, b, c]`, `a ≤ b ≤ c`.
    Triangle,
    /// `trapezoid [a, b, c, d]`, `a ≤ b ≤ c ≤ d`.
    Trapezoid,
    /// `gaussian [mean, sigma]`, `sigma > 0`.
    Gaussian,
    /// `gaussian2 [mean1, sigma1, mean2, sigma2]`: the left flank of the
    /// first Gaussian, the right flank of the second, 1 between.
    Gaussian2,
    /// `left_gaussian [mean, sigma]`: 1 below the mean (open to the left).
    LeftGaussian,
    /// `right_gaussian [mean, sigma]`: 1 above the mean (open to the right).
    RightGaussian,
    /// `sigmoid [slope, center]`: `1 / (1 + exp(−slope·(x − center)))`.
    Sigmoid,
    /// `bell [a, b, c]`: `1 / (1 + |(x − c)/a|^(2b))`, `a > 0`, `b > 0`.
    Bell,
    /// `constant [value]`: the consequent of a zero-order Sugeno rule.
    Constant,
}

impl MfKind {
    /// Every kind, in schema order.
    pub const ALL: [MfKind; 9] = [
        MfKind::Triangle,
        MfKind::Trapezoid,
        MfKind::Gaussian,
        MfKind::Gaussian2,
        MfKind::LeftGaussian,
        MfKind::RightGaussian,
        MfKind::Sigmoid,
        MfKind::Bell,
        MfKind::Constant,
    ];

    /// The schema name (`"triangle"`, …).
    pub fn name(self) -> &'static str {
        match self {
            MfKind::Triangle => "triangle",
            MfKind::Trapezoid => "trapezoid",
            MfKind::Gaussian => "gaussian",
            MfKind::Gaussian2 => "gaussian2",
            MfKind::LeftGaussian => "left_gaussian",
            MfKind::RightGaussian => "right_gaussian",
            MfKind::Sigmoid => "sigmoid",
            MfKind::Bell => "bell",
            MfKind::Constant => "constant",
        }
    }

    /// The kind of a schema name.
    pub fn from_name(name: &str) -> Option<MfKind> {
        MfKind::ALL.iter().copied().find(|k| k.name() == name)
    }

    /// How many parameters the kind takes.
    pub fn arity(self) -> usize {
        match self {
            MfKind::Constant => 1,
            MfKind::Gaussian | MfKind::LeftGaussian | MfKind::RightGaussian | MfKind::Sigmoid => 2,
            MfKind::Triangle | MfKind::Bell => 3,
            MfKind::Trapezoid | MfKind::Gaussian2 => 4,
        }
    }

    /// The parameters' names, in order (for error messages).
    pub fn param_names(self) -> &'static [&'static str] {
        match self {
            MfKind::Triangle => &["a", "b", "c"],
            MfKind::Trapezoid => &["a", "b", "c", "d"],
            MfKind::Gaussian | MfKind::LeftGaussian | MfKind::RightGaussian => &["mean", "sigma"],
            MfKind::Gaussian2 => &["mean1", "sigma1", "mean2", "sigma2"],
            MfKind::Sigmoid => &["slope", "center"],
            MfKind::Bell => &["a", "b", "c"],
            MfKind::Constant => &["value"],
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape<T> {
    Triangle(T, T, T),
    Trapezoid(T, T, T, T),
    Gaussian(T, T),
    Gaussian2(T, T, T, T),
    LeftGaussian(T, T),
    RightGaussian(T, T),
    Sigmoid(T, T),
    Bell(T, T, T),
    Constant(T),
}

/// A validated membership function μ(x) ∈ [0, 1] (or, for `constant`, the
/// consequent value of a Sugeno rule).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mf<T> {
    shape: Shape<T>,
}

/// `exp(−(x − m)² / (2σ²))`, written as scikit-fuzzy's `gaussmf` so that the
/// two agree to the last bit.
#[inline(always)]
fn gauss<T: Real>(x: T, m: T, s: T) -> T {
    let d = x - m;
    (-(d * d) / (c::<T>(2.0) * (s * s))).exp()
}

fn ordered<T: Real>(p: &[T], name: &'static str) -> Result<(), ParamError> {
    for w in p.windows(2) {
        if let [a, b] = *w {
            if a > b {
                return Err(ParamError::out_of_range(name));
            }
        }
    }
    Ok(())
}

impl<T: Real> Mf<T> {
    /// A membership function of `kind` from its parameters, checked: all finite,
    /// exactly `kind.arity()` of them, ordered points (`triangle`, `trapezoid`),
    /// `sigma > 0`, `bell` with `a > 0` and `b > 0`.
    pub fn new(kind: MfKind, params: &[T]) -> Result<Self, FuzzyError> {
        if params.len() != kind.arity() {
            return Err(FuzzyError::Arity {
                kind,
                given: params.len(),
            });
        }
        let names = kind.param_names();
        for (p, n) in params.iter().zip(names) {
            check::finite(*p, n)?;
        }
        let p = |i: usize| params.get(i).copied().unwrap_or_else(T::zero);
        let shape = match kind {
            MfKind::Triangle => {
                ordered(params, "triangle params (need a <= b <= c)")?;
                Shape::Triangle(p(0), p(1), p(2))
            }
            MfKind::Trapezoid => {
                ordered(params, "trapezoid params (need a <= b <= c <= d)")?;
                Shape::Trapezoid(p(0), p(1), p(2), p(3))
            }
            MfKind::Gaussian => Shape::Gaussian(p(0), check::positive(p(1), "sigma")?),
            MfKind::Gaussian2 => Shape::Gaussian2(
                p(0),
                check::positive(p(1), "sigma1")?,
                p(2),
                check::positive(p(3), "sigma2")?,
            ),
            MfKind::LeftGaussian => Shape::LeftGaussian(p(0), check::positive(p(1), "sigma")?),
            MfKind::RightGaussian => Shape::RightGaussian(p(0), check::positive(p(1), "sigma")?),
            MfKind::Sigmoid => Shape::Sigmoid(p(0), p(1)),
            MfKind::Bell => Shape::Bell(
                check::positive(p(0), "a")?,
                check::positive(p(1), "b")?,
                p(2),
            ),
            MfKind::Constant => Shape::Constant(p(0)),
        };
        Ok(Self { shape })
    }

    /// `triangle [a, b, c]`.
    pub fn triangle(a: T, b: T, c: T) -> Result<Self, FuzzyError> {
        Self::new(MfKind::Triangle, &[a, b, c])
    }
    /// `trapezoid [a, b, c, d]`.
    pub fn trapezoid(a: T, b: T, c: T, d: T) -> Result<Self, FuzzyError> {
        Self::new(MfKind::Trapezoid, &[a, b, c, d])
    }
    /// `gaussian [mean, sigma]`.
    pub fn gaussian(mean: T, sigma: T) -> Result<Self, FuzzyError> {
        Self::new(MfKind::Gaussian, &[mean, sigma])
    }
    /// `constant [value]`.
    pub fn constant(value: T) -> Result<Self, FuzzyError> {
        Self::new(MfKind::Constant, &[value])
    }

    /// The kind.
    pub fn kind(&self) -> MfKind {
        match self.shape {
            Shape::Triangle(..) => MfKind::Triangle,
            Shape::Trapezoid(..) => MfKind::Trapezoid,
            Shape::Gaussian(..) => MfKind::Gaussian,
            Shape::Gaussian2(..) => MfKind::Gaussian2,
            Shape::LeftGaussian(..) => MfKind::LeftGaussian,
            Shape::RightGaussian(..) => MfKind::RightGaussian,
            Shape::Sigmoid(..) => MfKind::Sigmoid,
            Shape::Bell(..) => MfKind::Bell,
            Shape::Constant(..) => MfKind::Constant,
        }
    }

    /// The parameters in schema order; the first `kind().arity()` are used.
    pub fn params(&self) -> [T; 4] {
        let z = T::zero();
        match self.shape {
            Shape::Triangle(a, b, c) | Shape::Bell(a, b, c) => [a, b, c, z],
            Shape::Trapezoid(a, b, c, d) | Shape::Gaussian2(a, b, c, d) => [a, b, c, d],
            Shape::Gaussian(a, b)
            | Shape::LeftGaussian(a, b)
            | Shape::RightGaussian(a, b)
            | Shape::Sigmoid(a, b) => [a, b, z, z],
            Shape::Constant(a) => [a, z, z, z],
        }
    }

    /// The centre: the peak of a triangle, the middle of a trapezoid's top,
    /// the mean of a Gaussian (the middle of a `gaussian2`'s plateau), the
    /// centre of a sigmoid or bell, the value of a constant. This is the `y^l`
    /// of the centre-average defuzzifier ([MarquesFuzzyAdaptive] eq. (12), [LlamaPA10] eq. (7.3)).
    pub fn centre(&self) -> T {
        let half = c::<T>(0.5);
        match self.shape {
            Shape::Triangle(_, b, _) => b,
            Shape::Trapezoid(_, b, c, _) => (b + c) * half,
            Shape::Gaussian(m, _) | Shape::LeftGaussian(m, _) | Shape::RightGaussian(m, _) => m,
            Shape::Gaussian2(m1, _, m2, _) => (m1 + m2) * half,
            Shape::Sigmoid(_, c) | Shape::Bell(_, _, c) => c,
            Shape::Constant(v) => v,
        }
    }

    /// The same shape moved by `delta` along x (every location parameter plus
    /// `delta`; widths and slopes unchanged). [MarquesFuzzyAdaptive] eq. (10) moves
    /// consequent centres this way.
    pub fn shifted(&self, delta: T) -> Self {
        let d = delta;
        let shape = match self.shape {
            Shape::Triangle(a, b, c) => Shape::Triangle(a + d, b + d, c + d),
            Shape::Trapezoid(a, b, c, e) => Shape::Trapezoid(a + d, b + d, c + d, e + d),
            Shape::Gaussian(m, s) => Shape::Gaussian(m + d, s),
            Shape::Gaussian2(m1, s1, m2, s2) => Shape::Gaussian2(m1 + d, s1, m2 + d, s2),
            Shape::LeftGaussian(m, s) => Shape::LeftGaussian(m + d, s),
            Shape::RightGaussian(m, s) => Shape::RightGaussian(m + d, s),
            Shape::Sigmoid(a, c) => Shape::Sigmoid(a, c + d),
            Shape::Bell(a, b, c) => Shape::Bell(a, b, c + d),
            Shape::Constant(v) => Shape::Constant(v + d),
        };
        Self { shape }
    }

    /// A closed interval outside which μ is exactly 0 (the triangle's
    /// `[a, c]`, the trapezoid's `[a, d]`), or `None` when μ is positive
    /// everywhere (Gaussians, sigmoid, bell) or the set is a `constant`.
    /// The Mamdani grid loop skips the points outside it.
    pub fn support(&self) -> Option<(T, T)> {
        match self.shape {
            Shape::Triangle(a, _, c) => Some((a, c)),
            Shape::Trapezoid(a, _, _, d) => Some((a, d)),
            _ => None,
        }
    }

    /// μ(x). Exact at the edges, as MATLAB: a triangle is 0 at and outside
    /// `a` and `c` and 1 at `b`, so `a = b` gives a vertical left edge with
    /// μ(a) = 1 (a left shoulder over a range that starts at `a`); a trapezoid
    /// is 1 on `[b, c]` and 0 below `a` and above `d`, so `a = b = c` is a step
    /// up at `a`. A NaN `x` gives 0. For `constant` this is the value itself.
    #[inline]
    pub fn membership(&self, x: T) -> T {
        let zero = T::zero();
        let one = T::one();
        if super::is_nan(x) {
            return zero;
        }
        match self.shape {
            Shape::Triangle(a, b, c) => {
                // trimf: 0 outside (a, c), slopes inside, 1 at x == b.
                if x == b {
                    one
                } else if a < x && x < b {
                    (x - a) / (b - a)
                } else if b < x && x < c {
                    (c - x) / (c - b)
                } else {
                    zero
                }
            }
            Shape::Trapezoid(a, b, c, d) => {
                // trapmf: min of a rising edge (1 from b on) and a falling one (1 up to c).
                let y1 = if x >= b {
                    one
                } else if x < a {
                    zero
                } else {
                    (x - a) / (b - a)
                };
                let y2 = if x <= c {
                    one
                } else if x > d {
                    zero
                } else {
                    (d - x) / (d - c)
                };
                if y1 < y2 {
                    y1
                } else {
                    y2
                }
            }
            Shape::Gaussian(m, s) => gauss(x, m, s),
            Shape::Gaussian2(m1, s1, m2, s2) => {
                // gauss2mf: product of the two one-sided flanks.
                let y1 = if x <= m1 { gauss(x, m1, s1) } else { one };
                let y2 = if x >= m2 { gauss(x, m2, s2) } else { one };
                y1 * y2
            }
            Shape::LeftGaussian(m, s) => {
                if x <= m {
                    one
                } else {
                    gauss(x, m, s)
                }
            }
            Shape::RightGaussian(m, s) => {
                if x >= m {
                    one
                } else {
                    gauss(x, m, s)
                }
            }
            Shape::Sigmoid(a, c) => one / (one + (-a * (x - c)).exp()),
            Shape::Bell(a, b, centre) => {
                one / (one + ((x - centre) / a).abs().powf(c::<T>(2.0) * b))
            }
            Shape::Constant(v) => v,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ParamErrorKind;

    fn mf(kind: MfKind, p: &[f64]) -> Mf<f64> {
        Mf::new(kind, p).unwrap()
    }
    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn triangle_by_hand() {
        let t = mf(MfKind::Triangle, &[-1.0, 0.0, 2.0]);
        assert_eq!(t.membership(-1.0), 0.0);
        assert!(close(t.membership(-0.5), 0.5));
        assert_eq!(t.membership(0.0), 1.0);
        assert!(close(t.membership(1.5), 0.25));
        assert_eq!(t.membership(2.0), 0.0);
        assert_eq!(t.membership(3.0), 0.0);
        // a = b: vertical left edge, 1 at a, 0 below.
        let l = mf(MfKind::Triangle, &[-1.0, -1.0, 0.0]);
        assert_eq!(l.membership(-1.0), 1.0);
        assert!(close(l.membership(-0.25), 0.25));
        assert_eq!(l.membership(-1.0 - 1e-12), 0.0);
        // b = c: right shoulder
        let r = mf(MfKind::Triangle, &[0.0, 1.0, 1.0]);
        assert_eq!(r.membership(1.0), 1.0);
        assert!(close(r.membership(0.75), 0.75));
        // a = b = c: a single point
        let p = mf(MfKind::Triangle, &[0.5, 0.5, 0.5]);
        assert_eq!(p.membership(0.5), 1.0);
        assert_eq!(p.membership(0.6), 0.0);
    }

    #[test]
    fn trapezoid_by_hand() {
        let t = mf(MfKind::Trapezoid, &[-1.0, -0.5, 0.5, 1.0]);
        assert!(close(t.membership(-0.75), 0.5));
        assert_eq!(t.membership(0.0), 1.0);
        assert_eq!(t.membership(-0.5), 1.0);
        assert_eq!(t.membership(0.5), 1.0);
        assert!(close(t.membership(0.9), 0.2));
        assert_eq!(t.membership(1.0), 0.0);
        assert_eq!(t.membership(-1.0), 0.0);
        // a = b = c: a step up at a, then the falling edge to d.
        let s = mf(MfKind::Trapezoid, &[0.0, 0.0, 0.0, 1.0]);
        assert_eq!(s.membership(-1e-12), 0.0);
        assert_eq!(s.membership(0.0), 1.0);
        assert!(close(s.membership(0.25), 0.75));
        // b = c = d: rising edge then a step down after d.
        let s = mf(MfKind::Trapezoid, &[0.0, 1.0, 1.0, 1.0]);
        assert_eq!(s.membership(1.0), 1.0);
        assert_eq!(s.membership(1.0 + 1e-12), 0.0);
        // left shoulder a = b = -inf-ish range start
        let s = mf(MfKind::Trapezoid, &[-1.0, -1.0, -0.5, 0.0]);
        assert_eq!(s.membership(-1.0), 1.0);
        assert!(close(s.membership(-0.25), 0.5));
    }

    #[test]
    fn gaussians_by_hand() {
        let g = mf(MfKind::Gaussian, &[1.0, 0.5]);
        assert_eq!(g.membership(1.0), 1.0);
        // one sigma away: exp(-1/2)
        assert!(close(g.membership(1.5), (-0.5f64).exp()));
        assert!(close(g.membership(0.0), (-2.0f64).exp()));
        let g2 = mf(MfKind::Gaussian2, &[-1.0, 0.5, 1.0, 0.25]);
        assert_eq!(g2.membership(0.0), 1.0);
        assert_eq!(g2.membership(-1.0), 1.0);
        assert!(close(g2.membership(-1.5), (-0.5f64).exp()));
        assert!(close(g2.membership(1.25), (-0.5f64).exp()));
        let l = mf(MfKind::LeftGaussian, &[0.0, 1.0]);
        assert_eq!(l.membership(-5.0), 1.0);
        assert!(close(l.membership(1.0), (-0.5f64).exp()));
        let r = mf(MfKind::RightGaussian, &[0.0, 1.0]);
        assert_eq!(r.membership(5.0), 1.0);
        assert!(close(r.membership(-2.0), (-2.0f64).exp()));
    }

    #[test]
    fn sigmoid_bell_constant_by_hand() {
        let s = mf(MfKind::Sigmoid, &[2.0, 1.0]);
        assert!(close(s.membership(1.0), 0.5));
        assert!(close(s.membership(2.0), 1.0 / (1.0 + (-2.0f64).exp())));
        let b = mf(MfKind::Bell, &[2.0, 1.0, 0.0]);
        assert_eq!(b.membership(0.0), 1.0);
        // |x/a|^2 = 1 at x = 2
        assert!(close(b.membership(2.0), 0.5));
        assert!(close(b.membership(4.0), 0.2));
        let k = mf(MfKind::Constant, &[0.3]);
        assert_eq!(k.membership(123.0), 0.3);
        assert_eq!(k.centre(), 0.3);
    }

    #[test]
    fn nan_is_zero_membership() {
        let t = mf(MfKind::Gaussian, &[0.0, 1.0]);
        assert_eq!(t.membership(f64::NAN), 0.0);
    }

    #[test]
    fn validation() {
        use crate::error::ParamError;
        assert_eq!(
            Mf::new(MfKind::Gaussian, &[0.0, 0.0]),
            Err(FuzzyError::Param(
                ParamError::not_positive("sigma").got(0.0)
            ))
        );
        assert_eq!(
            Mf::new(MfKind::Gaussian, &[0.0, -1.0]),
            Err(FuzzyError::Param(
                ParamError::not_positive("sigma").got(-1.0)
            ))
        );
        let kind = |r: Result<Mf<f64>, FuzzyError>| match r {
            Err(FuzzyError::Param(p)) => Some((p.kind(), p.field())),
            _ => None,
        };
        assert_eq!(
            kind(Mf::new(MfKind::Triangle, &[0.0, -1.0, 1.0])).map(|k| k.0),
            Some(ParamErrorKind::OutOfRange)
        );
        assert_eq!(
            kind(Mf::new(MfKind::Trapezoid, &[0.0, 1.0, 0.5, 2.0])).map(|k| k.0),
            Some(ParamErrorKind::OutOfRange)
        );
        assert_eq!(
            Mf::new(MfKind::Triangle, &[0.0, 1.0]),
            Err(FuzzyError::Arity {
                kind: MfKind::Triangle,
                given: 2
            })
        );
        assert_eq!(
            kind(Mf::new(MfKind::Bell, &[0.0, 1.0, 0.0])),
            Some((ParamErrorKind::NotPositive, "a"))
        );
        assert_eq!(
            kind(Mf::new(MfKind::Triangle, &[f64::NAN, 0.0, 1.0])),
            Some((ParamErrorKind::NotFinite, "a"))
        );
    }

    #[test]
    fn shift_moves_centre() {
        let t = mf(MfKind::Triangle, &[-1.0, 0.0, 1.0]).shifted(0.25);
        assert_eq!(t.centre(), 0.25);
        assert_eq!(t.membership(0.25), 1.0);
        assert_eq!(t.params(), [-0.75, 0.25, 1.25, 0.0]);
    }
}
