//! The joint position loop of a position-interface robot: what an industrial
//! controller does between the set-points it receives and its motors.
//!
//! A commanded joint position is not jumped to: the loop's own set-point
//! moves towards it at no more than `max_velocity` (the interpolation an
//! industrial interface applies), and a joint PD with gravity compensation
//! tracks that set-point:
//!
//! ```text
//! q_s ← q_s + clamp(q_c − q_s, ±v_max·h)          each integration step h
//! τ   = K_p·(q_s − q) − K_d·q̇ + g(q)
//! ```
//!
//! With [`PositionServo::with_limits`] the set-point also has an
//! acceleration limit (it speeds up and brakes at `a_max`, arriving at rest)
//! and the loop its own rate: the set-point and the torque are updated every
//! `period` seconds and the torque held in between, as a digital joint
//! controller does.
//!
//! With [`PositionServo::with_velocity_mode`] the robot is driven in
//! velocity mode, as [RobustAdaptiveImpedance]'s KUKA servos are (a PI on
//! the tachometer velocity, fed desired velocities): each new set-point
//! `q_c(k)` is taken as the joint velocity `q̇_c = (q_c(k) − q_s)/T_c` held
//! over the controller's period `T_c`, the set-point integrates it and the
//! loop damps the error to it. The loop is then
//! `τ = K_d·(q̇_c − q̇) + K_p·∫(q̇_c − q̇) + g(q)`: a PI velocity loop
//! (`K_v = K_d`, `K_i = K_p`) on the commanded joint velocities.
//!
//! The gains are per joint. [`PositionServo::with_bandwidth`] sizes them
//! from the joint inertia the loop sees (`K_p = M_ii·ω²`, `K_d = 2ζ·M_ii·ω`,
//! `ω = 2π·bandwidth`), which is how a servo designer would pick them.

use forcectl_core::plant::Command;
use nalgebra::SVector;

/// Gains and limits of the position loop; `N` joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionServo<const N: usize> {
    /// Proportional gains `K_p`, N·m/rad (N/m for prismatic joints).
    pub kp: SVector<f64, N>,
    /// Damping gains `K_d`, N·m·s/rad.
    pub kd: SVector<f64, N>,
    /// Largest speed of the internal set-point, rad/s (`+∞`: none).
    pub max_velocity: SVector<f64, N>,
    /// Largest acceleration of the internal set-point, rad/s² (`+∞`: none).
    pub max_acceleration: SVector<f64, N>,
    /// The loop's period, s (0: every integration step).
    pub period: f64,
    /// Damp the error to the set-point's velocity, `K_d·(q̇_s − q̇)`, not
    /// `−K_d·q̇`: velocity feed-forward, no lag on a ramp (default off).
    pub velocity_feedforward: bool,
    /// Velocity mode: the period `T_c` (s) over which each new set-point
    /// is reached at constant speed (0: off; see the module doc).
    pub velocity_mode: f64,
}

/// A gain or limit of the servo is not valid.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("servo `{field}` of joint {joint} must be a number >= 0 (speeds and accelerations > 0), got {value}")]
pub struct ServoError {
    /// `kp`, `kd`, `max_velocity`, `max_acceleration` or `period`.
    pub field: &'static str,
    /// The joint, from 0.
    pub joint: usize,
    /// The value.
    pub value: f64,
}

impl<const N: usize> PositionServo<N> {
    /// A servo from gains and limits: `kp`, `kd` finite and `>= 0`,
    /// `max_velocity > 0` (infinity allowed).
    pub fn new(
        kp: SVector<f64, N>,
        kd: SVector<f64, N>,
        max_velocity: SVector<f64, N>,
    ) -> Result<Self, ServoError> {
        for j in 0..N {
            for (field, v, ok) in [
                ("kp", kp[j], kp[j].is_finite() && kp[j] >= 0.0),
                ("kd", kd[j], kd[j].is_finite() && kd[j] >= 0.0),
                ("max_velocity", max_velocity[j], max_velocity[j] > 0.0),
            ] {
                if !ok {
                    return Err(ServoError {
                        field,
                        joint: j,
                        value: v,
                    });
                }
            }
        }
        Ok(Self {
            kp,
            kd,
            max_velocity,
            max_acceleration: SVector::repeat(f64::INFINITY),
            period: 0.0,
            velocity_feedforward: false,
            velocity_mode: 0.0,
        })
    }

    /// The same loop with an acceleration limit per joint
    /// (`max_acceleration > 0`, infinity allowed) and its own `period`
    /// (s, `>= 0`; 0: every integration step).
    pub fn with_limits(
        mut self,
        max_acceleration: SVector<f64, N>,
        period: f64,
    ) -> Result<Self, ServoError> {
        for j in 0..N {
            if !(max_acceleration[j] > 0.0) {
                return Err(ServoError {
                    field: "max_acceleration",
                    joint: j,
                    value: max_acceleration[j],
                });
            }
        }
        if !(period.is_finite() && period >= 0.0) {
            return Err(ServoError {
                field: "period",
                joint: 0,
                value: period,
            });
        }
        self.max_acceleration = max_acceleration;
        self.period = period;
        Ok(self)
    }

    /// The same loop with velocity feed-forward on or off.
    pub fn with_velocity_feedforward(mut self, on: bool) -> Self {
        self.velocity_feedforward = on;
        self
    }

    /// The same loop in velocity mode for a controller of period
    /// `command_period` (s, `> 0`): each set-point is a joint velocity
    /// `(q_c − q_s)/T_c` held over the period (at most `max_velocity`),
    /// with velocity feed-forward (a PI loop on velocity).
    pub fn with_velocity_mode(mut self, command_period: f64) -> Result<Self, ServoError> {
        if !(command_period.is_finite() && command_period > 0.0) {
            return Err(ServoError {
                field: "velocity_mode",
                joint: 0,
                value: command_period,
            });
        }
        self.velocity_mode = command_period;
        self.velocity_feedforward = true;
        Ok(self)
    }

    /// Gains for a `bandwidth` (Hz) and damping ratio `zeta` on joints of
    /// inertia `inertia` (the diagonal of `M(q)` at the start, kg·m²).
    pub fn with_bandwidth(
        inertia: &SVector<f64, N>,
        bandwidth: f64,
        zeta: f64,
        max_velocity: SVector<f64, N>,
    ) -> Result<Self, ServoError> {
        let w = 2.0 * std::f64::consts::PI * bandwidth;
        Self::new(
            inertia.map(|m| m * w * w),
            inertia.map(|m| 2.0 * zeta * m * w),
            max_velocity,
        )
    }

    /// No gains: holds nothing (a robot without a position interface).
    pub fn none() -> Self {
        Self {
            kp: SVector::zeros(),
            kd: SVector::zeros(),
            max_velocity: SVector::repeat(f64::INFINITY),
            max_acceleration: SVector::repeat(f64::INFINITY),
            period: 0.0,
            velocity_feedforward: false,
            velocity_mode: 0.0,
        }
    }

    /// [`track`](Self::track) with the acceleration limit: the set-point's
    /// speed `velocity` moves towards the fastest speed from which it can
    /// still stop at the target (`sqrt(2·a_max·|q_c − q_s|)`, at most
    /// `v_max`) by at most `a_max·h`; a set-point that would pass the target
    /// stops on it.
    pub fn track_limited(
        &self,
        setpoint: &mut SVector<f64, N>,
        velocity: &mut SVector<f64, N>,
        target: &SVector<f64, N>,
        h: f64,
    ) {
        for j in 0..N {
            let a = self.max_acceleration[j];
            if a == f64::INFINITY {
                // as `track`
                let step = self.max_velocity[j] * h;
                let d = target[j] - setpoint[j];
                let mv = if d.abs() <= step { d } else { step.copysign(d) };
                setpoint[j] += mv;
                velocity[j] = if h > 0.0 { mv / h } else { 0.0 };
                continue;
            }
            let d = target[j] - setpoint[j];
            let v_stop = (2.0 * a * d.abs()).sqrt().min(self.max_velocity[j]);
            let wanted = v_stop.copysign(d);
            let dv = (wanted - velocity[j]).clamp(-a * h, a * h);
            velocity[j] += dv;
            let step = velocity[j] * h;
            if d != 0.0 && step.signum() == d.signum() && step.abs() >= d.abs() {
                setpoint[j] = target[j];
                velocity[j] = 0.0;
            } else {
                setpoint[j] += step;
            }
        }
    }

    /// Moves the internal set-point `setpoint` towards the commanded
    /// `target` over `h` seconds, at most `max_velocity·h` per joint.
    pub fn track(&self, setpoint: &mut SVector<f64, N>, target: &SVector<f64, N>, h: f64) {
        for j in 0..N {
            let step = self.max_velocity[j] * h;
            let d = target[j] - setpoint[j];
            setpoint[j] += if d.abs() <= step { d } else { step.copysign(d) };
        }
    }

    /// The joint torque that tracks `setpoint` from `(q, q̇)`, with the
    /// gravity torque `gravity` added.
    pub fn torque(
        &self,
        setpoint: &SVector<f64, N>,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        gravity: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        SVector::from_fn(|j, _| self.kp[j] * (setpoint[j] - q[j]) - self.kd[j] * qd[j] + gravity[j])
    }
}

/// A robot's joint drive: the command it was given and, for position
/// commands, its position loop with the moving set-point. What both
/// simulated worlds integrate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive<const N: usize> {
    /// The position loop.
    pub servo: PositionServo<N>,
    command: Command<f64, N>,
    setpoint: SVector<f64, N>,
    velocity: SVector<f64, N>,
    /// Time to the loop's next update, s (loops with a period).
    until_tick: f64,
    held: SVector<f64, N>,
}

impl<const N: usize> Drive<N> {
    /// A drive at rest at `q0`, commanded zero torque.
    pub fn new(servo: PositionServo<N>, q0: SVector<f64, N>) -> Self {
        Self {
            servo,
            command: Command::Torque(SVector::zeros()),
            setpoint: q0,
            velocity: SVector::zeros(),
            until_tick: 0.0,
            held: SVector::zeros(),
        }
    }

    /// The command held until the next one.
    pub fn command(&self) -> &Command<f64, N> {
        &self.command
    }

    /// Takes a new command (in velocity mode, a position command sets the
    /// joint velocity that reaches it over the command period).
    pub fn apply(&mut self, command: &Command<f64, N>) {
        self.command = *command;
        if let (Command::Position(target), true) = (command, self.servo.velocity_mode > 0.0) {
            let tc = self.servo.velocity_mode;
            for j in 0..N {
                let v = (target[j] - self.setpoint[j]) / tc;
                let vmax = self.servo.max_velocity[j];
                self.velocity[j] = v.clamp(-vmax, vmax);
            }
        }
    }

    /// The joint torque over the next `h` seconds from `(q, q̇)`: a torque
    /// command as it is; a position command through the loop, its set-point
    /// first moved on by `h` (`gravity` gives `g(q)` for its compensation).
    pub fn torque(
        &mut self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        gravity: impl FnOnce(&SVector<f64, N>) -> SVector<f64, N>,
        h: f64,
    ) -> SVector<f64, N> {
        match self.command {
            Command::Torque(t) => t,
            Command::Position(target) if self.servo.velocity_mode > 0.0 => {
                // velocity mode: the set-point integrates the commanded velocity
                for j in 0..N {
                    let d = target[j] - self.setpoint[j];
                    let step = self.velocity[j] * h;
                    if d == 0.0 || (step.signum() == d.signum() && step.abs() >= d.abs()) {
                        self.setpoint[j] = target[j];
                        self.velocity[j] = 0.0;
                    } else {
                        self.setpoint[j] += step;
                    }
                }
                self.servo_torque(q, qd, gravity)
            }
            Command::Position(target) if self.servo.period > 0.0 => {
                // a digital loop: update at its ticks, hold the torque between
                if self.until_tick <= 1e-12 {
                    let p = self.servo.period;
                    self.servo
                        .track_limited(&mut self.setpoint, &mut self.velocity, &target, p);
                    self.held = self.servo_torque(q, qd, gravity);
                    self.until_tick += p;
                }
                self.until_tick -= h;
                self.held
            }
            Command::Position(target) => {
                self.servo
                    .track_limited(&mut self.setpoint, &mut self.velocity, &target, h);
                self.servo_torque(q, qd, gravity)
            }
        }
    }

    fn servo_torque(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        gravity: impl FnOnce(&SVector<f64, N>) -> SVector<f64, N>,
    ) -> SVector<f64, N> {
        let tau = self.servo.torque(&self.setpoint, q, qd, &gravity(q));
        if self.servo.velocity_feedforward {
            tau + self.servo.kd.component_mul(&self.velocity)
        } else {
            tau
        }
    }

    /// After a step under a torque command the set-point follows the
    /// joints, so that a later position command starts where the robot is.
    pub fn settle(&mut self, q: &SVector<f64, N>) {
        if let Command::Torque(_) = self.command {
            self.setpoint = *q;
            self.velocity = SVector::zeros();
            self.until_tick = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn the_acceleration_limit_and_the_loop_rate() {
        let s = PositionServo::new(
            Vector2::new(100.0, 100.0),
            Vector2::new(10.0, 10.0),
            Vector2::new(1.0, 1.0),
        )
        .unwrap()
        .with_limits(Vector2::new(2.0, f64::INFINITY), 0.01)
        .unwrap();
        let (mut sp, mut v) = (Vector2::zeros(), Vector2::zeros());
        s.track_limited(&mut sp, &mut v, &Vector2::new(1.0, 1.0), 0.01);
        // joint 0 speeds up by a·h = 0.02 rad/s, joint 1 jumps to v_max
        assert!((v[0] - 0.02).abs() < 1e-15 && (sp[0] - 2e-4).abs() < 1e-15);
        assert!((sp[1] - 0.01).abs() < 1e-15);
        // it arrives at rest, never faster than v_max, never past the target
        let mut vmax: f64 = 0.0;
        for _ in 0..400 {
            s.track_limited(&mut sp, &mut v, &Vector2::new(1.0, 1.0), 0.01);
            vmax = vmax.max(v[0].abs());
            assert!(sp[0] <= 1.0);
        }
        assert_eq!(sp[0], 1.0);
        assert_eq!(v[0], 0.0);
        assert!(vmax <= 1.0 && vmax > 0.9);
        // the digital loop holds its torque between its ticks (every 0.01 s)
        let mut d = Drive::new(s, Vector2::zeros());
        d.apply(&Command::Position(Vector2::new(0.1, 0.1)));
        let q = Vector2::zeros();
        let t0 = d.torque(&q, &q, |_| Vector2::zeros(), 0.0025);
        for _ in 0..3 {
            assert_eq!(
                d.torque(&Vector2::new(0.05, 0.0), &q, |_| Vector2::zeros(), 0.0025),
                t0
            );
        }
        assert_ne!(
            d.torque(&Vector2::new(0.05, 0.0), &q, |_| Vector2::zeros(), 0.0025),
            t0
        );
        assert!(s.with_limits(Vector2::new(0.0, 1.0), 0.0).is_err());
    }

    #[test]
    fn velocity_mode_holds_the_commanded_velocity_over_the_period() {
        let s = PositionServo::new(
            Vector2::new(100.0, 100.0),
            Vector2::new(10.0, 10.0),
            Vector2::new(1.0, 1.0),
        )
        .unwrap()
        .with_velocity_mode(0.01)
        .unwrap();
        assert!(s.velocity_feedforward);
        let mut d = Drive::new(s, Vector2::zeros());
        // 0.004 rad over 0.01 s: 0.4 rad/s; joint 1 asks 2 rad/s, limited to 1
        d.apply(&Command::Position(Vector2::new(0.004, 0.02)));
        let q = Vector2::zeros();
        let t = d.torque(&q, &q, |_| Vector2::zeros(), 0.0025);
        // K_p·(q_s − q) + K_d·(q̇_c − q̇): the set-point moved 0.001 rad, FF 0.4 rad/s
        assert!((t[0] - (100.0 * 0.001 + 10.0 * 0.4)).abs() < 1e-12, "{t}");
        assert!((t[1] - (100.0 * 0.0025 + 10.0 * 1.0)).abs() < 1e-12, "{t}");
        for _ in 0..3 {
            d.torque(&q, &q, |_| Vector2::zeros(), 0.0025);
        }
        // at the end of the period joint 0 is on its target and stops there
        let t = d.torque(&q, &q, |_| Vector2::zeros(), 0.0025);
        assert!((t[0] - 100.0 * 0.004).abs() < 1e-12, "{t}");
        assert!(s.with_velocity_mode(0.0).is_err());
    }

    #[test]
    fn the_set_point_is_rate_limited_and_the_gains_sized() {
        let s = PositionServo::with_bandwidth(
            &Vector2::new(2.0, 0.5),
            10.0,
            1.0,
            Vector2::new(1.0, f64::INFINITY),
        )
        .unwrap();
        let w = 20.0 * std::f64::consts::PI;
        assert!((s.kp[0] - 2.0 * w * w).abs() < 1e-9 && (s.kd[1] - w).abs() < 1e-12);
        let mut sp = Vector2::zeros();
        s.track(&mut sp, &Vector2::new(0.5, -0.5), 0.1);
        // joint 0 moves 0.1 rad (1 rad/s over 0.1 s), joint 1 all the way
        assert_eq!(sp, Vector2::new(0.1, -0.5));
        s.track(&mut sp, &Vector2::new(0.15, -0.5), 0.1);
        assert_eq!(sp, Vector2::new(0.15, -0.5));
        let t = s.torque(
            &sp,
            &Vector2::new(0.15, -0.4),
            &Vector2::new(0.0, 1.0),
            &Vector2::new(3.0, 0.0),
        );
        assert!((t[0] - 3.0).abs() < 1e-12);
        assert!((t[1] - (s.kp[1] * -0.1 - s.kd[1])).abs() < 1e-9);
        let e = PositionServo::new(
            Vector2::new(1.0, -1.0),
            Vector2::zeros(),
            Vector2::repeat(1.0),
        )
        .unwrap_err();
        assert_eq!((e.field, e.joint), ("kp", 1));
        assert!(
            PositionServo::<2>::new(Vector2::zeros(), Vector2::zeros(), Vector2::zeros()).is_err()
        );
    }
}
