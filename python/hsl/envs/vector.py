"""Vectorised environments on :class:`hsl.VecSim`: N robots in one process, stepped across threads.

``gymnasium.make_vec("hsl/Walk-v0", num_envs=8, vectorization_mode="vector_entry_point")`` builds
:class:`WalkVectorEnv` (velocity-command following, each env its own randomized robot); it follows the rules
below for ``hsl/Stand-v0``, with ``hsl/Walk-v0``'s arguments.

``gymnasium.make_vec("hsl/Stand-v0", num_envs=8, vectorization_mode="vector_entry_point")`` builds
:class:`StandVectorEnv`: ``num_envs`` copies of ``hsl/Stand-v0`` (:class:`hsl.envs.stand.StandEnv`, the same
task, spaces, observation and reward: :class:`hsl.envs.stand.StandTask`) in one :class:`hsl.VecSim`, without a
Python process or a ``Sim`` object per env. Its keyword arguments are StandEnv's, plus ``threads`` (OS threads
of the VecSim, default every core).

Seeding: ``reset(seed=s)`` seeds env ``i`` with ``s + i`` (as gymnasium's ``SyncVectorEnv`` does; a list gives
one seed per env), and env ``i`` then equals ``StandEnv`` reset with ``seed=s + i`` step for step, bit for bit,
autoresets included, whatever the number of threads.

Autoreset: gymnasium 1.x's ``AutoresetMode.NEXT_STEP`` (``metadata["autoreset_mode"]``): the step after an env
terminated or truncated resets that env (from its own generator, as ``StandEnv.reset()`` without a seed) and
returns its first observation with reward 0 and ``terminated = truncated = False``; its action is ignored. The
reset env settles while the others take their step, in the same parallel call.

Info: ``time`` [s], ``upright`` and ``chest_height`` [m] per env, each with its ``_key`` mask (gymnasium's
vector info format); ``upright`` and ``chest_height`` are masked off for an env that was reset in that step.

Rendering is not supported (``render_mode`` must be None): render a single env, or record one with ``Sim.record``.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence, Union

import numpy as np

import gymnasium as gym
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

import pathlib
import tempfile

from .._hsl import ArgumentError, Sim, VecSim
from ._base import fallen, upright
from .stand import StandTask
from .walk import WalkEpisode, WalkTask, _yaw

__all__ = ["StandVectorEnv", "WalkVectorEnv"]


def _check_vector_args(env_id: str, num_envs: Any, threads: Any, render_mode: Optional[str]) -> int:
    """``num_envs`` as an int >= 1, after checking it, ``threads`` (None or an int >= 1) and ``render_mode`` (None:
    a vector env does not render): else an :class:`ArgumentError` naming the argument."""
    if render_mode is not None:
        raise ArgumentError(
            f"render_mode: the vector env does not render (expected None, got {render_mode!r}); "
            f"render a single {env_id} env"
        )
    if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
        raise ArgumentError(f"num_envs: expected an integer >= 1, got {num_envs!r}")
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1):
        raise ArgumentError(f"threads: expected None or an integer >= 1, got {threads!r}")
    return int(num_envs)


class StandVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` standing-balance envs (``hsl/Stand-v0``) on one :class:`hsl.VecSim` (see the module docstring)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_seconds: float = 10.0,
        control_dt: float = 0.02,
        action_scale: float = 0.15,
        effort_weight: float = 0.1,
        init_noise: float = 0.02,
        settle_seconds: float = 0.1,
        max_tilt: float = 0.8,
        min_height_fraction: float = 0.7,
        threads: Optional[int] = None,
        render_mode: Optional[str] = None,
        velocity_products: str = "semi-implicit",
    ) -> None:
        self.num_envs = _check_vector_args("hsl/Stand-v0", num_envs, None, render_mode)
        self.render_mode = None
        self.vsim = VecSim(self.num_envs, threads=threads, velocity_products=velocity_products)
        self.task = StandTask(
            Sim(),
            max_episode_seconds,
            control_dt,
            action_scale,
            effort_weight,
            init_noise,
            settle_seconds,
            max_tilt,
            min_height_fraction,
        )
        self.single_observation_space = self.task.observation_space
        self.single_action_space = self.task.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.task.control_dt))}
        n = self.num_envs
        self._rngs: list = [None] * n
        self._goal0 = np.zeros((n, self.task.n))
        self._steps = np.zeros(n, dtype=np.int64)
        self._z0 = np.ones(n)
        self._autoreset = np.zeros(n, dtype=bool)

    def _draw(self, indices: np.ndarray) -> None:
        """Resets the envs `indices` in the VecSim from their generators and sets their start goals."""
        sim_seeds = []
        for i in indices:
            if self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(None)
            s, self._goal0[i] = self.task.reset_draws(self._rngs[i])
            sim_seeds.append(s)
        self.vsim.reset(indices, seeds=sim_seeds)
        self._steps[indices] = 0

    def _obs(self) -> np.ndarray:
        v = self.vsim
        return self.task.observation(
            v.joint_positions(), v.joint_velocities(), v.imu(), v.fsr().reshape(self.num_envs, -1)
        )

    def reset(self, *, seed: Union[None, int, Sequence[Optional[int]]] = None, options: Optional[dict] = None):
        """Resets every env; ``seed``: None, an int (env i gets ``seed + i``) or one seed (or None) per env."""
        for i, s in enumerate(_seed_list(seed, self.num_envs)):
            if s is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(s)
        every = np.arange(self.num_envs)
        self._draw(every)
        self.vsim.set_goals(self._goal0)
        self.vsim.step(self.task.settle_steps)
        self._z0 = self.vsim.base_pose()[:, 2].copy()
        self._autoreset[:] = False
        t = self.vsim.times()
        return self._obs(), {"time": t, "_time": np.ones(self.num_envs, dtype=bool)}

    def step(self, actions: Any):
        n = self.num_envs
        a = np.asarray(actions)
        if a.shape != (n, self.task.n) or a.dtype.kind not in "fiu":
            raise ArgumentError(
                f"actions: expected a real array of shape {(n, self.task.n)}, got {a.dtype} {a.shape}"
            )
        resets = np.flatnonzero(self._autoreset)
        goals = self.task.goals(self._goal0, a)
        counts = np.full(n, self.task.substeps, dtype=np.int64)
        if resets.size:
            self._draw(resets)
            goals[resets] = self._goal0[resets]
            counts[resets] = self.task.settle_steps
        self.vsim.set_goals(goals)
        self.vsim.step(counts)
        stepped = ~self._autoreset
        pose = self.vsim.base_pose()
        height = pose[:, 2].copy()
        up = upright(pose[:, 3:])
        reward = np.where(stepped, self.task.reward(up, self.vsim.efforts()), 0.0)
        self._steps[stepped] += 1
        self._z0[resets] = height[resets]
        terminated = stepped & fallen(up, height, self._z0, self.task.max_tilt, self.task.min_height_fraction)
        truncated = stepped & (self._steps >= self.task.max_steps) & ~terminated
        self._autoreset = terminated | truncated
        info = {
            "time": self.vsim.times(),
            "_time": np.ones(n, dtype=bool),
            "upright": up,
            "_upright": stepped.copy(),
            "chest_height": height,
            "_chest_height": stepped.copy(),
        }
        return self._obs(), reward.astype(np.float64), terminated, truncated, info


def _seed_list(seed: Union[None, int, Sequence[Optional[int]]], n: int) -> list:
    """None, an int (env i gets ``seed + i``) or one seed (or None) per env, as a list of n."""
    if seed is None:
        return [None] * n
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        return [int(seed) + i for i in range(n)]
    seeds = list(seed)
    if len(seeds) != n:
        raise ArgumentError(f"seed: expected None, an int or {n} seeds, got {len(seeds)}")
    return seeds


class WalkVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` velocity-command envs (``hsl/Walk-v0``, :class:`hsl.envs.walk.WalkEnv`) on one
    :class:`hsl.VecSim`.

    Each env is its own robot: its domain randomization (masses, floor friction, leg gains, latency, sensor
    noise) is drawn per episode from its own generator, and its :class:`hsl.Sim` is put into the VecSim with
    :meth:`hsl.VecSim.set_sim`. Env ``i`` reset with ``seed=s + i`` equals ``WalkEnv`` reset with that seed, step
    for step and bit for bit, autoresets included, whatever the number of threads. The engines tick in Python
    between the VecSim's parallel steps (every 8 ms of simulated time); an env being reset (its robot built,
    posed and settled) is done on the calling thread.

    Arguments: ``num_envs``, ``gait`` and, by keyword only, ``threads`` (OS threads of the VecSim, default every
    core) and :class:`hsl.envs.walk.WalkTask`'s (those of ``hsl/Walk-v0``).

    Autoreset: ``AutoresetMode.NEXT_STEP``, as :class:`StandVectorEnv`. Info: ``time``, ``command``,
    ``velocity``, ``upright``, ``chest_height`` and ``latency_ticks`` per env with their ``_key`` masks
    (``velocity`` and ``upright`` masked off for an env reset in that step). Rendering is not supported.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        gait: str = "darwin",
        *,
        threads: Optional[int] = None,
        render_mode: Optional[str] = None,
        **task: Any,
    ) -> None:
        self.num_envs = n = _check_vector_args("hsl/Walk-v0", num_envs, threads, render_mode)
        self.render_mode = None
        self.task = t = WalkTask(gait, **task)
        self.single_observation_space = t.observation_space
        self.single_action_space = t.action_space
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / t.control_dt))}
        self._tmp = tempfile.TemporaryDirectory(prefix="hsl-walk-vec-")
        # One folder of randomized robot files per env: a pickled env copy (VecSim.sim(i)) names its own.
        self.episodes = [WalkEpisode(t, pathlib.Path(self._tmp.name) / f"env{i}") for i in range(n)]
        self._rngs: list = [None] * n
        self._threads = None if threads is None else int(threads)
        self.vsim: Optional[VecSim] = None
        self._autoreset = np.zeros(n, dtype=bool)

    def _begin(self, i: int, options: Optional[dict]) -> Sim:
        """Env i's next episode: its robot drawn, posed and settled (a lone Sim, to go into the VecSim)."""
        if self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random(None)
        ep = self.episodes[i]
        sim = ep.new_sim(self._rngs[i])
        ep.begin(self._rngs[i], sim, options)
        return sim

    def _obs(self) -> np.ndarray:
        v = self.vsim
        assert v is not None
        enc, imu, fsr = v.encoder_q(), v.imu(), v.fsr().reshape(self.num_envs, -1)
        return np.stack(
            [ep.observe(self._rngs[i], enc[i], imu[i, :3], imu[i, 3:], fsr[i]) for i, ep in enumerate(self.episodes)]
        )

    def reset(self, *, seed: Union[None, int, Sequence[Optional[int]]] = None, options: Optional[dict] = None):
        """Resets every env; ``seed``: None, an int (env i gets ``seed + i``) or one seed (or None) per env.
        ``options={"command": (vx, vy, yaw_rate)}`` gives every env that command."""
        for i, s in enumerate(_seed_list(seed, self.num_envs)):
            if s is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(s)
        sims = [self._begin(i, options) for i in range(self.num_envs)]
        if self.vsim is None:
            self.vsim = VecSim.from_sims(sims, threads=self._threads)
        else:
            for i, s in enumerate(sims):
                self.vsim.set_sim(i, s)
        self._autoreset[:] = False
        n = self.num_envs
        every = np.ones(n, dtype=bool)
        height = self.vsim.base_pose()[:, 2].copy()
        info = self._info(every, np.zeros((n, 3)), np.zeros(n), ~every, height)
        return self._obs(), info

    def _info(self, mask: np.ndarray, v: np.ndarray, up: np.ndarray, stepped: np.ndarray,
              height: np.ndarray) -> dict:
        vs = self.vsim
        assert vs is not None
        return {
            "time": vs.times(),
            "_time": mask.copy(),
            "command": np.stack([ep.command for ep in self.episodes]),
            "_command": mask.copy(),
            "velocity": v,
            "_velocity": stepped.copy(),
            "upright": up,
            "_upright": stepped.copy(),
            "chest_height": height,
            "_chest_height": mask.copy(),
            "latency_ticks": np.array([ep.latency for ep in self.episodes], dtype=np.int64),
            "_latency_ticks": mask.copy(),
        }

    def step(self, actions: Any):
        if self.vsim is None:
            raise ArgumentError("step before reset: call reset() first")
        n, t, vs = self.num_envs, self.task, self.vsim
        acts = np.asarray(actions)
        if acts.shape != (n, t.n) or acts.dtype.kind not in "fiu":
            raise ArgumentError(f"actions: expected a real array of shape {(n, t.n)}, got {acts.dtype} {acts.shape}")
        resets = np.flatnonzero(self._autoreset)
        for i in resets:
            vs.set_sim(int(i), self._begin(int(i), None))
        stepped = ~self._autoreset
        live = np.flatnonzero(stepped)
        a = np.zeros((n, t.n))
        for i in live:
            a[i] = t.action(acts[i])
        pose0 = vs.base_pose()
        goals = np.stack([ep.ready for ep in self.episodes])  # an env being reset holds its ready pose
        counts = np.where(stepped, t.physics_steps, 0)
        for _ in range(t.ticks):
            gyro = vs.imu_raw()[:, 3:]
            for i in live:
                goals[i] = self.episodes[i].goals(gyro[i], a[i])
            vs.set_goals(goals)
            vs.step(counts)
        pose1 = vs.base_pose()
        up = upright(pose1[:, 3:])
        height = pose1[:, 2].copy()
        reward = np.zeros(n)
        v = np.zeros((n, 3))
        z0 = np.array([ep.z0 for ep in self.episodes])
        for i in live:
            ep = self.episodes[i]
            ep.steps += 1
            reward[i], v[i] = t.reward(
                pose0[i, :3], _yaw(pose0[i, 3:]), pose1[i, :3], _yaw(pose1[i, 3:]), float(up[i]), ep.command, a[i]
            )
        steps = np.array([ep.steps for ep in self.episodes])
        terminated = stepped & fallen(up, height, z0, t.max_tilt, t.min_height_fraction)
        truncated = stepped & (steps >= t.max_steps) & ~terminated
        self._autoreset = terminated | truncated
        info = self._info(np.ones(n, dtype=bool), v, np.where(stepped, up, 0.0), stepped, height)
        return self._obs(), reward, terminated, truncated, info

    def close_extras(self, **kwargs: Any) -> None:
        self._tmp.cleanup()
