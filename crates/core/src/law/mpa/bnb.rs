//! The predictive force problem and its solvers: branch-and-bound ([BaptistaPredictive],
//! section 4.1, eqs 20-22) and exhaustive enumeration (the reference).
//!
//! The decision is a sequence of `H_c` increments `Δx_v(k+j−1) ∈ Ω_k`, each
//! added to the virtual position, held beyond `H_c`:
//! `x_v(k+j−1) = x_v(k−1) + Σ_{l≤j} Δ_l` for `j ≤ H_c`. The cost is eq. (20),
//! `J = Σ_{i=1}^{H_p} (f_dc(k+i) − f_m(k+i))²`, with `f_m` from the
//! [`ForceModel`]. Level `j` of the search tree fixes `Δ_j`; a node at level
//! `j < H_c` carries the cumulative cost `J^(j)` of eq. (21) (prediction
//! steps `1..=j`), a leaf (level `H_c`) the whole cost (steps `H_c..=H_p`
//! with `x_v` held).
//!
//! Branch-and-bound (eq. 22): a child is kept only while
//! `J^(j) + J_L < J_U`, where `J_U` is the best total cost found so far
//! (initially that of the warm start, the previous optimum shifted and
//! projected onto the current alternatives) and `J_L` a lower bound on the
//! cost of the remaining levels. Depth-first, children in increasing order of
//! `J^(j) + J_L`. Two bounds are offered:
//!
//! - [`LowerBound::Zero`], always valid;
//! - [`LowerBound::Interval`]: the future virtual positions lie in intervals
//!   (the node's `x_v` plus `m·[Δ_min, Δ_max]` after `m` more increments,
//!   intersected with the input constraint); propagating those intervals
//!   through the model ([`ForceModel::step_interval`]) encloses every
//!   reachable force `f_m(k+i)`, and the squared distance from `f_dc(k+i)`
//!   to that enclosure is a lower bound on the term. The sum over the
//!   remaining steps is deflated by a relative 1e-9 to cover rounding, so it
//!   never exceeds the true remaining cost: pruning with it cannot lose the
//!   optimum.
//!
//! Constraints prune infeasible branches: an increment larger than the rate
//! limit, or one that takes `x_v` outside `[x_v_min, x_v_max]`. A node budget
//! bounds the work; its exhaustion is a [`Status`], with the best sequence
//! found so far.

use super::model::{ForceModel, Interval, IntervalLanes};
use crate::error::{check, ParamError};
use crate::real::{c, is_finite, Real};

/// Which lower bound branch-and-bound uses on the remaining levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LowerBound {
    /// `J_L = 0`.
    Zero,
    /// The interval enclosure of the reachable forces (see the module docs).
    Interval,
}

/// The problem's fixed data: model, horizons, constraints, budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Problem<T: Real> {
    model: ForceModel<T>,
    h_p: usize,
    h_c: usize,
    xv_min: T,
    xv_max: T,
    rate_max: T,
    node_budget: u32,
    bound: LowerBound,
}

impl<T: Real> Problem<T> {
    /// `1 <= h_c <= h_p`; `xv_min <= xv_max` (use infinities for none);
    /// `rate_max > 0` (infinity for none); `node_budget` (0: unlimited).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: ForceModel<T>,
        h_p: usize,
        h_c: usize,
        xv_min: T,
        xv_max: T,
        rate_max: T,
        node_budget: u32,
        bound: LowerBound,
    ) -> Result<Self, ParamError> {
        if h_p == 0 || h_p > 64 {
            return Err(ParamError::out_of_range("horizon"));
        }
        if h_c == 0 || h_c > h_p {
            return Err(ParamError::out_of_range("control_horizon"));
        }
        if !(xv_min <= xv_max) {
            return Err(ParamError::out_of_range("xv_bounds"));
        }
        if !(rate_max > T::zero()) {
            return Err(ParamError::not_positive("rate_max"));
        }
        Ok(Self {
            model,
            h_p,
            h_c,
            xv_min,
            xv_max,
            rate_max,
            node_budget,
            bound,
        })
    }

    /// The prediction model.
    pub fn model(&self) -> &ForceModel<T> {
        &self.model
    }
    /// Prediction horizon `H_p`.
    pub fn horizon(&self) -> usize {
        self.h_p
    }
    /// Control horizon `H_c`.
    pub fn control_horizon(&self) -> usize {
        self.h_c
    }
    /// Input constraint `[x_v_min, x_v_max]`, m.
    pub fn xv_bounds(&self) -> (T, T) {
        (self.xv_min, self.xv_max)
    }
    /// Rate constraint `|Δx_v| <= rate_max`, m per period.
    pub fn rate_max(&self) -> T {
        self.rate_max
    }
    /// The lower bound in use.
    pub fn bound(&self) -> LowerBound {
        self.bound
    }
    /// A copy with another lower bound.
    pub fn with_bound(mut self, bound: LowerBound) -> Self {
        self.bound = bound;
        self
    }
    /// A copy with another node budget (0: unlimited).
    pub fn with_node_budget(mut self, budget: u32) -> Self {
        self.node_budget = budget;
        self
    }
}

/// What changes from solve to solve.
#[derive(Debug, Clone, Copy)]
pub struct Input<'a, T> {
    /// Measured position along the constrained direction `x(k)`, m.
    pub x: T,
    /// Measured velocity `ẋ(k)`, m/s.
    pub xdot: T,
    /// The last virtual position `x_v(k−1)`, m.
    pub xv_prev: T,
    /// The corrected reference `f_dc(k+1) … f_dc(k+H_p)`, N (at least `H_p` values).
    pub f_ref: &'a [T],
    /// The increments `Δx_v` to choose from (already scaled), m.
    pub alternatives: &'a [T],
    /// A warm start: a sequence of `H_c` increments (the previous optimum
    /// shifted); projected onto the nearest alternatives.
    pub warm_start: Option<&'a [T]>,
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The discrete optimum was found (the search completed).
    Optimal,
    /// The node budget ran out; the sequence is the best found.
    BudgetExhausted,
    /// No sequence satisfies the constraints; the sequence is all zeros.
    Infeasible,
    /// The input does not fit the problem or the capacity (too few
    /// references, no alternatives, `H_p > H`, more alternatives than `M`,
    /// non-finite values); the sequence is all zeros.
    InvalidInput,
}

impl Status {
    /// Every status's name, in order.
    pub const NAMES: &'static [&'static str] =
        &["optimal", "budget_exhausted", "infeasible", "invalid_input"];

    /// Its name (`snake_case`).
    pub fn name(self) -> &'static str {
        match self {
            Status::Optimal => "optimal",
            Status::BudgetExhausted => "budget_exhausted",
            Status::Infeasible => "infeasible",
            Status::InvalidInput => "invalid_input",
        }
    }
}

/// Search figures of one solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Nodes visited: model evaluations of a child (warm start included).
    pub nodes: u32,
    /// Leaves (complete sequences) reached.
    pub leaves: u32,
    /// Children discarded by the bound (eq. 22).
    pub pruned: u32,
    /// Children discarded by a constraint.
    pub infeasible: u32,
}

/// The result of a solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution<T, const H: usize> {
    /// The increments `Δx_v(k) … Δx_v(k+H_c−1)`; entries past `H_c` are 0.
    pub sequence: [T; H],
    /// Its cost, eq. (20), N² (infinite if infeasible or invalid).
    pub cost: T,
    /// How the solve ended.
    pub status: Status,
    /// Search figures.
    pub stats: Stats,
}

/// A node's state: the virtual position it set, the predicted state after
/// its step, and the cumulative cost `J^(j)`.
#[derive(Debug, Clone, Copy)]
struct Node<T> {
    xv: T,
    x: T,
    v: T,
    cost: T,
}

/// One level of the search tree: the children of one node, one lane per
/// alternative (structure of arrays, so the model step runs over all the
/// alternatives at once), and the visiting order of the children kept.
#[derive(Debug, Clone, Copy)]
struct Level<T, const M: usize> {
    lanes: Lanes<T, M>,
    /// `J^(j) + J_L`, the ordering and pruning key (kept children only).
    key: [T; M],
    /// Lanes of the kept children, in visiting order.
    order: [u8; M],
    count: usize,
    cursor: usize,
}

impl<T: Real, const M: usize> Lanes<T, M> {
    fn new() -> Self {
        Self {
            xv: [T::zero(); M],
            x: [T::zero(); M],
            v: [T::zero(); M],
            cost: [T::zero(); M],
        }
    }

    /// The state of lane `i`.
    #[inline(always)]
    fn node(&self, i: usize) -> Option<Node<T>> {
        Some(Node {
            xv: *self.xv.get(i)?,
            x: *self.x.get(i)?,
            v: *self.v.get(i)?,
            cost: *self.cost.get(i)?,
        })
    }
}

impl<T: Real, const M: usize> Level<T, M> {
    fn new() -> Self {
        Self {
            lanes: Lanes::new(),
            key: [T::zero(); M],
            order: [0; M],
            count: 0,
            cursor: 0,
        }
    }
}

/// The branch-and-bound workspace: fixed arrays for up to `H` levels and `M`
/// alternatives, reused from solve to solve (no allocation).
#[derive(Debug, Clone)]
pub struct BranchAndBound<T: Real, const H: usize, const M: usize> {
    levels: [Level<T, M>; H],
    /// The distinct, rate-feasible alternatives, smallest moves first; the
    /// lanes past `n_alts` hold 0.
    alts: [T; M],
    n_alts: usize,
    path: [T; H],
}

impl<T: Real, const H: usize, const M: usize> Default for BranchAndBound<T, H, M> {
    fn default() -> Self {
        Self::new()
    }
}

/// Is `xv` inside the input constraint?
#[inline(always)]
fn within<T: Real>(p: &Problem<T>, xv: T) -> bool {
    xv >= p.xv_min && xv <= p.xv_max
}

/// Child of `parent` at level `j` (1-based) with increment `delta`: the model
/// stepped once (or, at `j == H_c`, through the rest of the horizon) and the
/// cost accumulated. [`children`] computes the same, lane by lane, with the
/// same operations in the same order: equal sequences get bit-identical
/// costs in every solver.
#[inline(always)]
fn expand<T: Real>(p: &Problem<T>, f_ref: &[T], parent: &Node<T>, j: usize, delta: T) -> Node<T> {
    let xv = parent.xv + delta;
    let (mut x, mut v, mut cost) = (parent.x, parent.v, parent.cost);
    let last = if j == p.h_c { p.h_p } else { j };
    for i in j..=last {
        let (x1, v1) = p.model.step(x, v, xv);
        x = x1;
        v = v1;
        // [BaptistaPredictive], eq. (20)/(21): (f_dc(k+i) − f_m(k+i))²
        let e = f_ref.get(i - 1).copied().unwrap_or_else(T::zero) - p.model.force(x, v);
        cost += e * e;
    }
    Node { xv, x, v, cost }
}

/// [`expand`] for a model of mode `K` (the same operations).
#[inline(always)]
fn expand_k<T: Real, const K: u8>(
    p: &Problem<T>,
    f_ref: &[T],
    parent: &Node<T>,
    j: usize,
    delta: T,
) -> Node<T> {
    let xv = parent.xv + delta;
    let (mut x, mut v, mut cost) = (parent.x, parent.v, parent.cost);
    let last = if j == p.h_c { p.h_p } else { j };
    for i in j..=last {
        let (x1, v1) = p.model.step_k::<K>(x, v, xv);
        x = x1;
        v = v1;
        let e = f_ref.get(i - 1).copied().unwrap_or_else(T::zero) - p.model.force_k::<K>(x, v);
        cost += e * e;
    }
    Node { xv, x, v, cost }
}

/// The lanes of a set of children: one per alternative.
#[derive(Debug, Clone, Copy)]
struct Lanes<T, const M: usize> {
    xv: [T; M],
    x: [T; M],
    v: [T; M],
    cost: [T; M],
}

/// [`expand`] for every alternative at once, lane by lane (mode `K`).
#[inline(always)]
fn children<T: Real, const K: u8, const M: usize>(
    p: &Problem<T>,
    f_ref: &[T],
    alts: &[T; M],
    parent: &Node<T>,
    j: usize,
    out: &mut Lanes<T, M>,
) {
    for (o, &a) in out.xv.iter_mut().zip(alts.iter()) {
        *o = parent.xv + a;
    }
    let mut f = [T::zero(); M];
    p.model
        .step_lanes::<K, M>(parent.x, parent.v, &out.xv, &mut out.x, &mut out.v);
    p.model.force_lanes::<K, M>(&out.x, &out.v, &mut f);
    // [BaptistaPredictive], eq. (20)/(21): (f_dc(k+i) − f_m(k+i))²
    let r = f_ref.get(j - 1).copied().unwrap_or_else(T::zero);
    for (c, &f) in out.cost.iter_mut().zip(f.iter()) {
        let e = r - f;
        *c = parent.cost + e * e;
    }
    if j == p.h_c {
        // a leaf: x_v held through the rest of the horizon
        for i in (j + 1)..=p.h_p {
            p.model.hold_lanes::<K, M>(&mut out.x, &mut out.v, &out.xv);
            p.model.force_lanes::<K, M>(&out.x, &out.v, &mut f);
            let r = f_ref.get(i - 1).copied().unwrap_or_else(T::zero);
            for (c, &f) in out.cost.iter_mut().zip(f.iter()) {
                let e = r - f;
                *c += e * e;
            }
        }
    }
}

/// Whether the interval bound below a node of level `j` is worth its cost:
/// it costs about three model steps per remaining prediction step and can
/// save the whole subtree (`M + M² + …` nodes). A pure speed choice: the
/// zero bound it falls back to is also valid.
#[inline(always)]
fn bound_pays<T: Real>(p: &Problem<T>, j: usize, m: usize) -> bool {
    if j >= p.h_c {
        return false;
    }
    let mut subtree = 0usize;
    let mut level = 1usize;
    for _ in j..p.h_c {
        level = level.saturating_mul(m);
        subtree = subtree.saturating_add(level);
    }
    subtree > 3 * (p.h_p - j)
}

/// The interval lower bound on the cost of steps `j+1..=H_p` below `node`:
/// the reference of [`interval_bound_lanes`], which the search uses.
#[cfg(test)]
fn interval_bound<T: Real>(
    p: &Problem<T>,
    f_ref: &[T],
    node: &Node<T>,
    j: usize,
    dmin: T,
    dmax: T,
) -> T {
    if j >= p.h_c {
        return T::zero();
    }
    let mut x = Interval::point(node.x);
    let mut v = Interval::point(node.v);
    let mut sum = T::zero();
    for i in (j + 1)..=p.h_p {
        let m = c::<T>((i.min(p.h_c) - j) as f64);
        let xv = Interval {
            lo: (node.xv + m * dmin).max(p.xv_min),
            hi: (node.xv + m * dmax).min(p.xv_max),
        };
        let (x1, v1) = p.model.step_interval(x, v, xv);
        x = x1;
        v = v1;
        let f = p.model.force_interval(x, v);
        let r = f_ref.get(i - 1).copied().unwrap_or_else(T::zero);
        sum += f.dist2(r);
    }
    // deflate for rounding: never above the true remaining cost
    let eps = c::<T>(1e-9);
    (sum * (T::one() - eps) - eps * eps).max(T::zero())
}

/// [`interval_bound`] for every lane of `lanes` at once (mode `K`; the
/// lanes past the alternatives hold harmless values), into `out`: lane by lane the same operations in the same order
/// (the force interval that ends one sub-step is the one the next starts
/// from, as in [`ForceModel::step_interval`]), so each lane is
/// bit-identical to `interval_bound` of that child.
#[inline(always)]
fn interval_bound_lanes<T: Real, const K: u8, const M: usize>(
    p: &Problem<T>,
    f_ref: &[T],
    lanes: &Lanes<T, M>,
    j: usize,
    (dmin, dmax): (T, T),
    out: &mut [T; M],
) {
    if j >= p.h_c {
        return;
    }
    let mut x = IntervalLanes {
        lo: lanes.x,
        hi: lanes.x,
    };
    let mut v = IntervalLanes {
        lo: lanes.v,
        hi: lanes.v,
    };
    let mut xv = IntervalLanes {
        lo: [T::zero(); M],
        hi: [T::zero(); M],
    };
    let mut f = xv;
    let mut sum = [T::zero(); M];
    p.model.force_interval_lanes::<K, M>(&x, &v, &mut f);
    for i in (j + 1)..=p.h_p {
        let m = c::<T>((i.min(p.h_c) - j) as f64);
        let (lo_d, hi_d) = (m * dmin, m * dmax);
        for ((lo, hi), &u) in xv.lo.iter_mut().zip(xv.hi.iter_mut()).zip(lanes.xv.iter()) {
            *lo = (u + lo_d).max(p.xv_min);
            *hi = (u + hi_d).min(p.xv_max);
        }
        for _ in 0..p.model.substeps_of::<K>() {
            p.model.substep_interval_lanes(&mut x, &mut v, &xv, &f);
            p.model.force_interval_lanes::<K, M>(&x, &v, &mut f);
        }
        let r = f_ref.get(i - 1).copied().unwrap_or_else(T::zero);
        for ((s, &lo), &hi) in sum.iter_mut().zip(f.lo.iter()).zip(f.hi.iter()) {
            *s += Interval { lo, hi }.dist2(r);
        }
    }
    // deflate for rounding, as `interval_bound`
    let eps = c::<T>(1e-9);
    for (o, &s) in out.iter_mut().zip(sum.iter()) {
        *o = (s * (T::one() - eps) - eps * eps).max(T::zero());
    }
}

/// The running state of one search.
struct Search<T, const H: usize> {
    bnb: bool,
    use_bound: bool,
    dmin: T,
    dmax: T,
    j_u: T,
    have: bool,
    best_seq: [T; H],
    stats: Stats,
    budget: u32,
}

impl<T: Real, const H: usize> Search<T, H> {
    #[inline(always)]
    fn over_budget(&self) -> bool {
        self.budget > 0 && self.stats.nodes >= self.budget
    }
}

impl<T: Real, const H: usize, const M: usize> BranchAndBound<T, H, M> {
    /// An empty workspace.
    pub fn new() -> Self {
        Self {
            levels: [Level::new(); H],
            alts: [T::zero(); M],
            n_alts: 0,
            path: [T::zero(); H],
        }
    }

    fn invalid(status: Status) -> Solution<T, H> {
        Solution {
            sequence: [T::zero(); H],
            cost: T::max_value().unwrap_or_else(T::one),
            status,
            stats: Stats::default(),
        }
    }

    /// Checks the input and loads the distinct, rate-feasible alternatives.
    fn prepare(&mut self, p: &Problem<T>, inp: &Input<T>) -> Result<(T, T), Status> {
        if p.h_p > H || inp.alternatives.len() > M || M > 255 {
            return Err(Status::InvalidInput);
        }
        if inp.f_ref.len() < p.h_p || inp.alternatives.is_empty() {
            return Err(Status::InvalidInput);
        }
        let finite = is_finite(inp.x)
            && is_finite(inp.xdot)
            && is_finite(inp.xv_prev)
            && inp.f_ref.iter().take(p.h_p).all(|v| is_finite(*v))
            && inp.alternatives.iter().all(|v| is_finite(*v));
        if !finite {
            return Err(Status::InvalidInput);
        }
        self.n_alts = 0;
        self.alts = [T::zero(); M];
        let (mut dmin, mut dmax) = (T::zero(), T::zero());
        let mut first = true;
        for &a in inp.alternatives {
            if a.abs() > p.rate_max || self.alts.iter().take(self.n_alts).any(|&b| b == a) {
                continue;
            }
            if let Some(slot) = self.alts.get_mut(self.n_alts) {
                *slot = a;
                self.n_alts += 1;
            }
            if first {
                dmin = a;
                dmax = a;
                first = false;
            } else {
                dmin = dmin.min(a);
                dmax = dmax.max(a);
            }
        }
        if self.n_alts == 0 {
            return Err(Status::Infeasible);
        }
        // Smallest moves first (insertion sort by |Δ|, then Δ): the stable
        // ordering of children then breaks exact cost ties towards the least
        // change of x_v, in both solvers. Ties are real: out of contact the
        // model predicts no force for any candidate.
        let alts = self.alts.get_mut(..self.n_alts).unwrap_or(&mut []);
        for i in 1..alts.len() {
            let mut k = i;
            while k > 0 {
                let (Some(&a), Some(&b)) = (alts.get(k - 1), alts.get(k)) else {
                    break;
                };
                if b.abs() < a.abs() || (b.abs() == a.abs() && b < a) {
                    alts.swap(k - 1, k);
                    k -= 1;
                } else {
                    break;
                }
            }
        }
        Ok((dmin, dmax))
    }

    /// The warm start projected onto the alternatives, and its cost (if feasible).
    fn warm<const K: u8>(
        &self,
        p: &Problem<T>,
        inp: &Input<T>,
        f_ref: &[T],
        root: &Node<T>,
        stats: &mut Stats,
    ) -> Option<([T; H], T)> {
        let ws = inp.warm_start?;
        if ws.len() < p.h_c {
            return None;
        }
        let mut seq = [T::zero(); H];
        let mut node = *root;
        for j in 1..=p.h_c {
            let want = ws.get(j - 1).copied().unwrap_or_else(T::zero);
            // nearest alternative (first on ties)
            let mut best = self.alts[0];
            for &a in self.alts.iter().take(self.n_alts).skip(1) {
                if (a - want).abs() < (best - want).abs() {
                    best = a;
                }
            }
            node = expand_k::<T, K>(p, f_ref, &node, j, best);
            stats.nodes += 1;
            if !within(p, node.xv) {
                return None;
            }
            if let Some(s) = seq.get_mut(j - 1) {
                *s = best;
            }
        }
        Some((seq, node.cost))
    }

    /// Solves by branch-and-bound with the problem's lower bound.
    pub fn solve(&mut self, p: &Problem<T>, inp: &Input<T>) -> Solution<T, H> {
        self.search(p, inp, true)
    }

    /// Solves by exhaustive enumeration of every feasible sequence (the
    /// reference; same model and cost arithmetic, no pruning, no warm start).
    pub fn solve_exhaustive(&mut self, p: &Problem<T>, inp: &Input<T>) -> Solution<T, H> {
        self.search(p, inp, false)
    }

    /// One search, compiled once per model mode (contact law, one sub-step
    /// or more): the arithmetic is the same in every mode.
    fn search(&mut self, p: &Problem<T>, inp: &Input<T>, bnb: bool) -> Solution<T, H> {
        match p.model.mode() {
            0 => self.search_k::<0>(p, inp, bnb),
            1 => self.search_k::<1>(p, inp, bnb),
            2 => self.search_k::<2>(p, inp, bnb),
            _ => self.search_k::<3>(p, inp, bnb),
        }
    }

    fn search_k<const K: u8>(
        &mut self,
        p: &Problem<T>,
        inp: &Input<T>,
        bnb: bool,
    ) -> Solution<T, H> {
        let (dmin, dmax) = match self.prepare(p, inp) {
            Ok(d) => d,
            Err(s) => return Self::invalid(s),
        };
        let f_ref = inp.f_ref.get(..p.h_p).unwrap_or(inp.f_ref);
        let root = Node {
            xv: inp.xv_prev,
            x: inp.x,
            v: inp.xdot,
            cost: T::zero(),
        };
        let mut s = Search {
            bnb,
            use_bound: bnb && p.bound == LowerBound::Interval,
            dmin,
            dmax,
            j_u: T::max_value().unwrap_or_else(T::one),
            have: false,
            best_seq: [T::zero(); H],
            stats: Stats::default(),
            budget: p.node_budget,
        };
        if bnb {
            if let Some((seq, cost)) = self.warm::<K>(p, inp, f_ref, &root, &mut s.stats) {
                s.best_seq = seq;
                s.j_u = cost;
                s.have = true;
            }
        }
        let mut exhausted = false;

        // Depth-first search with an explicit stack of levels (level index
        // `l` holds the children of decision `l + 1`). The last decision's
        // children, the leaves, are made and settled together by `leaves`.
        if p.h_c == 1 {
            exhausted = self.leaves::<K>(p, f_ref, &root, &mut s, false);
        } else {
            self.fill::<K>(p, f_ref, &root, 0, &mut s);
            let mut level = 0usize;
            loop {
                // next child at this level
                let Some(node) = self.next_child(level, &mut s) else {
                    if level == 0 {
                        break;
                    }
                    level -= 1;
                    continue;
                };
                if level + 2 == p.h_c {
                    if self.leaves::<K>(p, f_ref, &node, &mut s, true) {
                        exhausted = true;
                        break;
                    }
                } else {
                    level += 1;
                    self.fill::<K>(p, f_ref, &node, level, &mut s);
                    if s.over_budget() {
                        exhausted = true;
                        break;
                    }
                }
            }
        }
        if !s.have {
            return Solution {
                stats: s.stats,
                ..Self::invalid(Status::Infeasible)
            };
        }
        Solution {
            sequence: s.best_seq,
            cost: s.j_u,
            status: if exhausted {
                Status::BudgetExhausted
            } else {
                Status::Optimal
            },
            stats: s.stats,
        }
    }

    /// Expands `parent` into the children of level `l` (decision `l + 1`,
    /// not the last), keeping those feasible and not pruned (eq. 22), in
    /// increasing order of `J^(j) + J_L` (stable: ties stay in the order of
    /// the alternatives) for branch-and-bound, in the alternatives' order
    /// for enumeration.
    #[inline]
    fn fill<const K: u8>(
        &mut self,
        p: &Problem<T>,
        f_ref: &[T],
        parent: &Node<T>,
        l: usize,
        s: &mut Search<T, H>,
    ) {
        let j = l + 1;
        let Some(lv) = self.levels.get_mut(l) else {
            return;
        };
        children::<T, K, M>(p, f_ref, &self.alts, parent, j, &mut lv.lanes);
        // J_L of every lane (0 where the bound does not pay)
        let mut bounds = [T::zero(); M];
        if s.use_bound && bound_pays(p, j, self.n_alts) {
            interval_bound_lanes::<T, K, M>(p, f_ref, &lv.lanes, j, (s.dmin, s.dmax), &mut bounds);
        }
        let mut n = 0usize;
        for (i, &bound) in bounds.iter().enumerate().take(self.n_alts) {
            let Some(node) = lv.lanes.node(i) else { break };
            if !within(p, node.xv) {
                s.stats.infeasible += 1;
                continue;
            }
            s.stats.nodes += 1;
            if !is_finite(node.cost) {
                s.stats.infeasible += 1;
                continue;
            }
            let key = node.cost + bound;
            if s.bnb && key >= s.j_u {
                s.stats.pruned += 1;
                continue;
            }
            if let Some(k) = lv.key.get_mut(i) {
                *k = key;
            }
            // insertion into the visiting order, after every key <= this one
            let mut k = n;
            if s.bnb {
                while k > 0 {
                    let Some(&prev) = lv.order.get(k - 1) else {
                        break;
                    };
                    let Some(&kp) = lv.key.get(usize::from(prev)) else {
                        break;
                    };
                    if key < kp {
                        if let Some(o) = lv.order.get_mut(k) {
                            *o = prev;
                        }
                        k -= 1;
                    } else {
                        break;
                    }
                }
            }
            if let Some(o) = lv.order.get_mut(k) {
                *o = i as u8;
            }
            n += 1;
        }
        lv.count = n;
        lv.cursor = 0;
    }

    /// Makes the leaves below `parent` (the last decision) and settles them:
    /// branch-and-bound visits the cheapest (the first in the alternatives'
    /// order on ties) and prunes the rest, which cost at least as much as
    /// the new incumbent; enumeration visits every one. The same visits and
    /// counts as making them a level and popping them one by one.
    /// `budget_after_fill`: check the node budget once the leaves are made,
    /// before visiting any. Returns whether the node budget ran out.
    #[inline]
    fn leaves<const K: u8>(
        &mut self,
        p: &Problem<T>,
        f_ref: &[T],
        parent: &Node<T>,
        s: &mut Search<T, H>,
        budget_after_fill: bool,
    ) -> bool {
        let mut lanes = Lanes::new();
        children::<T, K, M>(p, f_ref, &self.alts, parent, p.h_c, &mut lanes);
        // the lanes kept (feasible, finite, not pruned) and the cheapest
        let mut kept = [false; M];
        let mut n = 0u32;
        let mut best = None;
        let mut best_cost = T::zero();
        for (i, ((&xv, &cost), k)) in lanes
            .xv
            .iter()
            .zip(lanes.cost.iter())
            .zip(kept.iter_mut())
            .enumerate()
            .take(self.n_alts)
        {
            if !within(p, xv) {
                s.stats.infeasible += 1;
                continue;
            }
            s.stats.nodes += 1;
            if !is_finite(cost) {
                s.stats.infeasible += 1;
                continue;
            }
            let key = cost + T::zero();
            if s.bnb && key >= s.j_u {
                s.stats.pruned += 1;
                continue;
            }
            *k = true;
            n += 1;
            if best.is_none() || key < best_cost {
                best = Some(i);
                best_cost = key;
            }
        }
        if budget_after_fill && s.over_budget() {
            return true;
        }
        if s.bnb {
            let Some(i) = best else {
                return false;
            };
            self.visit_leaf(p, &lanes, i, s);
            if s.over_budget() {
                return true;
            }
            s.stats.pruned += n - 1;
            return false;
        }
        for (i, &k) in kept.iter().enumerate().take(self.n_alts) {
            if !k {
                continue;
            }
            self.visit_leaf(p, &lanes, i, s);
            if s.over_budget() {
                return true;
            }
        }
        false
    }

    /// A complete sequence: the path so far and alternative `i` last.
    #[inline(always)]
    fn visit_leaf(&mut self, p: &Problem<T>, lanes: &Lanes<T, M>, i: usize, s: &mut Search<T, H>) {
        let (Some(&cost), Some(&delta)) = (lanes.cost.get(i), self.alts.get(i)) else {
            return;
        };
        if let Some(d) = self.path.get_mut(p.h_c - 1) {
            *d = delta;
        }
        s.stats.leaves += 1;
        if cost < s.j_u || !s.have {
            s.j_u = cost;
            s.have = true;
            s.best_seq = [T::zero(); H];
            for (b, &d) in s.best_seq.iter_mut().zip(self.path.iter()).take(p.h_c) {
                *b = d;
            }
        }
    }

    /// The next child of level `l` still worth visiting; records its
    /// increment on the path.
    #[inline]
    fn next_child(&mut self, l: usize, s: &mut Search<T, H>) -> Option<Node<T>> {
        let lv = self.levels.get_mut(l)?;
        loop {
            if lv.cursor >= lv.count {
                return None;
            }
            let idx = usize::from(*lv.order.get(lv.cursor)?);
            lv.cursor += 1;
            if s.bnb && *lv.key.get(idx)? >= s.j_u {
                // the incumbent improved since this child was made (eq. 22)
                s.stats.pruned += 1;
                continue;
            }
            if let Some(d) = self.path.get_mut(l) {
                *d = *self.alts.get(idx)?;
            }
            return lv.lanes.node(idx);
        }
    }
}

/// The cost of eq. (20) for one sequence of `H_c` increments (infinite if
/// it leaves the input constraint or is shorter than `H_c`).
pub fn cost<T: Real>(p: &Problem<T>, inp: &Input<T>, sequence: &[T]) -> T {
    let inf = T::max_value().unwrap_or_else(T::one);
    if sequence.len() < p.h_c || inp.f_ref.len() < p.h_p {
        return inf;
    }
    let mut node = Node {
        xv: inp.xv_prev,
        x: inp.x,
        v: inp.xdot,
        cost: T::zero(),
    };
    for (j, &d) in sequence.iter().take(p.h_c).enumerate() {
        node = expand(p, inp.f_ref, &node, j + 1, d);
        if !within(p, node.xv) {
            return inf;
        }
    }
    node.cost
}

/// The predicted forces `f_m(k+1) … f_m(k+H_p)` for a sequence (for the
/// fuzzy scaling machine's predicted error, eq. 25); returns how many were written.
pub fn predict<T: Real>(
    p: &Problem<T>,
    x: T,
    xdot: T,
    xv_prev: T,
    sequence: &[T],
    out: &mut [T],
) -> usize {
    let (mut x, mut v, mut xv) = (x, xdot, xv_prev);
    let mut n = 0;
    for i in 1..=p.h_p {
        if i <= p.h_c {
            xv += sequence.get(i - 1).copied().unwrap_or_else(T::zero);
        }
        let (x1, v1) = p.model.step(x, v, xv);
        x = x1;
        v = v1;
        if let Some(o) = out.get_mut(i - 1) {
            *o = p.model.force(x, v);
            n += 1;
        }
    }
    n
}

/// Validation helper shared with the controller.
pub(crate) fn check_alternatives<T: Real>(alts: &[T]) -> Result<(), ParamError> {
    if alts.is_empty() {
        return Err(ParamError::out_of_range("alternatives"));
    }
    for &a in alts {
        check::finite(a, "alternatives")?;
    }
    Ok(())
}

#[cfg(test)]
mod lane_tests {
    use super::super::model::ModelContact;
    use super::*;

    /// SplitMix64.
    struct Rng(u64);
    impl Rng {
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
        }
    }

    fn lanes_match<const K: u8>(p: &Problem<f64>, rng: &mut Rng) {
        let f_ref: [f64; 5] = core::array::from_fn(|_| rng.uniform(0.0, 40.0));
        let mut alts: [f64; 7] = core::array::from_fn(|_| rng.uniform(-0.05, 0.05));
        alts[6] = 0.0;
        let parent = Node {
            xv: rng.uniform(0.45, 0.6),
            x: rng.uniform(0.49, 0.53),
            v: rng.uniform(-0.3, 0.3),
            cost: rng.uniform(0.0, 5.0),
        };
        let (dmin, dmax) = (-0.05, 0.05);
        for j in 1..=p.h_c {
            let mut lanes = Lanes::new();
            children::<f64, K, 7>(p, &f_ref, &alts, &parent, j, &mut lanes);
            let mut bounds = [0.0; 7];
            interval_bound_lanes::<f64, K, 7>(p, &f_ref, &lanes, j, (dmin, dmax), &mut bounds);
            for (i, &a) in alts.iter().enumerate() {
                let want = expand(p, &f_ref, &parent, j, a);
                let got = lanes.node(i).unwrap();
                assert_eq!(got.x.to_bits(), want.x.to_bits());
                assert_eq!(got.v.to_bits(), want.v.to_bits());
                assert_eq!(got.xv.to_bits(), want.xv.to_bits());
                assert_eq!(got.cost.to_bits(), want.cost.to_bits());
                let b = interval_bound(p, &f_ref, &want, j, dmin, dmax);
                assert_eq!(bounds[i].to_bits(), b.to_bits(), "j {j} lane {i}");
            }
        }
    }

    /// The lanes compute, bit for bit, what the one-child reference
    /// functions compute, in every mode.
    #[test]
    fn lanes_are_bit_identical_to_the_reference() {
        let mut rng = Rng(7);
        for k in 0..400 {
            let substeps = 1 + (k % 3) as u32;
            let contact = if k % 2 == 0 {
                ModelContact::Unilateral
            } else {
                ModelContact::Bilateral
            };
            let model = ForceModel::new(
                rng.uniform(0.5, 5.0),
                rng.uniform(0.0, 100.0),
                rng.uniform(50.0, 2000.0),
                rng.uniform(100.0, 5000.0),
                rng.uniform(0.0, 100.0),
                0.5,
                rng.uniform(1e-3, 2e-2),
                substeps,
            )
            .unwrap()
            .with_contact(contact);
            let h_p = 1 + k % 5;
            let h_c = 1 + (k / 5) % h_p;
            let (lo, hi) = if k % 4 < 2 {
                (0.4, 0.7)
            } else {
                (f64::NEG_INFINITY, f64::INFINITY)
            };
            let p = Problem::new(model, h_p, h_c, lo, hi, 1.0, 0, LowerBound::Interval).unwrap();
            match model.mode() {
                0 => lanes_match::<0>(&p, &mut rng),
                1 => lanes_match::<1>(&p, &mut rng),
                2 => lanes_match::<2>(&p, &mut rng),
                _ => lanes_match::<3>(&p, &mut rng),
            }
        }
    }
}
