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

/// [`ForceModel::mode`] bit: the bilateral contact law.
pub(crate) const MODE_BILATERAL: u8 = 1;
/// [`ForceModel::mode`] bit: one sub-step per period.
pub(crate) const MODE_ONE_SUBSTEP: u8 = 2;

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
    /// Times a scalar known to be `>= 0` (every gain of a [`ForceModel`]
    /// is, by construction): [`scale`](Self::scale)'s first branch, without
    /// the test, so lane loops over it vectorise.
    #[inline(always)]
    fn scale_nonneg(self, s: T) -> Self {
        Self {
            lo: self.lo * s,
            hi: self.hi * s,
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

/// Closed intervals lane by lane (structure of arrays): `[lo[i], hi[i]]`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct IntervalLanes<T, const M: usize> {
    pub(crate) lo: [T; M],
    pub(crate) hi: [T; M],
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
        match self.contact {
            ModelContact::Unilateral => self.unilateral(x, v),
            // the spring extends below the surface; the damping, which
            // needs contact, does not (ρ·δx·ẋ with δx < 0 would push while
            // the tool leaves)
            ModelContact::Bilateral => self.bilateral(x, v),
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

    /// The search's specialisation of this model: [`MODE_BILATERAL`] and
    /// [`MODE_ONE_SUBSTEP`] bits, so that the solver's inner loops are
    /// compiled once per contact law and without a sub-step loop in the
    /// common single-sub-step case.
    #[inline(always)]
    pub(crate) fn mode(&self) -> u8 {
        let mut k = 0;
        if self.contact == ModelContact::Bilateral {
            k |= MODE_BILATERAL;
        }
        if self.substeps == 1 {
            k |= MODE_ONE_SUBSTEP;
        }
        k
    }

    #[inline(always)]
    fn substeps_k<const K: u8>(&self) -> u32 {
        if K & MODE_ONE_SUBSTEP != 0 {
            1
        } else {
            self.substeps
        }
    }

    /// [`force`](Self::force) for a model of mode `K` (the same value).
    #[inline(always)]
    pub(crate) fn force_k<const K: u8>(&self, x: T, v: T) -> T {
        if K & MODE_BILATERAL != 0 {
            self.bilateral(x, v)
        } else {
            self.unilateral(x, v)
        }
    }

    /// [`step`](Self::step) for a model of mode `K` (the same operations).
    #[inline(always)]
    pub(crate) fn step_k<const K: u8>(&self, mut x: T, mut v: T, x_v: T) -> (T, T) {
        for _ in 0..self.substeps_k::<K>() {
            // [BaptistaPredictive], eq. (17): m_d ẍ = k_d (x_v − x) − b_d ẋ − f_m
            let a = (self.k_d * (x_v - x) - self.b_d * v - self.force_k::<K>(x, v)) * self.inv_m;
            v += self.h * a;
            x += self.h * v;
        }
        (x, v)
    }

    /// [`step`](Self::step) for `M` children of one node at once (structure
    /// of arrays, one lane per alternative): every lane starts from the
    /// common `(x0, v0)` with its own `x_v`. The first sub-step's damping
    /// and contact force do not depend on `x_v` and are computed once; the
    /// lanes then run the same operations in the same order as `step`, so
    /// each lane is bit-identical to `step(x0, v0, xv[i])`.
    #[inline(always)]
    pub(crate) fn step_lanes<const K: u8, const M: usize>(
        &self,
        x0: T,
        v0: T,
        xv: &[T; M],
        x: &mut [T; M],
        v: &mut [T; M],
    ) {
        let n = self.substeps_k::<K>();
        if n == 0 {
            *x = [x0; M];
            *v = [v0; M];
            return;
        }
        let bv = self.b_d * v0;
        let f0 = self.force_k::<K>(x0, v0);
        for ((xo, vo), &u) in x.iter_mut().zip(v.iter_mut()).zip(xv.iter()) {
            // [BaptistaPredictive], eq. (17), as in `step`
            let a = (self.k_d * (u - x0) - bv - f0) * self.inv_m;
            let v1 = v0 + self.h * a;
            *vo = v1;
            *xo = x0 + self.h * v1;
        }
        for _ in 1..n {
            self.substep_lanes::<K, M>(x, v, xv);
        }
    }

    /// [`step`](Self::step) lane by lane, each lane from its own state.
    #[inline(always)]
    pub(crate) fn hold_lanes<const K: u8, const M: usize>(
        &self,
        x: &mut [T; M],
        v: &mut [T; M],
        xv: &[T; M],
    ) {
        for _ in 0..self.substeps_k::<K>() {
            self.substep_lanes::<K, M>(x, v, xv);
        }
    }

    #[inline(always)]
    fn substep_lanes<const K: u8, const M: usize>(
        &self,
        x: &mut [T; M],
        v: &mut [T; M],
        xv: &[T; M],
    ) {
        for ((x, v), &u) in x.iter_mut().zip(v.iter_mut()).zip(xv.iter()) {
            let f = self.force_k::<K>(*x, *v);
            let a = (self.k_d * (u - *x) - self.b_d * *v - f) * self.inv_m;
            *v += self.h * a;
            *x += self.h * *v;
        }
    }

    /// [`force`](Self::force) lane by lane.
    #[inline(always)]
    pub(crate) fn force_lanes<const K: u8, const M: usize>(
        &self,
        x: &[T; M],
        v: &[T; M],
        f: &mut [T; M],
    ) {
        for ((f, &x), &v) in f.iter_mut().zip(x.iter()).zip(v.iter()) {
            *f = self.force_k::<K>(x, v);
        }
    }

    /// The unilateral force of [`force`](Self::force), without a branch (the
    /// same value: the clamped spring-damper where `δx > 0`, else 0).
    #[inline(always)]
    fn unilateral(&self, x: T, v: T) -> T {
        let d = x - self.x_e;
        let f = (self.k_e * d + self.rho_e * d * v).max(T::zero());
        if d > T::zero() {
            f
        } else {
            T::zero()
        }
    }

    /// The bilateral force of [`force`](Self::force).
    #[inline(always)]
    fn bilateral(&self, x: T, v: T) -> T {
        let d = x - self.x_e;
        self.k_e * d + self.rho_e * d.max(T::zero()) * v
    }

    /// [`force_interval`](Self::force_interval) for a model of mode `K`
    /// (the same operations).
    #[inline(always)]
    fn force_interval_k<const K: u8>(&self, x: Interval<T>, v: Interval<T>) -> Interval<T> {
        let d = x.sub(Interval::point(self.x_e));
        if K & MODE_BILATERAL != 0 {
            d.scale_nonneg(self.k_e)
                .add(d.max0().mul(v).scale_nonneg(self.rho_e))
        } else {
            let d = d.max0();
            d.scale_nonneg(self.k_e)
                .add(d.mul(v).scale_nonneg(self.rho_e))
                .max0()
        }
    }

    /// [`force_interval`](Self::force_interval) lane by lane.
    #[inline(always)]
    pub(crate) fn force_interval_lanes<const K: u8, const M: usize>(
        &self,
        x: &IntervalLanes<T, M>,
        v: &IntervalLanes<T, M>,
        f: &mut IntervalLanes<T, M>,
    ) {
        let lanes =
            f.lo.iter_mut()
                .zip(f.hi.iter_mut())
                .zip(x.lo.iter().zip(x.hi.iter()))
                .zip(v.lo.iter().zip(v.hi.iter()));
        for (((flo, fhi), (&xlo, &xhi)), (&vlo, &vhi)) in lanes {
            let r = self.force_interval_k::<K>(
                Interval { lo: xlo, hi: xhi },
                Interval { lo: vlo, hi: vhi },
            );
            *flo = r.lo;
            *fhi = r.hi;
        }
    }

    /// One sub-step of [`step_interval`](Self::step_interval) lane by lane,
    /// given the force interval `f` at its start (what
    /// `step_interval` computes first): the same operations in the same order.
    #[inline(always)]
    pub(crate) fn substep_interval_lanes<const M: usize>(
        &self,
        x: &mut IntervalLanes<T, M>,
        v: &mut IntervalLanes<T, M>,
        xv: &IntervalLanes<T, M>,
        f: &IntervalLanes<T, M>,
    ) {
        let lanes =
            x.lo.iter_mut()
                .zip(x.hi.iter_mut())
                .zip(v.lo.iter_mut().zip(v.hi.iter_mut()))
                .zip(xv.lo.iter().zip(xv.hi.iter()))
                .zip(f.lo.iter().zip(f.hi.iter()));
        for ((((xlo, xhi), (vlo, vhi)), (&ulo, &uhi)), (&flo, &fhi)) in lanes {
            let xi = Interval { lo: *xlo, hi: *xhi };
            let vi = Interval { lo: *vlo, hi: *vhi };
            // [BaptistaPredictive], eq. (17), as in `step_interval`
            let a = Interval { lo: ulo, hi: uhi }
                .sub(xi)
                .scale_nonneg(self.k_d)
                .sub(vi.scale_nonneg(self.b_d))
                .sub(Interval { lo: flo, hi: fhi })
                .scale_nonneg(self.inv_m);
            let v1 = vi.add(a.scale_nonneg(self.h));
            let x1 = xi.add(v1.scale_nonneg(self.h));
            *vlo = v1.lo;
            *vhi = v1.hi;
            *xlo = x1.lo;
            *xhi = x1.hi;
        }
    }

    /// Sub-steps per period for a model of mode `K`.
    #[inline(always)]
    pub(crate) fn substeps_of<const K: u8>(&self) -> u32 {
        self.substeps_k::<K>()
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
