//! Environment geometry: where a tool point is relative to a workpiece.
//!
//! Point queries go through parry (`parry3d-f64`): a half-space for planes
//! (horizontal or inclined, [PositionInterface]), a cuboid for boxes, segments for the
//! straight pieces of a 2-D contour. Circular arcs of a contour are exact
//! (not tessellated). Each query returns a [`Proximity`]: the penetration
//! depth (positive inside the material), the unit normal pointing into the
//! material, and the nearest surface point; [`Proximity::sliding_direction`]
//! gives the direction of tangential sliding for a tool velocity.
//!
//! At a sharp corner of a box or contour the normal is that of the nearest
//! feature: it jumps when the nearest face changes, as it physically does.

use forcectl_core::chain::Pose;
use nalgebra::{Vector2, Vector3};
use parry3d_f64::math::Vector as PVec;
use parry3d_f64::query::PointQuery;
use parry3d_f64::query::PointQueryWithLocation;
use parry3d_f64::shape::{Cuboid, HalfSpace, Segment, SegmentPointLocation};

/// A geometry that cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GeometryError {
    /// A direction is zero or not finite.
    #[error("geometry `{0}`: the direction must be finite and non-zero")]
    BadDirection(&'static str),
    /// A size is not positive.
    #[error("geometry `{0}`: sizes must be finite and > 0")]
    BadSize(&'static str),
    /// An arc whose end is not on its circle.
    #[error("contour element {element}: arc end is {end_radius} m from the centre, start is {start_radius} m")]
    ArcRadius {
        /// The element, from 1.
        element: usize,
        /// Distance of the start point from the centre, m.
        start_radius: f64,
        /// Distance of the end point from the centre, m.
        end_radius: f64,
    },
    /// Fewer than 2 elements, or a zero-length element.
    #[error("contour: {0}")]
    Contour(String),
}

/// A tool point's relation to the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Proximity {
    /// Penetration depth `δ`, m: positive inside the material, negative
    /// outside (minus the distance to the surface).
    pub depth: f64,
    /// Unit contact normal pointing into the material.
    pub normal: Vector3<f64>,
    /// The nearest point on the surface, m.
    pub point: Vector3<f64>,
}

impl Proximity {
    /// The unit direction of sliding for a tool velocity `v`: its component
    /// tangent to the surface, normalised (zero when `v` is along the normal).
    pub fn sliding_direction(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let vt = v - self.normal * v.dot(&self.normal);
        let s = vt.norm();
        if s > 1e-15 {
            vt / s
        } else {
            Vector3::zeros()
        }
    }
}

fn pv(v: &Vector3<f64>) -> PVec {
    PVec::new(v.x, v.y, v.z)
}

fn nv(v: PVec) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn unit(v: Vector3<f64>, what: &'static str) -> Result<Vector3<f64>, GeometryError> {
    let n = v.norm();
    if n.is_finite() && n > 1e-12 {
        Ok(v / n)
    } else {
        Err(GeometryError::BadDirection(what))
    }
}

/// A workpiece.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// The half-space below a plane (material on the side the normal points to).
    Plane {
        /// A point on the plane, m.
        point: Vector3<f64>,
        /// Unit normal into the material.
        normal: Vector3<f64>,
    },
    /// A solid box.
    Box {
        /// The box's centre and axes.
        pose: Pose<f64>,
        /// Half the side lengths along the box axes, m.
        half_extents: Vector3<f64>,
    },
    /// A prism whose cross-section is a closed 2-D contour, extruded without
    /// end along the local z axis.
    Contour {
        /// The contour's plane: local x, y span it.
        pose: Pose<f64>,
        /// The cross-section.
        contour: Contour2,
    },
}

impl Shape {
    /// The material on the side of `into_material` from the plane through `point`.
    pub fn plane(point: Vector3<f64>, into_material: Vector3<f64>) -> Result<Self, GeometryError> {
        Ok(Self::Plane {
            point,
            normal: unit(into_material, "plane normal")?,
        })
    }

    /// A floor at height `z` (material below).
    pub fn floor(z: f64) -> Self {
        Self::Plane {
            point: Vector3::new(0.0, 0.0, z),
            normal: -Vector3::z(),
        }
    }

    /// An inclined plane through `point`: the floor tilted by `angle` (rad)
    /// about the base y axis ([PositionInterface]'s inclined surface), material below.
    pub fn inclined_plane(point: Vector3<f64>, angle: f64) -> Self {
        let r = Pose::<f64>::rot_y(angle).rot;
        Self::Plane {
            point,
            normal: r * -Vector3::z(),
        }
    }

    /// A box of `half_extents` at `pose`.
    pub fn cuboid(pose: Pose<f64>, half_extents: Vector3<f64>) -> Result<Self, GeometryError> {
        if !half_extents.iter().all(|h| h.is_finite() && *h > 0.0) {
            return Err(GeometryError::BadSize("box half_extents"));
        }
        Ok(Self::Box { pose, half_extents })
    }

    /// Where the point `p` (base frame) is.
    pub fn query(&self, p: &Vector3<f64>) -> Proximity {
        match self {
            Shape::Plane { point, normal } => {
                // parry's half-space holds its material below its outward normal
                let hs = HalfSpace::new(pv(&-normal));
                let local = p - point;
                let proj = hs.project_local_point(pv(&local), false);
                let depth = normal.dot(&local);
                Proximity {
                    depth,
                    normal: *normal,
                    point: nv(proj.point) + point,
                }
            }
            Shape::Box { pose, half_extents } => {
                let cub = Cuboid::new(pv(half_extents));
                let local = pose.inverse().transform_point(p);
                let (proj, feature) = cub.project_local_point_and_get_feature(pv(&local));
                let c = nv(proj.point);
                let d = (local - c).norm();
                let n_local = if d > 1e-12 {
                    if proj.is_inside {
                        (local - c) / d
                    } else {
                        (c - local) / d
                    }
                } else {
                    -cub.feature_normal(feature)
                        .map(nv)
                        .unwrap_or_else(Vector3::z)
                };
                Proximity {
                    depth: if proj.is_inside { d } else { -d },
                    normal: pose.rot * n_local,
                    point: pose.transform_point(&c),
                }
            }
            Shape::Contour { pose, contour } => {
                let local = pose.inverse().transform_point(p);
                let (depth, n2, c2) = contour.query(&Vector2::new(local.x, local.y));
                Proximity {
                    depth,
                    normal: pose.rot * Vector3::new(n2.x, n2.y, 0.0),
                    point: pose.transform_point(&Vector3::new(c2.x, c2.y, local.z)),
                }
            }
        }
    }
}

/// One piece of a contour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Element {
    /// A straight segment from `a` to `b`.
    Segment {
        /// Start, m.
        a: Vector2<f64>,
        /// End, m.
        b: Vector2<f64>,
    },
    /// A circular arc about `center`, from angle `start` sweeping `sweep`
    /// (rad, positive counter-clockwise).
    Arc {
        /// Centre, m.
        center: Vector2<f64>,
        /// Radius, m.
        radius: f64,
        /// Start angle, rad.
        start: f64,
        /// Signed sweep, rad.
        sweep: f64,
    },
}

fn cross2(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

fn dir(angle: f64) -> Vector2<f64> {
    Vector2::new(angle.cos(), angle.sin())
}

impl Element {
    fn start_point(&self) -> Vector2<f64> {
        match *self {
            Element::Segment { a, .. } => a,
            Element::Arc {
                center,
                radius,
                start,
                ..
            } => center + dir(start) * radius,
        }
    }

    /// Unit tangent (direction of travel) at the start (`at_end = false`) or end.
    fn tangent(&self, at_end: bool) -> Vector2<f64> {
        match *self {
            Element::Segment { a, b } => (b - a).normalize(),
            Element::Arc { start, sweep, .. } => {
                let ang = if at_end { start + sweep } else { start };
                let t = Vector2::new(-ang.sin(), ang.cos());
                if sweep >= 0.0 {
                    t
                } else {
                    -t
                }
            }
        }
    }

    fn reversed(&self) -> Self {
        match *self {
            Element::Segment { a, b } => Element::Segment { a: b, b: a },
            Element::Arc {
                center,
                radius,
                start,
                sweep,
            } => Element::Arc {
                center,
                radius,
                start: start + sweep,
                sweep: -sweep,
            },
        }
    }

    /// Closest point, distance, `Some(false/true)` if the closest point is
    /// the start/end vertex, and whether `u` is on the material side (left)
    /// when the closest point is interior.
    fn closest(&self, u: &Vector2<f64>) -> (Vector2<f64>, f64, Option<bool>, bool) {
        match *self {
            Element::Segment { a, b } => {
                let seg = Segment::new(PVec::new(a.x, a.y, 0.0), PVec::new(b.x, b.y, 0.0));
                let (proj, loc) =
                    seg.project_local_point_and_get_location(PVec::new(u.x, u.y, 0.0), false);
                let c = Vector2::new(proj.point.x, proj.point.y);
                let vertex = match loc {
                    SegmentPointLocation::OnVertex(0) => Some(false),
                    SegmentPointLocation::OnVertex(_) => Some(true),
                    SegmentPointLocation::OnEdge(_) => None,
                };
                let left = cross2(&(b - a), &(u - a)) > 0.0;
                (c, (u - c).norm(), vertex, left)
            }
            Element::Arc {
                center,
                radius,
                start,
                sweep,
            } => {
                let rel = u - center;
                let r = rel.norm();
                let phi = rel.y.atan2(rel.x);
                // angle from start along the sweep direction, in [0, 2π)
                let tau = core::f64::consts::TAU;
                let along = if sweep >= 0.0 {
                    (phi - start).rem_euclid(tau)
                } else {
                    (start - phi).rem_euclid(tau)
                };
                let inside_circle = r < radius;
                let left = if sweep >= 0.0 {
                    inside_circle
                } else {
                    !inside_circle
                };
                if r > 0.0 && along <= sweep.abs() {
                    let c = center + rel / r * radius;
                    (c, (r - radius).abs(), None, left)
                } else {
                    let s = center + dir(start) * radius;
                    let e = center + dir(start + sweep) * radius;
                    let (ds, de) = ((u - s).norm(), (u - e).norm());
                    if ds <= de {
                        (s, ds, Some(false), left)
                    } else {
                        (e, de, Some(true), left)
                    }
                }
            }
        }
    }
}

/// A closed 2-D contour of segments and arcs; the material is inside.
#[derive(Debug, Clone, PartialEq)]
pub struct Contour2 {
    elements: Vec<Element>,
}

/// Builds a [`Contour2`] piece by piece from a start point.
#[derive(Debug, Clone)]
pub struct ContourBuilder {
    at: Vector2<f64>,
    elements: Vec<Element>,
    error: Option<GeometryError>,
}

impl ContourBuilder {
    /// A straight segment to `p`.
    pub fn line_to(mut self, p: [f64; 2]) -> Self {
        let p = Vector2::from(p);
        self.elements.push(Element::Segment { a: self.at, b: p });
        self.at = p;
        self
    }

    /// A circular arc about `center` to `p`, counter-clockwise if `ccw`.
    pub fn arc_to(mut self, p: [f64; 2], center: [f64; 2], ccw: bool) -> Self {
        let (p, c) = (Vector2::from(p), Vector2::from(center));
        let (r0, r1) = ((self.at - c).norm(), (p - c).norm());
        if !((r0 - r1).abs() <= 1e-9 * r0.max(1e-3)) && self.error.is_none() {
            self.error = Some(GeometryError::ArcRadius {
                element: self.elements.len() + 1,
                start_radius: r0,
                end_radius: r1,
            });
        }
        let start = (self.at - c).y.atan2((self.at - c).x);
        let end = (p - c).y.atan2((p - c).x);
        let tau = core::f64::consts::TAU;
        let mut sweep = if ccw {
            (end - start).rem_euclid(tau)
        } else {
            -(start - end).rem_euclid(tau)
        };
        if sweep == 0.0 {
            sweep = if ccw { tau } else { -tau };
        }
        self.elements.push(Element::Arc {
            center: c,
            radius: r0,
            start,
            sweep,
        });
        self.at = p;
        self
    }

    /// Closes the contour with a segment back to the start (if not there
    /// already). Clockwise contours are reversed so the material is inside.
    pub fn close(mut self) -> Result<Contour2, GeometryError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        let first = self
            .elements
            .first()
            .map(|e| e.start_point())
            .ok_or_else(|| GeometryError::Contour("no elements".into()))?;
        if (first - self.at).norm() > 1e-12 {
            self = self.line_to([first.x, first.y]);
        }
        if self.elements.len() < 2 {
            return Err(GeometryError::Contour("fewer than 2 elements".into()));
        }
        for (i, e) in self.elements.iter().enumerate() {
            if let Element::Segment { a, b } = e {
                if !((b - a).norm() > 1e-12) {
                    return Err(GeometryError::Contour(format!(
                        "element {} is a segment of zero length",
                        i + 1
                    )));
                }
            }
        }
        let mut c = Contour2 {
            elements: self.elements,
        };
        if c.signed_area() < 0.0 {
            c.elements = c.elements.iter().rev().map(|e| e.reversed()).collect();
        }
        Ok(c)
    }
}

impl Contour2 {
    /// Starts a contour at `p`.
    pub fn start(p: [f64; 2]) -> ContourBuilder {
        ContourBuilder {
            at: Vector2::from(p),
            elements: Vec::new(),
            error: None,
        }
    }

    /// The elements, counter-clockwise.
    pub fn elements(&self) -> &[Element] {
        &self.elements
    }

    /// Signed area (positive counter-clockwise), m²: chords by the shoelace
    /// formula plus each arc's circular segment.
    pub fn signed_area(&self) -> f64 {
        let mut a = 0.0;
        for e in &self.elements {
            let (s, t) = match *e {
                Element::Segment { a, b } => (a, b),
                Element::Arc {
                    center,
                    radius,
                    start,
                    sweep,
                } => {
                    a += 0.5 * radius * radius * (sweep - sweep.sin());
                    (
                        center + dir(start) * radius,
                        center + dir(start + sweep) * radius,
                    )
                }
            };
            a += 0.5 * cross2(&s, &t);
        }
        a
    }

    /// Depth (positive inside), unit normal into the material and nearest
    /// boundary point of `u`.
    pub fn query(&self, u: &Vector2<f64>) -> (f64, Vector2<f64>, Vector2<f64>) {
        let n = self.elements.len();
        let mut best = (f64::INFINITY, 0usize, Vector2::zeros(), None, false);
        for (k, e) in self.elements.iter().enumerate() {
            let (c, d, vertex, left) = e.closest(u);
            if d < best.0 {
                best = (d, k, c, vertex, left);
            }
        }
        let (d, k, c, vertex, left) = best;
        let inside = match vertex {
            None => left,
            Some(at_end) => {
                // the vertex between elements (k, k+1) or (k−1, k)
                let (i_in, i_out) = if at_end {
                    (k, (k + 1) % n)
                } else {
                    ((k + n - 1) % n, k)
                };
                let t_in = self.elements[i_in].tangent(true);
                let t_out = self.elements[i_out].tangent(false);
                let turn = cross2(&t_in, &t_out);
                if turn > 1e-9 {
                    false // convex corner: its vertex is nearest only from outside
                } else if turn < -1e-9 {
                    true // concave corner: nearest only from inside
                } else {
                    cross2(&t_in, &(u - c)) > 0.0
                }
            }
        };
        let normal = if d > 1e-12 {
            if inside {
                (u - c) / d
            } else {
                (c - u) / d
            }
        } else {
            let t = self.elements[k].tangent(vertex == Some(true));
            Vector2::new(-t.y, t.x)
        };
        (if inside { d } else { -d }, normal, c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_and_inclined_plane() {
        let f = Shape::floor(0.1);
        let q = f.query(&Vector3::new(0.3, 0.2, 0.09));
        assert!((q.depth - 0.01).abs() < 1e-15 && q.normal == -Vector3::z());
        assert!((q.point - Vector3::new(0.3, 0.2, 0.1)).norm() < 1e-15);
        let inc = Shape::inclined_plane(Vector3::zeros(), 0.3);
        // a point 1 cm along the inward normal is 1 cm deep
        let Shape::Plane { normal, .. } = inc else {
            unreachable!()
        };
        let q = inc.query(&(normal * 0.01));
        assert!((q.depth - 0.01).abs() < 1e-15);
        assert!((normal.x + 0.3f64.sin()).abs() < 1e-15);
        let v = Vector3::new(1.0, 0.0, -1.0);
        let s = q.sliding_direction(&v);
        assert!(s.dot(&normal).abs() < 1e-15 && (s.norm() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn box_faces_and_corner() {
        let b = Shape::cuboid(
            Pose::translation(0.0, 0.0, -0.5),
            Vector3::new(1.0, 1.0, 0.5),
        )
        .unwrap();
        let q = b.query(&Vector3::new(0.2, 0.1, -0.01));
        assert!((q.depth - 0.01).abs() < 1e-12 && (q.normal + Vector3::z()).norm() < 1e-12);
        let q = b.query(&Vector3::new(0.2, 0.1, 0.02));
        assert!((q.depth + 0.02).abs() < 1e-12 && (q.normal + Vector3::z()).norm() < 1e-12);
        // near the edge x = 1 inside: the side face is nearer
        let q = b.query(&Vector3::new(0.995, 0.0, -0.02));
        assert!((q.depth - 0.005).abs() < 1e-12 && (q.normal + Vector3::x()).norm() < 1e-12);
        assert!(Shape::cuboid(Pose::identity(), Vector3::new(1.0, 0.0, 1.0)).is_err());
    }

    fn workpiece() -> Contour2 {
        // a 0.2 x 0.1 slab whose right end is a half circle, with a concave notch arc
        Contour2::start([0.0, 0.0])
            .line_to([0.2, 0.0])
            .arc_to([0.2, 0.1], [0.2, 0.05], true)
            .line_to([0.15, 0.1])
            .arc_to([0.05, 0.1], [0.1, 0.1], false)
            .line_to([0.0, 0.1])
            .close()
            .unwrap()
    }

    #[test]
    fn contour_segments_arcs_and_corners() {
        let c = workpiece();
        let half_disc = 0.5 * std::f64::consts::PI * 0.05f64.powi(2);
        assert!((c.signed_area() - (0.02 + half_disc - half_disc)).abs() < 1e-12);
        // below the bottom edge: outside by 1 cm, normal +y
        let (d, n, _) = c.query(&Vector2::new(0.1, -0.01));
        assert!((d + 0.01).abs() < 1e-12 && (n - Vector2::y()).norm() < 1e-12);
        // inside the round end, 1 cm from the arc
        let (d, n, _) = c.query(&Vector2::new(0.24, 0.05));
        assert!((d - 0.01).abs() < 1e-12 && (n + Vector2::x()).norm() < 1e-12);
        // the concave notch: a point in the notch is outside
        let (d, n, _) = c.query(&Vector2::new(0.1, 0.08));
        assert!(
            (d + 0.03).abs() < 1e-12 && (n + Vector2::y()).norm() < 1e-12,
            "{d} {n}"
        );
        // outside the sharp convex corner at (0, 0): nearest is the vertex
        let (d, n, _) = c.query(&Vector2::new(-0.03, -0.04));
        assert!((d + 0.05).abs() < 1e-12 && (n - Vector2::new(0.6, 0.8)).norm() < 1e-12);
        // just inside near the corner
        let (d, _, _) = c.query(&Vector2::new(0.001, 0.002));
        assert!((d - 0.001).abs() < 1e-12);
        // clockwise input is reversed to the same region
        let cw = Contour2::start([0.0, 0.0])
            .line_to([0.0, 1.0])
            .line_to([1.0, 1.0])
            .line_to([1.0, 0.0])
            .close()
            .unwrap();
        assert!(cw.signed_area() > 0.0);
        assert!(cw.query(&Vector2::new(0.5, 0.5)).0 > 0.0);
        assert!(matches!(
            Contour2::start([0.0, 0.0])
                .arc_to([1.0, 0.0], [0.0, 1.0], true)
                .close(),
            Err(GeometryError::ArcRadius { element: 1, .. })
        ));
    }
}
