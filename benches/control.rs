//! Control-loop benchmarks: one ICFT step, and the whole seed-000 experiment
//! (3 s simulated at 1 kHz with 10 RK4 sub-steps, no log).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use forcectl::core::icft::{Icft, IcftReference, IcftState, ImpedanceLoop};
use forcectl::core::impedance::Impedance;
use forcectl::core::model::{Estimated, Planar2Link};
use forcectl::core::plant::Measurement;
use forcectl::core::virtual_trajectory::{Stiffness, VirtualTrajectory};
use forcectl::experiment::load_file;
use forcectl::runner::{run, RunOptions};
use nalgebra::Vector2;

fn icft_step(c: &mut Criterion) {
    let arm = Planar2Link::<f64>::puma_560_links_2_3();
    let model = Estimated {
        model: arm,
        inertia_scale: 0.8,
        gravity_scale: 0.8,
        coriolis_scale: 0.0,
    };
    let imp = Impedance::critically_damped(Vector2::new(2.5, 2.5), Vector2::new(250.0, 2500.0))
        .expect("impedance");
    let icft = Icft {
        inner: ImpedanceLoop::new(
            imp,
            0,
            Vector2::new(5000.0, 5000.0),
            Vector2::new(500.0, 500.0),
            1e-3,
        )
        .expect("inner loop"),
        trajectory: VirtualTrajectory::new(250.0, 0.5, Stiffness::Unknown, 1e-3).expect("vt"),
    };
    let q = arm
        .inverse_kinematics(&Vector2::new(0.505, -0.3), true)
        .expect("ik");
    let meas = Measurement {
        time: 0.0,
        q,
        qd: Vector2::new(0.1, -0.2),
        force: Vector2::new(5.0, 1.0),
    };
    let r = IcftReference {
        f_d: 10.0,
        x_d: Vector2::new(0.5, -0.3),
        xd_d: Vector2::new(0.0, -0.1),
    };
    let mut state = IcftState { x_v: 0.5 };
    c.bench_function("icft_step", |b| {
        b.iter(|| icft.update(&model, &mut state, black_box(&meas), black_box(&r)))
    });
}

fn seed000_run(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/experiments/seed000_icft.toml");
    let loaded = load_file(path.as_ref(), &[]).expect("experiment");
    let mut g = c.benchmark_group("experiment");
    g.sample_size(20);
    g.bench_function("seed000_icft_3s_nolog", |b| {
        b.iter(|| run(&loaded, RunOptions::default()).expect("run"))
    });
    g.finish();
}

criterion_group!(benches, icft_step, seed000_run);
criterion_main!(benches);
