"""examples/ray_sweep.py on a local Ray cluster (2 CPUs): the sweep's results equal the same sweep run serially
in this process, bit for bit. Ray is in requirements-test.txt, so the suite runs it; a bare ``pytest`` without
Ray installed skips it."""

import importlib.util
import pathlib
import sys

import numpy as np
import pytest

ray = pytest.importorskip("ray")

EXAMPLE = pathlib.Path(__file__).resolve().parents[2] / "examples" / "ray_sweep.py"


def _example():
    spec = importlib.util.spec_from_file_location("ray_sweep", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["ray_sweep"] = mod  # (dataclasses look their module up while being made)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_the_sweep_on_ray_equals_the_serial_sweep(local_ray):
    m = _example()
    spec = m.SimSpec(seed=3)
    periods, vxs = [0.55, 0.65], [0.0, 0.25]
    kw = dict(seconds=2.0, settle=0.3)
    on_ray = m.sweep_ray(spec, periods, vxs, **kw)
    serial = m.sweep_serial(spec, periods, vxs, **kw)
    assert on_ray.shape == (2, 2, 3) and on_ray.dtype == np.float64
    assert on_ray.tobytes() == serial.tobytes()
    # the sweep measures something: walking forward moves the chest forward, standing in place less so
    assert np.all(on_ray[:, 1, 0] > on_ray[:, 0, 0] + 0.005), on_ray[..., 0]
    assert np.all(on_ray[..., 2] > 0.2)  # nobody fell


def test_a_pickled_sim_ships_to_a_task_and_continues_bit_for_bit(local_ray):
    import hsl

    sim = hsl.Sim(seed=9)
    sim.set_goal("l_knee", 0.3)
    sim.step(50)

    @ray.remote
    def advance(s, n):
        s.step(n)
        return s.state()

    remote = ray.get(advance.remote(sim, 40))
    sim.step(40)
    assert remote == sim.state()
