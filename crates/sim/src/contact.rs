//! Contact laws: the normal force as a function of penetration and its rate,
//! and dry friction along the sliding direction.

use nalgebra::SVector;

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

/// How dry friction is modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrictionModel {
    /// An elasto-plastic bristle with a stiction state: the
    /// friction force is a spring-damper on the tool's tangential
    /// displacement until it reaches `μ·f_n`, then the bristle slips
    /// (Dupont, Hayward, Armstrong & Altpeter, "Single state elastoplastic
    /// friction models", IEEE TAC 47(5), 2002, with the break-away
    /// deflection equal to the steady-state one: elastic-perfectly-plastic).
    /// Standing under a tangential load below `μ·f_n` the tool does not
    /// creep: it moves only by the bristle's deflection, at most
    /// `μ·f_n/σ₀`. Sliding, the force is eq. (4) exactly. See
    /// [`Friction::tangential`].
    Bristle,
    /// The regularised Coulomb law `μ·f_n·tanh(v/v_ε)` of eq. (4), its
    /// slope at rest bounded per sub-step ([`Friction::force_within`]):
    /// no state, but a tool standing under a tangential load creeps at up
    /// to `F/(m/h)`. The default: the published numbers were made with it
    /// (the bristle moves some of them; the README says which).
    #[default]
    Regularised,
}

/// Dry (Coulomb) plus viscous friction along the sliding direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    /// Dry friction coefficient `μ` ([BaptistaPredictive] eq. 4).
    pub mu: f64,
    /// Viscous friction, N·s/m.
    pub viscous: f64,
    /// [`FrictionModel::Regularised`] only: the sliding speed (m/s) below
    /// which the sign of eq. (4) is smoothed, `sgn(v) ≈ tanh(v/v_eps)`.
    pub smoothing_speed: f64,
    /// The model (the regularised law by default).
    pub model: FrictionModel,
    /// [`FrictionModel::Bristle`] only: the bristle's stiffness `σ₀`, N/m,
    /// at most. Infinite (the default): as stiff as the integration
    /// sub-step holds, `m/h²` (see [`Friction::bristle_gains`]).
    pub stiffness: f64,
}

/// What a world holds fixed over one integration sub-step for the friction
/// of its contact, and the bristle's stiction state: `D` is the dimension
/// of the tangent coordinates (1 on a line in the plane, 3 in space, where
/// the vectors lie in the tangent plane).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionStep<const D: usize> {
    /// The tool point's mobility bound `tr(J_v·M⁻¹·J_vᵀ)`, 1/kg: one over
    /// the tool's lightest effective mass along the surface, at most
    /// (0: no bound).
    pub mobility: f64,
    /// The sub-step, s (0: none).
    pub h: f64,
    /// The bristle's elastic force at the sub-step's start, N: the stiction
    /// state, the force the tool exerts on the surface.
    pub stiction: SVector<f64, D>,
    /// The tool point at the sub-step's start (the surface's coordinates),
    /// m; `None` before the first sub-step.
    pub anchor: Option<SVector<f64, D>>,
}

impl<const D: usize> Default for FrictionStep<D> {
    fn default() -> Self {
        Self {
            mobility: 0.0,
            h: 0.0,
            stiction: SVector::zeros(),
            anchor: None,
        }
    }
}

impl<const D: usize> FrictionStep<D> {
    /// A new sub-step of `h` seconds at a tool point of mobility bound
    /// `mobility` (1/kg, 0: none), keeping the stiction state and anchor.
    pub fn begin(&mut self, mobility: f64, h: f64) {
        self.mobility = mobility;
        self.h = h;
    }

    /// The tool's lightest effective mass, at most, kg (infinite without a bound).
    pub fn mass(&self) -> f64 {
        if self.mobility > 0.0 && self.mobility.is_finite() {
            1.0 / self.mobility
        } else {
            f64::INFINITY
        }
    }

    /// Commits the bristle's state where the tool is now (`point`, in the
    /// surface's coordinates, with the `elastic` force of
    /// [`Tangential::elastic`] there): the next sub-step starts from it.
    pub fn commit(&mut self, point: SVector<f64, D>, elastic: SVector<f64, D>) {
        self.anchor = Some(point);
        self.stiction = elastic;
    }

    /// The tool's displacement since the sub-step's start (zero before the
    /// first sub-step), m.
    pub fn slip(&self, point: &SVector<f64, D>) -> SVector<f64, D> {
        self.anchor.map_or_else(SVector::zeros, |a| point - a)
    }

    /// The lightest-mass damping bound of [`Friction::force_within`], `m/h`
    /// (N·s/m; infinite without a bound).
    pub fn damping_max(&self) -> f64 {
        if self.h > 0.0 && self.mobility > 0.0 && self.mobility.is_finite() {
            1.0 / (self.mobility * self.h)
        } else {
            f64::INFINITY
        }
    }
}

/// The friction of a contact at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tangential<const D: usize> {
    /// The friction force the tool exerts on the surface, N (tangent plane).
    pub force: SVector<f64, D>,
    /// The bristle's elastic part (the stiction state to commit), N; zero
    /// for the regularised law.
    pub elastic: SVector<f64, D>,
}

/// `v` scaled down to length `r` at most (`r <= 0`: zero).
fn clamp_norm<const D: usize>(v: SVector<f64, D>, r: f64) -> SVector<f64, D> {
    if !(r > 0.0) {
        return SVector::zeros();
    }
    let n = v.norm();
    if n > r {
        v * (r / n)
    } else {
        v
    }
}

impl Friction {
    /// The default smoothing speed of the sign, 1 mm/s.
    pub fn default_smoothing() -> f64 {
        1e-3
    }

    /// The bristle's stiffness `σ₀` (N/m) and damping `σ₁` (N·s/m) over a
    /// sub-step of `h` at a tool of lightest effective mass `m`:
    /// `σ₀ = min(stiffness, m/h²)`, `σ₁ = 2·√(σ₀·m)` (critical damping of
    /// that mass on the bristle). On the lightest mass the pair puts both
    /// eigenvalues of one step at `λ·h = −1` (at most), well inside RK4's
    /// stability region (the real axis to −2.78); any heavier direction
    /// sits closer to 0. Without a bound (`m` or `h` not finite and
    /// positive): `stiffness` if finite, else 0, and no damping.
    pub fn bristle_gains(&self, m: f64, h: f64) -> (f64, f64) {
        if m.is_finite() && m > 0.0 && h > 0.0 {
            let s0 = self.stiffness.min(m / (h * h)).max(0.0);
            (s0, 2.0 * (s0 * m).sqrt())
        } else if self.stiffness.is_finite() {
            (self.stiffness.max(0.0), 0.0)
        } else {
            (0.0, 0.0)
        }
    }

    /// The friction force at tool velocity `v_t` along the surface (m/s,
    /// tangent coordinates), `slip` (m) from the sub-step's start, under
    /// normal force `f_n`.
    ///
    /// [`FrictionModel::Bristle`]: the elastic force is the stiction state
    /// plus `σ₀·slip`, projected onto the friction disc `|f| <= μ·f_n` (the
    /// return map of an elastic-perfectly-plastic bristle: backward Euler,
    /// exact for a slip that does not turn back within the sub-step; the
    /// bristle slips only at the disc's edge, so a tool held inside it
    /// does not creep); the force is that plus the bristle damping `σ₁·v_t`,
    /// projected onto the disc again, plus `viscous·v_t`. It is Lipschitz
    /// in the state with constants `σ₀` and `σ₁` (see
    /// [`bristle_gains`](Self::bristle_gains)), so RK4 integrates it at
    /// the sub-step the gains were chosen for.
    ///
    /// [`FrictionModel::Regularised`]: [`force_within`](Self::force_within)
    /// along the velocity, the slope bound from `step`.
    pub fn tangential<const D: usize>(
        &self,
        f_n: f64,
        step: &FrictionStep<D>,
        slip: &SVector<f64, D>,
        v_t: &SVector<f64, D>,
    ) -> Tangential<D> {
        if !(f_n > 0.0) {
            return Tangential {
                force: SVector::zeros(),
                elastic: SVector::zeros(),
            };
        }
        match self.model {
            FrictionModel::Bristle => {
                let limit = self.mu * f_n;
                let (s0, s1) = self.bristle_gains(step.mass(), step.h);
                let mut trial = step.stiction;
                if s0 > 0.0 {
                    trial += slip * s0;
                }
                let elastic = clamp_norm(trial, limit);
                let force = clamp_norm(elastic + v_t * s1, limit) + v_t * self.viscous;
                Tangential { force, elastic }
            }
            FrictionModel::Regularised => {
                // computed as before the bristle, to the bit: along the
                // unit sliding direction in space, signed on a line
                let force = if D == 1 {
                    v_t.map(|v| self.force_within(f_n, v, step.damping_max()))
                } else {
                    let speed = v_t.norm();
                    if speed > 1e-15 {
                        (v_t / speed) * self.force_within(f_n, speed, step.damping_max())
                    } else {
                        SVector::zeros()
                    }
                };
                Tangential {
                    force,
                    elastic: SVector::zeros(),
                }
            }
        }
    }

    /// The tangential force the tool exerts on the surface when it slides at
    /// `v` (m/s) under normal force `f_n`: [BaptistaPredictive] eq. (4),
    /// `f_t = μ·|f_n|·sgn(v)`, plus `viscous·v` while in contact (the
    /// regularised law, whatever [`model`](Self::model) says).
    #[inline]
    pub fn force(&self, f_n: f64, v: f64) -> f64 {
        self.force_within(f_n, v, f64::INFINITY)
    }

    /// The regularised law, [`force`](Self::force), with its slope at `v = 0` held to at most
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
        let eps = smoothing_within(dry, self.smoothing_speed, self.viscous, damping_max);
        dry * forcectl_core::real::smooth_sign(v, eps) + self.viscous * v
    }
}

/// The smoothing speed of a regularised Coulomb law `dry·tanh(v/eps) + viscous·v`
/// raised, where `eps` would be steeper, so that the law's slope at rest,
/// `dry/eps + viscous`, stays within `damping_max` (N·s/m, or N·m·s/rad for a
/// joint); the viscous part's slope counts, and at least half the bound is
/// left to the dry part. `eps` itself with an infinite or non-positive bound.
/// The bound of an explicit sub-step `h` on an inertia `m` is `m/h`
/// ([`FrictionStep::damping_max`] for the tool, the chain's joints likewise):
/// see [`Friction::force_within`].
#[inline]
pub fn smoothing_within(dry: f64, eps: f64, viscous: f64, damping_max: f64) -> f64 {
    if damping_max.is_finite() && damping_max > 0.0 {
        let room = (damping_max - viscous).max(0.5 * damping_max);
        eps.max(dry / room)
    } else {
        eps
    }
}

impl Default for Friction {
    fn default() -> Self {
        Self {
            mu: 0.0,
            viscous: 0.0,
            smoothing_speed: Self::default_smoothing(),
            model: FrictionModel::default(),
            stiffness: f64::INFINITY,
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
            ..Friction::default()
        };
        assert!((fr.force(10.0, 0.1) - 2.0).abs() < 1e-12);
        assert!((fr.force(10.0, -0.1) + 2.0).abs() < 1e-12);
        assert_eq!(fr.force(10.0, 0.0), 0.0);
        assert_eq!(fr.force(0.0, 0.1), 0.0);
    }

    #[test]
    fn the_bristle_sticks_below_the_limit_and_slides_at_it() {
        use nalgebra::Vector1;
        let fr = Friction {
            mu: 0.5,
            model: FrictionModel::Bristle,
            stiffness: 1e5,
            ..Friction::default()
        };
        // 1 kg, h = 1 ms: σ₀ = min(1e5, m/h² = 1e6) = 1e5, σ₁ = 2·√(1e5) ≈ 632
        let (s0, s1) = fr.bristle_gains(1.0, 1e-3);
        assert_eq!(s0, 1e5);
        assert!((s1 - 2.0 * 1e5f64.sqrt()).abs() < 1e-9);
        let mut step = FrictionStep::<1>::default();
        step.begin(1.0, 1e-3);
        let zero = Vector1::zeros();
        // 20 N normal: limit 10 N. 50 µm of slip at rest: 5 N, elastic, stored
        let t = fr.tangential(20.0, &step, &Vector1::new(5e-5), &zero);
        assert!((t.force[0] - 5.0).abs() < 1e-12 && (t.elastic[0] - 5.0).abs() < 1e-12);
        step.commit(Vector1::new(5e-5), t.elastic);
        // no further slip, no speed: the 5 N stay (no creep, no decay)
        let t = fr.tangential(20.0, &step, &zero, &zero);
        assert!((t.force[0] - 5.0).abs() < 1e-12, "{t:?}");
        // 1 mm more: past the limit, the bristle slips; sliding: exactly μ·f_n
        let t = fr.tangential(20.0, &step, &Vector1::new(1e-3), &Vector1::new(0.1));
        assert_eq!((t.force[0], t.elastic[0]), (10.0, 10.0));
        step.commit(Vector1::new(1.05e-3), t.elastic);
        // turning back unloads it through the elastic range, 20 µm: 10 − 2 N
        let t = fr.tangential(20.0, &step, &Vector1::new(-2e-5), &zero);
        assert!((t.elastic[0] - 8.0).abs() < 1e-9, "{t:?}");
        // less normal force shrinks the disc; none, no friction
        let t = fr.tangential(4.0, &step, &zero, &zero);
        assert!((t.force[0] - 2.0).abs() < 1e-12, "{t:?}");
        let t = fr.tangential(0.0, &step, &zero, &Vector1::new(1.0));
        assert_eq!((t.force[0], t.elastic[0]), (0.0, 0.0));
        // the regularised law through the same call is eq. (4) as before
        let reg = Friction {
            mu: 0.5,
            ..Friction::default()
        };
        let t = reg.tangential(20.0, &step, &zero, &Vector1::new(0.1));
        assert_eq!(t.force[0], reg.force_within(20.0, 0.1, step.damping_max()));
    }
}
