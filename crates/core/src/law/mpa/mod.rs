//! Model predictive force control with branch-and-bound and the fuzzy
//! scaling machine, [BaptistaPredictive] section 4.
//!
//! Each control period the [`ForceMpa`] controller
//!
//! 1. measures `x`, `ẋ` and `f_n` along the constrained direction;
//! 2. computes the model-plant mismatch `e_m = f_n − f_m` (eq. 18), with
//!    `f_m` the environment model of eq. (3) at the measured state, low-pass
//!    filters it to `e_mf` and corrects the reference,
//!    `f_dc(k+i) = f_d(k+i) − e_mf(k)` (eq. 19, the IMC structure);
//! 3. asks the fuzzy scaling machine for `γ(k) = 1 − min(μ_e, μ_Δe)`
//!    (eqs 24-28) from the predicted error `e(k+H_p)` of the warm start and
//!    its change, or `γ = 1` during a reference transition;
//! 4. scales the alternatives `Ω_k = γ·Ω*_k` (eqs 23-24) and solves eq. (20)
//!    by branch-and-bound ([`BranchAndBound`]);
//! 5. applies the first increment, `x_v(k) = x_v(k−1) + Δ*_1`, through the
//!    impedance inner loop of eqs (7), (14)-(16).
//!
//! Everything is in fixed arrays sized by the const generics `H` (horizon
//! capacity) and `M` (alternatives capacity); nothing allocates.

mod bnb;
mod model;

pub use bnb::{cost, predict, BranchAndBound, Input, LowerBound, Problem, Solution, Stats, Status};
pub use model::{ForceModel, Interval, ModelContact};

use nalgebra::SVector;

use crate::controller::{Controller, Output};
use crate::error::{check, ParamError};
use crate::filter::{LowPass1, LowPass1State};
use crate::fuzzy::Mf;
use crate::law::icft::{ImpedanceInternals, ImpedanceLoop, LoopOutput};
use crate::linalg::Elem;
use crate::model::Manipulator;
use crate::plant::Measurement;
use crate::real::{c, is_finite, Real};
use crate::record::{Record, Visitor};

/// The fuzzy scaling machine's criteria, [BaptistaPredictive] eqs (27)-(28):
/// `γ = 1 − min(μ_e(e(k+H_p)), μ_Δe(Δe(k)))`, `μ_e` "small predicted error",
/// `μ_Δe` "small change in error" (membership functions of the fuzzy engine,
/// combined with its `min` t-norm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuzzyScalingMachine<T: Real> {
    /// "small predicted error", over N.
    pub small_error: Mf<T>,
    /// "small change in error", over N per period.
    pub small_change: Mf<T>,
}

impl<T: Real> FuzzyScalingMachine<T> {
    /// `γ(k)` of eq. (28), in `[0, 1]`; 1 when an input is not finite.
    #[inline]
    pub fn gamma(&self, e: T, de: T) -> T {
        if !(is_finite(e) && is_finite(de)) {
            return T::one();
        }
        // [BaptistaPredictive], eq. (27): μ_γ = min(μ_e, μ_Δe); eq. (28): γ = 1 − μ_γ
        let mu = self
            .small_error
            .membership(e)
            .min(self.small_change.membership(de));
        (T::one() - mu).max(T::zero()).min(T::one())
    }
}

/// The set `Ω*_k` of unscaled increments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Alternatives<T: Real, const M: usize> {
    /// A fixed set, e.g. [BaptistaPredictive] eq. (30): `[−0.05, 0, 0.05]` m.
    Fixed {
        /// The increments (the first `n` are used), m.
        values: [T; M],
        /// How many.
        n: usize,
    },
    /// Eq. (23): `{0, λ_l·x_k⁺, λ_l·x_k⁻}` with `x_k^± = X^± − x_v(k−1)`, the
    /// domain `[X⁻, X⁺]` being the problem's input constraint.
    Domain {
        /// `λ_l ∈ (0, 1]` (the first `n`), giving `2n + 1` alternatives.
        lambdas: [T; M],
        /// How many.
        n: usize,
    },
}

impl<T: Real, const M: usize> Alternatives<T, M> {
    /// A fixed set from a slice (at most `M` values, all finite).
    pub fn fixed(values: &[T]) -> Result<Self, ParamError> {
        bnb::check_alternatives(values)?;
        if values.len() > M {
            return Err(ParamError::out_of_range("alternatives"));
        }
        let mut v = [T::zero(); M];
        for (d, &s) in v.iter_mut().zip(values) {
            *d = s;
        }
        Ok(Self::Fixed {
            values: v,
            n: values.len(),
        })
    }

    /// Eq. (23) from `λ_l` (each in `(0, 1]`, `2·len + 1 <= M`).
    pub fn domain(lambdas: &[T]) -> Result<Self, ParamError> {
        if lambdas.is_empty() || 2 * lambdas.len() + 1 > M {
            return Err(ParamError::out_of_range("lambdas"));
        }
        let mut v = [T::zero(); M];
        for (slot, &l) in v.iter_mut().zip(lambdas) {
            check::positive(l, "lambdas")?;
            if l > T::one() {
                return Err(ParamError::out_of_range("lambdas"));
            }
            *slot = l;
        }
        Ok(Self::Domain {
            lambdas: v,
            n: lambdas.len(),
        })
    }

    /// Writes `γ·Ω*_k` into `out`; returns the count.
    #[inline]
    pub fn scaled(&self, gamma: T, xv_prev: T, bounds: (T, T), out: &mut [T; M]) -> usize {
        match self {
            Alternatives::Fixed { values, n } => {
                for (o, v) in out.iter_mut().zip(values.iter().take(*n)) {
                    *o = gamma * *v;
                }
                (*n).min(M)
            }
            Alternatives::Domain { lambdas, n } => {
                // eq. (23): x_k⁺ = X⁺ − x_v(k−1), x_k⁻ = X⁻ − x_v(k−1)
                let up = bounds.1 - xv_prev;
                let down = bounds.0 - xv_prev;
                let mut k = 0;
                let mut put = |v: T| {
                    if let Some(o) = out.get_mut(k) {
                        *o = v;
                        k += 1;
                    }
                };
                put(T::zero());
                for &l in lambdas.iter().take(*n) {
                    put(gamma * l * up);
                    put(gamma * l * down);
                }
                k
            }
        }
    }
}

/// Parameters of the predictive force controller: `H` is the capacity of
/// the horizons, `M` of the alternatives; `R` the controller's model of the
/// robot (the inner loop's eq. 16 and its kinematics).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceMpa<T: Real, const N: usize, const H: usize, const M: usize, R> {
    /// The impedance inner loop (eqs 7, 14-16).
    pub inner: ImpedanceLoop<T, N>,
    /// The predictive problem: model, horizons, constraints, budget, bound.
    pub problem: Problem<T>,
    /// `Ω*_k`.
    pub alternatives: Alternatives<T, M>,
    /// The fuzzy scaling machine (`None`: `γ = 1` always).
    pub scaling: Option<FuzzyScalingMachine<T>>,
    /// The IMC filter on `e_m` (`None`: unfiltered).
    pub imc_filter: Option<LowPass1<T>>,
    /// Solve by exhaustive enumeration instead of branch-and-bound.
    pub exhaustive: bool,
    /// The controller's model of the robot.
    pub model: R,
}

/// What one MPA step reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpaFigures<T> {
    /// Scaling factor `γ(k)`.
    pub gamma: T,
    /// Model-plant mismatch `e_m(k)`, N.
    pub e_m: T,
    /// Its filtered value `e_mf(k)`, N.
    pub e_mf: T,
    /// Predicted error `e(k+H_p)` of the warm start, N.
    pub predicted_error: T,
    /// Cost of the chosen sequence, N².
    pub cost: T,
    /// The solver's figures.
    pub stats: Stats,
    /// How the solve ended.
    pub status: Status,
}

/// State of the predictive force controller.
#[derive(Debug, Clone)]
pub struct ForceMpaState<T: Real, const H: usize, const M: usize> {
    /// The virtual position `x_v(k)`, m.
    pub x_v: T,
    warm: [T; H],
    e_prev: Option<T>,
    imc: LowPass1State<T>,
    bnb: BranchAndBound<T, H, M>,
    /// The last step's figures.
    pub last: MpaFigures<T>,
}

impl<T: Real, const H: usize, const M: usize> ForceMpaState<T, H, M> {
    /// A fresh state with the virtual position at `x_v0` (m).
    pub fn new(x_v0: T) -> Self {
        Self {
            x_v: x_v0,
            warm: [T::zero(); H],
            e_prev: None,
            imc: LowPass1State::default(),
            bnb: BranchAndBound::new(),
            last: MpaFigures {
                gamma: T::one(),
                e_m: T::zero(),
                e_mf: T::zero(),
                predicted_error: T::zero(),
                cost: T::zero(),
                stats: Stats::default(),
                status: Status::Optimal,
            },
        }
    }
}

/// The references of one MPA step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpaReference<T: Real, const N: usize, const H: usize> {
    /// Desired force `f_d(k+1) … f_d(k+H_p)`, N.
    pub f_d: [T; H],
    /// Desired task position `x_d` (force-axis entry unused), m.
    pub x_d: SVector<T, N>,
    /// Desired task velocity, m/s.
    pub xd_d: SVector<T, N>,
    /// The force reference is in a transition: the scaling machine is off (`γ = 1`).
    pub transition: bool,
}

/// What the MPA reports each period: the inner loop's figures and the
/// predictive algorithm's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpaInternals<T: Real, const N: usize> {
    /// The impedance inner loop.
    pub inner: ImpedanceInternals<T, N>,
    /// The predictive algorithm.
    pub figures: MpaFigures<T>,
    /// The force reference was in a transition (scaling off).
    pub transition: bool,
}

impl<T: Real, const N: usize> Record<T> for MpaInternals<T, N> {
    fn visit(&self, v: &mut dyn Visitor<T>) {
        self.inner.visit(v);
        let f = &self.figures;
        v.real("gamma", "scaling factor γ of eq. (28)", f.gamma);
        v.real("e_m", "model-plant mismatch e_m of eq. (18), N", f.e_m);
        v.real("e_mf", "filtered mismatch e_mf of eq. (19), N", f.e_mf);
        v.real(
            "predicted_error",
            "predicted error e(k+H_p) of the warm start, eq. (25), N",
            f.predicted_error,
        );
        v.real("cost", "cost of the chosen sequence, eq. (20), N²", f.cost);
        v.count(
            "nodes",
            "branch-and-bound nodes visited",
            u64::from(f.stats.nodes),
        );
        v.count(
            "leaves",
            "complete sequences evaluated",
            u64::from(f.stats.leaves),
        );
        v.count(
            "pruned",
            "nodes pruned by the lower bound",
            u64::from(f.stats.pruned),
        );
        v.count(
            "infeasible",
            "nodes discarded by a constraint",
            u64::from(f.stats.infeasible),
        );
        v.label(
            "status",
            "how the solve ended",
            f.status.name(),
            Status::NAMES,
        );
        v.flag(
            "transition",
            "the force reference is in a transition: γ = 1",
            self.transition,
        );
    }
}

impl<T: Real, const N: usize, const H: usize, const M: usize, R: Manipulator<T, N>> Controller<T, N>
    for ForceMpa<T, N, H, M, R>
{
    type State = ForceMpaState<T, H, M>;
    type Reference = MpaReference<T, N, H>;
    type Internals = MpaInternals<T, N>;

    /// `x_v` starts at the prediction model's surface location `x_e`.
    fn init(&self, _: &Measurement<T, N>) -> Self::State {
        ForceMpaState::new(self.problem.model().x_e())
    }

    fn update(
        &self,
        state: &mut Self::State,
        meas: &Measurement<T, N>,
        r: &Self::Reference,
    ) -> Output<T, N, MpaInternals<T, N>> {
        let out = self.step(state, meas, r);
        Output {
            command: out.command(),
            internals: MpaInternals {
                inner: out.internals(state.x_v),
                figures: state.last,
                transition: r.transition,
            },
        }
    }
}

impl<T: Real, const N: usize, const H: usize, const M: usize, R: Manipulator<T, N>>
    ForceMpa<T, N, H, M, R>
{
    /// One control period (see the module docs), with every figure of the inner loop.
    pub fn step(
        &self,
        state: &mut ForceMpaState<T, H, M>,
        meas: &Measurement<T, N>,
        r: &MpaReference<T, N, H>,
    ) -> LoopOutput<T, N> {
        let model = &self.model;
        let axis = self.inner.force_axis();
        let p = &self.problem;
        let h_p = p.horizon().min(H);
        let h_c = p.control_horizon().min(h_p);
        let q_ok = meas.q.iter().chain(meas.qd.iter()).all(|v| is_finite(*v));
        let f_e = model.task_force(&meas.q, &meas.wrench);
        let f_n = f_e.get(axis).copied().unwrap_or_else(T::zero);
        // the inner loop's kinematics, computed once for both
        let kinematics = (model.position(&meas.q), model.jacobian(&meas.q));
        if q_ok && is_finite(f_n) {
            let x = kinematics.0.at(axis);
            let xdot = (kinematics.1 * meas.qd).at(axis);
            // [BaptistaPredictive] eq. (18): e_m = f_n − f_m, f_m the model at the measured state
            let e_m = f_n - p.model().force(x, xdot);
            let e_mf = match &self.imc_filter {
                Some(f) => f.update(&mut state.imc, e_m),
                None => e_m,
            };
            // [BaptistaPredictive] eq. (19): f_dc = f_d − e_mf
            let mut f_dc = [T::zero(); H];
            for (o, fd) in f_dc.iter_mut().zip(r.f_d.iter()) {
                *o = *fd - e_mf;
            }
            // [BaptistaPredictive] eq. (25): predicted error of the warm start at k + H_p
            let mut pred = [T::zero(); H];
            let n = predict(
                p,
                x,
                xdot,
                state.x_v,
                state.warm.get(..h_c).unwrap_or(&[]),
                &mut pred,
            );
            let last = |i: usize| i.checked_sub(1);
            let e_pred = match (
                last(h_p).and_then(|i| f_dc.get(i)),
                last(n.max(1)).and_then(|i| pred.get(i)),
            ) {
                (Some(a), Some(b)) => *a - *b,
                _ => T::zero(),
            };
            // [BaptistaPredictive] eq. (26): change of the predicted error
            let de = state.e_prev.map_or(T::zero(), |prev| e_pred - prev);
            state.e_prev = Some(e_pred);
            let gamma = match (&self.scaling, r.transition) {
                (Some(s), false) => s.gamma(e_pred, de),
                _ => T::one(),
            };
            // [BaptistaPredictive] eqs (23)-(24): Ω_k = γ·Ω*_k
            let mut alts = [T::zero(); M];
            let n_alt = self
                .alternatives
                .scaled(gamma, state.x_v, p.xv_bounds(), &mut alts);
            let input = Input {
                x,
                xdot,
                xv_prev: state.x_v,
                f_ref: f_dc.get(..h_p).unwrap_or(&[]),
                alternatives: alts.get(..n_alt).unwrap_or(&[]),
                warm_start: Some(state.warm.get(..h_c).unwrap_or(&[])),
            };
            let sol = if self.exhaustive {
                state.bnb.solve_exhaustive(p, &input)
            } else {
                state.bnb.solve(p, &input)
            };
            match sol.status {
                Status::Optimal | Status::BudgetExhausted => {
                    state.x_v += sol.sequence[0];
                    // the warm start of the next period: shifted, 0 appended
                    for (i, out) in state.warm.iter_mut().enumerate() {
                        *out = if i + 1 < h_c {
                            sol.sequence.at(i + 1)
                        } else {
                            T::zero()
                        };
                    }
                }
                // hold x_v (inside the constraint) when nothing is feasible
                Status::Infeasible | Status::InvalidInput => {
                    let (lo, hi) = p.xv_bounds();
                    state.x_v = state.x_v.max(lo).min(hi);
                    state.warm = [T::zero(); H];
                }
            }
            state.last = MpaFigures {
                gamma,
                e_m,
                e_mf,
                predicted_error: e_pred,
                cost: sol.cost,
                stats: sol.stats,
                status: sol.status,
            };
        } else {
            // no solve this period: say so, rather than repeat the last figures
            let nan = c::<T>(f64::NAN);
            state.last = MpaFigures {
                gamma: T::one(),
                e_m: nan,
                e_mf: nan,
                predicted_error: nan,
                cost: nan,
                stats: Stats::default(),
                status: Status::InvalidInput,
            };
        }
        // [BaptistaPredictive]: ẋ_v = 0 in the prediction model and the inner loop
        self.inner
            .update_held(model, meas, &f_e, kinematics, r.x_d, r.xd_d, state.x_v)
    }
}

#[cfg(test)]
mod tests;
