"""The browser viewer (viser: a three.js page served from Python): replay of a recording and the live view
of a running :class:`hsl.Sim`."""

from __future__ import annotations

import math
import threading
import time
from pathlib import Path
from typing import Any, Optional

import numpy as np

from .._hsl import ArgumentError

from . import geometry
from .recording import FEET, JointSeries, Recording, load

# A camera that frames the standing robot (83 cm) from the front left.
CAMERA_POSITION = (1.3, 0.9, 0.75)
CAMERA_LOOK_AT = (0.0, 0.0, 0.35)
CAMERA_FOV = math.radians(50.0)  # vertical
MAX_PLOT_POINTS = 2000
# What a frame leaves unsent: a frame that moved less than this since its pose was last sent [m] ...
POSITION_TOLERANCE = 1e-4
# ... or turned less than this [rad] (0.03 deg: 0.18 mm at the 35 cm of a leg). The default camera shows about
# 2 mm a pixel at the robot; along a chain of the hierarchy the errors add (a foot: at most 0.9 mm).
ANGLE_TOLERANCE = 5e-4
AXES_LENGTH = 0.05  # [m] of the axes drawn for a frame whose geometry is missing
PLOT_PERIOD = 0.25  # [s] between updates of the live plots (the robot: every frame)
PLOT_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")


def _server(port: int, host: str) -> Any:
    import viser

    server = viser.ViserServer(host=host, port=port, verbose=False)
    server.scene.set_up_direction("+z")
    server.initial_camera.position = CAMERA_POSITION
    server.initial_camera.look_at = CAMERA_LOOK_AT
    server.initial_camera.fov = CAMERA_FOV
    server.scene.add_grid("/grid", width=4.0, height=4.0, cell_size=0.1, section_size=1.0, position=(0, 0, 0.0005))
    return server


def _wxyz(q_xyzw: np.ndarray) -> tuple[float, float, float, float]:
    return (float(q_xyzw[3]), float(q_xyzw[0]), float(q_xyzw[1]), float(q_xyzw[2]))


def _rgb(color: Any) -> tuple[int, int, int]:
    return tuple(int(round(255 * min(max(float(c), 0.0), 1.0))) for c in color[:3])  # type: ignore[return-value]


class SceneTree:
    """The TF frames as viser scene nodes (``/world/<parent>/.../<frame>``) with each entity drawn under its
    frame. ``parents`` maps child frame -> parent frame; ``world`` is the root."""

    def __init__(self, server: Any, parents: dict[str, str], entities: list[geometry.Entity], notes: list[str],
                 where: str) -> None:
        self.server = server
        self.parents = dict(parents)
        self.paths: dict[str, str] = {"world": "/world"}
        self.nodes: dict[str, Any] = {"world": server.scene.add_frame("/world", show_axes=False)}
        for frame in list(self.parents):
            self._path(frame, notes, where)
        self.entity_nodes: list[Any] = []
        drawn = 0
        drawn_in: set[str] = set()  # frames that carry something drawn
        empty: set[str] = set()  # frames an entity is locked to that drew nothing (a mesh that did not load)
        for e in entities:
            frame = e["frame_id"]
            if frame not in self.paths:
                notes.append(f"{where}: entity {e['id']!r} is locked to frame {frame!r}, which no transform "
                             "names; drawn at the world origin")
                frame = "world"
            base = self.paths[frame]
            for k, p in enumerate(e["primitives"]):
                name = f"{base}/{e['id'].replace('/', '_')}_{k}"
                kw = dict(wxyz=_wxyz(np.asarray(p["quaternion"])), position=tuple(map(float, p["position"])))
                color = _rgb(p["color"])
                kind = p["kind"]
                if kind == "mesh":
                    v, f = geometry.weld(p["vertices"], p["faces"])
                    h = server.scene.add_mesh_simple(name, v, f, color=color,
                                                     flat_shading=True, cast_shadow=False, receive_shadow=False, **kw)
                elif kind == "box":
                    h = server.scene.add_box(name, color=color, dimensions=tuple(map(float, p["size"])), **kw)
                elif kind == "sphere":
                    h = server.scene.add_icosphere(name, radius=float(p["radius"]), color=color, **kw)
                elif kind == "cylinder":
                    h = server.scene.add_cylinder(name, radius=float(p["radius"]), height=float(p["length"]),
                                                  color=color, **kw)
                else:
                    notes.append(f"{where}: entity {e['id']!r}: primitive kind {kind!r} is not drawn")
                    continue
                self.entity_nodes.append((e["id"], h))
                drawn += 1
                drawn_in.add(frame)
            if frame not in drawn_in:
                empty.add(frame)
        self.drawn = drawn
        # What cannot be drawn is shown as its frame's axes (5 cm): every frame when nothing is drawn at all
        # (a recording without geometry), else the frames whose geometry did not load.
        self.axes = sorted((set(self.paths) - {"world"}) if not drawn else (empty - drawn_in - {"world"}))
        for frame in self.axes:
            node = self.nodes[frame]
            node.axes_length, node.axes_radius = AXES_LENGTH, 0.06 * AXES_LENGTH
            node.show_axes = True

    def _path(self, frame: str, notes: list[str], where: str, depth: int = 0) -> str:
        if frame in self.paths:
            return self.paths[frame]
        parent = self.parents.get(frame)
        if parent is None or depth > 256:
            if depth > 256:
                notes.append(f"{where}: the TF tree has a cycle through {frame!r}")
            parent_path = "/world"
        else:
            parent_path = self._path(parent, notes, where, depth + 1)
        path = f"{parent_path}/{frame}"
        self.paths[frame] = path
        self.nodes[frame] = self.server.scene.add_frame(path, show_axes=False)
        return path

    def set(self, frame: str, pose: np.ndarray) -> None:
        """``parent_from_frame`` as [x, y, z, qx, qy, qz, qw], sent as it is (see :class:`PoseBatch`)."""
        node = self.nodes.get(frame)
        if node is not None:
            node.position = tuple(map(float, pose[:3]))
            node.wxyz = _wxyz(pose[3:7])

    def set_robot_visible(self, visible: bool) -> None:
        """Shows or hides the robot's entities (ids ``robot/...``); the floor and other objects stay."""
        for entity_id, h in self.entity_nodes:
            if entity_id.startswith("robot/"):
                h.visible = visible


class PoseBatch:
    """Frames of a :class:`SceneTree` posed together, each update sending only what moved visibly: viser 1.1 sends
    one message per handle and per position or orientation (about 50 us of this process each, and more in its
    server thread), so a robot that stands sends almost nothing, and a frame's position whose parent carries it
    (a revolute joint: only the orientation changes) is sent once.

    :meth:`set` takes (N, 7) ``parent_from_frame`` rows [x, y, z [m], qx, qy, qz, qw] in ``frames`` order and
    sends a frame's position if it moved more than ``position_tolerance`` [m] from the one last sent, its
    orientation if it turned more than ``angle_tolerance`` [rad] from the one last sent; so what is drawn is
    never further than that from the truth, per frame of the tree. Frames the tree does not hold are left out."""

    def __init__(self, tree: SceneTree, frames: list[str], position_tolerance: float = POSITION_TOLERANCE,
                 angle_tolerance: float = ANGLE_TOLERANCE) -> None:
        self.frames = list(frames)
        self.handles = [tree.nodes.get(f) for f in self.frames]
        self.sent = np.full((len(self.frames), 7), np.nan)
        """The last pose sent of each frame (NaN: never)."""
        self.messages = 0
        """Position and orientation messages sent so far."""
        self._tol2 = float(position_tolerance) ** 2
        self._cos = math.cos(0.5 * float(angle_tolerance))  # |q1 . q2| = cos(angle / 2)

    def set(self, poses: np.ndarray) -> int:
        """Sends what moved (call it inside ``server.atomic()``); returns the number of messages."""
        d = poses[:, :3] - self.sent[:, :3]
        moved = ~(np.einsum("ij,ij->i", d, d) <= self._tol2)  # NaN (never sent): moved
        turned = ~(np.abs(np.einsum("ij,ij->i", poses[:, 3:], self.sent[:, 3:])) >= self._cos)
        todo = np.flatnonzero(moved | turned)
        n = 0
        for k in todo:
            h = self.handles[k]
            if h is None:
                continue
            if moved[k]:
                h.position = poses[k, :3]
                n += 1
            if turned[k]:
                x, y, z, w = poses[k, 3:]
                h.wxyz = (w, x, y, z)
                n += 1
        self.sent[moved, :3] = poses[moved, :3]
        self.sent[turned, 3:] = poses[turned, 3:]
        self.messages += n
        return n


def _decimate(t: np.ndarray, *ys: np.ndarray) -> tuple[np.ndarray, ...]:
    step = max(1, int(np.ceil(len(t) / MAX_PLOT_POINTS)))
    return (t[::step],) + tuple(y[::step] for y in ys)


def _plot(server: Any, title: str, t: np.ndarray, ys: list[np.ndarray], labels: list[str], unit: str,
          dashed: tuple[int, ...] = ()) -> Any:
    import viser.uplot as up

    data = _decimate(np.asarray(t, float), *[np.nan_to_num(np.asarray(y, float), nan=np.nan) for y in ys])
    series = [up.Series(label="t [s]")] + [
        up.Series(label=f"{lab} [{unit}]", stroke=PLOT_COLORS[k % len(PLOT_COLORS)], width=1.5,
                  **({"dash": [6, 4]} if k in dashed else {}))
        for k, lab in enumerate(labels)
    ]
    return server.gui.add_uplot(data=data, series=tuple(series), title=title, aspect=1.6,
                                scales={"x": up.Scale(time=False, auto=True), "y": up.Scale(auto=True)},
                                legend=up.Legend(show=True))


class Replay:
    """A recording in the browser: the robot, a timeline (play / pause / scrub, speed, loop) and the plots.
    The page is served from background threads as soon as it is built; :meth:`serve` blocks until Ctrl-C."""

    def __init__(self, recording: str | Path | Recording, port: int = 8080, host: str = "127.0.0.1") -> None:
        self.rec = recording if isinstance(recording, Recording) else load(recording)
        rec = self.rec
        where = str(rec.path)
        for n in rec.notes:
            print(f"hsl.view: {n}")
        self.server = _server(port, host)
        self.tree = SceneTree(self.server, rec.parents, rec.entities, rec.notes, where)
        for frame, pose in rec.static.items():
            self.tree.set(frame, pose)
        # /tf as one (K, N, 7) array: a time is one row of poses, sent where they moved
        self._tf_batch = PoseBatch(self.tree, list(rec.tf))
        self._tf = np.stack([rec.tf[f] for f in self._tf_batch.frames], axis=1) if rec.tf else np.zeros((0, 0, 7))
        self.t0 = rec.start
        self._playing = False
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._build_gui()
        self.show(0.0)

    @property
    def url(self) -> str:
        return f"http://{self.server.get_host()}:{self.server.get_port()}/"

    # --- GUI -------------------------------------------------------------------------------------
    def _build_gui(self) -> None:
        rec, gui = self.rec, self.server.gui
        duration = max(rec.duration, 1e-3)
        period = float(np.median(np.diff(rec.tf_t))) if len(rec.tf_t) > 1 else 0.01
        with gui.add_folder("Timeline"):
            self.time = gui.add_slider("t [s]", min=0.0, max=duration, step=max(period, 1e-4), initial_value=0.0)
            self.play = gui.add_button("Play", icon=None)
            self.speed = gui.add_dropdown("Speed", options=("0.1x", "0.25x", "0.5x", "1x", "2x"), initial_value="1x")
            self.loop = gui.add_checkbox("Loop", initial_value=True)
            self.show_robot = gui.add_checkbox("Robot", initial_value=True)
        self.time.on_update(lambda _: self.show(self.time.value))
        self.play.on_click(lambda _: self.toggle())
        self.show_robot.on_update(lambda _: self.tree.set_robot_visible(self.show_robot.value))
        with gui.add_folder("Recording", expand_by_default=False):
            lines = [f"**{rec.path.name}**: {rec.message_count} messages, {rec.duration:.2f} s"]
            if rec.notes:
                lines.append("Missing or damaged:")
                lines += [f"- {n.replace(str(rec.path) + ': ', '')}" for n in rec.notes]
            else:
                lines.append("Every topic the viewer uses is present.")
            self.info = gui.add_markdown("\n".join(lines))
        self._build_plots()

    def _joint_names(self) -> list[str]:
        for s in (self.rec.joint_commands, self.rec.encoders, self.rec.joint_states):
            if s is not None:
                return list(s.names)
        return []

    def _build_plots(self) -> None:
        rec, gui = self.rec, self.server.gui
        names = self._joint_names()
        with gui.add_folder("Fig. 5: commanded vs encoder"):
            if names:
                self.joint = gui.add_dropdown("Joint", options=tuple(names), initial_value=names[0])
                t, ys, labels = self._fig5_data(names[0])
                if ys:
                    self.fig5 = _plot(self.server, names[0], t, ys, labels, "deg",
                                      dashed=(0,) if len(ys) == 2 else ())
                    self.joint.on_update(lambda _: self._show_joint(self.joint.value))
                else:
                    gui.add_markdown("No joint angle in this recording.")
            else:
                gui.add_markdown("No joint topic in this recording.")
        with gui.add_folder("Feet: FSR and centre of pressure", expand_by_default=False):
            for foot in FEET:
                if foot in rec.fsr:
                    s = rec.fsr[foot]
                    _plot(self.server, f"{foot} FSR", s.t - self.t0, [s.values[:, k] for k in range(s.values.shape[1])],
                          [f"fsr{k + 1}" for k in range(s.values.shape[1])], "N")
                if foot in rec.cop:
                    s = rec.cop[foot]
                    _plot(self.server, f"{foot} COP (sole frame)", s.t - self.t0,
                          [1000 * s.values[:, 0], 1000 * s.values[:, 1]], ["x", "y"], "mm")
            if not rec.fsr and not rec.cop:
                gui.add_markdown("No foot topic in this recording.")
        with gui.add_folder("IMU", expand_by_default=False):
            if rec.imu_gyro is not None and rec.imu_accel is not None:
                g, a = rec.imu_gyro, rec.imu_accel
                _plot(self.server, "gyro", g.t - self.t0, [g.values[:, k] for k in range(3)], ["x", "y", "z"], "rad/s")
                _plot(self.server, "accelerometer", a.t - self.t0, [a.values[:, k] for k in range(3)],
                      ["x", "y", "z"], "m/s²")
            else:
                gui.add_markdown("No /imu in this recording.")

    def _fig5_data(self, joint: str) -> tuple[np.ndarray, list[np.ndarray], list[str]]:
        """(t [s], [commanded, encoder] [deg], labels) of one joint, on the first series' times."""
        rec = self.rec
        enc_src: JointSeries | None = rec.encoders or rec.joint_states
        parts = []
        if rec.joint_commands is not None and joint in rec.joint_commands.names:
            parts.append((rec.joint_commands.t, rec.joint_commands.column(joint), "commanded"))
        if enc_src is not None and joint in enc_src.names:
            label = "encoder" if enc_src is rec.encoders else "joint angle"
            parts.append((enc_src.t, enc_src.column(joint), label))
        if not parts:
            return np.zeros(0), [], []
        t = parts[0][0]
        ys = [np.degrees(y if np.array_equal(tk, t) else np.interp(t, tk, y)) for tk, y, _ in parts]
        return t - self.t0, ys, [lab for _, _, lab in parts]

    def _show_joint(self, joint: str) -> None:
        t, ys, _ = self._fig5_data(joint)
        self.fig5.data = _decimate(t, *ys)
        self.fig5.title = joint

    # --- playback ----------------------------------------------------------------------------------
    def show(self, t: float) -> None:
        """Draws the robot at ``t`` [s] from the start (the /tf sample at or before it)."""
        rec = self.rec
        if not len(rec.tf_t):
            return
        k = int(np.clip(np.searchsorted(rec.tf_t, self.t0 + t, side="right") - 1, 0, len(rec.tf_t) - 1))
        with self.server.atomic():
            self._tf_batch.set(self._tf[k])

    def toggle(self) -> None:
        if self._playing:
            self._playing = False
            self.play.label = "Play"
            return
        self._playing = True
        self.play.label = "Pause"
        if self._thread is None or not self._thread.is_alive():
            self._thread = threading.Thread(target=self._run, name="hsl.view replay", daemon=True)
            self._thread.start()

    def _run(self) -> None:
        last = time.monotonic()
        while not self._stop.is_set():
            time.sleep(1 / 30)
            now = time.monotonic()
            if not self._playing:
                last = now
                continue
            speed = float(self.speed.value.rstrip("x"))
            t = self.time.value + (now - last) * speed
            last = now
            if t > self.time.max:
                if self.loop.value:
                    t = 0.0
                else:
                    t = self.time.max
                    self._playing = False
                    self.play.label = "Play"
            self.time.value = t  # on_update draws it

    def serve(self) -> None:
        """Blocks until Ctrl-C."""
        print(f"hsl.view: {self.rec.path} at {self.url} (Ctrl-C to stop)")
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
        finally:
            self.close()

    def close(self) -> None:
        self._stop.set()
        self.server.stop()


class _Rolling:
    """The live plots' last ``capacity`` samples in preallocated ring buffers (nothing allocated per frame):
    ``t`` [s] and named rows of fixed widths."""

    def __init__(self, capacity: int, widths: dict[str, int]) -> None:
        self.capacity = capacity
        self.t = np.empty(capacity)
        self.rows = {name: np.empty((capacity, w)) for name, w in widths.items()}
        self.count = 0  # samples held
        self.head = 0  # where the next goes

    def clear(self) -> None:
        self.count = self.head = 0

    def append(self, t: float, **rows: Any) -> None:  # arrays of the rows' widths, or a scalar for all
        if self.count and t < self.t[(self.head - 1) % self.capacity]:
            self.clear()  # the sim was reset: time went back
        k = self.head
        self.t[k] = t
        for name, v in rows.items():
            self.rows[name][k] = v
        self.head = (k + 1) % self.capacity
        self.count = min(self.count + 1, self.capacity)

    def window(self, seconds: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Copies, oldest first, of the samples of the last ``seconds``."""
        order = (self.head - self.count + np.arange(self.count)) % self.capacity
        t = self.t[order]
        keep = order[t >= t[-1] - seconds] if self.count else order
        return self.t[keep], {name: r[keep] for name, r in self.rows.items()}


class Viewer:
    """The live view of a running :class:`hsl.Sim`: the robot follows the simulation while a script steps it,
    with rolling plots (commanded vs encoder of one joint, FSR total per foot, IMU gyro).

    A background thread draws the sim ``rate`` times a second while it is idle (between calls, in a notebook);
    while ``sim.step`` runs the sim is busy and that frame is skipped, so the simulation never waits for the
    viewer. A script that steps in a tight loop calls :meth:`update` after each step: it draws at most ``rate``
    times a second and returns at once otherwise. While no page is open nothing is drawn (an update that finds
    no client counts in :attr:`idle` and costs a look at viser's client list): a page opened later gets the
    scene as last drawn and the next frame within ``1 / rate``. ``draw_without_page=True`` draws regardless
    (to measure the drawing alone, as ``benches/view_overhead.py --no-browser`` does).

    A frame reads ``sim.body_poses()`` once, turns it into each body's pose in its parent body's frame (the
    URDF's tree, so a joint's motion is one orientation message) and sends only what moved visibly
    (:class:`PoseBatch`: ``POSITION_TOLERANCE``, ``ANGLE_TOLERANCE``); the plots are redrawn every
    ``PLOT_PERIOD`` (0.25 s) in the same message window.

    ``budget`` caps the share of the caller's time that drawing takes (default 0.04: 4 %): the viewer measures
    what a frame costs (:attr:`frame_cost`, a running mean of its CPU time: the drawing thread's, and that of
    viser's server thread, which encodes and sends the frame's messages while the script steps; CPU time, not
    wall time, which on a shared machine holds whatever the OS gave other processes meanwhile) and draws no
    more often than ``cost / budget`` apart, so on a slow machine it lowers its frame rate rather than the
    simulation's speed (``budget=None``: always ``rate``). What it costs the simulation in all is more than the
    frames' own CPU time (the caches it shares, the messages' memory): 5.7 % of its CPU per step at 4 %
    (``benches/view_overhead.py``), 9–12 % at 5 %, hence the default, under the 10 % a view may cost. Use it
    as a context manager or call :meth:`close`.
    """

    def __init__(self, sim: Any, port: int = 8080, host: str = "127.0.0.1", rate: float = 30.0,
                 plots: bool = True, window: float = 10.0, budget: Optional[float] = 0.04,
                 draw_without_page: bool = False) -> None:
        rate, window = _number("rate", rate), _number("window", window)
        budget = None if budget is None else _number("budget", budget)
        if not rate > 0 or not math.isfinite(rate):
            raise ArgumentError(f"rate {rate}: frames per second must be positive and finite")
        if budget is not None and not 0 < budget <= 1:
            raise ArgumentError(f"budget {budget}: a share of the time in (0, 1]")
        if not window > 0 or not math.isfinite(window):
            raise ArgumentError(f"window {window}: the plots' time span [s] must be positive and finite")
        self.sim = sim
        self.rate = float(rate)
        self.budget = budget
        self.frame_cost = 0.0
        """Running mean of a drawn frame's CPU time [s]: the thread that drew it, and viser's server threads."""
        self.window = float(window)
        self.notes: list[str] = []
        before = set(threading.enumerate())
        self.server = _server(port, host)
        self._server_clocks = _cpu_clocks([t for t in threading.enumerate() if t not in before])
        self.bodies = list(sim.body_names)
        entities = sim.scene()
        self.has_ball = bool(getattr(sim, "has_ball", False))
        parents = _body_parents(sim, self.bodies, self.notes)
        frames = list(self.bodies)
        if self.has_ball:  # the ball entity is locked to the "ball" frame, moved like a body
            parents["ball"] = "world"
            frames.append("ball")
        self.parents = parents
        """Each drawn frame's parent frame (``"world"`` or a body)."""
        self.tree = SceneTree(self.server, parents, entities, self.notes, "hsl.Sim")
        for n in self.notes:
            print(f"hsl.view: {n}")
        if self.notes:  # said on the page too, beside what is drawn
            with self.server.gui.add_folder("Missing or damaged"):
                self.server.gui.add_markdown("\n".join(f"- {n}" for n in self.notes))
        self.poses = PoseBatch(self.tree, frames)
        index = {f: k for k, f in enumerate(frames)}
        self._parent_row = np.array([index.get(parents[f], -1) for f in frames])
        self._world = np.zeros((len(frames), 7))
        self._local = np.zeros((len(frames), 7))
        self.frames = 0
        self.skipped = 0
        self.idle = 0
        """Updates that were due but found no page open (nothing drawn)."""
        self.draw_without_page = bool(draw_without_page)
        self._plots: dict[str, Any] = {}
        self._names = list(sim.joint_names)
        self._last_plot = -math.inf
        self._hist = _Rolling(int(math.ceil(self.window * self.rate * 1.25)) + 2,
                              {"goal": len(self._names), "encoder": len(self._names),
                               "fsr": len(sim.foot_names), "gyro": 3})
        if plots:
            gui = self.server.gui
            with gui.add_folder("Live"):
                self.time_md = gui.add_markdown("t = 0.000 s")
                self.joint = gui.add_dropdown("Joint", options=tuple(self._names), initial_value=self._names[0])
            self._plots["fig5"] = _plot(self.server, "commanded vs encoder", np.zeros(2), [np.zeros(2)] * 2,
                                        ["commanded", "encoder"], "deg", dashed=(0,))
            self._plots["fsr"] = _plot(self.server, "FSR total per foot", np.zeros(2), [np.zeros(2)] * 2,
                                       list(sim.foot_names), "N")
            self._plots["gyro"] = _plot(self.server, "IMU gyro", np.zeros(2), [np.zeros(2)] * 3, ["x", "y", "z"],
                                        "rad/s")
        self._plots_on = plots
        self._next_frame = 0.0  # [s] of time.monotonic(): no frame before it (1 / rate, cost / budget)
        self._server_cpu = _cpu_time(self._server_clocks)
        self._drawing = threading.Lock()  # the script's update() and the idle thread's never draw at once
        self._stop = threading.Event()
        self._paused = threading.Event()
        self.update(force=True)
        self._thread = threading.Thread(target=self._run, name="hsl.view live", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        return f"http://{self.server.get_host()}:{self.server.get_port()}/"

    def update(self, force: bool = False) -> bool:
        """Draws the sim if the last frame is older than ``1 / rate`` and than ``frame_cost / budget`` (or
        ``force``); call it after each step in a loop (a skipped call is one clock read and a comparison,
        well under a microsecond). ``False`` if nothing was drawn."""
        now = time.monotonic()
        if not force and now < self._next_frame:
            return False
        if not force and not self.draw_without_page and not self.server.get_clients():
            self.idle += 1  # nobody is looking: look again in a frame's time
            self._next_frame = now + 1.0 / self.rate
            return False
        if not self._drawing.acquire(blocking=False):
            return False
        try:
            c0 = time.thread_time()
            drawn = self._draw(force, now)
            if drawn:
                # Only a drawn frame counts: an attempt that found the sim stepping (the idle thread's, while a
                # script steps) must not hold back the script's next update() for a whole period.
                # this frame in this thread, and what viser's threads spent since the last one (sending it)
                server = _cpu_time(self._server_clocks)
                cost = time.thread_time() - c0 + server - self._server_cpu
                self._server_cpu = server
                self.frame_cost = cost if self.frames <= 1 else 0.8 * self.frame_cost + 0.2 * cost
                interval = 1.0 / self.rate
                if self.budget is not None:
                    interval = max(interval, self.frame_cost / self.budget)
                self._next_frame = now + interval
        finally:
            self._drawing.release()
        return drawn

    def _draw(self, force: bool, now: float) -> bool:
        sim, n = self.sim, len(self.bodies)
        try:
            self._world[:n] = sim.body_poses()
            if self.has_ball:
                self._world[n, :3] = sim.ball_position
                self._world[n, 3:] = sim.ball_quaternion
            t = sim.time
            if self._plots_on:
                self._hist.append(t, goal=sim.goal, encoder=sim.encoder_q, fsr=sim.fsr.sum(axis=1),
                                  gyro=sim.imu_gyro if sim.has_imu else np.nan)  # NaN: nothing to plot
        except RuntimeError:  # "Already mutably borrowed": sim.step is running
            self.skipped += 1
            return False
        geometry.parent_from_child(self._world, self._parent_row, self._local)
        with self.server.atomic():  # one message window: the robot and, every PLOT_PERIOD, the plots
            self.poses.set(self._local)
            if self._plots_on and (force or now - self._last_plot >= PLOT_PERIOD):
                self._last_plot = now
                self._draw_plots()
        self.frames += 1
        return True

    def _draw_plots(self) -> None:
        t, rows = self._hist.window(self.window)
        if len(t) < 2:
            return
        j = self._names.index(self.joint.value)
        fsr, gyro = rows["fsr"], rows["gyro"]
        self._plots["fig5"].data = (t, np.degrees(rows["goal"][:, j]), np.degrees(rows["encoder"][:, j]))
        self._plots["fsr"].data = (t,) + tuple(fsr[:, k] for k in range(fsr.shape[1]))
        self._plots["gyro"].data = (t, gyro[:, 0], gyro[:, 1], gyro[:, 2])
        self.time_md.content = f"t = {t[-1]:.3f} s"

    def _run(self) -> None:
        period = 1.0 / self.rate
        while not self._stop.wait(period):
            if not self._paused.is_set():
                self.update()

    def pause(self) -> None:
        """Stops drawing (the page stays up); :meth:`resume` goes on."""
        self._paused.set()

    def resume(self) -> None:
        self._paused.clear()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.server.stop()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool):
        raise ArgumentError(f"{name} {value!r}: a number expected, not a bool")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name} {value!r}: a number expected") from None


def _cpu_clocks(threads: list[threading.Thread]) -> list[int]:
    """The CPU-time clocks of ``threads`` (none where the platform has no per-thread clock)."""
    clocks = []
    for t in threads:
        try:
            if t.ident is not None:
                clocks.append(time.pthread_getcpuclockid(t.ident))
        except (AttributeError, OSError):  # not on this platform
            pass
    return clocks


def _cpu_time(clocks: list[int]) -> float:
    total = 0.0
    for c in clocks:
        try:
            total += time.clock_gettime(c)
        except OSError:  # the thread has ended
            pass
    return total


def _body_parents(sim: Any, bodies: list[str], notes: list[str]) -> dict[str, str]:
    """Each body's parent body from the sim's URDF (the built-in robot's, or the file it was made from, which
    its pickling state names), or ``"world"`` for all with a note when that cannot be read: the view is then
    right but sends each moving body's position and orientation. Notes each visual mesh of that URDF that is
    no file (the simulator leaves such a visual out and draws nothing for it)."""
    from .. import render

    try:
        urdf_path = sim.__reduce__()[1][0]  # (urdf, config, ...) of hsl._hsl._sim_from_pickle; None: built in
        urdf = render._urdf_text(urdf_path)
        parents = geometry.urdf_body_parents(urdf, bodies)
    except Exception as err:  # anything: the flat tree is always right
        notes.append(f"hsl.Sim: the body tree could not be read from its URDF ({type(err).__name__}: {err}); "
                     "every body is posed in the world frame")
        return {b: "world" for b in bodies}
    if urdf_path is not None:
        path = Path(urdf_path)
        notes.extend(geometry.unresolved_meshes(urdf, path.parent, str(path)))
    return parents
