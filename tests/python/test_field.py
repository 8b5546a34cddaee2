"""The RoboCup field and the ball from Python (issue 14): ``hsl.Sim(field=..., goals=..., ball=...)``, the ball's
state in and out as numpy arrays, its rolling resistance, pickling, the scene the viewer draws, and errors under
hsl.HslError."""

import copy
import pickle

import numpy as np
import pytest

import hsl

G = 9.80665


def test_the_default_sim_is_the_flat_floor_without_a_ball():
    sim = hsl.Sim()
    assert not sim.field and not sim.has_ball
    with pytest.raises(hsl.NoBallError) as e:
        sim.ball_position
    assert isinstance(e.value, hsl.HslError) and isinstance(e.value, LookupError)
    with pytest.raises(hsl.NoBallError):
        sim.set_ball((1.0, 0.0))
    ids = [e["id"] for e in sim.scene()]
    assert "floor" in ids and "ball" not in ids


def test_a_ball_on_the_field_rests_reads_and_sets_as_numpy():
    sim = hsl.Sim(noise=False, field=True, goals=True, ball=(1.0, 0.5))
    assert sim.field and sim.has_ball
    p = sim.ball_position
    assert isinstance(p, np.ndarray) and p.shape == (3,) and p.dtype == np.float64
    assert p[0] == 1.0 and p[1] == 0.5 and p[2] == pytest.approx(0.07)
    sim.step(200)
    assert np.linalg.norm(sim.ball_velocity) < 1e-3
    # A copy: changing it does not move the ball.
    p = sim.ball_position
    p[0] = 3.0
    assert sim.ball_position[0] == pytest.approx(1.0, abs=1e-6)
    sim.set_ball((2.0, -1.0, 0.6), velocity=(0.5, 0.0, 0.0), angular_velocity=(0.0, 1.0, 0.0))
    assert np.allclose(sim.ball_position, [2.0, -1.0, 0.6])
    assert np.allclose(sim.ball_velocity, [0.5, 0.0, 0.0])
    assert np.allclose(sim.ball_angular_velocity, [0.0, 1.0, 0.0])
    assert sim.ball_quaternion.shape == (4,)
    ids = {e["id"]: e for e in sim.scene()}
    assert {"field/turf", "field/lines", "field/goals", "ball"} <= set(ids) and "floor" not in ids
    assert ids["ball"]["frame_id"] == "ball"
    assert ids["ball"]["primitives"][0]["radius"] == pytest.approx(0.07)


def test_a_dropped_ball_falls_freely_and_a_rolled_one_decelerates_and_stops():
    sim = hsl.Sim(noise=False, field=True, ball=(1.0, 1.0))
    r = sim.ball_position[2]
    sim.set_ball((1.0, 1.0, r + 0.3))
    sim.step(150)  # 0.15 s: still in the air (it lands at 0.247 s)
    assert sim.ball_position[2] == pytest.approx(r + 0.3 - 0.5 * G * 0.15**2, abs=2e-3)
    sim.step(1000)
    z = sim.ball_position[2]
    # Rolled at 1 m/s, rolling without slipping: v0 / a = 1.67 s at the turf's 0.6 m/s^2, 0.83 m.
    sim.set_ball((-2.0, 1.5, z), velocity=(1.0, 0.0, 0.0), angular_velocity=(0.0, 1.0 / r, 0.0))
    sim.step(1000)
    v1 = sim.ball_velocity[0]
    assert v1 == pytest.approx(1.0 - 0.6 * 1.0, abs=0.04)
    sim.step(1500)
    assert np.linalg.norm(sim.ball_velocity) < 1e-6
    assert sim.ball_position[0] - (-2.0) == pytest.approx(0.5 / 0.6, rel=0.1)


def test_the_ball_survives_pickling_and_copies_bit_for_bit():
    sim = hsl.Sim(seed=4, field=True, ball=(0.5, 0.0), ball_size=5)
    sim.set_ball((0.5, 0.0), velocity=(-1.0, 0.0, 0.0))
    sim.step(30)
    twin = pickle.loads(pickle.dumps(sim))
    clone = copy.deepcopy(sim)
    assert twin.field and twin.has_ball
    assert twin.ball_position[2] == pytest.approx(0.1125, abs=3e-3)  # FIFA size 5
    for s in (sim, twin, clone):
        s.step(300)
    assert np.array_equal(sim.ball_position, twin.ball_position)
    assert np.array_equal(sim.ball_velocity, clone.ball_velocity)
    # The state of a field Sim does not fit a floor Sim.
    with pytest.raises(hsl.StateMismatchError):
        hsl.Sim(seed=4).set_state(sim.state())


def test_bad_scene_arguments_and_ball_states_are_typed_errors():
    with pytest.raises(hsl.ArgumentError, match="goals=True needs field=True"):
        hsl.Sim(goals=True)
    with pytest.raises(hsl.ArgumentError, match="ball"):
        hsl.Sim(field=True, ball=(1.0, 2.0, 3.0))
    with pytest.raises(hsl.InvalidParameterError, match="ball x"):
        hsl.Sim(field=True, ball=(6.0, 0.0))
    with pytest.raises(hsl.InvalidParameterError, match="ball size"):
        hsl.Sim(field=True, ball=(1.0, 0.0), ball_size=7)
    sim = hsl.Sim(field=True, ball=(1.0, 0.0))
    before = sim.ball_position
    with pytest.raises(hsl.SimNonFiniteError):
        sim.set_ball((1.0, np.nan))
    with pytest.raises(hsl.InvalidParameterError, match="height"):
        sim.set_ball((1.0, 0.0, -0.5))
    with pytest.raises(hsl.WrongLengthError):
        sim.set_ball((1.0, 0.0), velocity=(1.0, 0.0))
    assert np.array_equal(sim.ball_position, before)


def test_the_recording_and_the_views_carry_the_field_and_the_ball(tmp_path):
    pytest.importorskip("mcap_ros2", reason="hsl.view needs the [view] extra (mcap-ros2-support)")
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from hsl import view

    path = tmp_path / "field.mcap"
    sim = hsl.Sim(noise=False, field=True, goals=True, ball=(1.0, 0.5))
    with sim.record(path, every=10):
        sim.set_ball((1.0, 0.5), velocity=(0.5, 0.0, 0.0), angular_velocity=(0.0, 0.5 / 0.07, 0.0))
        sim.step(300)
    end = sim.ball_position
    with open(path, "rb") as f:
        odom = [d for _, _, _, d in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
            topics=["/ball"])]
    assert len(odom) == 31 and odom[-1].header.frame_id == "world" and odom[-1].child_frame_id == "ball"
    p = odom[-1].pose.pose.position
    assert np.allclose([p.x, p.y, p.z], end)
    rec = view.load(path)
    ids = {e["id"] for e in rec.entities}
    assert {"field/turf", "field/lines", "field/goals", "ball"} <= ids and "floor" not in ids
    assert rec.parents["ball"] == "world"
    assert np.allclose(rec.tf["ball"][-1][:3], end)
    # The live viewer moves the ball's frame with the ball.
    pytest.importorskip("viser")
    with view.Viewer(sim, port=0, plots=False) as v:
        v.update(force=True)
        assert np.allclose(v.tree.nodes["ball"].position, end)
        assert not any("ball" in n for n in v.notes), v.notes
