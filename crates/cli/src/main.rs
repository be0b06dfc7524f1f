//! The `forcectl` command-line tool (see INTERFACE.md).

mod fuzzy;
#[cfg(feature = "parquet")]
mod parquet_table;
mod report;
mod sim_device;
mod sweep;

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{Parser, Subcommand};
use forcectl::config::overrides;
use forcectl::experiment::metrics::Metrics;
use forcectl::experiment::{run, RunOptions};
use forcectl::load_file;

#[derive(Parser)]
#[command(
    name = "forcectl",
    version,
    about = "Robot force/position control: run and check experiments"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run an experiment, write an MCAP log and print the metrics.
    Run {
        /// The experiment (TOML).
        experiment: PathBuf,
        /// The log to write (default: EXPERIMENT-STEM.mcap in the current folder).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Print the metrics as one JSON object on stdout.
        #[arg(long)]
        json: bool,
        /// No progress bar.
        #[arg(short, long)]
        quiet: bool,
        /// Override one TOML value by dotted path, e.g. --set controller.pd.kd=300.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Compression of the log's chunks: zstd (smallest), lz4 (fastest) or none;
        /// auto: zstd (chunks are compressed on the log's own thread, beside the loop).
        #[arg(long, default_value = "auto", value_name = "ALGORITHM",
              value_parser = ["auto", "zstd", "lz4", "none"])]
        compression: String,
    },
    /// Validate an experiment without running it: build it (every value,
    /// every file it names), then stop.
    Check {
        /// The experiment (TOML).
        experiment: PathBuf,
        /// Override one TOML value by dotted path.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Warn when the tool starts farther than this from the surface, m.
        #[arg(long, default_value_t = 0.05, value_name = "M")]
        max_gap: f64,
    },
    /// Evaluate or plot a fuzzy system (.toml, fuzzylite .fll or MATLAB .fis).
    Fuzzy {
        #[command(subcommand)]
        command: FuzzyCommand,
    },
    /// Start a device simulator that speaks the device's real protocol
    /// (netft, ft300, cia402, ur) and print where it listens.
    SimDevice(sim_device::Options),
    /// Run an experiment over a grid or a seeded sample of overrides, in
    /// parallel: a CSV table of one row per run, optionally a stability map.
    Sweep(sweep::Args),
    /// Recompute the metrics from logs written by `run` (side by side for
    /// several), and draw one figure that overlays the runs: force, position,
    /// their errors and the controller's internals.
    Report {
        /// The logs (MCAP), one or more.
        #[arg(required = true, value_name = "LOG")]
        logs: Vec<PathBuf>,
        /// Draw the figure here (PNG, or SVG when the name ends in .svg).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Print the metrics as JSON on stdout: one object for one log, an
        /// array of {log, label, metrics} for several.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Subcommand)]
enum FuzzyCommand {
    /// Print the output(s) of a fuzzy system for one value per input, one line per output.
    Eval {
        /// The fuzzy system: .toml (forcectl's schema), .fll (fuzzylite) or .fis (MATLAB).
        file: PathBuf,
        /// One value per input, in the order of the file.
        #[arg(value_name = "X", allow_negative_numbers = true)]
        inputs: Vec<String>,
        /// Print `name = value` instead of the bare values.
        #[arg(long)]
        names: bool,
        /// Also print the rules that fired and their strengths.
        #[arg(long)]
        fired: bool,
        /// Evaluate .fll with fuzzylite's semantics and .fis with MATLAB's on
        /// the fuzzylite engine (every FLL term, hedge, norm, activation, rule
        /// blocks, Linear / MATLAB `linear` outputs, NaN defaults, lock-previous).
        #[arg(long, conflicts_with = "fired")]
        lite: bool,
    },
    /// Draw the membership functions of every variable and, for two inputs,
    /// the control surface (one input: the control curve). PNG, or SVG by extension.
    Plot {
        /// The fuzzy system: .toml, .fll or .fis.
        file: PathBuf,
        /// The image to write (.png or .svg).
        #[arg(short, long, default_value = "surface.png")]
        output: PathBuf,
        /// Grid points per input axis of the control surface.
        #[arg(long, default_value_t = 101)]
        grid: usize,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match real_main(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

/// An image or log to write at `out` needs its folder (exit 2 if it is missing).
pub(crate) fn output_folder(out: &std::path::Path) -> Result<(), forcectl::Error> {
    match out.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => Err(forcectl::Error::Config(
            forcectl::config::ConfigError::new(format!(
                "cannot write {}: the folder {} does not exist",
                out.display(),
                dir.display()
            )),
        )),
        _ => Ok(()),
    }
}

fn parse_sets(set: &[String]) -> Result<Vec<(String, String)>, forcectl::Error> {
    set.iter()
        .map(|s| overrides::parse(s).map_err(forcectl::Error::from))
        .collect()
}

fn real_main(cli: Cli) -> Result<ExitCode, forcectl::Error> {
    match cli.command {
        Command::Sweep(a) => sweep::run(a),
        Command::SimDevice(o) => {
            sim_device::run(&o)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Report { logs, output, json } => {
            if let Some(out) = &output {
                output_folder(out)?;
            }
            let mut runs = Vec::with_capacity(logs.len());
            for log in &logs {
                // a file that is not a readable log is bad input (exit 2)
                let r = forcectl::experiment::report::report(log).map_err(|e| match e {
                    forcectl::Error::Log(e) => {
                        forcectl::Error::Config(forcectl::config::ConfigError::new(e.to_string()))
                    }
                    other => other,
                })?;
                if r.truncated {
                    eprintln!(
                        "warning: {} was cut short (a killed run); these are its complete chunks",
                        log.display()
                    );
                }
                for d in &r.damaged {
                    eprintln!(
                        "warning: {}: left out {d}; the metrics are those of the rest",
                        log.display()
                    );
                }
                runs.push(r);
            }
            let paths: Vec<&std::path::Path> = logs.iter().map(PathBuf::as_path).collect();
            let labels = forcectl::experiment::report::labels(&paths, &runs);
            if json {
                let text = if runs.len() == 1 {
                    serde_json::to_string(&runs[0].metrics)
                } else {
                    let all: Vec<serde_json::Value> = runs
                        .iter()
                        .zip(&labels)
                        .zip(&logs)
                        .map(|((r, l), p)| {
                            serde_json::json!({
                                "log": p.display().to_string(),
                                "label": l,
                                "metrics": r.metrics,
                            })
                        })
                        .collect();
                    serde_json::to_string(&all)
                };
                println!("{}", text.unwrap_or_else(|_| "{}".into()));
            } else if runs.len() == 1 {
                print_table(&runs[0].metrics);
            } else {
                for (i, (l, p)) in labels.iter().zip(&logs).enumerate() {
                    println!("run {}: {l} ({})", i + 1, p.display());
                }
                // the labels head the columns when they are short
                let short = labels.iter().all(|l| l.chars().count() <= 28);
                let columns: Vec<(String, Vec<Row>)> = runs
                    .iter()
                    .zip(&labels)
                    .enumerate()
                    .map(|(i, (r, l))| {
                        let head = if short {
                            l.clone()
                        } else {
                            format!("run {}", i + 1)
                        };
                        (head, metric_rows(&r.metrics))
                    })
                    .collect();
                print_columns(&columns);
            }
            if let Some(out) = output {
                let (w, h) = report::plot(&runs, &labels, &out)?;
                if !json {
                    println!("plot: {} ({w}×{h} px)", out.display());
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Fuzzy { command } => {
            match command {
                FuzzyCommand::Eval {
                    file,
                    inputs,
                    names,
                    fired,
                    lite,
                } => {
                    if lite {
                        fuzzy::eval_lite(&file, &inputs, names)?
                    } else {
                        fuzzy::eval(&file, &inputs, names, fired)?
                    }
                }
                FuzzyCommand::Plot { file, output, grid } => {
                    fuzzy::plot(&file, &output, grid)?;
                    println!("{}", output.display());
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Check {
            experiment,
            set,
            max_gap,
        } => {
            let loaded = load_file(&experiment, &parse_sets(&set)?)?;
            let pose = forcectl::experiment::check_pose(&loaded)?;
            let name = loaded.experiment.name.as_deref().unwrap_or("experiment");
            println!("{}: ok ({name})", experiment.display());
            let xyz = |v: &[f64]| {
                v.iter()
                    .map(|x| format!("{x:.4}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            println!(
                "tool at the start: base [{}] m, task [{}] m",
                xyz(&pose.base),
                xyz(&pose.task)
            );
            let axis = ["x", "y", "z"].get(pose.force_axis).copied().unwrap_or("?");
            match pose.gap {
                Some(g) if g.abs() <= 1e-6 => {
                    println!("distance to the surface: 0 m (touching; force axis: task {axis})");
                }
                Some(g) if g < 0.0 => {
                    println!("distance to the surface: {g:.4} m (inside the material)");
                    eprintln!(
                        "warning: the tool starts {:.1} mm inside the material: the first period will see a force of stiffness × depth",
                        -g * 1e3
                    );
                }
                Some(g) => {
                    println!(
                        "distance to the surface: {g:.4} m along its normal (force axis: task {axis})"
                    );
                    if g > max_gap {
                        eprintln!(
                            "warning: the tool starts {g:.3} m from the surface, more than --max-gap {max_gap} m"
                        );
                    }
                }
                None => println!("distance to the surface: unknown (no simulated surface)"),
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Run {
            experiment,
            output,
            json,
            quiet,
            set,
            compression,
        } => {
            let loaded = load_file(&experiment, &parse_sets(&set)?)?;
            // one of the parser's choices; "auto" is None
            let compression = compression.parse().ok();
            let out = output.unwrap_or_else(|| {
                let stem = experiment
                    .file_stem()
                    .map_or_else(|| "run".into(), |s| s.to_string_lossy().into_owned());
                PathBuf::from(format!("{stem}.mcap"))
            });
            output_folder(&out)?;
            // Ctrl-C stops the loop at the next period; the log is finished cleanly.
            let cancel: &'static AtomicBool = Box::leak(Box::new(AtomicBool::new(false)));
            if let Err(e) = ctrlc::set_handler(move || cancel.store(true, Ordering::SeqCst)) {
                eprintln!("warning: cannot install the Ctrl-C handler: {e}");
            }
            let show_bar =
                !quiet && std::io::stdout().is_terminal() && std::io::stderr().is_terminal();
            let bar = show_bar.then(|| {
                let b = indicatif::ProgressBar::new(0);
                b.set_style(
                    indicatif::ProgressStyle::with_template(
                        "{spinner} [{bar:40}] {pos}/{len} steps {elapsed_precise} ETA {eta}",
                    )
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                    .progress_chars("=> "),
                );
                b
            });
            let mut progress = |done: usize, total: usize| {
                if let Some(b) = &bar {
                    b.set_length(total as u64);
                    b.set_position(done as u64);
                }
            };
            let result = run(
                &loaded,
                RunOptions {
                    log: Some(out.clone()),
                    compression,
                    log_thread: true,
                    series: false,
                    progress: Some(&mut progress),
                    cancel: Some(cancel),
                },
            )?;
            if let Some(b) = &bar {
                b.finish_and_clear();
            }
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&result.metrics).unwrap_or_else(|_| "{}".into())
                );
            } else {
                print_table(&result.metrics);
                println!("log: {}", out.display());
            }
            if result.stopped_by_safety {
                eprintln!(
                    "stopped: {}",
                    result.metrics.stopped.as_deref().unwrap_or("safety limit")
                );
                return Ok(ExitCode::from(3));
            }
            if result.cancelled {
                eprintln!("interrupted: the log holds the run up to the interruption");
                return Ok(ExitCode::from(130));
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// A metric as text: its name, value and unit.
type Row = (String, String, &'static str);

fn print_table(m: &Metrics) {
    let rows = metric_rows(m);
    let w = rows.iter().map(|r| r.0.len()).max().unwrap_or(0).max(6);
    println!("{:<w$} {:>16} unit", "metric", "value");
    for (k, v, u) in rows {
        println!("{k:<w$} {v:>16} {u}");
    }
}

/// Several runs' metrics side by side: a row per metric (every metric any
/// run has, `-` where a run has none), a column per run.
fn print_columns(columns: &[(String, Vec<Row>)]) {
    let mut names: Vec<(&str, &str)> = Vec::new();
    for (_, rows) in columns {
        for (k, _, u) in rows {
            if !names.iter().any(|(n, _)| n == k) {
                names.push((k, u));
            }
        }
    }
    let w = names.iter().map(|r| r.0.len()).max().unwrap_or(0).max(6);
    let cw: Vec<usize> = columns
        .iter()
        .map(|(h, rows)| {
            rows.iter()
                .map(|r| r.1.chars().count())
                .chain([h.chars().count(), 12])
                .max()
                .unwrap_or(12)
        })
        .collect();
    let mut head = format!("{:<w$}", "metric");
    for ((h, _), c) in columns.iter().zip(&cw) {
        head += &format!(" {h:>c$}");
    }
    println!("{head} unit");
    for (k, u) in names {
        let mut line = format!("{k:<w$}");
        for ((_, rows), c) in columns.iter().zip(&cw) {
            let v = rows.iter().find(|r| r.0 == k).map_or("-", |r| r.1.as_str());
            line += &format!(" {v:>c$}");
        }
        println!("{line} {u}");
    }
}

fn metric_rows(m: &Metrics) -> Vec<Row> {
    let real = |x: f64| format!("{x:.6}");
    let mut rows: Vec<Row> = vec![
        ("force_error_norm".into(), real(m.force_error_norm), "N"),
        ("force_error_max".into(), real(m.force_error_max), "N"),
        ("force_error_rms".into(), real(m.force_error_rms), "N"),
        ("force_sse".into(), real(m.force_sse), "N²"),
    ];
    if let (Some(n), Some(x)) = (m.measured_force_error_norm, m.measured_force_error_max) {
        rows.push(("measured_force_error_norm".into(), real(n), "N"));
        rows.push(("measured_force_error_max".into(), real(x), "N"));
    }
    rows.extend([
        (
            "position_error_norm".into(),
            real(m.position_error_norm),
            "m",
        ),
        (
            "position_error_max".into(),
            format!("{:.6e}", m.position_error_max),
            "m",
        ),
        (
            "position_error_rms".into(),
            format!("{:.6e}", m.position_error_rms),
            "m",
        ),
        (
            "window_samples".into(),
            m.window_samples.to_string(),
            "samples",
        ),
        (
            "contact_lost_s".into(),
            format!("{:.3}", m.contact_lost_s),
            "s",
        ),
        ("steps".into(), m.steps.to_string(), "periods"),
        (
            "stopped".into(),
            m.stopped.clone().unwrap_or_else(|| "-".into()),
            "",
        ),
        ("force_source".into(), m.force_source.name().into(), ""),
    ]);
    for (k, v) in &m.extra {
        let (text, unit) = extra_cell(k, *v);
        rows.push((k.clone(), text, unit));
    }
    rows
}

/// A controller figure as text, with its unit from its name's suffix
/// (`_us`: µs, `_s`: s, `_steps`: periods, `_fraction`: 1): whole numbers
/// (counts, maxima of counts) print without decimals.
fn extra_cell(name: &str, v: f64) -> (String, &'static str) {
    let unit = if name.ends_with("_us") {
        "µs"
    } else if name.ends_with("_steps") {
        "periods"
    } else if name.ends_with("_s") {
        "s"
    } else if name.ends_with("_fraction") {
        "1"
    } else if name.contains("force") {
        "N"
    } else {
        ""
    };
    let text = if v.is_finite() && v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{v:.0}")
    } else {
        format!("{v:.6}")
    };
    (text, unit)
}
