//! Manipulator models for model-based control.
//!
//! The inverse-dynamics inner loop of [BaptistaPredictive] (eqs 15-16) is written against
//! [`Manipulator`]; the core implements it for the analytic planar 2-link arm
//! ([`Planar2Link`]) so an embedded controller needs nothing else. The task
//! space has as many coordinates as the robot has joints (square Jacobian).

use nalgebra::{SMatrix, SVector, Vector2};

use crate::error::{check, ParamError};
use crate::linalg::Elem;
use crate::plant::Wrench;
use crate::real::{c, Real};

/// Rigid-body model of an `N`-joint manipulator, with an `N`-dimensional task
/// space at its tool point (eq. 1 of [BaptistaPredictive] without friction).
pub trait Manipulator<T: Real, const N: usize> {
    /// Joint-space inertia `M(q)`.
    fn mass_matrix(&self, q: &SVector<T, N>) -> SMatrix<T, N, N>;
    /// Centripetal and Coriolis torques `C(q, q̇)·q̇`.
    fn coriolis(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, N>;
    /// Gravity torques `g(q)`.
    fn gravity(&self, q: &SVector<T, N>) -> SVector<T, N>;
    /// Task-space position of the tool point.
    fn position(&self, q: &SVector<T, N>) -> SVector<T, N>;
    /// Task-space Jacobian `J(q)`: `ẋ = J·q̇`.
    fn jacobian(&self, q: &SVector<T, N>) -> SMatrix<T, N, N>;
    /// The velocity-product term `J̇(q)·q̇` of `ẍ = J·q̈ + J̇·q̇`.
    fn jdot_qdot(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, N>;
    /// The sensor's `wrench` as the task-space force `f_e` the laws work
    /// with (the force the tool exerts, one entry per task coordinate, the
    /// dual of [`position`](Self::position)'s coordinates), at joint positions `q`.
    fn task_force(&self, q: &SVector<T, N>, wrench: &Wrench<T>) -> SVector<T, N>;
}

/// The controller's estimate of a real manipulator: the inertia scaled by
/// `inertia_scale`, gravity by `gravity_scale`, Coriolis terms kept or
/// dropped. Kinematics are the model's own. [BaptistaPredictive] uses 0.8, 0.8 and no
/// Coriolis for the inner loop of eq. (16).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimated<M> {
    /// The exact model.
    pub model: M,
    /// Factor on `M(q)`.
    pub inertia_scale: f64,
    /// Factor on `g(q)`.
    pub gravity_scale: f64,
    /// Factor on `C(q, q̇)·q̇` (0 to neglect it).
    pub coriolis_scale: f64,
}

impl<T: Real, const N: usize, M: Manipulator<T, N>> Manipulator<T, N> for Estimated<M> {
    fn mass_matrix(&self, q: &SVector<T, N>) -> SMatrix<T, N, N> {
        self.model.mass_matrix(q) * c::<T>(self.inertia_scale)
    }
    fn coriolis(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, N> {
        self.model.coriolis(q, qd) * c::<T>(self.coriolis_scale)
    }
    fn gravity(&self, q: &SVector<T, N>) -> SVector<T, N> {
        self.model.gravity(q) * c::<T>(self.gravity_scale)
    }
    fn position(&self, q: &SVector<T, N>) -> SVector<T, N> {
        self.model.position(q)
    }
    fn jacobian(&self, q: &SVector<T, N>) -> SMatrix<T, N, N> {
        self.model.jacobian(q)
    }
    fn jdot_qdot(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, N> {
        self.model.jdot_qdot(q, qd)
    }
    fn task_force(&self, q: &SVector<T, N>, wrench: &Wrench<T>) -> SVector<T, N> {
        self.model.task_force(q, wrench)
    }
}

/// A planar arm of two revolute joints in a vertical plane.
///
/// Joint 1 turns about the base's z axis, measured from the +x axis; joint 2
/// is the relative angle of link 2 to link 1. The tool point is the end of
/// link 2: `x = l1·cos q1 + l2·cos(q1 + q2)`, `y = l1·sin q1 + l2·sin(q1 + q2)`.
/// Gravity acts along −y. The force sensor is taken to report in the base
/// frame (`f_x`, `f_y` in the arm's plane), as the simulator does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planar2Link<T: Real> {
    /// Link lengths `l1`, `l2`, m.
    pub length: [T; 2],
    /// Link masses `m1`, `m2`, kg.
    pub mass: [T; 2],
    /// Distance of each link's centre of mass from its proximal joint, m.
    pub com: [T; 2],
    /// Each link's moment of inertia about its centre of mass (z axis), kg·m².
    pub inertia: [T; 2],
    /// Gravitational acceleration (along −y), m/s².
    pub gravity: T,
}

impl<T: Real> Planar2Link<T> {
    /// A validated arm: lengths and masses `> 0`, centres of mass within the
    /// links, inertias `>= 0`, gravity `>= 0`.
    pub fn new(
        length: [T; 2],
        mass: [T; 2],
        com: [T; 2],
        inertia: [T; 2],
        gravity: T,
    ) -> Result<Self, ParamError> {
        for i in 0..2 {
            let at = |e: ParamError| e.at(i);
            check::positive(length.at(i), "length").map_err(at)?;
            check::positive(mass.at(i), "mass").map_err(at)?;
            check::non_negative(com.at(i), "com").map_err(at)?;
            if com.at(i) > length.at(i) {
                return Err(ParamError::out_of_range("com").at(i).got(com.at(i)));
            }
            check::non_negative(inertia.at(i), "inertia").map_err(at)?;
        }
        check::non_negative(gravity, "gravity")?;
        Ok(Self {
            length,
            mass,
            com,
            inertia,
            gravity,
        })
    }

    /// Links 2 and 3 of the PUMA 560 as [BaptistaPredictive] and [MarquesFuzzyAdaptive] give them:
    /// `m1 = 15.91 kg`, `m2 = 11.86 kg`, `l1 = l2 = 0.432 m`, `g = 9.81 m/s²`.
    /// The papers give no centres of mass or inertias; this assumes uniform
    /// slender rods: centre of mass at mid-length, `I = m·l²/12`.
    pub fn puma_560_links_2_3() -> Self {
        Self::uniform_rods([c(0.432), c(0.432)], [c(15.91), c(11.86)], c(9.81))
    }

    /// Two uniform slender rods: centre of mass at mid-length, `I = m·l²/12`.
    pub fn uniform_rods(length: [T; 2], mass: [T; 2], gravity: T) -> Self {
        let half = c::<T>(0.5);
        let twelfth = c::<T>(1.0 / 12.0);
        Self {
            length,
            mass,
            com: [length[0] * half, length[1] * half],
            inertia: [
                mass[0] * length[0] * length[0] * twelfth,
                mass[1] * length[1] * length[1] * twelfth,
            ],
            gravity,
        }
    }

    /// Joint angles that put the tool point at `p`, elbow up (`q2 < 0`) or
    /// down (`q2 > 0`); `None` when `p` is out of reach.
    pub fn inverse_kinematics(&self, p: &Vector2<T>, elbow_up: bool) -> Option<Vector2<T>> {
        let [l1, l2] = self.length;
        let r2 = p.x * p.x + p.y * p.y;
        let cos_q2 = (r2 - l1 * l1 - l2 * l2) / (c::<T>(2.0) * l1 * l2);
        if !(cos_q2 >= -T::one() && cos_q2 <= T::one()) {
            return None;
        }
        let mut q2 = cos_q2.acos();
        if elbow_up {
            q2 = -q2;
        }
        let q1 = p.y.atan2(p.x) - (l2 * q2.sin()).atan2(l1 + l2 * q2.cos());
        Some(Vector2::new(q1, q2))
    }

    /// Potential energy `V(q)` with zero at the base height, J.
    pub fn potential_energy(&self, q: &Vector2<T>) -> T {
        let [m1, m2] = self.mass;
        let [lc1, lc2] = self.com;
        let l1 = self.length[0];
        let (s1, s12) = (q[0].sin(), (q[0] + q[1]).sin());
        self.gravity * (m1 * lc1 * s1 + m2 * (l1 * s1 + lc2 * s12))
    }

    /// Kinetic energy `½·q̇ᵀ·M(q)·q̇`, J.
    pub fn kinetic_energy(&self, q: &Vector2<T>, qd: &Vector2<T>) -> T {
        c::<T>(0.5) * qd.dot(&(self.mass_matrix(q) * qd))
    }
}

/// The sines and cosines a [`Planar2Link`]'s terms take at one configuration,
/// computed once ([`new`](Self::new)) for the several terms of one instant:
/// the simulator's right-hand side needs the tool's position, the Jacobian,
/// `M`, `C·q̇` and `g` at the same `q`. Each `*_at` term from it is the
/// [`Manipulator`] method's, to the bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planar2Trig<T> {
    /// `sin q1`.
    pub s1: T,
    /// `cos q1`.
    pub c1: T,
    /// `sin q2`.
    pub s2: T,
    /// `cos q2`.
    pub c2: T,
    /// `sin(q1 + q2)`.
    pub s12: T,
    /// `cos(q1 + q2)`.
    pub c12: T,
}

impl<T: Real> Planar2Trig<T> {
    /// The sines and cosines at `q`.
    #[inline]
    pub fn new(q: &Vector2<T>) -> Self {
        let q12 = q[0] + q[1];
        Self {
            s1: q[0].sin(),
            c1: q[0].cos(),
            s2: q[1].sin(),
            c2: q[1].cos(),
            s12: q12.sin(),
            c12: q12.cos(),
        }
    }

    /// The sines and cosines of `q1` and `q1 + q2` only (`s2`, `c2` left 0):
    /// what the tool's position and the Jacobian take, without the two calls
    /// they do not need.
    #[inline]
    fn links(q: &Vector2<T>) -> Self {
        let q12 = q[0] + q[1];
        Self {
            s1: q[0].sin(),
            c1: q[0].cos(),
            s2: T::zero(),
            c2: T::zero(),
            s12: q12.sin(),
            c12: q12.cos(),
        }
    }
}

impl<T: Real> Planar2Link<T> {
    /// [`Manipulator::mass_matrix`] at the configuration of `t`.
    #[inline]
    pub fn mass_matrix_at(&self, t: &Planar2Trig<T>) -> SMatrix<T, 2, 2> {
        self.mass_matrix_c(t.c2)
    }

    /// [`Manipulator::coriolis`] at the configuration of `t`.
    #[inline]
    pub fn coriolis_at(&self, t: &Planar2Trig<T>, qd: &Vector2<T>) -> Vector2<T> {
        self.coriolis_s(t.s2, qd)
    }

    /// [`Manipulator::gravity`] at the configuration of `t`.
    #[inline]
    pub fn gravity_at(&self, t: &Planar2Trig<T>) -> Vector2<T> {
        self.gravity_c(t.c1, t.c12)
    }

    /// [`Manipulator::position`] at the configuration of `t`.
    #[inline]
    pub fn position_at(&self, t: &Planar2Trig<T>) -> Vector2<T> {
        let [l1, l2] = self.length;
        Vector2::new(l1 * t.c1 + l2 * t.c12, l1 * t.s1 + l2 * t.s12)
    }

    /// [`Manipulator::jacobian`] at the configuration of `t`.
    #[inline]
    pub fn jacobian_at(&self, t: &Planar2Trig<T>) -> SMatrix<T, 2, 2> {
        let [l1, l2] = self.length;
        let (s1, c1, s12, c12) = (t.s1, t.c1, t.s12, t.c12);
        SMatrix::<T, 2, 2>::new(-l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12)
    }

    #[inline]
    fn mass_matrix_c(&self, c2: T) -> SMatrix<T, 2, 2> {
        let [m1, m2] = self.mass;
        let [lc1, lc2] = self.com;
        let [i1, i2] = self.inertia;
        let l1 = self.length[0];
        let two = c::<T>(2.0);
        let m22 = m2 * lc2 * lc2 + i2;
        let m12 = m22 + m2 * l1 * lc2 * c2;
        let m11 = m1 * lc1 * lc1 + i1 + m2 * (l1 * l1 + lc2 * lc2 + two * l1 * lc2 * c2) + i2;
        SMatrix::<T, 2, 2>::new(m11, m12, m12, m22)
    }

    #[inline]
    fn coriolis_s(&self, s2: T, qd: &Vector2<T>) -> Vector2<T> {
        let h = self.mass[1] * self.length[0] * self.com[1] * s2;
        let two = c::<T>(2.0);
        Vector2::new(
            -h * (two * qd[0] * qd[1] + qd[1] * qd[1]),
            h * qd[0] * qd[0],
        )
    }

    #[inline]
    fn gravity_c(&self, c1: T, c12: T) -> Vector2<T> {
        let [m1, m2] = self.mass;
        let [lc1, lc2] = self.com;
        let l1 = self.length[0];
        let g = self.gravity;
        Vector2::new(
            (m1 * lc1 + m2 * l1) * g * c1 + m2 * lc2 * g * c12,
            m2 * lc2 * g * c12,
        )
    }
}

impl<T: Real> Manipulator<T, 2> for Planar2Link<T> {
    fn mass_matrix(&self, q: &Vector2<T>) -> SMatrix<T, 2, 2> {
        self.mass_matrix_c(q[1].cos())
    }

    fn coriolis(&self, q: &Vector2<T>, qd: &Vector2<T>) -> Vector2<T> {
        self.coriolis_s(q[1].sin(), qd)
    }

    fn gravity(&self, q: &Vector2<T>) -> Vector2<T> {
        let q12 = q[0] + q[1];
        self.gravity_c(q[0].cos(), q12.cos())
    }

    fn position(&self, q: &Vector2<T>) -> Vector2<T> {
        self.position_at(&Planar2Trig::links(q))
    }

    fn jacobian(&self, q: &Vector2<T>) -> SMatrix<T, 2, 2> {
        self.jacobian_at(&Planar2Trig::links(q))
    }

    fn jdot_qdot(&self, q: &Vector2<T>, qd: &Vector2<T>) -> Vector2<T> {
        let [l1, l2] = self.length;
        let q12 = q[0] + q[1];
        let w1 = qd[0] * qd[0];
        let w12 = (qd[0] + qd[1]) * (qd[0] + qd[1]);
        Vector2::new(
            -l1 * q[0].cos() * w1 - l2 * q12.cos() * w12,
            -l1 * q[0].sin() * w1 - l2 * q12.sin() * w12,
        )
    }

    fn task_force(&self, _: &Vector2<T>, wrench: &Wrench<T>) -> Vector2<T> {
        Vector2::new(wrench.force.x, wrench.force.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> Planar2Link<f64> {
        Planar2Link::puma_560_links_2_3()
    }

    #[test]
    fn mass_matrix_by_hand_at_straight_arm() {
        // q2 = 0: M22 = m2·lc2² + I2 = 11.86·0.216² + 11.86·0.432²/12 = 0.73812...
        let a = arm();
        let m = a.mass_matrix(&Vector2::new(0.3, 0.0));
        let m22 = 11.86 * 0.216f64.powi(2) + 11.86 * 0.432f64.powi(2) / 12.0;
        let m12 = m22 + 11.86 * 0.432 * 0.216;
        let m11 = 15.91 * 0.216f64.powi(2)
            + 15.91 * 0.432f64.powi(2) / 12.0
            + 11.86 * (0.432f64.powi(2) + 0.216f64.powi(2) + 2.0 * 0.432 * 0.216)
            + 11.86 * 0.432f64.powi(2) / 12.0;
        assert!((m[(1, 1)] - m22).abs() < 1e-12);
        assert!((m[(0, 1)] - m12).abs() < 1e-12);
        assert!((m[(1, 0)] - m12).abs() < 1e-12);
        assert!((m[(0, 0)] - m11).abs() < 1e-12);
    }

    #[test]
    fn gravity_is_gradient_of_potential() {
        let a = arm();
        let q = Vector2::new(-0.7, 1.1);
        let h = 1e-6;
        for i in 0..2 {
            let mut dq = Vector2::zeros();
            dq[i] = h;
            let num = (a.potential_energy(&(q + dq)) - a.potential_energy(&(q - dq))) / (2.0 * h);
            assert!((num - a.gravity(&q)[i]).abs() < 1e-6, "{i}");
        }
    }

    #[test]
    fn jacobian_and_jdot_match_finite_differences() {
        let a = arm();
        let q = Vector2::new(-0.9, 1.3);
        let qd = Vector2::new(0.4, -0.7);
        let h = 1e-6;
        let num = (a.position(&(q + qd * h)) - a.position(&(q - qd * h))) / (2.0 * h);
        assert!((num - a.jacobian(&q) * qd).norm() < 1e-8);
        let num = (a.jacobian(&(q + qd * h)) - a.jacobian(&(q - qd * h))) / (2.0 * h) * qd;
        assert!((num - a.jdot_qdot(&q, &qd)).norm() < 1e-7);
    }

    #[test]
    fn coriolis_matches_christoffel_symbols() {
        // C(q,q̇)q̇ = Ṁq̇ − ½·∂(q̇ᵀMq̇)/∂q, by finite differences.
        let a = arm();
        let q = Vector2::new(0.2, -1.4);
        let qd = Vector2::new(1.3, 0.6);
        let h = 1e-6;
        let mdot = (a.mass_matrix(&(q + qd * h)) - a.mass_matrix(&(q - qd * h))) / (2.0 * h);
        let mut grad = Vector2::zeros();
        for i in 0..2 {
            let mut dq = Vector2::zeros();
            dq[i] = h;
            let kp = qd.dot(&(a.mass_matrix(&(q + dq)) * qd));
            let km = qd.dot(&(a.mass_matrix(&(q - dq)) * qd));
            grad[i] = 0.5 * (kp - km) / (2.0 * h);
        }
        let expected = mdot * qd - grad;
        assert!((expected - a.coriolis(&q, &qd)).norm() < 1e-6);
    }

    #[test]
    fn inverse_kinematics_round_trip() {
        let a = arm();
        for elbow_up in [true, false] {
            let p = Vector2::new(0.5, -0.6);
            let q = a.inverse_kinematics(&p, elbow_up).unwrap();
            assert!((a.position(&q) - p).norm() < 1e-12);
            assert_eq!(q[1] < 0.0, elbow_up);
        }
        assert!(a
            .inverse_kinematics(&Vector2::new(0.9, 0.0), true)
            .is_none());
    }
}
