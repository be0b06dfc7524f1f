//! The fuzzy system: variables, rules, operators and the evaluation.

use super::mf::{Mf, MfKind};
use super::FuzzyError;
use crate::error::{check, ParamError};
use crate::real::{is_finite, Real};

mod mamdani;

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
    terms: [Terms<T, NI, NO>; NR],
    n_rules: usize,
    /// Whether any rule negates an antecedent (the evaluation then fills the
    /// table of `1 − μ`).
    negates: bool,
}

/// [`Terms::list`]'s entry for an input a rule does not name.
const ANY: u32 = u32::MAX;

/// What the evaluation's rule loop reads of a rule, packed in one place so
/// that the loop touches nothing else: derived from the [`Rule`] (kept as
/// the public record) when it is added, and its consequents' centres again
/// whenever an offset or an output set changes.
#[derive(Debug, Clone, Copy)]
struct Terms<T, const NI: usize, const NO: usize> {
    /// Input `i`'s antecedent: its place in the flattened membership table,
    /// `input · NS + set`, plus `NI · NS` if negated (the table's second half
    /// holds `1 − μ`); [`ANY`] past the table where the input takes no part,
    /// which reads as the connective's neutral element (1 for `and`, 0 for
    /// `or`, each exact: `1·μ = min(1, μ) = μ`, `0 + μ − 0·μ = max(0, μ) = μ`
    /// for every μ in [0, 1]), so every rule combines the same number of terms.
    list: [u32; NI],
    connective: Connective,
    weight: T,
    /// Sugeno: whether the rule has a consequent on each output, and its
    /// centre plus the rule's offset (`z_r`, the same sum the evaluation
    /// formed before, formed once).
    has: [bool; NO],
    z: [T; NO],
}

impl<T: Real, const NI: usize, const NO: usize> Terms<T, NI, NO> {
    fn empty() -> Self {
        Self {
            list: [ANY; NI],
            connective: Connective::And,
            weight: T::zero(),
            has: [false; NO],
            z: [T::zero(); NO],
        }
    }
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
            terms: [Terms::empty(); NR],
            n_rules: 0,
            negates: false,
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
            connective: rule.connective,
            weight: rule.weight,
            ..Terms::empty()
        };
        let flat = |i: usize, s: u8| (i * NS + usize::from(s)) as u32;
        let mut negates = false;
        for ((i, a), slot) in rule
            .antecedents
            .iter()
            .enumerate()
            .zip(terms.list.iter_mut())
        {
            *slot = match *a {
                Antecedent::Any => ANY,
                Antecedent::Is(s) => flat(i, s),
                Antecedent::IsNot(s) => {
                    negates = true;
                    flat(i, s) + (NI * NS) as u32
                }
            };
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
        self.negates |= negates;
        self.refresh_centres(r);
        Ok(r)
    }

    /// Recomputes rule `r`'s consequent centres `z_r` in its [`Terms`] (after
    /// the rule, one of its offsets or an output set changed).
    fn refresh_centres(&mut self, r: usize) {
        let Some(Some(rule)) = self.rules.get(r) else {
            return;
        };
        let Some(t) = self.terms.get_mut(r) else {
            return;
        };
        let each = t.has.iter_mut().zip(t.z.iter_mut()).zip(
            rule.consequents
                .iter()
                .zip(rule.offsets.iter())
                .zip(self.outputs.iter()),
        );
        for ((has, z), ((cons, &off), var)) in each {
            let centre = cons.and_then(|s| Some(var.as_ref()?.set(usize::from(s))?.centre()));
            *has = centre.is_some();
            *z = centre.map_or_else(T::zero, |c| c + off);
        }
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
            }
            _ => return Err(FuzzyError::NoSuchSet(s)),
        }
        for r in 0..self.n_rules {
            let names =
                |rule: &Rule<T, NI, NO>| rule.consequents.get(o) == Some(&u8::try_from(s).ok());
            if self.rule(r).is_some_and(names) {
                self.refresh_centres(r);
            }
        }
        Ok(())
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
        self.refresh_centres(r);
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
        self.refresh_centres(r);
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
        // The second half of the table, `1 − μ`, for the negated antecedents.
        let mut table = [[[T::zero(); NS]; NI]; 2];
        let [mu, not_mu] = &mut table;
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

        // Rule strengths: antecedents combined by and/or, times the weight; for
        // Sugeno, each output's Σ w_r·z_r and Σ w_r, [MarquesFuzzyAdaptive] eq. (12) /
        // [LlamaPA10] eq. (7.3), accumulated as the rules fire, in rule order: the same
        // sums in the same order as over the firing record. The loop reads each rule's
        // packed `Terms` only and keeps the count of fired rules in a register.
        let sugeno = self.kind == Kind::Sugeno;
        let mut num = [T::zero(); NO];
        let mut den = [T::zero(); NO];
        let one = T::one();
        let zero = T::zero();
        let (and_product, or_probsum) =
            (self.ops.and == AndOp::Product, self.ops.or == OrOp::ProbSum);
        if self.negates {
            for (n, &m) in not_mu.as_flattened_mut().iter_mut().zip(mu.as_flattened()) {
                *n = one - m;
            }
        }
        let terms = self.terms.get(..self.n_rules).unwrap_or(&[]);
        let flat = table.as_flattened().as_flattened();
        let n_in = self.n_inputs;
        // the loop compiled for the usual input counts, so that its inner
        // loop has a fixed length (the same operations in the same order)
        let ctx = RuleLoop {
            flat,
            and_product,
            or_probsum,
            sugeno,
        };
        firing.len = match n_in {
            1 => ctx.run::<1, NI, NO, NR>(terms, firing, &mut num, &mut den),
            2 => ctx.run::<2, NI, NO, NR>(terms, firing, &mut num, &mut den),
            3 => ctx.run::<3, NI, NO, NR>(terms, firing, &mut num, &mut den),
            4 => ctx.run::<4, NI, NO, NR>(terms, firing, &mut num, &mut den),
            _ => ctx.run_n(n_in, terms, firing, &mut num, &mut den),
        };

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
}

/// The rule loop of [`FuzzySystem::evaluate`]: each rule's strength from
/// the membership table, recorded when positive, and (Sugeno) added to each
/// output's `Σ w_r·z_r` and `Σ w_r`. Returns how many rules fired.
struct RuleLoop<'a, T> {
    flat: &'a [T],
    and_product: bool,
    or_probsum: bool,
    sugeno: bool,
}

impl<T: Real> RuleLoop<'_, T> {
    /// The loop for systems of `K` inputs (`K ≤ NI`).
    #[inline(always)]
    fn run<const K: usize, const NI: usize, const NO: usize, const NR: usize>(
        &self,
        terms: &[Terms<T, NI, NO>],
        firing: &mut Firing<T, NR>,
        num: &mut [T; NO],
        den: &mut [T; NO],
    ) -> usize {
        if K > NI {
            return self.run_n(K, terms, firing, num, den);
        }
        let mut fired = 0usize;
        for (r, t) in terms.iter().enumerate() {
            // always `Some` (K ≤ NI)
            let used = t.list.first_chunk::<K>().map_or(&[][..], |u| &u[..]);
            self.rule(r, t, used, firing, &mut fired, num, den);
        }
        fired
    }

    /// The loop for any number of inputs.
    #[inline(never)]
    fn run_n<const NI: usize, const NO: usize, const NR: usize>(
        &self,
        n_in: usize,
        terms: &[Terms<T, NI, NO>],
        firing: &mut Firing<T, NR>,
        num: &mut [T; NO],
        den: &mut [T; NO],
    ) -> usize {
        let mut fired = 0usize;
        for (r, t) in terms.iter().enumerate() {
            let used = t.list.get(..n_in).unwrap_or(&[]);
            self.rule(r, t, used, firing, &mut fired, num, den);
        }
        fired
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn rule<const NI: usize, const NO: usize, const NR: usize>(
        &self,
        r: usize,
        t: &Terms<T, NI, NO>,
        used: &[u32],
        firing: &mut Firing<T, NR>,
        fired: &mut usize,
        num: &mut [T; NO],
        den: &mut [T; NO],
    ) {
        let (one, zero) = (T::one(), T::zero());
        // `acc` starts at the neutral element, which an input without
        // antecedent (index `ANY`, past the table) also reads as
        let neutral = if t.connective == Connective::And {
            one
        } else {
            zero
        };
        let value = |&k: &u32| self.flat.get(k as usize).copied().unwrap_or(neutral);
        let mut acc = neutral;
        match (t.connective, self.and_product, self.or_probsum) {
            (Connective::And, false, _) => used.iter().for_each(|u| acc = min(acc, value(u))),
            (Connective::And, true, _) => used.iter().for_each(|u| acc *= value(u)),
            (Connective::Or, _, false) => used.iter().for_each(|u| acc = max(acc, value(u))),
            (Connective::Or, _, true) => used.iter().for_each(|u| {
                let m = value(u);
                acc = acc + m - acc * m;
            }),
        }
        let w = acc * t.weight;
        if w > zero {
            if let Some(slot) = firing.entries.get_mut(*fired) {
                *slot = (r, w);
                *fired += 1;
            }
            if self.sugeno {
                let each = num
                    .iter_mut()
                    .zip(den.iter_mut())
                    .zip(t.has.iter().zip(&t.z));
                for ((nu, de), (&has, &z)) in each {
                    if has {
                        *nu += w * z;
                        *de += w;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
