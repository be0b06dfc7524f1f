//! The run loop on plants other than the simulator (a replay of a log), and
//! controllers that command positions (proportional force control through
//! the simulated robot's position interface).

use std::path::PathBuf;

use forcectl::experiment::metrics::ForceSource;
use forcectl::log::read_log;
use forcectl::{load_str, run, run_file, RunOptions};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("forcectl-plants");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn icft() -> PathBuf {
    root().join("experiments/baptista-predictive/icft.toml")
}

fn arrays(v: &serde_json::Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn a_replayed_log_runs_through_the_same_loop_supervisor_log_and_metrics() {
    // record 0.8 s of the paper's ICFT run ...
    let recorded = tmp("recorded.mcap");
    let short = ("run.duration".to_string(), "0.8".to_string());
    let a = run_file(
        &icft(),
        std::slice::from_ref(&short),
        RunOptions {
            log: Some(recorded.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(a.metrics.force_source, ForceSource::True);
    // ... then drive the same controller from its measurements, not the simulator
    let replayed = tmp("replayed.mcap");
    let b = run_file(
        &icft(),
        &[
            short,
            (
                "replay.log".to_string(),
                format!("{:?}", recorded.display().to_string()),
            ),
        ],
        RunOptions {
            log: Some(replayed.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    let (m, n) = (&b.metrics, &a.metrics);
    assert_eq!(m.force_source, ForceSource::Measured);
    assert_eq!(m.steps, 800);
    assert!(m.stopped.is_none(), "{:?}", m.stopped);
    // the force scored is what the sensor measured: in this run the force
    // along x, friction included, which differs from the true normal force
    let measured = &a.series.columns["force_measured"];
    assert_eq!(&b.series.columns["force"], measured);
    let sse: f64 = measured
        .iter()
        .zip(&a.series.columns["force_ref"])
        .map(|(f, r)| (r - f) * (r - f))
        .sum();
    assert_eq!(m.force_sse, sse);
    assert_ne!(m.force_sse, n.force_sse);
    // the position comes from the model's kinematics of the measured joints
    // (the simulator's tool point, to rounding)
    assert!((m.position_error_norm - n.position_error_norm).abs() < 1e-9);
    // the controller saw the same measurements, so it commanded the same torques, to the bit
    let (ra, rb) = (read_log(&recorded).unwrap(), read_log(&replayed).unwrap());
    let (ja, jb) = (
        &ra.messages["/robot/joint_state"],
        &rb.messages["/robot/joint_state"],
    );
    assert_eq!(ja.len(), jb.len());
    for (x, y) in ja.iter().zip(jb) {
        assert_eq!(arrays(&x.1, "effort"), arrays(&y.1, "effort"));
        assert_eq!(x.1["position"], y.1["position"]);
    }
    // no ground truth was logged, the supervisor and the metrics were there
    assert!(rb.messages.get("/sim/contact").is_none_or(|m| m.is_empty()));
    assert!(rb.messages.contains_key("/safety"));
    assert_eq!(rb.messages["/metrics"].len(), 1);
    assert_eq!(rb.metadata["experiment"]["force_source"], "measured");
    // and the report recomputes the replay's metrics from its log, to the bit
    let rep = forcectl::experiment::report::report(&replayed).unwrap();
    assert_eq!(rep.metrics.force_error_norm, m.force_error_norm);
    assert_eq!(rep.metrics.position_error_max, m.position_error_max);
}

#[test]
fn a_replay_that_ends_early_stops_the_run_and_a_replay_refuses_environment_faults() {
    let recorded = tmp("short.mcap");
    run_file(
        &icft(),
        &[("run.duration".into(), "0.1".into())],
        RunOptions {
            log: Some(recorded.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    let log = format!("{:?}", recorded.display().to_string());
    let r = run_file(
        &icft(),
        &[
            ("run.duration".into(), "0.2".into()),
            ("replay.log".into(), log.clone()),
        ],
        RunOptions::default(),
    )
    .unwrap();
    assert!(r.stopped_by_safety);
    let why = r.metrics.stopped.unwrap();
    assert!(
        why.contains("the replayed log ends after 100 samples"),
        "{why}"
    );
    assert_eq!(r.metrics.steps, 100);
    let e = forcectl::load_file(
        &icft(),
        &[
            ("replay.log".into(), log),
            (
                "faults".into(),
                "[{ kind = \"wall_disappears\", start = 0.05 }]".into(),
            ),
        ],
    )
    .and_then(|l| forcectl::check(&l))
    .unwrap_err();
    assert!(e.to_string().contains("faults[0].kind"), "{e}");
    assert!(e.to_string().contains("a replay does not have"), "{e}");
}

/// The planar arm against a linear wall (no damping, no friction) at
/// x = 0.5 m, under proportional force control through its position loop.
fn force_p_wall(k_e: f64, k_pf: f64) -> String {
    format!(
        r#"
[run]
duration = 1.5
control_period = 0.001
substeps = 4

[robot]
model = "planar_2link"
preset = "puma560_links_2_3"
start = [0.5, -0.4]

[robot.position_interface]
bandwidth = 20.0

[environment]
surface = {{ from = [0.5, 0.0], to = [0.5, -1.0], inward = [1.0, 0.0] }}
law = "linear"
stiffness = {k_e}

[reference]
force = {{ kind = "constant", value = 10.0 }}
position = {{ kind = "constant", from = [0.5, -0.4] }}

[controller]
kind = "force_p"
force_gain = {k_pf}
position_gain = 10.0
max_speed = 0.2
"#
    )
}

#[test]
fn proportional_force_control_is_a_first_order_lag_with_no_steady_error() {
    // ḟ = k_e·k_pf·(f_d − f) with an ideal position loop: τ = 1/(k_e·k_pf)
    // = 1/(1000·0.008) = 125 ms. The 20 Hz, critically damped position loop
    // adds a lag of about 2/ω = 16 ms.
    let (k_e, k_pf) = (1000.0, 0.008);
    let loaded = load_str(&force_p_wall(k_e, k_pf), None, &[]).unwrap();
    let r = run(&loaded, RunOptions::default()).unwrap();
    assert!(r.metrics.stopped.is_none(), "{:?}", r.metrics.stopped);
    let (t, f) = (&r.series.columns["t"], &r.series.columns["force"]);
    let tau = 1.0 / (k_e * k_pf);
    let lag = 2.0 / (2.0 * std::f64::consts::PI * 20.0);
    let t63 = t[f
        .iter()
        .position(|&x| x >= 10.0 * (1.0 - (-1.0f64).exp()))
        .unwrap()];
    assert!(
        t63 > tau && t63 < tau + 2.0 * lag,
        "63 % of the step at {t63} s, first order {tau} s + loop lag {lag} s"
    );
    // no steady-state error: the integration of ẋ_c is the free integrator
    let last = *f.last().unwrap();
    assert!((last - 10.0).abs() < 0.01, "{last}");
    // the law commanded positions: the internals are the force_p law's
    assert!(r.series.columns.contains_key("force_error"));
    assert_eq!(
        r.series.columns["tau1"]
            .iter()
            .filter(|x| **x != 0.0)
            .count(),
        0
    );
    // a stiffer wall is faster, as 1/(k_e·k_pf) says
    let stiff = load_str(&force_p_wall(4.0 * k_e, k_pf), None, &[]).unwrap();
    let r2 = run(&stiff, RunOptions::default()).unwrap();
    let f2 = &r2.series.columns["force"];
    let t63_2 = t[f2.iter().position(|&x| x >= 6.3212).unwrap()];
    assert!(t63_2 < 0.5 * t63, "{t63_2} vs {t63}");
    eprintln!(
        "force_p on a 1000 N/m wall: 63 % at {t63} s (first order {tau} s, loop lag ~{lag:.3} s), final {last} N; 4000 N/m: {t63_2} s"
    );
}

#[test]
fn the_force_p_experiment_holds_its_force_while_sliding() {
    let path = root().join("experiments/robust-adaptive-impedance/force_p_wall.toml");
    let r = run_file(&path, &[], RunOptions::default()).unwrap();
    assert!(r.metrics.stopped.is_none(), "{:?}", r.metrics.stopped);
    let (t, f) = (&r.series.columns["t"], &r.series.columns["force"]);
    let worst = t
        .iter()
        .zip(f)
        .filter(|(t, _)| **t >= 1.0)
        .map(|(_, f)| (f - 10.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.5, "force off 10 N by {worst} N while sliding");
    assert!(
        r.metrics.position_error_max < 2e-3,
        "{}",
        r.metrics.position_error_max
    );
}

/// The law stepped on its own (`forcectl::experiment::stepper`, Python's
/// `forcectl.controllers`) gives the run's commands from the run's logged
/// measurements and references, to the bit.
#[test]
fn the_stepped_law_gives_the_runs_commands_to_the_bit() {
    use forcectl::experiment::stepper::{self, StepCommand, StepInput};
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("experiments/baptista-predictive/icft.toml");
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("forcectl-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("stepper_icft.mcap");
    let loaded = forcectl::load_file(&path, &[]).unwrap();
    forcectl::run(
        &loaded,
        forcectl::RunOptions {
            log: Some(log.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    let read = forcectl::log::read_log(&log).unwrap();
    let mut law = stepper::build(&loaded).unwrap();
    assert_eq!((law.dof(), law.period()), (2, 1e-3));
    let floats = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let js = &read.messages["/robot/joint_state"];
    let w = &read.messages["/sensor/wrench"];
    let r = &read.messages["/reference"];
    assert_eq!(js.len(), 3000);
    for k in 0..js.len() {
        let (j, w, r) = (&js[k].1, &w[k].1, &r[k].1);
        let input = StepInput {
            time: j["stamp"].as_f64().unwrap(),
            q: floats(&j["position"]),
            qd: floats(&j["velocity"]),
            force: floats(&w["force"]).try_into().unwrap(),
            torque: floats(&w["torque"]).try_into().unwrap(),
            f_d: r["force"].as_f64().unwrap(),
            x_d: floats(&r["position"]),
            xd_d: floats(&r["velocity"]),
        };
        let StepCommand::Torque(tau) = law.step(&input).unwrap() else {
            panic!("ICFT commands torques")
        };
        assert_eq!(tau, floats(&j["effort"]), "period {k}");
    }
    assert!(law.internals().contains_key("x_v"));
    let e = law
        .step(&StepInput {
            q: vec![0.0],
            ..Default::default()
        })
        .unwrap_err();
    assert!(e.contains("q: expected 2 values"), "{e}");
}
