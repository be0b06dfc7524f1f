"""forcectl's device simulators (`forcectl sim-device KIND`) checked with
independent clients from PyPI: NetFT (ATI Net F/T over UDP), minimalmodbus
and pymodbus (FT 300 registers over a pty; the stream frames with a CRC
computed here), python-can + canopen (slcan over a pty: SDO, NMT,
heartbeat, the CiA 402 state machine, PDOs on SYNC), ur-rtde (SDU's C++
ur_rtde with Python bindings: RTDE to the UR controller simulator)."""

import os
import pathlib
import socket
import struct
import subprocess
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
WRENCH = [1.5, -2.0, 10.25, 0.1, -0.2, 0.03]


def forcectl_bin():
    exe = os.environ.get("FORCECTL_BIN") or str(ROOT / "target" / "debug" / "forcectl")
    if not os.path.exists(exe):
        subprocess.run(["cargo", "build", "-q", "-p", "forcectl-cli"], cwd=ROOT, check=True)
    return exe


class SimDevice:
    """`forcectl sim-device ARGS` while the block runs; `.line` is what it printed."""

    def __init__(self, *args):
        self.args = [forcectl_bin(), "sim-device", *args, "--duration", "60"]

    def __enter__(self):
        self.p = subprocess.Popen(self.args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.line = self.p.stdout.readline().strip()
        assert self.line, self.p.stderr.read()
        return self

    def __exit__(self, *exc):
        self.p.terminate()
        self.p.wait(timeout=10)


def wrench_arg():
    return "--wrench=" + ",".join(str(w) for w in WRENCH)


def crc16_modbus(data):
    """CRC-16/MODBUS written out here, independent of forcectl's."""
    crc = 0xFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ 0xA001 if crc & 1 else crc >> 1
    return crc


# --- ATI Net F/T ----------------------------------------------------------


def test_netft_with_the_netft_package():
    NetFT = pytest.importorskip("NetFT")
    with SimDevice("netft", "--port", "0", "--http-port", "0", wrench_arg()) as sim:
        # "netft listening on udp 127.0.0.1:PORT, http://127.0.0.1:PORT/netftapi2.xml"
        udp = sim.line.split("udp ")[1].split(",")[0]
        host, port = udp.rsplit(":", 1)
        sensor = NetFT.Sensor(host)
        sensor.sock.connect((host, int(port)))  # the package has port 49152 fixed
        sensor.sock.settimeout(2.0)
        counts = sensor.getMeasurement()  # start with a sample count of 1
        # the simulator's scale: 1e6 counts per N and per N·m
        assert counts == [round(w * 1e6) for w in WRENCH]
        sensor.tare(n=5)
        assert all(abs(c) < 1 for c in sensor.getMeasurement())
        # the XML the counts per unit come from
        url = sim.line.split("http://")[1]
        hp, path = url.split("/", 1)
        h, p = hp.rsplit(":", 1)
        with socket.create_connection((h, int(p)), timeout=2) as c:
            c.sendall(b"GET /" + path.encode() + b" HTTP/1.0\r\n\r\n")
            reply = b""
            while chunk := c.recv(4096):
                reply += chunk
        assert reply.startswith(b"HTTP/1.0 200")
        assert b"<cfgcpf>1000000</cfgcpf>" in reply and b"<scfgfu>N</scfgfu>" in reply


def test_netft_rdt_sequence_numbers_raw():
    """RDT with a plain socket: streaming start, 36-byte records, consecutive
    RDT sequence numbers, stop."""
    with SimDevice("netft", "--port", "0", wrench_arg()) as sim:
        host, port = sim.line.split("udp ")[1].rsplit(":", 1)
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.settimeout(2.0)
        s.connect((host, int(port)))
        s.send(struct.pack("!HHI", 0x1234, 0x0002, 50))
        seqs = []
        for _ in range(50):
            rec = s.recv(1024)
            assert len(rec) == 36
            rdt, ft, status, *counts = struct.unpack("!III6i", rec)
            assert status == 0
            seqs.append(rdt)
        assert seqs == list(range(seqs[0], seqs[0] + 50))
        s.send(struct.pack("!HHI", 0x1234, 0x0000, 0))


# --- Robotiq FT 300 -------------------------------------------------------


def ft300_registers():
    regs = [round(w * 100) for w in WRENCH[:3]] + [round(w * 1000) for w in WRENCH[3:]]
    return [r & 0xFFFF for r in regs]


def test_ft300_registers_with_minimalmodbus_and_stream_frames():
    minimalmodbus = pytest.importorskip("minimalmodbus")
    with SimDevice("ft300", wrench_arg()) as sim:
        path = sim.line.split(" listening on ")[1].split(" ")[0]
        inst = minimalmodbus.Instrument(path, 9)
        inst.serial.baudrate = 19200
        inst.serial.timeout = 1.0
        assert inst.read_registers(180, 6) == ft300_registers()
        assert inst.read_string(500, 3).startswith("F")
        assert inst.read_register(514) == 2026
        with pytest.raises(minimalmodbus.IllegalRequestError):
            inst.read_register(300)
        # stream mode: write 0x0200 to 410, then 16-byte frames 0x20 0x4E ...
        inst.write_registers(410, [0x0200])
        port = inst.serial
        buf = b""
        deadline = time.time() + 2
        while len(buf) < 64 and time.time() < deadline:
            buf += port.read(64)
        i = buf.index(b"\x20\x4e")
        frame = buf[i : i + 16]
        assert struct.unpack("<H", frame[14:])[0] == crc16_modbus(frame[:14])
        vals = struct.unpack("<6h", frame[2:14])
        assert [v & 0xFFFF for v in vals] == ft300_registers()
        # the jam signal stops the stream; Modbus answers again
        port.write(b"\xff" * 50)
        time.sleep(0.1)
        port.reset_input_buffer()
        time.sleep(0.05)
        assert port.read(64) == b""
        assert inst.read_registers(180, 6) == ft300_registers()


def test_ft300_registers_with_pymodbus():
    pytest.importorskip("pymodbus")
    from pymodbus.client import ModbusSerialClient

    with SimDevice("ft300", wrench_arg()) as sim:
        path = sim.line.split(" listening on ")[1].split(" ")[0]
        client = ModbusSerialClient(port=path, baudrate=19200, timeout=1)
        assert client.connect()
        rr = client.read_holding_registers(180, count=6, device_id=9)
        assert not rr.isError()
        assert rr.registers == ft300_registers()
        rr = client.read_holding_registers(510, count=4, device_id=9)
        assert bytes(b for r in rr.registers for b in r.to_bytes(2, "big")) == b"SIM00001"
        client.close()


# --- CANopen / CiA 402 over slcan ----------------------------------------


def test_cia402_with_python_can_and_canopen():
    canopen = pytest.importorskip("canopen")
    pytest.importorskip("can")
    with SimDevice("cia402", "--node", "5") as sim:
        path = sim.line.split(" listening on ")[1].split(" ")[0]
        net = canopen.Network()
        net.connect(interface="slcan", channel=path, bitrate=500000, sleep_after_open=0)
        try:
            node = canopen.RemoteNode(5, canopen.ObjectDictionary())
            net.add_node(node)
            u32 = lambda b: int.from_bytes(b, "little")
            assert u32(node.sdo.upload(0x1000, 0)) == 0x00020192
            with pytest.raises(canopen.SdoAbortedError) as e:
                node.sdo.upload(0x2345, 0)
            assert e.value.code == 0x06020000
            with pytest.raises(canopen.SdoAbortedError) as e:
                node.sdo.download(0x6041, 0, b"\x00\x00")
            assert e.value.code == 0x06010002  # read-only
            # heartbeat every 20 ms, NMT operational
            node.sdo.download(0x1017, 0, (20).to_bytes(2, "little"))
            node.nmt.state = "OPERATIONAL"
            node.nmt.wait_for_heartbeat(timeout=1)
            assert node.nmt.state == "OPERATIONAL"
            # CSP, and the CiA 402 state machine through the controlword
            node.sdo.download(0x6060, 0, bytes([8]))
            assert node.sdo.upload(0x6061, 0) == bytes([8])
            sw = lambda: u32(node.sdo.upload(0x6041, 0))
            assert sw() & 0x4F == 0x40  # switch on disabled
            for cw, (mask, want) in [(0x06, (0x6F, 0x21)), (0x07, (0x6F, 0x23)), (0x0F, (0x6F, 0x27))]:
                node.sdo.download(0x6040, 0, cw.to_bytes(2, "little"))
                assert sw() & mask == want, hex(sw())
            # TPDO1 = statusword + position actual, sent on each SYNC
            node.sdo.download(0x1800, 1, (0x80000185).to_bytes(4, "little"))
            node.sdo.download(0x1A00, 0, b"\x00")
            node.sdo.download(0x1A00, 1, (0x60410010).to_bytes(4, "little"))
            node.sdo.download(0x1A00, 2, (0x60640020).to_bytes(4, "little"))
            node.sdo.download(0x1A00, 0, b"\x02")
            node.sdo.download(0x1800, 2, b"\x01")
            node.sdo.download(0x1800, 1, (0x00000185).to_bytes(4, "little"))
            got = []
            net.subscribe(0x185, lambda cob, data, ts: got.append(bytes(data)))
            # a target 0.1 rad away (10000 increments per rad), then SYNCs
            node.sdo.download(0x607A, 0, (1000).to_bytes(4, "little", signed=True))
            for _ in range(200):
                net.sync.transmit()
                time.sleep(0.002)
            time.sleep(0.05)
            assert len(got) > 100
            status, pos = struct.unpack("<Hi", got[-1])
            assert status & 0x6F == 0x27
            assert abs(pos - 1000) <= 2, pos
        finally:
            net.disconnect()


# --- Universal Robots RTDE ------------------------------------------------

UR_Q0 = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]  # sim::ur::Config's default


def test_ur_with_ur_rtde_receive_interface():
    """ur_rtde's RTDEReceiveInterface (the `ur-rtde` wheel, SDU's C++
    client) against `forcectl sim-device ur`: protocol version 2, the
    controller version (5.11: e-Series, 500 Hz), its default recipe of 58
    outputs (each name followed by a comma, as ur_rtde sends them), start,
    data packages parsed by ur_rtde's own types; then a recipe of the
    caller's and a name the controller does not have (NOT_FOUND: ur_rtde
    raises, naming it). ur_rtde connects to port 30004 only."""
    try:
        import rtde_receive
    except ImportError as e:  # scripts/requirements-test.txt installs it
        pytest.skip(f"!!! ur-rtde not importable ({e}): the RTDE simulator is NOT checked by ur_rtde !!!")
    with SimDevice("ur", "--port", "30004", wrench_arg()) as sim:
        assert "127.0.0.1:30004" in sim.line, sim.line
        r = rtde_receive.RTDEReceiveInterface("127.0.0.1")
        try:
            assert r.isConnected()
            assert r.getActualQ() == pytest.approx(UR_Q0, abs=1e-9)
            assert r.getTargetQ() == pytest.approx(UR_Q0, abs=1e-9)
            assert r.getActualQd() == pytest.approx([0.0] * 6, abs=1e-9)
            assert r.getActualTCPForce() == pytest.approx(WRENCH)
            assert r.getRobotMode() == 7  # running
            assert r.getSafetyMode() == 1  # normal
            assert r.getRuntimeState() == 2  # playing
            assert r.getSpeedScaling() == 1.0
            assert r.getPayloadCog() == [0.0, 0.0, 0.0]  # a VECTOR3D, in its place
            t0 = r.getTimestamp()
            deadline = time.time() + 2
            while r.getTimestamp() < t0 + 0.05 and time.time() < deadline:
                time.sleep(0.01)
            assert r.getTimestamp() >= t0 + 0.05
            assert r.isConnected()
        finally:
            r.disconnect()
        # the simulator takes the next client: a recipe of the caller's
        r = rtde_receive.RTDEReceiveInterface("127.0.0.1", 125.0, ["timestamp", "actual_q", "robot_mode"])
        try:
            t0 = r.getTimestamp()
            assert t0 > 0
            assert r.getActualQ() == pytest.approx(UR_Q0, abs=1e-9)
            assert r.getRobotMode() == 7
            deadline = time.time() + 2
            while r.getTimestamp() <= t0 and time.time() < deadline:
                time.sleep(0.01)
            assert r.getTimestamp() > t0
        finally:
            r.disconnect()
        with pytest.raises(RuntimeError, match="no_such_variable"):
            rtde_receive.RTDEReceiveInterface("127.0.0.1", 125.0, ["timestamp", "no_such_variable"])
