//! Sweeps (forcectl_experiment::sweep): every row equals the single run with
//! the same overrides, to the bit, whatever the number of jobs; failures are
//! rows; a map's cells are the single runs at their two values.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use forcectl::experiment::sweep::{
    self, metric_cells, GridAxis, Plan, SampleAxis, Status, Sweep, Verdict,
};
use forcectl::{run_file, RunOptions};

fn icft() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("experiments/baptista-predictive/icft.toml")
}

/// Short runs: the equality is what is tested, not the paper's numbers.
fn short() -> Vec<(String, String)> {
    vec![("run.duration".into(), "0.25".into())]
}

fn single(s: &Sweep, i: usize) -> forcectl::RunResult {
    run_file(
        &icft(),
        &s.overrides(i),
        RunOptions {
            series: false,
            ..Default::default()
        },
    )
    .unwrap()
}

/// The metrics as (name, bits) pairs: equal means equal to the bit.
fn bits(m: &forcectl::experiment::metrics::Metrics) -> Vec<(String, String)> {
    metric_cells(m)
        .into_iter()
        .map(|(k, c)| {
            let t = match c {
                sweep::Cell::Real(x) => format!("{:016x}", x.to_bits()),
                other => other.text(),
            };
            (k, t)
        })
        .collect()
}

#[test]
fn a_grid_sweeps_rows_equal_single_runs_to_the_bit() {
    let plan = Plan::grid(&[
        GridAxis::parse("controller.impedance.stiffness[0]=150:450:2").unwrap(),
        GridAxis::parse("environment.offset=-0.001,0.0005").unwrap(),
    ])
    .unwrap();
    let s = Sweep::from_file(&icft(), short(), plan).unwrap();
    let two = sweep::run(
        &s,
        &sweep::Options {
            jobs: 2,
            ..Default::default()
        },
    );
    let one = sweep::run(
        &s,
        &sweep::Options {
            jobs: 1,
            ..Default::default()
        },
    );
    assert!(!two.interrupted);
    assert_eq!(two.rows.len(), 4);
    for (i, (a, b)) in two.rows.iter().zip(&one.rows).enumerate() {
        assert_eq!(a.index, i);
        assert_eq!(a.status, Status::Done, "{:?}", a.reason);
        let (ma, mb) = (a.metrics.as_ref().unwrap(), b.metrics.as_ref().unwrap());
        let r = single(&s, i);
        assert_eq!(bits(ma), bits(&r.metrics), "run {i}: {:?}", s.overrides(i));
        assert_eq!(bits(ma), bits(mb), "run {i}: 1 job vs 2");
    }
    // the rows differ: the overrides reached the runs
    let all: Vec<_> = two
        .rows
        .iter()
        .map(|r| bits(r.metrics.as_ref().unwrap()))
        .collect();
    for i in 0..4 {
        for j in 0..i {
            assert_ne!(all[i], all[j], "runs {i} and {j}");
        }
    }
    let norms: Vec<f64> = two
        .rows
        .iter()
        .map(|r| r.metrics.as_ref().unwrap().force_error_norm)
        .collect();
    // the table's cells read back as the same numbers
    let t = sweep::table(&s, &two.rows);
    let mut csv = Vec::new();
    t.write_csv(&mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 5);
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(
        &header[..7],
        [
            "run",
            "controller.impedance.stiffness[0]",
            "environment.offset",
            "status",
            "exit_code",
            "reason",
            "wall_s"
        ]
    );
    let col = header
        .iter()
        .position(|h| *h == "force_error_norm")
        .unwrap();
    for (i, l) in lines[1..].iter().enumerate() {
        let cells: Vec<&str> = l.split(',').collect();
        assert_eq!(
            cells[col].parse::<f64>().unwrap().to_bits(),
            norms[i].to_bits()
        );
        assert_eq!(cells[3], "done");
    }
    assert_eq!(&lines[1][..12], "0,150,-0.001");
}

#[test]
fn a_sample_sweeps_rows_equal_single_runs_and_the_seed_fixes_them() {
    let axes = [
        SampleAxis::parse("controller.pd.kd=uniform:300:700").unwrap(),
        SampleAxis::parse("environment.stiffness=loguniform:1e3:1e5").unwrap(),
    ];
    let plan = Plan::sample(&axes, 3, 42).unwrap();
    assert_eq!(plan, Plan::sample(&axes, 3, 42).unwrap());
    let s = Sweep::from_file(&icft(), short(), plan).unwrap();
    let out = sweep::run(&s, &sweep::Options::default());
    assert_eq!(out.rows.len(), 3);
    for r in &out.rows {
        let m = r.metrics.as_ref().unwrap();
        assert_eq!(bits(m), bits(&single(&s, r.index).metrics));
    }
}

#[test]
fn an_invalid_point_is_a_row_with_its_reason() {
    // a negative stiffness is invalid at that point only (runs the supervisor
    // stops are rows too: crates/cli/tests/cli.rs, sweep_writes_a_row_per_run_and_a_map)
    let plan = Plan::grid(&[GridAxis::parse("environment.stiffness=1e3,-5.0").unwrap()]).unwrap();
    let s = Sweep::from_file(&icft(), short(), plan).unwrap();
    let out = sweep::run(
        &s,
        &sweep::Options {
            jobs: 2,
            ..Default::default()
        },
    );
    assert_eq!(out.rows.len(), 2);
    assert_eq!(out.rows[0].status, Status::Done);
    assert_eq!(out.rows[1].status, Status::Invalid);
    let why = out.rows[1].reason.as_deref().unwrap();
    assert!(why.contains("environment.stiffness"), "{why}");
    assert!(s.check(1).is_err() && s.check(0).is_ok());
    let t = sweep::table(&s, &out.rows);
    let st = t.column("status").unwrap();
    assert_eq!(t.rows[1][st], sweep::Cell::Text("invalid".into()));
    assert_eq!(
        t.rows[1][t.column("exit_code").unwrap()],
        sweep::Cell::Int(2)
    );
    assert_eq!(
        t.rows[1][t.column("force_error_norm").unwrap()],
        sweep::Cell::Empty
    );
}

#[test]
fn a_cancelled_sweep_keeps_no_unfinished_row() {
    let plan = Plan::grid(&[GridAxis::parse("controller.pd.kd=300:700:4").unwrap()]).unwrap();
    let s = Sweep::from_file(&icft(), short(), plan).unwrap();
    let cancel = AtomicBool::new(true);
    let out = sweep::run(
        &s,
        &sweep::Options {
            cancel: Some(&cancel),
            ..Default::default()
        },
    );
    assert!(out.interrupted);
    assert!(out.rows.is_empty());
}

#[test]
fn a_maps_cells_are_the_single_runs_at_their_values() {
    let plan = Plan::grid(&[
        GridAxis::parse("environment.stiffness=1e3:1e6:2:log").unwrap(),
        GridAxis::parse("controller.impedance.stiffness[0]=100,2000").unwrap(),
    ])
    .unwrap();
    let s = Sweep::from_file(&icft(), short(), plan).unwrap();
    let out = sweep::run(&s, &sweep::Options::default());
    let m = sweep::map_grid(
        &s.plan,
        "environment.stiffness",
        "controller.impedance.stiffness[0]",
    )
    .unwrap();
    assert_eq!(m.x.values, ["1000.0", "1000000.0"]);
    for (iy, row) in m.cells.iter().enumerate() {
        for (ix, &k) in row.iter().enumerate() {
            let mut o = short();
            o.push(("environment.stiffness".into(), m.x.values[ix].clone()));
            o.push((
                "controller.impedance.stiffness[0]".into(),
                m.y.values[iy].clone(),
            ));
            let r = run_file(
                &icft(),
                &o,
                RunOptions {
                    series: false,
                    ..Default::default()
                },
            )
            .unwrap();
            let cell = &out.rows[k];
            assert_eq!(bits(cell.metrics.as_ref().unwrap()), bits(&r.metrics));
            let single = if r.stopped_by_safety {
                Verdict::Stopped
            } else if r.metrics.contact_lost_s > 0.05 {
                Verdict::ContactLost
            } else {
                Verdict::Stable
            };
            assert_eq!(Verdict::of(cell, 0.05), single);
        }
    }
    let err = sweep::map_grid(&s.plan, "environment.stiffness", "controller.pd.kd").unwrap_err();
    assert!(
        err.to_string()
            .contains("`controller.pd.kd` is not a --grid key"),
        "{err}"
    );
}
