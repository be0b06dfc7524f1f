//! # forcectl
//!
//! Robot force/position control: the control laws of `forcectl-core`, the
//! simulator of `forcectl-sim`, and what joins them into experiments: TOML
//! experiment files ([`experiment`]), the run loop ([`runner`]), metrics
//! ([`metrics`]) and MCAP logs ([`log`]).
//!
//! ```no_run
//! let result = forcectl::runner::run_file(
//!     "experiments/seed000_icft.toml".as_ref(),
//!     &[("controller.pd.kd".into(), "300".into())],
//!     forcectl::runner::RunOptions { log: Some("run.mcap".into()), ..Default::default() },
//! )?;
//! println!("{}", result.metrics.force_error_norm);
//! # Ok::<(), forcectl::Error>(())
//! ```

// `!(a > b)` is how NaN-safe checks read here: NaN fails them on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod error;
pub mod experiment;
pub mod metrics;
pub mod mpa;
pub mod reference;
pub mod report;
pub mod runner;
pub mod scenario;

pub use error::{ConfigError, Error};
pub use forcectl_config as config;
pub use forcectl_config::Locator;
pub use forcectl_core as core;
pub use forcectl_fuzzy as fuzzy;
pub use forcectl_log as log;
pub use forcectl_sim as sim;
