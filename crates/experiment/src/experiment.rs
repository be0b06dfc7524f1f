//! The experiment file: every section, the robot and the controller by
//! kind ([`crate::registry`]), read from TOML with the places of its errors
//! kept, and `--set` overrides applied.
//!
//! See the README ("Experiments") for every key, and the files under
//! `experiments/` for documented examples.

use std::path::{Path, PathBuf};

use forcectl_config::tagged::{Keys, Rule};
use forcectl_config::{offset_of, ConfigError, Locator};
use serde::Deserialize;

use crate::registry::{LawSpec, RobotSpec};
use crate::schema::{
    Axis, EnvironmentSpec, FaultSpec, InnerModelSpec, MetricsSpec, ReferenceSpec, ReplaySpec,
    RunSpec, SafetySpec, SensorSpec, TaskSpec,
};

/// A whole experiment.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// A short name.
    #[serde(default)]
    pub name: Option<String>,
    /// What the experiment reproduces.
    #[serde(default)]
    pub description: Option<String>,
    /// Duration, period, pacing.
    pub run: RunSpec,
    /// The robot.
    pub robot: RobotSpec,
    /// The surface the robot touches (none: free motion).
    #[serde(default)]
    pub environment: Option<EnvironmentSpec>,
    /// The simulated force sensor.
    #[serde(default)]
    pub sensor: SensorSpec,
    /// Desired force and motion.
    pub reference: ReferenceSpec,
    /// The control law.
    pub controller: ControllerSpec,
    /// The task's phases: an approach before the law, a lift-off after it
    /// (none: the law runs the whole run).
    #[serde(default)]
    pub task: Option<TaskSpec>,
    /// How the metrics are computed.
    #[serde(default)]
    pub metrics: MetricsSpec,
    /// The safety supervisor (on by default, with conservative limits).
    #[serde(default)]
    pub safety: SafetySpec,
    /// Faults injected (`[[faults]]`).
    #[serde(default)]
    pub faults: Vec<FaultSpec>,
    /// Drive the loop from a recorded log instead of the simulator.
    #[serde(default)]
    pub replay: Option<ReplaySpec>,
    /// Devices in place of simulated parts ([`crate::hardware`]).
    #[serde(default)]
    pub hardware: Option<crate::hardware::HardwareSpec>,
}

/// The `[controller]` table: what every control law shares (the task it
/// controls, the model it has of the robot) and, by `kind`, the law.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// The force-controlled task axis (the surface normal, positive into
    /// the material).
    #[serde(default)]
    pub force_axis: Axis,
    /// Chains: the task frame's orientation in the base frame (roll, pitch,
    /// yaw), rad (default 0: the base axes). Task coordinates, gains,
    /// forces and the workspace box are in this frame.
    #[serde(default)]
    pub task_frame: Option<[f64; 3]>,
    /// The controller's estimate of the robot.
    #[serde(default)]
    pub model: InnerModelSpec,
    /// The law (`kind = "..."`), see [`LawSpec`].
    pub law: LawSpec,
}

/// How the tagged tables of an experiment are read (see
/// [`forcectl_config::tagged`]): inner tables first.
const RULES: &[Rule] = &[
    Rule::new("environment.surface", "kind").infer(surface_kind),
    Rule::new("environment.stiffness[]", "kind").shared(&["until"], "piece"),
    Rule::new("environment.offset[]", "kind").shared(&["until"], "piece"),
    Rule::new("sensor.filter", "kind").or_if_empty("none"),
    Rule::new("reference.force", "kind"),
    Rule::new("reference.position", "kind"),
    Rule::new("safety.reaction", "kind").or("retract"),
    Rule::new("faults[]", "kind").shared(&["start", "duration"], "fault"),
    Rule::new("robot", "model").infer(robot_model),
    Rule::new("controller.surface_estimate[]", "kind").shared(&["until"], "piece"),
    Rule::new("controller.stiffness_estimate[]", "kind").shared(&["until"], "piece"),
    Rule::new("controller", "kind").shared(&["force_axis", "task_frame", "model"], "law"),
];

/// A planar arm's surface is a line `{ from, to, inward }` without `kind`.
fn surface_kind(k: &Keys) -> Option<&'static str> {
    (k.has("from") || k.has("to") || k.has("inward")).then_some("line")
}

/// The robot model from the keys when `model` is omitted.
fn robot_model(k: &Keys) -> Option<&'static str> {
    if k.has("urdf") {
        Some("urdf")
    } else if k.has("dh") || k.string("preset") == Some("pa10") {
        Some("dh")
    } else if k.string("preset") == Some("puma560_links_2_3") {
        Some("planar_2link")
    } else {
        None
    }
}

/// Deserialises an experiment without building it (no file is read, no
/// value past the types checked).
pub fn parse_str(text: &str, file: Option<PathBuf>) -> Result<Experiment, ConfigError> {
    forcectl_config::tagged::from_str(text, file, RULES)
}

/// An experiment with the text it came from: what the run builds.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The experiment.
    pub experiment: Experiment,
    /// The TOML text after `--set` overrides (what the log stores).
    pub resolved: String,
    /// The text as read, before the overrides (error places refer to it).
    pub original: String,
    /// The file it was read from.
    pub file: Option<PathBuf>,
    /// The `--set` overrides applied.
    pub overrides: Vec<(String, String)>,
}

impl Loaded {
    /// Finds the places of errors in the resolved text.
    pub fn locator(&self) -> Locator<'_> {
        Locator::new(&self.resolved, self.file.clone())
    }

    /// `e`, reported against the `--set` flag that gave the value it is
    /// placed in, if one did.
    pub fn attribute(&self, e: ConfigError) -> ConfigError {
        attribute(
            &self.original,
            &self.resolved,
            self.file.as_ref(),
            &self.overrides,
            e,
        )
    }
}

fn attribute(
    original: &str,
    resolved: &str,
    file: Option<&PathBuf>,
    overrides: &[(String, String)],
    mut e: ConfigError,
) -> ConfigError {
    let Some(place) = e.place.clone() else {
        return e;
    };
    if overrides.is_empty() {
        return e;
    }
    let offset = offset_of(resolved, place.line, place.column);
    let locator = Locator::new(resolved, file.cloned());
    let flag = |k: &str, v: &str| format!("--set {k}={v}");
    // an error inside a value a flag gave
    if let Some(f) = overrides.iter().find_map(|(k, v)| {
        locator
            .span(k)
            .filter(|s| s.start <= offset && offset < s.end.max(s.start + 1))
            .map(|_| flag(k, v))
    }) {
        return ConfigError::new(format!("{f}: {}", e.message));
    }
    // an error placed on a table that holds a value a flag changed (a
    // tagged table whose tag the flag broke, `--set robot.preset=true`),
    // when the file alone reads: the flag
    let line_at = |at: usize| resolved[..at.min(resolved.len())].matches('\n').count() + 1;
    if let Some(f) = overrides.iter().find_map(|(k, v)| {
        let parts: Vec<&str> = k.split('.').collect();
        (1..parts.len())
            .filter_map(|n| locator.span(&parts[..n].join(".")))
            .any(|s| line_at(s.start) == place.line)
            .then(|| flag(k, v))
    }) {
        if parse_str(original, file.cloned()).is_ok() {
            return ConfigError::new(format!("{f}: {}", e.message));
        }
    }
    let map = forcectl_config::overrides::line_map(original, resolved);
    match map.get(place.line.saturating_sub(1)).copied().flatten() {
        // a line of the file: its line there (the flags may have moved it)
        Some(line) => {
            if let Some(p) = &mut e.place {
                p.line = line;
            }
            e
        }
        // a line a flag wrote (a new key, a new table's header): the flag
        // whose value comes first at or after it
        None => {
            let line_of = |k: &str| {
                locator.span(k).map(|s| {
                    resolved[..s.start.min(resolved.len())]
                        .matches('\n')
                        .count()
                        + 1
                })
            };
            let chosen = overrides
                .iter()
                .filter_map(|(k, v)| line_of(k).map(|l| (l, k, v)))
                .filter(|(l, _, _)| *l >= place.line)
                .min_by_key(|(l, _, _)| *l)
                .map(|(_, k, v)| flag(k, v))
                .unwrap_or_else(|| {
                    let (k, v) = &overrides[overrides.len() - 1];
                    flag(k, v)
                });
            ConfigError::new(format!("{chosen}: {}", e.message))
        }
    }
}

/// Reads an experiment file and applies `--set` overrides: the
/// experiment deserialised, not yet built ([`crate::build`] does that, once).
pub fn load_file(path: &Path, overrides: &[(String, String)]) -> Result<Loaded, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
        place: None,
        file: Some(path.to_path_buf()),
        message: format!("cannot read experiment: {e}"),
    })?;
    load_str(&text, Some(path.to_path_buf()), overrides)
}

/// [`load_file`] for a text (`file` names it in messages).
pub fn load_str(
    text: &str,
    file: Option<PathBuf>,
    overrides: &[(String, String)],
) -> Result<Loaded, ConfigError> {
    let resolved = forcectl_config::overrides::apply(text, overrides)?;
    let experiment = parse_str(&resolved, file.clone())
        .map_err(|e| attribute(text, &resolved, file.as_ref(), overrides, e))?;
    Ok(Loaded {
        experiment,
        original: text.to_string(),
        resolved,
        file,
        overrides: overrides.to_vec(),
    })
}
