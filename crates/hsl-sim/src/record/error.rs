//! Errors of the recorder.

use std::path::PathBuf;

/// Errors of the MCAP recorder.
#[derive(Debug, thiserror::Error, strum::IntoStaticStr, strum::VariantNames)]
#[non_exhaustive]
pub enum RecordError {
    /// The output file could not be created (missing folder, no permission, ...).
    #[error("cannot create recording {path}: {source}")]
    Create {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP writer failed on a topic (disk full, ...).
    #[error("recording {path}: writing {topic}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The topic (or `<header>`, `<summary>`).
        topic: String,
        /// The MCAP error.
        #[source]
        source: mcap::McapError,
    },
    /// Finishing the file (summary, footer, flush) failed.
    #[error("recording {path}: finishing the file: {source}")]
    Finish {
        /// The file.
        path: PathBuf,
        /// The I/O or MCAP error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// Parallel arrays of a message have different lengths.
    #[error("recording {path}: {topic}: {what} has {got} entries, expected {expected}")]
    LengthMismatch {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The array, e.g. `velocity`.
        what: &'static str,
        /// Expected length (the number of names).
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A time stamp is negative, not finite or beyond u64 nanoseconds.
    #[error("recording {path}: {topic}: time {t} s is not a valid stamp (finite, >= 0 s)")]
    InvalidTime {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The time [s].
        t: f64,
    },
    /// The output file exists and the recorder was not asked to overwrite it (the file is left untouched).
    #[error(
        "recording {path} exists (overwrite it explicitly, e.g. `--overwrite`, or choose another path)"
    )]
    Exists {
        /// The file.
        path: PathBuf,
    },
    /// A recorder option is out of range.
    #[error("recording {path}: option {name} = {value} is invalid: expected {reason}")]
    InvalidOption {
        /// The file.
        path: PathBuf,
        /// The option, e.g. `chunk_duration`.
        name: &'static str,
        /// The value given (seconds for times).
        value: f64,
        /// The valid range.
        reason: &'static str,
    },
    /// A topic was written with a message type other than the one it was declared with.
    #[error("recording {path}: topic {topic} carries {declared}, not {requested}")]
    TopicType {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Its declared type, e.g. `sensor_msgs/msg/JointState`.
        declared: String,
        /// The type of the rejected message.
        requested: String,
    },
    /// A recording to recover cannot be opened or read.
    #[error("cannot read recording {path}: {source}")]
    Open {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A file to recover is not an MCAP file: it does not start with the MCAP magic and a header record.
    #[error("{path} is not an MCAP recording: {detail}")]
    NotMcap {
        /// The file.
        path: PathBuf,
        /// What was found instead (e.g. `empty file`, `bad magic`).
        detail: String,
    },
    /// A recording uses a feature this build cannot read back (e.g. zstd/lz4-compressed chunks).
    #[error("cannot recover {path}: at byte {offset}: {detail}")]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// Byte offset of the unreadable record.
        offset: u64,
        /// What is unsupported.
        detail: String,
    },
    /// Recovering a file onto itself.
    #[error("recover {path}: the output must be another file than the input")]
    SamePath {
        /// The file.
        path: PathBuf,
    },
    /// A write reached a recorder whose file is already closed. [`super::Recorder::finish`] consumes the
    /// recorder, so the Rust API cannot get here; the variant keeps the write path free of panics (Python:
    /// `RecordFinishedError`).
    #[error("recording {path}: already finished")]
    Finished {
        /// The file.
        path: PathBuf,
    },
}
