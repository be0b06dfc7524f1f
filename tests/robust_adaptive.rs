//! [RobustAdaptiveImpedance] section 7: the fixed-gain P controller and the
//! position-based adaptive force controller following a 2-D contour with
//! corners at 25 N, at 25, 35, 45 and 55 mm/s (`contact_lost_s` and the
//! force error per speed and controller); bad input with its place.

use std::path::PathBuf;

use forcectl::{load_file, run, run_file, RunOptions, RunResult};

fn experiment(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("experiments/robust-adaptive-impedance")
        .join(format!("{name}.toml"))
}

/// One run at `speed` (m/s): long enough to travel the 0.30 m past corner D
/// and settle for 0.5 s.
fn at_speed(name: &str, speed: f64) -> RunResult {
    let duration = 1.0 + 0.30 / speed + 0.5 + 0.5;
    let sets = [
        ("controller.speed".to_string(), speed.to_string()),
        ("run.duration".to_string(), format!("{duration:.3}")),
    ];
    run_file(&experiment(name), &sets, RunOptions::default()).unwrap()
}
