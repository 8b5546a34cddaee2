//! The Python exceptions of hsl, and the one place that maps every core error to its class.
//!
//! ```text
//! HslError(Exception)
//! ├── KinError                      every hsl_kin::KinError variant has its own subclass
//! │   ├── KinIOError(OSError)       └── KinFileNotFoundError(FileNotFoundError)
//! │   ├── KinTomlError(ValueError), KinInvalidError(ValueError), UnsupportedChainError
//! │   ├── NonFiniteError(ValueError), NotRigidError(ValueError), BadLengthError(ValueError)
//! │   └── UnreachableError, SingularError, OutsideLimitsError
//! └── SimError                      every hsl_sim::SimError variant has its own subclass
//!     ├── SimIOError(OSError)       └── SimFileNotFoundError(FileNotFoundError)
//!     ├── MalformedUrdfError, MissingLinkError, NotATreeError, InvalidMassError, ... (loader)
//!     ├── UnknownJointError(LookupError), UnknownJointIdError(LookupError), DivergedError(ArithmeticError)
//!     ├── ConfigError               one subclass per hsl_sim::ConfigError variant
//!     │   └── ConfigIOError(OSError) └── ConfigFileNotFoundError(FileNotFoundError), ConfigParseError, ...
//!     ├── ServoError                RegisterOutOfRangeError, GoalAngleOutOfRangeError, ...
//!     ├── SensorRawError            UnknownFootError, BadRectangleError, SensorNonFiniteError
//!     ├── RecordError               RecordCreateError(OSError), RecordExistsError(FileExistsError), ...
//!     └── WalkError                 every hsl_sim::walk::WalkError variant (its Motion, Servo and Sim
//!         │                         variants map to the class of the error they carry)
//!         └── WalkIOError(OSError) └── WalkFileNotFoundError, CommandLineError, ControlPeriodError, ...
//! └── MotionError                   every hsl_motion::MotionError variant (its Kin variant: the KinError class)
//!     ├── MotionIOError(OSError)    └── MotionFileNotFoundError(FileNotFoundError)
//!     ├── ParamSyntaxError, InvalidWalkParamError, UnknownParamKeyError, ... (ValueError: parameter files)
//!     ├── UnknownParamError(AttributeError)   a parameter name set or read in code
//!     └── WalkIkError, MotionNonFiniteError, BadTimeStepError, SensorRangeError, ...  (a control tick)
//! ```
//!
//! Each core enum is `#[non_exhaustive]`, so each `match` below names every variant it knows and has one
//! wildcard arm that maps a variant added later to the enum's own base class (`KinError`, `SimError`,
//! `ConfigError`, ...). `tests/python/test_errors.py` checks that no known variant reaches a base class.
//!
//! The classes are made with `type(name, bases, namespace)` at module initialisation, because several
//! derive from two bases (e.g. `KinFileNotFoundError(KinIOError, FileNotFoundError)`), which pyo3's
//! `create_exception!` cannot express.

use std::path::PathBuf;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// A builtin exception class used as a second base.
#[derive(Clone, Copy)]
enum Builtin {
    None,
    OsError,
    FileNotFound,
    FileExists,
    Value,
    Lookup,
    Index,
    Arithmetic,
    Attribute,
    Runtime,
}

macro_rules! exceptions {
    ($($variant:ident = $name:literal : $parent:ident, $builtin:ident, $doc:literal;)*) => {
        /// One Python exception class of hsl.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[allow(clippy::enum_variant_names)]
        pub enum Exc { $($variant,)* }

        /// (class name, parent class, builtin second base, docstring), indexed by `Exc as usize`.
        const SPECS: &[(&str, Option<Exc>, Builtin, &str)] = &[
            $(($name, exceptions!(@parent $parent), Builtin::$builtin, $doc),)*
        ];
    };
    (@parent Root) => { None };
    (@parent $p:ident) => { Some(Exc::$p) };
}

// Parents come before their children: the classes are created in this order.
exceptions! {
    Hsl = "HslError": Root, None, "Base class of every error raised by hsl.";
    Argument = "ArgumentError": Hsl, Value, "An argument of the wrong kind, shape or value that no more specific class covers: an unknown option string, a wrong array shape, conflicting options.";
    Kin = "KinError": Hsl, None, "An error of the kinematics (hsl-kin).";
    KinIo = "KinIOError": Kin, OsError, "A kinematics file could not be read.";
    KinFileNotFound = "KinFileNotFoundError": KinIo, FileNotFound, "A kinematics file does not exist.";
    KinToml = "KinTomlError": Kin, Value, "A kinematics file is not valid TOML or lacks expected fields.";
    KinInvalid = "KinInvalidError": Kin, Value, "A kinematics value is well-formed but physically or structurally wrong.";
    UnsupportedChain = "UnsupportedChainError": Kin, None, "A chain is missing or does not have the structure the closed-form solver assumes.";
    NonFinite = "NonFiniteError": Kin, Value, "An input is NaN or infinite.";
    NotRigid = "NotRigidError": Kin, Value, "A target pose is not a rigid transform (rotation not orthonormal, det != +1, or bottom row != [0 0 0 1]).";
    Unreachable = "UnreachableError": Kin, None, "The target lies outside the workspace of the chain.";
    Singular = "SingularError": Kin, None, "The target is at a singularity where the closed form has no unique answer.";
    OutsideLimits = "OutsideLimitsError": Kin, None, "IK solutions exist but none is within the joint limits.";
    BadLength = "BadLengthError": Kin, Value, "An array passed to the kinematics has the wrong length.";
    Sim = "SimError": Hsl, None, "An error of the simulator (hsl-sim).";
    SimIo = "SimIOError": Sim, OsError, "A robot file could not be read.";
    SimFileNotFound = "SimFileNotFoundError": SimIo, FileNotFound, "A robot file (URDF, configuration, mesh) does not exist.";
    MalformedUrdf = "MalformedUrdfError": Sim, Value, "The URDF is not well-formed XML or does not match the URDF schema.";
    UnknownJointType = "UnknownJointTypeError": Sim, Value, "A URDF joint type that URDF does not define.";
    UnsupportedJointType = "UnsupportedJointTypeError": Sim, Value, "A URDF joint type the simulator does not support (floating, planar).";
    MissingLink = "MissingLinkError": Sim, Value, "A URDF joint names a link that does not exist.";
    NotATree = "NotATreeError": Sim, Value, "The URDF joints do not form a tree (a cycle, two parents, several roots).";
    InvalidMass = "InvalidMassError": Sim, Value, "A link mass that is zero (on a moving body) or negative.";
    InvalidInertia = "InvalidInertiaError": Sim, Value, "An inertia tensor that is not positive definite or breaks the triangle inequality.";
    Mesh = "MeshError": Sim, None, "A mesh that cannot be found or parsed.";
    InvalidValue = "InvalidValueError": Sim, Value, "A number in the URDF or configuration that is not finite or out of range.";
    ConfigMismatch = "ConfigMismatchError": Sim, Value, "A configuration entry that disagrees with the URDF.";
    InvalidParameter = "InvalidParameterError": Sim, Value, "A simulation parameter out of range (timestep, rate).";
    UnknownJoint = "UnknownJointError": Sim, Lookup, "A joint name that the model does not have.";
    UnknownJointId = "UnknownJointIdError": Sim, Lookup, "A Dynamixel ID that no joint of the model has.";
    Diverged = "DivergedError": Sim, Arithmetic, "The simulation diverged (NaN or an exploding velocity); reset it.";
    Config = "ConfigError": Sim, None, "The robot configuration (robot.toml) is invalid.";
    ConfigIo = "ConfigIOError": Config, OsError, "A robot configuration file could not be read.";
    ConfigFileNotFound = "ConfigFileNotFoundError": ConfigIo, FileNotFound, "A robot configuration file does not exist.";
    ConfigParse = "ConfigParseError": Config, Value, "The configuration is not valid TOML or does not match the expected layout.";
    ConfigInvalidValue = "ConfigInvalidValueError": Config, Value, "A configuration number is NaN, infinite or outside its range.";
    UnknownServoModel = "UnknownServoModelError": Config, Value, "A joint names a servo model the configuration does not define.";
    DuplicateJointId = "DuplicateJointIdError": Config, Value, "Two joints share a Dynamixel ID.";
    DuplicateJointName = "DuplicateJointNameError": Config, Value, "Two joints share a name.";
    JointIdOutOfRange = "JointIdOutOfRangeError": Config, Value, "A Dynamixel ID outside 1..=253.";
    InvalidSign = "InvalidSignError": Config, Value, "A joint direction that is not +1 or -1.";
    ZeroOffsetOutOfRange = "ZeroOffsetOutOfRangeError": Config, Value, "A zero offset outside one turn of ticks.";
    InvalidAxisMap = "InvalidAxisMapError": Config, Value, "A sensor axis map that is not a signed permutation of x, y, z.";
    InvalidFsrLayout = "InvalidFsrLayoutError": Config, Value, "FSR positions that are not a valid layout.";
    IntegerOutOfRange = "IntegerOutOfRangeError": Config, Value, "A configuration integer outside its range.";
    Servo = "ServoError": Sim, None, "A servo model error.";
    RegisterOutOfRange = "RegisterOutOfRangeError": Servo, Value, "A value written to a servo register is out of its range.";
    GoalAngleOutOfRange = "GoalAngleOutOfRangeError": Servo, Value, "A goal angle [rad] outside the servo's 0..4095 ticks.";
    GoalNotFinite = "GoalNotFiniteError": Servo, Value, "A goal angle that is NaN or infinite (nothing was written).";
    InvalidAngleLimits = "InvalidAngleLimitsError": Servo, Value, "Servo angle limits the model cannot use (CW above CCW, or both 0: wheel mode).";
    UnknownServo = "UnknownServoError": Servo, Value, "A servo model that is not in the configuration.";
    ServoInvalidParameter = "ServoInvalidParameterError": Servo, Value, "A servo parameter out of range.";
    SensorRaw = "SensorRawError": Sim, None, "A raw sensor conversion failed.";
    UnknownFoot = "UnknownFootError": SensorRaw, Lookup, "An FSR foot that the configuration does not have.";
    BadRectangle = "BadRectangleError": SensorRaw, Value, "FSR points that are not an axis-aligned rectangle.";
    SensorNonFinite = "SensorNonFiniteError": SensorRaw, Value, "A sensor input that is NaN or infinite.";
    Record = "RecordError": Sim, None, "The MCAP recorder failed.";
    RecordCreate = "RecordCreateError": Record, OsError, "A recording file cannot be created (e.g. an unwritable path).";
    RecordWrite = "RecordWriteError": Record, None, "Writing a message to a recording failed.";
    RecordFinish = "RecordFinishError": Record, None, "Finishing a recording (summary, footer) failed.";
    RecordLengthMismatch = "RecordLengthMismatchError": Record, Value, "A message's arrays have mismatched lengths.";
    RecordInvalidTime = "RecordInvalidTimeError": Record, Value, "A time stamp that is not finite and >= 0 s.";
    RecordFinished = "RecordFinishedError": Record, None, "The recording is already finished.";
    RecordExists = "RecordExistsError": Record, FileExists, "The recording file exists and overwrite was not asked for (it is left untouched).";
    RecordInvalidOption = "RecordInvalidOptionError": Record, Value, "A recorder option out of range (e.g. every=0, a chunk duration <= 0).";
    RecordTopicType = "RecordTopicTypeError": Record, Value, "A topic written with another message type than the one it was declared with.";
    RecordOpen = "RecordOpenError": Record, OsError, "A recording to recover cannot be opened or read.";
    RecordNotMcap = "RecordNotMcapError": Record, Value, "A file to recover is not an MCAP recording.";
    RecordUnsupported = "RecordUnsupportedError": Record, Value, "A recording uses a feature this build cannot read back (compressed chunks).";
    RecordSamePath = "RecordSamePathError": Record, Value, "Recovering a recording onto itself.";
    WrongLength = "WrongLengthError": Sim, Value, "An array argument of the wrong length (nothing was changed).";
    SimNonFinite = "SimNonFiniteError": Sim, Value, "A NaN or infinite input to the simulator (nothing was changed).";
    UnknownBody = "UnknownBodyError": Sim, Lookup, "A body or link name (or index) that the model does not have.";
    FixedBase = "FixedBaseError": Sim, None, "An operation on the free base of a simulation made with fixed_base=True.";
    NoBall = "NoBallError": Sim, Lookup, "A ball operation on a Sim whose scene has no ball (`Sim(ball=(x, y))` adds one); `Sim.has_ball` tells beforehand.";
    StateMismatch = "StateMismatchError": Sim, Value, "A state (or state bytes) of another model, or corrupt state bytes.";
    LimitExceeded = "LimitExceededError": Sim, Value, "An input larger than its bound: a file's size, the number of links, XML nodes or joints (nothing was allocated for it).";
    SelfCollisionLimit = "SelfCollisionLimitError": Sim, Value, "Self-collision asked for a robot with more bodies than it supports (31): turn it off.";
    EngineFailure = "EngineFailureError": Sim, Runtime, "The physics engine failed inside a step (caught); the state is no longer valid: restore a snapshot or reset.";
    EnvIndex = "EnvIndexError": Sim, Index, "An env index beyond the size of a batch of simulations (hsl.VecSim); nothing was changed.";
    MissingSensor = "MissingSensorError": Sim, Lookup, "A sensor reading of a robot that has no such sensor (e.g. the IMU of a URDF whose configuration defines none); `Sim.has_imu` tells beforehand.";
    UnknownRegister = "UnknownRegisterError": Servo, Lookup, "A control-table address or register the servo handle does not model (or a passive joint's servo).";
    ReadOnlyRegister = "ReadOnlyRegisterError": Servo, Value, "A write to a read-only servo register (present position, speed, load, moving).";
    Walk = "WalkError": Sim, None, "A walk in the simulator (hsl_sim::walk) could not be set up or run.";
    WalkIo = "WalkIOError": Walk, OsError, "A walk command file could not be read.";
    WalkFileNotFound = "WalkFileNotFoundError": WalkIo, FileNotFound, "A walk command file does not exist.";
    CommandLine = "CommandLineError": Walk, Value, "A line of a walk command file that is not `t vx vy yaw_rate` or `t stop` within range.";
    NoCommands = "NoCommandsError": Walk, Value, "A walk command file without a command.";
    WalkMissingJoint = "WalkMissingJointError": Walk, Lookup, "The robot lacks a joint the walking engine drives (it needs the MRL-HSL's 20 joints).";
    ControlPeriod = "ControlPeriodError": Walk, Value, "The engine's control period is not a whole number of the simulation's steps.";
    Bus = "BusError": Sim, None, "The virtual Dynamixel bus (hsl.Bus) could not be set up or served.";
    BusUnknownServoModel = "BusUnknownServoModelError": Bus, Value, "A joint whose servo model has no Dynamixel control table (only MX-28, MX-64 and MX-106 do).";
    BusDevice = "BusDeviceError": Bus, Value, "A device that cannot be put on the bus (an ID outside the protocol's range, two devices with one ID).";
    BusBadOption = "BusBadOptionError": Bus, Value, "A bus option out of its range or a bad combination of options.";
    BusIo = "BusIOError": Bus, OsError, "A transport's system call failed (binding the TCP port, opening or reading the pseudo-terminal).";
    BusPathInUse = "BusPathInUseError": Bus, FileExists, "The pseudo-terminal's link path exists and is not a stale link of hsl's.";
    Motion = "MotionError": Hsl, None, "An error of the walking engines (hsl-motion).";
    MotionIo = "MotionIOError": Motion, OsError, "A walking parameter file could not be read.";
    MotionFileNotFound = "MotionFileNotFoundError": MotionIo, FileNotFound, "A walking parameter file does not exist.";
    ParamSyntax = "ParamSyntaxError": Motion, Value, "A line of a walking parameter file that is not valid in its format.";
    ParamNotANumber = "ParamNotANumberError": Motion, Value, "A parameter file value that is not a number (or not an integer where one is wanted).";
    UnknownParamKey = "UnknownParamKeyError": Motion, Value, "A key a walking parameter file has but its format does not know.";
    DuplicateParamKey = "DuplicateParamKeyError": Motion, Value, "A key given twice in a walking parameter file.";
    MissingParamKey = "MissingParamKeyError": Motion, Value, "A key a walking parameter file must have (OP3 param.yaml) is missing.";
    MissingParamSection = "MissingParamSectionError": Motion, Value, "A walking parameter file without its section ([Walking Config]).";
    InvalidWalkParam = "InvalidWalkParamError": Motion, Value, "A walking parameter outside its valid range (from a file or set in code; nothing was changed).";
    UnknownParam = "UnknownParamError": Motion, Attribute, "A walking parameter name that the engine's parameter set does not have.";
    MotionRobot = "MotionRobotError": Motion, Value, "The robot description lacks something the walking engines need.";
    MotionNonFinite = "MotionNonFiniteError": Motion, Value, "A walk command or tick input that is NaN or infinite.";
    BadTimeStep = "BadTimeStepError": Motion, Value, "A tick time step that is not positive, or not the ZMP walk's control period.";
    SensorRange = "SensorRangeError": Motion, Value, "A raw sensor count (the CM730 gyro) outside the sensor's range.";
    WalkIk = "WalkIkError": Motion, None, "With the IK policy `error`: a leg cannot reach its planned foot pose within the joint limits.";
    EngineStateMismatch = "EngineStateMismatchError": Motion, Value, "A state of one walking engine passed to the other.";
    WalkerAttached = "WalkerAttachedError": Motion, None, "Walker.tick() while the walker steps a Sim, or Walker.step() with another Sim than its own (call reset() first).";
}

static CLASSES: PyOnceLock<Vec<Py<PyType>>> = PyOnceLock::new();

fn builtin_type<'py>(py: Python<'py>, b: Builtin) -> Option<Bound<'py, PyType>> {
    use pyo3::exceptions as e;
    Some(match b {
        Builtin::None => return None,
        Builtin::OsError => py.get_type::<e::PyOSError>(),
        Builtin::FileNotFound => py.get_type::<e::PyFileNotFoundError>(),
        Builtin::FileExists => py.get_type::<e::PyFileExistsError>(),
        Builtin::Value => py.get_type::<e::PyValueError>(),
        Builtin::Lookup => py.get_type::<e::PyLookupError>(),
        Builtin::Index => py.get_type::<e::PyIndexError>(),
        Builtin::Arithmetic => py.get_type::<e::PyArithmeticError>(),
        Builtin::Attribute => py.get_type::<e::PyAttributeError>(),
        Builtin::Runtime => py.get_type::<e::PyRuntimeError>(),
    })
}

fn make_classes(py: Python<'_>) -> PyResult<Vec<Py<PyType>>> {
    let type_ = py.get_type::<PyType>();
    let mut made: Vec<Py<PyType>> = Vec::with_capacity(SPECS.len());
    for (name, parent, builtin, doc) in SPECS {
        let mut bases: Vec<Bound<'_, PyType>> = Vec::new();
        match parent {
            Some(p) => bases.push(made[*p as usize].bind(py).clone()),
            None => bases.push(py.get_type::<pyo3::exceptions::PyException>()),
        }
        if let Some(b) = builtin_type(py, *builtin) {
            bases.push(b);
        }
        let ns = PyDict::new(py);
        ns.set_item("__doc__", *doc)?;
        ns.set_item("__module__", "hsl")?;
        let cls = type_.call1((*name, PyTuple::new(py, bases)?, ns))?;
        made.push(cls.cast_into::<PyType>()?.unbind());
    }
    Ok(made)
}

/// Creates the classes (once) and adds them to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let classes = CLASSES.get_or_try_init(py, || make_classes(py))?;
    for ((name, ..), cls) in SPECS.iter().zip(classes) {
        m.add(*name, cls.bind(py))?;
    }
    Ok(())
}

/// The class of `e`.
pub fn class(py: Python<'_>, e: Exc) -> Bound<'_, PyType> {
    match CLASSES.get(py) {
        Some(c) => c[e as usize].bind(py).clone(),
        // Unreachable after module init; fall back rather than panic.
        None => py.get_type::<PyRuntimeError>(),
    }
}

/// A `PyErr` of class `e` with the message `msg`.
pub fn err(py: Python<'_>, e: Exc, msg: String) -> PyErr {
    PyErr::from_type(class(py, e), msg)
}

/// An `hsl.ArgumentError` (an `HslError` and a `ValueError`): a bad option string, array shape or
/// combination of arguments, named in `msg`.
pub fn arg_err(msg: impl Into<String>) -> PyErr {
    let msg = msg.into();
    Python::attach(|py| err(py, Exc::Argument, msg))
}

/// A non-negative integer argument (a step count, a seed, `every`) from any Python integer: a negative or
/// too large value is an `hsl.ArgumentError` naming `what` (pyo3's own conversion raises a bare
/// `OverflowError` without the argument). Not an integer at all stays a `TypeError`.
pub fn u64_arg(v: &Bound<'_, PyAny>, what: &str) -> PyResult<u64> {
    let py = v.py();
    let i: i128 = match v.extract() {
        Ok(i) => i,
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(py) => {
            return Err(arg_err(format!(
                "{what} = {v}: expected an integer 0..={}",
                u64::MAX
            )));
        }
        Err(e) => return Err(e),
    };
    u64::try_from(i).map_err(|_| {
        arg_err(format!(
            "{what} = {i}: expected an integer 0..={}",
            u64::MAX
        ))
    })
}

/// An `OSError`-derived error with errno, message and file name, so that `err.filename` works.
fn os_err(py: Python<'_>, e: Exc, errno: i32, msg: String, path: &std::path::Path) -> PyErr {
    PyErr::from_type(
        class(py, e),
        (errno, msg, path.to_string_lossy().into_owned()),
    )
}

/// The class of a kinematics error. Exhaustive over the variants hsl-kin has today; the enum is
/// `#[non_exhaustive]`, so a variant added later maps to `KinError` until it gets its own class.
pub fn kin_class(e: &hsl_kin::KinError) -> Exc {
    use hsl_kin::KinError as K;
    match e {
        K::Io { kind, .. } => {
            if *kind == std::io::ErrorKind::NotFound {
                Exc::KinFileNotFound
            } else {
                Exc::KinIo
            }
        }
        K::Toml { .. } => Exc::KinToml,
        K::Invalid { .. } => Exc::KinInvalid,
        K::UnsupportedChain { .. } => Exc::UnsupportedChain,
        K::NonFinite { .. } => Exc::NonFinite,
        K::NotRigid { .. } => Exc::NotRigid,
        K::Unreachable { .. } => Exc::Unreachable,
        K::Singular { .. } => Exc::Singular,
        K::OutsideLimits { .. } => Exc::OutsideLimits,
        K::BadLength { .. } => Exc::BadLength,
        _ => Exc::Kin,
    }
}

/// A kinematics error as a Python exception; `context` (e.g. `row 17`) prefixes the message.
pub fn kin_err(py: Python<'_>, e: &hsl_kin::KinError, context: Option<&str>) -> PyErr {
    let msg = match context {
        Some(c) => format!("{c}: {e}"),
        None => e.to_string(),
    };
    let exc = kin_class(e);
    match e {
        hsl_kin::KinError::Io { path, kind, .. } => os_err(py, exc, errno_of(*kind), msg, path),
        _ => err(py, exc, msg),
    }
}

/// One instance of every variant of the core error enums, with the class it must map to, for the
/// test that every variant surfaces as its own exception (`tests/python/test_errors.py`).
pub fn kin_samples() -> Vec<(&'static str, hsl_kin::KinError)> {
    use hsl_kin::KinError as K;
    vec![
        (
            "Io",
            K::Io {
                path: "/nonexistent/kinematics.toml".into(),
                kind: std::io::ErrorKind::NotFound,
                message: "No such file or directory".into(),
            },
        ),
        (
            "Io(exists)",
            K::Io {
                path: "/".into(),
                kind: std::io::ErrorKind::IsADirectory,
                message: "Is a directory".into(),
            },
        ),
        (
            "Toml",
            K::Toml {
                source_name: "<str>".into(),
                message: "expected `=`".into(),
            },
        ),
        (
            "Invalid",
            K::Invalid {
                source_name: "<str>".into(),
                what: "chain r_leg: sign 2".into(),
            },
        ),
        (
            "UnsupportedChain",
            K::UnsupportedChain {
                chain: "r_leg".into(),
                what: "not 6 joints".into(),
            },
        ),
        (
            "NonFinite",
            K::NonFinite {
                chain: "r_leg".into(),
                which: "target position",
            },
        ),
        (
            "NotRigid",
            K::NotRigid {
                chain: "r_leg".into(),
                deviation: 0.5,
                det: 0.2,
            },
        ),
        (
            "Unreachable",
            K::Unreachable {
                chain: "r_leg".into(),
                which: "too far",
                by: 0.1,
            },
        ),
        (
            "Singular",
            K::Singular {
                chain: "r_leg".into(),
                which: "hip roll at 90 deg",
            },
        ),
        (
            "OutsideLimits",
            K::OutsideLimits {
                chain: "r_leg".into(),
                joint: "r_knee".into(),
                value: 3.0,
                limit: 2.5,
                by: 0.5,
            },
        ),
        (
            "BadLength",
            K::BadLength {
                what: "q",
                expected: 6,
                got: 5,
            },
        ),
    ]
}

/// The class of a simulator error. Exhaustive over the variants hsl-sim has today; the enum is
/// `#[non_exhaustive]`, so a variant added later maps to `SimError` until it gets its own class.
pub fn sim_class(e: &hsl_sim::SimError) -> Exc {
    use hsl_sim::SimError as S;
    match e {
        S::Io { source, .. } => {
            if source.kind() == std::io::ErrorKind::NotFound {
                Exc::SimFileNotFound
            } else {
                Exc::SimIo
            }
        }
        S::MalformedUrdf { .. } => Exc::MalformedUrdf,
        S::UnknownJointType { .. } => Exc::UnknownJointType,
        S::UnsupportedJointType { .. } => Exc::UnsupportedJointType,
        S::MissingLink { .. } => Exc::MissingLink,
        S::NotATree { .. } => Exc::NotATree,
        S::InvalidMass { .. } => Exc::InvalidMass,
        S::InvalidInertia { .. } => Exc::InvalidInertia,
        S::Mesh { .. } => Exc::Mesh,
        S::InvalidValue { .. } => Exc::InvalidValue,
        S::ConfigMismatch(_) => Exc::ConfigMismatch,
        S::InvalidParameter { .. } => Exc::InvalidParameter,
        S::UnknownJoint(_) => Exc::UnknownJoint,
        S::UnknownJointId(_) => Exc::UnknownJointId,
        S::Diverged { .. } => Exc::Diverged,
        S::Config(c) => config_class(c),
        S::Servo(c) => servo_class(c),
        S::SensorRaw(c) => sensor_raw_class(c),
        S::Record(c) => record_class(c),
        S::WrongLength { .. } => Exc::WrongLength,
        S::NotFinite { .. } => Exc::SimNonFinite,
        S::UnknownBody(_) => Exc::UnknownBody,
        S::FixedBase(_) => Exc::FixedBase,
        S::NoBall(_) => Exc::NoBall,
        S::StateMismatch(_) => Exc::StateMismatch,
        S::Kinematics(k) => kin_class(k),
        S::LimitExceeded { .. } => Exc::LimitExceeded,
        S::SelfCollisionLimit { .. } => Exc::SelfCollisionLimit,
        S::EngineFailure { .. } => Exc::EngineFailure,
        S::EnvIndex { .. } => Exc::EnvIndex,
        S::InEnv { source, .. } => sim_class(source),
        _ => Exc::Sim,
    }
}

fn config_class(e: &hsl_sim::ConfigError) -> Exc {
    use hsl_sim::ConfigError as C;
    match e {
        C::Io { source, .. } => {
            if source.kind() == std::io::ErrorKind::NotFound {
                Exc::ConfigFileNotFound
            } else {
                Exc::ConfigIo
            }
        }
        C::Parse { .. } => Exc::ConfigParse,
        C::InvalidValue { .. } => Exc::ConfigInvalidValue,
        C::UnknownServoModel { .. } => Exc::UnknownServoModel,
        C::DuplicateJointId { .. } => Exc::DuplicateJointId,
        C::DuplicateJointName { .. } => Exc::DuplicateJointName,
        C::JointIdOutOfRange { .. } => Exc::JointIdOutOfRange,
        C::InvalidSign { .. } => Exc::InvalidSign,
        C::ZeroOffsetOutOfRange { .. } => Exc::ZeroOffsetOutOfRange,
        C::InvalidAxisMap { .. } => Exc::InvalidAxisMap,
        C::InvalidFsrLayout { .. } => Exc::InvalidFsrLayout,
        C::IntegerOutOfRange { .. } => Exc::IntegerOutOfRange,
        _ => Exc::Config,
    }
}

fn servo_class(e: &hsl_sim::ServoError) -> Exc {
    use hsl_sim::ServoError as V;
    match e {
        V::RegisterOutOfRange { .. } => Exc::RegisterOutOfRange,
        V::GoalAngleOutOfRange { .. } => Exc::GoalAngleOutOfRange,
        V::InvalidAngleLimits { .. } => Exc::InvalidAngleLimits,
        V::NonFiniteGoal { .. } => Exc::GoalNotFinite,
        V::UnknownModel { .. } => Exc::UnknownServo,
        V::InvalidParameter { .. } => Exc::ServoInvalidParameter,
        _ => Exc::Servo,
    }
}

fn sensor_raw_class(e: &hsl_sim::SensorRawError) -> Exc {
    use hsl_sim::SensorRawError as R;
    match e {
        R::UnknownFoot { .. } => Exc::UnknownFoot,
        R::BadRectangle { .. } => Exc::BadRectangle,
        R::NonFinite { .. } => Exc::SensorNonFinite,
        _ => Exc::SensorRaw,
    }
}

fn record_class(e: &hsl_sim::RecordError) -> Exc {
    use hsl_sim::RecordError as R;
    match e {
        R::Create { .. } => Exc::RecordCreate,
        R::Write { .. } => Exc::RecordWrite,
        R::Finish { .. } => Exc::RecordFinish,
        R::LengthMismatch { .. } => Exc::RecordLengthMismatch,
        R::InvalidTime { .. } => Exc::RecordInvalidTime,
        R::Finished { .. } => Exc::RecordFinished,
        R::Exists { .. } => Exc::RecordExists,
        R::InvalidOption { .. } => Exc::RecordInvalidOption,
        R::TopicType { .. } => Exc::RecordTopicType,
        R::Open { .. } => Exc::RecordOpen,
        R::NotMcap { .. } => Exc::RecordNotMcap,
        R::Unsupported { .. } => Exc::RecordUnsupported,
        R::SamePath { .. } => Exc::RecordSamePath,
        _ => Exc::Record,
    }
}

/// The class of a walking-engine error. Exhaustive over the variants hsl-motion has today; the enum is
/// `#[non_exhaustive]`, so a variant added later maps to `MotionError` until it gets its own class.
pub fn motion_class(e: &hsl_motion::MotionError) -> Exc {
    use hsl_motion::MotionError as M;
    match e {
        M::Io { kind, .. } => {
            if *kind == std::io::ErrorKind::NotFound {
                Exc::MotionFileNotFound
            } else {
                Exc::MotionIo
            }
        }
        M::Syntax { .. } => Exc::ParamSyntax,
        M::NotANumber { .. } => Exc::ParamNotANumber,
        M::UnknownKey { .. } => Exc::UnknownParamKey,
        M::DuplicateKey { .. } => Exc::DuplicateParamKey,
        M::MissingKey { .. } => Exc::MissingParamKey,
        M::MissingSection { .. } => Exc::MissingParamSection,
        M::UnknownParam { .. } => Exc::UnknownParam,
        M::InvalidParam { .. } => Exc::InvalidWalkParam,
        M::Robot { .. } => Exc::MotionRobot,
        M::Kin(k) => kin_class(k),
        M::NonFinite { .. } => Exc::MotionNonFinite,
        M::BadTimeStep { .. } => Exc::BadTimeStep,
        M::SensorRange { .. } => Exc::SensorRange,
        M::Ik { .. } => Exc::WalkIk,
        M::StateMismatch { .. } => Exc::EngineStateMismatch,
        _ => Exc::Motion,
    }
}

/// The POSIX errno of an I/O error kind (ENOENT, EACCES, EISDIR), EIO for the rest.
fn errno_of(kind: std::io::ErrorKind) -> i32 {
    use std::io::ErrorKind as E;
    match kind {
        E::NotFound => 2,
        E::PermissionDenied => 13,
        E::IsADirectory => 21,
        _ => 5,
    }
}

/// The class of a virtual bus error; the simulation and recording errors it carries raise their own classes.
pub fn bus_class(e: &hsl_sim::bus::BusError) -> Exc {
    use hsl_sim::bus::BusError as B;
    match e {
        B::UnknownServoModel { .. } => Exc::BusUnknownServoModel,
        B::Device { .. } => Exc::BusDevice,
        B::BadOption { .. } => Exc::BusBadOption,
        B::Io { .. } => Exc::BusIo,
        B::PathInUse { .. } => Exc::BusPathInUse,
        B::Sim(s) => sim_class(s),
        B::Record(r) => record_class(r),
        _ => Exc::Bus,
    }
}

/// A virtual bus error as a Python exception (`errno` set for an I/O error).
pub fn bus_err(py: Python<'_>, e: &hsl_sim::bus::BusError) -> PyErr {
    use hsl_sim::bus::BusError as B;
    match e {
        B::Io { source, .. } => PyErr::from_type(
            class(py, Exc::BusIo),
            (
                source.raw_os_error().unwrap_or(errno_of(source.kind())),
                e.to_string(),
            ),
        ),
        B::Sim(s) => sim_err(py, s),
        _ => err(py, bus_class(e), e.to_string()),
    }
}

/// One instance of every `BusError` variant (the carried Sim and Record errors once each).
pub fn bus_samples() -> Vec<(&'static str, hsl_sim::bus::BusError)> {
    use hsl_sim::bus::BusError as B;
    vec![
        (
            "UnknownServoModel",
            B::UnknownServoModel {
                joint: "l_knee".into(),
                id: 14,
                model: "XM430".into(),
            },
        ),
        (
            "Device",
            B::Device {
                what: "joint l_knee (ID 254)".into(),
                source: hsl_dxl::DxlError::UnknownRegister {
                    model: "MX-106",
                    name: "x".into(),
                },
            },
        ),
        (
            "BadOption",
            B::BadOption {
                option: "cycle",
                reason: "0 transactions".into(),
            },
        ),
        (
            "Io",
            B::Io {
                what: "bind TCP 127.0.0.1:1".into(),
                source: std::io::ErrorKind::PermissionDenied.into(),
            },
        ),
        (
            "PathInUse",
            B::PathInUse {
                path: "/tmp/hsl-ttyUSB0".into(),
                reason: "a regular file".into(),
            },
        ),
        (
            "Sim",
            B::Sim(hsl_sim::SimError::UnknownJoint("tail".into())),
        ),
        (
            "Record",
            B::Record(hsl_sim::RecordError::Finished {
                path: "run.mcap".into(),
            }),
        ),
    ]
}

/// A walking-engine error as a Python exception.
pub fn motion_err(py: Python<'_>, e: &hsl_motion::MotionError) -> PyErr {
    match e {
        hsl_motion::MotionError::Io { path, kind, .. } => {
            os_err(py, motion_class(e), errno_of(*kind), e.to_string(), path)
        }
        hsl_motion::MotionError::Kin(k) => kin_err(py, k, None),
        _ => err(py, motion_class(e), e.to_string()),
    }
}

/// The class of a simulated walk's error. Exhaustive over the variants hsl-sim's walk has today; a variant
/// added later maps to `WalkError` until it gets its own class.
pub fn walk_class(e: &hsl_sim::walk::WalkError) -> Exc {
    use hsl_sim::walk::WalkError as W;
    match e {
        W::Io { source, .. } => {
            if source.kind() == std::io::ErrorKind::NotFound {
                Exc::WalkFileNotFound
            } else {
                Exc::WalkIo
            }
        }
        W::CommandLine { .. } => Exc::CommandLine,
        W::NoCommands { .. } => Exc::NoCommands,
        W::MissingJoint { .. } => Exc::WalkMissingJoint,
        W::ControlPeriod { .. } => Exc::ControlPeriod,
        W::Motion(m) => motion_class(m),
        W::Servo(v) => servo_class(v),
        W::Sim(s) => sim_class(s),
        _ => Exc::Walk,
    }
}

/// A simulated walk's error as a Python exception (the errors it carries as their own exceptions).
pub fn walk_err(py: Python<'_>, e: &hsl_sim::walk::WalkError) -> PyErr {
    use hsl_sim::walk::WalkError as W;
    match e {
        W::Io { path, source } => os_err(
            py,
            walk_class(e),
            source.raw_os_error().unwrap_or(errno_of(source.kind())),
            e.to_string(),
            path,
        ),
        W::Motion(m) => motion_err(py, m),
        W::Sim(s) => sim_err(py, s),
        _ => err(py, walk_class(e), e.to_string()),
    }
}

/// A simulator error as a Python exception.
pub fn sim_err(py: Python<'_>, e: &hsl_sim::SimError) -> PyErr {
    let exc = sim_class(e);
    match e {
        hsl_sim::SimError::Io { path, source } => os_err(
            py,
            exc,
            source
                .raw_os_error()
                .unwrap_or(if exc == Exc::SimFileNotFound { 2 } else { 5 }),
            e.to_string(),
            path,
        ),
        hsl_sim::SimError::Kinematics(k) => kin_err(py, k, None),
        // The class of the env's own error, with the env in the message (except for the errors built
        // with their own arguments: OSError's errno and filename, a kinematics error's context) and
        // as the exception's `env` attribute.
        hsl_sim::SimError::InEnv { index, source } => {
            let pe = match **source {
                hsl_sim::SimError::Io { .. } | hsl_sim::SimError::Kinematics(_) => {
                    sim_err(py, source)
                }
                _ => err(py, exc, e.to_string()),
            };
            let _ = pe.value(py).setattr("env", *index);
            pe
        }
        _ => err(py, exc, e.to_string()),
    }
}

/// One instance of every `SimError` variant.
pub fn sim_samples() -> Vec<(&'static str, hsl_sim::SimError)> {
    use hsl_sim::SimError as S;
    let f = || "robot.urdf".to_string();
    let mut out = vec![
        (
            "Io",
            S::Io {
                path: "/nonexistent/robot.urdf".into(),
                source: std::io::ErrorKind::NotFound.into(),
            },
        ),
        (
            "Io(other)",
            S::Io {
                path: "/".into(),
                source: std::io::ErrorKind::PermissionDenied.into(),
            },
        ),
        (
            "MalformedUrdf",
            S::MalformedUrdf {
                file: f(),
                message: "unexpected end".into(),
            },
        ),
        (
            "UnknownJointType",
            S::UnknownJointType {
                file: f(),
                joint: "j".into(),
                joint_type: "bent".into(),
            },
        ),
        (
            "UnsupportedJointType",
            S::UnsupportedJointType {
                file: f(),
                joint: "j".into(),
                joint_type: "planar".into(),
            },
        ),
        (
            "MissingLink",
            S::MissingLink {
                file: f(),
                joint: "j".into(),
                role: "child",
                link: "l".into(),
            },
        ),
        (
            "NotATree",
            S::NotATree {
                file: f(),
                link: "l".into(),
                reason: "cycle".into(),
            },
        ),
        (
            "InvalidMass",
            S::InvalidMass {
                file: f(),
                link: "l".into(),
                mass: -1.0,
            },
        ),
        (
            "InvalidInertia",
            S::InvalidInertia {
                file: f(),
                link: "l".into(),
                reason: "not positive definite".into(),
            },
        ),
        (
            "Mesh",
            S::Mesh {
                file: f(),
                link: "l".into(),
                mesh: "m.stl".into(),
                reason: "truncated".into(),
            },
        ),
        (
            "InvalidValue",
            S::InvalidValue {
                file: f(),
                element: "j".into(),
                reason: "NaN".into(),
            },
        ),
        ("ConfigMismatch", S::ConfigMismatch("no joint `x`".into())),
        (
            "InvalidParameter",
            S::InvalidParameter {
                name: "dt",
                value: -1.0,
                reason: "0 < dt <= 0.05 s",
            },
        ),
        ("UnknownJoint", S::UnknownJoint("tail".into())),
        ("UnknownJointId", S::UnknownJointId(99)),
        (
            "Diverged",
            S::Diverged {
                time: 1.0,
                what: "body",
                name: "chest".into(),
                detail: "NaN".into(),
            },
        ),
        (
            "WrongLength",
            S::WrongLength {
                what: "joint positions",
                expected: 20,
                found: 3,
            },
        ),
        (
            "NotFinite",
            S::NotFinite {
                what: "force.x".into(),
                value: f64::NAN,
            },
        ),
        ("UnknownBody", S::UnknownBody("tail".into())),
        ("FixedBase", S::FixedBase("a wrench on the base")),
        ("NoBall", S::NoBall("ball_state")),
        ("StateMismatch", S::StateMismatch("another model".into())),
        (
            "LimitExceeded",
            S::LimitExceeded {
                file: f(),
                what: "links",
                limit: 4096,
                found: "20000".into(),
            },
        ),
        (
            "SelfCollisionLimit",
            S::SelfCollisionLimit {
                bodies: 40,
                limit: 31,
            },
        ),
        (
            "EngineFailure",
            S::EngineFailure {
                time: 0.5,
                message: "EPA did not converge".into(),
            },
        ),
        (
            "InEnv",
            S::NotFinite {
                what: "goal".into(),
                value: f64::NAN,
            }
            .in_env(3),
        ),
        (
            "EnvIndex",
            S::EnvIndex {
                what: "reset index",
                index: 8,
                len: 8,
            },
        ),
    ];
    out.extend(
        kin_samples()
            .into_iter()
            .map(|(n, e)| (n, S::Kinematics(e))),
    );
    use hsl_sim::ConfigError as C;
    let c = || "robot.toml".to_string();
    let parse = hsl_sim::RobotConfig::from_toml_str("= not toml", "robot.toml").err();
    let config = [
        (
            "Config.Io",
            C::Io {
                path: "/nonexistent/robot.toml".into(),
                source: std::io::ErrorKind::NotFound.into(),
            },
        ),
        (
            "Config.Io(other)",
            C::Io {
                path: "/".into(),
                source: std::io::ErrorKind::PermissionDenied.into(),
            },
        ),
        (
            "Config.InvalidValue",
            C::InvalidValue {
                file: c(),
                key: "k".into(),
                value: -1.0,
                unit: "Ohm",
                reason: "must be > 0",
            },
        ),
        (
            "Config.UnknownServoModel",
            C::UnknownServoModel {
                file: c(),
                joint: "j".into(),
                model: "MX-1".into(),
                known: "MX-28".into(),
            },
        ),
        (
            "Config.DuplicateJointId",
            C::DuplicateJointId {
                file: c(),
                id: 3,
                first: "a".into(),
                second: "b".into(),
            },
        ),
        (
            "Config.DuplicateJointName",
            C::DuplicateJointName {
                file: c(),
                name: "a".into(),
            },
        ),
        (
            "Config.JointIdOutOfRange",
            C::JointIdOutOfRange {
                file: c(),
                joint: "a".into(),
                id: 300,
            },
        ),
        (
            "Config.InvalidSign",
            C::InvalidSign {
                file: c(),
                joint: "a".into(),
                key: "direction",
                value: 2,
            },
        ),
        (
            "Config.ZeroOffsetOutOfRange",
            C::ZeroOffsetOutOfRange {
                file: c(),
                joint: "a".into(),
                value: 9999,
                ticks_per_rev: 4096,
            },
        ),
        (
            "Config.InvalidAxisMap",
            C::InvalidAxisMap {
                file: c(),
                key: "k".into(),
                value: vec!["x".into()],
            },
        ),
        (
            "Config.InvalidFsrLayout",
            C::InvalidFsrLayout {
                file: c(),
                foot: "r_foot".into(),
                reason: "3 points".into(),
            },
        ),
        (
            "Config.IntegerOutOfRange",
            C::IntegerOutOfRange {
                file: c(),
                key: "k".into(),
                value: 9,
                min: 0,
                max: 1,
            },
        ),
    ];
    out.extend(config.into_iter().map(|(n, e)| (n, S::Config(e))));
    if let Some(p) = parse {
        out.push(("Config.Parse", S::Config(p)));
    }
    use hsl_sim::ServoError as V;
    let servo = [
        (
            "Servo.RegisterOutOfRange",
            V::RegisterOutOfRange {
                joint: "j".into(),
                register: "goal_position",
                value: 5000,
                unit: "ticks",
                min: 0,
                max: 4095,
            },
        ),
        (
            "Servo.GoalAngleOutOfRange",
            V::GoalAngleOutOfRange {
                joint: "j".into(),
                q: 4.0,
                ticks: 4717,
                max: 4095,
            },
        ),
        (
            "Servo.NonFiniteGoal",
            V::NonFiniteGoal {
                joint: "j".into(),
                q: f64::NAN,
            },
        ),
        (
            "Servo.InvalidAngleLimits",
            V::InvalidAngleLimits {
                joint: "j".into(),
                cw: 10,
                ccw: 5,
                reason: "the CW limit is above the CCW limit",
            },
        ),
        (
            "Servo.UnknownModel",
            V::UnknownModel {
                joint: "j".into(),
                model: "MX-1".into(),
            },
        ),
        (
            "Servo.InvalidParameter",
            V::InvalidParameter {
                joint: "j".into(),
                name: "resistance",
                value: -1.0,
                unit: "Ohm",
                reason: "> 0",
            },
        ),
    ];
    out.extend(servo.into_iter().map(|(n, e)| (n, S::Servo(e))));
    use hsl_sim::SensorRawError as R;
    let raw = [
        (
            "SensorRaw.UnknownFoot",
            R::UnknownFoot {
                foot: "x".into(),
                known: "r_foot, l_foot".into(),
            },
        ),
        (
            "SensorRaw.BadRectangle",
            R::BadRectangle {
                foot: "r_foot".into(),
                points: [[0.0; 3]; 4],
            },
        ),
        (
            "SensorRaw.NonFinite",
            R::NonFinite {
                sensor: "imu".into(),
                what: "accel".into(),
                value: f64::NAN,
                unit: "m/s^2",
            },
        ),
    ];
    out.extend(raw.into_iter().map(|(n, e)| (n, S::SensorRaw(e))));
    use hsl_sim::RecordError as W;
    let p = || PathBuf::from("run.mcap");
    let rec = [
        (
            "Record.Create",
            W::Create {
                path: p(),
                source: std::io::ErrorKind::PermissionDenied.into(),
            },
        ),
        (
            "Record.Finish",
            W::Finish {
                path: p(),
                source: "disk full".into(),
            },
        ),
        (
            "Record.LengthMismatch",
            W::LengthMismatch {
                path: p(),
                topic: "/joint_states".into(),
                what: "position",
                expected: 20,
                got: 3,
            },
        ),
        (
            "Record.InvalidTime",
            W::InvalidTime {
                path: p(),
                topic: "/imu".into(),
                t: -1.0,
            },
        ),
        ("Record.Finished", W::Finished { path: p() }),
        ("Record.Exists", W::Exists { path: p() }),
        (
            "Record.Write",
            W::Write {
                path: p(),
                topic: "/imu".into(),
                source: mcap::McapError::Io(std::io::ErrorKind::StorageFull.into()),
            },
        ),
        (
            "Record.InvalidOption",
            W::InvalidOption {
                path: p(),
                name: "every",
                value: 0.0,
                reason: "an integer >= 1",
            },
        ),
        (
            "Record.TopicType",
            W::TopicType {
                path: p(),
                topic: "/imu".into(),
                declared: "sensor_msgs/msg/Imu".into(),
                requested: "sensor_msgs/msg/JointState".into(),
            },
        ),
        (
            "Record.Open",
            W::Open {
                path: p(),
                source: std::io::ErrorKind::PermissionDenied.into(),
            },
        ),
        (
            "Record.NotMcap",
            W::NotMcap {
                path: p(),
                detail: "bad magic".into(),
            },
        ),
        (
            "Record.Unsupported",
            W::Unsupported {
                path: p(),
                offset: 8,
                detail: "zstd-compressed chunk".into(),
            },
        ),
        ("Record.SamePath", W::SamePath { path: p() }),
    ];
    out.extend(rec.into_iter().map(|(n, e)| (n, S::Record(e))));
    out
}

/// One instance of every `MotionError` variant.
pub fn motion_samples() -> Vec<(&'static str, hsl_motion::MotionError)> {
    use hsl_motion::MotionError as M;
    let f = || "config.ini".to_string();
    vec![
        (
            "Io",
            M::Io {
                path: "/nonexistent/config.ini".into(),
                kind: std::io::ErrorKind::NotFound,
                message: "No such file or directory".into(),
            },
        ),
        (
            "Io(other)",
            M::Io {
                path: "/".into(),
                kind: std::io::ErrorKind::IsADirectory,
                message: "Is a directory".into(),
            },
        ),
        (
            "Syntax",
            M::Syntax {
                source_name: f(),
                line: 3,
                what: "not `key = value`".into(),
            },
        ),
        (
            "NotANumber",
            M::NotANumber {
                source_name: f(),
                line: 3,
                key: "x_offset".into(),
                text: "ten".into(),
                expected: "a number",
            },
        ),
        (
            "UnknownKey",
            M::UnknownKey {
                source_name: f(),
                line: 3,
                key: "foot_hieght".into(),
                section: "[Walking Config]".into(),
                known: "foot_height".into(),
            },
        ),
        (
            "DuplicateKey",
            M::DuplicateKey {
                source_name: f(),
                line: 4,
                key: "x_offset".into(),
                first_line: 3,
            },
        ),
        (
            "MissingKey",
            M::MissingKey {
                source_name: "param.yaml".into(),
                key: "x_offset".into(),
            },
        ),
        (
            "MissingSection",
            M::MissingSection {
                source_name: f(),
                section: "[Walking Config]".into(),
            },
        ),
        (
            "UnknownParam",
            M::UnknownParam {
                engine: "darwin",
                key: "foot_hieght".into(),
                known: "foot_height".into(),
            },
        ),
        (
            "InvalidParam",
            M::InvalidParam {
                source_name: "parameters".into(),
                line: None,
                key: "dsp_ratio".into(),
                value: 1.0,
                unit: "",
                what: "must be in [0, 1)".into(),
            },
        ),
        (
            "Robot",
            M::Robot {
                source_name: "robot.urdf".into(),
                what: "no sole box".into(),
            },
        ),
        (
            "Kin",
            M::Kin(hsl_kin::KinError::UnsupportedChain {
                chain: "r_leg".into(),
                what: "not 6 joints".into(),
            }),
        ),
        (
            "NonFinite",
            M::NonFinite {
                what: "command.vx",
                value: f64::NAN,
            },
        ),
        (
            "BadTimeStep",
            M::BadTimeStep {
                dt: -1.0,
                what: "not positive",
            },
        ),
        (
            "SensorRange",
            M::SensorRange {
                sensor: "gyro",
                channel: 0,
                value: 2000,
                max: 1023,
            },
        ),
        (
            "Ik",
            M::Ik {
                side: "left",
                status: hsl_motion::LegStatus::Held,
            },
        ),
        (
            "StateMismatch",
            M::StateMismatch {
                engine: "darwin",
                state: "zmp",
            },
        ),
    ]
}

/// One instance of every `WalkError` variant (the carried Motion, Servo and Sim errors once each).
pub fn walk_samples() -> Vec<(&'static str, hsl_sim::walk::WalkError)> {
    use hsl_sim::walk::WalkError as W;
    vec![
        (
            "Io",
            W::Io {
                path: "/nonexistent/commands.txt".into(),
                source: std::io::ErrorKind::NotFound.into(),
            },
        ),
        (
            "Io(other)",
            W::Io {
                path: "/".into(),
                source: std::io::ErrorKind::PermissionDenied.into(),
            },
        ),
        (
            "CommandLine",
            W::CommandLine {
                path: "commands.txt".into(),
                line: 2,
                message: "expected `t vx vy yaw_rate`".into(),
            },
        ),
        (
            "NoCommands",
            W::NoCommands {
                path: "commands.txt".into(),
            },
        ),
        (
            "MissingJoint",
            W::MissingJoint {
                joint: "l_knee".into(),
            },
        ),
        (
            "ControlPeriod",
            W::ControlPeriod {
                period: 0.008,
                dt: 0.003,
            },
        ),
        (
            "Motion",
            W::Motion(hsl_motion::MotionError::BadTimeStep {
                dt: 0.0,
                what: "not positive",
            }),
        ),
        (
            "Servo",
            W::Servo(hsl_sim::ServoError::RegisterOutOfRange {
                joint: "l_knee".into(),
                register: "p_gain",
                value: 300,
                unit: "",
                min: 0,
                max: 254,
            }),
        ),
        (
            "Sim",
            W::Sim(hsl_sim::SimError::UnknownJoint("tail".into())),
        ),
    ]
}

/// The dotted variant path of a simulator error as the enums name it (`"Config.Parse"`,
/// `"Kinematics.Unreachable"`, `"Diverged"`), from the enums' own variant names (strum), not a hand list.
fn sim_variant_path(e: &hsl_sim::SimError) -> String {
    use hsl_sim::SimError as S;
    let top: &'static str = e.into();
    let inner: Option<&'static str> = match e {
        S::Config(c) => Some(c.into()),
        S::Servo(c) => Some(c.into()),
        S::SensorRaw(c) => Some(c.into()),
        S::Record(c) => Some(c.into()),
        S::Kinematics(c) => Some(c.into()),
        _ => None,
    };
    match inner {
        Some(i) => format!("{top}.{i}"),
        None => top.to_string(),
    }
}

/// `_error_samples()`: a list of `(crate, case, variant, exception)` with one exception per core error
/// variant (several for some: `Io` / `Io(other)`), converted by the same functions the API uses.
/// `variant` is computed from the error value (its enums' variant names); `case` is the sample's label.
/// For tests.
#[pyfunction]
pub fn _error_samples(py: Python<'_>) -> Vec<(&'static str, &'static str, String, Py<PyAny>)> {
    let mut out = Vec::new();
    for (name, e) in kin_samples() {
        let variant = <&'static str>::from(&e).to_string();
        out.push((
            "kin",
            name,
            variant,
            kin_err(py, &e, None).into_value(py).into_any(),
        ));
    }
    for (name, e) in sim_samples() {
        let variant = sim_variant_path(&e);
        out.push((
            "sim",
            name,
            variant,
            sim_err(py, &e).into_value(py).into_any(),
        ));
    }
    for (name, e) in motion_samples() {
        let variant = <&'static str>::from(&e).to_string();
        out.push((
            "motion",
            name,
            variant,
            motion_err(py, &e).into_value(py).into_any(),
        ));
    }
    for (name, e) in walk_samples() {
        let variant = <&'static str>::from(&e).to_string();
        out.push((
            "walk",
            name,
            variant,
            walk_err(py, &e).into_value(py).into_any(),
        ));
    }
    for (name, e) in bus_samples() {
        let variant = <&'static str>::from(&e).to_string();
        out.push((
            "bus",
            name,
            variant,
            bus_err(py, &e).into_value(py).into_any(),
        ));
    }
    out
}

/// `_error_variants()`: every variant of the core error enums as `(crate, dotted path)`, read from the
/// enums themselves, with the wrapping `SimError` variants expanded into the enum they wrap. A variant
/// added to a core enum appears here by itself, so `tests/python/test_errors.py` fails until it has a
/// sample and a class.
#[pyfunction]
pub fn _error_variants() -> Vec<(&'static str, String)> {
    use strum::VariantNames;
    let mut out: Vec<(&'static str, String)> = hsl_kin::KinError::VARIANTS
        .iter()
        .map(|v| ("kin", v.to_string()))
        .collect();
    for top in hsl_sim::SimError::VARIANTS {
        let nested: Option<&[&str]> = match *top {
            "Config" => Some(hsl_sim::ConfigError::VARIANTS),
            "Servo" => Some(hsl_sim::ServoError::VARIANTS),
            "SensorRaw" => Some(hsl_sim::SensorRawError::VARIANTS),
            "Record" => Some(hsl_sim::RecordError::VARIANTS),
            "Kinematics" => Some(hsl_kin::KinError::VARIANTS),
            _ => None,
        };
        match nested {
            Some(vs) => out.extend(vs.iter().map(|v| ("sim", format!("{top}.{v}")))),
            None => out.push(("sim", top.to_string())),
        }
    }
    // hsl-motion's, and a simulated walk's (the Motion, Servo and Sim errors it carries: one sample each,
    // their own variants being sampled above)
    out.extend(
        hsl_motion::MotionError::VARIANTS
            .iter()
            .map(|v| ("motion", v.to_string())),
    );
    out.extend(
        hsl_sim::walk::WalkError::VARIANTS
            .iter()
            .map(|v| ("walk", v.to_string())),
    );
    out.extend(
        hsl_sim::bus::BusError::VARIANTS
            .iter()
            .map(|v| ("bus", v.to_string())),
    );
    out
}
