//! A chain seen through a 6-D task space (plus, for redundant arms, the
//! angles of held joints), so the task-space control laws ([`Manipulator`])
//! run on URDF and D-H robots.
//!
//! Task coordinates, all in a constant *task frame* `R_f` (a rotation of the
//! base frame, Mason's compliance frame: pick it so one of its axes is the
//! surface normal, pointing into the material):
//!
//! ```text
//! x = [ R_fᵀ·p ;  R_fᵀ·φ ]      φ = log(R·R_refᵀ)   (rotation vector, base frame)
//! J = [ R_fᵀ·J_v ; R_fᵀ·J_ω ]   J̇q̇ likewise from the chain's classical J̇q̇
//! ```
//!
//! `p`, `R` are the tip's position and orientation, `R_ref` the orientation
//! to hold, `J_v`, `J_ω` the rows of the geometric Jacobian. `φ̇ = ω` only to
//! first order in `φ`: the orientation part is a small-angle model, right for
//! holding a tool orientation against disturbances (the task of
//! [BaptistaPredictive] and [LlamaPA10]) and increasingly approximate past a
//! few tenths of a radian.
//!
//! A chain of `N > 6` joints is redundant for that task. [`TaskChain::redundant`]
//! completes the task with the angles of `N − 6` chosen joints, measured from
//! their start (`x_{6+k} = q_{j_k} − q_{j_k}(0)`, Jacobian row `e_{j_k}ᵀ`): the
//! augmented (extended) task space of Egeland (1987) and Baillieul (1985).
//! Holding joint S3 of the 7-DOF PA10-7CE this way is the 6-DOF arm [LlamaPA10]
//! uses; a Panda holds its joint 3 likewise.

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, UnitQuaternion, Vector3};

use super::Chain;
use crate::error::ParamError;
use crate::linalg::Elem;
use crate::model::Manipulator;
use crate::real::Real;

/// Most joints a redundant chain may hold (`N <= 6 + MAX_HELD`).
pub const MAX_HELD: usize = 4;

/// A chain of `N` joints with an `N`-D task space: 6-D pose, then the held
/// joints' angles (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskChain<T: Real, const N: usize> {
    chain: Chain<T, N>,
    frame: Matrix3<T>,
    reference: Matrix3<T>,
    held: [usize; MAX_HELD],
    held_start: [T; MAX_HELD],
}

impl<T: Real, const N: usize> TaskChain<T, N> {
    /// A 6-joint chain (`N = 6`, `dof = 6`, else `ParamError::out_of_range("dof")`);
    /// `frame` (the task frame in the base frame) and `reference` (the
    /// orientation held) must be rotations (`("frame")`, `("reference")`).
    pub fn new(
        chain: Chain<T, N>,
        frame: Matrix3<T>,
        reference: Matrix3<T>,
    ) -> Result<Self, ParamError> {
        Self::redundant(chain, frame, reference, &[], &[])
    }

    /// A chain of `N = 6 + held.len()` joints whose task ends with the
    /// angles of joints `held` (indices from 0) measured from `start`
    /// (their values at the start). Errors: `("dof")` if the counts do not
    /// add up, `("held")` for a repeated or out-of-range index.
    pub fn redundant(
        chain: Chain<T, N>,
        frame: Matrix3<T>,
        reference: Matrix3<T>,
        held: &[usize],
        start: &[T],
    ) -> Result<Self, ParamError> {
        if chain.dof() != N || N != 6 + held.len() || held.len() > MAX_HELD {
            return Err(ParamError::out_of_range("dof"));
        }
        if start.len() != held.len() || !start.iter().all(|v| v.is_finite()) {
            return Err(ParamError::out_of_range("held"));
        }
        for (k, &j) in held.iter().enumerate() {
            if j >= N || held.iter().take(k).any(|&h| h == j) {
                return Err(ParamError::out_of_range("held"));
            }
        }
        if !is_rotation(&frame) {
            return Err(ParamError::out_of_range("frame"));
        }
        if !is_rotation(&reference) {
            return Err(ParamError::out_of_range("reference"));
        }
        let mut h = [0; MAX_HELD];
        let mut h0 = [T::zero(); MAX_HELD];
        // held.len() == start.len() <= MAX_HELD, checked above
        for (d, s) in h.iter_mut().zip(held) {
            *d = *s;
        }
        for (d, s) in h0.iter_mut().zip(start) {
            *d = *s;
        }
        Ok(Self {
            chain,
            frame,
            reference,
            held: h,
            held_start: h0,
        })
    }

    /// The chain.
    pub fn chain(&self) -> &Chain<T, N> {
        &self.chain
    }

    /// The held joints (indices), in task order after the 6-D pose.
    pub fn held(&self) -> &[usize] {
        self.held
            .get(..N.saturating_sub(6).min(MAX_HELD))
            .unwrap_or(&[])
    }

    /// The task frame `R_f` (base frame).
    pub fn frame(&self) -> &Matrix3<T> {
        &self.frame
    }

    /// The orientation held, `R_ref` (base frame).
    pub fn reference(&self) -> &Matrix3<T> {
        &self.reference
    }

    /// A base-frame vector in task coordinates, `R_fᵀ·v`.
    pub fn to_task(&self, v: &Vector3<T>) -> Vector3<T> {
        self.frame.transpose() * v
    }

    /// A task-frame vector in base coordinates, `R_f·v`.
    pub fn to_base(&self, v: &Vector3<T>) -> Vector3<T> {
        self.frame * v
    }

    /// `[R_fᵀ·a; R_fᵀ·b; 0…]`.
    fn stack(&self, a: &Vector3<T>, b: &Vector3<T>) -> SVector<T, N> {
        let rt = self.frame.transpose();
        let (a, b) = (rt * a, rt * b);
        let mut v = SVector::<T, N>::zeros();
        for i in 0..3.min(N) {
            v.put(i, a.at(i));
        }
        for i in 3..6.min(N) {
            v.put(i, b.at(i - 3));
        }
        v
    }
}

fn is_rotation<T: Real>(r: &Matrix3<T>) -> bool {
    let tol = crate::real::c::<T>(1e-6);
    r.iter().all(|v| v.is_finite())
        && (r.transpose() * r - Matrix3::identity()).norm() < tol
        && (r.determinant() - T::one()).abs() < tol
}

/// The rotation vector (axis times angle, rad, angle in `[0, π]`) of a
/// rotation matrix, through the unit quaternion (`2·atan2(‖v‖, w)`), which
/// keeps full precision at small angles where `acos` of the trace does not.
pub fn rotation_vector<T: Real>(r: &Matrix3<T>) -> Vector3<T> {
    let quat = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let (mut w, mut v) = (quat.w, quat.imag());
    if w < T::zero() {
        w = -w;
        v = -v;
    }
    let n = v.norm();
    if n > T::default_epsilon() {
        v * (crate::real::c::<T>(2.0) * n.atan2(w) / n)
    } else {
        // sin(θ/2) ≈ θ/2
        v * crate::real::c::<T>(2.0)
    }
}

impl<T: Real, const N: usize> Manipulator<T, N> for TaskChain<T, N> {
    fn mass_matrix(&self, q: &SVector<T, N>) -> SMatrix<T, N, N> {
        self.chain.mass_matrix(q)
    }

    fn coriolis(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, N> {
        self.chain.coriolis(q, qd)
    }

    fn gravity(&self, q: &SVector<T, N>) -> SVector<T, N> {
        self.chain.gravity_torques(q)
    }

    fn position(&self, q: &SVector<T, N>) -> SVector<T, N> {
        let tip = self.chain.forward_kinematics(q);
        let phi = rotation_vector(&(tip.rot * self.reference.transpose()));
        let mut x = self.stack(&tip.pos, &phi);
        for (k, &j) in self.held().iter().enumerate() {
            x.put(6 + k, q.at(j) - self.held_start.at(k));
        }
        x
    }

    fn jacobian(&self, q: &SVector<T, N>) -> SMatrix<T, N, N> {
        let j = self.chain.jacobian(q);
        let rt = self.frame.transpose();
        let mut out = SMatrix::<T, N, N>::zeros();
        let (lin, ang) = (rt * j.fixed_rows::<3>(0), rt * j.fixed_rows::<3>(3));
        for c in 0..N {
            for r in 0..3.min(N) {
                out.put2(r, c, lin.at2(r, c));
            }
            for r in 3..6.min(N) {
                out.put2(r, c, ang.at2(r - 3, c));
            }
        }
        for (k, &jj) in self.held().iter().enumerate() {
            out.put2(6 + k, jj, T::one());
        }
        out
    }

    fn jdot_qdot(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, N> {
        let a = self.chain.jdot_qdot(q, qd);
        self.stack(&Vector3::new(a.x, a.y, a.z), &Vector3::new(a.w, a.a, a.b))
    }

    /// `[R_fᵀ·f; R_fᵀ·m; 0…]`: the wrench is taken in the base frame (as the
    /// simulator and robots reporting a base-frame TCP wrench give it), at
    /// the tool point; held joints see no force.
    fn task_force(&self, _: &SVector<T, N>, wrench: &crate::plant::Wrench<T>) -> SVector<T, N> {
        self.stack(&wrench.force, &wrench.torque)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::{Joint, Pose, SpatialInertia};

    /// A 6R arm of plausible geometry (not a real robot).
    fn arm() -> Chain<f64, 6> {
        let body = |m: f64, c: [f64; 3]| {
            SpatialInertia::from_com(
                m,
                Vector3::from(c),
                Matrix3::from_diagonal(&Vector3::new(0.02, 0.03, 0.01)),
            )
            .unwrap()
        };
        let joints = [
            Joint::revolute(Pose::identity(), Vector3::z(), body(5.0, [0.0, 0.0, 0.1])),
            Joint::revolute(
                Pose::from_xyz_rpy([0.0, 0.0, 0.3], [-core::f64::consts::FRAC_PI_2, 0.0, 0.0]),
                Vector3::z(),
                body(4.0, [0.2, 0.0, 0.0]),
            ),
            Joint::revolute(
                Pose::translation(0.4, 0.0, 0.0),
                Vector3::z(),
                body(3.0, [0.15, 0.0, 0.0]),
            ),
            Joint::revolute(
                Pose::from_xyz_rpy([0.35, 0.0, 0.0], [0.0, core::f64::consts::FRAC_PI_2, 0.0]),
                Vector3::z(),
                body(1.5, [0.0, 0.0, 0.05]),
            ),
            Joint::revolute(
                Pose::from_xyz_rpy([0.0, 0.0, 0.1], [0.0, -core::f64::consts::FRAC_PI_2, 0.0]),
                Vector3::z(),
                body(1.0, [0.0, 0.0, 0.02]),
            ),
            Joint::revolute(
                Pose::from_xyz_rpy([0.05, 0.0, 0.0], [0.0, core::f64::consts::FRAC_PI_2, 0.0]),
                Vector3::z(),
                body(0.5, [0.0, 0.0, 0.01]),
            ),
        ]
        .map(|j| j.unwrap());
        Chain::new(&joints, Pose::translation(0.0, 0.0, 0.08)).unwrap()
    }

    /// Each Jacobian column matches central differences of the task position.
    fn jacobian_is_the_derivative<const N: usize>(t: &TaskChain<f64, N>, q0: &SVector<f64, N>) {
        let j = t.jacobian(q0);
        let h = 1e-6;
        for k in 0..N {
            let mut dq = SVector::<f64, N>::zeros();
            dq[k] = h;
            let num = (t.position(&(q0 + dq)) - t.position(&(q0 - dq))) / (2.0 * h);
            assert!(
                (num - j.column(k)).norm() < 1e-8,
                "column {k}: {num} vs {}",
                j.column(k)
            );
        }
    }

    fn flip() -> Matrix3<f64> {
        Pose::<f64>::rot_x(core::f64::consts::PI).rot
    }

    #[test]
    fn position_and_jacobian_agree_by_finite_differences() {
        let chain = arm();
        let q0 = SVector::<f64, 6>::from([0.1, -0.4, 0.9, 0.2, 0.5, -0.3]);
        let r_ref = chain.forward_kinematics(&q0).rot;
        let t = TaskChain::new(chain, flip(), r_ref).unwrap();
        // at q0 the orientation error is zero
        assert!(t.position(&q0).fixed_rows::<3>(3).norm() < 1e-12);
        // translation exact; rotation vector rate = ω at φ = 0
        jacobian_is_the_derivative(&t, &q0);
        // the task frame flips y and z
        let p = chain.forward_kinematics(&q0).pos;
        let x = t.position(&q0);
        assert!(
            (x[0] - p.x).abs() < 1e-12 && (x[1] + p.y).abs() < 1e-12 && (x[2] + p.z).abs() < 1e-12
        );
    }

    #[test]
    fn jdot_qdot_is_the_derivative_of_the_task_velocity() {
        let t = TaskChain::new(arm(), flip(), Matrix3::identity()).unwrap();
        let q = SVector::<f64, 6>::from([0.3, -0.2, 0.7, -0.4, 0.6, 0.1]);
        let qd = SVector::<f64, 6>::from([0.5, -0.3, 0.8, 0.2, -0.6, 0.9]);
        let h = 1e-6;
        let v = |s: f64| t.jacobian(&(q + qd * s)) * qd;
        let num = (v(h) - v(-h)) / (2.0 * h);
        assert!((num - t.jdot_qdot(&q, &qd)).norm() < 1e-7);
    }

    #[test]
    fn a_redundant_chain_holds_a_joint_as_its_seventh_coordinate() {
        // the 6R arm with an extra wrist joint: hold joint 2 (index)
        let mut joints: [Joint<f64>; 7] = [Joint::default(); 7];
        joints[..6].copy_from_slice(arm().joints());
        joints[6] = Joint::revolute(
            Pose::from_xyz_rpy([0.0, 0.0, 0.05], [core::f64::consts::FRAC_PI_2, 0.0, 0.0]),
            Vector3::z(),
            SpatialInertia::from_com(0.2, Vector3::zeros(), Matrix3::identity() * 1e-3).unwrap(),
        )
        .unwrap();
        let chain = Chain::<f64, 7>::new(&joints, Pose::translation(0.0, 0.0, 0.05)).unwrap();
        let q0 = SVector::<f64, 7>::from([0.1, -0.4, 0.9, 0.2, 0.5, -0.3, 0.4]);
        let t = TaskChain::redundant(
            chain,
            flip(),
            chain.forward_kinematics(&q0).rot,
            &[2],
            &[0.9],
        )
        .unwrap();
        let x = t.position(&q0);
        assert_eq!(x[6], 0.0);
        let j = t.jacobian(&q0);
        // the augmented Jacobian is square and invertible here
        assert!(j.determinant().abs() > 1e-6, "{}", j.determinant());
        jacobian_is_the_derivative(&t, &q0);
        assert_eq!(t.jdot_qdot(&q0, &SVector::repeat(0.3))[6], 0.0);
        // repeated or out-of-range held joints
        let e = TaskChain::redundant(chain, flip(), Matrix3::identity(), &[7], &[0.0]);
        assert_eq!(e, Err(ParamError::out_of_range("held")));
    }

    #[test]
    fn rotation_vector_round_trips() {
        for (axis, angle) in [
            (Vector3::new(1.0, 2.0, -0.5), 1e-7_f64),
            (Vector3::new(0.3, -1.0, 0.2), 0.8),
            (Vector3::new(0.0, 0.0, 1.0), 3.0),
        ] {
            let k = axis.normalize() * angle;
            let r = Pose::axis_angle(&axis.normalize(), angle).rot;
            assert!(
                (rotation_vector(&r) - k).norm() < 1e-12 * angle.max(1.0),
                "{angle}"
            );
        }
        assert_eq!(
            rotation_vector(&Matrix3::<f64>::identity()),
            Vector3::zeros()
        );
    }

    #[test]
    fn rejects_bad_input() {
        let two = Chain::<f64, 6>::new(&arm().joints()[..2], Pose::identity()).unwrap();
        // a 7-joint chain needs one held joint, a valid one
        let seven = Chain::<f64, 7>::new(arm().joints(), Pose::identity()).unwrap();
        assert!(TaskChain::new(seven, Matrix3::identity(), Matrix3::identity()).is_err());
        assert_eq!(
            TaskChain::new(two, Matrix3::identity(), Matrix3::identity()),
            Err(ParamError::out_of_range("dof"))
        );
        assert_eq!(
            TaskChain::new(arm(), Matrix3::identity() * 2.0, Matrix3::identity()),
            Err(ParamError::out_of_range("frame"))
        );
        assert_eq!(
            TaskChain::new(arm(), Matrix3::identity(), -Matrix3::identity()),
            Err(ParamError::out_of_range("reference"))
        );
    }
}
