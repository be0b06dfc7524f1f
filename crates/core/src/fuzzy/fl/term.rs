//! Terms (fuzzylite's `term.py`): kinds, parameters, membership and Tsukamoto inverse.

use super::ops::{nan, nan_q};
use super::{Engine, LiteError};
use crate::real::{c, Real};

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
    pub(super) kind: TermKind,
    pub(super) p: [T; 4],
    pub(super) height: T,
    pub(super) start: u16,
    pub(super) len: u16,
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

impl<
        T: Real,
        const NI: usize,
        const NO: usize,
        const NT: usize,
        const NR: usize,
        const NP: usize,
    > Engine<T, NI, NO, NT, NR, NP>
{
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
}

#[inline(always)]
pub(super) fn s_shape<T: Real>(x: T, s: T, e: T) -> T {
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
pub(super) fn z_shape<T: Real>(x: T, s: T, e: T) -> T {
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
pub(super) fn interp<T: Real>(x: T, xy: &[T]) -> T {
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
