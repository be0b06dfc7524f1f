//! `forcectl sweep EXPERIMENT.toml --grid KEY=START:STOP:N[:log] ... | --sample KEY=DIST ... --samples N
//! [--seed S] [--jobs J] [-o TABLE.csv] [-o MAP.png|MAP.svg --map X_KEY Y_KEY [--metric M]] [--logs DIR]`.
//! The engine is `forcectl::experiment::sweep`; this file parses, shows
//! progress, writes the table and draws the map.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use forcectl::config::ConfigError;
use forcectl::experiment::sweep::{self, GridAxis, MapGrid, Plan, Row, SampleAxis, Sweep, Verdict};

/// `forcectl sweep`.
#[derive(clap::Args)]
pub struct Args {
    /// The experiment (TOML).
    experiment: PathBuf,
    /// A swept key: KEY=START:STOP:N (linear, ends included), KEY=START:STOP:N:log,
    /// KEY=a,b,c (a list: numbers, names such as materials, arrays) or
    /// KEY=VALUE. KEY is a --set key; KEY[i] sets element i of an array
    /// (controller.impedance.stiffness[0]). Several --grid: their product.
    #[arg(long, value_name = "KEY=VALUES")]
    grid: Vec<String>,
    /// A sampled key: KEY=uniform:A:B, loguniform:A:B, normal:MEAN:STD,
    /// randint:A:B or choice:a,b,c (with --samples).
    #[arg(long, value_name = "KEY=DIST")]
    sample: Vec<String>,
    /// Runs of a --sample sweep.
    #[arg(long, value_name = "N")]
    samples: Option<usize>,
    /// Seed of the --sample draws (the same seed, the same runs).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Runs at once (default: one per core).
    #[arg(short, long, default_value_t = 0, value_name = "J")]
    jobs: usize,
    /// Outputs, by extension: the table (.csv, and/or .parquet; default: CSV
    /// on stdout) and, with --map, the map (.png or .svg). May be repeated.
    #[arg(short, long, value_name = "FILE")]
    output: Vec<PathBuf>,
    /// Write each run's MCAP log in this folder (run-00000.mcap ...; the
    /// table's `log` column names them).
    #[arg(long, value_name = "DIR")]
    logs: Option<PathBuf>,
    /// Override one TOML value in every run.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Draw a map over two --grid keys (x, then y).
    #[arg(long, num_args = 2, value_names = ["X_KEY", "Y_KEY"])]
    map: Option<Vec<String>>,
    /// What the map shows: `status` (stable / contact lost / stopped /
    /// failed) or a metric (force_error_norm, force_error_max, ...).
    #[arg(long, default_value = "status", value_name = "M")]
    metric: String,
    /// Contact lost for longer than this (s) counts as `contact lost` in a status map.
    #[arg(long, default_value_t = 0.5, value_name = "S")]
    lost_after: f64,
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
}

fn config(m: impl Into<String>) -> forcectl::Error {
    forcectl::Error::Config(ConfigError::new(m))
}

fn ext(p: &Path) -> String {
    p.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// The metric names every run has (a map of another name is checked after the runs).
const METRICS: &[&str] = &[
    "force_error_norm",
    "force_error_max",
    "force_sse",
    "force_error_rms",
    "position_error_norm",
    "position_error_max",
    "position_error_rms",
    "window_samples",
    "contact_lost_s",
    "steps",
    "measured_force_error_norm",
    "measured_force_error_max",
    "wall_s",
];

pub fn run(a: Args) -> Result<ExitCode, forcectl::Error> {
    let fixed = crate::parse_sets(&a.set)?;
    let plan = match (a.grid.is_empty(), a.sample.is_empty()) {
        (false, true) => {
            if a.samples.is_some() {
                return Err(config("--samples goes with --sample, not --grid"));
            }
            let axes: Result<Vec<GridAxis>, _> =
                a.grid.iter().map(|g| GridAxis::parse(g)).collect();
            Plan::grid(&axes?)?
        }
        (true, false) => {
            let axes: Result<Vec<SampleAxis>, _> =
                a.sample.iter().map(|g| SampleAxis::parse(g)).collect();
            let n = a
                .samples
                .ok_or_else(|| config("--sample needs --samples N (the number of runs)"))?;
            Plan::sample(&axes?, n, a.seed)?
        }
        (false, false) => return Err(config("give --grid or --sample, not both")),
        (true, true) => return Err(config("a sweep needs --grid KEY=... or --sample KEY=DIST")),
    };
    let (mut table_out, mut map_out, mut parquet_out) = (None, None, None);
    for o in &a.output {
        crate::output_folder(o)?;
        let slot = match ext(o).as_str() {
            "csv" => &mut table_out,
            "png" | "svg" => &mut map_out,
            #[cfg(feature = "parquet")]
            "parquet" => &mut parquet_out,
            #[cfg(not(feature = "parquet"))]
            "parquet" => {
                return Err(config(format!(
                    "-o {}: this forcectl was built without its `parquet` feature; write .csv",
                    o.display()
                )))
            }
            _ => {
                return Err(config(format!(
                    "-o {}: expected a .csv or .parquet table or a .png/.svg map",
                    o.display()
                )))
            }
        };
        if slot.replace(o.clone()).is_some() {
            return Err(config(format!(
                "-o {}: a second output of that kind",
                o.display()
            )));
        }
    }
    let map = match (&a.map, &map_out) {
        (Some(k), Some(_)) => Some(sweep::map_grid(&plan, &k[0], &k[1])?),
        (Some(_), None) => return Err(config("--map needs -o MAP.png or -o MAP.svg")),
        (None, Some(o)) => {
            return Err(config(format!(
                "-o {}: an image is a map: give --map X_KEY Y_KEY",
                o.display()
            )))
        }
        (None, None) => None,
    };
    if map.is_some() && a.metric != "status" && !METRICS.contains(&a.metric.as_str()) {
        eprintln!(
            "warning: --metric {}: not one of every run's metrics; looked for after the runs",
            a.metric
        );
    }
    if let Some(d) = &a.logs {
        std::fs::create_dir_all(d).map_err(|e| forcectl::Error::Io {
            context: format!("cannot create the logs folder {}", d.display()),
            source: e,
        })?;
    }
    let s = Sweep::from_file(&a.experiment, fixed, plan)?;
    // a key wrong at every point is bad input, not a table of failures
    s.check(0).map_err(|e| {
        let at: Vec<String> = s
            .plan
            .overrides(0)
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        let mut e = e;
        e.message = format!("{} (the sweep's first run: {})", e.message, at.join(" "));
        forcectl::Error::Config(e)
    })?;

    let n = s.plan.points.len();
    let jobs = if a.jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        a.jobs
    };
    let cancel: &'static AtomicBool = Box::leak(Box::new(AtomicBool::new(false)));
    if let Err(e) = ctrlc::set_handler(move || cancel.store(true, Ordering::SeqCst)) {
        eprintln!("warning: cannot install the Ctrl-C handler: {e}");
    }
    let bar = (!a.quiet && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(n as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{bar:40}] {pos}/{len} runs {elapsed_precise} ETA {eta} {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b
    });
    let on_row = |r: &Row, done: usize| {
        if let Some(b) = &bar {
            b.set_position(done as u64);
            if r.status != sweep::Status::Done {
                b.set_message(format!("run {}: {}", r.index, r.status.name()));
            }
        }
    };
    let t0 = Instant::now();
    let out = sweep::run(
        &s,
        &sweep::Options {
            jobs,
            logs: a.logs.clone(),
            cancel: Some(cancel),
            on_row: Some(&on_row),
        },
    );
    let wall = t0.elapsed().as_secs_f64();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let table = sweep::table(&s, &out.rows);
    #[cfg(feature = "parquet")]
    if let Some(p) = &parquet_out {
        crate::parquet_table::write(&table, p)?;
    }
    #[cfg(not(feature = "parquet"))]
    let _: &Option<PathBuf> = &parquet_out;
    match &table_out {
        Some(p) => {
            let f = std::fs::File::create(p).map_err(|e| forcectl::Error::Io {
                context: format!("cannot write {}", p.display()),
                source: e,
            })?;
            table.write_csv(std::io::BufWriter::new(f))?;
        }
        None if parquet_out.is_none() => table.write_csv(std::io::stdout().lock())?,
        None => {}
    }
    let count = |st: sweep::Status| out.rows.iter().filter(|r| r.status == st).count();
    eprintln!(
        "{} of {n} runs in {wall:.2} s ({:.1} runs/s, {jobs} jobs): {} done, {} stopped, {} invalid, {} failed{}",
        out.rows.len(),
        out.rows.len() as f64 / wall.max(1e-9),
        count(sweep::Status::Done),
        count(sweep::Status::Stopped),
        count(sweep::Status::Invalid),
        count(sweep::Status::Failed),
        table_out
            .as_ref()
            .map_or(String::new(), |p| format!("; table: {}", p.display()))
    );
    if out.interrupted {
        eprintln!(
            "interrupted: the table holds the {} runs that finished",
            out.rows.len()
        );
        return Ok(ExitCode::from(130));
    }
    if let (Some(m), Some(img)) = (&map, &map_out) {
        let cells = map_cells(m, &out.rows, &a.metric, a.lost_after)?;
        draw_map(m, &cells, &a.metric, &s, img)?;
        if table_out.is_some() {
            print_map(m, &cells, &a.metric);
        }
        eprintln!("map: {}", img.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// A map cell: a verdict, or a metric's value with the run's verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MapCell {
    /// `--metric status`.
    Verdict(Verdict),
    /// A metric (NaN when the run has none), and the run's verdict.
    Value(f64, Verdict),
}

/// The cells of the map, `[iy][ix]`.
fn map_cells(
    m: &MapGrid,
    rows: &[Row],
    metric: &str,
    lost_after: f64,
) -> Result<Vec<Vec<MapCell>>, forcectl::Error> {
    let by_index = |i: usize| rows.iter().find(|r| r.index == i);
    let mut seen = metric == "status" || metric == "wall_s";
    let cells: Vec<Vec<MapCell>> = m
        .cells
        .iter()
        .map(|row| {
            row.iter()
                .map(|&i| {
                    let r = by_index(i);
                    let v = r.map_or(Verdict::Failed, |r| Verdict::of(r, lost_after));
                    if metric == "status" {
                        return MapCell::Verdict(v);
                    }
                    let x = r.and_then(|r| {
                        if metric == "wall_s" {
                            return Some(r.wall_s);
                        }
                        let cells = sweep::metric_cells(r.metrics.as_ref()?);
                        cells
                            .into_iter()
                            .find(|(k, _)| k == metric)
                            .map(|(_, c)| match c {
                                sweep::Cell::Real(x) => x,
                                sweep::Cell::Int(i) => i as f64,
                                _ => f64::NAN,
                            })
                    });
                    seen |= x.is_some();
                    MapCell::Value(x.unwrap_or(f64::NAN), v)
                })
                .collect()
        })
        .collect();
    if !seen {
        return Err(config(format!(
            "--metric {metric}: no run has this metric (the table's columns name them; `status` maps the outcome)"
        )));
    }
    Ok(cells)
}

/// A grid value as a short label: numbers to 4 significant digits.
fn label(v: &str) -> String {
    match v.parse::<f64>() {
        Ok(x) if x != 0.0 && (x.abs() >= 1e4 || x.abs() < 1e-3) => {
            let s = format!("{x:.2e}");
            s.replace(".00e", "e")
        }
        Ok(x) => {
            let digits = if x == 0.0 {
                0
            } else {
                x.abs().log10().floor() as i32
            };
            let decimals = (3 - digits).max(0) as usize;
            let s = format!("{x:.decimals$}");
            if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.').to_string()
            } else {
                s
            }
        }
        Err(_) => v.trim_matches('"').to_string(),
    }
}

fn verdict_color(v: Verdict) -> RGBColor {
    match v {
        Verdict::Stable => RGBColor(46, 160, 67),
        Verdict::ContactLost => RGBColor(240, 160, 30),
        Verdict::Stopped => RGBColor(210, 40, 40),
        Verdict::Failed => RGBColor(120, 120, 120),
    }
}

/// The map as text on stdout (a row per y value, top = largest).
fn print_map(m: &MapGrid, cells: &[Vec<MapCell>], metric: &str) {
    println!(
        "map of {metric}: rows {} (y), columns {} (x)",
        m.y.key, m.x.key
    );
    let w = 12;
    print!("{:>w$}", "y \\ x");
    for x in &m.x.values {
        print!(" {:>w$}", label(x));
    }
    println!();
    for (iy, row) in cells.iter().enumerate().rev() {
        print!("{:>w$}", label(&m.y.values[iy]));
        for c in row {
            let t = match c {
                MapCell::Verdict(v) => v.name().to_string(),
                MapCell::Value(x, Verdict::Stable | Verdict::ContactLost) => format!("{x:.4e}"),
                MapCell::Value(_, v) => v.name().to_string(),
            };
            print!(" {t:>w$}");
        }
        println!();
    }
}

fn draw_error(out: &Path, e: impl std::fmt::Display) -> forcectl::Error {
    forcectl::Error::Io {
        context: format!("cannot draw {}", out.display()),
        source: std::io::Error::other(e.to_string()),
    }
}

/// Image size of a map, px.
pub const MAP_SIZE: (u32, u32) = (1000, 760);

fn draw_map(
    m: &MapGrid,
    cells: &[Vec<MapCell>],
    metric: &str,
    s: &Sweep,
    out: &Path,
) -> Result<(), forcectl::Error> {
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, crate::fuzzy::FONT);
    let name = s
        .file
        .as_ref()
        .and_then(|f| f.file_name())
        .map_or_else(|| "experiment".into(), |f| f.to_string_lossy().into_owned());
    if ext(out) == "svg" {
        let root = SVGBackend::new(out, MAP_SIZE).into_drawing_area();
        draw_map_on(&root, m, cells, metric, &name).map_err(|e| draw_error(out, e))?;
        root.present().map_err(|e| draw_error(out, e))?;
    } else {
        let root = BitMapBackend::new(out, MAP_SIZE).into_drawing_area();
        draw_map_on(&root, m, cells, metric, &name).map_err(|e| draw_error(out, e))?;
        root.present().map_err(|e| draw_error(out, e))?;
    }
    Ok(())
}

fn draw_map_on<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    m: &MapGrid,
    cells: &[Vec<MapCell>],
    metric: &str,
    name: &str,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (main, side) = root.split_horizontally(MAP_SIZE.0 - 200);
    let (nx, ny) = (m.x.values.len() as i32, m.y.values.len() as i32);
    // the colour scale of a metric: over the finite values of runs that ran
    // to their end; in decades when they are positive and span more than two
    let vals: Vec<f64> = cells
        .iter()
        .flatten()
        .filter_map(|c| match c {
            MapCell::Value(x, Verdict::Stable | Verdict::ContactLost) if x.is_finite() => Some(*x),
            _ => None,
        })
        .collect();
    let (lo, hi) = vals
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    let log = lo > 0.0 && hi / lo > 100.0;
    let scale = |x: f64| if log { x.log10() } else { x };
    let (slo, shi) = (scale(lo), scale(hi));
    let unit = |x: f64| {
        if shi > slo {
            ((scale(x) - slo) / (shi - slo)).clamp(0.0, 1.0)
        } else {
            0.5
        }
    };
    let caption = if metric == "status" {
        format!("{name}: outcome")
    } else {
        format!(
            "{name}: {metric}{}",
            if log { " (log colour scale)" } else { "" }
        )
    };
    let mut chart = ChartBuilder::on(&main)
        .caption(caption, ("sans-serif", 20))
        .margin(14)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d((0..nx - 1).into_segmented(), (0..ny - 1).into_segmented())
        .map_err(e)?;
    let xl = |v: &SegmentValue<i32>| match v {
        SegmentValue::CenterOf(i) if (0..nx).contains(i) => label(&m.x.values[*i as usize]),
        _ => String::new(),
    };
    let yl = |v: &SegmentValue<i32>| match v {
        SegmentValue::CenterOf(i) if (0..ny).contains(i) => label(&m.y.values[*i as usize]),
        _ => String::new(),
    };
    let decades = |a: &GridAxis| if a.log { " (log grid)" } else { "" };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(nx.min(12) as usize)
        .y_labels(ny.min(20) as usize)
        .x_label_formatter(&xl)
        .y_label_formatter(&yl)
        .x_desc(format!("{}{}", m.x.key, decades(&m.x)))
        .y_desc(format!("{}{}", m.y.key, decades(&m.y)))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(e)?;
    let color = |c: &MapCell| -> RGBColor {
        match c {
            MapCell::Verdict(v) => verdict_color(*v),
            MapCell::Value(x, Verdict::Stable | Verdict::ContactLost) if x.is_finite() => {
                ViridisRGB.get_color(unit(*x) as f32)
            }
            MapCell::Value(_, v) => verdict_color(*v),
        }
    };
    chart
        .draw_series(cells.iter().enumerate().flat_map(|(iy, row)| {
            row.iter().enumerate().map(move |(ix, c)| {
                let (x, y) = (ix as i32, iy as i32);
                Rectangle::new(
                    [
                        (SegmentValue::Exact(x), SegmentValue::Exact(y + 1)),
                        (SegmentValue::Exact(x + 1), SegmentValue::Exact(y)),
                    ],
                    color(c).filled(),
                )
            })
        }))
        .map_err(e)?;
    // a metric map marks the runs that did not finish in contact
    if metric != "status" {
        chart
            .draw_series(cells.iter().enumerate().flat_map(|(iy, row)| {
                row.iter().enumerate().filter_map(move |(ix, c)| {
                    let MapCell::Value(_, v) = c else { return None };
                    let mark = match v {
                        Verdict::ContactLost => "L",
                        Verdict::Stopped => "S",
                        Verdict::Failed => "F",
                        Verdict::Stable => return None,
                    };
                    Some(Text::new(
                        mark,
                        (
                            SegmentValue::CenterOf(ix as i32),
                            SegmentValue::CenterOf(iy as i32),
                        ),
                        ("sans-serif", 14).into_font().color(&WHITE),
                    ))
                })
            }))
            .map_err(e)?;
    }
    // the side panel: a legend of outcomes, or the colour bar
    let font = ("sans-serif", 14).into_font();
    let at = |x: i32, y: i32| (x, y);
    if metric == "status" {
        for (k, v) in Verdict::ALL.iter().enumerate() {
            let y = 80 + 34 * k as i32;
            side.draw(&Rectangle::new(
                [at(10, y), at(34, y + 24)],
                verdict_color(*v).filled(),
            ))
            .map_err(e)?;
            side.draw(&Text::new(v.name(), at(42, y + 5), font.clone()))
                .map_err(e)?;
        }
    } else if !vals.is_empty() {
        let (top, h) = (80, 420);
        for k in 0..h {
            let u = 1.0 - k as f64 / (h - 1) as f64;
            side.draw(&Rectangle::new(
                [at(10, top + k), at(40, top + k + 1)],
                ViridisRGB.get_color(u as f32).filled(),
            ))
            .map_err(e)?;
        }
        let inv = |u: f64| {
            let s = slo + u * (shi - slo);
            if log {
                10f64.powf(s)
            } else {
                s
            }
        };
        for k in 0..=4 {
            let u = k as f64 / 4.0;
            let y = top + ((1.0 - u) * (h - 1) as f64) as i32 - 7;
            side.draw(&Text::new(
                format!("{:.3e}", inv(u)),
                at(46, y),
                font.clone(),
            ))
            .map_err(e)?;
        }
        side.draw(&Text::new(
            metric.to_string(),
            at(10, top - 30),
            font.clone(),
        ))
        .map_err(e)?;
        for (k, t) in ["L contact lost", "S stopped", "F failed"]
            .iter()
            .enumerate()
        {
            side.draw(&Text::new(
                *t,
                at(10, top + h + 24 + 20 * k as i32),
                font.clone(),
            ))
            .map_err(e)?;
        }
    }
    Ok(())
}
