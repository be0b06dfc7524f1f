//! The prediction model of the MPA, [BaptistaPredictive] eqs (17) and (3).
//!
//! Along the constrained direction the impedance-controlled tool obeys
//! eq. (17) with `ẋ_v = 0`, against the environment model of eq. (3):
//!
//! ```text
//! m_d·ẍ + b_d·ẋ − k_d·(x_v − x) = −f_m,    f_m = k_e·δx + ρ_e·δx·ẋ,  δx = x − x_e
//! ```
//!
//! **Contact in the model.** Eq. (3) is written for contact. With
//! [`ModelContact::Unilateral`] the model force is zero without penetration
//! and never negative, as the plant's; then, off the surface, every
//! candidate `x_v` predicts the same zero force over a short horizon and the
//! cost is flat: the optimiser cannot steer back into contact ([BaptistaPredictive]
//! assumes contact is never lost). [`ModelContact::Bilateral`] extends
//! the spring of eq. (3) to `δx < 0` (a spring that also pulls), which keeps
//! a gradient towards the surface; the IMC mismatch absorbs the difference.
//! Its damping term `ρ_e·δx·ẋ` acts in contact only: below the surface it
//! would push while the tool leaves.
//!
//! **Discretisation**: over
//! one control period `T`, with `x_v` held constant, `n` semi-implicit
//! (symplectic) Euler sub-steps of `h = T/n`:
//!
//! ```text
//! a = (k_d·(x_v − x) − b_d·v − f_m(x, v)) / m_d;   v ← v + h·a;   x ← x + h·v
//! ```
//!
//! and `f_m(k+1) = f_m(x(k+1), v(k+1))`. The semi-implicit form is chosen
//! because `x_v(k)` already moves `x(k+1)` (explicit Euler would delay its
//! effect by a period, making `H_p = 1` blind), it is stable for the stiff
//! contact at `h·sqrt((k_d + k_e)/m_d) < 2`, and it costs five products a
//! sub-step.
//!
//! [`ForceModel::step_interval`] propagates intervals through the same
//! formulas (outward, with every product's four corners), which is what the
//! branch-and-bound lower bound rests on.

use crate::error::{check, ParamError};
use crate::real::Real;

/// How the prediction model treats the tool off the surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelContact {
    /// `f_m = 0` for `δx <= 0`, and `f_m >= 0` (the plant's law).
    Unilateral,
    /// Eq. (3)'s spring for every `δx`, its damping for `δx > 0` (see the
    /// module docs).
    Bilateral,
}

/// The discrete prediction model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceModel<T: Real> {
    contact: ModelContact,
    m_d: T,
    inv_m: T,
    b_d: T,
    k_d: T,
    k_e: T,
    rho_e: T,
    x_e: T,
    h: T,
    substeps: u32,
}

/// A closed interval `[lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval<T> {
    /// Lower end.
    pub lo: T,
    /// Upper end.
    pub hi: T,
}

impl<T: Real> Interval<T> {
    /// `[v, v]`.
    #[inline(always)]
    pub fn point(v: T) -> Self {
        Self { lo: v, hi: v }
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self {
            lo: self.lo + o.lo,
            hi: self.hi + o.hi,
        }
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self {
            lo: self.lo - o.hi,
            hi: self.hi - o.lo,
        }
    }
    /// Times a scalar.
    #[inline(always)]
    fn scale(self, s: T) -> Self {
        if s >= T::zero() {
            Self {
                lo: self.lo * s,
                hi: self.hi * s,
            }
        } else {
            Self {
                lo: self.hi * s,
                hi: self.lo * s,
            }
        }
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let a = self.lo * o.lo;
        let b = self.lo * o.hi;
        let c = self.hi * o.lo;
        let d = self.hi * o.hi;
        Self {
            lo: a.min(b).min(c.min(d)),
            hi: a.max(b).max(c.max(d)),
        }
    }
    #[inline(always)]
    fn max0(self) -> Self {
        Self {
            lo: self.lo.max(T::zero()),
            hi: self.hi.max(T::zero()),
        }
    }
    /// Squared distance from `v` to the interval (0 inside).
    #[inline(always)]
    pub fn dist2(self, v: T) -> T {
        let d = if v < self.lo {
            self.lo - v
        } else if v > self.hi {
            v - self.hi
        } else {
            T::zero()
        };
        d * d
    }
}

impl<T: Real> ForceModel<T> {
    /// Target inertia `m_d` (> 0, kg), damping `b_d` (>= 0, N·s/m), stiffness
    /// `k_d` (>= 0, N/m) of the constrained axis; the environment model's
    /// stiffness `k_e` (>= 0, N/m), damping `ρ_e` (>= 0, N·s/m²) and location
    /// `x_e` (m); the control period (> 0, s) and sub-steps per period (>= 1).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        m_d: T,
        b_d: T,
        k_d: T,
        k_e: T,
        rho_e: T,
        x_e: T,
        period: T,
        substeps: u32,
    ) -> Result<Self, ParamError> {
        check::positive(m_d, "m_d")?;
        check::non_negative(b_d, "b_d")?;
        check::non_negative(k_d, "k_d")?;
        check::non_negative(k_e, "k_e")?;
        check::non_negative(rho_e, "rho_e")?;
        check::finite(x_e, "x_e")?;
        check::positive(period, "period")?;
        if substeps == 0 || substeps > 1000 {
            return Err(ParamError::out_of_range("substeps"));
        }
        let h = period / crate::real::c::<T>(substeps as f64);
        Ok(Self {
            contact: ModelContact::Unilateral,
            m_d,
            inv_m: T::one() / m_d,
            b_d,
            k_d,
            k_e,
            rho_e,
            x_e,
            h,
            substeps,
        })
    }

    /// A copy with another treatment of contact.
    pub fn with_contact(mut self, contact: ModelContact) -> Self {
        self.contact = contact;
        self
    }

    /// The treatment of contact.
    pub fn contact(&self) -> ModelContact {
        self.contact
    }

    /// The environment model's location `x_e` (m).
    pub fn x_e(&self) -> T {
        self.x_e
    }

    /// [BaptistaPredictive] eq. (3), the model's contact force at position `x`, velocity `v`.
    #[inline(always)]
    pub fn force(&self, x: T, v: T) -> T {
        let d = x - self.x_e;
        match self.contact {
            ModelContact::Unilateral => {
                if d > T::zero() {
                    (self.k_e * d + self.rho_e * d * v).max(T::zero())
                } else {
                    T::zero()
                }
            }
            // the spring extends below the surface; the damping, which
            // needs contact, does not (ρ·δx·ẋ with δx < 0 would push while
            // the tool leaves)
            ModelContact::Bilateral => self.k_e * d + self.rho_e * d.max(T::zero()) * v,
        }
    }

    /// One control period with `x_v` held: the new `(x, v)`.
    #[inline(always)]
    pub fn step(&self, mut x: T, mut v: T, x_v: T) -> (T, T) {
        for _ in 0..self.substeps {
            // [BaptistaPredictive], eq. (17): m_d ẍ = k_d (x_v − x) − b_d ẋ − f_m
            let a = (self.k_d * (x_v - x) - self.b_d * v - self.force(x, v)) * self.inv_m;
            v += self.h * a;
            x += self.h * v;
        }
        (x, v)
    }

    /// The model force as an interval, for `x`, `v` in intervals.
    #[inline(always)]
    pub fn force_interval(&self, x: Interval<T>, v: Interval<T>) -> Interval<T> {
        let d = x.sub(Interval::point(self.x_e));
        match self.contact {
            ModelContact::Unilateral => {
                let d = d.max0();
                d.scale(self.k_e).add(d.mul(v).scale(self.rho_e)).max0()
            }
            ModelContact::Bilateral => d.scale(self.k_e).add(d.max0().mul(v).scale(self.rho_e)),
        }
    }

    /// [`step`](Self::step) over intervals: encloses every `(x, v)` reachable
    /// from `x ∈ [x]`, `v ∈ [v]`, `x_v ∈ [x_v]`.
    #[inline(always)]
    pub fn step_interval(
        &self,
        mut x: Interval<T>,
        mut v: Interval<T>,
        x_v: Interval<T>,
    ) -> (Interval<T>, Interval<T>) {
        let inv_m = self.inv_m;
        for _ in 0..self.substeps {
            let f = self.force_interval(x, v);
            let a = x_v
                .sub(x)
                .scale(self.k_d)
                .sub(v.scale(self.b_d))
                .sub(f)
                .scale(inv_m);
            v = v.add(a.scale(self.h));
            x = x.add(v.scale(self.h));
        }
        (x, v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> ForceModel<f64> {
        ForceModel::new(2.5, 50.0, 250.0, 1000.0, 45.0, 0.5, 1e-3, 1).unwrap()
    }

    #[test]
    fn one_step_by_hand() {
        let m = model();
        // x = 0.51 (δ = 0.01), v = 0.1, x_v = 0.55:
        // f = 1000·0.01 + 45·0.01·0.1 = 10.045
        // a = (250·0.04 − 50·0.1 − 10.045)/2.5 = (10 − 5 − 10.045)/2.5 = −2.018
        // v' = 0.1 − 0.002018 = 0.097982; x' = 0.51 + 0.000097982
        let (x, v) = m.step(0.51, 0.1, 0.55);
        assert!((v - 0.097_982).abs() < 1e-12, "{v}");
        assert!((x - 0.510_097_982).abs() < 1e-12, "{x}");
        assert!((m.force(0.51, 0.1) - 10.045).abs() < 1e-12);
        assert_eq!(m.force(0.49, 0.1), 0.0);
    }

    #[test]
    fn bilateral_model_pulls() {
        let m = model().with_contact(ModelContact::Bilateral);
        assert!((m.force(0.49, 0.0) + 10.0).abs() < 1e-12);
        assert_eq!(model().force(0.49, 0.0), 0.0);
        // below the surface the damping term is off: leaving does not push
        assert_eq!(m.force(0.49, -1.0), m.force(0.49, 0.0));
        let i = m.force_interval(Interval::point(0.49), Interval::point(-1.0));
        assert!(i.lo <= -10.0 + 1e-12 && i.hi >= -10.0 - 1e-12, "{i:?}");
    }

    #[test]
    fn interval_step_encloses_point_steps() {
        for contact in [ModelContact::Unilateral, ModelContact::Bilateral] {
            interval_encloses(contact);
        }
    }

    fn interval_encloses(contact: ModelContact) {
        let m = ForceModel::new(2.5, 50.0, 250.0, 1000.0, 45.0, 0.5, 1e-3, 3)
            .unwrap()
            .with_contact(contact);
        let xs = Interval {
            lo: 0.495,
            hi: 0.52,
        };
        let vs = Interval { lo: -0.3, hi: 0.4 };
        let xvs = Interval { lo: 0.45, hi: 0.6 };
        let (xi, vi) = m.step_interval(xs, vs, xvs);
        let fi = m.force_interval(xi, vi);
        for i in 0..=10 {
            for j in 0..=10 {
                for k in 0..=10 {
                    let x = xs.lo + (xs.hi - xs.lo) * i as f64 / 10.0;
                    let v = vs.lo + (vs.hi - vs.lo) * j as f64 / 10.0;
                    let xv = xvs.lo + (xvs.hi - xvs.lo) * k as f64 / 10.0;
                    let (x1, v1) = m.step(x, v, xv);
                    assert!(xi.lo <= x1 && x1 <= xi.hi);
                    assert!(vi.lo <= v1 && v1 <= vi.hi);
                    let f = m.force(x1, v1);
                    assert!(fi.lo <= f && f <= fi.hi);
                }
            }
        }
    }
}
