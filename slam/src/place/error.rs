//! The error type of the place-recognition module.

use thiserror::Error;

use super::PlaceId;

/// Everything that can go wrong in clustering, vocabulary files, databases and loop detection.
#[derive(Debug, Error)]
pub enum PlaceError {
    /// No data points were given.
    #[error("empty input")]
    EmptyInput,
    /// More clusters were requested than there are points.
    #[error("k = {k} clusters requested from only {n} points")]
    TooFewPoints {
        /// Requested number of clusters.
        k: usize,
        /// Number of points.
        n: usize,
    },
    /// A configuration value is out of range.
    #[error("invalid configuration: {0}")]
    InvalidConfig(&'static str),
    /// A vocabulary file does not start with the expected magic bytes.
    #[error("not a vocabulary file (wrong magic bytes)")]
    BadMagic,
    /// A vocabulary file has a format version this code does not read.
    #[error("unsupported vocabulary file version {found} (expected {expected})")]
    UnsupportedVersion {
        /// Version found in the file.
        found: u32,
        /// Version this code reads.
        expected: u32,
    },
    /// A vocabulary file ended early.
    #[error("vocabulary file truncated")]
    Truncated,
    /// A vocabulary file's checksum does not match its content.
    #[error(
        "vocabulary file checksum mismatch (stored {stored:#018x}, computed {computed:#018x})"
    )]
    Checksum {
        /// Checksum stored in the file.
        stored: u64,
        /// Checksum of the bytes read.
        computed: u64,
    },
    /// A vocabulary file is structurally invalid (bad tree links, sizes or weights).
    #[error("corrupt vocabulary file: {0}")]
    Corrupt(&'static str),
    /// An I/O error other than an early end of file.
    #[error("i/o error: {0}")]
    Io(#[from] std::io::Error),
    /// An image id was added to a database twice.
    #[error("image id {0} already in the database")]
    DuplicateId(PlaceId),
    /// A frame id did not increase.
    #[error("frame id {id} not greater than the previous frame id {previous}")]
    NonIncreasingFrame {
        /// Offending frame id.
        id: PlaceId,
        /// Previous frame id.
        previous: PlaceId,
    },
    /// A bag-of-words entry is invalid (negative/non-finite weight, unsorted or repeated word).
    #[error("invalid bag-of-words vector: {0}")]
    InvalidBow(&'static str),
}
