//! Impedance control with a self-organising fuzzy corrector of the
//! environment location, [MarquesFuzzyAdaptive] section 3.
//!
//! The impedance inner loop (eqs (4)-(7), the same loop as ICFT's, see
//! [`ImpedanceLoop`]) is given the target position along the constrained
//! axis
//!
//! ```text
//! x_t = x̂_e + f_d·(k̂_e + k_d)/(k̂_e·k_d) + d                       (9) + correction
//! ```
//!
//! where `x̂_e`, `k̂_e` are the controller's estimates of the wall location and
//! stiffness (the [`AdaptiveReference`]) and `d` is the correction of the
//! self-organising fuzzy controller (after Layne & Passino's FMRLC), whose
//! inputs are the force error `e_f = f_d − f_n` and its difference
//! `Δe_f(k) = e_f(k) − e_f(k−1)`:
//!
//! ```text
//! a_l(k) = μ_i(g_e·e_f)·μ_j(g_Δ·Δe_f)                     product inference (12), Gaussian sets (13)
//! d(k)   = g_d·Σ a_l·C_l / Σ a_l                            centre average (12), direct controller (Table 1)
//! δ(k)   = g_δ·FIM(g_e'·e_f, g_Δ'·Δe_f)                     fuzzy inverse model (Table 2)
//! C_l(k) = C_l(k−1) + δ(k)   for the rules with a_l(k−1) > 0  (10)
//! ```
//!
//! Both fuzzy systems have their input sets equidistant over `[-1, 1]`
//! (inputs scaled and clamped to it), Gaussian, with neighbours crossing at
//! membership 0.5 (the widths are lost with the paper's figures); the
//! consequent centres `C_l` of the direct controller are normalised (the
//! output gain `g_d` makes them metres), and so is `δ`.
//!
//! The learned centres are the [`State`](Controller::State)
//! ([`CorrectorState`]): a reset (`init`) restores the initial rule base, and
//! the gains can change without forgetting what was learned.
//!
//! With Gaussian sets every rule fires a little, so eq. (10) taken literally
//! (`a_l > 0`) shifts every centre by the same `δ`: the learning integrates
//! the inverse model's output. [`FuzzyCorrector::new`]'s `learn_threshold`
//! shifts only the rules whose normalised activation `a_l/Σa` exceeds it.

use crate::controller::{Controller, Output, TaskReference};
use crate::error::{check, ParamError};
use crate::law::icft::{ImpedanceInternals, ImpedanceLoop};
use crate::linalg::Elem;
use crate::model::Manipulator;
use crate::plant::Measurement;
use crate::real::{c, is_finite, Real};
use crate::record::{Record, Visitor};

/// Sets per input of the direct fuzzy controller (Table 1: N, ZE, P).
pub const DIRECT_SETS: usize = 3;
/// Sets per input of the fuzzy inverse model (Table 2: NB, NS, ZE, PS, PB).
pub const INVERSE_SETS: usize = 5;
/// Rules of the direct fuzzy controller.
pub const DIRECT_RULES: usize = DIRECT_SETS * DIRECT_SETS;

/// [MarquesFuzzyAdaptive] Table 1, the direct controller's initial rule base
/// as normalised consequent centres (NB = −1, NM = −0.5, ZE = 0, PM = 0.5,
/// PB = 1); rows `e_f` (N, ZE, P), columns `Δe_f` (N, ZE, P). The OCR's "2B"
/// in row P is read ZE, which the table's symmetry asks for.
pub const TABLE_1: [[f64; DIRECT_SETS]; DIRECT_SETS] =
    [[-1.0, -0.5, 0.0], [-0.5, 0.0, 0.5], [0.0, 0.5, 1.0]];

/// [MarquesFuzzyAdaptive] Table 2, the fuzzy inverse model (NB = −1, NS =
/// −0.5, ZE = 0, PS = 0.5, PB = 1); rows `e_f`, columns `Δe_f`, both NB..PB.
pub const TABLE_2: [[f64; INVERSE_SETS]; INVERSE_SETS] = [
    [-1.0, -1.0, -1.0, -0.5, 0.0],
    [-1.0, -0.5, -0.5, 0.0, 0.5],
    [-0.5, 0.0, 0.0, 0.0, 0.5],
    [-0.5, 0.0, 0.5, 1.0, 1.0],
    [0.0, 0.5, 1.0, 1.0, 1.0],
];

/// What the corrector does: [MarquesFuzzyAdaptive] section 4's situations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Correction {
    /// No correction, `d = 0` (situation i: eq. (9) alone).
    Off,
    /// The direct fuzzy controller with its initial centres, not adapted (situation ii).
    Fixed,
    /// The direct controller adapted by the inverse model, eq. (10) (situations iii, iv).
    Adaptive,
}

/// The scaling factors of one fuzzy system: its two inputs (the force error
/// and its difference, 1/N) and its output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scaling<T: Real> {
    /// Factor on `e_f`, 1/N.
    pub e: T,
    /// Factor on `Δe_f`, 1/N.
    pub de: T,
    /// Output factor (m for the direct controller, normalised centre units
    /// per step for the inverse model).
    pub out: T,
}

/// A two-input grid of Gaussian sets with centres `−1..1` and product
/// inference: the antecedents of both fuzzy systems.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Grid<const S: usize>;

impl<const S: usize> Grid<S> {
    /// Memberships of the `S` sets at `x` (clamped to `[-1, 1]`).
    fn memberships<T: Real>(x: T) -> [T; S] {
        let x = x.max(-T::one()).min(T::one());
        let h = c::<T>(2.0) / c::<T>((S - 1) as f64);
        // σ such that neighbours cross at 0.5: h/2 = σ·sqrt(2·ln 2), 2·sqrt(2·ln 2) = 2.35482…
        let sigma = h / c::<T>(2.354_820_045_030_949_3);
        let mut mu = [T::zero(); S];
        for (i, m) in mu.iter_mut().enumerate() {
            let centre = -T::one() + h * c::<T>(i as f64);
            let z = (x - centre) / sigma;
            // [MarquesFuzzyAdaptive] eq. (13), Gaussian set
            *m = (-(z * z) / c::<T>(2.0)).exp();
        }
        mu
    }

    /// Centre-average output of eq. (12) for the centres `y[i][j]`, with the
    /// normalised activations `a[i][j] = a_l/Σa` written to `act`.
    fn evaluate<T: Real>(x1: T, x2: T, y: &[[T; S]; S], act: &mut [[T; S]; S]) -> T {
        let m1 = Self::memberships(x1);
        let m2 = Self::memberships(x2);
        let mut num = T::zero();
        let mut den = T::zero();
        for (&m1i, (act_row, y_row)) in m1.iter().zip(act.iter_mut().zip(y.iter())) {
            for ((&m2j, out), &yij) in m2.iter().zip(act_row.iter_mut()).zip(y_row.iter()) {
                // product inference, singleton fuzzifier
                let a = m1i * m2j;
                *out = a;
                num += a * yij;
                den += a;
            }
        }
        // den > 0: the product of two Gaussians on [-1, 1] never vanishes
        for row in act.iter_mut() {
            for a in row.iter_mut() {
                *a /= den;
            }
        }
        num / den
    }
}

/// Parameters of the self-organising fuzzy corrector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuzzyCorrector<T: Real> {
    mode: Correction,
    direct: Scaling<T>,
    inverse: Scaling<T>,
    initial: [[T; DIRECT_SETS]; DIRECT_SETS],
    inverse_table: [[T; INVERSE_SETS]; INVERSE_SETS],
    learn_threshold: T,
}

/// The corrector's state: the learned consequent centres and what the
/// next shift needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CorrectorState<T: Real> {
    /// Consequent centres `C_l` of the direct controller, normalised; rows
    /// `e_f`, columns `Δe_f`.
    pub centres: [[T; DIRECT_SETS]; DIRECT_SETS],
    /// Normalised activations `a_l/Σa` of the last step: the rules eq. (10) shifts.
    pub activation: [[T; DIRECT_SETS]; DIRECT_SETS],
    /// `e_f` of the last step, N.
    pub e_prev: T,
    /// A step has been taken (`e_prev` and `activation` are valid).
    pub started: bool,
}

/// One step of the corrector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Correcting<T: Real> {
    /// The correction `d` of the location estimate, m.
    pub d: T,
    /// The inverse model's output `δ` this step (normalised; 0 when not adapting).
    pub delta: T,
    /// `Δe_f`, N.
    pub de: T,
}

impl<T: Real> FuzzyCorrector<T> {
    /// `mode`; the scaling factors of the direct controller (`direct`, its
    /// output factor `> 0`, m) and of the inverse model (`inverse`, output
    /// factor `>= 0`, the learning rate); the direct controller's initial
    /// centres `initial` (Table 1, [`TABLE_1`], or zeros: situation iv) and
    /// the inverse model's table (Table 2, [`TABLE_2`]), normalised, finite;
    /// `learn_threshold` in `[0, 1)` (0 is eq. (10) as printed). Input factors
    /// must be finite and non-zero (their sign is the user's).
    pub fn new(
        mode: Correction,
        direct: Scaling<T>,
        inverse: Scaling<T>,
        initial: [[T; DIRECT_SETS]; DIRECT_SETS],
        inverse_table: [[T; INVERSE_SETS]; INVERSE_SETS],
        learn_threshold: T,
    ) -> Result<Self, ParamError> {
        nonzero(direct.e, "g_e")?;
        nonzero(direct.de, "g_de")?;
        check::positive(direct.out, "g_d")?;
        nonzero(inverse.e, "g_e_inverse")?;
        nonzero(inverse.de, "g_de_inverse")?;
        check::non_negative(inverse.out, "g_delta")?;
        for (i, v) in initial.iter().flatten().enumerate() {
            check::finite(*v, "initial").map_err(|e| e.at(i))?;
        }
        for (i, v) in inverse_table.iter().flatten().enumerate() {
            check::finite(*v, "inverse_table").map_err(|e| e.at(i))?;
        }
        check::non_negative(learn_threshold, "learn_threshold")?;
        if !(learn_threshold < T::one()) {
            return Err(ParamError::out_of_range("learn_threshold").got(learn_threshold));
        }
        Ok(Self {
            mode,
            direct,
            inverse,
            initial,
            inverse_table,
            learn_threshold,
        })
    }

    /// What the corrector does.
    pub fn mode(&self) -> Correction {
        self.mode
    }

    /// The largest slope of the inverse model along its `e` input,
    /// normalised output per normalised input, over a grid of `[-1, 1]²`.
    pub fn inverse_slope(&self) -> T {
        const K: usize = 81;
        let mut act = [[T::zero(); INVERSE_SETS]; INVERSE_SETS];
        let h = c::<T>(2.0 / (K - 1) as f64);
        let mut worst = T::zero();
        for j in 0..K {
            let de = -T::one() + h * c::<T>(j as f64);
            let mut last =
                Grid::<INVERSE_SETS>::evaluate(-T::one(), de, &self.inverse_table, &mut act);
            for i in 1..K {
                let e = -T::one() + h * c::<T>(i as f64);
                let y = Grid::<INVERSE_SETS>::evaluate(e, de, &self.inverse_table, &mut act);
                worst = worst.max((y - last).abs() / h);
                last = y;
            }
        }
        worst
    }

    /// The learning rate above which the adaptation diverges on any contact
    /// stiffer than `k_eff` (N/m): `g_δ < 2/(g_d·|g_e'|·s·k_eff)`, `s` the
    /// [`inverse_slope`](Self::inverse_slope). With every rule shifted,
    /// eq. (10) moves `d` by `g_d·δ` each step, an integrator of the force
    /// error of gain `g_d·g_δ·|g_e'|·s` per step; against a wall that
    /// answered at once (`f_n = k_eff·(x_t − x_e)`) it converges only below
    /// a loop gain of 2. The impedance's own lag makes the real bound lower:
    /// the bound is necessary, not sufficient.
    pub fn learning_rate_bound(&self, k_eff: T) -> T {
        c::<T>(2.0) / (self.direct.out * self.inverse.e.abs() * self.inverse_slope() * k_eff)
    }

    /// The state a reset restores: the initial centres.
    pub fn init(&self) -> CorrectorState<T> {
        CorrectorState {
            centres: self.initial,
            activation: [[T::zero(); DIRECT_SETS]; DIRECT_SETS],
            e_prev: T::zero(),
            started: false,
        }
    }

    /// One step for the force error `e` (finite), N.
    pub fn step(&self, s: &mut CorrectorState<T>, e: T) -> Correcting<T> {
        let de = if s.started { e - s.e_prev } else { T::zero() };
        let mut delta = T::zero();
        if self.mode == Correction::Adaptive && s.started {
            let mut scratch = [[T::zero(); INVERSE_SETS]; INVERSE_SETS];
            // the fuzzy inverse model (Table 2), eq. (12)
            delta = self.inverse.out
                * Grid::<INVERSE_SETS>::evaluate(
                    self.inverse.e * e,
                    self.inverse.de * de,
                    &self.inverse_table,
                    &mut scratch,
                );
            // [MarquesFuzzyAdaptive] eq. (10): C_l(t) = C_l(t − T) + δ for the rules on one step before
            for (row, arow) in s.centres.iter_mut().zip(s.activation.iter()) {
                for (cl, a) in row.iter_mut().zip(arow.iter()) {
                    if *a > self.learn_threshold {
                        *cl += delta;
                    }
                }
            }
        }
        let y = Grid::<DIRECT_SETS>::evaluate(
            self.direct.e * e,
            self.direct.de * de,
            &s.centres,
            &mut s.activation,
        );
        s.e_prev = e;
        s.started = true;
        let d = match self.mode {
            Correction::Off => T::zero(),
            Correction::Fixed | Correction::Adaptive => self.direct.out * y,
        };
        Correcting { d, delta, de }
    }
}

fn nonzero<T: Real>(x: T, name: &'static str) -> Result<T, ParamError> {
    check::finite(x, name)?;
    if x == T::zero() {
        return Err(ParamError::out_of_range(name).got(x));
    }
    Ok(x)
}

/// What the law reads each period: the task reference and the estimates of
/// the wall that eq. (9) uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveReference<T: Real, const N: usize> {
    /// Desired force and motion.
    pub task: TaskReference<T, N>,
    /// Estimated wall location `x̂_e` along the force axis, m.
    pub x_e: T,
    /// Estimated wall stiffness `k̂_e`, N/m (`> 0`).
    pub k_e: T,
}

/// Parameters of impedance control with the fuzzy adaptive corrector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuzzyAdaptive<T: Real, const N: usize, R> {
    inner: ImpedanceLoop<T, N>,
    corrector: FuzzyCorrector<T>,
    /// The controller's model of the robot.
    pub model: R,
}

impl<T: Real, const N: usize, R> FuzzyAdaptive<T, N, R> {
    /// The inner loop and the corrector; refuses a learning rate `g_δ` at or
    /// above [`FuzzyCorrector::learning_rate_bound`] for the stiffest contact
    /// the impedance can make (`k_eff < k_d` of the force axis), as
    /// `ParamError::out_of_range("g_delta")`.
    pub fn new(
        inner: ImpedanceLoop<T, N>,
        corrector: FuzzyCorrector<T>,
        model: R,
    ) -> Result<Self, ParamError> {
        if corrector.mode == Correction::Adaptive {
            let k_d = inner.impedance().k_d().at(inner.force_axis());
            if k_d > T::zero() && !(corrector.inverse.out < corrector.learning_rate_bound(k_d)) {
                return Err(ParamError::out_of_range("g_delta").got(corrector.inverse.out));
            }
        }
        Ok(Self {
            inner,
            corrector,
            model,
        })
    }

    /// The impedance inner loop.
    pub fn inner(&self) -> &ImpedanceLoop<T, N> {
        &self.inner
    }

    /// The corrector.
    pub fn corrector(&self) -> &FuzzyCorrector<T> {
        &self.corrector
    }
}

/// State between periods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuzzyAdaptiveState<T: Real> {
    /// The corrector's learned centres and memory.
    pub corrector: CorrectorState<T>,
    /// The last target position `x_t` on the force axis, m.
    pub x_t: T,
}

/// What the law reports each period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuzzyAdaptiveInternals<T: Real, const N: usize> {
    /// Force error `e_f = f_d − f_n`, N.
    pub force_error: T,
    /// Its difference `Δe_f`, N.
    pub force_error_difference: T,
    /// The correction `d`, m.
    pub d: T,
    /// The inverse model's shift `δ` (normalised).
    pub delta: T,
    /// The direct controller's consequent centres after this step
    /// (normalised, row-major: `e_f` rows N, ZE, P; `Δe_f` columns).
    pub centres: [T; DIRECT_RULES],
    /// The inner loop's figures (`x_v` is the target position `x_t`).
    pub inner: ImpedanceInternals<T, N>,
}

impl<T: Real, const N: usize> Record<T> for FuzzyAdaptiveInternals<T, N> {
    fn visit(&self, v: &mut dyn Visitor<T>) {
        v.real(
            "force_error",
            "force error e_f = f_d − f_n, N",
            self.force_error,
        );
        v.real(
            "force_error_difference",
            "Δe_f = e_f(k) − e_f(k−1), N",
            self.force_error_difference,
        );
        v.real("d", "correction d of the wall location estimate, m", self.d);
        v.real(
            "delta",
            "fuzzy inverse model output δ of eq. (10), normalised",
            self.delta,
        );
        v.reals(
            "centres",
            "direct controller consequent centres C_l, normalised (rows e_f N, ZE, P)",
            &self.centres,
        );
        self.inner.visit(v);
    }
}

impl<T: Real, const N: usize, R: Manipulator<T, N>> Controller<T, N> for FuzzyAdaptive<T, N, R> {
    type State = FuzzyAdaptiveState<T>;
    type Reference = AdaptiveReference<T, N>;
    type Internals = FuzzyAdaptiveInternals<T, N>;

    /// The initial rule base; `x_t` where the tool is.
    fn init(&self, meas: &Measurement<T, N>) -> Self::State {
        let x = if meas.q.iter().all(|v| is_finite(*v)) {
            self.model.position(&meas.q).at(self.inner.force_axis())
        } else {
            T::zero()
        };
        FuzzyAdaptiveState {
            corrector: self.corrector.init(),
            x_t: x,
        }
    }

    fn update(
        &self,
        state: &mut Self::State,
        meas: &Measurement<T, N>,
        r: &AdaptiveReference<T, N>,
    ) -> Output<T, N, Self::Internals> {
        let model = &self.model;
        let axis = self.inner.force_axis();
        let f_e = model.task_force(&meas.q, &meas.wrench);
        let f_n = f_e.at(axis);
        let k_d = self.inner.impedance().k_d().at(axis);
        let valid = is_finite(f_n)
            && is_finite(r.task.f_d)
            && is_finite(r.x_e)
            && is_finite(r.k_e)
            && r.k_e > T::zero()
            && k_d > T::zero();
        let mut corr = Correcting {
            d: T::zero(),
            delta: T::zero(),
            de: T::zero(),
        };
        let e = r.task.f_d - f_n;
        if valid {
            corr = self.corrector.step(&mut state.corrector, e);
            // [MarquesFuzzyAdaptive] eq. (9) with the estimates, plus the fuzzy correction d
            let x_t = r.x_e + r.task.f_d * (r.k_e + k_d) / (r.k_e * k_d) + corr.d;
            if is_finite(x_t) {
                state.x_t = x_t;
            }
        }
        let kinematics = (model.position(&meas.q), model.jacobian(&meas.q));
        let out = self.inner.update_held(
            model,
            meas,
            &f_e,
            kinematics,
            r.task.x_d,
            r.task.xd_d,
            state.x_t,
        );
        let mut inner = out.internals(state.x_t);
        inner.invalid_input |= !valid;
        let mut centres = [T::zero(); DIRECT_RULES];
        for (dst, src) in centres
            .iter_mut()
            .zip(state.corrector.centres.iter().flatten())
        {
            *dst = *src;
        }
        Output {
            command: out.command(),
            internals: FuzzyAdaptiveInternals {
                force_error: if valid { e } else { T::zero() },
                force_error_difference: corr.de,
                d: corr.d,
                delta: corr.delta,
                centres,
                inner,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::impedance::Impedance;
    use crate::model::Planar2Link;
    use crate::plant::{Command, Wrench};
    use nalgebra::{Vector2, Vector3};

    fn table1() -> [[f64; 3]; 3] {
        TABLE_1
    }

    fn corrector(mode: Correction, initial: [[f64; 3]; 3]) -> FuzzyCorrector<f64> {
        FuzzyCorrector::new(
            mode,
            Scaling {
                e: 4.0,
                de: 1.0,
                out: 0.012,
            },
            Scaling {
                e: 4.0,
                de: 1.0,
                out: 0.05,
            },
            initial,
            TABLE_2,
            0.0,
        )
        .unwrap()
    }

    fn gauss(x: f64, c: f64, s: f64) -> f64 {
        (-(x - c) * (x - c) / (2.0 * s * s)).exp()
    }

    #[test]
    fn the_direct_controller_by_hand() {
        let k = corrector(Correction::Fixed, table1());
        let mut s = k.init();
        // e = 0.125 N: normalised 0.5, Δe = 0 on the first step
        let out = k.step(&mut s, 0.125);
        let sig = 0.5 / (2.0f64 * core::f64::consts::LN_2).sqrt();
        let me = [
            gauss(0.5, -1.0, sig),
            gauss(0.5, 0.0, sig),
            gauss(0.5, 1.0, sig),
        ];
        let md = [gauss(0.0, -1.0, sig), 1.0, gauss(0.0, 1.0, sig)];
        assert!((me[1] - 0.5).abs() < 1e-12 && (me[2] - 0.5).abs() < 1e-12);
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..3 {
            for j in 0..3 {
                num += me[i] * md[j] * TABLE_1[i][j];
                den += me[i] * md[j];
            }
        }
        assert!((out.d - 0.012 * num / den).abs() < 1e-15, "{}", out.d);
        assert_eq!(out.delta, 0.0);
        // activations are normalised
        let sum: f64 = s.activation.iter().flatten().sum();
        assert!((sum - 1.0).abs() < 1e-12);
    }

    #[test]
    fn eq10_shifts_the_rules_on_one_step_before() {
        // step 1: e = 0.25 N (normalised 1), Δe = 0: the activations are recorded
        let k = corrector(Correction::Adaptive, [[0.0; 3]; 3]);
        let mut s = k.init();
        let first = k.step(&mut s, 0.25);
        assert_eq!(first.d, 0.0); // all-zero centres: no correction yet
        assert_eq!(first.delta, 0.0); // no shift on the first step
        let before = s.activation;
        // step 2: e = 0.25 again, Δe = 0: the inverse model at (1, 0) is exactly PB·1
        // up to the tails of the other sets; by hand:
        let sig = 0.25 / (2.0f64 * core::f64::consts::LN_2).sqrt();
        let cs = [-1.0, -0.5, 0.0, 0.5, 1.0];
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..5 {
            for j in 0..5 {
                let a = gauss(1.0, cs[i], sig) * gauss(0.0, cs[j], sig);
                num += a * TABLE_2[i][j];
                den += a;
            }
        }
        let delta = 0.05 * num / den;
        let second = k.step(&mut s, 0.25);
        assert!((second.delta - delta).abs() < 1e-15);
        assert!(delta > 0.04 && delta < 0.05, "{delta}");
        // every rule was on (Gaussian sets): every centre moved by δ, eq. (10)
        for row in s.centres {
            for cl in row {
                assert!((cl - delta).abs() < 1e-15);
            }
        }
        // so the correction is g_d·δ
        assert!((second.d - 0.012 * delta).abs() < 1e-15);
        assert!(before.iter().flatten().all(|a| *a > 0.0));

        // with a threshold only the strongly active rules move: at e_n = 1,
        // Δe_n = 0 only the rule (P, ZE) holds more than 30 % of the activation
        let k = FuzzyCorrector::new(
            Correction::Adaptive,
            Scaling {
                e: 4.0,
                de: 1.0,
                out: 0.012,
            },
            Scaling {
                e: 4.0,
                de: 1.0,
                out: 0.05,
            },
            [[0.0; 3]; 3],
            TABLE_2,
            0.3,
        )
        .unwrap();
        let mut s = k.init();
        k.step(&mut s, 0.25);
        k.step(&mut s, 0.25);
        for (i, row) in s.centres.iter().enumerate() {
            for (j, cl) in row.iter().enumerate() {
                if (i, j) == (2, 1) {
                    assert!((cl - delta).abs() < 1e-15);
                } else {
                    assert_eq!(*cl, 0.0);
                }
            }
        }
        // a reset restores the initial centres
        s = k.init();
        assert_eq!(s.centres, [[0.0; 3]; 3]);
    }

    #[test]
    fn off_and_fixed_do_not_learn() {
        for mode in [Correction::Off, Correction::Fixed] {
            let k = corrector(mode, table1());
            let mut s = k.init();
            for _ in 0..10 {
                let out = k.step(&mut s, 1.0);
                assert_eq!(out.delta, 0.0);
                if mode == Correction::Off {
                    assert_eq!(out.d, 0.0);
                }
            }
            assert_eq!(s.centres, TABLE_1);
        }
    }

    fn law(
        mode: Correction,
        g_delta: f64,
    ) -> Result<FuzzyAdaptive<f64, 2, Planar2Link<f64>>, ParamError> {
        let imp = Impedance::critically_damped(Vector2::new(2.5, 2.5), Vector2::new(250.0, 2500.0))
            .unwrap();
        let inner = ImpedanceLoop::new(
            imp,
            0,
            Vector2::new(5000.0, 5000.0),
            Vector2::new(500.0, 500.0),
            1e-3,
        )
        .unwrap();
        let k = FuzzyCorrector::new(
            mode,
            Scaling {
                e: 4.0,
                de: 1.0,
                out: 0.012,
            },
            Scaling {
                e: 4.0,
                de: 1.0,
                out: g_delta,
            },
            TABLE_1,
            TABLE_2,
            0.0,
        )?;
        FuzzyAdaptive::new(inner, k, Planar2Link::puma_560_links_2_3())
    }

    #[test]
    fn eq9_target_and_the_inner_loop() {
        let c = law(Correction::Off, 0.05).unwrap();
        let arm = c.model;
        let q = arm
            .inverse_kinematics(&Vector2::new(0.433, -0.3), true)
            .unwrap();
        let meas = Measurement {
            time: 0.0,
            q,
            qd: Vector2::zeros(),
            wrench: Wrench::from_force(Vector3::new(10.0, 0.0, 0.0)),
        };
        let mut s = c.init(&meas);
        let r = AdaptiveReference {
            task: TaskReference {
                f_d: 10.0,
                x_d: Vector2::new(0.0, -0.3),
                xd_d: Vector2::zeros(),
            },
            x_e: 0.432,
            k_e: 10000.0,
        };
        let out = c.update(&mut s, &meas, &r);
        // eq. (9): 0.432 + 10·(10000 + 250)/(10000·250) = 0.473
        assert!((s.x_t - 0.473).abs() < 1e-12, "{}", s.x_t);
        assert!((out.internals.inner.x_v - 0.473).abs() < 1e-12);
        assert_eq!(out.internals.d, 0.0);
        assert!(matches!(out.command, Command::Torque(_)));
    }

    #[test]
    fn a_learning_rate_too_large_is_refused_with_its_bound() {
        let ok = law(Correction::Adaptive, 0.05).unwrap();
        let bound = ok.corrector().learning_rate_bound(250.0);
        // the paper's 0.05 lies below the bound
        assert!(bound > 0.05 && bound < 1.0, "{bound}");
        assert_eq!(
            law(Correction::Adaptive, bound * 1.01).unwrap_err(),
            ParamError::out_of_range("g_delta").got(bound * 1.01)
        );
        // without adaptation the rate does not matter
        assert!(law(Correction::Fixed, 10.0).is_ok());
        // and a zero input factor is refused
        assert!(FuzzyCorrector::new(
            Correction::Fixed,
            Scaling {
                e: 0.0,
                de: 1.0,
                out: 0.012
            },
            Scaling {
                e: 4.0,
                de: 1.0,
                out: 0.05
            },
            TABLE_1,
            TABLE_2,
            0.0
        )
        .is_err());
    }

    #[test]
    fn a_bad_measurement_keeps_the_rule_base() {
        let c = law(Correction::Adaptive, 0.05).unwrap();
        let q = Vector2::new(-0.5, 1.0);
        let mut meas = Measurement {
            time: 0.0,
            q,
            qd: Vector2::zeros(),
            wrench: Wrench::zero(),
        };
        let mut s = c.init(&meas);
        meas.wrench.force.x = f64::NAN;
        let r = AdaptiveReference {
            task: TaskReference {
                f_d: 10.0,
                x_d: Vector2::zeros(),
                xd_d: Vector2::zeros(),
            },
            x_e: 0.432,
            k_e: 10000.0,
        };
        let out = c.update(&mut s, &meas, &r);
        assert!(out.internals.inner.invalid_input);
        assert_eq!(s.corrector.centres, TABLE_1);
        assert!(!s.corrector.started);
        let Command::Torque(tau) = out.command else {
            panic!()
        };
        assert!(tau.iter().all(|t| t.is_finite()));
    }
}
