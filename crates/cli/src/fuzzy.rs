//! `forcectl fuzzy eval` and `forcectl fuzzy plot`.

use std::path::Path;

use forcectl::core::fuzzy::MfKind;
use forcectl::fuzzy::sample::{self, lerp, Curve, Panel, Plot, Surface};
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

/// `forcectl fuzzy eval FILE X1 X2 ...`: prints every output, one per line
/// (`name = value` with --names), then with `fired` the rules that fired.
pub fn eval(
    file: &Path,
    values: &[String],
    names: bool,
    fired: bool,
) -> Result<(), forcectl::Error> {
    let mut sys = match System::from_file(file) {
        Ok(s) => s,
        Err(mut e) => {
            let ext = file.extension().and_then(|e| e.to_str()).unwrap_or("");
            if matches!(ext, "fll" | "fis") && forcectl::fuzzy::Lite::from_file(file).is_ok() {
                e.message.push_str(
                    " (the file loads with `--lite`: fuzzylite's engine, or MATLAB's semantics for .fis)",
                );
            }
            return Err(e.into());
        }
    };
    let x = sample::parse_inputs(&sys, values).map_err(|e| config_error(file, e.message))?;
    if sys.core().n_rules() == 0 {
        eprintln!(
            "warning: {} has no rules: every output is its default value",
            file.display()
        );
    }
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

/// `forcectl fuzzy eval --lite FILE X1 X2 ...`: the fuzzylite engine
/// ([`forcectl::fuzzy::Lite`]); NaN inputs are allowed (fuzzylite's NaN rules).
pub fn eval_lite(file: &Path, values: &[String], names: bool) -> Result<(), forcectl::Error> {
    let mut sys = forcectl::fuzzy::Lite::from_file(file)?;
    let inputs = &sys.names().inputs;
    if values.len() != inputs.len() {
        return Err(config_error(
            file,
            format!(
                "expected {} input value(s) ({}), got {}",
                inputs.len(),
                inputs.join(", "),
                values.len()
            ),
        ));
    }
    let mut x = Vec::with_capacity(values.len());
    for (v, name) in values.iter().zip(inputs) {
        x.push(
            v.trim().parse::<f64>().map_err(|_| {
                config_error(file, format!("input `{name}`: `{v}` is not a number"))
            })?,
        );
    }
    let y = sys.eval(&x);
    for (name, v) in sys.names().outputs.iter().zip(&y) {
        if names {
            println!("{name} = {v}");
        } else {
            println!("{v}");
        }
    }
    Ok(())
}

/// `forcectl fuzzy plot FILE -o OUT`: PNG, or SVG if OUT ends in .svg.
pub fn plot(file: &Path, out: &Path, grid: usize) -> Result<(), forcectl::Error> {
    if !(2..=1000).contains(&grid) {
        return Err(forcectl::Error::Config(forcectl::config::ConfigError::new(
            format!("--grid: must be between 2 and 1000 points per axis, got {grid}"),
        )));
    }
    crate::output_folder(out)?;
    let mut sys = System::from_file(file)?;
    let title = file.file_name().map_or_else(
        || file.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    );
    let data = sample::plot(&mut sys, &title, grid);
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

/// How `plot` lays out the figure and draws it.
trait Draw {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static;
}

impl Draw for Plot {
    fn size(&self) -> (u32, u32) {
        let rows = self.panels.len().max(1) as u32;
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
        let rows = left.split_evenly((self.panels.len().max(1), 1));
        for (var, area) in self.panels.iter().zip(rows.iter()) {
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

fn draw_var<DB: DrawingBackend>(
    var: &Panel,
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
            let pts = sample::mf_samples(var.lo, var.hi, mf)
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
