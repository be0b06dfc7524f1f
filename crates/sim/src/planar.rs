//! The planar 2-link arm of [BaptistaPredictive] and [MarquesFuzzyAdaptive]
//! in contact with a surface.
//!
//! Dynamics, [BaptistaPredictive] eq. (1):
//! `M(q)·q̈ + C(q, q̇)·q̇ + g(q) + d(q̇) = τ − Jᵀ·f_e`, integrated with RK4 over
//! `substeps` equal steps per control period, the torque held constant
//! (zero-order hold). `d(q̇)` is viscous plus smoothed Coulomb joint friction.
//! The force sensor is sampled once per control period, after the step, and
//! reports the force in the base frame (`[f_x, f_y, 0]`, no torque).
//!
//! A [`Command::Position`] drives the arm through its joint position loop
//! ([`PositionServo`], set with [`PlanarArmWorld::with_servo`]): the torque
//! is then the servo's, recomputed at every integration step.

use forcectl_core::model::{Manipulator, Planar2Link, Planar2Trig};
use forcectl_core::plant::{Command, GroundTruth, Measurement, Plant, Truth as PlantTruth, Wrench};
use nalgebra::{Matrix2, Vector2, Vector3, Vector4};

use crate::contact::FrictionStep;
use crate::integrate::rk4_from;
use crate::sensor::ForceSensor;
use crate::servo::{Drive, PositionServo};
use crate::surface::{ContactState, Environment, EnvironmentAt};
use crate::EnvironmentFaults;

/// Joint friction `d(q̇) = viscous·q̇ + coulomb·tanh(q̇/smoothing)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointFriction {
    /// Viscous coefficients, N·m·s/rad.
    pub viscous: [f64; 2],
    /// Coulomb torques, N·m.
    pub coulomb: [f64; 2],
    /// Joint speed (rad/s) below which the Coulomb sign is smoothed.
    pub smoothing: f64,
}

impl JointFriction {
    /// The default smoothing speed of the Coulomb sign, 0.01 rad/s.
    pub fn default_smoothing() -> f64 {
        1e-2
    }

    /// No friction.
    pub fn none() -> Self {
        Self {
            viscous: [0.0; 2],
            coulomb: [0.0; 2],
            smoothing: Self::default_smoothing(),
        }
    }

    /// The friction torque at joint velocity `qd`.
    pub fn torque(&self, qd: &Vector2<f64>) -> Vector2<f64> {
        Vector2::from_fn(|i, _| {
            self.viscous[i] * qd[i]
                + self.coulomb[i] * forcectl_core::real::smooth_sign(qd[i], self.smoothing)
        })
    }
}

impl Default for JointFriction {
    fn default() -> Self {
        Self::none()
    }
}

/// What the simulator knows and the controller does not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// Time, s.
    pub time: f64,
    /// Tool position in task space, m.
    pub position: Vector2<f64>,
    /// Tool velocity, m/s.
    pub velocity: Vector2<f64>,
    /// The contact (all zero without an environment).
    pub contact: ContactState,
    /// Torque applied over the last period, N·m.
    pub torque: Vector2<f64>,
}

/// The arm, its environment and its sensor.
#[derive(Debug, Clone)]
pub struct PlanarArmWorld {
    arm: Planar2Link<f64>,
    friction: JointFriction,
    env: Option<Environment>,
    sensor: ForceSensor<2>,
    substeps: usize,
    drive: Drive<2>,
    time: f64,
    state: Vector4<f64>,
    torque: Vector2<f64>,
    measured: Vector2<f64>,
    stiffness_factor: f64,
    surface_present: bool,
    /// The contact friction's sub-step bound and stiction state.
    stick: FrictionStep<1>,
}

impl PlanarArmWorld {
    /// A world with the arm at rest at `q0`. `substeps >= 1`.
    pub fn new(
        arm: Planar2Link<f64>,
        friction: JointFriction,
        env: Option<Environment>,
        sensor: ForceSensor<2>,
        substeps: usize,
        q0: Vector2<f64>,
    ) -> Self {
        let mut w = Self {
            arm,
            friction,
            env,
            sensor,
            substeps: substeps.max(1),
            drive: Drive::new(PositionServo::none(), q0),
            time: 0.0,
            state: Vector4::new(q0[0], q0[1], 0.0, 0.0),
            torque: Vector2::zeros(),
            measured: Vector2::zeros(),
            stiffness_factor: 1.0,
            surface_present: true,
            stick: FrictionStep::default(),
        };
        w.resample();
        w
    }

    /// With a joint position loop for [`Command::Position`] (none by default).
    pub fn with_servo(mut self, servo: PositionServo<2>) -> Self {
        self.drive.servo = servo;
        self
    }

    /// The arm model.
    pub fn arm(&self) -> &Planar2Link<f64> {
        &self.arm
    }

    /// Joint positions.
    pub fn q(&self) -> Vector2<f64> {
        Vector2::new(self.state[0], self.state[1])
    }

    /// Joint velocities.
    pub fn qd(&self) -> Vector2<f64> {
        Vector2::new(self.state[2], self.state[3])
    }

    /// Simulation time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Injected environment faults: a factor on the stiffness, and whether
    /// the surface exists (see [`crate::faults`]).
    pub fn set_environment_faults(&mut self, stiffness_factor: f64, surface_present: bool) {
        self.stiffness_factor = stiffness_factor;
        self.surface_present = surface_present;
    }

    fn contact_at(&self, t: f64, s: &Vector4<f64>) -> ContactState {
        if self.env.is_none() || !self.surface_present {
            return ContactState::default();
        }
        let trig = Planar2Trig::new(&Vector2::new(s[0], s[1]));
        self.contact_at_trig(&trig, s, self.env_at(t).as_ref())
    }

    /// [`contact_at`](Self::contact_at) with the sines and cosines of `s`'s
    /// angles and the environment at that time ([`env_at`](Self::env_at)).
    fn contact_at_trig(
        &self,
        trig: &Planar2Trig<f64>,
        s: &Vector4<f64>,
        env: Option<&EnvironmentAt>,
    ) -> ContactState {
        if self.env.is_none() || !self.surface_present {
            return ContactState::default();
        }
        let p = self.arm.position_at(trig);
        let v = self.arm.jacobian_at(trig) * Vector2::new(s[2], s[3]);
        self.contact_with(env, &p, &v)
    }

    /// The environment's time-varying parts at time `t` (`None` without one),
    /// shared by the contacts evaluated at one time.
    fn env_at(&self, t: f64) -> Option<EnvironmentAt> {
        self.env.as_ref().map(|env| env.at(t))
    }

    /// The contact with the tool point at `p`, moving at `v`, in the
    /// environment `at` one time ([`env_at`](Self::env_at)).
    fn contact_with(
        &self,
        at: Option<&EnvironmentAt>,
        p: &Vector2<f64>,
        v: &Vector2<f64>,
    ) -> ContactState {
        match (&self.env, at) {
            (Some(env), Some(at)) if self.surface_present => {
                env.contact_within_at(at, p, v, self.stiffness_factor, &self.stick)
            }
            _ => ContactState::default(),
        }
    }

    /// The tool point's mobility bound at `q`, `tr(J·M⁻¹·Jᵀ)` (1/kg: one
    /// over the tool's lightest effective mass along the surface, at most;
    /// 0 without a surface or with a singular `M`). The friction's gains per sub-step come from it (see
    /// [`crate::contact::Friction::bristle_gains`] and
    /// [`crate::contact::Friction::force_within`]).
    /// `chol`: the Cholesky factor of `M` at `trig` (`None` if `M` is singular).
    fn mobility(&self, trig: &Planar2Trig<f64>, chol: Option<&Chol2>) -> f64 {
        if self.env.is_none() || !self.surface_present {
            return 0.0;
        }
        let Some(chol) = chol else {
            return 0.0;
        };
        let j = self.arm.jacobian_at(trig);
        let jt = j.transpose();
        let x = Matrix2::from_columns(&[
            chol.solve(&jt.column(0).into()),
            chol.solve(&jt.column(1).into()),
        ]);
        let trace = (j * x).trace();
        if trace > 0.0 && trace.is_finite() {
            trace
        } else {
            0.0
        }
    }

    /// Commits the friction's stiction state at state `s` (`trig`: the sines
    /// and cosines of its angles; `at`: the environment at its time): the
    /// next sub-step starts from the bristle's deflection there.
    fn commit_friction_at(
        &mut self,
        at: Option<&EnvironmentAt>,
        trig: &Planar2Trig<f64>,
        s: &Vector4<f64>,
    ) {
        let Some(env) = &self.env else { return };
        let p = self.arm.position_at(trig);
        // the anchor follows the tool out of contact too (a fault may remove the surface)
        let along = (p - env.line.origin).dot(&env.line.tangent);
        let v = self.arm.jacobian_at(trig) * Vector2::new(s[2], s[3]);
        let stiction = self.contact_with(at, &p, &v).stiction;
        self.stick.commit(
            nalgebra::Vector1::new(along),
            nalgebra::Vector1::new(stiction),
        );
    }

    /// `[q̇; q̈]` of eq. (1) at state `s`, time `t`, under torque `tau`.
    pub fn derivative(&self, t: f64, s: &Vector4<f64>, tau: &Vector2<f64>) -> Vector4<f64> {
        self.derivative_in(self.env_at(t).as_ref(), s, tau)
    }

    /// [`derivative`](Self::derivative) in the environment `env` at one time
    /// ([`env_at`](Self::env_at)).
    fn derivative_in(
        &self,
        env: Option<&EnvironmentAt>,
        s: &Vector4<f64>,
        tau: &Vector2<f64>,
    ) -> Vector4<f64> {
        // every term at this q from one set of sines and cosines
        let trig = Planar2Trig::new(&Vector2::new(s[0], s[1]));
        let chol = Chol2::new(&self.arm.mass_matrix_at(&trig));
        self.derivative_at(env, s, tau, &trig, chol.as_ref())
    }

    /// [`derivative_in`](Self::derivative_in) with the sines and cosines of
    /// `s`'s angles and the Cholesky factor of `M` there (`None`: singular),
    /// which the sub-step's start has computed already.
    fn derivative_at(
        &self,
        env: Option<&EnvironmentAt>,
        s: &Vector4<f64>,
        tau: &Vector2<f64>,
        trig: &Planar2Trig<f64>,
        chol: Option<&Chol2>,
    ) -> Vector4<f64> {
        let qd = Vector2::new(s[2], s[3]);
        let j = self.arm.jacobian_at(trig);
        let f_e = self
            .contact_with(env, &self.arm.position_at(trig), &(j * qd))
            .force;
        let rhs = tau
            - j.transpose() * f_e
            - self.arm.coriolis_at(trig, &qd)
            - self.arm.gravity_at(trig)
            - self.friction.torque(&qd);
        let qdd = chol.map_or_else(Vector2::zeros, |ch| ch.solve(&rhs));
        Vector4::new(qd[0], qd[1], qdd[0], qdd[1])
    }

    /// Integrates over `dt` with the current command.
    pub fn step(&mut self, dt: f64) {
        let h = dt / self.substeps as f64;
        let mut s = self.state;
        let t0 = self.time;
        let mut tau_sum = Vector2::zeros();
        // the environment at the last time asked for: RK4's middle stages share
        // their time, and a sub-step's last stage and the next one's start, or
        // the period's end, share theirs whenever they round alike
        let mut last: Option<(u64, Option<EnvironmentAt>)> = None;
        let mut env_at = |world: &Self, t: f64| match last {
            Some((bits, env)) if bits == t.to_bits() => env,
            _ => {
                let env = world.env_at(t);
                last = Some((t.to_bits(), env));
                env
            }
        };
        for i in 0..self.substeps {
            let t = t0 + i as f64 * h;
            let (q, qd) = (Vector2::new(s[0], s[1]), Vector2::new(s[2], s[3]));
            // the sub-step's start: its sines and cosines and M's factor serve
            // the friction's commit, the mobility and RK4's first stage
            let trig = Planar2Trig::new(&q);
            let chol = Chol2::new(&self.arm.mass_matrix_at(&trig));
            let env = env_at(self, t);
            self.commit_friction_at(env.as_ref(), &trig, &s);
            let mobility = self.mobility(&trig, chol.as_ref());
            self.stick.begin(mobility, h);
            let arm = &self.arm;
            let tau = self.drive.torque(&q, &qd, |q| arm.gravity(q), h);
            tau_sum += tau;
            let k1 = self.derivative_at(env.as_ref(), &s, &tau, &trig, chol.as_ref());
            let world = &*self;
            let mut f =
                |t: f64, x: &Vector4<f64>| world.derivative_in(env_at(world, t).as_ref(), x, &tau);
            s = rk4_from(k1, &mut f, t, &s, h);
        }
        if let Command::Position(_) = self.drive.command() {
            self.torque = tau_sum / self.substeps as f64;
        }
        self.drive.settle(&Vector2::new(s[0], s[1]));
        self.state = s;
        self.time = t0 + dt;
        let trig = Planar2Trig::new(&Vector2::new(s[0], s[1]));
        let env = env_at(self, self.time);
        self.commit_friction_at(env.as_ref(), &trig, &s);
        self.resample_at(&trig, env.as_ref());
    }

    /// Reads the sensor at the current instant.
    fn resample(&mut self) {
        let s = self.state;
        let env = self.env_at(self.time);
        self.resample_at(&Planar2Trig::new(&Vector2::new(s[0], s[1])), env.as_ref());
    }

    /// [`resample`](Self::resample) with the sines and cosines of the state's angles.
    fn resample_at(&mut self, trig: &Planar2Trig<f64>, env: Option<&EnvironmentAt>) {
        let c = self.contact_at_trig(trig, &self.state, env);
        let f = self.sensor.reading().select(c.force, c.normal_part);
        self.measured = self.sensor.sample_at(self.time, &f);
    }

    /// Everything the simulator knows at the current instant (the contact in
    /// the arm's plane; [`GroundTruth::truth`] gives the plant's common view).
    pub fn snapshot(&self) -> Truth {
        let q = self.q();
        let qd = self.qd();
        Truth {
            time: self.time,
            position: self.arm.position(&q),
            velocity: self.arm.jacobian(&q) * qd,
            contact: self.contact_at(self.time, &self.state),
            torque: self.torque,
        }
    }

    /// Total mechanical energy `½q̇ᵀMq̇ + V(q)`, J (contact energy excluded).
    pub fn energy(&self) -> f64 {
        let q = self.q();
        self.arm.kinetic_energy(&q, &self.qd()) + self.arm.potential_energy(&q)
    }
}

/// The Cholesky factor `L` of a 2×2 symmetric positive definite matrix and
/// solves with it: nalgebra's `Cholesky` and `solve` for a 2×2, operation for
/// operation (the same values to the bit, a test checks), without its
/// generic loops over views (8 % of the loop thread of the ICFT experiment before).
#[derive(Debug, Clone, Copy)]
struct Chol2 {
    l00: f64,
    l10: f64,
    l11: f64,
}

impl Chol2 {
    /// The factor of `m` (its lower triangle read), or `None` where a pivot
    /// is zero, negative or NaN, as nalgebra's `cholesky()`.
    #[inline]
    fn new(m: &Matrix2<f64>) -> Option<Self> {
        let root = |v: f64| {
            if v > 0.0 {
                Some(v.sqrt())
            } else {
                None
            }
        };
        let l00 = root(m[(0, 0)])?;
        let l10 = m[(1, 0)] / l00;
        // nalgebra's axpy: factor·x + 1·y with factor = −l10
        let l11 = root(-l10 * l10 + m[(1, 1)])?;
        Some(Self { l00, l10, l11 })
    }

    /// `x` with `L Lᵀ x = b`: forward substitution (each solved entry
    /// taken off the rest by axpy), then backward with `Lᵀ` (each entry less
    /// the dot product of the entries below, summed from 0 as nalgebra's dot).
    #[inline]
    fn solve(&self, b: &Vector2<f64>) -> Vector2<f64> {
        let y0 = b[0] / self.l00;
        let y1 = (-y0 * self.l10 + b[1]) / self.l11;
        let x1 = (y1 - 0.0) / self.l11;
        let x0 = (y0 - (0.0 + self.l10 * x1)) / self.l00;
        Vector2::new(x0, x1)
    }
}

pub use crate::Never;

impl Plant<f64, 2> for PlanarArmWorld {
    type Error = Never;

    fn measure(&mut self) -> Result<Measurement<f64, 2>, Never> {
        Ok(Measurement {
            time: self.time,
            q: self.q(),
            qd: self.qd(),
            wrench: Wrench::from_force(Vector3::new(self.measured.x, self.measured.y, 0.0)),
        })
    }

    /// A torque is held over the next period; a position set-point is
    /// tracked by the arm's position loop ([`with_servo`](Self::with_servo)).
    fn apply(&mut self, command: &Command<f64, 2>) -> Result<(), Never> {
        self.drive.apply(command);
        if let Command::Torque(tau) = command {
            self.torque = *tau;
        }
        Ok(())
    }

    fn advance(&mut self, dt: f64) -> Result<(), Never> {
        self.step(dt);
        Ok(())
    }
}

impl GroundTruth<f64> for PlanarArmWorld {
    fn truth(&self) -> PlantTruth<f64> {
        let t = self.snapshot();
        PlantTruth {
            time: t.time,
            position: Vector3::new(t.position.x, t.position.y, 0.0),
            velocity: Vector3::new(t.velocity.x, t.velocity.y, 0.0),
            orientation: None,
            normal_force: t.contact.normal_force,
            friction_force: t.contact.tangential_force,
            penetration: t.contact.penetration,
            stiffness: t.contact.stiffness,
        }
    }
}

impl EnvironmentFaults for PlanarArmWorld {
    fn set_environment_faults(&mut self, stiffness_factor: f64, surface_present: bool) {
        PlanarArmWorld::set_environment_faults(self, stiffness_factor, surface_present);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{Friction, NormalLaw};
    use crate::profile::Profile;
    use crate::sensor::Reading;
    use crate::surface::{ContactSpec, Line};

    /// `Chol2` gives nalgebra's factor and solutions to the bit, and refuses
    /// the matrices nalgebra refuses: random symmetric matrices over several
    /// scales (most positive definite), zero and negative pivots, NaN.
    #[test]
    fn chol2_is_nalgebra_s_cholesky_to_the_bit() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Uniform};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
        let mut uniform = |lo: f64, hi: f64| Uniform::new(lo, hi).unwrap().sample(&mut rng);
        let mut cases: Vec<Matrix2<f64>> = vec![
            Matrix2::new(0.0, 0.0, 0.0, 1.0),
            Matrix2::new(-0.0, 0.0, 0.0, 1.0),
            Matrix2::new(-1.0, 0.0, 0.0, 1.0),
            Matrix2::new(1.0, 1.0, 1.0, 1.0),
            Matrix2::new(1.0, 2.0, 2.0, 1.0),
            Matrix2::new(f64::NAN, 0.0, 0.0, 1.0),
            Matrix2::new(1.0, f64::NAN, f64::NAN, 1.0),
        ];
        for _ in 0..2000 {
            let scale = 10f64.powf(uniform(-6.0, 6.0).round());
            let a = Matrix2::from_fn(|_, _| uniform(-1.0, 1.0) * scale);
            cases.push(a * a.transpose() + Matrix2::identity() * (scale * scale * 1e-3));
            cases.push(a + a.transpose());
        }
        let bits = |v: &Vector2<f64>| [v[0].to_bits(), v[1].to_bits()];
        for m in &cases {
            let want = m.cholesky();
            let got = Chol2::new(m);
            assert_eq!(want.is_some(), got.is_some(), "{m}");
            let (Some(want), Some(got)) = (want, got) else {
                continue;
            };
            let l = want.l();
            assert_eq!(
                [got.l00, got.l10, got.l11].map(f64::to_bits),
                [l[(0, 0)], l[(1, 0)], l[(1, 1)]].map(f64::to_bits),
                "{m}"
            );
            for _ in 0..4 {
                let b = Vector2::new(uniform(-1e3, 1e3), uniform(-1e3, 1e3));
                assert_eq!(bits(&got.solve(&b)), bits(&want.solve(&b)), "{m} {b}");
            }
            let jt = Matrix2::from_fn(|_, _| uniform(-1.0, 1.0));
            let x = want.solve(&jt);
            for c in 0..2 {
                let col: Vector2<f64> = jt.column(c).into();
                assert_eq!(bits(&got.solve(&col)), bits(&x.column(c).into()), "{m}");
            }
        }
    }

    #[test]
    fn free_undamped_arm_conserves_energy() {
        // No damping, contact or input: RK4 at 1 kHz over 1 s, released from
        // rest away from equilibrium so it swings hard.
        let arm = Planar2Link::puma_560_links_2_3();
        let mut w = PlanarArmWorld::new(
            arm,
            JointFriction::none(),
            None,
            ForceSensor::ideal(),
            1,
            Vector2::new(0.3, 0.8),
        );
        let e0 = w.energy();
        let scale = e0
            .abs()
            .max(w.arm().kinetic_energy(&w.q(), &Vector2::new(5.0, 5.0)));
        let mut max_drift: f64 = 0.0;
        for _ in 0..1000 {
            w.step(1e-3);
            max_drift = max_drift.max((w.energy() - e0).abs());
        }
        // the arm really moved
        assert!(w.qd().norm() > 1.0, "{}", w.qd());
        let rel = max_drift / scale;
        eprintln!("planar arm, 1 s free swing at 1 kHz RK4: relative energy drift {rel:e}");
        assert!(rel < 1e-6, "relative energy drift {rel:e}");
    }

    #[test]
    fn contact_pushes_back() {
        // An arm held by gravity compensation only, started moving into a wall:
        // the wall pushes back, never pulls.
        let arm = Planar2Link::puma_560_links_2_3();
        let line = Line::through(
            Vector2::new(0.5, 0.0),
            Vector2::new(0.5, -1.0),
            Vector2::new(1.0, 0.0),
        )
        .unwrap();
        let env = Environment {
            line,
            offset: Profile::Constant(0.0),
            contact: ContactSpec {
                law: NormalLaw::MarhefkaOrin { rho: 5000.0 },
                stiffness: Profile::Constant(1000.0),
                friction: Friction::default(),
            },
        };
        let q0 = arm
            .inverse_kinematics(&Vector2::new(0.49, -0.4), true)
            .unwrap();
        let mut w = PlanarArmWorld::new(
            arm,
            JointFriction::none(),
            Some(env),
            ForceSensor::ideal(),
            4,
            q0,
        );
        // initial velocity towards the wall
        let v = Vector2::new(0.5, 0.0);
        let qd0 = arm.jacobian(&q0).lu().solve(&v).unwrap();
        w.state[2] = qd0[0];
        w.state[3] = qd0[1];
        let mut max_force: f64 = 0.0;
        for _ in 0..500 {
            let g = arm.gravity(&w.q());
            w.apply(&Command::Torque(g)).unwrap();
            w.step(1e-3);
            let t = w.snapshot();
            assert!(t.contact.normal_force >= 0.0);
            max_force = max_force.max(t.contact.normal_force);
        }
        assert!(max_force > 1.0, "{max_force}");
    }
    #[test]
    fn the_sensor_reads_the_whole_force_or_the_normal_force_alone() {
        // A tilted frictional wall, the tool sliding along it while pressed
        // in: the whole force has a friction part, the normal reading is
        // f_n along the true normal and nothing else.
        let arm = Planar2Link::puma_560_links_2_3();
        let line = Line::through(
            Vector2::new(0.5, -0.2),
            Vector2::new(0.512, -0.6),
            Vector2::new(1.0, 0.0),
        )
        .unwrap();
        let env = Environment {
            line: line.clone(),
            offset: Profile::Constant(0.0),
            contact: ContactSpec {
                law: NormalLaw::Linear { damping: 0.0 },
                stiffness: Profile::Constant(1000.0),
                friction: Friction {
                    mu: 0.5,
                    ..Friction::default()
                },
            },
        };
        let q0 = arm
            .inverse_kinematics(&Vector2::new(0.52, -0.4), true)
            .unwrap();
        let v = line.tangent * 0.1;
        let qd0 = arm.jacobian(&q0).lu().solve(&v).unwrap();
        let world = |reading| {
            let mut w = PlanarArmWorld::new(
                arm,
                JointFriction::none(),
                Some(env.clone()),
                ForceSensor::ideal().with_reading(reading),
                1,
                q0,
            );
            w.state[2] = qd0[0];
            w.state[3] = qd0[1];
            w.resample();
            w
        };
        let (mut whole, mut normal) = (world(Reading::Wrench), world(Reading::Normal));
        let c = whole.snapshot().contact;
        assert!(
            c.normal_force > 1.0 && c.tangential_force.abs() > 0.1,
            "{c:?}"
        );
        let m = whole.measure().unwrap().wrench.force;
        assert_eq!([m.x, m.y], [c.force.x, c.force.y]);
        let m = normal.measure().unwrap().wrench.force;
        let expect = line.normal * c.normal_force;
        assert_eq!([m.x, m.y], [expect.x, expect.y]);
        // the friction part is what tells them apart
        let d = c.force - expect;
        assert!((d - line.tangent * c.tangential_force).norm() < 1e-12);
    }

    #[test]
    fn the_bristle_holds_a_pushed_tool_without_creep_on_the_plane() {
        // The planar arm pressing 20 N into a wall (μ = 0.8) and pushed
        // along it with half the friction limit for 0.3 s: with the bristle
        // the tool moves by less than the bristle's full deflection
        // μ·f_n/σ₀; the regularised law creeps.
        use crate::contact::FrictionModel;
        let arm = Planar2Link::puma_560_links_2_3();
        let line = Line::through(
            Vector2::new(0.5, 0.0),
            Vector2::new(0.5, -1.0),
            Vector2::new(1.0, 0.0),
        )
        .unwrap();
        let (f_n, mu, k) = (20.0, 0.8, 1e4);
        let q0 = arm
            .inverse_kinematics(&Vector2::new(0.5 + f_n / k, -0.4), true)
            .unwrap();
        let travel = |model| {
            let env = Environment {
                line: line.clone(),
                offset: Profile::Constant(0.0),
                contact: ContactSpec {
                    law: NormalLaw::Linear { damping: 50.0 },
                    stiffness: Profile::Constant(k),
                    friction: Friction {
                        mu,
                        model,
                        ..Friction::default()
                    },
                },
            };
            let mut w = PlanarArmWorld::new(
                arm,
                JointFriction::none(),
                Some(env),
                ForceSensor::ideal(),
                4,
                q0,
            );
            let mut y = Vec::new();
            for _ in 0..300 {
                let (q, qd) = (w.q(), w.qd());
                let j = arm.jacobian(&q);
                let v = j * qd;
                let f = line.normal * f_n + line.tangent * (0.5 * mu * f_n) - v * 200.0;
                w.apply(&Command::Torque(arm.gravity(&q) + j.transpose() * f))
                    .unwrap();
                w.step(1e-3);
                y.push(w.snapshot().position.y);
            }
            (y[299] - y[50]).abs()
        };
        let stuck = travel(FrictionModel::Bristle);
        let crept = travel(FrictionModel::Regularised);
        // the full deflection μ·f_n/σ₀, σ₀ = m/h², m = 1/tr(J·M⁻¹·Jᵀ) at q0
        let j = arm.jacobian(&q0);
        let trace = (j * arm
            .mass_matrix(&q0)
            .cholesky()
            .unwrap()
            .solve(&j.transpose()))
        .trace();
        let bound = mu * f_n * trace * 2.5e-4 * 2.5e-4;
        assert!(stuck < bound, "bristle: {stuck} m (bound {bound} m)");
        assert!(crept > 10.0 * bound, "regularised: {crept} m");
    }
}
