//! `forcectl report`: the metrics recomputed from a log, and the series to
//! plot, from nothing but the MCAP file (what the metrics need of the run is
//! in its `experiment` metadata record: the period, window, task frame and
//! force axis, and which force was scored).

use std::path::Path;

use forcectl_log::{read_log, ReadLog};

use crate::error::{ConfigError, Error};

use crate::metrics::{
    position_axis, position_error, ForceSource, Metrics, MetricsAccumulator, RunInfo, Sample,
};

/// What a log says about its run.
#[derive(Debug, Clone)]
pub struct Report {
    /// The metrics recomputed from the logged samples.
    pub metrics: Metrics,
    /// The metrics the run itself wrote (`/metrics`), if the log has them.
    pub logged: Option<Metrics>,
    /// Time, s.
    pub t: Vec<f64>,
    /// Normal force (the one the run scored: true in simulation, else measured), N.
    pub force: Vec<f64>,
    /// Desired force, N.
    pub force_ref: Vec<f64>,
    /// Position along the (first) position-controlled task axis, m.
    pub position: Vec<f64>,
    /// Its reference, m.
    pub position_ref: Vec<f64>,
    /// The position error the metrics count, m.
    pub position_error: Vec<f64>,
    /// The friction (tangential) force: true in simulation, else measured
    /// along the first position axis, N.
    pub friction: Vec<f64>,
    /// The controller's internals the papers plot (`x_v`, `γ`, adapted
    /// gains and consequents), those of [`INTERNALS`] the log has, at `t`.
    pub internals: Vec<Internal>,
    /// The experiment's TOML as the run resolved it (after `--set`).
    pub toml: Option<String>,
    /// The log was cut short (a killed run): these are its complete chunks.
    pub truncated: bool,
    /// Chunks of the log left out as damaged (see [`ReadLog::damaged`]):
    /// the metrics are those of the samples left.
    pub damaged: Vec<String>,
}

/// A controller internal over the run: one series per component.
#[derive(Debug, Clone, PartialEq)]
pub struct Internal {
    /// The field of `/controller/state` (`x_v`).
    pub field: &'static str,
    /// What it is, for an axis (`virtual position x_v`).
    pub what: &'static str,
    /// Its unit (`m`; `1` for a pure number).
    pub unit: &'static str,
    /// One series per component (one for a scalar), each as long as `t`.
    pub values: Vec<Vec<f64>>,
}

/// The internals of `/controller/state` the report draws, in this order:
/// the field, what it is, its unit. The virtual trajectory and scaling
/// factor of [BaptistaPredictive], the adapted gains of
/// [RobustAdaptiveImpedance], the fuzzy-tuned gain of [LlamaPA10], the learned
/// consequents and inverse-model output of [MarquesFuzzyAdaptive], the
/// admittance increment of [PositionInterface].
pub const INTERNALS: &[(&str, &str, &str)] = &[
    ("x_v", "virtual position x_v", "m"),
    ("gamma", "scaling factor γ", "1"),
    ("theta_f", "force gains θ_f = [k_p, k_v]", "m/N, m/(N·s)"),
    ("theta_t", "tracking gains θ_t = [k_p, k_v]", "1/s, 1"),
    ("k_pf", "force gain K_pf (diagonal)", "1"),
    ("centres", "consequent centres C_l", "normalised"),
    ("delta", "inverse-model output δ", "normalised"),
    ("dz", "admittance increment Δz", "m"),
];

fn num(v: &serde_json::Value, key: &str) -> Option<f64> {
    v.get(key).and_then(|x| x.as_f64())
}

fn point(v: &serde_json::Value, key: &str, dims: usize) -> Vec<f64> {
    (0..dims)
        .map(|i| {
            v.get(key)
                .and_then(|x| x.get(i))
                .and_then(|x| x.as_f64())
                .unwrap_or(f64::NAN)
        })
        .collect()
}

/// Reads a log written by `forcectl run` and recomputes its metrics.
pub fn report(path: &Path) -> Result<Report, Error> {
    if let Err(e) = std::fs::metadata(path) {
        return Err(ConfigError {
            place: None,
            file: Some(path.to_path_buf()),
            message: format!("cannot read log: {e}"),
        }
        .into());
    }
    // an MCAP file starts with its magic: anything else is not a log at all
    let mut head = [0u8; 8];
    let starts = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head))
        .is_ok();
    if !starts || head != [0x89, b'M', b'C', b'A', b'P', 0x30, b'\r', b'\n'] {
        return Err(ConfigError {
            place: None,
            file: Some(path.to_path_buf()),
            message: "not an MCAP file (it does not start with the MCAP magic)".into(),
        }
        .into());
    }
    let log = read_log(path)?;
    from_log(path, &log)
}

/// [`report`] on a log already read.
pub fn from_log(path: &Path, log: &ReadLog) -> Result<Report, Error> {
    let bad = |m: &str| -> Error {
        ConfigError {
            place: None,
            file: Some(path.to_path_buf()),
            message: m.to_string(),
        }
        .into()
    };
    let meta = log
        .metadata
        .get("experiment")
        .ok_or_else(|| bad("not a forcectl log: no `experiment` metadata record"))?;
    let run =
        RunInfo::from_metadata(meta).map_err(|m| bad(&format!("the log's run metadata: {m}")))?;
    let (fa, dims, frame, dt, window) = (
        run.force_axis,
        run.position_dims,
        run.frame,
        run.dt,
        run.window,
    );
    let pa = position_axis(fa);
    let empty = Vec::new();
    let get = |topic: &str| log.messages.get(topic).unwrap_or(&empty);
    let refs = get("/reference");
    let pose = get("/robot/ee_pose");
    let contact = get("/sim/contact");
    let wrench = get("/sensor/wrench");
    let (forces, force_key): (&Vec<(u64, serde_json::Value)>, &str) = match run.force_source {
        ForceSource::True => (contact, "normal_force"),
        ForceSource::Measured => (wrench, "normal"),
    };
    // the topics' messages of one control period share its log time: pair
    // them by it (a damaged chunk may have taken some of a period's messages)
    let by_time = |msgs: &'_ [(u64, serde_json::Value)]| -> std::collections::HashMap<u64, usize> {
        msgs.iter().enumerate().map(|(i, (t, _))| (*t, i)).collect()
    };
    let (pose_at, force_at, wrench_at) = (by_time(pose), by_time(forces), by_time(wrench));
    let state = get("/controller/state");
    let (state_at, contact_at) = (by_time(state), by_time(contact));
    // the internals the log has, with their components (from the first message)
    let mut internals: Vec<Internal> = Vec::new();
    if let Some((_, first)) = state.first() {
        for (field, what, unit) in INTERNALS {
            let parts = match first.get(*field) {
                Some(serde_json::Value::Array(a)) => a.len(),
                Some(serde_json::Value::Number(_)) => 1,
                _ => continue,
            };
            internals.push(Internal {
                field,
                what,
                unit,
                values: vec![Vec::new(); parts],
            });
        }
    }
    let samples: Vec<(usize, usize, usize, Option<usize>)> = refs
        .iter()
        .enumerate()
        .filter_map(|(i, (t, _))| {
            Some((
                i,
                *pose_at.get(t)?,
                *force_at.get(t)?,
                wrench_at.get(t).copied(),
            ))
        })
        .collect();
    let n = samples.len();
    if n == 0 {
        return Err(bad(
            "the log holds no samples (/reference, /robot/ee_pose and a force topic)",
        ));
    }
    let logged: Option<Metrics> = get("/metrics")
        .last()
        .and_then(|(_, m)| serde_json::from_value(m.clone()).ok());
    let mut acc = MetricsAccumulator::new(window, dt, run.contact_threshold);
    let mut r = Report {
        metrics: acc.finish(None, run.force_source),
        logged: logged.clone(),
        t: Vec::with_capacity(n),
        force: Vec::with_capacity(n),
        force_ref: Vec::with_capacity(n),
        position: Vec::with_capacity(n),
        position_ref: Vec::with_capacity(n),
        position_error: Vec::with_capacity(n),
        friction: Vec::with_capacity(n),
        internals,
        toml: meta.get("toml").cloned(),
        truncated: log.truncated,
        damaged: log.damaged.clone(),
    };
    for &(i, ip, ifc, iw) in &samples {
        let (rf, ps, fc) = (&refs[i].1, &pose[ip].1, &forces[ifc].1);
        let f_n = num(fc, force_key).unwrap_or(f64::NAN);
        let t = num(rf, "t").unwrap_or(refs[i].0 as f64 * 1e-9);
        let (x_d, x) = (point(rf, "position", dims), point(ps, "position", dims));
        let s = Sample {
            t,
            f_d: num(rf, "force").unwrap_or(f64::NAN),
            f_n,
            f_m: match run.force_source {
                ForceSource::True => iw
                    .and_then(|k| num(&wrench[k].1, "normal"))
                    .unwrap_or(f64::NAN),
                ForceSource::Measured => f_n,
            },
            e_p: position_error(&frame, fa, &x_d, &x),
        };
        acc.push(&s);
        let task = |p: &[f64]| {
            let mut v = nalgebra::Vector3::zeros();
            for (i, x) in p.iter().enumerate() {
                v[i] = *x;
            }
            (frame.transpose() * v)[pa]
        };
        r.t.push(t);
        r.force.push(s.f_n);
        r.force_ref.push(s.f_d);
        r.position.push(task(&x));
        r.position_ref.push(task(&x_d));
        r.position_error.push(s.e_p);
        let time = refs[i].0;
        r.friction.push(
            match run.force_source {
                ForceSource::True => contact_at
                    .get(&time)
                    .and_then(|&k| num(&contact[k].1, "tangential_force")),
                ForceSource::Measured => iw.and_then(|k| num(&wrench[k].1, "tangential")),
            }
            .unwrap_or(f64::NAN),
        );
        let st = state_at.get(&time).map(|&k| &state[k].1);
        for int in &mut r.internals {
            let v = st.and_then(|m| m.get(int.field));
            let parts = int.values.len();
            for (j, series) in int.values.iter_mut().enumerate() {
                let x = match v {
                    Some(serde_json::Value::Array(a)) if a.len() == parts => a[j].as_f64(),
                    Some(x) if parts == 1 => x.as_f64(),
                    _ => None,
                };
                series.push(x.unwrap_or(f64::NAN));
            }
        }
    }
    let stopped = logged.as_ref().and_then(|m| m.stopped.clone()).or_else(|| {
        get("/safety")
            .first()
            .and_then(|(_, m)| m.get("reason").and_then(|x| x.as_str()).map(String::from))
    });
    r.metrics = acc.finish(stopped, run.force_source);
    if let Some(l) = &logged {
        r.metrics.extra = l.extra.clone();
    }
    Ok(r)
}

/// Short names that tell runs apart, for a legend: each run's experiment
/// (its `name`, else the log's file stem) and, among runs of the same
/// experiment, the TOML values that differ between them (the overrides:
/// `icft (controller.impedance.stiffness=[250, 5000])`), at most three
/// keys, then "…". Runs that are still alike get their file stem.
pub fn labels(logs: &[&Path], reports: &[Report]) -> Vec<String> {
    let stem = |p: &Path| {
        p.file_stem().map_or_else(
            || p.display().to_string(),
            |s| s.to_string_lossy().into_owned(),
        )
    };
    let flat: Vec<std::collections::BTreeMap<String, String>> = reports
        .iter()
        .map(|r| {
            let mut out = std::collections::BTreeMap::new();
            if let Some(t) = r
                .toml
                .as_deref()
                .and_then(|t| t.parse::<toml::Table>().ok())
            {
                flatten("", &toml::Value::Table(t), &mut out);
            }
            out
        })
        .collect();
    let names: Vec<String> = logs
        .iter()
        .zip(&flat)
        .map(|(p, f)| {
            f.get("name")
                .map(|n| n.trim_matches('"').to_string())
                .unwrap_or_else(|| stem(p))
        })
        .collect();
    let mut out: Vec<String> = (0..reports.len())
        .map(|i| {
            let same: Vec<usize> = (0..reports.len())
                .filter(|&j| names[j] == names[i])
                .collect();
            if same.len() < 2 {
                return names[i].clone();
            }
            let keys: std::collections::BTreeSet<&String> =
                same.iter().flat_map(|&j| flat[j].keys()).collect();
            let differ: Vec<String> = keys
                .into_iter()
                .filter(|k| *k != "description" && !k.ends_with(".seed_note"))
                .filter(|k| same.iter().any(|&j| flat[j].get(*k) != flat[i].get(*k)))
                .map(|k| format!("{k}={}", flat[i].get(k).map_or("-", String::as_str)))
                .collect();
            match differ.len() {
                0 => names[i].clone(),
                1..=3 => format!("{} ({})", names[i], differ.join(", ")),
                _ => format!("{} ({}, …)", names[i], differ[..3].join(", ")),
            }
        })
        .collect();
    for i in 0..out.len() {
        if out.iter().filter(|l| **l == out[i]).count() > 1 {
            let dup = out[i].clone();
            for (j, l) in out.iter_mut().enumerate() {
                if *l == dup {
                    *l = format!("{dup} [{}]", stem(logs[j]));
                }
            }
        }
    }
    out
}

/// `a.b.c = value` for every leaf of a TOML value (arrays are leaves).
fn flatten(prefix: &str, v: &toml::Value, out: &mut std::collections::BTreeMap<String, String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, x, out);
            }
        }
        leaf => {
            out.insert(prefix.to_string(), leaf.to_string());
        }
    }
}
