//! Errors of the recorder.

use std::path::PathBuf;

/// Errors of the MCAP recorder.
#[derive(Debug, thiserror::Error)]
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
    /// A write reached a recorder whose file is already closed. [`super::Recorder::finish`] consumes the
    /// recorder, so the Rust API cannot get here; the variant keeps the write path free of panics (Python:
    /// `RecordFinishedError`).
    #[error("recording {path}: already finished")]
    Finished {
        /// The file.
        path: PathBuf,
    },
}
