//! Hybrid force/position control in joint space (Raibert-Craig, in Zhang &
//! Paul's joint-space form) with the fuzzy supervisor of the force gain,
//! [LlamaPA10] sections 7.3-7.4, eqs (7.18)-(7.27).
//!
//! One task axis `a` is force-controlled (the selection matrix `S` has a 1
//! there, `S̄ = I − S` has the others). Per control period, with `J` the
//! task Jacobian at the measured `q` and `f_s` the sensed task force (the
//! force the tool exerts, forcectl's convention):
//!
//! ```text
//! S_q  = J⁻¹·S·J,  S̄_q = J⁻¹·S̄·J                                        (7.19), (7.20)
//! f̃_s  = S·(f_sd − f_s)                                 the force error, filtered by S
//! f_c* = K_pf·Jᵀ·f̃_s + K_if·Jᵀ·∫f̃_s dt                                   (7.25)
//!        K_pf = K̂_pf(|f̃_sz|)·I with the fuzzy supervisor                 (7.26), (7.27)
//! τ_f  = S_q·f_c* − M(q)·S_q·K_vf·q̇                       active damping  (7.22)
//! q̈*   = q̈_d + K_v·(q̇_d − q̇) + K_p·(q_d − q)                             (7.24)
//! τ_p  = M(q)·S̄_q·[q̈* − M(q)⁻¹·(S_q·f_c* − Jᵀ·f_s)] + C(q, q̇)·q̇ + g(q)  (7.23), coupling of (7.18)
//! τ    = τ_f + τ_p                                                       (7.21)
//! ```
//!
//! Choices where the chapter is silent or its print is damaged:
//!
//! - The desired joint motion comes from the task reference by one Newton
//!   step of inverse kinematics from the measured pose, with the
//!   force-controlled coordinate taken where the robot is (Raibert-Craig:
//!   the position error along a force axis is set to zero, sec. 7.3):
//!   `q_d − q = J⁻¹·S̄·(x_d − x)`, `q̇_d − q̇ = J⁻¹·S̄·(ẋ_d − J·q̇)`,
//!   `q̈_d = J⁻¹·S̄·(ẍ_d − J̇·q̇)` with `ẍ_d` the difference of `ẋ_d` over one
//!   period. The chapter computes `q_d` by closed-form inverse kinematics
//!   (SYMORO+), which is not printed; near the reference both agree to
//!   first order.
//! - `f̃_s` is filtered by `S` before eq. (7.25) (eq. 7.14 has the selection
//!   matrix on both force terms; the OCR prints `S̄` on one): friction and
//!   the contact torques are not force-controlled.
//! - `S_q` acts on the torque vectors `f_c*` as printed in eqs (7.22),
//!   (7.23), or, with [`Projection::Dual`], its dual `S_qᵀ` (which
//!   projects torques as `S_q` projects joint velocities).
//! - The integral is a rectangle sum over the control period, without
//!   anti-windup (the chapter has none).
//! - The supervisor's Gaussians are the chapter's `exp(−((x − ρ)/σ)²)`
//!   (sec. 7.1.2.2), i.e. the engine's σ times √2; its σ of the first set is
//!   printed −6, which [`KpfSupervisor::new`] refuses: pass 6 (the formula
//!   squares σ, so the sign cannot matter) or another reading.
//!
//! The `[LlamaPA10]` key is defined in `docs/references.md`.

use nalgebra::SVector;

use crate::controller::{Controller, Output, TaskReference};
use crate::error::{check, ParamError};
use crate::fuzzy::{Connective, Firing, FuzzySystem, Kind, Mf, Operators, Rule};
use crate::linalg::Elem;
use crate::linalg::{solve, solve_damped};
use crate::model::Manipulator;
use crate::plant::{Command, Measurement};
use crate::real::{c, is_finite, Real};
use crate::record::{Record, Visitor};

/// Sets of the supervisor's input `|f̃_sz|`: FES, FEM, FEB.
pub const SETS: usize = 3;

/// The supervisor's fuzzy system: one input, one output, three sets, three rules.
pub type KpfSystem<T> = FuzzySystem<T, 1, 1, SETS, SETS>;

/// [LlamaPA10] sec. 7.5.1: the centres `ρ` of FES, FEM, FEB, N.
pub const CENTRES: [f64; SETS] = [0.5, 2.0, 4.0];
/// [LlamaPA10] sec. 7.5.1: the widths `σ` of FES, FEM, FEB in the chapter's
/// form `exp(−((x − ρ)/σ)²)`, N; printed {−6, 0.5, 3}: the sign of the
/// first is dropped (σ enters squared).
pub const WIDTHS: [f64; SETS] = [6.0, 0.5, 3.0];
/// [LlamaPA10] sec. 7.5.1: the singleton outputs `θ` = KpS, KpM, KpB.
pub const OUTPUTS: [f64; SETS] = [0.1, 0.15, 0.2];

/// The fuzzy supervisor of `K_pf`, [LlamaPA10] eqs (7.26)-(7.27): input
/// `x₁ = |f̃_sz|` (N) with an open-to-the-left Gaussian FES, a Gaussian FEM
/// and an open-to-the-right Gaussian FEB; singleton outputs KpS, KpM, KpB;
/// the rules FES → KpB, FEM → KpM, FEB → KpS; singleton fuzzification,
/// product inference, centre-average defuzzification.
#[derive(Debug, Clone)]
pub struct KpfSupervisor<T: Real> {
    fis: KpfSystem<T>,
    centres: [T; SETS],
    widths: [T; SETS],
    outputs: [T; SETS],
}

impl<T: Real> KpfSupervisor<T> {
    /// `centres` `ρ` (finite, N) and `widths` `σ` (`> 0`, N, the chapter's
    /// form `exp(−((x − ρ)/σ)²)`) of FES, FEM, FEB; `outputs` `θ` (finite)
    /// of KpS, KpM, KpB.
    pub fn new(
        centres: [T; SETS],
        widths: [T; SETS],
        outputs: [T; SETS],
    ) -> Result<Self, ParamError> {
        for (i, v) in centres.iter().enumerate() {
            check::finite(*v, "centres").map_err(|e| e.at(i))?;
        }
        for (i, v) in widths.iter().enumerate() {
            check::positive(*v, "widths").map_err(|e| e.at(i))?;
        }
        for (i, v) in outputs.iter().enumerate() {
            check::finite(*v, "outputs").map_err(|e| e.at(i))?;
        }
        let fis = Self::system(&centres, &widths, &outputs)
            .map_err(|_| ParamError::out_of_range("outputs"))?;
        Ok(Self {
            fis,
            centres,
            widths,
            outputs,
        })
    }

    /// The chapter's supervisor: [`CENTRES`], [`WIDTHS`], [`OUTPUTS`].
    pub fn llama_pa10() -> Self {
        let v = |a: [f64; SETS]| a.map(c::<T>);
        Self::new(v(CENTRES), v(WIDTHS), v(OUTPUTS))
            .unwrap_or_else(|_| unreachable!("the chapter's supervisor is valid"))
    }

    fn system(
        centres: &[T; SETS],
        widths: &[T; SETS],
        outputs: &[T; SETS],
    ) -> Result<KpfSystem<T>, crate::fuzzy::FuzzyError> {
        let mut f = KpfSystem::<T>::new(Kind::Sugeno, Operators::sugeno())?;
        // |f̃_sz| is clamped to the input range: far above every centre
        let hi = c::<T>(1.0e6);
        let x = f.add_input(T::zero(), hi, T::one())?;
        // the chapter's σ is the engine's σ·√2
        let s = |i: usize| widths.at(i) / c::<T>(core::f64::consts::SQRT_2);
        let fes = f.add_input_set(
            x,
            Mf::new(crate::fuzzy::MfKind::LeftGaussian, &[centres[0], s(0)])?,
        )?;
        let fem = f.add_input_set(x, Mf::gaussian(centres[1], s(1))?)?;
        let feb = f.add_input_set(
            x,
            Mf::new(crate::fuzzy::MfKind::RightGaussian, &[centres[2], s(2)])?,
        )?;
        let (mut lo, mut top) = (outputs[0], outputs[0]);
        for o in outputs {
            lo = lo.min(*o);
            top = top.max(*o);
        }
        // nothing fires only for a NaN input: then the smallest gain
        let k = f.add_output(lo - T::one(), top + T::one(), T::one(), lo)?;
        let kps = f.add_output_set(k, Mf::constant(outputs[0])?)?;
        let kpm = f.add_output_set(k, Mf::constant(outputs[1])?)?;
        let kpb = f.add_output_set(k, Mf::constant(outputs[2])?)?;
        // [LlamaPA10] sec. 7.5.1: FES → KpB, FEM → KpM, FEB → KpS
        for (set, out) in [(fes, kpb), (fem, kpm), (feb, kps)] {
            f.add_rule(
                Rule::new(Connective::And, T::one())?
                    .when(x, set)?
                    .then(k, out)?,
            )?;
        }
        Ok(f)
    }

    /// `K̂_pf(|f̃_sz|)`, [LlamaPA10] eq. (7.27), and the memberships of FES,
    /// FEM, FEB.
    pub fn gain(&self, abs_error: T) -> (T, [T; SETS]) {
        let mut firing = Firing::<T, SETS>::new();
        let k = self.fis.evaluate(&[abs_error], &mut firing).first();
        let mut mu = [T::zero(); SETS];
        if let Some(input) = self.fis.input(0) {
            for (m, set) in mu.iter_mut().zip(input.sets()) {
                *m = set.membership(abs_error);
            }
        }
        (k, mu)
    }

    /// The centres `ρ`, N.
    pub fn centres(&self) -> &[T; SETS] {
        &self.centres
    }

    /// The widths `σ` (the chapter's form), N.
    pub fn widths(&self) -> &[T; SETS] {
        &self.widths
    }

    /// The singleton outputs `θ` (KpS, KpM, KpB).
    pub fn outputs(&self) -> &[T; SETS] {
        &self.outputs
    }
}

/// Which projection takes the force command `f_c*` (a joint torque) into
/// the force subspace in eqs (7.22)-(7.23).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Projection {
    /// `S_q·f_c*` with `S_q = J⁻¹·S·J`, as printed.
    Printed,
    /// `S_qᵀ·f_c* = Jᵀ·S·J⁻ᵀ·f_c*`, the projection of torques dual to `S_q`'s
    /// of joint velocities: `S_qᵀ·f_c* = Jᵀ·S·(K_pf·f̃_s + K_if·∫f̃_s dt)` for
    /// scalar gains, a task force along the force axis. With `S_q`, the same
    /// command is scaled by `(J·M⁻¹·J⁻¹)_aa·(J·Jᵀ)_aa / (J·M⁻¹·Jᵀ)_aa`, a
    /// factor that changes with the pose (2.6-5.6 on the PA10 of
    /// `experiments/llama-pa10`).
    Dual,
}

/// How `K_pf` is set.
#[derive(Debug, Clone)]
pub enum ForceGain<T: Real, const N: usize> {
    /// Fixed diagonal gains, one per joint (section 7.3).
    Fixed(SVector<T, N>),
    /// `K̂_pf(|f̃_sz|)·I` from the fuzzy supervisor (section 7.4).
    Fuzzy(KpfSupervisor<T>),
}

/// Parameters of the hybrid controller.
#[derive(Debug, Clone)]
pub struct Hybrid<T: Real, const N: usize, R> {
    force_axis: usize,
    kp: SVector<T, N>,
    kv: SVector<T, N>,
    k_pf: ForceGain<T, N>,
    k_vf: SVector<T, N>,
    k_if: SVector<T, N>,
    coupling: bool,
    projection: Projection,
    period: T,
    singular_damping: T,
    /// The controller's model of the robot (`M`, `C`, `g`, kinematics).
    pub model: R,
}

/// The gains of [`Hybrid::new`], all joint-space diagonals.
#[derive(Debug, Clone)]
pub struct HybridGains<T: Real, const N: usize> {
    /// Position gains `K_p` (Table 7.3's `K_pp`), 1/s², `>= 0`.
    pub kp: SVector<T, N>,
    /// Velocity gains `K_v` (Table 7.3's `K_vp`), 1/s, `>= 0`.
    pub kv: SVector<T, N>,
    /// The force gain `K_pf` (`>= 0` when fixed).
    pub k_pf: ForceGain<T, N>,
    /// Active damping `K_vf` (Table 7.4), 1/s, `>= 0`.
    pub k_vf: SVector<T, N>,
    /// Integral force gain `K_if` (Table 7.4), 1/s, `>= 0`.
    pub k_if: SVector<T, N>,
}

impl<T: Real, const N: usize, R> Hybrid<T, N, R> {
    /// `force_axis < N`; the `gains`; `coupling`: the compensation term of
    /// eq. (7.18) in `τ_p` (the chapter's law has it); the `projection` of
    /// `f_c*` ([`Projection`]); the control `period`
    /// (`> 0`, s) of the integral and of `ẍ_d`; `singular_damping` (`> 0`)
    /// of the least-squares inverse used where `J` is singular.
    pub fn new(
        force_axis: usize,
        gains: HybridGains<T, N>,
        coupling: bool,
        projection: Projection,
        period: T,
        singular_damping: T,
        model: R,
    ) -> Result<Self, ParamError> {
        if force_axis >= N {
            return Err(ParamError::out_of_range("force_axis"));
        }
        check::each(&gains.kp, "kp", check::non_negative)?;
        check::each(&gains.kv, "kv", check::non_negative)?;
        if let ForceGain::Fixed(k) = &gains.k_pf {
            check::each(k, "k_pf", check::non_negative)?;
        }
        check::each(&gains.k_vf, "k_vf", check::non_negative)?;
        check::each(&gains.k_if, "k_if", check::non_negative)?;
        check::positive(period, "period")?;
        check::positive(singular_damping, "singular_damping")?;
        Ok(Self {
            force_axis,
            kp: gains.kp,
            kv: gains.kv,
            k_pf: gains.k_pf,
            k_vf: gains.k_vf,
            k_if: gains.k_if,
            coupling,
            projection,
            period,
            singular_damping,
            model,
        })
    }

    /// The force-controlled task axis.
    pub fn force_axis(&self) -> usize {
        self.force_axis
    }

    /// How `K_pf` is set.
    pub fn force_gain(&self) -> &ForceGain<T, N> {
        &self.k_pf
    }
}

/// State of the hybrid controller between periods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridState<T: Real, const N: usize> {
    /// `∫f̃_sz dt` on the force axis, N·s.
    pub integral: T,
    /// `ẋ_d` of the last period (for `ẍ_d`).
    pub xd_prev: SVector<T, N>,
    /// A period has run (`xd_prev` is valid).
    pub started: bool,
}

/// What the hybrid controller reports each period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridInternals<T: Real, const N: usize> {
    /// `f̃_sz = f_d − f_n` on the force axis, N.
    pub force_error: T,
    /// `∫f̃_sz dt`, N·s.
    pub integral: T,
    /// The diagonal of `K_pf` used this period.
    pub k_pf: SVector<T, N>,
    /// Memberships of FES, FEM, FEB at `|f̃_sz|` (zero with fixed gains).
    pub memberships: [T; SETS],
    /// The force-loop torque `τ_f` of eq. (7.22), N·m.
    pub tau_f: SVector<T, N>,
    /// The position-loop torque `τ_p` of eq. (7.23), N·m.
    pub tau_p: SVector<T, N>,
    /// The joint acceleration command `q̈*` of eq. (7.24), rad/s².
    pub qdd_star: SVector<T, N>,
    /// The Jacobian was singular (damped least squares used).
    pub singular: bool,
    /// The measurement held NaN or infinity (gravity compensation commanded).
    pub invalid_input: bool,
}

impl<T: Real, const N: usize> Record<T> for HybridInternals<T, N> {
    fn visit(&self, v: &mut dyn Visitor<T>) {
        v.real(
            "force_error",
            "force error f̃_sz = f_d − f_n on the force axis, N",
            self.force_error,
        );
        v.real(
            "integral",
            "integral of the force error of eq. (7.25), N·s",
            self.integral,
        );
        v.reals(
            "k_pf",
            "diagonal of the force gain K_pf used, eq. (7.25)/(7.26)",
            self.k_pf.as_slice(),
        );
        v.reals(
            "memberships",
            "memberships of FES, FEM, FEB at |f̃_sz| (zero with fixed gains)",
            &self.memberships,
        );
        v.reals(
            "tau_f",
            "force-loop torque τ_f of eq. (7.22), N·m",
            self.tau_f.as_slice(),
        );
        v.reals(
            "tau_p",
            "position-loop torque τ_p of eq. (7.23), N·m",
            self.tau_p.as_slice(),
        );
        v.reals(
            "qdd_star",
            "joint acceleration command q̈* of eq. (7.24), rad/s²",
            self.qdd_star.as_slice(),
        );
        v.flag(
            "singular",
            "the Jacobian was singular: damped least squares used",
            self.singular,
        );
        v.flag(
            "invalid_input",
            "the measurement held NaN or infinity: gravity compensation commanded",
            self.invalid_input,
        );
    }
}

impl<T: Real, const N: usize, R: Manipulator<T, N>> Controller<T, N> for Hybrid<T, N, R> {
    type State = HybridState<T, N>;
    type Reference = TaskReference<T, N>;
    type Internals = HybridInternals<T, N>;

    /// The integral starts at zero.
    fn init(&self, _: &Measurement<T, N>) -> Self::State {
        HybridState {
            integral: T::zero(),
            xd_prev: SVector::zeros(),
            started: false,
        }
    }

    fn update(
        &self,
        s: &mut Self::State,
        meas: &Measurement<T, N>,
        r: &TaskReference<T, N>,
    ) -> Output<T, N, Self::Internals> {
        let model = &self.model;
        let (q, qd) = (meas.q, meas.qd);
        let f_s = model.task_force(&q, &meas.wrench);
        let valid = q
            .iter()
            .chain(qd.iter())
            .chain(f_s.iter())
            .chain(r.x_d.iter())
            .chain(r.xd_d.iter())
            .all(|v| is_finite(*v))
            && is_finite(r.f_d);
        if !valid {
            let tau = if q.iter().all(|v| is_finite(*v)) {
                model.gravity(&q)
            } else {
                SVector::zeros()
            };
            return Output {
                command: Command::Torque(tau),
                internals: HybridInternals {
                    force_error: T::zero(),
                    integral: s.integral,
                    k_pf: SVector::zeros(),
                    memberships: [T::zero(); SETS],
                    tau_f: SVector::zeros(),
                    tau_p: tau,
                    qdd_star: SVector::zeros(),
                    singular: false,
                    invalid_input: true,
                },
            };
        }
        let a = self.force_axis;
        let dt = self.period;
        let x = model.position(&q);
        let j = model.jacobian(&q);
        let m = model.mass_matrix(&q);
        let lambda = self.singular_damping;

        // f̃_s = S(f_sd − f_s): the error on the force axis only
        let e = r.f_d - f_s.at(a);
        // [LlamaPA10] eq. (7.25): ∫f̃_s dt
        s.integral += e * dt;
        // [LlamaPA10] eqs (7.26)-(7.27): K̂_pf(|f̃_sz|)·I, or the fixed gains
        let (k_pf, memberships) = match &self.k_pf {
            ForceGain::Fixed(k) => (*k, [T::zero(); SETS]),
            ForceGain::Fuzzy(sup) => {
                let (k, mu) = sup.gain(e.abs());
                (SVector::repeat(k), mu)
            }
        };
        // Jᵀ·S·v = (row a of J)ᵀ·v_a
        let j_a: SVector<T, N> = j.row(a).transpose();
        // [LlamaPA10] eq. (7.25): f_c* = K_pf·Jᵀ·f̃_s + K_if·Jᵀ·∫f̃_s dt
        let f_c = k_pf.component_mul(&j_a) * e + self.k_if.component_mul(&j_a) * s.integral;
        // [LlamaPA10] eq. (7.19): S_q·v = J⁻¹·S·J·v = w·(J·v)_a with w = J⁻¹·e_a
        let mut e_a = SVector::<T, N>::zeros();
        e_a.put(a, T::one());
        let (w, sing_w) = solve_damped(&j, &e_a, lambda);
        let s_q = |v: &SVector<T, N>| w * j_a.dot(v);
        let sq_fc = match self.projection {
            Projection::Printed => s_q(&f_c),
            // S_qᵀ·v = Jᵀ·e_a·(J⁻ᵀ·v)_a = j_a·(w·v)
            Projection::Dual => j_a * w.dot(&f_c),
        };
        // [LlamaPA10] eq. (7.22): τ_f = S_q·f_c* − M·S_q·K_vf·q̇ (active damping)
        let tau_f = sq_fc - m * s_q(&self.k_vf.component_mul(&qd));

        // the desired joint motion: J⁻¹·S̄ of the task errors (module docs)
        let xd = j * qd;
        let xdd_d = if s.started {
            (r.xd_d - s.xd_prev) / dt
        } else {
            SVector::zeros()
        };
        s.xd_prev = r.xd_d;
        s.started = true;
        let mut e_x = r.x_d - x;
        let mut e_xd = r.xd_d - xd;
        let mut a_x = xdd_d - model.jdot_qdot(&q, &qd);
        e_x.put(a, T::zero());
        e_xd.put(a, T::zero());
        a_x.put(a, T::zero());
        let (q_err, s1) = solve_damped(&j, &e_x, lambda);
        let (qd_err, s2) = solve_damped(&j, &e_xd, lambda);
        let (qdd_d, s3) = solve_damped(&j, &a_x, lambda);
        // [LlamaPA10] eq. (7.24): q̈* = q̈_d + K_v·q̃̇ + K_p·q̃
        let qdd_star = qdd_d + self.kv.component_mul(&qd_err) + self.kp.component_mul(&q_err);
        // [LlamaPA10] eq. (7.18) in joint space: M⁻¹·(S_q·f_c* − Jᵀ·f_s), the coupling compensation
        let inner = if self.coupling {
            let load = sq_fc - j.transpose() * f_s;
            let tol = T::default_epsilon().sqrt();
            qdd_star - solve(&m, &load, tol).unwrap_or_else(SVector::zeros)
        } else {
            qdd_star
        };
        // [LlamaPA10] eq. (7.20): S̄_q·v = v − S_q·v
        let sbar_inner = inner - s_q(&inner);
        // [LlamaPA10] eq. (7.23): τ_p = M·S̄_q·[…] + C·q̇ + g
        let tau_p = m * sbar_inner + model.coriolis(&q, &qd) + model.gravity(&q);
        // [LlamaPA10] eq. (7.21)
        let tau = tau_f + tau_p;
        Output {
            command: Command::Torque(tau),
            internals: HybridInternals {
                force_error: e,
                integral: s.integral,
                k_pf,
                memberships,
                tau_f,
                tau_p,
                qdd_star,
                singular: sing_w || s1 || s2 || s3,
                invalid_input: false,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Planar2Link;
    use crate::plant::Wrench;
    use nalgebra::{SMatrix, Vector2, Vector3};

    fn gains(k_pf: ForceGain<f64, 2>) -> HybridGains<f64, 2> {
        HybridGains {
            kp: Vector2::new(400.0, 900.0),
            kv: Vector2::new(40.0, 60.0),
            k_pf,
            k_vf: Vector2::repeat(0.1),
            k_if: Vector2::repeat(3.0),
        }
    }

    fn law(k_pf: ForceGain<f64, 2>) -> Hybrid<f64, 2, Planar2Link<f64>> {
        Hybrid::new(
            1,
            gains(k_pf),
            true,
            Projection::Printed,
            0.005,
            1e-3,
            Planar2Link::puma_560_links_2_3(),
        )
        .unwrap()
    }

    fn meas(q: Vector2<f64>, qd: Vector2<f64>, f: Vector3<f64>) -> Measurement<f64, 2> {
        Measurement {
            time: 0.0,
            q,
            qd,
            wrench: Wrench::from_force(f),
        }
    }

    #[test]
    fn supervisor_by_hand() {
        let sup = KpfSupervisor::<f64>::llama_pa10();
        // the chapter's Gaussian exp(−((x − ρ)/σ)²)
        let g = |x: f64, r: f64, s: f64| (-((x - r) / s).powi(2)).exp();
        for x in [0.0, 0.3, 1.0, 2.0, 3.0, 4.0, 7.5, 50.0] {
            let fes = if x < 0.5 { 1.0 } else { g(x, 0.5, 6.0) };
            let fem = g(x, 2.0, 0.5);
            let feb = if x > 4.0 { 1.0 } else { g(x, 4.0, 3.0) };
            let want = (0.2 * fes + 0.15 * fem + 0.1 * feb) / (fes + fem + feb);
            let (k, mu) = sup.gain(x);
            assert!((k - want).abs() < 1e-12, "{x}: {k} vs {want}");
            assert!((mu[0] - fes).abs() < 1e-12 && (mu[1] - fem).abs() < 1e-12);
            assert!((mu[2] - feb).abs() < 1e-12);
        }
        // small errors: the big gain; big errors: the small one
        assert!(sup.gain(0.0).0 > 0.17 && sup.gain(100.0).0 < 0.1 + 1e-9);
        assert_eq!(
            KpfSupervisor::new([0.5, 2.0, 4.0], [-6.0, 0.5, 3.0], OUTPUTS).unwrap_err(),
            ParamError::not_positive("widths").at(0).got(-6.0)
        );
        assert!(KpfSupervisor::new([f64::NAN, 2.0, 4.0], WIDTHS, OUTPUTS).is_err());
        assert!(KpfSupervisor::new(CENTRES, WIDTHS, [0.1, f64::INFINITY, 0.2]).is_err());
        // equal outputs are a valid (constant) supervisor
        let flat = KpfSupervisor::new(CENTRES, WIDTHS, [0.3; 3]).unwrap();
        assert!((flat.gain(2.0).0 - 0.3).abs() < 1e-12);
    }

    #[test]
    fn one_period_by_hand() {
        // fixed gains: τ against eqs (7.19)-(7.25) written out with explicit matrices
        let c = law(ForceGain::Fixed(Vector2::new(0.2, 0.3)));
        let arm = c.model;
        let q = arm
            .inverse_kinematics(&Vector2::new(0.5, -0.3), true)
            .unwrap();
        let qd = Vector2::new(0.1, -0.2);
        let f = Vector3::new(1.5, 8.0, 0.0);
        let m0 = meas(q, qd, f);
        let r = TaskReference {
            f_d: 10.0,
            x_d: Vector2::new(0.51, 0.0),
            xd_d: Vector2::new(0.02, 0.0),
        };
        let mut s = c.init(&m0);
        let out = c.update(&mut s, &m0, &r);
        let tau = out.command.torque().unwrap();

        let j = arm.jacobian(&q);
        let ji = j.try_inverse().unwrap();
        let mm = arm.mass_matrix(&q);
        let sel = SMatrix::<f64, 2, 2>::from_diagonal(&Vector2::new(0.0, 1.0));
        let sbar = SMatrix::<f64, 2, 2>::identity() - sel;
        let sq = ji * sel * j;
        let sbq = ji * sbar * j;
        let fs = Vector2::new(1.5, 8.0);
        let ft = sel * (Vector2::new(0.0, 10.0) - fs);
        let integral = 2.0 * 0.005;
        assert!((s.integral - integral).abs() < 1e-15);
        let kpf = SMatrix::<f64, 2, 2>::from_diagonal(&Vector2::new(0.2, 0.3));
        let kif = SMatrix::<f64, 2, 2>::identity() * 3.0;
        let fc = kpf * j.transpose() * ft + kif * j.transpose() * ft * 0.005;
        let tau_f = sq * fc - mm * sq * (qd * 0.1);
        let x = arm.position(&q);
        let q_err = ji * sbar * (r.x_d - x);
        let qd_err = ji * sbar * (r.xd_d - j * qd);
        let qdd_d = ji * sbar * (-arm.jdot_qdot(&q, &qd));
        let kp = SMatrix::<f64, 2, 2>::from_diagonal(&Vector2::new(400.0, 900.0));
        let kv = SMatrix::<f64, 2, 2>::from_diagonal(&Vector2::new(40.0, 60.0));
        let qdd_star = qdd_d + kv * qd_err + kp * q_err;
        let tau_p =
            mm * sbq * (qdd_star - mm.try_inverse().unwrap() * (sq * fc - j.transpose() * fs))
                + arm.coriolis(&q, &qd)
                + arm.gravity(&q);
        assert!((out.internals.tau_f - tau_f).norm() < 1e-9);
        assert!((out.internals.tau_p - tau_p).norm() < 1e-9);
        assert!((tau - (tau_f + tau_p)).norm() < 1e-9);
        assert!((out.internals.force_error - 2.0).abs() < 1e-15);
        assert!(!out.internals.singular && !out.internals.invalid_input);
    }

    #[test]
    fn the_position_loop_does_not_push_along_the_force_axis() {
        // With the exact model, the position error changes the task
        // acceleration along the position axis only (eqs 7.19-7.20 with the
        // coupling compensation of 7.18).
        let c = law(ForceGain::Fuzzy(KpfSupervisor::llama_pa10()));
        let arm = c.model;
        let q = arm
            .inverse_kinematics(&Vector2::new(0.45, -0.25), true)
            .unwrap();
        let qd = Vector2::new(0.05, 0.1);
        let f = Vector3::new(2.0, 7.0, 0.0);
        let m0 = meas(q, qd, f);
        let xdd = |x_d: Vector2<f64>| {
            let r = TaskReference {
                f_d: 10.0,
                x_d,
                xd_d: Vector2::zeros(),
            };
            let mut s = c.init(&m0);
            let out = c.update(&mut s, &m0, &r);
            let tau = out.command.torque().unwrap();
            // robot: M q̈ = τ − g − C q̇ − Jᵀ f_s
            let qdd = arm.mass_matrix(&q).try_inverse().unwrap()
                * (tau
                    - arm.gravity(&q)
                    - arm.coriolis(&q, &qd)
                    - arm.jacobian(&q).transpose() * Vector2::new(2.0, 7.0));
            (
                arm.jacobian(&q) * qdd + arm.jdot_qdot(&q, &qd),
                out.internals,
            )
        };
        let (a0, i0) = xdd(Vector2::new(0.45, -0.25));
        let (a1, _) = xdd(Vector2::new(0.50, 0.30));
        assert!(
            (a1[1] - a0[1]).abs() < 1e-9,
            "force axis: {} vs {}",
            a1[1],
            a0[1]
        );
        assert!(
            a1[0] - a0[0] > 1.0,
            "the position axis is driven: {}",
            a1[0] - a0[0]
        );
        // the fuzzy gain at |f̃| = 3 N lies between KpS and KpB
        assert!(i0.k_pf[0] > 0.1 && i0.k_pf[0] < 0.2 && i0.k_pf[0] == i0.k_pf[1]);
        assert!((i0.force_error - 3.0).abs() < 1e-12);
    }

    #[test]
    fn nan_and_bad_params() {
        let c = law(ForceGain::Fixed(Vector2::repeat(0.1)));
        let q = Vector2::new(-0.5, 1.0);
        let out = c.update(
            &mut c.init(&meas(q, Vector2::zeros(), Vector3::zeros())),
            &meas(q, Vector2::zeros(), Vector3::new(f64::NAN, 0.0, 0.0)),
            &TaskReference {
                f_d: 1.0,
                x_d: Vector2::zeros(),
                xd_d: Vector2::zeros(),
            },
        );
        assert!(out.internals.invalid_input);
        assert_eq!(*out.command.torque().unwrap(), c.model.gravity(&q));
        let arm = Planar2Link::<f64>::puma_560_links_2_3();
        let mut g = gains(ForceGain::Fixed(Vector2::new(0.1, -0.1)));
        assert_eq!(
            Hybrid::new(1, g.clone(), true, Projection::Printed, 0.005, 1e-3, arm).unwrap_err(),
            ParamError::negative("k_pf").at(1).got(-0.1)
        );
        g.k_pf = ForceGain::Fixed(Vector2::repeat(0.1));
        assert!(Hybrid::new(2, g.clone(), true, Projection::Printed, 0.005, 1e-3, arm).is_err());
        assert!(Hybrid::new(1, g.clone(), true, Projection::Printed, 0.0, 1e-3, arm).is_err());
        g.kv[0] = f64::NAN;
        assert_eq!(
            Hybrid::new(1, g, true, Projection::Printed, 0.005, 1e-3, arm)
                .unwrap_err()
                .field(),
            "kv"
        );
    }
}
