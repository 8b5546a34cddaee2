//! The one error type of hsl-kin.

use std::path::PathBuf;

/// Everything that can go wrong in hsl-kin: loading a kinematic description, and solving inverse kinematics.
///
/// Inverse kinematics never returns NaN and never panics: a target it cannot serve is one of these variants.
#[derive(Debug, Clone, PartialEq, thiserror::Error, strum::IntoStaticStr, strum::VariantNames)]
#[non_exhaustive]
pub enum KinError {
    /// A kinematics file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The file that was opened.
        path: PathBuf,
        /// What went wrong (`NotFound`, `PermissionDenied`, ...), as the operating system reported it.
        kind: std::io::ErrorKind,
        /// The operating system's message.
        message: String,
    },
    /// A kinematics file is not valid TOML or does not have the expected fields.
    #[error("{source_name}: invalid TOML: {message}")]
    Toml {
        /// The file (or `<str>` for in-memory text).
        source_name: String,
        /// The TOML parser's message, with line and column.
        message: String,
    },
    /// A value in a kinematics file is well-formed TOML but physically or structurally wrong.
    #[error("{source_name}: {what}")]
    Invalid {
        /// The file (or `<str>` for in-memory text).
        source_name: String,
        /// What is wrong, naming the chain, joint and field.
        what: String,
    },
    /// A chain needed by a solver is missing, or does not have the structure the closed-form solver assumes.
    #[error("chain {chain}: {what}")]
    UnsupportedChain {
        /// Chain name, e.g. `r_leg`.
        chain: String,
        /// Which structural assumption fails.
        what: String,
    },
    /// An input is NaN or infinite.
    #[error("chain {chain}: non-finite input: {which}")]
    NonFinite {
        /// Chain name.
        chain: String,
        /// Which input (e.g. `target position`, `target rotation`, `joint angle 3`).
        which: &'static str,
    },
    /// A target pose is not a rigid transform: its rotation part is not orthonormal with determinant +1 (within
    /// [`crate::ROTATION_TOLERANCE`]), or the bottom row of a 4x4 matrix is not `[0 0 0 1]`.
    #[error(
        "chain {chain}: target is not a rigid transform (max |R^T R - I| or bottom-row error = {deviation:e}, det = {det})"
    )]
    NotRigid {
        /// Chain name.
        chain: String,
        /// Largest entry of |R^T R - I|, or of the bottom-row error [1].
        deviation: f64,
        /// Determinant of R [1].
        det: f64,
    },
    /// The target lies outside the workspace of the chain.
    #[error("chain {chain}: target unreachable by {by:.6e} m ({which})")]
    Unreachable {
        /// Chain name.
        chain: String,
        /// Which length constraint fails (e.g. `hip-ankle distance > thigh + tibia`).
        which: &'static str,
        /// Distance by which the target misses the workspace [m].
        by: f64,
    },
    /// The target is at a singularity where the closed form has no unique answer.
    #[error("chain {chain}: singular target: {which}")]
    Singular {
        /// Chain name.
        chain: String,
        /// Which singularity (e.g. `hip roll at +-90 deg: hip yaw and hip pitch axes align`).
        which: &'static str,
    },
    /// Solutions exist but none is within the joint limits; the one reported is the least violating branch.
    #[error(
        "chain {chain}: joint {joint} = {value:.6} rad outside its limit {limit:.6} rad by {by:.3e} rad"
    )]
    OutsideLimits {
        /// Chain name.
        chain: String,
        /// Joint name, e.g. `r_knee`.
        joint: String,
        /// The joint angle of the solution [rad].
        value: f64,
        /// The limit it violates (lower or upper) [rad].
        limit: f64,
        /// By how much [rad] (always > 0).
        by: f64,
    },
    /// A slice passed to a batched or whole-robot function has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    BadLength {
        /// Which argument.
        what: &'static str,
        /// The required length.
        expected: usize,
        /// The length passed.
        got: usize,
    },
}
