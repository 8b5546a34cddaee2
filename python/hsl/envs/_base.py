"""What the environments share: ``render_mode="rgb_array"`` (checking the mode, drawing the sim) and the fall test,
the latter also as functions over arrays (:func:`upright`, :func:`fallen`) for the vector envs."""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from .._hsl import ArgumentError


def upright(quaternion: Any) -> Any:
    """cos(tilt): the z component of the chest's z axis in the world, from (..., 4) quaternions (x, y, z, w)."""
    q = np.asarray(quaternion)
    x, y = q[..., 0], q[..., 1]
    return 1.0 - 2.0 * (x * x + y * y)


def fallen(upright: Any, height: Any, z0: Any, max_tilt: float, min_height_fraction: float) -> Any:
    """A fall: the chest tilted beyond ``max_tilt`` [rad] or below ``min_height_fraction`` of its start height
    ``z0`` [m] (elementwise over arrays)."""
    return np.logical_or(np.less(upright, np.cos(max_tilt)), np.less(height, min_height_fraction * np.asarray(z0)))


class HslEnvMixin:
    """Mixin of an env with a ``sim`` and ``metadata["render_modes"]``: call :meth:`_init_render` first in
    ``__init__``; ``render()`` then returns the (height, width, 3) uint8 image of :mod:`hsl.render`. The
    fall test needs ``max_tilt`` [rad], ``min_height_fraction`` and the start height ``_z0`` [m]."""

    metadata: dict
    sim: Any
    max_tilt: float
    min_height_fraction: float
    _z0: float

    def _upright(self) -> float:
        """cos(tilt): the z component of the chest's z axis in the world. Quaternion order (x, y, z, w)."""
        return float(upright(self.sim.base_quaternion))

    def _fallen(self, upright: float, height: float) -> bool:
        """A fall: the chest tilted beyond ``max_tilt`` or below ``min_height_fraction`` of its start height."""
        return bool(fallen(upright, height, self._z0, self.max_tilt, self.min_height_fraction))

    def _init_render(self, render_mode: Optional[str], width: int, height: int, hint: str = "") -> None:
        modes = self.metadata["render_modes"]
        if render_mode is not None and render_mode not in modes:
            raise ArgumentError(f"render_mode: expected None or one of {modes}, got {render_mode!r}{hint}")
        self.render_mode = render_mode
        self._renderer: Any = None
        self._render_size = (int(width), int(height))

    def render(self):
        """The (height, width, 3) uint8 image of the robot now (``render_mode="rgb_array"``), else None."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            from ..render import Renderer

            self._renderer = Renderer(*self._render_size)
        return self._renderer.render(self.sim)
