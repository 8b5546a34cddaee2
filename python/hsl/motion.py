"""The walking engines of hsl-motion: the robot-side software that turns a velocity command into 20 joint goals.

Two engines with one interface (:class:`Walker`): ``"darwin"``, the ROBOTIS Darwin-OP / OP3 walking
module's open-loop periodic gait with its gyro balance terms, and ``"zmp"``, ZMP preview control on the
cart-table model (Kajita et al. 2003) with a footstep planner. Their parameters (:class:`WalkParams`) go
by the names of the files teams keep them in: the Darwin-OP framework's ``config.ini`` ``[Walking
Config]`` (mm, degrees, ms in the file) and the OP3 ``param.yaml``, or hsl's ``zmp.toml``; in Python they
are SI (m, rad, s), converted once on reading. Setting one checks the whole set: a bad value raises
:class:`hsl.InvalidWalkParamError` (a ``ValueError``), a misspelt name :class:`hsl.UnknownParamError`
(an ``AttributeError``), and the parameters stay as they were.

A walker runs on its own (:meth:`Walker.tick`: the raw gyro counts in, the goals in ID order and the
plan out, :class:`WalkOutput`) or drives a :class:`hsl.Sim` (:meth:`Walker.step`) exactly as
``hsl-sim walk`` does: every control tick (8 ms) the engine reads the CM730's raw gyro counts and writes
its 20 goals through the servos' goal registers, the leg servos' P gain register set to ``leg_p_gain``
(32, as the framework writes it). The robot first stands ``settle`` seconds, the engine blending into its
walk-ready pose.

Example::

    import hsl
    from hsl.motion import Walker, WalkParams

    params = WalkParams.from_file("config.ini")       # a team's Darwin-OP file, unchanged
    params.foot_height = 0.03                          # [m]
    walker = Walker(params=params)
    walker.command(0.3)                                # vx [m/s], vy [m/s], yaw_rate [rad/s]
    walker.start()
    sim = hsl.Sim()
    walker.step(sim, 7000)                             # 3 s settle + 4 s walking, GIL released
    print(walker.summary()["distance"], sim.base_position)

Errors derive from :class:`hsl.MotionError` (the engines and their files) and :class:`hsl.WalkError`
(a simulated walk, under :class:`hsl.SimError`).
"""

from __future__ import annotations

from ._hsl import Walker, WalkOutput, WalkParams

__all__ = ["Walker", "WalkOutput", "WalkParams", "GAITS"]

#: The engines: Darwin-OP / OP3 walking module, ZMP preview control.
GAITS = ("darwin", "zmp")
