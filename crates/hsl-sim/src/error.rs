//! The one error type of hsl-sim.

use std::path::PathBuf;

/// Everything that can go wrong while loading a robot or running a simulation.
///
/// Loader variants name the file and the URDF element; runtime variants name the body or joint.
#[non_exhaustive]
#[derive(Debug, thiserror::Error, strum::IntoStaticStr, strum::VariantNames)]
pub enum SimError {
    /// A file could not be read (missing, unreadable).
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// The URDF is not well-formed XML or does not match the URDF schema.
    #[error("malformed URDF {file}: {message}")]
    MalformedUrdf {
        /// The URDF file (`<builtin>` for the embedded robot, `<string>` for text).
        file: String,
        /// What the XML parser said.
        message: String,
    },
    /// A `<joint type="...">` that URDF does not define.
    #[error("{file}: joint `{joint}` has unknown type `{joint_type}`")]
    UnknownJointType {
        /// The URDF file.
        file: String,
        /// The joint's name.
        joint: String,
        /// The type found.
        joint_type: String,
    },
    /// A URDF joint type that this simulator does not support (floating, planar, spherical).
    #[error("{file}: joint `{joint}` of type `{joint_type}` is not supported")]
    UnsupportedJointType {
        /// The URDF file.
        file: String,
        /// The joint's name.
        joint: String,
        /// The type found.
        joint_type: String,
    },
    /// A joint refers to a link that the URDF does not declare.
    #[error("{file}: joint `{joint}` names {role} link `{link}`, which does not exist")]
    MissingLink {
        /// The URDF file.
        file: String,
        /// The joint's name.
        joint: String,
        /// `"parent"` or `"child"`.
        role: &'static str,
        /// The missing link's name.
        link: String,
    },
    /// The joints do not form a tree: a cycle, a link with two parents, or several roots.
    #[error("{file}: the kinematic graph is not a tree at link `{link}`: {reason}")]
    NotATree {
        /// The URDF file.
        file: String,
        /// A link on the cycle, the link with two parents, or a second root.
        link: String,
        /// What is wrong.
        reason: String,
    },
    /// A link mass that is zero (on a moving body) or negative [kg].
    #[error("{file}: link `{link}` has invalid mass {mass} kg")]
    InvalidMass {
        /// The URDF file.
        file: String,
        /// The link.
        link: String,
        /// The mass [kg].
        mass: f64,
    },
    /// An inertia tensor that is not symmetric positive definite or whose principal moments break
    /// the triangle inequality (I1 + I2 ≥ I3).
    #[error("{file}: link `{link}` has an invalid inertia tensor: {reason}")]
    InvalidInertia {
        /// The URDF file.
        file: String,
        /// The link.
        link: String,
        /// The principal moments [kg m²] and what they break.
        reason: String,
    },
    /// A mesh that cannot be found or parsed.
    #[error("{file}: link `{link}`: mesh `{mesh}`: {reason}")]
    Mesh {
        /// The URDF file.
        file: String,
        /// The link.
        link: String,
        /// The mesh file name as written in the URDF.
        mesh: String,
        /// Why it cannot be read.
        reason: String,
    },
    /// A number in the URDF or configuration that is not finite or out of range.
    #[error("{file}: {element}: {reason}")]
    InvalidValue {
        /// The file.
        file: String,
        /// The element (joint, link or key) that holds it.
        element: String,
        /// What is wrong, with the value and unit.
        reason: String,
    },
    /// A configuration entry that disagrees with the URDF (unknown joint or frame).
    #[error("configuration does not match the URDF: {0}")]
    ConfigMismatch(String),
    /// A simulation parameter out of range (timestep, rate).
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Its value (SI).
        value: f64,
        /// The valid range.
        reason: &'static str,
    },
    /// A joint name that the model does not have.
    #[error("unknown joint `{0}`")]
    UnknownJoint(String),
    /// A Dynamixel ID that no joint of the model has.
    #[error("no joint has Dynamixel ID {0}")]
    UnknownJointId(u8),
    /// The robot configuration (robot.toml) is invalid.
    #[error(transparent)]
    Config(#[from] crate::ConfigError),
    /// A servo model error (bad parameters, register value out of range).
    #[error(transparent)]
    Servo(#[from] crate::ServoError),
    /// A raw sensor conversion failed (non-finite value, bad foot layout).
    #[error(transparent)]
    SensorRaw(#[from] crate::SensorRawError),
    /// The MCAP recorder failed (unwritable file, I/O error).
    #[error(transparent)]
    Record(#[from] crate::RecordError),
    /// A kinematics (IK) failure in a scenario: unreachable, singular, out of limits.
    #[error(transparent)]
    Kinematics(#[from] hsl_kin::KinError),
    /// An input larger than its bound ([`crate::LoadLimits`]): a file's size, the number of
    /// links, XML nodes or joints.
    #[error("{file}: too many {what}: {found} (the limit is {limit})")]
    LimitExceeded {
        /// The file (or `<string>`).
        file: String,
        /// What was counted (`"URDF bytes"`, `"links"`, `"mesh bytes"`, ...).
        what: &'static str,
        /// The bound.
        limit: u64,
        /// What was found (a count, or "more than N").
        found: String,
    },
    /// Self-collision needs one collision-group bit per body and rapier has 32 (one is the
    /// floor's): a robot with more bodies must run with self-collision off.
    #[error(
        "self-collision supports at most {limit} bodies, the robot has {bodies}: set \
         `self_collision = false` in SimOptions or in [collision] of the configuration"
    )]
    SelfCollisionLimit {
        /// Bodies of the robot (links after merging fixed joints).
        bodies: usize,
        /// The most bodies with self-collision (31).
        limit: usize,
    },
    /// An array argument of the wrong length; nothing was changed.
    #[error("{what}: {found} values given, {expected} expected")]
    WrongLength {
        /// The argument (`"joint positions"`, ...).
        what: &'static str,
        /// The length the model needs.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A NaN or infinite input value; nothing was changed.
    #[error("{what} = {value} is not finite")]
    NotFinite {
        /// The argument and entry (`"joint positions[3] (l_knee)"`, `"force.x"`).
        what: String,
        /// The value.
        value: f64,
    },
    /// A body or link name (or index) that the model does not have.
    #[error("unknown body or link `{0}`")]
    UnknownBody(String),
    /// An operation on the free base of a simulation whose base is fixed to the world
    /// ([`crate::SimOptions::fixed_base`]).
    #[error("{0}: the base is fixed to the world (SimOptions::fixed_base)")]
    FixedBase(&'static str),
    /// A ball operation on a simulation whose scene has no ball ([`crate::SceneOptions::ball`] is `None`).
    #[error("{0}: the scene has no ball (SimOptions::scene.ball is None)")]
    NoBall(&'static str),
    /// A state (or its bytes) that does not belong to this model, or corrupt state bytes.
    #[error("state does not fit this simulation: {0}")]
    StateMismatch(String),
    /// The simulation diverged (NaN or an exploding velocity); the state is no longer valid.
    #[error("simulation diverged at t = {time} s in {what} `{name}`: {detail}")]
    Diverged {
        /// Simulation time [s].
        time: f64,
        /// `"body"` or `"joint"`.
        what: &'static str,
        /// The body or joint name.
        name: String,
        /// The offending value, with its unit.
        detail: String,
    },
    /// The physics engine panicked inside a step (a known corner case of parry's EPA contact
    /// query on near-degenerate convex hulls, found by the loader fuzz sweep); caught and
    /// reported instead of unwinding through the caller. Like [`SimError::Diverged`], the state
    /// is no longer valid: restore a snapshot ([`crate::Sim::set_state`]) or reset.
    #[error("the physics engine failed at t = {time} s: {message}")]
    EngineFailure {
        /// Simulation time [s] at the start of the failed step.
        time: f64,
        /// The engine's panic message.
        message: String,
    },
    /// An error of one simulation of a [`crate::SimBatch`]: which one, and its own error.
    #[error("env {index}: {source}")]
    InEnv {
        /// The simulation's index in the batch (0-based).
        index: usize,
        /// What went wrong in it.
        source: Box<SimError>,
    },
    /// An env index beyond a [`crate::SimBatch`]'s size; nothing was changed.
    #[error("{what}: env index {index} is out of range (the batch has {len} envs)")]
    EnvIndex {
        /// The argument (`"reset index"`, `"sim"`).
        what: &'static str,
        /// The index given.
        index: usize,
        /// The number of envs.
        len: usize,
    },
}

impl SimError {
    /// `self` as the error of env `index` of a batch ([`SimError::InEnv`]).
    pub fn in_env(self, index: usize) -> SimError {
        SimError::InEnv {
            index,
            source: Box::new(self),
        }
    }

    /// Whether this error is a missing file (for bindings that map it to `FileNotFoundError`).
    pub fn is_not_found(&self) -> bool {
        match self {
            SimError::Io { source, .. } => source.kind() == std::io::ErrorKind::NotFound,
            SimError::Config(crate::ConfigError::Io { source, .. }) => {
                source.kind() == std::io::ErrorKind::NotFound
            }
            _ => false,
        }
    }

    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        SimError::Io {
            path: path.into(),
            source,
        }
    }
}

/// `Ok` if `ok`, else [`SimError::InvalidParameter`] naming `name`, its `value` and the valid range `reason`: the
/// range checks of the options' `validate`.
pub(crate) fn check_parameter(
    name: &'static str,
    value: f64,
    ok: bool,
    reason: &'static str,
) -> Result<(), SimError> {
    if ok {
        Ok(())
    } else {
        Err(SimError::InvalidParameter {
            name,
            value,
            reason,
        })
    }
}
