//! The 3D view of a run in Foxglove's schemas: `/tf`
//! (`foxglove.FrameTransforms`: a frame per link named after its joint, and
//! `tool`, all children of `base`) and `/scene` (`foxglove.SceneUpdate`: the
//! arm as a line through the joints to the tool, the surface as a box, the
//! contact force as an arrow of 1 cm per newton), built from a [`View`].
//! [`crate::BackgroundSink`] builds and encodes them on the log's thread
//! from a copy of the view's numbers; other sinks build them where they are
//! written.

use crate::foxglove::*;
use crate::tape::{put_f64, put_f64s, put_len, put_word, Reader};
use crate::TopicId;

/// The most links the view draws.
pub const MAX_LINKS: usize = 8;
/// The contact force arrow's length per newton, m/N.
pub const ARROW_M_PER_N: f64 = 0.01;

/// What the 3D view shows at one time (base frame, m).
#[derive(Debug, Clone, Copy)]
pub struct View<'a> {
    /// Time, s.
    pub t: f64,
    /// The joints' names: each link's frame is named after its joint.
    pub joints: &'a [&'a str],
    /// Each joint's frame: origin and orientation `[x, y, z, w]`.
    pub links: &'a [([f64; 3], [f64; 4])],
    /// The tool point.
    pub tool: [f64; 3],
    /// The tool's orientation, for chains.
    pub tool_orientation: Option<[f64; 4]>,
    /// The surface.
    pub surface: Option<SurfaceBox>,
    /// The normal force the tool applies, N (drawn along the surface's
    /// normal from the tool point).
    pub normal_force: f64,
}

/// A surface drawn as a thin box whose face towards the robot is the
/// surface, base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceBox {
    /// The box's centre, m.
    pub centre: [f64; 3],
    /// Its orientation `[x, y, z, w]`.
    pub orientation: [f64; 4],
    /// Its side lengths along its own axes, m.
    pub size: [f64; 3],
    /// The surface's normal into the material (the force the tool applies
    /// points along it).
    pub normal: [f64; 3],
}

impl SurfaceBox {
    /// A `thickness`-thick box behind the face through `point` with
    /// `normal` into the material; its local z is the normal, `width` ×
    /// `height` its extent along `along` (local x) and z × x.
    pub fn behind(
        point: forcectl_core::nalgebra::Vector3<f64>,
        normal: forcectl_core::nalgebra::Vector3<f64>,
        along: forcectl_core::nalgebra::Vector3<f64>,
        width: f64,
        height: f64,
        thickness: f64,
    ) -> Option<Self> {
        let z = normal.try_normalize(1e-12)?;
        let x = (along - z * along.dot(&z)).try_normalize(1e-12)?;
        let y = z.cross(&x);
        let rot = forcectl_core::nalgebra::Rotation3::from_basis_unchecked(&[x, y, z]);
        let q = forcectl_core::nalgebra::UnitQuaternion::from_rotation_matrix(&rot);
        let c = point + z * (thickness / 2.0);
        Some(Self {
            centre: [c.x, c.y, c.z],
            orientation: [q.i, q.j, q.k, q.w],
            size: [width, height, thickness],
            normal: [z.x, z.y, z.z],
        })
    }
}

/// Builds the view's messages and hands each to `emit` with its topic (`tf`
/// or `scene`) and log time (the view's time, ns), `/tf` first.
pub fn messages<E>(
    v: &View<'_>,
    tf: TopicId,
    scene: TopicId,
    mut emit: impl FnMut(TopicId, u64, &Message<'_>) -> Result<(), E>,
) -> Result<(), E> {
    let ns = (v.t * 1e9).round() as u64;
    let stamp = Time::from_secs(v.t);
    let n = v.links.len().min(v.joints.len()).min(MAX_LINKS);
    let frame = |child: &'static str, p: [f64; 3], q: [f64; 4]| FrameTransform {
        timestamp: stamp,
        parent_frame_id: "base",
        child_frame_id: child,
        translation: p.into(),
        rotation: q.into(),
    };
    let tool_q = v.tool_orientation.unwrap_or([0.0, 0.0, 0.0, 1.0]);
    let mut transforms = [frame("tool", v.tool, tool_q); MAX_LINKS + 1];
    for (i, t) in transforms.iter_mut().take(n).enumerate() {
        *t = FrameTransform {
            child_frame_id: v.joints[i],
            ..frame("tool", v.links[i].0, v.links[i].1)
        };
    }
    let msg = Message::FrameTransforms(FrameTransforms {
        transforms: &transforms[..=n],
    });
    emit(tf, ns, &msg)?;
    // the arm: base, every joint, the tool
    let mut points = [Vector3::default(); MAX_LINKS + 2];
    for (p, l) in points[1..].iter_mut().zip(&v.links[..n]) {
        *p = l.0.into();
    }
    points[n + 1] = v.tool.into();
    let grey = Color {
        r: 0.55,
        g: 0.57,
        b: 0.6,
        a: 1.0,
    };
    let arm = [LineStrip {
        kind: 0,
        pose: Pose::default(),
        thickness: 0.02,
        scale_invariant: false,
        points: &points[..n + 2],
        color: grey,
        colors: &[],
        indices: &[],
    }];
    let mut entities = [SceneEntity::new(v.t, "base", "arm"); 3];
    entities[0].lines = &arm;
    let mut count = 1;
    let cube;
    let arrow;
    if let Some(s) = &v.surface {
        cube = [Cube {
            pose: Pose {
                position: s.centre.into(),
                orientation: s.orientation.into(),
            },
            size: s.size.into(),
            color: Color {
                r: 0.8,
                g: 0.6,
                b: 0.4,
                a: 0.6,
            },
        }];
        entities[count] = SceneEntity {
            cubes: &cube,
            ..SceneEntity::new(v.t, "base", "surface")
        };
        count += 1;
        // the force on the surface: along its normal, from the tool point
        let f = if v.normal_force.is_finite() {
            v.normal_force.max(0.0)
        } else {
            0.0
        };
        let nrm = forcectl_core::nalgebra::Vector3::from(s.normal);
        let q = forcectl_core::nalgebra::UnitQuaternion::rotation_between(
            &forcectl_core::nalgebra::Vector3::x(),
            &nrm,
        )
        .unwrap_or_else(|| {
            forcectl_core::nalgebra::UnitQuaternion::from_axis_angle(
                &forcectl_core::nalgebra::Vector3::z_axis(),
                std::f64::consts::PI,
            )
        });
        let length = f * ARROW_M_PER_N;
        arrow = [Arrow {
            pose: Pose {
                position: v.tool.into(),
                orientation: [q.i, q.j, q.k, q.w].into(),
            },
            shaft_length: 0.8 * length,
            shaft_diameter: 0.006,
            head_length: 0.2 * length,
            head_diameter: 0.015,
            color: Color {
                r: 0.85,
                g: 0.15,
                b: 0.1,
                a: 1.0,
            },
        }];
        // no force: an entity without the arrow replaces the last one
        entities[count] = SceneEntity {
            arrows: if f > 0.0 { &arrow } else { &[] },
            ..SceneEntity::new(v.t, "base", "contact_force")
        };
        count += 1;
    }
    let msg = Message::SceneUpdate(SceneUpdate {
        deletions: &[],
        entities: &entities[..count],
    });
    emit(scene, ns, &msg)
}

/// A view's numbers (and the first [`MAX_LINKS`] joints' names) on a tape,
/// for [`decode`] on the log's thread: little-endian f64s, u32 counts and
/// lengths, a byte per option.
pub(crate) fn encode(v: &View<'_>, out: &mut Vec<u8>) {
    put_f64(out, v.t);
    let joints = &v.joints[..v.joints.len().min(MAX_LINKS)];
    put_len(out, joints.len());
    for j in joints {
        put_word(out, j);
    }
    let links = &v.links[..v.links.len().min(MAX_LINKS)];
    put_len(out, links.len());
    for (p, q) in links {
        put_f64s(out, p);
        put_f64s(out, q);
    }
    put_f64s(out, &v.tool);
    match v.tool_orientation {
        None => out.push(0),
        Some(q) => {
            out.push(1);
            put_f64s(out, &q);
        }
    }
    match &v.surface {
        None => out.push(0),
        Some(s) => {
            out.push(1);
            put_f64s(out, &s.centre);
            put_f64s(out, &s.orientation);
            put_f64s(out, &s.size);
            put_f64s(out, &s.normal);
        }
    }
    put_f64(out, v.normal_force);
}

/// Plays a tape of [`encode`] back as the view it was taken from and hands
/// it to `f`; `None` for a tape that is not one.
pub(crate) fn decode<R>(tape: &[u8], f: impl FnOnce(&View<'_>) -> R) -> Option<R> {
    let mut r = Reader::new(tape);
    let t = r.f64()?;
    let mut joints = [""; MAX_LINKS];
    let n_joints = r.len()?.min(MAX_LINKS);
    for j in joints.iter_mut().take(n_joints) {
        *j = r.word()?;
    }
    let mut links = [([0.0; 3], [0.0; 4]); MAX_LINKS];
    let n_links = r.len()?.min(MAX_LINKS);
    for l in links.iter_mut().take(n_links) {
        *l = (r.f64s::<3>()?, r.f64s::<4>()?);
    }
    let tool = r.f64s::<3>()?;
    let tool_orientation = if r.u8()? == 1 {
        Some(r.f64s::<4>()?)
    } else {
        None
    };
    let surface = if r.u8()? == 1 {
        Some(SurfaceBox {
            centre: r.f64s()?,
            orientation: r.f64s()?,
            size: r.f64s()?,
            normal: r.f64s()?,
        })
    } else {
        None
    };
    let normal_force = r.f64()?;
    Some(f(&View {
        t,
        joints: joints.get(..n_joints)?,
        links: links.get(..n_links)?,
        tool,
        tool_orientation,
        surface,
        normal_force,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn json(v: &View<'_>) -> Vec<(TopicId, u64, Vec<u8>)> {
        let mut out = Vec::new();
        messages(v, TopicId(0), TopicId(1), |id, ns, msg| {
            out.push((id, ns, serde_json::to_vec(msg).unwrap()));
            Ok::<(), ()>(())
        })
        .unwrap();
        out
    }

    /// A view through the tape gives the same messages, byte for byte, with
    /// and without its options, with more joints than the view draws, and
    /// with non-ASCII names; a cut tape reads as none.
    #[test]
    fn a_view_through_the_tape_gives_the_same_messages() {
        let names = [
            "j1",
            "ellbogen-ä",
            "j3",
            "j4",
            "j5",
            "j6",
            "j7",
            "j8",
            "j9",
            "j10",
        ];
        let links: Vec<([f64; 3], [f64; 4])> = (0..10)
            .map(|i| {
                let f = i as f64;
                (
                    [0.1 * f, -0.2 * f, 0.3],
                    [0.0, 0.0, (0.1 * f).sin(), (0.1 * f).cos()],
                )
            })
            .collect();
        let surface = SurfaceBox {
            centre: [0.5, 0.0, -0.01],
            orientation: [0.0, 0.0, 0.0, 1.0],
            size: [0.4, 0.4, 0.02],
            normal: [0.0, 0.0, -1.0],
        };
        let views = [
            View {
                t: 1.234,
                joints: &names,
                links: &links,
                tool: [0.5, 0.1, 0.0],
                tool_orientation: Some([0.0, 1.0, 0.0, 0.0]),
                surface: Some(surface),
                normal_force: 12.5,
            },
            View {
                t: 0.0,
                joints: &names[..2],
                links: &links[..2],
                tool: [0.5, -0.2, 0.0],
                tool_orientation: None,
                surface: None,
                normal_force: f64::NAN,
            },
        ];
        for v in &views {
            let mut tape = Vec::new();
            encode(v, &mut tape);
            let back = decode(&tape, json).expect("a tape of encode");
            assert_eq!(back, json(v));
            assert!(decode(&tape[..tape.len() - 1], json).is_none());
        }
    }
}
