//! The `[environment]` table: the surface and the contact it makes.

use serde::Deserialize;

use super::values::ProfileSpec;

/// The `[environment]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentSpec {
    /// The surface (`kind`).
    pub surface: SurfaceSpec,
    /// A material preset (`forcectl_sim::material`): law, stiffness,
    /// damping and friction; the keys below override it.
    #[serde(default)]
    pub material: Option<String>,
    /// The normal-force law (required without `material`).
    #[serde(default)]
    pub law: Option<LawKind>,
    /// `ρ_e` of the Marhefka-Orin law, N·s/m².
    #[serde(default)]
    pub rho: Option<f64>,
    /// Exponent `n` of Hunt-Crossley (default 1.5).
    #[serde(default)]
    pub exponent: Option<f64>,
    /// `λ` of Hunt-Crossley, N·s/m^(n+1).
    #[serde(default)]
    pub lambda: Option<f64>,
    /// `b` of the linear law, N·s/m.
    #[serde(default)]
    pub damping: Option<f64>,
    /// Stiffness `k_e(t)`, N/m: a number or a list of pieces (required without `material`).
    #[serde(default)]
    pub stiffness: Option<ProfileSpec>,
    /// Motion of the surface along its normal over time, m.
    #[serde(default)]
    pub offset: Option<ProfileSpec>,
    /// Friction along the surface (default: none, or the material's).
    #[serde(default)]
    pub friction: Option<FrictionSpec>,
}

/// Normal-force laws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawKind {
    /// [BaptistaPredictive] eq. (3): `k_e·δ + ρ_e·δ·δ̇` (Marhefka & Orin).
    MarhefkaOrin,
    /// `k_e·δⁿ + λ·δⁿ·δ̇`.
    HuntCrossley,
    /// `k_e·δ + b·δ̇`, clamped at zero.
    Linear,
}

/// `environment.surface`: by `kind`.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum SurfaceSpec {
    /// The planar arm's surface: a line through two points, the material on
    /// the `inward` side (the default kind when `from`, `to`, `inward` are given).
    Line {
        /// A point on the line, m.
        from: [f64; 2],
        /// A second point, m.
        to: [f64; 2],
        /// A direction pointing into the material.
        inward: [f64; 2],
    },
    /// A half-space (chains).
    Plane {
        /// A point on the surface, m (base frame).
        point: [f64; 3],
        /// The normal, pointing into the material.
        normal: [f64; 3],
    },
    /// The floor tilted about the base y axis ([PositionInterface]'s plane).
    InclinedPlane {
        /// A point on the surface, m.
        point: [f64; 3],
        /// Tilt, rad.
        angle: f64,
    },
    /// A solid box.
    Box {
        /// Centre, m.
        center: [f64; 3],
        /// Half the side lengths, m.
        half_extents: [f64; 3],
        /// Orientation (roll, pitch, yaw), rad.
        #[serde(default)]
        rpy: [f64; 3],
    },
    /// A prism over a closed 2-D contour of segments and arcs with sharp
    /// corners ([RobustAdaptiveImpedance]'s workpiece), in the plane at
    /// `center`/`rpy`, extruded along its z axis; the material is inside.
    Contour {
        /// The origin of the contour's plane, m (default 0).
        #[serde(default)]
        center: [f64; 3],
        /// The plane's orientation (roll, pitch, yaw), rad.
        #[serde(default)]
        rpy: [f64; 3],
        /// The first point `[u, v]`, m.
        start: [f64; 2],
        /// The pieces in order, closed back to `start` with a segment.
        path: Vec<ContourStepSpec>,
    },
}

impl SurfaceSpec {
    /// The kind's name, for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            SurfaceSpec::Line { .. } => "line",
            SurfaceSpec::Plane { .. } => "plane",
            SurfaceSpec::InclinedPlane { .. } => "inclined_plane",
            SurfaceSpec::Box { .. } => "box",
            SurfaceSpec::Contour { .. } => "contour",
        }
    }
}

/// One piece of a contour.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContourStepSpec {
    /// Where the piece ends, m.
    pub to: [f64; 2],
    /// An arc's centre, m (omit for a segment).
    #[serde(default)]
    pub center: Option<[f64; 2]>,
    /// An arc's direction: counter-clockwise (default true).
    #[serde(default)]
    pub ccw: Option<bool>,
}

/// `environment.friction`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    /// Dry friction coefficient `μ` ([BaptistaPredictive] eq. (4)).
    #[serde(default)]
    pub mu: f64,
    /// Viscous friction, N·s/m.
    #[serde(default)]
    pub viscous: f64,
    /// `model = "regularised"` only: the sliding speed below which the sign
    /// is smoothed, m/s (default 1e-3).
    #[serde(default)]
    pub smoothing_speed: Option<f64>,
    /// The model: `"regularised"` (default: eq. (4) with a smoothed sign,
    /// the published numbers' model) or `"bristle"` (a stiction state: no
    /// creep).
    #[serde(default)]
    pub model: Option<FrictionModelKind>,
    /// `model = "bristle"` only: the bristle's stiffness σ₀ at most, N/m
    /// (default: as stiff as the integration sub-step holds).
    #[serde(default)]
    pub stiffness: Option<f64>,
}

/// `environment.friction.model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionModelKind {
    /// An elasto-plastic bristle with a stiction state.
    Bristle,
    /// The regularised Coulomb law `μ·f_n·tanh(v/v_ε)`.
    Regularised,
}
