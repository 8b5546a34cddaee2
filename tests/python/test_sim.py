"""The simulator through Python: physics, named access, copies, determinism, threads, recording."""

import math
import subprocess
import sys
import threading

import numpy as np
import pytest

import hsl
from conftest import ASSETS, ROOT, stamps_inside_call

MASS = 6.57269  # [kg] total mass of the built-in robot (tests/robot_model.rs)
G = 9.80665  # [m/s^2]
TWO_PI_OVER_4096 = 2 * math.pi / 4096


@pytest.fixture(scope="module")
def standing():
    """The built-in robot after 1.5 s of standing still at the zero pose."""
    sim = hsl.Sim(noise=False)  # exact sensors: this checks physics
    sim.step(int(round(1.5 / sim.dt)))
    return sim


def test_standing_weight_is_on_the_fsrs(standing):
    sim = standing
    assert abs(sim.total_mass - MASS) < 1e-3
    fsr = sim.fsr
    assert fsr.shape == (2, 4)
    assert (fsr >= 0).all()
    total = 0.0
    for _ in range(50):  # average over 50 steps to smooth contact jitter
        sim.step(1)
        total += sim.fsr.sum()
    total /= 50
    assert abs(total - MASS * G) < 0.02 * MASS * G, f"FSRs carry {total:.3f} N, weight {MASS * G:.3f} N"
    # Both feet carry load.
    assert (sim.fsr.sum(axis=1) > 0.2 * MASS * G).all()


def test_imu_reads_gravity_at_rest(standing):
    a = standing.imu_accel
    assert a.shape == (3,)
    assert abs(np.linalg.norm(a) - G) < 0.02 * G
    assert a[2] > 0.98 * G  # +z up, upright
    assert np.abs(standing.imu_gyro).max() < 0.05
    raw = standing.imu_accel_raw
    assert raw.shape == (3,) and raw.dtype.kind in "iu"


def test_named_access_and_units():
    sim = hsl.Sim()
    assert len(sim.joint_names) == 20 and sim.joint_names[13] == "l_knee"
    knee = sim.joint("l_knee")
    assert knee.id == 14 and knee.name == "l_knee"
    assert sim.joint(14).name == "l_knee"
    pan = sim.joint("head_pan")
    pan.goal = 0.3
    assert abs(sim.goal[18] - 0.3) < TWO_PI_OVER_4096
    assert pan.goal_ticks == 2048 + round(0.3 / TWO_PI_OVER_4096)
    sim.set_goal("head_tilt", 2048 + 100, unit="ticks")
    assert abs(sim.joint(20).goal - 100 * TWO_PI_OVER_4096) < 1e-12
    sim.set_goal(19, 0.3)  # by ID, in rad
    sim.step(int(round(1.0 / sim.dt)))
    # The unloaded head servo reaches its goal within a few ticks.
    assert abs(pan.q - 0.3) < 4 * TWO_PI_OVER_4096, pan.q
    assert abs(sim.q[18] - pan.q) < 1e-12
    # The encoder is the quantised position: ticks and radians agree.
    assert abs(pan.ticks - 2048 - pan.encoder_q / TWO_PI_OVER_4096) < 1e-9
    assert abs(pan.encoder_q - pan.q) <= TWO_PI_OVER_4096
    with pytest.raises(ValueError):
        sim.set_goal("head_pan", 0.1, unit="degrees")
    knee.goal_ticks = 2148
    assert sim.goal_ticks[13] == 2148 and abs(knee.goal - 100 * TWO_PI_OVER_4096) < 1e-12
    assert sim.joint(np.int64(14)).name == "l_knee"  # numpy integers are IDs too
    assert sim.joint_ids == list(range(1, 21))
    assert knee.index == 13 and sim.joint("r_shoulder_pitch").index == 0


def test_arrays_are_copies():
    sim = hsl.Sim()
    q = sim.q
    q_before = q.copy()
    q[:] = 123.0
    assert not np.array_equal(sim.q, q)
    sim.step(20)
    np.testing.assert_array_equal(sim.q.shape, (20,))
    t0 = sim.time
    a = sim.q
    sim.step(5)
    assert sim.time > t0
    assert not np.shares_memory(a, sim.q)
    assert q_before.shape == (20,)


def run_seeded(seed, steps=300):
    sim = hsl.Sim(seed=seed)
    goals = np.zeros(20)
    goals[18] = 0.4
    sim.set_goals(goals)
    sim.step(steps)
    return np.concatenate([sim.q, sim.qd, sim.imu_accel, sim.fsr.ravel()])


def test_reset_is_deterministic():
    sim = hsl.Sim(seed=7)
    sim.step(200)
    a = np.concatenate([sim.q, sim.qd])
    sim.reset()  # same seed
    assert sim.time == 0.0
    sim.step(200)
    b = np.concatenate([sim.q, sim.qd])
    np.testing.assert_array_equal(a, b)
    sim.reset(seed=8)
    assert sim.seed == 8


def test_two_sims_in_two_threads_match_sequential():
    sequential = [run_seeded(1), run_seeded(2)]
    out = [None, None]

    def work(i):
        out[i] = run_seeded(i + 1)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(sequential, out):
        np.testing.assert_array_equal(a, b)


def test_step_releases_the_gil():
    sim = hsl.Sim()
    # one call, several hundred ms of Rust
    inside, duration = stamps_inside_call(lambda: sim.step(int(round(2.0 / sim.dt))), every=200)
    # Had the call held the GIL, the other thread could not have run at all inside it.
    assert len(inside) > 10, (len(inside), duration)


def test_recording_reads_back_with_mcap(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    path = tmp_path / "run.mcap"
    sim = hsl.Sim()
    with sim.record(path) as rec:
        sim.step(100)
        assert rec.path == str(path)
    topics = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            topics.setdefault(channel.topic, []).append(decoded)
    assert "/joint_states" in topics and "/imu" in topics
    js = topics["/joint_states"]
    assert len(js) >= 50
    last = js[-1]
    # The recording's joint order is the model's; match by name against the live state.
    assert sorted(last.name) == sorted(sim.joint_names)
    for name, q in zip(last.name, last.position):
        assert abs(q - sim.joint(name).q) < 1e-9, name
    assert last.header.stamp.sec * 1e9 + last.header.stamp.nanosec == pytest.approx(sim.time * 1e9, abs=1e3)
    imu = topics["/imu"][-1]
    assert abs(imu.linear_acceleration.z) > 5.0
    assert "/tf" in topics and "/robot_description" in topics
    # The file is finished: closing again is harmless, and recording on reopens a new file.
    rec.close()


def test_missing_urdf_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError) as info:
        hsl.Sim.from_urdf(tmp_path / "missing.urdf")
    assert isinstance(info.value, hsl.SimError)
    assert isinstance(info.value, hsl.HslError)


def test_from_urdf_loads_the_builtin_files():
    sim = hsl.Sim.from_urdf(ASSETS / "robot.urdf", config=ASSETS / "robot.toml")
    assert sim.joint_names == hsl.Sim().joint_names
    assert abs(sim.total_mass - MASS) < 1e-3


def test_unknown_joints_raise():
    sim = hsl.Sim()
    with pytest.raises(hsl.SimError):
        sim.joint("tail")
    with pytest.raises(hsl.SimError):
        sim.joint(99)


def test_fig5_example_writes_its_png(tmp_path):
    out = tmp_path / "fig5.png"
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "fig5_tracking.py"), "--seconds", "1.0", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    assert "worst tracking error" in r.stdout
