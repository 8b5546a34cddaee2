"""Kinematics through Python agree with the Rust invariants of hsl-kin (crates/hsl-kin/tests/round_trip.rs)."""

import threading

import numpy as np
import pytest

import hsl
from hsl import kin
from conftest import random_q, stamps_inside_call, wrap

N = 20_000


def rot_err(a, b):
    """Max |entry| of R_a - R_b per row (about the rotation angle between them) [rad]."""
    return np.abs(a[..., :3, :3] - b[..., :3, :3]).max(axis=(-1, -2))


@pytest.mark.parametrize("side,chain", [("right", "r_leg"), ("left", "l_leg")])
def test_leg_round_trip(rng, side, chain):
    q = random_q(rng, chain, N)
    pose = kin.leg_fk(q, side)
    assert pose.shape == (N, 4, 4)
    # Nearest branch to q itself is q: IK(FK(q)) = q.
    r = kin.leg_ik(pose, side, near=q)
    assert r.ok.all(), np.unique(r.status, return_counts=True)
    assert np.abs(wrap(r.q - q)).max() < 1e-9
    # FK(IK(x)) = x for every branch, and the branches contain q, flagged within limits.
    b = kin.leg_ik_all(pose, side)
    assert b.q.shape == (N, 8, 6) and b.within_limits.shape == (N, 8)
    assert (b.status == kin.IkStatus.OK).all()
    d = np.abs(wrap(b.q - q[:, None, :])).max(axis=2)
    d[np.arange(8)[None, :] >= b.count[:, None]] = np.inf
    best = d.argmin(axis=1)
    assert d[np.arange(N), best].max() < 1e-9
    assert b.within_limits[np.arange(N), best].all()
    for k in range(8):
        rows = np.nonzero(b.count > k)[0]
        back = kin.leg_fk(b.q[rows, k], side)
        assert np.abs(back[:, :3, 3] - pose[rows, :3, 3]).max() < 1e-9
        assert rot_err(back, pose[rows]).max() < 1e-9
    # The within-limits flags are the limits.
    m = kin.default_model()
    lo, hi = m.joint_limits[np.array(m.chain_joint_ids(chain)) - 1].T
    for k in range(8):
        rows = np.nonzero(b.count > k)[0]
        inside = ((b.q[rows, k] >= lo) & (b.q[rows, k] <= hi)).all(axis=1)
        np.testing.assert_array_equal(inside, b.within_limits[rows, k])


@pytest.mark.parametrize("side,chain", [("right", "r_arm"), ("left", "l_arm")])
def test_arm_round_trip(rng, side, chain):
    q = random_q(rng, chain, N)
    p = kin.hand_position(q, side)
    assert p.shape == (N, 3)
    r = kin.arm_ik(p, side, near=q)
    assert r.ok.all()
    assert np.abs(wrap(r.q - q)).max() < 1e-9
    b = kin.arm_ik_all(p, side)
    d = np.abs(wrap(b.q - q[:, None, :])).max(axis=2)
    d[np.arange(4)[None, :] >= b.count[:, None]] = np.inf
    assert d.min(axis=1).max() < 1e-9
    for k in range(4):
        rows = np.nonzero(b.count > k)[0]
        assert np.abs(kin.hand_position(b.q[rows, k], side) - p[rows]).max() < 1e-9


def test_head_look_at_round_trip(rng):
    q = random_q(rng, "head", N)
    cam = kin.head_fk(q)
    dist = rng.uniform(0.2, 3.0, size=(N, 1))
    target = cam[:, :3, 3] + dist * cam[:, :3, 0]  # a point on the optical axis (+x)
    r = kin.look_at(target, near=q)
    assert r.ok.all()
    assert np.abs(wrap(r.q - q)).max() < 1e-9
    b = kin.look_at_all(target)
    for k in range(2):
        rows = np.nonzero(b.count > k)[0]
        c = kin.head_fk(b.q[rows, k])
        to_target = target[rows] - c[:, :3, 3]
        to_target /= np.linalg.norm(to_target, axis=1, keepdims=True)
        # The optical axis of every branch points at the target.
        assert np.abs(np.cross(c[:, :3, 0], to_target)).max() < 1e-9
        assert (np.einsum("ij,ij->i", c[:, :3, 0], to_target) > 0).all()


def test_single_inputs_give_single_outputs():
    pose = kin.leg_fk(np.zeros(6))
    assert pose.shape == (4, 4)
    # At the zero pose the sole is 0.5126 m below the chest, aligned with it (docs/overview.md).
    assert abs(pose[2, 3] + 0.5126) < 1e-9
    np.testing.assert_allclose(pose[:3, :3], np.eye(3), atol=1e-12)
    r = kin.leg_ik(pose)
    assert r.ok is True and r.status == 0 and r.q.shape == (6,)
    # A single target's status is the IkStatus member: its repr names it (an IntEnum: == its code).
    assert r.status is kin.IkStatus.OK and "status=<IkStatus.OK: 0>" in repr(r)
    far = kin.leg_ik(np.eye(4))
    assert far.ok is False and isinstance(far.status, kin.IkStatus) and far.status.name in repr(far)
    assert np.abs(r.q).max() < 1e-9
    b = kin.leg_ik_all(pose)
    assert b.q.shape == (8, 6) and isinstance(b.count, int)
    frames = kin.forward_all(np.zeros(20))
    names = kin.default_model().frame_names
    assert frames.shape == (len(names), 4, 4)
    np.testing.assert_allclose(frames[names.index("r_sole")], pose, atol=1e-12)


def test_per_row_reference_selects_the_branch(rng):
    q = random_q(rng, "r_leg", 2000)
    pose = kin.leg_fk(q)
    b = kin.leg_ik_all(pose)
    # For each row, ask for the branch nearest the last within-limits branch found.
    k = np.array([np.nonzero(w[:c])[0][-1] for w, c in zip(b.within_limits, b.count)])
    want = b.q[np.arange(len(q)), k]
    r = kin.leg_ik(pose, near=want)
    assert r.ok.all()
    assert np.abs(wrap(r.q - want)).max() < 1e-9
    # A single reference row is broadcast to every target.
    r0 = kin.leg_ik(pose, near=np.zeros(6))
    r1 = kin.leg_ik(pose, near=np.zeros((len(q), 6)))
    np.testing.assert_array_equal(r0.q, r1.q)


def test_threaded_batches_equal_one_thread(rng):
    # 9001 rows: above the threading threshold, a partial last SIMD block, references per row and shared
    q = random_q(rng, "r_leg", 9001)
    pose = kin.leg_fk(q)
    pose[::97, 0, 3] += 1.0  # some unreachable rows
    near = q + rng.normal(0.0, 0.2, size=q.shape)
    for ref in (near, q[0]):
        one = kin.leg_ik(pose, near=ref, threads=1)
        two = kin.leg_ik(pose, near=ref, threads=2)
        np.testing.assert_array_equal(one.q, two.q)
        np.testing.assert_array_equal(one.status, two.status)
        assert (one.status[::97] == kin.IkStatus.UNREACHABLE).all()
        assert one.ok.sum() > 8000
    # with per-row references near the true angles, the nearest branch is the configuration itself
    r = kin.leg_ik(pose, near=q, threads=2)
    good = np.ones(len(q), bool)
    good[::97] = False
    assert np.abs(wrap(r.q[good] - q[good])).max() < 1e-9


def test_leg_ik_writes_into_given_arrays(rng):
    q = random_q(rng, "r_leg", 5000)
    pose = kin.leg_fk(q)
    fresh = kin.leg_ik(pose, near=q)
    q_out = np.full((len(q), 6), np.nan)
    st_out = np.full(len(q), 255, dtype=np.uint8)
    r = kin.leg_ik(pose, near=q, out=(q_out, st_out))
    assert r.q is q_out and r.status is st_out
    np.testing.assert_array_equal(q_out, fresh.q)
    np.testing.assert_array_equal(st_out, fresh.status)
    assert r.ok.all()
    with pytest.raises(ValueError, match="out"):
        kin.leg_ik(pose, out=(np.zeros((len(q), 5)), st_out))
    with pytest.raises(ValueError, match="contiguous"):
        kin.leg_ik(pose, out=(np.zeros((len(q), 12))[:, ::2], st_out))
    with pytest.raises(ValueError, match="out"):
        kin.leg_ik(pose[0], out=(q_out[:1], st_out[:1]))


def test_leg_ik_in_f32_reaches_the_targets(rng):
    q = random_q(rng, "r_leg", 20000)
    pose = kin.leg_fk(q)
    r64 = kin.leg_ik(pose, near=q)
    r32 = kin.leg_ik(pose, near=q, precision="f32")
    assert r32.q.dtype == np.float64 and r32.q.shape == (len(q), 6)
    # nearly every row solves in both; each f32 row reaches its target within 1e-5 m and 1e-5 rad
    assert r32.ok.mean() > 0.999 and r64.ok.all()
    reached = kin.leg_fk(r32.q[r32.ok])
    want = pose[r32.ok]
    assert np.abs(reached[:, :3, 3] - want[:, :3, 3]).max() < 1e-5
    assert np.abs(reached[:, :3, :3] - want[:, :3, :3]).max() < 1e-5
    # most angles agree with f64 closely (they may not near singular configurations)
    both = r32.ok & r64.ok
    assert np.median(np.abs(r32.q[both] - r64.q[both]).max(axis=1)) < 1e-6
    # per-row references, threads and out= take the same path
    q_out = np.zeros((len(q), 6))
    st_out = np.zeros(len(q), dtype=np.uint8)
    r = kin.leg_ik(pose, near=q, threads=1, out=(q_out, st_out), precision="f32")
    np.testing.assert_array_equal(r.q, r32.q)
    # a bad input is still typed, and a bad precision names itself
    bad = pose[:3].copy()
    bad[1, 0, 3] = np.nan
    assert list(kin.leg_ik(bad, precision="f32").status[:2]) == [kin.IkStatus.OK, kin.IkStatus.NON_FINITE]
    with pytest.raises(ValueError, match="precision"):
        kin.leg_ik(pose[:2], precision="f16")


def test_failures_are_reported_per_row():
    good = kin.leg_fk(np.array([0.0, 0.0, -0.4, 0.8, 0.4, 0.0]))
    far = good.copy()
    far[2, 3] = -2.0  # 1.5 m below the hip: out of reach
    nan = good.copy()
    nan[0, 3] = np.nan
    skew = good.copy()
    skew[:3, :3] *= 1.1  # not a rotation
    limits = kin.leg_fk(np.zeros(6))
    limits[2, 3] = -0.2
    limits[0, 3] = 0.25  # reachable only by folding the leg beyond its limits
    batch = np.stack([good, far, nan, skew, good])
    r = kin.leg_ik(batch)
    S = kin.IkStatus
    assert list(r.status) == [S.OK, S.UNREACHABLE, S.NON_FINITE, S.NOT_RIGID, S.OK]
    np.testing.assert_array_equal(r.ok, [True, False, False, False, True])
    assert not np.isnan(r.q).any()
    np.testing.assert_array_equal(r.q[1:4], 0.0)
    with pytest.raises(hsl.UnreachableError, match="^row 1: "):
        kin.leg_ik(batch, on_error="raise")
    with pytest.raises(hsl.NonFiniteError, match="^row 0: "):
        kin.leg_ik(batch[2:], on_error="raise")
    with pytest.raises(hsl.NotRigidError, match="^row 0: "):
        kin.leg_ik(batch[3:], on_error="raise")
    with pytest.raises(hsl.UnreachableError):
        kin.arm_ik([1.0, 0.0, 0.0], on_error="raise")
    assert kin.arm_ik([[1.0, 0.0, 0.0]]).status[0] == S.UNREACHABLE
    with pytest.raises(hsl.NonFiniteError, match="row 0"):
        kin.leg_fk(np.full(6, np.nan))


def test_outside_limits_reports_the_joint(rng):
    # Poses of the chain at arbitrary angles: some are reachable only by branches outside the limits.
    q = rng.uniform(-np.pi, np.pi, size=(2000, 6))
    pose = kin.leg_fk(q)
    b = kin.leg_ik_all(pose)
    outside = (b.count > 0) & ~b.within_limits.any(axis=1)
    assert outside.sum() > 10
    np.testing.assert_array_equal(b.status[outside], kin.IkStatus.OUTSIDE_LIMITS)
    r = kin.leg_ik(pose)
    np.testing.assert_array_equal(r.status[outside], kin.IkStatus.OUTSIDE_LIMITS)
    # The least-violating branch is returned, and it does reproduce the pose.
    back = kin.leg_fk(r.q[outside])
    assert np.abs(back[:, :3, 3] - pose[outside, :3, 3]).max() < 1e-9
    first = int(np.nonzero(~r.ok)[0][0])
    with pytest.raises(hsl.OutsideLimitsError, match=rf"^row {first}: .*joint r_\w+ = ") as info:
        kin.leg_ik(pose, on_error="raise")
    assert "outside its limit" in str(info.value)


def test_bad_shapes_are_value_errors():
    with pytest.raises(ValueError):
        kin.leg_ik(np.eye(3))
    with pytest.raises(ValueError):
        kin.leg_ik(np.stack([np.eye(4)] * 3), near=np.zeros((2, 6)))
    with pytest.raises(ValueError):
        kin.fk("tail", np.zeros(3))


def test_threads_share_one_model(rng):
    q = random_q(rng, "l_leg", 50_000)
    pose = kin.leg_fk(q, "left")
    expect = kin.leg_ik(pose, "left", near=q[0], threads=1)
    out = [None, None]

    def run(i):
        out[i] = kin.leg_ik(pose, "left", near=q[0], threads=1)

    ts = [threading.Thread(target=run, args=(i,)) for i in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    for o in out:
        np.testing.assert_array_equal(o.q, expect.q)
    # The multi-threaded batch gives the same answer as the single-threaded one.
    par = kin.leg_ik(pose, "left", near=q[0], threads=2)
    np.testing.assert_array_equal(par.q, expect.q)
    np.testing.assert_array_equal(par.status, expect.status)


def test_kinematics_from_the_asset_files_equals_the_builtin(rng):
    from conftest import ASSETS

    m = hsl.Kinematics.from_files(ASSETS / "kinematics.toml", ASSETS / "link_frames.toml")
    q = random_q(rng, "r_leg", 1000)
    np.testing.assert_array_equal(kin.leg_fk(q, model=m), kin.leg_fk(q))
    q20 = rng.uniform(-0.5, 0.5, size=(50, 20))
    np.testing.assert_array_equal(kin.forward_all(q20, model=m), kin.forward_all(q20))


def test_kinematics_agree_with_the_simulated_multibody():
    # The sim's link frames (rapier multibody) against hsl.kin's D-H chains at the sim's joint angles.
    sim = hsl.Sim(noise=False)
    goals = np.zeros(20)
    ids = kin.default_model().chain_joint_ids
    goals[np.array(ids("r_leg")) - 1] = [0.1, -0.05, -0.4, 0.8, 0.4, 0.05]
    goals[np.array(ids("l_arm")) - 1] = [-0.5, 0.4, -0.7]
    goals[np.array(ids("head")) - 1] = [0.3, 0.2]
    sim.set_goals(goals)
    sim.step(int(round(0.5 / sim.dt)))
    q = sim.q
    world_from_chest = sim.frame_pose("chest")
    chest_from_world = np.linalg.inv(world_from_chest)
    frames = kin.forward_all(q)
    names = kin.default_model().frame_names
    for name in ("r_sole", "l_sole", "r_hand", "l_hand", "camera", "imu"):
        sim_pose = chest_from_world @ sim.frame_pose(name)
        kin_pose = frames[names.index(name)]
        assert np.abs(sim_pose[:3, 3] - kin_pose[:3, 3]).max() < 1e-6, name
        assert np.abs(sim_pose[:3, :3] - kin_pose[:3, :3]).max() < 1e-6, name


def test_batched_ik_releases_the_gil(rng):
    import time

    # A batch long enough for one call to last about 0.25 s, whatever the solver's speed.
    probe = kin.leg_fk(random_q(rng, "r_leg", 100_000))
    t0 = time.perf_counter()
    kin.leg_ik(probe, threads=1)
    n = int(np.clip(100_000 * 0.25 / (time.perf_counter() - t0), 100_000, 3_000_000))
    pose = np.concatenate([probe] * (n // 100_000))
    inside, duration = stamps_inside_call(lambda: kin.leg_ik(pose, threads=1))
    # Had the call held the GIL, the other thread could have run only outside it.
    assert len(inside) > 5, (len(inside), duration)
