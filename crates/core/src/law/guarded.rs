//! A guarded move: the tool travels at a set speed along one task axis
//! (towards the surface to make contact, or away from it to lift off),
//! holding the other task coordinates where they were when the move began.
//! It is the approach and lift-off phase of every force law: the caller
//! watches the contact force and hands over to the force law when it
//! crosses a threshold (the law then starts from the measured state, so the
//! switch is bumpless).
//!
//! The moving target is `x_a(t) = x₀ + σ·min(v·t, d)·e_a` (σ = ±1 the
//! direction, `v` the speed, `d` the longest travel, `e_a` the axis). On a
//! torque interface it is tracked by computed torque in task space,
//!
//! ```text
//! a  = k_d·(ẋ_a − ẋ) + k_p·(x_a − x)             ẋ = J·q̇
//! τ  = M̂·J⁻¹·(a − J̇q̇) + Ĉ + ĝ                    (the controller's model)
//! ```
//!
//! with `k_p = ω²`, `k_d = 2ζω` per axis, so that each task axis is a
//! critically damped second-order loop of bandwidth ω whatever the arm's
//! inertia. On a position interface the joint set-point follows `x_a` by
//! inverse kinematics on the set-point itself (one damped Newton step per
//! period, `q_c += J(q_c)⁻¹·(x_a − x(q_c))`), so that it does not lag
//! behind the robot's own position loop.
//!
//! This is not one paper's law; it is the guarded move of every industrial
//! force-control task (Mason, "Compliance and force control for computer
//! controlled manipulators", IEEE SMC 1981, calls it a guarded move).

use nalgebra::SVector;

use crate::controller::{Controller, Output};
use crate::error::{check, ParamError};
use crate::linalg::solve_damped;
use crate::linalg::Elem;
use crate::model::Manipulator;
use crate::plant::{Command, Measurement};
use crate::real::{c, is_finite, Real};
use crate::record::{Record, Visitor};

/// How the robot takes its commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// Joint torques (computed torque in task space).
    Torque,
    /// Joint position set-points (inverse kinematics on the set-point).
    Position,
}

/// Parameters of a guarded move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardedMove<T: Real, const N: usize, R> {
    axis: usize,
    direction: T,
    speed: T,
    distance: T,
    k_p: T,
    k_d: T,
    interface: Interface,
    singular_damping: T,
    /// The controller's model of the robot.
    pub model: R,
}

impl<T: Real, const N: usize, R> GuardedMove<T, N, R> {
    /// Along task `axis < N`, `towards` the positive axis (into the surface)
    /// or away from it, at `speed > 0` (m/s) for at most `distance > 0` (m);
    /// tracked with bandwidth `bandwidth > 0` (Hz) and damping ratio
    /// `damping_ratio >= 0` (torque interface), or by set-points
    /// (`Interface::Position`); `singular_damping > 0` for the damped
    /// least-squares inverse of `J` near singularities.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        axis: usize,
        towards: bool,
        speed: T,
        distance: T,
        bandwidth: T,
        damping_ratio: T,
        interface: Interface,
        singular_damping: T,
        model: R,
    ) -> Result<Self, ParamError> {
        if axis >= N {
            return Err(ParamError::out_of_range("axis"));
        }
        check::positive(speed, "speed")?;
        check::positive(distance, "distance")?;
        check::positive(bandwidth, "bandwidth")?;
        check::non_negative(damping_ratio, "damping_ratio")?;
        check::positive(singular_damping, "singular_damping")?;
        let omega = c::<T>(2.0 * core::f64::consts::PI) * bandwidth;
        Ok(Self {
            axis,
            direction: if towards { T::one() } else { -T::one() },
            speed,
            distance,
            k_p: omega * omega,
            k_d: c::<T>(2.0) * damping_ratio * omega,
            interface,
            singular_damping,
            model,
        })
    }

    /// The task axis it moves along.
    pub fn axis(&self) -> usize {
        self.axis
    }

    /// The time the whole travel takes, s.
    pub fn travel_time(&self) -> T {
        self.distance / self.speed
    }
}

/// State of a guarded move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardedState<T: Real, const N: usize> {
    /// The task pose the move started from.
    pub x0: SVector<T, N>,
    /// The distance travelled by the target so far, m.
    pub travelled: T,
    /// The joint set-point sent last (position interface), rad.
    pub q_c: SVector<T, N>,
}

/// What a guarded move reports each period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardedInternals<T: Real, const N: usize> {
    /// The target `x_a` in task coordinates.
    pub target: SVector<T, N>,
    /// The distance travelled by the target, m.
    pub travelled: T,
    /// The target has gone the whole distance.
    pub exhausted: bool,
    /// The Jacobian was singular (damped least squares used).
    pub singular: bool,
    /// The measurement held NaN or infinity: gravity compensation (torque)
    /// or the last set-point (position) was sent.
    pub invalid_input: bool,
}

impl<T: Real, const N: usize> Record<T> for GuardedInternals<T, N> {
    fn visit(&self, v: &mut dyn Visitor<T>) {
        v.reals(
            "target",
            "the guarded move's target x_a, task coordinates, m (rad)",
            self.target.as_slice(),
        );
        v.real(
            "travelled",
            "distance the target has travelled, m",
            self.travelled,
        );
        v.flag(
            "exhausted",
            "the target has gone the whole distance",
            self.exhausted,
        );
        v.flag(
            "singular",
            "the Jacobian was singular: damped least squares used",
            self.singular,
        );
        v.flag(
            "invalid_input",
            "the measurement held NaN or infinity",
            self.invalid_input,
        );
    }
}

impl<T: Real, const N: usize, R: Manipulator<T, N>> GuardedMove<T, N, R> {
    /// One period of length `dt` (s): the target moves on, then is tracked.
    pub fn step(
        &self,
        state: &mut GuardedState<T, N>,
        meas: &Measurement<T, N>,
        dt: T,
    ) -> Output<T, N, GuardedInternals<T, N>> {
        let valid = meas.q.iter().chain(meas.qd.iter()).all(|v| is_finite(*v)) && is_finite(dt);
        let mut internals = GuardedInternals {
            target: state.x0,
            travelled: state.travelled,
            exhausted: state.travelled >= self.distance,
            singular: false,
            invalid_input: !valid,
        };
        if !valid {
            let command = match self.interface {
                Interface::Position => Command::Position(state.q_c),
                Interface::Torque => Command::Torque(if meas.q.iter().all(|v| is_finite(*v)) {
                    self.model.gravity(&meas.q)
                } else {
                    SVector::zeros()
                }),
            };
            return Output { command, internals };
        }
        let moving = state.travelled < self.distance;
        state.travelled = (state.travelled + self.speed * dt.max(T::zero())).min(self.distance);
        let a = self.axis;
        let mut target = state.x0;
        target.put(a, target.at(a) + self.direction * state.travelled);
        let mut xd_target = SVector::<T, N>::zeros();
        if moving {
            xd_target.put(a, self.direction * self.speed);
        }
        internals.target = target;
        internals.travelled = state.travelled;
        internals.exhausted = state.travelled >= self.distance;
        let command = match self.interface {
            Interface::Torque => {
                let (q, qd) = (&meas.q, &meas.qd);
                let j = self.model.jacobian(q);
                let x = self.model.position(q);
                let xd = j * qd;
                let acc = (xd_target - xd) * self.k_d + (target - x) * self.k_p
                    - self.model.jdot_qdot(q, qd);
                let (qdd, singular) = solve_damped(&j, &acc, self.singular_damping);
                internals.singular = singular;
                let tau = self.model.mass_matrix(q) * qdd
                    + self.model.coriolis(q, qd)
                    + self.model.gravity(q);
                if tau.iter().all(|v| is_finite(*v)) {
                    Command::Torque(tau)
                } else {
                    internals.invalid_input = true;
                    Command::Torque(self.model.gravity(q))
                }
            }
            Interface::Position => {
                // one damped Newton step of x(q_c) = x_a on the set-point
                let x_c = self.model.position(&state.q_c);
                let j = self.model.jacobian(&state.q_c);
                let (dq, singular) = solve_damped(&j, &(target - x_c), self.singular_damping);
                internals.singular = singular;
                if dq.iter().all(|v| is_finite(*v)) {
                    state.q_c += dq;
                }
                Command::Position(state.q_c)
            }
        };
        Output { command, internals }
    }
}

impl<T: Real, const N: usize, R: Manipulator<T, N>> Controller<T, N> for GuardedMove<T, N, R> {
    type State = GuardedState<T, N>;
    /// The period, s: the target moves `speed·dt` each update.
    type Reference = T;
    type Internals = GuardedInternals<T, N>;

    /// The move starts where the robot is.
    fn init(&self, meas: &Measurement<T, N>) -> Self::State {
        GuardedState {
            x0: self.model.position(&meas.q),
            travelled: T::zero(),
            q_c: meas.q,
        }
    }

    fn update(
        &self,
        state: &mut Self::State,
        meas: &Measurement<T, N>,
        dt: &T,
    ) -> Output<T, N, Self::Internals> {
        self.step(state, meas, *dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Planar2Link;
    use crate::plant::Wrench;
    use nalgebra::Vector2;

    fn arm() -> Planar2Link<f64> {
        Planar2Link::puma_560_links_2_3()
    }

    fn meas(q: Vector2<f64>, qd: Vector2<f64>) -> Measurement<f64, 2> {
        Measurement {
            time: 0.0,
            q,
            qd,
            wrench: Wrench::default(),
        }
    }

    /// Integrates the exact arm under the law (semi-implicit Euler, 0.1 ms).
    fn simulate(g: &GuardedMove<f64, 2, Planar2Link<f64>>, seconds: f64) -> Vector2<f64> {
        let arm = arm();
        let mut q = arm
            .inverse_kinematics(&Vector2::new(0.5, -0.3), true)
            .unwrap();
        let mut qd = Vector2::zeros();
        let mut s = g.init(&meas(q, qd));
        let dt = 1e-3;
        for _ in 0..(seconds / dt).round() as usize {
            let out = g.update(&mut s, &meas(q, qd), &dt);
            let tau = *out.command.torque().unwrap();
            for _ in 0..10 {
                let m = arm.mass_matrix(&q);
                let rhs = tau - arm.coriolis(&q, &qd) - arm.gravity(&q);
                let qdd = m.try_inverse().unwrap() * rhs;
                qd += qdd * 1e-4;
                q += qd * 1e-4;
            }
        }
        arm.position(&q)
    }

    #[test]
    fn the_tool_travels_the_distance_along_the_axis_and_holds_the_rest() {
        let g: GuardedMove<f64, 2, _> = GuardedMove::new(
            0,
            true,
            0.01,
            0.005,
            10.0,
            1.0,
            Interface::Torque,
            1e-3,
            arm(),
        )
        .unwrap();
        assert!((g.travel_time() - 0.5).abs() < 1e-12);
        let x = simulate(&g, 1.0);
        // with an exact model the target is reached: 5 mm along +x, y held
        assert!((x.x - 0.505).abs() < 1e-4, "{x}");
        assert!((x.y + 0.3).abs() < 1e-4, "{x}");
        let away = GuardedMove::new(
            1,
            false,
            0.02,
            0.01,
            10.0,
            1.0,
            Interface::Torque,
            1e-3,
            arm(),
        )
        .unwrap();
        let x = simulate(&away, 1.0);
        assert!((x.y + 0.31).abs() < 1e-4 && (x.x - 0.5).abs() < 1e-4, "{x}");
    }

    #[test]
    fn on_a_position_interface_the_set_point_follows_the_target() {
        let a = arm();
        let g =
            GuardedMove::new(0, true, 0.01, 0.02, 10.0, 1.0, Interface::Position, 1e-3, a).unwrap();
        let q = a
            .inverse_kinematics(&Vector2::new(0.5, -0.3), true)
            .unwrap();
        let m = meas(q, Vector2::zeros());
        let mut s = g.init(&m);
        let mut out = g.update(&mut s, &m, &1e-3);
        for _ in 0..99 {
            out = g.update(&mut s, &m, &1e-3);
        }
        let Command::Position(q_c) = out.command else {
            panic!("a position command")
        };
        // after 0.1 s the set-point is 1 mm along x
        let x = a.position(&q_c);
        assert!((x - Vector2::new(0.501, -0.3)).norm() < 1e-6, "{x}");
        assert!((out.internals.travelled - 0.001).abs() < 1e-12);
        assert!(!out.internals.exhausted);
    }

    #[test]
    fn bad_input_and_bad_parameters() {
        let a = arm();
        assert_eq!(
            GuardedMove::<f64, 2, _>::new(
                2,
                true,
                0.01,
                0.01,
                10.0,
                1.0,
                Interface::Torque,
                1e-3,
                a
            )
            .unwrap_err()
            .field(),
            "axis"
        );
        for (speed, distance, bw) in [
            (0.0, 0.01, 10.0),
            (0.01, -1.0, 10.0),
            (0.01, 0.01, f64::NAN),
        ] {
            assert!(GuardedMove::<f64, 2, _>::new(
                0,
                true,
                speed,
                distance,
                bw,
                1.0,
                Interface::Torque,
                1e-3,
                a
            )
            .is_err());
        }
        let g =
            GuardedMove::new(0, true, 0.01, 0.01, 10.0, 1.0, Interface::Torque, 1e-3, a).unwrap();
        let q = Vector2::new(-0.5, 1.0);
        let mut s = g.init(&meas(q, Vector2::zeros()));
        let out = g.update(&mut s, &meas(q, Vector2::new(f64::NAN, 0.0)), &1e-3);
        assert!(out.internals.invalid_input);
        assert_eq!(out.command, Command::Torque(a.gravity(&q)));
        assert_eq!(s.travelled, 0.0);
    }
}
