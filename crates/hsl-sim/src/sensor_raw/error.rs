//! Errors of the raw sensor conversions.

/// Errors of the raw sensor conversions.
#[derive(Debug, Clone, PartialEq, thiserror::Error, strum::IntoStaticStr, strum::VariantNames)]
#[non_exhaustive]
pub enum SensorRawError {
    /// No FSR foot of that name in the configuration.
    #[error("no FSR foot `{foot}` in the configuration (known: {known})")]
    UnknownFoot {
        /// The foot name asked for.
        foot: String,
        /// The feet that are configured, comma separated.
        known: String,
    },
    /// The four FSR points are not an axis-aligned rectangle (back-right, back-left, front-left, front-right).
    #[error(
        "FSR foot `{foot}`: points {points:?} m are not an axis-aligned rectangle BR, BL, FL, FR"
    )]
    BadRectangle {
        /// The foot name.
        foot: String,
        /// The points as given [m].
        points: [[f64; 3]; 4],
    },
    /// An input is NaN or infinite.
    #[error("{sensor}: input {what} = {value} {unit} is not finite")]
    NonFinite {
        /// The sensor (`cm730 accelerometer`, `fsr r_foot`, ...).
        sensor: String,
        /// The input, e.g. `specific_force[2]`.
        what: String,
        /// The value.
        value: f64,
        /// Its unit.
        unit: &'static str,
    },
}
