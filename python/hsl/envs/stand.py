"""``hsl/Stand-v0``: keep the simulated MRL-HSL robot standing.

The robot starts in its straight standing pose (every joint at q = 0) on a flat floor, with the
goals held there by its servos. Each action adds an offset to every joint's goal; the episode
rewards staying upright with little effort.

Observation (float32, 54 values): joint angles q [rad] (20, ID order), joint velocities [rad/s] (20),
IMU specific force [m/s^2] (3, imu frame) and angular velocity [rad/s] (3), FSR forces [N] (8:
right foot's four sensors, then the left foot's).

Action (float32, 20 values in [-1, 1]): goal offsets in units of ``action_scale`` [rad] from the
standing pose, one per joint in ID order.

Reward per control step: ``upright - effort_weight * sum((tau / tau_stall)^2) / 20``, where
``upright`` is the cosine of the chest's tilt from vertical (1 standing straight) and tau the joint
torques [N m] normalised by each servo's stall torque.

Termination: the robot has fallen (chest tilted more than ``max_tilt`` [rad] or chest height below
``min_height_fraction`` of its start). Truncation: ``max_episode_seconds`` of simulated time.

Rendering: ``render_mode="rgb_array"`` draws the robot with :class:`hsl.render.Renderer` (flat-shaded
collision boxes over a checkered floor, a camera following the chest), one frame per control step
(``metadata["render_fps"]`` = 50 at the default ``control_dt``); ``width``/``height`` set its size [px].

Seeding: ``reset(seed=...)`` seeds gymnasium's ``np_random``, which draws the initial goal offsets
(uniform within ``init_noise`` [rad]) and the simulator's sensor-noise seed; the robot then settles
for ``settle_seconds`` before the first observation. The same seed gives the same episode.

Speed: ``velocity_products="explicit"`` builds the simulator with the Coriolis, centrifugal and gyroscopic
forces taken from each step's start, as MuJoCo's ``implicitfast`` does (:class:`hsl.Sim`'s keyword): about
15 % more steps per CPU second, the robot's motion within the integrator's own error of the default
``"semi-implicit"``.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

import gymnasium as gym
from gymnasium import spaces

from .._hsl import Sim
from ._base import HslEnvMixin

__all__ = ["StandEnv", "StandTask"]


class StandTask:
    """What defines the task, shared by :class:`StandEnv` and :class:`hsl.envs.vector.StandVectorEnv`: the
    timing derived from the arguments, the spaces, and the observation and reward as functions of arrays
    (one env: (k,) arrays; a batch: (n, k) arrays, computed elementwise the same way)."""

    def __init__(
        self,
        sim: Sim,
        max_episode_seconds: float,
        control_dt: float,
        action_scale: float,
        effort_weight: float,
        init_noise: float,
        settle_seconds: float,
        max_tilt: float,
        min_height_fraction: float,
    ) -> None:
        self.n = sim.num_joints
        self.dt = sim.dt
        self.substeps = max(1, int(round(control_dt / sim.dt)))
        self.control_dt = self.substeps * sim.dt
        self.max_steps = int(round(max_episode_seconds / self.control_dt))
        self.action_scale = float(action_scale)
        self.effort_weight = float(effort_weight)
        self.init_noise = float(init_noise)
        self.settle_steps = int(round(settle_seconds / sim.dt))
        self.max_tilt = float(max_tilt)
        self.min_height_fraction = float(min_height_fraction)
        self.tau_max = np.asarray(sim.stall_torque, dtype=np.float64)
        lo, hi = sim.joint_limits.T
        big = np.float32(1e4)
        n = self.n
        self.observation_space = spaces.Box(
            low=np.concatenate([lo, np.full(n, -big), np.full(6, -big), np.zeros(8)]).astype(np.float32),
            high=np.concatenate([hi, np.full(n, big), np.full(6, big), np.full(8, big)]).astype(np.float32),
            dtype=np.float32,
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)

    def observation(self, q: np.ndarray, qd: np.ndarray, imu: np.ndarray, fsr: np.ndarray) -> np.ndarray:
        """float32 observation(s) from joint angles and velocities (..., 20), IMU (..., 6: accel, gyro) and FSR
        forces (..., 8), clipped into the observation space."""
        obs = np.concatenate([q, qd, imu, fsr], axis=-1).astype(np.float32)
        return np.clip(obs, self.observation_space.low, self.observation_space.high)

    def reset_draws(self, rng: np.random.Generator) -> "tuple[int, np.ndarray]":
        """What an episode's start draws from the env's generator, in this order: the simulator's seed and the
        initial goal offsets [rad] (uniform within ``init_noise``)."""
        seed = int(rng.integers(0, 2**63 - 1))
        return seed, rng.uniform(-self.init_noise, self.init_noise, size=self.n)

    def goals(self, goal0: np.ndarray, action: Any) -> np.ndarray:
        """The servo goals [rad] of an action (clipped into [-1, 1]) around the episode's start goals."""
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        return goal0 + self.action_scale * a

    def reward(self, upright: Any, effort: np.ndarray) -> Any:
        """``upright - effort_weight * mean((tau / tau_stall)^2)`` over the last axis."""
        tau = np.asarray(effort) / self.tau_max
        return upright - self.effort_weight * np.mean(tau * tau, axis=-1)


class StandEnv(HslEnvMixin, gym.Env):
    """Standing balance of the MRL-HSL humanoid (see the module docstring for the spaces)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(
        self,
        max_episode_seconds: float = 10.0,
        control_dt: float = 0.02,
        action_scale: float = 0.15,
        effort_weight: float = 0.1,
        init_noise: float = 0.02,
        settle_seconds: float = 0.1,
        max_tilt: float = 0.8,
        min_height_fraction: float = 0.7,
        render_mode: Optional[str] = None,
        width: int = 320,
        height: int = 240,
        velocity_products: str = "semi-implicit",
    ) -> None:
        self._init_render(
            render_mode,
            width,
            height,
            " (for a 3D replay, record an MCAP with Sim.record and open it with python -m hsl.view)",
        )
        self.sim = Sim(velocity_products=velocity_products)
        self.task = StandTask(
            self.sim,
            max_episode_seconds,
            control_dt,
            action_scale,
            effort_weight,
            init_noise,
            settle_seconds,
            max_tilt,
            min_height_fraction,
        )
        t = self.task
        self.n = t.n
        self.substeps = t.substeps
        self.control_dt = t.control_dt
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.control_dt))}
        self.max_steps = t.max_steps
        self.action_scale = t.action_scale
        self.effort_weight = t.effort_weight
        self.init_noise = t.init_noise
        self.settle_steps = t.settle_steps
        self.max_tilt = t.max_tilt
        self.min_height_fraction = t.min_height_fraction
        self.tau_max = t.tau_max
        self.observation_space = t.observation_space
        self.action_space = t.action_space
        self._steps = 0
        self._z0 = 1.0

    def _obs(self) -> np.ndarray:
        s = self.sim
        imu = np.concatenate([s.imu_accel, s.imu_gyro])
        return self.task.observation(s.q, s.qd, imu, s.fsr.reshape(-1))

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        sim_seed, self._goal0 = self.task.reset_draws(self.np_random)
        self.sim.reset(seed=sim_seed)
        self.sim.set_goals(self._goal0)
        self.sim.step(self.settle_steps)  # onto the floor, servos holding the perturbed pose
        self._steps = 0
        self._z0 = float(self.sim.base_position[2])
        return self._obs(), {"time": self.sim.time}

    def step(self, action: Any):
        self.sim.set_goals(self.task.goals(self._goal0, action))
        self.sim.step(self.substeps)
        self._steps += 1
        upright = self._upright()
        reward = float(self.task.reward(upright, self.sim.effort))
        height = float(self.sim.base_position[2])
        fallen = self._fallen(upright, height)
        truncated = self._steps >= self.max_steps
        info = {"time": self.sim.time, "upright": upright, "chest_height": height}
        return self._obs(), float(reward), bool(fallen), bool(truncated and not fallen), info
