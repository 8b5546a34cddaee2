"""The Gymnasium environment hsl/Stand-v0."""

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import hsl  # noqa: E402,F401  (registers the environments)
from gymnasium.utils.env_checker import check_env  # noqa: E402


def test_registered_on_import():
    assert "hsl/Stand-v0" in gym.envs.registry


def test_check_env_passes():
    env = gym.make("hsl/Stand-v0", max_episode_seconds=0.5)
    check_env(env.unwrapped, skip_render_check=True)
    env = gym.make("hsl/Stand-v0", max_episode_seconds=0.5, render_mode="rgb_array")
    check_env(env.unwrapped)  # with the render check


@pytest.mark.filterwarnings("ignore:.*render_mode=.ansi.")
def test_rgb_array_rendering():
    # Stable-Baselines3's make_vec_env passes render_mode="rgb_array"; other modes are refused by name
    env = gym.make("hsl/Stand-v0", render_mode="rgb_array", width=160, height=120)
    assert "rgb_array" in env.metadata["render_modes"] and env.metadata["render_fps"] == 50
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    with pytest.raises(ValueError, match="render_mode"):
        gym.make("hsl/Stand-v0", render_mode="ansi")
    plain = gym.make("hsl/Stand-v0")
    plain.reset(seed=0)
    assert plain.render() is None


def test_seeded_reset_and_standing_reward():
    env = gym.make("hsl/Stand-v0", max_episode_seconds=0.4)
    o1, _ = env.reset(seed=3)
    o2, _ = env.reset(seed=3)
    np.testing.assert_array_equal(o1, o2)
    o3, _ = env.reset(seed=4)
    assert not np.array_equal(o1, o3)
    total, steps, truncated = 0.0, 0, False
    while not truncated:
        obs, r, terminated, truncated, info = env.step(np.zeros(20, dtype=np.float32))
        assert not terminated, "the robot fell while holding its standing pose"
        assert env.observation_space.contains(obs)
        total += r
        steps += 1
    assert steps == 20  # 0.4 s at 20 ms per action
    assert total / steps > 0.9  # upright with little effort


def test_falling_terminates():
    env = gym.make("hsl/Stand-v0", max_episode_seconds=5.0)
    env.reset(seed=0)
    a = np.zeros(20, dtype=np.float32)
    a[10] = a[11] = -1.0  # both hip pitches forward at full offset, knees straight ...
    a[14] = a[15] = 1.0  # ... ankles the other way: the robot tips over
    terminated = False
    for _ in range(250):
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            break
    assert terminated
