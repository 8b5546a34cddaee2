"""Every kind of core error surfaces as its own Python exception class under hsl.HslError."""

import errno

import numpy as np
import pytest

import hsl
from hsl import _hsl, kin

# The class each core error variant must map to (crates/hsl-py/src/errors.rs).
EXPECTED = {
    ("kin", "Io"): "KinFileNotFoundError",
    ("kin", "Io(exists)"): "KinIOError",
    ("kin", "Toml"): "KinTomlError",
    ("kin", "Invalid"): "KinInvalidError",
    ("kin", "UnsupportedChain"): "UnsupportedChainError",
    ("kin", "NonFinite"): "NonFiniteError",
    ("kin", "NotRigid"): "NotRigidError",
    ("kin", "Unreachable"): "UnreachableError",
    ("kin", "Singular"): "SingularError",
    ("kin", "OutsideLimits"): "OutsideLimitsError",
    ("kin", "BadLength"): "BadLengthError",
    ("sim", "Io"): "SimFileNotFoundError",
    ("sim", "Io(other)"): "SimIOError",
    ("sim", "MalformedUrdf"): "MalformedUrdfError",
    ("sim", "UnknownJointType"): "UnknownJointTypeError",
    ("sim", "UnsupportedJointType"): "UnsupportedJointTypeError",
    ("sim", "MissingLink"): "MissingLinkError",
    ("sim", "NotATree"): "NotATreeError",
    ("sim", "InvalidMass"): "InvalidMassError",
    ("sim", "InvalidInertia"): "InvalidInertiaError",
    ("sim", "Mesh"): "MeshError",
    ("sim", "InvalidValue"): "InvalidValueError",
    ("sim", "ConfigMismatch"): "ConfigMismatchError",
    ("sim", "InvalidParameter"): "InvalidParameterError",
    ("sim", "UnknownJoint"): "UnknownJointError",
    ("sim", "UnknownJointId"): "UnknownJointIdError",
    ("sim", "Diverged"): "DivergedError",
    ("sim", "WrongLength"): "WrongLengthError",
    ("sim", "NotFinite"): "SimNonFiniteError",
    ("sim", "UnknownBody"): "UnknownBodyError",
    ("sim", "FixedBase"): "FixedBaseError",
    ("sim", "NoBall"): "NoBallError",
    ("sim", "StateMismatch"): "StateMismatchError",
    ("sim", "Config.Io"): "ConfigFileNotFoundError",
    ("sim", "Config.Io(other)"): "ConfigIOError",
    ("sim", "Config.Parse"): "ConfigParseError",
    ("sim", "Config.InvalidValue"): "ConfigInvalidValueError",
    ("sim", "Config.UnknownServoModel"): "UnknownServoModelError",
    ("sim", "Config.DuplicateJointId"): "DuplicateJointIdError",
    ("sim", "Config.DuplicateJointName"): "DuplicateJointNameError",
    ("sim", "Config.JointIdOutOfRange"): "JointIdOutOfRangeError",
    ("sim", "Config.InvalidSign"): "InvalidSignError",
    ("sim", "Config.ZeroOffsetOutOfRange"): "ZeroOffsetOutOfRangeError",
    ("sim", "Config.InvalidAxisMap"): "InvalidAxisMapError",
    ("sim", "Config.InvalidFsrLayout"): "InvalidFsrLayoutError",
    ("sim", "Config.IntegerOutOfRange"): "IntegerOutOfRangeError",
    ("sim", "Servo.RegisterOutOfRange"): "RegisterOutOfRangeError",
    ("sim", "Servo.GoalAngleOutOfRange"): "GoalAngleOutOfRangeError",
    ("sim", "Servo.InvalidAngleLimits"): "InvalidAngleLimitsError",
    ("sim", "Servo.NonFiniteGoal"): "GoalNotFiniteError",
    ("sim", "Servo.UnknownModel"): "UnknownServoError",
    ("sim", "Servo.InvalidParameter"): "ServoInvalidParameterError",
    ("sim", "SensorRaw.UnknownFoot"): "UnknownFootError",
    ("sim", "SensorRaw.BadRectangle"): "BadRectangleError",
    ("sim", "SensorRaw.NonFinite"): "SensorNonFiniteError",
    ("sim", "Record.Create"): "RecordCreateError",
    ("sim", "Record.Finish"): "RecordFinishError",
    ("sim", "Record.LengthMismatch"): "RecordLengthMismatchError",
    ("sim", "Record.InvalidTime"): "RecordInvalidTimeError",
    ("sim", "Record.Finished"): "RecordFinishedError",
    ("sim", "Record.Exists"): "RecordExistsError",
    ("sim", "LimitExceeded"): "LimitExceededError",
    ("sim", "SelfCollisionLimit"): "SelfCollisionLimitError",
    ("sim", "EngineFailure"): "EngineFailureError",
    # an error of one env of a batch (hsl.VecSim) raises the class of the env's own error
    ("sim", "InEnv"): "SimNonFiniteError",
    ("sim", "EnvIndex"): "EnvIndexError",
    ("sim", "Record.Write"): "RecordWriteError",
    ("sim", "Record.InvalidOption"): "RecordInvalidOptionError",
    ("sim", "Record.TopicType"): "RecordTopicTypeError",
    ("sim", "Record.Open"): "RecordOpenError",
    ("sim", "Record.NotMcap"): "RecordNotMcapError",
    ("sim", "Record.Unsupported"): "RecordUnsupportedError",
    ("sim", "Record.SamePath"): "RecordSamePathError",
    ("motion", "Io"): "MotionFileNotFoundError",
    ("motion", "Io(other)"): "MotionIOError",
    ("motion", "Syntax"): "ParamSyntaxError",
    ("motion", "NotANumber"): "ParamNotANumberError",
    ("motion", "UnknownKey"): "UnknownParamKeyError",
    ("motion", "DuplicateKey"): "DuplicateParamKeyError",
    ("motion", "MissingKey"): "MissingParamKeyError",
    ("motion", "MissingSection"): "MissingParamSectionError",
    ("motion", "UnknownParam"): "UnknownParamError",
    ("motion", "InvalidParam"): "InvalidWalkParamError",
    ("motion", "Robot"): "MotionRobotError",
    ("motion", "Kin"): "UnsupportedChainError",  # a KinError carried: its own kinematics class
    ("motion", "NonFinite"): "MotionNonFiniteError",
    ("motion", "BadTimeStep"): "BadTimeStepError",
    ("motion", "SensorRange"): "SensorRangeError",
    ("motion", "Ik"): "WalkIkError",
    ("motion", "StateMismatch"): "EngineStateMismatchError",
    ("walk", "Io"): "WalkFileNotFoundError",
    ("walk", "Io(other)"): "WalkIOError",
    ("walk", "CommandLine"): "CommandLineError",
    ("walk", "NoCommands"): "NoCommandsError",
    ("walk", "MissingJoint"): "WalkMissingJointError",
    ("walk", "ControlPeriod"): "ControlPeriodError",
    # the errors a walk carries surface as their own classes
    ("walk", "Motion"): "BadTimeStepError",
    ("walk", "Servo"): "RegisterOutOfRangeError",
    ("walk", "Sim"): "UnknownJointError",
    ("bus", "UnknownServoModel"): "BusUnknownServoModelError",
    ("bus", "Device"): "BusDeviceError",
    ("bus", "BadOption"): "BusBadOptionError",
    ("bus", "Io"): "BusIOError",
    ("bus", "PathInUse"): "BusPathInUseError",
    ("bus", "Sim"): "UnknownJointError",
    ("bus", "Record"): "RecordFinishedError",
}
# Carried errors (a class shared with the variant it carries), exempt from "distinct variants, distinct classes".
CARRIED = {("motion", "Kin"), ("walk", "Motion"), ("walk", "Servo"), ("walk", "Sim"), ("bus", "Sim"), ("bus", "Record"), ("sim", "InEnv")}
# A kinematics error inside a simulator error (an IK failure in a scenario) raises the kinematics class.
EXPECTED.update({("sim", "Kinematics." + v): cls for (crate, v), cls in list(EXPECTED.items()) if crate == "kin"})


def _key(crate, case, variant):
    """(crate, variant + the case's suffix): `Io(other)` labels a second sample of `Io`."""
    suffix = case[case.index("("):] if "(" in case else ""
    return crate, variant + suffix


def test_every_core_variant_has_a_sample():
    # The variants come from the Rust enums themselves (strum), not from a list kept by hand: a variant
    # added to KinError, SimError or an enum SimError wraps fails here until errors.rs gives it a
    # sample and (test below) its own class.
    variants = set(_hsl._error_variants())
    sampled = {(crate, variant) for crate, _case, variant, _e in _hsl._error_samples()}
    assert variants - sampled == set(), "core variants without a sample in errors.rs"
    assert sampled - variants == set()
    assert ("sim", "Kinematics.Unreachable") in variants and ("sim", "Record.Write") in variants


def test_every_variant_maps_to_its_own_class():
    samples = _hsl._error_samples()
    seen = {_key(crate, case, variant): type(e) for crate, case, variant, e in samples}
    assert set(seen) == set(EXPECTED), "a core variant was added or removed: update errors.rs and this table"
    for (crate, case, variant, _e) in samples:
        # The sample's label names the variant it builds.
        assert variant.endswith(case.split("(")[0]), (case, variant)
    for key, cls in seen.items():
        assert cls.__name__ == EXPECTED[key], key
        assert cls is getattr(hsl, cls.__name__), "every class is public in hsl"
        assert issubclass(cls, hsl.HslError)
        bases = (hsl.HslError, hsl.KinError, hsl.SimError, hsl.ConfigError, hsl.ServoError, hsl.SensorRawError,
                 hsl.RecordError, hsl.MotionError, hsl.WalkError, hsl.BusError)
        assert cls not in bases, f"{key} fell through to a base class"
        if key in CARRIED:
            continue
        group_name = key[1].split(".")[0]
        if key[0] == "kin" or group_name == "Kinematics":
            crate_base = hsl.KinError
        else:
            crate_base = {"sim": hsl.SimError, "motion": hsl.MotionError, "walk": hsl.WalkError,
                          "bus": hsl.BusError}[key[0]]
        assert issubclass(cls, crate_base)
        group = {"Config": hsl.ConfigError, "Servo": hsl.ServoError, "SensorRaw": hsl.SensorRawError,
                 "Record": hsl.RecordError}.get(group_name)
        if group is not None:  # nested core enums (SimError::Config(ConfigError::..) etc.)
            assert issubclass(cls, group) and cls is not group
    assert issubclass(hsl.WalkError, hsl.SimError) and not issubclass(hsl.MotionError, hsl.SimError)
    # Distinct variants, distinct classes (a wrapped kinematics error shares its kinematics class).
    own = {k: c for k, c in seen.items() if k not in CARRIED and not k[1].startswith("Kinematics.")}
    assert len(set(own.values())) == len(own)
    for name in set(EXPECTED.values()):
        assert name in hsl.__all__


def test_missing_kinematics_file_is_file_not_found(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(FileNotFoundError) as info:
        hsl.Kinematics.from_files(missing, missing)
    assert isinstance(info.value, hsl.KinFileNotFoundError)
    assert isinstance(info.value, hsl.HslError)
    assert info.value.filename == str(missing)
    assert info.value.errno == 2


def test_unreadable_kinematics_file_is_an_os_error_with_its_errno(tmp_path):
    # a directory exists but is no file: KinIOError (an OSError), not FileNotFoundError, with EISDIR
    with pytest.raises(hsl.KinIOError) as info:
        hsl.Kinematics.from_files(tmp_path, tmp_path)
    assert isinstance(info.value, OSError)
    assert not isinstance(info.value, FileNotFoundError)
    assert info.value.errno == errno.EISDIR
    assert info.value.filename == str(tmp_path)


def test_malformed_kinematics_file(tmp_path):
    bad = tmp_path / "kinematics.toml"
    bad.write_text("this is = = not toml\n")
    with pytest.raises(hsl.KinTomlError):
        hsl.Kinematics.from_files(bad, bad)


def test_solver_errors_through_the_api():
    with pytest.raises(hsl.UnreachableError, match="unreachable"):
        hsl.kin.leg_ik(np.diag([1.0, 1.0, 1.0, 1.0]) + np.array([[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, -3.0], [0, 0, 0, 0]]), on_error="raise")
    with pytest.raises(hsl.NotRigidError):
        hsl.kin.leg_ik(np.full((4, 4), 0.5), on_error="raise")
    with pytest.raises(ValueError):  # NonFiniteError is also a ValueError
        hsl.kin.look_at([np.inf, 0.0, 0.0], on_error="raise")


def test_urdf_errors_through_the_api(tmp_path):
    missing = tmp_path / "missing.urdf"
    with pytest.raises(FileNotFoundError) as info:
        hsl.Sim.from_urdf(missing)
    assert isinstance(info.value, hsl.SimFileNotFoundError) and isinstance(info.value, hsl.HslError)
    assert info.value.filename == str(missing)
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='r'><link name='a'/>")
    with pytest.raises(hsl.MalformedUrdfError):
        hsl.Sim.from_urdf(bad)
    tree = tmp_path / "tree.urdf"
    tree.write_text(
        "<robot name='r'><link name='a'/>"
        "<joint name='j' type='revolute'><parent link='a'/><child link='nowhere'/><axis xyz='0 0 1'/>"
        "<limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>"
    )
    with pytest.raises(hsl.MissingLinkError):
        hsl.Sim.from_urdf(tree)
    with pytest.raises(hsl.InvalidParameterError):
        hsl.Sim(dt=-1.0)
    with pytest.raises(hsl.UnknownJointError):
        hsl.Sim().joint("tail")
    with pytest.raises(LookupError):
        hsl.Sim().joint(99)


def test_config_and_recording_errors_through_the_api(tmp_path):
    from conftest import ASSETS

    missing = tmp_path / "robot.toml"
    with pytest.raises(FileNotFoundError) as info:
        hsl.Sim.from_urdf(ASSETS / "robot.urdf", config=missing)
    assert isinstance(info.value, hsl.ConfigFileNotFoundError) and isinstance(info.value, hsl.ConfigError)
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot\n")
    with pytest.raises(hsl.ConfigParseError):
        hsl.Sim.from_urdf(ASSETS / "robot.urdf", config=bad)
    sim = hsl.Sim()
    with pytest.raises(OSError) as info:
        sim.record(tmp_path / "no" / "such" / "dir" / "run.mcap")
    assert isinstance(info.value, hsl.RecordCreateError)
    # Never clobber: an existing file is refused and left as it was, unless overwrite=True.
    existing = tmp_path / "run.mcap"
    existing.write_text("data")
    with pytest.raises(FileExistsError) as info:
        sim.record(existing)
    assert isinstance(info.value, hsl.RecordExistsError) and existing.read_text() == "data"
    with sim.record(existing, overwrite=True):
        sim.step(1)
    assert existing.read_bytes().startswith(b"\x89MCAP")
    with pytest.raises(hsl.GoalAngleOutOfRangeError):
        sim.set_goal("l_knee", 10.0)
    with pytest.raises(hsl.RegisterOutOfRangeError):
        sim.set_goal("l_knee", 5000, unit="ticks")


def test_bad_arguments_are_argument_errors():
    # Bad option strings and shapes raise hsl.ArgumentError: an HslError (one base class for everything hsl
    # raises) and a ValueError (what Python code catches for a bad value).
    sim = hsl.Sim(noise=False)
    bad = [
        lambda: sim.set_goal("l_knee", 0.1, unit="degrees"),
        lambda: sim.apply_wrench("chest", [1.0, 0.0, 0.0], frame="tool"),
        lambda: sim.apply_wrench("chest", [1.0, 0.0, 0.0], duration=0.1, steps=3),
        lambda: kin.fk("tail", np.zeros(3)),
        lambda: kin.leg_ik(np.eye(3)),
        lambda: kin.leg_ik(np.eye(4), side="middle"),
        lambda: kin.leg_ik(np.eye(4), on_error="ignore"),
        lambda: hsl.Kinematics().leg_ik("r", np.eye(4).reshape(1, 16), np.zeros((1, 6)), precision="f16"),
    ]
    for i, call in enumerate(bad):
        with pytest.raises(hsl.ArgumentError) as e:
            call()
        assert isinstance(e.value, ValueError) and isinstance(e.value, hsl.HslError), i
        assert str(e.value), i


def test_a_result_larger_than_memory_is_a_memory_error_not_an_abort():
    # A batch whose result cannot fit in this machine's memory raises MemoryError before anything is
    # allocated or computed (vec![0; n] would abort the interpreter). The input is zeros from calloc: its
    # pages are never touched, so the test itself needs little memory.
    import os

    phys = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    frames = len(hsl.Kinematics().frame_names)
    rows = phys // (16 * frames * 8) + 1
    q = np.zeros((rows, 20))
    with pytest.raises(MemoryError, match="forward_all.*split the batch"):
        hsl.Kinematics().forward_all(q)
    # A batch that fits still works.
    assert hsl.Kinematics().forward_all(np.zeros((2, 20))).shape == (2, frames, 4, 4)
