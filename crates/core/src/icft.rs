//! Impedance control with force tracking (ICFT), seed 000 section 3.2.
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

use crate::error::{check, ParamError};
use crate::impedance::Impedance;
use crate::linalg::solve_damped;
use crate::model::Manipulator;
use crate::plant::Measurement;
use crate::real::{is_finite, Real};
use crate::virtual_trajectory::VirtualTrajectory;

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
    /// Virtual velocity `ẋ_v`, m/s (seed 000 takes it as zero).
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
    /// gravity torque at the last finite pose, or zero.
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
            return Err(ParamError::OutOfRange("force_axis"));
        }
        for i in 0..N {
            check::non_negative(kp[i], "kp")?;
            check::non_negative(kd[i], "kd")?;
        }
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
    /// `ẋ_v = 0`, as seed 000 takes it (a measured `ẋ_v` would be mostly
    /// sensor noise), in ICFT and in the predictive controller's model alike.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn update_held<M: Manipulator<T, N>>(
        &self,
        model: &M,
        meas: &Measurement<T, N>,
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
        self.update_with(model, meas, &r, kinematics)
    }

    /// Eqs (7), (14), (15), (16) for one control period.
    pub fn update<M: Manipulator<T, N>>(
        &self,
        model: &M,
        meas: &Measurement<T, N>,
        r: &LoopReference<T, N>,
    ) -> LoopOutput<T, N> {
        let kinematics = (model.position(&meas.q), model.jacobian(&meas.q));
        self.update_with(model, meas, r, kinematics)
    }

    /// [`update`](Self::update) with the task position and Jacobian at
    /// `meas.q` already computed (`model.position`, `model.jacobian`): the
    /// outer loops need them first, and the forward kinematics of a chain is
    /// not free.
    pub(crate) fn update_with<M: Manipulator<T, N>>(
        &self,
        model: &M,
        meas: &Measurement<T, N>,
        r: &LoopReference<T, N>,
        (x, j): (SVector<T, N>, SMatrix<T, N, N>),
    ) -> LoopOutput<T, N> {
        let q = meas.q;
        let qd = meas.qd;
        let f_e = meas.force;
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
        for i in 0..N {
            if i == self.force_axis {
                // seed 000, eq. (7): u_f = m_d⁻¹(b_d(ẋ_v − ẋ) + k_d(x_v − x) − f_n)
                u_c[i] = self
                    .impedance
                    .axis_acceleration(i, r.x_v - x[i], r.xd_v - xd[i], f_e[i]);
            } else {
                let e = r.x_d[i] - x[i];
                let e_dot = r.xd_d[i] - xd[i];
                // seed 000, eq. (6) on a position axis, then the PD compensation of eq. (14)
                let u_p = self.impedance.axis_acceleration(i, e, e_dot, f_e[i]);
                u_c[i] = u_p + self.kp[i] * e + self.kd[i] * e_dot;
            }
        }
        // seed 000, eq. (15): u_q = J⁻¹(u_c − J̇q̇)
        let rhs = u_c - model.jdot_qdot(&q, &qd);
        let (u_q, singular) = solve_damped(&j, &rhs, self.singular_damping);
        // seed 000, eq. (16): τ = M̂ u_q + ĝ + Jᵀ f_e (+ Ĉq̇ if the model has it)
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

/// Parameters of ICFT: the inner loop and the virtual trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Icft<T: Real, const N: usize> {
    /// The impedance inner loop.
    pub inner: ImpedanceLoop<T, N>,
    /// The virtual trajectory of the force axis.
    pub trajectory: VirtualTrajectory<T>,
}

/// The desired force and motion of one control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IcftReference<T: Real, const N: usize> {
    /// Desired contact force `f_d` along the force axis, N.
    pub f_d: T,
    /// Desired task position `x_d` (force-axis entry unused), m.
    pub x_d: SVector<T, N>,
    /// Desired task velocity `ẋ_d` (force-axis entry unused), m/s.
    pub xd_d: SVector<T, N>,
}

/// State of ICFT between control periods.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct IcftState<T: Real> {
    /// The last virtual position `x_v`, m.
    pub x_v: T,
}

impl<T: Real, const N: usize> Icft<T, N> {
    /// One control period: eq. (13) (or (12)) for `x_v`, then the inner loop.
    pub fn update<M: Manipulator<T, N>>(
        &self,
        model: &M,
        state: &mut IcftState<T>,
        meas: &Measurement<T, N>,
        r: &IcftReference<T, N>,
    ) -> LoopOutput<T, N> {
        let axis = self.inner.force_axis();
        let f_n = meas.force[axis];
        let kinematics = (model.position(&meas.q), model.jacobian(&meas.q));
        let x_v = self.trajectory.position(r.f_d, f_n, kinematics.0[axis]);
        if is_finite(x_v) {
            state.x_v = x_v;
        }
        self.inner
            .update_held(model, meas, kinematics, r.x_d, r.xd_d, state.x_v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Planar2Link;
    use crate::virtual_trajectory::Stiffness;
    use nalgebra::Vector2;

    fn icft() -> Icft<f64, 2> {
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
            force: Vector2::new(4.0, 0.8),
        };
        let r = IcftReference {
            f_d: 10.0,
            x_d: Vector2::new(0.0, -0.31),
            xd_d: Vector2::new(0.0, -0.1),
        };
        let mut s = IcftState::default();
        let out = c.update(&arm, &mut s, &meas, &r);
        let qdd = arm
            .mass_matrix(&q)
            .lu()
            .solve(
                &(out.tau
                    - arm.gravity(&q)
                    - arm.coriolis(&q, &meas.qd)
                    - arm.jacobian(&q).transpose() * meas.force),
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
            force: Vector2::new(f64::NAN, 0.0),
        };
        let r = IcftReference {
            f_d: 10.0,
            x_d: Vector2::zeros(),
            xd_d: Vector2::zeros(),
        };
        let out = c.update(&arm, &mut IcftState::default(), &meas, &r);
        assert!(out.invalid_input);
        assert_eq!(out.tau, arm.gravity(&q));
    }

    #[test]
    fn singular_jacobian_uses_damped_inverse() {
        let arm = Planar2Link::<f64>::puma_560_links_2_3();
        let c = icft();
        let meas = Measurement {
            time: 0.0,
            q: Vector2::new(0.0, 0.0),
            qd: Vector2::zeros(),
            force: Vector2::zeros(),
        };
        let r = IcftReference {
            f_d: 1.0,
            x_d: Vector2::new(0.0, 0.01),
            xd_d: Vector2::zeros(),
        };
        let out = c.update(&arm, &mut IcftState::default(), &meas, &r);
        assert!(out.singular);
        assert!(out.tau.iter().all(|t| t.is_finite()));
    }
}
