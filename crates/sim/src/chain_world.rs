//! Any serial chain (URDF, D-H) in contact with a workpiece.
//!
//! Dynamics: `M(q)·q̈ + C(q, q̇)·q̇ + g(q) + d(q̇) = τ − J_vᵀ·f_e` ([LlamaPA10]
//! eq. 7.4, with the sign of `f_e` the force the tool exerts on the
//! environment), `d(q̇)` the joint damping and smoothed Coulomb friction read
//! from the model's [`JointLimits`](forcectl_core::chain::JointLimits),
//! integrated with RK4 over `substeps` equal steps per `advance`, torque
//! held (zero-order hold). The contact acts at the chain's tip origin (the
//! tool point): the normal law along the geometry's normal, Coulomb plus
//! viscous friction along the sliding direction.
//!
//! A [`ChainWorld<N>`] is a [`Plant<f64, N>`]: `measure` gives `q`, `q̇`
//! (entries past `dof` zero) and the sensed wrench the tool exerts, in the
//! base frame (force at the tool point, no torque: the contact is a point);
//! `apply` takes [`Command::Torque`], or [`Command::Position`] tracked by
//! the chain's position loop ([`ChainWorld::with_servo`]).

use forcectl_core::chain::{Chain, Configuration, Pose};
use forcectl_core::plant::{Command, GroundTruth, Measurement, Plant, Truth, Wrench};
use nalgebra::{Cholesky, Const, Rotation3, SMatrix, SVector, UnitQuaternion, Vector3, Vector6};

use crate::contact::{self, Friction, FrictionStep, NormalLaw};
use crate::geometry::{Proximity, Shape};
use crate::material::Material;
use crate::profile::Profile;
use crate::sensor::ForceSensor;
use crate::servo::{Drive, PositionServo};
use crate::EnvironmentFaults;

/// The tip's pose and Jacobian at one `q` ([`Chain::tip_jacobian`]).
type TipJacobian<const N: usize> = (Pose<f64>, SMatrix<f64, 6, N>);

/// A workpiece with its contact behaviour.
#[derive(Debug, Clone, PartialEq)]
pub struct Workpiece {
    /// The geometry.
    pub shape: Shape,
    /// The normal-force law.
    pub law: NormalLaw,
    /// Stiffness `k_e`, N/m (N/mⁿ for Hunt-Crossley).
    pub stiffness: f64,
    /// Friction along the surface.
    pub friction: Friction,
    /// Time-varying stiffness `k_e(t)`; replaces `stiffness` when set.
    pub stiffness_profile: Option<Profile>,
    /// Rigid motion of the workpiece: translated by `offset(t)` (m) along
    /// the unit `direction` (base frame). Its velocity is neglected in the
    /// contact law's rate term.
    pub motion: Option<(Vector3<f64>, Profile)>,
}

impl Workpiece {
    /// `shape` made of a preset `material`.
    pub fn of_material(shape: Shape, material: &Material) -> Self {
        Self {
            shape,
            law: material.law(),
            stiffness: material.stiffness,
            friction: material.friction(),
            stiffness_profile: None,
            motion: None,
        }
    }

    /// The stiffness at time `t`, N/m.
    pub fn stiffness_at(&self, t: f64) -> f64 {
        self.stiffness_profile
            .as_ref()
            .map_or(self.stiffness, |p| p.eval(t))
    }

    /// The contact at tool point `p` moving with `v` (base frame), at rest
    /// at `t = 0` with the constant `stiffness`.
    pub fn contact(&self, p: &Vector3<f64>, v: &Vector3<f64>) -> Contact {
        self.contact_with(p, v, self.stiffness, &FrictionStep::default())
    }

    /// The tool point `p` (base frame) in the workpiece's rest position at
    /// time `t` (its motion taken out), m.
    pub fn local_point(&self, t: f64, p: &Vector3<f64>) -> Vector3<f64> {
        match &self.motion {
            Some((dir, offset)) => p - dir * offset.eval(t),
            None => *p,
        }
    }

    /// The contact at time `t` (stiffness profile and motion applied, the
    /// stiffness times `stiffness_factor`).
    pub fn contact_at_time(
        &self,
        t: f64,
        p: &Vector3<f64>,
        v: &Vector3<f64>,
        stiffness_factor: f64,
        step: &FrictionStep<3>,
    ) -> Contact {
        let local = self.local_point(t, p);
        self.contact_with(
            &local,
            v,
            (self.stiffness_at(t) * stiffness_factor).max(0.0),
            step,
        )
    }

    /// The contact at `p` (in the workpiece's rest position) with stiffness
    /// `k`, the friction's sub-step gains, stiction state and anchor from
    /// `step` (see [`Friction::tangential`]; the vectors are taken into the
    /// tangent plane at `p`).
    pub fn contact_with(
        &self,
        p: &Vector3<f64>,
        v: &Vector3<f64>,
        k: f64,
        step: &FrictionStep<3>,
    ) -> Contact {
        let prox = self.shape.query(p);
        let n = prox.normal;
        let depth_rate = v.dot(&n);
        let f_n = self.law.force(k, prox.depth, depth_rate);
        let slide = prox.sliding_direction(v);
        let tangent = |x: Vector3<f64>| x - n * n.dot(&x);
        let v_t = tangent(*v);
        let speed = v_t.norm();
        let mut at = *step;
        at.stiction = tangent(step.stiction);
        let f = self
            .friction
            .tangential(f_n, &at, &tangent(step.slip(p)), &v_t);
        let f_t = f.force.norm();
        Contact {
            proximity: prox,
            depth_rate,
            normal_force: f_n,
            friction_force: f_t,
            sliding: slide,
            sliding_speed: speed,
            friction: f.force,
            stiction: f.elastic,
            force: n * f_n + f.force,
            stiffness: k,
            elastic_energy: elastic_energy(&self.law, k, prox.depth),
        }
    }
}

/// The elastic (stored) energy of a normal law at depth `δ`, J: the integral
/// of its spring part, `k·δ²/2` (or `k·δⁿ⁺¹/(n+1)` for Hunt-Crossley).
pub fn elastic_energy(law: &NormalLaw, k: f64, depth: f64) -> f64 {
    if !(depth > 0.0) {
        return 0.0;
    }
    match *law {
        NormalLaw::HuntCrossley { exponent, .. } => {
            k * depth.powf(exponent + 1.0) / (exponent + 1.0)
        }
        NormalLaw::MarhefkaOrin { .. } | NormalLaw::Linear { .. } => 0.5 * k * depth * depth,
    }
}

/// The contact at one instant (all zero-force without contact).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Depth, normal (into the material) and nearest surface point.
    pub proximity: Proximity,
    /// Penetration rate `δ̇`, m/s.
    pub depth_rate: f64,
    /// Normal force `f_n >= 0`, N.
    pub normal_force: f64,
    /// The friction force's magnitude, N (along [`sliding`](Self::sliding)
    /// when the tool slides).
    pub friction_force: f64,
    /// The friction force the tool exerts on the workpiece, base frame, N
    /// (in the tangent plane).
    pub friction: Vector3<f64>,
    /// The friction bristle's elastic force, N: the stiction state (zero
    /// for the regularised law).
    pub stiction: Vector3<f64>,
    /// Unit sliding direction (zero when not sliding).
    pub sliding: Vector3<f64>,
    /// Sliding speed, m/s.
    pub sliding_speed: f64,
    /// Force the tool exerts on the workpiece, base frame, N.
    pub force: Vector3<f64>,
    /// The stiffness in effect, N/m.
    pub stiffness: f64,
    /// Elastic energy stored in the contact, J.
    pub elastic_energy: f64,
}

/// What the simulator knows and the controller does not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainTruth<const N: usize> {
    /// Time, s.
    pub time: f64,
    /// Tool (tip) pose in the base frame.
    pub tool: Pose<f64>,
    /// Tool twist `[v; ω]`, base frame.
    pub twist: Vector6<f64>,
    /// The contact, if there is a workpiece.
    pub contact: Option<Contact>,
    /// Torque applied over the last period, N·m.
    pub torque: SVector<f64, N>,
}

/// A chain, an optional workpiece and a force sensor.
#[derive(Debug, Clone)]
pub struct ChainWorld<const N: usize> {
    chain: Chain<f64, N>,
    workpiece: Option<Workpiece>,
    sensor: ForceSensor<6>,
    joint_losses: bool,
    substeps: usize,
    drive: Drive<N>,
    time: f64,
    q: SVector<f64, N>,
    qd: SVector<f64, N>,
    torque: SVector<f64, N>,
    measured: SVector<f64, 6>,
    stiffness_factor: f64,
    surface_present: bool,
    /// The contact friction's sub-step bound and stiction state (see
    /// [`Friction::tangential`]).
    stick: FrictionStep<3>,
    /// The joints' Coulomb smoothing speeds over the current sub-step, rad/s:
    /// [`JOINT_SMOOTHING`] or raised where the sub-step could not hold it
    /// ([`joint_smoothing`](Self::joint_smoothing)).
    joint_eps: SVector<f64, N>,
}

/// The speed below which a chain joint's Coulomb sign is smoothed,
/// `sgn(q̇) ≈ tanh(q̇/ε)`, rad/s, unless the sub-step is too coarse for it
/// ([`ChainWorld::joint_smoothing`]).
pub const JOINT_SMOOTHING: f64 = 1e-2;

pub use crate::Never;

impl<const N: usize> ChainWorld<N> {
    /// The chain at rest at `q0`, no workpiece, an ideal sensor, joint
    /// losses on, `substeps = 1`.
    pub fn new(chain: Chain<f64, N>, q0: SVector<f64, N>) -> Self {
        let mut q = q0;
        for (i, x) in q.iter_mut().enumerate() {
            if i >= chain.dof() {
                *x = 0.0;
            }
        }
        let mut w = Self {
            chain,
            workpiece: None,
            sensor: ForceSensor::ideal(),
            joint_losses: true,
            substeps: 1,
            drive: Drive::new(PositionServo::none(), q),
            time: 0.0,
            q,
            qd: SVector::zeros(),
            torque: SVector::zeros(),
            measured: SVector::zeros(),
            stiffness_factor: 1.0,
            surface_present: true,
            stick: FrictionStep::default(),
            joint_eps: SVector::repeat(JOINT_SMOOTHING),
        };
        w.resample();
        w
    }

    /// With a workpiece.
    pub fn with_workpiece(mut self, w: Workpiece) -> Self {
        self.workpiece = Some(w);
        self.resample();
        self
    }

    /// With a force sensor model (six channels: force, then torque).
    pub fn with_sensor(mut self, s: ForceSensor<6>) -> Self {
        self.sensor = s;
        self.resample();
        self
    }

    /// RK4 steps per `advance` (at least 1).
    pub fn with_substeps(mut self, n: usize) -> Self {
        self.substeps = n.max(1);
        self
    }

    /// Joint damping and Coulomb friction from the model on or off.
    pub fn with_joint_losses(mut self, on: bool) -> Self {
        self.joint_losses = on;
        self
    }

    /// With a joint position loop for [`Command::Position`] (none by default).
    pub fn with_servo(mut self, servo: PositionServo<N>) -> Self {
        self.drive.servo = servo;
        self
    }

    /// Sets the joint velocities (entries past `dof` ignored).
    pub fn set_velocity(&mut self, qd: SVector<f64, N>) {
        let dof = self.chain.dof();
        self.qd = SVector::from_fn(|i, _| if i < dof { qd[i] } else { 0.0 });
    }

    /// The model.
    pub fn chain(&self) -> &Chain<f64, N> {
        &self.chain
    }

    /// Joint positions.
    pub fn q(&self) -> SVector<f64, N> {
        self.q
    }

    /// Joint velocities.
    pub fn qd(&self) -> SVector<f64, N> {
        self.qd
    }

    /// Simulation time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Injected environment faults: a factor on the stiffness, and whether
    /// the workpiece exists (see [`crate::faults`]).
    pub fn set_environment_faults(&mut self, stiffness_factor: f64, surface_present: bool) {
        self.stiffness_factor = stiffness_factor;
        self.surface_present = surface_present;
    }

    fn contact_at(&self, t: f64, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> Option<Contact> {
        self.contact_and_jacobian(t, q, qd).map(|(c, _)| c)
    }

    /// The contact and the tip Jacobian, from one pass over the joints.
    fn contact_and_jacobian(
        &self,
        t: f64,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> Option<(Contact, SMatrix<f64, 6, N>)> {
        // no kinematics in free motion
        if !self.in_world() {
            return None;
        }
        let tip = self.chain.tip_jacobian(q);
        let c = self.contact_at_tip(t, &tip, qd)?;
        Some((c, tip.1))
    }

    /// The tool point's translational mobility bound at `q`,
    /// `tr(J_v·M⁻¹·J_vᵀ)`, 1/kg (the trace bounds its largest eigenvalue:
    /// one over the tool's lightest effective mass). The friction's gains per sub-step
    /// come from it ([`Friction::bristle_gains`], [`Friction::force_within`]).
    /// 0 in free motion or with a singular `M`.
    /// `tip`: the tip's pose and Jacobian at `q` ([`Chain::tip_jacobian`]).
    fn mobility(
        &self,
        tip: Option<&TipJacobian<N>>,
        chol: Option<&Cholesky<f64, Const<N>>>,
    ) -> f64 {
        if !self.in_world() {
            return 0.0;
        }
        let (Some(chol), Some((_, j))) = (chol, tip) else {
            return 0.0;
        };
        let jv = j.fixed_rows::<3>(0).into_owned();
        let minv_jt = chol.solve(&jv.transpose());
        let trace = (jv * minv_jt).trace();
        if trace > 0.0 && trace.is_finite() {
            trace
        } else {
            0.0
        }
    }

    /// Commits the friction's stiction state at time `t`, `(q, q̇)`: the
    /// next sub-step starts from the bristle's deflection there. The anchor
    /// follows the tool out of contact too.
    /// `tip`: the tip's pose and Jacobian at `q` (`None`: no workpiece).
    fn commit_friction(&mut self, t: f64, tip: Option<&TipJacobian<N>>, qd: &SVector<f64, N>) {
        let (Some(w), Some(tip)) = (&self.workpiece, tip) else {
            return;
        };
        let local = w.local_point(t, &tip.0.pos);
        let stiction = self
            .contact_at_tip(t, tip, qd)
            .map_or_else(Vector3::zeros, |c| c.stiction);
        self.stick.commit(local, stiction);
    }

    /// A workpiece exists now (not removed by a fault).
    fn in_world(&self) -> bool {
        self.workpiece.is_some() && self.surface_present
    }

    /// The contact of the tool at the tip, `tip` its pose and Jacobian at
    /// the chain's `q`, moving with `q̇ = qd`.
    fn contact_at_tip(
        &self,
        t: f64,
        (tip, j): &TipJacobian<N>,
        qd: &SVector<f64, N>,
    ) -> Option<Contact> {
        self.contact_of(t, &tip.pos, &(j * qd))
    }

    /// The contact of the tool at `p` moving with twist `twist` (base frame).
    fn contact_of(&self, t: f64, p: &Vector3<f64>, twist: &Vector6<f64>) -> Option<Contact> {
        let w = self.workpiece.as_ref().filter(|_| self.in_world())?;
        Some(w.contact_at_time(
            t,
            p,
            &Vector3::new(twist[0], twist[1], twist[2]),
            self.stiffness_factor,
            &self.stick,
        ))
    }

    fn joint_loss(&self, qd: &SVector<f64, N>) -> SVector<f64, N> {
        let mut d = SVector::zeros();
        if self.joint_losses {
            for (i, j) in self.chain.joints().iter().enumerate() {
                d[i] = j.limits.damping * qd[i]
                    + j.limits.friction
                        * forcectl_core::real::smooth_sign(qd[i], self.joint_eps[i]);
            }
        }
        d
    }

    /// The joints' Coulomb smoothing speeds for a sub-step of `h` seconds
    /// starting where the mass matrix has the Cholesky factor `chol`:
    /// [`JOINT_SMOOTHING`], raised where a joint's loss would be a damper
    /// (`coulomb/ε + viscous`, N·m·s/rad at rest) stiffer than its effective
    /// inertia `1/(M⁻¹)ᵢᵢ` holds over an explicit step, `1/((M⁻¹)ᵢᵢ·h)`: the
    /// bound the contact friction keeps ([`contact::smoothing_within`]), here joint by
    /// joint on the diagonal of `M⁻¹` (the contact's is for the tool's worst
    /// direction): joints raised together could in principle make a faster
    /// mode than each alone; at the PA10's contour start, 8 sub-steps, the
    /// coupled losses' fastest mode `h·λ_max(M⁻¹·D)` goes from 5.49 to 1.07,
    /// within RK4's 2.79 (16 and 32 sub-steps: 2.74 and 1.37 to 1.02 and
    /// 1.01). A light wrist
    /// joint under a coarse sub-step would otherwise flip its friction's sign
    /// every stage and chatter at rest (the PA10's joint 6 at the contour
    /// experiments' start, 1.9e-3 kg·m² and 10.2 N·m·s/rad, needs `h` ≤
    /// 0.19 ms to hold 0.01 rad/s; at their 1.04 ms it is smoothed at about
    /// 0.06 rad/s). Faster than the smoothing speed the Coulomb torque is the
    /// same.
    pub fn joint_smoothing(
        &self,
        chol: Option<&Cholesky<f64, Const<N>>>,
        h: f64,
    ) -> SVector<f64, N> {
        let mut eps = SVector::repeat(JOINT_SMOOTHING);
        let Some(l) = chol
            .filter(|_| self.joint_losses && h > 0.0)
            .map(|c| c.l_dirty())
        else {
            return eps;
        };
        let n = self.chain.dof();
        for (i, j) in self.chain.joints().iter().enumerate() {
            if !(j.limits.friction > 0.0) {
                continue;
            }
            // (M⁻¹)ᵢᵢ = ‖L⁻¹·eᵢ‖², M = L·Lᵀ: column i of L⁻¹ by forward substitution
            // (rows i.. only: the rows above are zero)
            let mut y = SVector::<f64, N>::zeros();
            let mut mobility = 0.0;
            for r in i..n {
                let mut acc = if r == i { 1.0 } else { 0.0 };
                for k in i..r {
                    acc -= l[(r, k)] * y[k];
                }
                y[r] = acc / l[(r, r)];
                mobility += y[r] * y[r];
            }
            if mobility > 0.0 && mobility.is_finite() {
                let damping_max = 1.0 / (mobility * h);
                eps[i] = contact::smoothing_within(
                    j.limits.friction,
                    JOINT_SMOOTHING,
                    j.limits.damping,
                    damping_max,
                );
            }
        }
        eps
    }

    /// The torque of the current command at `(q, q̇)` over the next `h`
    /// seconds (zero past `dof`).
    fn command_torque(
        &mut self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        h: f64,
    ) -> SVector<f64, N> {
        let chain = &self.chain;
        let mut t = self.drive.torque(q, qd, |q| chain.gravity_torques(q), h);
        for x in t.iter_mut().skip(chain.dof()) {
            *x = 0.0;
        }
        t
    }

    /// `(q̇, q̈)` at `(q, q̇)` under torque `tau` (forward dynamics with
    /// contact and joint losses). `q̈ = 0` if `M` is singular. The contact
    /// friction's bound and the joints' Coulomb smoothing are those of the
    /// last sub-step (taken at its start; before the first step, the
    /// default 0.01 rad/s and no contact bound).
    pub fn derivative(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> (SVector<f64, N>, SVector<f64, N>) {
        self.derivative_at(self.time, q, qd, tau)
    }

    /// [`derivative`](Self::derivative) at time `time` (time-varying workpiece).
    pub fn derivative_at(
        &self,
        time: f64,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> (SVector<f64, N>, SVector<f64, N>) {
        // one sine and cosine per joint for the contact's kinematics and the dynamics
        let conf = self.chain.configuration(q);
        let tip = self.in_world().then(|| self.chain.tip_jacobian_at(&conf));
        self.derivative_with(time, qd, tau, tip.as_ref(), &conf)
    }

    /// [`derivative_at`](Self::derivative_at) from the chain's
    /// [`Configuration`] at `q` and the tip's pose and Jacobian there (`None`:
    /// no workpiece in the world), which the sub-step's start shares with
    /// the friction's commit and the mobility (the same operations).
    fn derivative_with(
        &self,
        time: f64,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
        tip: Option<&TipJacobian<N>>,
        conf: &Configuration<f64, N>,
    ) -> (SVector<f64, N>, SVector<f64, N>) {
        let mut t = tau - self.joint_loss(qd);
        let contact = tip.and_then(|tip| Some((self.contact_at_tip(time, tip, qd)?, &tip.1)));
        if let Some((c, j)) = contact {
            if c.normal_force > 0.0 {
                t -= j.fixed_rows::<3>(0).transpose() * c.force;
            }
        }
        let qdd = self.chain.forward_dynamics_at(conf, qd, &t);
        (*qd, qdd.unwrap_or_else(SVector::zeros))
    }

    /// Integrates over `dt` with the current command (RK4, `substeps` steps).
    pub fn step(&mut self, dt: f64) {
        let h = dt / self.substeps as f64;
        let (mut q, mut qd) = (self.q, self.qd);
        let mut tau_sum = SVector::<f64, N>::zeros();
        for i in 0..self.substeps {
            let t0 = self.time + i as f64 * h;
            // the sub-step's start, once: the tip's pose and Jacobian for the
            // friction's commit, the mobility and RK4's first stage; M for the
            // contact friction's and the joints' bounds and the first stage
            let conf = self.chain.configuration(&q);
            let tip = self
                .workpiece
                .as_ref()
                .map(|_| self.chain.tip_jacobian_at(&conf));
            self.commit_friction(t0, tip.as_ref(), &qd);
            let chol = if self.in_world() || self.joint_losses {
                conf.mass_matrix().cholesky()
            } else {
                None
            };
            let mobility = self.mobility(tip.as_ref(), chol.as_ref());
            self.stick.begin(mobility, h);
            self.joint_eps = self.joint_smoothing(chol.as_ref(), h);
            let tau = self.command_torque(&q, &qd, h);
            tau_sum += tau;
            let (k1q, k1v) = self.derivative_with(t0, &qd, &tau, tip.as_ref(), &conf);
            let (k2q, k2v) = self.derivative_at(
                t0 + 0.5 * h,
                &(q + k1q * (0.5 * h)),
                &(qd + k1v * (0.5 * h)),
                &tau,
            );
            let (k3q, k3v) = self.derivative_at(
                t0 + 0.5 * h,
                &(q + k2q * (0.5 * h)),
                &(qd + k2v * (0.5 * h)),
                &tau,
            );
            let (k4q, k4v) = self.derivative_at(t0 + h, &(q + k3q * h), &(qd + k3v * h), &tau);
            q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0);
            qd += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
        }
        self.q = q;
        self.qd = qd;
        self.torque = tau_sum / self.substeps as f64;
        self.drive.settle(&q);
        self.time += dt;
        let tip = self.tip_if_workpiece(&q);
        self.commit_friction(self.time, tip.as_ref(), &qd);
        self.resample_with(tip.as_ref());
    }

    /// The tip's pose and Jacobian at `q` where a workpiece exists (present
    /// or removed by a fault): what the friction's commit needs.
    fn tip_if_workpiece(&self, q: &SVector<f64, N>) -> Option<TipJacobian<N>> {
        self.workpiece.as_ref().map(|_| self.chain.tip_jacobian(q))
    }

    fn resample(&mut self) {
        let tip = self.tip_if_workpiece(&self.q);
        self.resample_with(tip.as_ref());
    }

    /// `tip`: the tip's pose and Jacobian at the current `q` (`None`: no workpiece).
    fn resample_with(&mut self, tip: Option<&TipJacobian<N>>) {
        let reading = self.sensor.reading();
        let qd = self.qd;
        let f = tip
            .and_then(|tip| self.contact_at_tip(self.time, tip, &qd))
            .map(|c| reading.select(c.force, c.proximity.normal * c.normal_force))
            .unwrap_or_else(Vector3::zeros);
        let wrench = Vector6::new(f[0], f[1], f[2], 0.0, 0.0, 0.0);
        self.measured = self.sensor.sample_at(self.time, &wrench);
    }

    /// Everything the simulator knows now (with the contact's geometry;
    /// [`GroundTruth::truth`] gives the plant's common view).
    pub fn snapshot(&self) -> ChainTruth<N> {
        let (tool, j) = self.chain.tip_jacobian(&self.q);
        let twist = j * self.qd;
        ChainTruth {
            time: self.time,
            tool,
            twist,
            contact: self.contact_of(self.time, &tool.pos, &twist),
            torque: self.torque,
        }
    }

    /// Total energy: kinetic + gravitational + elastic energy of the
    /// contact, J.
    pub fn energy(&self) -> f64 {
        let elastic = self
            .contact_at(self.time, &self.q, &self.qd)
            .map(|c| c.elastic_energy)
            .unwrap_or(0.0);
        self.chain.kinetic_energy(&self.q, &self.qd)
            + self.chain.potential_energy(&self.q)
            + elastic
    }
}

impl<const N: usize> Plant<f64, N> for ChainWorld<N> {
    type Error = Never;

    fn measure(&mut self) -> Result<Measurement<f64, N>, Never> {
        let m = &self.measured;
        Ok(Measurement {
            time: self.time,
            q: self.q,
            qd: self.qd,
            wrench: Wrench::from_array([m[0], m[1], m[2], m[3], m[4], m[5]]),
        })
    }

    fn apply(&mut self, command: &Command<f64, N>) -> Result<(), Never> {
        self.drive.apply(command);
        Ok(())
    }

    fn advance(&mut self, dt: f64) -> Result<(), Never> {
        self.step(dt);
        Ok(())
    }
}

impl<const N: usize> GroundTruth<f64> for ChainWorld<N> {
    fn truth(&self) -> Truth<f64> {
        let t = self.snapshot();
        let rot = Rotation3::from_matrix_unchecked(t.tool.rot);
        let c = t.contact;
        Truth {
            time: t.time,
            position: t.tool.pos,
            velocity: Vector3::new(t.twist[0], t.twist[1], t.twist[2]),
            orientation: Some(UnitQuaternion::from_rotation_matrix(&rot)),
            normal_force: c.map_or(0.0, |c| c.normal_force),
            friction_force: c.map_or(0.0, |c| c.friction_force),
            penetration: c.map_or(f64::NEG_INFINITY, |c| c.proximity.depth),
            stiffness: c.map_or(0.0, |c| c.stiffness),
        }
    }
}

impl<const N: usize> EnvironmentFaults for ChainWorld<N> {
    fn set_environment_faults(&mut self, stiffness_factor: f64, surface_present: bool) {
        ChainWorld::set_environment_faults(self, stiffness_factor, surface_present);
    }
}
