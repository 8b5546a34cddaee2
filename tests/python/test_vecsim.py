"""hsl.VecSim: N sims in one process, each equal to a lone Sim of its seed bit for bit for any thread count;
batched numpy in and out; bad input named; errors of one env name it; picklable envs."""

import pickle
import threading
import time

import numpy as np
import pytest

import hsl

N = 4
SEED = 21


def _goals(n, c):
    """(n, 20) goals [rad], ID order, different per env and control step."""
    g = np.zeros((n, 20))
    a = 0.05 * (np.arange(n) + 1.0) * np.sin(0.3 * c)
    g[:, 13] = 2 * a  # l_knee (ID 14)
    g[:, 12] = -2 * a  # r_knee (ID 13)
    g[:, 10] = -a
    g[:, 11] = a
    return g


def _reads(v):
    return [v.joint_positions(), v.joint_velocities(), v.efforts(), v.imu(), v.fsr(), v.base_pose(), v.times(),
            v.encoder_ticks()]


def _run_vec(threads):
    v = hsl.VecSim(N, seed=SEED, threads=threads)
    for c in range(6):
        v.set_goals(_goals(N, c))
        v.step(10)
    return v


def test_shapes_dtypes_and_names():
    v = hsl.VecSim(3, seed=1)
    assert len(v) == v.num_envs == 3 and v.num_joints == 20 and v.dt == 1e-3
    assert v.joint_ids == list(range(1, 21)) and len(v.joint_names) == 20
    assert list(v.seeds) == [1, 2, 3] and v.seeds.dtype == np.uint64
    v.step(5)
    for a, shape in zip(_reads(v), [(3, 20), (3, 20), (3, 20), (3, 6), (3, 2, 4), (3, 7), (3,), (3, 20)]):
        assert a.shape == shape
    assert v.encoder_ticks().dtype == np.int32 and v.joint_positions().dtype == np.float64
    np.testing.assert_allclose(v.times(), 0.005)
    # standing: the chest's quaternion is unit, the IMU feels gravity (within its noise and bias) on z
    v.step(200)
    assert np.allclose(np.linalg.norm(v.base_pose()[:, 3:], axis=1), 1.0)
    assert np.all(np.abs(v.imu()[:, 2] - 9.81) < 0.8) and np.all(np.abs(v.imu()[:, :2]) < 1.5)
    assert v.threads >= 1
    v.threads = 1
    assert v.threads == 1


def test_each_env_equals_a_lone_sim_for_any_thread_count():
    one, two = _run_vec(1), _run_vec(2)
    for a, b in zip(_reads(one), _reads(two)):
        assert a.tobytes() == b.tobytes()
    assert one.state(0) != one.state(1)
    for i in range(N):
        s = hsl.Sim(seed=SEED + i)
        for c in range(6):
            s.set_goals(_goals(N, c)[i])
            s.step(10)
        assert s.state() == one.state(i), f"env {i}"
        assert s.q.tobytes() == one.joint_positions()[i].tobytes()
        assert np.concatenate([s.imu_accel, s.imu_gyro]).tobytes() == one.imu()[i].tobytes()
        assert s.fsr.tobytes() == one.fsr()[i].tobytes()
        assert s.base_pose.tobytes() == one.base_pose()[i].tobytes()
        assert s.encoder_ticks.tobytes() == one.encoder_ticks()[i].tobytes()


def test_goals_in_ticks_and_per_env_step_counts():
    v = hsl.VecSim(2, seed=0, threads=2)
    t = np.full((2, 20), 2048)
    t[1, 13] = 2048 + 100
    v.set_goals(t, unit="ticks")
    assert v.sim(1).goal_ticks[13] == 2148 and v.sim(0).goal_ticks[13] == 2048
    v.step(np.array([3, 7]))
    np.testing.assert_allclose(v.times(), [0.003, 0.007])
    v.step([0, 2])
    np.testing.assert_allclose(v.times(), [0.003, 0.009])


def test_bad_arguments_are_argument_errors_naming_them():
    v = hsl.VecSim(4, seed=0)
    with pytest.raises(hsl.ArgumentError, match=r"values: expected shape \[4, 20\], got \[3, 20\]"):
        v.set_goals(np.zeros((3, 20)))
    with pytest.raises(hsl.ArgumentError, match="values: .*dtype"):
        v.set_goals(np.full((4, 20), "a"))
    with pytest.raises(hsl.ArgumentError, match="values"):
        v.set_goals(np.zeros(80))
    with pytest.raises(hsl.ArgumentError, match="unit"):
        v.set_goals(np.zeros((4, 20)), unit="deg")
    with pytest.raises(hsl.ArgumentError, match=r"values\[1, 2\]"):
        t = np.full((4, 20), 2048.0)
        t[1, 2] = 2048.5
        v.set_goals(t, unit="ticks")
    with pytest.raises(hsl.ArgumentError, match=r"indices\[1\] = 4"):
        v.reset([0, 4])
    with pytest.raises(hsl.ArgumentError, match="twice"):
        v.reset([1, 1])
    with pytest.raises(hsl.ArgumentError, match="indices"):
        v.reset([0.5])
    with pytest.raises(hsl.ArgumentError, match="seeds"):
        v.reset([0, 1], seeds=[1])
    with pytest.raises(hsl.ArgumentError, match=r"seeds\[0\]"):
        v.reset([0], seeds=[-1])
    for i in (-1, 4):
        with pytest.raises(hsl.ArgumentError, match=f"i = {i}"):
            v.sim(i)
        with pytest.raises(hsl.ArgumentError, match=f"i = {i}"):
            v.state(i)
    with pytest.raises(hsl.ArgumentError, match="n = 0"):
        hsl.VecSim(0)
    with pytest.raises(hsl.ArgumentError, match="threads"):
        hsl.VecSim(2, threads=0)
    with pytest.raises(hsl.ArgumentError, match="seed"):
        hsl.VecSim(2, seed=-3)
    with pytest.raises(hsl.ArgumentError, match="n"):
        v.step(-1)
    with pytest.raises(hsl.ArgumentError, match=r"n\[2\]"):
        v.step([1, 1, -1, 1])
    with pytest.raises(hsl.ArgumentError, match=r"n: expected shape \[4\]"):
        v.step([1, 1])
    with pytest.raises(hsl.StateMismatchError):
        v.set_state(0, b"not a state")
    np.testing.assert_array_equal(v.times(), 0.0)  # nothing above stepped


def test_a_bad_goal_in_env_3_names_it_and_changes_no_env():
    v = hsl.VecSim(5, seed=0)
    v.set_goals(np.full((5, 20), 0.1))
    before = [v.sim(i).goal for i in range(5)]
    bad = np.full((5, 20), -0.2)
    bad[3, 13] = np.nan
    with pytest.raises(hsl.GoalNotFiniteError, match="env 3") as info:
        v.set_goals(bad)
    assert info.value.env == 3 and "l_knee" in str(info.value)
    bad[3, 13] = 0.0
    bad[1, 0] = 7.0  # beyond the servo's range
    with pytest.raises(hsl.GoalAngleOutOfRangeError, match="env 1") as info:
        v.set_goals(bad)
    assert info.value.env == 1
    for i in range(5):
        np.testing.assert_array_equal(v.sim(i).goal, before[i])


def test_a_diverging_env_is_named_and_the_others_finish():
    v = hsl.VecSim(3, seed=0, threads=2)
    s = v.sim(1)
    s.set_joint_velocities(np.full(20, 1e6))
    v.set_state(1, s.state())
    with pytest.raises(hsl.DivergedError, match="env 1") as info:
        v.step(8)
    assert info.value.env == 1
    t = v.times()
    assert t[0] == t[2] == pytest.approx(0.008) and t[1] < 0.008


def test_reset_some_envs_with_seeds():
    v = hsl.VecSim(3, seed=10)
    v.step(20)
    s0, s2 = v.state(0), v.state(2)
    v.reset([1], seeds=[99])
    assert v.state(1) == hsl.Sim(seed=99).state()
    assert v.state(0) == s0 and v.state(2) == s2 and list(v.seeds) == [10, 99, 12]
    v.reset(seeds=5)
    assert list(v.seeds) == [5, 6, 7]
    assert v.state(2) == hsl.Sim(seed=7).state()
    v.step(3)
    v.reset(2)  # keeps env 2's seed
    assert v.state(2) == hsl.Sim(seed=7).state() and v.times()[0] == pytest.approx(0.003)
    v.reset(np.array([0, 1]), seeds=np.array([3, 4], dtype=np.uint64))
    assert list(v.seeds) == [3, 4, 7]


def test_env_copies_and_the_vecsim_pickle_and_continue_bit_for_bit():
    v = hsl.VecSim(3, seed=4)
    v.set_goals(_goals(3, 1))
    v.step(30)
    env2 = pickle.loads(pickle.dumps(v.sim(2)))  # servos, sensors and their noise streams included
    v2 = pickle.loads(pickle.dumps(v))
    assert isinstance(env2, hsl.Sim) and v2.num_envs == 3 and list(v2.seeds) == [4, 5, 6]
    for c in range(2, 5):
        g = _goals(3, c)
        v.set_goals(g)
        v2.set_goals(g)
        env2.set_goals(g[2])
        v.step(10)
        v2.step(10)
        env2.step(10)
    assert env2.state() == v.state(2)
    assert np.concatenate([env2.imu_accel, env2.imu_gyro]).tobytes() == v.imu()[2].tobytes()
    for a, b in zip(_reads(v), _reads(v2)):
        assert a.tobytes() == b.tobytes()


def test_step_releases_the_gil():
    v = hsl.VecSim(2, seed=0, threads=1)
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=count)
    th.start()
    t0 = time.perf_counter()
    v.step(300)
    t1 = time.perf_counter()
    stop.set()
    th.join()
    during = [t for t in ticks if t0 < t < t1]
    # The counter thread ran during the step: at least a third of the ~1 ms ticks that fit in it.
    assert len(during) >= (t1 - t0) / 0.001 / 3, (len(during), t1 - t0)


def test_envs_on_the_field_with_a_ball_equal_lone_sims_and_pickle():
    """The scene keywords of Sim: each env's ball follows a lone Sim's of its seed bit for bit; set_ball moves
    one env's ball only; a pickled VecSim keeps the field and the balls; no ball is NoBallError."""
    v = hsl.VecSim(2, seed=5, threads=2, field=True, ball=(0.5, 0.0))
    assert v.has_ball
    v.set_ball(1, (0.5, 0.3), velocity=(1.0, 0.0, 0.0))
    lone = hsl.Sim(seed=6, field=True, ball=(0.5, 0.0))
    lone.set_ball((0.5, 0.3), velocity=(1.0, 0.0, 0.0))
    v.step(300)
    lone.step(300)
    p = v.ball_position()
    assert p.shape == (2, 3) and p.dtype == np.float64
    assert np.array_equal(p[1], lone.ball_position) and np.array_equal(v.ball_velocity()[1], lone.ball_velocity)
    assert p[0][0] == pytest.approx(0.5, abs=1e-6), "env 0's ball rests where it was put"
    assert p[1][0] > 0.6, "env 1's ball rolled (sliding into rolling: 0.6 of 1 m/s for a hollow sphere)"
    w = pickle.loads(pickle.dumps(v))
    assert w.has_ball and np.array_equal(w.ball_position(), p)
    w.step(100)
    v.step(100)
    assert np.array_equal(w.ball_position(), v.ball_position())
    with pytest.raises(hsl.NoBallError):
        hsl.VecSim(1).ball_position()
    with pytest.raises(hsl.NoBallError):
        hsl.VecSim(1).set_ball(0, (0.0, 0.0))
    with pytest.raises(hsl.ArgumentError):
        hsl.VecSim(1, goals=True)
    with pytest.raises(hsl.ArgumentError, match="i"):
        v.set_ball(2, (0.0, 0.0))


def test_envs_of_other_models_from_sims_set_sim_raw_reads_and_pickle(tmp_path):
    """VecSim.from_sims: envs of models that differ in mass and friction (hsl/Walk-v0's randomized robot files)
    step on their own model, equal to the lone Sims bit for bit; set_sim swaps one; another layout is refused."""
    from hsl.envs.walk import _count_inertials, robot_files

    k = _count_inertials()
    urdf, config = robot_files(tmp_path, np.full(k, 1.25), 1.4)
    heavy = hsl.Sim.from_urdf(urdf, config=config, seed=8)
    sims = [hsl.Sim(seed=7), heavy, hsl.Sim(seed=9)]
    lone = [pickle.loads(pickle.dumps(s)) for s in sims]
    v = hsl.VecSim.from_sims(sims, threads=2)
    assert list(v.seeds) == [7, 8, 9]
    g = _goals(3, 2)
    v.set_goals(g)
    v.step(200)
    for i, s in enumerate(lone):
        s.set_goals(g[i])
        s.step(200)
        assert v.state(i) == s.state(), f"env {i}"
        assert v.encoder_q()[i].tobytes() == s.encoder_q.tobytes()
        assert v.imu_raw()[i].tolist() == list(s.imu_accel_raw) + list(s.imu_gyro_raw)
    # the heavier robot presses 25 % harder on its feet (its own model is stepped)
    w = v.fsr().sum(axis=(1, 2))
    assert 1.15 < w[1] / w[0] < 1.35, w
    assert v.imu_raw().dtype == np.int32 and np.all((v.imu_raw() >= 0) & (v.imu_raw() < 1024))
    # a copy and a pickle keep each env's own model
    v2 = pickle.loads(pickle.dumps(v))
    assert v2.sim(1).total_mass == pytest.approx(1.25 * hsl.Sim().total_mass, rel=1e-9)
    v.step(20)
    v2.step(20)
    assert all(v.state(i) == v2.state(i) for i in range(3))
    # set_sim: env 1 becomes a fresh nominal robot; other layouts are refused and change nothing
    v.set_sim(1, hsl.Sim(seed=3))
    assert v.times()[1] == 0.0 and v.seeds[1] == 3
    before = v.state(2)
    with pytest.raises(hsl.StateMismatchError, match="time step"):
        v.set_sim(2, hsl.Sim(dt=0.002))
    assert v.state(2) == before
    with pytest.raises(hsl.StateMismatchError, match="env 1"):
        hsl.VecSim.from_sims([hsl.Sim(), hsl.Sim(dt=0.002)])
    with pytest.raises(hsl.ArgumentError, match="sims"):
        hsl.VecSim.from_sims([])
    with pytest.raises(hsl.ArgumentError, match="i"):
        v.set_sim(3, hsl.Sim())
