"""hsl: simulator and kinematics of the MRL-HSL kid-size humanoid robot.

- :mod:`hsl.kin`: forward and closed-form inverse kinematics, vectorised over numpy arrays.
- :class:`hsl.Sim`: the rapier3d multibody simulation with Dynamixel servo, IMU and foot-sensor
  models, and MCAP recording.
- :mod:`hsl.envs`: the Gymnasium environment ``hsl/Stand-v0`` (registered on ``import hsl`` when
  gymnasium is installed).

Units are SI (m, kg, s, N, N m, rad, rad/s) everywhere; joint arrays are in Darwin-OP ID order
(index = ID - 1). Every array hsl returns is a new array (a copy), never a view into the simulation.
Quaternions are (x, y, z, w). Every error hsl raises derives from :class:`hsl.HslError`; a missing
file is also a ``FileNotFoundError``.

Quick start::

    import numpy as np, hsl
    from hsl import kin

    pose = kin.leg_fk(np.zeros(6), "left")          # (4, 4) chest_from_sole [m]
    pose[2, 3] += 0.03                               # the sole 3 cm closer: a squat
    q = kin.leg_ik(pose, "left", on_error="raise").q # (6,) [rad]

    sim = hsl.Sim()                                  # the built-in robot, dt = 1 ms
    sim.joint("l_knee").goal = q[3]                  # or sim.set_goal(14, 2200, unit="ticks")
    with sim.record("run.mcap", overwrite=True):     # ROS 2 MCAP, readable by `mcap` / ros2 bag
        sim.step(500)                                # GIL released: other threads keep running
    print(sim.fsr.sum(), sim.imu_accel, sim.encoder_ticks)
"""

from ._hsl import (
    __version__,
    HslError,
    ArgumentError,
    KinError,
    KinIOError,
    KinFileNotFoundError,
    KinTomlError,
    KinInvalidError,
    UnsupportedChainError,
    NonFiniteError,
    NotRigidError,
    UnreachableError,
    SingularError,
    OutsideLimitsError,
    BadLengthError,
    SimError,
    SimIOError,
    SimFileNotFoundError,
    MalformedUrdfError,
    UnknownJointTypeError,
    UnsupportedJointTypeError,
    MissingLinkError,
    NotATreeError,
    InvalidMassError,
    InvalidInertiaError,
    MeshError,
    InvalidValueError,
    ConfigMismatchError,
    InvalidParameterError,
    UnknownJointError,
    UnknownJointIdError,
    DivergedError,
    ConfigError,
    ConfigIOError,
    ConfigFileNotFoundError,
    ConfigParseError,
    ConfigInvalidValueError,
    UnknownServoModelError,
    DuplicateJointIdError,
    DuplicateJointNameError,
    JointIdOutOfRangeError,
    InvalidSignError,
    ZeroOffsetOutOfRangeError,
    InvalidAxisMapError,
    InvalidFsrLayoutError,
    IntegerOutOfRangeError,
    ServoError,
    RegisterOutOfRangeError,
    GoalAngleOutOfRangeError,
    InvalidAngleLimitsError,
    GoalNotFiniteError,
    UnknownServoError,
    ServoInvalidParameterError,
    SensorRawError,
    UnknownFootError,
    BadRectangleError,
    SensorNonFiniteError,
    RecordError,
    RecordCreateError,
    RecordWriteError,
    RecordFinishError,
    RecordLengthMismatchError,
    RecordInvalidTimeError,
    RecordFinishedError,
    RecordExistsError,
    RecordInvalidOptionError,
    RecordTopicTypeError,
    RecordOpenError,
    RecordNotMcapError,
    RecordUnsupportedError,
    RecordSamePathError,
    WrongLengthError,
    SimNonFiniteError,
    UnknownBodyError,
    FixedBaseError,
    StateMismatchError,
    LimitExceededError,
    SelfCollisionLimitError,
    EngineFailureError,
    MissingSensorError,
    UnknownRegisterError,
    ReadOnlyRegisterError,
    Kinematics,
    Sim,
    Joint,
    Servo,
    Recorder,
)
from . import kin

__all__ = [
    "__version__",
    "kin",
    "Kinematics",
    "HslError",
    "ArgumentError",
    "KinError",
    "KinIOError",
    "KinFileNotFoundError",
    "KinTomlError",
    "KinInvalidError",
    "UnsupportedChainError",
    "NonFiniteError",
    "NotRigidError",
    "UnreachableError",
    "SingularError",
    "OutsideLimitsError",
    "BadLengthError",
    "SimError",
    "SimIOError",
    "SimFileNotFoundError",
    "MalformedUrdfError",
    "UnknownJointTypeError",
    "UnsupportedJointTypeError",
    "MissingLinkError",
    "NotATreeError",
    "InvalidMassError",
    "InvalidInertiaError",
    "MeshError",
    "InvalidValueError",
    "ConfigMismatchError",
    "InvalidParameterError",
    "UnknownJointError",
    "UnknownJointIdError",
    "DivergedError",
    "ConfigError",
    "ConfigIOError",
    "ConfigFileNotFoundError",
    "ConfigParseError",
    "ConfigInvalidValueError",
    "UnknownServoModelError",
    "DuplicateJointIdError",
    "DuplicateJointNameError",
    "JointIdOutOfRangeError",
    "InvalidSignError",
    "ZeroOffsetOutOfRangeError",
    "InvalidAxisMapError",
    "InvalidFsrLayoutError",
    "IntegerOutOfRangeError",
    "ServoError",
    "RegisterOutOfRangeError",
    "GoalAngleOutOfRangeError",
    "InvalidAngleLimitsError",
    "GoalNotFiniteError",
    "UnknownServoError",
    "ServoInvalidParameterError",
    "SensorRawError",
    "UnknownFootError",
    "BadRectangleError",
    "SensorNonFiniteError",
    "RecordError",
    "RecordCreateError",
    "RecordWriteError",
    "RecordFinishError",
    "RecordLengthMismatchError",
    "RecordInvalidTimeError",
    "RecordFinishedError",
    "RecordExistsError",
    "RecordInvalidOptionError",
    "RecordTopicTypeError",
    "RecordOpenError",
    "RecordNotMcapError",
    "RecordUnsupportedError",
    "RecordSamePathError",
    "WrongLengthError",
    "SimNonFiniteError",
    "UnknownBodyError",
    "FixedBaseError",
    "StateMismatchError",
    "LimitExceededError",
    "SelfCollisionLimitError",
    "EngineFailureError",
    "MissingSensorError",
    "UnknownRegisterError",
    "ReadOnlyRegisterError",
    "Sim",
    "Joint",
    "Servo",
    "Recorder",
]


def _register_gym_envs() -> None:
    import importlib.util

    if importlib.util.find_spec("gymnasium") is not None:
        from .envs import register_envs

        register_envs()


_register_gym_envs()
