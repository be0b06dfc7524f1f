//! Parameter sweeps: one experiment run over a grid or a seeded Monte Carlo
//! sample of `--set` overrides, in parallel (rayon), one table row per run.
//! `forcectl sweep` and Python's `forcectl.sweep` (local or Ray) share this
//! engine, so the same plan gives the same table bit for bit.
//!
//! ```no_run
//! use forcectl_experiment::sweep::{self, GridAxis, Plan, Sweep};
//! let plan = Plan::grid(&[
//!     GridAxis::parse("controller.impedance.stiffness[0]=100:400:4")?,
//!     GridAxis::parse("environment.stiffness=1e3:1e7:5:log")?,
//! ])?;
//! let s = Sweep::from_file("experiments/baptista-predictive/icft.toml".as_ref(), vec![], plan)?;
//! let out = sweep::run(&s, &sweep::Options::default());
//! let table = sweep::table(&s, &out.rows);
//! table.write_csv(std::io::stdout())?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Every row is a run that finished: a run that fails (an invalid value at
//! that point, an I/O error) or that the supervisor stops is a row with its
//! status and reason, never the end of the sweep. A cancelled sweep (Ctrl-C)
//! keeps the rows of the runs that had finished.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, Uniform};
use rayon::prelude::*;

use forcectl_core::record::{Record, Visitor};

use crate::error::{ConfigError, Error};
use crate::metrics::Metrics;
use crate::{drive, RunOptions};

fn bad(spec: &str, flag: &str, m: impl std::fmt::Display) -> ConfigError {
    ConfigError::new(format!("{flag} {spec}: {m}"))
}

/// A number as TOML text that reads back as the same `f64`, bit for bit.
pub fn literal(x: f64) -> String {
    // Rust's `{:?}` is the shortest text that round-trips, with a `.0` or an
    // exponent, which TOML reads as a float
    format!("{x:?}")
}

/// Splits at the commas outside brackets, braces and quotes.
fn split_list(s: &str) -> Vec<&str> {
    let (mut out, mut depth, mut quote, mut start) = (Vec::new(), 0i32, None, 0);
    for (i, c) in s.char_indices() {
        match (quote, c) {
            (Some(q), _) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                out.push(s[start..i].trim());
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(s[start..].trim());
    out
}

fn number(spec: &str, flag: &str, what: &str, s: &str) -> Result<f64, ConfigError> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(bad(
            spec,
            flag,
            format!("{what} `{s}` is not a finite number"),
        )),
    }
}

/// One grid axis (`--grid KEY=...`): a key and the values it takes, as TOML text.
#[derive(Debug, Clone, PartialEq)]
pub struct GridAxis {
    /// The dotted key, as `--set` takes it (`controller.pd.kd[0]` for one element).
    pub key: String,
    /// The values, as TOML value text.
    pub values: Vec<String>,
    /// The values are log-spaced (maps draw the axis in decades).
    pub log: bool,
}

impl GridAxis {
    /// Parses `KEY=START:STOP:N` (N values, ends included, linear),
    /// `KEY=START:STOP:N:log` (log-spaced, both ends > 0), `KEY=a,b,c` (a
    /// list: numbers, strings such as material names, arrays `[1,2]`) or
    /// `KEY=VALUE` (one value). Integer ends on a linear grid whose step is
    /// whole give integers (`run.substeps=5:20:4`).
    pub fn parse(spec: &str) -> Result<Self, ConfigError> {
        let flag = "--grid";
        let Some((key, v)) = spec.split_once('=').map(|(k, v)| (k.trim(), v.trim())) else {
            return Err(bad(
                spec,
                flag,
                "expected KEY=START:STOP:N[:log] or KEY=a,b,c",
            ));
        };
        if key.is_empty() || v.is_empty() {
            return Err(bad(
                spec,
                flag,
                "expected KEY=START:STOP:N[:log] or KEY=a,b,c",
            ));
        }
        let items = split_list(v);
        if items.len() > 1 {
            if let Some(i) = items.iter().position(|s| s.is_empty()) {
                return Err(bad(
                    spec,
                    flag,
                    format!("value {} of the list is empty", i + 1),
                ));
            }
            return Ok(Self {
                key: key.into(),
                values: items.iter().map(|s| s.to_string()).collect(),
                log: false,
            });
        }
        let parts: Vec<&str> = v.split(':').collect();
        let ranged = matches!(parts.len(), 3 | 4) && !v.starts_with(['"', '\'', '[', '{']);
        if !ranged {
            return Ok(Self {
                key: key.into(),
                values: vec![v.to_string()],
                log: false,
            });
        }
        let (a, b) = (
            number(spec, flag, "START", parts[0])?,
            number(spec, flag, "STOP", parts[1])?,
        );
        let n: usize = match parts[2].trim().parse() {
            Ok(n) if (1..=1_000_000).contains(&n) => n,
            _ => {
                return Err(bad(
                    spec,
                    flag,
                    format!("N `{}` is not a count from 1 to 1000000", parts[2]),
                ))
            }
        };
        let log = match parts.get(3).map(|s| s.trim()) {
            None | Some("lin") => false,
            Some("log") => true,
            Some(o) => return Err(bad(spec, flag, format!("`{o}`: expected `log` or `lin`"))),
        };
        if n == 1 && a != b {
            return Err(bad(spec, flag, "N = 1 takes START = STOP"));
        }
        if log && !(a > 0.0 && b > 0.0) {
            return Err(bad(spec, flag, "a log grid needs START and STOP > 0"));
        }
        let at = |i: usize| -> f64 {
            if i == 0 {
                return a;
            }
            if i + 1 == n {
                return b;
            }
            let s = i as f64 / (n - 1) as f64;
            if log {
                10f64.powf(a.log10() + s * (b.log10() - a.log10()))
            } else {
                a + s * (b - a)
            }
        };
        // whole ends written as integers, a whole step: integer values
        let int = |s: &str| s.trim().parse::<i64>().ok();
        let values = match (int(parts[0]), int(parts[1])) {
            (Some(ia), Some(ib)) if !log && (n == 1 || (ib - ia) % (n as i64 - 1) == 0) => {
                let step = if n == 1 {
                    0
                } else {
                    (ib - ia) / (n as i64 - 1)
                };
                (0..n as i64).map(|i| (ia + i * step).to_string()).collect()
            }
            _ => (0..n).map(|i| literal(at(i))).collect(),
        };
        Ok(Self {
            key: key.into(),
            values,
            log,
        })
    }
}

/// A distribution to sample one key from (`--sample KEY=DIST`).
#[derive(Debug, Clone, PartialEq)]
pub enum Dist {
    /// `uniform:A:B`: uniform on [A, B).
    Uniform(f64, f64),
    /// `loguniform:A:B`: log-uniform on [A, B), A > 0.
    LogUniform(f64, f64),
    /// `normal:MEAN:STD`.
    Normal(f64, f64),
    /// `randint:A:B`: a whole number from A to B, both included (seeds, counts).
    RandInt(i64, i64),
    /// `choice:a,b,c`: one of the values, equally likely (TOML text: numbers,
    /// strings such as material names, arrays).
    Choice(Vec<String>),
}

/// One sampled key.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleAxis {
    /// The dotted key.
    pub key: String,
    /// Its distribution.
    pub dist: Dist,
}

impl SampleAxis {
    /// Parses `KEY=uniform:A:B`, `KEY=loguniform:A:B`, `KEY=normal:MEAN:STD`,
    /// `KEY=randint:A:B` or `KEY=choice:a,b,c`.
    pub fn parse(spec: &str) -> Result<Self, ConfigError> {
        let flag = "--sample";
        let usage = "expected KEY=uniform:A:B, loguniform:A:B, normal:MEAN:STD, randint:A:B or choice:a,b,c";
        let Some((key, v)) = spec.split_once('=').map(|(k, v)| (k.trim(), v.trim())) else {
            return Err(bad(spec, flag, usage));
        };
        let Some((kind, args)) = v.split_once(':') else {
            return Err(bad(spec, flag, usage));
        };
        if key.is_empty() {
            return Err(bad(spec, flag, usage));
        }
        let two = |names: [&str; 2]| -> Result<(f64, f64), ConfigError> {
            let p: Vec<&str> = args.split(':').collect();
            if p.len() != 2 {
                return Err(bad(
                    spec,
                    flag,
                    format!("{kind} takes {}:{}", names[0], names[1]),
                ));
            }
            Ok((
                number(spec, flag, names[0], p[0])?,
                number(spec, flag, names[1], p[1])?,
            ))
        };
        let dist = match kind.trim() {
            "uniform" => {
                let (a, b) = two(["A", "B"])?;
                if !(a < b) {
                    return Err(bad(spec, flag, "uniform needs A < B"));
                }
                Dist::Uniform(a, b)
            }
            "loguniform" => {
                let (a, b) = two(["A", "B"])?;
                if !(a > 0.0 && a < b) {
                    return Err(bad(spec, flag, "loguniform needs 0 < A < B"));
                }
                Dist::LogUniform(a, b)
            }
            "normal" => {
                let (m, s) = two(["MEAN", "STD"])?;
                if !(s > 0.0) {
                    return Err(bad(spec, flag, "normal needs STD > 0"));
                }
                Dist::Normal(m, s)
            }
            "randint" => {
                let p: Vec<&str> = args.split(':').collect();
                let ints: Option<Vec<i64>> = p.iter().map(|s| s.trim().parse().ok()).collect();
                match ints.as_deref() {
                    Some([a, b]) if a <= b => Dist::RandInt(*a, *b),
                    _ => return Err(bad(spec, flag, "randint takes A:B, whole numbers, A <= B")),
                }
            }
            "choice" => {
                let items = split_list(args);
                if items.iter().any(|s| s.is_empty()) {
                    return Err(bad(spec, flag, "choice takes a,b,c with no empty value"));
                }
                Dist::Choice(items.iter().map(|s| s.to_string()).collect())
            }
            o => {
                return Err(bad(
                    spec,
                    flag,
                    format!("unknown distribution `{o}`; {usage}"),
                ))
            }
        };
        Ok(Self {
            key: key.into(),
            dist,
        })
    }
}

/// What a sweep runs: the keys and, for each run, their values (TOML text).
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The swept keys.
    pub keys: Vec<String>,
    /// One list of values (in the order of `keys`) per run.
    pub points: Vec<Vec<String>>,
    /// For a grid, its axes (the first varies slowest); `None` for a sample.
    pub grid: Option<Vec<GridAxis>>,
}

impl Plan {
    /// The Cartesian product of the axes, the first axis slowest.
    pub fn grid(axes: &[GridAxis]) -> Result<Self, ConfigError> {
        if axes.is_empty() {
            return Err(ConfigError::new(
                "a sweep needs at least one --grid or --sample",
            ));
        }
        for (i, a) in axes.iter().enumerate() {
            if axes[..i].iter().any(|b| b.key == a.key) {
                return Err(ConfigError::new(format!(
                    "--grid {}: the key is swept twice",
                    a.key
                )));
            }
        }
        let total = axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
            .filter(|&n| n <= 10_000_000)
            .ok_or_else(|| ConfigError::new("the grid has more than 10,000,000 points"))?;
        let points = (0..total)
            .map(|mut k| {
                let mut p = vec![String::new(); axes.len()];
                for (j, a) in axes.iter().enumerate().rev() {
                    p[j] = a.values[k % a.values.len()].clone();
                    k /= a.values.len();
                }
                p
            })
            .collect();
        Ok(Self {
            keys: axes.iter().map(|a| a.key.clone()).collect(),
            points,
            grid: Some(axes.to_vec()),
        })
    }

    /// `n` points drawn from the distributions with a ChaCha8 generator
    /// seeded by `seed`, point by point and key by key in the order given: the
    /// same seed gives the same points on any machine and any number of jobs.
    pub fn sample(axes: &[SampleAxis], n: usize, seed: u64) -> Result<Self, ConfigError> {
        if axes.is_empty() {
            return Err(ConfigError::new(
                "a sweep needs at least one --grid or --sample",
            ));
        }
        if n == 0 || n > 10_000_000 {
            return Err(ConfigError::new(format!(
                "--samples {n}: expected a count from 1 to 10000000"
            )));
        }
        for (i, a) in axes.iter().enumerate() {
            if axes[..i].iter().any(|b| b.key == a.key) {
                return Err(ConfigError::new(format!(
                    "--sample {}: the key is sampled twice",
                    a.key
                )));
            }
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let unit = Uniform::new(0.0f64, 1.0).map_err(|e| ConfigError::new(e.to_string()))?;
        let std = Normal::new(0.0f64, 1.0).map_err(|e| ConfigError::new(e.to_string()))?;
        let points = (0..n)
            .map(|_| {
                axes.iter()
                    .map(|a| match &a.dist {
                        Dist::Uniform(lo, hi) => literal(lo + (hi - lo) * unit.sample(&mut rng)),
                        Dist::LogUniform(lo, hi) => {
                            let (l, h) = (lo.ln(), hi.ln());
                            literal((l + (h - l) * unit.sample(&mut rng)).exp())
                        }
                        Dist::Normal(m, s) => literal(m + s * std.sample(&mut rng)),
                        Dist::RandInt(lo, hi) => {
                            let span = (hi - lo) as f64 + 1.0;
                            let k = ((unit.sample(&mut rng) * span) as i64).min(hi - lo);
                            (lo + k).to_string()
                        }
                        Dist::Choice(v) => {
                            let k = ((unit.sample(&mut rng) * v.len() as f64) as usize)
                                .min(v.len() - 1);
                            v[k].clone()
                        }
                    })
                    .collect()
            })
            .collect();
        Ok(Self {
            keys: axes.iter().map(|a| a.key.clone()).collect(),
            points,
            grid: None,
        })
    }

    /// The overrides of run `i`.
    pub fn overrides(&self, i: usize) -> Vec<(String, String)> {
        self.keys
            .iter()
            .cloned()
            .zip(self.points[i].iter().cloned())
            .collect()
    }
}

/// An experiment and the plan to run it over.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The experiment's TOML text.
    pub text: String,
    /// Its file (error messages, and the folder files it names are read from).
    pub file: Option<PathBuf>,
    /// Overrides applied to every run, before the plan's (`--set`).
    pub fixed: Vec<(String, String)>,
    /// The plan.
    pub plan: Plan,
}

impl Sweep {
    /// Reads the experiment file.
    pub fn from_file(
        path: &Path,
        fixed: Vec<(String, String)>,
        plan: Plan,
    ) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
            place: None,
            file: Some(path.to_path_buf()),
            message: format!("cannot read experiment: {e}"),
        })?;
        Ok(Self {
            text,
            file: Some(path.to_path_buf()),
            fixed,
            plan,
        })
    }

    /// Every override of run `i`: the fixed ones, then the plan's.
    pub fn overrides(&self, i: usize) -> Vec<(String, String)> {
        let mut o = self.fixed.clone();
        o.extend(self.plan.overrides(i));
        o
    }

    /// Builds run `i` without running it: the check `forcectl sweep` makes
    /// of the first point before it starts (a key that is wrong everywhere
    /// is bad input, not a table of failures).
    pub fn check(&self, i: usize) -> Result<(), ConfigError> {
        let loaded = crate::load_str(&self.text, self.file.clone(), &self.overrides(i))?;
        crate::check(&loaded)
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Ran to its end.
    Done,
    /// A safety limit or a plant fault stopped it (`forcectl run`'s exit 3).
    Stopped,
    /// The overrides make an invalid experiment (exit 2): the reason says why.
    Invalid,
    /// Anything else failed (exit 1), e.g. writing its log.
    Failed,
    /// Cancelled (Ctrl-C) before its end: such rows are left out of the table.
    Interrupted,
}

impl Status {
    /// Its name in the table.
    pub fn name(self) -> &'static str {
        match self {
            Status::Done => "done",
            Status::Stopped => "stopped",
            Status::Invalid => "invalid",
            Status::Failed => "failed",
            Status::Interrupted => "interrupted",
        }
    }

    /// `forcectl run`'s exit code for a run that ended so.
    pub fn exit_code(self) -> i32 {
        match self {
            Status::Done => 0,
            Status::Stopped => 3,
            Status::Invalid => 2,
            Status::Failed => 1,
            Status::Interrupted => 130,
        }
    }
}

/// One run of a sweep.
#[derive(Debug, Clone)]
pub struct Row {
    /// Its index in the plan.
    pub index: usize,
    /// How it ended.
    pub status: Status,
    /// Why it was stopped or failed.
    pub reason: Option<String>,
    /// Its metrics (`None` when it could not run).
    pub metrics: Option<Metrics>,
    /// Wall time of the run (build, loop, log), s.
    pub wall_s: f64,
    /// Its MCAP log, when the sweep writes them.
    pub log: Option<PathBuf>,
}

/// Called after each run with its row and the count of runs finished.
pub type OnRow<'a> = dyn Fn(&Row, usize) + Sync + 'a;

/// Options of [`run`].
#[derive(Default)]
pub struct Options<'a> {
    /// Runs at once (0: one per core).
    pub jobs: usize,
    /// Write each run's MCAP log in this folder (`run-00042.mcap`).
    pub logs: Option<PathBuf>,
    /// Set to stop (Ctrl-C): runs not started are skipped, runs under way end
    /// at their next period and are left out.
    pub cancel: Option<&'a AtomicBool>,
    /// Called after each run with the row and the count of runs finished.
    pub on_row: Option<&'a OnRow<'a>>,
}

/// The rows of a sweep.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The runs that finished, in the plan's order.
    pub rows: Vec<Row>,
    /// The sweep was cancelled: some runs are missing.
    pub interrupted: bool,
}

/// The log file of run `i` of `n` in `dir`.
pub fn log_path(dir: &Path, i: usize, n: usize) -> PathBuf {
    let w = n.saturating_sub(1).max(1).to_string().len().max(5);
    dir.join(format!("run-{i:0w$}.mcap"))
}

/// Runs point `i` of the sweep: the same as `forcectl run FILE --set ...`
/// with the sweep's overrides (with no series kept).
pub fn run_one(s: &Sweep, i: usize, log: Option<PathBuf>, cancel: Option<&AtomicBool>) -> Row {
    let t0 = Instant::now();
    let result = crate::load_str(&s.text, s.file.clone(), &s.overrides(i))
        .map_err(Error::from)
        .and_then(|loaded| crate::build::build(&loaded).map_err(Error::from))
        .and_then(|built| {
            drive(
                built,
                RunOptions {
                    log: log.clone(),
                    // a sweep already keeps every core busy with its points
                    log_thread: false,
                    series: false,
                    progress: None,
                    cancel,
                    ..Default::default()
                },
            )
        });
    let wall_s = t0.elapsed().as_secs_f64();
    match result {
        Ok(r) => {
            let status = if r.cancelled {
                Status::Interrupted
            } else if r.stopped_by_safety {
                Status::Stopped
            } else {
                Status::Done
            };
            Row {
                index: i,
                status,
                reason: r.metrics.stopped.clone(),
                metrics: Some(r.metrics),
                wall_s,
                log: r.log,
            }
        }
        Err(e) => Row {
            index: i,
            status: if e.exit_code() == 2 {
                Status::Invalid
            } else {
                Status::Failed
            },
            reason: Some(e.to_string()),
            metrics: None,
            wall_s,
            log: None,
        },
    }
}

/// Runs the sweep on `opts.jobs` threads. The rows come back in the plan's
/// order whatever the number of jobs, and each equals the single run with the
/// same overrides.
pub fn run(s: &Sweep, opts: &Options) -> Outcome {
    let all: Vec<usize> = (0..s.plan.points.len()).collect();
    run_indices(s, &all, opts)
}

/// [`run`] on some of the plan's points (a batch of a Ray task): the rows of
/// `indices` in their order, each as in the whole sweep.
pub fn run_indices(s: &Sweep, indices: &[usize], opts: &Options) -> Outcome {
    let n = s.plan.points.len();
    let done = AtomicUsize::new(0);
    let cancelled = || opts.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let one = |i: usize| -> Option<Row> {
        if cancelled() {
            return None;
        }
        let log = opts.logs.as_ref().map(|d| log_path(d, i, n));
        let row = run_one(s, i, log, opts.cancel);
        if row.status == Status::Interrupted {
            return None;
        }
        let k = done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(f) = opts.on_row {
            f(&row, k);
        }
        Some(row)
    };
    let jobs = if opts.jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        opts.jobs
    };
    let rows: Vec<Option<Row>> = match rayon::ThreadPoolBuilder::new().num_threads(jobs).build() {
        // one task per run: runs differ in length (a stopped run is short)
        Ok(pool) => pool.install(|| {
            indices
                .par_iter()
                .with_max_len(1)
                .map(|&i| one(i))
                .collect()
        }),
        Err(_) => indices.iter().map(|&i| one(i)).collect(),
    };
    let rows: Vec<Row> = rows.into_iter().flatten().collect();
    Outcome {
        interrupted: rows.len() < indices.len(),
        rows,
    }
}

/// A table cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A real number.
    Real(f64),
    /// A whole number.
    Int(i64),
    /// Text.
    Text(String),
    /// Nothing (a metric a run does not have, a run with no metrics).
    Empty,
}

impl Cell {
    /// The cell as CSV text: reals as the shortest text that reads back as the
    /// same number.
    pub fn text(&self) -> String {
        match self {
            Cell::Real(x) if x.is_nan() => "nan".into(),
            Cell::Real(x) if x.is_infinite() => (if *x > 0.0 { "inf" } else { "-inf" }).into(),
            Cell::Real(x) => literal(*x),
            Cell::Int(i) => i.to_string(),
            Cell::Text(s) => s.clone(),
            Cell::Empty => String::new(),
        }
    }

    /// An override value (TOML text) as a cell: numbers as numbers, a quoted
    /// string as its contents, anything else (arrays) as its text.
    pub fn from_toml(v: &str) -> Cell {
        if let Ok(i) = v.parse::<i64>() {
            return Cell::Int(i);
        }
        if let Ok(x) = v.parse::<f64>() {
            return Cell::Real(x);
        }
        match toml_value(v) {
            Some(toml::Value::String(s)) => Cell::Text(s),
            _ => Cell::Text(v.to_string()),
        }
    }
}

/// A TOML value's text as a value.
fn toml_value(v: &str) -> Option<toml::Value> {
    let mut t: toml::Table = format!("v = {v}").parse().ok()?;
    t.remove("v")
}

/// The metrics as named cells, in the order of the metrics object.
pub fn metric_cells(m: &Metrics) -> Vec<(String, Cell)> {
    struct V(Vec<(String, Cell)>);
    impl Visitor<f64> for V {
        fn real(&mut self, name: &str, _: &str, value: f64) {
            self.0.push((name.into(), Cell::Real(value)));
        }
        fn reals(&mut self, name: &str, _: &str, values: &[f64]) {
            for (i, x) in values.iter().enumerate() {
                self.0.push((format!("{name}_{i}"), Cell::Real(*x)));
            }
        }
        fn flag(&mut self, name: &str, _: &str, value: bool) {
            self.0.push((name.into(), Cell::Int(value as i64)));
        }
        fn count(&mut self, name: &str, _: &str, value: u64) {
            self.0.push((name.into(), Cell::Int(value as i64)));
        }
        fn label(&mut self, name: &str, _: &str, value: &str, _: &'static [&'static str]) {
            self.0.push((name.into(), Cell::Text(value.into())));
        }
        fn labels(&mut self, name: &str, _: &str, values: &[&str]) {
            self.0.push((name.into(), Cell::Text(values.join(" "))));
        }
        fn text(&mut self, name: &str, _: &str, value: Option<&str>) {
            self.0.push((
                name.into(),
                value.map_or(Cell::Empty, |s| Cell::Text(s.into())),
            ));
        }
    }
    let mut v = V(Vec::new());
    m.visit(&mut v);
    v.0
}

/// A sweep's table: columns `run`, the swept keys, `status`, `exit_code`,
/// `reason`, `wall_s`, every metric (the union over the rows, in the
/// metrics object's order) and `log` when logs were written.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names.
    pub columns: Vec<String>,
    /// One row of cells per run.
    pub rows: Vec<Vec<Cell>>,
}

/// The table of `rows` of the sweep `s`.
pub fn table(s: &Sweep, rows: &[Row]) -> Table {
    let cells: Vec<Vec<(String, Cell)>> = rows
        .iter()
        .map(|r| r.metrics.as_ref().map(metric_cells).unwrap_or_default())
        .collect();
    let mut metrics: Vec<String> = Vec::new();
    for c in &cells {
        for (k, _) in c {
            if !metrics.contains(k) {
                metrics.push(k.clone());
            }
        }
    }
    // `stopped` duplicates `reason` for stopped runs: kept, as the metric it is
    let with_logs = rows.iter().any(|r| r.log.is_some());
    let mut columns = vec!["run".to_string()];
    columns.extend(s.plan.keys.iter().cloned());
    columns.extend(["status", "exit_code", "reason", "wall_s"].map(String::from));
    columns.extend(metrics.iter().cloned());
    if with_logs {
        columns.push("log".into());
    }
    let rows = rows
        .iter()
        .zip(cells)
        .map(|(r, c)| {
            let mut out = vec![Cell::Int(r.index as i64)];
            out.extend(s.plan.points[r.index].iter().map(|v| Cell::from_toml(v)));
            out.push(Cell::Text(r.status.name().into()));
            out.push(Cell::Int(r.status.exit_code() as i64));
            out.push(r.reason.clone().map_or(Cell::Empty, Cell::Text));
            out.push(Cell::Real(r.wall_s));
            for k in &metrics {
                out.push(
                    c.iter()
                        .find(|(n, _)| n == k)
                        .map_or(Cell::Empty, |(_, v)| v.clone()),
                );
            }
            if with_logs {
                out.push(
                    r.log
                        .as_ref()
                        .map_or(Cell::Empty, |p| Cell::Text(p.display().to_string())),
                );
            }
            out
        })
        .collect();
    Table { columns, rows }
}

impl Table {
    /// Writes the table as CSV (RFC 4180 quoting), a header line first.
    pub fn write_csv(&self, w: impl std::io::Write) -> Result<(), Error> {
        let io = |e: csv::Error| Error::Io {
            context: "cannot write the sweep table".into(),
            source: std::io::Error::other(e.to_string()),
        };
        let mut out = csv::Writer::from_writer(w);
        out.write_record(&self.columns).map_err(io)?;
        for r in &self.rows {
            out.write_record(r.iter().map(Cell::text)).map_err(io)?;
        }
        out.flush().map_err(|e| Error::Io {
            context: "cannot write the sweep table".into(),
            source: e,
        })
    }

    /// The index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }
}

/// A stability map's verdict on a run (`--metric status`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Verdict {
    /// Ran to its end in contact.
    Stable,
    /// Ran to its end but lost contact for longer than the limit.
    ContactLost,
    /// Stopped by a safety limit (a diverging run: force, rate, a non-finite state).
    Stopped,
    /// Could not run (invalid at that point, or failed).
    Failed,
}

impl Verdict {
    /// Every outcome, in the order of the map's legend.
    pub const ALL: [Verdict; 4] = [
        Verdict::Stable,
        Verdict::ContactLost,
        Verdict::Stopped,
        Verdict::Failed,
    ];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Stable => "stable",
            Verdict::ContactLost => "contact lost",
            Verdict::Stopped => "stopped",
            Verdict::Failed => "failed",
        }
    }

    /// The outcome of a row; `lost_after`: the contact-lost time (s) above
    /// which a run counts as having lost contact.
    pub fn of(row: &Row, lost_after: f64) -> Self {
        match (row.status, &row.metrics) {
            (Status::Stopped, _) => Verdict::Stopped,
            (Status::Done, Some(m)) if m.contact_lost_s > lost_after => Verdict::ContactLost,
            (Status::Done, Some(_)) => Verdict::Stable,
            _ => Verdict::Failed,
        }
    }
}

/// A map over two grid keys: which row is in which cell.
#[derive(Debug, Clone, PartialEq)]
pub struct MapGrid {
    /// The x axis (columns of the map).
    pub x: GridAxis,
    /// The y axis (rows of the map).
    pub y: GridAxis,
    /// `cells[iy][ix]`: the plan index of the run at (x_ix, y_iy).
    pub cells: Vec<Vec<usize>>,
}

/// The map of a grid plan over `x_key` × `y_key`: the plan must be a grid of
/// exactly these two keys (each cell is then one run).
pub fn map_grid(plan: &Plan, x_key: &str, y_key: &str) -> Result<MapGrid, ConfigError> {
    let Some(axes) = &plan.grid else {
        return Err(ConfigError::new(
            "--map needs a --grid over its two keys (a --sample has no cells)",
        ));
    };
    let find = |k: &str| {
        axes.iter().position(|a| a.key == k).ok_or_else(|| {
            ConfigError::new(format!("--map {x_key} {y_key}: `{k}` is not a --grid key"))
        })
    };
    let (ix, iy) = (find(x_key)?, find(y_key)?);
    if ix == iy {
        return Err(ConfigError::new(format!(
            "--map {x_key} {y_key}: two different keys are needed"
        )));
    }
    if axes.len() != 2 {
        return Err(ConfigError::new(format!(
            "--map {x_key} {y_key}: the grid sweeps {} keys; a map takes a grid of exactly its two (fix the others with --set)",
            axes.len()
        )));
    }
    let (nx, ny) = (axes[ix].values.len(), axes[iy].values.len());
    if nx < 2 || ny < 2 {
        return Err(ConfigError::new(format!(
            "--map {x_key} {y_key}: a map needs at least 2 values on each axis ({nx} × {ny})"
        )));
    }
    // the first axis varies slowest: index = i0 * n1 + i1
    let cells = (0..ny)
        .map(|y| {
            (0..nx)
                .map(|x| if ix == 0 { x * ny + y } else { y * nx + x })
                .collect()
        })
        .collect();
    Ok(MapGrid {
        x: axes[ix].clone(),
        y: axes[iy].clone(),
        cells,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_parse() {
        let g = GridAxis::parse("a.b=1e3:1e7:5:log").unwrap();
        assert_eq!(
            g.values,
            ["1000.0", "10000.0", "100000.0", "1000000.0", "10000000.0"]
        );
        assert!(g.log);
        let g = GridAxis::parse("a=0:1:3").unwrap();
        assert_eq!(g.values, ["0.0", "0.5", "1.0"]);
        assert_eq!(
            GridAxis::parse("n=5:20:4").unwrap().values,
            ["5", "10", "15", "20"]
        );
        let g = GridAxis::parse("environment.material=steel,\"rubber\",[1, 2]").unwrap();
        assert_eq!(g.values, ["steel", "\"rubber\"", "[1, 2]"]);
        assert_eq!(GridAxis::parse("k=3").unwrap().values, ["3"]);
        for (s, says) in [
            ("k", "expected KEY="),
            ("k=1:2:0", "not a count"),
            ("k=0:1:3:log", "START and STOP > 0"),
            ("k=1:x:3", "STOP `x`"),
            ("k=1:2:3:cubic", "expected `log`"),
            ("k=a,,b", "value 2 of the list is empty"),
        ] {
            let e = GridAxis::parse(s).unwrap_err().to_string();
            assert!(
                e.starts_with(&format!("--grid {s}: ")) && e.contains(says),
                "{s}: {e}"
            );
        }
    }

    #[test]
    fn a_grid_is_the_product_first_key_slowest() {
        let p = Plan::grid(&[
            GridAxis::parse("a=1,2").unwrap(),
            GridAxis::parse("b=x,y,z").unwrap(),
        ])
        .unwrap();
        assert_eq!(p.points.len(), 6);
        assert_eq!(p.points[0], ["1", "x"]);
        assert_eq!(p.points[2], ["1", "z"]);
        assert_eq!(p.points[3], ["2", "x"]);
        let m = map_grid(&p, "b", "a").unwrap();
        for (iy, row) in m.cells.iter().enumerate() {
            for (ix, &k) in row.iter().enumerate() {
                assert_eq!(
                    p.points[k],
                    [m.y.values[iy].clone(), m.x.values[ix].clone()]
                );
            }
        }
        assert!(Plan::grid(&[
            GridAxis::parse("a=1,2").unwrap(),
            GridAxis::parse("a=3").unwrap()
        ])
        .is_err());
    }

    #[test]
    fn samples_are_seeded_and_in_range() {
        let axes = [
            SampleAxis::parse("u=uniform:2:3").unwrap(),
            SampleAxis::parse("l=loguniform:1e3:1e7").unwrap(),
            SampleAxis::parse("n=normal:0.5:0.01").unwrap(),
            SampleAxis::parse("s=randint:1:3").unwrap(),
            SampleAxis::parse("m=choice:steel,rubber").unwrap(),
        ];
        let a = Plan::sample(&axes, 500, 7).unwrap();
        assert_eq!(a, Plan::sample(&axes, 500, 7).unwrap());
        assert_ne!(a.points, Plan::sample(&axes, 500, 8).unwrap().points);
        let col =
            |j: usize| -> Vec<f64> { a.points.iter().map(|p| p[j].parse().unwrap()).collect() };
        assert!(col(0).iter().all(|x| (2.0..3.0).contains(x)));
        assert!(col(1).iter().all(|x| (1e3..1e7).contains(x)));
        // log-uniform: about half the draws below the geometric middle 1e5
        let below = col(1).iter().filter(|x| **x < 1e5).count();
        assert!((200..300).contains(&below), "{below}");
        let mean = col(2).iter().sum::<f64>() / 500.0;
        assert!((mean - 0.5).abs() < 0.003, "{mean}");
        for k in [1.0, 2.0, 3.0] {
            assert!(col(3).contains(&k));
        }
        assert!(
            a.points.iter().any(|p| p[4] == "steel") && a.points.iter().any(|p| p[4] == "rubber")
        );
        for (s, says) in [
            ("u=uniform:3:2", "A < B"),
            ("u=loguniform:0:2", "0 < A < B"),
            ("u=normal:0:0", "STD > 0"),
            ("u=gamma:1:2", "unknown distribution `gamma`"),
            ("u=randint:1.5:2", "whole numbers"),
            ("u=uniform:1", "uniform takes A:B"),
        ] {
            let e = SampleAxis::parse(s).unwrap_err().to_string();
            assert!(
                e.starts_with(&format!("--sample {s}: ")) && e.contains(says),
                "{s}: {e}"
            );
        }
    }

    #[test]
    fn literals_round_trip() {
        for x in [0.1, 1e-7, 3.0, 1234567.891, 1e300, -2.5e-12] {
            let t = literal(x);
            let back: f64 = match toml_value(&t) {
                Some(toml::Value::Float(f)) => f,
                o => panic!("{t}: {o:?}"),
            };
            assert_eq!(back.to_bits(), x.to_bits(), "{t}");
        }
    }
}
