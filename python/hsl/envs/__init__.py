"""Gymnasium environments of hsl (needs ``pip install gymnasium``, or ``pip install hsl[gym]``).

They are registered once both ``hsl`` and ``gymnasium`` are imported, in either order (``import hsl`` does not
import gymnasium itself, to keep its start-up short): ``gymnasium.make("hsl/Stand-v0")`` builds
:class:`hsl.envs.stand.StandEnv` (standing balance), ``gymnasium.make("hsl/Walk-v0")``
:class:`hsl.envs.walk.WalkEnv` (velocity-command following on the walking engine). Both render with
``render_mode="rgb_array"`` (:mod:`hsl.render`). ``gymnasium.make_vec("hsl/Stand-v0", num_envs=8,
vectorization_mode="vector_entry_point")`` builds :class:`hsl.envs.vector.StandVectorEnv`: the 8 envs in one
:class:`hsl.VecSim`, stepped across threads; ``hsl/Walk-v0`` likewise (:class:`hsl.envs.vector.WalkVectorEnv`,
each env its own randomized robot).
"""

from __future__ import annotations

__all__ = ["register_envs", "ENV_IDS"]

#: The environment ids this package registers.
ENV_IDS = ("hsl/Stand-v0", "hsl/Walk-v0")


def register_envs() -> None:
    """Registers ``hsl/Stand-v0`` and ``hsl/Walk-v0`` with gymnasium (idempotent)."""
    from gymnasium.envs.registration import register, registry

    if "hsl/Stand-v0" not in registry:
        register(
            id="hsl/Stand-v0",
            entry_point="hsl.envs.stand:StandEnv",
            vector_entry_point="hsl.envs.vector:StandVectorEnv",
        )
    if "hsl/Walk-v0" not in registry:
        register(
            id="hsl/Walk-v0",
            entry_point="hsl.envs.walk:WalkEnv",
            vector_entry_point="hsl.envs.vector:WalkVectorEnv",
        )
