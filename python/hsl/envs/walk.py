"""``hsl/Walk-v0``: follow a commanded velocity with the simulated MRL-HSL, on top of its walking engine.

Each episode the robot stands in the walking engine's walk-ready pose on a flat floor and is given a
velocity command (``options={"command": (vx, vy, yaw_rate)}`` in ``reset``, or drawn uniformly from
``command_range``); the engine (:class:`hsl.motion.Walker`, ``gait``) walks, and the policy corrects it.
The robot is placed in the ready pose (joint angles set, the chest where the engine's plan puts it over
soles flat on the floor) and stands ``settle_seconds`` before the first observation.

Action (float32, 20 values in [-1, 1]): a **residual** on the engine's goals, ``action_scale`` [rad] per
unit, one per joint in ID order, added to every engine tick's goals (8 ms) until the next action, the sum
clipped into the joint limits. A zero action is the engine's own walk, so a policy starts from a gait that
already walks.

Observation (float32, 45 values): what the robot senses and what its own engine knows, not the
simulator's state: the encoder angles [rad] (20, ID order, quantised to 4096 ticks per turn), the IMU's
specific force [m/s^2] (3) and angular rate [rad/s] (3) in its frame, the FSR forces [N] (8: the right
foot's four, then the left's), the command (3: vx, vy [m/s], yaw_rate [rad/s]), the engine's phase as
(sin, cos) (2), the command the engine is executing after its acceleration limits (3) and its planned
support (3, one-hot: double, right, left).

Reward per step (``control_dt``): ``w_track * exp(-|v_xy - cmd_xy|^2 / 0.01) + w_yaw * exp(-(yaw_rate -
cmd_yaw)^2 / 0.04) + w_upright * cos(tilt) + alive - w_action * mean(action^2)``, with v_xy the chest's
ground velocity in its heading frame and yaw_rate its turn rate over the step [m/s, rad/s] (measured
in the simulator: the reward may use what the robot cannot sense). Weights (``weights=``, by term):
track 1, yaw 0.5, upright 0.5, alive 0.5, action 0.1.

Termination: a fall (chest tilt above ``max_tilt`` [rad] or chest below ``min_height_fraction`` of its
start). Truncation: ``max_episode_seconds``.

Domain randomization (``randomize=True``, the default; each episode, from the reset's seed): link masses
(x U(1 - mass, 1 + mass), the inertias with them), floor friction (x U(1 - friction, 1 + friction)), the
leg servos' P gain registers (32 + an integer in [-gain, gain]), a goal latency (0 to ``latency`` engine
ticks: the servos get each goal that many ticks late) and sensor noise (the simulator's noise model, plus
Gaussian noise of ``obs_noise`` times each observation group's scale). ``randomize=False`` switches all of
it off (exact sensors, nominal robot). The same seed gives the same episode, byte for byte.

Rendering: ``render_mode="rgb_array"`` draws the robot with :class:`hsl.render.Renderer` (a camera that
follows the chest), ``metadata["render_fps"]`` frames per second of simulated time.

Speed: ``velocity_products="explicit"`` builds the simulator with the Coriolis, centrifugal and gyroscopic
forces taken from each step's start, as MuJoCo's ``implicitfast`` does (:class:`hsl.Sim`'s keyword): about
15 % more steps per CPU second, the robot's motion within the integrator's own error of the default
``"semi-implicit"``.
"""

from __future__ import annotations

import tempfile
import pathlib
import re
from typing import Any, Dict, Optional, Sequence, Tuple

import numpy as np

import gymnasium as gym
from gymnasium import spaces

from .._hsl import ArgumentError, Sim, Walker, _builtin_robot_toml, _builtin_urdf
from ._base import HslEnvMixin

__all__ = ["WalkEnv", "WalkTask", "WalkEpisode", "robot_files"]

_LEG_IDS = range(7, 19)


def robot_files(directory: pathlib.Path, mass_scales: Optional[np.ndarray], friction_scale: float) -> Tuple[pathlib.Path, pathlib.Path]:
    """The built-in robot with every link's mass and inertia scaled by `mass_scales` (one per ``<inertial>``,
    URDF order) written to `directory`/robot.urdf, and its robot.toml with the floor friction scaled by
    `friction_scale` to `directory`/robot.toml. Returns (urdf, config)."""
    text = _builtin_urdf()
    if mass_scales is not None:
        parts = re.split(r"(<inertial>.*?</inertial>)", text, flags=re.S)
        k = 0
        for i, part in enumerate(parts):
            if part.startswith("<inertial>"):
                s = float(mass_scales[k])
                k += 1

                def scale(m: "re.Match[str]") -> str:
                    return f'{m.group(1)}="{float(m.group(2)) * s:.10g}"'

                parts[i] = re.sub(r'(value|ixx|ixy|ixz|iyy|iyz|izz)="([^"]+)"', scale, part)
        text = "".join(parts)
    urdf = directory / "robot.urdf"
    urdf.write_text(text)
    toml, n = re.subn(
        r"(\[contact\][^\[]*?\nfriction = )([0-9.eE+-]+)",
        lambda m: f"{m.group(1)}{float(m.group(2)) * friction_scale:.10g}",
        _builtin_robot_toml(),
        count=1,
    )
    if n != 1:
        raise RuntimeError("the built-in robot.toml has no [contact] friction to randomize")
    config = directory / "robot.toml"
    config.write_text(toml)
    return urdf, config


def _count_inertials() -> int:
    return len(re.findall(r"<inertial>", _builtin_urdf()))


class WalkTask:
    """What every ``hsl/Walk-v0`` env shares, single or vectorised: its validated arguments, spaces, reward
    weights and the engine's timing (see the module docstring for their meaning)."""

    def __init__(
        self,
        gait: str = "darwin",
        max_episode_seconds: float = 10.0,
        control_dt: float = 0.04,
        action_scale: float = 0.1,
        command_range: Sequence[Tuple[float, float]] = ((0.0, 0.3), (-0.05, 0.05), (-0.2, 0.2)),
        randomize: bool = True,
        mass: float = 0.1,
        friction: float = 0.3,
        gain: int = 4,
        latency: int = 2,
        obs_noise: float = 0.01,
        settle_seconds: float = 0.5,
        max_tilt: float = 0.8,
        min_height_fraction: float = 0.7,
        weights: Optional[Dict[str, float]] = None,
        velocity_products: str = "semi-implicit",
    ) -> None:
        self.gait = gait
        self.tick_dt = Walker(gait).control_period
        self.ticks = max(1, int(round(control_dt / self.tick_dt)))
        self.control_dt = self.ticks * self.tick_dt
        self.max_steps = int(round(max_episode_seconds / self.control_dt))
        cr = np.asarray(command_range, dtype=np.float64)
        if cr.shape != (3, 2) or not np.all(np.isfinite(cr)) or np.any(cr[:, 0] > cr[:, 1]):
            raise ArgumentError(f"command_range: expected 3 finite (low, high) pairs, got {command_range}")
        for name, v in (("mass", mass), ("friction", friction), ("obs_noise", obs_noise)):
            if not (np.isfinite(v) and 0 <= v < 1):
                raise ArgumentError(f"{name}: expected a fraction in [0, 1), got {v}")
        if not (0 <= int(gain) <= 30) or not (0 <= int(latency) <= 10):
            raise ArgumentError(f"gain, latency: expected 0..30 units and 0..10 ticks, got {gain}, {latency}")
        self.command_range = cr
        self.action_scale = float(action_scale)
        self.randomize = bool(randomize)
        self.mass, self.friction, self.gain, self.latency = float(mass), float(friction), int(gain), int(latency)
        self.obs_noise = float(obs_noise)
        self.settle_steps = int(round(settle_seconds / 0.001))
        self.max_tilt = float(max_tilt)
        self.min_height_fraction = float(min_height_fraction)
        self.weights = {"track": 1.0, "yaw": 0.5, "upright": 0.5, "alive": 0.5, "action": 0.1}
        if weights:
            unknown = set(weights) - set(self.weights)
            if unknown:
                raise ArgumentError(f"weights: unknown terms {sorted(unknown)} (known: {sorted(self.weights)})")
            self.weights.update({k: float(v) for k, v in weights.items()})
        self.n_inertials = _count_inertials()
        # the simulator's integration of the Coriolis forces (hsl.Sim's keyword; a bad value is its ArgumentError)
        nominal = Sim(noise=False, velocity_products=velocity_products)
        self.velocity_products = velocity_products
        self.n = nominal.num_joints
        self.lo, self.hi = nominal.joint_limits.T.copy()
        self.physics_steps = int(round(self.tick_dt / nominal.dt))
        lo, hi = self.lo, self.hi
        big = 1e4
        low = np.concatenate([lo - 0.1, np.full(6, -big), np.zeros(8), -np.full(3, big), -np.ones(2), -np.full(3, big), np.zeros(3)])
        high = np.concatenate([hi + 0.1, np.full(6, big), np.full(8, big), np.full(3, big), np.ones(2), np.full(3, big), np.ones(3)])
        self.observation_space = spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.n,), dtype=np.float32)
        # observation group scales for the added noise: angles [rad], accel [m/s^2], gyro [rad/s], FSR [N]
        self.noise_scale = np.concatenate([np.full(20, 1.0), np.full(3, 10.0), np.full(3, 1.0), np.full(8, 10.0)])

    def action(self, action: Any) -> np.ndarray:
        """The action as (n,) float64 in [-1, 1]; another size is an :class:`ArgumentError`."""
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1.0, 1.0)
        if a.shape != (self.n,):
            raise ArgumentError(f"action: expected {self.n} values, got {a.shape}")
        return a

    def reward(self, p0: np.ndarray, yaw0: float, p1: np.ndarray, yaw1: float, upright: float, command: np.ndarray,
               a: np.ndarray) -> Tuple[float, np.ndarray]:
        """The step's reward and the measured (vx, vy, yaw rate) in the start heading's frame, from the chest's
        position and yaw before (p0, yaw0) and after (p1, yaw1) the step."""
        c, s = np.cos(yaw0), np.sin(yaw0)
        d = (p1 - p0)[:2] / self.control_dt
        v = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], _wrap(yaw1 - yaw0) / self.control_dt])
        w = self.weights
        reward = (
            w["track"] * np.exp(-np.sum((v[:2] - command[:2]) ** 2) / 0.01)
            + w["yaw"] * np.exp(-((v[2] - command[2]) ** 2) / 0.04)
            + w["upright"] * upright
            + w["alive"]
            - w["action"] * float(np.mean(a * a))
        )
        return float(reward), v


class WalkEpisode:
    """One robot's episode of ``hsl/Walk-v0``, apart from how its :class:`Sim` is stepped: its walking engine,
    command, goal latency queue and the random draws of its domain randomization, in one fixed order from the
    episode's generator. :class:`WalkEnv` steps its sim itself; :class:`hsl.envs.vector.WalkVectorEnv` steps
    many in one :class:`hsl.VecSim`, and both give the same episode for the same generator."""

    def __init__(self, task: WalkTask, files: pathlib.Path) -> None:
        self.task = task
        self.files = files
        self.walker = Walker(task.gait)
        self.command = np.zeros(3)
        self.latency = 0
        self.queue: list = []
        self.ready = np.zeros(task.n)
        self.out: Any = None
        self.steps = 0
        self.z0 = 1.0

    def new_sim(self, rng: np.random.Generator) -> Sim:
        """The episode's robot: its seed and (randomized) masses and floor friction, drawn from `rng`."""
        t = self.task
        seed = int(rng.integers(0, 2**63 - 1))
        if not t.randomize:
            return Sim(seed=seed, noise=False, velocity_products=t.velocity_products)
        scales = rng.uniform(1 - t.mass, 1 + t.mass, size=t.n_inertials)
        fr = float(rng.uniform(1 - t.friction, 1 + t.friction))
        self.files.mkdir(parents=True, exist_ok=True)
        urdf, config = robot_files(self.files, scales, fr)
        return Sim.from_urdf(urdf, config=config, seed=seed, noise=True, velocity_products=t.velocity_products)

    def begin(self, rng: np.random.Generator, sim: Sim, options: Optional[dict]) -> None:
        """Draws the command (unless ``options["command"]``), the latency and the leg gains from `rng`, puts
        `sim` in the engine's walk-ready pose and lets it settle, and starts the engine."""
        t = self.task
        if options and "command" in options:
            c = np.asarray(options["command"], dtype=np.float64)
            if c.shape != (3,) or not np.all(np.isfinite(c)):
                raise ArgumentError(f"options['command']: expected (vx, vy, yaw_rate), got {options['command']}")
            self.command = c
        else:
            self.command = rng.uniform(t.command_range[:, 0], t.command_range[:, 1])
        if t.randomize:
            self.latency = int(rng.integers(0, t.latency + 1))
            gains = 32 + rng.integers(-t.gain, t.gain + 1, size=12)
        else:
            self.latency = 0
            gains = np.full(12, 32)
        for i, g in zip(_LEG_IDS, gains):
            sim.servo(i).p_gain = int(g)
        # Start in the engine's walk-ready pose, the soles flat on the floor: the chest placed where the
        # engine's plan puts it over its soles (odometry frame = the ground).
        w = self.walker
        w.reset()
        w.command(*self.command)
        w.stop()
        out = w.tick(dt=t.tick_dt)
        ready = out.goals
        sim.set_joint_positions(ready)
        sim.set_goals(ready)
        chest = out.odom_from_chest
        sim.set_base_pose(chest[:3, 3] + [0.0, 0.0, 0.002], _quaternion(chest[:3, :3]))
        sim.step(t.settle_steps)
        w.start()
        self.queue = [ready.copy() for _ in range(self.latency)]
        self.ready = ready
        self.out = out
        self.steps = 0
        self.z0 = float(sim.base_position[2])

    def goals(self, gyro_raw: Any, a: np.ndarray) -> np.ndarray:
        """One engine tick from the CM730 gyro counts: the goals the servos get now (``latency`` ticks old)."""
        t = self.task
        out = self.walker.tick(gyro_raw=[int(g) for g in gyro_raw], dt=t.tick_dt)
        self.queue.append(np.clip(out.goals + t.action_scale * a, t.lo, t.hi))
        self.out = out
        return self.queue.pop(0)

    def observe(self, rng: np.random.Generator, encoder_q: Any, accel: Any, gyro: Any, fsr: Any) -> np.ndarray:
        """The observation from the robot's readings (ID order; FSR (8,): right foot, then left), with the
        observation noise drawn from `rng` when randomizing."""
        t = self.task
        sensed = np.concatenate([encoder_q, accel, gyro, np.asarray(fsr).reshape(-1)])
        if t.randomize and t.obs_noise > 0:
            sensed = sensed + rng.normal(0.0, 1.0, sensed.shape) * t.obs_noise * t.noise_scale
            sensed[34 - 8 :] = np.maximum(sensed[34 - 8 :], 0.0)  # FSR forces stay >= 0
        out = self.out
        support = np.zeros(3)
        support[["double", "right", "left"].index(out.support)] = 1.0
        obs = np.concatenate(
            [sensed, self.command, [np.sin(2 * np.pi * out.phase), np.cos(2 * np.pi * out.phase)], out.command, support]
        ).astype(np.float32)
        return np.clip(obs, t.observation_space.low, t.observation_space.high)


class WalkEnv(HslEnvMixin, gym.Env):
    """Velocity-command following on the walking engine (see the module docstring). Its arguments are ``gait``
    and, by keyword only, :class:`WalkTask`'s (``max_episode_seconds``, ``control_dt``, ``randomize``, ...) and
    the rendering's (``render_mode``, ``width``, ``height``)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(
        self,
        gait: str = "darwin",
        *,
        render_mode: Optional[str] = None,
        width: int = 320,
        height: int = 240,
        **task: Any,
    ) -> None:
        self._init_render(render_mode, width, height)
        self.task = WalkTask(gait, **task)
        t = self.task
        self.control_dt = t.control_dt
        self.command_range = t.command_range
        self.max_tilt, self.min_height_fraction = t.max_tilt, t.min_height_fraction
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / t.control_dt))}
        self.observation_space = t.observation_space
        self.action_space = t.action_space
        self._tmp = tempfile.TemporaryDirectory(prefix="hsl-walk-")
        self.episode = WalkEpisode(t, pathlib.Path(self._tmp.name))
        self.walker = self.episode.walker
        self.sim = Sim(noise=False, velocity_products=t.velocity_products)
        self.n = t.n
        self._z0 = 1.0

    @property
    def command(self) -> np.ndarray:
        """The episode's velocity command (vx, vy [m/s], yaw_rate [rad/s])."""
        return self.episode.command

    # -- episode --------------------------------------------------------------------------------------

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        ep = self.episode
        self.sim = ep.new_sim(self.np_random)
        ep.begin(self.np_random, self.sim, options)
        self._z0 = ep.z0
        return self._obs(), self._info(0.0, np.zeros(3))

    # -- stepping -------------------------------------------------------------------------------------

    def step(self, action: Any):
        t, ep, sim = self.task, self.episode, self.sim
        a = t.action(action)
        p0 = np.asarray(sim.base_position, dtype=np.float64).copy()
        yaw0 = _yaw(sim.base_quaternion)
        for _ in range(t.ticks):
            sim.set_goals(ep.goals(sim.imu_gyro_raw, a))
            sim.step(t.physics_steps)
        ep.steps += 1
        p1 = np.asarray(sim.base_position, dtype=np.float64)
        upright = self._upright()
        reward, v = t.reward(p0, yaw0, p1, _yaw(sim.base_quaternion), upright, ep.command, a)
        height = float(p1[2])
        fallen = self._fallen(upright, height)
        truncated = ep.steps >= t.max_steps and not fallen
        return self._obs(), reward, bool(fallen), bool(truncated), self._info(upright, v)

    def _obs(self) -> np.ndarray:
        s = self.sim
        return self.episode.observe(self.np_random, s.encoder_q, s.imu_accel, s.imu_gyro, s.fsr)

    def _info(self, upright: float, v: np.ndarray) -> Dict[str, Any]:
        return {
            "time": self.sim.time,
            "command": self.episode.command.copy(),
            "velocity": np.asarray(v, dtype=np.float64).copy(),
            "upright": upright,
            "chest_height": float(self.sim.base_position[2]),
            "latency_ticks": self.episode.latency,
        }

    # -- rendering ------------------------------------------------------------------------------------

    def close(self) -> None:
        self._tmp.cleanup()


def _quaternion(r: np.ndarray) -> np.ndarray:
    """Rotation matrix -> quaternion (x, y, z, w)."""
    w = np.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2
    x = np.copysign(np.sqrt(max(0.0, 1.0 + r[0, 0] - r[1, 1] - r[2, 2])) / 2, r[2, 1] - r[1, 2])
    y = np.copysign(np.sqrt(max(0.0, 1.0 - r[0, 0] + r[1, 1] - r[2, 2])) / 2, r[0, 2] - r[2, 0])
    z = np.copysign(np.sqrt(max(0.0, 1.0 - r[0, 0] - r[1, 1] + r[2, 2])) / 2, r[1, 0] - r[0, 1])
    q = np.array([x, y, z, w])
    return q / np.linalg.norm(q)


def _yaw(q: Sequence[float]) -> float:
    x, y, z, w = q
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def _wrap(a: float) -> float:
    return float((a + np.pi) % (2 * np.pi) - np.pi)
