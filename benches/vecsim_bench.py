#!/usr/bin/env python3
"""Env-steps per second of hsl.VecSim against MuJoCo on the same robot, and the Ray sweep's wall time.

- VecSim: N = 1, 2, 8, 32 standing MRL-HSL robots (the stand scene: servos holding q = 0, 1 ms timestep, sensor
  noise on), stepped on 1 and on 2 threads; env-steps/s = N x steps / wall time, median of ``--repeats`` runs.
- MuJoCo: the same robot (tools/mujoco_model.py: the same URDF and robot.toml, servo-equivalent position
  actuators holding q = 0, implicitfast, the same timestep) with ``mujoco.rollout`` over N initial states
  (standing, after the same settling), on 1 and 2 threads (one MjData per thread).
- Scaling efficiency per core: rate on 2 threads / (2 x rate on 1 thread).
- hsl/Walk-v0 (``--walk``): control steps (40 ms, 5 engine ticks) per wall second of N = 1, 2, 8 walking
  robots, each its own randomized robot: the vectorised env (``WalkVectorEnv``, one VecSim) on 1 and 2 threads
  against N single ``WalkEnv`` stepped one after the other.
- Ray (if installed): examples/ray_sweep.py's sweep (``--ray-tasks`` walks of ``--ray-seconds``) on a local
  cluster of 1 and of 2 CPUs against the same sweep serially in this process, and the overhead per task
  (the wall time of no-op tasks, and of the sweep beyond its serial time).

The machine may be shared: the figures are medians of noisy runs; compare ratios measured in one run.
Build the extension in release first (``maturin develop --release -m crates/hsl-py/Cargo.toml``)::

    python benches/vecsim_bench.py [--repeats 5] [--steps 4000] [--no-ray] [--walk]
                                   [--velocity-products semi-implicit|explicit]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
sys.path.insert(0, os.path.join(ROOT, "examples"))

import hsl  # noqa: E402

NS = (1, 2, 8, 32)


def cpu_model() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        for line in out.splitlines():
            if line.startswith("Model name:"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


def median_rate(run, n_env_steps: int, repeats: int) -> "tuple[float, float]":
    """Median env-steps per wall second and per CPU second (every thread of this process) of `run()` (which
    takes `n_env_steps` env-steps) over `repeats` runs."""
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        run()
        wall.append(n_env_steps / (time.perf_counter() - t0))
        cpu.append(n_env_steps / max(time.process_time() - c0, 1e-9))
    return statistics.median(wall), statistics.median(cpu)


def bench_hsl(n: int, threads: int, steps: int, repeats: int,
              velocity_products: str = "semi-implicit") -> "tuple[float, float]":
    v = hsl.VecSim(n, seed=0, threads=threads, velocity_products=velocity_products)
    v.step(200)  # onto the floor
    k = max(20, steps // n)
    return median_rate(lambda: v.step(k), n * k, repeats)


def bench_mujoco(n: int, threads: int, steps: int, repeats: int) -> "tuple[float, float]":
    import mujoco
    from mujoco import rollout

    import mujoco_model

    m = mujoco_model.build_model(0.001)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    for _ in range(200):  # the same settling
        mujoco.mj_step(m, d)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    s0 = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, s0, spec)
    k = max(20, steps // n)
    init = np.tile(s0, (n, 1))
    ctrl = np.zeros((n, k, m.nu))  # the position actuators hold q = 0
    datas = [mujoco.MjData(m) for _ in range(threads)]
    state = np.empty((n, k, s0.size))
    sens = np.empty((n, k, m.nsensordata))
    with rollout.Rollout(nthread=threads) as r:
        def run():
            r.rollout(m, datas, init, ctrl, state=state, sensordata=sens)

        run()  # warm-up (thread pool)
        return median_rate(run, n * k, repeats)


def bench_walk(n: int, threads: "int | None", repeats: int) -> float:
    """Median control steps per wall second of N walking robots: WalkVectorEnv on `threads` threads, or (None)
    N single WalkEnv stepped one after the other."""
    import gymnasium as gym  # noqa: F401  (registers the envs)
    from hsl.envs.vector import WalkVectorEnv
    from hsl.envs.walk import WalkEnv

    k = max(10, 160 // n)
    cmd = {"command": (0.3, 0.0, 0.0)}
    if threads is None:
        envs = [WalkEnv(max_episode_seconds=600.0) for _ in range(n)]
        for i, e in enumerate(envs):
            e.reset(seed=i, options=cmd)
        zero = np.zeros(20, dtype=np.float32)

        def run():
            for _ in range(k):
                for e in envs:
                    e.step(zero)
    else:
        venv = WalkVectorEnv(n, threads=threads, max_episode_seconds=600.0)
        venv.reset(seed=0, options=cmd)
        zeros = np.zeros((n, 20), dtype=np.float32)

        def run():
            for _ in range(k):
                venv.step(zeros)

    run()  # past the start
    return median_rate(run, n * k, repeats)[0]


def bench_ray(tasks: int, seconds: float, repeats: int) -> dict:
    import ray
    import ray_sweep

    spec = ray_sweep.SimSpec(seed=0)
    periods = list(np.linspace(0.5, 0.7, tasks))
    kw = dict(seconds=seconds, settle=0.2)
    t0 = time.perf_counter()
    serial = ray_sweep.sweep_serial(spec, periods, [0.2], **kw)
    out = {"serial": time.perf_counter() - t0, "tasks": tasks}
    for workers in (1, 2):
        t0 = time.perf_counter()
        ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        out[f"init_{workers}"] = time.perf_counter() - t0

        @ray.remote(num_cpus=1)
        def noop(x):
            return x

        ray.get([noop.remote(i) for i in range(workers)])  # workers up
        walls = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            res = ray_sweep.sweep_ray(spec, periods, [0.2], **kw)
            walls.append(time.perf_counter() - t0)
            assert res.tobytes() == serial.tobytes(), "the Ray sweep differs from the serial sweep"
        out[f"wall_{workers}"] = statistics.median(walls)
        t0 = time.perf_counter()
        ray.get([noop.remote(i) for i in range(200)])
        out[f"noop_{workers}"] = (time.perf_counter() - t0) / 200
        ray.shutdown()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=4000, help="env-steps per timed run")
    ap.add_argument("--no-ray", action="store_true")
    ap.add_argument("--no-mujoco", action="store_true")
    ap.add_argument("--walk", action="store_true", help="also hsl/Walk-v0 vectorised against single envs")
    ap.add_argument("--ray-tasks", type=int, default=4)
    ap.add_argument("--ray-seconds", type=float, default=1.0, help="walking time per task [s]")
    ap.add_argument("--velocity-products", choices=["semi-implicit", "explicit"], default="semi-implicit",
                    help="hsl.VecSim's integration of the Coriolis forces (explicit: as MuJoCo's implicitfast)")
    args = ap.parse_args()
    print(f"CPU: {cpu_model()}, {os.cpu_count()} logical CPUs (shared machine: medians of {args.repeats} runs)")
    print(f"hsl {hsl.__version__}", end="")
    if not args.no_mujoco:
        import mujoco

        print(f", MuJoCo {mujoco.__version__} (mujoco.rollout)", end="")
    print(f"\n\nenv-steps per wall second [per CPU second of this process], standing robot, dt 1 ms, "
          f"hsl's velocity products {args.velocity_products}")
    print(f"{'N':>4} {'hsl 1 thr':>17} {'hsl 2 thr':>17} {'eff/core':>9} {'MuJoCo 1 thr':>17} {'MuJoCo 2 thr':>17} "
          f"{'eff/core':>9} {'hsl/MuJoCo 2 thr':>17}")
    for n in NS:
        h1 = bench_hsl(n, 1, args.steps, args.repeats, args.velocity_products)
        h2 = bench_hsl(n, 2, args.steps, args.repeats, args.velocity_products)
        line = f"{n:>4} {h1[0]:>7.0f} [{h1[1]:>7.0f}] {h2[0]:>7.0f} [{h2[1]:>7.0f}] {h2[0] / (2 * h1[0]):>9.2f}"
        if not args.no_mujoco:
            m1 = bench_mujoco(n, 1, args.steps, args.repeats)
            m2 = bench_mujoco(n, 2, args.steps, args.repeats)
            line += (f" {m1[0]:>7.0f} [{m1[1]:>7.0f}] {m2[0]:>7.0f} [{m2[1]:>7.0f}] {m2[0] / (2 * m1[0]):>9.2f}"
                     f" {h2[0] / m2[0]:>6.2f} [{h2[1] / m2[1]:>6.2f}]")
        print(line, flush=True)
    print("eff/core: wall rate on 2 threads / (2 x wall rate on 1 thread); 1.0 is perfect scaling")
    if args.walk:
        print("\nhsl/Walk-v0: control steps (40 ms) per wall second, N walking robots (randomized), zero action")
        print(f"{'N':>4} {'N x WalkEnv':>12} {'vector 1 thr':>13} {'vector 2 thr':>13} {'eff/core':>9} {'2 thr / single':>15}")
        for n in (1, 2, 8):
            single = bench_walk(n, None, args.repeats)
            v1 = bench_walk(n, 1, args.repeats)
            v2 = bench_walk(n, 2, args.repeats)
            print(f"{n:>4} {single:>12.1f} {v1:>13.1f} {v2:>13.1f} {v2 / (2 * v1):>9.2f} {v2 / single:>15.2f}", flush=True)
    if not args.no_ray:
        try:
            import ray  # noqa: F401
        except ImportError:
            print("\nRay: not installed (pip install ray)")
            return
        r = bench_ray(args.ray_tasks, args.ray_seconds, max(1, args.repeats // 2))
        t = r["tasks"]
        print(f"\nRay sweep: {t} walks of {args.ray_seconds:g} s (+0.2 s settle), results equal to the serial sweep")
        print(f"  serial in-process    {r['serial']:.2f} s")
        for w in (1, 2):
            over = (r[f"wall_{w}"] - r["serial"] / w) / t
            print(f"  Ray, {w} worker{'s' if w > 1 else ' '}      {r[f'wall_{w}']:.2f} s  (ray.init {r[f'init_{w}']:.1f} s; "
                  f"overhead per task {over * 1e3:.0f} ms beyond serial/{w}; no-op task {r[f'noop_{w}'] * 1e3:.2f} ms)")
        print(f"  speed-up 2 workers / 1 worker: {r['wall_1'] / r['wall_2']:.2f}")


if __name__ == "__main__":
    main()
