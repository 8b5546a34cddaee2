"""What both environments share for ``render_mode="rgb_array"``: checking the mode and drawing the sim."""

from __future__ import annotations

from typing import Any, Optional

from .._hsl import ArgumentError


class RgbArrayRendering:
    """Mixin of an env with a ``sim`` and ``metadata["render_modes"]``: call :meth:`_init_render` first in
    ``__init__``; ``render()`` then returns the (height, width, 3) uint8 image of :mod:`hsl.render`."""

    metadata: dict
    sim: Any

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
