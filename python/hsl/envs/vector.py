"""Vectorised environments on :class:`hsl.VecSim`: N robots in one process, stepped across threads.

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

from .._hsl import ArgumentError, Sim, VecSim
from ._base import fallen, upright
from .stand import StandTask

__all__ = ["StandVectorEnv"]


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
    ) -> None:
        if render_mode is not None:
            raise ArgumentError(
                f"render_mode: the vector env does not render (expected None, got {render_mode!r}); "
                "render a single hsl/Stand-v0 env"
            )
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ArgumentError(f"num_envs: expected an integer >= 1, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self.render_mode = None
        self.vsim = VecSim(self.num_envs, threads=threads)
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

    def _seeds(self, seed: Union[None, int, Sequence[Optional[int]]]) -> list:
        n = self.num_envs
        if seed is None:
            return [None] * n
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            return [int(seed) + i for i in range(n)]
        seeds = list(seed)
        if len(seeds) != n:
            raise ArgumentError(f"seed: expected None, an int or {n} seeds, got {len(seeds)}")
        return seeds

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
        for i, s in enumerate(self._seeds(seed)):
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
