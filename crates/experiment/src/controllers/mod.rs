//! Controller kinds: one module each, holding the kind's `[controller]`
//! keys (`Spec`), the function that builds the core law from them, and how
//! the law's reference is taken from the experiment's trajectory. The kinds
//! are listed once, in [`crate::registry`].
//!
//! Adding a kind: write the law in `forcectl-core` (`law/<name>.rs`,
//! implementing [`Controller`]), a module here with `Spec` and `build`, and
//! one line in the registry. The run loop, the log, the metrics and Python
//! see it through [`LoopController`]; its internals reach
//! `/controller/state` and the series through its
//! [`Internals`](Controller::Internals) record.

pub mod admittance;
pub mod contour_force;
pub mod force_p;
pub mod fuzzy_adaptive;
pub mod fuzzy_pi;
pub mod hybrid;
pub mod icft;
pub mod impedance;
pub mod mpa;

use std::time::Instant;

use forcectl_config::ConfigError;
use forcectl_core::controller::Controller;
pub use forcectl_core::law::guarded::Interface;
use forcectl_core::model::Estimated;
use forcectl_core::plant::{Command, Measurement};
use forcectl_core::record::Record;

use crate::context::Ctx;
use crate::model::Model;
use crate::trajectory::Trajectory;

/// A control law as the run loop drives it, whatever its kind.
pub trait LoopController<const N: usize>: Send {
    /// One control period at time `t` (period `dt`): the law's reference
    /// from the trajectory, then its update. Returns the command.
    fn update(
        &mut self,
        meas: &Measurement<f64, N>,
        trajectory: &Trajectory,
        t: f64,
        dt: f64,
    ) -> Command<f64, N>;
    /// What the law reported in the last update (`None` before the first).
    fn internals(&self) -> Option<&dyn Record<f64>>;
    /// Figures over the run so far: extra keys of the metrics.
    fn summary(&self) -> &dyn Record<f64>;
    /// How the law commands the robot (the approach and lift-off phases
    /// command it the same way).
    fn interface(&self) -> Interface;
    /// Back to before the first update: the state is made again from the
    /// next measurement, the internals and the run figures cleared.
    fn reset(&mut self);
    /// The law's state, readable (`None` before the first update): virtual
    /// positions, integrators, learned or adapted parameters.
    fn state(&self) -> Option<String>;
}

/// How a kind takes its law's reference from the experiment's trajectory.
pub trait Kind<const N: usize>: Controller<f64, N> {
    /// The reference at time `t` (a predictive law looks ahead in steps of `dt`).
    fn reference(&self, trajectory: &Trajectory, t: f64, dt: f64) -> Self::Reference;
    /// How the law commands the robot: joint torques unless it says otherwise.
    const INTERFACE: Interface = Interface::Torque;
}

/// Run figures a kind accumulates from its internals (the MPA's solver
/// statistics); `()` for none.
pub trait Summary<I>: Record<f64> + Default + Send {
    /// The summary uses the wall time of the updates (else they are not timed).
    const TIMED: bool = true;
    /// Adds one period's internals, and the wall time its update took, ns
    /// (0 when not [`TIMED`](Self::TIMED)).
    fn add(&mut self, internals: &I, elapsed_ns: u64);
}

impl<I> Summary<I> for () {
    const TIMED: bool = false;
    fn add(&mut self, _: &I, _: u64) {}
}

/// A law, its state, its last internals and its run figures: the one
/// implementation of [`LoopController`].
pub struct Driven<C: Controller<f64, N>, S, const N: usize> {
    law: C,
    state: Option<C::State>,
    last: Option<C::Internals>,
    summary: S,
}

impl<C, S, const N: usize> Driven<C, S, N>
where
    C: Kind<N> + Send + 'static,
    C::State: Send + std::fmt::Debug,
    C::Internals: Send,
    S: Summary<C::Internals> + 'static,
{
    /// Drives `law`, its state made at the first update.
    pub fn boxed(law: C) -> Box<dyn LoopController<N>> {
        Box::new(Self {
            law,
            state: None,
            last: None,
            summary: S::default(),
        })
    }
}

impl<C, S, const N: usize> LoopController<N> for Driven<C, S, N>
where
    C: Kind<N> + Send,
    C::State: Send + std::fmt::Debug,
    C::Internals: Send,
    S: Summary<C::Internals>,
{
    fn update(
        &mut self,
        meas: &Measurement<f64, N>,
        trajectory: &Trajectory,
        t: f64,
        dt: f64,
    ) -> Command<f64, N> {
        let r = self.law.reference(trajectory, t, dt);
        let started = S::TIMED.then(Instant::now);
        let state = self.state.get_or_insert_with(|| self.law.init(meas));
        let out = self.law.update(state, meas, &r);
        let elapsed = started.map_or(0, |s| s.elapsed().as_nanos() as u64);
        self.summary.add(&out.internals, elapsed);
        self.last = Some(out.internals);
        out.command
    }

    fn internals(&self) -> Option<&dyn Record<f64>> {
        self.last.as_ref().map(|i| i as &dyn Record<f64>)
    }

    fn summary(&self) -> &dyn Record<f64> {
        &self.summary
    }

    fn interface(&self) -> Interface {
        C::INTERFACE
    }

    fn state(&self) -> Option<String> {
        self.state.as_ref().map(|s| format!("{s:#?}"))
    }

    fn reset(&mut self) {
        self.state = None;
        self.last = None;
        self.summary = S::default();
    }
}

/// The guarded move of the approach and lift-off phases, driven like a law
/// (its reference is the period).
impl<const N: usize, R: forcectl_core::model::Manipulator<f64, N>> Kind<N>
    for forcectl_core::law::guarded::GuardedMove<f64, N, R>
{
    fn reference(&self, _: &Trajectory, _: f64, dt: f64) -> f64 {
        dt
    }
}

/// What every kind's `build` gets: the shared `[controller]` keys, resolved.
pub struct Context<'a, const N: usize> {
    /// Places errors.
    pub cx: &'a Ctx<'a>,
    /// The force-controlled task axis.
    pub force_axis: usize,
    /// The task axes' names, for messages (`"x, y"`).
    pub axis_names: &'static str,
    /// The control period, s.
    pub dt: f64,
    /// The controller's estimate of the robot.
    pub model: Estimated<Model<N>>,
}

impl<const N: usize> Context<'_, N> {
    /// An error at `controller.{key}`.
    pub fn err(&self, key: &str, message: impl std::fmt::Display) -> ConfigError {
        self.cx.err(&format!("controller.{key}"), message)
    }
}
