//! `[hardware]`: an experiment whose force sensor is a device behind a real
//! socket or pty (here the device's simulator, `address = "rehearse"`,
//! fed the simulated sensor's reading each period), paced in real time.
//! The metrics of the pure simulation come back within the tolerance of a
//! sensor sampled asynchronously; a silent, corrupt or faulting device
//! stops the run (exit code 3) within its timeout, the log kept; bad
//! device settings are configuration errors naming their key.

use std::path::PathBuf;

use forcectl::experiment::metrics::Metrics;
use forcectl::log::read_log;
use forcectl::{load_str, run, RunOptions, RunResult};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn icft() -> String {
    std::fs::read_to_string(root().join("experiments/baptista-predictive/icft.toml")).unwrap()
}

fn admittance() -> String {
    std::fs::read_to_string(root().join("experiments/position-interface/admittance.toml")).unwrap()
}

/// The experiment `file` (under experiments/) with `hardware` appended, for
/// `duration` s, with the `overrides` besides the duration.
fn run_experiment(
    file: &str,
    hardware: &str,
    duration: f64,
    overrides: &[(String, String)],
    log: Option<PathBuf>,
) -> Result<RunResult, forcectl::Error> {
    let path = root().join("experiments").join(file);
    let text = format!("{}\n{hardware}\n", std::fs::read_to_string(&path).unwrap());
    let mut ov = vec![("run.duration".to_string(), duration.to_string())];
    ov.extend_from_slice(overrides);
    // named beside the experiment, so relative paths resolve as they do for it
    let loaded = load_str(&text, Some(path.with_file_name("hil.toml")), &ov)?;
    run(
        &loaded,
        RunOptions {
            log,
            series: false,
            ..Default::default()
        },
    )
}

/// ICFT for `duration` s with `hardware` appended.
fn run_with(
    hardware: &str,
    duration: f64,
    log: Option<PathBuf>,
) -> Result<RunResult, forcectl::Error> {
    run_experiment(
        "baptista-predictive/icft.toml",
        hardware,
        duration,
        &[],
        log,
    )
}

/// The position-interface admittance experiment for `duration` s (metrics
/// over its last 80 %) with `hardware` appended.
fn run_admittance(
    hardware: &str,
    duration: f64,
    log: Option<PathBuf>,
) -> Result<RunResult, forcectl::Error> {
    let window = (
        "metrics.window".to_string(),
        format!("[{}, {duration}]", 0.2 * duration),
    );
    run_experiment(
        "position-interface/admittance.toml",
        hardware,
        duration,
        &[window],
        log,
    )
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-12)
}

fn assert_close(hil: &Metrics, sim: &Metrics, tol: f64) {
    for (name, a, b) in [
        (
            "force_error_norm",
            hil.force_error_norm,
            sim.force_error_norm,
        ),
        ("force_error_max", hil.force_error_max, sim.force_error_max),
        (
            "position_error_norm",
            hil.position_error_norm,
            sim.position_error_norm,
        ),
        (
            "position_error_max",
            hil.position_error_max,
            sim.position_error_max,
        ),
    ] {
        assert!(
            rel(a, b) <= tol,
            "{name}: {a} (hardware) vs {b} (simulation), tolerance {tol}"
        );
    }
    assert_eq!(hil.contact_lost_s, sim.contact_lost_s);
}

#[test]
fn netft_in_the_loop_gives_the_simulation_metrics() {
    let sim = run_with("", 1.0, None).unwrap();
    let hil = run_with(
        "[hardware.sensor]\ndevice = \"netft\"\naddress = \"rehearse\"\n",
        1.0,
        None,
    )
    .unwrap();
    assert!(hil.metrics.stopped.is_none(), "{:?}", hil.metrics.stopped);
    assert_eq!(hil.metrics.steps, sim.metrics.steps);
    // The rehearsal runs in lock step (each period reads the sample of its
    // own wrench, whatever the machine's load): what differs is the force's
    // rounding to Net F/T counts, 5e-7 N against force errors of ~1 N
    // (measured: 1.4e-7 on the error norm).
    for (name, a, b) in [
        (
            "force_error_norm",
            hil.metrics.force_error_norm,
            sim.metrics.force_error_norm,
        ),
        (
            "position_error_norm",
            hil.metrics.position_error_norm,
            sim.metrics.position_error_norm,
        ),
    ] {
        eprintln!("netft: {name} rel {:e}", rel(a, b));
    }
    assert_close(&hil.metrics, &sim.metrics, 1e-5);
    // paced runs measure themselves
    let e = &hil.metrics.extra;
    // (what the periods were depends on the machine's load: not checked)
    assert!(e["loop_period_median"] > 0.0, "{e:?}");
    assert!(e["loop_period_p99"] >= e["loop_period_median"]);
    assert!(e["loop_period_max"] >= e["loop_period_p99"]);
    assert!(e.contains_key("missed_deadlines"));
    assert!(
        !sim.metrics.extra.contains_key("loop_period_median"),
        "unpaced runs have no loop timing"
    );
}

#[test]
fn ft300_in_the_loop_runs_at_its_own_rate() {
    // 100 Hz frames (in simulated time: the rehearsal is in lock step) held
    // for ten 1 ms periods and 0.01 N resolution: the controller sees a
    // staircase; the run completes and stays near the simulation (the
    // force error grows with the hold), and the same each time, whatever
    // the machine's load.
    let sim = run_with("", 1.0, None).unwrap();
    let hw = "[hardware.sensor]\ndevice = \"ft300\"\naddress = \"rehearse\"\n";
    let hil = run_with(hw, 1.0, None).unwrap();
    assert!(hil.metrics.stopped.is_none(), "{:?}", hil.metrics.stopped);
    let p = rel(
        hil.metrics.position_error_norm,
        sim.metrics.position_error_norm,
    );
    let f = rel(hil.metrics.force_error_norm, sim.metrics.force_error_norm);
    eprintln!("ft300: position_error_norm rel {p:e}, force_error_norm rel {f:e}");
    assert!(p < 0.05, "{p}");
    assert!(f < 0.25, "{f}");
    let again = run_with(hw, 1.0, None).unwrap();
    assert_eq!(again.metrics.force_error_norm, hil.metrics.force_error_norm);
    assert_eq!(
        again.metrics.position_error_max,
        hil.metrics.position_error_max
    );
}

/// The stop time from the reason `plant fault at t = X s: ...`.
fn stop_time(r: &RunResult) -> f64 {
    let s = r
        .metrics
        .stopped
        .as_deref()
        .expect("the run should have stopped");
    s.strip_prefix("plant fault at t = ")
        .and_then(|x| x.split(' ').next())
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("not a plant fault: {s}"))
}

#[test]
fn device_faults_stop_the_run_within_the_timeout_and_keep_the_log() {
    let dir = std::env::temp_dir().join(format!("forcectl-hw-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (kind, what) in [
        ("silent", "no sample for"),
        ("corrupt", "only corrupt data"),
        ("device_fault", "device error"),
    ] {
        let log = dir.join(format!("{kind}.mcap"));
        let hw = format!(
            "[hardware.sensor]\ndevice = \"netft\"\naddress = \"rehearse\"\ntimeout = 0.05\nrehearse_fault = {{ kind = \"{kind}\", at = 0.3 }}\n"
        );
        let r = run_with(&hw, 1.0, Some(log.clone())).unwrap();
        assert!(r.stopped_by_safety, "{kind}: exit code 3");
        let reason = r.metrics.stopped.clone().unwrap();
        assert!(
            reason.contains(what) && reason.contains("hardware.sensor (netft"),
            "{kind}: {reason}"
        );
        let t = stop_time(&r);
        // the fault is noticed after it starts, within the timeout and a
        // period (a rehearsal measures silence in simulated time: no slack
        // for the machine's load)
        let limit = if kind == "device_fault" { 0.0 } else { 0.05 };
        assert!(
            t >= 0.3 && t <= 0.3 + limit + 0.001 + 1e-9,
            "{kind}: stopped at {t}"
        );
        // the log holds every period up to the stop
        let l = read_log(&log).unwrap();
        let n = l.messages["/sensor/wrench"].len();
        assert!(
            (n as f64 - t / 0.001).abs() <= 2.0,
            "{kind}: {n} samples logged, stopped at {t}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn config_error(hardware: &str) -> String {
    match run_with(hardware, 0.1, None) {
        Err(e) => {
            assert_eq!(e.exit_code(), 2, "{e}");
            e.to_string()
        }
        Ok(r) => panic!("ran: {:?}", r.metrics.stopped),
    }
}

#[test]
fn bad_hardware_settings_are_configuration_errors_naming_the_key() {
    let e = config_error("[hardware.sensor]\ndevice = \"gamma\"\naddress = \"rehearse\"\n");
    assert!(
        e.contains("hil.toml:") && e.contains("unknown device `gamma`: one of netft, ft300"),
        "{e}"
    );
    let e = config_error(
        "[hardware.sensor]\ndevice = \"ft300\"\naddress = \"/dev/forcectl-no-such-port\"\n",
    );
    assert!(e.contains("ft300 /dev/forcectl-no-such-port:"), "{e}");
    // a UDP port nobody listens on: no record comes
    let port = std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let e = config_error(&format!(
        "[hardware.sensor]\ndevice = \"netft\"\naddress = \"127.0.0.1:{port}\"\ncounts_per_force = 1e6\ncounts_per_torque = 1e6\n"
    ));
    assert!(
        e.contains(&format!("netft 127.0.0.1:{port}: does not answer")),
        "{e}"
    );
    // no counts per unit and no web server to read them from
    let e = config_error(&format!("[hardware.sensor]\ndevice = \"netft\"\naddress = \"127.0.0.1:{port}\"\nhttp_port = {port}\n"));
    assert!(
        e.contains("netftapi2.xml") && e.contains("counts_per_force"),
        "{e}"
    );
    let e = config_error(
        "[hardware.sensor]\ndevice = \"netft\"\naddress = \"rehearse\"\ncounts_per_force = 1e6\n",
    );
    assert!(e.contains("counts_per_torque"), "{e}");
    let e = config_error("[hardware.sensor]\ndevice = \"netft\"\naddress = \"rehearse\"\nrehearse_fault = { kind = \"meteor\", at = 0.1 }\n");
    assert!(e.contains("unknown fault `meteor`"), "{e}");
    let e =
        config_error("[hardware.sensor]\ndevice = \"netft\"\naddress = \"rehearse\"\ncolour = 1\n");
    assert!(e.contains("colour"), "{e}");
}

const SENSOR: &str = "[hardware.sensor]\ndevice = \"netft\"\naddress = \"rehearse\"\n";

#[test]
fn robot_and_sensor_in_the_loop_give_the_simulation_metrics() {
    // Both rehearsals run in lock step with the simulation (each period's
    // state and set-point cross the protocol once, whatever the machine's
    // load), so what differs from the pure simulation is only what the
    // protocols cannot carry exactly: the force in Net F/T counts
    // (1e-6 N) and, for CiA 402, the joint positions and velocities in
    // increments (0x6064, 0x606C; the metrics are the same to every digit
    // with velocities as differences of positions: the admittance law and
    // the metrics read positions).
    let sim = run_admittance("", 1.0, None).unwrap();
    for (robot, force_tol, position_tol) in [
        // RTDE carries doubles: only the force's 5e-7 N rounding, against
        // force errors of 1 to 5 N (measured: 3e-8)
        ("device = \"ur\"", 1e-6, 1e-6),
        // 1e7 increments/rad (a 26-bit encoder): half an increment, 5e-8
        // rad, on each of 6 joints of a ~1 m arm moves the tool by up to
        // ~1e-7 m, ~0.03 N on the 270 N/mm contact, against a largest force
        // error of 5 N (measured: 1.7e-3 on force_error_max, 1e-4 on the
        // position errors). A 20-bit encoder's increment is ~1 N here: the
        // paper's stiff contact needs a fine encoder.
        (
            "device = \"cia402\"\nincrements_per_unit = 1e7\nnodes = [1, 2, 3, 4, 5, 6]",
            1e-2,
            1e-3,
        ),
    ] {
        let hil = run_admittance(
            &format!("{SENSOR}[hardware.robot]\n{robot}\naddress = \"rehearse\"\n"),
            1.0,
            None,
        )
        .unwrap();
        assert!(
            hil.metrics.stopped.is_none(),
            "{robot}: {:?}",
            hil.metrics.stopped
        );
        assert_eq!(hil.metrics.steps, sim.metrics.steps);
        for (name, a, b) in [
            (
                "force_error_norm",
                hil.metrics.force_error_norm,
                sim.metrics.force_error_norm,
            ),
            (
                "force_error_max",
                hil.metrics.force_error_max,
                sim.metrics.force_error_max,
            ),
            (
                "position_error_norm",
                hil.metrics.position_error_norm,
                sim.metrics.position_error_norm,
            ),
        ] {
            eprintln!("{robot}: {name} rel {:e}", rel(a, b));
        }
        for (name, a, b, tol) in [
            (
                "force_error_norm",
                hil.metrics.force_error_norm,
                sim.metrics.force_error_norm,
                force_tol,
            ),
            (
                "force_error_max",
                hil.metrics.force_error_max,
                sim.metrics.force_error_max,
                force_tol,
            ),
            (
                "position_error_norm",
                hil.metrics.position_error_norm,
                sim.metrics.position_error_norm,
                position_tol,
            ),
            (
                "position_error_max",
                hil.metrics.position_error_max,
                sim.metrics.position_error_max,
                position_tol,
            ),
        ] {
            assert!(
                rel(a, b) <= tol,
                "{robot}: {name} {a} (hardware) vs {b} (simulation), tolerance {tol}"
            );
        }
        assert_eq!(hil.metrics.contact_lost_s, sim.metrics.contact_lost_s);
        assert!(hil.metrics.extra.contains_key("loop_period_median"));
    }
}

#[test]
fn robot_faults_stop_the_run_within_a_period_and_the_timeout() {
    let dir = std::env::temp_dir().join(format!("forcectl-hw-robot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (robot, kind, what) in [
        // the controller closes its RTDE socket
        ("ur", "close", "hardware.robot (ur"),
        // a drive reports a fault (EMCY, fault state)
        ("cia402", "device_fault", "hardware.robot (cia402"),
    ] {
        let log = dir.join(format!("{robot}.mcap"));
        let hw = format!(
            "{SENSOR}[hardware.robot]\ndevice = \"{robot}\"\naddress = \"rehearse\"\ntimeout = 0.05\nrehearse_fault = {{ kind = \"{kind}\", at = 0.3 }}\n"
        );
        let r = run_admittance(&hw, 1.0, Some(log.clone())).unwrap();
        assert!(r.stopped_by_safety, "{robot}: exit code 3");
        let reason = r.metrics.stopped.clone().unwrap();
        assert!(reason.contains(what), "{robot}: {reason}");
        let t = stop_time(&r);
        // noticed in the period the fault starts in (0.3 s, 20 ms periods)
        assert!(
            (0.3..=0.3 + 0.02 + 1e-9).contains(&t),
            "{robot}: stopped at {t}: {reason}"
        );
        let l = read_log(&log).unwrap();
        let n = l.messages["/sensor/wrench"].len();
        assert!(
            (n as f64 - t / 0.02).abs() <= 1.0,
            "{robot}: {n} samples logged, stopped at {t}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_robot_settings_are_configuration_errors_naming_the_key() {
    let bad = |hw: &str| match run_admittance(hw, 0.2, None) {
        Err(e) => {
            assert_eq!(e.exit_code(), 2, "{e}");
            e.to_string()
        }
        Ok(r) => panic!("ran: {:?}", r.metrics.stopped),
    };
    let e = bad("[hardware.robot]\ndevice = \"kuka\"\naddress = \"rehearse\"\n");
    assert!(
        e.contains("hil.toml:") && e.contains("unknown device `kuka`: one of ur, cia402"),
        "{e}"
    );
    let e = bad("[hardware.robot]\ndevice = \"ur\"\naddress = \"192.0.2.1\"\n");
    assert!(
        e.contains("`hardware.robot.address`") && e.contains("needs a real force sensor"),
        "{e}"
    );
    let e = bad("[hardware.robot]\ndevice = \"cia402\"\naddress = \"rehearse\"\nnodes = [1, 2]\n");
    assert!(
        e.contains("`hardware.robot.nodes`") && e.contains("2 node ids for a robot of 6 joints"),
        "{e}"
    );
    let e = bad("[hardware.robot]\ndevice = \"cia402\"\naddress = \"rehearse\"\nbitrate = 12345\n");
    assert!(e.contains("`hardware.robot.bitrate`"), "{e}");
    let e = bad("[hardware.robot]\ndevice = \"ur\"\naddress = \"rehearse\"\nnodes = [1]\n");
    assert!(e.contains("`hardware.robot.nodes`: cia402 only"), "{e}");
    let e = bad("[hardware.robot]\ndevice = \"ur\"\naddress = \"rehearse\"\nrehearse_fault = { kind = \"meteor\", at = 0.1 }\n");
    assert!(
        e.contains("one of silent, corrupt, device_fault, close"),
        "{e}"
    );
    // a real sensor that does not answer and drives on ports that do not exist:
    // the robot is opened first
    let port = std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let ports: Vec<String> = (0..6)
        .map(|j| format!("\"/dev/forcectl-no-such-port{j}\""))
        .collect();
    let ports = ports.join(", ");
    let e = bad(&format!("[hardware.sensor]\ndevice = \"netft\"\naddress = \"127.0.0.1:{port}\"\ncounts_per_force = 1e6\ncounts_per_torque = 1e6\n[hardware.robot]\ndevice = \"cia402\"\naddress = [{ports}]\n"));
    assert!(
        e.contains("cia402 node 1 on /dev/forcectl-no-such-port0:"),
        "{e}"
    );
    // a UR controller that does not answer (nothing listens on the port)
    let tcp = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let tcp_port = tcp.local_addr().unwrap().port();
    drop(tcp);
    let e = bad(&format!("[hardware.sensor]\ndevice = \"netft\"\naddress = \"127.0.0.1:{port}\"\ncounts_per_force = 1e6\ncounts_per_torque = 1e6\n[hardware.robot]\ndevice = \"ur\"\naddress = \"127.0.0.1:{tcp_port}\"\nscript = false\n"));
    assert!(
        e.contains(&format!("ur 127.0.0.1:{tcp_port}: does not answer")),
        "{e}"
    );
    // run.priority: a SCHED_FIFO priority, 1..99
    let ov = [("run.priority".to_string(), "0".to_string())];
    let e = match load_str(
        &admittance(),
        Some(root().join("experiments/position-interface/hil.toml")),
        &ov,
    )
    .map(|l| run(&l, RunOptions::default()))
    {
        Err(e) => e.to_string(),
        Ok(Err(e)) => e.to_string(),
        Ok(Ok(_)) => panic!("priority 0 ran"),
    };
    assert!(
        e.contains("`run.priority`: 0: a SCHED_FIFO priority is 1..99"),
        "{e}"
    );
    // a torque-interface controller cannot drive a position-interface robot
    let text = format!(
        "{}\n[hardware.robot]\ndevice = \"ur\"\naddress = \"rehearse\"\n",
        icft()
    );
    let loaded = load_str(
        &text,
        Some(root().join("experiments/baptista-predictive/hil.toml")),
        &[],
    );
    let e = match loaded.map(|l| run(&l, RunOptions::default())) {
        Err(e) => e.to_string(),
        Ok(Err(e)) => e.to_string(),
        Ok(Ok(_)) => panic!("a torque controller ran a UR"),
    };
    assert!(
        e.contains("`hardware.robot`") && e.contains("commands torques"),
        "{e}"
    );
}

/// A 1.5 kg tool, its centre of mass 8 cm out along the sensor's x axis
/// (along link 2 of the planar arm) and 2 cm along z.
const TOOL: &str = "{ mass = 1.5, com = [0.08, 0.0, 0.02] }";

#[test]
fn a_tool_on_the_sensor_is_compensated_from_the_joint_angles() {
    // The rehearsed Net F/T reports in its own frame, which turns with the
    // arm's last link, and carries a tool whose weight it reports too, as
    // a real sensor on a flange does. With the tool configured, the plant
    // turns the reading into the base frame through the forward kinematics
    // at the measured joint angles, removes the tool's weight there, and
    // tares without it: the pure simulation's metrics within the Net F/T
    // rounding, as without a tool (1e-5).
    let sim = run_with("", 1.0, None).unwrap();
    let compensated =
        run_with(&format!("{SENSOR}tare = true\ntool = {TOOL}\n"), 1.0, None).unwrap();
    assert!(
        compensated.metrics.stopped.is_none(),
        "{:?}",
        compensated.metrics.stopped
    );
    for (name, a, b) in [
        (
            "force_error_norm",
            compensated.metrics.force_error_norm,
            sim.metrics.force_error_norm,
        ),
        (
            "position_error_norm",
            compensated.metrics.position_error_norm,
            sim.metrics.position_error_norm,
        ),
    ] {
        eprintln!("tool compensated: {name} rel {:e}", rel(a, b));
    }
    assert_close(&compensated.metrics, &sim.metrics, 1e-5);
    // The same tool, not configured: the tare takes its weight at the start
    // as an offset, and as the arm slides down the wall the last link turns
    // and the weight turns with it in the sensor's frame: a phantom force
    // the controller acts on.
    let phantom = run_with(
        &format!("{SENSOR}tare = true\nrehearse_tool = {TOOL}\n"),
        1.0,
        None,
    )
    .unwrap();
    let f = rel(
        phantom.metrics.force_error_norm,
        sim.metrics.force_error_norm,
    );
    let p = rel(
        phantom.metrics.position_error_norm,
        sim.metrics.position_error_norm,
    );
    eprintln!("tool not compensated: force_error_norm rel {f:e}, position_error_norm rel {p:e}");
    assert!(
        f > 0.05,
        "the phantom force should show: force_error_norm rel {f}"
    );
}

#[test]
fn a_calibrated_sensor_with_a_tool_on_a_six_joint_arm() {
    // The rehearsed sensor reports gauge values (the inverse of the
    // calibration below), mounted turned 90° about its z axis on the
    // flange of the six-joint arm, a tool off its axis: calibration, mount,
    // frame and tool gravity in 3-D give the simulation's metrics.
    let sim = run_admittance("", 1.0, None).unwrap();
    let rows: Vec<String> = (0..6)
        .map(|i| {
            let row: Vec<String> = (0..6)
                .map(|j| {
                    let v = if i == j {
                        10.0 + i as f64
                    } else {
                        0.3 * (i as f64 - j as f64)
                    };
                    format!("{v}")
                })
                .collect();
            format!("[{}]", row.join(", "))
        })
        .collect();
    let hw = format!(
        "{SENSOR}tare = true\ntool = {{ mass = 0.8, com = [0.01, -0.02, 0.06] }}\nmount = [0.0, 0.0, 1.5707963267948966]\ncalibration = {{ matrix = [{}], offset = [0.5, -0.2, 1.0, 0.01, 0.0, -0.02] }}\n",
        rows.join(", ")
    );
    let hil = run_admittance(&hw, 1.0, None).unwrap();
    assert!(hil.metrics.stopped.is_none(), "{:?}", hil.metrics.stopped);
    for (name, a, b) in [
        (
            "force_error_norm",
            hil.metrics.force_error_norm,
            sim.metrics.force_error_norm,
        ),
        (
            "position_error_norm",
            hil.metrics.position_error_norm,
            sim.metrics.position_error_norm,
        ),
    ] {
        eprintln!("calibrated, tool, 6 joints: {name} rel {:e}", rel(a, b));
    }
    assert_close(&hil.metrics, &sim.metrics, 1e-5);
}

#[test]
fn bad_calibration_and_tool_settings_name_their_key() {
    let e = config_error(&format!(
        "{SENSOR}calibration = {{ matrix = [[1, 0, 0, 0, 0, 0]] }}\n"
    ));
    assert!(
        e.contains("`hardware.sensor.calibration.matrix`: needs 6 rows of 6 values, got 1 rows"),
        "{e}"
    );
    let row = "[1, 0, 0, 0, 0, 0]";
    let e = config_error(&format!(
        "{SENSOR}calibration = {{ matrix = [{row}, {row}, {row}, {row}, {row}, [1, 0, 0]] }}\n"
    ));
    assert!(
        e.contains("`hardware.sensor.calibration.matrix[5]`: needs 6 values"),
        "{e}"
    );
    let e = config_error(&format!(
        "{SENSOR}calibration = {{ matrix = [{row}, {row}, {row}, {row}, {row}, [1, 0, 0, 0, nan, 0]] }}\n"
    ));
    assert!(
        e.contains("`hardware.sensor.calibration.matrix[5][4]`: must be a finite number"),
        "{e}"
    );
    let e = config_error(&format!(
        "{SENSOR}calibration = {{ matrix = [{row}, {row}, {row}, {row}, {row}, {row}] }}\n"
    ));
    assert!(
        e.contains("`hardware.sensor.calibration.matrix`") && e.contains("not invertible"),
        "{e}"
    );
    let e = config_error(&format!(
        "{SENSOR}calibration = {{ matrix = [{row}, {row}, {row}, {row}, {row}, {row}], offset = [1, 2] }}\n"
    ));
    assert!(
        e.contains("`hardware.sensor.calibration.offset`: needs 6 values"),
        "{e}"
    );
    let e = config_error(&format!("{SENSOR}tool = {{ mass = -1.0 }}\n"));
    assert!(
        e.contains("`hardware.sensor.tool.mass`: must not be negative, got -1"),
        "{e}"
    );
    let e = config_error(&format!(
        "{SENSOR}tool = {{ mass = 1.0, com = [0, inf, 0] }}\n"
    ));
    assert!(
        e.contains("`hardware.sensor.tool.com[1]`: must be a finite number"),
        "{e}"
    );
    let e = config_error(&format!("{SENSOR}tool = {{ mass = 1.0, com = [0, 0] }}\n"));
    assert!(
        e.contains("`hardware.sensor.tool.com`: needs 3 values"),
        "{e}"
    );
    let e = config_error(&format!("{SENSOR}mount = [0, 0]\n"));
    assert!(e.contains("`hardware.sensor.mount`: needs 3 values"), "{e}");
    let e = config_error(&format!("{SENSOR}gravity = [0, nan, 0]\n"));
    assert!(e.contains("`hardware.sensor.gravity[1]`"), "{e}");
    let e = config_error(&format!("{SENSOR}frame = \"tool\"\n"));
    assert!(
        e.contains("`hardware.sensor.frame`: unknown frame `tool`: one of sensor, base"),
        "{e}"
    );
    let e = config_error("[hardware.sensor]\ndevice = \"ft300\"\naddress = \"/dev/forcectl-no-such-port\"\nrehearse_tool = { mass = 1.0 }\n");
    assert!(
        e.contains("`hardware.sensor.rehearse_tool`: only for address = \"rehearse\""),
        "{e}"
    );
}

#[test]
fn a_socketcan_interface_that_does_not_exist_is_named() {
    let bad = |hw: &str| match run_admittance(hw, 0.2, None) {
        Err(e) => {
            assert_eq!(e.exit_code(), 2, "{e}");
            e.to_string()
        }
        Ok(r) => panic!("ran: {:?}", r.metrics.stopped),
    };
    // a real sensor is needed for a real robot: one that does not answer
    // would be opened after the robot, which fails first
    let port = std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let sensor = format!("[hardware.sensor]\ndevice = \"netft\"\naddress = \"127.0.0.1:{port}\"\ncounts_per_force = 1e6\ncounts_per_torque = 1e6\n");
    let ifaces: Vec<String> = (0..6).map(|j| format!("\"socketcan:fcnone{j}\"")).collect();
    let e = bad(&format!(
        "{sensor}[hardware.robot]\ndevice = \"cia402\"\naddress = [{}]\n",
        ifaces.join(", ")
    ));
    assert!(
        e.contains("`hardware.robot.address`")
            && e.contains("cia402 node 1 on socketcan:fcnone0: socketcan `fcnone0`:"),
        "{e}"
    );
    // one bus per drive
    let same = ["\"socketcan:can0\""; 6].join(", ");
    let e = bad(&format!(
        "{sensor}[hardware.robot]\ndevice = \"cia402\"\naddress = [{same}]\n"
    ));
    assert!(
        e.contains("named for joints 0 and 1: one bus per drive"),
        "{e}"
    );
    // the kernel sets a SocketCAN interface's bit rate
    let e = bad(&format!(
        "{sensor}[hardware.robot]\ndevice = \"cia402\"\naddress = [{}]\nbitrate = 500000\n",
        ifaces.join(", ")
    ));
    assert!(e.contains("`hardware.robot.bitrate`: slcan only"), "{e}");
}
