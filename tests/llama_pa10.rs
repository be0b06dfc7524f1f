//! [LlamaPA10]: hybrid force/position control in joint space on the PA10,
//! -50 N while tracking a line along x, on sponge, expanded polystyrene,
//! wood and glass. The chapter's finding (sec. 7.6): fixed gains tuned on a
//! soft material go unstable on a hard one; the fuzzy-tuned K_pf holds the
//! force on all four without retuning. Bad input with its place.
//!
//! forcectl reproduces the first half (the sponge-tuned fixed gains fail on
//! polystyrene, wood and glass) and the second only on the soft materials:
//! on wood and glass the fuzzy-gain controller is stopped by the supervisor
//! too (README.md).
//!
//! The bounds are the measured figures (README.md's table) with a margin
//! for floating-point differences between machines only: the simulation is
//! deterministic.

use std::path::PathBuf;

use forcectl::experiment::metrics::Metrics;
use forcectl::{check, load_str, run_file, RunOptions};

fn experiment(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("experiments/llama-pa10")
        .join(format!("{name}.toml"))
}

fn run(name: &str, material: &str) -> Metrics {
    let set = [("environment.material".to_string(), material.to_string())];
    let opts = RunOptions {
        series: false,
        ..RunOptions::default()
    };
    run_file(&experiment(name), &set, opts).unwrap().metrics
}

fn describe(m: &Metrics) -> String {
    format!(
        "rms {:.3} N, max {:.3} N, e_p max {:.2} mm, steps {}, stopped {:?}",
        m.force_error_rms,
        m.force_error_max,
        m.position_error_max * 1e3,
        m.steps,
        m.stopped
    )
}

/// `hybrid_fixed` on the sponge (K_pf = 5, tuned there): measured RMS
/// 0.917 N and max 1.330 N of force error over the window [1.5, 6] s.
const FIXED_SPONGE: (f64, f64) = (0.95, 1.40);

/// `hybrid_fuzzy` on the sponge and on polystyrene: measured RMS 1.210 and
/// 0.758 N, max 2.533 and 1.497 N.
const FUZZY_SOFT: [(&str, f64, f64); 2] = [("sponge", 1.25, 2.60), ("polystyrene", 0.80, 1.55)];

/// Where both tracked the line: measured 4.66-4.68 mm (the tangential
/// friction while sliding), never more.
const POSITION_MAX: f64 = 5e-3;

fn stopped(name: &str, material: &str) -> String {
    let m = run(name, material);
    let d = describe(&m);
    assert!(m.steps < 1200, "{name} on {material}: not stopped: {d}");
    m.stopped
        .unwrap_or_else(|| panic!("{name} on {material}: no reason: {d}"))
}

#[test]
fn fixed_gains_tuned_on_the_sponge_do_not_hold_the_harder_materials() {
    // on the sponge they were tuned for, they hold the force and track the line
    let m = run("hybrid_fixed", "sponge");
    let d = describe(&m);
    assert!(m.stopped.is_none() && m.steps == 1200, "sponge: {d}");
    assert!(m.force_error_rms < FIXED_SPONGE.0, "sponge: {d}");
    assert!(m.force_error_max < FIXED_SPONGE.1, "sponge: {d}");
    assert!(m.position_error_max < POSITION_MAX, "sponge: {d}");
    assert_eq!(m.contact_lost_s, 0.0, "sponge: {d}");
    // [LlamaPA10] sec. 7.6: "the system becomes unstable and very violent
    // vibrations occur". Measured: polystyrene trips the joint-1 torque
    // limit at 0.225 s, wood and glass the 100 N contact-force limit at
    // 0.155 and 0.175 s; the supervisor stops each run (exit 3).
    let r = stopped("hybrid_fixed", "polystyrene");
    assert!(r.contains("torque limit"), "polystyrene: {r}");
    for material in ["wood", "glass"] {
        let r = stopped("hybrid_fixed", material);
        assert!(r.contains("contact force limit"), "{material}: {r}");
    }
}

#[test]
fn fuzzy_gains_hold_the_soft_materials_and_not_wood_and_glass() {
    // the fuzzy-tuned K_pf holds 50 N on sponge and polystyrene with the
    // same gains (where the sponge-tuned fixed gains fail on polystyrene)
    for (material, rms, max) in FUZZY_SOFT {
        let m = run("hybrid_fuzzy", material);
        let d = describe(&m);
        assert!(m.stopped.is_none() && m.steps == 1200, "{material}: {d}");
        assert!(m.force_error_rms < rms, "{material}: {d}");
        assert!(m.force_error_max < max, "{material}: {d}");
        assert!(m.position_error_max < POSITION_MAX, "{material}: {d}");
        assert_eq!(m.contact_lost_s, 0.0, "{material}: {d}");
    }
    // NOT the chapter's result: on wood and glass the tool chatters on the
    // stiff contact (k = 1.4e6, 2e6 N/m: a contact mode near 100 Hz against
    // the 5 ms period) and the impacts grow until the 100 N limit stops the
    // run (measured: 0.410 s on wood, 0.355 s on glass). README.md says more.
    for material in ["wood", "glass"] {
        let r = stopped("hybrid_fuzzy", material);
        assert!(r.contains("contact force limit"), "{material}: {r}");
    }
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
fn bad_gains_are_placed() {
    // the chapter's printed negative width
    let t = text("hybrid_fuzzy").replace("widths = [6.0, 0.5, 3.0]", "widths = [-6.0, 0.5, 3.0]");
    let line = line_of(&t, "widths");
    let e = err_of(&t);
    assert!(
        e.starts_with(&format!("e.toml:{line}:")) && e.contains("controller.supervisor.widths[0]"),
        "{e}"
    );
    assert!(e.contains("-6"), "{e}");
    // fixed gains without K_pf
    let t = text("hybrid_fixed").replace("k_pf = ", "# k_pf = ");
    let e = err_of(&t);
    assert!(
        e.contains("controller.gains") && e.contains("needs controller.k_pf"),
        "{e}"
    );
    // a K_pf with the fuzzy supervisor
    let t = text("hybrid_fuzzy").replace("k_if = 3.0", "k_if = 3.0\nk_pf = 0.2");
    let e = err_of(&t);
    assert!(
        e.contains("controller.k_pf") && e.contains("only with gains"),
        "{e}"
    );
    // a negative gain, at its joint
    let t = text("hybrid_fixed").replace("kv = [100.0, 15.0", "kv = [100.0, -15.0");
    let line = line_of(&t, "kv = ");
    let e = err_of(&t);
    assert!(
        e.starts_with(&format!("e.toml:{line}:")) && e.contains("controller.kv[1]"),
        "{e}"
    );
    // five gains for six joints
    let t = text("hybrid_fuzzy").replace("k_vf = 0.1", "k_vf = [0.1, 0.1, 0.1, 0.1, 0.1]");
    let e = err_of(&t);
    assert!(
        e.contains("controller.k_vf") && e.contains("needs 6 values"),
        "{e}"
    );
    // an unknown gains mode
    let t = text("hybrid_fuzzy").replace("gains = \"fuzzy\"", "gains = \"adaptive\"");
    let e = err_of(&t);
    assert!(e.contains("adaptive") && e.contains("fixed"), "{e}");
}

#[test]
fn the_supervisor_is_the_fuzzy_system_file() {
    // tests/fuzzy/llama_pa10_kpf.toml, through the fuzzy-system schema,
    // gives the law's K̂_pf (eq. 7.27) at every error
    use forcectl::core::law::hybrid::KpfSupervisor;
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fuzzy/llama_pa10_kpf.toml");
    let mut fis = forcectl::fuzzy::System::from_file(&path).unwrap();
    let law = KpfSupervisor::<f64>::llama_pa10();
    for i in 0..=200 {
        let x = i as f64 * 0.05;
        let a = fis.eval(&[x]).unwrap();
        let (b, _) = law.gain(x);
        assert!((a - b).abs() < 1e-12, "|f̃| = {x}: file {a}, law {b}");
    }
    // the chapter's shape: the big gain at small errors, the small one at big errors
    assert!(law.gain(0.0).0 > 0.18 && (law.gain(50.0).0 - 0.1).abs() < 1e-9);
}
