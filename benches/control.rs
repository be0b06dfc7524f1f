//! Control-loop benchmarks: one ICFT step, and the whole [BaptistaPredictive] experiment
//! (3 s simulated at 1 kHz with 10 RK4 sub-steps, no log).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use forcectl::core::controller::{Controller, TaskReference};
use forcectl::core::plant::{Measurement, Wrench};
use forcectl::core::presets::baptista_predictive;
use forcectl::{load_file, run, RunOptions};
use nalgebra::{Vector2, Vector3};

fn icft_step(c: &mut Criterion) {
    let icft = baptista_predictive::icft().expect("the paper's ICFT");
    let meas = baptista_predictive::measurement_in_contact();
    let r = TaskReference {
        f_d: 10.0,
        x_d: Vector2::new(0.5, -0.3),
        xd_d: Vector2::new(0.0, -0.1),
    };
    let mut state = icft.init(&meas);
    c.bench_function("icft_step", |b| {
        b.iter(|| icft.update(&mut state, black_box(&meas), black_box(&r)))
    });
}

fn experiment_runs(c: &mut Criterion) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/experiments/baptista-predictive/icft.toml"
    );
    let loaded = load_file(path.as_ref(), &[]).expect("experiment");
    let mut g = c.benchmark_group("experiment");
    g.sample_size(20);
    g.bench_function("planar_icft_3s_nolog", |b| {
        b.iter(|| {
            run(
                &loaded,
                RunOptions {
                    series: false,
                    ..Default::default()
                },
            )
            .expect("run")
        })
    });
    // a 6-joint chain: the PA10 polishing run (3 s, 3000 periods, 12000 RK4 steps)
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/experiments/llama-pa10/pa10_polish.toml"
    );
    let pa10 = load_file(path.as_ref(), &[]).expect("experiment");
    g.bench_function("pa10_polish_3s_nolog", |b| {
        b.iter(|| {
            run(
                &pa10,
                RunOptions {
                    series: false,
                    ..Default::default()
                },
            )
            .expect("run")
        })
    });
    g.finish();
}

/// One supervised control period's checks: the measurement (NaN guard,
/// watchdog, force per axis, norm and rate, workspace, joint position and
/// velocity, contact loss) and the command (NaN, torque), every limit on.
fn supervisor_step(c: &mut Criterion) {
    use forcectl::core::plant::Command;
    use forcectl::core::safety::{Limits, Reaction, Supervisor, SupervisorState};
    let mut l = Limits::<f64, 2>::none();
    l.force = Vector2::new(100.0, 100.0);
    l.force_norm = 100.0;
    l.force_rate = 20000.0;
    l.workspace_min = Vector2::new(0.0, -1.0);
    l.workspace_max = Vector2::new(1.0, 1.0);
    l.joint_min = Vector2::new(-3.0, -3.0);
    l.joint_max = Vector2::new(3.0, 3.0);
    l.joint_velocity = Vector2::new(5.0, 5.0);
    l.torque = Vector2::new(500.0, 500.0);
    l.measurement_timeout = 0.005;
    l.contact_force = 0.2;
    l.contact_loss_time = 0.2;
    let sup = Supervisor::new(
        l,
        Reaction::Retract {
            direction: Vector2::new(-1.0, 0.0),
            distance: 0.02,
            speed: 0.05,
            stiffness: 2000.0,
            damping: 200.0,
        },
        0,
    )
    .expect("supervisor");
    let mut st = SupervisorState::default();
    let mut meas = Measurement {
        time: 0.0,
        q: Vector2::new(-0.9, 1.2),
        qd: Vector2::new(0.1, -0.2),
        wrench: Wrench::from_force(Vector3::new(10.0, 2.0, 0.0)),
    };
    let x = Vector2::new(0.5, -0.3);
    let cmd = Command::Torque(Vector2::new(40.0, 12.0));
    let mut k = 0u64;
    c.bench_function("supervisor_step", |b| {
        b.iter(|| {
            k += 1;
            meas.time = k as f64 * 1e-3;
            meas.wrench.force.x = 10.0 + 0.001 * (k % 7) as f64;
            let f = Vector2::new(meas.wrench.force.x, meas.wrench.force.y);
            let a = sup.check_measurement(&mut st, meas.time, black_box(&meas), &x, &f, true);
            let b2 = sup.check_command(&mut st, meas.time, black_box(&cmd), &x);
            (a, b2)
        })
    });
}

criterion_group!(benches, icft_step, experiment_runs, supervisor_step);
criterion_main!(benches);
