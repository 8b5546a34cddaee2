//! The errors of the virtual Dynamixel bus.

use std::path::PathBuf;

use crate::SimError;

/// Everything that can go wrong when the simulator is put behind a Dynamixel bus or served over a transport.
///
/// Faults of the wire protocol (a bad checksum, a write out of range, a malformed packet) are not errors: the
/// device answers them with the status error its firmware would send, as on the robot.
#[derive(Debug, thiserror::Error, strum::IntoStaticStr, strum::VariantNames)]
#[non_exhaustive]
pub enum BusError {
    /// A configured joint whose servo model has no control table (only MX-28, MX-64 and MX-106 do).
    #[error(
        "joint `{joint}` (ID {id}): servo model `{model}` has no Dynamixel control table (MX-28, MX-64, MX-106)"
    )]
    UnknownServoModel {
        /// The joint.
        joint: String,
        /// Its configured Dynamixel ID.
        id: u8,
        /// The configured model name.
        model: String,
    },
    /// A device could not be put on the bus (an ID outside the protocol's device IDs, two devices with one ID).
    #[error("{what}: {source}")]
    Device {
        /// Which device, e.g. `joint r_knee (ID 14)`.
        what: String,
        /// The bus's reason.
        source: hsl_dxl::DxlError,
    },
    /// The simulation failed while the bus stepped it (lockstep mode) or while serving.
    #[error("simulation: {0}")]
    Sim(#[from] SimError),
    /// An option out of its range or a bad combination of options.
    #[error("{option}: {reason}")]
    BadOption {
        /// The option, e.g. `cycle_steps`.
        option: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// An operating-system call of a transport failed.
    #[error("{what}: {source}")]
    Io {
        /// What was being done, and where (`bind TCP 127.0.0.1:5000`, `read the pseudo-terminal /dev/pts/3`).
        what: String,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The stable link path of the pseudo-terminal exists and is not a stale link of ours.
    #[error("{}: the path is in use ({reason}); remove it or choose another --link", path.display())]
    PathInUse {
        /// The path.
        path: PathBuf,
        /// What is there.
        reason: String,
    },
    /// The recording could not be written.
    #[error("recording: {0}")]
    Record(#[from] crate::RecordError),
}

impl BusError {
    /// An [`BusError::Io`] with its context.
    #[cfg(all(unix, feature = "serve"))]
    pub(crate) fn io(what: impl Into<String>, source: std::io::Error) -> BusError {
        BusError::Io {
            what: what.into(),
            source,
        }
    }
}
