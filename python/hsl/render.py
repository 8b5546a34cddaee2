"""A small software renderer of a :class:`hsl.Sim`: pure numpy, no GPU, for Gymnasium's ``render_mode="rgb_array"``.

The robot is drawn as its URDF collision boxes (one per link for the built-in MRL-HSL), each posed from
the simulation's link frames (``Sim.frame_pose``), flat-shaded (a Lambert term of a fixed light plus an
ambient part, in the URDF's visual colours) and painted far to near (the painter's algorithm: whole
faces sorted by depth, back faces culled), over a checkered floor (the plane z = 0, 0.1 m squares) and a
sky. The camera is a pinhole looking from a fixed direction at a fixed point; with ``track=True`` it
translates with the chest's ground position (its direction never changes), so a walking robot stays in
view. :meth:`Renderer.project` gives the pixel of any world point, as the image is drawn.

Limitations: faces are sorted whole, so two boxes that interpenetrate can be painted in the wrong order
where they overlap; no shadows, no anti-aliasing; boxes only (a sphere or cylinder collision shape is
drawn as its bounding box); the URDF is the built-in one unless another is given.
"""

from __future__ import annotations

import pathlib
import xml.etree.ElementTree as ET
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from ._hsl import ArgumentError

__all__ = ["Renderer", "collision_boxes"]

_SKY = np.array([200, 215, 235], dtype=np.float64)
_FLOOR = (np.array([92, 140, 88], dtype=np.float64), np.array([110, 160, 104], dtype=np.float64))


def _rpy_matrix(rpy: Sequence[float]) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _urdf_text(urdf: Optional[pathlib.Path]) -> str:
    if urdf is not None:
        return pathlib.Path(urdf).read_text()
    from ._hsl import _builtin_urdf

    return _builtin_urdf()


def collision_boxes(urdf: Optional[pathlib.Path] = None) -> List[Tuple[str, np.ndarray, np.ndarray, np.ndarray]]:
    """The URDF's collision shapes as boxes: (link, link_from_box (4, 4), half extents (3,) [m], RGB colour (3,) in [0, 1])."""
    root = ET.fromstring(_urdf_text(urdf))
    out = []
    for link in root.iter("link"):
        name = link.get("name", "")
        color = np.array([0.6, 0.6, 0.62])
        vis = link.find("visual/material/color")
        if vis is not None and vis.get("rgba"):
            color = np.array([float(c) for c in vis.get("rgba").split()[:3]])
        for col in link.findall("collision"):
            t = np.eye(4)
            o = col.find("origin")
            if o is not None:
                t[:3, 3] = [float(v) for v in o.get("xyz", "0 0 0").split()]
                t[:3, :3] = _rpy_matrix([float(v) for v in o.get("rpy", "0 0 0").split()])
            g = col.find("geometry")
            if g is None:
                continue
            box, sph, cyl = g.find("box"), g.find("sphere"), g.find("cylinder")
            if box is not None:
                half = np.array([float(v) for v in box.get("size").split()]) / 2
            elif sph is not None:
                half = np.full(3, float(sph.get("radius")))
            elif cyl is not None:
                r = float(cyl.get("radius"))
                half = np.array([r, r, float(cyl.get("length")) / 2])
            else:
                continue  # meshes: not drawn
            out.append((name, t, half, color))
    return out


# corners of the unit cube in {-1, 1}^3, and its faces (counter-clockwise seen from outside)
_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64)
_FACES = np.array(
    [
        [0, 1, 3, 2],  # x = -1
        [4, 6, 7, 5],  # x = +1
        [0, 4, 5, 1],  # y = -1
        [2, 3, 7, 6],  # y = +1
        [0, 2, 6, 4],  # z = -1
        [1, 5, 7, 3],  # z = +1
    ]
)
_NORMALS = np.array([[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1]], dtype=np.float64)


class Renderer:
    """Draws a Sim's robot into (height, width, 3) uint8 images (see the module docstring).

    ``target`` is the point looked at [m] (world frame, or relative to the chest's ground position with
    ``track=True``), ``direction`` the camera's offset from it (normalised; scaled to ``distance`` [m]),
    ``fov`` the vertical field of view [rad].
    """

    def __init__(
        self,
        width: int = 320,
        height: int = 240,
        *,
        target: Sequence[float] = (0.0, 0.0, 0.3),
        direction: Sequence[float] = (1.0, -1.6, 0.7),
        distance: float = 1.4,
        fov: float = 0.8,
        track: bool = True,
        urdf: Optional[pathlib.Path] = None,
    ) -> None:
        width, height = int(width), int(height)
        if width < 8 or height < 8 or width > 4096 or height > 4096:
            raise ArgumentError(f"width, height: expected 8..4096 pixels, got {width} x {height}")
        if not (np.isfinite(distance) and distance > 0):
            raise ArgumentError(f"distance: expected a finite distance > 0 m, got {distance}")
        if not (0.05 < fov < 3.0):
            raise ArgumentError(f"fov: expected 0.05..3 rad, got {fov}")
        d = np.asarray(direction, dtype=np.float64)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d[:2]) < 1e-6:
            raise ArgumentError(f"direction: expected 3 finite numbers not straight up or down, got {direction}")
        self.width, self.height = width, height
        self.track = bool(track)
        self.target = np.asarray(target, dtype=np.float64)
        self.offset = d / np.linalg.norm(d) * float(distance)
        # camera frame: z forward (toward the target), x right, y down (image rows)
        fwd = -self.offset / np.linalg.norm(self.offset)
        right = np.cross(fwd, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        down = np.cross(fwd, right)
        self._rot = np.stack([right, down, fwd])  # camera_from_world rotation (rows)
        self._f = 0.5 * height / np.tan(0.5 * fov)
        self._c = np.array([0.5 * width, 0.5 * height])
        self._light = np.array([0.4, -0.3, 0.85]) / np.linalg.norm([0.4, -0.3, 0.85])
        self._boxes = collision_boxes(urdf)
        # pixel rays (world directions) for the floor, and pixel centres for polygon fills
        u, v = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
        cam = np.stack([(u - self._c[0]) / self._f, (v - self._c[1]) / self._f, np.ones_like(u)], axis=-1)
        self._rays = cam @ self._rot  # (H, W, 3) world directions
        self._u, self._v = u, v
        self._eye = self.target + self.offset

    def eye(self, sim=None) -> np.ndarray:
        """The camera position [m] (following the chest with ``track``)."""
        return self._anchor(sim) + self.target + self.offset

    def _anchor(self, sim) -> np.ndarray:
        if sim is None or not self.track:
            return np.zeros(3)
        p = np.asarray(sim.base_position, dtype=np.float64)
        return np.array([p[0], p[1], 0.0])

    def project(self, points: np.ndarray, sim=None) -> np.ndarray:
        """(N, 3) world points [m] -> (N, 3): pixel column, pixel row, depth along the view [m] (the camera
        placed for ``sim`` as :meth:`render` places it)."""
        p = np.atleast_2d(np.asarray(points, dtype=np.float64)) - self.eye(sim)
        c = p @ self._rot.T
        z = c[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = self._f * c[:, :2] / z[:, None] + self._c
        return np.column_stack([uv, z])

    def _floor(self, eye: np.ndarray) -> np.ndarray:
        img = np.empty((self.height, self.width, 3), dtype=np.float64)
        img[:] = _SKY
        rz = self._rays[..., 2]
        hit = rz < -1e-6
        t = np.where(hit, -eye[2] / np.where(hit, rz, -1.0), 0.0)
        x = eye[0] + t * self._rays[..., 0]
        y = eye[1] + t * self._rays[..., 1]
        checker = (np.floor(x / 0.1).astype(np.int64) + np.floor(y / 0.1).astype(np.int64)) % 2 == 0
        far = t > 12.0  # fade into the sky
        floor = np.where(checker[..., None], _FLOOR[0], _FLOOR[1])
        img[hit & ~far] = floor[hit & ~far]
        img[hit & far] = 0.5 * (_SKY + _FLOOR[0])
        return img

    def render(self, sim) -> np.ndarray:
        """The (height, width, 3) uint8 image of ``sim`` now."""
        eye = self.eye(sim)
        img = self._floor(eye)
        polys = []  # (depth, (4, 2) pixel corners, rgb)
        for link, link_from_box, half, color in self._boxes:
            world_from_box = np.asarray(sim.frame_pose(link)) @ link_from_box
            r, t = world_from_box[:3, :3], world_from_box[:3, 3]
            corners = (_CORNERS * half) @ r.T + t
            cam = (corners - eye) @ self._rot.T
            if np.any(cam[:, 2] < 0.02):
                continue  # behind or at the camera: not drawn
            uv = self._f * cam[:, :2] / cam[:, 2:3] + self._c
            for face, n in zip(_FACES, _NORMALS):
                nw = r @ n
                centre = corners[face].mean(axis=0)
                if np.dot(nw, eye - centre) <= 0:
                    continue  # back face
                shade = 0.35 + 0.65 * max(0.0, float(np.dot(nw, self._light)))
                polys.append((float(cam[face, 2].mean()), uv[face], np.clip(color * shade, 0, 1) * 255))
        polys.sort(key=lambda p: -p[0])
        for _, quad, rgb in polys:
            self._fill(img, quad, rgb)
        return np.clip(img, 0, 255).astype(np.uint8)

    def _fill(self, img: np.ndarray, quad: np.ndarray, rgb: np.ndarray) -> None:
        """Fills the convex quadrilateral `quad` (4, 2) [px] with `rgb` (pixel centres inside)."""
        lo = np.floor(quad.min(axis=0)).astype(int)
        hi = np.ceil(quad.max(axis=0)).astype(int)
        c0, r0 = max(lo[0], 0), max(lo[1], 0)
        c1, r1 = min(hi[0], self.width), min(hi[1], self.height)
        if c0 >= c1 or r0 >= r1:
            return
        u = self._u[r0:r1, c0:c1]
        v = self._v[r0:r1, c0:c1]
        area = 0.0
        for k in range(4):
            a, b = quad[k], quad[(k + 1) % 4]
            area += a[0] * b[1] - b[0] * a[1]
        if abs(area) < 1e-9:
            return
        sign = 1.0 if area > 0 else -1.0
        inside = np.ones(u.shape, dtype=bool)
        for k in range(4):
            a, b = quad[k], quad[(k + 1) % 4]
            inside &= sign * ((b[0] - a[0]) * (v - a[1]) - (b[1] - a[1]) * (u - a[0])) >= 0
        img[r0:r1, c0:c1][inside] = rgb


def link_names(boxes: Sequence[Tuple[str, np.ndarray, np.ndarray, np.ndarray]]) -> Dict[str, int]:
    """{link: number of boxes} (for tests and debugging)."""
    out: Dict[str, int] = {}
    for name, *_ in boxes:
        out[name] = out.get(name, 0) + 1
    return out
