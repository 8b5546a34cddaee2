//! Errors of the servo model.

/// Errors of the servo model.
#[derive(Debug, Clone, PartialEq, thiserror::Error, strum::IntoStaticStr, strum::VariantNames)]
#[non_exhaustive]
pub enum ServoError {
    /// A register write is outside the register's range.
    #[error(
        "servo of joint `{joint}`: register {register} = {value} {unit} is outside {min}..={max}"
    )]
    RegisterOutOfRange {
        /// The joint the servo drives (empty if unknown).
        joint: String,
        /// The register name, e.g. `goal_position`.
        register: &'static str,
        /// The value written.
        value: i64,
        /// The register unit, e.g. `ticks`.
        unit: &'static str,
        /// Smallest allowed value.
        min: i64,
        /// Largest allowed value.
        max: i64,
    },
    /// Angle limits (addresses 6 and 8) that the servo model cannot use.
    #[error("servo of joint `{joint}`: angle limits CW {cw} / CCW {ccw} ticks: {reason}")]
    InvalidAngleLimits {
        /// The joint the servo drives.
        joint: String,
        /// CW angle limit [ticks].
        cw: u16,
        /// CCW angle limit [ticks].
        ccw: u16,
        /// What is wrong.
        reason: &'static str,
    },
    /// A goal angle that is NaN or infinite (nothing was written).
    #[error("servo of joint `{joint}`: goal {q} rad is not a finite angle")]
    NonFiniteGoal {
        /// The joint the servo drives.
        joint: String,
        /// The goal given.
        q: f64,
    },
    /// A goal angle maps outside 0..=4095 ticks.
    #[error("servo of joint `{joint}`: goal {q} rad is {ticks} ticks, outside 0..={max} ticks")]
    GoalAngleOutOfRange {
        /// The joint the servo drives.
        joint: String,
        /// The goal angle [rad].
        q: f64,
        /// The goal [ticks] it maps to.
        ticks: i64,
        /// Largest position [ticks].
        max: i64,
    },
    /// The joint names a servo model the configuration does not define.
    #[error("joint `{joint}`: servo model {model:?} is not in the configuration")]
    UnknownModel {
        /// The joint name.
        joint: String,
        /// The servo model name.
        model: String,
    },
    /// A parameter is not usable (NaN, or not positive where it must be).
    #[error("servo of joint `{joint}`: parameter {name} = {value} {unit}: {reason}")]
    InvalidParameter {
        /// The joint name.
        joint: String,
        /// The parameter name.
        name: &'static str,
        /// The value.
        value: f64,
        /// Its unit.
        unit: &'static str,
        /// What is wrong.
        reason: &'static str,
    },
}
