//! A whole ICFT control step allocates nothing.

use forcectl::core::icft::{Icft, IcftReference, IcftState, ImpedanceLoop};
use forcectl::core::impedance::Impedance;
use forcectl::core::model::{Estimated, Planar2Link};
use forcectl::core::plant::Measurement;
use forcectl::core::virtual_trajectory::{Stiffness, VirtualTrajectory};
use nalgebra::Vector2;

use crate::counting::allocations;

#[test]
fn icft_step_allocates_nothing() {
    let arm = Planar2Link::<f64>::puma_560_links_2_3();
    let model = Estimated {
        model: arm,
        inertia_scale: 0.8,
        gravity_scale: 0.8,
        coriolis_scale: 0.0,
    };
    let imp =
        Impedance::critically_damped(Vector2::new(2.5, 2.5), Vector2::new(250.0, 2500.0)).unwrap();
    let icft = Icft {
        inner: ImpedanceLoop::new(
            imp,
            0,
            Vector2::new(5000.0, 5000.0),
            Vector2::new(500.0, 500.0),
            1e-3,
        )
        .unwrap(),
        trajectory: VirtualTrajectory::new(250.0, 0.5, Stiffness::Unknown, 1e-3).unwrap(),
    };
    let mut state = IcftState { x_v: 0.5 };
    let q = arm
        .inverse_kinematics(&Vector2::new(0.505, -0.3), true)
        .unwrap();
    let mut meas = Measurement {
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
    let mut sink = 0.0;
    let before = allocations();
    for k in 0..1000 {
        meas.time = k as f64 * 1e-3;
        meas.force[0] = 5.0 + (k % 7) as f64;
        let out = icft.update(&model, &mut state, &meas, &r);
        sink += out.tau[0];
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
    use forcectl::core::fuzzy::Mf;
    use forcectl::core::mpa::*;
    let arm = Planar2Link::<f64>::puma_560_links_2_3();
    let model = Estimated {
        model: arm,
        inertia_scale: 0.8,
        gravity_scale: 0.8,
        coriolis_scale: 0.0,
    };
    let imp =
        Impedance::critically_damped(Vector2::new(2.5, 2.5), Vector2::new(250.0, 2500.0)).unwrap();
    let inner = ImpedanceLoop::new(
        imp,
        0,
        Vector2::new(5000.0, 5000.0),
        Vector2::new(500.0, 500.0),
        1e-3,
    )
    .unwrap();
    let fm = ForceModel::new(2.5, 50.0, 250.0, 1000.0, 45.0, 0.5, 1e-3, 1)
        .unwrap()
        .with_contact(ModelContact::Bilateral);
    let mpa = ForceMpa::<f64, 2, 3> {
        inner,
        problem: Problem::new(fm, 2, 2, 0.4, 0.7, f64::INFINITY, 0, LowerBound::Interval).unwrap(),
        alternatives: Alternatives::fixed(&[-0.05, 0.0, 0.05]).unwrap(),
        scaling: Some(FuzzyScalingMachine {
            small_error: Mf::trapezoid(-0.05, -0.005, 0.005, 0.05).unwrap(),
            small_change: Mf::trapezoid(-0.01, -0.001, 0.001, 0.01).unwrap(),
        }),
        imc_filter: Some(forcectl::core::filter::LowPass1::new(20.0, 1000.0).unwrap()),
        exhaustive: false,
    };
    let mut state = ForceMpaState::<f64, 2, 3>::new(0.5);
    let q = arm
        .inverse_kinematics(&Vector2::new(0.505, -0.3), true)
        .unwrap();
    let mut meas = Measurement {
        time: 0.0,
        q,
        qd: Vector2::new(0.1, -0.2),
        force: Vector2::new(5.0, 1.0),
    };
    let r = MpaReference {
        f_d: [10.0, 10.0],
        x_d: Vector2::new(0.5, -0.3),
        xd_d: Vector2::new(0.0, -0.1),
        transition: false,
    };
    let mut sink = 0.0;
    let before = allocations();
    for k in 0..1000 {
        meas.force[0] = 5.0 + (k % 7) as f64;
        let out = mpa.update(&model, &mut state, &meas, &r);
        sink += out.tau[0] + state.last.stats.nodes as f64;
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
