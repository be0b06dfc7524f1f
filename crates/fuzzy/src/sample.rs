//! What a plot of a fuzzy system shows, computed without drawing: the
//! membership functions of every variable, and the control surface (two
//! inputs) or control curve (one input) of the first output. The CLI's
//! `forcectl fuzzy plot` draws this; Python can use it too.
//!
//! ```
//! let mut fis = forcectl_fuzzy::System::from_file("../../tests/fuzzy/position_interface_fuzzy_pi.toml".as_ref())?;
//! let plot = forcectl_fuzzy::sample::plot(&mut fis, "fuzzy PI", 11);
//! let s = plot.surface.as_ref().unwrap();
//! assert_eq!(s.z.len(), 11 * 11);
//! # Ok::<(), forcectl_config::ConfigError>(())
//! ```

use forcectl_config::ConfigError;
use forcectl_core::fuzzy::{Mf, MfKind};

use crate::System;

/// One variable: its sets over its universe.
#[derive(Debug, Clone)]
pub struct Panel {
    /// "input e", "output u (before the output gain 2)".
    pub title: String,
    /// The universe shown, `[lo, hi]` (after the input gain, before the output gain).
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// The sets, by name (Sugeno constants: `MfKind::Constant`).
    pub sets: Vec<(String, Mf<f64>)>,
}

/// The first output over the raw values of two inputs.
#[derive(Debug, Clone)]
pub struct Surface {
    /// The first input's name (x axis).
    pub x_name: String,
    /// The second input's name (y axis).
    pub y_name: String,
    /// The output's name.
    pub z_name: String,
    /// The raw range of the first input (the universe divided by the gain).
    pub x: (f64, f64),
    /// The raw range of the second input.
    pub y: (f64, f64),
    /// Grid points per axis.
    pub n: usize,
    /// Values row by row, `y` growing: `z[j·n + i]` at `(x_i, y_j)`; NaN where evaluation failed.
    pub z: Vec<f64>,
}

/// The first output over the raw values of one input.
#[derive(Debug, Clone)]
pub struct Curve {
    /// The input's name.
    pub x_name: String,
    /// The output's name.
    pub y_name: String,
    /// The raw range of the input.
    pub x: (f64, f64),
    /// `(x, y)` points.
    pub points: Vec<(f64, f64)>,
}

/// Everything a plot of a system shows.
#[derive(Debug, Clone)]
pub struct Plot {
    /// "`title`: mamdani, 49 rules".
    pub title: String,
    /// Inputs, then outputs.
    pub panels: Vec<Panel>,
    /// Two inputs: the control surface of the first output.
    pub surface: Option<Surface>,
    /// One input: the control curve of the first output.
    pub curve: Option<Curve>,
}

/// The raw input values that map onto the range `[lo, hi]` after the gain.
pub fn raw_domain(lo: f64, hi: f64, gain: f64) -> (f64, f64) {
    if gain.is_finite() && gain != 0.0 {
        let (a, b) = (lo / gain, hi / gain);
        (a.min(b), a.max(b))
    } else {
        (lo, hi)
    }
}

/// `a.0 + (a.1 − a.0)·i/(n − 1)`.
pub fn lerp(a: (f64, f64), i: usize, n: usize) -> f64 {
    a.0 + (a.1 - a.0) * i as f64 / (n.max(2) - 1) as f64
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

/// Samples `sys` for a plot: `grid` points per input axis (clamped to
/// 2..=1000) for a surface, `max(4·grid, 200)` for a curve.
pub fn plot(sys: &mut System, title: &str, grid: usize) -> Plot {
    let grid = grid.clamp(2, 1000);
    let names = sys.names().clone();
    let core = sys.core();
    let kind = format!("{:?}", core.kind()).to_lowercase();
    let title = format!("{title}: {kind}, {} rules", core.n_rules());
    let mut panels = Vec::new();
    let mut raw = Vec::new();
    for (i, name) in names.inputs.iter().enumerate() {
        let Some(v) = core.input(i) else { continue };
        let (lo, hi) = v.range();
        raw.push(raw_domain(lo, hi, v.gain()));
        let sets = names.input_sets[i]
            .iter()
            .cloned()
            .zip(v.sets().iter().copied());
        panels.push(Panel {
            title: format!("input {name}{}", gain_note(v.gain(), true)),
            lo,
            hi,
            sets: sets.collect(),
        });
    }
    for (o, name) in names.outputs.iter().enumerate() {
        let Some(v) = core.output(o) else { continue };
        let (mut lo, mut hi) = v.range();
        for mf in v.sets() {
            if mf.kind() == MfKind::Constant {
                lo = lo.min(mf.centre());
                hi = hi.max(mf.centre());
            }
        }
        let sets = names.output_sets[o]
            .iter()
            .cloned()
            .zip(v.sets().iter().copied());
        panels.push(Panel {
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
    Plot {
        title,
        panels,
        surface,
        curve,
    }
}

/// Where to sample an MF over `[lo, hi]` to draw it: 600 points plus its
/// breakpoints (a hair either side), so corners and vertical edges (a
/// triangle with `a = b`) come out exact.
pub fn mf_samples(lo: f64, hi: f64, mf: &Mf<f64>) -> Vec<f64> {
    let n = 600;
    let mut xs: Vec<f64> = (0..n).map(|i| lerp((lo, hi), i, n)).collect();
    if matches!(mf.kind(), MfKind::Triangle | MfKind::Trapezoid) {
        let p = mf.params();
        let eps = (hi - lo) * 1e-9;
        for &b in p.iter().take(mf.kind().arity()) {
            xs.extend([b - eps, b, b + eps]);
        }
    }
    xs.retain(|x| (lo..=hi).contains(x));
    xs.sort_by(f64::total_cmp);
    xs
}

/// Parses one value per input of `sys` (as `forcectl fuzzy eval` takes
/// them from the command line); errors name the input.
pub fn parse_inputs(sys: &System, values: &[String]) -> Result<Vec<f64>, ConfigError> {
    let names = &sys.names().inputs;
    if values.len() != names.len() {
        return Err(ConfigError::new(format!(
            "expected {} input value(s) ({}), got {}",
            names.len(),
            names.join(", "),
            values.len()
        )));
    }
    values
        .iter()
        .zip(names)
        .map(|(v, name)| match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            Ok(_) => Err(ConfigError::new(format!(
                "input `{name}`: `{v}` is not a finite number"
            ))),
            Err(_) => Err(ConfigError::new(format!(
                "input `{name}`: `{v}` is not a number"
            ))),
        })
        .collect()
}
