//! The algorithms on a [`Chain`]. Every loop runs over `0..dof` with
//! `dof <= N` (an invariant of [`Chain::new`]); scratch space is `[_; N]`
//! arrays on the stack, nothing is allocated.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};

use super::spatial::{Force, Motion, Pose, SpatialInertia};
use super::{Chain, Joint, JointKind};
use crate::linalg::{at, put};
use crate::real::{c, Real};

/// The link poses and the mass matrix of a [`Chain`] at one `q`
/// ([`Chain::configuration`]), for [`Chain::forward_dynamics_at`].
#[derive(Debug, Clone, Copy)]
pub struct Configuration<T: Real, const N: usize> {
    q: SVector<T, N>,
    /// `(sin q_i, cos q_i)` of the revolute joints (`(0, 1)` for the others).
    sc: [(T, T); N],
    x: [Pose<T>; N],
    m: SMatrix<T, N, N>,
}

impl<T: Real, const N: usize> Configuration<T, N> {
    /// `M(q)`, as [`Chain::mass_matrix`] gives it.
    pub fn mass_matrix(&self) -> &SMatrix<T, N, N> {
        &self.m
    }
}

/// A joint and its body as the dynamics use them, made once by
/// [`Chain::new`]: each body's frame turned about its origin so that its
/// joint's axis is the z axis (frame `i'` = frame `i` turned by `A_i`,
/// `A_i·z = axis_i`; an exact signed permutation for an axis along a
/// coordinate axis, the identity for z). The joint's motion is then `Rz(q)`
/// or `Tz(q)`: its transform turns two columns of the placement, and its
/// motion subspace picks one coordinate (Pinocchio's `JointModelRZ` and
/// `JointModelPZ`; Featherstone 2008, §4.4, places joint frames the same way).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Link<T: Real> {
    /// The frame `i'` at `q = 0` in the frame `(i − 1)'` (the base frame for the first joint).
    placement: Pose<T>,
    /// Translation along z instead of rotation about it.
    prismatic: bool,
    /// The body's spatial inertia in the frame `i'`.
    body: SpatialInertia<T>,
}

impl<T: Real> Default for Link<T> {
    fn default() -> Self {
        Self {
            placement: Pose::identity(),
            prismatic: false,
            body: SpatialInertia::zero(),
        }
    }
}

/// A rotation whose third column is the unit vector `a`.
fn align<T: Real>(a: &Vector3<T>) -> Matrix3<T> {
    let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
    let cols = |c0: Vector3<T>, c1: Vector3<T>| Matrix3::from_columns(&[c0, c1, *a]);
    if *a == z {
        Matrix3::identity()
    } else if *a == -z {
        cols(x, -y)
    } else if *a == x {
        cols(y, z)
    } else if *a == -x {
        cols(z, y)
    } else if *a == y {
        cols(z, x)
    } else if *a == -y {
        cols(x, z)
    } else {
        // the coordinate axis least along `a`, made orthogonal to it
        let (ax, ay, az) = (a.x.abs(), a.y.abs(), a.z.abs());
        let e = if ax <= ay && ax <= az {
            x
        } else if ay <= az {
            y
        } else {
            z
        };
        let c0 = e.cross(a).normalize();
        let c1 = a.cross(&c0);
        cols(c0, c1)
    }
}

/// The [`Link`]s of the first `dof` joints.
pub(super) fn links<T: Real, const N: usize>(joints: &[Joint<T>; N], dof: usize) -> [Link<T>; N] {
    let mut out = [Link::default(); N];
    // A_{i−1}ᵀ
    let mut back = Matrix3::identity();
    for (l, j) in out.iter_mut().zip(joints.iter().take(dof)) {
        let a = align(&j.axis);
        *l = Link {
            placement: Pose {
                rot: back * j.placement.rot * a,
                pos: back * j.placement.pos,
            },
            prismatic: j.kind == JointKind::Prismatic,
            body: j.inertia.to_parent(&Pose::rotation(a.transpose())),
        };
        back = a.transpose();
    }
    out
}

impl<T: Real> Link<T> {
    /// The frame `i'` in the frame `(i − 1)'` at joint position `q`:
    /// `placement · Rz(q)` (two columns turned) or `placement · Tz(q)`.
    #[inline(always)]
    fn pose(&self, q: T) -> Pose<T> {
        let sc = if self.prismatic {
            (T::zero(), T::one())
        } else {
            q.sin_cos()
        };
        self.pose_sc(q, sc)
    }

    /// [`pose`](Self::pose) with `(sin q, cos q)` given (read by a revolute
    /// joint only): the same operations.
    #[inline(always)]
    fn pose_sc(&self, q: T, (s, co): (T, T)) -> Pose<T> {
        let r = &self.placement.rot;
        let (c0, c1, c2) = (
            r.column(0).into_owned(),
            r.column(1).into_owned(),
            r.column(2).into_owned(),
        );
        if self.prismatic {
            Pose {
                rot: *r,
                pos: self.placement.pos + c2 * q,
            }
        } else {
            Pose {
                rot: Matrix3::from_columns(&[c0 * co + c1 * s, c1 * co - c0 * s, c2]),
                pos: self.placement.pos,
            }
        }
    }

    /// `Sᵀ·f`: the z component of the moment or of the force.
    #[inline(always)]
    fn project(&self, f: &Force<T>) -> T {
        if self.prismatic {
            f.lin.z
        } else {
            f.ang.z
        }
    }

    /// `I·S` for the inertia `ic` in this link's frame: the momentum of a
    /// unit joint velocity.
    #[inline(always)]
    fn times_axis(&self, ic: &SpatialInertia<T>) -> Force<T> {
        let (o, h) = (T::zero(), &ic.h);
        if self.prismatic {
            // n = h × z, f = m z
            Force {
                ang: Vector3::new(h.y, -h.x, o),
                lin: Vector3::new(o, o, ic.mass),
            }
        } else {
            // n = I_o z, f = −h × z
            Force {
                ang: ic.inertia.column(2).into_owned(),
                lin: Vector3::new(-h.y, h.x, o),
            }
        }
    }
}

/// A row of a 3×3 matrix, borrowed.
type RowView3<'a, T> = nalgebra::MatrixView1x3<'a, T, nalgebra::U1, nalgebra::U3>;

/// `inertia` given in the child frame of `x`, in the parent frame (as
/// [`SpatialInertia::to_parent`], with the parallel-axis terms as outer
/// products instead of skew-matrix products): `h' = R h + m p`,
/// `I' = R I Rᵀ − p h'ᵀ − (R h) pᵀ + (2 (R h)·p + m p·p) E`.
///
/// `I'` is symmetric (`p h'ᵀ + (R h) pᵀ = p (R h)ᵀ + (R h) pᵀ + m p pᵀ` is),
/// so only its upper triangle is computed and mirrored: `A = R I`, then
/// `(A Rᵀ)_jk = A_j · R_k` for `j ≤ k`, 45 products where the full
/// `R I Rᵀ` and both outer products take 72.
#[inline(always)]
fn inertia_to_parent<T: Real>(inertia: &SpatialInertia<T>, x: &Pose<T>) -> SpatialInertia<T> {
    let (r, p, m) = (&x.rot, &x.pos, inertia.mass);
    let hr = r * inertia.h;
    let h = hr + p * m;
    let d = (hr.dot(p) + hr.dot(p)) + m * p.dot(p);
    let a = r * inertia.inertia;
    let (a0, a1, a2) = (a.row(0), a.row(1), a.row(2));
    let (r0, r1, r2) = (r.row(0), r.row(1), r.row(2));
    // entry (j, k), j ≤ k: row j of A against row k of R, less p_j h'_k + (R h)_j p_k
    let e = |aj: RowView3<'_, T>, rk: RowView3<'_, T>, pj: T, hk: T, hrj: T, pk: T| {
        aj.dot(&rk) - pj * hk - hrj * pk
    };
    let i11 = e(a0, r0, p.x, h.x, hr.x, p.x) + d;
    let i12 = e(a0, r1, p.x, h.y, hr.x, p.y);
    let i13 = e(a0, r2, p.x, h.z, hr.x, p.z);
    let i22 = e(a1, r1, p.y, h.y, hr.y, p.y) + d;
    let i23 = e(a1, r2, p.y, h.z, hr.y, p.z);
    let i33 = e(a2, r2, p.z, h.z, hr.z, p.z) + d;
    let i = Matrix3::new(i11, i12, i13, i12, i22, i23, i13, i23, i33);
    SpatialInertia {
        mass: m,
        h,
        inertia: i,
    }
}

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
        self.body_poses_from(self.local_poses(q))
    }

    /// [`body_poses`](Self::body_poses) from the local poses.
    #[inline]
    fn body_poses_from(&self, mut x: [Pose<T>; N]) -> [Pose<T>; N] {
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
        self.tip_jacobian_from(self.body_poses(q))
    }

    /// [`tip_jacobian`](Self::tip_jacobian) from the body poses.
    #[inline]
    fn tip_jacobian_from(&self, poses: [Pose<T>; N]) -> (Pose<T>, SMatrix<T, 6, N>) {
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
        self.rnea_from(&self.link_poses(q), qd, qdd, g)
    }

    /// The pose of each link frame `i'` in frame `(i − 1)'`.
    #[inline]
    fn link_poses(&self, q: &SVector<T, N>) -> [Pose<T>; N] {
        let mut x = [Pose::identity(); N];
        for ((xi, l), &qi) in x.iter_mut().zip(self.links()).zip(q.iter()) {
            *xi = l.pose(qi);
        }
        x
    }

    /// The links of the `dof` joints.
    #[inline(always)]
    fn links(&self) -> &[Link<T>] {
        self.links.get(..self.dof).unwrap_or(&[])
    }

    /// RNEA from the link poses ([`link_poses`](Self::link_poses)), in the
    /// links' frames: forward, each body's velocity, acceleration and the
    /// force it needs, `f_i = I_i a_i + v_i ×* I_i v_i`; backward, the sum
    /// over its subtree projected on the joint axis.
    fn rnea_from(
        &self,
        x: &[Pose<T>; N],
        qd: &SVector<T, N>,
        qdd: &SVector<T, N>,
        g: Vector3<T>,
    ) -> SVector<T, N> {
        let links = self.links();
        let n = links.len();
        let mut f = [Force::zero(); N];
        let mut v = Motion::zero();
        let mut a = Motion {
            ang: Vector3::zeros(),
            lin: -g,
        };
        for ((((l, xi), fi), &qdi), &qddi) in links
            .iter()
            .zip(x.iter())
            .zip(f.iter_mut())
            .zip(qd.iter())
            .zip(qdd.iter())
        {
            // v_i = X_i v_{i−1} + S q̇, a_i = X_i a_{i−1} + S q̈ + v_i ×ₘ S q̇
            v = v.to_child(xi);
            a = a.to_child(xi);
            if l.prismatic {
                v.lin.z += qdi;
                a.lin.x += v.ang.y * qdi;
                a.lin.y -= v.ang.x * qdi;
                a.lin.z += qddi;
            } else {
                v.ang.z += qdi;
                a.ang.x += v.ang.y * qdi;
                a.ang.y -= v.ang.x * qdi;
                a.ang.z += qddi;
                a.lin.x += v.lin.y * qdi;
                a.lin.y -= v.lin.x * qdi;
            }
            // f_i = I_i a_i + v_i ×* I_i v_i, ×*: [ω × n + v × f; ω × f]
            let mut fb = l.body.mul_motion(&a);
            let mom = l.body.mul_motion(&v);
            fb.ang += v.ang.cross(&mom.ang) + v.lin.cross(&mom.lin);
            fb.lin += v.ang.cross(&mom.lin);
            *fi = fb;
        }
        let mut tau = SVector::<T, N>::zeros();
        let mut f_child = Force::zero();
        let (xs, fs) = (x.get(..n).unwrap_or(&[]), f.get(..n).unwrap_or(&[]));
        let ts = tau.as_mut_slice().get_mut(..n).unwrap_or(&mut []);
        for (((l, xi), fi), ti) in links.iter().zip(xs).zip(fs).zip(ts).rev() {
            let fsum = Force {
                ang: fi.ang + f_child.ang,
                lin: fi.lin + f_child.lin,
            };
            *ti = l.project(&fsum);
            f_child = fsum.to_parent(xi);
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
        self.mass_matrix_from(&self.link_poses(q))
    }

    /// CRBA from the link poses, tip to base: once body `i`'s composite
    /// inertia `I^c_i` is complete, column `i` is `I^c_i S_i` carried towards
    /// the base and projected on each joint, and `I^c_i` is added to its
    /// parent's.
    fn mass_matrix_from(&self, x: &[Pose<T>; N]) -> SMatrix<T, N, N> {
        let links = self.links();
        let mut ic = [SpatialInertia::zero(); N];
        for (slot, l) in ic.iter_mut().zip(links) {
            *slot = l.body;
        }
        let mut m = SMatrix::<T, N, N>::zeros();
        for i in (0..links.len()).rev() {
            // i < dof <= N: always inside; a defined stop otherwise
            let (Some(li), Some(&ici)) = (links.get(i), ic.get(i)) else {
                break;
            };
            let mut f = li.times_axis(&ici);
            put(&mut m, i, i, li.project(&f));
            let mut k = i;
            while k > 0 {
                let (Some(xk), Some(lk)) = (x.get(k), links.get(k - 1)) else {
                    break;
                };
                f = f.to_parent(xk);
                k -= 1;
                let mik = lk.project(&f);
                put(&mut m, i, k, mik);
                put(&mut m, k, i, mik);
            }
            if let (Some(xi), Some(parent)) =
                (x.get(i), i.checked_sub(1).and_then(|p| ic.get_mut(p)))
            {
                *parent = parent.add(&inertia_to_parent(&ici, xi));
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
        self.forward_dynamics_at(&self.configuration(q), qd, tau)
    }

    /// What the dynamics at one `q` share, computed once: the link poses and
    /// `M(q)` (for a caller that needs `M` and the forward dynamics at the
    /// same `q`, as a simulator's sub-step does at its start).
    pub fn configuration(&self, q: &SVector<T, N>) -> Configuration<T, N> {
        // one sine and cosine per joint, for the link poses here and the
        // joint poses of `tip_jacobian_at`
        let mut sc = [(T::zero(), T::one()); N];
        for ((slot, l), &qi) in sc.iter_mut().zip(self.links()).zip(q.iter()) {
            if !l.prismatic {
                *slot = qi.sin_cos();
            }
        }
        let mut x = [Pose::identity(); N];
        for (((xi, l), &qi), &sci) in x.iter_mut().zip(self.links()).zip(q.iter()).zip(&sc) {
            *xi = l.pose_sc(qi, sci);
        }
        let m = self.mass_matrix_from(&x);
        Configuration { q: *q, sc, x, m }
    }

    /// [`tip_jacobian`](Self::tip_jacobian) at a [`Configuration`] of this
    /// chain, from its sines and cosines: the same operations, to the bit.
    pub fn tip_jacobian_at(&self, at: &Configuration<T, N>) -> (Pose<T>, SMatrix<T, 6, N>) {
        let mut x = [Pose::identity(); N];
        for (((xi, j), &qi), &sci) in x.iter_mut().zip(self.joints()).zip(at.q.iter()).zip(&at.sc) {
            *xi = j.pose_sc(qi, sci);
        }
        self.tip_jacobian_from(self.body_poses_from(x))
    }

    /// [`forward_dynamics`](Self::forward_dynamics) at a [`Configuration`]
    /// of this chain: the same operations, to the bit.
    pub fn forward_dynamics_at(
        &self,
        at: &Configuration<T, N>,
        qd: &SVector<T, N>,
        tau: &SVector<T, N>,
    ) -> Option<SVector<T, N>> {
        let rhs = tau - self.rnea_from(&at.x, qd, &SVector::zeros(), self.gravity);
        cholesky_solve(&at.m, &rhs, self.dof)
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

    /// A [`Configuration`]'s mass matrix, tip Jacobian and forward dynamics
    /// are those computed from `q` alone, to the bit (one sine and cosine per
    /// joint shared by the joint and the link poses), the prismatic joint
    /// included, at states across several turns; and with fewer joints than
    /// the capacity.
    #[test]
    fn a_configuration_gives_what_q_gives_to_the_bit() {
        let ch = chain7();
        let (_, qd, tau) = state();
        let same = |a: &[f64], b: &[f64]| {
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(b) {
                assert_eq!(x.to_bits(), y.to_bits(), "{x} != {y}");
            }
        };
        for k in 0..50 {
            let q = SVector::<f64, 7>::from_fn(|i, _| 7.0 * ((k * 7 + i) as f64 * 0.37).sin());
            let at = ch.configuration(&q);
            same(at.mass_matrix().as_slice(), ch.mass_matrix(&q).as_slice());
            let (tip_a, j_a) = ch.tip_jacobian_at(&at);
            let (tip_q, j_q) = ch.tip_jacobian(&q);
            same(j_a.as_slice(), j_q.as_slice());
            same(tip_a.pos.as_slice(), tip_q.pos.as_slice());
            same(tip_a.rot.as_slice(), tip_q.rot.as_slice());
            let fd_a = ch.forward_dynamics_at(&at, &qd, &tau).unwrap();
            let fd_q = ch.forward_dynamics(&q, &qd, &tau).unwrap();
            same(fd_a.as_slice(), fd_q.as_slice());
        }
        // four of seven joints in a chain of capacity 7
        let short = Chain::<f64, 7>::new(&ch.joints()[..4], Pose::identity()).unwrap();
        let q = SVector::<f64, 7>::from_fn(|i, _| 0.4 * i as f64 - 1.0);
        let (tip_a, j_a) = short.tip_jacobian_at(&short.configuration(&q));
        let (tip_q, j_q) = short.tip_jacobian(&q);
        same(j_a.as_slice(), j_q.as_slice());
        same(tip_a.pos.as_slice(), tip_q.pos.as_slice());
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
    fn link_frames_agree_with_joint_frames() {
        // M from the kinetic energy, which runs in the joints' own frames
        let ch = chain7();
        let (q, _, _) = state();
        let m = ch.mass_matrix(&q);
        let e = |i: usize| SVector::<f64, 7>::from_fn(|k, _| if k == i { 1.0 } else { 0.0 });
        let mut worst = 0.0f64;
        for i in 0..7 {
            for j in 0..7 {
                // ½(e_i + e_j)ᵀM(e_i + e_j) − ½e_iᵀMe_i − ½e_jᵀMe_j = M_ij (also for i = j)
                let mij = ch.kinetic_energy(&q, &(e(i) + e(j)))
                    - ch.kinetic_energy(&q, &e(i))
                    - ch.kinetic_energy(&q, &e(j));
                worst = worst.max((m[(i, j)] - mij).abs());
            }
        }
        assert!(worst < 1e-12, "{worst}");
        // every axis kind: the six coordinate axes and a general one
        for axis in [
            Vector3::x(),
            -Vector3::x(),
            Vector3::y(),
            -Vector3::y(),
            Vector3::z(),
            -Vector3::z(),
            Vector3::new(0.3, -0.5, 0.8).normalize(),
        ] {
            let a: Matrix3<f64> = align(&axis);
            assert_eq!(a.column(2).into_owned(), axis);
            assert!((a.transpose() * a - Matrix3::identity()).amax() < 1e-15);
            assert!((a.determinant() - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn inertia_to_parent_matches_the_skew_form() {
        let body = SpatialInertia::from_com(
            2.5,
            Vector3::new(0.1, -0.2, 0.3),
            Matrix3::new(0.3, 0.01, 0.0, 0.01, 0.25, 0.02, 0.0, 0.02, 0.2),
        )
        .unwrap();
        let x = Pose::from_xyz_rpy([0.4, 0.5, -0.1], [0.3, -0.7, 1.1]);
        let (a, b) = (inertia_to_parent(&body, &x), body.to_parent(&x));
        assert_eq!(a.mass, b.mass);
        assert!((a.h - b.h).amax() < 1e-15);
        assert!((a.inertia - b.inertia).amax() < 1e-15);
        assert_eq!(a.inertia, a.inertia.transpose());
    }

    #[test]
    fn cholesky_rejects_indefinite() {
        let a = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(cholesky_solve(&a, &Vector3::new(1.0, 1.0, 1.0), 3).is_none());
    }
}
