//! Evaluation (fuzzylite's `Engine.process`): activation of the blocks, defuzzification, output options.

use super::model::{Activation, Block, Defuzzifier, Grid, Output, Token, Var, WeightedType};
use super::ops::Hedge;
use super::ops::SNorm;
use super::ops::{nan, nan_q};
use super::{Act, Engine, State, MAX_TOKENS};
use crate::real::{c, Real};

impl<
        T: Real,
        const NI: usize,
        const NO: usize,
        const NT: usize,
        const NR: usize,
        const NP: usize,
    > Engine<T, NI, NO, NT, NR, NP>
{
    /// Evaluates the engine (fuzzylite's `Engine.process` after setting the
    /// inputs): returns the output values, also kept in `state` for
    /// `lock-previous`. Missing inputs count as NaN. Never allocates.
    pub fn evaluate<'s>(&self, inputs: &[T], state: &'s mut State<T, NI, NO, NR>) -> &'s [T] {
        state.n_outputs = self.n_outputs;
        for (i, slot) in state.inputs.iter_mut().enumerate() {
            let raw = inputs.get(i).copied().unwrap_or_else(nan);
            *slot = match self.input(i) {
                Some(v) if v.lock_range => clip(raw, v.min, v.max),
                _ => raw,
            };
        }
        state.n_acts = [0; NO];
        for d in state.degrees.iter_mut() {
            *d = T::zero();
        }
        state.fired = [false; NR];

        let mut r0 = 0;
        for b in 0..self.n_blocks {
            let Some(block) = self.block(b) else { continue };
            let mut r1 = r0;
            while self.rule(r1).is_some_and(|r| r.block == b) {
                r1 += 1;
            }
            self.activate(block, r0, r1, state);
            r0 = r1;
        }

        for o in 0..self.n_outputs {
            let Some(out) = self.output(o) else { continue };
            let mut v = self.defuzzify(o, out, state);
            let prev = state.values.get(o).copied().unwrap_or_else(nan);
            if out.lock_previous && nan_q(v) {
                v = prev;
            }
            if !nan_q(out.default) && nan_q(v) {
                v = out.default;
            }
            if out.lock_range {
                v = clip(v, out.min, out.max);
            }
            if let Some(slot) = state.values.get_mut(o) {
                *slot = v;
            }
        }
        state.values()
    }

    fn activate(&self, block: &Block<T>, r0: usize, r1: usize, state: &mut State<T, NI, NO, NR>) {
        let zero = T::zero();
        // degrees first for every rule of the block (fuzzylite computes each
        // right before triggering it; with General activation the order
        // matters only for antecedents on outputs, handled below).
        match block.activation {
            Activation::General => {
                for r in r0..r1 {
                    let d = self.degree(r, block, state);
                    self.trigger(r, d, block, state);
                }
            }
            Activation::First { rules, threshold } => {
                let mut n = 0;
                for r in r0..r1 {
                    let d = self.degree(r, block, state);
                    if n < rules && d > zero && d >= threshold {
                        self.trigger(r, d, block, state);
                        n += 1;
                    }
                }
            }
            Activation::Last { rules, threshold } => {
                let mut n = 0;
                for r in (r0..r1).rev() {
                    let d = self.degree(r, block, state);
                    if n < rules && d > zero && d >= threshold {
                        self.trigger(r, d, block, state);
                        n += 1;
                    }
                }
            }
            Activation::Highest { rules } | Activation::Lowest { rules } => {
                let highest = matches!(block.activation, Activation::Highest { .. });
                for r in r0..r1 {
                    let d = self.degree(r, block, state);
                    if let Some(slot) = state.degrees.get_mut(r) {
                        *slot = d;
                    }
                }
                for _ in 0..rules {
                    let mut best: Option<(usize, T)> = None;
                    for r in r0..r1 {
                        let d = state.degrees.get(r).copied().unwrap_or(zero);
                        if state.triggered(r) || !(d > zero) {
                            continue;
                        }
                        let better = match best {
                            None => true,
                            Some((_, bd)) => {
                                if highest {
                                    d > bd
                                } else {
                                    d < bd
                                }
                            }
                        };
                        if better {
                            best = Some((r, d));
                        }
                    }
                    let Some((r, d)) = best else { break };
                    self.trigger(r, d, block, state);
                }
            }
            Activation::Proportional => {
                let mut sum = zero;
                for r in r0..r1 {
                    let d = self.degree(r, block, state);
                    if let Some(slot) = state.degrees.get_mut(r) {
                        *slot = d;
                    }
                    if d > zero {
                        sum += d;
                    }
                }
                for r in r0..r1 {
                    let d = state.degrees.get(r).copied().unwrap_or(zero);
                    if d > zero {
                        self.trigger(r, d / sum, block, state);
                    }
                }
            }
            Activation::Threshold {
                comparator,
                threshold,
            } => {
                for r in r0..r1 {
                    let d = self.degree(r, block, state);
                    if comparator.test(d, threshold) {
                        self.trigger(r, d, block, state);
                    }
                }
            }
        }
    }

    /// Rule `r`'s activation degree: weight × antecedent.
    fn degree(&self, r: usize, block: &Block<T>, state: &mut State<T, NI, NO, NR>) -> T {
        let Some(rule) = self.rule(r) else {
            return T::zero();
        };
        let mut stack = [T::zero(); MAX_TOKENS];
        let mut sp = 0usize;
        for t in rule.tokens() {
            match *t {
                Token::Is {
                    var,
                    term,
                    hedges,
                    n_hedges,
                } => {
                    let hs = hedges.get(..n_hedges as usize).unwrap_or(&[]);
                    let mut v = if hs.last() == Some(&Hedge::Any) {
                        nan()
                    } else {
                        match var {
                            Var::Input(i) => match self.terms(var).get(term as usize) {
                                Some(t) => {
                                    let x =
                                        state.inputs.get(i as usize).copied().unwrap_or_else(nan);
                                    self.membership(t, x, &state.inputs)
                                }
                                None => nan(),
                            },
                            Var::Output(o) => {
                                self.grouped_degree(o as usize, term, state.acts(o as usize))
                            }
                        }
                    };
                    for h in hs.iter().rev() {
                        v = h.hedge(v);
                    }
                    if let Some(slot) = stack.get_mut(sp) {
                        *slot = v;
                    }
                    sp += 1;
                }
                Token::And | Token::Or => {
                    let (Some(&b), Some(&a)) =
                        (stack.get(sp.wrapping_sub(1)), stack.get(sp.wrapping_sub(2)))
                    else {
                        return T::zero();
                    };
                    let v = if *t == Token::And {
                        block.conjunction.map_or_else(nan, |n| n.compute(a, b))
                    } else {
                        block.disjunction.map_or_else(nan, |n| n.compute(a, b))
                    };
                    sp -= 1;
                    if let Some(slot) = stack.get_mut(sp - 1) {
                        *slot = v;
                    }
                }
            }
        }
        let d = rule.weight * stack.first().copied().unwrap_or_else(nan);
        if let Some(slot) = state.degrees.get_mut(r) {
            *slot = d;
        }
        d
    }

    fn trigger(&self, r: usize, degree: T, block: &Block<T>, state: &mut State<T, NI, NO, NR>) {
        let Some(rule) = self.rule(r) else { return };
        if let Some(slot) = state.degrees.get_mut(r) {
            *slot = degree;
        }
        let mut d = degree;
        for cl in rule.conclusions() {
            for h in cl
                .hedges
                .get(..cl.n_hedges as usize)
                .unwrap_or(&[])
                .iter()
                .rev()
            {
                d = h.hedge(d);
            }
            state.push_act(
                cl.output as usize,
                Act {
                    term: cl.term,
                    degree: sanitise(d),
                    imp: block.implication,
                },
            );
        }
        if let Some(f) = state.fired.get_mut(r) {
            *f = degree > T::zero();
        }
    }

    /// fuzzylite's `Aggregated.activation_degree(term)`: the degrees of the
    /// activated `term` combined by the output's aggregation (sum without one).
    fn grouped_degree(&self, o: usize, term: u8, acts: &[Act<T>]) -> T {
        let agg = self
            .output(o)
            .and_then(|v| v.aggregation)
            .unwrap_or(SNorm::UnboundedSum);
        let mut acc: Option<T> = None;
        for a in acts.iter().filter(|a| a.term == term) {
            acc = Some(match acc {
                None => a.degree,
                Some(p) => sanitise(agg.compute(p, a.degree)),
            });
        }
        acc.unwrap_or_else(T::zero)
    }

    /// μ of output `o`'s aggregated fuzzy set at `x`.
    #[inline]
    fn aggregated(&self, o: usize, agg: SNorm, acts: &[Act<T>], x: T, inputs: &[T]) -> T {
        let terms = self.terms(Var::Output(o as u8));
        let mut y = T::zero();
        for a in acts {
            let Some(t) = terms.get(a.term as usize) else {
                continue;
            };
            let m = self.membership(t, x, inputs);
            let v = a.imp.map_or_else(nan, |imp| imp.compute(a.degree, m));
            y = agg.compute(y, v);
        }
        y
    }

    fn defuzzify(&self, o: usize, out: &Output<T>, state: &State<T, NI, NO, NR>) -> T {
        let acts = state.acts(o);
        let zero = T::zero();
        let inputs = &state.inputs;
        match out.defuzzifier {
            Defuzzifier::WeightedAverage(_) | Defuzzifier::WeightedSum(_) => {
                let tsukamoto = self.weighted_type(o) == WeightedType::Tsukamoto;
                let terms = self.terms(Var::Output(o as u8));
                let agg = out.aggregation.unwrap_or(SNorm::UnboundedSum);
                let mut sum = if acts.is_empty() { nan() } else { zero };
                let mut weights = zero;
                // groups in order of first appearance
                for (k, a) in acts.iter().enumerate() {
                    if acts
                        .get(..k)
                        .is_some_and(|before| before.iter().any(|b| b.term == a.term))
                    {
                        continue;
                    }
                    let mut w = a.degree;
                    for b in acts.iter().skip(k + 1).filter(|b| b.term == a.term) {
                        w = sanitise(agg.compute(w, b.degree));
                    }
                    let Some(t) = terms.get(a.term as usize) else {
                        continue;
                    };
                    let z = if tsukamoto {
                        self.tsukamoto(t, w)
                    } else {
                        self.membership(t, w, inputs)
                    };
                    sum += w * z;
                    weights += w;
                }
                let y = sum / weights;
                if matches!(out.defuzzifier, Defuzzifier::WeightedSum(_)) {
                    y * weights
                } else {
                    y
                }
            }
            _ => {
                let n = out.defuzzifier.resolution().unwrap_or(1000);
                let Some(agg) = out.aggregation else {
                    return nan();
                };
                let half = c::<T>(0.5);
                let endpoints = out.grid == Grid::Endpoints;
                let last = n.saturating_sub(1);
                let dx = if endpoints {
                    (out.max - out.min) / c::<T>(last.max(1) as f64)
                } else {
                    (out.max - out.min) / c::<T>(n as f64)
                };
                let x_at = |i: usize| {
                    if !endpoints {
                        out.min + (c::<T>(i as f64) + half) * dx
                    } else if i == last {
                        out.max
                    } else {
                        c::<T>(i as f64) * dx + out.min
                    }
                };
                let mu = |x: T| self.aggregated(o, agg, acts, x, inputs);
                match out.defuzzifier {
                    Defuzzifier::Centroid(_) => {
                        let (mut num, mut den) = (zero, zero);
                        for i in 0..n {
                            let x = x_at(i);
                            let y = mu(x);
                            num += x * y;
                            den += y;
                        }
                        num / den
                    }
                    Defuzzifier::Bisector(_) => {
                        // nancumsum, |area/total − ½|, mean of x at the minimum
                        let mut total = zero;
                        for i in 0..n {
                            let y = mu(x_at(i));
                            if !nan_q(y) {
                                total += y;
                            }
                        }
                        let mut run = zero;
                        let mut best = nan::<T>();
                        let (mut sum, mut count) = (zero, 0usize);
                        for i in 0..n {
                            let x = x_at(i);
                            let y = mu(x);
                            if !nan_q(y) {
                                run += y;
                            }
                            let a = (run / total - half).abs();
                            if nan_q(a) {
                                return nan();
                            }
                            if nan_q(best) || a < best {
                                best = a;
                                sum = x;
                                count = 1;
                            } else if a == best {
                                sum += x;
                                count += 1;
                            }
                        }
                        if count == 0 {
                            nan()
                        } else {
                            sum / c::<T>(count as f64)
                        }
                    }
                    _ => {
                        let mut ymax = nan::<T>();
                        for i in 0..n {
                            let y = mu(x_at(i));
                            if nan_q(y) {
                                return nan();
                            }
                            if nan_q(ymax) || y > ymax {
                                ymax = y;
                            }
                        }
                        if !(ymax > zero) {
                            return nan();
                        }
                        let (mut first, mut last, mut sum, mut count) = (zero, zero, zero, 0usize);
                        for i in 0..n {
                            let x = x_at(i);
                            if mu(x) == ymax {
                                if count == 0 {
                                    first = x;
                                }
                                last = x;
                                sum += x;
                                count += 1;
                            }
                        }
                        match out.defuzzifier {
                            Defuzzifier::SmallestOfMaximum(_) => first,
                            Defuzzifier::LargestOfMaximum(_) => last,
                            _ => sum / c::<T>(count as f64),
                        }
                    }
                }
            }
        }
    }
}

/// fuzzylite's `Activated` degree: NaN → 0, −∞ → 0, +∞ → 1.
#[inline(always)]
pub(super) fn sanitise<T: Real>(x: T) -> T {
    if nan_q(x) {
        T::zero()
    } else if !x.is_finite() {
        if x > T::zero() {
            T::one()
        } else {
            T::zero()
        }
    } else {
        x
    }
}

#[inline(always)]
pub(super) fn clip<T: Real>(x: T, lo: T, hi: T) -> T {
    if nan_q(x) {
        x
    } else if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}
