//! The virtual trajectory for force tracking, [BaptistaPredictive] section 3.1.
//!
//! In steady contact with a linear wall (`f_n = k_e·δx`, eq. 9) the impedance
//! of eq. (7) settles at `f_n = k_d·k_e/(k_d + k_e)·(x_v − x_e)` (eq. 11), so
//! the virtual position that yields a desired force `f_d` is
//!
//! ```text
//! x_v = x_e + f_d·(k_e + k_d)/(k_e·k_d)                       (12)
//! ```
//!
//! Without knowledge of `k_e`, substituting `k_e = f_n/δx` gives (eq. 13)
//!
//! ```text
//! x_v = x_e + f_d/k_d                            if f_n = 0
//! x_v = x_e + f_d·(k_d·δx + f_n)/(k_d·f_n)       if f_n ≠ 0
//! ```
//!
//! `x_e` is the controller's estimate of the surface location and
//! `δx = x − x_e` the penetration it implies. Eq. (13) divides by the
//! measured force; below [`VirtualTrajectory::min_force`] the measurement is
//! treated as no contact (the first branch), and the estimated compliance
//! `δx/f_n` is clamped at zero (a negative compliance is not physical and
//! arises only from sensor noise or a wrong `x_e`).

use crate::error::{check, ParamError};
use crate::real::Real;

/// How the virtual position is computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stiffness<T: Real> {
    /// Eq. (12): the environment stiffness `k_e` (N/m) is known.
    Known(T),
    /// Eq. (13): `k_e` is unknown and estimated from `f_n` and `δx`.
    Unknown,
}

/// Parameters of the virtual trajectory (eqs 12-13) on one constrained axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VirtualTrajectory<T: Real> {
    /// Target stiffness `k_d` of the force-controlled axis, N/m.
    k_d: T,
    /// Estimated surface location `x_e`, m.
    x_e: T,
    stiffness: Stiffness<T>,
    /// Forces with `|f_n|` at or below this (N) count as no contact in eq. (13).
    min_force: T,
}

impl<T: Real> VirtualTrajectory<T> {
    /// `k_d > 0` (N/m), `x_e` finite (m), `k_e > 0` when known, `min_force >= 0` (N).
    pub fn new(k_d: T, x_e: T, stiffness: Stiffness<T>, min_force: T) -> Result<Self, ParamError> {
        check::positive(k_d, "k_d")?;
        check::finite(x_e, "x_e")?;
        if let Stiffness::Known(k_e) = stiffness {
            check::positive(k_e, "k_e")?;
        }
        check::non_negative(min_force, "min_force")?;
        Ok(Self {
            k_d,
            x_e,
            stiffness,
            min_force,
        })
    }

    /// Estimated surface location `x_e` (m).
    pub fn x_e(&self) -> T {
        self.x_e
    }

    /// The contact threshold of eq. (13), N.
    pub fn min_force(&self) -> T {
        self.min_force
    }

    /// The stiffness mode.
    pub fn stiffness(&self) -> Stiffness<T> {
        self.stiffness
    }

    /// The virtual position `x_v` for a desired force `f_d`, the measured
    /// normal force `f_n` and the measured position `x` along the axis.
    #[inline]
    pub fn position(&self, f_d: T, f_n: T, x: T) -> T {
        match self.stiffness {
            // [BaptistaPredictive], eq. (12)
            Stiffness::Known(k_e) => self.x_e + f_d * (k_e + self.k_d) / (k_e * self.k_d),
            Stiffness::Unknown => {
                if f_n.abs() <= self.min_force {
                    // [BaptistaPredictive], eq. (13), no contact
                    self.x_e + f_d / self.k_d
                } else {
                    // [BaptistaPredictive], eq. (13), contact: f_d·(k_d·δx + f_n)/(k_d·f_n)
                    //   = f_d·(δx/f_n + 1/k_d), with the compliance δx/f_n ≥ 0
                    let delta_x = x - self.x_e;
                    let compliance = (delta_x / f_n).max(T::zero());
                    self.x_e + f_d * (compliance + T::one() / self.k_d)
                }
            }
        }
    }
}

/// Steady-state contact force of the impedance against a linear wall, eq. (11):
/// `f_n,ss = k_d·k_e/(k_d + k_e)·(x_v − x_e)`.
#[inline]
pub fn steady_state_force<T: Real>(k_d: T, k_e: T, x_v: T, x_e: T) -> T {
    k_d * k_e / (k_d + k_e) * (x_v - x_e)
}

/// Steady-state position, eq. (10): `x_ss = (k_d·x_v + k_e·x_e)/(k_d + k_e)`.
#[inline]
pub fn steady_state_position<T: Real>(k_d: T, k_e: T, x_v: T, x_e: T) -> T {
    (k_d * x_v + k_e * x_e) / (k_d + k_e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq12_inverts_eq11() {
        let (k_d, k_e, x_e, f_d): (f64, f64, f64, f64) = (250.0, 1000.0, 0.5, 10.0);
        let vt = VirtualTrajectory::new(k_d, x_e, Stiffness::Known(k_e), 0.0).unwrap();
        let x_v = vt.position(f_d, 0.0, 0.0);
        // 0.5 + 10·1250/250000 = 0.55
        assert!((x_v - 0.55).abs() < 1e-12);
        assert!((steady_state_force(k_d, k_e, x_v, x_e) - f_d).abs() < 1e-9);
    }

    #[test]
    fn eq13_by_hand() {
        let vt = VirtualTrajectory::<f64>::new(250.0, 0.5, Stiffness::Unknown, 1e-6).unwrap();
        // no contact: x_e + f_d/k_d = 0.5 + 10/250
        assert!((vt.position(10.0, 0.0, 0.49) - 0.54).abs() < 1e-12);
        // contact at δx = 0.01 with f_n = 10 (k_e = 1000): same as eq. (12)
        let x_v = vt.position(10.0, 10.0, 0.51);
        assert!((x_v - 0.55).abs() < 1e-12);
        // f_n = 5 at δx = 0.005: x_v = 0.5 + 10·(250·0.005 + 5)/(250·5) = 0.55
        assert!((vt.position(10.0, 5.0, 0.505) - 0.55).abs() < 1e-12);
        // negative compliance (wall estimate behind the tool) is clamped
        assert!((vt.position(10.0, 5.0, 0.49) - 0.54).abs() < 1e-12);
    }

    #[test]
    fn eq13_at_equilibrium_is_eq12() {
        // At the steady state of a linear wall, eq. (13) returns the x_v of eq. (12).
        let (k_d, k_e, x_e, f_d): (f64, f64, f64, f64) = (250.0, 1000.0, 0.5, 10.0);
        let known = VirtualTrajectory::new(k_d, x_e, Stiffness::Known(k_e), 0.0).unwrap();
        let unknown = VirtualTrajectory::new(k_d, x_e, Stiffness::Unknown, 0.0).unwrap();
        let x_v = known.position(f_d, 0.0, 0.0);
        let x_ss = steady_state_position(k_d, k_e, x_v, x_e);
        let f_ss = k_e * (x_ss - x_e);
        assert!((unknown.position(f_d, f_ss, x_ss) - x_v).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_parameters() {
        assert_eq!(
            VirtualTrajectory::new(0.0, 0.5, Stiffness::Unknown, 0.0),
            Err(ParamError::not_positive("k_d").got(0.0))
        );
        assert_eq!(
            VirtualTrajectory::new(1.0, 0.5, Stiffness::Known(-1.0), 0.0),
            Err(ParamError::not_positive("k_e").got(-1.0))
        );
    }
}
