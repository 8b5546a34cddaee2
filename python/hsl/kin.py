"""Forward and closed-form inverse kinematics of the MRL-HSL robot, vectorised over numpy arrays.

Conventions (docs/overview.md): SI units, radians; frames x forward, y left, z up; every pose is a
homogeneous 4x4 matrix ``chest_from_<frame>`` (it maps coordinates in the frame to the chest frame).
Joint angles are servo angles, q = (ticks - 2048) * 2*pi / 4096, in each chain's joint order, chest
outwards:

=========  ==================================================================================
chain      joints (Darwin-OP IDs)
=========  ==================================================================================
``r_leg``  r_hip_yaw, r_hip_roll, r_hip_pitch, r_knee, r_ankle_pitch, r_ankle_roll (7 9 11 13 15 17)
``l_leg``  the same on the left (8 10 12 14 16 18)
``r_arm``  r_shoulder_pitch, r_shoulder_roll, r_elbow (1 3 5)
``l_arm``  the same on the left (2 4 6)
``head``   head_pan, head_tilt (19 20)
=========  ==================================================================================

Every function takes one input (``(n,)`` angles, a ``(4, 4)`` pose, a ``(3,)`` point) or a batch
(``(N, n)``, ``(N, 4, 4)``, ``(N, 3)``) and answers in the same form. Every returned array is a new
array (a copy; nothing aliases the inputs or the model). The work runs in Rust with the GIL released,
so other Python threads keep running.

Failures per row
----------------
The IK functions never return NaN. Each returns an :class:`IkResult` ``(q, ok, status)``: ``ok`` is
the boolean mask of rows that were solved within the joint limits and ``status`` holds an
:class:`IkStatus` code per row. Rows that are unreachable, singular, non-finite or not a rigid
transform get zero angles; rows whose solutions all break a joint limit get the least-violating
branch (status ``OUTSIDE_LIMITS``). With ``on_error="raise"``, the first failed row raises its
typed exception instead (:class:`hsl.UnreachableError`, :class:`hsl.SingularError`,
:class:`hsl.OutsideLimitsError`, :class:`hsl.NonFiniteError`, :class:`hsl.NotRigidError`), whose
message begins with ``row <i>``.
"""

from __future__ import annotations

import enum
import threading
from typing import NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

from ._hsl import ArgumentError, Kinematics

__all__ = [
    "Kinematics",
    "IkStatus",
    "IkResult",
    "IkBranches",
    "CHAINS",
    "JOINT_NAMES",
    "default_model",
    "fk",
    "leg_fk",
    "arm_fk",
    "hand_position",
    "head_fk",
    "forward_all",
    "leg_ik",
    "leg_ik_all",
    "arm_ik",
    "arm_ik_all",
    "look_at",
    "look_at_all",
]

ArrayLike = Union[np.ndarray, Sequence[float], Sequence[Sequence[float]]]

#: The five chains, in the order of the kinematics file.
CHAINS: Tuple[str, ...] = ("r_leg", "l_leg", "r_arm", "l_arm", "head")

_DOF = {"r_leg": 6, "l_leg": 6, "r_arm": 3, "l_arm": 3, "head": 2}


class IkStatus(enum.IntEnum):
    """Per-row status code of a batched IK call (the ``status`` array, ``uint8``)."""

    OK = 0
    """Solved: the row is the within-limits branch nearest the reference."""
    OUTSIDE_LIMITS = 1
    """Solutions exist but none is within the joint limits; the row is the least-violating branch."""
    UNREACHABLE = 2
    """The target is outside the workspace; the row is zeros."""
    SINGULAR = 3
    """The target is at a singularity; the row is zeros."""
    NON_FINITE = 4
    """The target has a NaN or infinite entry; the row is zeros."""
    NOT_RIGID = 5
    """The target matrix is not a rigid transform; the row is zeros."""
    OTHER = 255
    """Any other error (not expected from the built-in solvers)."""


class IkResult(NamedTuple):
    """Result of a nearest-branch IK call.

    ``q``: joint angles [rad], ``(N, n)`` (``(n,)`` for a single target). ``ok``: ``(N,)`` bool mask
    (a ``bool`` for a single target), True where ``status == IkStatus.OK``. ``status``: ``(N,)`` uint8
    :class:`IkStatus` codes (an :class:`IkStatus` member for a single target, so its repr names it;
    it compares equal to its int code).
    """

    q: np.ndarray
    ok: Union[np.ndarray, bool]
    status: Union[np.ndarray, IkStatus]


class IkBranches(NamedTuple):
    """Every solution branch of an IK call.

    ``q``: ``(N, B, n)`` joint angles [rad] (B = 8 leg, 4 arm, 2 head; rows at and beyond ``count``
    are zeros). ``within_limits``: ``(N, B)`` bool, whether each branch respects every joint limit.
    ``count``: ``(N,)`` number of branches found (0 where the solve failed). ``status``: ``(N,)``
    :class:`IkStatus`: OK if some branch is within the limits, OUTSIDE_LIMITS if none is, else the
    failure. A single target drops the leading N axis.
    """

    q: np.ndarray
    within_limits: np.ndarray
    count: Union[np.ndarray, int]
    status: Union[np.ndarray, IkStatus]


_default: Optional[Kinematics] = None
_default_lock = threading.Lock()


def default_model() -> Kinematics:
    """The built-in robot's :class:`Kinematics`, made once per process and shared (it is immutable)."""
    global _default
    with _default_lock:
        if _default is None:
            _default = Kinematics()
        return _default


#: The 20 joint names in Darwin-OP ID order (index = ID - 1).
JOINT_NAMES: Tuple[str, ...] = tuple(default_model().joint_names)


def _rows(x: ArrayLike, inner: Tuple[int, ...], what: str) -> Tuple[np.ndarray, bool]:
    """``x`` as a C-contiguous float64 ``(N, prod(inner))`` array, and whether it was a single item."""
    a = np.asarray(x, dtype=np.float64)
    if a.shape == inner:
        single = True
    elif a.ndim == len(inner) + 1 and a.shape[1:] == inner:
        single = False
    else:
        shape = ", ".join(str(i) for i in inner)
        raise ArgumentError(f"{what}: expected shape ({shape}) or (N, {shape}), got {a.shape}")
    return np.ascontiguousarray(a.reshape(-1, int(np.prod(inner)))), single


def _refs(near: Optional[ArrayLike], dof: int, n: int) -> np.ndarray:
    if near is None:
        return np.zeros((1, dof))
    r = np.ascontiguousarray(np.asarray(near, dtype=np.float64).reshape(-1, dof))
    if r.shape[0] not in (1, n):
        raise ArgumentError(f"near: expected ({dof},) or ({n}, {dof}), got {np.shape(near)}")
    return r


def _side(side: str) -> str:
    if side in ("r", "right"):
        return "right"
    if side in ("l", "left"):
        return "left"
    raise ArgumentError(f"side: expected 'right' or 'left', got {side!r}")


def _on_error(on_error: str) -> bool:
    if on_error not in ("mask", "raise"):
        raise ArgumentError(f"on_error: expected 'mask' or 'raise', got {on_error!r}")
    return on_error == "raise"


def _result(q: np.ndarray, status: np.ndarray, single: bool) -> IkResult:
    ok = status == IkStatus.OK
    if single:
        return IkResult(q[0], bool(ok[0]), IkStatus(int(status[0])))
    return IkResult(q, ok, status)


def _branches(out: tuple, single: bool) -> IkBranches:
    b = IkBranches(*out)
    if single:
        return IkBranches(b.q[0], b.within_limits[0], int(b.count[0]), IkStatus(int(b.status[0])))
    return b


def fk(chain: str, q: ArrayLike, model: Optional[Kinematics] = None) -> np.ndarray:
    """Forward kinematics of one chain: ``chest_from_tip`` for joint angles ``q`` [rad].

    ``chain`` is one of :data:`CHAINS`; ``q`` is ``(n,)`` or ``(N, n)`` in the chain's joint order.
    Returns ``(4, 4)`` or ``(N, 4, 4)`` homogeneous matrices [m]. The tips are the frames ``r_sole``,
    ``l_sole``, ``r_hand``, ``l_hand`` and ``camera`` (optical axis +x). Raises
    :class:`hsl.NonFiniteError` naming the first row with a NaN or infinite angle.
    """
    if chain not in _DOF:
        raise ArgumentError(f"chain: expected one of {CHAINS}, got {chain!r}")
    rows, single = _rows(q, (_DOF[chain],), "q")
    out = (model or default_model()).fk(chain, rows)
    return out[0] if single else out


def leg_fk(q: ArrayLike, side: str = "right", model: Optional[Kinematics] = None) -> np.ndarray:
    """``chest_from_sole`` [m] of a leg for ``q`` ``(6,)`` or ``(N, 6)`` [rad] (hip yaw .. ankle roll)."""
    return fk(("r_leg" if _side(side) == "right" else "l_leg"), q, model)


def arm_fk(q: ArrayLike, side: str = "right", model: Optional[Kinematics] = None) -> np.ndarray:
    """``chest_from_hand`` [m] of an arm for ``q`` ``(3,)`` or ``(N, 3)`` [rad] (shoulder pitch, roll, elbow)."""
    return fk(("r_arm" if _side(side) == "right" else "l_arm"), q, model)


def hand_position(q: ArrayLike, side: str = "right", model: Optional[Kinematics] = None) -> np.ndarray:
    """Hand position in the chest frame [m], ``(3,)`` or ``(N, 3)``, for arm angles ``q`` [rad]."""
    return arm_fk(q, side, model)[..., :3, 3].copy()


def head_fk(q: ArrayLike, model: Optional[Kinematics] = None) -> np.ndarray:
    """``chest_from_camera`` [m] for head angles ``q`` = (pan, tilt), ``(2,)`` or ``(N, 2)`` [rad].

    The camera's optical axis is the +x axis of the returned frame.
    """
    return fk("head", q, model)


def forward_all(q: ArrayLike, model: Optional[Kinematics] = None) -> np.ndarray:
    """Whole-robot forward kinematics: ``chest_from_frame`` [m] of every frame, for all 20 joint angles.

    ``q`` is ``(20,)`` or ``(N, 20)`` [rad] in ID order. Returns ``(F, 4, 4)`` or ``(N, F, 4, 4)``;
    the frame names are ``Kinematics().frame_names`` (chest, the child link of each joint by ID, the
    chain tips, the IMU).
    """
    rows, single = _rows(q, (20,), "q")
    out = (model or default_model()).forward_all(rows)
    return out[0] if single else out


def leg_ik(
    chest_from_sole: ArrayLike,
    side: str = "right",
    near: Optional[ArrayLike] = None,
    on_error: str = "mask",
    threads: Optional[int] = None,
    model: Optional[Kinematics] = None,
    out: Optional[Tuple[np.ndarray, np.ndarray]] = None,
    precision: str = "f64",
) -> IkResult:
    """Inverse kinematics of a leg: the 6 joint angles [rad] that put the sole at ``chest_from_sole``.

    ``chest_from_sole`` is a ``(4, 4)`` or ``(N, 4, 4)`` rigid transform [m]. Of the up to 8
    branches, returns the one within the joint limits nearest ``near`` (``(6,)`` for all rows or
    ``(N, 6)`` per row [rad]; default the zero pose), wrapped angle distance. ``on_error``:
    ``"mask"`` (report failures in ``ok`` / ``status``) or ``"raise"`` (raise the first failed
    row's exception). ``threads``: OS threads for the batch (default: all cores; batches under 4096 rows use one).
    ``out``: ``(q, status)`` arrays to write the result into instead of new ones, ``(N, 6)`` float64 and
    ``(N,)`` uint8, C-contiguous (a batch solved again and again then allocates nothing but ``ok``).
    ``precision``: ``"f64"`` (default), or ``"f32"`` for the single-precision kernel, about twice as fast on
    AVX-512 CPUs: the pose each row reaches stays within 1e-5 m and 1e-5 rad of its target (measured 1.2e-7 m,
    7.7e-7 rad), the angles differ from f64 by a median 2.5e-7 rad but by up to ~2e-3 rad near singular
    configurations (straight knee), and its reach tolerance is 1e-6 m.
    """
    rows, single = _rows(chest_from_sole, (4, 4), "chest_from_sole")
    refs = _refs(near, 6, rows.shape[0])
    m = model or default_model()
    if out is None:
        q, status = m.leg_ik(_side(side), rows, refs, _on_error(on_error), threads, precision=precision)
    else:
        if single:
            raise ArgumentError("out: only for a batch of (N, 4, 4) targets")
        q, status = m.leg_ik(_side(side), rows, refs, _on_error(on_error), threads, out[0], out[1], precision)
    return _result(q, status, single)


def leg_ik_all(
    chest_from_sole: ArrayLike, side: str = "right", model: Optional[Kinematics] = None
) -> IkBranches:
    """Every leg IK branch (up to 8) for ``chest_from_sole`` ``(4, 4)`` or ``(N, 4, 4)`` [m], each with
    its within-limits flag; see :class:`IkBranches`."""
    rows, single = _rows(chest_from_sole, (4, 4), "chest_from_sole")
    return _branches((model or default_model()).leg_ik_all(_side(side), rows), single)


def arm_ik(
    hand_position: ArrayLike,
    side: str = "right",
    near: Optional[ArrayLike] = None,
    on_error: str = "mask",
    model: Optional[Kinematics] = None,
) -> IkResult:
    """Inverse kinematics of an arm: shoulder pitch, shoulder roll, elbow [rad] that put the hand at
    ``hand_position`` ``(3,)`` or ``(N, 3)`` in the chest frame [m].

    Of the up to 4 branches, returns the within-limits one nearest ``near`` (``(3,)`` or ``(N, 3)``
    [rad], default zeros). ``on_error`` as in :func:`leg_ik`.
    """
    rows, single = _rows(hand_position, (3,), "hand_position")
    refs = _refs(near, 3, rows.shape[0])
    q, status = (model or default_model()).arm_ik(_side(side), rows, refs, _on_error(on_error))
    return _result(q, status, single)


def arm_ik_all(hand_position: ArrayLike, side: str = "right", model: Optional[Kinematics] = None) -> IkBranches:
    """Every arm IK branch (up to 4) for ``hand_position`` ``(3,)`` or ``(N, 3)`` [m]; see :class:`IkBranches`."""
    rows, single = _rows(hand_position, (3,), "hand_position")
    return _branches((model or default_model()).arm_ik_all(_side(side), rows), single)


def look_at(
    target: ArrayLike,
    near: Optional[ArrayLike] = None,
    on_error: str = "mask",
    model: Optional[Kinematics] = None,
) -> IkResult:
    """Head look-at: (pan, tilt) [rad] that aim the camera's optical axis at ``target`` ``(3,)`` or
    ``(N, 3)`` in the chest frame [m], exact despite the offset between the pan and tilt axes.

    Of the up to 2 branches, returns the within-limits one nearest ``near`` (``(2,)`` or ``(N, 2)``
    [rad], default zeros). ``on_error`` as in :func:`leg_ik`.
    """
    rows, single = _rows(target, (3,), "target")
    refs = _refs(near, 2, rows.shape[0])
    q, status = (model or default_model()).head_look_at(rows, refs, _on_error(on_error))
    return _result(q, status, single)


def look_at_all(target: ArrayLike, model: Optional[Kinematics] = None) -> IkBranches:
    """Every look-at branch (up to 2) for ``target`` ``(3,)`` or ``(N, 3)`` [m]; see :class:`IkBranches`."""
    rows, single = _rows(target, (3,), "target")
    return _branches((model or default_model()).head_look_at_all(rows), single)
