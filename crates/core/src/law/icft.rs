//! Impedance control with force tracking (ICFT), [BaptistaPredictive] section 3.2.
//!
//! One task-space axis is force-controlled (the constrained direction, the
//! surface normal); the others are position-controlled. Per control period:
//!
//! ```text
//! x_v  from the virtual trajectory, eq. (12) or (13)
//! u_f  = m_d⁻¹·(b_d·(ẋ_v − ẋ) + k_d·(x_v − x) − f_n)            (7)   force axis
//! u_p  = M_d⁻¹·(B_d·ė + K_d·e − f_e),  u_pc = u_p + K_P·e + K_D·ė  (6), (14) position axes
//! u_q  = J⁻¹·(u_c − J̇·q̇)                                        (15)
//! τ    = M̂(q)·u_q + ĝ(q) + J(q)ᵀ·f_e                              (16)
//! ```
//!
//! The inner loop (eqs 7, 14-16 for a given `x_v`) is [`ImpedanceLoop`],
//! shared with the predictive controller that chooses `x_v` by optimisation.
//! Eq. (16) as printed has no Coriolis term; [`ImpedanceLoop`] adds
//! `Ĉ(q, q̇)·q̇` from the model, so pass a model with `coriolis_scale = 0`
//! (see [`Estimated`](crate::model::Estimated)) for the paper's controller.

use nalgebra::{SMatrix, SVector};

use crate::controller::{Controller, Output, TaskReference};
use crate::error::{check, ParamError};
use crate::law::impedance::Impedance;
use crate::law::virtual_trajectory::VirtualTrajectory;
use crate::linalg::solve_damped;
use crate::linalg::Elem;
use crate::model::Manipulator;
use crate::plant::{Command, Measurement};
use crate::real::{is_finite, Real};
use crate::record::{Record, Visitor};

/// Parameters of the impedance inner loop (eqs 7, 14-16).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceLoop<T: Real, const N: usize> {
    impedance: Impedance<T, N>,
    force_axis: usize,
    kp: SVector<T, N>,
    kd: SVector<T, N>,
    singular_damping: T,
}

/// What the inner loop reads besides the measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopReference<T: Real, const N: usize> {
    /// Desired task position `x_d` (the force axis entry is ignored), m.
    pub x_d: SVector<T, N>,
    /// Desired task velocity `ẋ_d` (the force axis entry is ignored), m/s.
    pub xd_d: SVector<T, N>,
    /// Virtual position `x_v` on the force axis, m.
    pub x_v: T,
    /// Virtual velocity `ẋ_v`, m/s ([BaptistaPredictive] takes it as zero).
    pub xd_v: T,
}

/// What the inner loop computes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopOutput<T: Real, const N: usize> {
    /// Joint torques `τ` of eq. (16), N·m.
    pub tau: SVector<T, N>,
    /// Task target acceleration `u_c = [u_f, u_pc]`, m/s².
    pub u_c: SVector<T, N>,
    /// Joint target acceleration `u_q` of eq. (15), rad/s².
    pub u_q: SVector<T, N>,
    /// Task position `x` from the model's forward kinematics, m.
    pub x: SVector<T, N>,
    /// Task velocity `ẋ = J·q̇`, m/s.
    pub xd: SVector<T, N>,
    /// The Jacobian was singular and a damped least-squares inverse was used.
    pub singular: bool,
    /// The measurement held NaN or infinity; `tau` is then the model's
    /// gravity torque at the measured pose when that is finite, else zero.
    pub invalid_input: bool,
}

impl<T: Real, const N: usize> ImpedanceLoop<T, N> {
    /// `force_axis < N` is the constrained direction; `kp`, `kd` are the PD
    /// gains of eq. (14) (`>= 0`, the force-axis entries are unused);
    /// `singular_damping` (`> 0`, m) is the damping of the least-squares
    /// inverse used when `J` is singular.
    pub fn new(
        impedance: Impedance<T, N>,
        force_axis: usize,
        kp: SVector<T, N>,
        kd: SVector<T, N>,
        singular_damping: T,
    ) -> Result<Self, ParamError> {
        if force_axis >= N {
            return Err(ParamError::out_of_range("force_axis"));
        }
        check::each(&kp, "kp", check::non_negative)?;
        check::each(&kd, "kd", check::non_negative)?;
        check::positive(singular_damping, "singular_damping")?;
        Ok(Self {
            impedance,
            force_axis,
            kp,
            kd,
            singular_damping,
        })
    }

    /// The target impedance.
    pub fn impedance(&self) -> &Impedance<T, N> {
        &self.impedance
    }

    /// Index of the force-controlled task axis.
    pub fn force_axis(&self) -> usize {
        self.force_axis
    }

    /// [`update_with`](Self::update_with) with `x_v` held over the period:
    /// `ẋ_v = 0`, as [BaptistaPredictive] takes it (a measured `ẋ_v` would be mostly
    /// sensor noise), in ICFT and in the predictive controller's model alike.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn update_held<M: Manipulator<T, N>>(
        &self,
        model: &M,
        meas: &Measurement<T, N>,
        f_e: &SVector<T, N>,
        kinematics: (SVector<T, N>, SMatrix<T, N, N>),
        x_d: SVector<T, N>,
        xd_d: SVector<T, N>,
        x_v: T,
    ) -> LoopOutput<T, N> {
        let r = LoopReference {
            x_d,
            xd_d,
            x_v,
            xd_v: T::zero(),
        };
        self.update_with(model, meas, f_e, &r, kinematics)
    }

    /// Eqs (7), (14), (15), (16) for one control period.
    pub fn update<M: Manipulator<T, N>>(
        &self,
        model: &M,
        meas: &Measurement<T, N>,
        r: &LoopReference<T, N>,
    ) -> LoopOutput<T, N> {
        let kinematics = (model.position(&meas.q), model.jacobian(&meas.q));
        let f_e = model.task_force(&meas.q, &meas.wrench);
        self.update_with(model, meas, &f_e, r, kinematics)
    }

    /// [`update`](Self::update) with the task force `f_e`
    /// (`model.task_force`), task position and Jacobian at `meas.q` already
    /// computed (`model.position`, `model.jacobian`): the outer loops need
    /// them first, and the forward kinematics of a chain is not free.
    pub(crate) fn update_with<M: Manipulator<T, N>>(
        &self,
        model: &M,
        meas: &Measurement<T, N>,
        f_e: &SVector<T, N>,
        r: &LoopReference<T, N>,
        (x, j): (SVector<T, N>, SMatrix<T, N, N>),
    ) -> LoopOutput<T, N> {
        let q = meas.q;
        let qd = meas.qd;
        let f_e = *f_e;
        let valid = q
            .iter()
            .chain(qd.iter())
            .chain(f_e.iter())
            .all(|v| is_finite(*v))
            && is_finite(r.x_v)
            && is_finite(r.xd_v)
            && r.x_d.iter().chain(r.xd_d.iter()).all(|v| is_finite(*v));
        if !valid {
            let tau = if q.iter().all(|v| is_finite(*v)) {
                model.gravity(&q)
            } else {
                SVector::zeros()
            };
            return LoopOutput {
                tau,
                u_c: SVector::zeros(),
                u_q: SVector::zeros(),
                x: SVector::zeros(),
                xd: SVector::zeros(),
                singular: false,
                invalid_input: true,
            };
        }

        let xd = j * qd;
        let mut u_c = SVector::<T, N>::zeros();
        for (i, out) in u_c.iter_mut().enumerate() {
            if i == self.force_axis {
                // [BaptistaPredictive] eq. (7): u_f = m_d⁻¹(b_d(ẋ_v − ẋ) + k_d(x_v − x) − f_n)
                *out = self.impedance.axis_acceleration(
                    i,
                    r.x_v - x.at(i),
                    r.xd_v - xd.at(i),
                    f_e.at(i),
                );
            } else {
                let e = r.x_d.at(i) - x.at(i);
                let e_dot = r.xd_d.at(i) - xd.at(i);
                // [BaptistaPredictive] eq. (6) on a position axis, then the PD compensation of eq. (14)
                let u_p = self.impedance.axis_acceleration(i, e, e_dot, f_e.at(i));
                *out = u_p + self.kp.at(i) * e + self.kd.at(i) * e_dot;
            }
        }
        // [BaptistaPredictive] eq. (15): u_q = J⁻¹(u_c − J̇q̇)
        let rhs = u_c - model.jdot_qdot(&q, &qd);
        let (u_q, singular) = solve_damped(&j, &rhs, self.singular_damping);
        // [BaptistaPredictive] eq. (16): τ = M̂ u_q + ĝ + Jᵀ f_e (+ Ĉq̇ if the model has it)
        let tau = model.mass_matrix(&q) * u_q
            + model.gravity(&q)
            + model.coriolis(&q, &qd)
            + j.transpose() * f_e;
        LoopOutput {
            tau,
            u_c,
            u_q,
            x,
            xd,
            singular,
            invalid_input: false,
        }
    }
}

impl<T: Real, const N: usize> LoopOutput<T, N> {
    /// The torque command of eq. (16).
    pub fn command(&self) -> Command<T, N> {
        Command::Torque(self.tau)
    }

    /// What the impedance laws report, with the virtual position `x_v` they used.
    pub fn internals(&self, x_v: T) -> ImpedanceInternals<T, N> {
        ImpedanceInternals {
            x_v,
            u_c: self.u_c,
            u_q: self.u_q,
            singular: self.singular,
            invalid_input: self.invalid_input,
        }
    }
}

/// What the impedance-based laws (ICFT, the MPA) report each period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceInternals<T: Real, const N: usize> {
    /// Virtual position `x_v` on the force axis, m.
    pub x_v: T,
    /// Task target acceleration `u_c`, m/s² (rad/s²).
    pub u_c: SVector<T, N>,
    /// Joint target acceleration `u_q`, rad/s².
    pub u_q: SVector<T, N>,
    /// The Jacobian was singular (damped least squares used).
    pub singular: bool,
    /// The measurement held NaN or infinity (gravity compensation commanded).
    pub invalid_input: bool,
}

impl<T: Real, const N: usize> Record<T> for ImpedanceInternals<T, N> {
    fn visit(&self, v: &mut dyn Visitor<T>) {
        v.real("x_v", "virtual position x_v on the force axis, m", self.x_v);
        v.reals(
            "u_c",
            "task target acceleration u_c of eqs (7), (14), m/s² (rad/s²)",
            self.u_c.as_slice(),
        );
        v.reals(
            "u_q",
            "joint target acceleration u_q of eq. (15), rad/s²",
            self.u_q.as_slice(),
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

/// Parameters of ICFT: the inner loop, the virtual trajectory, and the
/// controller's model of the robot (eq. 16's `M̂`, `ĝ`; its kinematics).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Icft<T: Real, const N: usize, R> {
    /// The impedance inner loop.
    pub inner: ImpedanceLoop<T, N>,
    /// The virtual trajectory of the force axis.
    pub trajectory: VirtualTrajectory<T>,
    /// The controller's model of the robot.
    pub model: R,
}

/// State of ICFT between control periods.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct IcftState<T: Real> {
    /// The last virtual position `x_v`, m.
    pub x_v: T,
}

impl<T: Real, const N: usize, R: Manipulator<T, N>> Controller<T, N> for Icft<T, N, R> {
    type State = IcftState<T>;
    type Reference = TaskReference<T, N>;
    type Internals = ImpedanceInternals<T, N>;

    /// `x_v` starts at the surface estimate `x_e`.
    fn init(&self, _: &Measurement<T, N>) -> IcftState<T> {
        IcftState {
            x_v: self.trajectory.x_e(),
        }
    }

    /// One control period: eq. (13) (or (12)) for `x_v`, then the inner loop.
    fn update(
        &self,
        state: &mut IcftState<T>,
        meas: &Measurement<T, N>,
        r: &TaskReference<T, N>,
    ) -> Output<T, N, ImpedanceInternals<T, N>> {
        let out = self.step(state, meas, r);
        Output {
            command: out.command(),
            internals: out.internals(state.x_v),
        }
    }
}

impl<T: Real, const N: usize, R: Manipulator<T, N>> Icft<T, N, R> {
    /// [`update`](Controller::update) with every figure of the inner loop.
    pub fn step(
        &self,
        state: &mut IcftState<T>,
        meas: &Measurement<T, N>,
        r: &TaskReference<T, N>,
    ) -> LoopOutput<T, N> {
        let model = &self.model;
        let axis = self.inner.force_axis();
        let f_e = model.task_force(&meas.q, &meas.wrench);
        let f_n = f_e.at(axis);
        let kinematics = (model.position(&meas.q), model.jacobian(&meas.q));
        let x_v = self.trajectory.position(r.f_d, f_n, kinematics.0.at(axis));
        if is_finite(x_v) {
            state.x_v = x_v;
        }
        self.inner
            .update_held(model, meas, &f_e, kinematics, r.x_d, r.xd_d, state.x_v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::virtual_trajectory::Stiffness;
    use crate::model::Planar2Link;
    use crate::plant::Wrench;
    use nalgebra::{Vector2, Vector3};

    fn force(x: f64, y: f64) -> Wrench<f64> {
        Wrench::from_force(Vector3::new(x, y, 0.0))
    }

    fn icft() -> Icft<f64, 2, Planar2Link<f64>> {
        let imp = Impedance::critically_damped(Vector2::new(2.5, 2.5), Vector2::new(250.0, 2500.0))
            .unwrap();
        Icft {
            inner: ImpedanceLoop::new(
                imp,
                0,
                Vector2::new(5000.0, 5000.0),
                Vector2::new(500.0, 500.0),
                1e-3,
            )
            .unwrap(),
            trajectory: VirtualTrajectory::new(250.0, 0.5, Stiffness::Unknown, 1e-6).unwrap(),
            model: Planar2Link::puma_560_links_2_3(),
        }
    }

    #[test]
    fn torque_realises_the_target_acceleration() {
        // With the exact model, τ − g − Cq̇ − Jᵀf_e = M·u_q and J·u_q + J̇q̇ = u_c.
        let arm = Planar2Link::<f64>::puma_560_links_2_3();
        let c = icft();
        let q = arm
            .inverse_kinematics(&Vector2::new(0.505, -0.3), true)
            .unwrap();
        let meas = Measurement {
            time: 0.0,
            q,
            qd: Vector2::new(0.2, -0.1),
            wrench: force(4.0, 0.8),
        };
        let r = TaskReference {
            f_d: 10.0,
            x_d: Vector2::new(0.0, -0.31),
            xd_d: Vector2::new(0.0, -0.1),
        };
        let mut s = IcftState::default();
        let out = c.step(&mut s, &meas, &r);
        let qdd = arm
            .mass_matrix(&q)
            .lu()
            .solve(
                &(out.tau
                    - arm.gravity(&q)
                    - arm.coriolis(&q, &meas.qd)
                    - arm.jacobian(&q).transpose() * Vector2::new(4.0, 0.8)),
            )
            .unwrap();
        let xdd = arm.jacobian(&q) * qdd + arm.jdot_qdot(&q, &meas.qd);
        assert!((xdd - out.u_c).norm() < 1e-9);
        // eq. (13): x_v = 0.5 + 10·(250·0.005 + 4)/(250·4) = 0.5525
        assert!((s.x_v - 0.5525).abs() < 1e-9);
        // eq. (7) on the force axis, by hand
        let x = out.x;
        let u_f = (50.0 * (0.0 - out.xd[0]) + 250.0 * (0.5525 - x[0]) - 4.0) / 2.5;
        assert!((out.u_c[0] - u_f).abs() < 1e-9);
        // eqs (6) + (14) on the position axis, by hand
        let (e, ed) = (-0.31 - x[1], -0.1 - out.xd[1]);
        let b = 2.0 * (2.5f64 * 2500.0).sqrt();
        let u_pc = (b * ed + 2500.0 * e - 0.8) / 2.5 + 5000.0 * e + 500.0 * ed;
        assert!((out.u_c[1] - u_pc).abs() < 1e-9);
        assert!(!out.singular && !out.invalid_input);
    }

    #[test]
    fn nan_measurement_gives_finite_torque() {
        let arm = Planar2Link::<f64>::puma_560_links_2_3();
        let c = icft();
        let q = Vector2::new(-0.5, 1.0);
        let meas = Measurement {
            time: 0.0,
            q,
            qd: Vector2::zeros(),
            wrench: force(f64::NAN, 0.0),
        };
        let r = TaskReference {
            f_d: 10.0,
            x_d: Vector2::zeros(),
            xd_d: Vector2::zeros(),
        };
        let out = c.step(&mut IcftState::default(), &meas, &r);
        assert!(out.invalid_input);
        assert_eq!(out.tau, arm.gravity(&q));
    }

    #[test]
    fn singular_jacobian_uses_damped_inverse() {
        let c = icft();
        let meas = Measurement {
            time: 0.0,
            q: Vector2::new(0.0, 0.0),
            qd: Vector2::zeros(),
            wrench: Wrench::zero(),
        };
        let r = TaskReference {
            f_d: 1.0,
            x_d: Vector2::new(0.0, 0.01),
            xd_d: Vector2::zeros(),
        };
        let out = c.step(&mut IcftState::default(), &meas, &r);
        assert!(out.singular);
        assert!(out.tau.iter().all(|t| t.is_finite()));
    }
}
