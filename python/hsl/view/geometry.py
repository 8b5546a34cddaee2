"""Scene geometry for the viewer: entities locked to TF frames, from a recording's ``/scene``
(foxglove_msgs/msg/SceneUpdate), from ``hsl.Sim.scene()`` or, as a fallback, from a URDF.

An entity is a dict ``{"id", "frame_id", "primitives": [...]}``; a primitive is a dict with ``kind``
(``"mesh"``, ``"box"``, ``"sphere"``, ``"cylinder"``), ``position`` (3,) [m] and ``quaternion``
(x, y, z, w) of the shape in its frame, ``color`` (4,) linear RGBA, and ``vertices`` (V, 3) float32
[m] with ``faces`` (F, 3) uint32 for a mesh, ``size`` (3,) [m] for a box, ``radius`` [m] for a
sphere, ``radius`` and ``length`` [m] for a cylinder along z. Every problem found on the way is
returned as a note (a sentence naming the file and what is missing), never raised: the viewer
shows what it can.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from .._hsl import ArgumentError, HslError

Entity = dict[str, Any]

DEFAULT_COLOR = (0.6, 0.6, 0.6, 1.0)

_STL_RECORD = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])


class MeshFormatError(HslError, ValueError):
    """Bytes that are not a mesh this viewer reads (binary or ASCII STL)."""


def parse_stl(data: bytes, scale: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (3F, 3) float32, faces (F, 3) uint32) of a binary or ASCII STL, times ``scale``."""
    if len(data) >= 84:
        n = int.from_bytes(data[80:84], "little")
        if 84 + 50 * n == len(data):
            if n == 0:
                raise MeshFormatError("binary STL with no triangle")
            rec = np.frombuffer(data, dtype=_STL_RECORD, count=n, offset=84)
            v = rec["v"].reshape(-1, 3).astype(np.float32) * np.asarray(scale, np.float32)
            return v, np.arange(3 * n, dtype=np.uint32).reshape(-1, 3)
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        raise MeshFormatError("neither a binary STL (size != 84 + 50 n) nor an ASCII STL") from None
    pts = [
        [float(x) for x in line.split()[1:4]]
        for line in text.splitlines()
        if line.strip().startswith("vertex")
    ]
    if not pts or len(pts) % 3:
        raise MeshFormatError(f"ASCII STL with {len(pts)} vertices (a positive multiple of 3 expected)")
    v = np.asarray(pts, np.float32) * np.asarray(scale, np.float32)
    return v, np.arange(len(v), dtype=np.uint32).reshape(-1, 3)


def weld(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The same triangles over unique vertices (an STL repeats each vertex in every triangle that uses it):
    a third of the vertices to send and transform; flat shading keeps the CAD edges sharp."""
    v, inverse = np.unique(np.asarray(vertices, np.float32), axis=0, return_inverse=True)
    return v, inverse.reshape(-1)[np.asarray(faces).reshape(-1)].reshape(-1, 3).astype(np.uint32)


def _pose(p: Any) -> tuple[np.ndarray, np.ndarray]:
    o, q = p.position, p.orientation
    return np.array([o.x, o.y, o.z]), np.array([q.x, q.y, q.z, q.w])


def _color(c: Any) -> tuple[float, float, float, float]:
    return (float(c.r), float(c.g), float(c.b), float(c.a))


def from_scene_update(msg: Any, where: str) -> tuple[list[Entity], list[str]]:
    """Entities of a decoded foxglove_msgs/msg/SceneUpdate (as mcap-ros2-support decodes it)."""
    entities: list[Entity] = []
    notes: list[str] = []
    for e in msg.entities:
        prims = []
        for c in e.cubes:
            pos, quat = _pose(c.pose)
            prims.append(dict(kind="box", position=pos, quaternion=quat, color=_color(c.color),
                              size=np.array([c.size.x, c.size.y, c.size.z])))
        for s in e.spheres:
            pos, quat = _pose(s.pose)
            prims.append(dict(kind="sphere", position=pos, quaternion=quat, color=_color(s.color),
                              radius=0.5 * float(s.size.x)))
        for c in e.cylinders:
            pos, quat = _pose(c.pose)
            prims.append(dict(kind="cylinder", position=pos, quaternion=quat, color=_color(c.color),
                              radius=0.5 * float(c.size.x), length=float(c.size.z)))
        for m in e.models:
            pos, quat = _pose(m.pose)
            label = f"{where}: entity {e.id!r} model"
            if not m.data:
                notes.append(f"{label}: no embedded data (url {m.url!r} is not fetched); not drawn")
                continue
            if m.media_type not in ("model/stl", "application/sla"):
                notes.append(f"{label}: media type {m.media_type!r} is not supported (model/stl is); not drawn")
                continue
            try:
                v, f = parse_stl(bytes(m.data), (m.scale.x, m.scale.y, m.scale.z))
            except MeshFormatError as err:
                notes.append(f"{label}: {err}; not drawn")
                continue
            color = _color(m.color) if m.override_color else DEFAULT_COLOR
            prims.append(dict(kind="mesh", position=pos, quaternion=quat, color=color, vertices=v, faces=f))
        entities.append(dict(id=e.id, frame_id=e.frame_id, primitives=prims))
    return entities, notes


def _floats(s: str | None, n: int, default: float) -> np.ndarray:
    if not s:
        return np.full(n, default)
    try:
        v = [float(x) for x in s.split()]
    except ValueError:
        raise ArgumentError(f"expected {n} numbers, got {s!r}") from None
    if len(v) != n:
        raise ArgumentError(f"expected {n} numbers, got {s!r}")
    return np.array(v)


def _quat_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """(x, y, z, w) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy / 2.0
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    ])


def from_urdf(urdf: str, base_dir: Path | None, where: str) -> tuple[list[Entity], list[str]]:
    """Entities of the visuals of a URDF text, one per link (frame = the link), with their material
    colours. Relative mesh paths resolve against ``base_dir``; ``package://`` against the folders of
    ``ROS_PACKAGE_PATH``. A mesh that does not resolve or does not parse is a note, not an error; a link whose
    visuals all failed is an entity with no primitive (the viewer draws that frame's axes)."""
    notes: list[str] = []
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError as err:
        return [], [f"{where}: the robot description is not valid XML ({err}); no robot geometry"]
    named = {}
    for m in root.findall("material"):
        c = m.find("color")
        if c is not None and m.get("name"):
            named[m.get("name")] = tuple(_floats(c.get("rgba"), 4, 1.0))
    entities = []
    for link in root.findall("link"):
        name = link.get("name", "")
        prims = []
        for k, vis in enumerate(link.findall("visual")):
            label = f"{where}: link {name!r} visual {k}"
            try:
                origin = vis.find("origin")
                xyz = _floats(origin.get("xyz") if origin is not None else None, 3, 0.0)
                rpy = _floats(origin.get("rpy") if origin is not None else None, 3, 0.0)
                color = DEFAULT_COLOR
                mat = vis.find("material")
                if mat is not None:
                    c = mat.find("color")
                    if c is not None:
                        color = tuple(_floats(c.get("rgba"), 4, 1.0))
                    elif mat.get("name") in named:
                        color = named[mat.get("name")]
                geom = vis.find("geometry")
                shape = geom[0] if geom is not None and len(geom) else None
                base = dict(position=xyz, quaternion=_quat_from_rpy(rpy), color=color)
                if shape is None:
                    notes.append(f"{label}: no geometry")
                elif shape.tag == "box":
                    prims.append(dict(base, kind="box", size=_floats(shape.get("size"), 3, 0.0)))
                elif shape.tag == "sphere":
                    prims.append(dict(base, kind="sphere", radius=float(shape.get("radius", 0))))
                elif shape.tag in ("cylinder", "capsule"):
                    prims.append(dict(base, kind="cylinder", radius=float(shape.get("radius", 0)),
                                      length=float(shape.get("length", 0))))
                elif shape.tag == "mesh":
                    mesh = _load_mesh(shape.get("filename", ""), _floats(shape.get("scale"), 3, 1.0),
                                      base_dir, label, notes)
                    if mesh is not None:
                        prims.append(dict(base, kind="mesh", vertices=mesh[0], faces=mesh[1]))
                else:
                    notes.append(f"{label}: geometry <{shape.tag}> is not drawn")
            except (ValueError, TypeError) as err:
                notes.append(f"{label}: {err}")
        if prims or link.findall("visual"):  # a link whose visuals all failed: an empty entity (its axes are drawn)
            entities.append(dict(id=f"robot/{name}", frame_id=name, primitives=prims))
    return entities, notes


def _mesh_candidates(filename: str, base_dir: Path | None) -> list[Path]:
    """Where a URDF mesh file name may be: relative to ``base_dir``, or under a ``ROS_PACKAGE_PATH`` folder
    (none for a ``package://`` name without ROS_PACKAGE_PATH)."""
    rel = filename.removeprefix("file://")
    if rel.startswith("package://"):
        pkg, _, rest = rel[len("package://"):].partition("/")
        return [Path(p) / pkg / rest for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    p = Path(rel)
    return [p] if p.is_absolute() or base_dir is None else [base_dir / p]


def _not_found(filename: str, candidates: list[Path], label: str) -> str:
    if not candidates:
        return f"{label}: mesh {filename!r} is a package:// path and ROS_PACKAGE_PATH is not set; not drawn"
    looked = ", ".join(str(c) for c in candidates)
    return f"{label}: mesh {filename!r} does not resolve (looked for {looked}); not drawn"


def urdf_visual_meshes(urdf: str) -> dict[str, list[str]]:
    """link -> the file names of its visual meshes, in document order (empty for text that is no XML)."""
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError:
        return {}
    out: dict[str, list[str]] = {}
    for link in root.findall("link"):
        for mesh in link.findall("visual/geometry/mesh"):
            out.setdefault(link.get("name", ""), []).append(mesh.get("filename", ""))
    return out


def unresolved_meshes(urdf: str, base_dir: Path | None, where: str) -> list[str]:
    """A note for each visual mesh of a URDF text that is no file (as :func:`from_urdf` would say it), without
    reading the meshes."""
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError:
        return []  # said by whoever parses it
    notes = []
    for link in root.findall("link"):
        for k, vis in enumerate(link.findall("visual")):
            mesh = vis.find("geometry/mesh")
            if mesh is None:
                continue
            filename = mesh.get("filename", "")
            candidates = _mesh_candidates(filename, base_dir)
            if not any(c.is_file() for c in candidates):
                notes.append(_not_found(filename, candidates, f"{where}: link {link.get('name', '')!r} visual {k}"))
    return notes


def _load_mesh(filename: str, scale: np.ndarray, base_dir: Path | None, label: str,
               notes: list[str]) -> tuple[np.ndarray, np.ndarray] | None:
    candidates = _mesh_candidates(filename, base_dir)
    for c in candidates:
        if c.is_file():
            try:
                return parse_stl(c.read_bytes(), tuple(scale))
            except MeshFormatError as err:
                notes.append(f"{label}: mesh {c}: {err}; not drawn")
                return None
    notes.append(_not_found(filename, candidates, label))
    return None


def parent_from_child(world: np.ndarray, parent: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``parent_from_child`` poses of frames given as ``world_from_frame`` rows: ``world`` (N, 7) [x, y, z [m],
    qx, qy, qz, qw], ``parent`` (N,) the row of each frame's parent (-1: the world). Written into ``out``
    (N, 7), which is returned; ``out`` must not be ``world``. (Component arithmetic on (N,) columns: np.cross
    costs more than all of it for 21 rows.)"""
    out[:] = world
    rows = np.flatnonzero(parent >= 0)
    if not len(rows):
        return out
    p, c = world[parent[rows]].T, world[rows].T
    ux, uy, uz, w = -p[3], -p[4], -p[5], p[6]  # conj(q_parent)
    dx, dy, dz = c[0] - p[0], c[1] - p[1], c[2] - p[2]
    # rotate d by conj(q_parent): d + w t + u x t, t = 2 u x d
    tx, ty, tz = 2 * (uy * dz - uz * dy), 2 * (uz * dx - ux * dz), 2 * (ux * dy - uy * dx)
    o = out[rows].T
    o[0] = dx + w * tx + (uy * tz - uz * ty)
    o[1] = dy + w * ty + (uz * tx - ux * tz)
    o[2] = dz + w * tz + (ux * ty - uy * tx)
    # conj(q_parent) * q_child
    vx, vy, vz, s = c[3], c[4], c[5], c[6]
    o[3] = w * vx + s * ux + (uy * vz - uz * vy)
    o[4] = w * vy + s * uy + (uz * vx - ux * vz)
    o[5] = w * vz + s * uz + (ux * vy - uy * vx)
    o[6] = w * s - (ux * vx + uy * vy + uz * vz)
    out[rows] = o.T
    return out


def urdf_body_parents(urdf: str, bodies: list[str]) -> dict[str, str]:
    """Each body's parent body in a URDF's joint tree (``"world"`` for a root), over links that are not bodies
    (merged by fixed joints). Raises ValueError for text that is not a URDF or holds a body as no link."""
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError as err:
        raise ValueError(f"not valid XML ({err})") from None
    links = {link.get("name") for link in root.findall("link")}
    up: dict[str, str] = {}
    for j in root.findall("joint"):
        p, c = j.find("parent"), j.find("child")
        if p is not None and c is not None:
            up[str(c.get("link"))] = str(p.get("link"))
    missing = [b for b in bodies if b not in links]
    if missing:
        raise ValueError(f"no link named {', '.join(missing)}")
    body_set, out = set(bodies), {}
    for b in bodies:
        link, seen = up.get(b), {b}
        while link is not None and link not in body_set and link not in seen:
            seen.add(link)
            link = up.get(link)
        out[b] = link if link is not None and link in body_set else "world"
    return out
