//! The fault matrix: every controller against every injected fault, and the
//! supervisor's limits end to end.

use std::path::PathBuf;

use forcectl::log::read_log;
use forcectl::{run_file, RunOptions, RunResult};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

const FORCE_LIMIT: f64 = 30.0;

/// The faults, as `--set`-style overrides of `faults` (start at 1.0 s).
fn faults() -> Vec<(&'static str, &'static str)> {
    vec![
        ("none", "[]"),
        (
            "sensor_dropout",
            r#"[{ kind = "sensor_dropout", start = 1.0, duration = 0.05 }]"#,
        ),
        (
            "spike",
            r#"[{ kind = "spike", start = 1.0, duration = 0.001, value = [40.0, 0.0] }]"#,
        ),
        (
            "nan",
            r#"[{ kind = "nan", start = 1.0, duration = 0.003 }]"#,
        ),
        (
            "bias_jump",
            r#"[{ kind = "bias_jump", start = 1.0, value = [-5.0, 0.0] }]"#,
        ),
        (
            "stiffness_jump",
            r#"[{ kind = "stiffness_jump", start = 1.0, factor = 50.0 }]"#,
        ),
        (
            "wall_disappears",
            r#"[{ kind = "wall_disappears", start = 1.0 }]"#,
        ),
        (
            "delay_spike",
            r#"[{ kind = "delay_spike", start = 1.0, duration = 0.1, delay = 0.02 }]"#,
        ),
    ]
}

fn run(controller: &str, faults: &str, log: Option<PathBuf>) -> RunResult {
    let path = root().join(format!("experiments/baptista-predictive/{controller}.toml"));
    let set = vec![
        ("run.duration".to_string(), "1.6".to_string()),
        ("faults".to_string(), faults.to_string()),
        ("safety.force_norm_max".to_string(), FORCE_LIMIT.to_string()),
        ("safety.force_max".to_string(), FORCE_LIMIT.to_string()),
    ];
    run_file(
        &path,
        &set,
        RunOptions {
            log,
            ..Default::default()
        },
    )
    .expect("run")
}

#[test]
fn fault_matrix() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fault-matrix");
    std::fs::create_dir_all(&dir).unwrap();
    let mut table =
        String::from("| controller | fault | outcome | max true force [N] |\n|---|---|---|---|\n");
    for controller in ["icft", "mpa"] {
        for (name, spec) in faults() {
            let log = dir.join(format!("{controller}-{name}.mcap"));
            let r = run(controller, spec, Some(log.clone()));
            let f = &r.series.columns["force"];
            // no NaN reaches the plant's truth
            for key in ["force", "position", "x", "tau1", "tau2"] {
                assert!(
                    r.series.columns[key].iter().all(|v| v.is_finite()),
                    "{controller}/{name}: NaN in {key}"
                );
            }
            let max_f = f.iter().cloned().fold(0.0, f64::max);
            // one control period's worth: the largest step-to-step change of the true force
            let max_step = f
                .windows(2)
                .map(|w| (w[1] - w[0]).abs())
                .fold(0.0, f64::max);
            assert!(
                max_f <= FORCE_LIMIT + max_step,
                "{controller}/{name}: force {max_f} N beyond {FORCE_LIMIT} N + one period ({max_step} N)"
            );
            let outcome = match &r.metrics.stopped {
                Some(reason) => {
                    assert!(r.stopped_by_safety);
                    format!("stopped safely: {reason}")
                }
                None => {
                    assert!(
                        max_f <= FORCE_LIMIT,
                        "{controller}/{name}: rode through at {max_f} N"
                    );
                    "rides through".to_string()
                }
            };
            // the fault-free runs ride through
            if name == "none" {
                assert!(
                    r.metrics.stopped.is_none(),
                    "{controller}: {:?}",
                    r.metrics.stopped
                );
            }
            // the log is complete and carries no non-finite values of the plant
            let back = read_log(&log).unwrap();
            assert!(!back.truncated);
            for topic in ["/robot/joint_state", "/robot/ee_pose", "/sim/contact"] {
                for (_, m) in &back.messages[topic] {
                    // every value but the joint names
                    for (_, v) in m.as_object().unwrap().iter().filter(|(k, _)| *k != "name") {
                        let nums: Vec<&serde_json::Value> = match v {
                            serde_json::Value::Array(a) => a.iter().collect(),
                            other => vec![other],
                        };
                        assert!(
                            nums.iter().all(|n| n.is_number()),
                            "{controller}/{name}: {topic} {m}"
                        );
                    }
                }
            }
            if r.metrics.stopped.is_some() {
                assert_eq!(back.messages["/safety"].len(), 1, "{controller}/{name}");
            }
            table += &format!("| {controller} | {name} | {outcome} | {max_f:.2} |\n");
        }
    }
    println!("{table}");
    std::fs::write(dir.join("matrix.md"), table).unwrap();
}
