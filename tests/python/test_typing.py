"""The type stubs agree with what the API returns: mypy accepts correct code written against hsl and rejects
wrong code (a test that could not fail would prove nothing)."""

import subprocess
import sys
import textwrap

import pytest

pytest.importorskip("mypy")

GOOD = textwrap.dedent(
    '''
    import numpy as np
    import hsl
    from hsl import kin

    sim = hsl.Sim(seed=1, noise=False)
    sim.servo("l_knee").p_gain = 64
    sim.set_goal("l_knee", 0.3)
    sim.set_goals(np.zeros(20))
    sim.step(10)
    z: float = float(sim.base_position[2])
    com: np.ndarray = sim.com
    r = kin.leg_ik(kin.leg_fk(np.zeros(6), "left"), "left")
    if r.ok:                                  # a bool for one target
        pass
    st = r.status                             # an IkStatus for one target, an array for a batch
    if isinstance(st, kin.IkStatus):
        name: str = st.name
    batch = kin.leg_ik(np.stack([np.eye(4)] * 3))
    bad_rows: np.ndarray = np.flatnonzero(batch.status != kin.IkStatus.OK)
    vs = hsl.VecSim(4, seed=1, threads=2)
    vs.set_goals(np.zeros((4, 20)))
    vs.step(10)
    vs.step(np.array([1, 0, 2, 3]))
    qs: np.ndarray = vs.joint_positions()
    env0: hsl.Sim = vs.sim(0)
    vs.reset([0, 2], seeds=[5, 6])
    vs.threads = 1
    try:
        sim.step(-1)
    except hsl.ArgumentError as e:
        msg: str = str(e)
    except hsl.HslError:
        pass
    '''
)

BAD = textwrap.dedent(
    '''
    import hsl
    sim = hsl.Sim()
    sim.step("ten")
    '''
)


def _mypy(tmp_path, name, code):
    f = tmp_path / name
    f.write_text(code)
    cache = tmp_path / ".mypy_cache"
    return subprocess.run(
        [sys.executable, "-m", "mypy", "--no-error-summary", "--cache-dir", str(cache), str(f)],
        capture_output=True, text=True, cwd=tmp_path,
    )


def test_mypy_accepts_correct_code_and_rejects_wrong_code(tmp_path):
    good = _mypy(tmp_path, "good.py", GOOD)
    assert good.returncode == 0, good.stdout + good.stderr
    bad = _mypy(tmp_path, "bad.py", BAD)
    assert bad.returncode == 1 and "step" in bad.stdout, bad.stdout + bad.stderr
