//! Serial kinematic chains: forward kinematics, geometric Jacobian, `J̇·q̇`,
//! recursive Newton-Euler inverse dynamics (RNEA), the composite rigid body
//! algorithm (CRBA) for the mass matrix, gravity and Coriolis terms and
//! forward dynamics, all allocation-free.
//!
//! A [`Chain<T, N>`] holds up to `N` movable joints (the capacity, a const
//! generic) and a runtime number [`dof`](Chain::dof) of them. Vectors and
//! matrices are `N`-sized; entries past `dof` are zero. Body `i` is
//! everything rigidly attached to the child side of joint `i` (fixed joints
//! already merged); its frame is joint `i`'s frame after the joint's motion,
//! and its pose in body `i − 1`'s frame is `placement_i · joint_i(q_i)`.
//! Body 0 is the base: fixed, massless as far as the dynamics care.
//!
//! The algorithms are those of Featherstone, *Rigid Body Dynamics
//! Algorithms* (2008): RNEA table 5.1, CRBA table 6.2, in body coordinates,
//! with gravity as a fictitious base acceleration `a_0 = −g`.
//!
//! ```
//! use forcectl_core::chain::{Chain, Joint, Pose, SpatialInertia};
//! use forcectl_core::nalgebra::{Matrix3, SVector, Vector3};
//! // a pendulum: 2 kg at 0.5 m along x, turning about z, gravity along -y
//! let body = SpatialInertia::from_com(2.0, Vector3::new(0.5, 0.0, 0.0), Matrix3::zeros()).unwrap();
//! let j = Joint::revolute(Pose::identity(), Vector3::z(), body).unwrap();
//! let mut chain = Chain::<f64, 7>::new(&[j], Pose::identity()).unwrap();
//! chain.set_gravity(Vector3::new(0.0, -9.81, 0.0));
//! let g = chain.gravity_torques(&SVector::zeros());
//! assert!((g[0] - 2.0 * 9.81 * 0.5).abs() < 1e-12);
//! ```

mod algorithms;
pub use algorithms::Configuration;
pub mod spatial;
mod task;

pub use spatial::{check_inertia, rodrigues, skew, Force, Motion, Pose, SpatialInertia};
pub use task::{rotation_vector, TaskChain};

use nalgebra::Vector3;

use crate::error::ParamError;
use crate::real::{c, Real};

/// What a movable joint does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JointKind {
    /// Rotation about the axis through the joint frame's origin; `q` in rad.
    #[default]
    Revolute,
    /// Translation along the axis; `q` in m.
    Prismatic,
}

/// Limits and losses of one joint, as a URDF gives them (not used by the
/// rigid-body algorithms; a simulator applies damping and friction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits<T: Real> {
    /// Lower position limit, rad or m (`-∞` if none).
    pub lower: T,
    /// Upper position limit, rad or m (`+∞` if none).
    pub upper: T,
    /// Velocity limit, rad/s or m/s (`+∞` if none).
    pub velocity: T,
    /// Effort limit, N·m or N (`+∞` if none).
    pub effort: T,
    /// Viscous damping, N·m·s/rad or N·s/m.
    pub damping: T,
    /// Coulomb (dry) friction, N·m or N.
    pub friction: T,
}

impl<T: Real> Default for JointLimits<T> {
    fn default() -> Self {
        let inf = c::<T>(f64::INFINITY);
        Self {
            lower: -inf,
            upper: inf,
            velocity: inf,
            effort: inf,
            damping: T::zero(),
            friction: T::zero(),
        }
    }
}

/// One movable joint and the body it carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint<T: Real> {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The joint frame (at `q = 0`) in the previous body's frame.
    pub placement: Pose<T>,
    /// Unit axis in the joint frame.
    pub axis: Vector3<T>,
    /// The carried body's spatial inertia in the joint frame.
    pub inertia: SpatialInertia<T>,
    /// Limits, damping and friction.
    pub limits: JointLimits<T>,
}

impl<T: Real> Default for Joint<T> {
    fn default() -> Self {
        Self {
            kind: JointKind::Revolute,
            placement: Pose::identity(),
            axis: Vector3::z(),
            inertia: SpatialInertia::zero(),
            limits: JointLimits::default(),
        }
    }
}

impl<T: Real> Joint<T> {
    /// A joint of `kind` about/along `axis` (normalised here; must not be
    /// zero) at `placement`, carrying `inertia`.
    pub fn new(
        kind: JointKind,
        placement: Pose<T>,
        axis: Vector3<T>,
        inertia: SpatialInertia<T>,
    ) -> Result<Self, ParamError> {
        if !axis.iter().all(|x| x.is_finite()) {
            return Err(ParamError::not_finite("axis"));
        }
        let n = axis.norm();
        if !(n > c::<T>(1e-12)) {
            return Err(ParamError::not_positive("axis"));
        }
        if !placement.is_valid() {
            return Err(ParamError::out_of_range("placement"));
        }
        Ok(Self {
            kind,
            placement,
            axis: axis / n,
            inertia,
            limits: JointLimits::default(),
        })
    }

    /// A revolute joint.
    pub fn revolute(
        placement: Pose<T>,
        axis: Vector3<T>,
        inertia: SpatialInertia<T>,
    ) -> Result<Self, ParamError> {
        Self::new(JointKind::Revolute, placement, axis, inertia)
    }

    /// A prismatic joint.
    pub fn prismatic(
        placement: Pose<T>,
        axis: Vector3<T>,
        inertia: SpatialInertia<T>,
    ) -> Result<Self, ParamError> {
        Self::new(JointKind::Prismatic, placement, axis, inertia)
    }

    /// With these limits.
    pub fn with_limits(mut self, limits: JointLimits<T>) -> Self {
        self.limits = limits;
        self
    }

    /// The joint's own motion: `q` about (revolute) or along (prismatic) the axis.
    #[inline]
    pub fn motion(&self, q: T) -> Pose<T> {
        match self.kind {
            JointKind::Revolute => Pose::axis_angle(&self.axis, q),
            JointKind::Prismatic => Pose {
                rot: nalgebra::Matrix3::identity(),
                pos: self.axis * q,
            },
        }
    }

    /// The body frame in the previous body's frame at joint position `q`.
    #[inline]
    pub fn pose(&self, q: T) -> Pose<T> {
        let sc = match self.kind {
            JointKind::Revolute => q.sin_cos(),
            JointKind::Prismatic => (T::zero(), T::one()),
        };
        self.pose_sc(q, sc)
    }

    /// [`pose`](Self::pose) with `(sin q, cos q)` given (read by a revolute
    /// joint only): the same operations.
    #[inline]
    pub(crate) fn pose_sc(&self, q: T, (s, co): (T, T)) -> Pose<T> {
        match self.kind {
            JointKind::Revolute => self
                .placement
                .compose(&Pose::rotation(spatial::rodrigues_sc(&self.axis, s, co))),
            JointKind::Prismatic => Pose {
                rot: self.placement.rot,
                pos: self.placement.pos + self.placement.rot * (self.axis * q),
            },
        }
    }
}

/// A serial chain of at most `N` movable joints, from a fixed base to a tip frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chain<T: Real, const N: usize> {
    joints: [Joint<T>; N],
    /// The joints and bodies as the dynamics use them (from `joints`).
    links: [algorithms::Link<T>; N],
    dof: usize,
    tip: Pose<T>,
    gravity: Vector3<T>,
}

impl<T: Real, const N: usize> Chain<T, N> {
    /// A chain of `joints` (base to tip), the tip frame given in the last
    /// body's frame (the base frame if there are no joints). Gravity is
    /// `(0, 0, −9.81)` m/s² in the base frame until
    /// [`set_gravity`](Self::set_gravity). Error:
    /// [`ParamError::OutOfRange`]`("joints")` with more than `N` joints,
    /// `("tip")` for a tip pose that is not a rigid transform.
    pub fn new(joints: &[Joint<T>], tip: Pose<T>) -> Result<Self, ParamError> {
        if joints.len() > N {
            return Err(ParamError::out_of_range("joints"));
        }
        if !tip.is_valid() {
            return Err(ParamError::out_of_range("tip"));
        }
        let mut all = [Joint::default(); N];
        for (slot, j) in all.iter_mut().zip(joints) {
            *slot = *j;
        }
        Ok(Self {
            joints: all,
            links: algorithms::links(&all, joints.len()),
            dof: joints.len(),
            tip,
            gravity: Vector3::new(T::zero(), T::zero(), c(-9.81)),
        })
    }

    /// The number of movable joints (`<= N`).
    #[inline]
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The movable joints, base to tip.
    #[inline]
    pub fn joints(&self) -> &[Joint<T>] {
        self.joints.get(..self.dof).unwrap_or(&[])
    }

    /// The tip frame in the last body's frame.
    #[inline]
    pub fn tip(&self) -> &Pose<T> {
        &self.tip
    }

    /// Moves the tip frame (a tool, say), given in the last body's frame.
    pub fn set_tip(&mut self, tip: Pose<T>) -> Result<(), ParamError> {
        if !tip.is_valid() {
            return Err(ParamError::out_of_range("tip"));
        }
        self.tip = tip;
        Ok(())
    }

    /// Adds a rigid body (a tool, a payload) to the last body, its inertia
    /// given in the tip frame.
    pub fn attach_at_tip(&mut self, inertia: &SpatialInertia<T>) {
        if let Some(last) = self.dof.checked_sub(1).and_then(|i| self.joints.get_mut(i)) {
            last.inertia = last.inertia.add(&inertia.to_parent(&self.tip));
        }
        self.links = algorithms::links(&self.joints, self.dof);
    }

    /// Gravitational acceleration in the base frame, m/s².
    #[inline]
    pub fn gravity(&self) -> Vector3<T> {
        self.gravity
    }

    /// Sets the gravitational acceleration in the base frame, m/s².
    pub fn set_gravity(&mut self, g: Vector3<T>) {
        self.gravity = g;
    }
}
