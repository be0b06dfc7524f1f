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

use super::model::{ForceModel, Interval};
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

#[derive(Debug, Clone, Copy)]
struct Node<T> {
    delta: T,
    xv: T,
    x: T,
    v: T,
    cost: T,
    bound: T,
}

impl<T: Real> Node<T> {
    fn zero() -> Self {
        Self {
            delta: T::zero(),
            xv: T::zero(),
            x: T::zero(),
            v: T::zero(),
            cost: T::zero(),
            bound: T::zero(),
        }
    }
}

/// The branch-and-bound workspace: fixed arrays for up to `H` levels and `M`
/// alternatives, reused from solve to solve (no allocation).
#[derive(Debug, Clone)]
pub struct BranchAndBound<T: Real, const H: usize, const M: usize> {
    children: [[Node<T>; M]; H],
    order: [[u8; M]; H],
    count: [usize; H],
    cursor: [usize; H],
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
/// cost accumulated. One function for every solver, so equal sequences get
/// bit-identical costs.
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
    Node {
        delta,
        xv,
        x,
        v,
        cost,
        bound: T::zero(),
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

/// The interval lower bound on the cost of steps `j+1..=H_p` below `node`.
#[inline]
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

impl<T: Real, const H: usize, const M: usize> BranchAndBound<T, H, M> {
    /// An empty workspace.
    pub fn new() -> Self {
        Self {
            children: [[Node::zero(); M]; H],
            order: [[0; M]; H],
            count: [0; H],
            cursor: [0; H],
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
    fn warm(
        &self,
        p: &Problem<T>,
        inp: &Input<T>,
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
            node = expand(p, inp.f_ref, &node, j, best);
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

    fn search(&mut self, p: &Problem<T>, inp: &Input<T>, bnb: bool) -> Solution<T, H> {
        let (dmin, dmax) = match self.prepare(p, inp) {
            Ok(d) => d,
            Err(s) => return Self::invalid(s),
        };
        let root = Node {
            delta: T::zero(),
            xv: inp.xv_prev,
            x: inp.x,
            v: inp.xdot,
            cost: T::zero(),
            bound: T::zero(),
        };
        let mut stats = Stats::default();
        let mut best_seq = [T::zero(); H];
        let mut j_u = T::max_value().unwrap_or_else(T::one);
        let mut have = false;
        if bnb {
            if let Some((seq, cost)) = self.warm(p, inp, &root, &mut stats) {
                best_seq = seq;
                j_u = cost;
                have = true;
            }
        }
        let use_bound = bnb && p.bound == LowerBound::Interval;
        let budget = p.node_budget;
        let mut exhausted = false;

        // depth-first search with an explicit stack of levels (level index
        // `l` holds the children of decision `l + 1`)
        let mut level = 0usize;
        self.fill(
            p, inp, &root, 0, bnb, use_bound, dmin, dmax, j_u, &mut stats,
        );
        'search: loop {
            // next child at this level
            let Some(node) = self.next_child(level, bnb, j_u, &mut stats) else {
                if level == 0 {
                    break;
                }
                level -= 1;
                continue;
            };
            if let Some(s) = self.path.get_mut(level) {
                *s = node.delta;
            }
            if level + 1 == p.h_c {
                stats.leaves += 1;
                if node.cost < j_u || !have {
                    j_u = node.cost;
                    have = true;
                    best_seq = [T::zero(); H];
                    for (b, &s) in best_seq.iter_mut().zip(self.path.iter()).take(p.h_c) {
                        *b = s;
                    }
                }
            } else {
                level += 1;
                self.fill(
                    p, inp, &node, level, bnb, use_bound, dmin, dmax, j_u, &mut stats,
                );
            }
            if budget > 0 && stats.nodes >= budget {
                exhausted = true;
                break 'search;
            }
        }
        if !have {
            return Solution {
                stats,
                ..Self::invalid(Status::Infeasible)
            };
        }
        Solution {
            sequence: best_seq,
            cost: j_u,
            status: if exhausted {
                Status::BudgetExhausted
            } else {
                Status::Optimal
            },
            stats,
        }
    }

    /// Expands `parent` into the children of level `l` (decision `l + 1`).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn fill(
        &mut self,
        p: &Problem<T>,
        inp: &Input<T>,
        parent: &Node<T>,
        l: usize,
        bnb: bool,
        use_bound: bool,
        dmin: T,
        dmax: T,
        j_u: T,
        stats: &mut Stats,
    ) {
        let j = l + 1;
        let mut n = 0usize;
        let (Some(children), Some(order)) = (self.children.get_mut(l), self.order.get_mut(l))
        else {
            return;
        };
        for &a in self.alts.iter().take(self.n_alts) {
            if !within(p, parent.xv + a) {
                stats.infeasible += 1;
                continue;
            }
            let mut child = expand(p, inp.f_ref, parent, j, a);
            stats.nodes += 1;
            if !is_finite(child.cost) {
                stats.infeasible += 1;
                continue;
            }
            if use_bound && bound_pays(p, j, self.n_alts) {
                child.bound = interval_bound(p, inp.f_ref, &child, j, dmin, dmax);
            }
            if bnb && child.cost + child.bound >= j_u {
                stats.pruned += 1;
                continue;
            }
            if let (Some(slot), Some(o)) = (children.get_mut(n), order.get_mut(n)) {
                *slot = child;
                *o = n as u8;
                n += 1;
            }
        }
        if bnb {
            // insertion sort of the order by J^(j) + J_L
            for i in 1..n {
                let mut k = i;
                while k > 0 {
                    // k < n <= the length of both; a defined stop otherwise
                    let (Some(a), Some(b)) = (
                        order.get(k - 1).and_then(|&a| children.get(usize::from(a))),
                        order.get(k).and_then(|&b| children.get(usize::from(b))),
                    ) else {
                        break;
                    };
                    let ka = a.cost + a.bound;
                    let kb = b.cost + b.bound;
                    if kb < ka {
                        order.swap(k - 1, k);
                        k -= 1;
                    } else {
                        break;
                    }
                }
            }
        }
        if let (Some(cn), Some(cu)) = (self.count.get_mut(l), self.cursor.get_mut(l)) {
            *cn = n;
            *cu = 0;
        }
    }

    /// The next child of level `l` still worth visiting.
    #[inline]
    fn next_child(&mut self, l: usize, bnb: bool, j_u: T, stats: &mut Stats) -> Option<Node<T>> {
        let n = *self.count.get(l)?;
        loop {
            let cu = self.cursor.get_mut(l)?;
            if *cu >= n {
                return None;
            }
            let idx = *self.order.get(l)?.get(*cu)? as usize;
            *cu += 1;
            let node = *self.children.get(l)?.get(idx)?;
            if bnb && node.cost + node.bound >= j_u {
                // the incumbent improved since this child was made (eq. 22)
                stats.pruned += 1;
                continue;
            }
            return Some(node);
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
        delta: T::zero(),
        xv: inp.xv_prev,
        x: inp.x,
        v: inp.xdot,
        cost: T::zero(),
        bound: T::zero(),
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
