//! `forcectl report RUN.mcap [RUN2.mcap ...] [-o FIG.svg|FIG.png] [--json]`:
//! the runs' metrics side by side, and one figure that overlays them.
//!
//! The panels are those of [BaptistaPredictive]'s Figures 6-7 and of the
//! other papers: desired and measured normal force with the friction force;
//! desired and actual position along the position-controlled axis; the force
//! and position errors; and the controller's internals the log has
//! (`x_v`, `γ`, adapted gains, learned consequents: see
//! [`forcectl::experiment::report::INTERNALS`]). Each run has a colour; the
//! line style says what a series is (solid: measured, long dashes: desired,
//! short dashes: friction).

use std::path::Path;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::FontStyle;

use forcectl::experiment::report::Report;

/// The figure's width, px; its height is [`ROW`] per row of two panels.
pub const WIDTH: u32 = 1400;
/// The height of a row of panels, px.
pub const ROW: u32 = 380;
/// At most this many points per series are drawn (every k-th sample).
const MAX_POINTS: usize = 2000;

/// The runs' colours (Matplotlib's `tab10`).
const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

fn colour(i: usize) -> RGBColor {
    COLOURS[i % COLOURS.len()]
}

fn plot_error(out: &Path, e: impl std::fmt::Display) -> forcectl::Error {
    forcectl::Error::Io {
        context: format!("cannot draw {}", out.display()),
        source: std::io::Error::other(e.to_string()),
    }
}

/// How a series is drawn.
#[derive(Clone, Copy, PartialEq)]
enum Style {
    Solid,
    /// Desired values.
    Long,
    /// Friction.
    Short,
}

struct Series<'a> {
    name: String,
    t: &'a [f64],
    y: Vec<f64>,
    colour: RGBColor,
    style: Style,
}

struct Panel<'a> {
    title: String,
    unit: String,
    series: Vec<Series<'a>>,
}

fn range<'a>(series: impl Iterator<Item = &'a [f64]>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in series.flatten().filter(|v| v.is_finite()) {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(1e-12) {
        let d = (0.05 * lo.abs()).max(1e-9);
        return (lo - d, hi + d);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

fn points(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let step = t.len().div_ceil(MAX_POINTS).max(1);
    t.iter()
        .zip(y)
        .step_by(step)
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .map(|(a, b)| (*a, *b))
        .collect()
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    t1: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (lo, hi) = range(p.series.iter().map(|s| s.y.as_slice()));
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 17))
        .margin(10)
        .x_label_area_size(38)
        .y_label_area_size(74)
        .build_cartesian_2d(0.0..t1, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(format!("[{}]", p.unit))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()?;
    for s in &p.series {
        let pts = points(s.t, &s.y);
        let style = ShapeStyle::from(s.colour).stroke_width(match s.style {
            Style::Solid => 1,
            _ => 2,
        });
        let drawn = match s.style {
            Style::Solid => chart.draw_series(LineSeries::new(pts, style))?,
            Style::Long => chart.draw_series(DashedLineSeries::new(pts, 10, 6, style))?,
            Style::Short => chart.draw_series(DashedLineSeries::new(pts, 3, 4, style))?,
        };
        let kind = s.style;
        drawn.label(&s.name).legend(move |(x, y)| {
            let path = vec![(x, y), (x + 22, y)];
            let (size, gap) = match kind {
                Style::Solid => (22, 0),
                Style::Long => (8, 4),
                Style::Short => (3, 3),
            };
            DashedPathElement::new(path, size, gap.max(1), style)
        });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .draw()?;
    Ok(())
}

/// Every run's series equal, sample by sample (NaN equal to NaN).
fn same(a: &[(&[f64], &[f64])]) -> bool {
    a.windows(2).all(|w| {
        w[0].0.len() == w[1].0.len()
            && w[0].0.iter().zip(w[1].0).all(|(x, y)| x == y)
            && w[0]
                .1
                .iter()
                .zip(w[1].1)
                .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
    })
}

/// The panels of the figure, in order (two per row).
fn panels<'a>(runs: &'a [Report], labels: &[String]) -> Vec<Panel<'a>> {
    let many = runs.len() > 1;
    let name = |what: &str, i: usize| {
        if many {
            format!("{what}, {}", labels[i])
        } else {
            what.to_string()
        }
    };
    // a reference shared by every run is drawn once, in black
    let desired = |get: fn(&Report) -> &Vec<f64>, what: &str, out: &mut Vec<Series<'a>>| {
        let all: Vec<(&[f64], &[f64])> = runs.iter().map(|r| (&r.t[..], &get(r)[..])).collect();
        if same(&all) {
            out.push(Series {
                name: what.to_string(),
                t: &runs[0].t,
                y: get(&runs[0]).clone(),
                colour: BLACK,
                style: Style::Long,
            });
        } else {
            for (i, r) in runs.iter().enumerate() {
                out.push(Series {
                    name: name(what, i),
                    t: &r.t,
                    y: get(r).clone(),
                    colour: colour(i),
                    style: Style::Long,
                });
            }
        }
    };
    let mut force = Vec::new();
    desired(|r| &r.force_ref, "desired f_d", &mut force);
    let mut position = Vec::new();
    desired(|r| &r.position_ref, "desired", &mut position);
    let (mut e_f, mut e_p) = (Vec::new(), Vec::new());
    for (i, r) in runs.iter().enumerate() {
        force.push(Series {
            name: name("normal f_n", i),
            t: &r.t,
            y: r.force.clone(),
            colour: colour(i),
            style: Style::Solid,
        });
        if r.friction.iter().any(|x| x.is_finite()) {
            force.push(Series {
                name: name("friction", i),
                t: &r.t,
                y: r.friction.clone(),
                colour: colour(i),
                style: Style::Short,
            });
        }
        position.push(Series {
            name: name("actual", i),
            t: &r.t,
            y: r.position.clone(),
            colour: colour(i),
            style: Style::Solid,
        });
        e_f.push(Series {
            name: name("e_f", i),
            t: &r.t,
            y: r.force_ref
                .iter()
                .zip(&r.force)
                .map(|(d, f)| d - f)
                .collect(),
            colour: colour(i),
            style: Style::Solid,
        });
        e_p.push(Series {
            name: name("e_p", i),
            t: &r.t,
            y: r.position_error.iter().map(|e| e * 1e3).collect(),
            colour: colour(i),
            style: Style::Solid,
        });
    }
    let mut out = vec![
        Panel {
            title: "normal force: desired, measured, friction".into(),
            unit: "N".into(),
            series: force,
        },
        Panel {
            title: "position along the position-controlled axis".into(),
            unit: "m".into(),
            series: position,
        },
        Panel {
            title: "force error f_d − f_n".into(),
            unit: "N".into(),
            series: e_f,
        },
        Panel {
            title: "position error e_p".into(),
            unit: "mm".into(),
            series: e_p,
        },
    ];
    // one panel per internal, every run that has it
    for (field, what, unit) in forcectl::experiment::report::INTERNALS {
        let mut series = Vec::new();
        for (i, r) in runs.iter().enumerate() {
            let Some(int) = r.internals.iter().find(|x| x.field == *field) else {
                continue;
            };
            let parts = int.values.len();
            for (j, v) in int.values.iter().enumerate() {
                let what = if parts > 1 {
                    format!("{field}[{j}]")
                } else {
                    field.to_string()
                };
                // components of one run: its colour, darker to lighter
                let c = colour(i);
                let mix = j as f64 / parts.max(2) as f64 * 0.6;
                let shade = |x: u8| (x as f64 + (255.0 - x as f64) * mix) as u8;
                series.push(Series {
                    name: name(&what, i),
                    t: &r.t,
                    y: v.clone(),
                    colour: RGBColor(shade(c.0), shade(c.1), shade(c.2)),
                    style: Style::Solid,
                });
            }
        }
        if !series.is_empty() {
            out.push(Panel {
                title: format!("controller: {what}"),
                unit: unit.to_string(),
                series,
            });
        }
    }
    out
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[Panel],
    t1: f64,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let rows = panels.len().div_ceil(2);
    let areas = root.split_evenly((rows, 2));
    for (area, p) in areas.iter().zip(panels) {
        draw_panel(area, p, t1).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Draws the runs into `out` (PNG, or SVG when it ends in `.svg`) and
/// returns the figure's size in pixels.
pub fn plot(runs: &[Report], labels: &[String], out: &Path) -> Result<(u32, u32), forcectl::Error> {
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, crate::fuzzy::FONT);
    let panels = panels(runs, labels);
    let t1 = runs
        .iter()
        .filter_map(|r| r.t.last().copied())
        .fold(1e-9, f64::max);
    let size = (WIDTH, ROW * panels.len().div_ceil(2) as u32);
    let svg = out
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    if svg {
        let root = SVGBackend::new(out, size).into_drawing_area();
        draw(&root, &panels, t1).map_err(|e| plot_error(out, e))?;
        root.present().map_err(|e| plot_error(out, e))?;
    } else {
        let root = BitMapBackend::new(out, size).into_drawing_area();
        draw(&root, &panels, t1).map_err(|e| plot_error(out, e))?;
        root.present().map_err(|e| plot_error(out, e))?;
    }
    Ok(size)
}
