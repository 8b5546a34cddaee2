"""A gait-parameter sweep fanned out as Ray tasks: the Darwin-OP walk's ``period_time`` x the forward command,
the distance the robot walks in 4 s, gathered as numpy arrays.

Each task builds its own :class:`hsl.Sim` from a small picklable description (:class:`SimSpec`: seed, timestep,
noise) and its own :class:`hsl.motion.Walker`, so nothing but a few numbers crosses the network; the results
are deterministic, so the sweep on Ray equals the same sweep run serially in one process bit for bit
(``tests/python/test_ray.py`` checks it). A :class:`hsl.Sim` pickles too (its full state), for shipping a
prepared robot to tasks (``ray.put(sim)``) or branching rollouts.

Run it on the local machine (Ray starts a local cluster; needs ``pip install ray``)::

    python examples/ray_sweep.py                           # 5 periods x 4 commands, every local core
    python examples/ray_sweep.py --num-cpus 2 --seconds 2
    python examples/ray_sweep.py --serial                  # the same sweep in this process, for comparison

and on a running multi-node cluster unchanged, by its address (every node needs hsl installed)::

    python examples/ray_sweep.py --address ray://head-node:10001
    python examples/ray_sweep.py --address auto            # from a node of the cluster
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from typing import Optional, Sequence

import numpy as np

import hsl
from hsl.motion import Walker, WalkParams

#: Columns of a result row.
COLUMNS = ("dx [m]", "dy [m]", "chest height [m]")


@dataclasses.dataclass(frozen=True)
class SimSpec:
    """What a task needs to build its simulation: a few numbers, cheap to pickle and ship."""

    seed: int = 0
    dt: Optional[float] = None
    noise: bool = True

    def build(self) -> hsl.Sim:
        return hsl.Sim(seed=self.seed, dt=self.dt, noise=self.noise)


def walk(spec: SimSpec, period_time: float, vx: float, seconds: float = 4.0, settle: float = 1.0) -> np.ndarray:
    """Walks the Darwin-OP gait with ``period_time`` [s] at the forward command ``vx`` [m/s] for ``seconds`` after
    ``settle`` [s] of standing; returns (3,): the chest's displacement over the walk dx, dy [m] (world) and its
    final height [m] (below ~0.2 m: the robot fell)."""
    sim = spec.build()
    params = WalkParams("darwin")
    params.period_time = period_time
    walker = Walker(params=params, settle=settle)
    walker.command(vx)
    walker.start()
    walker.step(sim, int(round(settle / sim.dt)))
    p0 = sim.base_position
    walker.step(sim, int(round(seconds / sim.dt)))
    p1 = sim.base_position
    return np.array([p1[0] - p0[0], p1[1] - p0[1], p1[2]])


def sweep_serial(spec: SimSpec, periods: Sequence[float], vxs: Sequence[float], **kw) -> np.ndarray:
    """(len(periods), len(vxs), 3) results of :func:`walk`, one after the other in this process."""
    return np.array([[walk(spec, p, v, **kw) for v in vxs] for p in periods])


def sweep_ray(spec: SimSpec, periods: Sequence[float], vxs: Sequence[float], **kw) -> np.ndarray:
    """:func:`sweep_serial` as one Ray task per grid point (``ray.init`` first); results gathered in grid order."""
    import ray
    from ray import cloudpickle

    if __name__ != "__main__":
        # Imported as a module (a test, a notebook): ship this module's functions by value, so that workers
        # need hsl installed but not this file.
        cloudpickle.register_pickle_by_value(sys.modules[__name__])
    task = ray.remote(num_cpus=1)(walk)
    refs = [[task.remote(spec, p, v, **kw) for v in vxs] for p in periods]
    return np.array([ray.get(row) for row in refs])


def main(argv: Optional[Sequence[str]] = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--address", default=None, help="Ray cluster address (default: start a local cluster)")
    ap.add_argument("--num-cpus", type=int, default=None, help="CPUs of the local cluster (default: every core)")
    ap.add_argument("--periods", type=float, nargs="+", default=[0.5, 0.55, 0.6, 0.65, 0.7], help="period_time [s]")
    ap.add_argument("--vx", type=float, nargs="+", default=[0.0, 0.1, 0.2, 0.3], help="forward command [m/s]")
    ap.add_argument("--seconds", type=float, default=4.0, help="walking time [s]")
    ap.add_argument("--settle", type=float, default=1.0, help="standing time before the walk [s]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--serial", action="store_true", help="run the sweep in this process instead")
    args = ap.parse_args(argv)
    spec = SimSpec(seed=args.seed)
    kw = dict(seconds=args.seconds, settle=args.settle)
    t0 = time.perf_counter()
    if args.serial:
        res = sweep_serial(spec, args.periods, args.vx, **kw)
    else:
        import ray

        ray.init(address=args.address, num_cpus=args.num_cpus if args.address is None else None)
        t0 = time.perf_counter()
        res = sweep_ray(spec, args.periods, args.vx, **kw)
    wall = time.perf_counter() - t0
    print(f"distance walked in {args.seconds:g} s [m] (rows: period_time [s], columns: vx [m/s]); "
          f"{res.shape[0] * res.shape[1]} walks in {wall:.2f} s")
    print("period  " + "".join(f"{v:>9.2f}" for v in args.vx))
    for p, row in zip(args.periods, res):
        print(f"{p:6.3f}  " + "".join(f"{d:9.3f}" if z > 0.2 else "     fell" for d, z in zip(row[:, 0], row[:, 2])))


if __name__ == "__main__":
    main()
