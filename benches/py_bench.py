"""Speed of the Python binding (a benchmark script, not a test).

    python benches/py_bench.py [--n 1000000] [--repeats 7] [--steps 2000]

1. Batched leg IK from Python: N sole poses (numpy in) -> N joint vectors + status (numpy out),
   nearest branch to one reference, over all cores; median over repeats, in M solves/s. Also the
   single-threaded figure, the figures with preallocated ``out=`` arrays (no fresh 48 MB result
   array per call, whose first-touch page faults cost about a third of the time here), and the
   batched FK for comparison.
2. Sim.step(1) per-call overhead: the median time of one `sim.step(1)` call from Python against the
   time per step inside one `sim.step(n)` call (the Rust step loop, no Python in between), on the
   same deterministic trajectory. The difference is what crossing into Python costs per call; as it
   is far below the step's own run-to-run noise, `sim.step(0)` (argument parsing, borrow, GIL release
   and re-acquire, no physics) measures the crossing alone.
"""

import argparse
import os
import statistics
import time

# numpy's BLAS threads would spin on the cores the IK threads need.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import hsl  # noqa: E402
from hsl import kin  # noqa: E402


def median_time(fn, repeats, cpu=None):
    """Median wall time of fn() [s]; with a list `cpu`, appends the median process CPU time too."""
    times, cpus = [], []
    for _ in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    if cpu is not None:
        cpu.append(statistics.median(cpus))
    return statistics.median(times)


def bench_ik(n, repeats):
    m = kin.default_model()
    ids = np.array(m.chain_joint_ids("r_leg"))
    lo, hi = m.joint_limits[ids - 1].T
    q = np.random.default_rng(1).uniform(lo, hi, size=(n, 6))
    poses = kin.leg_fk(q)
    ref = q[0]
    kin.leg_ik(poses[:1000], near=ref)  # warm up
    t_fk = median_time(lambda: kin.leg_fk(q), repeats)
    cpu = []
    t_1 = median_time(lambda: kin.leg_ik(poses, near=ref, threads=1), repeats, cpu)
    t_all = median_time(lambda: kin.leg_ik(poses, near=ref), repeats)
    q_out, st_out = np.empty((n, 6)), np.empty(n, dtype=np.uint8)
    t_out = median_time(lambda: kin.leg_ik(poses, near=ref, out=(q_out, st_out)), repeats)
    t_out1 = median_time(lambda: kin.leg_ik(poses, near=ref, threads=1, out=(q_out, st_out)), repeats)
    # the same batch in f32 arithmetic (f64 in and out; accuracy in LegIk::solve_batch_flat_f32)
    f32 = dict(near=ref, precision="f32", out=(q_out, st_out))
    t_out1_f32 = median_time(lambda: kin.leg_ik(poses, threads=1, **f32), repeats)
    t_out_f32 = median_time(lambda: kin.leg_ik(poses, **f32), repeats)
    print(f"leg FK, batched (1 thread):        {n / t_fk / 1e6:7.2f} M/s   (median of {repeats}, N = {n})")
    print(f"leg IK, batched, 1 thread:         {n / t_1 / 1e6:7.2f} M solves/s")
    print(f"leg IK, batched, all cores:        {n / t_all / 1e6:7.2f} M solves/s")
    print(f"leg IK, batched, out= arrays, 1 thread: {n / t_out1 / 1e6:5.2f} M solves/s   (results written in place)")
    print(f"leg IK, batched, out= arrays, all cores:{n / t_out / 1e6:6.2f} M solves/s")
    print(f"leg IK, f32, out= arrays, 1 thread: {n / t_out1_f32 / 1e6:6.2f} M solves/s")
    print(f"leg IK, f32, out= arrays, all cores:{n / t_out_f32 / 1e6:6.2f} M solves/s")
    print(f"leg IK, 1 thread, per CPU second:  {n / cpu[0] / 1e6:7.2f} M solves/s   (independent of other load)")
    print(f"machine load average during the run: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")


def bench_step(steps, repeats):
    sim = hsl.Sim(noise=False)
    many, single = [], []
    for _ in range(repeats):
        # Both variants run the same deterministic trajectory (reset, settle 200 steps), alternated so
        # that load from other processes hits them alike.
        sim.reset(seed=0)
        sim.step(200)
        t0 = time.perf_counter()
        sim.step(steps)
        many.append((time.perf_counter() - t0) / steps)
        sim.reset(seed=0)
        sim.step(200)
        t0 = time.perf_counter()
        for _ in range(steps):
            sim.step(1)
        single.append((time.perf_counter() - t0) / steps)
    t_many, t_single = statistics.median(many), statistics.median(single)
    print(f"Sim.step(n) per step (Rust loop):  {t_many * 1e6:8.2f} us   ({1 / t_many:,.0f} steps/s, dt = {sim.dt} s)")
    print(f"Sim.step(1) per call from Python:  {t_single * 1e6:8.2f} us")
    print(f"per-call overhead of Sim.step(1):  {(t_single - t_many) * 1e6:8.2f} us "
          f"({(t_single / t_many - 1) * 100:+.1f} %)")
    # The crossing alone: the same call path with no physics.
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step(0)
    print(f"Sim.step(0) per call (pure call + GIL release overhead): {(time.perf_counter() - t0) / steps * 1e6:6.2f} us")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--skip-sim", action="store_true")
    args = ap.parse_args()
    bench_ik(args.n, args.repeats)
    if not args.skip_sim:
        bench_step(args.steps, args.repeats)


if __name__ == "__main__":
    main()
