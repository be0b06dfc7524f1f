//! Foxglove's well-known message types, so Foxglove's 3D panel shows a run:
//! `foxglove.FrameTransforms` (the robot's link frames) and
//! `foxglove.SceneUpdate` (the arm, the surface, the contact force), JSON
//! encoded, each channel with Foxglove's own published JSON schema
//! (`crates/log/foxglove/`, from npm `@foxglove/schemas` 2.1.0, MIT).
//!
//! Messages borrow what they show: serialising one into the writer's reused
//! buffer allocates nothing.

use serde::Serialize;

/// `foxglove.FrameTransforms`' JSON schema, as published.
pub const FRAME_TRANSFORMS_SCHEMA: &str = include_str!("../foxglove/FrameTransforms.json");
/// `foxglove.SceneUpdate`'s JSON schema, as published.
pub const SCENE_UPDATE_SCHEMA: &str = include_str!("../foxglove/SceneUpdate.json");
/// [`FRAME_TRANSFORMS_SCHEMA`] as a log stores it: minified, keys sorted (serde_json's
/// encoding of the published schema; a test keeps the two in step).
pub const FRAME_TRANSFORMS_SCHEMA_MIN: &str = include_str!("../foxglove/FrameTransforms.min.json");
/// [`SCENE_UPDATE_SCHEMA`] as a log stores it (see [`FRAME_TRANSFORMS_SCHEMA_MIN`]).
pub const SCENE_UPDATE_SCHEMA_MIN: &str = include_str!("../foxglove/SceneUpdate.min.json");

/// A Foxglove message type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `foxglove.FrameTransforms`.
    FrameTransforms,
    /// `foxglove.SceneUpdate`.
    SceneUpdate,
}

impl Kind {
    /// The schema's well-known name.
    pub fn schema_name(self) -> &'static str {
        match self {
            Kind::FrameTransforms => "foxglove.FrameTransforms",
            Kind::SceneUpdate => "foxglove.SceneUpdate",
        }
    }

    /// The schema as a log stores it, encoded: written as it is, with no parsing (the
    /// published SceneUpdate schema is 50 kB of JSON, whose parsing and re-encoding took a
    /// run's start about 2 ms).
    pub fn schema_json(self) -> &'static str {
        match self {
            Kind::FrameTransforms => FRAME_TRANSFORMS_SCHEMA_MIN,
            Kind::SceneUpdate => SCENE_UPDATE_SCHEMA_MIN,
        }
    }

    /// The published JSON schema.
    pub fn schema(self) -> serde_json::Value {
        let text = match self {
            Kind::FrameTransforms => FRAME_TRANSFORMS_SCHEMA,
            Kind::SceneUpdate => SCENE_UPDATE_SCHEMA,
        };
        serde_json::from_str(text).expect("the shipped Foxglove schemas are JSON")
    }
}

/// A time stamp (`sec`, `nsec`).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds, 0 to 999 999 999.
    pub nsec: u32,
}

impl Time {
    /// `t` seconds (clamped at 0).
    pub fn from_secs(t: f64) -> Self {
        let ns = (t.max(0.0) * 1e9).round() as u64;
        Self {
            sec: (ns / 1_000_000_000) as u32,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// A duration (`sec`, `nsec`).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds.
    pub nsec: u32,
}

/// A point or vector, m.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl From<[f64; 3]> for Vector3 {
    fn from(v: [f64; 3]) -> Self {
        Self {
            x: v[0],
            y: v[1],
            z: v[2],
        }
    }
}

/// A rotation as a unit quaternion.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::from([0.0, 0.0, 0.0, 1.0])
    }
}

impl From<[f64; 4]> for Quaternion {
    /// From `[x, y, z, w]`.
    fn from(q: [f64; 4]) -> Self {
        Self {
            x: q[0],
            y: q[1],
            z: q[2],
            w: q[3],
        }
    }
}

/// A pose: position and orientation.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Pose {
    /// Position, m.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

/// A colour, each channel 0 to 1.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Opacity.
    pub a: f64,
}

/// One frame relative to its parent.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct FrameTransform<'a> {
    /// When.
    pub timestamp: Time,
    /// The parent frame.
    pub parent_frame_id: &'a str,
    /// This frame.
    pub child_frame_id: &'a str,
    /// Its origin in the parent frame, m.
    pub translation: Vector3,
    /// Its orientation in the parent frame.
    pub rotation: Quaternion,
}

/// `foxglove.FrameTransforms`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct FrameTransforms<'a> {
    /// The transforms.
    pub transforms: &'a [FrameTransform<'a>],
}

/// An arrow along its pose's +x axis.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Arrow {
    /// Where its tail is and where it points (+x).
    pub pose: Pose,
    /// Shaft length, m.
    pub shaft_length: f64,
    /// Shaft diameter, m.
    pub shaft_diameter: f64,
    /// Head length, m.
    pub head_length: f64,
    /// Head diameter, m.
    pub head_diameter: f64,
    /// Colour.
    pub color: Color,
}

/// A box.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Cube {
    /// Its centre and axes.
    pub pose: Pose,
    /// Side lengths, m.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// Connected line segments through `points` (a line strip, type 0).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LineStrip<'a> {
    /// 0: `LINE_STRIP`.
    #[serde(rename = "type")]
    pub kind: u8,
    /// The points' frame in the entity's.
    pub pose: Pose,
    /// Thickness, m.
    pub thickness: f64,
    /// Thickness in pixels instead.
    pub scale_invariant: bool,
    /// The points, m.
    pub points: &'a [Vector3],
    /// Colour.
    pub color: Color,
    /// Per-point colours (none).
    pub colors: &'a [Color],
    /// Indices (none: every point in order).
    pub indices: &'a [u32],
}

/// A key-value pair.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct KeyValue<'a> {
    /// Key.
    pub key: &'a str,
    /// Value.
    pub value: &'a str,
}

/// A primitive this crate does not write: always an empty list.
#[derive(Debug, Clone, Copy, Serialize)]
pub enum Unused {}

/// One entity of a scene.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SceneEntity<'a> {
    /// When.
    pub timestamp: Time,
    /// The frame its primitives are in.
    pub frame_id: &'a str,
    /// Its id: a later entity of the same id replaces it.
    pub id: &'a str,
    /// How long it shows (0: until replaced).
    pub lifetime: Duration,
    /// Moves with its frame after `timestamp`.
    pub frame_locked: bool,
    /// Key-value pairs.
    pub metadata: &'a [KeyValue<'a>],
    /// Arrows.
    pub arrows: &'a [Arrow],
    /// Boxes.
    pub cubes: &'a [Cube],
    /// Spheres (none).
    pub spheres: &'a [Unused],
    /// Cylinders (none).
    pub cylinders: &'a [Unused],
    /// Lines.
    pub lines: &'a [LineStrip<'a>],
    /// Triangles (none).
    pub triangles: &'a [Unused],
    /// Texts (none).
    pub texts: &'a [Unused],
    /// Models (none).
    pub models: &'a [Unused],
}

impl<'a> SceneEntity<'a> {
    /// An entity with no primitives yet, in `frame_id`, shown until replaced.
    pub fn new(t: f64, frame_id: &'a str, id: &'a str) -> Self {
        Self {
            timestamp: Time::from_secs(t),
            frame_id,
            id,
            lifetime: Duration::default(),
            frame_locked: false,
            metadata: &[],
            arrows: &[],
            cubes: &[],
            spheres: &[],
            cylinders: &[],
            lines: &[],
            triangles: &[],
            texts: &[],
            models: &[],
        }
    }
}

/// `foxglove.SceneUpdate`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SceneUpdate<'a> {
    /// Deletions (none).
    pub deletions: &'a [Unused],
    /// The entities added or replaced.
    pub entities: &'a [SceneEntity<'a>],
}

/// A Foxglove message.
#[derive(Debug, Clone, Copy, Serialize)]
#[serde(untagged)]
pub enum Message<'a> {
    /// `foxglove.FrameTransforms`.
    FrameTransforms(FrameTransforms<'a>),
    /// `foxglove.SceneUpdate`.
    SceneUpdate(SceneUpdate<'a>),
}
