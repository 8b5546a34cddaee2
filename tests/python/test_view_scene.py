"""The recording's /scene (foxglove_msgs/msg/SceneUpdate) checked with public decoders, and hsl.view's
reading of recordings, complete and damaged."""

from __future__ import annotations

import importlib.util
import math
import shutil
import time

import numpy as np
import pytest

import hsl
from conftest import ASSETS

pytest.importorskip("mcap_ros2", reason="hsl.view needs the [view] extra (mcap-ros2-support)")
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402

from hsl import view  # noqa: E402
from hsl.view import geometry  # noqa: E402

MESH_TRIANGLES = 223_094 + 360  # the 20 CAD meshes, Hip1.STL drawn twice
N_BODIES = 21


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """A 0.3 s recording of the built-in robot at 100 Hz."""
    path = tmp_path_factory.mktemp("rec") / "stand.mcap"
    sim = hsl.Sim(noise=False)
    with sim.record(path, every=10):
        sim.set_goal("r_knee", 0.3)
        sim.step(300)
    return path


def scene_message(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        found = [(s, c, d) for s, c, _, d in reader.iter_decoded_messages(topics=["/scene"])]
    assert len(found) == 1, "one SceneUpdate, written once"
    return found[0]


def test_scene_update_decodes_with_mcap_ros2_and_holds_the_cad_robot(recording):
    schema, channel, msg = scene_message(recording)
    assert schema.name == "foxglove_msgs/msg/SceneUpdate" and schema.encoding == "ros2msg"
    assert channel.message_encoding == "cdr" and "durability: 1" in channel.metadata["offered_qos_profiles"]
    assert msg.deletions == []
    ids = sorted(e.id for e in msg.entities)
    assert len(ids) == N_BODIES + 1 and "floor" in ids
    triangles = 0
    for e in msg.entities:
        assert e.frame_locked and e.lifetime.sec == 0 and e.lifetime.nanosec == 0
        if e.id == "floor":
            assert e.frame_id == "world" and len(e.cubes) == 1
            assert e.cubes[0].pose.position.z + e.cubes[0].size.z / 2 == pytest.approx(0.0, abs=1e-12)
            continue
        assert e.id == f"robot/{e.frame_id}" and len(e.models) == 1
        m = e.models[0]
        assert m.media_type == "model/stl" and m.override_color and m.url == ""
        assert m.color.r < 0.35 and m.color.a == 1.0, "dark grey frame or black servo"
        v, f = geometry.parse_stl(bytes(m.data))
        triangles += len(f)
        assert np.abs(v).max() < 0.4, f"{e.id}: metres, within 40 cm of its link frame"
    assert triangles == MESH_TRIANGLES


# protobuf field types (google/protobuf/descriptor.proto) -> ROS 2 .msg types
PROTO_TO_ROS = {1: "float64", 8: "bool", 9: "string", 7: "uint32", 12: "uint8[]", 14: "uint8"}
PROTO_MESSAGES = {"Timestamp": "builtin_interfaces/Time", "Duration": "builtin_interfaces/Duration",
                  "Vector3": "geometry_msgs/Vector3", "Point3": "geometry_msgs/Point",
                  "Quaternion": "geometry_msgs/Quaternion", "Pose": "geometry_msgs/Pose"}


def ros_fields(schema_text):
    """{type name: [(field type, field name)]} of a ros2msg schema with its MSG: sections (constants out)."""
    sections = schema_text.split("=" * 80 + "\n")
    out = {"foxglove_msgs/SceneUpdate": sections[0]}
    for s in sections[1:]:
        head, _, body = s.partition("\n")
        out[head.removeprefix("MSG: ")] = body
    return {k: [tuple(line.split()[:2]) for line in v.splitlines() if line.strip() and "=" not in line]
            for k, v in out.items()}


def test_scene_schema_matches_the_public_foxglove_definitions(recording):
    """Every field of every type in our ros2msg schema has the name, order and type of the foxglove-sdk
    schema (its protobuf descriptors: the same message definitions, in protobuf)."""
    foxglove = pytest.importorskip("foxglove.messages", reason="foxglove-sdk (PyPI) is in requirements-test.txt")
    descriptor_pb2 = pytest.importorskip("google.protobuf.descriptor_pb2")
    schema, _, _ = scene_message(recording)
    ours = ros_fields(schema.data.decode())
    fds = descriptor_pb2.FileDescriptorSet.FromString(foxglove.SceneUpdate.get_schema().data)
    theirs = {m.name: m for f in fds.file for m in f.message_type}
    checked = 0
    for name, msg in theirs.items():
        ros_name = PROTO_MESSAGES.get(name, f"foxglove_msgs/{name}")
        assert ros_name in ours, f"{ros_name} missing from our schema"
        fields = []
        for fld in msg.field:
            if name in ("Timestamp", "Duration"):  # seconds/nanos vs sec/nanosec
                fields.append({"seconds": ("int32", "sec"), "nanos": ("uint32", "nanosec")}[fld.name])
                continue
            if fld.type == 11:  # a message
                short = fld.type_name.rsplit(".", 1)[-1]
                ty = PROTO_MESSAGES.get(short, f"foxglove_msgs/{short}")
                if name == "Pose" and fld.name == "position":
                    ty = "geometry_msgs/Point"  # ROS uses Point where the protobuf schema uses Vector3
            else:
                ty = PROTO_TO_ROS[fld.type]
            if fld.label == 3 and not ty.endswith("[]"):
                ty += "[]"
            fields.append((ty, fld.name))
        assert ours[ros_name] == fields, ros_name
        checked += 1
    assert checked == len(theirs) >= 17


def test_scene_update_round_trips_into_the_foxglove_sdk_messages(recording):
    """The decoded message, field by field, builds the foxglove-sdk SceneUpdate (whose constructors reject
    unknown names and wrong types) and encodes; the bytes hold the meshes."""
    fx = pytest.importorskip("foxglove.messages")
    _, _, msg = scene_message(recording)

    def pose(p):
        return fx.Pose(position=fx.Vector3(x=p.position.x, y=p.position.y, z=p.position.z),
                       orientation=fx.Quaternion(x=p.orientation.x, y=p.orientation.y, z=p.orientation.z,
                                                 w=p.orientation.w))

    def color(c):
        return fx.Color(r=c.r, g=c.g, b=c.b, a=c.a)

    entities = []
    for e in msg.entities:
        entities.append(fx.SceneEntity(
            timestamp=fx.Timestamp(sec=e.timestamp.sec, nsec=e.timestamp.nanosec),
            frame_id=e.frame_id, id=e.id, frame_locked=e.frame_locked,
            lifetime=fx.Duration(sec=e.lifetime.sec, nsec=e.lifetime.nanosec),
            cubes=[fx.CubePrimitive(pose=pose(c.pose), size=fx.Vector3(x=c.size.x, y=c.size.y, z=c.size.z),
                                    color=color(c.color)) for c in e.cubes],
            models=[fx.ModelPrimitive(pose=pose(m.pose), scale=fx.Vector3(x=m.scale.x, y=m.scale.y, z=m.scale.z),
                                      color=color(m.color), override_color=m.override_color, url=m.url,
                                      media_type=m.media_type, data=bytes(m.data)) for m in e.models],
        ))
    encoded = fx.SceneUpdate(entities=entities).encode()
    assert len(encoded) > 50 * MESH_TRIANGLES, "every triangle is in the Foxglove message"


def test_viewer_reads_a_complete_recording(recording):
    rec = view.load(recording)
    assert rec.urdf and "mrl_hsl" in rec.urdf
    assert len(rec.entities) == N_BODIES + 1
    assert set(rec.tf) >= {"chest", "r_lower_leg", "head"}
    assert rec.parents["chest"] == "world" and rec.parents["r_lower_leg"] == "r_thigh"
    assert rec.duration == pytest.approx(0.3, abs=0.011)
    k = rec.joint_states.names.index("r_knee")
    assert rec.joint_states.values[-1, k] > 0.2, "the knee moved toward its 0.3 rad goal"
    assert set(rec.fsr) == {"left", "right"} and rec.fsr["left"].values.shape[1] == 4
    # standing: the FSRs carry the weight, the COP lies under the sole
    total = sum(rec.fsr[f].values[-1].sum() for f in rec.fsr)
    assert total == pytest.approx(6.57269 * 9.80665, rel=0.1)
    assert np.nanmax(np.abs(rec.cop["left"].values)) < 0.1
    # what today's recordings lack is said, not hidden
    if rec.joint_commands is None:
        assert any("/joint_commands" in n for n in rec.notes)


def test_truncated_recording_keeps_what_was_read_and_says_where(tmp_path):
    """A recording cut short (a killed process): the chunks before the cut are shown, the cut is named."""
    path = tmp_path / "long.mcap"
    sim = hsl.Sim(noise=False)
    with sim.record(path, every=1):  # 1.5 s at 1 kHz: several MB of samples, several chunks after the scene
        sim.step(1500)
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) - 1_500_000])
    rec = view.load(cut)
    assert any("truncated" in n and str(cut) in n and ": )" not in n for n in rec.notes), rec.notes
    assert len(rec.entities) == N_BODIES + 1, "the scene (written first) survives"
    assert 100 < len(rec.tf_t) < 1501, len(rec.tf_t)
    assert rec.joint_states is not None and abs(len(rec.joint_states.t) - len(rec.tf_t)) <= 1
    if importlib.util.find_spec("viser") is not None:  # the page shows what was read: the robot, to the cut
        replay = view.Replay(rec, port=free_port())
        try:
            assert replay.tree.drawn >= N_BODIES and replay.tree.axes == []
            replay.show(rec.duration)
            chest = replay.tree.nodes["chest"]
            assert np.allclose(chest.position, rec.tf["chest"][-1][:3], atol=2e-4)
            assert "truncated" in replay.info.content
        finally:
            replay.close()


def test_not_an_mcap_and_missing_file_are_clear_errors(tmp_path):
    bad = tmp_path / "notes.mcap"
    bad.write_text("hello")
    with pytest.raises(view.RecordingError, match="not an MCAP") as e:
        view.load(bad)
    assert isinstance(e.value, hsl.HslError) and str(bad) in str(e.value)
    with pytest.raises(view.RecordingError, match="no such recording"):
        view.load(tmp_path / "absent.mcap")


def test_recording_without_description_or_scene_still_shows_the_frames(recording, tmp_path):
    """A recording of /tf only (as another tool may write): frames move, each gap is named."""
    from mcap_ros2.writer import Writer

    out = tmp_path / "tf_only.mcap"
    with open(recording, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        msgs = list(reader.iter_decoded_messages(topics=["/tf"]))
    with open(out, "wb") as f:
        w = Writer(f)
        sch = w.register_msgdef(msgs[0][0].name, msgs[0][0].data.decode())
        for s, c, m, d in msgs:
            w.write_message("/tf", sch, d, log_time=m.log_time, publish_time=m.publish_time)
        w.finish()
    rec = view.load(out)
    assert rec.entities == [] and len(rec.tf_t) == len(msgs)
    if importlib.util.find_spec("viser") is not None:  # the page draws the TF frames as axes, as the note says
        replay = view.Replay(rec, port=free_port())
        try:
            assert replay.tree.drawn == 0 and set(replay.tree.axes) == set(rec.parents)
            assert all(replay.tree.nodes[f].show_axes for f in rec.parents)
            replay.show(rec.duration)
        finally:
            replay.close()
    text = "\n".join(rec.notes)
    for missing in ("no /scene and no /robot_description", "no /robot_description", "no /imu", "/foot/left/fsr"):
        assert missing in text, missing


def test_urdf_fallback_names_the_mesh_that_does_not_resolve(tmp_path):
    urdf = (ASSETS / "robot_meshes.urdf").read_text()
    (tmp_path / "meshes").mkdir()
    for name in ("Chest.STL", "Head.STL"):
        shutil.copy(ASSETS / "meshes" / name, tmp_path / "meshes" / name)
    ents, notes = geometry.from_urdf(urdf, tmp_path, "robot_meshes.urdf")
    assert {e["frame_id"] for e in ents if e["primitives"]} == {"chest", "head"}, "what resolves is drawn"
    assert len(ents) == N_BODIES, "the others are empty entities (the viewer draws their frames' axes)"
    assert len(notes) == 19 and all("does not resolve" in n for n in notes)
    assert any("Left_Foot.STL" in n and str(tmp_path / "meshes" / "Left_Foot.STL") in n for n in notes)
    assert geometry.unresolved_meshes(urdf, tmp_path, "robot_meshes.urdf") == notes, "the same notes, unread"


def test_live_view_of_a_sim_whose_meshes_do_not_resolve_names_them_and_draws_the_frames(tmp_path):
    """hsl.Sim.from_urdf leaves a visual mesh it cannot read out (the simulation runs): the live view names each
    missing file, where it looked, on the terminal and the page, draws what resolves, and the axes of the
    bodies whose meshes are missing."""
    pytest.importorskip("viser")
    urdf = tmp_path / "robot_meshes.urdf"
    shutil.copy(ASSETS / "robot_meshes.urdf", urdf)
    (tmp_path / "meshes").mkdir()
    shutil.copy(ASSETS / "meshes" / "Chest.STL", tmp_path / "meshes" / "Chest.STL")
    sim = hsl.Sim.from_urdf(urdf, noise=False)
    viewer = hsl.view.Viewer(sim, port=free_port())
    try:
        missing = [n for n in viewer.notes if "does not resolve" in n]
        assert len(missing) == N_BODIES - 1, viewer.notes  # a visual mesh per body (Hip1.STL twice), the chest found
        assert all(n.startswith(str(urdf)) for n in missing)
        assert any(str(tmp_path / "meshes" / "Head.STL") in n and "link 'head'" in n for n in missing)
        assert viewer.tree.drawn >= 2, "the chest mesh and the floor are drawn"
        assert "chest" not in viewer.tree.axes and {"head", "r_foot", "l_forearm"} <= set(viewer.tree.axes)
        assert viewer.tree.nodes["head"].show_axes and not viewer.tree.nodes["chest"].show_axes
        sim.step(50)
        assert viewer.update(force=True), "the bodies still move"
    finally:
        viewer.close()
    # Its recording: /scene holds the chest's mesh only; the reader names each link's missing mesh file.
    path = tmp_path / "missing.mcap"
    with sim.record(path, every=10):
        sim.step(100)
    rec = view.load(path)
    empty = [n for n in rec.notes if "has no geometry" in n]
    assert len(empty) == N_BODIES - 1 and all(n.startswith(str(path)) for n in empty), rec.notes
    assert any("'robot/head'" in n and "'meshes/Head.STL'" in n for n in empty), empty
    replay = view.Replay(rec, port=free_port())
    try:
        assert "head" in replay.tree.axes and "chest" not in replay.tree.axes
    finally:
        replay.close()


def test_sim_scene_and_body_poses_agree_with_frame_pose():
    sim = hsl.Sim(noise=False)
    sim.set_goal("l_elbow", -0.8)
    sim.step(200)
    names, poses = sim.body_names, sim.body_poses()
    assert poses.shape == (N_BODIES, 7) and names[0] == "chest"
    for name, p in zip(names, poses):
        m = sim.frame_pose(name)
        assert np.allclose(m[:3, 3], p[:3], atol=1e-12)
        x, y, z, w = p[3:]
        r00 = 1 - 2 * (y * y + z * z)
        assert r00 == pytest.approx(m[0, 0], abs=1e-12)
        assert np.linalg.norm(p[3:]) == pytest.approx(1.0, abs=1e-12)
    scene = sim.scene()
    assert len(scene) == N_BODIES + 1
    meshes = [p for e in scene for p in e["primitives"] if p["kind"] == "mesh"]
    assert sum(len(p["faces"]) for p in meshes) == MESH_TRIANGLES
    assert meshes[0]["vertices"].dtype == np.float32 and meshes[0]["faces"].dtype == np.uint32


def test_live_viewer_rejects_a_bad_rate_or_budget():
    import hsl.view

    sim = hsl.Sim()
    for kwargs in ({"rate": 0.0}, {"rate": float("nan")}, {"rate": float("inf")}, {"budget": 0.0},
                   {"budget": 1.5}, {"window": 0.0}, {"window": float("nan")}, {"rate": "fast"},
                   {"budget": [0.1]}, {"window": None}, {"rate": True}):
        with pytest.raises(hsl.ArgumentError, match=next(iter(kwargs))):
            hsl.view.Viewer(sim, **kwargs)


def test_a_field_recording_holds_the_turf_lines_goals_and_ball_for_foxglove(tmp_path):
    """On the turf field with goals and a ball, the SceneUpdate (public decoder) holds the turf as a world-frame
    cube of the carpet's size, the lines and goals in the world frame, and the ball as a sphere locked to the
    `ball` frame, which /tf moves as the ball rolls."""
    path = tmp_path / "field.mcap"
    sim = hsl.Sim(noise=False, field=True, goals=True, ball=(0.6, 0.0))
    sim.set_ball((0.6, 0.0, 0.07), velocity=(1.0, 0.0, 0.0))
    with sim.record(path, every=10):
        sim.step(300)
    _, _, msg = scene_message(path)
    ids = {e.id: e for e in msg.entities}
    assert {"field/turf", "field/lines", "field/goals", "ball"} <= set(ids) and "floor" not in ids
    turf = ids["field/turf"]
    assert turf.frame_id == "world" and len(turf.cubes) == 1
    size = turf.cubes[0].size
    assert (size.x, size.y) == pytest.approx((11.0, 8.0)), "9 x 6 m and a 1 m border"
    assert turf.cubes[0].pose.position.z + size.z / 2 == pytest.approx(0.0, abs=1e-9), "the turf's top at z = 0"
    assert ids["field/lines"].frame_id == "world" and ids["field/goals"].frame_id == "world"
    ball = ids["ball"]
    radius = next(e for e in sim.scene() if e["id"] == "ball")["primitives"][0]["radius"]
    assert ball.frame_id == "ball" and ball.frame_locked and ball.spheres
    # The ball itself (a smaller dark patch marks its spin), of the simulated ball's diameter.
    assert max(s.size.x for s in ball.spheres) == pytest.approx(2 * radius, rel=1e-9)
    assert ball.spheres[0].pose.position.x == 0.0 and ball.spheres[0].size.x == pytest.approx(2 * radius)
    # The ball's frame moves on /tf: it rolled forward.
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        xs = [t.transform.translation.x for _, _, _, m in reader.iter_decoded_messages(topics=["/tf"])
              for t in m.transforms if t.child_frame_id == "ball"]
    assert len(xs) >= 25 and xs[-1] > xs[0] + 0.1, (xs[0], xs[-1])
    fx = pytest.importorskip("foxglove.messages")
    s = ball.spheres[0]
    encoded = fx.SceneUpdate(entities=[fx.SceneEntity(
        frame_id=ball.frame_id, id=ball.id, frame_locked=True,
        spheres=[fx.SpherePrimitive(size=fx.Vector3(x=s.size.x, y=s.size.y, z=s.size.z),
                                    color=fx.Color(r=s.color.r, g=s.color.g, b=s.color.b, a=s.color.a))])]).encode()
    assert len(encoded) > 20


def test_parent_from_child_composes_back_to_the_world_poses(rng):
    """geometry.parent_from_child against 4x4 matrices: world_from_parent @ parent_from_child = world_from_child."""
    n = 9
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    world = np.hstack([rng.uniform(-1, 1, size=(n, 3)), q])
    parent = np.array([-1, 0, 1, 2, 0, 4, -1, 6, 3])

    def matrix(p):
        x, y, z, w = p[3:]
        m = np.eye(4)
        m[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
        m[:3, 3] = p[:3]
        return m

    out = geometry.parent_from_child(world, parent, np.empty_like(world))
    for k in range(n):
        base = matrix(world[parent[k]]) if parent[k] >= 0 else np.eye(4)
        assert np.allclose(base @ matrix(out[k]), matrix(world[k]), atol=1e-12), k
        assert np.linalg.norm(out[k, 3:]) == pytest.approx(1.0, abs=1e-12)


def test_body_tree_of_the_builtin_urdf():
    sim = hsl.Sim()
    parents = geometry.urdf_body_parents(hsl._hsl._builtin_urdf(), sim.body_names)
    assert parents["chest"] == "world" and parents["r_lower_leg"] == "r_thigh" and parents["head"] == "neck"
    assert sum(p == "world" for p in parents.values()) == 1 and set(parents) == set(sim.body_names)
    with pytest.raises(ValueError, match="no link named tail"):
        geometry.urdf_body_parents(hsl._hsl._builtin_urdf(), sim.body_names + ["tail"])
    with pytest.raises(ValueError, match="not valid XML"):
        geometry.urdf_body_parents("<robot", sim.body_names)


def drawn_world_from_body(viewer):
    """What the page draws: the handles' poses (viser's server-side copies of what it sent) composed down the
    viewer's tree, as {body: 4x4 world_from_body}."""
    out = {"world": np.eye(4)}

    def pose(f):
        if f not in out:
            h = viewer.tree.nodes[f]
            w, x, y, z = h.wxyz
            m = np.eye(4)
            m[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
            m[:3, 3] = h.position
            out[f] = pose(viewer.parents[f]) @ m
        return out[f]

    return {b: pose(b) for b in viewer.bodies}


def free_port():
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_live_view_draws_every_body_within_the_tolerances_and_sends_only_what_moves():
    """The live view sends a pose only when it moved visibly (hsl.view.app.PoseBatch): each body's drawn pose
    stays within the tolerances summed down its chain of the truth, a standing robot sends nothing, and a moving
    arm sends about one orientation per moving joint, never the positions the joints carry."""
    pytest.importorskip("viser")
    from hsl.view import app

    sim = hsl.Sim(noise=False)
    viewer = hsl.view.Viewer(sim, port=free_port(), budget=None)
    viewer.pause()  # only this test's update() calls draw
    try:
        assert viewer.notes == [] and viewer.parents["r_forearm"] == "r_upper_arm"

        def chain(b):
            while b != "world":
                yield b
                b = viewer.parents[b]

        def check():
            drawn = drawn_world_from_body(viewer)
            for b in viewer.bodies:
                true = sim.frame_pose(b)
                bound = sum(app.POSITION_TOLERANCE + app.ANGLE_TOLERANCE
                            * np.linalg.norm(true[:3, 3] - sim.frame_pose(a)[:3, 3]) for a in chain(b))
                assert np.linalg.norm(drawn[b][:3, 3] - true[:3, 3]) <= bound + 1e-9, b
                cos = (np.trace(drawn[b][:3, :3].T @ true[:3, :3]) - 1) / 2
                angle = math.acos(min(1.0, cos))
                assert angle <= app.ANGLE_TOLERANCE * len(list(chain(b))) + 1e-7, (b, angle)

        sim.step(1500)  # settle standing
        viewer.update(force=True)
        check()
        m0 = viewer.poses.messages
        for _ in range(20):
            sim.step(33)
            viewer.update(force=True)
        assert viewer.poses.messages == m0, "a robot standing still sends no pose"
        sim.set_goal("r_shoulder_pitch", -1.2)
        sim.set_goal("r_elbow", 0.8)
        per_frame = []
        for _ in range(30):
            sim.step(33)
            m = viewer.poses.messages
            viewer.update(force=True)
            per_frame.append(viewer.poses.messages - m)
            check()
        assert max(per_frame) >= 2, "the arm moved and was sent"
        # two joints move (r_shoulder, r_forearm), the body sways a little on its feet: far fewer than the
        # 42 messages (21 positions, 21 orientations) of posing every body in the world frame
        assert np.median(per_frame) <= 8, per_frame
    finally:
        viewer.close()


def test_rolling_plot_history_keeps_the_window_in_order_and_restarts_on_reset():
    pytest.importorskip("viser")
    from hsl.view.app import _Rolling

    r = _Rolling(5, {"x": 2})
    for k in range(8):
        r.append(0.1 * k, x=[k, -k])
    t, rows = r.window(10.0)
    assert np.allclose(t, [0.3, 0.4, 0.5, 0.6, 0.7]) and np.array_equal(rows["x"][:, 0], [3, 4, 5, 6, 7])
    t, rows = r.window(0.25)
    assert np.allclose(t, [0.5, 0.6, 0.7])
    r.append(0.0, x=[9, 9])  # time went back: a reset
    t, rows = r.window(10.0)
    assert np.allclose(t, [0.0]) and np.array_equal(rows["x"], [[9, 9]])


def test_live_view_attempt_during_a_step_does_not_hold_back_the_next_update():
    """Regression: the idle thread's update() that finds the sim stepping draws nothing and must not count as a
    frame, or a script stepping in a loop is throttled by it (seen: 8 frames in 2 s at rate 30 on a loaded
    machine, the idle thread's failed attempts resetting the frame clock)."""
    import threading

    pytest.importorskip("viser")
    sim = hsl.Sim(noise=False)
    viewer = hsl.view.Viewer(sim, port=free_port(), rate=1.0, budget=None,  # a frame a second at most
                             draw_without_page=True)  # as if a page were open
    viewer.pause()
    try:
        viewer.update(force=True)
        time.sleep(1.05)  # the next update may draw
        skipped = viewer.skipped
        attempt = threading.Thread(target=lambda: (time.sleep(0.05), viewer.update()))
        attempt.start()
        t0 = time.monotonic()
        sim.step(5000)  # the GIL is released: the attempt runs during the step
        attempt.join()
        assert time.monotonic() - t0 > 0.05, "the step outlasted the attempt's delay"
        assert viewer.skipped == skipped + 1, "the attempt found the sim stepping"
        assert viewer.update(), "the script's update right after the step draws"
    finally:
        viewer.close()


def test_live_view_draws_nothing_while_no_page_is_open():
    """With no page open the due updates draw nothing (counted in ``idle``), a forced one still draws, and
    ``draw_without_page=True`` draws as if a page were open."""
    pytest.importorskip("viser")
    sim = hsl.Sim(noise=False)
    for without_page in (False, True):
        viewer = hsl.view.Viewer(sim, port=free_port(), rate=20.0, budget=None, draw_without_page=without_page)
        viewer.pause()
        try:
            frames, drawn = viewer.frames, 0
            for _ in range(6):
                time.sleep(0.06)  # past 1 / rate: each update is due
                sim.step(20)
                drawn += viewer.update()
            if without_page:
                assert drawn == 6 and viewer.idle == 0
            else:
                assert drawn == 0 and viewer.frames == frames and viewer.idle == 6
            assert viewer.update(force=True) and viewer.frames == frames + drawn + 1
        finally:
            viewer.close()
