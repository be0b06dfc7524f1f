//! The second-order target impedance, [BaptistaPredictive] eqs (5)-(7).
//!
//! ```text
//! M_d ẍ − B_d (ẋ_d − ẋ) − K_d (x_d − x) = −f_e            (5)
//! u = M_d⁻¹ (B_d ė + K_d e − f_e),  e = x_d − x           (6)
//! ```
//!
//! `f_e` is the force the robot exerts on the environment (positive when it
//! pushes into a surface along the axis). The matrices are diagonal, so every
//! axis is an independent mass-spring-damper.

use nalgebra::SVector;

use crate::error::{check, ParamError};
use crate::real::{c, Real};

/// Diagonal target impedance in `N` task-space axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impedance<T: Real, const N: usize> {
    /// Target inertia `M_d` (diagonal), kg.
    m_d: SVector<T, N>,
    /// Target damping `B_d` (diagonal), N·s/m.
    b_d: SVector<T, N>,
    /// Target stiffness `K_d` (diagonal), N/m.
    k_d: SVector<T, N>,
}

impl<T: Real, const N: usize> Impedance<T, N> {
    /// A target impedance from its diagonal inertia (`> 0`), damping (`>= 0`)
    /// and stiffness (`>= 0`).
    pub fn new(
        m_d: SVector<T, N>,
        b_d: SVector<T, N>,
        k_d: SVector<T, N>,
    ) -> Result<Self, ParamError> {
        check::each(&m_d, "m_d", check::positive)?;
        check::each(&b_d, "b_d", check::non_negative)?;
        check::each(&k_d, "k_d", check::non_negative)?;
        Ok(Self { m_d, b_d, k_d })
    }

    /// A critically damped impedance: `b_d = 2·sqrt(m_d·k_d)` on every axis.
    pub fn critically_damped(m_d: SVector<T, N>, k_d: SVector<T, N>) -> Result<Self, ParamError> {
        Self::with_damping_ratio(m_d, k_d, SVector::repeat(T::one()))
    }

    /// An impedance with damping ratio `zeta` per axis: `b_d = 2·ζ·sqrt(m_d·k_d)`.
    pub fn with_damping_ratio(
        m_d: SVector<T, N>,
        k_d: SVector<T, N>,
        zeta: SVector<T, N>,
    ) -> Result<Self, ParamError> {
        check::each(&m_d, "m_d", check::positive)?;
        check::each(&k_d, "k_d", check::non_negative)?;
        check::each(&zeta, "zeta", check::non_negative)?;
        let mut b_d = SVector::<T, N>::zeros();
        for (((b, &m), &k), &z) in b_d
            .iter_mut()
            .zip(m_d.iter())
            .zip(k_d.iter())
            .zip(zeta.iter())
        {
            *b = critical_damping(m, k) * z;
        }
        Self::new(m_d, b_d, k_d)
    }

    /// Target inertia `M_d` (diagonal).
    pub fn m_d(&self) -> &SVector<T, N> {
        &self.m_d
    }
    /// Target damping `B_d` (diagonal).
    pub fn b_d(&self) -> &SVector<T, N> {
        &self.b_d
    }
    /// Target stiffness `K_d` (diagonal).
    pub fn k_d(&self) -> &SVector<T, N> {
        &self.k_d
    }

    /// Target acceleration of eq. (6): `u = M_d⁻¹ (B_d ė + K_d e − f_e)` with
    /// `e = x_d − x`, `ė = ẋ_d − ẋ`.
    #[inline]
    pub fn acceleration(
        &self,
        e: &SVector<T, N>,
        e_dot: &SVector<T, N>,
        f_e: &SVector<T, N>,
    ) -> SVector<T, N> {
        let mut u = SVector::<T, N>::zeros();
        for (i, (((out, &e), &e_dot), &f)) in u
            .iter_mut()
            .zip(e.iter())
            .zip(e_dot.iter())
            .zip(f_e.iter())
            .enumerate()
        {
            *out = self.axis_acceleration(i, e, e_dot, f);
        }
        u
    }

    /// Eq. (6) on one axis (eq. (7) when the axis is force-controlled and the
    /// errors are taken against the virtual position `x_v`). An axis index out
    /// of range returns 0.
    #[inline]
    pub fn axis_acceleration(&self, axis: usize, e: T, e_dot: T, f_e: T) -> T {
        match (self.m_d.get(axis), self.b_d.get(axis), self.k_d.get(axis)) {
            (Some(&m), Some(&b), Some(&k)) => (b * e_dot + k * e - f_e) / m,
            _ => T::zero(),
        }
    }
}

/// Critical damping of a mass-spring pair: `2·sqrt(m·k)`.
#[inline]
pub fn critical_damping<T: Real>(m: T, k: T) -> T {
    c::<T>(2.0) * (m * k).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn critically_damped_values() {
        let imp = Impedance::<f64, 2>::critically_damped(
            Vector2::new(2.5, 2.5),
            Vector2::new(250.0, 2500.0),
        )
        .unwrap();
        // 2·sqrt(2.5·250) = 50, 2·sqrt(2.5·2500) = 158.113883...
        assert!((imp.b_d()[0] - 50.0).abs() < 1e-12);
        assert!((imp.b_d()[1] - 158.113_883_008_418_97).abs() < 1e-9);
    }

    #[test]
    fn eq6_by_hand() {
        let imp = Impedance::<f64, 2>::new(
            Vector2::new(2.0, 4.0),
            Vector2::new(10.0, 20.0),
            Vector2::new(100.0, 400.0),
        )
        .unwrap();
        let u = imp.acceleration(
            &Vector2::new(0.01, -0.02),
            &Vector2::new(0.1, 0.2),
            &Vector2::new(3.0, -1.0),
        );
        // axis 0: (10·0.1 + 100·0.01 − 3)/2 = (1 + 1 − 3)/2 = −0.5
        // axis 1: (20·0.2 + 400·(−0.02) + 1)/4 = (4 − 8 + 1)/4 = −0.75
        assert!((u[0] + 0.5).abs() < 1e-12);
        assert!((u[1] + 0.75).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_parameters() {
        let bad = Impedance::new(
            Vector2::new(0.0, 1.0),
            Vector2::new(1.0, 1.0),
            Vector2::new(1.0, 1.0),
        );
        assert_eq!(bad, Err(ParamError::not_positive("m_d").at(0).got(0.0)));
        let bad = Impedance::new(
            Vector2::new(1.0, 1.0),
            Vector2::new(1.0, 1.0),
            Vector2::new(-1.0, 1.0),
        );
        assert_eq!(bad, Err(ParamError::negative("k_d").at(0).got(-1.0)));
        let bad = Impedance::new(
            Vector2::new(1.0, 1.0),
            Vector2::new(f64::NAN, 1.0),
            Vector2::new(1.0, 1.0),
        );
        assert_eq!(bad, Err(ParamError::not_finite("b_d").at(0).got(f64::NAN)));
    }
}
