//! The metrics of a run (INTERFACE.md, "Metrics"), computed from samples at
//! the control rate inside the evaluation window.

use std::collections::BTreeMap;

use nalgebra::Matrix3;

use forcectl_core::record::{Record, Visitor};
use forcectl_log::json::Json;
use serde::{Deserialize, Serialize, Serializer};

/// Which force the force errors are computed from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ForceSource {
    /// The simulator's true normal force (its ground truth).
    #[default]
    True,
    /// The normal force the sensor measured (the controller's `f_n`): any
    /// plant without ground truth, a device or a replay.
    Measured,
}

impl ForceSource {
    /// Both names.
    pub const NAMES: &'static [&'static str] = &["true", "measured"];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            ForceSource::True => "true",
            ForceSource::Measured => "measured",
        }
    }
}

/// The metrics object (`--json`, `Result.metrics`, the `/metrics` message).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Metrics {
    /// ‖f_d − f_n‖ over the window, N.
    pub force_error_norm: f64,
    /// max |f_d − f_n|, N.
    pub force_error_max: f64,
    /// Σ (f_d − f_n)², N².
    pub force_sse: f64,
    /// RMS of f_d − f_n over the window, N: unlike the norm, independent of
    /// the number of samples (the control rate).
    #[serde(default)]
    pub force_error_rms: f64,
    /// ‖x_d − x‖ along the position-controlled axis, m.
    pub position_error_norm: f64,
    /// max |x_d − x| along the position-controlled axis, m.
    pub position_error_max: f64,
    /// RMS of the position error over the window, m.
    #[serde(default)]
    pub position_error_rms: f64,
    /// Samples inside the evaluation window (the count behind the norms).
    #[serde(default)]
    pub window_samples: u64,
    /// Time without contact while the desired force was positive, s.
    pub contact_lost_s: f64,
    /// Control steps run.
    pub steps: u64,
    /// Why a safety limit or fault stopped the run, or `None`.
    pub stopped: Option<String>,
    /// The force the force errors are computed from.
    #[serde(default)]
    pub force_source: ForceSource,
    /// When the scored force is the simulator's true one: ‖f_d − f_m‖ of the
    /// force the controller read (the sensor's, along the force axis), N.
    #[serde(default)]
    pub measured_force_error_norm: Option<f64>,
    /// Likewise, max |f_d − f_m|, N.
    #[serde(default)]
    pub measured_force_error_max: Option<f64>,
    /// Solver and controller figures (extra keys).
    #[serde(flatten)]
    pub extra: BTreeMap<String, f64>,
}

impl Record<f64> for Metrics {
    fn visit(&self, v: &mut dyn Visitor<f64>) {
        v.real(
            "force_error_norm",
            "Euclidean norm of the normal-force errors, ‖f_d − f_n‖, N",
            self.force_error_norm,
        );
        v.real(
            "force_error_max",
            "max |f_d − f_n|, N",
            self.force_error_max,
        );
        v.real(
            "force_sse",
            "sum of squared normal-force errors, N²",
            self.force_sse,
        );
        v.real(
            "force_error_rms",
            "root mean square of the normal-force errors, N",
            self.force_error_rms,
        );
        v.real(
            "position_error_norm",
            "norm of the position errors along the position-controlled axes, m",
            self.position_error_norm,
        );
        v.real(
            "position_error_max",
            "max |position error|, m",
            self.position_error_max,
        );
        v.real(
            "position_error_rms",
            "root mean square of the position errors, m",
            self.position_error_rms,
        );
        v.count(
            "window_samples",
            "samples inside the evaluation window",
            self.window_samples,
        );
        v.real(
            "contact_lost_s",
            "time without contact while contact was required, s",
            self.contact_lost_s,
        );
        v.count("steps", "control steps run", self.steps);
        v.text(
            "stopped",
            "why a safety limit or fault stopped the run, or null",
            self.stopped.as_deref(),
        );
        v.label(
            "force_source",
            "the force scored: the simulator's true one, or the measured one",
            self.force_source.name(),
            ForceSource::NAMES,
        );
        if let Some(x) = self.measured_force_error_norm {
            v.real(
                "measured_force_error_norm",
                "‖f_d − f_m‖ of the force the controller read (sensor, force axis), N",
                x,
            );
        }
        if let Some(x) = self.measured_force_error_max {
            v.real(
                "measured_force_error_max",
                "max |f_d − f_m| of the force the controller read, N",
                x,
            );
        }
        for (k, x) in &self.extra {
            v.real(k, "controller figure over the run", *x);
        }
    }
}

/// The metrics as JSON: the fields in the order of [`Record::visit`].
impl Serialize for Metrics {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        Json(self).serialize(s)
    }
}

/// One sample for the metrics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Desired normal force, N.
    pub f_d: f64,
    /// Actual normal force, N (the scored one).
    pub f_n: f64,
    /// The force the controller read, along the force axis, N (the same as
    /// `f_n` when the metrics score the measured force).
    pub f_m: f64,
    /// Position error on the position-controlled axes, m (see
    /// [`position_error`]).
    pub e_p: f64,
}

/// The first position-controlled task axis: y when force is along x, else x.
pub fn position_axis(force_axis: usize) -> usize {
    if force_axis == 0 {
        1
    } else {
        0
    }
}

/// The position error the metrics count: `R_fᵀ·(x_d − x)` (reference
/// minus tool, both base frame, turned into the task frame `R_f`) over the
/// translational task axes other than the force axis; the absolute value
/// when that is one axis (the planar arm), else the Euclidean length.
/// `x_d` and `x` hold 2 (planar) or 3 coordinates.
pub fn position_error(
    frame: &nalgebra::Matrix3<f64>,
    force_axis: usize,
    x_d: &[f64],
    x: &[f64],
) -> f64 {
    let n = x_d.len().min(x.len()).min(3);
    if n == 2 {
        // the planar arm: the base frame is the task frame
        let pa = position_axis(force_axis);
        return (x_d[pa] - x[pa]).abs();
    }
    let mut d = nalgebra::Vector3::zeros();
    for i in 0..n {
        d[i] = x_d[i] - x[i];
    }
    let e = frame.transpose() * d;
    let mut sq = 0.0;
    for i in (0..n).filter(|&i| i != force_axis) {
        sq += e[i] * e[i];
    }
    sq.sqrt()
}

/// Accumulates metrics sample by sample.
#[derive(Debug, Clone)]
pub struct MetricsAccumulator {
    window: (f64, f64),
    dt: f64,
    contact_threshold: f64,
    f_sse: f64,
    f_max: f64,
    p_sse: f64,
    p_max: f64,
    m_sse: f64,
    m_max: f64,
    lost: u64,
    steps: u64,
    in_window: u64,
}

impl MetricsAccumulator {
    /// Over `window = (t0, t1)`, at control period `dt`; contact is required
    /// when `f_d > contact_threshold`.
    pub fn new(window: (f64, f64), dt: f64, contact_threshold: f64) -> Self {
        Self {
            window,
            dt,
            contact_threshold,
            f_sse: 0.0,
            f_max: 0.0,
            p_sse: 0.0,
            p_max: 0.0,
            m_sse: 0.0,
            m_max: 0.0,
            lost: 0,
            steps: 0,
            in_window: 0,
        }
    }

    /// Adds a sample (counted as a step whether or not it lies in the window).
    pub fn push(&mut self, s: &Sample) {
        self.steps += 1;
        // a sample time that falls on a window edge up to rounding is inside
        let eps = 1e-6 * self.dt;
        if s.t + eps < self.window.0 || s.t - eps > self.window.1 {
            return;
        }
        self.in_window += 1;
        let ef = s.f_d - s.f_n;
        let ep = s.e_p;
        self.f_sse += ef * ef;
        self.f_max = self.f_max.max(ef.abs());
        self.p_sse += ep * ep;
        self.p_max = self.p_max.max(ep.abs());
        let em = s.f_d - s.f_m;
        self.m_sse += em * em;
        self.m_max = self.m_max.max(em.abs());
        if s.f_d > self.contact_threshold && !(s.f_n > 0.0) {
            self.lost += 1;
        }
    }

    /// The metrics so far (scored on `force_source`).
    pub fn finish(&self, stopped: Option<String>, force_source: ForceSource) -> Metrics {
        Metrics {
            force_error_norm: self.f_sse.sqrt(),
            force_error_max: self.f_max,
            force_sse: self.f_sse,
            force_error_rms: rms(self.f_sse, self.in_window),
            position_error_norm: self.p_sse.sqrt(),
            position_error_max: self.p_max,
            position_error_rms: rms(self.p_sse, self.in_window),
            window_samples: self.in_window,
            contact_lost_s: self.lost as f64 * self.dt,
            steps: self.steps,
            stopped,
            force_source,
            measured_force_error_norm: (force_source == ForceSource::True)
                .then(|| self.m_sse.sqrt()),
            measured_force_error_max: (force_source == ForceSource::True).then_some(self.m_max),
            extra: BTreeMap::new(),
        }
    }
}

/// `sqrt(sse / n)`, 0 without samples.
fn rms(sse: f64, n: u64) -> f64 {
    if n == 0 {
        0.0
    } else {
        (sse / n as f64).sqrt()
    }
}

/// What the metrics of a run need besides its samples: written in the
/// log's `experiment` metadata record by the run, read back by the report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunInfo {
    /// Control period, s.
    pub dt: f64,
    /// Evaluation window, s.
    pub window: (f64, f64),
    /// The force-controlled task axis.
    pub force_axis: usize,
    /// Position coordinates (2 or 3).
    pub position_dims: usize,
    /// The task frame in the base frame.
    pub frame: Matrix3<f64>,
    /// A desired force above this requires contact, N.
    pub contact_threshold: f64,
    /// The force the errors are computed from.
    pub force_source: ForceSource,
}

impl RunInfo {
    /// Adds the entries to a metadata record (numbers in their shortest
    /// exact form, so they read back to the bit).
    pub fn to_metadata(&self, meta: &mut BTreeMap<String, String>) {
        let mut put = |k: &str, v: String| {
            meta.insert(k.to_string(), v);
        };
        put("control_period", format!("{:?}", self.dt));
        put("window", format!("{:?},{:?}", self.window.0, self.window.1));
        put("force_axis", self.force_axis.to_string());
        put("position_dims", self.position_dims.to_string());
        put(
            "task_frame",
            (0..9)
                .map(|i| format!("{:?}", self.frame[(i / 3, i % 3)]))
                .collect::<Vec<_>>()
                .join(","),
        );
        put("contact_threshold", format!("{:?}", self.contact_threshold));
        put("force_source", self.force_source.name().to_string());
    }

    /// Reads the entries of [`to_metadata`](Self::to_metadata) back.
    pub fn from_metadata(m: &BTreeMap<String, String>) -> Result<Self, String> {
        let get = |k: &str| m.get(k).ok_or_else(|| format!("no `{k}`"));
        let num = |k: &str| -> Result<f64, String> {
            get(k)?
                .parse::<f64>()
                .map_err(|_| format!("`{k}` is not a number"))
        };
        let nums = |k: &str, n: usize| -> Result<Vec<f64>, String> {
            let v: Result<Vec<f64>, _> = get(k)?.split(',').map(str::parse::<f64>).collect();
            match v {
                Ok(v) if v.len() == n => Ok(v),
                _ => Err(format!("`{k}` is not {n} numbers")),
            }
        };
        let w = nums("window", 2)?;
        let f = nums("task_frame", 9)?;
        let count = |k: &str| -> Result<usize, String> {
            get(k)?
                .parse::<usize>()
                .map_err(|_| format!("`{k}` is not a count"))
        };
        let force_axis = count("force_axis")?;
        let position_dims = count("position_dims")?;
        if !(position_dims == 2 || position_dims == 3) || force_axis >= position_dims {
            return Err("`position_dims` or `force_axis` out of range".into());
        }
        Ok(Self {
            dt: num("control_period")?,
            window: (w[0], w[1]),
            force_axis,
            position_dims,
            frame: Matrix3::from_row_slice(&f),
            contact_threshold: num("contact_threshold")?,
            force_source: match get("force_source")?.as_str() {
                "true" => ForceSource::True,
                "measured" => ForceSource::Measured,
                other => return Err(format!("unknown `force_source` {other:?}")),
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn by_hand() {
        let mut m = MetricsAccumulator::new((0.0, f64::INFINITY), 0.1, 1e-3);
        for (t, f_d, f_n, p_d, p) in [
            (0.0, 1.0, 0.0, 0.0, 0.0),
            (0.1, 2.0, 4.0, 1.0, 0.5),
            (0.2, 1.0, 1.0, 0.0, 0.0),
        ] {
            m.push(&Sample {
                t,
                f_d,
                f_n,
                f_m: f_n + 1.0,
                e_p: position_error(&nalgebra::Matrix3::identity(), 0, &[0.0, p_d], &[0.0, p]),
            });
        }
        let r = m.finish(None, ForceSource::True);
        assert!((r.force_sse - 5.0).abs() < 1e-12);
        assert!((r.force_error_norm - 5f64.sqrt()).abs() < 1e-12);
        assert_eq!(r.force_error_max, 2.0);
        assert_eq!(r.position_error_max, 0.5);
        assert!((r.contact_lost_s - 0.1).abs() < 1e-12);
        assert_eq!(r.steps, 3);
        assert_eq!(r.window_samples, 3);
        assert!((r.force_error_rms - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!((r.position_error_rms - (0.25f64 / 3.0).sqrt()).abs() < 1e-15);
        // the controller's reading, 1 N above the true force: errors 0, -3, -1
        assert_eq!(r.measured_force_error_norm, Some(10f64.sqrt()));
        assert_eq!(r.measured_force_error_max, Some(3.0));
        assert!(m
            .finish(None, ForceSource::Measured)
            .measured_force_error_norm
            .is_none());
        let json = serde_json::to_value(&r).unwrap();
        assert!(json["stopped"].is_null());
        assert_eq!(json["force_source"], "true");
        // read back as the report reads the logged message
        let back: Metrics = serde_json::from_value(json).unwrap();
        assert_eq!(back, r);
    }

    #[test]
    fn position_error_in_the_task_frame() {
        // task frame flipped about x: task z is base −z; force along task z
        let flip = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, -1.0, -1.0));
        let e = position_error(&flip, 2, &[0.3, 0.4, 9.0], &[0.0, 0.0, 0.0]);
        assert!((e - 0.5).abs() < 1e-15);
        // force along x: y and z count
        let e = position_error(&flip, 0, &[7.0, 3.0, 4.0], &[0.0, 0.0, 0.0]);
        assert!((e - 5.0).abs() < 1e-15);
        // planar: the other axis, absolute
        assert_eq!(position_error(&flip, 0, &[1.0, -0.25], &[5.0, 0.0]), 0.25);
    }

    #[test]
    fn window_excludes_samples() {
        let mut m = MetricsAccumulator::new((0.15, 1.0), 0.1, 1e-3);
        for (i, e) in [5.0, 5.0, 1.0].iter().enumerate() {
            m.push(&Sample {
                t: i as f64 * 0.1,
                f_d: *e,
                f_n: 0.0,
                f_m: 0.0,
                e_p: 0.0,
            });
        }
        // only t = 0.2 is inside [0.15, 1.0]
        let r = m.finish(None, ForceSource::True);
        assert_eq!(r.force_sse, 1.0);
        assert_eq!(r.steps, 3);
        assert_eq!(r.window_samples, 1);
        assert_eq!(r.force_error_rms, 1.0);
    }
}
