//! Discrete admittance force control for a robot with only a position
//! interface, [PositionInterface] section 2.1, eqs (2)-(6).
//!
//! Each force-loop period `T_s` the law adds an increment to the position
//! set-point along the force axis (the robot's own position loop follows
//! it); along the other task axes the set-point moves towards the target
//! (the tracker's reading) at no more than a set speed:
//!
//! ```text
//! ΔF(k) = F_d(k) − F_a(k)                                       (5)
//! Ż(k)  = (Z(k) − Z(k−1))/T_s,   Z̈(k) = (Ż(k) − Ż(k−1))/T_s      (3), (4)
//! ΔZ_a  = (ΔF(k) − M_d·Z̈(k) − D_d·Ż(k))/K_d                      (2)
//! ΔZ_t  = ΔZ_f + ΔZ_a                                            (6)
//! ```
//!
//! `Z` is the measured tool position along the force axis. The feed-forward
//! `ΔZ_f` keeps the tool on a surface of unknown slope while it moves: the
//! path travelled in contact is the surface, so the slope `s` (the gradient
//! of `Z` over the tangential coordinates) is estimated from it by recursive
//! least squares with forgetting ([`SlopeEstimate`]), and a tangential step
//! `Δx_t` gets `ΔZ_f = s·Δx_t`. The paper says only that the feed-forward
//! compensates "the error that comes from the tracking device and the
//! unknown geometry of the environment"; what it does with Table 2's `K_f` =
//! 217 mm/N is not said, and this feed-forward has no gain. (The direction of
//! the measured force would give the slope at once, but friction tilts it by
//! `atan μ`: on wood that is more than the incline.)
//!
//! [`PositionTask`] is the part shared with the fuzzy PI
//! ([`fuzzy_pi`](crate::law::fuzzy_pi)): the tangential motion, the
//! feed-forward, and the resolution of the task increment into joint
//! set-points `q_c(k) = q_c(k−1) + J(q)⁻¹·Δx_c`.

use nalgebra::SVector;

use crate::controller::{Controller, Output, TaskReference};
use crate::error::{check, ParamError};
use crate::linalg::solve_damped;
use crate::linalg::Elem;
use crate::model::Manipulator;
use crate::plant::{Command, Measurement};
use crate::real::{c, is_finite, Real};
use crate::record::{Record, Visitor};

/// The task-space part of a position-interface force loop: tangential
/// motion towards the target, the slope feed-forward, joint set-points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionTask<T: Real, const N: usize> {
    force_axis: usize,
    k_p: SVector<T, N>,
    max_speed: T,
    max_step: T,
    period: T,
    feed_forward: bool,
    min_force: T,
    forgetting: T,
    singular_damping: T,
}

/// The recursive least-squares estimate of the surface slope: `Z` as a
/// linear function of the (up to two) tangential task coordinates, from the
/// steps the tool makes in contact. Part of a law's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlopeEstimate<T: Real> {
    /// The slope `s = ∂Z/∂x_t` per tangential axis (the axes after the
    /// force axis is taken out of the first three).
    pub slope: [T; 2],
    /// The estimate's covariance, 1/m².
    pub p: [[T; 2]; 2],
    /// The last tangential position and `Z`, m, when there was one.
    pub last: Option<([T; 2], T)>,
}

impl<T: Real> SlopeEstimate<T> {
    /// No slope, a large covariance (`1e10` m⁻²: the first 0.1 mm step
    /// in contact all but sets it).
    pub fn new() -> Self {
        let p0 = c::<T>(1e10);
        Self {
            slope: [T::zero(); 2],
            p: [[p0, T::zero()], [T::zero(), p0]],
            last: None,
        }
    }

    /// One RLS update with forgetting `lambda` from the tangential
    /// position `xt` and `z`; `in_contact` false only remembers the point.
    pub fn update(&mut self, xt: [T; 2], z: T, in_contact: bool, lambda: T) {
        if let (Some((l, lz)), true) = (self.last, in_contact) {
            let phi = [xt[0] - l[0], xt[1] - l[1]];
            let moved = phi[0] * phi[0] + phi[1] * phi[1];
            // steps below 0.1 µm carry no slope, only noise
            if moved > c::<T>(1e-14) {
                let y = z - lz;
                let p = self.p;
                let pphi = [
                    p[0][0] * phi[0] + p[0][1] * phi[1],
                    p[1][0] * phi[0] + p[1][1] * phi[1],
                ];
                let den = lambda + phi[0] * pphi[0] + phi[1] * pphi[1];
                let k = [pphi[0] / den, pphi[1] / den];
                let err = y - (phi[0] * self.slope[0] + phi[1] * self.slope[1]);
                let new = [self.slope[0] + k[0] * err, self.slope[1] + k[1] * err];
                if new.iter().all(|v| is_finite(*v)) {
                    self.slope = new;
                    let cap = c::<T>(1e10);
                    for ((out, row), &ki) in self.p.iter_mut().zip(p.iter()).zip(k.iter()) {
                        for ((o, &pij), &ppj) in out.iter_mut().zip(row.iter()).zip(pphi.iter()) {
                            // P ← (P − k·φᵀP)/λ, kept at most its initial size
                            let v = (pij - ki * ppj) / lambda;
                            *o = v.max(-cap).min(cap);
                        }
                    }
                }
            }
        }
        self.last = Some((xt, z));
    }
}

impl<T: Real> Default for SlopeEstimate<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// One period of [`PositionTask`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskStep<T: Real, const N: usize> {
    /// The task increment `Δx_c` sent (force axis: `ΔZ_t`), m (rad).
    pub dx_c: SVector<T, N>,
    /// The feed-forward `ΔZ_f`, m.
    pub dz_f: T,
    /// The Jacobian was singular (damped least squares used).
    pub singular: bool,
}

impl<T: Real, const N: usize> PositionTask<T, N> {
    /// `force_axis < N`; position gains `k_p >= 0` on the other axes (1/s:
    /// the set-point moves at `k_p·(x_d − x)`), the largest tangential speed
    /// `max_speed > 0` (m/s, per axis) and force-axis step `max_step > 0`
    /// (m per period); the force loop `period > 0` (s); `feed_forward` on or
    /// off, the slope learnt only while the contact force exceeds
    /// `min_force >= 0` (N), with the forgetting factor `forgetting` in
    /// `(0, 1]` per period; `singular_damping > 0`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        force_axis: usize,
        k_p: SVector<T, N>,
        max_speed: T,
        max_step: T,
        period: T,
        feed_forward: bool,
        min_force: T,
        forgetting: T,
        singular_damping: T,
    ) -> Result<Self, ParamError> {
        if force_axis >= N {
            return Err(ParamError::out_of_range("force_axis"));
        }
        check::each(&k_p, "k_p", check::non_negative)?;
        check::positive(max_speed, "max_speed")?;
        check::positive(max_step, "max_step")?;
        check::positive(period, "period")?;
        check::non_negative(min_force, "min_force")?;
        check::positive(forgetting, "forgetting")?;
        if forgetting > T::one() {
            return Err(ParamError::out_of_range("forgetting").got(forgetting));
        }
        check::positive(singular_damping, "singular_damping")?;
        Ok(Self {
            force_axis,
            k_p,
            max_speed,
            max_step,
            period,
            feed_forward,
            min_force,
            forgetting,
            singular_damping,
        })
    }

    /// The force-controlled task axis.
    pub fn force_axis(&self) -> usize {
        self.force_axis
    }

    /// The force loop's period `T_s`, s.
    pub fn period(&self) -> T {
        self.period
    }

    /// The tangential task axes: the first three but the force axis (the
    /// second is `N` when there is one only).
    fn tangential(&self) -> [usize; 2] {
        let mut t = [N; 2];
        let mut k = 0;
        for i in 0..N.min(3) {
            if i != self.force_axis && k < 2 {
                if let Some(slot) = t.get_mut(k) {
                    *slot = i;
                }
                k += 1;
            }
        }
        t
    }

    /// The task increment for a force-axis increment `dz` (m) at joint
    /// position `q`, task position `x`, task force `f_e`, towards `x_d`;
    /// learns the slope in `slope` and moves `q_c`.
    #[allow(clippy::too_many_arguments)]
    pub fn step<R: Manipulator<T, N>>(
        &self,
        model: &R,
        q: &SVector<T, N>,
        q_c: &mut SVector<T, N>,
        slope: &mut SlopeEstimate<T>,
        x: &SVector<T, N>,
        f_e: &SVector<T, N>,
        x_d: &SVector<T, N>,
        dz: T,
    ) -> TaskStep<T, N> {
        let a = self.force_axis;
        let lim = self.max_speed * self.period;
        let mut dx = SVector::<T, N>::zeros();
        for (i, out) in dx.iter_mut().enumerate() {
            if i != a {
                *out = (self.k_p.at(i) * (x_d.at(i) - x.at(i)) * self.period)
                    .max(-lim)
                    .min(lim);
            }
        }
        // the feed-forward of eq. (6): follow the slope of the path travelled in contact
        let tang = self.tangential();
        let at = |v: &SVector<T, N>, i: usize| v.at(i);
        let xt = [at(x, tang[0]), at(x, tang[1])];
        let in_contact = a < N.min(3) && f_e.at(a) > self.min_force;
        slope.update(xt, x.at(a), in_contact, self.forgetting);
        let dz_f = if self.feed_forward {
            slope.slope[0] * at(&dx, tang[0]) + slope.slope[1] * at(&dx, tang[1])
        } else {
            T::zero()
        };
        dx.put(a, (dz + dz_f).max(-self.max_step).min(self.max_step));
        let j = model.jacobian(q);
        let (dq, singular) = solve_damped(&j, &dx, self.singular_damping);
        if dq.iter().all(|v| is_finite(*v)) {
            *q_c += dq;
        }
        TaskStep {
            dx_c: dx,
            dz_f,
            singular,
        }
    }
}

/// Parameters of the discrete admittance controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Admittance<T: Real, const N: usize, R> {
    task: PositionTask<T, N>,
    m_d: T,
    d_d: T,
    k_d: T,
    /// The controller's model of the robot (its kinematics).
    pub model: R,
}

impl<T: Real, const N: usize, R> Admittance<T, N, R> {
    /// The virtual mass `m_d >= 0` (kg), damping `d_d >= 0` (N·s/m) and
    /// stiffness `k_d > 0` (N/m) of eq. (2), on `task`.
    pub fn new(
        task: PositionTask<T, N>,
        m_d: T,
        d_d: T,
        k_d: T,
        model: R,
    ) -> Result<Self, ParamError> {
        check::non_negative(m_d, "m_d")?;
        check::non_negative(d_d, "d_d")?;
        check::positive(k_d, "k_d")?;
        Ok(Self {
            task,
            m_d,
            d_d,
            k_d,
            model,
        })
    }

    /// The task part.
    pub fn task(&self) -> &PositionTask<T, N> {
        &self.task
    }
}

/// State of the admittance controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdmittanceState<T: Real, const N: usize> {
    /// The joint set-point sent last, rad.
    pub q_c: SVector<T, N>,
    /// `Z(k−1)`, m.
    pub z_prev: T,
    /// `Ż(k−1)`, m/s.
    pub zd_prev: T,
    /// Periods run (0, 1, 2+: how many differences are valid).
    pub steps: u8,
    /// The surface slope learnt for the feed-forward.
    pub slope: SlopeEstimate<T>,
}

/// What a position-interface force loop reports each period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IncrementInternals<T: Real, const N: usize> {
    /// Force error `F_d − F_a`, N.
    pub force_error: T,
    /// The feedback increment (`ΔZ_a`, or the fuzzy PI's), m.
    pub dz: T,
    /// The feed-forward `ΔZ_f`, m.
    pub dz_f: T,
    /// The task increment sent, m (rad).
    pub dx_c: SVector<T, N>,
    /// Joint set-point `q_c`, rad.
    pub q_c: SVector<T, N>,
    /// The Jacobian was singular.
    pub singular: bool,
    /// The measurement held NaN or infinity: the set-point was held.
    pub invalid_input: bool,
}

impl<T: Real, const N: usize> Record<T> for IncrementInternals<T, N> {
    fn visit(&self, v: &mut dyn Visitor<T>) {
        v.real("force_error", "force error F_d − F_a, N", self.force_error);
        v.real("dz", "feedback increment on the force axis, m", self.dz);
        v.real("dz_f", "feed-forward increment ΔZ_f, eq. (6), m", self.dz_f);
        v.reals("dx_c", "task increment sent, m (rad)", self.dx_c.as_slice());
        v.reals("q_c", "joint position set-point, rad", self.q_c.as_slice());
        v.flag(
            "singular",
            "the Jacobian was singular: damped least squares used",
            self.singular,
        );
        v.flag(
            "invalid_input",
            "the measurement held NaN or infinity: the set-point was held",
            self.invalid_input,
        );
    }
}

/// The measurement and reference are finite (else the set-point is held).
pub(crate) fn valid<T: Real, const N: usize>(
    meas: &Measurement<T, N>,
    f_e: &SVector<T, N>,
    r: &TaskReference<T, N>,
) -> bool {
    meas.is_finite()
        && f_e.iter().all(|v| is_finite(*v))
        && is_finite(r.f_d)
        && r.x_d.iter().all(|v| is_finite(*v))
}

/// What a held set-point reports.
pub(crate) fn held<T: Real, const N: usize>(
    q_c: SVector<T, N>,
) -> Output<T, N, IncrementInternals<T, N>> {
    Output {
        command: Command::Position(q_c),
        internals: IncrementInternals {
            force_error: T::zero(),
            dz: T::zero(),
            dz_f: T::zero(),
            dx_c: SVector::zeros(),
            q_c,
            singular: false,
            invalid_input: true,
        },
    }
}

impl<T: Real, const N: usize, R: Manipulator<T, N>> Controller<T, N> for Admittance<T, N, R> {
    type State = AdmittanceState<T, N>;
    type Reference = TaskReference<T, N>;
    type Internals = IncrementInternals<T, N>;

    /// The set-point starts where the robot is.
    fn init(&self, meas: &Measurement<T, N>) -> Self::State {
        AdmittanceState {
            q_c: meas.q,
            z_prev: T::zero(),
            zd_prev: T::zero(),
            steps: 0,
            slope: SlopeEstimate::new(),
        }
    }

    fn update(
        &self,
        s: &mut Self::State,
        meas: &Measurement<T, N>,
        r: &TaskReference<T, N>,
    ) -> Output<T, N, Self::Internals> {
        let f_e = self.model.task_force(&meas.q, &meas.wrench);
        if !valid(meas, &f_e, r) {
            return held(s.q_c);
        }
        let a = self.task.force_axis;
        let x = self.model.position(&meas.q);
        let t_s = self.task.period;
        let z = x.at(a);
        // [PositionInterface] eqs (3), (4): the differences of the measured Z
        let zd = if s.steps >= 1 {
            (z - s.z_prev) / t_s
        } else {
            T::zero()
        };
        let zdd = if s.steps >= 2 {
            (zd - s.zd_prev) / t_s
        } else {
            T::zero()
        };
        // [PositionInterface] eq. (5)
        let df = r.f_d - f_e.at(a);
        // [PositionInterface] eq. (2)
        let dz_a = (df - self.m_d * zdd - self.d_d * zd) / self.k_d;
        s.z_prev = z;
        s.zd_prev = zd;
        s.steps = s.steps.saturating_add(1).min(2);
        // [PositionInterface] eq. (6): ΔZ_t = ΔZ_f + ΔZ_a
        let step = self.task.step(
            &self.model,
            &meas.q,
            &mut s.q_c,
            &mut s.slope,
            &x,
            &f_e,
            &r.x_d,
            dz_a,
        );
        Output {
            command: Command::Position(s.q_c),
            internals: IncrementInternals {
                force_error: df,
                dz: dz_a,
                dz_f: step.dz_f,
                dx_c: step.dx_c,
                q_c: s.q_c,
                singular: step.singular,
                invalid_input: false,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Planar2Link;
    use crate::plant::Wrench;
    use nalgebra::{Vector2, Vector3};

    fn task(feed_forward: bool) -> PositionTask<f64, 2> {
        PositionTask::new(
            1,
            Vector2::new(2.0, 0.0),
            0.01,
            1e-3,
            0.02,
            feed_forward,
            0.5,
            0.95,
            1e-3,
        )
        .unwrap()
    }

    fn meas(q: Vector2<f64>, f: Vector3<f64>) -> Measurement<f64, 2> {
        Measurement {
            time: 0.0,
            q,
            qd: Vector2::zeros(),
            wrench: Wrench::from_force(f),
        }
    }

    #[test]
    fn eq2_by_hand() {
        // SI: K_d = 270 N/mm, D_d = 0.015 N·s/mm, M_d = 0.009 N·s²/mm (Table 2)
        let arm = Planar2Link::<f64>::puma_560_links_2_3();
        let law = Admittance::new(task(false), 9.0, 15.0, 270_000.0, arm).unwrap();
        let q0 = arm
            .inverse_kinematics(&Vector2::new(0.5, -0.3), true)
            .unwrap();
        let r = TaskReference {
            f_d: 10.0,
            x_d: Vector2::new(0.5, 0.0),
            xd_d: Vector2::zeros(),
        };
        let mut s = law.init(&meas(q0, Vector3::zeros()));
        // three periods; the tool along y at −0.3, −0.3001, −0.3003 (force axis y)
        let ys = [-0.3, -0.3001, -0.3003];
        let fs = [0.0, 4.0, 7.0];
        let mut out = None;
        for k in 0..3 {
            let q = arm
                .inverse_kinematics(&Vector2::new(0.5, ys[k]), true)
                .unwrap();
            out = Some(law.update(&mut s, &meas(q, Vector3::new(0.0, fs[k], 0.0)), &r));
        }
        let out = out.unwrap();
        // Ż(2) = −0.0002/0.02 = −0.01 m/s, Ż(1) = −0.005 m/s, Z̈(2) = −0.25 m/s²
        // ΔZ_a = (3 − 9·(−0.25) − 15·(−0.01))/270000 = 5.4/270000 = 2e-5 m
        let (zd, zdd) = (-0.0002 / 0.02, (-0.0002 / 0.02 + 0.0001 / 0.02) / 0.02);
        let want = (3.0 - 9.0 * zdd - 15.0 * zd) / 270_000.0;
        assert!(
            (out.internals.dz - want).abs() < 1e-12,
            "{} {want}",
            out.internals.dz
        );
        assert!((want - 2e-5).abs() < 1e-9);
        assert_eq!(out.internals.force_error, 3.0);
        assert_eq!(out.internals.dx_c[1], out.internals.dz);
        // the tangential axis: k_p·(x_d − x)·T_s = 2·(0.5 − 0.5)·0.02 = 0
        assert!(out.internals.dx_c[0].abs() < 1e-9);
    }

    #[test]
    fn the_feed_forward_follows_the_slope_of_the_path() {
        // the tool slides along a surface y = −0.3 − 0.2·(x − 0.5) in contact (force axis y):
        // the slope estimate converges to −0.2 and a step Δx gets ΔZ_f = −0.2·Δx
        let arm = Planar2Link::<f64>::puma_560_links_2_3();
        let law = Admittance::new(task(true), 0.0, 0.0, 1e9, arm).unwrap();
        let r = TaskReference {
            f_d: 10.0,
            x_d: Vector2::new(0.6, 0.0),
            xd_d: Vector2::zeros(),
        };
        let at = |x: f64| {
            arm.inverse_kinematics(&Vector2::new(x, -0.3 - 0.2 * (x - 0.5)), true)
                .unwrap()
        };
        let mut s = law.init(&meas(at(0.5), Vector3::zeros()));
        let mut out = None;
        for k in 0..5 {
            let x = 0.5 + 2e-4 * k as f64;
            out = Some(law.update(&mut s, &meas(at(x), Vector3::new(0.0, 10.0, 0.0)), &r));
        }
        let out = out.unwrap();
        assert!((s.slope.slope[0] + 0.2).abs() < 1e-3, "{:?}", s.slope);
        // Δx = min(2·(0.6 − x)·0.02, 0.01·0.02) = 2e-4 m
        assert!((out.internals.dx_c[0] - 2e-4).abs() < 1e-12);
        assert!((out.internals.dz_f - s.slope.slope[0] * 2e-4).abs() < 1e-18);
        assert!((out.internals.dz_f + 0.2 * 2e-4).abs() < 1e-6 * 2e-4 * 1e3);
        // out of contact nothing is learnt
        let mut s = law.init(&meas(at(0.5), Vector3::zeros()));
        for k in 0..5 {
            let x = 0.5 + 2e-4 * k as f64;
            law.update(&mut s, &meas(at(x), Vector3::new(0.0, 0.1, 0.0)), &r);
        }
        assert_eq!(s.slope.slope, [0.0, 0.0]);
    }

    #[test]
    fn bad_input() {
        let arm = Planar2Link::<f64>::puma_560_links_2_3();
        assert_eq!(
            Admittance::new(task(true), 9.0, 15.0, 0.0, arm).unwrap_err(),
            ParamError::not_positive("k_d").got(0.0)
        );
        assert!(PositionTask::<f64, 2>::new(
            2,
            Vector2::zeros(),
            1.0,
            1.0,
            0.01,
            true,
            0.0,
            0.9,
            1e-3
        )
        .is_err());
        assert_eq!(
            PositionTask::<f64, 2>::new(1, Vector2::zeros(), 1.0, 1.0, 0.01, true, 0.0, 1.5, 1e-3)
                .unwrap_err(),
            ParamError::out_of_range("forgetting").got(1.5)
        );
        let law = Admittance::new(task(true), 9.0, 15.0, 270_000.0, arm).unwrap();
        let q = Vector2::new(-0.5, 1.0);
        let mut s = law.init(&meas(q, Vector3::zeros()));
        let r = TaskReference {
            f_d: 10.0,
            x_d: Vector2::zeros(),
            xd_d: Vector2::zeros(),
        };
        let out = law.update(&mut s, &meas(q, Vector3::new(f64::NAN, 0.0, 0.0)), &r);
        assert!(out.internals.invalid_input);
        assert_eq!(out.command, Command::Position(q));
    }
}
