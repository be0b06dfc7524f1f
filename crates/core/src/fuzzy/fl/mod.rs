//! Fuzzy inference with fuzzylite's semantics, allocation-free.
//!
//! [`FuzzySystem`](super::FuzzySystem) computes what MATLAB's Fuzzy Logic
//! Toolbox computes; this engine computes what fuzzylite (pyfuzzylite 8)
//! computes, so that fuzzylite FLL files and the `.fis` files fuzzylite reads
//! give their own numbers, NaN included. It holds everything FLL expresses
//! except `Function` terms: every term with its height (Triangle, Trapezoid,
//! Rectangle, Ramp, Sigmoid, SigmoidDifference, SigmoidProduct, Bell,
//! Gaussian, GaussianProduct, PiShape, SShape, ZShape, Spike, Cosine,
//! Concave, Binary, SemiEllipse, Arc, Discrete, Constant, Linear), hedges, the
//! t-norms and s-norms, the activation methods, several rule blocks, rules
//! whose antecedents are any and/or expression (also on output variables, for
//! chained systems), Mamdani, Takagi-Sugeno (zero and first order),
//! Tsukamoto and hybrid outputs, and the output options `default`
//! (NaN included), `lock-previous` and `lock-range`.
//!
//! Evaluation order and formulas are fuzzylite's (`Engine.process`):
//! inputs set (clipped to the range only with `lock_range`); the blocks
//! activated in order, each rule's degree `weight · antecedent`, triggered
//! rules appending `(term, degree)` to their outputs (degrees with NaN → 0,
//! −∞ → 0, +∞ → 1); each output defuzzified over fuzzylite's midpoint grid
//! `min + (i + ½)(max − min)/n`, or by weighted average / sum of the terms
//! grouped by name; then `lock-previous` (a NaN keeps the previous value),
//! `default` (a NaN becomes it unless it is NaN itself) and `lock-range`
//! (clipped). Nothing fired gives NaN (0/0), as in fuzzylite.
//!
//! The engine is built once (every `add_*` validates); [`Engine::evaluate`]
//! never allocates and never panics. State that lives from one evaluation
//! to the next (previous output values, for `lock-previous`) is in
//! [`State`], which the caller owns.

mod eval;
mod model;
mod ops;
mod term;
#[cfg(test)]
mod tests;

pub use model::{
    Activation, Block, Conclusion, Defuzzifier, Grid, Input, LiteError, Output, Rule, Token, Var,
    WeightedType,
};
pub use ops::{Comparator, Hedge, SNorm, TNorm};
pub use term::{Term, TermKind};

use crate::real::Real;
use ops::{nan, nan_q};

/// Most hedges on one proposition.
pub const MAX_HEDGES: usize = 4;
/// Most tokens (propositions and operators) in one rule's antecedent.
pub const MAX_TOKENS: usize = 32;
/// Most rule blocks.
pub const MAX_BLOCKS: usize = 8;
/// Most points of an integral defuzzifier's grid.
pub const MAX_RESOLUTION: usize = 1_000_000;

#[derive(Debug, Clone, Copy, PartialEq)]
struct TermList<T, const NT: usize> {
    terms: [Term<T>; NT],
    n_terms: usize,
}

impl<T: Real, const NT: usize> TermList<T, NT> {
    fn new() -> Self {
        let t = Term {
            kind: TermKind::Constant,
            p: [T::zero(); 4],
            height: T::one(),
            start: 0,
            len: 0,
        };
        Self {
            terms: [t; NT],
            n_terms: 0,
        }
    }
    fn terms(&self) -> &[Term<T>] {
        self.terms.get(..self.n_terms).unwrap_or(&[])
    }
}

/// One activated term on an output: (term, degree, implication).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Act<T> {
    term: u8,
    degree: T,
    imp: Option<TNorm>,
}

/// What lives from one evaluation to the next, and the scratch of one
/// evaluation: the output values (for `lock-previous`), the input values and
/// the activated terms of each output. Owned by the caller; one per engine.
#[derive(Debug, Clone)]
pub struct State<T, const NI: usize, const NO: usize, const NR: usize> {
    inputs: [T; NI],
    values: [T; NO],
    n_outputs: usize,
    acts: [[Act<T>; NR]; NO],
    n_acts: [usize; NO],
    degrees: [T; NR],
    fired: [bool; NR],
}

impl<T: Real, const NI: usize, const NO: usize, const NR: usize> State<T, NI, NO, NR> {
    /// A fresh state: every output value NaN (fuzzylite's `restart`).
    pub fn new() -> Self {
        Self {
            inputs: [nan(); NI],
            values: [nan(); NO],
            n_outputs: 0,
            acts: [[Act {
                term: 0,
                degree: T::zero(),
                imp: None,
            }; NR]; NO],
            n_acts: [0; NO],
            degrees: [T::zero(); NR],
            fired: [false; NR],
        }
    }
    /// Forgets the previous values (fuzzylite's `Engine.restart`).
    pub fn restart(&mut self) {
        self.values = [nan(); NO];
    }
    /// The output values of the last evaluation.
    pub fn values(&self) -> &[T] {
        self.values.get(..self.n_outputs).unwrap_or(&[])
    }
    /// Each rule's activation degree in the last evaluation (weight × antecedent).
    pub fn degrees(&self) -> &[T] {
        &self.degrees
    }
    /// Whether rule `r` was triggered in the last evaluation.
    pub fn triggered(&self, r: usize) -> bool {
        self.fired.get(r).copied().unwrap_or(false)
    }
    fn push_act(&mut self, o: usize, a: Act<T>) {
        if let (Some(row), Some(n)) = (self.acts.get_mut(o), self.n_acts.get_mut(o)) {
            if let Some(slot) = row.get_mut(*n) {
                *slot = a;
                *n += 1;
            }
        }
    }
    fn acts(&self, o: usize) -> &[Act<T>] {
        let n = self.n_acts.get(o).copied().unwrap_or(0);
        self.acts.get(o).and_then(|row| row.get(..n)).unwrap_or(&[])
    }
}

impl<T: Real, const NI: usize, const NO: usize, const NR: usize> Default for State<T, NI, NO, NR> {
    fn default() -> Self {
        Self::new()
    }
}

/// A fuzzylite engine with capacity for `NI` inputs, `NO` outputs, `NT`
/// terms per variable, `NR` rules (over all blocks) and `NP` pool values
/// (two per `Discrete` point, one per `Linear` coefficient).
#[derive(Debug, Clone)]
pub struct Engine<
    T: Real,
    const NI: usize,
    const NO: usize,
    const NT: usize,
    const NR: usize,
    const NP: usize,
> {
    inputs: [Option<Input<T>>; NI],
    input_terms: [TermList<T, NT>; NI],
    n_inputs: usize,
    outputs: [Option<Output<T>>; NO],
    output_terms: [TermList<T, NT>; NO],
    /// per output: resolved weighted type (for weighted defuzzifiers)
    wtype: [WeightedType; NO],
    n_outputs: usize,
    blocks: [Option<Block<T>>; MAX_BLOCKS],
    n_blocks: usize,
    rules: [Option<Rule<T, NO>>; NR],
    n_rules: usize,
    pool: [T; NP],
    n_pool: usize,
}

/// The capacity that holds every system of fuzzylite's example suite: 8
/// inputs, 4 outputs, 64 terms per variable, 128 rules, 1024 pool values.
pub type Lite<T = f64> = Engine<T, 8, 4, 64, 128, 1024>;
/// The state that goes with [`Lite`].
pub type LiteState<T = f64> = State<T, 8, 4, 128>;

impl<
        T: Real,
        const NI: usize,
        const NO: usize,
        const NT: usize,
        const NR: usize,
        const NP: usize,
    > Default for Engine<T, NI, NO, NT, NR, NP>
{
    fn default() -> Self {
        Self::new()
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
    const FITS_U8: () = assert!(
        NT <= 256 && NI <= 256 && NO <= 256 && NP <= 65535,
        "NT, NI and NO must be at most 256, NP at most 65535"
    );

    /// An empty engine.
    pub fn new() -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::FITS_U8;
        Self {
            inputs: [None; NI],
            input_terms: [TermList::new(); NI],
            n_inputs: 0,
            outputs: [None; NO],
            output_terms: [TermList::new(); NO],
            wtype: [WeightedType::Automatic; NO],
            n_outputs: 0,
            blocks: [None; MAX_BLOCKS],
            n_blocks: 0,
            rules: [None; NR],
            n_rules: 0,
            pool: [T::zero(); NP],
            n_pool: 0,
        }
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }
    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.n_outputs
    }
    /// Number of rules (all blocks).
    pub fn n_rules(&self) -> usize {
        self.n_rules
    }
    /// Number of blocks.
    pub fn n_blocks(&self) -> usize {
        self.n_blocks
    }
    /// Input `i`.
    pub fn input(&self, i: usize) -> Option<&Input<T>> {
        self.inputs.get(i).and_then(Option::as_ref)
    }
    /// Output `o`.
    pub fn output(&self, o: usize) -> Option<&Output<T>> {
        self.outputs.get(o).and_then(Option::as_ref)
    }
    /// Block `b`.
    pub fn block(&self, b: usize) -> Option<&Block<T>> {
        self.blocks.get(b).and_then(Option::as_ref)
    }
    /// Rule `r`.
    pub fn rule(&self, r: usize) -> Option<&Rule<T, NO>> {
        self.rules.get(r).and_then(Option::as_ref)
    }
    /// The terms of a variable.
    pub fn terms(&self, var: Var) -> &[Term<T>] {
        match var {
            Var::Input(i) => self
                .input_terms
                .get(i as usize)
                .map_or(&[], TermList::terms),
            Var::Output(o) => self
                .output_terms
                .get(o as usize)
                .map_or(&[], TermList::terms),
        }
    }
    /// The pooled values of a `Discrete` (x, y interleaved) or `Linear` (coefficients) term.
    pub fn pooled(&self, t: &Term<T>) -> &[T] {
        self.pool
            .get(t.start as usize..t.start as usize + t.len as usize)
            .unwrap_or(&[])
    }
    /// The weighted type output `o` resolved to (Automatic inferred from its rules).
    pub fn weighted_type(&self, o: usize) -> WeightedType {
        self.wtype.get(o).copied().unwrap_or_default()
    }

    /// Adds an input. Returns its index.
    pub fn add_input(&mut self, input: Input<T>) -> Result<usize, LiteError> {
        if nan_q(input.min) || nan_q(input.max) || input.min > input.max {
            return Err(LiteError::Range);
        }
        let i = self.n_inputs;
        let slot = self.inputs.get_mut(i).ok_or(LiteError::Capacity {
            what: "inputs",
            capacity: NI,
        })?;
        *slot = Some(input);
        self.n_inputs += 1;
        Ok(i)
    }

    /// Adds an output. Returns its index.
    pub fn add_output(&mut self, output: Output<T>) -> Result<usize, LiteError> {
        if nan_q(output.min) || nan_q(output.max) || output.min > output.max {
            return Err(LiteError::Range);
        }
        if let Some(n) = output.defuzzifier.resolution() {
            let least = if output.grid == Grid::Endpoints { 2 } else { 1 };
            if !(least..=MAX_RESOLUTION).contains(&n) {
                return Err(LiteError::Resolution);
            }
        }
        let o = self.n_outputs;
        let slot = self.outputs.get_mut(o).ok_or(LiteError::Capacity {
            what: "outputs",
            capacity: NO,
        })?;
        *slot = Some(output);
        if let (Defuzzifier::WeightedAverage(t) | Defuzzifier::WeightedSum(t), Some(w)) =
            (output.defuzzifier, self.wtype.get_mut(o))
        {
            *w = t;
        }
        self.n_outputs += 1;
        Ok(o)
    }

    fn var_mut(&mut self, var: Var) -> Result<&mut TermList<T, NT>, LiteError> {
        match var {
            Var::Input(i) if (i as usize) < self.n_inputs => self
                .input_terms
                .get_mut(i as usize)
                .ok_or(LiteError::NoSuch("input", i as usize)),
            Var::Output(o) if (o as usize) < self.n_outputs => self
                .output_terms
                .get_mut(o as usize)
                .ok_or(LiteError::NoSuch("output", o as usize)),
            Var::Input(i) => Err(LiteError::NoSuch("input", i as usize)),
            Var::Output(o) => Err(LiteError::NoSuch("output", o as usize)),
        }
    }

    fn push_term(&mut self, var: Var, t: Term<T>) -> Result<usize, LiteError> {
        let v = self.var_mut(var)?;
        let k = v.n_terms;
        let slot = v.terms.get_mut(k).ok_or(LiteError::Capacity {
            what: "terms in a variable",
            capacity: NT,
        })?;
        *slot = t;
        v.n_terms += 1;
        Ok(k)
    }

    fn pool_push(&mut self, values: impl Iterator<Item = T>) -> Result<(u16, u16), LiteError> {
        let start = self.n_pool;
        for x in values {
            let slot = self.pool.get_mut(self.n_pool).ok_or(LiteError::Capacity {
                what: "Discrete points and Linear coefficients (pool values)",
                capacity: NP,
            });
            match slot {
                Ok(s) => *s = x,
                Err(e) => {
                    self.n_pool = start;
                    return Err(e);
                }
            }
            self.n_pool += 1;
        }
        Ok((start as u16, (self.n_pool - start) as u16))
    }

    /// Adds a term (not `Discrete` or `Linear`) to a variable. Returns its index.
    pub fn add_term(&mut self, var: Var, term: Term<T>) -> Result<usize, LiteError> {
        self.var_mut(var)?;
        self.push_term(var, term)
    }

    /// Adds a `Discrete` term of `(x, y)` points (at least one) and a height.
    pub fn add_discrete(
        &mut self,
        var: Var,
        points: &[(T, T)],
        height: T,
    ) -> Result<usize, LiteError> {
        self.var_mut(var)?;
        if points.is_empty() {
            return Err(LiteError::Arity {
                kind: TermKind::Discrete,
                expected: 2,
                given: 0,
            });
        }
        if points.iter().any(|&(x, y)| nan_q(x) || nan_q(y)) || nan_q(height) {
            return Err(LiteError::NanParameter);
        }
        let (start, len) = self.pool_push(points.iter().flat_map(|&(x, y)| [x, y]))?;
        let t = Term {
            kind: TermKind::Discrete,
            p: [T::zero(); 4],
            height,
            start,
            len,
        };
        self.push_term(var, t)
    }

    /// Adds a `Linear` term to an output: one coefficient per input and an
    /// optional constant (checked when a rule concludes on it).
    pub fn add_linear(&mut self, var: Var, coefficients: &[T]) -> Result<usize, LiteError> {
        self.var_mut(var)?;
        if coefficients.iter().any(|&x| nan_q(x)) {
            return Err(LiteError::NanParameter);
        }
        let (start, len) = self.pool_push(coefficients.iter().copied())?;
        let t = Term {
            kind: TermKind::Linear,
            p: [T::zero(); 4],
            height: T::one(),
            start,
            len,
        };
        self.push_term(var, t)
    }

    /// Adds a rule block. Returns its index.
    pub fn add_block(&mut self, block: Block<T>) -> Result<usize, LiteError> {
        let b = self.n_blocks;
        let slot = self.blocks.get_mut(b).ok_or(LiteError::Capacity {
            what: "rule blocks",
            capacity: MAX_BLOCKS,
        })?;
        *slot = Some(block);
        self.n_blocks += 1;
        Ok(b)
    }

    fn check_term(&self, var: Var, term: u8) -> Result<&Term<T>, LiteError> {
        let what = match var {
            Var::Input(_) => "input term",
            Var::Output(_) => "output term",
        };
        match var {
            Var::Input(i) if (i as usize) >= self.n_inputs => {
                return Err(LiteError::NoSuch("input", i as usize))
            }
            Var::Output(o) if (o as usize) >= self.n_outputs => {
                return Err(LiteError::NoSuch("output", o as usize))
            }
            _ => {}
        }
        self.terms(var)
            .get(term as usize)
            .ok_or(LiteError::NoSuch(what, term as usize))
    }

    /// Adds a rule to block `block` (blocks in order: rules of block 1 after
    /// those of block 0). Checks the antecedent is a well-formed postfix
    /// expression over existing terms, that the block has the operators the
    /// rule needs, and the outputs' terms fit their defuzzifiers.
    pub fn add_rule(&mut self, block: usize, mut rule: Rule<T, NO>) -> Result<usize, LiteError> {
        let b = *self
            .block(block)
            .ok_or(LiteError::NoSuch("rule block", block))?;
        if let Some(last) = self.n_rules.checked_sub(1).and_then(|r| self.rule(r)) {
            if last.block > block {
                return Err(LiteError::BlockOrder);
            }
        }
        let mut depth = 0usize;
        for t in rule.tokens() {
            match *t {
                Token::Is {
                    var,
                    term,
                    hedges,
                    n_hedges,
                } => {
                    let any = n_hedges > 0
                        && hedges.get(n_hedges as usize - 1).copied() == Some(Hedge::Any);
                    if n_hedges as usize > MAX_HEDGES {
                        return Err(LiteError::Malformed);
                    }
                    if !any {
                        self.check_term(var, term)?;
                    } else if let Var::Output(o) = var {
                        if o as usize >= self.n_outputs {
                            return Err(LiteError::NoSuch("output", o as usize));
                        }
                    } else if let Var::Input(i) = var {
                        if i as usize >= self.n_inputs {
                            return Err(LiteError::NoSuch("input", i as usize));
                        }
                    }
                    depth += 1;
                }
                Token::And | Token::Or => {
                    if depth < 2 {
                        return Err(LiteError::Malformed);
                    }
                    if *t == Token::And && b.conjunction.is_none() {
                        return Err(LiteError::NoConjunction);
                    }
                    if *t == Token::Or && b.disjunction.is_none() {
                        return Err(LiteError::NoDisjunction);
                    }
                    depth -= 1;
                }
            }
        }
        if depth != 1 {
            return Err(LiteError::Malformed);
        }
        if rule.conclusions().is_empty() {
            return Err(LiteError::NoConclusion);
        }
        let mut seen = [false; NO];
        for cl in rule.conclusions() {
            let o = cl.output as usize;
            let out = *self.output(o).ok_or(LiteError::NoSuch("output", o))?;
            let term = *self.check_term(Var::Output(cl.output), cl.term)?;
            match seen.get_mut(o) {
                Some(s) if *s => return Err(LiteError::TwiceOnOutput(o)),
                Some(s) => *s = true,
                None => return Err(LiteError::NoSuch("output", o)),
            }
            if term.kind == TermKind::Linear {
                let n = self.pooled(&term).len();
                if n != self.n_inputs && n != self.n_inputs + 1 {
                    return Err(LiteError::LinearArity {
                        given: n,
                        inputs: self.n_inputs,
                    });
                }
            }
            match out.defuzzifier {
                Defuzzifier::WeightedAverage(_) | Defuzzifier::WeightedSum(_) => {
                    let this = if matches!(term.kind, TermKind::Constant | TermKind::Linear) {
                        WeightedType::TakagiSugeno
                    } else if term.kind.is_monotonic() {
                        WeightedType::Tsukamoto
                    } else {
                        WeightedType::Automatic
                    };
                    let declared = match out.defuzzifier {
                        Defuzzifier::WeightedAverage(t) | Defuzzifier::WeightedSum(t) => t,
                        _ => WeightedType::Automatic,
                    };
                    // inferred: the first rule on the output sets the type;
                    // the rest must agree (fuzzylite raises a TypeError).
                    let first = !self
                        .rule_list()
                        .any(|r| r.conclusions().iter().any(|c| c.output as usize == o));
                    let slot = self
                        .wtype
                        .get_mut(o)
                        .ok_or(LiteError::NoSuch("output", o))?;
                    match declared {
                        WeightedType::Automatic => {
                            if first {
                                *slot = this;
                            } else if *slot != this {
                                return Err(LiteError::MixedWeighted(o));
                            }
                        }
                        WeightedType::Tsukamoto => {
                            if !term.kind.is_monotonic() {
                                return Err(LiteError::NotMonotonic(term.kind));
                            }
                            *slot = declared;
                        }
                        WeightedType::TakagiSugeno => *slot = declared,
                    }
                }
                _ => {
                    if b.implication.is_none() {
                        return Err(LiteError::NoImplication);
                    }
                    if out.aggregation.is_none() {
                        return Err(LiteError::NoAggregation);
                    }
                    if matches!(term.kind, TermKind::Linear) {
                        return Err(LiteError::WrongTerm(term.kind));
                    }
                }
            }
        }
        rule.block = block;
        let r = self.n_rules;
        let slot = self.rules.get_mut(r).ok_or(LiteError::Capacity {
            what: "rules",
            capacity: NR,
        })?;
        *slot = Some(rule);
        self.n_rules += 1;
        Ok(r)
    }

    fn rules(&self) -> &[Option<Rule<T, NO>>] {
        self.rules.get(..self.n_rules).unwrap_or(&[])
    }

    /// Rules as a flat iterator.
    pub fn rule_list(&self) -> impl Iterator<Item = &Rule<T, NO>> {
        self.rules().iter().flatten()
    }
}
