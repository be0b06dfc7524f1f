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
//! - [`schema`] and [`experiment`]: the TOML file deserialised; kinds are
//!   tagged enums, listed in [`registry`], one module per kind in [`robots`]
//!   and [`controllers`].
//! - [`build`]: the sections built into a run, every value validated once
//!   ([`context`] places the errors; [`parts`] builds what robot kinds share;
//!   [`robot`] is what a robot kind builds).
//! - [`plant`]: any core `Plant` as the loop drives it, with the simulator's
//!   ground truth when it has one; a replay of a log.
//! - [`runner`]: the loop, stepped period by period ([`runner::Run`]).
//! - [`metrics`], [`report`] (metrics recomputed from a log), [`trajectory`].
//! - [`sweep`]: an experiment over a grid or a sample of overrides, in parallel.
//! - [`mpa_solver`]: the predictive force problem on its own (Python's `ForceMpa`).
//!
//! ```no_run
//! let result = forcectl_experiment::run_file(
//!     "experiments/baptista-predictive/icft.toml".as_ref(),
//!     &[("controller.pd.kd".into(), "300".into())],
//!     forcectl_experiment::RunOptions { log: Some("run.mcap".into()), ..Default::default() },
//! )?;
//! println!("{}", result.metrics.force_error_norm);
//! # Ok::<(), forcectl_experiment::Error>(())
//! ```

// `!(a > b)` is how NaN-safe checks read here: NaN fails them on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod build;
pub mod context;
pub mod controllers;
pub mod error;
pub mod experiment;
pub mod hardware;
pub mod metrics;
pub mod model;
pub mod mpa_solver;
pub mod parts;
pub mod plant;
pub mod registry;
pub mod report;
pub mod robot;
pub mod robots;
pub mod runner;
pub mod schema;
pub mod stepper;
pub mod sweep;
pub mod trajectory;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

pub use forcectl_log::Compression;
use forcectl_log::{BackgroundSink, LogOptions, LogWriter, DEFAULT_QUEUE};

pub use error::{ConfigError, Error};
pub use experiment::{load_file, load_str, Loaded};
pub use runner::{Run, RunResult};

/// Builds an experiment without running it (`forcectl check`): `Ok` when
/// every section and value is valid and every file it names can be read.
pub fn check(loaded: &Loaded) -> Result<(), ConfigError> {
    build::build(loaded).map(|_| ())
}

/// [`check`], and where the tool starts: its pose at `q0` in the base and
/// task frames and its distance to the surface.
pub fn check_pose(loaded: &Loaded) -> Result<runner::StartPose, ConfigError> {
    let mut run = build::build(loaded)?;
    Ok(run.start_pose())
}

/// Options of one run.
pub struct RunOptions<'a> {
    /// Where to write the MCAP log (`None`: no log).
    pub log: Option<PathBuf>,
    /// How the log's chunks are compressed. `None` (the default): zstd, or lz4 for a
    /// paced run (`run.realtime`, hardware) without [`log_thread`](Self::log_thread), whose
    /// loop thread then compresses each 256 KiB chunk as it fills: lz4 takes about a
    /// millisecond for one, zstd about four (measured under load on the project's 2-core
    /// machine).
    pub compression: Option<Compression>,
    /// Write the log on a thread of its own (default true): the run's thread only copies
    /// each message's fields, the JSON, the compression and the file's I/O run beside it
    /// ([`BackgroundSink`]). A SIGKILL then loses, beyond the open chunk, the messages still
    /// queued (at most [`forcectl_log::DEFAULT_QUEUE`]) and those of the batch being filled
    /// (at most [`forcectl_log::MAX_BATCH`]). Sweeps, which already run one point
    /// per core, turn it off.
    pub log_thread: bool,
    /// Keep the series (for Python and plots; default true).
    pub series: bool,
    /// Called every few steps with `(steps done, steps in all)`.
    pub progress: Option<&'a mut dyn FnMut(usize, usize)>,
    /// Set to stop the run early (Ctrl-C); the log is still finished.
    pub cancel: Option<&'a AtomicBool>,
}

impl Default for RunOptions<'_> {
    fn default() -> Self {
        Self {
            log: None,
            compression: None,
            log_thread: true,
            series: true,
            progress: None,
            cancel: None,
        }
    }
}

/// Loads an experiment file and runs it.
pub fn run_file(
    path: &Path,
    overrides: &[(String, String)],
    opts: RunOptions,
) -> Result<RunResult, Error> {
    let loaded = load_file(path, overrides)?;
    run(&loaded, opts)
}

/// Builds and runs a loaded experiment.
pub fn run(loaded: &Loaded, opts: RunOptions) -> Result<RunResult, Error> {
    let r = build::build(loaded)?;
    drive(r, opts)
}

/// Runs a built run to its end.
pub fn drive(mut r: Box<dyn Run>, mut opts: RunOptions) -> Result<RunResult, Error> {
    if let Some(p) = &opts.log {
        let compression = opts
            .compression
            .unwrap_or(if r.paced() && !opts.log_thread {
                Compression::Lz4
            } else {
                Compression::Zstd
            });
        let options = LogOptions {
            compression,
            ..LogOptions::default()
        };
        let writer = LogWriter::create_with(p, options)?;
        if opts.log_thread {
            r.attach_log(Box::new(BackgroundSink::spawn(writer, DEFAULT_QUEUE)?))?;
        } else {
            r.attach_log(Box::new(writer))?;
        }
    }
    if opts.series {
        r.collect_series();
    }
    let total = r.steps();
    let every = (total / 200).max(1);
    let mut cancelled = false;
    let mut k = 0;
    loop {
        if opts.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            cancelled = true;
            break;
        }
        if !r.step()? {
            break;
        }
        if let Some(p) = opts.progress.as_mut() {
            if k % every == 0 || k + 1 == total {
                p(k + 1, total);
            }
        }
        k += 1;
    }
    let mut result = r.finish(cancelled)?;
    result.log = opts.log;
    Ok(result)
}
