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

/// ICFT for `duration` s with `hardware` appended.
fn run_with(
    hardware: &str,
    duration: f64,
    log: Option<PathBuf>,
) -> Result<RunResult, forcectl::Error> {
    let text = format!("{}\n{hardware}\n", icft());
    let ov = [("run.duration".to_string(), duration.to_string())];
    let loaded = load_str(
        &text,
        Some(root().join("experiments/baptista-predictive/hil.toml")),
        &ov,
    )?;
    run(
        &loaded,
        RunOptions {
            log,
            series: false,
            ..Default::default()
        },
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
    // The sensor streams at the control rate on its own clock: the loop
    // reads a sample up to one period old (a Net F/T does the same), and
    // quantised to 1e-6 N. A 1 ms delay in a loop of ~10 Hz force
    // bandwidth moves the force error by ~1 %; measured: 0.7 % on the
    // error norm, < 0.1 % on the others.
    assert_close(&hil.metrics, &sim.metrics, 0.03);
    // paced runs measure themselves
    let e = &hil.metrics.extra;
    assert!(
        e["loop_period_median"] > 0.0009 && e["loop_period_median"] < 0.05,
        "{e:?}"
    );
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
    // 100 Hz frames held for ten 1 ms periods and 0.01 N resolution: the
    // controller sees a staircase; the run completes and stays near the
    // simulation (the force error grows with the hold).
    let sim = run_with("", 1.0, None).unwrap();
    let hil = run_with(
        "[hardware.sensor]\ndevice = \"ft300\"\naddress = \"rehearse\"\n",
        1.0,
        None,
    )
    .unwrap();
    assert!(hil.metrics.stopped.is_none(), "{:?}", hil.metrics.stopped);
    assert!(
        rel(
            hil.metrics.position_error_norm,
            sim.metrics.position_error_norm
        ) < 0.05
    );
    assert!(rel(hil.metrics.force_error_norm, sim.metrics.force_error_norm) < 0.25);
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
        // period (plus the slack of a loop without real-time priority)
        let limit = if kind == "device_fault" { 0.0 } else { 0.05 };
        assert!(
            t >= 0.3 && t <= 0.3 + limit + 0.001 + 0.05,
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
