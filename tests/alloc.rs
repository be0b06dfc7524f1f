//! Control steps, chain dynamics and whole control periods allocate nothing.

use forcectl::core::controller::{Controller, TaskReference};
use forcectl::core::presets::baptista_predictive;
use nalgebra::Vector2;

use crate::counting::allocations;

#[test]
fn icft_step_allocates_nothing() {
    let icft = baptista_predictive::icft().unwrap();
    let mut meas = baptista_predictive::measurement_in_contact();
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
    let mpa = baptista_predictive::mpa().unwrap();
    let mut meas = baptista_predictive::measurement_in_contact();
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
    // the 6-DOF PA10 of [LlamaPA10] in a 7-joint capacity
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

/// A whole control period of an experiment: the plant (the simulator), the
/// fault injector, the supervisor before and after the controller, the
/// controller, the metrics, the series and the log's serialisation of every
/// topic (to a sink that encodes each message as the MCAP log does, then
/// drops it) allocates nothing once the run is under way.
#[test]
fn a_whole_control_period_allocates_nothing() {
    use forcectl::log::NullSink;
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("experiments");
    let cases = [
        "baptista-predictive/icft.toml",
        "baptista-predictive/mpa.toml",
        "robust-adaptive-impedance/force_p_wall.toml",
        "llama-pa10/pa10_polish.toml",
    ];
    for case in cases {
        let loaded = forcectl::load_file(&root.join(case), &[]).unwrap();
        let mut run = forcectl::experiment::build::build(&loaded).unwrap();
        run.attach_log(Box::new(NullSink::with_capacity(1 << 12)))
            .unwrap();
        run.collect_series();
        // under way: in contact, every topic announced, buffers at size
        for _ in 0..700 {
            assert!(run.step().unwrap(), "{case}");
        }
        let before = allocations();
        for _ in 0..1000 {
            assert!(run.step().unwrap(), "{case}");
        }
        let n = allocations() - before;
        assert_eq!(n, 0, "{case}: 1000 control periods allocated {n} times");
        let r = run.finish(false).unwrap();
        assert_eq!(r.metrics.steps, 1700, "{case}");
        assert_eq!(r.series.len(), 1700, "{case}");
    }
}

/// The same periods logged to a real MCAP file in memory: the writer's own
/// buffers grow as the log does. The mcap crate starts a message index per
/// channel for every chunk and grows it by doubling: about
/// channels × log2(messages per chunk) allocations per 256 KiB chunk, some
/// 70 here, one chunk every ~200 periods. A message that allocated would
/// make it at least 7000 in 1000 periods; fewer than one per period is the bound.
#[test]
fn logging_to_mcap_allocates_only_as_its_buffers_grow() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("experiments");
    let loaded = forcectl::load_file(&root.join("baptista-predictive/icft.toml"), &[]).unwrap();
    let mut run = forcectl::experiment::build::build(&loaded).unwrap();
    let writer =
        forcectl::log::LogWriter::new(std::io::Cursor::new(Vec::with_capacity(1 << 22)), 1 << 18)
            .unwrap();
    run.attach_log(Box::new(writer)).unwrap();
    for _ in 0..700 {
        assert!(run.step().unwrap());
    }
    let before = allocations();
    for _ in 0..1000 {
        assert!(run.step().unwrap());
    }
    let n = allocations() - before;
    println!("1000 periods logged to MCAP (7 messages each): {n} allocations");
    assert!(n < 1000, "{n} allocations in 1000 periods");
    run.finish(false).unwrap();
}

#[test]
fn fuzzy_adaptive_step_allocates_nothing() {
    use forcectl::core::law::fuzzy_adaptive::{
        AdaptiveReference, Correction, FuzzyAdaptive, FuzzyCorrector, Scaling, TABLE_1, TABLE_2,
    };
    use forcectl::core::law::icft::ImpedanceLoop;
    use forcectl::core::law::impedance::Impedance;
    use forcectl::core::model::Planar2Link;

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
    let scaling = |out| Scaling {
        e: 0.25,
        de: 1.0,
        out,
    };
    let corrector = FuzzyCorrector::new(
        Correction::Adaptive,
        scaling(0.012),
        scaling(0.05),
        TABLE_1,
        TABLE_2,
        0.0,
    )
    .unwrap();
    let law = FuzzyAdaptive::new(inner, corrector, Planar2Link::puma_560_links_2_3()).unwrap();
    let mut meas = baptista_predictive::measurement_in_contact();
    let mut state = law.init(&meas);
    let r = AdaptiveReference {
        task: TaskReference {
            f_d: 10.0,
            x_d: Vector2::new(0.5, -0.3),
            xd_d: Vector2::zeros(),
        },
        x_e: 0.432,
        k_e: 10000.0,
    };
    let mut sink = 0.0;
    let before = allocations();
    for k in 0..1000 {
        meas.time = k as f64 * 2e-3;
        meas.wrench.force.x = 5.0 + (k % 7) as f64;
        let out = law.update(&mut state, &meas, &r);
        sink += out.command.torque().map_or(0.0, |t| t[0]) + out.internals.d;
    }
    let after = allocations();
    assert!(sink.is_finite());
    assert_eq!(after - before, 0, "fuzzy adaptive steps allocated");
}

#[test]
fn position_interface_steps_allocate_nothing() {
    use forcectl::core::law::admittance::{Admittance, PositionTask};
    use forcectl::core::law::fuzzy_pi::{FuzzyPi, Variation, TABLE_1};
    use forcectl::core::model::Planar2Link;

    let arm = Planar2Link::<f64>::puma_560_links_2_3();
    let task = PositionTask::new(
        0,
        Vector2::new(0.0, 2.0),
        0.01,
        1e-3,
        0.02,
        true,
        1.0,
        0.95,
        1e-3,
    )
    .unwrap();
    let admittance = Admittance::new(task, 9.0, 15.0, 270_000.0, arm).unwrap();
    let fuzzy = FuzzyPi::new(
        task,
        0.0167,
        0.3333,
        9e-6,
        Variation::Difference,
        &TABLE_1,
        101,
        arm,
    )
    .unwrap();
    let mut meas = baptista_predictive::measurement_in_contact();
    let mut a = admittance.init(&meas);
    let mut f = fuzzy.init(&meas);
    let r = TaskReference {
        f_d: 10.0,
        x_d: Vector2::new(0.5, -0.31),
        xd_d: Vector2::zeros(),
    };
    let mut sink = 0.0;
    let before = allocations();
    for k in 0..500 {
        meas.time = k as f64 * 0.02;
        meas.wrench.force.x = 5.0 + (k % 7) as f64;
        let out = admittance.update(&mut a, &meas, &r);
        sink += out.internals.dz;
        let out = fuzzy.update(&mut f, &meas, &r);
        sink += out.internals.dz;
    }
    let after = allocations();
    assert!(sink.is_finite());
    assert_eq!(after - before, 0, "position-interface steps allocated");
}

#[test]
fn a_guarded_move_allocates_nothing() {
    use forcectl::core::law::guarded::{GuardedMove, Interface};
    use forcectl::core::model::Planar2Link;

    let arm = Planar2Link::<f64>::puma_560_links_2_3();
    let mut meas = baptista_predictive::measurement_in_contact();
    let mut sink = 0.0;
    let before = allocations();
    for interface in [Interface::Torque, Interface::Position] {
        let g = GuardedMove::new(0, true, 0.005, 0.01, 10.0, 1.0, interface, 1e-3, arm).unwrap();
        let mut s = g.init(&meas);
        for k in 0..500 {
            meas.time = k as f64 * 1e-3;
            let out = g.update(&mut s, &meas, &1e-3);
            sink += out.internals.travelled;
        }
    }
    let after = allocations();
    assert!(sink.is_finite());
    assert_eq!(after - before, 0, "guarded move allocated");
}

#[test]
fn hybrid_step_allocates_nothing() {
    use forcectl::core::law::hybrid::{ForceGain, Hybrid, HybridGains, KpfSupervisor, Projection};
    use forcectl::core::model::Planar2Link;

    let arm = Planar2Link::<f64>::puma_560_links_2_3();
    for k_pf in [
        ForceGain::Fuzzy(KpfSupervisor::llama_pa10()),
        ForceGain::Fixed(Vector2::repeat(0.15)),
    ] {
        let gains = HybridGains {
            kp: Vector2::new(400.0, 900.0),
            kv: Vector2::new(40.0, 60.0),
            k_pf,
            k_vf: Vector2::repeat(0.1),
            k_if: Vector2::repeat(3.0),
        };
        let law = Hybrid::new(1, gains, true, Projection::Dual, 0.005, 1e-3, arm).unwrap();
        let mut meas = baptista_predictive::measurement_in_contact();
        let mut state = law.init(&meas);
        let r = TaskReference {
            f_d: 10.0,
            x_d: Vector2::new(0.5, -0.3),
            xd_d: Vector2::new(0.01, 0.0),
        };
        let mut sink = 0.0;
        let before = allocations();
        for k in 0..1000 {
            meas.wrench.force.y = 5.0 + (k % 7) as f64;
            let out = law.update(&mut state, &meas, &r);
            sink += out.command.torque().map_or(0.0, |t| t[0]) + out.internals.k_pf[0];
        }
        let after = allocations();
        assert!(sink.is_finite());
        assert_eq!(
            after - before,
            0,
            "hybrid steps allocated {} times",
            after - before
        );
    }
}

/// A whole control period of the [LlamaPA10] hybrid experiment on the PA10
/// (6-DOF chain, 5 ms) allocates nothing once under way.
#[test]
fn a_whole_hybrid_period_allocates_nothing() {
    use forcectl::log::NullSink;
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("experiments");
    for case in [
        "llama-pa10/hybrid_fuzzy.toml",
        "llama-pa10/hybrid_fixed.toml",
    ] {
        let loaded = forcectl::load_file(&root.join(case), &[]).unwrap();
        let mut run = forcectl::experiment::build::build(&loaded).unwrap();
        run.attach_log(Box::new(NullSink::with_capacity(1 << 12)))
            .unwrap();
        run.collect_series();
        for _ in 0..300 {
            assert!(run.step().unwrap(), "{case}");
        }
        let before = allocations();
        for _ in 0..400 {
            assert!(run.step().unwrap(), "{case}");
        }
        let n = allocations() - before;
        assert_eq!(n, 0, "{case}: 400 control periods allocated {n} times");
        run.finish(false).unwrap();
    }
}

#[test]
fn contour_force_steps_allocate_nothing() {
    use forcectl::core::law::adaptive_force::{
        ContourForce, ContourReference, ContourSetup, Estimate, Gains, Mrac, TargetImpedance,
    };
    use forcectl::core::model::Planar2Link;
    let setup = ContourSetup {
        plane: [0, 1],
        initial_normal: [1.0, 0.0],
        travel: 1.0,
        filter_cutoff: 5.0,
        min_force: 2.0,
        estimate: Estimate::Velocity,
        k_p: Vector2::zeros(),
        max_speed: 0.25,
        period: 1.0 / 120.0,
        singular_damping: 1e-3,
    };
    let mrac = |k| Mrac::new(0.075, 0.075, 0.85, 0.85, 5.0, [k, 0.0], 0.0, 0.7, 10.0).unwrap();
    let law = ContourForce::new(
        setup,
        Gains::Adaptive(mrac(0.008)),
        Gains::Adaptive(mrac(3.25)),
        Some(TargetImpedance {
            mass: 10.0,
            damping: 1000.0,
        }),
        Planar2Link::<f64>::puma_560_links_2_3(),
    )
    .unwrap();
    let mut meas = baptista_predictive::measurement_in_contact();
    let mut state = law.init(&meas);
    let r = ContourReference {
        f_d: 25.0,
        speed: 0.045,
        x_d: Vector2::zeros(),
    };
    let mut sink = 0.0;
    let before = allocations();
    for k in 0..1000 {
        meas.wrench.force.x = 20.0 + (k % 7) as f64;
        meas.wrench.force.y = (k % 5) as f64;
        let out = law.update(&mut state, &meas, &r);
        sink += out.internals.theta_f[0] + out.internals.angle;
    }
    let after = allocations();
    assert!(sink.is_finite());
    assert_eq!(
        after - before,
        0,
        "contour force steps allocated {} times",
        after - before
    );
}

#[test]
fn hybrid_impedance_step_allocates_nothing() {
    use forcectl::core::law::hybrid_impedance::HybridImpedance;
    use forcectl::core::law::impedance::Impedance;
    use forcectl::core::model::Planar2Link;
    let imp =
        Impedance::critically_damped(Vector2::new(2.5, 2.5), Vector2::new(0.0, 2500.0)).unwrap();
    let law = HybridImpedance::new(0, imp, 1e-3, Planar2Link::<f64>::puma_560_links_2_3()).unwrap();
    let mut meas = baptista_predictive::measurement_in_contact();
    let r = TaskReference {
        f_d: 10.0,
        x_d: Vector2::new(0.5, -0.3),
        xd_d: Vector2::new(0.0, -0.1),
    };
    let mut sink = 0.0;
    let before = allocations();
    for k in 0..1000 {
        meas.wrench.force.x = 5.0 + (k % 7) as f64;
        let out = law.update(&mut (), &meas, &r);
        sink += out.command.torque().map_or(0.0, |t| t[0]);
    }
    let after = allocations();
    assert!(sink.is_finite());
    assert_eq!(
        after - before,
        0,
        "hybrid impedance steps allocated {} times",
        after - before
    );
}
