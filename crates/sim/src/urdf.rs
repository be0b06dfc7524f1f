//! Serial chains from URDF (parsed with `urdf-rs`).
//!
//! [`load_file`]/[`load_str`] pick the chain between a `base` and a `tip`
//! link by name: the movable joints (revolute, continuous, prismatic) on the
//! path from base to tip become the chain's joints, in that order; fixed
//! joints are merged into the link transforms and inertias. Everything
//! rigidly attached to a body is merged into it, including branches off the
//! path (fingers, sensors): movable joints off the path are *locked* at
//! `q = 0` and listed in [`UrdfChain::locked`]. Links above the base do not
//! move and are ignored. Meshes and other geometry are ignored (never
//! opened). Joint limits, `<dynamics damping friction>` are read into
//! [`JointLimits`]. `<mimic>` is not modelled: a mimic joint on the path is
//! an independent joint.
//!
//! The URDF conventions (ROS wiki `urdf/XML`): a joint's child frame is
//! `origin · motion(q)`, `origin` = translation `xyz` then `Rz(y)·Ry(p)·Rx(r)`;
//! a link's `<inertial>` gives the mass, the centre of mass at `origin.xyz`
//! and the inertia about it in axes rotated by `origin.rpy`.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use forcectl_core::chain::{
    check_inertia, Chain, Joint, JointKind, JointLimits, Pose, SpatialInertia,
};
use nalgebra::{Matrix3, Vector3};

/// A URDF that cannot be turned into a chain. Every variant names the
/// offending element.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum UrdfError {
    /// The file could not be read.
    #[error("cannot read URDF file {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What the OS said.
        message: String,
    },
    /// Not well-formed URDF XML.
    #[error("invalid URDF: {0}")]
    Parse(String),
    /// Two links or two joints share a name.
    #[error("URDF {kind} `{name}` is defined twice")]
    Duplicate {
        /// "link" or "joint".
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A joint names a link that is not defined.
    #[error("URDF joint `{joint}` names {role} link `{link}`, which is not defined")]
    MissingLink {
        /// The joint.
        joint: String,
        /// "parent" or "child".
        role: &'static str,
        /// The undefined link.
        link: String,
    },
    /// The links do not form a tree: a link is the child of two joints, or
    /// following parents leads back to a link.
    #[error("URDF kinematic loop at link `{link}`: {detail}")]
    Loop {
        /// A link on the loop.
        link: String,
        /// The joints involved.
        detail: String,
    },
    /// The base or tip link is not in the URDF.
    #[error("URDF has no {role} link `{name}`")]
    UnknownLink {
        /// "base" or "tip".
        role: &'static str,
        /// The name asked for.
        name: String,
    },
    /// The tip is not below the base.
    #[error("URDF tip link `{tip}` is not below base link `{base}`")]
    NotAChain {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// A link has a negative or non-finite mass.
    #[error("URDF link `{link}` has mass {mass}: it must be a finite number >= 0")]
    BadMass {
        /// The link.
        link: String,
        /// Its mass, kg.
        mass: f64,
    },
    /// A link's inertia is not symmetric positive semi-definite or violates
    /// the triangle inequality.
    #[error("URDF link `{link}` has an inertia that is not positive (semi-)definite or not physical (principal moments {moments:?} kg·m²)")]
    BadInertia {
        /// The link.
        link: String,
        /// Its principal moments of inertia.
        moments: [f64; 3],
    },
    /// A joint's axis is zero or not finite, or its origin is not finite.
    #[error("URDF joint `{joint}`: {what}")]
    BadJoint {
        /// The joint.
        joint: String,
        /// What is wrong.
        what: String,
    },
    /// A floating, planar or spherical joint lies between base and tip.
    #[error("URDF joint `{joint}` between base and tip is {kind}: only revolute, continuous, prismatic and fixed joints are supported")]
    Unsupported {
        /// The joint.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// An error at a place in the URDF text: the file (when read from one),
    /// the line and the column (1-based) of the element or attribute.
    #[error("{}: {error}", place(.file, *.line, *.column))]
    At {
        /// The file, if the URDF was read from one.
        file: Option<String>,
        /// Line, 1-based.
        line: u32,
        /// Column, 1-based.
        column: u32,
        /// What is wrong there.
        error: Box<UrdfError>,
    },
    /// More movable joints than the chain's capacity.
    #[error("URDF chain from `{base}` to `{tip}` has {dof} movable joints, more than the capacity {capacity}")]
    TooManyJoints {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
        /// Movable joints found.
        dof: usize,
        /// The capacity `N`.
        capacity: usize,
    },
}

fn place(file: &Option<String>, line: u32, column: u32) -> String {
    match file {
        Some(f) => format!("{f}:{line}:{column}"),
        None => format!("line {line}, column {column}"),
    }
}

impl UrdfError {
    /// What is wrong, without its place ([`UrdfError::At`] unwrapped).
    pub fn kind(&self) -> &UrdfError {
        match self {
            UrdfError::At { error, .. } => error.kind(),
            e => e,
        }
    }

    /// The line and column of the error in the URDF text, if known.
    pub fn line(&self) -> Option<(u32, u32)> {
        match self {
            UrdfError::At { line, column, .. } => Some((*line, *column)),
            _ => None,
        }
    }

    /// Whether the message names the file (a read error, or a place in it).
    pub fn names_file(&self) -> bool {
        matches!(
            self,
            UrdfError::Io { .. } | UrdfError::At { file: Some(_), .. }
        )
    }
}

/// A chain loaded from URDF, with the names of its joints.
#[derive(Debug, Clone)]
pub struct UrdfChain<const N: usize> {
    /// The model.
    pub chain: Chain<f64, N>,
    /// The robot's name.
    pub robot: String,
    /// Names of the chain's joints, base to tip (the order of `q`).
    pub joints: Vec<String>,
    /// Movable joints off the base-tip path, locked at zero.
    pub locked: Vec<String>,
    /// The base link.
    pub base: String,
    /// The tip link.
    pub tip: String,
}

/// Loads the chain from `base` to `tip` of the URDF file at `path`.
pub fn load_file<const N: usize>(
    path: impl AsRef<Path>,
    base: &str,
    tip: &str,
) -> Result<UrdfChain<N>, UrdfError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| UrdfError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    load_str(&text, base, tip).map_err(|e| match e {
        UrdfError::At {
            line,
            column,
            error,
            ..
        } => UrdfError::At {
            file: Some(path.display().to_string()),
            line,
            column,
            error,
        },
        e => e,
    })
}

/// Loads the chain from `base` to `tip` of URDF text. The text is first
/// parsed with `roxmltree`, which keeps positions: a malformed document, a
/// root other than `<robot>`, a number that does not parse and every error
/// about a named link or joint come as [`UrdfError::At`] with the line and
/// column; `urdf-rs` then reads the model.
pub fn load_str<const N: usize>(
    text: &str,
    base: &str,
    tip: &str,
) -> Result<UrdfChain<N>, UrdfError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let (pos, msg) = match e {
            // no position from the parser: the end of the text, and the last tag begun
            roxmltree::Error::UnexpectedEndOfStream | roxmltree::Error::UnclosedRootNode => {
                end_of(text, &e.to_string())
            }
            e => (e.pos(), e.to_string()),
        };
        UrdfError::At {
            file: None,
            line: pos.row,
            column: pos.col,
            error: Box::new(UrdfError::Parse(msg)),
        }
    })?;
    let at = |pos: usize, error: UrdfError| {
        let p = doc.text_pos_at(pos);
        UrdfError::At {
            file: None,
            line: p.row,
            column: p.col,
            error: Box::new(error),
        }
    };
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(at(
            root.range().start,
            UrdfError::Parse(format!(
                "the root element is <{}>, a URDF's is <robot>",
                root.tag_name().name()
            )),
        ));
    }
    let robot = match urdf_rs::read_from_string(text) {
        Ok(r) => r,
        Err(e) => {
            return Err(match bad_number(&doc) {
                Some((pos, msg)) => at(pos, UrdfError::Parse(msg)),
                None => UrdfError::Parse(e.to_string()),
            })
        }
    };
    build(&robot, base, tip).map_err(|e| match locate(&doc, &e) {
        Some(pos) => at(pos, e),
        None => e,
    })
}

/// The place just past the end of `text` and a message for a document cut
/// short there, naming the last tag begun.
fn end_of(text: &str, what: &str) -> (roxmltree::TextPos, String) {
    let pos_at = |at: usize| {
        let before = &text[..at];
        let row = before.matches('\n').count() + 1;
        let col = before[before.rfind('\n').map_or(0, |n| n + 1)..]
            .chars()
            .count()
            + 1;
        roxmltree::TextPos::new(row as u32, col as u32)
    };
    let tag = text.rfind('<').map(|at| {
        let name: String = text[at + 1..]
            .chars()
            .take_while(|c| !c.is_whitespace() && !matches!(c, '>' | '/'))
            .collect();
        let p = pos_at(at);
        format!(
            " (the last tag, <{name}, begins at line {}, column {})",
            p.row, p.col
        )
    });
    (
        pos_at(text.len()),
        format!(
            "{what}: the text ends before the document does{}",
            tag.unwrap_or_default()
        ),
    )
}

/// The attributes URDF reads as numbers, by element: `(element, attribute,
/// how many numbers)`.
const NUMERIC: &[(&str, &str, usize)] = &[
    ("mass", "value", 1),
    ("inertia", "ixx", 1),
    ("inertia", "ixy", 1),
    ("inertia", "ixz", 1),
    ("inertia", "iyy", 1),
    ("inertia", "iyz", 1),
    ("inertia", "izz", 1),
    ("origin", "xyz", 3),
    ("origin", "rpy", 3),
    ("axis", "xyz", 3),
    ("limit", "lower", 1),
    ("limit", "upper", 1),
    ("limit", "effort", 1),
    ("limit", "velocity", 1),
    ("dynamics", "damping", 1),
    ("dynamics", "friction", 1),
    ("box", "size", 3),
    ("cylinder", "radius", 1),
    ("cylinder", "length", 1),
    ("sphere", "radius", 1),
    ("mesh", "scale", 3),
    ("color", "rgba", 4),
];

/// The first numeric attribute whose value is not a number (or not as many
/// as it needs): its position and a message naming the element.
fn bad_number(doc: &roxmltree::Document) -> Option<(usize, String)> {
    for node in doc.descendants().filter(|n| n.is_element()) {
        let el = node.tag_name().name();
        for attr in node.attributes() {
            let Some(&(_, _, count)) = NUMERIC
                .iter()
                .find(|(e, a, _)| *e == el && *a == attr.name())
            else {
                continue;
            };
            let words: Vec<&str> = attr.value().split_whitespace().collect();
            let parsed = words.iter().all(|w| w.parse::<f64>().is_ok());
            if !parsed || words.len() != count {
                let want = if count == 1 {
                    "a number".to_string()
                } else {
                    format!("{count} numbers")
                };
                return Some((
                    attr.range_value().start,
                    format!(
                        "<{el} {}=\"{}\">: expected {want}",
                        attr.name(),
                        attr.value()
                    ),
                ));
            }
        }
    }
    None
}

/// Where in the document an error about a named link or joint is: the
/// element (for a duplicate, its second definition; for a missing link,
/// the joint's `<parent>` or `<child>`; for a mass or inertia, that element).
fn child<'a, 'i>(n: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    n.children().find(|c| c.has_tag_name(tag))
}

fn locate(doc: &roxmltree::Document, e: &UrdfError) -> Option<usize> {
    let top = |kind: &str, name: &str| {
        doc.root_element()
            .children()
            .filter(move |n| n.has_tag_name(kind) && n.attribute("name") == Some(name))
            .collect::<Vec<_>>()
    };
    let node = match e {
        UrdfError::Duplicate { kind, name } => top(kind, name).get(1).copied(),
        UrdfError::MissingLink { joint, role, .. } => top("joint", joint)
            .first()
            .map(|j| child(*j, role).unwrap_or(*j)),
        UrdfError::Loop { link, .. } => doc.root_element().children().rfind(|j| {
            j.has_tag_name("joint")
                && child(*j, "child").and_then(|c| c.attribute("link")) == Some(link.as_str())
        }),
        UrdfError::BadMass { link, .. } => top("link", link).first().map(|l| {
            child(*l, "inertial")
                .and_then(|i| child(i, "mass"))
                .unwrap_or(*l)
        }),
        UrdfError::BadInertia { link, .. } => top("link", link).first().map(|l| {
            child(*l, "inertial")
                .and_then(|i| child(i, "inertia"))
                .unwrap_or(*l)
        }),
        UrdfError::BadJoint { joint, .. } | UrdfError::Unsupported { joint, .. } => {
            top("joint", joint).first().copied()
        }
        _ => None,
    }?;
    Some(node.range().start)
}

fn pose_of(p: &urdf_rs::Pose) -> Pose<f64> {
    Pose::from_xyz_rpy(p.xyz.0, p.rpy.0)
}

fn kind_name(k: &urdf_rs::JointType) -> &'static str {
    use urdf_rs::JointType::*;
    match k {
        Revolute => "revolute",
        Continuous => "continuous",
        Prismatic => "prismatic",
        Fixed => "fixed",
        Floating => "floating",
        Planar => "planar",
        Spherical => "spherical",
    }
}

/// A link's inertia in its own frame, validated.
fn link_inertia(link: &urdf_rs::Link) -> Result<SpatialInertia<f64>, UrdfError> {
    let inl = &link.inertial;
    let m = inl.mass.value;
    if !(m.is_finite() && m >= 0.0) {
        return Err(UrdfError::BadMass {
            link: link.name.clone(),
            mass: m,
        });
    }
    let i = &inl.inertia;
    let ic = Matrix3::new(
        i.ixx, i.ixy, i.ixz, //
        i.ixy, i.iyy, i.iyz, //
        i.ixz, i.iyz, i.izz,
    );
    let bad = || UrdfError::BadInertia {
        link: link.name.clone(),
        moments: if ic.iter().all(|x| x.is_finite()) {
            let e = ic.symmetric_eigenvalues();
            [e[0], e[1], e[2]]
        } else {
            [f64::NAN; 3]
        },
    };
    if check_inertia(&ic).is_err() {
        return Err(bad());
    }
    let o = pose_of(&inl.origin);
    if !o.is_valid() {
        return Err(bad());
    }
    Ok(SpatialInertia::from_com_unchecked(
        m,
        o.pos,
        o.rot * ic * o.rot.transpose(),
    ))
}

fn build<const N: usize>(
    robot: &urdf_rs::Robot,
    base: &str,
    tip: &str,
) -> Result<UrdfChain<N>, UrdfError> {
    // links by name
    let mut links: HashMap<&str, &urdf_rs::Link> = HashMap::new();
    for l in &robot.links {
        if links.insert(l.name.as_str(), l).is_some() {
            return Err(UrdfError::Duplicate {
                kind: "link",
                name: l.name.clone(),
            });
        }
    }
    for l in &robot.links {
        link_inertia(l)?;
    }
    // joints, parent of each child, children of each parent
    let mut names = HashSet::new();
    let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    for j in &robot.joints {
        if !names.insert(j.name.as_str()) {
            return Err(UrdfError::Duplicate {
                kind: "joint",
                name: j.name.clone(),
            });
        }
        for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !links.contains_key(link.as_str()) {
                return Err(UrdfError::MissingLink {
                    joint: j.name.clone(),
                    role,
                    link: link.clone(),
                });
            }
        }
        if let Some(prev) = parent_joint.insert(j.child.link.as_str(), j) {
            return Err(UrdfError::Loop {
                link: j.child.link.clone(),
                detail: format!(
                    "it is the child of both joint `{}` and joint `{}`",
                    prev.name, j.name
                ),
            });
        }
        children.entry(j.parent.link.as_str()).or_default().push(j);
    }
    // cycles: follow parents from every link
    for start in links.keys() {
        let mut seen = HashSet::new();
        let mut at = *start;
        while let Some(j) = parent_joint.get(at) {
            if !seen.insert(at) {
                return Err(UrdfError::Loop {
                    link: at.to_string(),
                    detail: format!(
                        "following parent joints from it returns to it (via joint `{}`)",
                        j.name
                    ),
                });
            }
            at = j.parent.link.as_str();
        }
    }
    for (role, name) in [("base", base), ("tip", tip)] {
        if !links.contains_key(name) {
            return Err(UrdfError::UnknownLink {
                role,
                name: name.to_string(),
            });
        }
    }
    // the path, tip up to base
    let mut path: Vec<&urdf_rs::Joint> = Vec::new();
    let mut at = tip;
    while at != base {
        match parent_joint.get(at) {
            Some(j) => {
                path.push(j);
                at = j.parent.link.as_str();
            }
            None => {
                return Err(UrdfError::NotAChain {
                    base: base.to_string(),
                    tip: tip.to_string(),
                })
            }
        }
    }
    path.reverse();
    let on_path: HashSet<&str> = path.iter().map(|j| j.name.as_str()).collect();

    use urdf_rs::JointType as JT;
    let movable = |k: &JT| matches!(k, JT::Revolute | JT::Continuous | JT::Prismatic);
    for j in &path {
        if matches!(j.joint_type, JT::Floating | JT::Planar | JT::Spherical) {
            return Err(UrdfError::Unsupported {
                joint: j.name.clone(),
                kind: kind_name(&j.joint_type).into(),
            });
        }
    }
    let dof = path.iter().filter(|j| movable(&j.joint_type)).count();
    if dof > N {
        return Err(UrdfError::TooManyJoints {
            base: base.into(),
            tip: tip.into(),
            dof,
            capacity: N,
        });
    }
    for j in &robot.joints {
        let o = pose_of(&j.origin);
        if !o.is_valid() {
            return Err(UrdfError::BadJoint {
                joint: j.name.clone(),
                what: "origin is not finite".into(),
            });
        }
    }

    // Walk the tree from the base. `body` is the index of the movable joint
    // whose body a link belongs to (None: the base), `pose` the link's pose
    // in that body's frame.
    let mut joints: Vec<Joint<f64>> = Vec::with_capacity(dof);
    let mut joint_names = Vec::with_capacity(dof);
    let mut locked = Vec::new();
    let mut tip_pose = None;
    let mut inertia_of: Vec<SpatialInertia<f64>> = vec![SpatialInertia::zero(); dof];
    // stack of (link, body, pose of link in body frame)
    let mut stack: Vec<(&str, Option<usize>, Pose<f64>)> = vec![(base, None, Pose::identity())];
    // movable joints on the path get their body index in path order, which
    // DFS order respects because a path joint is found only after its parent.
    while let Some((link, body, pose)) = stack.pop() {
        if let (Some(b), Some(l)) = (body, links.get(link)) {
            let li = link_inertia(l)?;
            if let Some(slot) = inertia_of.get_mut(b) {
                *slot = slot.add(&li.to_parent(&pose));
            }
        }
        if link == tip {
            tip_pose = Some(pose);
        }
        for j in children.get(link).map(|v| v.as_slice()).unwrap_or(&[]) {
            let child = j.child.link.as_str();
            let origin = pose.compose(&pose_of(&j.origin));
            let is_path = on_path.contains(j.name.as_str());
            if body.is_none() && !is_path {
                // hangs off the fixed base: does not move, ignore
                continue;
            }
            if is_path && movable(&j.joint_type) {
                let kind = if j.joint_type == JT::Prismatic {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                };
                let axis = Vector3::from(j.axis.xyz.0);
                let joint =
                    Joint::new(kind, origin, axis, SpatialInertia::zero()).map_err(|e| {
                        UrdfError::BadJoint {
                            joint: j.name.clone(),
                            what: format!("axis {:?}: {e}", j.axis.xyz.0),
                        }
                    })?;
                let lim = &j.limit;
                let mut limits = JointLimits::default();
                if j.joint_type != JT::Continuous
                    && lim.lower.is_finite()
                    && lim.upper.is_finite()
                    && lim.lower < lim.upper
                {
                    limits.lower = lim.lower;
                    limits.upper = lim.upper;
                }
                if lim.velocity > 0.0 {
                    limits.velocity = lim.velocity;
                }
                if lim.effort > 0.0 {
                    limits.effort = lim.effort;
                }
                if let Some(d) = &j.dynamics {
                    if !(d.damping.is_finite()
                        && d.damping >= 0.0
                        && d.friction.is_finite()
                        && d.friction >= 0.0)
                    {
                        return Err(UrdfError::BadJoint {
                            joint: j.name.clone(),
                            what: format!(
                                "dynamics damping {} / friction {} must be finite and >= 0",
                                d.damping, d.friction
                            ),
                        });
                    }
                    limits.damping = d.damping;
                    limits.friction = d.friction;
                }
                let idx = joints.len();
                joints.push(joint.with_limits(limits));
                joint_names.push(j.name.clone());
                stack.push((child, Some(idx), Pose::identity()));
            } else {
                if !is_path && movable(&j.joint_type) {
                    locked.push(j.name.clone());
                }
                stack.push((child, body, origin));
            }
        }
    }
    for (j, i) in joints.iter_mut().zip(inertia_of) {
        j.inertia = i;
    }
    let tip_pose = tip_pose.unwrap_or_default();
    let chain = Chain::new(&joints, tip_pose).map_err(|e| UrdfError::BadJoint {
        joint: joint_names.last().cloned().unwrap_or_default(),
        what: e.to_string(),
    })?;
    locked.sort();
    Ok(UrdfChain {
        chain,
        robot: robot.name.clone(),
        joints: joint_names,
        locked,
        base: base.into(),
        tip: tip.into(),
    })
}
