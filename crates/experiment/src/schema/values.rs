//! Values shared by the sections: vectors per axis, task axes, time
//! profiles, references, the sensor.

use std::fmt;

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;

/// A value per axis (task axes `[x, y]` of a planar arm, `[x, y, z, rx,
/// ry, rz]` of a 6-joint chain, or one per joint or sensor channel); one
/// number sets all. The count is checked against the robot when the
/// experiment is built.
#[derive(Debug, Clone, PartialEq)]
pub struct Axes(pub Vec<f64>);

impl Axes {
    /// Every axis set to `v`.
    pub fn splat(v: f64) -> Self {
        Axes(vec![v])
    }

    /// One value given for all axes.
    pub fn is_splat(&self) -> bool {
        self.0.len() == 1
    }

    /// The values for `n` axes, or `None` if neither one nor `n` were given.
    pub fn values(&self, n: usize) -> Option<Vec<f64>> {
        match self.0.len() {
            1 => Some(vec![self.0[0]; n]),
            k if k == n => Some(self.0.clone()),
            _ => None,
        }
    }
}

impl Default for Axes {
    fn default() -> Self {
        Axes::splat(0.0)
    }
}

impl<'de> Deserialize<'de> for Axes {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Axes;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of numbers (one per axis)")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Axes, E> {
                Ok(Axes::splat(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Axes, E> {
                Ok(Axes::splat(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Axes, E> {
                Ok(Axes::splat(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Axes, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                if v.is_empty() {
                    return Err(de::Error::invalid_length(0, &self));
                }
                Ok(Axes(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// Task axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// x (index 0).
    #[default]
    X,
    /// y (index 1).
    Y,
    /// z (index 2; chains).
    Z,
}

impl Axis {
    /// Index in task space.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// A box `{ min = [..], max = [..] }` (one entry per coordinate).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Lower corner.
    pub min: Vec<f64>,
    /// Upper corner.
    pub max: Vec<f64>,
}

/// A membership function: `{ mf = "trapezoid", params = [a, b, c, d] }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MfSpec {
    /// Its kind (the names of the fuzzy-system schema).
    pub mf: String,
    /// Its parameters, in the schema's order.
    pub params: Vec<f64>,
}

/// A time profile: one number, or a list of pieces, each valid until its `until`.
#[derive(Debug, Clone, PartialEq)]
pub enum ProfileSpec {
    /// A constant.
    Constant(f64),
    /// Pieces in time order.
    Pieces(Vec<PieceSpec>),
}

impl<'de> Deserialize<'de> for ProfileSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = ProfileSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of profile pieces")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<ProfileSpec, E> {
                Ok(ProfileSpec::Constant(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<ProfileSpec, E> {
                Ok(ProfileSpec::Constant(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<ProfileSpec, E> {
                Ok(ProfileSpec::Constant(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<ProfileSpec, A::Error> {
                let mut v = Vec::new();
                while let Some(p) = seq.next_element()? {
                    v.push(p);
                }
                Ok(ProfileSpec::Pieces(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// One piece of a profile: `{ until, kind = "...", ... }`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PieceSpec {
    /// End of the piece (exclusive), s; omit on the last.
    #[serde(default)]
    pub until: Option<f64>,
    /// The piece.
    pub piece: PieceKind,
}

/// Kinds of profile piece.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum PieceKind {
    /// `value`.
    Constant {
        /// The value.
        value: f64,
    },
    /// `offset + amplitude·sin(omega·t + phase)`.
    Sine {
        /// Mean.
        offset: f64,
        /// Amplitude.
        amplitude: f64,
        /// Angular frequency, rad/s.
        omega: f64,
        /// Phase, rad (default 0).
        #[serde(default)]
        phase: f64,
    },
    /// `offset + amplitude·sin(exp(rate·t))`.
    SineExp {
        /// Mean.
        offset: f64,
        /// Amplitude.
        amplitude: f64,
        /// Growth rate of the phase, 1/s.
        rate: f64,
    },
    /// `scale·exp(−rate·(t − t0))`.
    Exp {
        /// Value at `t0`.
        scale: f64,
        /// Decay rate, 1/s.
        rate: f64,
        /// Reference time, s (default 0).
        #[serde(default)]
        t0: f64,
    },
    /// Linear from `from` at `t0` to `to` at `t1`.
    Ramp {
        /// Start value.
        from: f64,
        /// End value.
        to: f64,
        /// Start time, s.
        t0: f64,
        /// End time, s.
        t1: f64,
    },
}

/// The `[reference]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSpec {
    /// Desired normal force `f_d(t)`.
    pub force: ForceRefSpec,
    /// Desired tool position `x_d(t)` (the force axis entry is unused by force control).
    pub position: PositionRefSpec,
}

/// `reference.force`.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ForceRefSpec {
    /// `value` throughout, N.
    Constant {
        /// The force, N.
        value: f64,
    },
    /// From `from` to `to`, starting at `start`, over `rise` seconds, with
    /// the quintic smoothstep `10s³ − 15s⁴ + 6s⁵` (zero slope and curvature
    /// at both ends).
    SmoothStep {
        /// Initial force, N (default 0).
        #[serde(default)]
        from: f64,
        /// Final force, N.
        to: f64,
        /// Start time, s (default 0).
        #[serde(default)]
        start: f64,
        /// Rise time, s.
        rise: f64,
    },
}

/// `reference.position`.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum PositionRefSpec {
    /// `from` throughout.
    Constant {
        /// The position, m: `[x, y]` (planar arm) or `[x, y, z]` (chains,
        /// base frame; default: the tool at `robot.q0`).
        #[serde(default)]
        from: Option<Vec<f64>>,
    },
    /// From `from` to `to` with a quintic time law starting at `start`,
    /// lasting `duration` (zero velocity and acceleration at both ends).
    Quintic {
        /// Start position, m (chains: default the tool at `robot.q0`).
        #[serde(default)]
        from: Option<Vec<f64>>,
        /// End position, m.
        to: Vec<f64>,
        /// Start time, s (default 0).
        #[serde(default)]
        start: f64,
        /// Duration, s.
        duration: f64,
    },
    /// A target read by a tracker ([PositionInterface]'s optical tracker):
    /// a recorded (`samples`) or generated (`hand`) target path, sampled at
    /// `rate` and seen `delay` seconds late, held between samples.
    Tracked {
        /// Start position, m (chains: default the tool at `robot.q0`):
        /// where a `hand` path starts.
        #[serde(default)]
        from: Option<Vec<f64>>,
        /// The tracker's sample rate, Hz.
        rate: f64,
        /// The tracker's transport delay, s (default 0).
        #[serde(default)]
        delay: f64,
        /// A recorded target: rows `[t, x, y]` (planar) or `[t, x, y, z]`,
        /// times increasing, interpolated linearly, held after the last.
        #[serde(default)]
        samples: Option<Vec<Vec<f64>>>,
        /// A recorded target in a CSV file (relative to the experiment
        /// file): columns `t, x, y` (planar) or `t, x, y, z`, s and m, times
        /// increasing; a first line of names is a header, `#` starts a comment.
        #[serde(default)]
        file: Option<String>,
        /// A generated target: a hand moving through waypoints.
        #[serde(default)]
        hand: Option<HandSpec>,
    },
}

/// `reference.position.hand`: a hand moving from `from` through `waypoints`,
/// each move a minimum-jerk stroke at the mean `speed`, with a pause
/// `dwell` before each and a tremor.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandSpec {
    /// The points the hand moves to, in order, m.
    pub waypoints: Vec<Vec<f64>>,
    /// Mean speed of each stroke, m/s.
    pub speed: f64,
    /// Pause before each stroke, s (default 0).
    #[serde(default)]
    pub dwell: f64,
    /// Start time of the first stroke, s (default 0).
    #[serde(default)]
    pub start: f64,
    /// Tremor amplitude on every coordinate, m (default 0).
    #[serde(default)]
    pub tremor_amplitude: f64,
    /// Tremor frequency, Hz (default 2; below half the tracker's rate).
    #[serde(default = "default_tremor_frequency")]
    pub tremor_frequency: f64,
}

fn default_tremor_frequency() -> f64 {
    2.0
}

impl PositionRefSpec {
    /// The start position, if given.
    pub fn from(&self) -> Option<&Vec<f64>> {
        match self {
            PositionRefSpec::Constant { from }
            | PositionRefSpec::Quintic { from, .. }
            | PositionRefSpec::Tracked { from, .. } => from.as_ref(),
        }
    }
}

/// The `[sensor]` table (the simulated force sensor).
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Standard deviation of white noise per channel, N (N·m).
    #[serde(default)]
    pub noise_std: Axes,
    /// Constant bias per channel, N (N·m).
    #[serde(default)]
    pub bias: Axes,
    /// Quantisation step (1 LSB) per channel, N (default 0: none).
    #[serde(default)]
    pub resolution: Axes,
    /// Sample rate, Hz (default: a new sample every control period).
    #[serde(default)]
    pub rate: Option<f64>,
    /// Transport delay, s (default 0; rounded up to the sample period).
    #[serde(default)]
    pub delay: f64,
    /// Seed of the noise generator.
    #[serde(default)]
    pub seed: u64,
    /// Low-pass filter applied to the measurement at the control rate.
    #[serde(default)]
    pub filter: FilterSpec,
    /// What the sensor measures of the contact force.
    #[serde(default)]
    pub reports: SensorReports,
}

/// `[sensor] reports`: what a simulated sensor measures of the contact force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SensorReports {
    /// `"wrench"`: the whole force, normal force and friction, base frame
    /// (what a real force/torque sensor gives).
    #[default]
    Wrench,
    /// `"normal"`: the normal force alone, along the true surface normal (what
    /// [BaptistaPredictive]'s simulation gives its controller).
    Normal,
}

/// A filter: `{ kind = "butterworth2", cutoff = 50.0 }`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Default)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum FilterSpec {
    /// No filter.
    #[default]
    None,
    /// First-order low-pass.
    FirstOrder {
        /// Cut-off frequency, Hz.
        cutoff: f64,
    },
    /// Second-order Butterworth.
    Butterworth2 {
        /// Cut-off frequency, Hz.
        cutoff: f64,
    },
}
