//! [RobustAdaptiveImpedance] section 7: the fixed-gain P controller and the
//! position-based adaptive force controller following a 2-D contour with
//! corners at 25 N, at 25, 35, 45 and 55 mm/s (`contact_lost_s` and the
//! force error per speed and controller); bad input with its place.

use std::path::PathBuf;

use forcectl::{load_file, run_file, RunOptions, RunResult};

fn experiment(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("experiments/robust-adaptive-impedance")
        .join(format!("{name}.toml"))
}

/// One run at `speed` (m/s): long enough to travel the 0.30 m past corner D
/// and settle for 0.5 s.
fn at_speed(name: &str, speed: f64, more: &[(&str, &str)]) -> RunResult {
    let duration = 1.0 + 0.30 / speed + 1.0;
    let mut sets = vec![
        ("controller.speed".to_string(), speed.to_string()),
        ("run.duration".to_string(), format!("{duration:.3}")),
    ];
    sets.extend(more.iter().map(|(k, v)| (k.to_string(), v.to_string())));
    run_file(&experiment(name), &sets, RunOptions::default()).unwrap()
}

const SPEEDS: [f64; 4] = [0.025, 0.035, 0.045, 0.055];

/// `(contact_lost_s, force_error_rms, force_error_max)` of one run.
type Figures = (f64, f64, f64);

/// The figures per speed.
fn sweep(name: &str, sets: &[(&str, &str)]) -> Vec<Figures> {
    SPEEDS
        .iter()
        .map(|&v| {
            let r = at_speed(name, v, sets);
            assert!(
                r.metrics.stopped.is_none(),
                "{name} at {v}: {:?}",
                r.metrics.stopped
            );
            (
                r.metrics.contact_lost_s,
                r.metrics.force_error_rms,
                r.metrics.force_error_max,
            )
        })
        .collect()
}

fn table(rows: &[(&str, &[Figures])]) -> String {
    let mut s = String::from("speed mm/s | controller | contact_lost_s | e_f rms N | e_f max N\n");
    for (k, v) in SPEEDS.iter().enumerate() {
        for (name, r) in rows {
            s += &format!(
                "{:.0} | {name} | {:.3} | {:.3} | {:.3}\n",
                v * 1000.0,
                r[k].0,
                r[k].1,
                r[k].2
            );
        }
    }
    s
}

#[test]
fn contour_tracking_at_25_to_55_mm_per_s() {
    let fixed = sweep("contour_fixed_p", &[]);
    let adaptive = sweep("contour_adaptive", &[]);
    // the bound estimate adapting 100 times faster (Γ_α of the force direction):
    // what the paper's constants do with a larger P (its Q is not given)
    let fast = sweep(
        "contour_adaptive",
        &[("controller.adaptation.force.gamma_alpha", "7500")],
    );
    let t = table(&[
        ("fixed P", &fixed),
        ("adaptive", &adaptive),
        ("adaptive, Γ_α ×100", &fast),
    ]);
    eprintln!("{t}");
    // Measured, not the paper's finding: on this contour (2.5 N/mm contact,
    // 15 Hz velocity-mode servo, frame from the force direction) neither
    // controller loses contact at any speed; the paper's fixed P loses it
    // at the corners from 45 mm/s.
    for r in fixed.iter().chain(&adaptive).chain(&fast) {
        assert_eq!(r.0, 0.0, "{t}");
    }
    // the force drop at the corners grows with the speed
    for w in fixed.windows(2) {
        assert!(w[1].2 > w[0].2, "{t}");
    }
    // with the paper's constants the adaptive law is within 1 N of fixed P at the
    // corners: its bound estimate hardly moves (α̂ ≈ 0.1-0.3)
    for (a, f) in adaptive.iter().zip(&fixed) {
        assert!((a.2 - f.2).abs() < 1.0, "{t}");
    }
    // adapting faster, the auxiliary signal cuts the corner drop at 45 and 55 mm/s
    for k in 2..4 {
        assert!(fast[k].2 < 0.8 * fixed[k].2, "{t}");
        assert!(fast[k].1 < fixed[k].1, "{t}");
    }
}

#[test]
fn bad_contour_force_keys_are_placed() {
    let path = experiment("contour_adaptive");
    let text = std::fs::read_to_string(&path).unwrap();
    let err = |t: &str| {
        let loaded = forcectl::load_str(t, Some(path.clone()), &[]).unwrap();
        forcectl::check(&loaded).unwrap_err().to_string()
    };
    let a = text.find("[controller.adaptation.force]").unwrap();
    let e = err(&text[..a]);
    assert!(
        e.contains("`controller.adaptation`: is required with `gains = \"adaptive\"`"),
        "{e}"
    );
    let e = err(&text.replace("plane = [\"x\", \"y\"]", "plane = [\"x\", \"q\"]"));
    assert!(e.contains("`controller.plane[1]`: no task axis `q`"), "{e}");
    let e = err(&text.replace("sigma = 850.0", "sigma = -1.0"));
    assert!(e.contains("`controller.adaptation.force.sigma`"), "{e}");
    let e = err(&text.replace("gains = \"adaptive\"", "gains = \"fixed\""));
    assert!(
        e.contains("`controller.adaptation`: is for `gains = \"adaptive\"`"),
        "{e}"
    );
    let e = err(&text.replace("distance = 0.30", "distance = 0.01"));
    assert!(e.contains("`controller.distance`"), "{e}");
    // the loaded file runs as it is
    let loaded = load_file(&path, &[]).unwrap();
    forcectl::check(&loaded).unwrap();
}
