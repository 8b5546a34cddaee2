"""hsl: simulator and kinematics of the MRL-HSL kid-size humanoid robot.

- :mod:`hsl.kin`: forward and closed-form inverse kinematics, vectorised over numpy arrays.
- :class:`hsl.Sim`: the rapier3d multibody simulation with Dynamixel servo, IMU and foot-sensor
  models, and MCAP recording.
- :mod:`hsl.motion`: the walking engines (Darwin-OP / OP3 walking module, ZMP preview control) as
  objects with their parameters by the framework's names, ticked on their own or stepping a Sim.
- :mod:`hsl.envs`: the Gymnasium environments ``hsl/Stand-v0`` and ``hsl/Walk-v0`` (registered with
  gymnasium when both are imported, in either order; ``import hsl`` itself does not import gymnasium).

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

import sys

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
    NoBallError,
    StateMismatchError,
    LimitExceededError,
    SelfCollisionLimitError,
    EngineFailureError,
    EnvIndexError,
    MissingSensorError,
    BusError,
    BusUnknownServoModelError,
    BusDeviceError,
    BusBadOptionError,
    BusIOError,
    BusPathInUseError,
    UnknownRegisterError,
    ReadOnlyRegisterError,
    WalkError,
    WalkIOError,
    WalkFileNotFoundError,
    CommandLineError,
    NoCommandsError,
    WalkMissingJointError,
    ControlPeriodError,
    MotionError,
    MotionIOError,
    MotionFileNotFoundError,
    ParamSyntaxError,
    ParamNotANumberError,
    UnknownParamKeyError,
    DuplicateParamKeyError,
    MissingParamKeyError,
    MissingParamSectionError,
    InvalidWalkParamError,
    UnknownParamError,
    MotionRobotError,
    MotionNonFiniteError,
    BadTimeStepError,
    SensorRangeError,
    WalkIkError,
    EngineStateMismatchError,
    WalkerAttachedError,
    Kinematics,
    Sim,
    VecSim,
    Bus,
    Joint,
    Servo,
    Recorder,
)
from . import kin, motion

__all__ = [
    "__version__",
    "kin",
    "motion",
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
    "NoBallError",
    "StateMismatchError",
    "LimitExceededError",
    "SelfCollisionLimitError",
    "EngineFailureError",
    "EnvIndexError",
    "MissingSensorError",
    "BusError",
    "BusUnknownServoModelError",
    "BusDeviceError",
    "BusBadOptionError",
    "BusIOError",
    "BusPathInUseError",
    "UnknownRegisterError",
    "ReadOnlyRegisterError",
    "WalkError",
    "WalkIOError",
    "WalkFileNotFoundError",
    "CommandLineError",
    "NoCommandsError",
    "WalkMissingJointError",
    "ControlPeriodError",
    "MotionError",
    "MotionIOError",
    "MotionFileNotFoundError",
    "ParamSyntaxError",
    "ParamNotANumberError",
    "UnknownParamKeyError",
    "DuplicateParamKeyError",
    "MissingParamKeyError",
    "MissingParamSectionError",
    "InvalidWalkParamError",
    "UnknownParamError",
    "MotionRobotError",
    "MotionNonFiniteError",
    "BadTimeStepError",
    "SensorRangeError",
    "WalkIkError",
    "EngineStateMismatchError",
    "WalkerAttachedError",
    "Sim",
    "VecSim",
    "Bus",
    "Joint",
    "Servo",
    "Recorder",
]


class _RegisterOnGymnasiumImport:
    """A meta-path finder that registers hsl's envs right after ``import gymnasium`` completes, so that
    ``import hsl`` does not import gymnasium (about 200 ms) for scripts that never use it. It wraps the loader of
    the real ``gymnasium`` spec and removes itself once gymnasium is imported."""

    def find_spec(self, name: str, path: object = None, target: object = None) -> object:
        if name != "gymnasium":
            return None
        import importlib.machinery

        sys.meta_path.remove(self)
        spec = importlib.machinery.PathFinder.find_spec(name, path)  # type: ignore[arg-type]
        if spec is None or spec.loader is None:
            return spec
        loader = spec.loader
        exec_module = loader.exec_module

        def exec_and_register(module: object) -> None:
            exec_module(module)  # type: ignore[arg-type]
            from .envs import register_envs

            register_envs()

        loader.exec_module = exec_and_register  # type: ignore[method-assign]
        return spec


def _register_gym_envs() -> None:
    """Registers the envs now if gymnasium is imported already, else when it is (``gymnasium.make("hsl/...")``
    works in either import order)."""
    if "gymnasium" in sys.modules:
        from .envs import register_envs

        register_envs()
    elif not any(isinstance(f, _RegisterOnGymnasiumImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _RegisterOnGymnasiumImport())


_register_gym_envs()
