//! The one error type of hsl-motion.

use std::path::PathBuf;

use hsl_kin::KinError;

use crate::output::LegStatus;

/// Everything that can go wrong in hsl-motion: loading the robot and the parameter files, and a control tick
/// given bad input. A tick never returns NaN goals: a step the leg cannot reach is clamped and reported in
/// [`crate::MotionOutput`], or, with [`crate::IkPolicy::Error`], returned as [`MotionError::Ik`].
#[derive(Debug, Clone, PartialEq, thiserror::Error, strum::IntoStaticStr, strum::VariantNames)]
#[non_exhaustive]
pub enum MotionError {
    /// A file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The file that was opened.
        path: PathBuf,
        /// What went wrong, as the operating system reported it.
        kind: std::io::ErrorKind,
        /// The operating system's message.
        message: String,
    },
    /// A line of a parameter file is not valid in its format (not `key = value`, not a number, nested YAML, a
    /// TOML syntax or type error, ...).
    #[error("{source_name}:{line}: {what}")]
    Syntax {
        /// The file (or the name given for in-memory text).
        source_name: String,
        /// Line number, from 1.
        line: usize,
        /// What is wrong, quoting the offending text.
        what: String,
    },
    /// A key's value is not a number (or not an integer where the format wants one).
    #[error("{source_name}:{line}: {key} = `{text}` is not {expected}")]
    NotANumber {
        /// The file.
        source_name: String,
        /// Line number, from 1.
        line: usize,
        /// The key, as written in the file.
        key: String,
        /// The value text.
        text: String,
        /// What was expected (`a number`, `an integer 0..=254`).
        expected: &'static str,
    },
    /// A key the format does not know (the ROBOTIS software would silently ignore it; here it is an error unless
    /// the file is read with [`crate::UnknownKeys::Ignore`]).
    #[error("{source_name}:{line}: unknown key `{key}` in {section} (known keys: {known})")]
    UnknownKey {
        /// The file.
        source_name: String,
        /// Line number, from 1.
        line: usize,
        /// The key as written.
        key: String,
        /// The section (`[Walking Config]`) or `the top level`.
        section: String,
        /// The keys the format knows, comma-separated.
        known: String,
    },
    /// A key appears twice in one section.
    #[error("{source_name}:{line}: key `{key}` given again (first on line {first_line})")]
    DuplicateKey {
        /// The file.
        source_name: String,
        /// Line of the second occurrence, from 1.
        line: usize,
        /// The key.
        key: String,
        /// Line of the first occurrence.
        first_line: usize,
    },
    /// A key the format requires is missing (the OP3 `param.yaml` requires all of its keys).
    #[error("{source_name}: missing key `{key}`")]
    MissingKey {
        /// The file.
        source_name: String,
        /// The missing key.
        key: String,
    },
    /// The file has no section of the required name.
    #[error("{source_name}: no {section} section")]
    MissingSection {
        /// The file.
        source_name: String,
        /// The section looked for, e.g. `[Walking Config]`.
        section: String,
    },
    /// A parameter name (set or read by name, from code) that the engine's parameter set does not have.
    #[error("{engine} walk: no parameter `{key}` (parameters: {known})")]
    UnknownParam {
        /// The engine (`darwin`, `zmp`).
        engine: &'static str,
        /// The name asked for.
        key: String,
        /// The parameter names, comma-separated.
        known: String,
    },
    /// A parameter is a number but outside its valid range (a negative period, a DSP ratio of 1, ...).
    #[error("{source_name}{at}: {key} = {value} {unit}: {what}", at = line.map(|l| format!(":{l}")).unwrap_or_default())]
    InvalidParam {
        /// The file, or `parameters` for a struct built in code.
        source_name: String,
        /// Line number of the key, when it came from a file.
        line: Option<usize>,
        /// The parameter's name (the file's key name).
        key: String,
        /// Its value, in the unit of `unit`.
        value: f64,
        /// The unit `value` is in (the file's unit, or SI for a struct built in code).
        unit: &'static str,
        /// What is wrong.
        what: String,
    },
    /// The robot description (URDF, robot.toml) lacks something the motion software needs, or has it in an
    /// unusable form.
    #[error("robot description {source_name}: {what}")]
    Robot {
        /// The file (`robot.urdf`, `robot.toml`) or `<builtin>`.
        source_name: String,
        /// What is missing or wrong.
        what: String,
    },
    /// Loading the kinematic model failed.
    #[error(transparent)]
    Kin(#[from] KinError),
    /// A tick input is NaN or infinite.
    #[error("tick input {what} is not finite ({value})")]
    NonFinite {
        /// Which input (`dt`, `command.vx`, ...).
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// The tick's time step is unusable: not positive, or, for the ZMP preview walk, not the control period its
    /// preview gains were computed for.
    #[error("tick time step {dt} s: {what}")]
    BadTimeStep {
        /// The time step given [s].
        dt: f64,
        /// Why it is refused.
        what: &'static str,
    },
    /// A raw sensor count is outside the sensor's range.
    #[error("sensor {sensor} channel {channel} = {value} counts, above the maximum {max}")]
    SensorRange {
        /// Which sensor (`gyro`).
        sensor: &'static str,
        /// Channel index (board order) [1].
        channel: usize,
        /// The count [counts].
        value: u16,
        /// The largest valid count [counts].
        max: u16,
    },
    /// With [`crate::IkPolicy::Error`]: a leg could not reach its planned foot pose within the joint limits. The
    /// status says how (clamped reach, joint outside its limit, singular target).
    #[error("{side} leg inverse kinematics: {status}")]
    Ik {
        /// `left` or `right`.
        side: &'static str,
        /// What the leg solver reported.
        status: LegStatus,
    },
    /// A state of one engine was passed to the other (enum [`crate::Walker`] / [`crate::WalkerState`]).
    #[error("a {state} state was passed to the {engine} engine")]
    StateMismatch {
        /// The engine ticked.
        engine: &'static str,
        /// The state's engine.
        state: &'static str,
    },
}

impl MotionError {
    /// An [`MotionError::Io`] for `path`.
    pub(crate) fn io(path: &std::path::Path, e: &std::io::Error) -> MotionError {
        MotionError::Io {
            path: path.to_path_buf(),
            kind: e.kind(),
            message: e.to_string(),
        }
    }
}
