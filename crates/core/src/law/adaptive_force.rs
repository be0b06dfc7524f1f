//! Position-based adaptive force control on a contour, [RobustAdaptiveImpedance]
//! section 5, and the fixed-gain proportional controller it is compared
//! with (section 7), both in a task frame that follows the contour.
//!
//! The tool presses with `f_d` along the estimated contour normal `n̂` and
//! moves at the tangential speed `v_t` along the estimated tangent `t̂`, in
//! a plane of two task axes. Each period:
//!
//! ```text
//! f̂      = LP_5Hz(f)                          the in-plane force, low-passed (section 6)
//! e_f    = f_d − f̂·n̂,   ė_f by difference      force error along the normal
//! Δα     = ∠(n̂, f̂)                            orientation error of the task frame
//! ẋ_df   = θ_fᵀ[e_f, ė_f] + l_f               eq. (31)/(39) (fixed: θ_f = [k_pf, 0], l_f = 0)
//! m_f·ẍ_n + b_f·(ẋ_n − ẋ_df) = e_f            eq. (22): target impedance, zero stiffness
//! ω      = θ_tᵀ[Δα, Δα̇] + l_t                 the tracking controller (fixed: θ_t = [k_t, 0])
//! α      ← α + T·ω                             the task frame's angle in the plane
//! ẋ_c    = ẋ_n·n̂ + v_t·t̂  (+ k_p·(x_d − x) on the other axes)
//! q_c    ← q_c + T·J(q)⁻¹·ẋ_c                 the joint set-point (position/velocity interface)
//! ```
//!
//! The adaptive direction law ([`Mrac`]) is the paper's Lyapunov MRAC:
//! a reference model of the error (eqs 36, 40), the saturation-type
//! auxiliary signal (eqs 32-33) and the sigma-modified adaptation (eq. 38).
//!
//! **The contour normal.** The paper tracks a contour "whose geometry and
//! location are not known" and estimates the task frame's orientation
//! error on line (section 7, from velocities, after its ref. [6]). Here the
//! orientation error is the angle between the frame's normal and the
//! direction of the low-passed measured contact force (the usual estimate
//! for an unknown contour, unbiased without friction); the law is never
//! given the geometry. Below `min_force` (no contact) the frame is held.

use nalgebra::{SVector, Vector2};

use crate::controller::{Controller, Output};
use crate::error::{check, ParamError};
use crate::filter::{LowPass1, LowPass1State};
use crate::linalg::solve_damped;
use crate::linalg::Elem;
use crate::model::Manipulator;
use crate::plant::{Command, Measurement};
use crate::real::{c, is_finite, Real};
use crate::record::{Record, Visitor};

/// The adaptive law of one direction: [RobustAdaptiveImpedance] eqs (31)-(40)
/// for a scalar error `e` (the force error, or the frame's orientation error).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mrac<T: Real> {
    /// Adaptation gain `Γ` of the feedback gains `θ` (eq. 38a).
    pub gamma: T,
    /// Adaptation gain `Γ_α` of the bound estimate `α̂` (eq. 38b).
    pub gamma_alpha: T,
    /// Sigma modification `σ` of `θ` (eq. 38a).
    pub sigma: T,
    /// Sigma modification `σ_α` of `α̂` (eq. 38b). The paper has one `σ`
    /// for both; its two terms have different units, so a change of the
    /// length unit (the paper's mm to SI m) scales them differently.
    pub sigma_alpha: T,
    /// Boundary layer `ε` of the auxiliary signal (eq. 32).
    pub epsilon: T,
    /// `θ(0) = [k_p(0), k_v(0)]` (eq. 38: `θ(0) > 0`).
    pub theta0: [T; 2],
    /// `α̂(0) >= 0`.
    pub alpha0: T,
    /// The reference model's damping ratio `ζ` and natural frequency `ω`, rad/s (eq. 40).
    pub zeta: T,
    /// See [`zeta`](Self::zeta).
    pub omega: T,
    /// `P` of `A_mᵀP + P·A_m = −Q` (the Lyapunov equation of the proof),
    /// `Q = diag(1, 1/ω²)`: the paper does not give `Q`; this one weighs
    /// `e` and `ė/ω` alike, so `b_mᵀ·P·e_f ∝ e + ė/(ζω)` (with `Q = I` the
    /// rate would weigh `ω/(2ζ)` seconds and the noisy `ė` dominate).
    p: [[T; 2]; 2],
}

impl<T: Real> Mrac<T> {
    /// Gains `gamma > 0`, `gamma_alpha >= 0`, `sigma >= 0`,
    /// `sigma_alpha >= 0`, `epsilon > 0`, `theta0` finite, `alpha0 >= 0`,
    /// reference model `zeta > 0`, `omega > 0`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        gamma: T,
        gamma_alpha: T,
        sigma: T,
        sigma_alpha: T,
        epsilon: T,
        theta0: [T; 2],
        alpha0: T,
        zeta: T,
        omega: T,
    ) -> Result<Self, ParamError> {
        check::positive(gamma, "gamma")?;
        check::non_negative(gamma_alpha, "gamma_alpha")?;
        check::non_negative(sigma, "sigma")?;
        check::non_negative(sigma_alpha, "sigma_alpha")?;
        check::positive(epsilon, "epsilon")?;
        for (i, t) in theta0.iter().enumerate() {
            check::finite(*t, "theta0").map_err(|e| e.at(i))?;
        }
        check::non_negative(alpha0, "alpha0")?;
        check::positive(zeta, "zeta")?;
        check::positive(omega, "omega")?;
        // A_m = [[0, 1], [−ω², −2ζω]], Q = diag(1, 1/ω²): the closed-form solution
        let two = c::<T>(2.0);
        let w2 = omega * omega;
        let p12 = T::one() / (two * w2);
        let p22 = (T::one() / w2 + two * p12) / (c::<T>(4.0) * zeta * omega);
        let p11 = two * zeta * omega * p12 + w2 * p22;
        Ok(Self {
            gamma,
            gamma_alpha,
            sigma,
            sigma_alpha,
            epsilon,
            theta0,
            alpha0,
            zeta,
            omega,
            p: [[p11, p12], [p12, p22]],
        })
    }

    /// `P` of the Lyapunov equation `A_mᵀP + P·A_m = −diag(1, 1/ω²)`.
    pub fn p(&self) -> [[T; 2]; 2] {
        self.p
    }

    /// The state at the start: `θ(0)`, `α̂(0)`, `e_m(0) = 0` (as the proof chooses it).
    pub fn init(&self) -> MracState<T> {
        MracState {
            theta: self.theta0,
            alpha: self.alpha0,
            e_m: [T::zero(); 2],
        }
    }

    /// One period `dt` for the error `e`, its rate `e_dot` and the speed
    /// `speed` in the position-controlled direction (`|ẋ_p|` of eq. 33):
    /// the command `ẋ_d` of eq. (39), the state moved on.
    pub fn step(&self, s: &mut MracState<T>, e: T, e_dot: T, speed: T, dt: T) -> MracOut<T> {
        let [[_, p12], [_, p22]] = self.p;
        // [RobustAdaptiveImpedance] eq. (32): b_mᵀ·P·e_f with b_m = [0, 1]ᵀ
        let bpe = p12 * e + p22 * e_dot;
        // eq. (33): L_f = α̂·|ẋ_p|
        let l = s.alpha * speed.abs();
        // eq. (32): the saturation-type auxiliary signal
        let l_f = l * l * bpe / (l * bpe.abs() + self.epsilon);
        // eq. (39): ẋ_d = k_p·e_f + k_v·ė_f + l_f
        let xd = s.theta[0] * e + s.theta[1] * e_dot + l_f;
        // eq. (37): E = e_m − e_f
        let big_e = [s.e_m[0] - e, s.e_m[1] - e_dot];
        let bpe_big = p12 * big_e[0] + p22 * big_e[1];
        // eq. (38a): θ̇ = −Γ·(b_mᵀ·P·E)·[e_f, ė_f] − σ·Γ·θ
        let g = self.gamma;
        let th = [
            s.theta[0] + dt * (-g * bpe_big * e - self.sigma * g * s.theta[0]),
            s.theta[1] + dt * (-g * bpe_big * e_dot - self.sigma * g * s.theta[1]),
        ];
        // eq. (38b): α̂̇ = Γ_α·‖b_mᵀ·P·E‖·|ẋ_p| − σ·Γ_α·α̂
        let ga = self.gamma_alpha;
        let alpha =
            s.alpha + dt * (ga * bpe_big.abs() * speed.abs() - self.sigma_alpha * ga * s.alpha);
        // eqs (36)/(40): ė_m = A_m·e_m + b_m·0, from e_m(0) = 0 (so e_m stays 0)
        let w = self.omega;
        let em = s.e_m;
        let em_dot = [em[1], -w * w * em[0] - c::<T>(2.0) * self.zeta * w * em[1]];
        if th.iter().all(|v| is_finite(*v)) && is_finite(alpha) {
            s.theta = th;
            s.alpha = alpha.max(T::zero());
        }
        s.e_m = [em[0] + dt * em_dot[0], em[1] + dt * em_dot[1]];
        MracOut {
            xd,
            l_f,
            bpe,
            theta: s.theta,
            alpha: s.alpha,
            e_m: s.e_m,
        }
    }
}

/// What [`Mrac`] adapts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MracState<T: Real> {
    /// `θ = [k_p, k_v]`.
    pub theta: [T; 2],
    /// `α̂`, the estimate of the bound of eq. (30).
    pub alpha: T,
    /// The reference model's state `e_m` (eq. 36).
    pub e_m: [T; 2],
}

/// One period of [`Mrac`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MracOut<T: Real> {
    /// The command `ẋ_d` of eq. (39).
    pub xd: T,
    /// The auxiliary signal `l_f` (eq. 32).
    pub l_f: T,
    /// `b_mᵀ·P·e_f`.
    pub bpe: T,
    /// `θ` after the update.
    pub theta: [T; 2],
    /// `α̂` after the update.
    pub alpha: T,
    /// `e_m` after the update.
    pub e_m: [T; 2],
}

/// The gains of one direction: fixed proportional or adaptive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gains<T: Real> {
    /// `ẋ_d = k·e` (section 7's "fixed P" controller).
    Fixed(T),
    /// [`Mrac`].
    Adaptive(Mrac<T>),
}

impl<T: Real> Gains<T> {
    fn init(&self) -> MracState<T> {
        match self {
            Gains::Fixed(k) => MracState {
                theta: [*k, T::zero()],
                alpha: T::zero(),
                e_m: [T::zero(); 2],
            },
            Gains::Adaptive(m) => m.init(),
        }
    }

    fn step(&self, s: &mut MracState<T>, e: T, e_dot: T, speed: T, dt: T) -> MracOut<T> {
        match self {
            Gains::Fixed(k) => MracOut {
                xd: *k * e,
                l_f: T::zero(),
                bpe: T::zero(),
                theta: s.theta,
                alpha: T::zero(),
                e_m: [T::zero(); 2],
            },
            Gains::Adaptive(m) => m.step(s, e, e_dot, speed, dt),
        }
    }
}

/// The target impedance of eq. (22), `m_f·ẍ + b_f·(ẋ − ẋ_d) = e_f`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetImpedance<T: Real> {
    /// `m_f > 0`, N·s²/m.
    pub mass: T,
    /// `b_f > 0`, N·s/m.
    pub damping: T,
}

/// Parameters of the contour controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContourForce<T: Real, const N: usize, R> {
    plane: [usize; 2],
    travel: T,
    force: Gains<T>,
    tracking: Gains<T>,
    impedance: Option<TargetImpedance<T>>,
    filter: LowPass1<T>,
    min_force: T,
    estimate: Estimate,
    initial_normal: Vector2<T>,
    k_p: SVector<T, N>,
    max_speed: T,
    period: T,
    singular_damping: T,
    /// The controller's model of the robot (its kinematics).
    pub model: R,
}

/// The options of [`ContourForce::new`] besides the gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContourSetup<T: Real, const N: usize> {
    /// The two task axes spanning the contour's plane (distinct, `< N`).
    pub plane: [usize; 2],
    /// The normal at the start in the plane's coordinates (non-zero), the
    /// direction the tool presses in; the frame follows the contour from it.
    pub initial_normal: [T; 2],
    /// `+1`: travel with the material on the left (`t̂` = `n̂` turned by
    /// −90° in the plane); `−1`: on the right (turned by +90°).
    pub travel: T,
    /// Cut-off of the force low-pass, Hz (the paper's 5 Hz).
    pub filter_cutoff: T,
    /// In-plane force below which the frame is not turned (no contact), N.
    pub min_force: T,
    /// What the frame's orientation error is estimated from.
    pub estimate: Estimate,
    /// Position gains on the other task axes, 1/s (the plane's entries unused).
    pub k_p: SVector<T, N>,
    /// The largest task speed (in-plane magnitude, and per other axis), m/s.
    pub max_speed: T,
    /// Control period, s.
    pub period: T,
    /// Damping of the least-squares Jacobian inverse.
    pub singular_damping: T,
}

/// What the task frame's orientation error `Δα` is estimated from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Estimate {
    /// The direction of the low-passed measured force against `n̂`.
    Force,
    /// The direction of the measured tool velocity against `t̂` (the
    /// paper's choice, section 7 after its ref. [6]: sliding along the
    /// contour, the tool moves along its tangent), while the tool moves
    /// at more than a fifth of the commanded tangential speed.
    Velocity,
}

/// The reference: the force along the normal and the speed along the tangent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContourReference<T: Real, const N: usize> {
    /// Desired normal force `f_d`, N.
    pub f_d: T,
    /// Tangential speed `v_t`, m/s.
    pub speed: T,
    /// Position on the task axes outside the plane (the plane's entries unused).
    pub x_d: SVector<T, N>,
}

/// State: the set-point, the frame, the filters and the adapted parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContourForceState<T: Real, const N: usize> {
    /// The joint set-point `q_c`, rad.
    pub q_c: SVector<T, N>,
    /// The task frame's angle in the plane (of `n̂` from the first plane axis), rad.
    pub angle: T,
    /// The target impedance's velocity `ẋ_n`, m/s.
    pub v_n: T,
    /// Force filter states (the two plane axes).
    pub filter: [LowPass1State<T>; 2],
    /// The last force error and orientation error (for the rates), and
    /// whether there was one.
    pub last: Option<(T, T)>,
    /// The force direction's adapted parameters.
    pub force: MracState<T>,
    /// The tracking direction's adapted parameters.
    pub tracking: MracState<T>,
}

/// What the law reports each period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContourForceInternals<T: Real, const N: usize> {
    /// The low-passed normal force `f̂·n̂`, N.
    pub f_n: T,
    /// Force error `e_f = f_d − f̂·n̂`, N.
    pub force_error: T,
    /// Its rate `ė_f`, N/s.
    pub force_error_rate: T,
    /// The frame's orientation error `Δα`, rad.
    pub angle_error: T,
    /// The frame's angle, rad.
    pub angle: T,
    /// The force law's velocity `ẋ_df` (eq. 39), m/s.
    pub xd_f: T,
    /// The auxiliary signal `l_f` (eq. 32), m/s.
    pub l_f: T,
    /// `θ_f = [k_p, k_v]`.
    pub theta_f: [T; 2],
    /// `α̂_f`.
    pub alpha_f: T,
    /// The force reference model's state `e_m`.
    pub e_m: [T; 2],
    /// The normal velocity after the target impedance (eq. 22), m/s.
    pub v_n: T,
    /// The frame's turn rate `ω`, rad/s.
    pub omega: T,
    /// The tracking auxiliary signal `l_t`, rad/s.
    pub l_t: T,
    /// `θ_t`.
    pub theta_t: [T; 2],
    /// `α̂_t`.
    pub alpha_t: T,
    /// Task velocity command `ẋ_c`, m/s (rad/s).
    pub xd_c: SVector<T, N>,
    /// Joint set-point, rad.
    pub q_c: SVector<T, N>,
    /// In contact (the in-plane force above `min_force`).
    pub contact: bool,
    /// The Jacobian was singular.
    pub singular: bool,
    /// The measurement held NaN or infinity: the set-point was held.
    pub invalid_input: bool,
}

impl<T: Real, const N: usize> Record<T> for ContourForceInternals<T, N> {
    fn visit(&self, v: &mut dyn Visitor<T>) {
        v.real("f_n", "low-passed normal force f̂·n̂, N", self.f_n);
        v.real(
            "force_error",
            "force error e_f = f_d − f̂·n̂, N",
            self.force_error,
        );
        v.real("force_error_rate", "ė_f, N/s", self.force_error_rate);
        v.real(
            "angle_error",
            "task frame orientation error Δα, rad",
            self.angle_error,
        );
        v.real(
            "angle",
            "task frame angle in the contour plane, rad",
            self.angle,
        );
        v.real("xd_f", "force law velocity ẋ_df, eq. (39), m/s", self.xd_f);
        v.real("l_f", "auxiliary signal l_f, eq. (32), m/s", self.l_f);
        v.reals(
            "theta_f",
            "force gains θ_f = [k_p, k_v], m/(N·s), m/N",
            &self.theta_f,
        );
        v.real("alpha_f", "bound estimate α̂_f, eq. (38b)", self.alpha_f);
        v.reals(
            "e_m",
            "force reference model state e_m, eq. (36)",
            &self.e_m,
        );
        v.real(
            "v_n",
            "normal velocity after the target impedance, eq. (22), m/s",
            self.v_n,
        );
        v.real("omega", "task frame turn rate ω, rad/s", self.omega);
        v.real("l_t", "tracking auxiliary signal l_t, rad/s", self.l_t);
        v.reals(
            "theta_t",
            "tracking gains θ_t = [k_p, k_v], 1/s, 1",
            &self.theta_t,
        );
        v.real("alpha_t", "tracking bound estimate α̂_t, 1/m", self.alpha_t);
        v.reals(
            "xd_c",
            "task velocity command ẋ_c, m/s (rad/s)",
            self.xd_c.as_slice(),
        );
        v.reals(
            "q_c",
            "joint position set-point q_c, rad",
            self.q_c.as_slice(),
        );
        v.flag("contact", "in-plane force above min_force", self.contact);
        v.flag(
            "singular",
            "the Jacobian was singular: damped least squares used",
            self.singular,
        );
        v.flag(
            "invalid_input",
            "the measurement held NaN or infinity: the set-point was held",
            self.invalid_input,
        );
    }
}

impl<T: Real, const N: usize, R> ContourForce<T, N, R> {
    /// The controller: `force` gains (m/(N·s)) along the normal, `tracking`
    /// gains (1/s) turning the frame, an optional target impedance (eq. 22;
    /// `None`: `ẋ_n = ẋ_df`).
    pub fn new(
        setup: ContourSetup<T, N>,
        force: Gains<T>,
        tracking: Gains<T>,
        impedance: Option<TargetImpedance<T>>,
        model: R,
    ) -> Result<Self, ParamError> {
        let s = setup;
        if s.plane[0] >= N || s.plane[1] >= N || s.plane[0] == s.plane[1] {
            return Err(ParamError::out_of_range("plane"));
        }
        let n = Vector2::new(s.initial_normal[0], s.initial_normal[1]);
        if !(n.iter().all(|v| is_finite(*v)) && n.norm() > T::zero()) {
            return Err(ParamError::out_of_range("initial_normal"));
        }
        if !(s.travel == T::one() || s.travel == -T::one()) {
            return Err(ParamError::out_of_range("travel"));
        }
        check::positive(s.period, "period")?;
        let filter = LowPass1::new(s.filter_cutoff, T::one() / s.period)
            .map_err(|e| ParamError::new(e.kind(), "filter_cutoff"))?;
        check::non_negative(s.min_force, "min_force")?;
        check::each(&s.k_p, "k_p", check::non_negative)?;
        check::positive(s.max_speed, "max_speed")?;
        check::positive(s.singular_damping, "singular_damping")?;
        for g in [&force, &tracking] {
            if let Gains::Fixed(k) = g {
                check::non_negative(*k, "k")?;
            }
        }
        if let Some(z) = &impedance {
            check::positive(z.mass, "impedance_mass")?;
            check::positive(z.damping, "impedance_damping")?;
        }
        Ok(Self {
            plane: s.plane,
            travel: s.travel,
            force,
            tracking,
            impedance,
            filter,
            min_force: s.min_force,
            estimate: s.estimate,
            initial_normal: n / n.norm(),
            k_p: s.k_p,
            max_speed: s.max_speed,
            period: s.period,
            singular_damping: s.singular_damping,
            model,
        })
    }

    /// The frame's unit normal and tangent at `angle`.
    pub fn frame(&self, angle: T) -> (Vector2<T>, Vector2<T>) {
        let n = Vector2::new(angle.cos(), angle.sin());
        (n, Vector2::new(n.y, -n.x) * self.travel)
    }
}

impl<T: Real, const N: usize, R: Manipulator<T, N>> Controller<T, N> for ContourForce<T, N, R> {
    type State = ContourForceState<T, N>;
    type Reference = ContourReference<T, N>;
    type Internals = ContourForceInternals<T, N>;

    /// The set-point where the robot is, the frame at `initial_normal`, the
    /// gains at their initial values.
    fn init(&self, meas: &Measurement<T, N>) -> Self::State {
        ContourForceState {
            q_c: meas.q,
            angle: self.initial_normal.y.atan2(self.initial_normal.x),
            v_n: T::zero(),
            filter: [LowPass1State::default(); 2],
            last: None,
            force: self.force.init(),
            tracking: self.tracking.init(),
        }
    }

    fn update(
        &self,
        st: &mut Self::State,
        meas: &Measurement<T, N>,
        r: &ContourReference<T, N>,
    ) -> Output<T, N, Self::Internals> {
        let q = meas.q;
        let f_task = self.model.task_force(&q, &meas.wrench);
        let valid = meas.is_finite()
            && f_task.iter().all(|v| is_finite(*v))
            && is_finite(r.f_d)
            && is_finite(r.speed)
            && r.x_d.iter().all(|v| is_finite(*v));
        let [a, b] = self.plane;
        let dt = self.period;
        let mut out = ContourForceInternals {
            f_n: T::zero(),
            force_error: T::zero(),
            force_error_rate: T::zero(),
            angle_error: T::zero(),
            angle: st.angle,
            xd_f: T::zero(),
            l_f: T::zero(),
            theta_f: st.force.theta,
            alpha_f: st.force.alpha,
            e_m: st.force.e_m,
            v_n: st.v_n,
            omega: T::zero(),
            l_t: T::zero(),
            theta_t: st.tracking.theta,
            alpha_t: st.tracking.alpha,
            xd_c: SVector::zeros(),
            q_c: st.q_c,
            contact: false,
            singular: false,
            invalid_input: !valid,
        };
        if !valid {
            return Output {
                command: Command::Position(st.q_c),
                internals: out,
            };
        }
        // [RobustAdaptiveImpedance] section 6: the 5 Hz low-pass on the measured force
        let f = Vector2::new(
            self.filter.update(&mut st.filter[0], f_task.at(a)),
            self.filter.update(&mut st.filter[1], f_task.at(b)),
        );
        let (n, _) = self.frame(st.angle);
        let f_n = f.dot(&n);
        let e = r.f_d - f_n;
        let contact = f.norm() > self.min_force;
        // the orientation error: the measured force's direction from n̂
        let d_angle = match (contact, self.estimate) {
            (false, _) => T::zero(),
            (true, Estimate::Force) => (n.x * f.y - n.y * f.x).atan2(f.dot(&n)),
            (true, Estimate::Velocity) => {
                // the tool's velocity against t̂: the angle the contour's tangent is turned by
                let v_task = self.model.jacobian(&q) * meas.qd;
                let v = Vector2::new(v_task.at(a), v_task.at(b));
                let (_, t) = self.frame(st.angle);
                if v.norm() > c::<T>(0.2) * r.speed.abs() && r.speed.abs() > T::zero() {
                    (t.x * v.y - t.y * v.x).atan2(t.dot(&v))
                } else {
                    T::zero()
                }
            }
        };
        let (e_dot, d_angle_dot) = match st.last {
            Some((e0, a0)) => ((e - e0) / dt, (d_angle - a0) / dt),
            None => (T::zero(), T::zero()),
        };
        st.last = Some((e, d_angle));
        let speed = r.speed;
        // eq. (31)/(39): the force direction's velocity
        let fo = self.force.step(&mut st.force, e, e_dot, speed, dt);
        // eq. (22): m_f·ẍ + b_f·(ẋ − ẋ_d) = e_f, exact over the period
        st.v_n = match &self.impedance {
            Some(z) => {
                let v_inf = fo.xd + e / z.damping;
                v_inf + (st.v_n - v_inf) * (-z.damping * dt / z.mass).exp()
            }
            None => fo.xd,
        };
        // the tracking controller turns the frame (held without contact)
        let to = if contact {
            self.tracking
                .step(&mut st.tracking, d_angle, d_angle_dot, speed, dt)
        } else {
            MracOut {
                xd: T::zero(),
                l_f: T::zero(),
                bpe: T::zero(),
                theta: st.tracking.theta,
                alpha: st.tracking.alpha,
                e_m: st.tracking.e_m,
            }
        };
        st.angle += to.xd * dt;
        let (n, t) = self.frame(st.angle);
        let mut v_plane = n * st.v_n + t * speed;
        let norm = v_plane.norm();
        if norm > self.max_speed {
            v_plane *= self.max_speed / norm;
            // the impedance's velocity does not wind up past the limit
            st.v_n = v_plane.dot(&n);
        }
        let x = self.model.position(&q);
        let mut xd_c = SVector::<T, N>::zeros();
        for (i, out) in xd_c.iter_mut().enumerate() {
            *out = if i == a {
                v_plane.x
            } else if i == b {
                v_plane.y
            } else {
                (self.k_p.at(i) * (r.x_d.at(i) - x.at(i)))
                    .max(-self.max_speed)
                    .min(self.max_speed)
            };
        }
        let j = self.model.jacobian(&q);
        let (qd_c, singular) = solve_damped(&j, &xd_c, self.singular_damping);
        if qd_c.iter().all(|v| is_finite(*v)) {
            st.q_c += qd_c * dt;
        }
        out = ContourForceInternals {
            f_n,
            force_error: e,
            force_error_rate: e_dot,
            angle_error: d_angle,
            angle: st.angle,
            xd_f: fo.xd,
            l_f: fo.l_f,
            theta_f: fo.theta,
            alpha_f: fo.alpha,
            e_m: fo.e_m,
            v_n: st.v_n,
            omega: to.xd,
            l_t: to.l_f,
            theta_t: to.theta,
            alpha_t: to.alpha,
            xd_c,
            q_c: st.q_c,
            contact,
            singular,
            invalid_input: false,
        };
        Output {
            command: Command::Position(st.q_c),
            internals: out,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Planar2Link;
    use crate::plant::Wrench;
    use nalgebra::{Vector2, Vector3};

    fn mrac() -> Mrac<f64> {
        Mrac::new(0.075, 0.075, 0.85, 0.85, 5.0, [0.008, 0.0], 0.0, 0.7, 10.0).unwrap()
    }

    #[test]
    fn p_solves_the_lyapunov_equation() {
        let m = mrac();
        let p = m.p();
        let (w, z) = (10.0, 0.7);
        let a = [[0.0, 1.0], [-w * w, -2.0 * z * w]];
        // AᵀP + PA = −Q, Q = diag(1, 1/ω²)
        for i in 0..2 {
            for j in 0..2 {
                let mut s = 0.0;
                for k in 0..2 {
                    s += a[k][i] * p[k][j] + p[i][k] * a[k][j];
                }
                let want = [-1.0, -1.0 / (w * w)][i] * if i == j { 1.0 } else { 0.0 };
                assert!((s - want).abs() < 1e-12, "{i}{j}: {s}");
            }
        }
    }

    #[test]
    fn the_gains_grow_with_a_lasting_error_and_leak_without() {
        let m = mrac();
        let mut s = m.init();
        assert_eq!(s.theta, [0.008, 0.0]);
        // a constant error: θ_p grows (eq. 38a), the command with it
        let first = m.step(&mut s, 5.0, 0.0, 0.045, 0.01).xd;
        for _ in 0..100 {
            m.step(&mut s, 5.0, 0.0, 0.045, 0.01);
        }
        assert!(s.theta[0] > 0.008 && s.alpha > 0.0, "{:?}", s);
        let later = m.step(&mut s, 5.0, 0.0, 0.045, 0.01);
        assert!(later.xd > first, "{} {}", later.xd, first);
        // the auxiliary signal has the error's sign and at most L = α̂·|ẋ_p| (eq. 32)
        assert!(later.l_f > 0.0 && later.l_f <= s.alpha * 0.045 + 1e-15);
        let neg = m.step(&mut s.clone(), -5.0, 0.0, 0.045, 0.01);
        assert!(neg.l_f < 0.0);
        // no error: σ-modification pulls θ and α̂ back
        let (t0, a0) = (s.theta[0], s.alpha);
        for _ in 0..100 {
            m.step(&mut s, 0.0, 0.0, 0.045, 0.01);
        }
        assert!(s.theta[0] < t0 && s.alpha < a0);
        // e_m stays at 0 from e_m(0) = 0
        assert_eq!(s.e_m, [0.0, 0.0]);
        assert_eq!(
            Mrac::new(0.0, 0.1, 0.1, 0.1, 1.0, [0.0, 0.0], 0.0, 0.7, 10.0).unwrap_err(),
            ParamError::not_positive("gamma").got(0.0)
        );
    }

    fn c_setup() -> ContourSetup<f64, 2> {
        ContourSetup {
            plane: [0, 1],
            initial_normal: [1.0, 0.0],
            travel: 1.0,
            filter_cutoff: 5.0,
            min_force: 2.0,
            estimate: Estimate::Force,
            k_p: Vector2::zeros(),
            max_speed: 0.25,
            period: 0.01,
            singular_damping: 1e-4,
        }
    }

    fn law(gains: Gains<f64>) -> ContourForce<f64, 2, Planar2Link<f64>> {
        ContourForce::new(
            c_setup(),
            gains,
            Gains::Fixed(3.25),
            None,
            Planar2Link::puma_560_links_2_3(),
        )
        .unwrap()
    }

    #[test]
    fn fixed_p_presses_along_the_normal_moves_along_the_tangent_and_turns_to_the_force() {
        let c = law(Gains::Fixed(0.008));
        let arm = c.model;
        let q = arm
            .inverse_kinematics(&Vector2::new(0.5, -0.3), true)
            .unwrap();
        // the force turned by 0.1 rad from the frame's normal (+x)
        let f = Vector3::new(20.0 * 0.1f64.cos(), 20.0 * 0.1f64.sin(), 0.0);
        let meas = Measurement {
            time: 0.0,
            q,
            qd: Vector2::zeros(),
            wrench: Wrench::from_force(f),
        };
        let mut s = c.init(&meas);
        let r = ContourReference {
            f_d: 25.0,
            speed: 0.05,
            x_d: Vector2::zeros(),
        };
        let out = c.update(&mut s, &meas, &r).internals;
        assert!((out.angle_error - 0.1).abs() < 1e-12);
        // the frame turned by k_t·Δα·T
        assert!((out.angle - 3.25 * 0.1 * 0.01).abs() < 1e-12);
        let e = 25.0 - 20.0 * 0.1f64.cos();
        assert!((out.force_error - e).abs() < 1e-12);
        let (n, t) = c.frame(out.angle);
        // material on the left: the tangent is the normal turned by −90°
        assert!((t - Vector2::new(n.y, -n.x)).norm() < 1e-15);
        let v = Vector2::new(out.xd_c[0], out.xd_c[1]);
        assert!((v.dot(&n) - 0.008 * e).abs() < 1e-12 && (v.dot(&t) - 0.05).abs() < 1e-12);
        // without contact the frame is held
        let mut s = c.init(&meas);
        let none = Measurement {
            wrench: Wrench::zero(),
            ..meas
        };
        let out = c.update(&mut s, &none, &r).internals;
        assert!(!out.contact && out.angle == 0.0);
        // a bad measurement holds the set-point
        let mut bad = meas;
        bad.wrench.force.y = f64::NAN;
        let out = c.update(&mut s, &bad, &r);
        assert!(out.internals.invalid_input);
        assert_eq!(out.command, Command::Position(s.q_c));
        // the velocity estimate: the tool moving 0.1 rad off t̂ (turned towards n̂)
        let mut setup = c_setup();
        setup.estimate = Estimate::Velocity;
        let cv =
            ContourForce::new(setup, Gains::Fixed(0.008), Gains::Fixed(3.25), None, arm).unwrap();
        let (n0, t0) = cv.frame(0.0);
        let v = (t0 * 0.1f64.cos() + n0 * 0.1f64.sin()) * 0.05;
        let j = arm.jacobian(&q);
        let qd = j.try_inverse().unwrap() * v;
        let moving = Measurement { qd, ..meas };
        let out = cv.update(&mut cv.init(&moving), &moving, &r).internals;
        assert!((out.angle_error - 0.1).abs() < 1e-9, "{}", out.angle_error);
        // at rest (below a fifth of the speed) no estimate
        let out = cv.update(&mut cv.init(&meas), &meas, &r).internals;
        assert_eq!(out.angle_error, 0.0);
        // bad setup
        let mut setup = ContourSetup {
            plane: [0, 0],
            initial_normal: [1.0, 0.0],
            travel: 1.0,
            filter_cutoff: 5.0,
            min_force: 2.0,
            estimate: Estimate::Force,
            k_p: Vector2::zeros(),
            max_speed: 0.25,
            period: 0.01,
            singular_damping: 1e-4,
        };
        let g = Gains::Fixed(0.008);
        assert!(ContourForce::new(setup, g, g, None, arm).is_err());
        setup.plane = [0, 1];
        setup.filter_cutoff = 60.0;
        assert_eq!(
            ContourForce::new(setup, g, g, None, arm)
                .unwrap_err()
                .field(),
            "filter_cutoff"
        );
    }
}
