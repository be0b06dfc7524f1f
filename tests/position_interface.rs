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

/// A recorded target from a CSV file runs as the same rows inline
/// (`samples`), and a bad file is refused at its line.
#[test]
fn a_tracked_target_from_a_csv_file_runs_as_the_same_samples_inline() {
    use forcectl::{load_file, run, RunOptions};
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("forcectl-csv");
    std::fs::create_dir_all(&dir).unwrap();
    let rows: Vec<[f64; 4]> = (0..=40)
        .map(|k| {
            let t = 0.05 * k as f64;
            [t, 0.6002 + 0.01 * t, 0.002 * t, 0.25]
        })
        .collect();
    let mut csv = String::from("# a target recorded at 20 Hz\nt, x, y, z\n");
    for r in &rows {
        csv.push_str(&format!("{:?}, {:?}, {:?}, {:?}\n", r[0], r[1], r[2], r[3]));
    }
    std::fs::write(dir.join("target.csv"), &csv).unwrap();
    let inline: Vec<String> = rows
        .iter()
        .map(|r| format!("[{:?}, {:?}, {:?}, {:?}]", r[0], r[1], r[2], r[3]))
        .collect();
    let base = std::fs::read_to_string(experiment("admittance")).unwrap();
    let line = base
        .lines()
        .find(|l| l.starts_with("position = { kind = \"tracked\""))
        .unwrap();
    let with = |position: &str| {
        let text = base.replace(line, position);
        let file = dir.join("x.toml");
        std::fs::write(&file, text).unwrap();
        let sets = [("run.duration", "2.0"), ("metrics.window", "[0.0, 2.0]")]
            .map(|(k, v)| (k.to_string(), v.to_string()));
        load_file(&file, &sets)
    };
    let a = with(&format!(
        "position = {{ kind = \"tracked\", rate = 20.0, delay = 0.05, samples = [{}] }}",
        inline.join(", ")
    ))
    .unwrap();
    let b =
        with("position = { kind = \"tracked\", rate = 20.0, delay = 0.05, file = \"target.csv\" }")
            .unwrap();
    let (ra, rb) = (
        run(&a, RunOptions::default()).unwrap(),
        run(&b, RunOptions::default()).unwrap(),
    );
    assert_eq!(ra.metrics.stopped, None);
    assert_eq!(ra.metrics.force_error_norm, rb.metrics.force_error_norm);
    assert_eq!(
        ra.metrics.position_error_norm,
        rb.metrics.position_error_norm
    );
    // bad files, each at its line
    for (content, expect) in [
        (
            "t,x,y,z\n0,0.6,0,0.25\n0.05,0.6,abc,0.25\n",
            "target.csv:3: not a number",
        ),
        (
            "0,0.6,0,0.25\n0.05,0.6,0\n",
            "target.csv:2: 3 values, expected 4",
        ),
        (
            "0,0.6,0,0.25\n0,0.6,0,0.25\n",
            "target.csv:2: the time 0 s does not increase",
        ),
        ("0,0.6,0,inf\n", "target.csv:1: inf is not a finite number"),
        ("# nothing\n", "no rows"),
    ] {
        std::fs::write(dir.join("target.csv"), content).unwrap();
        let e = with("position = { kind = \"tracked\", rate = 20.0, file = \"target.csv\" }")
            .and_then(|l| check(&l).map(|_| l))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(expect) && e.contains("reference.position.file"),
            "{e}"
        );
    }
    std::fs::remove_file(dir.join("target.csv")).unwrap();
    let e = with("position = { kind = \"tracked\", rate = 20.0, file = \"target.csv\" }")
        .and_then(|l| check(&l).map(|_| l))
        .unwrap_err()
        .to_string();
    assert!(e.contains("cannot read"), "{e}");
}
