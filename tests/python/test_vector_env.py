"""The vectorised hsl/Stand-v0 and hsl/Walk-v0 (gymnasium.make_vec, vector_entry_point) on hsl.VecSim: env i
equals a single env seeded seed + i step for step, autoresets included, for 1 and 2 threads (for Walk-v0 each env
its own randomized robot)."""

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import hsl  # noqa: E402  (registers the environments)
from hsl.envs.vector import StandVectorEnv  # noqa: E402

# 4 control steps per episode: the 12 steps below cross two autoresets per env
KW = dict(max_episode_seconds=0.08, settle_seconds=0.05)


def _actions(rng, n, k):
    return rng.uniform(-1.0, 1.0, size=(k, n, 20)).astype(np.float32)


def test_make_vec_builds_the_vector_env():
    env = gym.make_vec("hsl/Stand-v0", num_envs=8, vectorization_mode="vector_entry_point")
    u = env.unwrapped if hasattr(env, "unwrapped") else env
    assert isinstance(u, StandVectorEnv) and env.num_envs == 8
    assert env.observation_space.shape == (8, 54) and env.action_space.shape == (8, 20)
    assert env.single_observation_space == gym.make("hsl/Stand-v0").observation_space
    assert env.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs, info = env.reset(seed=0)
    assert obs.shape == (8, 54) and obs.dtype == np.float32 and obs in env.observation_space
    assert info["time"].shape == (8,) and info["_time"].all()
    obs, r, term, trunc, info = env.step(env.action_space.sample())
    assert obs in env.observation_space
    assert r.shape == (8,) and term.dtype == bool and trunc.dtype == bool
    assert np.all(r > 0.8)  # standing upright with small efforts
    env.close()


def _check_env_i_equals_a_single_env(venv, make_single, acts, seed):
    """Steps `venv` through `acts` ((k, n, 20)) from ``reset(seed=seed)``, then a single env of `make_single()`
    per i from ``reset(seed=seed + i)`` through the same actions, with gymnasium's next-step autoreset: every
    observation, reward and flag equal bit for bit. Returns the number of autoresets crossed."""
    k, n = acts.shape[:2]
    vobs, _ = venv.reset(seed=seed)
    vs = [(vobs, None, None, None)]
    for t in range(k):
        o, r, te, tr, _ = venv.step(acts[t])
        vs.append((o, r, te, tr))
    resets = 0
    for i in range(n):
        env = make_single()
        o, _ = env.reset(seed=seed + i)
        assert o.tobytes() == vs[0][0][i].tobytes(), f"env {i} reset"
        done = False
        for t in range(k):
            vo, vr, vte, vtr = vs[t + 1]
            if done:  # gymnasium's next-step autoreset: this step resets the env, its action is ignored
                o, _ = env.reset()
                r, te, tr = 0.0, False, False
                resets += 1
            else:
                o, r, te, tr, _ = env.step(acts[t][i])
            assert o.tobytes() == vo[i].tobytes(), f"env {i} step {t}"
            assert (r, te, tr) == (vr[i], vte[i], vtr[i]), f"env {i} step {t}"
            done = te or tr
    return resets


@pytest.mark.parametrize("threads", [1, 2])
def test_env_i_equals_a_single_env_seeded_seed_plus_i(threads):
    n, k = 3, 12
    venv = StandVectorEnv(num_envs=n, threads=threads, **KW)
    acts = _actions(np.random.default_rng(1), n, k)
    resets = _check_env_i_equals_a_single_env(venv, lambda: gym.make("hsl/Stand-v0", **KW).unwrapped, acts, 5)
    assert resets == 2 * n  # the test crossed autoresets in every env


def test_seeds_matter_and_repeat():
    a = StandVectorEnv(num_envs=2, **KW)
    o1, _ = a.reset(seed=7)
    o2, _ = a.reset(seed=7)
    o3, _ = a.reset(seed=8)
    assert o1.tobytes() == o2.tobytes() and o1.tobytes() != o3.tobytes()
    assert o1[0].tobytes() != o1[1].tobytes()
    # seed=8 gives env 0 what seed=7 gave env 1
    assert o3[0].tobytes() == o1[1].tobytes()
    o4, _ = a.reset(seed=[8, None])
    assert o4[0].tobytes() == o3[0].tobytes()


def test_bad_arguments():
    env = StandVectorEnv(num_envs=2, **KW)
    env.reset(seed=0)
    with pytest.raises(hsl.ArgumentError, match="actions"):
        env.step(np.zeros((3, 20)))
    with pytest.raises(hsl.ArgumentError, match="actions"):
        env.step(np.full((2, 20), "x"))
    with pytest.raises(hsl.ArgumentError, match="render_mode"):
        StandVectorEnv(num_envs=2, render_mode="rgb_array")
    with pytest.raises(hsl.ArgumentError, match="num_envs"):
        StandVectorEnv(num_envs=0)
    with pytest.raises(hsl.ArgumentError, match="seed"):
        env.reset(seed=[1, 2, 3])


# hsl/Walk-v0 vectorised: 10 control steps per episode, so 24 steps cross two autoresets per env.
WKW = dict(max_episode_seconds=0.4, settle_seconds=0.2)


def test_walk_make_vec_builds_the_vector_env():
    from hsl.envs.vector import WalkVectorEnv

    env = gym.make_vec("hsl/Walk-v0", num_envs=2, vectorization_mode="vector_entry_point", max_episode_seconds=2.0)
    u = env.unwrapped if hasattr(env, "unwrapped") else env
    assert isinstance(u, WalkVectorEnv) and env.num_envs == 2
    assert env.observation_space.shape == (2, 45) and env.action_space.shape == (2, 20)
    assert env.single_observation_space == gym.make("hsl/Walk-v0").observation_space
    obs, info = env.reset(seed=0, options={"command": (0.3, 0.0, 0.0)})
    assert obs in env.observation_space and info["command"].shape == (2, 3)
    # each env its own randomized robot
    masses = [u.vsim.sim(i).total_mass for i in range(2)]
    assert masses[0] != masses[1]
    xy0 = u.vsim.base_pose()[:, :2].copy()
    rewards = []
    for _ in range(49):
        obs, r, term, trunc, info = env.step(np.zeros((2, 20), dtype=np.float32))
        assert not (term.any() or trunc.any())
        rewards.append(r)
    assert obs in env.observation_space
    # The engines walk (zero residual): measured over seeds 0-3, in 1.96 s at 0.3 m/s, 0.435-0.519 m forward,
    # 0.02-0.11 m sideways, mean reward 1.36-1.49 (of at most 2.5).
    moved = u.vsim.base_pose()[:, :2] - xy0
    assert np.all((0.35 < moved[:, 0]) & (moved[:, 0] < 0.65)) and np.all(np.abs(moved[:, 1]) < 0.2), moved
    assert np.all(np.mean(rewards, axis=0) > 1.25), np.mean(rewards, axis=0)
    env.close()


@pytest.mark.parametrize("threads", [1, 2])
def test_walk_env_i_equals_a_single_walk_env_seeded_seed_plus_i(threads):
    from hsl.envs.vector import WalkVectorEnv

    n, k = 3, 24
    venv = WalkVectorEnv(num_envs=n, threads=threads, **WKW)
    acts = np.random.default_rng(2).uniform(-0.3, 0.3, size=(k, n, 20)).astype(np.float32)
    resets = _check_env_i_equals_a_single_env(venv, lambda: gym.make("hsl/Walk-v0", **WKW).unwrapped, acts, 11)
    assert resets == 2 * n
    venv.close()


def test_walk_vector_bad_arguments():
    from hsl.envs.vector import WalkVectorEnv

    env = WalkVectorEnv(num_envs=2, **WKW)
    with pytest.raises(hsl.ArgumentError, match="reset"):
        env.step(np.zeros((2, 20)))
    env.reset(seed=0)
    with pytest.raises(hsl.ArgumentError, match="actions"):
        env.step(np.zeros((3, 20)))
    with pytest.raises(hsl.ArgumentError, match="render_mode"):
        WalkVectorEnv(num_envs=2, render_mode="rgb_array")
    with pytest.raises(hsl.ArgumentError, match="num_envs"):
        WalkVectorEnv(num_envs=0)
    with pytest.raises(hsl.ArgumentError, match="threads"):
        WalkVectorEnv(num_envs=2, threads=0)
    with pytest.raises(hsl.ArgumentError, match="mass"):
        WalkVectorEnv(num_envs=2, mass=2.0)
    with pytest.raises(hsl.ArgumentError, match="command"):
        env.reset(seed=0, options={"command": (0.1, 0.0)})


def test_the_envs_take_the_simulators_explicit_velocity_products():
    """``velocity_products="explicit"`` reaches every Sim the envs build (single and vectorised, Stand and
    Walk, randomized robots included): the vectorised env still equals the single one bit for bit, and the
    episode differs from the default's (the keyword acted); a bad value is hsl's ArgumentError."""
    from hsl.envs.vector import WalkVectorEnv

    acts = np.random.default_rng(3).uniform(-0.3, 0.3, size=(6, 2, 20)).astype(np.float32)
    for make_vec, make_single in (
        (lambda **kw: StandVectorEnv(num_envs=2, **KW, **kw), lambda **kw: gym.make("hsl/Stand-v0", **KW, **kw)),
        (lambda **kw: WalkVectorEnv(num_envs=2, **WKW, **kw), lambda **kw: gym.make("hsl/Walk-v0", **WKW, **kw)),
    ):
        venv = make_vec(velocity_products="explicit")
        _check_env_i_equals_a_single_env(
            venv, lambda: make_single(velocity_products="explicit").unwrapped, acts, 5
        )
        assert all(venv.vsim.sim(i).velocity_products == "explicit" for i in range(2))
        obs = {}
        for vp in ("semi-implicit", "explicit"):
            env = make_single(velocity_products=vp)
            env.reset(seed=5)
            for a in acts[:, 0]:
                o, *_ = env.step(a)
            obs[vp] = o
            env.close()
        assert not np.array_equal(obs["semi-implicit"], obs["explicit"])
        assert np.abs(obs["semi-implicit"] - obs["explicit"]).max() < 0.05
        venv.close()
    with pytest.raises(hsl.ArgumentError, match="explicit"):
        gym.make("hsl/Walk-v0", velocity_products="implicit")
    with pytest.raises(hsl.ArgumentError, match="explicit"):
        StandVectorEnv(num_envs=1, velocity_products="implicit")
