//! Rigid transforms and spatial inertias, the small part of spatial algebra
//! (Featherstone, *Rigid Body Dynamics Algorithms*, 2008, ch. 2) that the
//! chain algorithms need. Motions are `(ω, v)` pairs, forces `(n, f)` pairs,
//! both expressed in one body frame at its origin; no 6×6 matrices are formed.

use nalgebra::{Matrix3, Matrix4, Vector3};

use crate::error::ParamError;
use crate::real::{c, Real};

/// A rigid transform `x ↦ R·x + p`: the pose of a child frame in its parent
/// (columns of `rot` are the child's axes in parent coordinates, `pos` the
/// child's origin in parent coordinates, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose<T: Real> {
    /// Rotation `R` (orthonormal, det = +1).
    pub rot: Matrix3<T>,
    /// Translation `p`, m.
    pub pos: Vector3<T>,
}

impl<T: Real> Default for Pose<T> {
    fn default() -> Self {
        Self::identity()
    }
}

impl<T: Real> Pose<T> {
    /// The identity transform.
    pub fn identity() -> Self {
        Self {
            rot: Matrix3::identity(),
            pos: Vector3::zeros(),
        }
    }

    /// A pure translation.
    pub fn translation(x: T, y: T, z: T) -> Self {
        Self {
            rot: Matrix3::identity(),
            pos: Vector3::new(x, y, z),
        }
    }

    /// A pure rotation.
    pub fn rotation(rot: Matrix3<T>) -> Self {
        Self {
            rot,
            pos: Vector3::zeros(),
        }
    }

    /// Rotation by `angle` (rad) about the unit vector `axis` (Rodrigues).
    pub fn axis_angle(axis: &Vector3<T>, angle: T) -> Self {
        Self::rotation(rodrigues(axis, angle))
    }

    /// Rotation about x by `a` (rad).
    pub fn rot_x(a: T) -> Self {
        let (s, co) = a.sin_cos();
        let (o, l) = (T::zero(), T::one());
        Self::rotation(Matrix3::new(l, o, o, o, co, -s, o, s, co))
    }

    /// Rotation about y by `a` (rad).
    pub fn rot_y(a: T) -> Self {
        let (s, co) = a.sin_cos();
        let (o, l) = (T::zero(), T::one());
        Self::rotation(Matrix3::new(co, o, s, o, l, o, -s, o, co))
    }

    /// Rotation about z by `a` (rad).
    pub fn rot_z(a: T) -> Self {
        let (s, co) = a.sin_cos();
        let (o, l) = (T::zero(), T::one());
        Self::rotation(Matrix3::new(co, -s, o, s, co, o, o, o, l))
    }

    /// URDF's `<origin xyz rpy>`: translation by `xyz`, then the fixed-axis
    /// roll-pitch-yaw rotation `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
    pub fn from_xyz_rpy(xyz: [T; 3], rpy: [T; 3]) -> Self {
        let r = Self::rot_z(rpy[2]).rot * Self::rot_y(rpy[1]).rot * Self::rot_x(rpy[0]).rot;
        Self {
            rot: r,
            pos: Vector3::new(xyz[0], xyz[1], xyz[2]),
        }
    }

    /// `self ∘ other`: `other` is expressed in `self`'s child frame.
    #[inline]
    pub fn compose(&self, other: &Self) -> Self {
        Self {
            rot: self.rot * other.rot,
            pos: self.rot * other.pos + self.pos,
        }
    }

    /// The inverse transform.
    #[inline]
    pub fn inverse(&self) -> Self {
        let rt = self.rot.transpose();
        Self {
            rot: rt,
            pos: -(rt * self.pos),
        }
    }

    /// Maps a point from the child frame to the parent frame.
    #[inline]
    pub fn transform_point(&self, x: &Vector3<T>) -> Vector3<T> {
        self.rot * x + self.pos
    }

    /// The 4×4 homogeneous matrix `[R p; 0 1]`.
    pub fn to_homogeneous(&self) -> Matrix4<T> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.pos);
        m
    }

    /// `true` when every entry is finite and `R` is a rotation to within
    /// `1e-6` (`‖RᵀR − I‖_max` and `|det R − 1|`).
    pub fn is_valid(&self) -> bool {
        let finite = self
            .rot
            .iter()
            .chain(self.pos.iter())
            .all(|x| x.is_finite());
        let tol = c::<T>(1e-6);
        finite
            && (self.rot.transpose() * self.rot - Matrix3::identity()).amax() < tol
            && (self.rot.determinant() - T::one()).abs() < tol
    }
}

/// Rodrigues' formula `R = I + sin θ·[k]× + (1 − cos θ)·[k]×²` for a unit
/// `k`, written as `cos θ·I + sin θ·[k]× + (1 − cos θ)·k·kᵀ` (no matrix product).
#[inline]
pub fn rodrigues<T: Real>(k: &Vector3<T>, angle: T) -> Matrix3<T> {
    let (s, co) = angle.sin_cos();
    rodrigues_sc(k, s, co)
}

/// [`rodrigues`] from the angle's sine and cosine.
#[inline]
pub(crate) fn rodrigues_sc<T: Real>(k: &Vector3<T>, s: T, co: T) -> Matrix3<T> {
    let v = T::one() - co;
    let (x, y, z) = (k.x, k.y, k.z);
    Matrix3::new(
        co + v * x * x,
        v * x * y - s * z,
        v * x * z + s * y,
        v * x * y + s * z,
        co + v * y * y,
        v * y * z - s * x,
        v * x * z - s * y,
        v * y * z + s * x,
        co + v * z * z,
    )
}

/// The cross-product matrix `[a]×`, with `[a]×·b = a × b`.
#[inline]
pub fn skew<T: Real>(a: &Vector3<T>) -> Matrix3<T> {
    let o = T::zero();
    Matrix3::new(o, -a.z, a.y, a.z, o, -a.x, -a.y, a.x, o)
}

/// A spatial motion vector: angular velocity `ω` (rad/s) and the linear
/// velocity `v` of the frame's origin (m/s), or their accelerations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion<T: Real> {
    /// Angular part `ω`.
    pub ang: Vector3<T>,
    /// Linear part `v` (at the frame origin).
    pub lin: Vector3<T>,
}

impl<T: Real> Motion<T> {
    /// The zero motion.
    pub fn zero() -> Self {
        Self {
            ang: Vector3::zeros(),
            lin: Vector3::zeros(),
        }
    }

    /// Expresses a motion of the parent frame in the child frame of `x`
    /// (the pose of the child in the parent): `ω' = Rᵀω`, `v' = Rᵀ(v + ω × p)`.
    #[inline]
    pub fn to_child(&self, x: &Pose<T>) -> Self {
        let rt = x.rot.transpose();
        Self {
            ang: rt * self.ang,
            lin: rt * (self.lin + self.ang.cross(&x.pos)),
        }
    }
}

/// A spatial force: moment `n` about the frame origin (N·m) and force `f` (N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Force<T: Real> {
    /// Moment about the frame origin.
    pub ang: Vector3<T>,
    /// Force.
    pub lin: Vector3<T>,
}

impl<T: Real> Force<T> {
    /// The zero force.
    pub fn zero() -> Self {
        Self {
            ang: Vector3::zeros(),
            lin: Vector3::zeros(),
        }
    }

    /// Expresses a force given in the child frame of `x` in the parent
    /// frame: `f' = R f`, `n' = R n + p × f'`.
    #[inline]
    pub fn to_parent(&self, x: &Pose<T>) -> Self {
        let f = x.rot * self.lin;
        Self {
            ang: x.rot * self.ang + x.pos.cross(&f),
            lin: f,
        }
    }
}

/// The spatial inertia of a rigid body about a frame's origin: mass `m`
/// (kg), first moment `h = m·c` (kg·m, `c` the centre of mass) and the
/// rotational inertia about the origin `I_o = I_c − m·[c]×²` (kg·m²).
/// Linear in its parameters, so bodies merge by addition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialInertia<T: Real> {
    /// Mass `m`, kg.
    pub mass: T,
    /// First moment of mass `h = m·c`, kg·m.
    pub h: Vector3<T>,
    /// Rotational inertia about the frame origin, kg·m².
    pub inertia: Matrix3<T>,
}

impl<T: Real> Default for SpatialInertia<T> {
    fn default() -> Self {
        Self::zero()
    }
}

impl<T: Real> SpatialInertia<T> {
    /// No mass at all.
    pub fn zero() -> Self {
        Self {
            mass: T::zero(),
            h: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }
    }

    /// A body of `mass` (kg) with centre of mass `com` (m) and rotational
    /// inertia `inertia_com` about the centre of mass, frame axes (kg·m²).
    /// Validated: everything finite, `mass >= 0`, the inertia symmetric and
    /// positive semi-definite with principal moments obeying the triangle
    /// inequality (a physical body); see [`check_inertia`].
    pub fn from_com(mass: T, com: Vector3<T>, inertia_com: Matrix3<T>) -> Result<Self, ParamError> {
        crate::error::check::non_negative(mass, "mass")?;
        if !com.iter().all(|x| x.is_finite()) {
            return Err(ParamError::not_finite("com"));
        }
        check_inertia(&inertia_com)?;
        Ok(Self::from_com_unchecked(mass, com, inertia_com))
    }

    /// [`from_com`](Self::from_com) without the checks.
    pub fn from_com_unchecked(mass: T, com: Vector3<T>, inertia_com: Matrix3<T>) -> Self {
        let cx = skew(&com);
        Self {
            mass,
            h: com * mass,
            inertia: inertia_com - cx * cx * mass,
        }
    }

    /// The centre of mass (the origin if massless), m.
    pub fn com(&self) -> Vector3<T> {
        if self.mass > T::zero() {
            self.h / self.mass
        } else {
            Vector3::zeros()
        }
    }

    /// The sum of two inertias about the same frame.
    #[inline]
    pub fn add(&self, o: &Self) -> Self {
        Self {
            mass: self.mass + o.mass,
            h: self.h + o.h,
            inertia: self.inertia + o.inertia,
        }
    }

    /// This inertia, given in the child frame of `x`, expressed in the
    /// parent frame: `h' = R h + m p`,
    /// `I' = R I Rᵀ − ([Rh]×[p]× + [p]×[Rh]×) − m·[p]×²`.
    #[inline]
    pub fn to_parent(&self, x: &Pose<T>) -> Self {
        let hr = x.rot * self.h;
        let px = skew(&x.pos);
        let hx = skew(&hr);
        Self {
            mass: self.mass,
            h: hr + x.pos * self.mass,
            inertia: x.rot * self.inertia * x.rot.transpose()
                - (hx * px + px * hx)
                - px * px * self.mass,
        }
    }

    /// `I·v`: the momentum `(n, f)` of a body moving with `v`:
    /// `n = I_o ω + h × v`, `f = m v − h × ω`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion<T>) -> Force<T> {
        Force {
            ang: self.inertia * v.ang + self.h.cross(&v.lin),
            lin: v.lin * self.mass - self.h.cross(&v.ang),
        }
    }
}

/// Checks a rotational inertia about the centre of mass: finite, symmetric
/// (to 1e-9 of its largest entry), principal moments `>= 0` and satisfying
/// the triangle inequality `I_a + I_b >= I_c` (to the same tolerance).
/// Errors: [`ParamError::NotFinite`]`("inertia")`,
/// [`ParamError::OutOfRange`]`("inertia")`.
pub fn check_inertia<T: Real>(i: &Matrix3<T>) -> Result<(), ParamError> {
    if !i.iter().all(|x| x.is_finite()) {
        return Err(ParamError::not_finite("inertia"));
    }
    let scale = i.amax();
    let tol = scale * c::<T>(1e-9);
    if (i - i.transpose()).amax() > tol {
        return Err(ParamError::out_of_range("inertia"));
    }
    if scale == T::zero() {
        return Ok(());
    }
    let eig = i.symmetric_eigenvalues();
    let (a, b, d) = (eig.x, eig.y, eig.z);
    let ok = a >= -tol
        && b >= -tol
        && d >= -tol
        && a + b >= d - tol
        && a + d >= b - tol
        && b + d >= a - tol;
    if ok {
        Ok(())
    } else {
        Err(ParamError::out_of_range("inertia"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inertia_transform_matches_parallel_axis() {
        let ic = Matrix3::new(0.3, 0.01, 0.0, 0.01, 0.25, 0.02, 0.0, 0.02, 0.2);
        let com = Vector3::new(0.1, -0.2, 0.3);
        let body = SpatialInertia::from_com(2.0, com, ic).unwrap();
        let x = Pose::from_xyz_rpy([0.4, 0.5, -0.1], [0.3, -0.7, 1.1]);
        let moved = body.to_parent(&x);
        // direct: centre of mass and inertia rotated, then parallel axis
        let direct = SpatialInertia::from_com_unchecked(
            2.0,
            x.transform_point(&com),
            x.rot * ic * x.rot.transpose(),
        );
        assert!((moved.h - direct.h).norm() < 1e-14);
        assert!((moved.inertia - direct.inertia).amax() < 1e-14);
    }

    #[test]
    fn non_physical_inertia_rejected() {
        let bad = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 3.0));
        assert_eq!(
            check_inertia(&bad),
            Err(ParamError::out_of_range("inertia"))
        );
        let neg = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0));
        assert!(check_inertia(&neg).is_err());
        assert!(SpatialInertia::from_com(-1.0, Vector3::zeros(), Matrix3::zeros()).is_err());
    }
}
