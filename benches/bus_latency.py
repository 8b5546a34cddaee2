"""The virtual Dynamixel bus seen by a client on the pseudo-terminal, side by side with the simulation alone:

- the round-trip latency of a READ (present position of one servo) through `hsl.Bus` over the pty, with the
  unmodified ROBOTIS dynamixel-sdk: the time from the SDK's txRxPacket call to its return, median and 99th
  percentile over ``--reads`` reads (lockstep: a READ does not step the simulation, so this is the bus, the pty
  and the SDK);
- the lockstep throughput of the Darwin-OP framework's cycle: a SYNC_WRITE of 20 goals (8 simulation steps of
  1 ms) then a Protocol 1.0 BULK_READ of the 20 servos, the CM730 and both FSR boards, in cycles/s, against
  `sim.step(8)` alone in a Python loop (the ratio is what the bus costs a cycle).

    python benches/bus_latency.py [--reads 2000] [--cycles 500] [--repeats 5]

Prints medians over the repeats. Needs `dynamixel-sdk` (requirements-test.txt) and `pip install .`.
"""

from __future__ import annotations

import argparse
import contextlib
import platform
import statistics
import threading
import time

import hsl
import dynamixel_sdk as sdk


class SlackPortHandler(sdk.PortHandler):
    """The SDK's serial port with a longer status timeout (the lockstep server steps the simulation before it
    answers a SYNC_WRITE's cycle); the SDK's code is unchanged."""

    def setPacketTimeout(self, packet_length):
        self.packet_start_time = self.getCurrentTime()
        self.packet_timeout = (self.tx_time_per_byte * packet_length) + 500.0


@contextlib.contextmanager
def sdk_client(steps_per_cycle: int = 8):
    """A fresh Sim behind an `hsl.Bus` on a pty served in a thread, and the SDK's (port, 1.0 packet handler)
    opened on it; closed and the server joined on exit."""
    sim = hsl.Sim(noise=False)
    with hsl.Bus(sim, transport="pty", steps_per_cycle=steps_per_cycle) as bus:
        server = threading.Thread(target=lambda: bus.serve(seconds=3600))
        server.start()
        try:
            port = SlackPortHandler(bus.path)
            assert port.openPort() and port.setBaudRate(1_000_000)
            yield port, sdk.PacketHandler(1.0)
            port.closePort()
        finally:
            bus.stop()
            server.join()


def read_latencies(reads: int) -> list[float]:
    """Seconds per READ round trip over the pty."""
    out = []
    with sdk_client() as (port, ph):
        for _ in range(reads):
            t0 = time.perf_counter()
            _, res, _ = ph.read2ByteTxRx(port, 14, 36)
            out.append(time.perf_counter() - t0)
            assert res == sdk.COMM_SUCCESS, ph.getTxRxResult(res)
    return out


def bus_cycles_per_second(cycles: int) -> float:
    """Darwin-OP cycles (SYNC_WRITE of 20 goals + 1.0 BULK_READ of 23 devices) per wall second, lockstep."""
    with sdk_client(steps_per_cycle=8) as (port, ph):
        for dxl_id in range(1, 21):
            ph.write1ByteTxRx(port, dxl_id, 24, 1)
        br = sdk.GroupBulkRead(port, ph)
        for dxl_id in range(1, 21):
            br.addParam(dxl_id, 36, 2)
        br.addParam(200, 38, 12)
        br.addParam(111, 26, 8)
        br.addParam(112, 26, 8)
        br.makeParam()  # the 1.0 workaround: GroupBulkRead.txPacket() raises a TypeError on 1.0
        t0 = time.perf_counter()
        for k in range(cycles):
            sync = sdk.GroupSyncWrite(port, ph, 30, 2)
            goal = 2048 + (100 if (k // 50) % 2 else 0)
            for dxl_id in range(1, 21):
                sync.addParam(dxl_id, [goal & 0xFF, goal >> 8])
            assert sync.txPacket() == sdk.COMM_SUCCESS
            assert ph.bulkReadTx(port, br.param, len(br.param)) == sdk.COMM_SUCCESS
            assert br.rxPacket() == sdk.COMM_SUCCESS
        return cycles / (time.perf_counter() - t0)


def sim_cycles_per_second(cycles: int) -> float:
    """`sim.step(8)` (one 8 ms cycle) per wall second, goals set from Python as the bus would."""
    sim = hsl.Sim(noise=False)
    t0 = time.perf_counter()
    for k in range(cycles):
        sim.set_goals([(100 if (k // 50) % 2 else 0) * 2 * 3.141592653589793 / 4096] * 20)
        sim.step(8)
    return cycles / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reads", type=int, default=2000)
    ap.add_argument("--cycles", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    if a.reads < 1 or a.cycles < 1 or a.repeats < 1:
        ap.error("--reads, --cycles and --repeats must be >= 1")
    print(f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}")
    med, p99 = [], []
    for _ in range(a.repeats):
        lat = sorted(read_latencies(a.reads))
        med.append(statistics.median(lat))
        p99.append(lat[int(0.99 * (len(lat) - 1))])
    print(f"READ round trip over the pty: median {statistics.median(med) * 1e6:.0f} us, "
          f"p99 {statistics.median(p99) * 1e6:.0f} us (medians of {a.repeats} x {a.reads} reads)")
    bus, alone = [], []
    for _ in range(a.repeats):
        bus.append(bus_cycles_per_second(a.cycles))
        alone.append(sim_cycles_per_second(a.cycles))
    b, s = statistics.median(bus), statistics.median(alone)
    print(f"lockstep Darwin-OP cycle (SYNC_WRITE 20 goals + BULK_READ 23 devices, 8 steps): {b:.0f} cycles/s "
          f"({b * 0.008:.1f}x real time); sim.step(8) alone: {s:.0f} cycles/s; ratio bus/alone {b / s:.2f} "
          f"(medians of {a.repeats} x {a.cycles} cycles)")


if __name__ == "__main__":
    main()
