//! Mamdani defuzzification of a [`FuzzySystem`]: implication, aggregation and the
//! defuzzifier over the output's grid.

use super::{max, min, Aggregation, Defuzzifier, Firing, FuzzySystem, Implication, Variable};
use crate::real::{c, Real};

impl<T: Real, const NI: usize, const NO: usize, const NS: usize, const NR: usize>
    FuzzySystem<T, NI, NO, NS, NR>
{
    /// Mamdani: implication, aggregation and defuzzification over the grid
    /// x_i = lo + i·(hi − lo)/(n − 1), computed point by point (no buffer).
    pub(super) fn defuzzify(
        &self,
        o: usize,
        var: &Variable<T, NS>,
        firing: &Firing<T, NR>,
    ) -> Option<T> {
        let imp = self.ops.implication;
        let agg = self.ops.aggregation;
        // Rules sharing a set (unshifted) combine exactly before the grid
        // loop: max_r imp(w_r, μ) = imp(max_r w_r, μ) for both implications,
        // and Σ_r w_r·μ = (Σ_r w_r)·μ. Sum-of-min does not combine.
        let combine = !(agg == Aggregation::Sum && imp == Implication::Min);
        let mut by_set = [T::zero(); NS];
        let mut singles = false;
        for &(r, w) in firing.as_slice() {
            let Some((s, off)) = self.consequent(r, o) else {
                continue;
            };
            if combine && off == T::zero() {
                if let Some(b) = by_set.get_mut(s) {
                    *b = match agg {
                        Aggregation::Max => max(*b, w),
                        Aggregation::Sum => *b + w,
                    };
                }
            } else {
                singles = true;
            }
        }
        let zero = T::zero();
        let one = T::one();
        let apply = |w: T, m: T| match imp {
            Implication::Min => min(w, m),
            Implication::Product => w * m,
        };
        let fold = |y: T, v: T| match agg {
            Aggregation::Max => max(y, v),
            Aggregation::Sum => y + v,
        };
        let n = self.ops.resolution;
        let last = n.saturating_sub(1);
        let step = (var.hi - var.lo) / c::<T>(last as f64);
        // numpy.linspace: i·step + lo, the last point exactly hi.
        let x_at = |i: usize| {
            if i == last {
                var.hi
            } else {
                c::<T>(i as f64) * step + var.lo
            }
        };
        // The first grid index whose point is not `below` (x_at is
        // non-decreasing: i·step and + lo round monotonically, and the last
        // point is hi).
        let first_not = |below: &dyn Fn(T) -> bool| {
            let (mut l, mut h) = (0usize, n);
            while l < h {
                let mid = l + (h - l) / 2;
                if below(x_at(mid)) {
                    l = mid + 1;
                } else {
                    h = mid;
                }
            }
            l
        };
        // The sets that take part, in set order, each with the grid indices
        // `i0..i1` outside which its μ is exactly 0 (its support): skipping
        // those points changes no sum, max or min (every term there is 0).
        let mut active = [(0usize, zero, 0usize, 0usize); NS];
        let mut n_active = 0usize;
        let (mut lo_i, mut hi_i) = (n, 0usize);
        for (s, (mf, &w)) in var.sets().iter().zip(by_set.iter()).enumerate() {
            if w > zero {
                let (i0, i1) = match mf.support() {
                    Some((a, b)) => (first_not(&|x| x < a), first_not(&|x| !(x > b))),
                    None => (0, n),
                };
                if let Some(slot) = active.get_mut(n_active) {
                    *slot = (s, w, i0, i1);
                    n_active += 1;
                }
                lo_i = lo_i.min(i0);
                hi_i = hi_i.max(i1);
            }
        }
        if singles {
            (lo_i, hi_i) = (0, n);
        }
        let active = active.get(..n_active).unwrap_or(&[]);
        let mu_at = |i: usize, x: T| -> T {
            let mut y = zero;
            for &(s, w, i0, i1) in active {
                if i0 <= i && i < i1 {
                    if let Some(mf) = var.set(s) {
                        y = fold(y, apply(w, mf.membership(x)));
                    }
                }
            }
            if singles {
                for &(r, w) in firing.as_slice() {
                    let Some((s, off)) = self.consequent(r, o) else {
                        continue;
                    };
                    if combine && off == zero {
                        continue;
                    }
                    if let Some(mf) = var.set(s) {
                        y = fold(y, apply(w, mf.membership(x - off)));
                    }
                }
            }
            match agg {
                Aggregation::Max => y,
                Aggregation::Sum => min(y, one),
            }
        };

        match self.ops.defuzzifier {
            Defuzzifier::Centroid | Defuzzifier::WeightedAverage => {
                let mut num = zero;
                let mut den = zero;
                for i in lo_i..hi_i {
                    let x = x_at(i);
                    let m = mu_at(i, x);
                    num += x * m;
                    den += m;
                }
                (den > zero).then(|| num / den)
            }
            Defuzzifier::Bisector => {
                let mut total = zero;
                for i in lo_i..hi_i {
                    total += mu_at(i, x_at(i));
                }
                if total <= zero {
                    return None;
                }
                let half = total * c::<T>(0.5);
                let mut run = zero;
                for i in lo_i..hi_i {
                    let x = x_at(i);
                    run += mu_at(i, x);
                    if run >= half {
                        return Some(x);
                    }
                }
                Some(var.hi)
            }
            Defuzzifier::Mom | Defuzzifier::Som | Defuzzifier::Lom => {
                let mut best = zero;
                let (mut first, mut lastx, mut sum, mut count) = (zero, zero, zero, 0usize);
                for i in lo_i..hi_i {
                    let x = x_at(i);
                    let m = mu_at(i, x);
                    if m > best {
                        best = m;
                        first = x;
                        lastx = x;
                        sum = x;
                        count = 1;
                    } else if m == best && best > zero {
                        lastx = x;
                        sum += x;
                        count += 1;
                    }
                }
                if best <= zero {
                    return None;
                }
                Some(match self.ops.defuzzifier {
                    Defuzzifier::Som => first,
                    Defuzzifier::Lom => lastx,
                    _ => sum / c::<T>(count as f64),
                })
            }
        }
    }
}
