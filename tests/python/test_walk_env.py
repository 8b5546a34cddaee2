"""The Gymnasium environment hsl/Walk-v0: velocity-command following on the walking engine."""

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import hsl  # noqa: E402,F401  (registers the environments)
from gymnasium.utils.env_checker import check_env  # noqa: E402

ZERO = np.zeros(20, dtype=np.float32)


def rollout(env, seed, steps, action=ZERO, command=(0.3, 0.0, 0.0)):
    obs, info = env.reset(seed=seed, options={"command": command})
    x0 = env.unwrapped.sim.base_position.copy()
    out = [obs]
    rewards = []
    terminated = False
    for _ in range(steps):
        obs, r, terminated, truncated, info = env.step(action)
        out.append(obs)
        rewards.append(r)
        if terminated or truncated:
            break
    return np.array(out), np.array(rewards), terminated, env.unwrapped.sim.base_position - x0


def test_registered_and_check_env_passes():
    assert "hsl/Walk-v0" in gym.envs.registry
    env = gym.make("hsl/Walk-v0", max_episode_seconds=1.0, render_mode="rgb_array", width=96, height=72)
    check_env(env.unwrapped)
    assert env.observation_space.shape == (45,) and env.action_space.shape == (20,)
    assert env.metadata["render_fps"] == 25  # one frame per 40 ms action
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (72, 96, 3) and img.dtype == np.uint8


def test_zero_residual_walks_at_the_command():
    # The engine's own walk: measured 1.157 m forward (4 s, nominal robot) and 1.04-1.19 m over seeds 0-3
    # with randomization, lateral < 0.15 m, mean reward 1.48-1.56 of at most 2.5. With the MRL-HSL config.ini's
    # [hsl Walking] extensions (swing lift-off, compliance compensation), seed 0: 1.117 m, mean reward 1.705
    # (nominal) and 1.145 m, lateral 0.148 m, 1.631 (randomized).
    for randomize in (False, True):
        env = gym.make("hsl/Walk-v0", randomize=randomize)
        obs, rewards, terminated, moved = rollout(env, seed=0, steps=100)
        assert not terminated, f"fell (randomize={randomize})"
        assert 0.95 < moved[0] < 1.3 and abs(moved[1]) < 0.2, moved
        assert 1.35 < rewards.mean() < 1.85, rewards.mean()
        assert all(env.observation_space.contains(o) for o in obs)
        np.testing.assert_allclose(obs[-1][34:37], [0.3, 0.0, 0.0], atol=1e-6)  # the command is observed


def test_a_bad_residual_falls_and_terminates():
    env = gym.make("hsl/Walk-v0", randomize=False)
    a = ZERO.copy()
    a[10] = a[11] = -1.0  # hip pitches forward, ankles back: measured to fall after 1.2 s
    a[14] = a[15] = 1.0
    _, rewards, terminated, _ = rollout(env, seed=0, steps=250, action=a)
    assert terminated and len(rewards) < 100


def test_deterministic_per_seed_and_randomization_switches_off():
    env = gym.make("hsl/Walk-v0")
    a, ra, _, _ = rollout(env, seed=5, steps=20)
    b, rb, _, _ = rollout(gym.make("hsl/Walk-v0"), seed=5, steps=20)
    assert a.tobytes() == b.tobytes() and ra.tobytes() == rb.tobytes()
    c, _, _, _ = rollout(env, seed=6, steps=20)
    assert not np.array_equal(a, c)  # another robot, floor, latency and noise
    # without randomization the seed changes nothing for a given command (exact sensors, nominal robot)
    off = gym.make("hsl/Walk-v0", randomize=False)
    d, _, _, _ = rollout(off, seed=5, steps=20)
    e, _, _, _ = rollout(off, seed=6, steps=20)
    assert d.tobytes() == e.tobytes()
    # commands drawn from command_range when not given
    obs, _ = off.reset(seed=1)
    lo, hi = np.array(off.unwrapped.command_range).T
    assert np.all((lo <= obs[34:37]) & (obs[34:37] <= hi))


@pytest.mark.filterwarnings("ignore:.*render_mode=.ansi.")
def test_bad_arguments_are_refused_by_name():
    with pytest.raises(ValueError, match="render_mode"):
        gym.make("hsl/Walk-v0", render_mode="ansi")
    with pytest.raises(ValueError, match="command_range"):
        gym.make("hsl/Walk-v0", command_range=((0, 1), (0, 1)))
    with pytest.raises(ValueError, match="mass"):
        gym.make("hsl/Walk-v0", mass=1.5)
    with pytest.raises(ValueError, match="weights"):
        gym.make("hsl/Walk-v0", weights={"speed": 1.0})
    env = gym.make("hsl/Walk-v0")
    with pytest.raises(ValueError, match="command"):
        env.reset(seed=0, options={"command": (0.1, 0.0)})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.zeros(19, dtype=np.float32))


def test_stable_baselines3_make_vec_env():
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env("hsl/Walk-v0", n_envs=2, seed=0, env_kwargs={"max_episode_seconds": 0.4})
    obs = venv.reset()
    assert obs.shape == (2, 45)
    venv.step(np.zeros((2, 20), dtype=np.float32))
    frames = venv.get_images()
    assert len(frames) == 2 and frames[0].ndim == 3
    del sb3


def test_randomized_robot_files_scale_the_masses_and_the_friction(tmp_path):
    from hsl.envs.walk import _count_inertials, robot_files

    n = _count_inertials()
    nominal = hsl.Sim(noise=False)
    urdf, config = robot_files(tmp_path, np.full(n, 1.1), 1.5)
    heavy = hsl.Sim.from_urdf(urdf, config=config, noise=False)
    assert heavy.total_mass == pytest.approx(1.1 * nominal.total_mass, rel=1e-9)
    assert "friction = 0.9" in config.read_text()  # the built-in 0.6, x 1.5
    # unscaled files are the built-in robot: the same standing after 0.3 s
    same = hsl.Sim.from_urdf(*robot_files(tmp_path, np.ones(n), 1.0), noise=False)
    nominal.step(300)
    same.step(300)
    np.testing.assert_allclose(same.base_position, nominal.base_position, atol=1e-9)


def test_the_task_arguments_are_keyword_only():
    from hsl.envs.walk import WalkEnv

    with pytest.raises(TypeError):
        WalkEnv("darwin", 5.0)  # max_episode_seconds by position: refused, not taken for render_mode
    assert WalkEnv("darwin", max_episode_seconds=5.0).task.max_steps == 125
