//! Proportional force control through a position interface: the fixed-gain
//! "P controller" that [RobustAdaptiveImpedance] (section 7) compares its
//! adaptive law against, on robots that take joint position set-points.
//!
//! Along the force axis the desired task velocity is proportional to the
//! force error, eq. (31) with fixed gains `θ = [k_pf, 0]` and no auxiliary
//! signal (`l_f = 0`); along the other task axes the position reference is
//! tracked with a proportional gain; the task velocity is resolved to the
//! joints and integrated into the joint position set-point:
//!
//! ```text
//! ẋ_c,f = k_pf·(f_d − f_n)                        force axis, eq. (31), fixed gains
//! ẋ_c,i = ẋ_d,i + k_p,i·(x_d,i − x_i)              the other axes
//! q_c(k) = q_c(k−1) + T·J(q)⁻¹·sat(ẋ_c)           resolved rate, |ẋ_c,i| ≤ v_max
//! ```
//!
//! Against a wall of stiffness `k_e` and an ideal position loop the force
//! obeys `ḟ_n = k_e·k_pf·(f_d − f_n)`: a first-order lag of time constant
//! `1/(k_e·k_pf)` and no steady-state error (the integration of `ẋ_c` is the
//! free integrator De Schutter's result asks for). The law is this crate's
//! smallest complete controller, and the example of how one is written.

use nalgebra::SVector;

use crate::controller::{Controller, Output, TaskReference};
use crate::error::{check, ParamError};
use crate::linalg::solve_damped;
use crate::linalg::Elem;
use crate::model::Manipulator;
use crate::plant::{Command, Measurement};
use crate::real::{is_finite, Real};
use crate::record::{Record, Visitor};

/// Parameters of proportional force control through a position interface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceP<T: Real, const N: usize, R> {
    force_axis: usize,
    k_pf: T,
    k_p: SVector<T, N>,
    max_speed: T,
    period: T,
    singular_damping: T,
    /// The controller's model of the robot (its kinematics).
    pub model: R,
}

impl<T: Real, const N: usize, R> ForceP<T, N, R> {
    /// `force_axis < N`; force gain `k_pf > 0` (m/(N·s), [RobustAdaptiveImpedance]:
    /// 8 mm/(N·s)); position gains `k_p >= 0` on the other axes (1/s, the
    /// force axis's entry unused); the largest task speed per axis
    /// `max_speed > 0` (m/s, or rad/s on rotational axes); the control
    /// `period > 0` (s); `singular_damping > 0` for the damped
    /// least-squares inverse of `J` near singularities.
    pub fn new(
        force_axis: usize,
        k_pf: T,
        k_p: SVector<T, N>,
        max_speed: T,
        period: T,
        singular_damping: T,
        model: R,
    ) -> Result<Self, ParamError> {
        if force_axis >= N {
            return Err(ParamError::out_of_range("force_axis"));
        }
        check::positive(k_pf, "k_pf")?;
        check::each(&k_p, "k_p", check::non_negative)?;
        check::positive(max_speed, "max_speed")?;
        check::positive(period, "period")?;
        check::positive(singular_damping, "singular_damping")?;
        Ok(Self {
            force_axis,
            k_pf,
            k_p,
            max_speed,
            period,
            singular_damping,
            model,
        })
    }

    /// The force-controlled task axis.
    pub fn force_axis(&self) -> usize {
        self.force_axis
    }
}

/// State: the joint position set-point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForcePState<T: Real, const N: usize> {
    /// The set-point `q_c` sent last, rad.
    pub q_c: SVector<T, N>,
}

/// What the law reports each period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForcePInternals<T: Real, const N: usize> {
    /// Force error `f_d − f_n`, N.
    pub force_error: T,
    /// Task velocity command `sat(ẋ_c)`, m/s (rad/s).
    pub xd_c: SVector<T, N>,
    /// Joint position set-point `q_c`, rad.
    pub q_c: SVector<T, N>,
    /// The Jacobian was singular (damped least squares used).
    pub singular: bool,
    /// The measurement held NaN or infinity: the set-point was held.
    pub invalid_input: bool,
}

impl<T: Real, const N: usize> Record<T> for ForcePInternals<T, N> {
    fn visit(&self, v: &mut dyn Visitor<T>) {
        v.real("force_error", "force error f_d − f_n, N", self.force_error);
        v.reals(
            "xd_c",
            "task velocity command ẋ_c, eq. (31) on the force axis, m/s (rad/s)",
            self.xd_c.as_slice(),
        );
        v.reals(
            "q_c",
            "joint position set-point q_c, rad",
            self.q_c.as_slice(),
        );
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

impl<T: Real, const N: usize, R: Manipulator<T, N>> Controller<T, N> for ForceP<T, N, R> {
    type State = ForcePState<T, N>;
    type Reference = TaskReference<T, N>;
    type Internals = ForcePInternals<T, N>;

    /// The set-point starts where the robot is.
    fn init(&self, meas: &Measurement<T, N>) -> Self::State {
        ForcePState { q_c: meas.q }
    }

    fn update(
        &self,
        state: &mut Self::State,
        meas: &Measurement<T, N>,
        r: &TaskReference<T, N>,
    ) -> Output<T, N, Self::Internals> {
        let q = meas.q;
        let f_e = self.model.task_force(&q, &meas.wrench);
        let valid = meas.is_finite()
            && f_e.iter().all(|v| is_finite(*v))
            && is_finite(r.f_d)
            && r.x_d.iter().chain(r.xd_d.iter()).all(|v| is_finite(*v));
        let mut internals = ForcePInternals {
            force_error: T::zero(),
            xd_c: SVector::zeros(),
            q_c: state.q_c,
            singular: false,
            invalid_input: !valid,
        };
        if valid {
            let x = self.model.position(&q);
            let j = self.model.jacobian(&q);
            let e_f = r.f_d - f_e.at(self.force_axis);
            let mut xd_c = SVector::<T, N>::zeros();
            for i in 0..N {
                let v = if i == self.force_axis {
                    // [RobustAdaptiveImpedance] eq. (31), fixed gains: ẋ_d = k_pf·e_f
                    self.k_pf * e_f
                } else {
                    r.xd_d.at(i) + self.k_p.at(i) * (r.x_d.at(i) - x.at(i))
                };
                xd_c.put(i, v.max(-self.max_speed).min(self.max_speed));
            }
            let (qd_c, singular) = solve_damped(&j, &xd_c, self.singular_damping);
            if qd_c.iter().all(|v| is_finite(*v)) {
                state.q_c += qd_c * self.period;
            }
            internals = ForcePInternals {
                force_error: e_f,
                xd_c,
                q_c: state.q_c,
                singular,
                invalid_input: false,
            };
        }
        Output {
            command: Command::Position(state.q_c),
            internals,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Planar2Link;
    use crate::plant::Wrench;
    use nalgebra::{Vector2, Vector3};

    fn law() -> ForceP<f64, 2, Planar2Link<f64>> {
        ForceP::new(
            0,
            0.008,
            Vector2::new(0.0, 10.0),
            0.1,
            1e-3,
            1e-3,
            Planar2Link::puma_560_links_2_3(),
        )
        .unwrap()
    }

    #[test]
    fn the_set_point_moves_by_the_resolved_task_velocity() {
        let c = law();
        let arm = c.model;
        let q = arm
            .inverse_kinematics(&Vector2::new(0.5, -0.3), true)
            .unwrap();
        let meas = Measurement {
            time: 0.0,
            q,
            qd: Vector2::zeros(),
            wrench: Wrench::from_force(Vector3::new(4.0, 0.0, 0.0)),
        };
        let mut s = c.init(&meas);
        assert_eq!(s.q_c, q);
        let r = TaskReference {
            f_d: 10.0,
            x_d: Vector2::new(0.0, -0.31),
            xd_d: Vector2::new(0.0, 0.002),
        };
        let out = c.update(&mut s, &meas, &r);
        // ẋ_c = [0.008·6, 0.002 + 10·(−0.01)] = [0.048, −0.098] m/s
        let xd_c = out.internals.xd_c;
        assert!(
            (xd_c[0] - 0.048).abs() < 1e-12 && (xd_c[1] + 0.098).abs() < 1e-12,
            "{xd_c}"
        );
        let Command::Position(q_c) = out.command else {
            panic!("a position command")
        };
        // J·(q_c − q)/T = ẋ_c
        let back = arm.jacobian(&q) * (q_c - q) / 1e-3;
        assert!((back - xd_c).norm() < 1e-9, "{back}");
        assert!((out.internals.force_error - 6.0).abs() < 1e-12);
        // the speed limit
        let far = TaskReference { f_d: 1000.0, ..r };
        let out = c.update(&mut c.init(&meas), &meas, &far);
        assert_eq!(out.internals.xd_c[0], 0.1);
    }

    #[test]
    fn a_bad_measurement_holds_the_set_point() {
        let c = law();
        let q = Vector2::new(-0.5, 1.0);
        let mut meas = Measurement {
            time: 0.0,
            q,
            qd: Vector2::zeros(),
            wrench: Wrench::zero(),
        };
        let mut s = c.init(&meas);
        meas.wrench.force.x = f64::NAN;
        let r = TaskReference {
            f_d: 10.0,
            x_d: Vector2::zeros(),
            xd_d: Vector2::zeros(),
        };
        let out = c.update(&mut s, &meas, &r);
        assert!(out.internals.invalid_input);
        assert_eq!(out.command, Command::Position(q));
        assert!(ForceP::new(2, 1.0, Vector2::zeros(), 1.0, 1e-3, 1e-3, c.model).is_err());
        assert_eq!(
            ForceP::new(0, -1.0, Vector2::zeros(), 1.0, 1e-3, 1e-3, c.model).unwrap_err(),
            ParamError::not_positive("k_pf").got(-1.0)
        );
    }
}
