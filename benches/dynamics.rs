//! Rigid-body dynamics benchmarks: inverse dynamics (RNEA) and the mass
//! matrix (CRBA) of a 6-DOF and a 7-DOF chain at a fixed random-looking
//! state, capacity `N = 7`.
//!
//! 6 DOF: [LlamaPA10]'s PA10 from its D-H table (`forcectl_sim::dh::pa10`).
//! 7 DOF: the Franka Panda's modified D-H kinematics (as Franka publishes
//! them) with assumed link inertias; the cost depends on the joint count
//! and kinds, not on the numbers.

use criterion::{criterion_group, criterion_main, Criterion};
use std::f64::consts::FRAC_PI_2 as H;
use std::hint::black_box;

use forcectl::core::chain::Chain;
use forcectl::sim::dh::{self, DhConvention};
use nalgebra::SVector;

fn panda_like() -> Chain<f64, 7> {
    let kin = [
        [0.0, 0.0, 0.333],
        [0.0, -H, 0.0],
        [0.0, H, 0.316],
        [0.0825, H, 0.0],
        [-0.0825, -H, 0.384],
        [0.0, H, 0.0],
        [0.088, H, 0.0],
    ];
    let rows: Vec<Vec<f64>> = kin
        .iter()
        .enumerate()
        .map(|(i, k)| {
            let m = 4.0 - 0.4 * i as f64;
            vec![
                k[0], k[1], k[2], 0.0, 0.0, m, 0.01, -0.02, 0.05, 0.03, 0.025, 0.02, 0.001, 0.0,
                0.002,
            ]
        })
        .collect();
    dh::chain_from_rows(&rows, DhConvention::Modified).expect("panda-like chain")
}

fn state() -> [SVector<f64, 7>; 3] {
    [
        SVector::from_fn(|i, _| 0.4 * (1.0 + i as f64).sin()),
        SVector::from_fn(|i, _| 0.9 * (0.7 * i as f64).cos()),
        SVector::from_fn(|i, _| -0.5 + 0.15 * i as f64),
    ]
}

fn bench(c: &mut Criterion) {
    let pa10: Chain<f64, 7> = dh::pa10().expect("pa10");
    let panda = panda_like();
    let [q, qd, qdd] = state();
    let mut q6 = q;
    q6[6] = 0.0;
    let mut g = c.benchmark_group("dynamics");
    g.bench_function("rnea_6dof", |b| {
        b.iter(|| black_box(&pa10).rnea(black_box(&q6), black_box(&qd), black_box(&qdd)))
    });
    g.bench_function("rnea_7dof", |b| {
        b.iter(|| black_box(&panda).rnea(black_box(&q), black_box(&qd), black_box(&qdd)))
    });
    g.bench_function("crba_6dof", |b| {
        b.iter(|| black_box(&pa10).mass_matrix(black_box(&q6)))
    });
    g.bench_function("crba_7dof", |b| {
        b.iter(|| black_box(&panda).mass_matrix(black_box(&q)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
