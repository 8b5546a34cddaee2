"""The whole robot from Python (issue 13): servo registers by name and by address, fixed base,
state snapshots, copies and pickles, joint and base state, pushes and impulses, COM and energies,
per-foot contacts; each with a physical check and the typed errors."""

import copy
import pickle

import numpy as np
import pytest

import hsl
from conftest import ASSETS

G = 9.80665  # [m/s^2], SimOptions::default().gravity
MX_P_GAIN = 28  # MX (Protocol 1.0) control table address of the P gain (e-Manual)
MX_TORQUE_ENABLE = 24
MX_GOAL_POSITION = 30
MX_PRESENT_POSITION = 36


def lifted(sim, z=1.0):
    """Puts the chest at height z [m], upright and at rest, far from the floor."""
    sim.set_base_pose([0.0, 0.0, z], [0.0, 0.0, 0.0, 1.0])
    if not sim.fixed_base:
        sim.set_base_twist([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])


# --- servo registers ------------------------------------------------------------------------------


def test_servo_by_name_and_id_is_the_same_servo():
    sim = hsl.Sim()
    a, b = sim.servo("l_knee"), sim.servo(14)
    assert a.id == b.id == 14 and a.name == b.name == "l_knee"
    assert a.model.startswith("MX-")
    a.p_gain = 100
    assert b.p_gain == 100 and b.read(MX_P_GAIN) == 100
    sim.servo(14).write(MX_P_GAIN, 128)
    assert a.p_gain == 128
    for name, addr, value in [("d_gain", 26, 7), ("i_gain", 27, 3), ("goal_position", 30, 2100),
                              ("moving_speed", 32, 200), ("torque_limit", 34, 512)]:
        a.write(addr, value)
        assert getattr(a, name) == value == a.read(addr), name
    # The goal register is the one the joint API writes.
    assert sim.joint("l_knee").goal_ticks == 2100
    assert isinstance(a.torque_enable, bool) and a.torque_enable
    assert a.read(MX_TORQUE_ENABLE) == 1


def test_register_ranges_are_enforced_and_nothing_changes():
    sim = hsl.Sim()
    s = sim.servo("r_knee")
    p0 = s.p_gain
    for attr, bad in [("p_gain", 255), ("p_gain", -1), ("i_gain", 300), ("d_gain", 255),
                      ("goal_position", 4096), ("moving_speed", 1024), ("torque_limit", -5)]:
        before = getattr(s, attr)
        with pytest.raises(hsl.RegisterOutOfRangeError, match=attr) as e:
            setattr(s, attr, bad)
        assert isinstance(e.value, ValueError) and isinstance(e.value, hsl.ServoError)
        assert getattr(s, attr) == before
    with pytest.raises(hsl.RegisterOutOfRangeError):
        s.write(MX_TORQUE_ENABLE, 2)
    assert s.torque_enable
    with pytest.raises(hsl.RegisterOutOfRangeError):
        s.write(MX_P_GAIN, 255)
    assert s.p_gain == p0


def test_addresses_outside_the_servo_model_are_typed_errors():
    s = hsl.Sim().servo(1)
    with pytest.raises(hsl.ReadOnlyRegisterError, match="present_position"):
        s.write(MX_PRESENT_POSITION, 5)
    assert s.read(MX_PRESENT_POSITION) == s.present_position
    with pytest.raises(hsl.UnknownRegisterError, match="inside `goal_position`"):
        s.read(MX_GOAL_POSITION + 1)  # the high byte of a 2-byte register
    with pytest.raises(hsl.UnknownRegisterError, match="model_number"):
        s.read(0)  # in the table, but not simulated by the servo model
    for addr in [-1, 1000, 2**40]:
        with pytest.raises(hsl.UnknownRegisterError):
            s.read(addr)
    assert issubclass(hsl.UnknownRegisterError, LookupError)


def test_angle_limits_clamp_goals_and_the_joint_stops_there():
    # The left elbow (range -2.53..0 rad) on a fixed chest: CW limit 100 ticks below the centre, goal
    # 300 ticks below.
    sim = hsl.Sim(fixed_base=True, noise=False)
    s = sim.servo("l_elbow")
    # At power-on the limits are the joint's range in ticks, rounded inward.
    lo, hi = sim.joint("l_elbow").limits
    tick = 2 * np.pi / 4096
    assert (s.cw_angle_limit, s.ccw_angle_limit) == (int(np.ceil(2048 + lo / tick)), int(np.floor(2048 + hi / tick)))
    assert (s.cw_angle_limit, s.ccw_angle_limit) == (399, 2048)
    s.write(6, 1948)  # CW angle limit by address (MX 1.0 table)
    s.goal_position = 1748
    assert s.goal_position == 1948
    sim.step(1500)
    assert abs(s.present_position - 1948) <= 3, s.present_position
    assert abs(sim.joint("l_elbow").q + 100 * 2 * np.pi / 4096) < 4 * 2 * np.pi / 4096
    with pytest.raises(hsl.InvalidAngleLimitsError, match="l_elbow"):
        s.ccw_angle_limit = 1900  # below the CW limit
    assert s.ccw_angle_limit == 2048
    s.cw_angle_limit = 0
    with pytest.raises(hsl.InvalidAngleLimitsError, match="wheel mode"):
        s.ccw_angle_limit = 0  # with the CW limit 0: both 0
    assert issubclass(hsl.InvalidAngleLimitsError, hsl.ServoError)


def test_unknown_servo_keys_are_typed_errors():
    sim = hsl.Sim()
    with pytest.raises(hsl.UnknownJointError):
        sim.servo("tail")
    with pytest.raises(hsl.UnknownJointIdError):
        sim.servo(99)
    with pytest.raises(hsl.UnknownJointIdError):
        sim.servo(-3)


def knee_sag(p_gain):
    """Deflection of both knees [rad] holding the lower legs horizontal (chest pitched 90 deg, fixed in
    the air) after 1 s, with the leg servos' P gain set through address 28."""
    sim = hsl.Sim(noise=False, fixed_base=True)
    # Pitched -90 deg about y: the legs point forward (x), horizontal; gravity loads every leg pitch joint.
    s = np.sqrt(0.5)
    sim.set_base_pose([0.0, 0.0, 1.0], [0.0, -s, 0.0, s])
    for name in sim.joint_names:
        if name[2:] in ("hip_pitch", "knee", "ankle_pitch"):
            sim.servo(name).write(MX_P_GAIN, p_gain)
    sim.step(1000)
    i = [sim.joint_names.index("l_knee"), sim.joint_names.index("r_knee")]
    return np.abs(sim.q[i] - sim.goal[i])


def test_p_gain_written_by_address_changes_the_holding_stiffness():
    p0 = hsl.Sim().servo("l_knee").p_gain
    soft, stiff = knee_sag(p0), knee_sag(min(4 * p0, 254))
    ratio = min(4 * p0, 254) / p0
    # A proportional hold: the sag under the same gravity torque scales as 1/P (a tick of
    # quantisation and the friction make it inexact).
    assert (soft > 8 * 2 * np.pi / 4096).all(), f"the load must be visible: sag {soft} rad"
    assert (soft / stiff > 0.6 * ratio).all(), f"sag {soft} rad at P={p0}, {stiff} rad at P={4 * p0}"


def test_torque_disable_all_lets_the_robot_collapse():
    sim = hsl.Sim(noise=False)
    sim.torque_enable(False)
    assert not any(sim.servo(i).torque_enable for i in sim.joint_ids)
    sim.step(1500)
    assert sim.base_position[2] < 0.25, "without torque the robot does not stand"
    sim.torque_enable(True)
    assert all(sim.servo(i).torque_enable for i in sim.joint_ids)


# --- fixed base, state, copies, pickles -----------------------------------------------------------


def test_fixed_base_holds_the_chest_while_a_free_base_falls():
    fixed, free = hsl.Sim(noise=False, fixed_base=True), hsl.Sim(noise=False)
    assert fixed.fixed_base and not free.fixed_base
    for sim in (fixed, free):
        lifted(sim)
        sim.set_goal("r_shoulder_pitch", 1.0)  # swing an arm: reaction torques on the chest
    pose0 = fixed.base_pose
    com0 = free.com
    t = 0.2
    fixed.step(200), free.step(200)
    assert np.abs(fixed.base_pose - pose0).max() < 1e-9
    assert np.abs(fixed.base_twist).max() < 1e-9
    # The free robot falls freely: its COM drops g t^2 / 2 (internal motions do not move the COM).
    drop = com0[2] - free.com[2]
    assert abs(drop - G * t**2 / 2) < 0.01 * G * t**2 / 2, f"COM drop {drop} m"
    with pytest.raises(hsl.FixedBaseError):
        fixed.set_base_twist([1.0, 0.0, 0.0])
    with pytest.raises(hsl.FixedBaseError):
        fixed.apply_wrench("chest", [1.0, 0.0, 0.0])


def run(sim, n=200):
    """Steps with a time-varying goal; returns the joint angles after each step (n, 20)."""
    out = []
    for k in range(n):
        sim.set_goal("l_knee", 0.3 * np.sin(k / 20))
        sim.step(1)
        out.append(sim.q)
    return np.array(out)


@pytest.mark.parametrize("how", ["set_state", "copy", "deepcopy", "pickle"])
def test_restored_copies_continue_bit_identically(how):
    sim = hsl.Sim(seed=7)  # with sensor noise: the generator's state is part of the snapshot
    sim.set_goal("r_hip_pitch", -0.2)
    sim.apply_wrench("chest", [3.0, 0.0, 0.0], duration=0.3)  # still acting at the snapshot
    sim.step(150)
    if how == "set_state":
        other = hsl.Sim(seed=123)
        other.set_state(sim.state())
    elif how == "copy":
        other = copy.copy(sim)
    elif how == "deepcopy":
        other = copy.deepcopy(sim)
    else:
        other = pickle.loads(pickle.dumps(sim))
    assert other.time == sim.time and other.step_count == sim.step_count and other.seed == sim.seed
    a, b = run(sim), run(other)
    assert np.array_equal(a, b)
    assert np.array_equal(sim.imu_accel, other.imu_accel)
    assert np.array_equal(sim.fsr, other.fsr)
    assert sim.state() == other.state()
    # Independent: stepping one leaves the other alone.
    other.step(5)
    assert other.step_count == sim.step_count + 5


def test_pickle_of_a_urdf_sim_with_options(tmp_path, monkeypatch):
    sim = hsl.Sim.from_urdf(ASSETS / "robot.urdf", ASSETS / "robot.toml", seed=3, dt=0.002,
                            noise=False, fixed_base=True)
    sim.step(20)
    monkeypatch.chdir(tmp_path)  # the paths are kept absolute
    other = pickle.loads(pickle.dumps(sim))
    assert other.fixed_base and other.dt == 0.002
    assert np.array_equal(run(sim, 50), run(other, 50))


def test_explicit_velocity_products_run_close_to_the_default_and_pickle():
    """velocity_products="explicit" (MuJoCo's implicitfast treatment of the Coriolis forces) changes the
    integration, by little on the robot; a pickled or VecSim copy keeps it; a bad value is an ArgumentError."""
    semi, explicit = hsl.Sim(seed=2), hsl.Sim(seed=2, velocity_products="explicit")
    assert semi.velocity_products == "semi-implicit" and explicit.velocity_products == "explicit"
    a, b = run(semi), run(explicit)
    assert not np.array_equal(a, b), "the keyword did not change the integration"
    assert np.abs(a - b).max() < 1e-3, f"{np.abs(a - b).max()} rad apart after 0.2 s"
    other = pickle.loads(pickle.dumps(explicit))
    assert other.velocity_products == "explicit"
    assert np.array_equal(run(explicit, 50), run(other, 50))
    v = hsl.VecSim(2, seed=4, threads=1, velocity_products="explicit")
    lone = hsl.Sim(seed=5, velocity_products="explicit")
    v.step(100)
    lone.step(100)
    assert np.array_equal(v.joint_positions()[1], lone.q)
    with pytest.raises(hsl.ArgumentError, match="semi-implicit"):
        hsl.Sim(velocity_products="implicit")


def test_state_bytes_of_another_model_or_garbage_are_refused():
    sim = hsl.Sim()
    sim.step(3)
    before = sim.state()
    with pytest.raises(hsl.StateMismatchError):
        sim.set_state(hsl.Sim(fixed_base=True).state())
    with pytest.raises(hsl.StateMismatchError):
        sim.set_state(b"not a state")
    with pytest.raises(hsl.StateMismatchError):
        sim.set_state(before[:-10])
    assert sim.state() == before


def test_joint_positions_and_velocities_set_atomically():
    sim = hsl.Sim(noise=False, fixed_base=True)
    q = np.linspace(-0.3, 0.3, sim.num_joints)
    sim.set_joint_positions(q)
    assert np.abs(sim.q - q).max() < 1e-12
    v = np.linspace(0.5, -0.5, sim.num_joints)
    sim.set_joint_velocities(v)
    assert np.abs(sim.qd - v).max() < 1e-12
    bad = q.copy()
    bad[-1] = np.nan
    with pytest.raises(hsl.SimNonFiniteError):
        sim.set_joint_positions(bad)
    with pytest.raises(hsl.WrongLengthError) as e:
        sim.set_joint_velocities(v[:5])
    assert isinstance(e.value, ValueError)
    assert np.abs(sim.q - q).max() < 1e-12 and np.abs(sim.qd - v).max() < 1e-12


def test_base_pose_and_twist_round_trip():
    sim = hsl.Sim(noise=False)
    s = np.sin(0.15)
    quat = np.array([0.0, 0.0, s, np.cos(0.15)])  # 0.3 rad about z
    sim.set_base_pose([0.5, -0.2, 0.9], quat)
    p = sim.base_pose
    assert p.shape == (7,)
    assert np.abs(p[:3] - [0.5, -0.2, 0.9]).max() < 1e-12 and np.abs(p[3:] - quat).max() < 1e-12
    assert np.abs(sim.base_position - p[:3]).max() == 0.0
    sim.set_base_twist([0.3, 0.0, 0.1], [0.0, 0.0, 0.5])
    assert np.abs(sim.base_twist - [0.3, 0.0, 0.1, 0.0, 0.0, 0.5]).max() < 1e-9
    with pytest.raises(hsl.InvalidParameterError):
        sim.set_base_pose([0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 2.0])
    with pytest.raises(hsl.WrongLengthError):
        sim.set_base_pose([0.0, 0.0])
    with pytest.raises(hsl.SimNonFiniteError):
        sim.set_base_twist([np.inf, 0.0, 0.0])
    assert np.abs(sim.base_pose - p).max() < 1e-12


# --- forces and queries ---------------------------------------------------------------------------


@pytest.mark.parametrize("body", ["chest", "l_lower_leg", 0])
def test_impulse_changes_the_com_velocity_by_j_over_m(body):
    sim = hsl.Sim(noise=False)
    lifted(sim)
    sim.step(1)
    v0 = sim.com_velocity
    j = np.array([2.0, -1.0, 0.0])  # [N s], horizontal: gravity does not act on it
    sim.apply_impulse(body, j)
    sim.step(1)
    dv = sim.com_velocity - v0
    expected = j / sim.total_mass
    assert np.abs(dv[:2] - expected[:2]).max() < 0.01 * np.abs(expected).max(), dv


def test_held_force_transfers_f_times_duration():
    sim = hsl.Sim(noise=False)
    lifted(sim)
    sim.step(1)
    v0 = sim.com_velocity
    wid = sim.apply_wrench("chest", [5.0, 0.0, 0.0], duration=0.1)
    assert sim.active_wrenches == [wid]
    sim.step(100)
    assert sim.active_wrenches == []
    dv = sim.com_velocity[0] - v0[0]
    assert abs(dv - 5.0 * 0.1 / sim.total_mass) < 0.01 * 5.0 * 0.1 / sim.total_mass
    w2 = sim.apply_wrench(0, [0.0, 0.0, 0.0], torque=[0.0, 0.0, 1.0], frame="body", steps=10)
    assert sim.remove_wrench(w2) and not sim.remove_wrench(w2)


def test_wrench_errors():
    sim = hsl.Sim()
    with pytest.raises(hsl.UnknownBodyError):
        sim.apply_wrench("tail", [1.0, 0.0, 0.0])
    with pytest.raises(hsl.UnknownBodyError):
        sim.apply_impulse(999, [1.0, 0.0, 0.0])
    with pytest.raises(hsl.SimNonFiniteError):
        sim.apply_wrench("chest", [np.nan, 0.0, 0.0])
    with pytest.raises(hsl.WrongLengthError):
        sim.apply_wrench("chest", [1.0, 0.0])
    with pytest.raises(hsl.InvalidParameterError):
        sim.apply_wrench("chest", [1.0, 0.0, 0.0], duration=-1.0)
    with pytest.raises(ValueError):
        sim.apply_wrench("chest", [1.0, 0.0, 0.0], frame="sole")
    assert sim.active_wrenches == []


def test_energies_in_free_fall():
    sim = hsl.Sim(noise=False)
    lifted(sim)
    sim.step(1)
    e0 = sim.kinetic_energy + sim.potential_energy
    pe0 = sim.potential_energy
    assert abs(pe0 - sim.total_mass * G * sim.com[2]) < 1e-9 * pe0
    sim.step(200)
    # Rigid free fall: all kinetic energy is the COM's, and energy is conserved (to the integrator's
    # and the servos' small losses).
    ke = sim.kinetic_energy
    assert abs(ke - 0.5 * sim.total_mass * (sim.com_velocity**2).sum()) < 0.01 * ke
    assert abs(sim.kinetic_energy + sim.potential_energy - e0) < 0.02 * ke


def test_standing_weight_on_the_feet_by_side():
    sim = hsl.Sim(noise=False)
    sim.step(1000)
    total = 0.0
    for side in ("left", "right"):
        c = sim.foot_contact(side)
        assert c["points"].shape[1] == 3 and c["points"].shape == c["point_forces"].shape
        assert np.abs(c["point_forces"].sum(axis=0) - c["force"]).max() < 1e-6 * abs(c["force"][2])
        assert c["force"][2] > 0.2 * sim.total_mass * G
        total += c["force"][2]
    assert abs(total - sim.total_mass * G) < 0.03 * sim.total_mass * G
    with pytest.raises(hsl.UnknownFootError):
        sim.foot_contact("l_foot")


def test_set_goals_is_atomic():
    # One bad entry (the last) changes no goal: not NaN in radians, not out of range in ticks, not a
    # fraction of a tick.
    sim = hsl.Sim(noise=False)
    before = sim.goal_ticks.copy()
    for values, unit, exc in [
        (np.r_[np.full(19, 0.1), np.nan], "rad", hsl.GoalNotFiniteError),
        (np.r_[np.full(19, 0.1), 10.0], "rad", hsl.GoalAngleOutOfRangeError),
        (np.r_[np.full(19, 2100), 5000], "ticks", hsl.RegisterOutOfRangeError),
        (np.r_[np.full(19, 2100), 2100.5], "ticks", hsl.ArgumentError),
    ]:
        with pytest.raises(exc):
            sim.set_goals(values, unit=unit)
        np.testing.assert_array_equal(sim.goal_ticks, before, err_msg=f"{unit}: {values[-1]}")
    mid = sim.joint_limits.mean(axis=1)  # inside every joint's range (the angle limits)
    sim.set_goals(mid)
    np.testing.assert_allclose(sim.goal, mid, atol=np.pi / 4096)


def test_integer_arguments_out_of_range_are_argument_errors(tmp_path):
    sim = hsl.Sim(noise=False)
    for call, what in [
        (lambda: sim.step(-1), "n = -1"),
        (lambda: sim.step(10**30), "n = 1000000000000000000000000000000"),
        (lambda: sim.reset(seed=-1), "seed = -1"),
        (lambda: hsl.Sim(seed=-3), "seed = -3"),
        (lambda: sim.apply_wrench("chest", [1.0, 0, 0], steps=-2), "steps = -2"),
    ]:
        with pytest.raises(hsl.ArgumentError, match=what):
            call()
    assert sim.step_count == 0
    with pytest.raises(TypeError):
        sim.step("ten")
    # every=0 is refused before the file exists.
    path = tmp_path / "every0.mcap"
    with pytest.raises(hsl.RecordInvalidOptionError, match="every"):
        sim.record(path, every=0)
    assert not path.exists()
    sim.step(np.int64(3))  # numpy integers are integers
    assert sim.step_count == 3


def test_ctrl_c_interrupts_a_long_step_and_keeps_the_steps_done():
    import os
    import signal
    import threading
    import time

    sim = hsl.Sim(noise=False)
    # Python's own SIGINT handler, whatever this process inherited: a shell starting the suite as a
    # background job (`cmd &` without job control) leaves SIGINT ignored, and Python then installs none.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            sim.step(10**12)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    # A functional bound, not a timing one: without the signal checks the call would run for years.
    assert time.monotonic() - t0 < 60
    done = sim.step_count
    assert 0 < done < 10**12
    assert sim.time == pytest.approx(done * sim.dt)
    sim.step(1)  # the simulation goes on
    assert sim.step_count == done + 1


def test_goals_beyond_the_joint_range_are_clamped_to_it_as_the_firmware_does():
    # The servos' CW/CCW angle limits are the robot's joint ranges (the URDF limits, rounded inward to
    # whole ticks), as a team sets them in the servos' EEPROM: a goal beyond is clamped to the limit.
    sim = hsl.Sim(noise=False, fixed_base=True)
    tick = 2 * np.pi / 4096
    knee = sim.servo("l_knee")
    lo, hi = sim.joint("l_knee").limits
    assert hi == pytest.approx(2.0944, abs=1e-3)  # 120 deg
    sim.set_goal("l_knee", 3.0)
    g = sim.joint("l_knee").goal
    assert hi - tick <= g <= hi, (g, hi)
    assert sim.joint("l_knee").goal_ticks in (knee.cw_angle_limit, knee.ccw_angle_limit)
    sim.set_goal("l_knee", lo - 1.0)
    assert lo <= sim.joint("l_knee").goal <= lo + tick
    # The joint goes there and stops at the limit (a fixed chest, the leg hanging).
    sim.set_goal("l_knee", 3.0)
    sim.step(int(1.5 / sim.dt))
    # At P 32 the hanging shank sags 0.13 rad below the goal; it never passes the limit.
    assert hi - 0.2 < sim.joint("l_knee").q <= hi + 0.005, sim.joint("l_knee").q
    # A NaN goal is its own error, with a message that makes sense.
    with pytest.raises(hsl.GoalNotFiniteError, match="not a finite angle") as e:
        sim.set_goal("l_knee", float("nan"))
    assert "9223372036854775807" not in str(e.value)


PENDULUM_URDF = """<robot name="pendulum">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="arm"><inertial><mass value="0.2"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="5" velocity="5"/></joint>
</robot>
"""


def test_a_robot_without_an_imu_raises_instead_of_reporting_nan(tmp_path):
    # Regression: a URDF without an IMU frame reported NaN accelerations silently.
    urdf = tmp_path / "pendulum.urdf"
    urdf.write_text(PENDULUM_URDF)
    sim = hsl.Sim.from_urdf(urdf)
    sim.step(5)
    assert sim.has_imu is False
    for name in ["imu_accel", "imu_gyro", "imu_accel_raw", "imu_gyro_raw"]:
        with pytest.raises(hsl.MissingSensorError, match=f"{name}: this robot has no IMU"):
            getattr(sim, name)
    assert issubclass(hsl.MissingSensorError, LookupError) and issubclass(hsl.MissingSensorError, hsl.SimError)
    assert hsl.Sim().has_imu and np.isfinite(hsl.Sim().imu_accel).all()
