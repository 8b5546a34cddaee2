"""Reading an hsl recording (MCAP, ROS 2 profile, CDR) into numpy arrays for the viewer.

:func:`load` reads what is there and says what is not: every topic the viewer uses is optional, a
truncated file gives the messages before the damage, and each gap is a sentence in
:attr:`Recording.notes` naming the file and what is missing. Only a file that cannot be opened, or
holds no MCAP at all, raises :class:`RecordingError`.

Topics used (all written by ``hsl-sim`` / ``hsl.Sim.record``):

- ``/scene`` (foxglove_msgs/msg/SceneUpdate): the geometry; without it the URDF of
  ``/robot_description`` is drawn (its mesh files resolved next to the recording);
- ``/tf``, ``/tf_static`` (tf2_msgs/msg/TFMessage): the frames over time;
- ``/joint_commands`` (goal [rad]), ``/encoders`` (encoder angle [rad]), ``/joint_states``
  (sensor_msgs/msg/JointState): the commanded-vs-encoder plot (the paper's Fig. 5);
- ``/foot/{left,right}/fsr`` (raw counts, 1 count = 1 mN), ``/foot/{left,right}/wrench``,
  ``/foot/{left,right}/cop`` (geometry_msgs/msg/PointStamped, sole frame [m]) when present,
  otherwise the centre of pressure from the wrench; ``/imu`` (sensor_msgs/msg/Imu).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._hsl import HslError
from . import geometry

FEET = ("left", "right")


class RecordingError(HslError):
    """A recording that cannot be read at all (missing file, not an MCAP)."""


@dataclass
class JointSeries:
    """Per-joint samples: ``t`` (K,) [s], ``names`` (M,), ``values`` (K, M) [rad]."""

    t: np.ndarray
    names: list[str]
    values: np.ndarray

    def column(self, name: str) -> np.ndarray | None:
        return self.values[:, self.names.index(name)] if name in self.names else None


@dataclass
class Series:
    """Samples ``t`` (K,) [s] of ``values`` (K, ...)."""

    t: np.ndarray
    values: np.ndarray


@dataclass
class Recording:
    """What the viewer draws and plots, each part ``None`` (or empty) when the file lacks it."""

    path: Path
    notes: list[str] = field(default_factory=list)
    """Everything missing or damaged, one sentence each."""
    urdf: str | None = None
    entities: list[geometry.Entity] = field(default_factory=list)
    parents: dict[str, str] = field(default_factory=dict)
    """TF tree: child frame -> parent frame."""
    tf_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tf: dict[str, np.ndarray] = field(default_factory=dict)
    """child frame -> (K, 7) parent_from_child [x, y, z, qx, qy, qz, qw] at ``tf_t`` (NaN where absent)."""
    static: dict[str, np.ndarray] = field(default_factory=dict)
    """child frame -> (7,) parent_from_child of /tf_static."""
    joint_states: JointSeries | None = None
    joint_commands: JointSeries | None = None
    encoders: JointSeries | None = None
    imu_gyro: Series | None = None
    imu_accel: Series | None = None
    fsr: dict[str, Series] = field(default_factory=dict)
    """foot -> (K, 4) FSR forces [N] (fsr1..fsr4)."""
    wrench: dict[str, Series] = field(default_factory=dict)
    """foot -> (K, 6) force [N] and torque [N m] in the sole frame."""
    cop: dict[str, Series] = field(default_factory=dict)
    """foot -> (K, 2) centre of pressure in the sole frame [m] (NaN without load)."""
    cop_source: str = ""
    message_count: int = 0

    @property
    def duration(self) -> float:
        ends = [s.t[-1] for s in self._all_series() if len(s.t)]
        starts = [s.t[0] for s in self._all_series() if len(s.t)]
        return float(max(ends) - min(starts)) if ends else 0.0

    @property
    def start(self) -> float:
        starts = [s.t[0] for s in self._all_series() if len(s.t)]
        return float(min(starts)) if starts else 0.0

    def _all_series(self) -> list[Any]:
        out: list[Any] = [Series(self.tf_t, self.tf_t)] if len(self.tf_t) else []
        out += [s for s in (self.joint_states, self.joint_commands, self.encoders, self.imu_gyro) if s]
        out += list(self.fsr.values()) + list(self.wrench.values())
        return out


def _t(msg: Any) -> float:
    return msg.log_time / 1e9


def _joint_series(rows: list[tuple[float, list[str], list[float]]], topic: str, notes: list[str],
                  where: str) -> JointSeries | None:
    if not rows:
        return None
    names = list(rows[0][1])
    good = [(t, v) for t, n, v in rows if list(n) == names and len(v) == len(names)]
    if len(good) < len(rows):
        notes.append(f"{where}: {topic}: {len(rows) - len(good)} of {len(rows)} messages have other joint "
                     f"names or lengths than the first; skipped")
    return JointSeries(np.array([t for t, _ in good]), names, np.array([v for _, v in good], float).reshape(len(good), -1))


def load(path: str | Path) -> Recording:
    """Reads the recording at ``path``; see the module docs."""
    from mcap.exceptions import McapError
    from mcap.reader import NonSeekingReader
    from mcap_ros2.decoder import DecoderFactory

    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise RecordingError(f"{where}: no such recording")
    rec = Recording(path=path)
    notes = rec.notes
    with open(path, "rb") as f:
        magic = f.read(8)
    if magic != b"\x89MCAP0\r\n":
        raise RecordingError(f"{where}: not an MCAP file (it starts with {magic!r})")

    tf_rows: list[tuple[float, dict[str, tuple[str, list[float]]]]] = []
    js, cmd, enc = [], [], []
    gyro, accel = [], []
    fsr: dict[str, list] = {f: [] for f in FEET}
    wrench: dict[str, list] = {f: [] for f in FEET}
    cop: dict[str, list] = {f: [] for f in FEET}
    scene_msgs = []
    topics_seen: set[str] = set()
    undecodable: dict[str, str] = {}
    count = 0
    last_t = None

    def transforms(msg: Any) -> dict[str, tuple[str, list[float]]]:
        out = {}
        for tr in msg.transforms:
            p, q = tr.transform.translation, tr.transform.rotation
            out[tr.child_frame_id] = (tr.header.frame_id, [p.x, p.y, p.z, q.x, q.y, q.z, q.w])
        return out

    with open(path, "rb") as f:
        reader = NonSeekingReader(f, decoder_factories=[DecoderFactory()])
        it = reader.iter_decoded_messages(log_time_order=False)  # streamed: a truncated file keeps its head
        while True:
            try:
                schema, channel, message, decoded = next(it)
            except StopIteration:
                break
            except (McapError, EOFError, ValueError, KeyError, IndexError, struct.error) as err:
                at = f"after t = {last_t:.3f} s" if last_t is not None else "before any message"
                detail = f"{type(err).__name__}: {err}" if str(err) else type(err).__name__
                notes.append(f"{where}: the file is truncated or damaged {at} ({detail}); "
                             f"showing the {count} messages read before it")
                break
            except Exception as err:  # a decoder error on one channel: skip that channel from here on
                notes.append(f"{where}: cannot decode a message ({type(err).__name__}: {err}); stopped reading")
                break
            count += 1
            topic = channel.topic
            topics_seen.add(topic)
            t = _t(message)
            last_t = t
            try:
                if topic == "/tf":
                    tf_rows.append((t, transforms(decoded)))
                elif topic == "/tf_static":
                    for child, (parent, pose) in transforms(decoded).items():
                        rec.parents[child] = parent
                        rec.static[child] = np.array(pose)
                elif topic == "/robot_description":
                    rec.urdf = decoded.data
                elif topic == "/scene":
                    scene_msgs.append(decoded)
                elif topic == "/joint_states":
                    js.append((t, decoded.name, decoded.position))
                elif topic == "/joint_commands":
                    cmd.append((t, decoded.name, decoded.position))
                elif topic == "/encoders":
                    enc.append((t, decoded.name, decoded.position))
                elif topic == "/imu":
                    g, a = decoded.angular_velocity, decoded.linear_acceleration
                    gyro.append((t, [g.x, g.y, g.z]))
                    accel.append((t, [a.x, a.y, a.z]))
                else:
                    parts = topic.strip("/").split("/")
                    if len(parts) == 3 and parts[0] == "foot" and parts[1] in FEET:
                        foot, kind = parts[1], parts[2]
                        if kind == "fsr":
                            # sensor_msgs/JointState: `effort` the sensor forces [N] (`position` the raw
                            # counts, 1 count = 1 mN); older recordings: an array of raw counts in `data`.
                            if hasattr(decoded, "effort"):
                                fsr[foot].append((t, list(decoded.effort)))
                            else:
                                fsr[foot].append((t, [c / 1000.0 for c in decoded.data]))
                        elif kind == "wrench":
                            w = decoded.wrench
                            wrench[foot].append((t, [w.force.x, w.force.y, w.force.z,
                                                     w.torque.x, w.torque.y, w.torque.z]))
                        elif kind == "cop" and hasattr(decoded, "point"):
                            cop[foot].append((t, [decoded.point.x, decoded.point.y]))
            except AttributeError as err:
                undecodable.setdefault(topic, f"{schema.name if schema else '?'}: {err}")
    rec.message_count = count
    for topic, why in sorted(undecodable.items()):
        notes.append(f"{where}: {topic} does not have the expected fields ({why}); ignored")
    if count == 0:
        notes.append(f"{where}: no message could be read")

    # geometry
    for m in scene_msgs:
        ents, n = geometry.from_scene_update(m, f"{where} /scene")
        known = {e["id"] for e in ents}
        rec.entities = [e for e in rec.entities if e["id"] not in known] + ents
        notes.extend(n)
    meshes = geometry.urdf_visual_meshes(rec.urdf) if rec.urdf and scene_msgs else {}
    for e in rec.entities:
        if scene_msgs and not e["primitives"]:
            files = meshes.get(e["frame_id"], [])
            why = (f" (/robot_description gives it mesh {', '.join(map(repr, files))}: the recording Sim could "
                   "not read it, so it was not embedded)" if files else "")
            notes.append(f"{where}: /scene entity {e['id']!r} has no geometry{why}; its frame is drawn as axes")
    if not scene_msgs:
        if rec.urdf is not None:
            notes.append(f"{where}: no /scene (foxglove_msgs/SceneUpdate): drawing the robot from "
                         "/robot_description, its meshes resolved next to the recording")
            rec.entities, n = geometry.from_urdf(rec.urdf, path.parent, f"{where} /robot_description")
            notes.extend(n)
        else:
            notes.append(f"{where}: no /scene and no /robot_description: no robot geometry; the TF frames are "
                         "drawn as axes")
    if rec.urdf is None:
        notes.append(f"{where}: no /robot_description (URDF)")

    # frames
    if tf_rows:
        rec.tf_t = np.array([t for t, _ in tf_rows])
        children: dict[str, str] = {}
        for _, row in tf_rows:
            for child, (parent, _) in row.items():
                children.setdefault(child, parent)
        for child, parent in children.items():
            rec.parents.setdefault(child, parent)
            arr = np.full((len(tf_rows), 7), np.nan)
            for k, (_, row) in enumerate(tf_rows):
                if child in row:
                    arr[k] = row[child][1]
            rec.tf[child] = _fill(arr)
    else:
        notes.append(f"{where}: no /tf: the robot is drawn at its zero pose, it does not move")

    # plots
    rec.joint_states = _joint_series(js, "/joint_states", notes, where)
    rec.joint_commands = _joint_series(cmd, "/joint_commands", notes, where)
    rec.encoders = _joint_series(enc, "/encoders", notes, where)
    if rec.joint_commands is None:
        notes.append(f"{where}: no /joint_commands: the Fig. 5 plot has no commanded angle")
    if rec.encoders is None:
        notes.append(f"{where}: no /encoders: the Fig. 5 plot uses the true joint angle of /joint_states "
                     "instead of the quantised encoder" if rec.joint_states else f"{where}: no /encoders and no "
                     "/joint_states: no joint angle to plot")
    if gyro:
        rec.imu_gyro = Series(np.array([t for t, _ in gyro]), np.array([v for _, v in gyro]))
        rec.imu_accel = Series(np.array([t for t, _ in accel]), np.array([v for _, v in accel]))
    else:
        notes.append(f"{where}: no /imu")
    for foot in FEET:
        if fsr[foot]:
            rec.fsr[foot] = Series(np.array([t for t, _ in fsr[foot]]), np.array([v for _, v in fsr[foot]]))
        else:
            notes.append(f"{where}: no /foot/{foot}/fsr")
        if wrench[foot]:
            rec.wrench[foot] = Series(np.array([t for t, _ in wrench[foot]]),
                                      np.array([v for _, v in wrench[foot]]))
        if cop[foot]:
            rec.cop[foot] = Series(np.array([t for t, _ in cop[foot]]), np.array([v for _, v in cop[foot]]))
            rec.cop_source = "/foot/*/cop"
        elif foot in rec.wrench:
            rec.cop[foot] = cop_from_wrench(rec.wrench[foot])
            rec.cop_source = "computed from /foot/*/wrench (-tau_y / F_z, tau_x / F_z)"
        else:
            notes.append(f"{where}: no /foot/{foot}/cop and no /foot/{foot}/wrench: no centre of pressure")
    return rec


def cop_from_wrench(w: Series, min_force: float = 1.0) -> Series:
    """Centre of pressure (K, 2) [m] in the sole frame from a wrench about the sole origin (NaN below
    ``min_force`` [N] of normal force)."""
    fz, tx, ty = w.values[:, 2], w.values[:, 3], w.values[:, 4]
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.stack([-ty / fz, tx / fz], axis=1)
    c[fz < min_force] = np.nan
    return Series(w.t, c)


def _fill(arr: np.ndarray) -> np.ndarray:
    """Holds the last known row over NaN rows (a frame missing from some /tf messages)."""
    out = arr.copy()
    for k in range(1, len(out)):
        if np.isnan(out[k, 0]):
            out[k] = out[k - 1]
    first = next((k for k in range(len(out)) if not np.isnan(out[k, 0])), None)
    if first:
        out[:first] = out[first]
    return out
