//! `[reference]`: the desired force and motion.

use forcectl_config::ConfigError;
use nalgebra::{Matrix3, Vector3};

use crate::context::Ctx;
use crate::schema::HandSpec;
use crate::schema::{ForceRefSpec, PositionRefSpec, ReferenceSpec};
use crate::trajectory::{smoothstep5, ForceRef, PositionRef, Tracked, Trajectory};

/// The trajectory of `r` over `dims` position coordinates (2: planar, 3:
/// chains, base frame), starting from `default_from` when `from` is not
/// given (chains: the tool at `q0`), controlled in the task `frame`.
pub fn trajectory(
    cx: &Ctx,
    r: &ReferenceSpec,
    dims: usize,
    default_from: Option<Vector3<f64>>,
    frame: Matrix3<f64>,
) -> Result<Trajectory, ConfigError> {
    let force = match r.force {
        ForceRefSpec::Constant { value } => {
            ForceRef::Constant(cx.finite("reference.force.value", value)?)
        }
        ForceRefSpec::SmoothStep {
            from,
            to,
            start,
            rise,
        } => ForceRef::SmoothStep {
            from: cx.finite("reference.force.from", from)?,
            to: cx.finite("reference.force.to", to)?,
            start: cx.non_negative("reference.force.start", start)?,
            rise: cx.positive("reference.force.rise", rise)?,
        },
    };
    let what = if dims == 2 { "x, y" } else { "x, y, z" };
    let point = |path: &str, v: &[f64]| -> Result<Vector3<f64>, ConfigError> {
        cx.exactly(path, v, dims, what)?;
        Ok(Vector3::new(v[0], v[1], if dims == 3 { v[2] } else { 0.0 }))
    };
    let from = match (r.position.from(), default_from) {
        (Some(v), _) => point("reference.position.from", v)?,
        (None, Some(d)) => d,
        (None, None) => {
            return Err(cx.err("reference.position.from", "is required for the planar arm"))
        }
    };
    let position = match &r.position {
        PositionRefSpec::Constant { .. } => PositionRef::Constant(from),
        PositionRefSpec::Quintic {
            to,
            start,
            duration,
            ..
        } => PositionRef::Quintic {
            from,
            to: point("reference.position.to", to)?,
            start: cx.non_negative("reference.position.start", *start)?,
            duration: cx.positive("reference.position.duration", *duration)?,
        },
        PositionRefSpec::Tracked {
            rate,
            delay,
            samples,
            file,
            hand,
            ..
        } => {
            let p = "reference.position";
            let rate = cx.positive(&format!("{p}.rate"), *rate)?;
            let delay = cx.non_negative(&format!("{p}.delay"), *delay)?;
            let path = match (samples, file, hand) {
                (Some(rows), None, None) => recorded(cx, rows, dims, &point)?,
                (None, Some(f), None) => recorded_file(cx, f, dims)?,
                (None, None, Some(h)) => hand_path(cx, h, from, rate, &point)?,
                _ => {
                    return Err(cx.err(
                        p,
                        "a tracked target needs one of `samples` (a recorded path), `file` (a recorded path in a CSV file) or `hand` (a generated one)",
                    ))
                }
            };
            PositionRef::Tracked(std::sync::Arc::new(Tracked { path, rate, delay }))
        }
    };
    Ok(Trajectory {
        force,
        position,
        dims,
        frame,
        blend: None,
        unload: None,
    })
}

type Point<'a> = dyn Fn(&str, &[f64]) -> Result<Vector3<f64>, ConfigError> + 'a;

/// `reference.position.samples`: rows `[t, point...]`, times increasing.
fn recorded(
    cx: &Ctx,
    rows: &[Vec<f64>],
    dims: usize,
    point: &Point,
) -> Result<Vec<(f64, Vector3<f64>)>, ConfigError> {
    let p = "reference.position.samples";
    if rows.is_empty() {
        return Err(cx.err(p, "needs at least one row [t, x, y(, z)]"));
    }
    let mut out = Vec::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        let at = format!("{p}[{i}]");
        if row.len() != dims + 1 {
            return Err(cx.err(
                &at,
                format!("needs {} values: the time, then the point", dims + 1),
            ));
        }
        let t = cx.finite(&format!("{at}[0]"), row[0])?;
        if let Some((last, _)) = out.last() {
            if t <= *last {
                return Err(cx.err(&format!("{at}[0]"), "times must increase from row to row"));
            }
        }
        for (j, v) in row.iter().enumerate().skip(1) {
            cx.finite(&format!("{at}[{j}]"), *v)?;
        }
        out.push((t, point(&at, &row[1..])?));
    }
    Ok(out)
}

/// `reference.position.file`: a recorded path in a CSV file, each error
/// at its line.
fn recorded_file(
    cx: &Ctx,
    file: &str,
    dims: usize,
) -> Result<Vec<(f64, Vector3<f64>)>, ConfigError> {
    let key = "reference.position.file";
    let path = cx.base_dir().join(file);
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(&path)
        .map_err(|e| cx.err(key, format!("cannot read {shown}: {e}")))?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    let columns = if dims == 2 { "t, x, y" } else { "t, x, y, z" };
    let mut out: Vec<(f64, Vector3<f64>)> = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let line = |r: &csv::StringRecord| r.position().map_or(i as u64 + 1, |p| p.line());
        let record = record.map_err(|e| cx.err(key, format!("{shown}: {e}")))?;
        let at = line(&record);
        let values: Result<Vec<f64>, _> = record.iter().map(str::parse::<f64>).collect();
        let values = match values {
            Ok(v) => v,
            // a first line of names is the header
            Err(_) if out.is_empty() && i == 0 => continue,
            Err(_) => {
                return Err(cx.err(
                    key,
                    format!(
                        "{shown}:{at}: not a number in {:?}: the columns are {columns}",
                        record.iter().collect::<Vec<_>>()
                    ),
                ))
            }
        };
        if values.len() != dims + 1 {
            return Err(cx.err(
                key,
                format!(
                    "{shown}:{at}: {} values, expected {} ({columns})",
                    values.len(),
                    dims + 1
                ),
            ));
        }
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(cx.err(key, format!("{shown}:{at}: {v} is not a finite number")));
        }
        let t = values[0];
        if let Some((last, _)) = out.last() {
            if t <= *last {
                return Err(cx.err(
                    key,
                    format!("{shown}:{at}: the time {t} s does not increase (the line before: {last} s)"),
                ));
            }
        }
        let z = if dims == 3 { values[3] } else { 0.0 };
        out.push((t, Vector3::new(values[1], values[2], z)));
    }
    if out.is_empty() {
        return Err(cx.err(key, format!("{shown}: no rows ({columns})")));
    }
    Ok(out)
}

/// `reference.position.hand`: minimum-jerk strokes through the waypoints at
/// the mean speed, a pause before each, a tremor; sampled at 1 kHz.
fn hand_path(
    cx: &Ctx,
    h: &HandSpec,
    from: Vector3<f64>,
    rate: f64,
    point: &Point,
) -> Result<Vec<(f64, Vector3<f64>)>, ConfigError> {
    let p = "reference.position.hand";
    let speed = cx.positive(&format!("{p}.speed"), h.speed)?;
    let dwell = cx.non_negative(&format!("{p}.dwell"), h.dwell)?;
    let start = cx.non_negative(&format!("{p}.start"), h.start)?;
    let amp = cx.non_negative(&format!("{p}.tremor_amplitude"), h.tremor_amplitude)?;
    let freq = cx.positive(&format!("{p}.tremor_frequency"), h.tremor_frequency)?;
    if amp > 0.0 && freq >= rate / 2.0 {
        return Err(cx.err(
            &format!("{p}.tremor_frequency"),
            format!(
                "{freq} Hz is at or above half the tracker's rate ({rate} Hz): the tracker would alias it"
            ),
        ));
    }
    if h.waypoints.is_empty() {
        return Err(cx.err(&format!("{p}.waypoints"), "needs at least one point"));
    }
    // the strokes: (start time, duration, from, to)
    let mut strokes = Vec::with_capacity(h.waypoints.len());
    let (mut t, mut at) = (start, from);
    for (i, w) in h.waypoints.iter().enumerate() {
        let to = point(&format!("{p}.waypoints[{i}]"), w)?;
        t += dwell;
        let d = (to - at).norm() / speed;
        strokes.push((t, d, at, to));
        t += d;
        at = to;
    }
    let end = t + dwell;
    let dt = 1e-3;
    let n = (end / dt).ceil() as usize + 1;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * dt;
        let mut x = from;
        for &(t0, d, a, b) in &strokes {
            if t >= t0 {
                let s = if d > 0.0 {
                    smoothstep5((t - t0) / d).0
                } else {
                    1.0
                };
                x = a + (b - a) * s;
            }
        }
        let tremor = amp * (2.0 * std::f64::consts::PI * freq * t).sin();
        out.push((t, x + Vector3::repeat(tremor)));
    }
    Ok(out)
}
