//! # forcectl-experiment
//!
//! Experiments: what joins the control laws of `forcectl-core` to a plant
//! (the simulator of `forcectl-sim`, a recorded log, a device), run after
//! run. The data path, one module per step:
//!
//! ```text
//! experiment.toml ─▶ schema ──▶ build ──▶ plant ──▶ runner ──▶ log (MCAP) + metrics
//!                    (tagged    (robots,   (Simulated,  (supervisor,     (forcectl-log)
//!                     enums)     controllers: Measured,  controller,
//!                               registry)   Replay)      faults)
//! ```
//!
//! - [`schema`]: the TOML file deserialised; kinds are tagged enums.
//! - [`build`]: the sections built into a run, every value validated once;
//!   [`robots`] and [`controllers`] hold one module per kind, listed in [`registry`].
//! - [`plant`]: any core `Plant` as the loop drives it, with the simulator's
//!   ground truth when it has one; a replay of a log.
//! - [`runner`]: the loop, stepped period by period ([`runner::Run`]).
//! - [`metrics`], [`report`] (metrics recomputed from a log), [`trajectory`].
//! - [`mpa_solver`]: the predictive force problem on its own (Python's `ForceMpa`).
//!
//! ```no_run
//! let result = forcectl_experiment::runner::run_file(
//!     "experiments/baptista-predictive/icft.toml".as_ref(),
//!     &[("controller.pd.kd".into(), "300".into())],
//!     forcectl_experiment::runner::RunOptions { log: Some("run.mcap".into()), ..Default::default() },
//! )?;
//! println!("{}", result.metrics.force_error_norm);
//! # Ok::<(), forcectl_experiment::Error>(())
//! ```

// `!(a > b)` is how NaN-safe checks read here: NaN fails them on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod build;
pub mod controllers;
pub mod error;
pub mod metrics;
pub mod model;
pub mod mpa_solver;
pub mod plant;
pub mod registry;
pub mod report;
pub mod robots;
pub mod runner;
pub mod schema;
pub mod trajectory;

pub use error::{ConfigError, Error};
pub use runner::{run, run_file, Run, RunOptions, RunResult};
pub use schema::{load_file, load_str, Loaded};

/// Builds an experiment without running it (`forcectl check`): `Ok` when
/// every section and value is valid and every file it names can be read.
pub fn check(loaded: &Loaded) -> Result<(), ConfigError> {
    build::build(loaded).map(|_| ())
}
