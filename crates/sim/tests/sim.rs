//! Integration tests of forcectl-sim's serial chains: URDF against D-H for
//! [LlamaPA10]'s PA10, bad URDF input, energy conservation and contact passivity.

use forcectl_core::chain::Chain;
use forcectl_core::plant::{Command, Plant};
use forcectl_sim::chain_world::{ChainWorld, Workpiece};
use forcectl_sim::contact::FrictionModel;
use forcectl_sim::dh;
use forcectl_sim::geometry::Shape;
use forcectl_sim::material::material;
use forcectl_sim::urdf::{self, UrdfError};
use nalgebra::{SVector, Vector3};

const PA10_URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/pa10.urdf");

fn pa10_urdf() -> urdf::UrdfChain<7> {
    urdf::load_file::<7>(PA10_URDF, "base_link", "flange").unwrap()
}

/// Deterministic pseudo-random states (a small LCG; no dependency).
fn states(n: usize) -> Vec<[SVector<f64, 7>; 3]> {
    let mut s: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    (0..n)
        .map(|_| {
            let mut v = [SVector::<f64, 7>::zeros(); 3];
            for x in v.iter_mut() {
                for i in 0..6 {
                    x[i] = 3.0 * next();
                }
            }
            v
        })
        .collect()
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = a
        .iter()
        .chain(b)
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(1e-300);
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn pa10_dh_and_urdf_agree() {
    let u = pa10_urdf();
    assert_eq!(u.joints, ["j1", "j2", "j3", "j4", "j5", "j6"]);
    assert!(u.locked.is_empty());
    let d: Chain<f64, 7> = dh::pa10().unwrap();
    assert_eq!((u.chain.dof(), d.dof()), (6, 6));
    assert_eq!(u.chain.joints()[0].limits.damping, 0.5);
    assert_eq!(u.chain.joints()[1].limits.upper, 1.76);
    let mut worst = [0.0f64; 5];
    for [q, qd, qdd] in states(50) {
        let (fu, fd) = (u.chain.forward_kinematics(&q), d.forward_kinematics(&q));
        let checks = [
            rel(
                fu.to_homogeneous().as_slice(),
                fd.to_homogeneous().as_slice(),
            ),
            rel(u.chain.jacobian(&q).as_slice(), d.jacobian(&q).as_slice()),
            rel(
                u.chain.mass_matrix(&q).as_slice(),
                d.mass_matrix(&q).as_slice(),
            ),
            rel(
                u.chain.rnea(&q, &qd, &qdd).as_slice(),
                d.rnea(&q, &qd, &qdd).as_slice(),
            ),
            rel(
                u.chain.gravity_torques(&q).as_slice(),
                d.gravity_torques(&q).as_slice(),
            ),
        ];
        for (w, c) in worst.iter_mut().zip(checks) {
            *w = w.max(c);
        }
    }
    assert!(
        worst.iter().all(|&w| w < 1e-12),
        "fk, J, M, rnea, g: {worst:?}"
    );
}

#[test]
fn pa10_dh_standard_convention_equivalent() {
    // The same arm rewritten in standard D-H (a_i, α_i shifted one row down):
    // with a_0 = α_0 = 0 the products regroup exactly, so the whole tip pose agrees.
    let m = dh::pa10_rows();
    let mut std_rows: Vec<Vec<f64>> = Vec::new();
    for i in 0..6 {
        let (a, alpha) = if i + 1 < 6 {
            (m[i + 1][0], m[i + 1][1])
        } else {
            (0.0, 0.0)
        };
        std_rows.push(vec![a, alpha, m[i][2], m[i][3]]);
    }
    let s: Chain<f64, 7> = dh::chain_from_rows(&std_rows, dh::DhConvention::Standard).unwrap();
    let c: Chain<f64, 7> = dh::pa10().unwrap();
    for [q, _, _] in states(20) {
        let (a, b) = (s.forward_kinematics(&q), c.forward_kinematics(&q));
        assert!((a.pos - b.pos).amax() < 1e-12);
        assert!((a.rot - b.rot).amax() < 1e-12);
    }
}

/// A three-link URDF to break in different ways.
fn small_urdf(mass2: &str, inertia2: &str, extra: &str) -> String {
    format!(
        r#"<robot name="small">
  <link name="base"/>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><mass value="{mass2}"/><inertia {inertia2}/></inertial>
    <visual><geometry><mesh filename="package://nowhere/l2.dae"/></geometry></visual></link>
  <link name="tool"/>
  <joint name="a" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="b" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="t" type="fixed"><parent link="l2"/><child link="tool"/><origin xyz="0.2 0 0"/></joint>
  {extra}
</robot>"#
    )
}

const GOOD_I: &str = r#"ixx="0.02" iyy="0.03" izz="0.04" ixy="0" ixz="0" iyz="0""#;

#[test]
fn small_urdf_loads_and_meshes_are_ignored() {
    let u = urdf::load_str::<7>(&small_urdf("2", GOOD_I, ""), "base", "tool").unwrap();
    assert_eq!(u.joints, ["a", "b"]);
    assert_eq!(u.chain.dof(), 2);
    assert!(u.chain.joints()[1].limits.upper.is_infinite());
    let p = u.chain.forward_kinematics(&SVector::zeros()).pos;
    assert!((p - Vector3::new(0.5, 0.0, 0.0)).norm() < 1e-15);
}

fn err(text: &str, base: &str, tip: &str) -> UrdfError {
    urdf::load_str::<7>(text, base, tip)
        .unwrap_err()
        .kind()
        .clone()
}

#[test]
fn bad_urdf_errors_name_the_element() {
    let missing = small_urdf(
        "2",
        GOOD_I,
        r#"<joint name="c" type="fixed"><parent link="l2"/><child link="ghost"/></joint>"#,
    );
    let e = err(&missing, "base", "tool");
    assert!(
        matches!(&e, UrdfError::MissingLink { joint, link, .. } if joint == "c" && link == "ghost"),
        "{e}"
    );
    assert!(e.to_string().contains("`ghost`"));

    let looped = small_urdf(
        "2",
        GOOD_I,
        r#"<joint name="back" type="fixed"><parent link="tool"/><child link="l1"/></joint>"#,
    );
    let e = err(&looped, "base", "tool");
    assert!(
        matches!(&e, UrdfError::Loop { link, .. } if link == "l1"),
        "{e}"
    );
    assert!(
        e.to_string().contains("`back`") && e.to_string().contains("`a`"),
        "{e}"
    );

    let e = err(&small_urdf("2", GOOD_I, ""), "base", "gripper");
    assert!(
        matches!(&e, UrdfError::UnknownLink { role: "tip", name } if name == "gripper"),
        "{e}"
    );
    let e = err(&small_urdf("2", GOOD_I, ""), "tool", "base");
    assert!(matches!(e, UrdfError::NotAChain { .. }), "{e}");

    let e = err(&small_urdf("-2", GOOD_I, ""), "base", "tool");
    assert!(
        matches!(&e, UrdfError::BadMass { link, .. } if link == "l2"),
        "{e}"
    );
    assert!(e.to_string().contains("`l2`") && e.to_string().contains("-2"));

    let not_pd = r#"ixx="0.02" iyy="-0.03" izz="0.04" ixy="0" ixz="0" iyz="0""#;
    let e = err(&small_urdf("2", not_pd, ""), "base", "tool");
    assert!(
        matches!(&e, UrdfError::BadInertia { link, .. } if link == "l2"),
        "{e}"
    );
    let indefinite = r#"ixx="0.02" iyy="0.02" izz="0.02" ixy="0.05" ixz="0" iyz="0""#;
    assert!(matches!(
        err(&small_urdf("2", indefinite, ""), "base", "tool"),
        UrdfError::BadInertia { .. }
    ));

    let e = err("<robot name='x'><link name='a'/><link", "a", "a");
    assert!(matches!(e, UrdfError::Parse(_)), "{e}");
    let e = urdf::load_file::<7>("/nonexistent/robot.urdf", "a", "b").unwrap_err();
    assert!(e.to_string().contains("/nonexistent/robot.urdf"));
    let e = urdf::load_str::<1>(&small_urdf("2", GOOD_I, ""), "base", "tool")
        .unwrap_err()
        .kind()
        .clone();
    assert!(
        matches!(
            e,
            UrdfError::TooManyJoints {
                dof: 2,
                capacity: 1,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn free_6dof_chain_conserves_energy_rk4_1khz() {
    // No damping, contact or input: RK4 at 1 kHz over 2 s.
    let chain = pa10_urdf().chain;
    let q0 = SVector::<f64, 7>::from_column_slice(&[0.3, 0.9, -0.6, 0.4, 1.0, -0.2, 0.0]);
    let mut w = ChainWorld::new(chain, q0).with_joint_losses(false);
    let e0 = w.energy();
    let (mut drift, mut ke_max) = (0.0f64, 0.0f64);
    let t0 = std::time::Instant::now();
    for _ in 0..2000 {
        w.apply(&Command::Torque(SVector::zeros())).unwrap();
        w.advance(1e-3).unwrap();
        drift = drift.max((w.energy() - e0).abs());
        ke_max = ke_max.max(w.chain().kinetic_energy(&w.q(), &w.qd()));
    }
    let wall = t0.elapsed().as_secs_f64();
    eprintln!(
        "6-DOF free swing: 2 s simulated in {wall:.3} s wall (ratio {:.0})",
        2.0 / wall
    );
    assert!(w.qd().norm() > 1.0, "the arm really swings: {}", w.qd());
    // relative to the energy actually exchanged (the largest kinetic energy)
    let relative = drift / ke_max;
    eprintln!("relative energy drift {relative:e} over 2 s, max KE {ke_max:.3} J");
    assert!(
        relative < 1e-6,
        "relative energy drift {relative:e} (max KE {ke_max} J)"
    );
}

/// The PA10 (D-H) with the contour experiments' joint losses, no gravity, at
/// their start pose, joint 6 turning at `qd6`, `substeps` RK4 steps per
/// 1/120 s period under zero torque: joint 6's speed over the last 12 periods
/// of 1 s, at most.
fn wrist_coming_to_rest(substeps: usize, qd6: f64) -> (ChainWorld<6>, f64) {
    let chain: Chain<f64, 6> = dh::pa10().unwrap();
    let mut joints = chain.joints().to_vec();
    let viscous = [2.0, 2.0, 1.0, 0.5, 0.5, 0.2];
    let coulomb = [1.0, 1.0, 0.5, 0.2, 0.2, 0.1];
    for ((j, c), d) in joints.iter_mut().zip(coulomb).zip(viscous) {
        j.limits.friction = c;
        j.limits.damping = d;
    }
    let mut chain = Chain::new(&joints, *chain.tip()).unwrap();
    chain.set_gravity(Vector3::zeros());
    let q0 = SVector::<f64, 6>::from_column_slice(&[0.0, 0.506, 1.715, 0.0, 0.9204, 0.0]);
    let mut w = ChainWorld::new(chain, q0).with_substeps(substeps);
    w.set_velocity(SVector::<f64, 6>::from_column_slice(&[
        0.0, 0.0, 0.0, 0.0, 0.0, qd6,
    ]));
    let mut last = 0.0f64;
    for k in 0..120 {
        w.apply(&Command::Torque(SVector::zeros())).unwrap();
        w.advance(1.0 / 120.0).unwrap();
        if k >= 108 {
            last = last.max(w.qd()[5].abs());
        }
    }
    (w, last)
}

#[test]
fn a_light_wrist_joint_comes_to_rest_under_a_coarse_sub_step() {
    // Joint 6's Coulomb friction, smoothed at 0.01 rad/s, is a 10 N·m·s/rad damper at
    // rest on 1.9e-3 kg·m²: an explicit step of h·λ = 5.5 (8 sub-steps of 1/120 s)
    // flips its sign every stage and the joint chatters at a few 0.01 rad/s for
    // ever. The world smooths it no more steeply than the sub-step holds.
    let (w, coarse) = wrist_coming_to_rest(8, 2e-3);
    let eps = w.joint_smoothing(
        w.chain().mass_matrix(&w.q()).cholesky().as_ref(),
        1.0 / 960.0,
    );
    eprintln!("joint smoothing at 8 sub-steps: {eps:?}; joint 6 speed at the end {coarse:e} rad/s");
    assert!(eps[5] > 0.04 && eps[5] < 0.08, "{eps:?}");
    // the heavy joints keep the default
    for i in 0..3 {
        assert_eq!(
            eps[i],
            forcectl_sim::chain_world::JOINT_SMOOTHING,
            "{eps:?}"
        );
    }
    assert!(coarse < 1e-4, "joint 6 still moving at {coarse:e} rad/s");
    // fine sub-steps (h·λ below 1) smooth at 0.01 rad/s and come to rest too
    let (w, fine) = wrist_coming_to_rest(64, 2e-3);
    let eps = w.joint_smoothing(
        w.chain().mass_matrix(&w.q()).cholesky().as_ref(),
        1.0 / 7680.0,
    );
    assert_eq!(
        eps,
        SVector::<f64, 6>::repeat(forcectl_sim::chain_world::JOINT_SMOOTHING)
    );
    assert!(fine < 1e-4, "joint 6 still moving at {fine:e} rad/s");
}

#[test]
fn contact_with_damping_dissipates_monotonically() {
    // The PA10 falls under gravity onto a polystyrene floor under its tool:
    // total energy (kinetic + potential + elastic) never increases.
    let chain = pa10_urdf().chain;
    let q0 = SVector::<f64, 7>::from_column_slice(&[0.0, 0.6, 1.2, 0.0, 0.9, 0.0, 0.0]);
    let tool_z = chain.forward_kinematics(&q0).pos.z;
    let eps = material("polystyrene").unwrap();
    let work = Workpiece::of_material(Shape::floor(tool_z - 0.02), &eps);
    let mut w = ChainWorld::new(chain, q0)
        .with_joint_losses(false)
        .with_workpiece(work)
        .with_substeps(5);
    let mut e_prev = w.energy();
    let scale = e_prev.abs().max(1.0);
    let (mut contact_steps, mut max_force) = (0, 0.0f64);
    for _ in 0..400 {
        w.advance(1e-3).unwrap();
        let e = w.energy();
        assert!(
            e <= e_prev + 1e-9 * scale,
            "energy rose by {:e} J at t = {}",
            e - e_prev,
            w.time()
        );
        e_prev = e;
        let c = w.snapshot().contact.unwrap();
        if c.normal_force > 0.0 {
            contact_steps += 1;
            max_force = max_force.max(c.normal_force);
        }
        let m = w.measure().unwrap();
        assert!((m.wrench.force.z - c.force.z).abs() < 1e-9);
    }
    assert!(
        contact_steps > 50 && max_force > 10.0,
        "{contact_steps} {max_force}"
    );
}

#[test]
fn a_position_command_is_tracked_through_the_rate_limited_servo() {
    use forcectl_sim::servo::PositionServo;
    // the PA10 under gravity, from rest, told to move joint 2 by 0.2 rad
    let chain = dh::pa10::<6>().unwrap();
    let q0 = SVector::<f64, 6>::from_column_slice(&[0.0, 0.5, 1.7, 0.0, 0.9, 0.0]);
    let m = chain.mass_matrix(&q0);
    let inertia = SVector::<f64, 6>::from_fn(|i, _| m[(i, i)]);
    let vmax = 0.5;
    let servo = PositionServo::with_bandwidth(&inertia, 20.0, 1.0, SVector::repeat(vmax)).unwrap();
    let mut w = ChainWorld::new(chain, q0)
        .with_substeps(4)
        .with_servo(servo);
    let mut target = q0;
    target[1] += 0.2;
    let dt = 1e-3;
    for k in 1..=700 {
        w.apply(&Command::Position(target)).unwrap();
        w.advance(dt).unwrap();
        let moved = w.q()[1] - q0[1];
        // the set-point moves at 0.5 rad/s: the joint cannot be ahead of it
        // by more than the loop's overshoot (critically damped: none)
        assert!(moved <= vmax * k as f64 * dt + 1e-3, "k = {k}: {moved}");
    }
    // 0.4 s of ramp, then (a 20 Hz loop settles in tens of ms) on the target,
    // the other joints held
    let err = (w.q() - target).amax();
    assert!(err < 2e-3, "{err}: {}", w.q());
    assert!(w.qd().amax() < 1e-2, "{}", w.qd());
    // a torque command afterwards is applied as it is
    let snap = w.snapshot();
    assert!(snap.torque.iter().all(|t| t.is_finite()));
}

/// What one open-loop push measured (after the first 20 ms).
struct Push {
    /// The largest period-to-period oscillation of the tangential force
    /// along the push (its second difference `|f(k) − 2f(k−1) + f(k−2)|`:
    /// a force that flips sign every period has four times its amplitude,
    /// a smooth one next to none), N; over the first and the last third.
    oscillation: [f64; 2],
    /// The tool's mean speed along x, m/s.
    speed: f64,
    /// How far the tool moved along x, m.
    travel: f64,
    /// Sliding steadily (in contact, the normal force within 10 % of one
    /// period before, the tool moving the same way as then and fast enough to slip more than the bristle's deflection
    /// in one sub-step, 5 cm/s here): the largest gap between the friction
    /// force and Coulomb's `μ·f_n + viscous·v`, N.
    coulomb_gap: f64,
    /// The bristle's deflection at the friction limit, `μ·f_n/σ₀`, at q0, m.
    deflection: f64,
}

/// The PA10 pressing `F_N` into a floor of `name` (μ replaced by `mu`, the
/// friction `model`) with a tangential push `push` (N, along x), the tool
/// damped along the surface and in rotation.
const F_N: f64 = 50.0;

fn press_and_push(name: &str, mu: f64, push: f64, model: FrictionModel) -> Push {
    // pa10_polish.toml's arm: the PA10 with a 10 cm tool, pointing down
    let flange = dh::pa10::<6>().unwrap();
    let tip = flange
        .tip()
        .compose(&forcectl_core::chain::Pose::translation(0.0, 0.0, 0.10));
    let chain = Chain::<f64, 6>::new(flange.joints(), tip).unwrap();
    let q0 = SVector::<f64, 6>::from_column_slice(&[0.0, 0.506, 1.715, 0.0, 0.9204, 0.0]);
    let tool = chain.forward_kinematics(&q0).pos;
    let mut m = material(name).unwrap();
    m.mu = mu;
    let f_n = F_N;
    // the floor where the tool rests in equilibrium with f_n (no impact)
    let mut work = Workpiece::of_material(Shape::floor(tool.z + f_n / m.stiffness), &m);
    work.friction.model = model;
    let (substeps, h) = (4, 1e-3 / 4.0);
    let mut w = ChainWorld::new(chain, q0)
        .with_joint_losses(false)
        .with_workpiece(work.clone())
        .with_substeps(substeps);
    // σ₀ at q0: m/h², m = 1/tr(J_v M⁻¹ J_vᵀ) (Friction::bristle_gains)
    let jv = chain.tip_jacobian(&q0).1.fixed_rows::<3>(0).into_owned();
    let mobility = (jv
        * chain
            .mass_matrix(&q0)
            .cholesky()
            .unwrap()
            .solve(&jv.transpose()))
    .trace();
    let sigma0 = work.friction.bristle_gains(1.0 / mobility, h).0;
    let mut f_t: Vec<f64> = Vec::new();
    let mut x0 = None;
    let mut coulomb_gap = 0.0f64;
    let (mut v_before, mut fn_before) = (nalgebra::Vector3::zeros(), 0.0);
    let steps = 300;
    for k in 0..steps {
        let (q, qd) = (w.q(), w.qd());
        let (pose, j) = chain.tip_jacobian(&q);
        let twist = j * qd;
        let wrench = nalgebra::Vector6::new(
            push - 200.0 * twist[0],
            -200.0 * twist[1],
            -f_n - 200.0 * twist[2],
            -0.5 * twist[3],
            -0.5 * twist[4],
            -0.5 * twist[5],
        );
        let tau = chain.gravity_torques(&q) + j.transpose() * wrench;
        w.apply(&Command::Torque(tau)).unwrap();
        w.advance(1e-3).unwrap();
        let c = w.snapshot().contact.unwrap();
        assert!(c.normal_force.is_finite() && c.friction_force.is_finite());
        if k >= 20 {
            x0.get_or_insert(pose.pos.x);
            f_t.push(c.friction.x);
            let v = c.sliding * c.sliding_speed;
            let steady = (c.normal_force - fn_before).abs() < 0.1 * c.normal_force;
            if c.sliding_speed > 0.05 && v.dot(&v_before) > 0.0 && steady {
                let coulomb = mu * c.normal_force + m.viscous * c.sliding_speed;
                coulomb_gap = coulomb_gap.max((c.friction_force - coulomb).abs());
            }
            (v_before, fn_before) = (v, c.normal_force);
        }
    }
    let osc = |f: &[f64]| {
        f.windows(3)
            .map(|f| (f[2] - 2.0 * f[1] + f[0]).abs())
            .fold(0.0, f64::max)
    };
    let third = f_t.len() / 3;
    let x1 = chain.forward_kinematics(&w.q()).pos.x;
    let travel = x1 - x0.unwrap();
    let speed = travel / ((steps - 21) as f64 * 1e-3);
    assert!(speed.is_finite(), "{name} μ = {mu}: the state blew up");
    Push {
        oscillation: [osc(&f_t[..third]), osc(&f_t[f_t.len() - third..])],
        speed,
        travel,
        coulomb_gap,
        deflection: mu * f_n / sigma0,
    }
}

#[test]
fn friction_holds_standing_and_sliding_on_every_material() {
    // Issue 16: the regularised Coulomb law near zero speed is a damper of
    // μ·f_n/v_eps, too stiff for the integrator on a light tool, and the
    // tangential force flipped sign every period with growing amplitude;
    // bounded per sub-step it holds but creeps. The bristle model has a
    // stiction state. pa10_polish.toml's arm pressing 50 N, pushed along
    // the surface with half the friction limit (standing) and twice it
    // (sliding), on every material and μ:
    // - standing, bristle: no creep. The bristle slips only at the limit,
    //   so once stuck the tool moves by less than one full deflection of
    //   the bristle, μ·f_n/σ₀ (0.3-2.4 µm here); no period-to-period
    //   oscillation above 1 % of the limit, none growing.
    // - standing, regularised: steady (1 % of the limit) but creeping
    //   (measured up to 17 mm/s at μ = 1.5): checked to be above a tenth
    //   of the sliding speed nowhere, and more than the bristle's bound.
    // - sliding, bristle: the friction force is Coulomb's, μ·f_n + viscous·v,
    //   to 1 % of the limit wherever f_n is steady (measured 1e-13 N; in
    //   the period after a landing from a hop, f_n jumping by more than
    //   10 %, it lagged by up to 715 N on the hard materials at μ = 1.5:
    //   not asserted); steady on the soft materials up to μ = 1.0.
    //   On wood, glass, steel and aluminium from μ = 0.5, and on the soft
    //   ones at μ = 1.5, this open-loop push hops: the friction's moment
    //   tilts the tool, it leaves the surface (f_n = 0) and lands stuck
    //   (sprag-slip), with either model and at 40 sub-steps as at 4: the
    //   mechanics of the push, not the integrator. Not asserted beyond
    //   Coulomb's force and finite states.
    let mut failures = Vec::new();
    eprintln!("material μ: standing osc N, travel m (bound m) | regularised travel m | sliding osc N, speed m/s, Coulomb gap N");
    for m in forcectl_sim::material::MATERIALS {
        for mu in [0.2, 0.5, 1.0, 1.5] {
            let limit = mu * F_N;
            let stand = press_and_push(m.name, mu, 0.5 * limit, FrictionModel::Bristle);
            let slide = press_and_push(m.name, mu, 2.0 * limit, FrictionModel::Bristle);
            let creep = press_and_push(m.name, mu, 0.5 * limit, FrictionModel::Regularised);
            let [so0, so1] = stand.oscillation;
            let lo = slide.oscillation[0].max(slide.oscillation[1]);
            eprintln!(
                "{} {mu}: {:.2e} {:.2e} ({:.2e}) | {:.2e} | {lo:.3e} {:.3} {:.2e}",
                m.name,
                so0.max(so1),
                stand.travel,
                stand.deflection,
                creep.travel,
                slide.speed,
                slide.coulomb_gap
            );
            let soft = m.stiffness <= 1e5;
            let standing = stand.travel.abs() < stand.deflection
                && so0.max(so1) < 0.01 * limit
                && so1 <= so0 + 1e-6 * limit
                && slide.speed > 0.01;
            let regularised = creep.oscillation[0].max(creep.oscillation[1]) < 0.01 * limit
                && creep.speed.abs() < 0.1 * slide.speed
                && creep.travel.abs() > stand.deflection;
            let sliding =
                slide.coulomb_gap < 0.01 * limit && (!(soft && mu <= 1.0) || lo < 0.01 * limit);
            if !(standing && regularised && sliding) {
                failures.push(format!(
                    "{} μ = {mu}: standing {:?} N {} m (bound {} m), regularised {} m, sliding {lo} N {} m/s gap {} N",
                    m.name, stand.oscillation, stand.travel, stand.deflection, creep.travel, slide.speed, slide.coulomb_gap
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The 1-based line and column of `needle` in `text`.
fn place_of(text: &str, needle: &str) -> (u32, u32) {
    let at = text.find(needle).unwrap();
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = at - before.rfind('\n').map_or(0, |n| n + 1) + 1;
    (line as u32, column as u32)
}

#[test]
fn urdf_errors_name_the_file_line_and_column() {
    // Issue 16: urdf-rs gives no position ("No elements found" for a
    // truncated file); roxmltree's parse puts every error at its place.
    let good = small_urdf("2", GOOD_I, "");
    let missing = small_urdf(
        "2",
        GOOD_I,
        r#"<joint name="c" type="fixed"><parent link="l2"/><child link="ghost"/></joint>"#,
    );
    let cut = good[..good.find("<joint name=\"b\"").unwrap() + 20].to_string();
    let root = "<?xml version=\"1.0\"?>\n<!-- a comment -->\n<sdf version=\"1.6\"/>\n".to_string();
    let number = good.replace("<mass value=\"2\"/>", "<mass value=\"2,5\"/>");
    let origin = good.replace("xyz=\"0.2 0 0\"", "xyz=\"0.2 0\"");
    let dir = std::env::temp_dir().join(format!("forcectl_sim_urdf_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        // (file, text, where, what the message says); a truncated file
        // ends where it ends: its last line, any column
        ("truncated", &cut, (8, 0), "the text ends before the document does (the last tag, <joint, begins at line 8, column 3)"),
        ("root", &root, place_of(&root, "<sdf"), "<sdf>"),
        ("missing", &missing, place_of(&missing, "<child link=\"ghost\""), "`ghost`"),
        ("number", &number, place_of(&number, "2,5"), "<mass value=\"2,5\">: expected a number"),
        ("origin", &origin, place_of(&origin, "0.2 0\""), "expected 3 numbers"),
    ];
    for (name, text, (line, column), says) in cases {
        let path = dir.join(format!("{name}.urdf"));
        std::fs::write(&path, text).unwrap();
        let e = urdf::load_file::<7>(&path, "base", "tool").unwrap_err();
        let msg = e.to_string();
        let (l, c) = e
            .line()
            .unwrap_or_else(|| panic!("{name}: no line in {msg}"));
        assert!(
            l == line && (column == 0 || c == column),
            "{name}: {l}:{c}: {msg}"
        );
        let place = format!("{}:{l}:{c}: ", path.display());
        assert!(
            msg.starts_with(&place) && msg.contains(says),
            "{name}: {msg}"
        );
        assert!(e.names_file());
    }
    std::fs::remove_dir_all(&dir).ok();
    // from text: the same place, no file
    let e = urdf::load_str::<7>("<robot name='x'>\n<link name='a'/>\n<link", "a", "a").unwrap_err();
    assert!(e.to_string().starts_with("line 3, column"), "{e}");
    // base and tip come from the experiment, not the file: no line
    let e = urdf::load_str::<7>(&good, "base", "gripper").unwrap_err();
    assert!(e.line().is_none() && !e.names_file(), "{e}");
}
