//! Contact transitions (issue 12): the `[task]` phases. A guarded approach
//! from 2 mm above a slab, a bumpless switch into the force law when the
//! force crosses the threshold, unloading and lift-off, on the PA10 under
//! ICFT and the MPA, on a soft and a stiff material; `/task` logs each switch.

use std::path::PathBuf;

use forcectl::{load_str, run, RunOptions, RunResult};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn text(file: &str) -> String {
    std::fs::read_to_string(root().join("experiments/llama-pa10").join(file)).unwrap()
}

fn run_text(text: &str, sets: &[(&str, &str)], log: Option<PathBuf>) -> RunResult {
    let ov: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let loaded = load_str(
        text,
        Some(root().join("experiments/llama-pa10/x.toml")),
        &ov,
    )
    .unwrap();
    run(
        &loaded,
        RunOptions {
            log,
            ..Default::default()
        },
    )
    .unwrap()
}

fn load_err(text: &str, sets: &[(&str, &str)]) -> String {
    let ov: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    match load_str(
        text,
        Some(root().join("experiments/llama-pa10/x.toml")),
        &ov,
    ) {
        Err(e) => e.to_string(),
        Ok(l) => match forcectl::check(&l) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted"),
        },
    }
}

/// The experiment without its `[task]` tables: the law from the first period.
fn without_task(text: &str) -> String {
    let i = text.find("\n[task.approach]").unwrap();
    let j = text.find("\n[controller]\n").unwrap();
    format!("{}{}", &text[..i], &text[j..])
}

fn extra(r: &RunResult, key: &str) -> f64 {
    *r.metrics
        .extra
        .get(key)
        .unwrap_or_else(|| panic!("no {key} in {:?}", r.metrics.extra))
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("forcectl-tests");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The phases on `/task`, in order.
fn phases(log: &std::path::Path) -> Vec<(f64, String)> {
    let read = forcectl::log::read_log(log).unwrap();
    read.messages["/task"]
        .iter()
        .map(|(_, m)| {
            (
                m["t"].as_f64().unwrap(),
                m["phase"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

/// The force while the law holds 50 N: after the rise, before the unloading.
fn holding(r: &RunResult, contact: f64) -> f64 {
    let (t, f) = (&r.series.columns["t"], &r.series.columns["force"]);
    t.iter()
        .zip(f)
        .filter(|(t, _)| **t >= contact + 0.6 && **t < 3.6)
        .map(|(_, f)| (f - 50.0).abs())
        .fold(0.0, f64::max)
}

#[test]
fn icft_on_the_pa10_lands_from_2_mm_on_polystyrene_and_glass_and_lifts_off() {
    for material in ["polystyrene", "glass"] {
        let log = tmp(&format!("approach_icft_{material}.mcap"));
        let r = run_text(
            &text("pa10_approach.toml"),
            &[("environment.material", material)],
            Some(log.clone()),
        );
        let m = &r.metrics;
        assert_eq!(m.stopped, None, "{material}");
        // 2 mm at 2 mm/s, the tool lagging its target a little
        let at = extra(&r, "contact_at_s");
        assert!((1.0..1.1).contains(&at), "{material}: contact at {at} s");
        assert_eq!(extra(&r, "settled"), 1.0, "{material}");
        let impact = extra(&r, "impact_force_max");
        assert!(impact < 10.0, "{material}: impact {impact} N");
        let worst = holding(&r, at);
        assert!(worst < 1.0, "{material}: off 50 N by {worst} N");
        let p = phases(&log);
        let names: Vec<&str> = p.iter().map(|(_, n)| n.as_str()).collect();
        assert_eq!(
            names,
            ["approach", "contact", "unload", "lift_off"],
            "{material}"
        );
        assert!((p[1].0 - at).abs() < 1e-12);
        assert!((p[2].0 - 3.6).abs() < 1e-9 && (p[3].0 - 3.9).abs() < 1e-9);
        // off the surface at the end
        let f = &r.series.columns["force"];
        assert_eq!(*f.last().unwrap(), 0.0, "{material}");
        let pen = *r.series.columns["penetration"].last().unwrap();
        assert!(pen < -5e-4, "{material}: {pen} m");
    }
}

#[test]
fn without_the_approach_icft_hits_glass_and_is_stopped() {
    let r = run_text(
        &without_task(&text("pa10_approach.toml")),
        &[("environment.material", "glass")],
        None,
    );
    let stopped = r.metrics.stopped.clone().unwrap_or_default();
    assert!(stopped.contains("force rate"), "{stopped}");
}

#[test]
fn the_mpa_on_the_pa10_lands_from_2_mm_where_without_an_approach_it_never_touches_glass() {
    let glass = [
        ("environment.material", "glass"),
        ("controller.mpa.stiffness", "2e6"),
        ("controller.mpa.damping", "2.4e5"),
    ];
    for sets in [&[("environment.material", "polystyrene")][..], &glass[..]] {
        let r = run_text(&text("pa10_approach_mpa.toml"), sets, None);
        assert_eq!(r.metrics.stopped, None, "{sets:?}");
        let at = extra(&r, "contact_at_s");
        assert!((1.0..1.1).contains(&at), "{sets:?}: {at}");
        assert_eq!(extra(&r, "settled"), 1.0);
        let worst = holding(&r, at);
        assert!(worst < 3.0, "{sets:?}: off 50 N by {worst} N");
    }
    // the same MPA started 2 mm above glass without an approach: no contact
    let r = run_text(&without_task(&text("pa10_approach_mpa.toml")), &glass, None);
    assert!(
        r.metrics.contact_lost_s > 3.5,
        "{}",
        r.metrics.contact_lost_s
    );
}

#[test]
fn an_approach_that_finds_no_surface_stops_the_run_with_the_reason() {
    let r = run_text(
        &text("pa10_approach.toml"),
        &[
            ("environment.surface.point", "[0.0, 0.0, 0.2]"),
            ("task.approach.max_distance", "0.004"),
        ],
        None,
    );
    let stopped = r.metrics.stopped.clone().unwrap();
    assert!(
        stopped.contains("approach: no contact within 0.004 m (task.approach.max_distance)"),
        "{stopped}"
    );
    // 4 mm at 2 mm/s, plus the grace of 0.25 s
    assert_eq!(r.metrics.steps, 2251, "{stopped}");
}

#[test]
fn a_position_interface_law_approaches_by_set_points() {
    let text =
        std::fs::read_to_string(root().join("experiments/position-interface/admittance.toml"))
            .unwrap();
    let ov = vec![
        ("task.approach.speed".to_string(), "0.005".to_string()),
        ("run.duration".to_string(), "3.0".to_string()),
        ("metrics.window".to_string(), "[0.0, 3.0]".to_string()),
    ];
    let loaded = load_str(
        &text,
        Some(root().join("experiments/position-interface/x.toml")),
        &ov,
    )
    .unwrap();
    let r = run(&loaded, RunOptions::default()).unwrap();
    assert_eq!(r.metrics.stopped, None);
    assert!(extra(&r, "contact_at_s") < 0.2);
}

#[test]
fn bad_task_tables_are_refused_at_their_keys() {
    let t = text("pa10_approach.toml");
    for (key, value, expect) in [
        ("task.approach.speed", "0.0", "task.approach.speed"),
        ("task.approach.threshold", "-1.0", "task.approach.threshold"),
        (
            "task.approach.max_distance",
            "0.0",
            "task.approach.max_distance",
        ),
        ("task.approach.ramp", "-0.1", "task.approach.ramp"),
        ("task.lift_off.start", "9.0", "task.lift_off.start"),
        ("task.lift_off.unload", "nan", "task.lift_off.unload"),
        ("task.approach.sped", "0.1", "sped"),
    ] {
        let e = load_err(&t, &[(key, value)]);
        assert!(e.contains(expect), "{key} = {value}: {e}");
    }
    // a default lift-off start that does not fit in the run
    let e = load_err(
        &t.replace("start = 3.6          # s of run time\n", ""),
        &[("task.lift_off.distance", "1.0")],
    );
    assert!(e.contains("does not fit in the 4 s run"), "{e}");
}
