//! Rigid-body dynamics benchmarks: inverse dynamics (RNEA) and the mass
//! matrix (CRBA) of a 6-DOF and a 7-DOF chain at a fixed random-looking
//! state, capacity `N = 7`.
//!
//! 6 DOF: [LlamaPA10]'s PA10 from its D-H table (`forcectl_sim::dh::pa10`).
//! 7 DOF: the Franka Panda's modified D-H kinematics (as Franka publishes
//! them) with assumed link inertias; the cost depends on the joint count
//! and kinds, not on the numbers.
//!
//! `{rnea,crba,fd}_{panda,ur5}`: the Panda (7 arm joints, the fingers'
//! mass merged into the hand) and the UR5 of example-robot-data, loaded
//! from the URDFs in `scripts/pinbench/robots/` (capacity `N` = the joint
//! count), at the state `scripts/pinbench/dump_models.py` gives native
//! Pinocchio: `q_i = 0.8 sin(1.3 i + 0.5)`, `q̇_i = 1.2 cos(0.7 i + 0.2)`,
//! `q̈_i = 0.3 i − 0.5`; forward dynamics at `τ = rnea(q, q̇, q̈)`.
//! `scripts/pinbench/run.sh` times both, interleaved.

use criterion::{criterion_group, criterion_main, Criterion};
use std::f64::consts::FRAC_PI_2 as H;
use std::hint::black_box;

use forcectl::core::chain::Chain;
use forcectl::sim::dh::{self, DhConvention};
use forcectl::sim::urdf;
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

fn robot<const N: usize>(file: &str, base: &str, tip: &str) -> Chain<f64, N> {
    let path = format!(
        "{}/scripts/pinbench/robots/{file}",
        env!("CARGO_MANIFEST_DIR")
    );
    urdf::load_file::<N>(&path, base, tip)
        .unwrap_or_else(|e| panic!("{path}: {e}"))
        .chain
}

/// The state of `scripts/pinbench/dump_models.py`.
fn pin_state<const N: usize>() -> [SVector<f64, N>; 3] {
    [
        SVector::from_fn(|i, _| 0.8 * (1.3 * i as f64 + 0.5).sin()),
        SVector::from_fn(|i, _| 1.2 * (0.7 * i as f64 + 0.2).cos()),
        SVector::from_fn(|i, _| 0.3 * i as f64 - 0.5),
    ]
}

/// With `PINBENCH_MODELS` set (by `scripts/pinbench/run.sh`), checks the
/// chain against Pinocchio's results in `$PINBENCH_MODELS/NAME.model`
/// (`dump_models.py`: the same state, its `tau`, `ddq` at that `tau` and
/// `M`), relative to the largest entry, and stops the benchmark if they differ.
fn check_against_pinocchio<const N: usize>(name: &str, chain: &Chain<f64, N>) {
    let Ok(dir) = std::env::var("PINBENCH_MODELS") else {
        return;
    };
    let path = format!("{dir}/{name}.model");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let row = |key: &str| -> Vec<f64> {
        text.lines()
            .find_map(|l| l.strip_prefix(key).and_then(|r| r.strip_prefix(' ')))
            .unwrap_or_else(|| panic!("{path}: no line `{key}`"))
            .split_whitespace()
            .map(|x| x.parse().unwrap_or_else(|e| panic!("{path}: {key}: {e}")))
            .collect()
    };
    let vector = |key: &str| {
        let r = row(key);
        assert_eq!(
            r.len(),
            N,
            "{path}: `{key}` has {} values, the chain {N} joints",
            r.len()
        );
        SVector::<f64, N>::from_column_slice(&r)
    };
    let rel = |x: &[f64], reference: &[f64]| {
        let scale = reference.iter().fold(0.0f64, |m, r| m.max(r.abs()));
        let err = x
            .iter()
            .zip(reference)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        err / scale
    };
    let [q, qd, qdd] = pin_state::<N>();
    // the state as written: Pinocchio's q is the angle itself for these joints
    for (key, ours) in [("q", q), ("v", qd), ("a", qdd)] {
        assert!(
            rel(ours.as_slice(), vector(key).as_slice()) < 1e-15,
            "{path}: other `{key}`"
        );
    }
    let tau = vector("tau");
    let ddq = chain
        .forward_dynamics(&q, &qd, &tau)
        .expect("M positive definite");
    // M row-major in the file; symmetric
    let errors = [
        (
            "rnea",
            rel(chain.rnea(&q, &qd, &qdd).as_slice(), tau.as_slice()),
        ),
        ("crba", rel(chain.mass_matrix(&q).as_slice(), &row("M"))),
        ("fd", rel(ddq.as_slice(), vector("ddq").as_slice())),
    ];
    eprintln!("{name} against Pinocchio, relative error: {errors:?}");
    for (algo, e) in errors {
        assert!(
            e < 1e-9,
            "{name}: {algo} differs from Pinocchio's by {e:e} (relative)"
        );
    }
}

fn bench_robot<const N: usize>(c: &mut Criterion, name: &str, chain: &Chain<f64, N>) {
    check_against_pinocchio(name, chain);
    let [q, qd, qdd] = pin_state::<N>();
    let tau = chain.rnea(&q, &qd, &qdd);
    let mut g = c.benchmark_group("dynamics");
    g.bench_function(format!("rnea_{name}"), |b| {
        b.iter(|| black_box(chain).rnea(black_box(&q), black_box(&qd), black_box(&qdd)))
    });
    g.bench_function(format!("crba_{name}"), |b| {
        b.iter(|| black_box(chain).mass_matrix(black_box(&q)))
    });
    g.bench_function(format!("fd_{name}"), |b| {
        b.iter(|| black_box(chain).forward_dynamics(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.finish();
}

fn bench_robots(c: &mut Criterion) {
    let panda: Chain<f64, 7> = robot("panda.urdf", "panda_link0", "panda_hand_tcp");
    let ur5: Chain<f64, 6> = robot("ur5_robot.urdf", "world", "tool0");
    bench_robot(c, "panda", &panda);
    bench_robot(c, "ur5", &ur5);
}

criterion_group!(benches, bench, bench_robots);
criterion_main!(benches);
