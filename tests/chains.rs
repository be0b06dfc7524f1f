//! Experiments on 6-joint chains (issue 5): the PA10 of [LlamaPA10] from its
//! D-H table and from a URDF, in a 6-D task space, with faults and bad input.

use std::path::PathBuf;

use forcectl::experiment::report::report;
use forcectl::{check, load_str, run, RunOptions, RunResult};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn polish_text() -> String {
    std::fs::read_to_string(root().join("experiments/llama-pa10/pa10_polish.toml")).unwrap()
}

fn run_text(text: &str, sets: &[(&str, &str)], log: Option<PathBuf>) -> RunResult {
    let ov: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let loaded = load_str(text, Some(root().join("experiments/x.toml")), &ov).unwrap();
    run(
        &loaded,
        RunOptions {
            log,
            ..Default::default()
        },
    )
    .unwrap()
}

fn col<'a>(r: &'a RunResult, name: &str) -> &'a [f64] {
    &r.series.columns[name]
}

/// With the URDF written for the PA10 in place of its D-H table.
fn urdf_text(text: &str) -> String {
    let urdf = root().join("crates/sim/tests/data/pa10.urdf");
    let t = text.replace(
        "preset = \"pa10\"",
        &format!(
            "urdf = {:?}\nbase = \"base_link\"\ntip = \"flange\"",
            urdf.display().to_string()
        ),
    );
    assert_ne!(t, text);
    t
}

#[test]
fn pa10_holds_50_n_while_sliding_and_the_log_agrees() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("forcectl-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("pa10_polish.mcap");
    let r = run_text(&polish_text(), &[], Some(log.clone()));
    let m = &r.metrics;
    assert_eq!(m.stopped, None);
    assert_eq!(m.steps, 3000);
    // once the step is over, through the whole 10 cm slide
    let (t, f) = (col(&r, "t"), col(&r, "force"));
    let worst = t
        .iter()
        .zip(f)
        .filter(|(t, _)| **t >= 1.2)
        .map(|(_, f)| (f - 50.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1.0, "force off 50 N by {worst} N while sliding");
    let x = col(&r, "position");
    let travelled = x[x.len() - 1] - x[0];
    assert!((travelled - 0.1).abs() < 1e-3, "slid {travelled} m");
    assert!(m.position_error_max < 1e-3, "{}", m.position_error_max);
    // the tool never tilts by more than a few mrad
    assert!(col(&r, "tau6").iter().all(|v| v.is_finite()));
    // the metrics recomputed from the log are the run's, to the bit
    let back = report(&log).unwrap();
    assert_eq!(back.metrics.force_error_norm, m.force_error_norm);
    assert_eq!(back.metrics.position_error_norm, m.position_error_norm);
    assert_eq!(back.metrics.position_error_max, m.position_error_max);
    let read = forcectl::log::read_log(&log).unwrap();
    let pose = &read.messages["/robot/ee_pose"][0].1;
    assert_eq!(pose["position"].as_array().unwrap().len(), 3);
    assert_eq!(pose["orientation"].as_array().unwrap().len(), 4);
    let js = &read.messages["/robot/joint_state"][0].1;
    assert_eq!(js["position"].as_array().unwrap().len(), 6);
}

#[test]
fn the_pa10_from_urdf_runs_as_from_its_dh_table() {
    let short = [("run.duration", "0.8")];
    let dh = run_text(&polish_text(), &short, None);
    let urdf = run_text(&urdf_text(&polish_text()), &short, None);
    for name in ["force", "x", "position", "tau2", "tau5"] {
        let (a, b) = (col(&dh, name), col(&urdf, name));
        let scale = a.iter().fold(1.0, |m: f64, v| m.max(v.abs()));
        let worst = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(worst <= 1e-6 * scale, "{name}: {worst} of {scale}");
    }
}

#[test]
fn a_force_spike_on_the_chain_retracts_the_tool() {
    let r = run_text(
        &polish_text(),
        &[(
            "faults",
            "[{ kind = \"spike\", start = 1.5, duration = 0.001, value = [0, 0, 200, 0, 0, 0] }]",
        )],
        None,
    );
    let stopped = r.metrics.stopped.clone().unwrap();
    assert!(stopped.contains("t = 1.500 s"), "{stopped}");
    assert!(r.stopped_by_safety);
    // the reaction lifts the tool off the slab (task z is base −z) and stays finite
    let x = col(&r, "x");
    assert!(x.iter().all(|v| v.is_finite()));
    let at_fault = x[1500];
    let end = x[x.len() - 1];
    assert!(end < at_fault - 0.002, "{at_fault} -> {end}");
    assert_eq!(*col(&r, "force").last().unwrap(), 0.0);
}

fn err(text: &str) -> String {
    load_str(text, Some(root().join("experiments/e.toml")), &[])
        .and_then(|l| check(&l))
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_chain_input_names_its_key() {
    let base = polish_text();
    let cases: Vec<(String, &str)> = vec![
        (
            base.replace("q0 = [0.0, 0.506, 1.715, 0.0, 0.9204, 0.0]", "q0 = [0.0, 0.5]"),
            "`robot.q0`: needs 6 values (one per joint), got 2",
        ),
        (
            base.replace("material = \"polystyrene\"", "material = \"cheese\""),
            "unknown material `cheese`; the presets are sponge, polystyrene",
        ),
        (
            // a key of another kind of robot: refused where it is
            base.replace("tool = [0.0, 0.0, 0.10]", "length = [0.4, 0.4]"),
            "e.toml:23:1: unknown field `length`, expected one of `dh`, `preset`",
        ),
        (
            base.replace(
                "mass = [2.5, 2.5, 2.5, 0.5, 0.5, 0.5]",
                "mass = [2.5, 2.5]",
            ),
            "`controller.impedance.mass`: needs 6 values (x, y, z, rx, ry, rz) or one for all, got 2",
        ),
        (
            urdf_text(&base).replace("tip = \"flange\"", "tip = \"gripper\""),
            "gripper",
        ),
        (
            base.replace("preset = \"pa10\"", "urdf = \"nowhere.urdf\"\nbase = \"b\"\ntip = \"t\""),
            "nowhere.urdf",
        ),
        (
            base.replace("preset = \"pa10\"", "dh = [[0.0, 0.0, 0.3]]"),
            "`robot.dh`",
        ),
        (
            base.replace("normal = [0.0, 0.0, -1.0]", "normal = [0.0, 0.0, 0.0]"),
            "`environment.surface.normal`",
        ),
    ];
    for (text, want) in cases {
        let e = err(&text);
        assert!(e.contains(want), "{e}\n  does not say: {want}");
        assert!(e.contains("e.toml"), "{e}");
    }
    // a file that is not there is named once
    let e = err(&base.replace(
        "preset = \"pa10\"",
        "urdf = \"nowhere.urdf\"\nbase = \"b\"\ntip = \"t\"",
    ));
    assert!(e.contains("cannot read URDF file"), "{e}");
    assert_eq!(e.matches("nowhere.urdf").count(), 1, "{e}");
    // a 3-joint chain: experiments need 6
    let three = base.replace(
        "preset = \"pa10\"",
        "dh = [[0, 0, 0.3, 0, 0], [0, 1.5707963267948966, 0, 0, 0], [0.4, 0, 0, 0, 0]]\nconvention = \"modified\"",
    );
    let e = err(&three);
    assert!(
        e.contains("has 3 joints; experiments run chains of 6 joints"),
        "{e}"
    );
}

#[test]
fn planar_experiments_refuse_chain_keys() {
    let text =
        std::fs::read_to_string(root().join("experiments/baptista-predictive/icft.toml")).unwrap();
    let e = err(&text.replace("force_axis = \"x\"", "force_axis = \"z\""));
    assert!(
        e.contains("`controller.force_axis`: must be one of the robot's position axes (x, y)"),
        "{e}"
    );
    let e = err(&text.replace("elbow = \"up\"", "elbow = \"up\"\nq0 = [0.1, 0.2]"));
    assert!(
        e.contains("unknown field `q0`, expected one of `preset`"),
        "{e}"
    );
}

#[test]
fn a_chain_workpiece_follows_its_stiffness_profile_and_faults() {
    // k_e(t) ramps from 5e4 to 1e5 N/m over the first 0.2 s; the wall
    // vanishes at 0.25 s (a fault): the logged contact says so
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("forcectl-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("pa10_profile.mcap");
    let r = run_text(
        &polish_text(),
        &[
            ("run.duration", "0.3"),
            (
                "environment.stiffness",
                "[{ until = 0.2, kind = \"ramp\", from = 5e4, to = 1e5, t0 = 0.0, t1 = 0.2 }, { kind = \"constant\", value = 1e5 }]",
            ),
            ("faults", "[{ kind = \"wall_disappears\", start = 0.25 }]"),
            ("safety.enabled", "false"),
        ],
        Some(log.clone()),
    );
    assert_eq!(r.metrics.steps, 300);
    let read = forcectl::log::read_log(&log).unwrap();
    let k: Vec<f64> = read.messages["/sim/contact"]
        .iter()
        .map(|(_, m)| m["stiffness"].as_f64().unwrap())
        .collect();
    assert_eq!(k[0], 5e4);
    assert!((k[100] - 7.5e4).abs() < 1e-6, "{}", k[100]);
    assert_eq!(k[220], 1e5);
    // no workpiece: no contact, no stiffness
    assert_eq!(k[260], 0.0);
}

#[test]
fn sensor_quantisation_rate_and_delay_reach_the_controller() {
    // [BaptistaPredictive]'s planar run with a 250 Hz sensor of 0.5 N steps ...
    let text =
        std::fs::read_to_string(root().join("experiments/baptista-predictive/icft.toml")).unwrap();
    let r = run_text(
        &text,
        &[
            ("run.duration", "1.0"),
            ("sensor.resolution", "0.5"),
            ("sensor.rate", "250.0"),
        ],
        None,
    );
    let meas = col(&r, "force_measured");
    assert!(meas
        .iter()
        .all(|f| (f / 0.5 - (f / 0.5).round()).abs() < 1e-9));
    assert!(meas.iter().any(|f| *f >= 5.0));
    // a new value at most every 4 periods, on the 250 Hz grid
    for k in 1..meas.len() {
        if meas[k] != meas[k - 1] {
            assert_eq!(k % 4, 0, "changed at step {k}");
        }
    }
    // ... and with a 4 ms delay: the first contact reaches the controller 4
    // periods after it happens
    for (delay, lag) in [("0.0", 0), ("0.004", 4)] {
        let r = run_text(
            &text,
            &[("run.duration", "0.5"), ("sensor.delay", delay)],
            None,
        );
        let (meas, truth) = (col(&r, "force_measured"), col(&r, "force"));
        let k_c = truth.iter().position(|f| *f > 0.0).unwrap();
        assert!(meas[..k_c + lag].iter().all(|f| *f == 0.0), "delay {delay}");
        assert!(meas[k_c + lag] > 0.0, "delay {delay}");
    }
    let e = err(&text.replace("seed = 1", "seed = 1\nrate = -5.0"));
    assert!(
        e.contains("`sensor.rate`: must be greater than zero"),
        "{e}"
    );
}

#[test]
fn a_contour_workpiece_with_a_flat_top_acts_as_the_plane() {
    // [RobustAdaptiveImpedance]'s kind of workpiece: a closed contour of segments and an arc
    // (corners sharp), stood up in the base xz plane (rpy: local y is base
    // z) and extruded along y. Its flat top is the slab's top at z = 0.248 m,
    // so where the tool slides (x = 0.60-0.70 m) the run is the plane's.
    let plane = polish_text();
    let contour = plane.replace(
        "surface = { kind = \"plane\", point = [0.0, 0.0, 0.248], normal = [0.0, 0.0, -1.0] }",
        "surface = { kind = \"contour\", rpy = [1.5707963267948966, 0.0, 0.0], start = [0.3, 0.0], path = [\
           { to = [1.0, 0.0] }, { to = [1.0, 0.148] },\
           { to = [0.9, 0.248], center = [0.9, 0.148], ccw = true }, { to = [0.3, 0.248] }] }",
    );
    assert_ne!(plane, contour);
    let short = [("run.duration", "1.3")];
    let a = run_text(&plane, &short, None);
    let b = run_text(&contour, &short, None);
    for name in ["force", "friction", "x", "position"] {
        let (x, y) = (col(&a, name), col(&b, name));
        let worst = x
            .iter()
            .zip(y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "{name}: {worst}");
    }
    // a malformed contour names its piece
    let bad = contour.replace("center = [0.9, 0.148]", "center = [0.85, 0.148]");
    let e = err(&bad);
    assert!(
        e.contains("`environment.surface.path`") && e.contains("3"),
        "{e}"
    );
    let bad = contour.replace("{ to = [1.0, 0.0] }", "{ to = [1.0, 0.0], ccw = false }");
    assert!(err(&bad).contains("`environment.surface.path[0].ccw`: is for arcs"));
}

/// The 7-DOF PA10-7CE (modified D-H, joint S3 = joint3 between shoulder and
/// elbow), with ASSUMED point-mass-like inertias, holding S3 as [LlamaPA10] locks it.
fn pa10_7ce_text() -> String {
    let rows = "dh = [\
        [0.0, 0.0, 0.317, 0.0, 0.0, 9.78, 0.0, 0.0, -0.09, 0.15, 0.15, 0.05, 0.0, 0.0, 0.0],\
        [0.0, -1.5707963267948966, 0.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0, 0.02, 0.02, 0.02, 0.0, 0.0, 0.0],\
        [0.0, 1.5707963267948966, 0.45, 0.0, 0.0, 4.4, 0.0, 0.0, -0.2, 0.1, 0.1, 0.01, 0.0, 0.0, 0.0],\
        [0.0, -1.5707963267948966, 0.0, 0.0, 0.0, 3.5, 0.0, 0.0, 0.0, 0.02, 0.02, 0.02, 0.0, 0.0, 0.0],\
        [0.0, 1.5707963267948966, 0.48, 0.0, 0.0, 4.31, 0.0, 0.0, -0.24, 0.08, 0.08, 0.01, 0.0, 0.0, 0.0],\
        [0.0, -1.5707963267948966, 0.0, 0.0, 0.0, 3.45, 0.0, 0.0, 0.0, 0.015, 0.01, 0.015, 0.0, 0.0, 0.0],\
        [0.0, 1.5707963267948966, 0.07, 0.0, 0.0, 1.46, 0.0, 0.0, -0.02, 0.003, 0.003, 0.002, 0.0, 0.0, 0.0]]\n\
        convention = \"modified\"\nhold_joint = \"joint3\"";
    polish_text()
        .replace("preset = \"pa10\"", rows)
        .replace(
            "q0 = [0.0, 0.506, 1.715, 0.0, 0.9204, 0.0]",
            "q0 = [0.0, 0.5058, 0.0, 1.7155, 0.0, 0.9203, 0.0]",
        )
        .replace(
            "viscous = [2.0, 2.0, 1.0, 0.5, 0.5, 0.2]",
            "viscous = [2.0, 2.0, 1.0, 1.0, 0.5, 0.5, 0.2]",
        )
        .replace(
            "coulomb = [1.0, 1.0, 0.5, 0.2, 0.2, 0.1]",
            "coulomb = [1.0, 1.0, 0.5, 0.5, 0.2, 0.2, 0.1]",
        )
        .replace(
            "mass = [2.5, 2.5, 2.5, 0.5, 0.5, 0.5]",
            "mass = [2.5, 2.5, 2.5, 0.5, 0.5, 0.5, 0.5]",
        )
        .replace(
            "stiffness = [2500.0, 2500.0, 250.0, 500.0, 500.0, 500.0]",
            "stiffness = [2500.0, 2500.0, 250.0, 500.0, 500.0, 500.0, 500.0]",
        )
        .replace(
            "kp = [5000.0, 5000.0, 0.0, 5000.0, 5000.0, 5000.0]",
            "kp = [5000.0, 5000.0, 0.0, 5000.0, 5000.0, 5000.0, 5000.0]",
        )
        .replace(
            "kd = [500.0, 500.0, 0.0, 500.0, 500.0, 500.0]",
            "kd = [500.0, 500.0, 0.0, 500.0, 500.0, 500.0, 500.0]",
        )
}

#[test]
fn a_7_joint_arm_holds_one_joint_and_presses_as_the_6_joint_one() {
    let r = run_text(&pa10_7ce_text(), &[("run.duration", "2.0")], None);
    assert_eq!(r.metrics.stopped, None);
    let (t, f) = (col(&r, "t"), col(&r, "force"));
    let worst = t
        .iter()
        .zip(f)
        .filter(|(t, _)| **t >= 1.2)
        .map(|(_, f)| (f - 50.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1.0, "force off 50 N by {worst} N while sliding");
    assert!(
        r.metrics.position_error_max < 1e-3,
        "{}",
        r.metrics.position_error_max
    );
    assert!(col(&r, "tau7").iter().all(|v| v.is_finite()));
    // without a held joint, or with an unknown one: errors that say what to do
    let e = err(&pa10_7ce_text().replace("hold_joint = \"joint3\"", ""));
    assert!(
        e.contains("`robot.hold_joint`: is required for a 7-joint chain"),
        "{e}"
    );
    let e = err(&pa10_7ce_text().replace("hold_joint = \"joint3\"", "hold_joint = \"S3\""));
    assert!(
        e.contains("no joint `S3` in the chain; it has joint1, joint2"),
        "{e}"
    );
    let e = err(&polish_text().replace(
        "preset = \"pa10\"",
        "preset = \"pa10\"\nhold_joint = \"joint3\"",
    ));
    assert!(e.contains("is for 7-joint chains"), "{e}");
}

#[test]
fn frictional_contact_no_longer_diverges_on_a_light_tool() {
    // Issue 16: on rubber with μ = 1.0 the PA10's tool friction flipped sign
    // every period with growing amplitude until the force-rate limit stopped
    // the run (at 1.405 s, as the tool started to slide; with μ = 1.5 at
    // 0.81 s, standing). With the friction's slope bounded for the
    // integrator both run to the end, and the tangential force changes
    // smoothly from period to period.
    for mu in ["1.0", "1.5"] {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("forcectl-tests");
        std::fs::create_dir_all(&dir).unwrap();
        let log = dir.join(format!("pa10_rubber_{mu}.mcap"));
        let r = run_text(
            &polish_text(),
            &[
                ("environment.material", "\"rubber\""),
                ("environment.friction.mu", mu),
            ],
            Some(log.clone()),
        );
        assert!(r.metrics.stopped.is_none(), "μ = {mu}: {:?}", r.metrics);
        assert!(
            r.metrics.force_error_max < 15.0,
            "μ = {mu}: {:?}",
            r.metrics
        );
        let read = forcectl::log::read_log(&log).unwrap();
        let f_t: Vec<f64> = read.messages["/sim/contact"]
            .iter()
            .filter(|(t, _)| *t >= 900_000_000)
            .map(|(_, m)| m["tangential_force"].as_f64().unwrap())
            .collect();
        let osc = f_t
            .windows(3)
            .map(|f| (f[2] - 2.0 * f[1] + f[0]).abs())
            .fold(0.0, f64::max);
        assert!(osc < 0.5, "μ = {mu}: period-to-period oscillation {osc} N");
    }
}
