//! A control law on its own, stepped by the caller's loop (Python's
//! `forcectl.controllers.<Law>`): built from an experiment's `[robot]` and
//! `[controller]` tables with the same validation and messages as a run,
//! then fed one measurement and one reference per period. No plant, no
//! supervisor, no log: the caller owns the loop.

use std::collections::BTreeMap;

use forcectl_config::ConfigError;
use forcectl_core::model::Manipulator;
use forcectl_core::plant::{Command, Measurement, Wrench};
use nalgebra::{SVector, Vector3};

use crate::context::Ctx;
use crate::controllers::{Interface, LoopController};
use crate::experiment::Loaded;
use crate::model::Model;
use crate::robot::{Assembler, Robot};
use crate::trajectory::{ForceRef, PositionRef, Trajectory};

/// One period's input.
#[derive(Debug, Clone, Default)]
pub struct StepInput {
    /// The measurement's time stamp, s.
    pub time: f64,
    /// Joint positions, rad (one per joint).
    pub q: Vec<f64>,
    /// Joint velocities, rad/s.
    pub qd: Vec<f64>,
    /// The force sensor's force, sensor frame, N.
    pub force: [f64; 3],
    /// Its torque, N·m.
    pub torque: [f64; 3],
    /// Desired force along the force axis, N.
    pub f_d: f64,
    /// Desired tool position, base frame, m (`[x, y]` on a planar arm).
    pub x_d: Vec<f64>,
    /// Desired tool velocity, base frame, m/s (empty: zero).
    pub xd_d: Vec<f64>,
}

/// One period's command.
#[derive(Debug, Clone, PartialEq)]
pub enum StepCommand {
    /// Joint torques, N·m.
    Torque(Vec<f64>),
    /// Joint position set-points, rad.
    Position(Vec<f64>),
}

/// A law stepped by the caller, whatever its robot's joint count.
pub trait Stepper: Send {
    /// Joints.
    fn dof(&self) -> usize;
    /// The control period it was built for, s.
    fn period(&self) -> f64;
    /// How it commands the robot.
    fn interface(&self) -> Interface;
    /// One period. An input of the wrong size is an error naming it.
    fn step(&mut self, input: &StepInput) -> Result<StepCommand, String>;
    /// The law's internals of the last period, by name (empty before the first).
    fn internals(&self) -> serde_json::Map<String, serde_json::Value>;
    /// The figures it accumulated (the MPA's solver statistics).
    fn summary(&self) -> BTreeMap<String, f64>;
    /// The tool's task coordinates at joint positions `q` (its model's).
    fn task_position(&self, q: &[f64]) -> Result<Vec<f64>, String>;
    /// Back to the state of before the first period.
    fn reset(&mut self);
    /// The law's state, readable (`None` before the first period).
    fn state(&self) -> Option<String>;
}

/// Builds the law of `loaded` (its `[robot]` and `[controller]`) for stepping.
pub fn build(loaded: &Loaded) -> Result<Box<dyn Stepper>, ConfigError> {
    let loc = loaded.locator();
    let cx = Ctx::new(&loc);
    let exp = &loaded.experiment;
    let built = (|| {
        let dt = cx.positive("run.control_period", exp.run.control_period)?;
        let inputs = crate::robot::Inputs {
            environment: exp.environment.as_ref(),
            sensor: &exp.sensor,
            reference: &exp.reference,
            force_axis: exp.controller.force_axis,
            task_frame: exp.controller.task_frame,
            substeps: exp.run.substeps as usize,
            dt,
            duration: exp.run.duration.max(dt),
        };
        exp.robot.build(
            &cx,
            &inputs,
            StepAssembly {
                cx: &cx,
                loaded,
                dt,
            },
        )
    })();
    built.map_err(|e| loaded.attribute(e))
}

struct StepAssembly<'a> {
    cx: &'a Ctx<'a>,
    loaded: &'a Loaded,
    dt: f64,
}

impl Assembler for StepAssembly<'_> {
    type Output = Box<dyn Stepper>;

    fn assemble<const N: usize>(self, robot: Robot<N>) -> Result<Box<dyn Stepper>, ConfigError> {
        let StepAssembly { cx, loaded, dt } = self;
        let exp = &loaded.experiment;
        let ctx = crate::build::law_context(cx, exp, &robot, dt)?;
        let law = exp.controller.law.build(&ctx)?;
        Ok(Box::new(Stepped {
            law,
            model: robot.model,
            dims: robot.position_dims,
            frame: robot.trajectory.frame,
            dt,
        }))
    }
}

struct Stepped<const N: usize> {
    law: Box<dyn LoopController<N>>,
    model: Model<N>,
    dims: usize,
    frame: nalgebra::Matrix3<f64>,
    dt: f64,
}

fn vector<const N: usize>(name: &str, v: &[f64]) -> Result<SVector<f64, N>, String> {
    if v.len() != N {
        return Err(format!(
            "{name}: expected {N} values (one per joint), got {}",
            v.len()
        ));
    }
    Ok(SVector::from_column_slice(v))
}

impl<const N: usize> Stepped<N> {
    fn point(&self, name: &str, v: &[f64], empty_is_zero: bool) -> Result<Vector3<f64>, String> {
        if v.is_empty() && empty_is_zero {
            return Ok(Vector3::zeros());
        }
        if v.len() != self.dims {
            let what = if self.dims == 2 {
                "[x, y]"
            } else {
                "[x, y, z]"
            };
            return Err(format!(
                "{name}: expected {} values {what} (base frame), got {}",
                self.dims,
                v.len()
            ));
        }
        let mut p = Vector3::zeros();
        p.as_mut_slice()[..self.dims].copy_from_slice(v);
        Ok(p)
    }
}

impl<const N: usize> Stepper for Stepped<N> {
    fn dof(&self) -> usize {
        N
    }

    fn period(&self) -> f64 {
        self.dt
    }

    fn interface(&self) -> Interface {
        self.law.interface()
    }

    fn step(&mut self, s: &StepInput) -> Result<StepCommand, String> {
        let meas = Measurement {
            time: s.time,
            q: vector::<N>("q", &s.q)?,
            qd: vector::<N>("qd", &s.qd)?,
            wrench: Wrench {
                force: Vector3::from(s.force),
                torque: Vector3::from(s.torque),
            },
        };
        let x_d = self.point("position", &s.x_d, false)?;
        let xd_d = self.point("velocity", &s.xd_d, true)?;
        // this period's reference, and its continuation at the same speed
        // (what a predictive law looks ahead along)
        let trajectory = Trajectory {
            force: ForceRef::Constant(s.f_d),
            position: PositionRef::Linear {
                at: x_d,
                velocity: xd_d,
                t0: 0.0,
            },
            dims: self.dims,
            frame: self.frame,
            blend: None,
            unload: None,
        };
        Ok(match self.law.update(&meas, &trajectory, 0.0, self.dt) {
            Command::Torque(t) => StepCommand::Torque(t.as_slice().to_vec()),
            Command::Position(q) => StepCommand::Position(q.as_slice().to_vec()),
        })
    }

    fn internals(&self) -> serde_json::Map<String, serde_json::Value> {
        match self.law.internals() {
            Some(r) => match serde_json::to_value(forcectl_log::json::Json(r)) {
                Ok(serde_json::Value::Object(m)) => m,
                _ => serde_json::Map::new(),
            },
            None => serde_json::Map::new(),
        }
    }

    fn summary(&self) -> BTreeMap<String, f64> {
        let mut v = crate::runner::Reals(BTreeMap::new());
        self.law.summary().visit(&mut v);
        v.0
    }

    fn task_position(&self, q: &[f64]) -> Result<Vec<f64>, String> {
        let q = vector::<N>("q", q)?;
        Ok(self.model.position(&q).as_slice().to_vec())
    }

    fn reset(&mut self) {
        self.law.reset();
    }

    fn state(&self) -> Option<String> {
        self.law.state()
    }
}
