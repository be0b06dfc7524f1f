//! `forcectl report RUN.mcap [-o PLOT.svg|PLOT.png] [--json]`.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use forcectl::experiment::report::Report;

fn plot_error(out: &Path, e: impl std::fmt::Display) -> forcectl::Error {
    forcectl::Error::Io {
        context: format!("cannot draw {}", out.display()),
        source: std::io::Error::other(e.to_string()),
    }
}

fn range(a: &[f64], b: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in a.iter().chain(b).filter(|v| v.is_finite()) {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    if lo >= hi || !lo.is_finite() {
        let c = if lo.is_finite() { lo } else { 0.0 };
        return (c - 1.0, c + 1.0);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    unit: &str,
    t: &[f64],
    actual: &[f64],
    reference: &[f64],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let t1 = t.last().copied().unwrap_or(1.0).max(1e-9);
    let (lo, hi) = range(actual, reference);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t1, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(unit)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .draw()?;
    let line = |v: &[f64]| -> Vec<(f64, f64)> {
        t.iter()
            .copied()
            .zip(v.iter().copied())
            .filter(|p| p.1.is_finite())
            .collect()
    };
    chart
        .draw_series(LineSeries::new(line(reference), RED.stroke_width(2)))?
        .label("reference")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(line(actual), BLUE.stroke_width(1)))?
        .label("actual")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(1)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()?;
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    r: &Report,
    name: &str,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
    let force_title = format!(
        "{name}: normal force (‖e_f‖ = {:.4} N, max {:.4} N)",
        r.metrics.force_error_norm, r.metrics.force_error_max
    );
    panel(
        &top,
        &force_title,
        "force [N]",
        &r.t,
        &r.force,
        &r.force_ref,
    )
    .map_err(|e| e.to_string())?;
    let pos_title = format!(
        "position along the position-controlled axis (‖e_p‖ = {:.4} m, max {:.3} mm)",
        r.metrics.position_error_norm,
        r.metrics.position_error_max * 1e3
    );
    panel(
        &bottom,
        &pos_title,
        "position [m]",
        &r.t,
        &r.position,
        &r.position_ref,
    )
    .map_err(|e| e.to_string())?;
    Ok(())
}

/// Draws force and position against their references into `out` (PNG, or
/// SVG when it ends in `.svg`).
pub fn plot(r: &Report, log: &Path, out: &Path) -> Result<(), forcectl::Error> {
    let name = log.file_name().map_or_else(
        || log.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    );
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, crate::fuzzy::FONT);
    let size = (1000, 720);
    let svg = out
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    if svg {
        let root = SVGBackend::new(out, size).into_drawing_area();
        draw(&root, r, &name).map_err(|e| plot_error(out, e))?;
        root.present().map_err(|e| plot_error(out, e))?;
    } else {
        let root = BitMapBackend::new(out, size).into_drawing_area();
        draw(&root, r, &name).map_err(|e| plot_error(out, e))?;
        root.present().map_err(|e| plot_error(out, e))?;
    }
    Ok(())
}
