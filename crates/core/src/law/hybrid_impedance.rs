//! Hybrid impedance control, [RobustAdaptiveImpedance] eqs (18)-(20): the
//! task split into a position-controlled subspace, where the target
//! impedance relates the tool's motion to the contact force, and a
//! force-controlled one, where a target impedance with zero stiffness is
//! driven by the force error; both realised by resolved-acceleration
//! inverse dynamics (eq. 16 with the task formalism).
//!
//! ```text
//! τ   = M̂(q)·J⁻¹·(a − J̇·q̇) + Ĉ(q, q̇)·q̇ + ĝ(q) + Jᵀ·f                     (18)
//! a_p = ẍ_d + D⁻¹·(B·Δẋ + K·Δx − f),   Δx = x_d − x, Δẋ = ẋ_d − ẋ       (19)
//! a_f = D⁻¹·(B·Δẋ + (f_d − f))                                          (20)
//! ```
//!
//! Eq. (20) is damaged in the text we have ("f (fa−1)"); it is read as the
//! target impedance of eq. (22) in acceleration form: `D·ẍ + B·(ẋ − ẋ_d)
//! = f_d − f` (zero stiffness, the free integrator that gives no
//! steady-state force error).

use nalgebra::SVector;

use crate::controller::{Controller, Output, TaskReference};
use crate::error::{check, ParamError};
use crate::law::impedance::Impedance;
use crate::linalg::solve_damped;
use crate::linalg::Elem;
use crate::model::Manipulator;
use crate::plant::{Command, Measurement};
use crate::real::{is_finite, Real};
use crate::record::{Record, Visitor};

/// Parameters of hybrid impedance control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridImpedance<T: Real, const N: usize, R> {
    force_axis: usize,
    impedance: Impedance<T, N>,
    singular_damping: T,
    /// The controller's model of the robot.
    pub model: R,
}

impl<T: Real, const N: usize, R> HybridImpedance<T, N, R> {
    /// The force-controlled axis `force_axis < N` (the selection `S`), the
    /// target impedance `D, B, K` per axis (the force axis's `K` unused:
    /// zero stiffness), `singular_damping > 0`.
    pub fn new(
        force_axis: usize,
        impedance: Impedance<T, N>,
        singular_damping: T,
        model: R,
    ) -> Result<Self, ParamError> {
        if force_axis >= N {
            return Err(ParamError::out_of_range("force_axis"));
        }
        check::positive(singular_damping, "singular_damping")?;
        Ok(Self {
            force_axis,
            impedance,
            singular_damping,
            model,
        })
    }
}

/// What the law reports each period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridImpedanceInternals<T: Real, const N: usize> {
    /// Force error `f_d − f`, N.
    pub force_error: T,
    /// Task acceleration `a` (eqs 19-20), m/s².
    pub a: SVector<T, N>,
    /// The Jacobian was singular.
    pub singular: bool,
    /// The measurement held NaN or infinity: zero torque plus gravity.
    pub invalid_input: bool,
}

impl<T: Real, const N: usize> Record<T> for HybridImpedanceInternals<T, N> {
    fn visit(&self, v: &mut dyn Visitor<T>) {
        v.real("force_error", "force error f_d − f, N", self.force_error);
        v.reals(
            "a",
            "task acceleration a, eqs (19)-(20), m/s²",
            self.a.as_slice(),
        );
        v.flag(
            "singular",
            "the Jacobian was singular: damped least squares used",
            self.singular,
        );
        v.flag(
            "invalid_input",
            "the measurement held NaN or infinity: gravity only",
            self.invalid_input,
        );
    }
}

impl<T: Real, const N: usize, R: Manipulator<T, N>> Controller<T, N> for HybridImpedance<T, N, R> {
    type State = ();
    type Reference = TaskReference<T, N>;
    type Internals = HybridImpedanceInternals<T, N>;

    fn init(&self, _: &Measurement<T, N>) {}

    fn update(
        &self,
        _: &mut (),
        meas: &Measurement<T, N>,
        r: &TaskReference<T, N>,
    ) -> Output<T, N, Self::Internals> {
        let (q, qd) = (meas.q, meas.qd);
        let f = self.model.task_force(&q, &meas.wrench);
        let valid = meas.is_finite()
            && f.iter().all(|v| is_finite(*v))
            && is_finite(r.f_d)
            && r.x_d.iter().chain(r.xd_d.iter()).all(|v| is_finite(*v));
        if !valid {
            return Output {
                command: Command::Torque(self.model.gravity(&q)),
                internals: HybridImpedanceInternals {
                    force_error: T::zero(),
                    a: SVector::zeros(),
                    singular: false,
                    invalid_input: true,
                },
            };
        }
        let j = self.model.jacobian(&q);
        let x = self.model.position(&q);
        let xd = j * qd;
        let (m, b, k) = (
            self.impedance.m_d(),
            self.impedance.b_d(),
            self.impedance.k_d(),
        );
        let fa = self.force_axis;
        let e_f = r.f_d - f.at(fa);
        let mut a = SVector::<T, N>::zeros();
        for (i, out) in a.iter_mut().enumerate() {
            let dxd = r.xd_d.at(i) - xd.at(i);
            *out = if i == fa {
                // [RobustAdaptiveImpedance] eq. (20), read as eq. (22): D·ẍ + B·(ẋ − ẋ_d) = f_d − f
                (b.at(i) * dxd + e_f) / m.at(i)
            } else {
                // eq. (19): a_p = ẍ_d + D⁻¹·(B·Δẋ + K·Δx − f) (ẍ_d = 0: the references are
                // positions and velocities)
                (b.at(i) * dxd + k.at(i) * (r.x_d.at(i) - x.at(i)) - f.at(i)) / m.at(i)
            };
        }
        // eq. (18): τ = M̂·J⁻¹·(a − J̇·q̇) + Ĉ·q̇ + ĝ + Jᵀ·f
        let rhs = a - self.model.jdot_qdot(&q, &qd);
        let (qdd, singular) = solve_damped(&j, &rhs, self.singular_damping);
        let tau = self.model.mass_matrix(&q) * qdd
            + self.model.coriolis(&q, &qd)
            + self.model.gravity(&q)
            + j.transpose() * f;
        Output {
            command: Command::Torque(tau),
            internals: HybridImpedanceInternals {
                force_error: e_f,
                a,
                singular,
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
    use nalgebra::{Vector2, Vector3};

    #[test]
    fn eqs_18_to_20_by_hand() {
        let arm = Planar2Link::<f64>::puma_560_links_2_3();
        let imp = Impedance::new(
            Vector2::new(2.0, 4.0),
            Vector2::new(10.0, 20.0),
            Vector2::new(0.0, 400.0),
        )
        .unwrap();
        let c = HybridImpedance::new(0, imp, 1e-6, arm).unwrap();
        let q = arm
            .inverse_kinematics(&Vector2::new(0.5, -0.3), true)
            .unwrap();
        let qd = Vector2::new(0.1, -0.2);
        let meas = Measurement {
            time: 0.0,
            q,
            qd,
            wrench: Wrench::from_force(Vector3::new(8.0, 1.0, 0.0)),
        };
        let r = TaskReference {
            f_d: 10.0,
            x_d: Vector2::new(0.5, -0.31),
            xd_d: Vector2::zeros(),
        };
        let out = c.update(&mut (), &meas, &r);
        let xd = arm.jacobian(&q) * qd;
        // a_f = (B·(0 − ẋ) + (10 − 8))/D, a_p = (B·(0 − ẏ) + K·(−0.31 − y) − f_y)/D
        let y = arm.position(&q)[1];
        assert!((out.internals.a[0] - (-10.0 * xd[0] + 2.0) / 2.0).abs() < 1e-12);
        assert!(
            (out.internals.a[1] - (-20.0 * xd[1] + 400.0 * (-0.31 - y) - 1.0) / 4.0).abs() < 1e-9
        );
        // the arm's acceleration from τ (exact model, contact force as J^T f) is a
        let Command::Torque(tau) = out.command else {
            panic!("a torque")
        };
        let f = Vector2::new(8.0, 1.0);
        let j = arm.jacobian(&q);
        let qdd = arm.mass_matrix(&q).try_inverse().unwrap()
            * (tau - arm.coriolis(&q, &qd) - arm.gravity(&q) - j.transpose() * f);
        let acc = j * qdd + arm.jdot_qdot(&q, &qd);
        assert!((acc - out.internals.a).norm() < 1e-6, "{acc}");
        assert!(HybridImpedance::new(2, imp, 1e-6, arm).is_err());
    }
}
