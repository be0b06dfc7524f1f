//! The algorithms on a [`Chain`]. Every loop runs over `0..dof` with
//! `dof <= N` (an invariant of [`Chain::new`]); scratch space is `[_; N]`
//! arrays on the stack, nothing is allocated.

use nalgebra::{SMatrix, SVector, Vector3, Vector6};

use super::spatial::{Force, Motion, Pose, SpatialInertia};
use super::{Chain, JointKind};
use crate::linalg::{at, put, Elem};
use crate::real::{c, Real};

/// Motion subspace of joint `kind` with `axis`: `(s_ω, s_v)`.
#[inline]
fn subspace<T: Real>(kind: JointKind, axis: &Vector3<T>) -> Motion<T> {
    match kind {
        JointKind::Revolute => Motion {
            ang: *axis,
            lin: Vector3::zeros(),
        },
        JointKind::Prismatic => Motion {
            ang: Vector3::zeros(),
            lin: *axis,
        },
    }
}

/// `Sᵀ·f` for a joint's subspace.
#[inline]
fn project<T: Real>(kind: JointKind, axis: &Vector3<T>, f: &Force<T>) -> T {
    match kind {
        JointKind::Revolute => axis.dot(&f.ang),
        JointKind::Prismatic => axis.dot(&f.lin),
    }
}

impl<T: Real, const N: usize> Chain<T, N> {
    /// The pose of each body frame relative to its parent, `X_i = placement_i · joint_i(q_i)`.
    #[inline]
    fn local_poses(&self, q: &SVector<T, N>) -> [Pose<T>; N] {
        let mut x = [Pose::identity(); N];
        for ((xi, j), qi) in x.iter_mut().zip(self.joints()).zip(q.iter()) {
            *xi = j.pose(*qi);
        }
        x
    }

    /// The pose of every body frame in the base frame (entries past `dof`
    /// repeat the last body).
    pub fn body_poses(&self, q: &SVector<T, N>) -> [Pose<T>; N] {
        let mut x = self.local_poses(q);
        let mut acc = Pose::identity();
        for (i, xi) in x.iter_mut().enumerate() {
            if i < self.dof {
                acc = acc.compose(xi);
            }
            *xi = acc;
        }
        x
    }

    /// Forward kinematics: the tip frame in the base frame.
    pub fn forward_kinematics(&self, q: &SVector<T, N>) -> Pose<T> {
        let mut acc = Pose::identity();
        for (j, qi) in self.joints().iter().zip(q.iter()) {
            acc = acc.compose(&j.pose(*qi));
        }
        acc.compose(&self.tip)
    }

    /// The geometric Jacobian at the tip, base frame: rows 0-2 map `q̇` to
    /// the linear velocity of the tip frame's origin, rows 3-5 to the angular
    /// velocity. Revolute column `[z × (p_tip − o); z]`, prismatic `[z; 0]`
    /// (Siciliano et al., *Robotics*, 2009, eq. 3.30). Columns past `dof` are zero.
    pub fn jacobian(&self, q: &SVector<T, N>) -> SMatrix<T, 6, N> {
        self.tip_jacobian(q).1
    }

    /// The tip pose and the [`jacobian`](Self::jacobian) together, from one
    /// pass over the joints (what a contact simulation needs each step).
    pub fn tip_jacobian(&self, q: &SVector<T, N>) -> (Pose<T>, SMatrix<T, 6, N>) {
        let poses = self.body_poses(q);
        let tip = match self.dof.checked_sub(1).and_then(|last| poses.get(last)) {
            Some(last) => last.compose(&self.tip),
            None => self.tip,
        };
        let p_tip = tip.pos;
        let mut jac = SMatrix::<T, 6, N>::zeros();
        for ((j, x), mut col) in self
            .joints()
            .iter()
            .zip(poses.iter())
            .zip(jac.column_iter_mut())
        {
            let z = x.rot * j.axis;
            let (lin, ang) = match j.kind {
                JointKind::Revolute => (z.cross(&(p_tip - x.pos)), z),
                JointKind::Prismatic => (z, Vector3::zeros()),
            };
            col.fixed_rows_mut::<3>(0).copy_from(&lin);
            col.fixed_rows_mut::<3>(3).copy_from(&ang);
        }
        (tip, jac)
    }

    /// Forward recursion of velocities and accelerations (RNEA pass 1,
    /// Featherstone table 5.1): body velocity `v_i = X_i v_{i−1} + S_i q̇_i`,
    /// acceleration `a_i = X_i a_{i−1} + S_i q̈_i + v_i ×ₘ S_i q̇_i`, from
    /// `a_0 = base_acc`. Returns the local poses, velocities, accelerations.
    #[inline]
    #[allow(clippy::type_complexity)]
    fn forward_pass(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qdd: &SVector<T, N>,
        base_acc: Vector3<T>,
    ) -> ([Pose<T>; N], [Motion<T>; N], [Motion<T>; N]) {
        self.forward_pass_from(self.local_poses(q), qd, qdd, base_acc)
    }

    /// [`forward_pass`](Self::forward_pass) from the local poses.
    #[inline]
    #[allow(clippy::type_complexity)]
    fn forward_pass_from(
        &self,
        x: [Pose<T>; N],
        qd: &SVector<T, N>,
        qdd: &SVector<T, N>,
        base_acc: Vector3<T>,
    ) -> ([Pose<T>; N], [Motion<T>; N], [Motion<T>; N]) {
        let mut v = [Motion::zero(); N];
        let mut a = [Motion::zero(); N];
        let mut v_prev = Motion::zero();
        let mut a_prev = Motion {
            ang: Vector3::zeros(),
            lin: base_acc,
        };
        for (((((j, xi), vo), ao), &qdi), &qddi) in self
            .joints()
            .iter()
            .zip(x.iter())
            .zip(v.iter_mut())
            .zip(a.iter_mut())
            .zip(qd.iter())
            .zip(qdd.iter())
        {
            let s = subspace(j.kind, &j.axis);
            let mut vi = v_prev.to_child(xi);
            vi.ang += s.ang * qdi;
            vi.lin += s.lin * qdi;
            let mut ai = a_prev.to_child(xi);
            // a_i += S q̈ + v_i ×ₘ (S q̇), ×ₘ: [ω × m_ω; ω × m_v + v × m_ω]
            let (sw, sv) = (s.ang * qdi, s.lin * qdi);
            ai.ang += s.ang * qddi + vi.ang.cross(&sw);
            ai.lin += s.lin * qddi + vi.ang.cross(&sv) + vi.lin.cross(&sw);
            *vo = vi;
            *ao = ai;
            v_prev = vi;
            a_prev = ai;
        }
        (x, v, a)
    }

    /// Inverse dynamics by the recursive Newton-Euler algorithm (Featherstone
    /// table 5.1): `τ = M(q)·q̈ + C(q, q̇)·q̇ + g(q)`, gravity as the base
    /// acceleration `−g`. Joint damping and friction are not included.
    pub fn rnea(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qdd: &SVector<T, N>,
    ) -> SVector<T, N> {
        self.rnea_with_gravity(q, qd, qdd, self.gravity)
    }

    fn rnea_with_gravity(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qdd: &SVector<T, N>,
        g: Vector3<T>,
    ) -> SVector<T, N> {
        self.rnea_from(self.local_poses(q), qd, qdd, g)
    }

    /// RNEA from the local poses.
    fn rnea_from(
        &self,
        x: [Pose<T>; N],
        qd: &SVector<T, N>,
        qdd: &SVector<T, N>,
        g: Vector3<T>,
    ) -> SVector<T, N> {
        let (x, v, a) = self.forward_pass_from(x, qd, qdd, -g);
        let joints = self.joints();
        let mut tau = SVector::<T, N>::zeros();
        let mut f_child = Force::zero();
        for i in (0..self.dof).rev() {
            // i < dof <= N: always inside; a defined stop otherwise
            let (Some(j), Some(ai), Some(vi), Some(xi)) =
                (joints.get(i), a.get(i), v.get(i), x.get(i))
            else {
                break;
            };
            // f_i = I_i a_i + v_i ×* I_i v_i, ×*: [ω × n + v × f; ω × f]
            let mut f = j.inertia.mul_motion(ai);
            let mom = j.inertia.mul_motion(vi);
            f.ang += vi.ang.cross(&mom.ang) + vi.lin.cross(&mom.lin);
            f.lin += vi.ang.cross(&mom.lin);
            // plus what the child body passes on
            f.ang += f_child.ang;
            f.lin += f_child.lin;
            tau.put(i, project(j.kind, &j.axis, &f));
            f_child = f.to_parent(xi);
        }
        tau
    }

    /// Gravity torques `g(q)` (RNEA at rest).
    pub fn gravity_torques(&self, q: &SVector<T, N>) -> SVector<T, N> {
        let z = SVector::<T, N>::zeros();
        self.rnea(q, &z, &z)
    }

    /// The bias torques `C(q, q̇)·q̇ + g(q)` (RNEA with `q̈ = 0`).
    pub fn bias(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, N> {
        self.rnea(q, qd, &SVector::zeros())
    }

    /// Centripetal and Coriolis torques `C(q, q̇)·q̇` (RNEA with `q̈ = 0`, no gravity).
    pub fn coriolis(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, N> {
        self.rnea_with_gravity(q, qd, &SVector::zeros(), Vector3::zeros())
    }

    /// The joint-space inertia matrix `M(q)` by the composite rigid body
    /// algorithm (Featherstone table 6.2). Entries past `dof` are zero.
    pub fn mass_matrix(&self, q: &SVector<T, N>) -> SMatrix<T, N, N> {
        self.mass_matrix_from(&self.local_poses(q))
    }

    /// CRBA from the local poses.
    fn mass_matrix_from(&self, x: &[Pose<T>; N]) -> SMatrix<T, N, N> {
        let joints = self.joints();
        let n = self.dof;
        // composite inertias, tip to base: I^c_{i−1} += X_iᵀ I^c_i X_i
        let mut ic = [SpatialInertia::zero(); N];
        for (slot, j) in ic.iter_mut().zip(joints) {
            *slot = j.inertia;
        }
        for i in (1..n).rev() {
            // i < n = dof <= N: always inside; a defined stop otherwise
            let (Some(child), Some(xi)) = (ic.get(i), x.get(i)) else {
                break;
            };
            let moved = child.to_parent(xi);
            if let Some(parent) = ic.get_mut(i - 1) {
                *parent = parent.add(&moved);
            }
        }
        let mut m = SMatrix::<T, N, N>::zeros();
        for (i, (ji, ici)) in joints.iter().zip(ic.iter()).enumerate() {
            let mut f = ici.mul_motion(&subspace(ji.kind, &ji.axis));
            put(&mut m, i, i, project(ji.kind, &ji.axis, &f));
            // towards the base: f moved by X_k, projected on joint k − 1, for k = i … 1
            let mut k = i;
            while k > 0 {
                let (Some(xk), Some(jk)) = (x.get(k), joints.get(k - 1)) else {
                    break;
                };
                f = f.to_parent(xk);
                k -= 1;
                let mik = project(jk.kind, &jk.axis, &f);
                put(&mut m, i, k, mik);
                put(&mut m, k, i, mik);
            }
        }
        m
    }

    /// Forward dynamics: `q̈ = M(q)⁻¹·(τ − C(q, q̇)·q̇ − g(q))`, by CRBA, RNEA
    /// and a Cholesky factorisation of the leading `dof × dof` block.
    /// `None` if `M` is not positive definite (a massless chain end, say).
    pub fn forward_dynamics(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        tau: &SVector<T, N>,
    ) -> Option<SVector<T, N>> {
        // the joint poses once for both
        let x = self.local_poses(q);
        let m = self.mass_matrix_from(&x);
        let rhs = tau - self.rnea_from(x, qd, &SVector::zeros(), self.gravity);
        cholesky_solve(&m, &rhs, self.dof)
    }

    /// `J̇(q, q̇)·q̇` at the tip, base frame (rows as in [`jacobian`](Self::jacobian)):
    /// the tip's classical acceleration when `q̈ = 0`.
    pub fn jdot_qdot(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> Vector6<T> {
        let (_, v, a) = self.forward_pass(q, qd, &SVector::zeros(), Vector3::zeros());
        self.tip_classical(q, &v, &a)
    }

    /// The tip's twist `J·q̇` (linear velocity of the tip origin, angular
    /// velocity), base frame.
    pub fn tip_velocity(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> Vector6<T> {
        self.jacobian(q) * qd
    }

    fn tip_classical(
        &self,
        q: &SVector<T, N>,
        v: &[Motion<T>; N],
        a: &[Motion<T>; N],
    ) -> Vector6<T> {
        let Some(last) = self.dof.checked_sub(1) else {
            return Vector6::zeros();
        };
        let poses = self.body_poses(q);
        let (Some(&vn), Some(&an), Some(pose)) = (v.get(last), a.get(last), poses.get(last)) else {
            return Vector6::zeros();
        };
        let p = self.tip.pos;
        // the spatial acceleration moved to the tip point, then classical:
        // a_p = a_v + ω̇ × p + ω × (v + ω × p)
        let v_tip = vn.lin + vn.ang.cross(&p);
        let a_lin = an.lin + an.ang.cross(&p) + vn.ang.cross(&v_tip);
        let r = pose.rot;
        let (l, w) = (r * a_lin, r * an.ang);
        Vector6::new(l.x, l.y, l.z, w.x, w.y, w.z)
    }

    /// Kinetic energy `½·q̇ᵀ·M(q)·q̇`, J (from the body velocities).
    pub fn kinetic_energy(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> T {
        let (_, v, _) = self.forward_pass(q, qd, &SVector::zeros(), Vector3::zeros());
        let mut e = T::zero();
        for (j, vi) in self.joints().iter().zip(v.iter()) {
            let p = j.inertia.mul_motion(vi);
            e += vi.ang.dot(&p.ang) + vi.lin.dot(&p.lin);
        }
        e * c::<T>(0.5)
    }

    /// Potential energy in gravity, `−Σ m_i·g·c_i` (zero at the base origin), J.
    pub fn potential_energy(&self, q: &SVector<T, N>) -> T {
        let poses = self.body_poses(q);
        let mut first_moment = Vector3::zeros();
        for (j, x) in self.joints().iter().zip(poses.iter()) {
            first_moment += x.rot * j.inertia.h + x.pos * j.inertia.mass;
        }
        -self.gravity.dot(&first_moment)
    }
}

/// Solves `A·x = b` for the leading `n × n` block of a symmetric positive
/// definite `A` by Cholesky (`A = L·Lᵀ`); entries of `x` past `n` are zero.
/// `None` if a pivot is not positive or `n > N`. Allocation-free, `O(n³)`.
pub fn cholesky_solve<T: Real, const N: usize>(
    a: &SMatrix<T, N, N>,
    b: &SVector<T, N>,
    n: usize,
) -> Option<SVector<T, N>> {
    if n > N {
        return None;
    }
    // every index below is below n <= N
    let mut l = SMatrix::<T, N, N>::zeros();
    for j in 0..n {
        let mut d = at(a, j, j);
        for k in 0..j {
            d -= at(&l, j, k) * at(&l, j, k);
        }
        if !(d > T::zero()) {
            return None;
        }
        let d = d.sqrt();
        put(&mut l, j, j, d);
        for i in (j + 1)..n {
            let mut s = at(a, i, j);
            for k in 0..j {
                s -= at(&l, i, k) * at(&l, j, k);
            }
            put(&mut l, i, j, s / d);
        }
    }
    let mut x = SVector::<T, N>::zeros();
    // L y = b
    for i in 0..n {
        let mut s = at(b, i, 0);
        for k in 0..i {
            s -= at(&l, i, k) * at(&x, k, 0);
        }
        put(&mut x, i, 0, s / at(&l, i, i));
    }
    // Lᵀ x = y
    for i in (0..n).rev() {
        let mut s = at(&x, i, 0);
        for k in (i + 1)..n {
            s -= at(&l, k, i) * at(&x, k, 0);
        }
        put(&mut x, i, 0, s / at(&l, i, i));
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::super::{Joint, JointKind};
    use super::*;
    use nalgebra::Matrix3;

    /// A 7-joint chain with mixed axes, one prismatic joint and offsets.
    fn chain7() -> Chain<f64, 7> {
        let mut joints = [Joint::default(); 7];
        let axes = [
            Vector3::z(),
            Vector3::y(),
            Vector3::new(0.3, 0.1, 1.0),
            Vector3::x(),
            Vector3::z(),
            Vector3::new(1.0, -1.0, 0.5),
            Vector3::y(),
        ];
        for (i, j) in joints.iter_mut().enumerate() {
            let f = i as f64;
            let inertia = SpatialInertia::from_com(
                1.0 + 0.3 * f,
                Vector3::new(0.05 * f, -0.02, 0.1 + 0.01 * f),
                Matrix3::new(
                    0.02 + 0.001 * f,
                    0.001,
                    0.0,
                    0.001,
                    0.03,
                    0.002,
                    0.0,
                    0.002,
                    0.025,
                ),
            )
            .unwrap();
            let kind = if i == 3 {
                JointKind::Prismatic
            } else {
                JointKind::Revolute
            };
            *j = Joint::new(
                kind,
                Pose::from_xyz_rpy([0.1, 0.02 * f, 0.2], [0.1 * f, -0.2, 0.3]),
                axes[i],
                inertia,
            )
            .unwrap();
        }
        Chain::new(
            &joints,
            Pose::from_xyz_rpy([0.0, 0.0, 0.1], [0.2, 0.0, 0.0]),
        )
        .unwrap()
    }

    fn state() -> (SVector<f64, 7>, SVector<f64, 7>, SVector<f64, 7>) {
        (
            SVector::from_fn(|i, _| 0.3 * (i as f64 + 1.0).sin()),
            SVector::from_fn(|i, _| 0.7 * (i as f64 * 1.3).cos()),
            SVector::from_fn(|i, _| -0.4 + 0.2 * i as f64),
        )
    }

    #[test]
    fn rnea_equals_crba_plus_bias() {
        let ch = chain7();
        let (q, qd, qdd) = state();
        let m = ch.mass_matrix(&q);
        let tau = ch.rnea(&q, &qd, &qdd);
        let expect = m * qdd + ch.bias(&q, &qd);
        assert!((tau - expect).amax() < 1e-12, "{}", (tau - expect).amax());
        assert!((m - m.transpose()).amax() < 1e-15);
        let qdd2 = ch.forward_dynamics(&q, &qd, &tau).unwrap();
        assert!((qdd2 - qdd).amax() < 1e-10);
        let b = ch.bias(&q, &qd);
        assert!((b - ch.coriolis(&q, &qd) - ch.gravity_torques(&q)).amax() < 1e-12);
    }

    #[test]
    fn jacobian_and_jdot_by_finite_differences() {
        let ch = chain7();
        let (q, qd, _) = state();
        let h = 1e-6;
        let fp = ch.forward_kinematics(&(q + qd * h));
        let fm = ch.forward_kinematics(&(q - qd * h));
        let v = (fp.pos - fm.pos) / (2.0 * h);
        // angular velocity from Ṙ Rᵀ
        let r = ch.forward_kinematics(&q).rot;
        let w = (fp.rot - fm.rot) / (2.0 * h) * r.transpose();
        let w = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        let jv = ch.jacobian(&q) * qd;
        assert!((jv.fixed_rows::<3>(0) - v).amax() < 1e-8);
        assert!((jv.fixed_rows::<3>(3) - w).amax() < 1e-8);
        let jd = (ch.jacobian(&(q + qd * h)) - ch.jacobian(&(q - qd * h))) / (2.0 * h) * qd;
        assert!((jd - ch.jdot_qdot(&q, &qd)).amax() < 1e-7);
        // kinetic energy two ways, gravity as the gradient of potential energy
        let ke = 0.5 * qd.dot(&(ch.mass_matrix(&q) * qd));
        assert!((ke - ch.kinetic_energy(&q, &qd)).abs() < 1e-12);
        let g = ch.gravity_torques(&q);
        for i in 0..7 {
            let mut dq = SVector::<f64, 7>::zeros();
            dq[i] = h;
            let num = (ch.potential_energy(&(q + dq)) - ch.potential_energy(&(q - dq))) / (2.0 * h);
            assert!((num - g[i]).abs() < 1e-6, "{i}: {num} vs {}", g[i]);
        }
    }

    #[test]
    fn runtime_dof_below_capacity() {
        let ch7 = chain7();
        let ch: Chain<f64, 7> = Chain::new(&ch7.joints()[..4], *ch7.tip()).unwrap();
        let (q, qd, qdd) = state();
        let mut q4 = q;
        for i in 4..7 {
            q4[i] = 0.0;
        }
        let tau = ch.rnea(&q4, &qd, &qdd);
        assert!(tau.iter().skip(4).all(|&t| t == 0.0));
        let m = ch.mass_matrix(&q4);
        assert!(m
            .iter()
            .enumerate()
            .all(|(k, &v)| (k % 7 < 4 && k / 7 < 4) || v == 0.0));
        assert!(ch.forward_dynamics(&q4, &qd, &tau).is_some());
        assert!(Chain::<f64, 3>::new(ch7.joints(), Pose::identity()).is_err());
    }

    #[test]
    fn cholesky_rejects_indefinite() {
        let a = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(cholesky_solve(&a, &Vector3::new(1.0, 1.0, 1.0), 3).is_none());
    }
}
