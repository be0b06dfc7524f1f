//! [PositionInterface]: the admittance controller and the fuzzy PI on a
//! position-interface robot, an incline of unknown angle and a tracked hand
//! target; the fuzzy PI's rule base against the fuzzy engine's file loader;
//! bad input with its place.

use std::path::PathBuf;

use forcectl::core::law::admittance::PositionTask;
use forcectl::core::law::fuzzy_pi::{FuzzyPi, Variation, TABLE_1};
use forcectl::core::model::Planar2Link;
use forcectl::fuzzy::System;
use forcectl::{check, load_str, run_file, RunOptions};
use nalgebra::Vector2;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn experiment(name: &str) -> PathBuf {
    root()
        .join("experiments/position-interface")
        .join(format!("{name}.toml"))
}

/// Force figures of one run: the overshoot of the contact step (the largest
/// force above 10 N before the target moves, t < 10 s), the largest force
/// while it moves, the band |f − 10| over the metrics window (10-20 s).
struct Figures {
    step_overshoot: f64,
    peak: f64,
    band: f64,
}

fn figures(name: &str) -> Figures {
    let r = run_file(&experiment(name), &[], RunOptions::default()).unwrap();
    // both keep the tool on the surface throughout
    assert!(
        r.metrics.stopped.is_none(),
        "{name}: {:?}",
        r.metrics.stopped
    );
    assert_eq!(r.metrics.contact_lost_s, 0.0, "{name}");
    assert_eq!(r.metrics.steps, 1000, "{name}");
    let t = &r.series.columns["t"];
    let f = &r.series.columns["force"];
    let mut step_overshoot: f64 = 0.0;
    let mut peak: f64 = 0.0;
    for (t, f) in t.iter().zip(f) {
        if *t < 10.0 {
            step_overshoot = step_overshoot.max(f - 10.0);
        } else {
            peak = peak.max(*f);
        }
    }
    Figures {
        step_overshoot,
        peak,
        band: r.metrics.force_error_max,
    }
}

#[test]
fn both_hold_the_force_and_the_fuzzy_pi_overshoots_less() {
    let a = figures("admittance");
    let f = figures("fuzzy_pi");
    let table = format!(
        "admittance: step overshoot {:.3} N, peak {:.3} N, band ±{:.3} N; fuzzy PI: {:.3} N, {:.3} N, ±{:.3} N",
        a.step_overshoot, a.peak, a.band, f.step_overshoot, f.peak, f.band
    );
    // "the fuzzy logic-PI controller produces less overshoot relative to the admittance
    // controller": on the contact step
    assert!(a.step_overshoot > 0.0, "{table}");
    assert!(f.step_overshoot < a.step_overshoot, "{table}");
    // "but a higher error": the band over the window (the measured bands are in the
    // README beside the paper's ±0.75 N and ±1.5 N; they are wider than the paper's)
    assert!(f.band > a.band, "{table}");
}

#[test]
fn the_fuzzy_pi_rule_base_is_the_file_loaders() {
    // tests/fuzzy/position_interface_fuzzy_pi.toml: the same table, with Table 2's
    // gains in the paper's units (N, N/s, mm)
    let mut fis =
        System::from_file(&root().join("tests/fuzzy/position_interface_fuzzy_pi.toml")).unwrap();
    let task = PositionTask::new(
        1,
        Vector2::zeros(),
        0.01,
        1e-3,
        0.02,
        false,
        1.0,
        0.95,
        1e-3,
    )
    .unwrap();
    let law = FuzzyPi::new(
        task,
        0.0167,
        0.3333,
        9e-6,
        Variation::Rate,
        &TABLE_1,
        101,
        Planar2Link::<f64>::puma_560_links_2_3(),
    )
    .unwrap();
    let mut worst: f64 = 0.0;
    for i in 0..41 {
        for j in 0..41 {
            // e over ±70 N, de over ±3.5 N/s: past both universes, to check the clamping
            let e = -70.0 + 140.0 * i as f64 / 40.0;
            let de = -3.5 + 7.0 * j as f64 / 40.0;
            let file_mm = fis.eval(&[e, de]).unwrap();
            let law_m = law.increment(e, de);
            worst = worst.max((file_mm * 1e-3 - law_m).abs());
        }
    }
    assert!(worst < 1e-15, "{worst}");
}

fn err_of(text: &str) -> String {
    load_str(text, Some("e.toml".into()), &[])
        .and_then(|l| check(&l))
        .unwrap_err()
        .to_string()
}

fn text(name: &str) -> String {
    std::fs::read_to_string(experiment(name)).unwrap()
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.starts_with(needle)).unwrap() + 1
}

#[test]
fn a_force_loop_faster_than_the_robot_is_refused() {
    let t = text("admittance").replace("control_period = 0.02\n", "control_period = 0.001\n");
    let line = line_of(&t, "control_period");
    let e = err_of(&t);
    assert!(
        e.starts_with(&format!("e.toml:{line}:18: `run.control_period`")),
        "{e}"
    );
    assert!(
        e.contains("at 1000 Hz, above the robot's position loop (500 Hz"),
        "{e}"
    );
}

#[test]
fn a_fuzzy_pi_table_of_the_wrong_size_is_placed() {
    let t = text("fuzzy_pi").replace(
        "rules = \"table_1\"",
        "rules = [[\"PS\", \"PM\", \"PM\", \"PM\", \"PL\", \"PL\", \"PL\"], [\"Zero\", \"PS\", \"PS\"]]",
    );
    let line = line_of(&t, "rules = ");
    let e = err_of(&t);
    assert!(
        e.starts_with(&format!("e.toml:{line}:9: `controller.rules`")),
        "{e}"
    );
    assert!(e.contains("a rule table of 2 rows"), "{e}");
    let rows: Vec<String> = (0..7)
        .map(|i| {
            if i == 3 {
                "[\"NL\", \"NM\"]".to_string()
            } else {
                "[\"NL\", \"NM\", \"NS\", \"Zero\", \"PS\", \"PM\", \"PL\"]".to_string()
            }
        })
        .collect();
    let t = text("fuzzy_pi").replace(
        "rules = \"table_1\"",
        &format!("rules = [{}]", rows.join(", ")),
    );
    let e = err_of(&t);
    assert!(
        e.contains("`controller.rules[3]`: a row of 2 labels"),
        "{e}"
    );
    let t = text("fuzzy_pi").replace("rules = \"table_1\"", "rules = [[\"PX\"]]");
    let e = err_of(&t);
    assert!(e.contains("a rule table of 1 rows"), "{e}");
}
