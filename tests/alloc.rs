//! Control steps, chain dynamics and whole control periods allocate nothing.

use forcectl::core::controller::{Controller, TaskReference};
use forcectl::core::presets::seed000;
use nalgebra::Vector2;

use crate::counting::allocations;

#[test]
fn icft_step_allocates_nothing() {
    let icft = seed000::icft().unwrap();
    let mut meas = seed000::measurement_in_contact();
    let mut state = icft.init(&meas);
    let r = TaskReference {
        f_d: 10.0,
        x_d: Vector2::new(0.5, -0.3),
        xd_d: Vector2::new(0.0, -0.1),
    };
    let mut sink = 0.0;
    let before = allocations();
    for k in 0..1000 {
        meas.time = k as f64 * 1e-3;
        meas.wrench.force.x = 5.0 + (k % 7) as f64;
        let out = icft.update(&mut state, &meas, &r);
        sink += out.command.torque().map_or(0.0, |t| t[0]) + out.internals.x_v;
    }
    let after = allocations();
    assert!(sink.is_finite());
    assert_eq!(
        after - before,
        0,
        "ICFT steps allocated {} times",
        after - before
    );
}

#[test]
fn the_counter_counts() {
    let before = allocations();
    let v: Vec<u8> = std::hint::black_box(Vec::with_capacity(16));
    drop(v);
    assert!(allocations() > before);
}

#[test]
fn mpa_step_allocates_nothing() {
    use forcectl::core::law::mpa::MpaReference;
    let mpa = seed000::mpa().unwrap();
    let mut meas = seed000::measurement_in_contact();
    let mut state = mpa.init(&meas);
    let r = MpaReference {
        f_d: [10.0, 10.0],
        x_d: Vector2::new(0.5, -0.3),
        xd_d: Vector2::new(0.0, -0.1),
        transition: false,
    };
    let mut sink = 0.0;
    let before = allocations();
    for k in 0..1000 {
        meas.wrench.force.x = 5.0 + (k % 7) as f64;
        let out = mpa.update(&mut state, &meas, &r);
        sink +=
            out.command.torque().map_or(0.0, |t| t[0]) + out.internals.figures.stats.nodes as f64;
    }
    let after = allocations();
    assert!(sink.is_finite());
    assert_eq!(
        after - before,
        0,
        "MPA steps allocated {} times",
        after - before
    );
}

#[test]
fn chain_dynamics_allocate_nothing() {
    use nalgebra::SVector;
    // the 6-DOF PA10 of seed 003 in a 7-joint capacity
    let chain = forcectl::sim::dh::pa10::<7>().unwrap();
    let mut q = SVector::<f64, 7>::zeros();
    let qd = SVector::<f64, 7>::from_fn(|i, _| 0.1 * i as f64);
    let qdd = SVector::<f64, 7>::from_fn(|i, _| -0.2 * i as f64);
    let mut sink = 0.0;
    let before = allocations();
    for k in 0..200 {
        q[0] = 0.01 * k as f64;
        sink += chain.rnea(&q, &qd, &qdd)[1];
        sink += chain.mass_matrix(&q)[(1, 1)];
        sink += chain.jacobian(&q)[(0, 0)];
        sink += chain.forward_kinematics(&q).pos[2];
        sink += chain.forward_dynamics(&q, &qd, &qdd).map_or(0.0, |a| a[0]);
    }
    let after = allocations();
    assert!(sink.is_finite());
    assert_eq!(
        after - before,
        0,
        "chain algorithms allocated {} times",
        after - before
    );
}
