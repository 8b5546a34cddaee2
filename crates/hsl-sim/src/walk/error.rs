//! The errors of a simulated walk.

use std::path::PathBuf;

/// Everything that can go wrong setting up or running a walk in the simulator.
#[non_exhaustive]
#[derive(Debug, thiserror::Error, strum::IntoStaticStr, strum::VariantNames)]
pub enum WalkError {
    /// A command file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The command file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// A line of a command file that is not `t vx vy yaw_rate` or `t stop` within range.
    #[error("{path}:{line}: {message}")]
    CommandLine {
        /// The command file (`<string>` for text).
        path: PathBuf,
        /// The line number, from 1.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// A command file without a command.
    #[error("{path}: no command (lines `t vx vy yaw_rate` or `t stop`)")]
    NoCommands {
        /// The command file.
        path: PathBuf,
    },
    /// The robot lacks a joint the walking engine drives (it needs the MRL-HSL's 20 joints).
    #[error("the robot has no joint `{joint}` (the walking engines drive the MRL-HSL's 20 joints)")]
    MissingJoint {
        /// The joint's name.
        joint: String,
    },
    /// The engine's control period is not a whole number of physics steps.
    #[error("the control period {period} s is not a whole number of physics steps of {dt} s")]
    ControlPeriod {
        /// The engine's control period [s].
        period: f64,
        /// The physics step [s].
        dt: f64,
    },
    /// The walking engine failed to load or to tick.
    #[error(transparent)]
    Motion(#[from] hsl_motion::MotionError),
    /// A servo register write was refused (a P gain out of range).
    #[error(transparent)]
    Servo(#[from] crate::ServoError),
    /// The simulation failed.
    #[error(transparent)]
    Sim(#[from] crate::SimError),
}
