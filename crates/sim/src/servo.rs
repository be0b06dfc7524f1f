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
}

/// A gain or limit of the servo is not valid.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("servo `{field}` of joint {joint} must be a number >= 0 (speeds > 0), got {value}")]
pub struct ServoError {
    /// `kp`, `kd` or `max_velocity`.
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
        })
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
}

impl<const N: usize> Drive<N> {
    /// A drive at rest at `q0`, commanded zero torque.
    pub fn new(servo: PositionServo<N>, q0: SVector<f64, N>) -> Self {
        Self {
            servo,
            command: Command::Torque(SVector::zeros()),
            setpoint: q0,
        }
    }

    /// The command held until the next one.
    pub fn command(&self) -> &Command<f64, N> {
        &self.command
    }

    /// Takes a new command.
    pub fn apply(&mut self, command: &Command<f64, N>) {
        self.command = *command;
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
            Command::Position(target) => {
                self.servo.track(&mut self.setpoint, &target, h);
                self.servo.torque(&self.setpoint, q, qd, &gravity(q))
            }
        }
    }

    /// After a step under a torque command the set-point follows the
    /// joints, so that a later position command starts where the robot is.
    pub fn settle(&mut self, q: &SVector<f64, N>) {
        if let Command::Torque(_) = self.command {
            self.setpoint = *q;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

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
