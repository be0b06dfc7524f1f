//! `forcectl fuzzy eval` and `forcectl fuzzy plot`.

use std::path::Path;

use forcectl::core::fuzzy::{Mf, MfKind};
use forcectl::fuzzy::System;
use forcectl::ConfigError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The text font, embedded so that plots need no system fonts
/// (assets/DejaVuSans-LICENSE.txt).
pub(crate) static FONT: &[u8] = include_bytes!("../assets/DejaVuSans-subset.ttf");

/// Set colours (Tableau 10: dark enough for labels on white).
const SET_COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn config_error(file: &Path, message: String) -> forcectl::Error {
    ConfigError {
        place: None,
        file: Some(file.to_path_buf()),
        message,
    }
    .into()
}

fn plot_error(out: &Path, e: impl std::fmt::Display) -> forcectl::Error {
    forcectl::Error::Io {
        context: format!("cannot draw {}", out.display()),
        source: std::io::Error::other(e.to_string()),
    }
}

/// Parses the input values of `fuzzy eval`, one per input of `sys`.
fn parse_inputs(file: &Path, sys: &System, values: &[String]) -> Result<Vec<f64>, forcectl::Error> {
    let names = &sys.names().inputs;
    if values.len() != names.len() {
        return Err(config_error(
            file,
            format!(
                "expected {} input value(s) ({}), got {}",
                names.len(),
                names.join(", "),
                values.len()
            ),
        ));
    }
    values
        .iter()
        .zip(names)
        .map(|(v, name)| {
            v.trim()
                .parse::<f64>()
                .map_err(|_| config_error(file, format!("input `{name}`: `{v}` is not a number")))
        })
        .collect()
}

/// `forcectl fuzzy eval FILE X1 X2 ...`: prints every output, one per line
/// (`name = value` with --names), then with `fired` the rules that fired.
pub fn eval(
    file: &Path,
    values: &[String],
    names: bool,
    fired: bool,
) -> Result<(), forcectl::Error> {
    let mut sys = System::from_file(file)?;
    let x = parse_inputs(file, &sys, values)?;
    let y = sys.eval_outputs(&x)?;
    for (name, v) in sys.names().outputs.iter().zip(&y) {
        if names {
            println!("{name} = {v}");
        } else {
            println!("{v}");
        }
    }
    if fired {
        for &(r, w) in sys.fired() {
            let text = sys.rule_text(r).unwrap_or_default();
            println!("rule {r}: {w:.6}  {text}");
        }
    }
    Ok(())
}

/// `forcectl fuzzy plot FILE -o OUT`: PNG, or SVG if OUT ends in .svg.
pub fn plot(file: &Path, out: &Path, grid: usize) -> Result<(), forcectl::Error> {
    let mut sys = System::from_file(file)?;
    let grid = grid.clamp(2, 1000);
    let title = file.file_name().map_or_else(
        || file.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    );
    let data = PlotData::new(&mut sys, &title, grid);
    let (w, h) = data.size();
    let svg = out
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    // Registering twice (never happens in one process) is harmless.
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    if svg {
        let root = SVGBackend::new(out, (w, h)).into_drawing_area();
        data.draw(&root).map_err(|e| plot_error(out, e))?;
        root.present().map_err(|e| plot_error(out, e))?;
    } else {
        let root = BitMapBackend::new(out, (w, h)).into_drawing_area();
        data.draw(&root).map_err(|e| plot_error(out, e))?;
        root.present().map_err(|e| plot_error(out, e))?;
    }
    Ok(())
}

/// One variable's panel: its sets as curves (constants as spikes).
struct VarPanel {
    title: String,
    lo: f64,
    hi: f64,
    sets: Vec<(String, Mf<f64>)>,
}

/// What `plot` draws, computed before drawing (evaluations need `&mut System`).
struct PlotData {
    title: String,
    vars: Vec<VarPanel>,
    /// Two inputs: (x axis name, y axis name, colour name, x range, y range,
    /// grid, values row by row with y growing).
    surface: Option<Surface>,
    /// One input: the control curve.
    curve: Option<Curve>,
}

struct Surface {
    x_name: String,
    y_name: String,
    z_name: String,
    x: (f64, f64),
    y: (f64, f64),
    n: usize,
    z: Vec<f64>,
}

struct Curve {
    x_name: String,
    y_name: String,
    x: (f64, f64),
    points: Vec<(f64, f64)>,
}

/// The raw input values that map onto the range `[lo, hi]` after the gain.
fn raw_domain(lo: f64, hi: f64, gain: f64) -> (f64, f64) {
    if gain.is_finite() && gain != 0.0 {
        let (a, b) = (lo / gain, hi / gain);
        (a.min(b), a.max(b))
    } else {
        (lo, hi)
    }
}

fn lerp(a: (f64, f64), i: usize, n: usize) -> f64 {
    a.0 + (a.1 - a.0) * i as f64 / (n - 1) as f64
}

fn gain_note(gain: f64, input: bool) -> String {
    if gain == 1.0 {
        String::new()
    } else if input {
        format!(" (universe: input × {gain})")
    } else {
        format!(" (before the output gain {gain})")
    }
}

impl PlotData {
    fn new(sys: &mut System, file: &str, grid: usize) -> Self {
        let names = sys.names().clone();
        let core = sys.core();
        let kind = format!("{:?}", core.kind()).to_lowercase();
        let title = format!("{file}: {kind}, {} rules", core.n_rules());
        let mut vars = Vec::new();
        let mut raw = Vec::new();
        for (i, name) in names.inputs.iter().enumerate() {
            let Some(v) = core.input(i) else { continue };
            let (lo, hi) = v.range();
            raw.push(raw_domain(lo, hi, v.gain()));
            let sets = names.input_sets[i]
                .iter()
                .cloned()
                .zip(v.sets().iter().copied());
            vars.push(VarPanel {
                title: format!("input {name}{}", gain_note(v.gain(), true)),
                lo,
                hi,
                sets: sets.collect(),
            });
        }
        let mut out_gain = Vec::new();
        for (o, name) in names.outputs.iter().enumerate() {
            let Some(v) = core.output(o) else { continue };
            let (mut lo, mut hi) = v.range();
            for mf in v.sets() {
                if mf.kind() == MfKind::Constant {
                    lo = lo.min(mf.centre());
                    hi = hi.max(mf.centre());
                }
            }
            out_gain.push(v.gain());
            let sets = names.output_sets[o]
                .iter()
                .cloned()
                .zip(v.sets().iter().copied());
            vars.push(VarPanel {
                title: format!("output {name}{}", gain_note(v.gain(), false)),
                lo,
                hi,
                sets: sets.collect(),
            });
        }
        let z_name = names.outputs.first().cloned().unwrap_or_default();
        let mut surface = None;
        let mut curve = None;
        if raw.len() == 2 {
            let (x, y) = (raw[0], raw[1]);
            let mut z = Vec::with_capacity(grid * grid);
            for j in 0..grid {
                for i in 0..grid {
                    let v = sys.eval(&[lerp(x, i, grid), lerp(y, j, grid)]);
                    z.push(v.unwrap_or(f64::NAN));
                }
            }
            surface = Some(Surface {
                x_name: names.inputs[0].clone(),
                y_name: names.inputs[1].clone(),
                z_name,
                x,
                y,
                n: grid,
                z,
            });
        } else if raw.len() == 1 {
            let x = raw[0];
            let n = (grid * 4).max(200);
            let points = (0..n)
                .map(|i| {
                    let xi = lerp(x, i, n);
                    (xi, sys.eval(&[xi]).unwrap_or(f64::NAN))
                })
                .collect();
            curve = Some(Curve {
                x_name: names.inputs[0].clone(),
                y_name: z_name,
                x,
                points,
            });
        }
        Self {
            title,
            vars,
            surface,
            curve,
        }
    }

    fn size(&self) -> (u32, u32) {
        let rows = self.vars.len().max(1) as u32;
        let h = 40 + rows * 230;
        if self.surface.is_some() || self.curve.is_some() {
            (1400, h.max(720))
        } else {
            (720, h)
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let (w, _) = root.dim_in_pixel();
        let (head, body) = root.split_vertically(40);
        head.draw(&Text::new(
            self.title.clone(),
            (12, 10),
            ("sans-serif", 20).into_font(),
        ))
        .map_err(e)?;
        let (left, right) = if self.surface.is_some() || self.curve.is_some() {
            let (l, r) = body.split_horizontally(w.min(640));
            (l, Some(r))
        } else {
            (body, None)
        };
        let rows = left.split_evenly((self.vars.len().max(1), 1));
        for (var, area) in self.vars.iter().zip(rows.iter()) {
            draw_var(var, area).map_err(e)?;
        }
        if let Some(area) = right {
            if let Some(s) = &self.surface {
                draw_surface(s, &area).map_err(e)?;
            } else if let Some(c) = &self.curve {
                draw_curve(c, &area).map_err(e)?;
            }
        }
        Ok(())
    }
}

/// Where to sample an MF: a fine grid plus its breakpoints, so corners and
/// vertical edges (a triangle with a = b) are drawn exactly.
fn samples(lo: f64, hi: f64, mf: &Mf<f64>) -> Vec<f64> {
    let n = 600;
    let mut xs: Vec<f64> = (0..n).map(|i| lerp((lo, hi), i, n)).collect();
    if matches!(mf.kind(), MfKind::Triangle | MfKind::Trapezoid) {
        let p = mf.params();
        let eps = (hi - lo) * 1e-9;
        for &b in &p[..mf.kind().arity()] {
            xs.extend([b - eps, b, b + eps]);
        }
    }
    xs.retain(|x| (lo..=hi).contains(x));
    xs.sort_by(f64::total_cmp);
    xs
}

fn draw_var<DB: DrawingBackend>(
    var: &VarPanel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let pad = (var.hi - var.lo) * 0.02;
    let mut chart = ChartBuilder::on(area)
        .caption(&var.title, ("sans-serif", 17))
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(40)
        .build_cartesian_2d((var.lo - pad)..(var.hi + pad), 0.0..1.18)?;
    chart
        .configure_mesh()
        .y_desc("μ")
        .y_labels(3)
        .x_labels(9)
        .light_line_style(WHITE.mix(0.0))
        .label_style(("sans-serif", 13))
        .draw()?;
    for (k, (name, mf)) in var.sets.iter().enumerate() {
        let colour = SET_COLOURS[k % SET_COLOURS.len()];
        let style = colour.stroke_width(2);
        let c = mf.centre();
        if mf.kind() == MfKind::Constant {
            chart.draw_series(LineSeries::new([(c, 0.0), (c, 1.0)], style))?;
            chart.draw_series(std::iter::once(Circle::new((c, 1.0), 3, colour.filled())))?;
        } else {
            let pts = samples(var.lo, var.hi, mf)
                .into_iter()
                .map(|x| (x, mf.membership(x)));
            chart.draw_series(LineSeries::new(pts, style))?;
        }
        let at = c.clamp(var.lo + 2.0 * pad, var.hi - 2.0 * pad);
        let label = Text::new(
            name.clone(),
            (at, 1.15),
            ("sans-serif", 13)
                .into_font()
                .color(&colour)
                .pos(Pos::new(HPos::Center, VPos::Top)),
        );
        chart.draw_series(std::iter::once(label))?;
    }
    Ok(())
}

fn finite_range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi - lo < 1e-12 * (1.0 + lo.abs()) {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    }
}

/// Decimals enough to tell ticks apart over a span.
fn decimals(span: f64) -> usize {
    if span > 0.0 && span.is_finite() {
        (2.0 - span.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        3
    }
}

fn draw_surface<DB: DrawingBackend>(
    s: &Surface,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (zlo, zhi) = finite_range(s.z.iter().copied());
    let (w, _) = area.dim_in_pixel();
    let (main, bar) = area.split_horizontally(w.saturating_sub(110));
    let mut chart = ChartBuilder::on(&main)
        .caption(
            format!("control surface: {} ({}, {})", s.z_name, s.x_name, s.y_name),
            ("sans-serif", 18),
        )
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(60)
        .build_cartesian_2d(s.x.0..s.x.1, s.y.0..s.y.1)?;
    // cell (i, j) spans half a step either side of its grid point
    let dx = (s.x.1 - s.x.0) / (s.n - 1) as f64;
    let dy = (s.y.1 - s.y.0) / (s.n - 1) as f64;
    let cells = (0..s.n)
        .flat_map(|j| (0..s.n).map(move |i| (i, j)))
        .map(|(i, j)| {
            let z = s.z[j * s.n + i];
            let x = lerp(s.x, i, s.n);
            let y = lerp(s.y, j, s.n);
            let colour = if z.is_finite() {
                ViridisRGB.get_color_normalized(z, zlo, zhi)
            } else {
                RGBColor(200, 200, 200)
            };
            Rectangle::new(
                [
                    ((x - dx / 2.0).max(s.x.0), (y - dy / 2.0).max(s.y.0)),
                    ((x + dx / 2.0).min(s.x.1), (y + dy / 2.0).min(s.y.1)),
                ],
                colour.filled(),
            )
        });
    chart.draw_series(cells)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&s.x_name)
        .y_desc(&s.y_name)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;

    let mut cb = ChartBuilder::on(&bar)
        .margin_top(44)
        .margin_bottom(58)
        .margin_right(8)
        .y_label_area_size(62)
        .build_cartesian_2d(0.0..1.0, zlo..zhi)?;
    let steps = 200;
    let strips = (0..steps).map(|k| {
        let a = zlo + (zhi - zlo) * k as f64 / steps as f64;
        let b = zlo + (zhi - zlo) * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            ViridisRGB
                .get_color_normalized((a + b) / 2.0, zlo, zhi)
                .filled(),
        )
    });
    cb.draw_series(strips)?;
    let digits = decimals(zhi - zlo);
    let fmt = move |v: &f64| format!("{:.*}", digits, *v + 0.0);
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_label_formatter(&fmt)
        .y_desc(&s.z_name)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    Ok(())
}

fn draw_curve<DB: DrawingBackend>(
    c: &Curve,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (lo, hi) = finite_range(c.points.iter().map(|p| p.1));
    let pad = (hi - lo) * 0.05;
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("control curve: {} ({})", c.y_name, c.x_name),
            ("sans-serif", 18),
        )
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(c.x.0..c.x.1, (lo - pad)..(hi + pad))?;
    chart
        .configure_mesh()
        .light_line_style(WHITE.mix(0.0))
        .x_desc(&c.x_name)
        .y_desc(&c.y_name)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    let pts = c.points.iter().copied().filter(|p| p.1.is_finite());
    chart.draw_series(LineSeries::new(pts, BLUE.stroke_width(2)))?;
    Ok(())
}
