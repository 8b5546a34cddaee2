"""Shared fixtures of the Python tests: seeded generators and random joint vectors within limits."""

import pathlib
import sys
import threading
import time

import numpy as np
import pytest

from hsl import kin

ROOT = pathlib.Path(__file__).resolve().parents[2]
ASSETS = ROOT / "assets" / "robots" / "mrl_hsl"


def wrap(x):
    """Angles wrapped into [-pi, pi) [rad]."""
    return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi


def random_q(rng, chain, n):
    """(n, dof) servo angles uniform within the joint limits of `chain` [rad]."""
    m = kin.default_model()
    ids = np.array(m.chain_joint_ids(chain))
    lo, hi = m.joint_limits[ids - 1].T
    return rng.uniform(lo, hi, size=(n, len(ids)))


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


def stamps_inside_call(call, every=100):
    """Runs `call()` while a Python thread spins, and returns (stamps, duration [s]): the spinner's timestamps
    taken strictly inside the call, a few switch intervals away from its ends (where the GIL changes hands
    anyway). A call that holds the GIL leaves (almost) none; one that releases it leaves many."""
    stamps = []
    done = threading.Event()

    def spin():
        k = 0
        while not done.is_set():
            k += 1
            if k % every == 0:
                stamps.append(time.perf_counter())

    t = threading.Thread(target=spin)
    t.start()
    while not stamps:  # the spinner is running
        time.sleep(0.001)
    t0 = time.perf_counter()
    try:
        call()
    finally:
        t1 = time.perf_counter()
        done.set()
        t.join()
    m = 4 * sys.getswitchinterval() + 0.002
    assert t1 - t0 > 3 * m, f"the call took {t1 - t0:.3f} s, too short to tell"
    return [s for s in stamps if t0 + m < s < t1 - m], t1 - t0
