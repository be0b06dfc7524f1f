//! Contact laws: the normal force as a function of penetration and its rate,
//! and dry friction along the sliding direction.

/// The law of the normal contact force `f_n(δ, δ̇)` (N) for penetration
/// `δ > 0` (m) and penetration rate `δ̇` (m/s). Every law returns zero
/// without penetration and never pulls (`f_n >= 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalLaw {
    /// [BaptistaPredictive], eq. (3) (Marhefka & Orin): `f_n = k_e·δ + ρ_e·δ·δ̇`, with
    /// `ρ_e` in N·s/m².
    MarhefkaOrin {
        /// Damping coefficient `ρ_e`, N·s/m².
        rho: f64,
    },
    /// Hunt-Crossley: `f_n = k_e·δⁿ + λ·δⁿ·δ̇`.
    HuntCrossley {
        /// Exponent `n` (1.5 for Hertzian contact).
        exponent: f64,
        /// Damping `λ`, N·s/m^(n+1).
        lambda: f64,
    },
    /// Linear spring-damper `f_n = k_e·δ + b·δ̇` (clamped at zero: it would
    /// otherwise pull when separating fast).
    Linear {
        /// Damping `b`, N·s/m.
        damping: f64,
    },
}

impl NormalLaw {
    /// The normal force for stiffness `k_e` (N/m, or N/mⁿ for Hunt-Crossley).
    #[inline]
    pub fn force(&self, k_e: f64, delta: f64, delta_dot: f64) -> f64 {
        if !(delta > 0.0) {
            return 0.0;
        }
        let f = match *self {
            // [BaptistaPredictive], eq. (3): f_n = k_e δx + ρ_e(δx) ẋ, with ρ_e(δx) = ρ_e·δx
            NormalLaw::MarhefkaOrin { rho } => k_e * delta + rho * delta * delta_dot,
            NormalLaw::HuntCrossley { exponent, lambda } => {
                let dn = delta.powf(exponent);
                k_e * dn + lambda * dn * delta_dot
            }
            NormalLaw::Linear { damping } => k_e * delta + damping * delta_dot,
        };
        f.max(0.0)
    }
}

/// Dry (Coulomb) plus viscous friction along the sliding direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    /// Dry friction coefficient `μ` ([BaptistaPredictive] eq. 4).
    pub mu: f64,
    /// Viscous friction, N·s/m.
    pub viscous: f64,
    /// Sliding speed (m/s) below which the sign of eq. (4) is smoothed:
    /// `sgn(v) ≈ tanh(v/v_eps)`.
    pub smoothing_speed: f64,
}

impl Friction {
    /// The default smoothing speed of the sign, 1 mm/s.
    pub fn default_smoothing() -> f64 {
        1e-3
    }

    /// The tangential force the tool exerts on the surface when it slides at
    /// `v` (m/s) under normal force `f_n`: [BaptistaPredictive] eq. (4),
    /// `f_t = μ·|f_n|·sgn(v)`, plus `viscous·v` while in contact.
    #[inline]
    pub fn force(&self, f_n: f64, v: f64) -> f64 {
        self.force_within(f_n, v, f64::INFINITY)
    }

    /// [`force`](Self::force) with its slope at `v = 0` held to at most
    /// `damping_max` (N·s/m): the smoothing speed of the sign is raised to
    /// `μ·f_n / (damping_max − viscous)` where the given one would be
    /// steeper. Near zero sliding speed the regularised Coulomb law is a
    /// damper of `μ·f_n / v_eps` (16 kN·s/m for 20 N, μ = 0.8, 1 mm/s); an
    /// explicit integrator with step `h` holds a damper `c` on a mass `m`
    /// only while `c·h/m` stays below about 2.8 (RK4), so a world passes
    /// `m/h` for the lightest the tool can be along the surface and the
    /// tool sticks, creeping at most at `F/damping_max` under a tangential
    /// force `F` below `μ·f_n`, instead of flipping the friction's sign
    /// every step with growing amplitude. Sliding faster than the smoothing
    /// speed it is eq. (4) unchanged.
    #[inline]
    pub fn force_within(&self, f_n: f64, v: f64, damping_max: f64) -> f64 {
        if !(f_n > 0.0) {
            return 0.0;
        }
        let dry = self.mu * f_n.abs();
        let mut eps = self.smoothing_speed;
        if damping_max.is_finite() && damping_max > 0.0 {
            // the viscous part's slope counts too; keep at least half for the dry part
            let room = (damping_max - self.viscous).max(0.5 * damping_max);
            eps = eps.max(dry / room);
        }
        dry * forcectl_core::real::smooth_sign(v, eps) + self.viscous * v
    }
}

impl Default for Friction {
    fn default() -> Self {
        Self {
            mu: 0.0,
            viscous: 0.0,
            smoothing_speed: Self::default_smoothing(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq3_by_hand_and_never_pulls() {
        let law = NormalLaw::MarhefkaOrin { rho: 45.0 };
        // δ = 0.01, δ̇ = 0.1: 1000·0.01 + 45·0.01·0.1 = 10.045
        assert!((law.force(1000.0, 0.01, 0.1) - 10.045).abs() < 1e-12);
        assert_eq!(law.force(1000.0, -0.01, 0.1), 0.0);
        assert_eq!(law.force(1000.0, 0.0, 5.0), 0.0);
        // Marhefka-Orin damping vanishes with δ: no force jump at impact
        assert!(law.force(1000.0, 1e-9, 10.0) < 1e-5);
        let lin = NormalLaw::Linear { damping: 100.0 };
        assert_eq!(lin.force(1000.0, 0.001, -1.0), 0.0);
    }

    #[test]
    fn contact_force_never_negative_on_a_grid() {
        let laws = [
            NormalLaw::MarhefkaOrin { rho: 45.0 },
            NormalLaw::HuntCrossley {
                exponent: 1.5,
                lambda: 300.0,
            },
            NormalLaw::Linear { damping: 50.0 },
        ];
        for law in laws {
            for i in -20..=20 {
                for j in -20..=20 {
                    let f = law.force(1000.0, i as f64 * 1e-3, j as f64 * 0.5);
                    assert!(f >= 0.0, "{law:?} {i} {j} {f}");
                }
            }
        }
    }

    #[test]
    fn eq4_by_hand() {
        let fr = Friction {
            mu: 0.2,
            viscous: 0.0,
            smoothing_speed: 1e-3,
        };
        assert!((fr.force(10.0, 0.1) - 2.0).abs() < 1e-12);
        assert!((fr.force(10.0, -0.1) + 2.0).abs() < 1e-12);
        assert_eq!(fr.force(10.0, 0.0), 0.0);
        assert_eq!(fr.force(0.0, 0.1), 0.0);
    }
}
