use std::net::SocketAddr;
use std::time::Duration;

use forcectl_drivers::device::canopen::{Cia402, DriveConfig, Slcan};
use forcectl_drivers::device::ft300::Ft300;
use forcectl_drivers::device::netft::{fetch_scale, NetFt};
use forcectl_drivers::device::rtde::Rtde;
use forcectl_drivers::io::serial;
use forcectl_drivers::proto::cia402::State;
use forcectl_drivers::proto::netft::Scale;
use forcectl_drivers::proto::slcan::Bitrate;
use forcectl_drivers::sim::{self, Fault, WrenchCell};
use forcectl_drivers::ErrorKind;

const T: Duration = Duration::from_millis(500);
const W: [f64; 6] = [1.5, -2.0, 10.25, 0.1, -0.2, 0.03];

fn close(a: &[f64; 6], b: &[f64; 6], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

#[test]
fn netft_streams_scales_biases_and_reports_faults() {
    let cell = WrenchCell::new(W);
    let cfg = sim::netft::Config {
        http: Some(SocketAddr::from(([127, 0, 0, 1], 0))),
        ..Default::default()
    };
    let (h, http) = sim::netft::spawn(cfg, cell.clone()).unwrap();
    let http = http.unwrap();
    let scale = fetch_scale("127.0.0.1", http.port(), T).unwrap();
    assert_eq!(scale, Scale::si(1.0e6, 1.0e6).unwrap());
    let mut s = NetFt::connect(h.address.parse().unwrap(), scale).unwrap();
    let r = s.read(T).unwrap();
    assert!(close(&r.wrench, &W, 1e-6), "{:?}", r.wrench);
    let first = r.sample.unwrap();
    let r2 = s.read(T).unwrap();
    assert!(r2.sample.unwrap() > first);
    s.bias().unwrap();
    std::thread::sleep(Duration::from_millis(20));
    let r = s.read(T).unwrap();
    assert!(close(&r.wrench, &[0.0; 6], 1e-6), "biased: {:?}", r.wrench);
    assert_eq!(s.sequence().lost, 0);

    h.inject(Some(Fault::DeviceFault));
    let e = loop {
        if let Err(e) = s.read(T) {
            break e;
        }
    };
    assert_eq!((e.kind(), e.code()), (ErrorKind::Device, Some(0x8000_1000)));
    h.inject(Some(Fault::Corrupt));
    let e = loop {
        if let Err(e) = s.read(T) {
            if e.kind() != ErrorKind::Device {
                break e;
            }
        }
    };
    assert_eq!(e.kind(), ErrorKind::Length);
    h.inject(Some(Fault::Silent));
    std::thread::sleep(Duration::from_millis(20));
    let _ = s.read(Duration::from_millis(5)); // drain
    let t0 = std::time::Instant::now();
    let e = loop {
        if let Err(e) = s.read(Duration::from_millis(30)) {
            if e.kind() == ErrorKind::Timeout {
                break e;
            }
        }
    };
    assert_eq!(e.kind(), ErrorKind::Timeout);
    assert!(t0.elapsed() < Duration::from_secs(2));
}

#[test]
fn fetch_scale_names_an_address_that_does_not_answer() {
    // a port nothing listens on (bound then released)
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let e = fetch_scale("127.0.0.1", port, T).unwrap_err();
    assert!(e.contains(&format!("127.0.0.1:{port}")), "{e}");
}

#[test]
fn ft300_stops_a_running_stream_reads_registers_and_streams() {
    let cell = WrenchCell::new(W);
    // a sensor left streaming by a previous session
    let cfg = sim::ft300::Config {
        rate: 200.0,
        streaming: true,
        ..Default::default()
    };
    let h = sim::ft300::spawn(cfg, cell.clone()).unwrap();
    let port = serial::open(&h.address, 19200).unwrap();
    let mut s = Ft300::open(port, T).unwrap();
    assert_eq!(s.firmware(), b"FTS300");
    let r = s.read(T).unwrap();
    // the FT 300 resolution: 0.01 N, 0.001 N·m
    assert!(
        close(&r.wrench, &[1.5, -2.0, 10.25, 0.1, -0.2, 0.03], 1e-9),
        "{:?}",
        r.wrench
    );
    cell.set([-3.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    std::thread::sleep(Duration::from_millis(30));
    let r = s.read(T).unwrap();
    assert!(
        close(&r.wrench, &[-3.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1e-9),
        "{:?}",
        r.wrench
    );

    h.inject(Some(Fault::Corrupt));
    std::thread::sleep(Duration::from_millis(30));
    let e = loop {
        if let Err(e) = s.read(Duration::from_millis(50)) {
            break e;
        }
    };
    assert_eq!(e.kind(), ErrorKind::Checksum);
    assert!(s.counts().1 > 0);
    h.inject(Some(Fault::Silent));
    std::thread::sleep(Duration::from_millis(30));
    let e = loop {
        if let Err(e) = s.read(Duration::from_millis(50)) {
            if e.kind() == ErrorKind::Timeout {
                break e;
            }
        }
    };
    assert_eq!(e.kind(), ErrorKind::Timeout);
}

#[test]
fn ft300_modbus_registers_after_stop() {
    let h = sim::ft300::spawn(sim::ft300::Config::default(), WrenchCell::new(W)).unwrap();
    let port = serial::open(&h.address, 19200).unwrap();
    let mut s = Ft300::open(port, T).unwrap();
    s.stop_stream(T).unwrap();
    let regs = s.read_registers(180, 6, T).unwrap();
    assert_eq!(
        regs,
        vec![150, (-200i16) as u16, 1025, 100, (-200i16) as u16, 30]
    );
    let year = s.read_registers(514, 1, T).unwrap();
    assert_eq!(year, vec![2026]);
    let e = s.read_registers(300, 1, T).unwrap_err();
    assert_eq!((e.kind(), e.code()), (ErrorKind::Device, Some(2)));
}

#[test]
fn serial_open_names_a_missing_port() {
    let e = serial::open("/dev/forcectl-no-such-port", 19200).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::NotFound, "{e}");
}

fn drive_config() -> DriveConfig {
    DriveConfig {
        node: 5,
        period: Duration::from_millis(2),
        heartbeat: Duration::from_millis(20),
        heartbeat_timeout: Duration::from_millis(100),
        timeout: Duration::from_millis(200),
        increments_per_unit: 10_000.0,
    }
}

#[test]
fn cia402_drive_is_configured_enabled_and_follows_csp_targets() {
    let (h, joint) = sim::cia402::spawn(sim::cia402::Config::default()).unwrap();
    let port = serial::open(&h.address, 115_200).unwrap();
    let bus = Slcan::open(port, Bitrate::K500).unwrap();
    let mut d = Cia402::connect(bus, drive_config()).unwrap();
    let fb = d.enable(10).unwrap();
    assert_eq!(fb.state, Some(State::OperationEnabled));
    // a ramp to 0.2 rad over 100 cycles, then hold
    let mut last = fb;
    let mut ramp = None;
    for k in 0..300 {
        let target = 0.2 * (k as f64 / 100.0).min(1.0);
        last = d.cycle(target).unwrap();
        if k == 90 {
            ramp = last.velocity;
        }
    }
    assert!((last.position - 0.2).abs() < 1e-3, "{}", last.position);
    // the velocity actual value (0x606C, TPDO2): 0.002 rad per 2 ms cycle
    // on the ramp, 1 rad/s; at rest at the end
    let ramp = ramp.expect("the drive maps its velocity to TPDO2");
    assert!((ramp - 1.0).abs() < 0.2, "on the ramp: {ramp} rad/s");
    let rest = last.velocity.unwrap();
    assert!(rest.abs() < 1e-2, "held: {rest} rad/s");
    assert!((joint.get() - 0.2).abs() < 1e-3);

    h.inject(Some(Fault::DeviceFault));
    let e = loop {
        if let Err(e) = d.cycle(0.2) {
            break e;
        }
    };
    assert_eq!(e.kind(), ErrorKind::Device, "{e}");
}

#[test]
fn cia402_drive_without_a_second_tpdo_reports_positions_only() {
    // TPDO2 does not exist: its set-up is aborted by the drive, the master
    // goes on without the velocity
    let cfg = sim::cia402::Config {
        velocity_pdo: false,
        ..Default::default()
    };
    let (h, _) = sim::cia402::spawn(cfg).unwrap();
    let port = serial::open(&h.address, 115_200).unwrap();
    let bus = Slcan::open(port, Bitrate::K500).unwrap();
    let mut d = Cia402::connect(bus, drive_config()).unwrap();
    d.enable(10).unwrap();
    let mut last = None;
    for k in 0..100 {
        last = Some(d.cycle(0.1 * (k as f64 / 50.0).min(1.0)).unwrap());
    }
    let last = last.unwrap();
    assert!((last.position - 0.1).abs() < 1e-3, "{}", last.position);
    assert_eq!(last.velocity, None);
}

#[test]
fn cia402_heartbeat_loss_and_silence_are_reported() {
    let (h, _) = sim::cia402::spawn(sim::cia402::Config::default()).unwrap();
    let port = serial::open(&h.address, 115_200).unwrap();
    let bus = Slcan::open(port, Bitrate::K500).unwrap();
    let mut d = Cia402::connect(bus, drive_config()).unwrap();
    d.enable(10).unwrap();
    h.inject(Some(Fault::Silent));
    let t0 = std::time::Instant::now();
    let e = loop {
        if let Err(e) = d.cycle(0.0) {
            break e;
        }
    };
    assert_eq!(e.kind(), ErrorKind::Timeout, "{e}");
    // one timeout (200 ms) plus a period, with scheduling slack
    assert!(t0.elapsed() < Duration::from_millis(1000));
}

#[test]
fn cia402_sdo_abort_for_an_object_the_drive_lacks() {
    use forcectl_drivers::proto::canopen::{addr, SdoRequest, ABORT_NO_OBJECT};
    let (h, _) = sim::cia402::spawn(sim::cia402::Config::default()).unwrap();
    let port = serial::open(&h.address, 115_200).unwrap();
    let bus = Slcan::open(port, Bitrate::K500).unwrap();
    let mut d = Cia402::connect(bus, drive_config()).unwrap();
    let e = d
        .sdo_transfer(SdoRequest::Upload(addr(0x2345, 0)))
        .unwrap_err();
    assert_eq!(
        (e.kind(), e.code()),
        (ErrorKind::Device, Some(ABORT_NO_OBJECT))
    );
    assert_eq!(
        d.sdo_transfer(SdoRequest::Upload(addr(0x1000, 0))).unwrap(),
        0x0002_0192
    );
}

#[test]
fn rtde_session_state_and_setpoints() {
    let cell = WrenchCell::new(W);
    let (h, joints) = sim::ur::spawn(sim::ur::Config::default(), cell).unwrap();
    let mut r = Rtde::connect(h.address.parse().unwrap(), 500.0, T).unwrap();
    assert_eq!(r.controller_version(), [5, 11, 0, 0]);
    let s = r.state(T).unwrap();
    assert_eq!(s.robot_mode, 7);
    assert_eq!(s.tcp_force, W);
    let mut target = s.q;
    target[0] += 0.1;
    let mut last = s;
    for _ in 0..400 {
        r.command(&target).unwrap();
        last = r.state(T).unwrap();
    }
    assert!((last.q[0] - target[0]).abs() < 1e-3, "{:?}", last.q);
    assert!((joints.get()[0] - target[0]).abs() < 1e-3);
    assert!(last.timestamp > s.timestamp);

    h.inject(Some(Fault::Corrupt));
    let e = loop {
        if let Err(e) = r.state(T) {
            break e;
        }
    };
    assert!(
        matches!(e.kind(), ErrorKind::Length | ErrorKind::Malformed),
        "{e}"
    );
}

#[test]
fn rtde_peer_close_and_protective_stop_are_reported() {
    let (h, _) = sim::ur::spawn(sim::ur::Config::default(), WrenchCell::default()).unwrap();
    let mut r = Rtde::connect(h.address.parse().unwrap(), 500.0, T).unwrap();
    r.state(T).unwrap();
    h.inject(Some(Fault::DeviceFault));
    let e = loop {
        if let Err(e) = r.state(T) {
            break e;
        }
    };
    assert_eq!(e.kind(), ErrorKind::Device);
    h.inject(Some(Fault::Close));
    let e = loop {
        if let Err(e) = r.state(T) {
            if e.kind() != ErrorKind::Device {
                break e;
            }
        }
    };
    assert_eq!(e.kind(), ErrorKind::Closed, "{e}");
}

/// One request to the simulator and its reply, through the codec.
fn rtde_ask(
    s: &mut std::net::TcpStream,
    d: &mut forcectl_drivers::proto::rtde::Decoder<8192>,
    req: Option<forcectl_drivers::proto::rtde::Request<'_>>,
) -> (u8, Vec<u8>) {
    use forcectl_drivers::proto::rtde::{Packet, Reply};
    use std::io::{Read, Write};
    let mut b = vec![0u8; 4096];
    if let Some(req) = req {
        let n = req.encode(&mut b).unwrap();
        s.write_all(&b[..n]).unwrap();
    }
    loop {
        if let Some(p) = d.next_packet() {
            return match p.unwrap() {
                Packet::Reply(Reply::Setup { recipe, types, .. }) => {
                    (recipe, types.as_bytes().to_vec())
                }
                Packet::Reply(Reply::Started(ok)) => (ok as u8, vec![]),
                Packet::Reply(Reply::Data { recipe, fields }) => (recipe, fields.to_vec()),
                other => panic!("{other:?}"),
            };
        }
        let k = s.read(&mut b).unwrap();
        assert!(k > 0, "closed");
        d.feed(&b[..k]);
    }
}

/// What ur_rtde's RTDEReceiveInterface asks a 5.11 controller for: 58
/// outputs, each name followed by a comma.
#[test]
fn rtde_takes_ur_rtde_s_receive_recipe() {
    use forcectl_drivers::proto::rtde::{Decoder, Recipe, Request, Side, Value};
    let (h, _) = sim::ur::spawn(sim::ur::Config::default(), WrenchCell::new(W)).unwrap();
    let mut s = std::net::TcpStream::connect(h.address.as_str()).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    let mut d = Decoder::<8192>::new(Side::Client);
    let mut names: Vec<String> = "timestamp,target_q,target_qd,target_qdd,target_current,\
        target_moment,actual_q,actual_qd,actual_current,joint_control_output,actual_TCP_pose,\
        actual_TCP_speed,actual_TCP_force,target_TCP_pose,target_TCP_speed,\
        actual_digital_input_bits,joint_temperatures,actual_execution_time,robot_mode,\
        joint_mode,safety_mode,actual_tool_accelerometer,speed_scaling,target_speed_fraction,\
        actual_momentum,actual_main_voltage,actual_robot_voltage,actual_robot_current,\
        actual_joint_voltage,actual_digital_output_bits,runtime_state,standard_analog_input0,\
        standard_analog_input1,standard_analog_output0,standard_analog_output1,\
        robot_status_bits,safety_status_bits,ft_raw_wrench,payload,payload_cog,payload_inertia,\
        output_int_register_2"
        .split(',')
        .map(|n| n.trim().to_string())
        .collect();
    for i in 12..=19 {
        names.push(format!("output_int_register_{i}"));
    }
    for i in 12..=19 {
        names.push(format!("output_double_register_{i}"));
    }
    assert_eq!(names.len(), 58);
    // an unknown name is NOT_FOUND at its place, and there is no recipe
    let (_, types) = rtde_ask(
        &mut s,
        &mut d,
        Some(Request::SetupOutputs {
            frequency: 125.0,
            names: "timestamp,no_such_variable,actual_q,",
        }),
    );
    assert_eq!(types, b"DOUBLE,NOT_FOUND,VECTOR6D");
    // inputs: registers and the outputs' masks a client writes, not outputs
    let (_, types) = rtde_ask(
        &mut s,
        &mut d,
        Some(Request::SetupInputs(
            "input_int_register_23,standard_digital_output_mask,speed_slider_mask,actual_q,",
        )),
    );
    assert_eq!(types, b"INT32,UINT8,UINT32,NOT_FOUND");
    let list: String = names.iter().map(|n| format!("{n},")).collect();
    let (id, types) = rtde_ask(
        &mut s,
        &mut d,
        Some(Request::SetupOutputs {
            frequency: 500.0,
            names: &list,
        }),
    );
    let types = String::from_utf8(types).unwrap();
    // one type a name, the trailing comma adds none
    assert_eq!(types.split(',').count(), 58, "{types}");
    assert!(!types.contains("NOT_FOUND"), "{types}");
    let recipe = Recipe::from_setup_reply(id, &types).unwrap();
    let find = |n: &str| names.iter().position(|x| x == n).unwrap();
    assert_eq!(recipe.types()[find("payload_cog")].name(), "VECTOR3D");
    assert_eq!(
        recipe.types()[find("actual_joint_voltage")].name(),
        "VECTOR6D"
    );
    assert_eq!(rtde_ask(&mut s, &mut d, Some(Request::Start)).0, 1);
    let (rid, fields) = rtde_ask(&mut s, &mut d, None);
    assert_eq!(rid, recipe.id);
    let mut v = vec![Value::U8(0); 58];
    recipe.decode(&fields, &mut v).unwrap();
    assert_eq!(v[find("robot_mode")], Value::I32(7));
    assert_eq!(v[find("actual_TCP_force")], Value::Vector6(W));
}

#[test]
fn rtde_refuses_nothing_listening() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let e = Rtde::connect(SocketAddr::from(([127, 0, 0, 1], port)), 500.0, T).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::ConnectionRefused);
}

#[test]
fn sensor_simulators_report_in_their_frame_with_the_tools_weight() {
    use forcectl_core::ft::ToolGravity;
    use forcectl_core::nalgebra::{Matrix3, Vector3};
    // the sensor turned 90° about the base x axis, a 2 kg tool 10 cm out
    // along its x axis, gravity along base −z; the contact wrench (base
    // frame) is [1, 2, 3] N. By hand: Rᵀ·F = [1, 3, −2]; the tool's weight
    // in the sensor frame −m·Rᵀg = [0, 19.62, 0] N, its torque c × F =
    // [0, 0, 1.962] N·m.
    let r = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0);
    let mount = sim::Mount {
        tool: Some(ToolGravity {
            mass: 2.0,
            com: Vector3::new(0.1, 0.0, 0.0),
        }),
        ..Default::default()
    };
    let want = [1.0, 22.62, -2.0, 0.0, 0.0, 1.962];
    let cell = WrenchCell::default();
    cell.set_oriented([1.0, 2.0, 3.0, 0.0, 0.0, 0.0], r);
    let cfg = sim::netft::Config {
        mount,
        ..Default::default()
    };
    let (h, _) = sim::netft::spawn(cfg, cell.clone()).unwrap();
    let mut s = NetFt::connect(h.address.parse().unwrap(), Scale::si(1e6, 1e6).unwrap()).unwrap();
    let got = s.read(T).unwrap().wrench;
    assert!(close(&got, &want, 1e-6), "netft: {got:?}");
    // in the base frame: the contact plus the tool's weight, turned back
    let cfg = sim::ft300::Config {
        streaming: true,
        mount: sim::Mount {
            base_frame: true,
            ..mount
        },
        ..Default::default()
    };
    let h = sim::ft300::spawn(cfg, cell).unwrap();
    let mut s = Ft300::open(serial::open(&h.address, 19200).unwrap(), T).unwrap();
    let got = s.read(T).unwrap().wrench;
    // R·[0, 19.62, 0] = [0, 0, 19.62]; R·[0, 0, 1.962] = [0, −1.962, 0]
    let base = [1.0, 2.0, 22.62, 0.0, -1.962, 0.0];
    assert!(close(&got, &base, 0.0051), "ft300: {got:?}");
}

/// The kernel's `struct can_frame` (linux/can.h), written out by hand:
/// `can_id` (u32, native order, flags EFF 1<<31, RTR 1<<30), `can_dlc`,
/// three bytes of padding, eight of data.
#[cfg(all(target_os = "linux", feature = "socketcan"))]
fn can_frame_bytes(f: &forcectl_drivers::proto::slcan::Frame) -> [u8; 16] {
    use forcectl_drivers::proto::slcan::Id;
    let id = match f.id {
        Id::Standard(id) => u32::from(id),
        Id::Extended(id) => id | (1 << 31),
    } | if f.remote { 1 << 30 } else { 0 };
    let mut b = [0u8; 16];
    b[..4].copy_from_slice(&id.to_ne_bytes());
    b[4] = f.dlc;
    b[8..].copy_from_slice(&f.data);
    b
}

#[cfg(all(target_os = "linux", feature = "socketcan"))]
fn can_frame_of(b: &[u8; 16]) -> forcectl_drivers::proto::slcan::Frame {
    use forcectl_drivers::proto::slcan::{Frame, Id};
    let raw = u32::from_ne_bytes([b[0], b[1], b[2], b[3]]);
    let id = if raw & (1 << 31) != 0 {
        Id::Extended(raw & 0x1FFF_FFFF)
    } else {
        Id::Standard((raw & 0x7FF) as u16)
    };
    let mut data = [0u8; 8];
    data.copy_from_slice(&b[8..]);
    Frame {
        id,
        remote: raw & (1 << 30) != 0,
        dlc: b[4],
        data,
        timestamp_ms: None,
    }
}

#[cfg(all(target_os = "linux", feature = "socketcan"))]
#[test]
fn cia402_over_the_socketcan_transport() {
    // This kernel may have no CAN sockets (no vcan): the SocketCAN
    // transport's socket here is one end of a datagram socket pair, its
    // peer a bridge that speaks the kernel's `struct can_frame` (written
    // out by hand above) and passes the frames to the simulated drive on
    // its slcan pty. All of the transport but the kernel's CAN_RAW.
    use forcectl_drivers::io::socketcan::SocketCan;
    use forcectl_drivers::io::CanBus;
    use forcectl_drivers::proto::slcan::Frame;
    use std::os::unix::net::UnixDatagram;
    let (ours, theirs) = UnixDatagram::pair().unwrap();
    let (h, joint) = sim::cia402::spawn(sim::cia402::Config::default()).unwrap();
    let port = serial::open(&h.address, 115_200).unwrap();
    let mut drive = Slcan::open(port, Bitrate::K500).unwrap();
    theirs
        .set_read_timeout(Some(Duration::from_millis(1)))
        .unwrap();
    let bridge = std::thread::spawn(move || loop {
        let mut b = [0u8; 16];
        match theirs.recv(&mut b) {
            Ok(16) => drive.send(&can_frame_of(&b)).unwrap(),
            Ok(0) => return,
            Ok(n) => panic!("a datagram of {n} bytes"),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(_) => return,
        }
        while let Ok(f) = drive.recv(Duration::from_micros(200)) {
            if theirs.send(&can_frame_bytes(&f)).is_err() {
                return;
            }
        }
    });
    let mut bus = SocketCan::from_fd(ours.into(), "pair0");
    assert_eq!(bus.interface(), "pair0");
    // the drive's boot-up message (0x700 + node, state 0), then nothing
    // until the master speaks (no heartbeat yet): a timeout
    let boot = bus.recv(T).unwrap();
    assert_eq!(boot, Frame::new(0x705, &[0]).unwrap());
    let e = bus.recv(Duration::from_millis(20)).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Timeout);
    let mut d = Cia402::connect(bus, drive_config()).unwrap();
    let fb = d.enable(10).unwrap();
    assert_eq!(fb.state, Some(State::OperationEnabled));
    let mut last = fb;
    for k in 0..200 {
        last = d.cycle(0.1 * (k as f64 / 50.0).min(1.0)).unwrap();
    }
    assert!((last.position - 0.1).abs() < 1e-3, "{}", last.position);
    assert!(last.velocity.unwrap().abs() < 1e-2);
    assert!((joint.get() - 0.1).abs() < 1e-3);
    drop(d);
    bridge.join().unwrap();
}
