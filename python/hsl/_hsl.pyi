"""Type stubs of the extension module ``hsl._hsl`` (hand-written; keep in step with crates/hsl-py/src).

Units: SI (m, kg, s, N, N m), radians and rad/s. Joint arrays are in Darwin-OP ID order
(index = ID - 1). Quaternions crossing to Python are (x, y, z, w). Poses are homogeneous 4x4
matrices ``chest_from_<frame>`` / ``world_from_<frame>``. Every array returned is a new array (a
copy): changing it changes nothing in hsl, and it does not follow later steps.
"""

from os import PathLike
from types import TracebackType
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Type, Union

import numpy as np
import numpy.typing as npt

__version__: str

_F64 = npt.NDArray[np.float64]
_U8 = npt.NDArray[np.uint8]
_Bool = npt.NDArray[np.bool_]
_Path = Union[str, "PathLike[str]"]

# ---------------------------------------------------------------------------------------------
# Exceptions (crates/hsl-py/src/errors.rs). One class per core error variant.

class HslError(Exception):
    """Base class of every error raised by hsl."""

class ArgumentError(HslError, ValueError):
    """An argument of the wrong kind, shape or value that no more specific class covers: an unknown
    option string, a wrong array shape, conflicting options."""

class KinError(HslError):
    """An error of the kinematics (hsl-kin)."""

class KinIOError(KinError, OSError):
    """A kinematics file could not be read (``errno``, ``strerror``, ``filename`` are set)."""

class KinFileNotFoundError(KinIOError, FileNotFoundError):
    """A kinematics file does not exist."""

class KinTomlError(KinError, ValueError):
    """A kinematics file is not valid TOML or lacks expected fields."""

class KinInvalidError(KinError, ValueError):
    """A kinematics value is well-formed but physically or structurally wrong."""

class UnsupportedChainError(KinError):
    """A chain is missing or lacks the structure the closed-form solver assumes."""

class NonFiniteError(KinError, ValueError):
    """An input is NaN or infinite."""

class NotRigidError(KinError, ValueError):
    """A target pose is not a rigid transform."""

class UnreachableError(KinError):
    """The target lies outside the workspace of the chain (the message says by how much [m])."""

class SingularError(KinError):
    """The target is at a singularity where the closed form has no unique answer."""

class OutsideLimitsError(KinError):
    """IK solutions exist but none is within the joint limits (names the joint and the excess [rad])."""

class BadLengthError(KinError, ValueError):
    """An array passed to the kinematics has the wrong length."""

class SimError(HslError):
    """An error of the simulator (hsl-sim)."""

class SimIOError(SimError, OSError):
    """A robot file could not be read."""

class SimFileNotFoundError(SimIOError, FileNotFoundError):
    """A robot file (URDF, configuration, mesh) does not exist."""

class MalformedUrdfError(SimError, ValueError):
    """The URDF is not well-formed XML or does not match the URDF schema."""

class UnknownJointTypeError(SimError, ValueError):
    """A URDF joint type that URDF does not define."""

class UnsupportedJointTypeError(SimError, ValueError):
    """A URDF joint type the simulator does not support (floating, planar)."""

class MissingLinkError(SimError, ValueError):
    """A URDF joint names a link that does not exist."""

class NotATreeError(SimError, ValueError):
    """The URDF joints do not form a tree."""

class InvalidMassError(SimError, ValueError):
    """A link mass that is zero (on a moving body) or negative [kg]."""

class InvalidInertiaError(SimError, ValueError):
    """An inertia tensor that is not positive definite or breaks the triangle inequality."""

class MeshError(SimError):
    """A mesh that cannot be found or parsed."""

class InvalidValueError(SimError, ValueError):
    """A number in the URDF or configuration that is not finite or out of range."""

class ConfigMismatchError(SimError, ValueError):
    """A configuration entry that disagrees with the URDF."""

class InvalidParameterError(SimError, ValueError):
    """A simulation parameter out of range (timestep, rate)."""

class UnknownJointError(SimError, LookupError):
    """A joint name that the model does not have."""

class UnknownJointIdError(SimError, LookupError):
    """A Dynamixel ID that no joint of the model has."""

class DivergedError(SimError, ArithmeticError):
    """The simulation diverged (NaN or an exploding velocity); reset it."""

class ConfigError(SimError):
    """The robot configuration (robot.toml) is invalid."""

class ConfigIOError(ConfigError, OSError):
    """A configuration file could not be read."""

class ConfigFileNotFoundError(ConfigIOError, FileNotFoundError):
    """A configuration file does not exist."""

class ConfigParseError(ConfigError, ValueError):
    """Not valid TOML or not the expected layout."""

class ConfigInvalidValueError(ConfigError, ValueError):
    """A number NaN, infinite or out of its range."""

class UnknownServoModelError(ConfigError, ValueError):
    """A servo model the configuration does not define."""

class DuplicateJointIdError(ConfigError, ValueError):
    """Two joints share a Dynamixel ID."""

class DuplicateJointNameError(ConfigError, ValueError):
    """Two joints share a name."""

class JointIdOutOfRangeError(ConfigError, ValueError):
    """A Dynamixel ID outside 1..=253."""

class InvalidSignError(ConfigError, ValueError):
    """A direction that is not +1 or -1."""

class ZeroOffsetOutOfRangeError(ConfigError, ValueError):
    """A zero offset outside one turn."""

class InvalidAxisMapError(ConfigError, ValueError):
    """A sensor axis map that is not a signed permutation."""

class InvalidFsrLayoutError(ConfigError, ValueError):
    """FSR positions that are not a valid layout."""

class IntegerOutOfRangeError(ConfigError, ValueError):
    """An integer outside its range."""

class ServoError(SimError):
    """A servo model error."""

class RegisterOutOfRangeError(ServoError, ValueError):
    """A register value out of its range."""

class GoalAngleOutOfRangeError(ServoError, ValueError):
    """A goal angle [rad] outside 0..4095 ticks."""

class GoalNotFiniteError(ServoError, ValueError):
    """A goal angle that is NaN or infinite (nothing was written)."""

class InvalidAngleLimitsError(ServoError, ValueError):
    """Servo angle limits the model cannot use (CW above CCW, or both 0: wheel mode)."""

class UnknownServoError(ServoError, ValueError):
    """A servo model not in the configuration."""

class ServoInvalidParameterError(ServoError, ValueError):
    """A servo parameter out of range."""

class SensorRawError(SimError):
    """A raw sensor conversion failed."""

class UnknownFootError(SensorRawError, LookupError):
    """An FSR foot the configuration does not have."""

class BadRectangleError(SensorRawError, ValueError):
    """FSR points that are not an axis-aligned rectangle."""

class SensorNonFiniteError(SensorRawError, ValueError):
    """A sensor input that is NaN or infinite."""

class RecordError(SimError):
    """The MCAP recorder failed."""

class RecordCreateError(RecordError, OSError):
    """A recording file cannot be created (unwritable path)."""

class RecordWriteError(RecordError):
    """Writing a message failed."""

class RecordFinishError(RecordError):
    """Finishing the file failed."""

class RecordLengthMismatchError(RecordError, ValueError):
    """Mismatched array lengths in a message."""

class RecordInvalidTimeError(RecordError, ValueError):
    """A stamp that is not finite and >= 0 s."""

class RecordFinishedError(RecordError):
    """The recording is already finished."""

class RecordExistsError(RecordError, FileExistsError):
    """The recording file exists and ``overwrite`` was not given (the file is left untouched)."""

class WrongLengthError(SimError, ValueError):
    """An array argument of the wrong length (nothing was changed)."""

class SimNonFiniteError(SimError, ValueError):
    """A NaN or infinite input to the simulator (nothing was changed)."""

class UnknownBodyError(SimError, LookupError):
    """A body or link name (or index) that the model does not have."""

class FixedBaseError(SimError):
    """An operation on the free base of a simulation made with ``fixed_base=True``."""

class NoBallError(SimError, LookupError):
    """A ball operation on a Sim whose scene has no ball (``Sim(ball=(x, y))`` adds one); ``Sim.has_ball`` tells
    beforehand."""

class StateMismatchError(SimError, ValueError):
    """State bytes of another model (URDF, configuration or options), or corrupt state bytes."""

class RecordInvalidOptionError(RecordError, ValueError):
    """A recorder option out of range (e.g. every=0)."""

class RecordTopicTypeError(RecordError, ValueError):
    """A topic written with another message type than the one it was declared with."""

class RecordOpenError(RecordError, OSError):
    """A recording to recover cannot be opened or read."""

class RecordNotMcapError(RecordError, ValueError):
    """A file to recover is not an MCAP recording."""

class RecordUnsupportedError(RecordError, ValueError):
    """A recording uses a feature this build cannot read back (compressed chunks)."""

class RecordSamePathError(RecordError, ValueError):
    """Recovering a recording onto itself."""

class LimitExceededError(SimError, ValueError):
    """An input larger than its bound: a file's size, the number of links, XML nodes or joints."""

class SelfCollisionLimitError(SimError, ValueError):
    """Self-collision asked for a robot with more bodies than it supports (31)."""

class EngineFailureError(SimError, RuntimeError):
    """The physics engine failed inside a step (caught); restore a snapshot or reset."""

class EnvIndexError(SimError, IndexError):
    """An env index beyond the size of a batch of simulations (hsl.VecSim); nothing was changed."""

class MissingSensorError(SimError, LookupError):
    """A sensor reading of a robot that has no such sensor (the IMU of a URDF whose configuration defines
    none); ``Sim.has_imu`` tells beforehand."""

class BusError(SimError):
    """The virtual Dynamixel bus (``hsl.Bus``) could not be set up or served."""

class BusUnknownServoModelError(BusError, ValueError):
    """A joint whose servo model has no Dynamixel control table (only MX-28, MX-64 and MX-106 do)."""

class BusDeviceError(BusError, ValueError):
    """A device that cannot be put on the bus (an ID outside the protocol's range, two devices with one ID)."""

class BusBadOptionError(BusError, ValueError):
    """A bus option out of its range or a bad combination of options."""

class BusIOError(BusError, OSError):
    """A transport's system call failed (binding the TCP port, opening or reading the pseudo-terminal)."""

class BusPathInUseError(BusError, FileExistsError):
    """The pseudo-terminal's link path exists and is not a stale link of hsl's."""

class UnknownRegisterError(ServoError, LookupError):
    """A control-table address the servo model does not simulate (or the inside of a multi-byte
    register), or the servo of a passive joint."""

class ReadOnlyRegisterError(ServoError, ValueError):
    """A write to a read-only register (present position, speed, load, moving)."""

class WalkError(SimError):
    """A walk in the simulator (hsl_sim::walk) could not be set up or run."""

class WalkIOError(WalkError, OSError):
    """A walk command file could not be read."""

class WalkFileNotFoundError(WalkIOError, FileNotFoundError):
    """A walk command file does not exist."""

class CommandLineError(WalkError, ValueError):
    """A line of a walk command file that is not `t vx vy yaw_rate` or `t stop` within range."""

class NoCommandsError(WalkError, ValueError):
    """A walk command file without a command."""

class WalkMissingJointError(WalkError, LookupError):
    """The robot lacks a joint the walking engine drives (it needs the MRL-HSL's 20 joints)."""

class ControlPeriodError(WalkError, ValueError):
    """The engine's control period is not a whole number of the simulation's steps."""

class MotionError(HslError):
    """An error of the walking engines (hsl-motion)."""

class MotionIOError(MotionError, OSError):
    """A walking parameter file could not be read."""

class MotionFileNotFoundError(MotionIOError, FileNotFoundError):
    """A walking parameter file does not exist."""

class ParamSyntaxError(MotionError, ValueError):
    """A line of a walking parameter file that is not valid in its format."""

class ParamNotANumberError(MotionError, ValueError):
    """A parameter file value that is not a number (or not an integer where one is wanted)."""

class UnknownParamKeyError(MotionError, ValueError):
    """A key a walking parameter file has but its format does not know."""

class DuplicateParamKeyError(MotionError, ValueError):
    """A key given twice in a walking parameter file."""

class MissingParamKeyError(MotionError, ValueError):
    """A key a walking parameter file must have (OP3 param.yaml) is missing."""

class MissingParamSectionError(MotionError, ValueError):
    """A walking parameter file without its section ([Walking Config])."""

class InvalidWalkParamError(MotionError, ValueError):
    """A walking parameter outside its valid range (from a file or set in code; nothing was changed)."""

class UnknownParamError(MotionError, AttributeError):
    """A walking parameter name that the engine's parameter set does not have."""

class MotionRobotError(MotionError, ValueError):
    """The robot description lacks something the walking engines need."""

class MotionNonFiniteError(MotionError, ValueError):
    """A walk command or tick input that is NaN or infinite."""

class BadTimeStepError(MotionError, ValueError):
    """A tick time step that is not positive, or not the ZMP walk's control period."""

class SensorRangeError(MotionError, ValueError):
    """A raw sensor count (the CM730 gyro) outside the sensor's range."""

class WalkIkError(MotionError):
    """With the IK policy `error`: a leg cannot reach its planned foot pose within the joint limits."""

class EngineStateMismatchError(MotionError, ValueError):
    """A state of one walking engine passed to the other."""

class WalkerAttachedError(MotionError):
    """Walker.tick() while the walker steps a Sim, or Walker.step() with another Sim than its own (call reset() first)."""

def _error_variants() -> List[Tuple[str, str]]: ...
def _error_samples() -> List[Tuple[str, str, str, HslError]]:
    """One exception per core error variant, converted as the API converts them (for tests)."""

# ---------------------------------------------------------------------------------------------
# Kinematics (crates/hsl-py/src/kin.rs). The friendly, shape-flexible API is hsl.kin; these are the
# raw batched methods it calls: C-contiguous float64 inputs, poses flattened to (N, 16) row-major.

class Kinematics:
    """The kinematic model of the robot: five modified D-H chains (immutable, thread-safe).

    ``Kinematics()`` is the built-in MRL-HSL robot. Chains: ``r_leg``, ``l_leg``, ``r_arm``,
    ``l_arm``, ``head``. The GIL is released during every batched method.
    """

    def __init__(self) -> None: ...
    @staticmethod
    def from_files(kinematics: _Path, link_frames: _Path) -> "Kinematics":
        """A robot from its kinematics TOML (D-H chains) and link-frames TOML files.

        Raises KinFileNotFoundError, KinIOError, KinTomlError, KinInvalidError, UnsupportedChainError.
        """
    @property
    def joint_names(self) -> List[str]:
        """The 20 joint names in Darwin-OP ID order."""
    @property
    def frame_names(self) -> List[str]:
        """Names of the frames of :meth:`forward_all`, in order."""
    @property
    def joint_limits(self) -> _F64:
        """(20, 2) lower and upper limit of each joint in ID order [rad] (a copy)."""
    def chain_joint_names(self, chain: str) -> List[str]:
        """Joint names of a chain, chest outwards."""
    def chain_joint_ids(self, chain: str) -> List[int]:
        """Darwin-OP IDs of a chain's joints, chest outwards."""
    def fk(self, chain: str, q: _F64) -> _F64:
        """``chest_from_tip`` (N, 4, 4) [m] for joint angles q (N, n) [rad]."""
    def forward_all(self, q: _F64) -> _F64:
        """``chest_from_frame`` (N, F, 4, 4) [m] of every frame for q (N, 20) [rad]."""
    def leg_ik(
        self,
        side: str,
        targets: _F64,
        q_ref: _F64,
        raise_errors: bool = False,
        threads: Optional[int] = None,
        q_out: Optional[_F64] = None,
        status_out: Optional[_U8] = None,
        precision: str = "f64",
    ) -> Tuple[_F64, _U8]:
        """Leg IK: targets (N, 16) [m], q_ref (1, 6) or (N, 6) [rad] -> (q (N, 6) [rad], status (N,)),
        written into ``q_out`` / ``status_out`` when given; ``precision`` "f64" or "f32" (the kernel's arithmetic)."""
    def leg_ik_all(self, side: str, targets: _F64) -> Tuple[_F64, _Bool, _U8, _U8]:
        """Every leg branch: -> (q (N, 8, 6) [rad], within_limits (N, 8), count (N,), status (N,))."""
    def arm_ik(self, side: str, targets: _F64, q_ref: _F64, raise_errors: bool = False) -> Tuple[_F64, _U8]:
        """Arm IK: hand positions (N, 3) [m], q_ref (1, 3) or (N, 3) -> (q (N, 3) [rad], status (N,))."""
    def arm_ik_all(self, side: str, targets: _F64) -> Tuple[_F64, _Bool, _U8, _U8]:
        """Every arm branch: -> (q (N, 4, 3), within_limits (N, 4), count (N,), status (N,))."""
    def head_look_at(self, targets: _F64, q_ref: _F64, raise_errors: bool = False) -> Tuple[_F64, _U8]:
        """Look-at: points (N, 3) [m], q_ref (1, 2) or (N, 2) -> ((pan, tilt) (N, 2) [rad], status (N,))."""
    def head_look_at_all(self, targets: _F64) -> Tuple[_F64, _Bool, _U8, _U8]:
        """Every look-at branch: -> (q (N, 2, 2), within_limits (N, 2), count (N,), status (N,))."""

# ---------------------------------------------------------------------------------------------
# Simulation (crates/hsl-py/src/sim.rs).

_JointKey = Union[str, int]

class Joint:
    """A live handle on one joint of a :class:`Sim`: each attribute reads the simulation's current
    state when accessed (the handle keeps its Sim alive). Get one with ``sim.joint("l_knee")`` or
    ``sim.joint(14)``."""

    @property
    def name(self) -> str:
        """The joint's name, e.g. ``l_knee``."""
    @property
    def id(self) -> int:
        """The Darwin-OP / Dynamixel ID (1..20)."""
    @property
    def index(self) -> int:
        """Index into the Sim's joint arrays (ID - 1 for the built-in robot)."""
    @property
    def q(self) -> float:
        """Joint angle [rad] (exact, from the multibody)."""
    @property
    def qd(self) -> float:
        """Joint velocity [rad/s]."""
    @property
    def effort(self) -> float:
        """Joint torque the servo applied over the last step: motor torque after back-EMF, minus viscous and
        dry friction (while the joint sticks, the dry-friction reaction is left out) [N m]."""
    @property
    def goal(self) -> float:
        """Goal position [rad] (the goal-position register converted, so a multiple of one tick)."""
    @goal.setter
    def goal(self, value: float) -> None: ...
    @property
    def goal_ticks(self) -> int:
        """Goal position register [ticks], 0..4095, 2048 at q = 0."""
    @goal_ticks.setter
    def goal_ticks(self, value: int) -> None: ...
    @property
    def ticks(self) -> int:
        """Encoder reading: the present-position register [ticks]."""
    @property
    def encoder_q(self) -> float:
        """Encoder reading converted to an angle [rad] (quantised to 2 pi / 4096)."""
    @property
    def limits(self) -> Tuple[float, float]:
        """Lower and upper joint limit [rad]."""

class Servo:
    """A live handle on the Dynamixel servo of one joint (``sim.servo("l_knee")`` or ``sim.servo(14)``):
    its control-table registers by name (properties, register units) and by Protocol 1.0 address
    (:meth:`read`, :meth:`write`; the addresses of the MX 1.0 table, e.g. 28 = P gain). Writes are
    range-checked (``RegisterOutOfRangeError``; nothing changes) and read by the firmware at its next
    tick. Only the registers the servo model simulates are reachable; the whole control table is
    served on a virtual bus by ``hsl-sim serve``."""

    @property
    def name(self) -> str:
        """The joint's name."""
    @property
    def id(self) -> int:
        """The Dynamixel ID."""
    @property
    def model(self) -> str:
        """The servo model, ``"MX-28"``, ``"MX-64"`` or ``"MX-106"``."""
    @property
    def cw_angle_limit(self) -> int:
        """CW angle limit (address 6) [ticks, 0..=4095; factory 0]: goals below it are clamped to it.
        ``InvalidAngleLimitsError`` above the CCW limit or with both limits 0 (wheel mode)."""
    @cw_angle_limit.setter
    def cw_angle_limit(self, value: int) -> None: ...
    @property
    def ccw_angle_limit(self) -> int:
        """CCW angle limit (address 8) [ticks, 0..=4095; factory 4095]: goals above it are clamped to it."""
    @ccw_angle_limit.setter
    def ccw_angle_limit(self, value: int) -> None: ...
    @property
    def torque_enable(self) -> bool:
        """Torque enable (address 24); off: no drive, the joint swings with the gear train's friction."""
    @torque_enable.setter
    def torque_enable(self, on: bool) -> None: ...
    @property
    def d_gain(self) -> int:
        """D gain (address 26) [0..254]."""
    @d_gain.setter
    def d_gain(self, value: int) -> None: ...
    @property
    def i_gain(self) -> int:
        """I gain (address 27) [0..254]."""
    @i_gain.setter
    def i_gain(self, value: int) -> None: ...
    @property
    def p_gain(self) -> int:
        """P gain (address 28) [0..254; Kp = P/8 PWM per tick]."""
    @p_gain.setter
    def p_gain(self, value: int) -> None: ...
    @property
    def goal_position(self) -> int:
        """Goal position (address 30) [ticks, 0..4095; 2048 at q = 0]."""
    @goal_position.setter
    def goal_position(self, value: int) -> None: ...
    @property
    def moving_speed(self) -> int:
        """Moving speed (address 32) [0.114 rpm, 0..1023; 0 = no speed limit]."""
    @moving_speed.setter
    def moving_speed(self, value: int) -> None: ...
    @property
    def torque_limit(self) -> int:
        """Torque limit (address 34) [1/1023 of the full PWM, 0..1023]."""
    @torque_limit.setter
    def torque_limit(self, value: int) -> None: ...
    @property
    def present_position(self) -> int:
        """Present position (address 36, read-only) [ticks]."""
    @property
    def present_speed(self) -> int:
        """Present speed (address 38, read-only) [0.114 rpm; 0..1023 CCW, 1024..2047 CW]."""
    @property
    def present_load(self) -> int:
        """Present load (address 40, read-only) [~0.1 % of stall torque; 0..1023 CCW, 1024..2047 CW]."""
    @property
    def moving(self) -> bool:
        """Moving (address 46, read-only)."""
    def read(self, address: int) -> int:
        """The register at Protocol 1.0 ``address`` (its first byte). ``UnknownRegisterError`` for an
        address the servo model does not simulate."""
    def write(self, address: int, value: int) -> None:
        """Writes ``value`` to the register at ``address`` (``write(28, 128)``: P gain 128).
        ``RegisterOutOfRangeError``, ``ReadOnlyRegisterError`` or ``UnknownRegisterError`` otherwise
        (nothing changes)."""

class Bus:
    """``sim`` behind the virtual Dynamixel bus, served over a pseudo-terminal (``transport="pty"``: open
    ``path`` as the serial port; ``link`` an optional stable symlink) or TCP (``host``:``port``, 0 a free port).
    Protocol 1 (the Darwin-OP framework's: the 20 servos, the CM730 at ID 200, the FSR boards 111/112) or 2
    (the servos). Lockstep by default: ``steps_per_cycle`` steps per bus cycle, a cycle being a SYNC_WRITE
    (``cycle="sync_write"``) or ``cycle`` instruction packets; ``realtime=True`` steps on the wall clock. The
    servos power on limp (torque off), as the firmware does. A context manager: leaving it closes the
    transport. A recording attached to the Sim gets the traffic on ``/bus/packets``. Faults, seeded by
    ``fault_seed``: ``drop_status`` / ``corrupt_status`` probabilities per status packet; ``mute`` /
    ``overload``: {servo ID: when}, simulated seconds or ``"cN"`` (after N lockstep cycles); ``overload_clear``:
    {overloaded servo ID: when its overload condition goes away}, after which the robot code recovers it as on
    the robot (Protocol 1: write torque limit and torque enable again; 2: REBOOT)."""

    def __init__(
        self,
        sim: Sim,
        transport: str = "pty",
        host: str = "127.0.0.1",
        port: int = 0,
        link: Optional[_Path] = None,
        protocol: int = 1,
        realtime: bool = False,
        steps_per_cycle: int = 8,
        cycle: Union[str, int, None] = None,
        drop_status: float = 0.0,
        corrupt_status: float = 0.0,
        mute: Optional[Dict[int, Union[float, str]]] = None,
        overload: Optional[Dict[int, Union[float, str]]] = None,
        overload_clear: Optional[Dict[int, Union[float, str]]] = None,
        fault_seed: int = 0,
    ) -> None: ...
    def serve(self, seconds: Optional[float] = None, sim_seconds: Optional[float] = None) -> Dict[str, Any]:
        """Serves until ``stop()`` (another thread), ``seconds`` of wall time or ``sim_seconds`` of simulated
        time, GIL released; Ctrl-C stops it (KeyboardInterrupt). Returns the counts served (``sim_time``,
        ``steps``, ``instructions``, ``replies``, ``bytes_in``, ``bytes_out``, ``clients``, ``wall``,
        ``missed_deadlines``, ``max_lag``, ``max_reply_latency``, ``stopped``, and the faults injected:
        ``faults_dropped``, ``faults_corrupted``, ``faults_muted``, ``faults_overloads``,
        ``faults_overload_clears``)."""
    def stop(self) -> None:
        """Asks a running ``serve()`` to return."""
    def close(self) -> None:
        """Closes the transport (the link is removed); the Sim keeps its state."""
    def __enter__(self) -> "Bus": ...
    def __exit__(self, *args: object) -> bool: ...
    @property
    def address(self) -> str:
        """Where the bus listens: ``TCP 127.0.0.1:5000`` or the pseudo-terminal's path (and link)."""
    @property
    def port(self) -> Optional[int]:
        """The TCP port (None for a pseudo-terminal)."""
    @property
    def path(self) -> Optional[str]:
        """The pseudo-terminal's slave path (None for TCP)."""
    @property
    def sim(self) -> Sim:
        """The Sim behind the bus."""

class Recorder:
    """An MCAP recording in progress (ROS 2 profile, CDR): every later ``step`` is written to it.
    Use as a context manager, or call :meth:`close`."""

    @property
    def path(self) -> str:
        """The file being written."""
    def close(self) -> None:
        """Finishes the file (idempotent)."""
    def __enter__(self) -> "Recorder": ...
    def __exit__(
        self,
        exc_type: Optional[Type[BaseException]],
        exc: Optional[BaseException],
        tb: Optional[TracebackType],
    ) -> None: ...

class Sim:
    """One simulation of a robot: the rapier3d multibody, its Dynamixel servos and its sensors.

    ``Sim()`` is the built-in MRL-HSL robot; many Sims can live in one process (they share the
    immutable model) and step in parallel threads (``step`` releases the GIL). A Sim is not meant
    to be used from two threads at once: a second call while one steps raises ``RuntimeError``.

    Every array property returns a new array (a copy of the state at the time of the call).
    Per-joint arrays are in Dynamixel ID order (``joint_ids`` ascending: index = ID - 1 for the
    built-in robot, the order of :mod:`hsl.kin`), whatever the URDF's joint order.
    """

    def __init__(
        self,
        seed: int = 0,
        dt: Optional[float] = None,
        noise: bool = True,
        fixed_base: bool = False,
        field: bool = False,
        goals: bool = False,
        ball: Optional[Sequence[float]] = None,
        ball_size: int = 1,
        velocity_products: Literal["semi-implicit", "explicit"] = "semi-implicit",
    ) -> None:
        """The built-in robot; ``seed`` seeds the sensor noise; ``dt`` the timestep [s] (default
        the model's); ``noise=False`` gives exact sensor readings (no noise, no bias);
        ``fixed_base=True`` holds the chest fixed in the world (bench tests). ``field=True`` stands it on
        the centre mark of a RoboCup KidSize field of artificial turf (9 m x 6 m, facing +x; the world
        frame is the field's: origin at the centre mark), ``goals=True`` adds both goals (colliders),
        ``ball=(x, y)`` a FIFA ball of ``ball_size`` (1..=5; 1: r 0.07 m, 0.205 kg) resting there [m]
        (on the floor too). ``goals`` without ``field`` or a ball of another length is an
        ArgumentError, a ball off the ground an InvalidParameterError. ``velocity_products="explicit"``
        integrates the Coriolis, centrifugal and gyroscopic forces of the free motion explicitly, as
        MuJoCo's ``implicitfast`` does (about 14 % less CPU per step; a fast undamped swing then slowly
        gains energy), instead of semi-implicitly (the default); another string is an ArgumentError."""
    @staticmethod
    def from_urdf(
        path: _Path,
        config: Optional[_Path] = None,
        seed: int = 0,
        dt: Optional[float] = None,
        noise: bool = True,
        fixed_base: bool = False,
        field: bool = False,
        goals: bool = False,
        ball: Optional[Sequence[float]] = None,
        ball_size: int = 1,
        velocity_products: Literal["semi-implicit", "explicit"] = "semi-implicit",
    ) -> "Sim":
        """A robot from a URDF file and optionally its robot.toml configuration (documented
        defaults otherwise); the keywords as in :class:`Sim`. Raises FileNotFoundError (SimFileNotFoundError) for a missing file and
        a SimError subclass for an invalid one."""
    @property
    def fixed_base(self) -> bool:
        """Whether the chest is fixed to the world."""
    @property
    def velocity_products(self) -> Literal["semi-implicit", "explicit"]:
        """How the free motion integrates the velocity-product forces (the ``velocity_products=`` keyword)."""
    def servo(self, key: _JointKey) -> Servo:
        """The servo of the joint named ``key`` or with Dynamixel ID ``key`` (a live handle on its
        registers). ``UnknownJointError`` / ``UnknownJointIdError`` for an unknown key,
        ``UnknownServoError`` for a passive joint."""
    def torque_enable(self, on: bool = True) -> None:
        """Torque on or off on every servo (register 24)."""
    def state(self) -> bytes:
        """The full state as bytes; :meth:`set_state` with them continues bit for bit."""
    def set_state(self, state: bytes) -> None:
        """Restores :meth:`state` bytes of a Sim of the same model (``StateMismatchError`` otherwise,
        nothing changes). ``copy.copy``, ``copy.deepcopy`` and ``pickle`` of a Sim work the same way
        (pickling rebuilds the model from the built-in robot or the URDF/configuration paths and the
        options); no recording is carried over."""
    def __copy__(self) -> "Sim": ...
    def __deepcopy__(self, memo: Any) -> "Sim": ...
    def set_joint_positions(self, q: npt.ArrayLike) -> None:
        """Sets the (n,) joint angles [rad] in ID order (a teleport; velocities unchanged).
        ``WrongLengthError`` / ``SimNonFiniteError`` otherwise; nothing changes on an error."""
    def set_joint_velocities(self, qd: npt.ArrayLike) -> None:
        """Sets the (n,) joint velocities [rad/s] in ID order; errors as :meth:`set_joint_positions`."""
    @property
    def base_pose(self) -> _F64:
        """(7,) chest pose in the world: x, y, z [m], quaternion x, y, z, w (copy)."""
    def set_base_pose(self, position: npt.ArrayLike, quaternion: Optional[npt.ArrayLike] = None) -> None:
        """Teleports the chest to ``position`` (3,) [m] with ``quaternion`` (x, y, z, w; default
        unchanged); joint angles and velocities unchanged."""
    @property
    def base_twist(self) -> _F64:
        """(6,) chest twist, world frame: linear velocity of its origin [m/s], angular velocity
        [rad/s] (copy; zero on a fixed base)."""
    def set_base_twist(self, linear: npt.ArrayLike, angular: npt.ArrayLike = ...) -> None:
        """Sets the chest's twist, world frame (``FixedBaseError`` on a fixed base)."""
    def apply_wrench(
        self,
        body: Union[str, int],
        force: npt.ArrayLike,
        torque: npt.ArrayLike = ...,
        point: Optional[npt.ArrayLike] = None,
        frame: str = "world",
        duration: Optional[float] = None,
        steps: Optional[int] = None,
    ) -> int:
        """Applies ``force`` [N] and ``torque`` [N m] to ``body`` (a link name or body index) for
        ``duration`` [s] (rounded up to whole steps) or ``steps`` steps from the next step on (the
        next step only if neither is given). ``point``: where the force acts in the link frame [m]
        (default the body's COM); ``frame``: "world" or "body" axes. Returns the wrench's id.
        ``UnknownBodyError``, ``SimNonFiniteError``, ``WrongLengthError``, ``InvalidParameterError``,
        ``FixedBaseError`` (the fixed chest)."""
    def apply_impulse(
        self,
        body: Union[str, int],
        impulse: npt.ArrayLike,
        angular_impulse: npt.ArrayLike = ...,
        point: Optional[npt.ArrayLike] = None,
        frame: str = "world",
    ) -> int:
        """Applies an impulse [N s] and angular impulse [N m s] over the first physics substep of the
        next step (the momentum changes by it); returns the id."""
    def remove_wrench(self, id: int) -> bool:
        """Removes a wrench; False if it is not acting."""
    def clear_wrenches(self) -> None:
        """Removes every wrench."""
    @property
    def active_wrenches(self) -> List[int]:
        """Ids of the wrenches acting on the next step or later."""
    @property
    def com(self) -> _F64:
        """(3,) whole-robot centre of mass in the world [m] (copy)."""
    @property
    def com_velocity(self) -> _F64:
        """(3,) velocity of the centre of mass [m/s] (copy)."""
    @property
    def kinetic_energy(self) -> float:
        """Kinetic energy of the moving bodies [J]."""
    @property
    def potential_energy(self) -> float:
        """Gravitational potential energy of the moving bodies relative to z = 0 [J]."""
    def foot_contact(self, side: str) -> Dict[str, _F64]:
        """The last step's floor contact of the foot on ``side`` ("left" or "right"), sole frame:
        ``force`` (3,) [N], ``torque`` (3,) about the sole origin [N m], ``cop`` (2,) [m] (NaN without
        load), ``points`` (k, 3) [m], ``point_forces`` (k, 3) [N]. ``UnknownFootError`` otherwise."""
    def step(self, n: int = 1) -> None:
        """Advances ``n`` steps of ``dt`` (GIL released). Raises DivergedError on divergence, ArgumentError
        for ``n`` < 0. Ctrl-C interrupts a long call (KeyboardInterrupt; the steps done are kept)."""
    def reset(self, seed: Optional[int] = None) -> None:
        """Back to the initial state; ``seed`` None keeps the current seed."""
    def joint(self, key: _JointKey) -> Joint:
        """The joint named ``key`` or with Dynamixel ID ``key``."""
    def set_goal(self, key: _JointKey, value: float, unit: str = "rad") -> None:
        """Sets one joint's goal position, ``unit`` "rad" [rad] or "ticks" [0..4095], clamped to the servo's
        CW/CCW angle limits (at power-on the joint's range) as the firmware clamps it. GoalNotFiniteError
        for NaN, GoalAngleOutOfRangeError / RegisterOutOfRangeError outside the servo's 0..4095 ticks."""
    def set_goals(self, values: npt.ArrayLike, unit: str = "rad") -> None:
        """Sets every joint's goal position from an (n,) array in ID order, each as ``set_goal`` does.
        Atomic: one bad entry raises and changes no goal."""
    def frame_pose(self, name: str) -> _F64:
        """``world_from_frame`` (4, 4) [m] of a URDF link or fixed frame (``chest``, ``r_sole``,
        ``imu``, ...) (a copy). Raises KeyError for an unknown name."""
    @property
    def body_names(self) -> List[str]:
        """Names of the rigid bodies (rows of ``body_poses()``), model order; each is also a TF frame."""
    def body_poses(self) -> _F64:
        """(N, 7) ``world_from_body`` of every body: x, y, z [m], quaternion x, y, z, w (a copy)."""
    def scene(self) -> List[Dict[str, Any]]:
        """What a renderer draws, the entities a recording's ``/scene`` holds: dicts ``{"id", "frame_id",
        "primitives"}``; a primitive has ``kind`` ("mesh", "box", "sphere", "cylinder"), ``position``,
        ``quaternion`` (x, y, z, w), ``color`` (RGBA) and its geometry (``vertices``/``faces``, ``size``,
        ``radius``, ``length``) (copies). The built-in robot is drawn with its CAD meshes."""
    def view(self, **kwargs: Any) -> Any:
        """Opens the live browser view, ``hsl.view.Viewer(self, **kwargs)`` (needs ``pip install hsl[view]``)."""
    def record(self, path: _Path, every: int = 1, overwrite: bool = False) -> Recorder:
        """Starts recording every ``every``-th step to an MCAP file at ``path`` (ROS 2 profile: /clock,
        the true /joint_states and /tf, /joint_commands, /servo/command, /encoders, /servo/present, /imu
        (REP-145), /imu/raw, /imu/truth, per foot the wrench, FSR counts and forces, centre of pressure,
        /scene;
        see the hsl-sim ``record`` module docs); returns the :class:`Recorder`. Stamps are the simulation
        time (play back with /clock and use_sim_time). An existing file raises RecordExistsError (a
        FileExistsError) unless ``overwrite``; an unwritable path raises RecordCreateError (an OSError)."""
    @property
    def dt(self) -> float:
        """Timestep [s]."""
    @property
    def time(self) -> float:
        """Simulated time since the last reset [s]."""
    @property
    def step_count(self) -> int:
        """Steps since the last reset."""
    @property
    def seed(self) -> int:
        """Seed of the last reset."""
    @property
    def num_joints(self) -> int:
        """Number of actuated joints n."""
    @property
    def joint_names(self) -> List[str]:
        """Joint names in ID order (Darwin-OP ID order for the built-in robot)."""
    @property
    def joint_ids(self) -> List[int]:
        """Dynamixel IDs in ID order."""
    @property
    def joint_limits(self) -> _F64:
        """(n, 2) lower and upper joint limits [rad]."""
    @property
    def stall_torque(self) -> _F64:
        """(n,) stall torque of each joint's servo at the supply voltage [N m]."""
    @property
    def total_mass(self) -> float:
        """Mass of the robot [kg]."""
    @property
    def q(self) -> _F64:
        """(n,) joint angles [rad] (copy)."""
    @property
    def qd(self) -> _F64:
        """(n,) joint velocities [rad/s] (copy)."""
    @property
    def effort(self) -> _F64:
        """(n,) joint torques the servos applied over the last step (after back-EMF and friction) [N m]
        (copy)."""
    @property
    def goal(self) -> _F64:
        """(n,) goal positions [rad] (copy)."""
    @property
    def goal_ticks(self) -> npt.NDArray[np.int32]:
        """(n,) goal position registers [ticks] (copy)."""
    @property
    def encoder_ticks(self) -> npt.NDArray[np.int32]:
        """(n,) encoder readings, present-position registers [ticks] (copy)."""
    @property
    def encoder_q(self) -> _F64:
        """(n,) encoder readings as angles [rad] (copy)."""
    @property
    def has_ball(self) -> bool:
        """Whether the scene has a ball; without one the ``ball_*`` properties and ``set_ball`` raise
        NoBallError."""
    @property
    def field(self) -> bool:
        """Whether the robot stands on the RoboCup field (``Sim(field=True)``) rather than the flat floor."""
    @property
    def ball_position(self) -> _F64:
        """(3,) the ball's centre, world (= field) frame [m] (copy). NoBallError without a ball."""
    @property
    def ball_velocity(self) -> _F64:
        """(3,) the ball's velocity, world frame [m/s] (copy). NoBallError without a ball."""
    @property
    def ball_angular_velocity(self) -> _F64:
        """(3,) the ball's angular velocity, world frame [rad/s] (copy). NoBallError without a ball."""
    @property
    def ball_quaternion(self) -> _F64:
        """(4,) the ball's orientation, quaternion x, y, z, w (copy). NoBallError without a ball."""
    def set_ball(
        self,
        position: Sequence[float],
        velocity: Sequence[float] = (0.0, 0.0, 0.0),
        angular_velocity: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Puts the ball at ``position`` [m], (x, y) resting on the ground or (x, y, z), with ``velocity``
        [m/s] and ``angular_velocity`` [rad/s], world frame. NoBallError without a ball, WrongLengthError,
        SimNonFiniteError, InvalidParameterError (below the ground, too fast); nothing changes on an error."""
    @property
    def has_imu(self) -> bool:
        """Whether the robot has an IMU (a CM730 frame in its configuration); without one the noisy and raw
        ``imu_*`` readings raise MissingSensorError."""
    @property
    def imu_accel(self) -> _F64:
        """(3,) accelerometer, specific force in the imu frame [m/s^2]; +9.81 on z at rest (copy).
        MissingSensorError without an IMU."""
    @property
    def imu_gyro(self) -> _F64:
        """(3,) gyro, angular velocity in the imu frame [rad/s] (copy)."""
    @property
    def imu_accel_true(self) -> _F64:
        """(3,) true specific force at the IMU, without noise [m/s^2] (copy)."""
    @property
    def imu_gyro_true(self) -> _F64:
        """(3,) true angular velocity of the IMU, without noise [rad/s] (copy)."""
    @property
    def imu_accel_raw(self) -> npt.NDArray[np.int32]:
        """(3,) CM730 accelerometer counts (10 bit, 512 = 0) (copy)."""
    @property
    def imu_gyro_raw(self) -> npt.NDArray[np.int32]:
        """(3,) CM730 gyro counts (10 bit, 512 = 0) (copy)."""
    @property
    def foot_names(self) -> List[str]:
        """Names of the feet: the rows of ``fsr``, ``fsr_raw``, ``cop``, ``foot_forces``."""
    @property
    def fsr(self) -> _F64:
        """(2, 4) FSR forces [N]: a row per foot; columns fsr1..fsr4 (back-right, back-left,
        front-left, front-right) (copy)."""
    @property
    def fsr_raw(self) -> npt.NDArray[np.int32]:
        """(2, 4) raw FSR counts [1 count = 1 mN] (copy)."""
    @property
    def cop(self) -> _F64:
        """(2, 2) centre of pressure of each foot in its sole frame [m]; NaN without load (copy)."""
    @property
    def foot_forces(self) -> _F64:
        """(2, 3) total contact force on each foot in its sole frame [N] (copy)."""
    @property
    def base_position(self) -> _F64:
        """(3,) chest origin in the world [m] (copy)."""
    @property
    def base_quaternion(self) -> _F64:
        """(4,) chest orientation in the world, (x, y, z, w) (copy)."""

# ---------------------------------------------------------------------------------------------
# Walking engines (crates/hsl-py/src/motion.rs), re-exported by hsl.motion.

class WalkParams:
    """A walking engine's parameters [SI] by the names of its files, as attributes: the Darwin-OP
    ``config.ini`` / OP3 ``param.yaml`` keys for ``"darwin"``, the ``zmp.toml`` keys (tables dotted, read
    them with ``getattr(p, "preview.horizon")``) for ``"zmp"``. Setting one validates the whole set;
    on an error (``InvalidWalkParamError``, ``UnknownParamError``) nothing changes."""

    # Darwin-OP / OP3 walking module (config.ini converted to SI)
    x_offset: float  # feet forward of the hips [m]
    y_offset: float  # extra distance between the feet [m]
    z_offset: float  # crouch depth [m]
    roll_offset: float  # [rad]
    pitch_offset: float  # [rad]
    yaw_offset: float  # [rad]
    hip_pitch_offset: float  # trunk lean [rad]
    period_time: float  # one gait period, two steps [s]
    dsp_ratio: float  # double-support fraction [1]
    step_forward_back_ratio: float  # [1]
    foot_height: float  # swing foot lift [m]
    swing_right_left: float  # sideways body sway [m]
    swing_top_down: float  # vertical body sway [m]
    pelvis_offset: float  # [rad]
    arm_swing_gain: float  # shoulder pitch per step amplitude [rad/m]
    balance_knee_gain: float  # knee per chest pitch rate [s]
    balance_ankle_pitch_gain: float  # [s]
    balance_hip_roll_gain: float  # [s]
    balance_ankle_roll_gain: float  # [s]
    p_gain: int  # leg servos' P gain register the framework writes [0..254]
    i_gain: int
    d_gain: int
    # hsl's extensions of the Darwin gait (the [hsl Walking] section of a config.ini; off in the built-in
    # parameters, on in assets/robots/mrl_hsl/walking/hsl_extensions.ini). swing_lift_off is also a ZMP key.
    compliance_gain: float  # leg goals offset by gain x quasi-static load torque / stiffness (0: off) [1]
    compliance_hip_yaw: float  # servo stiffness [N m/rad]
    compliance_hip_roll: float  # [N m/rad]
    compliance_hip_pitch: float  # [N m/rad]
    compliance_knee: float  # [N m/rad]
    compliance_ankle_pitch: float  # [N m/rad]
    compliance_ankle_roll: float  # [N m/rad]
    # ZMP preview walk (zmp.toml, top level; preview.*, balance.* and compliance.* through getattr/setattr)
    step_period: float  # [s]
    com_height: float  # [m]
    foot_separation: float  # [m]
    swing_flat: float  # [1]
    swing_peak: float  # when the swing foot's lift peaks, fraction of the single support [1]
    swing_lift_off: float  # 0: the foot rises from rest (sin²), 1: at speed (a quarter sine), 2: twice as fast [1]
    swing_land_lead: float  # share of the single support by which a flat step's descent ends early [1]
    swing_toe_up: float  # toe-up pitch of the swing sole at the top of the lift [rad]
    torso_pitch: float  # [rad]
    zmp_x: float  # [m]
    zmp_y: float  # [m]
    shift_time: float  # [s]
    start_delay: float  # [s]
    zmp_lead: float  # ZMP reference on the next foot this long before the double support ends [s]
    com_lead: float  # the chest places the COM sideways where the cart will be this long from now [s]
    max_step_forward: float  # [m]
    max_step_backward: float  # [m]
    max_step_side: float  # [m]
    max_step_turn: float  # [rad]

    def __init__(self, gait: str = "darwin") -> None:
        """The built-in MRL-HSL parameters of ``gait`` (``"darwin"``, ``"zmp"``)."""
    @staticmethod
    def from_file(path: _Path, unknown_keys: str = "reject") -> WalkParams:
        """A ``config.ini`` (keys it lacks keep the built-in values) or ``param.yaml`` (Darwin), a
        ``zmp.toml`` (ZMP), by extension. ``unknown_keys="ignore"`` skips unknown keys as ROBOTIS does."""
    @staticmethod
    def darwin_op() -> WalkParams:
        """The ROBOTIS Darwin-OP framework's own defaults, converted to SI."""
    @property
    def gait(self) -> str: ...
    def names(self) -> List[str]:
        """The parameter names, in file order."""
    def units(self) -> List[Tuple[str, str]]:
        """(name, SI unit) pairs; ``""`` for ratios and registers."""
    def to_dict(self) -> Dict[str, Union[float, int]]: ...
    def copy(self) -> WalkParams: ...
    def __getattr__(self, name: str) -> Union[float, int]: ...
    def __setattr__(self, name: str, value: float) -> None: ...

class WalkOutput:
    """One control tick: the goals and the plan. Frames: chest, and the odometry frame (the ground where
    the walk started, z up). Per-foot arrays: [0] right, [1] left. Every array is a copy."""

    @property
    def goals(self) -> _F64:
        """(20,) joint goals [rad], ID order."""
    @property
    def joint_offsets(self) -> _F64:
        """(20,) pelvis offset and gyro balance terms included in ``goals`` [rad]."""
    @property
    def time(self) -> float: ...
    @property
    def phase(self) -> float:
        """Gait phase in [0, 1)."""
    @property
    def support(self) -> str:
        """``"double"``, ``"left"`` or ``"right"``."""
    @property
    def walking(self) -> bool: ...
    @property
    def command(self) -> Tuple[float, float, float]:
        """The command in effect after the engine's limits (vx [m/s], vy [m/s], yaw_rate [rad/s])."""
    @property
    def chest_from_sole(self) -> _F64:
        """(2, 4, 4) planned soles in the chest frame."""
    @property
    def odom_from_sole(self) -> _F64:
        """(2, 4, 4) planned soles in the odometry frame."""
    @property
    def odom_from_chest(self) -> _F64:
        """(4, 4) planned chest in the odometry frame."""
    @property
    def com(self) -> _F64:
        """(3,) planned centre of mass, odometry frame [m]."""
    @property
    def zmp(self) -> _F64:
        """(3,) planned ZMP, odometry frame [m]."""
    @property
    def zmp_ref(self) -> _F64:
        """(3,) reference ZMP (ZMP walk) [m]."""
    @property
    def legs(self) -> Tuple[str, str]:
        """How each leg's IK served its foot (right, left): ``"reached"`` or what was clamped."""
    @property
    def steps(self) -> int:
        """Footsteps completed."""

class Walker:
    """A walking engine with its state; ticks on its own or steps a Sim."""

    def __init__(
        self,
        gait: Optional[str] = None,
        params: Union[None, WalkParams, _Path] = None,
        *,
        balance: bool = True,
        leg_p_gain: int = 32,
        settle: float = 3.0,
    ) -> None: ...
    @property
    def gait(self) -> str: ...
    @property
    def params(self) -> WalkParams:
        """A copy of the engine's parameters."""
    @property
    def control_period(self) -> float:
        """[s], 0.008."""
    @property
    def balance(self) -> bool: ...
    @property
    def ready_pose(self) -> _F64:
        """(20,) walk-ready pose [rad]."""
    def command(self, vx: float, vy: float = 0.0, yaw_rate: float = 0.0) -> None:
        """The velocity command [m/s, m/s, rad/s]; walks after ``start()``."""
    def start(self) -> None: ...
    def stop(self) -> None: ...
    @property
    def commanded(self) -> Tuple[bool, float, float, float]:
        """(walk, vx, vy, yaw_rate) as given."""
    def follow(self, path: _Path) -> None:
        """Follow a timed command file in ``step`` (``t vx vy yaw_rate`` / ``t stop`` lines)."""
    def reset(self, q: Optional[npt.ArrayLike] = None) -> None:
        """A fresh state (blending from ``q`` [rad] if given); detaches from the Sim."""
    def tick(self, gyro_raw: Optional[Sequence[int]] = None, dt: Optional[float] = None) -> WalkOutput:
        """One control tick without a simulator (raw CM730 gyro counts in)."""
    def step(self, sim: Sim, n: int = 1) -> None:
        """``n`` physics steps of ``sim`` driven by the engine (attaches on the first call)."""
    @property
    def sim(self) -> Optional[Sim]: ...
    @property
    def output(self) -> WalkOutput: ...
    def summary(self) -> Optional[Dict[str, Any]]:
        """The walk so far on the attached Sim (``hsl-sim walk``'s summary), None before ``step``."""

def _builtin_urdf() -> str:
    """The built-in robot's URDF text (what hsl.render draws)."""

def _builtin_robot_toml() -> str:
    """The built-in robot's robot.toml text (hsl/Walk-v0 randomizes its floor friction)."""

def _sim_from_pickle(
    urdf: Optional[_Path],
    config: Optional[_Path],
    dt: Optional[float],
    noise: bool,
    fixed_base: bool,
    state: bytes,
) -> Sim:
    """Unpickles a :class:`Sim` (its ``__reduce__``)."""

_I32 = npt.NDArray[np.int32]
_U64 = npt.NDArray[np.uint64]

class VecSim:
    """``n`` independent simulations of the built-in robot in one process (``hsl_sim::SimBatch``),
    stepped across OS threads with the GIL released. All envs share one immutable model, or (built by
    :meth:`from_sims` / :meth:`set_sim`) each has its own model of one layout: e.g. randomized masses.

    Env ``i`` is seeded ``seed + i``; its trajectory depends only on its seed and its inputs, never on
    ``threads`` or on the other envs: env ``i`` equals a ``Sim(seed=seed + i)`` given the same goals,
    bit for bit. Every array is (n, ...) with the joints in Dynamixel ID order (as ``Sim``'s) and is a
    new array (a copy). Inputs of another real dtype are converted to float64; a wrong shape or a
    non-numeric dtype, a bad index or seed is an :class:`ArgumentError` naming the argument. An error
    of one env (a NaN goal, a divergence) raises that error's own class with the env's index in the
    message and as the exception's ``env`` attribute.
    """

    def __init__(
        self,
        n: int,
        seed: int = 0,
        threads: Optional[int] = None,
        dt: Optional[float] = None,
        noise: bool = True,
        fixed_base: bool = False,
        field: bool = False,
        goals: bool = False,
        ball: Optional[Sequence[float]] = None,
        ball_size: int = 1,
        velocity_products: Literal["semi-implicit", "explicit"] = "semi-implicit",
    ) -> None:
        """``n`` >= 1 envs; ``threads`` OS threads for ``step`` (default: every core); ``dt``,
        ``noise``, ``fixed_base``, the scene (``field``, ``goals``, ``ball``, ``ball_size``) and
        ``velocity_products`` as in :class:`Sim`."""
    @staticmethod
    def from_sims(sims: Sequence[Sim], threads: Optional[int] = None) -> "VecSim":
        """A VecSim of copies of ``sims`` (full states): env ``i`` continues ``sims[i]`` bit for bit. Their
        models may differ (randomized masses, friction: ``Sim.from_urdf`` of other files) but not in their
        joints, feet, IMU, ball or time step (:class:`StateMismatchError` naming the env and the difference)."""
    def set_sim(self, i: int, sim: Sim) -> None:
        """Replaces env ``i`` by a copy of ``sim`` (state, seed, model of the same layout as in
        :meth:`from_sims`); nothing changes on an error."""
    @property
    def has_ball(self) -> bool:
        """Whether the envs have a ball."""
    def ball_position(self) -> _F64:
        """(n, 3) the balls' centres [m], world (= field) frame (:class:`NoBallError` without a ball)."""
    def ball_velocity(self) -> _F64:
        """(n, 3) the balls' velocities [m/s] (:class:`NoBallError` without a ball)."""
    def set_ball(
        self,
        i: int,
        position: Sequence[float],
        velocity: Sequence[float] = ...,
        angular_velocity: Sequence[float] = ...,
    ) -> None:
        """Puts env ``i``'s ball at ``position`` (x, y) on the ground or (x, y, z) [m], with ``velocity``
        [m/s] and ``angular_velocity`` [rad/s] (as :meth:`Sim.set_ball`); nothing changes on an error."""
    def __len__(self) -> int: ...
    @property
    def num_envs(self) -> int:
        """Number of envs."""
    @property
    def num_joints(self) -> int:
        """Joints per env (the columns of the per-joint arrays)."""
    @property
    def dt(self) -> float:
        """Timestep [s]."""
    @property
    def threads(self) -> int:
        """OS threads of ``step`` (>= 1; the results do not depend on it)."""
    @threads.setter
    def threads(self, value: int) -> None: ...
    @property
    def seeds(self) -> _U64:
        """(n,) the seed of each env's last reset (copy)."""
    @property
    def joint_names(self) -> List[str]:
        """Joint names in ID order."""
    @property
    def joint_ids(self) -> List[int]:
        """Dynamixel IDs, ascending."""
    @property
    def foot_names(self) -> List[str]:
        """Feet, the second axis of :meth:`fsr`."""
    def step(self, n: Union[int, Sequence[int], npt.ArrayLike] = 1) -> None:
        """Every env ``n`` steps of ``dt`` (or an (n_envs,) count per env), GIL released,
        interruptible (Ctrl-C) about every 10 ms; an error of one env after the others finished."""
    def set_goals(self, values: npt.ArrayLike, unit: str = "rad") -> None:
        """Every env's goals from an (n, num_joints) array, ID order, ``unit`` "rad" or "ticks";
        atomic over all envs."""
    def reset(
        self,
        indices: Union[None, int, Sequence[int], npt.ArrayLike] = None,
        seeds: Union[None, int, Sequence[int], npt.ArrayLike] = None,
    ) -> None:
        """Resets the envs ``indices`` (default all): ``seeds`` None keeps each env's seed, an int
        ``s`` gives env ``i`` the seed ``s + i``, a sequence one seed per index."""
    def joint_positions(self) -> _F64:
        """(n, num_joints) joint angles [rad]."""
    def joint_velocities(self) -> _F64:
        """(n, num_joints) joint velocities [rad/s]."""
    def efforts(self) -> _F64:
        """(n, num_joints) joint torques the servos applied over the last step [N m]."""
    def encoder_ticks(self) -> _I32:
        """(n, num_joints) present-position registers [ticks]."""
    def encoder_q(self) -> _F64:
        """(n, num_joints) what the encoders read [rad] (``Sim.encoder_q``)."""
    def imu_raw(self) -> _I32:
        """(n, 6) CM730 counts (10 bit, 512 = 0): accelerometer then gyro (``Sim.imu_accel_raw``,
        ``Sim.imu_gyro_raw``)."""
    def imu(self) -> _F64:
        """(n, 6) CM730 specific force [m/s^2] then angular velocity [rad/s], imu frame, with noise."""
    def fsr(self) -> _F64:
        """(n, feet, 4) FSR forces [N]."""
    def base_pose(self) -> _F64:
        """(n, 7) chest pose: x, y, z [m], quaternion x, y, z, w."""
    def times(self) -> _F64:
        """(n,) simulated time of each env since its reset [s]."""
    def sim(self, i: int) -> Sim:
        """A copy of env ``i`` as a :class:`Sim` (full state; picklable)."""
    def state(self, i: int) -> bytes:
        """The full state of env ``i`` (``Sim.state()`` bytes)."""
    def set_state(self, i: int, state: bytes) -> None:
        """Restores env ``i`` from ``Sim.state()`` bytes of the same model."""

def _vecsim_from_pickle(sims: List[Sim], threads: int) -> VecSim:
    """Unpickles a :class:`VecSim` (its ``__reduce__``)."""
