//! The fuzzy system: variables, rules, operators and the evaluation.

use super::mf::{Mf, MfKind};
use super::FuzzyError;
use crate::error::{check, ParamError};
use crate::real::{c, is_finite, Real};

/// The largest Mamdani output-grid resolution accepted (evaluation time grows
/// linearly with it; memory does not).
pub const MAX_RESOLUTION: usize = 1_000_001;

/// Mamdani (fuzzy consequents, defuzzified over a grid) or zero-order Sugeno
/// (constant consequents, weighted average).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Mamdani.
    Mamdani,
    /// Zero-order Takagi-Sugeno.
    Sugeno,
}

/// Fuzzy `and` (t-norm).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AndOp {
    /// `min(a, b)`.
    #[default]
    Min,
    /// `a·b`.
    Product,
}

/// Fuzzy `or` (s-norm).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OrOp {
    /// `max(a, b)`.
    #[default]
    Max,
    /// Probabilistic sum `a + b − a·b`.
    ProbSum,
}

/// Mamdani implication: how a rule's strength shapes its output set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Implication {
    /// Cut the set at the strength: `min(w, μ(x))`.
    #[default]
    Min,
    /// Scale the set by the strength: `w·μ(x)`.
    Product,
}

/// Mamdani aggregation of the rules' output sets, pointwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Aggregation {
    /// `max`.
    #[default]
    Max,
    /// Sum bounded at 1: `min(1, Σ)`.
    Sum,
}

/// How the output value is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Defuzzifier {
    /// Mamdani: `Σ x_i·μ_i / Σ μ_i`.
    #[default]
    Centroid,
    /// Mamdani: the first `x_k` whose running sum `Σ_{i≤k} μ_i` reaches half of `Σ μ_i` (MATLAB's rule).
    Bisector,
    /// Mamdani: mean of the `x_i` where μ is largest.
    Mom,
    /// Mamdani: smallest `x_i` where μ is largest.
    Som,
    /// Mamdani: largest `x_i` where μ is largest.
    Lom,
    /// Sugeno: `Σ w_r·z_r / Σ w_r`, rule by rule.
    WeightedAverage,
}

impl Defuzzifier {
    /// Whether this defuzzifier belongs to `kind`.
    pub fn fits(self, kind: Kind) -> bool {
        (self == Defuzzifier::WeightedAverage) == (kind == Kind::Sugeno)
    }
}

/// How a rule combines its antecedents.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Connective {
    /// With the system's `and`.
    #[default]
    And,
    /// With the system's `or`.
    Or,
}

/// The operators of a system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Operators {
    /// Fuzzy `and`.
    pub and: AndOp,
    /// Fuzzy `or`.
    pub or: OrOp,
    /// Mamdani implication (ignored by Sugeno systems).
    pub implication: Implication,
    /// Mamdani aggregation (ignored by Sugeno systems).
    pub aggregation: Aggregation,
    /// The defuzzifier; must fit the kind.
    pub defuzzifier: Defuzzifier,
    /// Mamdani: grid points over each output range, both ends included.
    pub resolution: usize,
}

impl Operators {
    /// MATLAB's Mamdani defaults: min, max, min, max, centroid, 101 points.
    pub const fn mamdani() -> Self {
        Self {
            and: AndOp::Min,
            or: OrOp::Max,
            implication: Implication::Min,
            aggregation: Aggregation::Max,
            defuzzifier: Defuzzifier::Centroid,
            resolution: 101,
        }
    }

    /// Product inference with the centre-average defuzzifier ([MarquesFuzzyAdaptive] eq.
    /// (12), [LlamaPA10] eq. (7.3)): product `and`, probabilistic `or`, weighted average.
    pub const fn sugeno() -> Self {
        Self {
            and: AndOp::Product,
            or: OrOp::ProbSum,
            implication: Implication::Product,
            aggregation: Aggregation::Max,
            defuzzifier: Defuzzifier::WeightedAverage,
            resolution: 101,
        }
    }
}

/// An input or output variable: a range, a gain, its sets and (outputs) the
/// value returned when no rule fires.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variable<T: Real, const NS: usize> {
    lo: T,
    hi: T,
    gain: T,
    default: T,
    sets: [Mf<T>; NS],
    n_sets: usize,
}

impl<T: Real, const NS: usize> Variable<T, NS> {
    fn new(lo: T, hi: T, gain: T, default: T) -> Result<Self, FuzzyError> {
        if !(is_finite(lo) && is_finite(hi) && lo < hi) {
            return Err(FuzzyError::EmptyRange);
        }
        check::finite(gain, "gain")?;
        check::finite(default, "default")?;
        let placeholder = Mf::new(MfKind::Constant, &[T::zero()])?;
        Ok(Self {
            lo,
            hi,
            gain,
            default,
            sets: [placeholder; NS],
            n_sets: 0,
        })
    }

    /// The range `[lo, hi]`: inputs are clamped to it, Mamdani outputs are
    /// defuzzified over it.
    pub fn range(&self) -> (T, T) {
        (self.lo, self.hi)
    }
    /// The gain (inputs: applied before clamping; outputs: to the defuzzified value).
    pub fn gain(&self) -> T {
        self.gain
    }
    /// The value an output takes when no rule fires (not multiplied by the gain).
    pub fn default_value(&self) -> T {
        self.default
    }
    /// The sets, in the order they were added.
    pub fn sets(&self) -> &[Mf<T>] {
        self.sets.get(..self.n_sets).unwrap_or(&[])
    }

    #[inline(always)]
    fn set(&self, s: usize) -> Option<&Mf<T>> {
        self.sets().get(s)
    }
}

/// One antecedent of a rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Antecedent {
    /// The input does not take part ("don't care", MATLAB's 0).
    #[default]
    Any,
    /// `input is SET`.
    Is(u8),
    /// `input is not SET`: `1 − μ`.
    IsNot(u8),
}

/// A rule: antecedents (one per input at most), consequents (one per output
/// at most), a connective and a weight in `[0, 1]`. Held as indices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rule<T: Real, const NI: usize, const NO: usize> {
    antecedents: [Antecedent; NI],
    consequents: [Option<u8>; NO],
    offsets: [T; NO],
    connective: Connective,
    weight: T,
}

impl<T: Real, const NI: usize, const NO: usize> Rule<T, NI, NO> {
    /// An empty rule with `connective` and `weight` (`0 ≤ weight ≤ 1`).
    pub fn new(connective: Connective, weight: T) -> Result<Self, FuzzyError> {
        check::non_negative(weight, "weight")?;
        if weight > T::one() {
            return Err(ParamError::out_of_range("weight (must lie in [0, 1])").into());
        }
        Ok(Self {
            antecedents: [Antecedent::Any; NI],
            consequents: [None; NO],
            offsets: [T::zero(); NO],
            connective,
            weight,
        })
    }

    /// Sets the antecedent on `input`.
    pub fn with_antecedent(mut self, input: usize, a: Antecedent) -> Result<Self, FuzzyError> {
        match self.antecedents.get_mut(input) {
            Some(slot) => {
                *slot = a;
                Ok(self)
            }
            None => Err(FuzzyError::NoSuchInput(input)),
        }
    }

    /// Adds `input is set`.
    pub fn when(self, input: usize, set: usize) -> Result<Self, FuzzyError> {
        let s = u8::try_from(set).map_err(|_| FuzzyError::NoSuchSet(set))?;
        self.with_antecedent(input, Antecedent::Is(s))
    }

    /// Adds `input is not set`.
    pub fn when_not(self, input: usize, set: usize) -> Result<Self, FuzzyError> {
        let s = u8::try_from(set).map_err(|_| FuzzyError::NoSuchSet(set))?;
        self.with_antecedent(input, Antecedent::IsNot(s))
    }

    /// Adds `then output is set`.
    pub fn then(mut self, output: usize, set: usize) -> Result<Self, FuzzyError> {
        let s = u8::try_from(set).map_err(|_| FuzzyError::NoSuchSet(set))?;
        match self.consequents.get_mut(output) {
            Some(slot) => {
                *slot = Some(s);
                Ok(self)
            }
            None => Err(FuzzyError::NoSuchOutput(output)),
        }
    }

    /// The antecedents, one slot per input (capacity `NI`).
    pub fn antecedents(&self) -> &[Antecedent; NI] {
        &self.antecedents
    }
    /// The consequent set of each output, if any.
    pub fn consequents(&self) -> &[Option<u8>; NO] {
        &self.consequents
    }
    /// How far this rule's consequent on each output is shifted from its set
    /// ([MarquesFuzzyAdaptive] eq. (10); see [`FuzzySystem::shift_rule_output`]).
    pub fn offsets(&self) -> &[T; NO] {
        &self.offsets
    }
    /// The connective.
    pub fn connective(&self) -> Connective {
        self.connective
    }
    /// The weight.
    pub fn weight(&self) -> T {
        self.weight
    }
}

/// Which rules fired in the last evaluation and how strongly: `(rule index,
/// strength)` for every rule with strength > 0, in rule order. The strength
/// is the antecedents combined by `and`/`or`, times the weight — the `a_l` of
/// [MarquesFuzzyAdaptive] eq. (10).
#[derive(Debug, Clone, Copy)]
pub struct Firing<T, const NR: usize> {
    entries: [(usize, T); NR],
    len: usize,
}

impl<T: Real, const NR: usize> Firing<T, NR> {
    /// An empty record.
    pub fn new() -> Self {
        Self {
            entries: [(0, T::zero()); NR],
            len: 0,
        }
    }
    /// `(rule index, strength)` of the rules that fired.
    pub fn as_slice(&self) -> &[(usize, T)] {
        self.entries.get(..self.len).unwrap_or(&[])
    }
    fn clear(&mut self) {
        self.len = 0;
    }
    fn push(&mut self, rule: usize, w: T) {
        if let Some(slot) = self.entries.get_mut(self.len) {
            *slot = (rule, w);
            self.len += 1;
        }
    }
}

impl<T: Real, const NR: usize> Default for Firing<T, NR> {
    fn default() -> Self {
        Self::new()
    }
}

/// The outputs of one evaluation (the first `len()` of `NO` are used).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs<T, const NO: usize> {
    values: [T; NO],
    len: usize,
}

impl<T: Real, const NO: usize> Outputs<T, NO> {
    /// The output values, in output order.
    pub fn as_slice(&self) -> &[T] {
        self.values.get(..self.len).unwrap_or(&[])
    }
    /// Output `i`, or 0 when there is none.
    pub fn get(&self, i: usize) -> T {
        self.as_slice().get(i).copied().unwrap_or_else(T::zero)
    }
    /// The first output (0 when there is none).
    pub fn first(&self) -> T {
        self.get(0)
    }
}

/// A fuzzy inference system with capacity for `NI` inputs, `NO` outputs,
/// `NS` sets per variable and `NR` rules (`NS ≤ 255`).
#[derive(Debug, Clone)]
pub struct FuzzySystem<T: Real, const NI: usize, const NO: usize, const NS: usize, const NR: usize>
{
    kind: Kind,
    ops: Operators,
    inputs: [Option<Variable<T, NS>>; NI],
    n_inputs: usize,
    outputs: [Option<Variable<T, NS>>; NO],
    n_outputs: usize,
    rules: [Option<Rule<T, NI, NO>>; NR],
    /// Each rule's antecedents as a dense list (input, set, negated), for the hot loop.
    terms: [Terms<NI>; NR],
    n_rules: usize,
}

#[derive(Debug, Clone, Copy)]
struct Terms<const NI: usize> {
    /// Each antecedent's place in the flattened membership table (`input · NS + set`)
    /// and whether it is negated.
    list: [(u32, bool); NI],
    len: usize,
}

#[inline(always)]
fn min<T: Real>(a: T, b: T) -> T {
    if b < a {
        b
    } else {
        a
    }
}

#[inline(always)]
fn max<T: Real>(a: T, b: T) -> T {
    if b > a {
        b
    } else {
        a
    }
}

impl<T: Real, const NI: usize, const NO: usize, const NS: usize, const NR: usize>
    FuzzySystem<T, NI, NO, NS, NR>
{
    const SETS_FIT_IN_U8: () = assert!(NS <= 256 && NI <= 256, "NS and NI must be at most 256");

    /// An empty system of `kind` with `ops` (the defuzzifier must fit the
    /// kind; the resolution must lie in `2..=MAX_RESOLUTION` for Mamdani).
    pub fn new(kind: Kind, ops: Operators) -> Result<Self, FuzzyError> {
        #[allow(clippy::let_unit_value)]
        let () = Self::SETS_FIT_IN_U8;
        if !ops.defuzzifier.fits(kind) {
            return Err(FuzzyError::WrongDefuzzifier);
        }
        if kind == Kind::Mamdani && !(2..=MAX_RESOLUTION).contains(&ops.resolution) {
            return Err(FuzzyError::Resolution);
        }
        Ok(Self {
            kind,
            ops,
            inputs: [None; NI],
            n_inputs: 0,
            outputs: [None; NO],
            n_outputs: 0,
            rules: [None; NR],
            terms: [Terms {
                list: [(0, false); NI],
                len: 0,
            }; NR],
            n_rules: 0,
        })
    }

    /// Mamdani or Sugeno.
    pub fn kind(&self) -> Kind {
        self.kind
    }
    /// The operators.
    pub fn operators(&self) -> &Operators {
        &self.ops
    }
    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }
    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.n_outputs
    }
    /// Number of rules.
    pub fn n_rules(&self) -> usize {
        self.n_rules
    }
    /// Input `i`.
    pub fn input(&self, i: usize) -> Option<&Variable<T, NS>> {
        self.inputs.get(i).and_then(Option::as_ref)
    }
    /// Output `o`.
    pub fn output(&self, o: usize) -> Option<&Variable<T, NS>> {
        self.outputs.get(o).and_then(Option::as_ref)
    }
    /// Rule `r`.
    pub fn rule(&self, r: usize) -> Option<&Rule<T, NI, NO>> {
        self.rules.get(r).and_then(Option::as_ref)
    }

    /// Adds an input over `[lo, hi]` (`lo < hi`) whose value is multiplied by
    /// `gain` and clamped to the range. Returns its index.
    pub fn add_input(&mut self, lo: T, hi: T, gain: T) -> Result<usize, FuzzyError> {
        let v = Variable::new(lo, hi, gain, T::zero())?;
        let i = self.n_inputs;
        let slot = self.inputs.get_mut(i).ok_or(FuzzyError::Capacity {
            what: "inputs",
            capacity: NI,
        })?;
        *slot = Some(v);
        self.n_inputs += 1;
        Ok(i)
    }

    /// Adds an output over `[lo, hi]` whose defuzzified value is multiplied by
    /// `gain`; `default` is returned (as is) when no rule fires.
    pub fn add_output(&mut self, lo: T, hi: T, gain: T, default: T) -> Result<usize, FuzzyError> {
        let v = Variable::new(lo, hi, gain, default)?;
        let o = self.n_outputs;
        let slot = self.outputs.get_mut(o).ok_or(FuzzyError::Capacity {
            what: "outputs",
            capacity: NO,
        })?;
        *slot = Some(v);
        self.n_outputs += 1;
        Ok(o)
    }

    fn push_set(var: &mut Variable<T, NS>, mf: Mf<T>) -> Result<usize, FuzzyError> {
        let s = var.n_sets;
        let slot = var.sets.get_mut(s).ok_or(FuzzyError::Capacity {
            what: "sets",
            capacity: NS,
        })?;
        *slot = mf;
        var.n_sets += 1;
        Ok(s)
    }

    /// Adds a set to input `i` (not `constant`). Returns its index.
    pub fn add_input_set(&mut self, i: usize, mf: Mf<T>) -> Result<usize, FuzzyError> {
        if mf.kind() == MfKind::Constant {
            return Err(FuzzyError::WrongSetKind(mf.kind()));
        }
        let var = self
            .inputs
            .get_mut(i)
            .and_then(Option::as_mut)
            .ok_or(FuzzyError::NoSuchInput(i))?;
        Self::push_set(var, mf)
    }

    fn check_output_mf(&self, mf: &Mf<T>) -> Result<(), FuzzyError> {
        let constant = mf.kind() == MfKind::Constant;
        if constant != (self.kind == Kind::Sugeno) {
            return Err(FuzzyError::WrongSetKind(mf.kind()));
        }
        Ok(())
    }

    /// Adds a set to output `o` (`constant` for Sugeno, any other shape for
    /// Mamdani). Returns its index.
    pub fn add_output_set(&mut self, o: usize, mf: Mf<T>) -> Result<usize, FuzzyError> {
        self.check_output_mf(&mf)?;
        let var = self
            .outputs
            .get_mut(o)
            .and_then(Option::as_mut)
            .ok_or(FuzzyError::NoSuchOutput(o))?;
        Self::push_set(var, mf)
    }

    /// Adds a rule, checking every index against the system. Returns its index.
    pub fn add_rule(&mut self, rule: Rule<T, NI, NO>) -> Result<usize, FuzzyError> {
        let mut any_ante = false;
        for (i, a) in rule.antecedents.iter().enumerate() {
            let s = match *a {
                Antecedent::Any => continue,
                Antecedent::Is(s) | Antecedent::IsNot(s) => s as usize,
            };
            let var = self.input(i).ok_or(FuzzyError::NoSuchInput(i))?;
            var.set(s).ok_or(FuzzyError::NoSuchSet(s))?;
            any_ante = true;
        }
        let mut any_cons = false;
        for (o, cset) in rule.consequents.iter().enumerate() {
            let Some(s) = *cset else { continue };
            let var = self.output(o).ok_or(FuzzyError::NoSuchOutput(o))?;
            var.set(s as usize)
                .ok_or(FuzzyError::NoSuchSet(s as usize))?;
            any_cons = true;
        }
        if !(any_ante && any_cons) {
            return Err(FuzzyError::EmptyRule);
        }
        let r = self.n_rules;
        let mut terms = Terms {
            list: [(0, false); NI],
            len: 0,
        };
        let flat = |i: usize, s: u8| (i * NS + usize::from(s)) as u32;
        for (i, a) in rule.antecedents.iter().enumerate() {
            let term = match *a {
                Antecedent::Any => continue,
                Antecedent::Is(s) => (flat(i, s), false),
                Antecedent::IsNot(s) => (flat(i, s), true),
            };
            if let Some(slot) = terms.list.get_mut(terms.len) {
                *slot = term;
                terms.len += 1;
            }
        }
        let (Some(slot), Some(tslot)) = (self.rules.get_mut(r), self.terms.get_mut(r)) else {
            return Err(FuzzyError::Capacity {
                what: "rules",
                capacity: NR,
            });
        };
        *slot = Some(rule);
        *tslot = terms;
        self.n_rules += 1;
        Ok(r)
    }

    /// Replaces set `s` of output `o` (same rules as [`add_output_set`](Self::add_output_set)).
    pub fn set_output_set(&mut self, o: usize, s: usize, mf: Mf<T>) -> Result<(), FuzzyError> {
        self.check_output_mf(&mf)?;
        let var = self
            .outputs
            .get_mut(o)
            .and_then(Option::as_mut)
            .ok_or(FuzzyError::NoSuchOutput(o))?;
        let n = var.n_sets;
        match var.sets.get_mut(s) {
            Some(slot) if s < n => {
                *slot = mf;
                Ok(())
            }
            _ => Err(FuzzyError::NoSuchSet(s)),
        }
    }

    /// Moves set `s` of output `o` by `delta` along its axis, in place (every
    /// rule that names the set sees the move).
    pub fn shift_output_set(&mut self, o: usize, s: usize, delta: T) -> Result<(), FuzzyError> {
        check::finite(delta, "delta")?;
        let mf = self
            .output(o)
            .ok_or(FuzzyError::NoSuchOutput(o))?
            .set(s)
            .ok_or(FuzzyError::NoSuchSet(s))?
            .shifted(delta);
        self.set_output_set(o, s, mf)
    }

    /// Moves the consequent of rule `r` on output `o` by `delta`, in place,
    /// for this rule alone: [MarquesFuzzyAdaptive] eq. (10), `c_l(t) = c_l(t − T) + δ` for
    /// the rules with `a_l > 0` one step before (take them from
    /// [`Firing::as_slice`]). The set itself stays where it is; the rule now
    /// uses it shifted by the accumulated offset.
    pub fn shift_rule_output(&mut self, r: usize, o: usize, delta: T) -> Result<(), FuzzyError> {
        check::finite(delta, "delta")?;
        let rule = self
            .rules
            .get_mut(r)
            .and_then(Option::as_mut)
            .ok_or(FuzzyError::NoSuchRule(r))?;
        let off = rule.offsets.get_mut(o).ok_or(FuzzyError::NoSuchOutput(o))?;
        *off += delta;
        Ok(())
    }

    /// Sets the offset of rule `r`'s consequent on output `o` (see
    /// [`shift_rule_output`](Self::shift_rule_output)); 0 undoes every shift.
    pub fn set_rule_offset(&mut self, r: usize, o: usize, offset: T) -> Result<(), FuzzyError> {
        check::finite(offset, "offset")?;
        let rule = self
            .rules
            .get_mut(r)
            .and_then(Option::as_mut)
            .ok_or(FuzzyError::NoSuchRule(r))?;
        let off = rule.offsets.get_mut(o).ok_or(FuzzyError::NoSuchOutput(o))?;
        *off = offset;
        Ok(())
    }

    /// The centre of rule `r`'s consequent on output `o` (its set's centre
    /// plus the rule's offset), if it has one.
    pub fn rule_output_centre(&self, r: usize, o: usize) -> Option<T> {
        let rule = self.rule(r)?;
        let s = (*rule.consequents.get(o)?)? as usize;
        let off = *rule.offsets.get(o)?;
        Some(self.output(o)?.set(s)?.centre() + off)
    }

    /// Evaluates the system with a throw-away firing record.
    pub fn eval(&self, inputs: &[T]) -> Outputs<T, NO> {
        let mut firing = Firing::new();
        self.evaluate(inputs, &mut firing)
    }

    /// Evaluates the system: inputs × gain, clamped to their ranges, fuzzified;
    /// rule strengths (recorded in `firing`); each output defuzzified and
    /// multiplied by its gain, or its default when nothing fires.
    ///
    /// Never panics, never allocates. **NaN:** if any input is NaN (or fewer
    /// values than inputs are given), no rule fires and every output is its
    /// default. Infinite inputs are clamped to the range like any other.
    pub fn evaluate(&self, inputs: &[T], firing: &mut Firing<T, NR>) -> Outputs<T, NO> {
        firing.clear();
        let mut out = Outputs {
            values: [T::zero(); NO],
            len: self.n_outputs,
        };
        for (v, var) in out.values.iter_mut().zip(self.outputs.iter().flatten()) {
            *v = var.default;
        }

        // Fuzzification: μ of every set of every input (singleton fuzzifier).
        let mut mu = [[T::zero(); NS]; NI];
        for (i, (row, var)) in mu
            .iter_mut()
            .zip(
                self.inputs
                    .get(..self.n_inputs)
                    .unwrap_or(&[])
                    .iter()
                    .flatten(),
            )
            .enumerate()
        {
            let Some(&raw) = inputs.get(i) else {
                return out;
            };
            let x = raw * var.gain;
            if super::is_nan(x) {
                return out;
            }
            let x = if x < var.lo {
                var.lo
            } else if x > var.hi {
                var.hi
            } else {
                x
            };
            for (m, mf) in row.iter_mut().zip(var.sets()) {
                *m = mf.membership(x);
            }
        }

        // Sugeno: each output's Σ w_r·z_r and Σ w_r, [MarquesFuzzyAdaptive] eq. (12) /
        // [LlamaPA10] eq. (7.3), accumulated as the rules fire: the same sums in the same
        // order as over the firing record, from each output's set centres looked up once.
        let sugeno = self.kind == Kind::Sugeno;
        let mut centres = [[T::zero(); NS]; NO];
        let mut n_centres = [0usize; NO];
        if sugeno {
            for ((row, n), var) in centres
                .iter_mut()
                .zip(n_centres.iter_mut())
                .zip(self.outputs.iter().flatten())
            {
                for (z, mf) in row.iter_mut().zip(var.sets()) {
                    *z = mf.centre();
                }
                *n = var.sets().len();
            }
        }
        let mut num = [T::zero(); NO];
        let mut den = [T::zero(); NO];

        // Rule strengths: antecedents combined by and/or, times the weight.
        let one = T::one();
        let zero = T::zero();
        let (and_product, or_probsum) =
            (self.ops.and == AndOp::Product, self.ops.or == OrOp::ProbSum);
        let rules = self.rules.get(..self.n_rules).unwrap_or(&[]);
        let terms = self.terms.get(..self.n_rules).unwrap_or(&[]);
        let mu_flat = mu.as_flattened();
        for (r, (rule, t)) in rules.iter().flatten().zip(terms).enumerate() {
            let value = |&(k, not): &(u32, bool)| {
                let m = mu_flat.get(k as usize).copied().unwrap_or(zero);
                if not {
                    one - m
                } else {
                    m
                }
            };
            let used = t.list.get(..t.len).unwrap_or(&[]);
            let Some((first, rest)) = used.split_first() else {
                continue;
            };
            let mut acc = value(first);
            match (rule.connective, and_product, or_probsum) {
                (Connective::And, false, _) => rest.iter().for_each(|u| acc = min(acc, value(u))),
                (Connective::And, true, _) => rest.iter().for_each(|u| acc *= value(u)),
                (Connective::Or, _, false) => rest.iter().for_each(|u| acc = max(acc, value(u))),
                (Connective::Or, _, true) => rest.iter().for_each(|u| {
                    let m = value(u);
                    acc = acc + m - acc * m;
                }),
            }
            let w = acc * rule.weight;
            if w > zero {
                firing.push(r, w);
                if sugeno {
                    let each = num
                        .iter_mut()
                        .zip(den.iter_mut())
                        .zip(centres.iter().zip(n_centres))
                        .zip(rule.consequents.iter().zip(rule.offsets.iter()))
                        .take(self.n_outputs);
                    for (((nu, de), (row, n)), (cons, &off)) in each {
                        let z = cons.and_then(|s| row.get(..n)?.get(s as usize));
                        if let Some(&z) = z {
                            *nu += w * (z + off);
                            *de += w;
                        }
                    }
                }
            }
        }

        for (o, (v, var)) in out
            .values
            .iter_mut()
            .zip(self.outputs.iter().flatten())
            .enumerate()
        {
            let y = match self.kind {
                Kind::Sugeno => {
                    let (nu, de) = (num.get(o).copied(), den.get(o).copied());
                    match (nu, de) {
                        (Some(nu), Some(de)) if de > zero => Some(nu / de),
                        _ => None,
                    }
                }
                Kind::Mamdani => self.defuzzify(o, var, firing),
            };
            if let Some(y) = y {
                *v = y * var.gain;
            }
        }
        out
    }

    /// The consequent of a fired rule on output `o`: (set, offset).
    #[inline(always)]
    fn consequent(&self, r: usize, o: usize) -> Option<(usize, T)> {
        let rule = self.rules.get(r)?.as_ref()?;
        let s = (*rule.consequents.get(o)?)? as usize;
        Some((s, *rule.offsets.get(o)?))
    }

    /// Sugeno, [MarquesFuzzyAdaptive] eq. (12) / [LlamaPA10] eq. (7.3): Σ w_r·z_r / Σ w_r over
    /// the fired rules with a consequent on `o`, rule by rule, from the firing record: the
    /// reference [`evaluate`](Self::evaluate)'s sums, formed as the rules fire, are checked
    /// against to the bit.
    #[cfg(test)]
    fn weighted_average(
        &self,
        o: usize,
        var: &Variable<T, NS>,
        firing: &Firing<T, NR>,
    ) -> Option<T> {
        let mut num = T::zero();
        let mut den = T::zero();
        for &(r, w) in firing.as_slice() {
            let Some((s, off)) = self.consequent(r, o) else {
                continue;
            };
            let Some(mf) = var.set(s) else { continue };
            num += w * (mf.centre() + off);
            den += w;
        }
        if den > T::zero() {
            Some(num / den)
        } else {
            None
        }
    }

    /// Mamdani: implication, aggregation and defuzzification over the grid
    /// x_i = lo + i·(hi − lo)/(n − 1), computed point by point (no buffer).
    fn defuzzify(&self, o: usize, var: &Variable<T, NS>, firing: &Firing<T, NR>) -> Option<T> {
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

#[cfg(test)]
mod tests {
    use super::super::{Fis, FisFiring};
    use super::*;

    fn ops(
        defuzzifier: Defuzzifier,
        implication: Implication,
        aggregation: Aggregation,
    ) -> Operators {
        Operators {
            defuzzifier,
            implication,
            aggregation,
            resolution: 5,
            ..Operators::mamdani()
        }
    }

    /// One input over [0, 1] whose single set is 1 at x = 1 (so the rule
    /// strength is the input value), one output over [0, 4] sampled at 0..4.
    fn one_rule(o: Operators, out: Mf<f64>) -> Fis {
        let mut f = Fis::new(Kind::Mamdani, o).unwrap();
        let e = f.add_input(0.0, 1.0, 1.0).unwrap();
        let s = f
            .add_input_set(e, Mf::triangle(0.0, 1.0, 1.0).unwrap())
            .unwrap();
        let u = f.add_output(0.0, 4.0, 1.0, -7.0).unwrap();
        let t = f.add_output_set(u, out).unwrap();
        f.add_rule(
            Rule::new(Connective::And, 1.0)
                .unwrap()
                .when(e, s)
                .unwrap()
                .then(u, t)
                .unwrap(),
        )
        .unwrap();
        f
    }

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-12, "{a} != {b}");
    }

    #[test]
    fn defuzzifiers_by_hand_symmetric() {
        // μ on the grid 0..4 after cutting triangle [0,2,4] at 0.4: 0 .4 .4 .4 0
        let tri = Mf::triangle(0.0, 2.0, 4.0).unwrap();
        let at = |d| {
            one_rule(ops(d, Implication::Min, Aggregation::Max), tri)
                .eval(&[0.4])
                .first()
        };
        close(at(Defuzzifier::Centroid), 2.0);
        // total 1.2, half 0.6: running 0, .4, .8 -> x = 2
        close(at(Defuzzifier::Bisector), 2.0);
        close(at(Defuzzifier::Mom), 2.0);
        close(at(Defuzzifier::Som), 1.0);
        close(at(Defuzzifier::Lom), 3.0);
    }

    #[test]
    fn defuzzifiers_by_hand_skewed() {
        // triangle [0,0,4] on 0..4: 1 .75 .5 .25 0; cut at .5: .5 .5 .5 .25 0
        let tri = Mf::triangle(0.0, 0.0, 4.0).unwrap();
        let at = |d, i| {
            one_rule(ops(d, i, Aggregation::Max), tri)
                .eval(&[0.5])
                .first()
        };
        // (0·.5 + 1·.5 + 2·.5 + 3·.25) / 1.75 = 2.25 / 1.75
        close(at(Defuzzifier::Centroid, Implication::Min), 2.25 / 1.75);
        // total 1.75, half .875: running .5, 1.0 -> x = 1
        close(at(Defuzzifier::Bisector, Implication::Min), 1.0);
        close(at(Defuzzifier::Mom, Implication::Min), 1.0);
        close(at(Defuzzifier::Som, Implication::Min), 0.0);
        close(at(Defuzzifier::Lom, Implication::Min), 2.0);
        // scaled by .5: .5 .375 .25 .125 0 -> (.375 + .5 + .375) / 1.25 = 1
        close(at(Defuzzifier::Centroid, Implication::Product), 1.0);
        // total 1.25, half .625: running .5, .875 -> x = 1
        close(at(Defuzzifier::Bisector, Implication::Product), 1.0);
        close(at(Defuzzifier::Mom, Implication::Product), 0.0);
        close(at(Defuzzifier::Lom, Implication::Product), 0.0);
    }

    #[test]
    fn sum_aggregation_is_capped_at_one() {
        // Two rules on the same output set, both at strength .8, sum-of-min:
        // min(1, .8 + .8) = 1 wherever the set is 1.
        let mut f = Fis::new(
            Kind::Mamdani,
            ops(Defuzzifier::Mom, Implication::Min, Aggregation::Sum),
        )
        .unwrap();
        let e = f.add_input(0.0, 1.0, 1.0).unwrap();
        let s = f
            .add_input_set(e, Mf::triangle(0.0, 1.0, 1.0).unwrap())
            .unwrap();
        let u = f.add_output(0.0, 4.0, 1.0, 0.0).unwrap();
        let a = f
            .add_output_set(u, Mf::trapezoid(0.0, 0.0, 1.0, 2.0).unwrap())
            .unwrap();
        let b = f
            .add_output_set(u, Mf::trapezoid(1.0, 3.0, 4.0, 4.0).unwrap())
            .unwrap();
        for t in [a, a, b] {
            f.add_rule(
                Rule::new(Connective::And, 1.0)
                    .unwrap()
                    .when(e, s)
                    .unwrap()
                    .then(u, t)
                    .unwrap(),
            )
            .unwrap();
        }
        // grid 0..4: a -> 1 1 0 0 0 cut .8 twice -> 1 1 0 0 0 (capped);
        // b -> 0 0 .5 1 1 cut .8 -> 0 0 .5 .8 .8. Max 1 at x = 0, 1 -> mom .5
        close(f.eval(&[0.8]).first(), 0.5);
        // with max aggregation the plateau is .8 everywhere a or b reach it.
        let mut g = f.clone();
        g.ops.aggregation = Aggregation::Max;
        // .8 .8 .5 .8 .8 -> mean of 0, 1, 3, 4 = 2
        close(g.eval(&[0.8]).first(), 2.0);
    }

    #[test]
    fn sugeno_weighted_average_by_hand() {
        let mut f = Fis::new(Kind::Sugeno, Operators::sugeno()).unwrap();
        let e = f.add_input(-1.0, 1.0, 2.0).unwrap();
        let n = f
            .add_input_set(e, Mf::triangle(-1.0, -1.0, 1.0).unwrap())
            .unwrap();
        let p = f
            .add_input_set(e, Mf::triangle(-1.0, 1.0, 1.0).unwrap())
            .unwrap();
        let u = f.add_output(-1.0, 1.0, 10.0, 0.0).unwrap();
        let lo = f.add_output_set(u, Mf::constant(-1.0).unwrap()).unwrap();
        let hi = f.add_output_set(u, Mf::constant(0.5).unwrap()).unwrap();
        f.add_rule(
            Rule::new(Connective::And, 1.0)
                .unwrap()
                .when(e, n)
                .unwrap()
                .then(u, lo)
                .unwrap(),
        )
        .unwrap();
        f.add_rule(
            Rule::new(Connective::And, 0.5)
                .unwrap()
                .when(e, p)
                .unwrap()
                .then(u, hi)
                .unwrap(),
        )
        .unwrap();
        // x = 0.25·2 = 0.5: μ_N = .25, μ_P = .75·.5 = .375
        // (.25·(−1) + .375·.5) / .625 = −.0625/.625 = −.1, × gain 10 = −1
        let mut firing = FisFiring::new();
        close(f.evaluate(&[0.25], &mut firing).first(), -1.0);
        assert_eq!(firing.as_slice(), &[(0, 0.25), (1, 0.375)]);
        // clamped: 3·2 = 6 -> 1: only P fires, output .5·10
        close(f.eval(&[3.0]).first(), 5.0);
        close(f.eval(&[f64::INFINITY]).first(), 5.0);
        // [MarquesFuzzyAdaptive] eq. (10): shift the consequent of the rules that fired.
        for &(r, _) in firing.as_slice() {
            f.shift_rule_output(r, u, 0.1).unwrap();
        }
        // (.25·(−.9) + .375·.6) / .625 = 0
        close(f.evaluate(&[0.25], &mut firing).first(), 0.0);
        close(f.rule_output_centre(0, u).unwrap(), -0.9);
        f.set_rule_offset(0, u, 0.0).unwrap();
        f.set_rule_offset(1, u, 0.0).unwrap();
        f.shift_output_set(u, lo, 0.1).unwrap();
        close(f.rule_output_centre(0, u).unwrap(), -0.9);
        close(f.rule_output_centre(1, u).unwrap(), 0.5);
    }

    /// Sugeno's sums formed as the rules fire equal those over the firing record to the
    /// bit: random systems (2 inputs, 2 outputs, every and/or, negated antecedents, rules
    /// without a consequent on an output, weights, rule offsets), random inputs.
    #[test]
    fn sugeno_fused_sums_equal_the_firing_record_s() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for case in 0..200 {
            let mut ops = Operators::sugeno();
            ops.and = if case % 2 == 0 {
                AndOp::Min
            } else {
                AndOp::Product
            };
            ops.or = if case % 4 < 2 {
                OrOp::Max
            } else {
                OrOp::ProbSum
            };
            let mut f = Fis::new(Kind::Sugeno, ops).unwrap();
            for _ in 0..2 {
                let i = f.add_input(-1.0, 1.0, 1.0 + next()).unwrap();
                for k in 0..4 {
                    let m = -1.0 + 2.0 * k as f64 / 3.0;
                    let mf = if k % 2 == 0 {
                        Mf::gaussian(m, 0.2 + 0.3 * next()).unwrap()
                    } else {
                        Mf::triangle(m - 0.7, m, m + 0.7).unwrap()
                    };
                    f.add_input_set(i, mf).unwrap();
                }
            }
            for o in 0..2 {
                let u = f
                    .add_output(-1.0, 1.0, 0.5 + next(), 0.25 * o as f64)
                    .unwrap();
                for _ in 0..3 {
                    f.add_output_set(u, Mf::constant(2.0 * next() - 1.0).unwrap())
                        .unwrap();
                }
            }
            for r in 0..16usize {
                let conn = if next() < 0.3 {
                    Connective::Or
                } else {
                    Connective::And
                };
                let mut rule = Rule::new(conn, 0.2 + 0.8 * next()).unwrap();
                rule = if r % 5 == 0 {
                    rule.when_not(0, r % 4).unwrap()
                } else {
                    rule.when(0, r % 4).unwrap()
                };
                if r % 3 != 0 {
                    rule = rule.when(1, (r / 4) % 4).unwrap();
                }
                rule = rule.then(0, r % 3).unwrap();
                if r % 4 != 1 {
                    rule = rule.then(1, (r + 1) % 3).unwrap();
                }
                let r = f.add_rule(rule).unwrap();
                if r % 2 == 0 {
                    f.shift_rule_output(r, 1, 0.1 * next()).unwrap();
                }
            }
            let mut firing = FisFiring::new();
            for _ in 0..20 {
                let x = [2.4 * next() - 1.2, 2.4 * next() - 1.2];
                let y = f.evaluate(&x, &mut firing);
                for o in 0..2 {
                    let var = f.output(o).unwrap();
                    let expect = f
                        .weighted_average(o, var, &firing)
                        .map_or(var.default, |v| v * var.gain);
                    assert_eq!(y.get(o).to_bits(), expect.to_bits(), "case {case}");
                }
            }
        }
    }

    #[test]
    fn mamdani_rule_shift_moves_the_output() {
        let tri = Mf::triangle(0.0, 2.0, 4.0).unwrap();
        let mut f = one_rule(
            ops(Defuzzifier::Mom, Implication::Product, Aggregation::Max),
            tri,
        );
        close(f.eval(&[1.0]).first(), 2.0);
        f.shift_rule_output(0, 0, 1.0).unwrap();
        close(f.eval(&[1.0]).first(), 3.0);
        f.set_rule_offset(0, 0, 0.0).unwrap();
        f.shift_output_set(0, 0, -1.0).unwrap();
        close(f.eval(&[1.0]).first(), 1.0);
    }

    #[test]
    fn nan_and_nothing_fired_give_the_default() {
        let tri = Mf::triangle(0.0, 2.0, 4.0).unwrap();
        let f = one_rule(
            Operators {
                resolution: 5,
                ..Operators::mamdani()
            },
            tri,
        );
        let mut firing = FisFiring::new();
        assert_eq!(f.evaluate(&[f64::NAN], &mut firing).first(), -7.0);
        assert!(firing.as_slice().is_empty());
        // x = 0: the input set is 0, nothing fires
        assert_eq!(f.evaluate(&[0.0], &mut firing).first(), -7.0);
        assert!(firing.as_slice().is_empty());
        // too few inputs
        assert_eq!(f.eval(&[]).first(), -7.0);
        // NaN × gain 0 = NaN too
        let mut g = f.clone();
        if let Some(v) = g.inputs[0].as_mut() {
            v.gain = 0.0;
        }
        assert_eq!(g.eval(&[f64::INFINITY]).first(), -7.0);
    }

    #[test]
    fn connectives_and_negation() {
        let mut f = Fis::new(Kind::Sugeno, Operators::sugeno()).unwrap();
        let a = f.add_input(0.0, 1.0, 1.0).unwrap();
        let b = f.add_input(0.0, 1.0, 1.0).unwrap();
        let sa = f
            .add_input_set(a, Mf::triangle(0.0, 1.0, 1.0).unwrap())
            .unwrap();
        let sb = f
            .add_input_set(b, Mf::triangle(0.0, 1.0, 1.0).unwrap())
            .unwrap();
        let u = f.add_output(0.0, 1.0, 1.0, 0.0).unwrap();
        let z = f.add_output_set(u, Mf::constant(1.0).unwrap()).unwrap();
        let r = Rule::new(Connective::Or, 1.0).unwrap();
        f.add_rule(
            r.when(a, sa)
                .unwrap()
                .when_not(b, sb)
                .unwrap()
                .then(u, z)
                .unwrap(),
        )
        .unwrap();
        let r = Rule::new(Connective::And, 1.0).unwrap();
        f.add_rule(
            r.when(a, sa)
                .unwrap()
                .when(b, sb)
                .unwrap()
                .then(u, z)
                .unwrap(),
        )
        .unwrap();
        let mut firing = FisFiring::new();
        f.evaluate(&[0.5, 0.8], &mut firing);
        // or = probsum(.5, 1 − .8) = .5 + .2 − .1 = .6; and = product .4
        let s = firing.as_slice();
        assert_eq!(s.len(), 2);
        close(s[0].1, 0.6);
        close(s[1].1, 0.4);
        f.ops.and = AndOp::Min;
        f.ops.or = OrOp::Max;
        f.evaluate(&[0.5, 0.8], &mut firing);
        let s = firing.as_slice();
        close(s[0].1, 0.5);
        close(s[1].1, 0.5);
    }

    #[test]
    fn construction_errors() {
        assert_eq!(
            Fis::<f64>::new(Kind::Sugeno, Operators::mamdani()).err(),
            Some(FuzzyError::WrongDefuzzifier)
        );
        assert_eq!(
            Fis::<f64>::new(
                Kind::Mamdani,
                Operators {
                    resolution: 1,
                    ..Operators::mamdani()
                }
            )
            .err(),
            Some(FuzzyError::Resolution)
        );
        let mut f = Fis::<f64>::new(Kind::Mamdani, Operators::mamdani()).unwrap();
        assert_eq!(f.add_input(1.0, 1.0, 1.0), Err(FuzzyError::EmptyRange));
        assert_eq!(f.add_input(1.0, -1.0, 1.0), Err(FuzzyError::EmptyRange));
        assert_eq!(f.add_input(f64::NAN, 1.0, 1.0), Err(FuzzyError::EmptyRange));
        let e = f.add_input(-1.0, 1.0, 1.0).unwrap();
        for k in 0..11 {
            f.add_input_set(e, Mf::gaussian(k as f64 / 10.0, 0.1).unwrap())
                .unwrap();
        }
        assert_eq!(
            f.add_input_set(e, Mf::gaussian(0.0, 0.1).unwrap()),
            Err(FuzzyError::Capacity {
                what: "sets",
                capacity: 11
            })
        );
        assert_eq!(
            f.add_input_set(e, Mf::constant(0.0).unwrap()),
            Err(FuzzyError::WrongSetKind(MfKind::Constant))
        );
        let u = f.add_output(-1.0, 1.0, 1.0, 0.0).unwrap();
        assert_eq!(
            f.add_output_set(u, Mf::constant(0.0).unwrap()),
            Err(FuzzyError::WrongSetKind(MfKind::Constant))
        );
        let z = f
            .add_output_set(u, Mf::triangle(-1.0, 0.0, 1.0).unwrap())
            .unwrap();
        let r = Rule::new(Connective::And, 1.0).unwrap();
        assert_eq!(
            f.add_rule(r.when(e, 11).unwrap().then(u, z).unwrap()),
            Err(FuzzyError::NoSuchSet(11))
        );
        assert_eq!(
            f.add_rule(r.when(1, 0).unwrap().then(u, z).unwrap()),
            Err(FuzzyError::NoSuchInput(1))
        );
        assert_eq!(
            f.add_rule(r.when(e, 0).unwrap()),
            Err(FuzzyError::EmptyRule)
        );
        assert_eq!(r.when(4, 0).err(), Some(FuzzyError::NoSuchInput(4)));
        assert!(Rule::<f64, 4, 2>::new(Connective::And, 1.5).is_err());
        assert!(Rule::<f64, 4, 2>::new(Connective::And, -0.1).is_err());
        let mut g = Fis::<f64>::new(Kind::Sugeno, Operators::sugeno()).unwrap();
        let u = g.add_output(-1.0, 1.0, 1.0, 0.0).unwrap();
        assert_eq!(
            g.add_output_set(u, Mf::triangle(-1.0, 0.0, 1.0).unwrap()),
            Err(FuzzyError::WrongSetKind(MfKind::Triangle))
        );
        for _ in 0..2 {
            let _ = g.add_output(-1.0, 1.0, 1.0, 0.0);
        }
        assert_eq!(
            g.add_output(-1.0, 1.0, 1.0, 0.0),
            Err(FuzzyError::Capacity {
                what: "outputs",
                capacity: 2
            })
        );
    }

    /// The grid loop skips the points outside the active sets' supports:
    /// bit for bit the full-grid sum (every skipped term is an exact 0).
    #[test]
    fn support_skipping_is_bit_identical_to_the_full_grid() {
        let tri = |a, b, c| Mf::triangle(a, b, c).unwrap();
        let third = 1.0 / 3.0;
        let sets = [
            tri(-1.0, -1.0, -2.0 * third),
            tri(-1.0, -2.0 * third, -third),
            tri(-2.0 * third, -third, 0.0),
            tri(-third, 0.0, third),
            Mf::trapezoid(0.0, third, 0.4, 2.0 * third).unwrap(),
            tri(third, 2.0 * third, 1.0),
            tri(2.0 * third, 1.0, 1.0),
        ];
        for (imp, agg) in [
            (Implication::Min, Aggregation::Max),
            (Implication::Product, Aggregation::Max),
            (Implication::Product, Aggregation::Sum),
        ] {
            let o = Operators {
                implication: imp,
                aggregation: agg,
                resolution: 101,
                ..Operators::mamdani()
            };
            let mut f = Fis::new(Kind::Mamdani, o).unwrap();
            let e = f.add_input(-1.0, 1.0, 1.0).unwrap();
            let u = f.add_output(-1.0, 1.0, 1.0, 0.0).unwrap();
            for &mf in &sets {
                let s = f.add_input_set(e, mf).unwrap();
                let t = f.add_output_set(u, mf).unwrap();
                let r = Rule::new(Connective::And, 1.0).unwrap();
                f.add_rule(r.when(e, s).unwrap().then(u, t).unwrap())
                    .unwrap();
            }
            let mut firing = FisFiring::new();
            for k in 0..=200 {
                let x = -1.0 + k as f64 / 100.0;
                let got = f.evaluate(&[x], &mut firing).first();
                // the full grid, as before the skipping
                let (mut num, mut den) = (0.0f64, 0.0f64);
                let step = 2.0 / 100.0;
                for i in 0..101 {
                    let xi = if i == 100 { 1.0 } else { i as f64 * step - 1.0 };
                    let mut y = 0.0f64;
                    for &(r, w) in firing.as_slice() {
                        let m = sets[r].membership(xi);
                        let v = match imp {
                            Implication::Min => min(w, m),
                            Implication::Product => w * m,
                        };
                        y = match agg {
                            Aggregation::Max => max(y, v),
                            Aggregation::Sum => y + v,
                        };
                    }
                    if agg == Aggregation::Sum {
                        y = min(y, 1.0);
                    }
                    num += xi * y;
                    den += y;
                }
                let want = if den > 0.0 { num / den } else { 0.0 };
                assert_eq!(got.to_bits(), want.to_bits(), "{imp:?} {agg:?} x = {x}");
            }
        }
    }

    #[test]
    fn works_in_f32() {
        let mut f = FuzzySystem::<f32, 1, 1, 3, 3>::new(Kind::Sugeno, Operators::sugeno()).unwrap();
        let e = f.add_input(-1.0, 1.0, 1.0).unwrap();
        let n = f
            .add_input_set(e, Mf::gaussian(-1.0, 0.5).unwrap())
            .unwrap();
        let p = f.add_input_set(e, Mf::gaussian(1.0, 0.5).unwrap()).unwrap();
        let u = f.add_output(-1.0, 1.0, 1.0, 0.0).unwrap();
        let lo = f.add_output_set(u, Mf::constant(-1.0).unwrap()).unwrap();
        let hi = f.add_output_set(u, Mf::constant(1.0).unwrap()).unwrap();
        f.add_rule(
            Rule::new(Connective::And, 1.0)
                .unwrap()
                .when(e, n)
                .unwrap()
                .then(u, lo)
                .unwrap(),
        )
        .unwrap();
        f.add_rule(
            Rule::new(Connective::And, 1.0)
                .unwrap()
                .when(e, p)
                .unwrap()
                .then(u, hi)
                .unwrap(),
        )
        .unwrap();
        assert!(f.eval(&[0.0]).first().abs() < 1e-6);
        assert!(f.eval(&[1.0]).first() > 0.9);
    }
}
