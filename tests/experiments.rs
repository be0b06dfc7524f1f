//! Whole experiments: the published scenario end to end, the steady state of
//! eq. (11), bad input with its place, overrides, and the MCAP log.

use std::path::{Path, PathBuf};

use forcectl::log::read_log;
use forcectl::{check, load_file, load_str, run, run_file, RunOptions};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("forcectl-tests");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn icft() -> PathBuf {
    root().join("experiments/baptista-predictive/icft.toml")
}

#[test]
fn the_papers_icft_end_to_end_to_mcap() {
    let log = tmp("icft.mcap");
    let r = run_file(
        &icft(),
        &[],
        RunOptions {
            log: Some(log.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    let m = &r.metrics;
    assert_eq!(m.steps, 3000);
    assert!(m.stopped.is_none());
    // Table 1, ICFT row: ‖e_f‖ = 60.426 N, max 4.420 N, ‖e_p‖ = 0.041 m, max 0.836 mm.
    // The paper's arm data are incomplete (no centres of mass, inertias, friction,
    // step shape): same order of magnitude is the claim checked here, a factor of 3.
    assert!(
        (60.426 / 3.0..60.426 * 3.0).contains(&m.force_error_norm),
        "{m:?}"
    );
    assert!(
        (4.420 / 3.0..4.420 * 3.0).contains(&m.force_error_max),
        "{m:?}"
    );
    assert!(
        (0.041 / 3.0..0.041 * 3.0).contains(&m.position_error_norm),
        "{m:?}"
    );
    assert!(
        (0.836e-3 / 3.0..0.836e-3 * 3.0).contains(&m.position_error_max),
        "{m:?}"
    );
    // the contact force is never negative
    assert!(r.series.columns["force"].iter().all(|f| *f >= 0.0));

    // The log: every topic, one message per step, the metrics, the experiment.
    let back = read_log(&log).unwrap();
    assert!(!back.truncated);
    for topic in [
        "/robot/joint_state",
        "/robot/ee_pose",
        "/sensor/wrench",
        "/reference",
        "/controller/state",
    ] {
        let msgs = &back.messages[topic];
        assert_eq!(msgs.len(), 3000, "{topic}");
        // log time = simulated time
        assert_eq!(msgs[1].0, 1_000_000, "{topic}");
    }
    let metrics = &back.messages["/metrics"];
    assert_eq!(metrics.len(), 1);
    assert_eq!(
        metrics[0].1["force_error_norm"].as_f64().unwrap(),
        m.force_error_norm
    );
    let exp = &back.metadata["experiment"];
    assert!(exp["toml"].contains("baptista-predictive/icft"));
    // the logged forces are those of the series
    let wrench = &back.messages["/sensor/wrench"];
    assert_eq!(
        wrench[1500].1["normal"].as_f64().unwrap(),
        r.series.columns["force_measured"][1500]
    );
}

/// A linear wall (no damping) at x = 0.5 with known k_e, exact inner model,
/// no friction: the force settles to f_d (eqs 11-12) and the position to eq. (10).
const LINEAR_WALL: &str = r#"
[run]
duration = 6.0
control_period = 0.001
substeps = 4

[robot]
model = "planar_2link"
preset = "puma560_links_2_3"

[environment]
surface = { from = [0.5, 0.0], to = [0.5, -1.0], inward = [1.0, 0.0] }
law = "linear"
damping = 0.0
stiffness = 1000.0

[reference]
force = { kind = "constant", value = 8.0 }
position = { kind = "constant", from = [0.5, -0.4] }

[controller]
kind = "icft"
surface_estimate = 0.5
stiffness_estimate = 1000.0

[controller.impedance]
mass = 2.5
stiffness = [250.0, 2500.0]
damping = "critical"

[controller.pd]
kp = 5000.0
kd = 500.0
"#;

#[test]
fn steady_state_force_of_eq11_on_a_linear_wall() {
    let loaded = load_str(LINEAR_WALL, None, &[]).unwrap();
    let r = run(&loaded, RunOptions::default()).unwrap();
    let f = r.series.columns["force"].last().copied().unwrap();
    let x = r.series.columns["x"].last().copied().unwrap();
    let x_v = r.series.columns["x_v"].last().copied().unwrap();
    let (k_d, k_e, x_e) = (250.0, 1000.0, 0.5);
    // eq. (12): x_v = x_e + f_d (k_e + k_d)/(k_e k_d) = 0.5 + 8·1250/250000 = 0.54
    assert!((x_v - 0.54).abs() < 1e-12, "{x_v}");
    // eq. (11): f_ss = k_d k_e/(k_d + k_e)·(x_v − x_e) = 8 N
    let f_ss = k_d * k_e / (k_d + k_e) * (x_v - x_e);
    assert!((f - f_ss).abs() < 1e-3, "f = {f}, eq. (11) = {f_ss}");
    // eq. (10): x_ss = (k_d x_v + k_e x_e)/(k_d + k_e) = 0.508
    let x_ss = (k_d * x_v + k_e * x_e) / (k_d + k_e);
    assert!((x - x_ss).abs() < 1e-6, "x = {x}, eq. (10) = {x_ss}");
}

#[test]
fn overrides_change_the_run_and_are_logged() {
    let log = tmp("override.mcap");
    let a = run_file(&icft(), &[], RunOptions::default()).unwrap();
    let b = run_file(
        &icft(),
        &[(
            "controller.impedance.stiffness".into(),
            "[400.0, 2500.0]".into(),
        )],
        RunOptions {
            log: Some(log.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    assert_ne!(a.metrics.force_error_norm, b.metrics.force_error_norm);
    let back = read_log(&log).unwrap();
    assert!(back.metadata["experiment"]["toml"].contains("stiffness = [400.0, 2500.0]"));
}

/// The error of loading and building `text`.
fn err_of(text: &str) -> String {
    load_str(text, Some("e.toml".into()), &[])
        .and_then(|l| check(&l))
        .unwrap_err()
        .to_string()
}

#[test]
fn misspelt_key_is_placed() {
    let text = LINEAR_WALL.replace("control_period", "control_perod");
    let e = err_of(&text);
    assert!(
        e.starts_with("e.toml:4:1: unknown field `control_perod`"),
        "{e}"
    );
}

#[test]
fn negative_stiffness_is_placed() {
    let text = LINEAR_WALL.replace("stiffness = 1000.0\n", "stiffness = -1000.0\n");
    let e = err_of(&text);
    assert!(
        e.starts_with("e.toml:15:13: `environment.stiffness`"),
        "{e}"
    );
    assert!(e.contains("negative"), "{e}");
    let text = LINEAR_WALL.replace(
        "stiffness = [250.0, 2500.0]",
        "stiffness = [250.0, -2500.0]",
    );
    let e = err_of(&text);
    assert!(
        e.starts_with("e.toml:28:21: `controller.impedance.stiffness[1]`: must not be negative"),
        "{e}"
    );
}

#[test]
fn string_for_a_number_is_placed() {
    let text = LINEAR_WALL.replace("duration = 6.0", "duration = \"six\"");
    let e = err_of(&text);
    assert!(
        e.starts_with("e.toml:3:12: invalid type: string \"six\", expected f64"),
        "{e}"
    );
}

#[test]
fn missing_file_is_named() {
    let e = load_file(Path::new("no/such/experiment.toml"), &[]).unwrap_err();
    let s = e.to_string();
    assert!(
        s.starts_with("no/such/experiment.toml: cannot read experiment"),
        "{s}"
    );
}

#[test]
fn bad_override_names_the_flag() {
    let e = load_file(&icft(), &[("run.duration".into(), "-3".into())])
        .and_then(|l| check(&l))
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "--set run.duration=-3: `run.duration`: must be greater than zero, got -3"
    );
    let e = load_file(&icft(), &[("controller.gain".into(), "3".into())]).unwrap_err();
    assert!(e.to_string().contains("unknown field `gain`"), "{e}");
}

#[test]
fn a_force_axis_out_of_the_material_is_refused() {
    // the material on the −x side: pushing along +x would pull off it
    let e = err_of(&LINEAR_WALL.replace("inward = [1.0, 0.0]", "inward = [-1.0, 0.0]"));
    assert!(
        e.contains("`controller.force_axis`: must point into the material"),
        "{e}"
    );
    assert!(e.contains("[-1.000, 0.000, 0.000]"), "{e}");
}

#[test]
fn missing_required_values_are_named() {
    let e = err_of(&LINEAR_WALL.replace("law = \"linear\"", "law = \"marhefka_orin\""));
    assert!(e.contains("`environment.rho`: is required"), "{e}");
    let e = err_of(&LINEAR_WALL.replace("[controller]\nkind = \"icft\"\n", "[controller]\n"));
    assert!(
        e.contains("missing `kind`: expected one of `icft`, `mpa`"),
        "{e}"
    );
}

#[test]
fn the_mpa_beats_icft_as_table1_claims() {
    // Table 1: the MPA with the fuzzy scaling machine cuts the force error
    // norm from 60.426 N to 0.8021 N and the maximum from 4.420 N to 0.064 N,
    // with the same position error (0.041 m). The claim checked: force error
    // norm and maximum at least 10x below ICFT's, position error no more than
    // 10 % worse; with the paper's sensor (the normal force to the
    // controller) and with a real one (the whole contact force).
    for reading in ["normal", "wrench"] {
        let set = vec![("sensor.reports".to_string(), format!("\"{reading}\""))];
        let icft = run_file(&icft(), &set, RunOptions::default()).unwrap();
        let mpa = run_file(
            &root().join("experiments/baptista-predictive/mpa.toml"),
            &set,
            RunOptions::default(),
        )
        .unwrap();
        let (i, m) = (&icft.metrics, &mpa.metrics);
        assert!(
            m.force_error_norm * 10.0 <= i.force_error_norm,
            "{reading}: {m:?} vs {i:?}"
        );
        assert!(
            m.force_error_max * 10.0 <= i.force_error_max,
            "{reading}: {m:?} vs {i:?}"
        );
        assert!(
            m.position_error_norm <= 1.1 * i.position_error_norm,
            "{reading}: {m:?} vs {i:?}"
        );
        assert!(
            m.position_error_max <= 1.1 * i.position_error_max,
            "{reading}: {m:?} vs {i:?}"
        );
        // the solver figures are reported, and branch-and-bound pruned
        assert!(m.extra["bnb_nodes_mean"] > 0.0);
        assert!(m.extra["bnb_pruned_fraction"] > 0.0);
        assert_eq!(m.extra["bnb_budget_exhausted_steps"], 0.0);
        assert!(mpa.series.columns["force"].iter().all(|f| *f >= 0.0));
    }
}

#[test]
fn the_mpa_reaches_table1_with_the_papers_sensor() {
    // [BaptistaPredictive] Table 1, MPA row: ‖e_f‖ = 0.8021 N, max 0.064 N.
    // mpa.toml reads the normal force as the paper's simulation does, with
    // no IMC filter (no sensor noise): ‖e_f‖ within 1.5x of the paper's.
    // The maximum comes out lower than the paper's (measured 0.036 N, at the
    // end of the run where the wall softens fastest); it must not be above
    // 1.5x the paper's.
    let r = run_file(
        &root().join("experiments/baptista-predictive/mpa.toml"),
        &[],
        RunOptions::default(),
    )
    .unwrap();
    let m = &r.metrics;
    assert!(
        (0.8021 / 1.5..=0.8021 * 1.5).contains(&m.force_error_norm),
        "{m:?}"
    );
    assert!(m.force_error_max <= 0.064 * 1.5, "{m:?}");
    // the scored force is the true one; the controller's own reading is
    // reported beside it, and differs (f_n·cos 0.03 rad along x)
    assert_eq!(m.force_source.name(), "true");
    let measured = m.measured_force_error_norm.unwrap();
    assert!(
        measured.is_finite() && measured != m.force_error_norm,
        "{m:?}"
    );
    // with a real sensor, friction leaks into the reading and the true
    // normal force is tracked worse
    let real = run_file(
        &root().join("experiments/baptista-predictive/mpa.toml"),
        &[("sensor.reports".to_string(), "\"wrench\"".to_string())],
        RunOptions::default(),
    )
    .unwrap();
    assert!(
        real.metrics.force_error_norm > 2.0 * m.force_error_norm,
        "{:?}",
        real.metrics
    );
}

#[test]
fn mpa_exhaustive_solver_gives_the_same_run() {
    // Branch-and-bound finds the discrete optimum each period; with equal
    // costs on ties broken alike, the whole closed loop is the same.
    let path = root().join("experiments/baptista-predictive/mpa.toml");
    let set = |s: &str| {
        vec![
            ("controller.mpa.solver".to_string(), s.to_string()),
            ("run.duration".to_string(), "0.8".to_string()),
        ]
    };
    let a = run_file(&path, &set("\"bnb\""), RunOptions::default()).unwrap();
    let b = run_file(&path, &set("\"exhaustive\""), RunOptions::default()).unwrap();
    assert_eq!(a.metrics.force_error_norm, b.metrics.force_error_norm);
    assert!(a.metrics.extra["bnb_nodes_mean"] < b.metrics.extra["bnb_nodes_mean"]);
}

#[test]
fn rms_figures_do_not_grow_with_the_sample_count() {
    // Issue 16: halving the control period raises the paper's norms by
    // about √2 (twice the samples) with the same tracking; the RMS figures
    // beside them stay put.
    let at = |dt: &str| {
        run_file(
            &icft(),
            &[
                ("run.duration".to_string(), "1.0".to_string()),
                ("run.control_period".to_string(), dt.to_string()),
            ],
            RunOptions::default(),
        )
        .unwrap()
        .metrics
    };
    let (a, b) = (at("0.001"), at("0.0005"));
    assert_eq!((a.window_samples, b.window_samples), (1000, 2000));
    let norm = b.force_error_norm / a.force_error_norm;
    let rms = b.force_error_rms / a.force_error_rms;
    assert!((1.3..1.5).contains(&norm), "norm ratio {norm}");
    assert!((0.95..1.05).contains(&rms), "rms ratio {rms}");
    let expect = a.force_error_norm / (a.window_samples as f64).sqrt();
    assert!((a.force_error_rms - expect).abs() < 1e-12);
}

/// Every key of a TOML table that holds a value (inline tables walked into,
/// arrays of tables taken whole), by its dotted path.
fn leaves(prefix: &str, table: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => leaves(&path, t, out),
            v => out.push((path, v.clone())),
        }
    }
}

#[test]
fn a_set_error_inside_a_changed_value_names_the_flag_in_every_section() {
    // Issue 16: an error inside a value a `--set` changed (an existing key,
    // not a new one) is placed on the flag. Walks every key of three
    // shipped experiments (planar and chain; a task, metrics, safety, a
    // supervisor) and a fault: each set to a value of the wrong type
    // (`true`, or 5 for a boolean) must be refused naming the flag, or
    // accepted. Not walked: `[replay]` and `[hardware]` (they need a log
    // or a device).
    let faults = "\n[[faults]]\nkind = \"spike\"\nstart = 1.0\nvalue = 5.0\n";
    let files = [
        ("experiments/baptista-predictive/icft.toml", faults),
        ("experiments/llama-pa10/pa10_approach.toml", ""),
        ("experiments/llama-pa10/hybrid_fuzzy.toml", ""),
    ];
    let (mut refused, mut accepted, mut wrong) = (
        std::collections::BTreeMap::<String, usize>::new(),
        Vec::new(),
        Vec::new(),
    );
    let mut sections = std::collections::BTreeSet::new();
    for (file, extra) in files {
        let path = root().join(file);
        let text = std::fs::read_to_string(&path).unwrap() + extra;
        let table: toml::Table = text.parse().unwrap();
        load_str(&text, Some(path.clone()), &[])
            .and_then(|l| check(&l))
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        sections.extend(table.keys().cloned());
        let mut keys = Vec::new();
        leaves("", &table, &mut keys);
        for (key, value) in keys {
            let bad = if value.is_bool() { "5" } else { "true" };
            let set = [(key.clone(), bad.to_string())];
            match load_str(&text, Some(path.clone()), &set).and_then(|l| check(&l)) {
                Ok(()) => accepted.push(format!("{file}: {key}={bad}")),
                Err(e) => {
                    let msg = e.to_string();
                    if msg.starts_with(&format!("--set {key}={bad}: ")) {
                        let section = key.split('.').next().unwrap().to_string();
                        *refused.entry(section).or_default() += 1;
                    } else {
                        wrong.push(format!("{file}: --set {key}={bad}: {msg}"));
                    }
                }
            }
        }
    }
    eprintln!("refused, naming the flag, per section: {refused:?}; accepted: {accepted:?}");
    assert!(wrong.is_empty(), "not placed on the flag: {wrong:#?}");
    let unrefused: Vec<_> = sections
        .iter()
        .filter(|s| !refused.contains_key(*s))
        .collect();
    assert!(
        unrefused.is_empty(),
        "sections with no key refused: {unrefused:?}"
    );
}
