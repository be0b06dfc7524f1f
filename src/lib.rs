//! # forcectl
//!
//! Robot force/position control: the facade over forcectl's crates, along
//! the data path of a run:
//!
//! - [`experiment`]: the TOML experiment, built into a plant and a
//!   controller (validated once), the run loop, metrics and reports;
//! - [`sim`]: the simulated plants (planar arm, serial chains, contact,
//!   sensors, faults);
//! - [`core`]: the `no_std` control laws, the `Controller` and `Plant`
//!   traits, the fuzzy engine, the safety supervisor, serial-chain dynamics;
//! - [`log`]: MCAP logs with typed topics;
//! - [`fuzzy`]: fuzzy systems from TOML, fuzzylite FLL and MATLAB `.fis` files;
//! - [`config`]: errors placed at `FILE:LINE:COLUMN`, `--set` overrides.
//!
//! ```no_run
//! let result = forcectl::run_file(
//!     "experiments/baptista-predictive/icft.toml".as_ref(),
//!     &[("controller.pd.kd".into(), "300".into())],
//!     forcectl::RunOptions { log: Some("run.mcap".into()), ..Default::default() },
//! )?;
//! println!("{}", result.metrics.force_error_norm);
//! # Ok::<(), forcectl::Error>(())
//! ```

pub use forcectl_config as config;
pub use forcectl_core as core;
pub use forcectl_experiment as experiment;
pub use forcectl_fuzzy as fuzzy;
pub use forcectl_log as log;
pub use forcectl_sim as sim;

pub use forcectl_config::ConfigError;
pub use forcectl_experiment::{
    check, load_file, load_str, run, run_file, Error, Loaded, RunOptions, RunResult,
};
