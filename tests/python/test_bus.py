"""hsl.Bus: a Sim served on the virtual Dynamixel bus from Python, driven by the official ROBOTIS dynamixel-sdk
(PyPI, unmodified) over the pseudo-terminal, in lockstep: the Darwin-OP framework's pattern of a SYNC_WRITE of
goals per 8 ms cycle."""

import threading

import numpy as np
import pytest

import hsl

sdk = pytest.importorskip("dynamixel_sdk")


class SlackPortHandler(sdk.PortHandler):
    """The SDK's serial port with a longer status timeout (a lockstep server steps the simulation before it
    answers, on a loaded CI machine); the SDK's code is unchanged."""

    def setPacketTimeout(self, packet_length):
        self.packet_start_time = self.getCurrentTime()
        self.packet_timeout = (self.tx_time_per_byte * packet_length) + 500.0


def test_the_sdk_drives_the_sim_through_hsl_bus_in_lockstep():
    sim = hsl.Sim(noise=False, fixed_base=True)
    with hsl.Bus(sim, transport="pty", protocol=1) as bus:
        assert bus.path and bus.path.startswith("/dev/pts/") and bus.port is None
        reports = []
        t0 = sim.time  # while serve() runs the Sim is the bus's (a read from here would raise)
        server = threading.Thread(target=lambda: reports.append(bus.serve(seconds=120)))
        server.start()
        try:
            port = SlackPortHandler(bus.path)
            assert port.openPort() and port.setBaudRate(1_000_000)
            ph = sdk.PacketHandler(1.0)
            # Every servo, the CM730 and the two FSR boards answer a ping.
            for dxl_id in list(range(1, 21)) + [200, 111, 112]:
                _, res, err = ph.ping(port, dxl_id)
                assert res == sdk.COMM_SUCCESS and err == 0, (dxl_id, ph.getTxRxResult(res))
            # Torque on (the servos power on limp), then 125 cycles of 8 ms: SYNC_WRITE of 20 goals, the
            # left knee 200 ticks above the centre.
            for dxl_id in range(1, 21):
                res, err = ph.write1ByteTxRx(port, dxl_id, 24, 1)
                assert res == sdk.COMM_SUCCESS, ph.getTxRxResult(res)
            for _ in range(125):
                sync = sdk.GroupSyncWrite(port, ph, 30, 2)
                for dxl_id in range(1, 21):
                    goal = 2048 + (200 if dxl_id == 14 else 0)
                    assert sync.addParam(dxl_id, [goal & 0xFF, goal >> 8])
                assert sync.txPacket() == sdk.COMM_SUCCESS
            ticks, res, _ = ph.read2ByteTxRx(port, 14, 36)
            assert res == sdk.COMM_SUCCESS
            port.closePort()
        finally:
            bus.stop()
            server.join(timeout=60)
        assert not server.is_alive()
        report = reports[0]
    # Lockstep: 8 steps of 1 ms per SYNC_WRITE, nothing else.
    assert report["steps"] == 125 * 8 and report["stopped"]
    assert sim.time - t0 == pytest.approx(1.0, abs=1e-9)
    assert report["instructions"] >= 23 + 20 + 125 + 1
    # The knee went there, short by the sag of a P 32 servo holding the shank (the bus powers on at the
    # firmware's P 32; ~50 ticks here); the encoder read over the bus is the Sim's.
    assert 2048 + 100 < ticks <= 2248 + 5, ticks
    assert ticks == sim.joint("l_knee").ticks or abs(ticks - sim.joint("l_knee").ticks) <= 1
    # Closed: serving again is an error; the Sim goes on by itself.
    with pytest.raises(hsl.ArgumentError, match="closed"):
        bus.serve(seconds=0.1)
    sim.step(1)


def test_bus_arguments_are_checked(tmp_path):
    sim = hsl.Sim()
    for kwargs, match in [
        ({"protocol": 3}, "protocol"),
        ({"transport": "usb"}, "transport"),
        ({"transport": "tcp", "host": "localhost:1"}, "host"),
        ({"cycle": "every packet"}, "cycle"),
        ({"cycle": 0}, "cycle"),
        ({"steps_per_cycle": 0}, "steps_per_cycle"),
        ({"transport": "tcp", "link": str(tmp_path / "l")}, "link"),
    ]:
        with pytest.raises(hsl.ArgumentError, match=match):
            hsl.Bus(sim, **kwargs)
    busy = tmp_path / "busy"
    busy.write_text("not a link")
    with pytest.raises(hsl.BusPathInUseError):
        hsl.Bus(sim, link=str(busy))
    assert busy.read_text() == "not a link"  # left untouched
    # TCP on a free port; serving with no client for 0.2 s of wall time returns, no step taken (lockstep).
    with hsl.Bus(sim, transport="tcp", port=0) as bus:
        assert bus.port and bus.port > 0 and bus.path is None and f":{bus.port}" in bus.address
        r = bus.serve(seconds=0.2)
        assert r["steps"] == 0 and r["clients"] == 0 and r["stopped"]
        with pytest.raises(hsl.ArgumentError, match="seconds"):
            bus.serve(seconds=-1)


def test_a_tcp_client_is_served_and_the_traffic_recorded(tmp_path):
    import socket

    from mcap.reader import make_reader

    sim = hsl.Sim(noise=False)
    path = tmp_path / "bus.mcap"
    with sim.record(path):
        with hsl.Bus(sim, transport="tcp", port=0, cycle=1, steps_per_cycle=4) as bus:
            reports = []
            server = threading.Thread(target=lambda: reports.append(bus.serve(seconds=60)))
            server.start()
            try:
                with socket.create_connection(("127.0.0.1", bus.port), timeout=10) as c:
                    ping = bytes([0xFF, 0xFF, 0x01, 0x02, 0x01])
                    c.sendall(ping + bytes([(~sum(ping[2:])) & 0xFF]))
                    status = b""
                    while len(status) < 6:
                        status += c.recv(64)
            finally:
                bus.stop()
                server.join(timeout=60)
    # PING of ID 1: the 6-byte status, error 0, checksum right.
    assert status[:5] == bytes([0xFF, 0xFF, 0x01, 0x02, 0x00]), status.hex()
    assert status[5] == (~sum(status[2:5])) & 0xFF
    # Lockstep per instruction (cycle=1): one packet, 4 steps.
    assert reports[0]["clients"] == 1 and reports[0]["instructions"] == 1 and reports[0]["steps"] == 4
    with open(path, "rb") as f:
        packets = [m for _, ch, m in make_reader(f).iter_messages() if ch.topic == "/bus/packets"]
    assert len(packets) == 2, len(packets)  # the ping and its status, in wire order


def _ping_over_tcp(port, ids, timeout=0.2):
    """PINGs each ID over a raw TCP connection; the IDs that answered with a valid status."""
    import socket

    answered = []
    with socket.create_connection(("127.0.0.1", port), timeout=10) as c:
        c.settimeout(timeout)
        for dxl_id in ids:
            ping = bytes([0xFF, 0xFF, dxl_id, 0x02, 0x01])
            c.sendall(ping + bytes([(~sum(ping[2:])) & 0xFF]))
            try:
                status = b""
                while len(status) < 6:
                    chunk = c.recv(64)
                    if not chunk:
                        break
                    status += chunk
            except socket.timeout:
                continue
            if len(status) == 6 and status[2] == dxl_id and status[5] == (~sum(status[2:5])) & 0xFF:
                answered.append(dxl_id)
    return answered


def test_faults_from_python_a_muted_servo_and_lost_status_packets():
    sim = hsl.Sim(noise=False)
    # Servo 7 off the line from the start; a status packet lost with probability 0.5, seeded.
    with hsl.Bus(sim, transport="tcp", port=0, cycle=1, steps_per_cycle=1, mute={7: "c0"},
                 drop_status=0.5, fault_seed=3) as bus:
        reports = []
        server = threading.Thread(target=lambda: reports.append(bus.serve(seconds=120)))
        server.start()
        try:
            ids = [1, 2, 7, 8] * 16
            answered = _ping_over_tcp(bus.port, ids)
        finally:
            bus.stop()
            server.join(timeout=60)
    r = reports[0]
    assert 7 not in answered  # muted: never answers
    # 48 pings to answering servos, each status lost with p = 0.5: within 5 sigma (3.46) of 24.
    assert abs(len(answered) - 24) < 5 * 3.46, len(answered)
    # Every unanswered ping was a lost status (a reply later than the client's 0.2 s on a loaded machine
    # would also count as unanswered: allow two).
    assert 48 - len(answered) - 2 <= r["faults_dropped"] <= 48 - len(answered) and r["faults_muted"] == 1
    # Bad fault options are typed errors naming them.
    for kwargs, exc, match in [
        ({"drop_status": 1.5}, hsl.BusBadOptionError, "drop_status"),
        ({"mute": {99: 0.0}}, hsl.BusBadOptionError, "mute"),
        ({"overload": {7: -1.0}}, hsl.BusBadOptionError, "overload"),
        ({"overload": {7: "soon"}}, hsl.ArgumentError, "overload"),
        ({"overload_clear": {7: 1.0}}, hsl.BusBadOptionError, "overload_clear"),
        ({"overload": {7: 2.0}, "overload_clear": {7: 1.0}}, hsl.BusBadOptionError, "before the overload"),
        ({"mute": {300: 0.0}}, hsl.ArgumentError, "mute"),
    ]:
        with pytest.raises(exc, match=match):
            hsl.Bus(sim, transport="tcp", **kwargs)
