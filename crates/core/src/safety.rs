//! The safety supervisor every control loop passes through.
//!
//! Per control period the loop asks [`Supervisor::check_measurement`] before
//! the controller runs and [`Supervisor::check_command`] after; the first
//! violated limit latches a [`Fault`], and from then on the loop applies
//! [`Supervisor::reaction`] instead of the controller until an explicit
//! [`Supervisor::reset`]. Allocation-free, never panics.
//!
//! Checks: every measured and commanded value finite (NaN and infinity
//! guard); the age of the measurement (watchdog); contact force per axis and
//! in norm; force rate; a workspace box in task space; joint position,
//! velocity and torque; the step between consecutive position commands
//! (position-interface robots); loss of a contact that had been made while a
//! force is required.
//!
//! Reactions (torque-interface robots; for position interfaces the last
//! safe set-point is held): hold the pose at the fault, retract along a
//! direction by a set distance at a set speed (both as a task-space
//! spring-damper plus gravity compensation), or a damped stop (joint
//! damping plus gravity compensation).

use core::fmt;

use nalgebra::SVector;

use crate::error::{check, ParamError};
use crate::linalg::Elem;
use crate::model::Manipulator;
use crate::plant::{Command, Measurement};
use crate::real::{is_finite, Real};

/// Which limit tripped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// A measured value is NaN or infinite.
    NonFiniteMeasurement,
    /// A commanded value is NaN or infinite.
    NonFiniteCommand,
    /// The measurement is older than the watchdog allows.
    StaleMeasurement,
    /// Contact force on a task axis beyond its limit.
    Force {
        /// The axis.
        axis: usize,
    },
    /// Contact force norm beyond its limit.
    ForceNorm,
    /// Force changing faster than allowed.
    ForceRate {
        /// The task axis whose force changed most.
        axis: usize,
        /// The rate of change of the task force (its norm), N/s.
        rate: f64,
        /// The limit, N/s.
        limit: f64,
    },
    /// Tool outside the workspace box.
    Workspace {
        /// The axis.
        axis: usize,
    },
    /// Joint outside its position limits.
    JointPosition {
        /// The joint.
        joint: usize,
    },
    /// Joint faster than allowed.
    JointVelocity {
        /// The joint.
        joint: usize,
    },
    /// Commanded torque beyond its limit.
    Torque {
        /// The joint.
        joint: usize,
    },
    /// Position command step beyond its limit.
    CommandStep {
        /// The joint.
        joint: usize,
    },
    /// Contact made earlier was lost while a force is required.
    ContactLost,
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Fault::NonFiniteMeasurement => write!(f, "non-finite measurement"),
            Fault::NonFiniteCommand => write!(f, "non-finite command"),
            Fault::StaleMeasurement => write!(f, "stale measurement (watchdog)"),
            Fault::Force { axis } => write!(f, "contact force limit on axis {axis}"),
            Fault::ForceNorm => write!(f, "contact force norm limit"),
            Fault::ForceRate { axis, rate, limit } => write!(
                f,
                "force rate limit on axis {axis}: {rate:.0} N/s > {limit:.0} N/s"
            ),
            Fault::Workspace { axis } => write!(f, "workspace limit on axis {axis}"),
            Fault::JointPosition { joint } => write!(f, "joint {joint} position limit"),
            Fault::JointVelocity { joint } => write!(f, "joint {joint} velocity limit"),
            Fault::Torque { joint } => write!(f, "joint {joint} torque limit"),
            Fault::CommandStep { joint } => write!(f, "joint {joint} command step limit"),
            Fault::ContactLost => write!(f, "contact lost"),
        }
    }
}

/// What the loop does once a fault is latched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reaction<T: Real, const N: usize> {
    /// Hold the task position of the moment of the fault: a task-space
    /// spring (`stiffness`, N/m) and damper (`damping`, N·s/m).
    Hold {
        /// N/m.
        stiffness: T,
        /// N·s/m.
        damping: T,
    },
    /// Move along `direction` (unit, task space; e.g. minus the contact
    /// normal) by `distance` (m) at `speed` (m/s), then hold.
    Retract {
        /// Unit direction.
        direction: SVector<T, N>,
        /// m.
        distance: T,
        /// m/s.
        speed: T,
        /// N/m.
        stiffness: T,
        /// N·s/m.
        damping: T,
    },
    /// Joint damping (`damping`, N·m·s/rad) with gravity compensation.
    DampedStop {
        /// N·m·s/rad.
        damping: T,
    },
}

/// Limits; infinity disables a limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits<T: Real, const N: usize> {
    /// `|f_i|` per task axis, N.
    pub force: SVector<T, N>,
    /// `‖f‖`, N.
    pub force_norm: T,
    /// `‖Δf‖/Δt`, N/s.
    pub force_rate: T,
    /// Workspace box, lower corner (task space, m).
    pub workspace_min: SVector<T, N>,
    /// Workspace box, upper corner (m).
    pub workspace_max: SVector<T, N>,
    /// Joint position lower limits, rad.
    pub joint_min: SVector<T, N>,
    /// Joint position upper limits, rad.
    pub joint_max: SVector<T, N>,
    /// `|q̇_i|`, rad/s.
    pub joint_velocity: SVector<T, N>,
    /// `|τ_i|`, N·m.
    pub torque: SVector<T, N>,
    /// `|q_cmd(k) − q_cmd(k−1)|` of position commands, rad.
    pub command_step: SVector<T, N>,
    /// Watchdog: largest `now − measurement.time`, s.
    pub measurement_timeout: T,
    /// Contact loss: below this normal force (N) there is no contact…
    pub contact_force: T,
    /// …and a loss lasting this long (s) trips; infinity disables.
    pub contact_loss_time: T,
}

impl<T: Real, const N: usize> Limits<T, N> {
    /// Every limit disabled (infinite) but the NaN guard.
    pub fn none() -> Self {
        let inf = T::max_value().unwrap_or_else(T::one);
        let v = SVector::repeat(inf);
        Self {
            force: v,
            force_norm: inf,
            force_rate: inf,
            workspace_min: -v,
            workspace_max: v,
            joint_min: -v,
            joint_max: v,
            joint_velocity: v,
            torque: v,
            command_step: v,
            measurement_timeout: inf,
            contact_force: T::zero(),
            contact_loss_time: inf,
        }
    }
}

/// The supervisor's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervisor<T: Real, const N: usize> {
    limits: Limits<T, N>,
    reaction: Reaction<T, N>,
    normal_axis: usize,
    weights: SVector<T, N>,
}

/// The supervisor's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisorState<T: Real, const N: usize> {
    latched: Option<(Fault, T)>,
    anchor: SVector<T, N>,
    last_q: SVector<T, N>,
    have_q: bool,
    last_force: Option<(T, SVector<T, N>)>,
    last_position_command: Option<SVector<T, N>>,
    contact_made: bool,
    no_contact_since: Option<T>,
}

impl<T: Real, const N: usize> Default for SupervisorState<T, N> {
    fn default() -> Self {
        Self {
            latched: None,
            anchor: SVector::zeros(),
            last_q: SVector::zeros(),
            have_q: false,
            last_force: None,
            last_position_command: None,
            contact_made: false,
            no_contact_since: None,
        }
    }
}

impl<T: Real, const N: usize> SupervisorState<T, N> {
    /// The latched fault and the time it latched, if any.
    pub fn latched(&self) -> Option<(Fault, T)> {
        self.latched
    }
}

fn finite_vec<T: Real, const N: usize>(v: &SVector<T, N>) -> bool {
    v.iter().all(|x| is_finite(*x))
}

impl<T: Real, const N: usize> Supervisor<T, N> {
    /// Limits must not be negative or NaN (infinity disables one);
    /// `normal_axis < N` is the task axis of the contact normal (for the
    /// contact-loss check); reaction gains `>= 0`, retract speed `> 0`.
    pub fn new(
        limits: Limits<T, N>,
        reaction: Reaction<T, N>,
        normal_axis: usize,
    ) -> Result<Self, ParamError> {
        let nn = |v: T, n: &'static str| -> Result<(), ParamError> {
            if v >= T::zero() {
                Ok(())
            } else {
                Err(ParamError::negative(n))
            }
        };
        for i in 0..N {
            nn(limits.force.at(i), "force")?;
            nn(limits.joint_velocity.at(i), "joint_velocity")?;
            nn(limits.torque.at(i), "torque")?;
            nn(limits.command_step.at(i), "command_step")?;
            if !(limits.workspace_min.at(i) <= limits.workspace_max.at(i)) {
                return Err(ParamError::out_of_range("workspace"));
            }
            if !(limits.joint_min.at(i) <= limits.joint_max.at(i)) {
                return Err(ParamError::out_of_range("joint_position"));
            }
        }
        nn(limits.force_norm, "force_norm")?;
        nn(limits.force_rate, "force_rate")?;
        nn(limits.measurement_timeout, "measurement_timeout")?;
        nn(limits.contact_force, "contact_force")?;
        nn(limits.contact_loss_time, "contact_loss_time")?;
        if normal_axis >= N {
            return Err(ParamError::out_of_range("normal_axis"));
        }
        match reaction {
            Reaction::Hold { stiffness, damping } => {
                check::non_negative(stiffness, "stiffness")?;
                check::non_negative(damping, "damping")?;
            }
            Reaction::Retract {
                direction,
                distance,
                speed,
                stiffness,
                damping,
            } => {
                if !finite_vec(&direction) {
                    return Err(ParamError::not_finite("direction"));
                }
                check::non_negative(distance, "distance")?;
                check::positive(speed, "speed")?;
                check::non_negative(stiffness, "stiffness")?;
                check::non_negative(damping, "damping")?;
            }
            Reaction::DampedStop { damping } => {
                check::non_negative(damping, "damping")?;
            }
        }
        Ok(Self {
            limits,
            reaction,
            normal_axis,
            weights: SVector::repeat(T::one()),
        })
    }

    /// Per-task-axis factors on the `hold`/`retract` spring's stiffness and
    /// damping (default 1): a 6-D chain task scales its rotational axes so
    /// the gains (N/m, N·s/m) act at a lever arm (e.g. `(0.05 m)²`).
    /// Error: `ParamError::negative("weights")`.
    pub fn with_reaction_weights(mut self, weights: SVector<T, N>) -> Result<Self, ParamError> {
        if !weights.iter().all(|w| *w >= T::zero() && is_finite(*w)) {
            return Err(ParamError::negative("weights"));
        }
        self.weights = weights;
        Ok(self)
    }

    /// The reaction's joint damping matrix's diagonal at `q`, N·m·s/rad:
    /// `Jᵀ·W·J·d` for `hold`/`retract`, `d` for `damped_stop`. With the
    /// torque held over a control period `dt`, joint `i` is stable only if
    /// `dt·d_i/M_ii` stays below about 1 (see [`reaction`](Self::reaction)).
    pub fn reaction_damping<M: Manipulator<T, N>>(
        &self,
        model: &M,
        q: &SVector<T, N>,
    ) -> SVector<T, N> {
        let d = match self.reaction {
            Reaction::Hold { damping, .. } | Reaction::Retract { damping, .. } => damping,
            Reaction::DampedStop { damping } => return SVector::repeat(damping),
        };
        let j = model.jacobian(q);
        SVector::from_fn(|i, _| {
            let mut s = T::zero();
            for k in 0..N {
                s += self.weights.at(k) * j.at2(k, i) * j.at2(k, i);
            }
            s * d
        })
    }

    /// The limits.
    pub fn limits(&self) -> &Limits<T, N> {
        &self.limits
    }

    /// Checks a measurement taken for control time `now`, with the tool at
    /// task position `x` and the contact force `f` in task coordinates
    /// (the model's [`task_force`](Manipulator::task_force) of the
    /// measured wrench); `force_required` when the reference asks for
    /// contact. Returns the fault it latches, if one trips now.
    pub fn check_measurement(
        &self,
        s: &mut SupervisorState<T, N>,
        now: T,
        meas: &Measurement<T, N>,
        x: &SVector<T, N>,
        f: &SVector<T, N>,
        force_required: bool,
    ) -> Option<Fault> {
        if s.latched.is_some() {
            return None;
        }
        let l = &self.limits;
        let fault = (|| {
            if !(meas.is_finite() && finite_vec(f) && finite_vec(x)) {
                return Some(Fault::NonFiniteMeasurement);
            }
            s.last_q = meas.q;
            s.have_q = true;
            if now - meas.time > l.measurement_timeout {
                return Some(Fault::StaleMeasurement);
            }
            for i in 0..N {
                if f.at(i).abs() > l.force.at(i) {
                    return Some(Fault::Force { axis: i });
                }
            }
            if f.norm() > l.force_norm {
                return Some(Fault::ForceNorm);
            }
            if let Some((t0, f0)) = s.last_force {
                let dt = meas.time - t0;
                let change = f - f0;
                if dt > T::zero() && change.norm() > l.force_rate * dt {
                    let axis = change.iamax();
                    return Some(Fault::ForceRate {
                        axis,
                        rate: crate::real::to_f64(change.norm() / dt),
                        limit: crate::real::to_f64(l.force_rate),
                    });
                }
            }
            if s.last_force.is_none_or(|(t0, _)| meas.time > t0) {
                s.last_force = Some((meas.time, *f));
            }
            for i in 0..N {
                if !(x.at(i) >= l.workspace_min.at(i) && x.at(i) <= l.workspace_max.at(i)) {
                    return Some(Fault::Workspace { axis: i });
                }
                if !(meas.q.at(i) >= l.joint_min.at(i) && meas.q.at(i) <= l.joint_max.at(i)) {
                    return Some(Fault::JointPosition { joint: i });
                }
                if meas.qd.at(i).abs() > l.joint_velocity.at(i) {
                    return Some(Fault::JointVelocity { joint: i });
                }
            }
            // contact loss: only after contact was made, only while force is required
            let f_n = f.at(self.normal_axis);
            if f_n > l.contact_force {
                s.contact_made = true;
                s.no_contact_since = None;
            } else if s.contact_made && force_required {
                let since = *s.no_contact_since.get_or_insert(now);
                if now - since >= l.contact_loss_time {
                    return Some(Fault::ContactLost);
                }
            } else {
                s.no_contact_since = None;
            }
            None
        })();
        if let Some(f) = fault {
            self.latch(s, f, now, x);
        }
        fault
    }

    /// Checks a command before it is applied. Returns the fault it latches.
    pub fn check_command(
        &self,
        s: &mut SupervisorState<T, N>,
        now: T,
        cmd: &Command<T, N>,
        x: &SVector<T, N>,
    ) -> Option<Fault> {
        if s.latched.is_some() {
            return None;
        }
        let l = &self.limits;
        let fault = match cmd {
            Command::Torque(tau) => {
                if !finite_vec(tau) {
                    Some(Fault::NonFiniteCommand)
                } else {
                    (0..N)
                        .find(|&i| tau.at(i).abs() > l.torque.at(i))
                        .map(|joint| Fault::Torque { joint })
                }
            }
            Command::Position(q) => {
                if !finite_vec(q) {
                    Some(Fault::NonFiniteCommand)
                } else {
                    let step = s.last_position_command.and_then(|prev| {
                        (0..N)
                            .find(|&i| (q.at(i) - prev.at(i)).abs() > l.command_step.at(i))
                            .map(|joint| Fault::CommandStep { joint })
                    });
                    if step.is_none() {
                        s.last_position_command = Some(*q);
                    }
                    step
                }
            }
        };
        if let Some(f) = fault {
            self.latch(s, f, now, x);
        }
        fault
    }

    /// Latches `fault` at `now` with the tool at `x` (the anchor of the reaction).
    pub fn latch(&self, s: &mut SupervisorState<T, N>, fault: Fault, now: T, x: &SVector<T, N>) {
        if s.latched.is_none() {
            s.latched = Some((fault, now));
            s.anchor = if finite_vec(x) { *x } else { s.anchor };
        }
    }

    /// Clears a latched fault (the explicit reset); the history of contact
    /// and force is forgotten too.
    pub fn reset(&self, s: &mut SupervisorState<T, N>) {
        *s = SupervisorState {
            last_q: s.last_q,
            have_q: s.have_q,
            ..SupervisorState::default()
        };
    }

    /// The reaction's command at `now` for a torque-interface robot. Uses
    /// the last finite joint positions if the measurement is not finite.
    pub fn reaction<M: Manipulator<T, N>>(
        &self,
        s: &SupervisorState<T, N>,
        model: &M,
        meas: &Measurement<T, N>,
        now: T,
    ) -> Command<T, N> {
        if let Some(q) = s.last_position_command {
            // position interface: hold the last safe set-point
            return Command::Position(q);
        }
        let ok = finite_vec(&meas.q) && finite_vec(&meas.qd);
        let (q, qd) = if ok {
            (meas.q, meas.qd)
        } else if s.have_q {
            (s.last_q, SVector::zeros())
        } else {
            return Command::Torque(SVector::zeros());
        };
        let g = model.gravity(&q);
        let t0 = s.latched.map_or(now, |(_, t)| t);
        let spring = |target: SVector<T, N>, k: T, d: T| -> SVector<T, N> {
            let j = model.jacobian(&q);
            let x = model.position(&q);
            let xd = j * qd;
            let f = ((target - x) * k - xd * d).component_mul(&self.weights);
            g + j.transpose() * f
        };
        let tau = match self.reaction {
            Reaction::Hold { stiffness, damping } => spring(s.anchor, stiffness, damping),
            Reaction::Retract {
                direction,
                distance,
                speed,
                stiffness,
                damping,
            } => {
                let travelled = (speed * (now - t0).max(T::zero())).min(distance);
                spring(s.anchor + direction * travelled, stiffness, damping)
            }
            Reaction::DampedStop { damping } => g - qd * damping,
        };
        if finite_vec(&tau) {
            Command::Torque(tau)
        } else {
            Command::Torque(g)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Planar2Link;
    use crate::plant::Wrench;
    use nalgebra::{Vector2, Vector3};

    fn meas(t: f64, f: Vector2<f64>) -> Measurement<f64, 2> {
        Measurement {
            time: t,
            q: Vector2::new(-0.5, 1.0),
            qd: Vector2::zeros(),
            wrench: Wrench::from_force(Vector3::new(f.x, f.y, 0.0)),
        }
    }

    /// `check_measurement` with the task force of the planar arm: the
    /// wrench's `f_x`, `f_y`.
    fn check(
        s: &Supervisor<f64, 2>,
        st: &mut SupervisorState<f64, 2>,
        now: f64,
        m: &Measurement<f64, 2>,
        x: &Vector2<f64>,
        required: bool,
    ) -> Option<Fault> {
        let f = Vector2::new(m.wrench.force.x, m.wrench.force.y);
        s.check_measurement(st, now, m, x, &f, required)
    }

    fn sup(l: Limits<f64, 2>) -> Supervisor<f64, 2> {
        Supervisor::new(
            l,
            Reaction::Hold {
                stiffness: 1000.0,
                damping: 100.0,
            },
            0,
        )
        .unwrap()
    }

    #[test]
    fn each_limit_just_inside_and_just_outside() {
        let x = Vector2::new(0.5, -0.3);
        // force per axis
        let mut l = Limits::none();
        l.force = Vector2::new(20.0, 5.0);
        let s = sup(l);
        let mut st = SupervisorState::default();
        assert_eq!(
            check(
                &s,
                &mut st,
                0.0,
                &meas(0.0, Vector2::new(19.999, 4.999)),
                &x,
                true
            ),
            None
        );
        assert_eq!(
            check(
                &s,
                &mut st,
                0.001,
                &meas(0.001, Vector2::new(20.001, 0.0)),
                &x,
                true
            ),
            Some(Fault::Force { axis: 0 })
        );
        // norm
        let mut l = Limits::none();
        l.force_norm = 5.0;
        let s = sup(l);
        let mut st = SupervisorState::default();
        assert_eq!(
            check(
                &s,
                &mut st,
                0.0,
                &meas(0.0, Vector2::new(3.0, 3.99)),
                &x,
                true
            ),
            None
        );
        assert_eq!(
            check(
                &s,
                &mut st,
                0.0,
                &meas(0.0, Vector2::new(3.0, 4.01)),
                &x,
                true
            ),
            Some(Fault::ForceNorm)
        );
        // rate: 1000 N/s at 1 ms = 1 N per sample
        let mut l = Limits::none();
        l.force_rate = 1000.0;
        let s = sup(l);
        let mut st = SupervisorState::default();
        assert_eq!(
            check(
                &s,
                &mut st,
                0.0,
                &meas(0.0, Vector2::new(1.0, 0.0)),
                &x,
                true
            ),
            None
        );
        assert_eq!(
            check(
                &s,
                &mut st,
                0.001,
                &meas(0.001, Vector2::new(1.99, 0.0)),
                &x,
                true
            ),
            None
        );
        // 1.01 N in 1 ms on axis 0 (after the 1.99 N sample was kept)
        match check(
            &s,
            &mut st,
            0.002,
            &meas(0.002, Vector2::new(3.0, 0.0)),
            &x,
            true,
        ) {
            Some(Fault::ForceRate { axis, rate, limit }) => {
                assert_eq!((axis, limit), (0, 1000.0));
                assert!((rate - 1010.0).abs() < 1e-6, "{rate}");
            }
            other => panic!("{other:?}"),
        }
        // workspace
        let mut l = Limits::none();
        l.workspace_min = Vector2::new(0.0, -1.0);
        l.workspace_max = Vector2::new(0.5001, 1.0);
        let s = sup(l);
        let mut st = SupervisorState::default();
        assert_eq!(
            check(&s, &mut st, 0.0, &meas(0.0, Vector2::zeros()), &x, true),
            None
        );
        let out = Vector2::new(0.5002, 0.0);
        assert_eq!(
            check(&s, &mut st, 0.0, &meas(0.0, Vector2::zeros()), &out, true),
            Some(Fault::Workspace { axis: 0 })
        );
        // joint position and velocity
        let mut l = Limits::none();
        l.joint_min = Vector2::new(-0.6, -3.0);
        l.joint_max = Vector2::new(0.0, 1.0001);
        l.joint_velocity = Vector2::new(2.0, 2.0);
        let s = sup(l);
        let mut st = SupervisorState::default();
        let mut m = meas(0.0, Vector2::zeros());
        m.qd = Vector2::new(1.999, -1.999);
        assert_eq!(check(&s, &mut st, 0.0, &m, &x, true), None);
        m.qd = Vector2::new(0.0, -2.001);
        assert_eq!(
            check(&s, &mut st, 0.0, &m, &x, true),
            Some(Fault::JointVelocity { joint: 1 })
        );
        let mut st = SupervisorState::default();
        let mut m = meas(0.0, Vector2::zeros());
        m.q = Vector2::new(-0.5, 1.0002);
        assert_eq!(
            check(&s, &mut st, 0.0, &m, &x, true),
            Some(Fault::JointPosition { joint: 1 })
        );
        // watchdog
        let mut l = Limits::none();
        l.measurement_timeout = 0.003;
        let s = sup(l);
        let mut st = SupervisorState::default();
        assert_eq!(
            check(&s, &mut st, 0.0029, &meas(0.0, Vector2::zeros()), &x, true),
            None
        );
        assert_eq!(
            check(&s, &mut st, 0.0031, &meas(0.0, Vector2::zeros()), &x, true),
            Some(Fault::StaleMeasurement)
        );
        // torque and command step
        let mut l = Limits::none();
        l.torque = Vector2::new(10.0, 10.0);
        l.command_step = Vector2::new(0.01, 0.01);
        let s = sup(l);
        let mut st = SupervisorState::default();
        assert_eq!(
            s.check_command(
                &mut st,
                0.0,
                &Command::Torque(Vector2::new(9.99, -9.99)),
                &x
            ),
            None
        );
        assert_eq!(
            s.check_command(
                &mut st,
                0.0,
                &Command::Torque(Vector2::new(0.0, -10.01)),
                &x
            ),
            Some(Fault::Torque { joint: 1 })
        );
        let mut st = SupervisorState::default();
        assert_eq!(
            s.check_command(&mut st, 0.0, &Command::Position(Vector2::new(0.0, 0.0)), &x),
            None
        );
        assert_eq!(
            s.check_command(
                &mut st,
                0.0,
                &Command::Position(Vector2::new(0.0099, 0.0)),
                &x
            ),
            None
        );
        assert_eq!(
            s.check_command(
                &mut st,
                0.0,
                &Command::Position(Vector2::new(0.0099, 0.0101)),
                &x
            ),
            Some(Fault::CommandStep { joint: 1 })
        );
    }

    #[test]
    fn nan_guard_contact_loss_latch_and_reset() {
        let x = Vector2::new(0.5, -0.3);
        let mut l = Limits::none();
        l.contact_force = 0.5;
        l.contact_loss_time = 0.0105;
        let s = sup(l);
        let mut st = SupervisorState::default();
        // no contact yet: no loss
        for k in 0..20 {
            let t = k as f64 * 1e-3;
            assert_eq!(
                check(&s, &mut st, t, &meas(t, Vector2::zeros()), &x, true),
                None
            );
        }
        assert_eq!(
            check(
                &s,
                &mut st,
                0.02,
                &meas(0.02, Vector2::new(5.0, 0.0)),
                &x,
                true
            ),
            None
        );
        let mut tripped = None;
        for k in 21..40 {
            let t = k as f64 * 1e-3;
            if let Some(f) = check(&s, &mut st, t, &meas(t, Vector2::zeros()), &x, true) {
                tripped = Some((f, t));
                break;
            }
        }
        let (f, t) = tripped.unwrap();
        assert_eq!(f, Fault::ContactLost);
        // no contact from 0.021 s; 10.5 ms later is the first sample at 0.032 s
        assert!((t - 0.032).abs() < 1e-9, "{t}");
        assert_eq!(st.latched().map(|l| l.0), Some(Fault::ContactLost));
        // latched: further checks report nothing new, reset clears
        assert_eq!(
            check(
                &s,
                &mut st,
                0.05,
                &meas(0.05, Vector2::new(f64::NAN, 0.0)),
                &x,
                true
            ),
            None
        );
        s.reset(&mut st);
        assert!(st.latched().is_none());
        assert_eq!(
            check(
                &s,
                &mut st,
                0.05,
                &meas(0.05, Vector2::new(f64::NAN, 0.0)),
                &x,
                true
            ),
            Some(Fault::NonFiniteMeasurement)
        );
        let mut st = SupervisorState::default();
        assert_eq!(
            s.check_command(
                &mut st,
                0.0,
                &Command::Torque(Vector2::new(f64::INFINITY, 0.0)),
                &x
            ),
            Some(Fault::NonFiniteCommand)
        );
    }

    #[test]
    fn reactions_are_finite_and_retract_moves_away() {
        let arm = Planar2Link::<f64>::puma_560_links_2_3();
        let q = arm
            .inverse_kinematics(&Vector2::new(0.5, -0.3), true)
            .unwrap();
        let m = Measurement {
            time: 0.0,
            q,
            qd: Vector2::zeros(),
            wrench: Wrench::zero(),
        };
        let x = arm.position(&q);
        let s = Supervisor::new(
            Limits::none(),
            Reaction::Retract {
                direction: Vector2::new(-1.0, 0.0),
                distance: 0.02,
                speed: 0.1,
                stiffness: 2000.0,
                damping: 200.0,
            },
            0,
        )
        .unwrap();
        let mut st = SupervisorState::default();
        s.latch(&mut st, Fault::ForceNorm, 0.0, &x);
        // at the latch the reaction only compensates gravity
        let Command::Torque(t0) = s.reaction(&st, &arm, &m, 0.0) else {
            panic!()
        };
        assert!((t0 - arm.gravity(&q)).norm() < 1e-9);
        // later it pulls along −x: J⁻ᵀ(τ − g) has a negative x component
        let Command::Torque(t1) = s.reaction(&st, &arm, &m, 1.0) else {
            panic!()
        };
        let f = arm
            .jacobian(&q)
            .transpose()
            .lu()
            .solve(&(t1 - arm.gravity(&q)))
            .unwrap();
        assert!((f[0] + 2000.0 * 0.02).abs() < 1e-6, "{f}");
        // NaN measurement: gravity at the last finite pose, never NaN
        let mut bad = m;
        bad.q[0] = f64::NAN;
        let Command::Torque(t2) = s.reaction(&st, &arm, &bad, 1.0) else {
            panic!()
        };
        assert!(t2.iter().all(|v| v.is_finite()));
    }
}
