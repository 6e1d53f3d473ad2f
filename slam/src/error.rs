//! The error type shared by every estimator in the crate.

use thiserror::Error;

/// Everything that can go wrong inside the SLAM crate. Estimators return these instead of
/// panicking or producing NaN.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SlamError {
    /// The pixel buffer does not match the stated size.
    #[error("image buffer of {len} bytes does not match {width}x{height}")]
    ImageSize {
        /// Stated width.
        width: usize,
        /// Stated height.
        height: usize,
        /// Buffer length.
        len: usize,
    },
    /// The image is smaller than the operation needs.
    #[error("image {width}x{height} is too small (needs at least {min} pixels per side)")]
    ImageTooSmall {
        /// Width.
        width: usize,
        /// Height.
        height: usize,
        /// Minimum side length needed.
        min: usize,
    },
    /// Fewer points than the estimator's minimal set.
    #[error("too few points: {got} given, {needed} needed")]
    TooFewPoints {
        /// Points given.
        got: usize,
        /// Points needed.
        needed: usize,
    },
    /// Input contains NaN or infinite values.
    #[error("non-finite input: {0}")]
    NonFinite(&'static str),
    /// The configuration of points does not determine the model (collinear, coincident, planar …).
    #[error("degenerate configuration: {0}")]
    Degenerate(&'static str),
    /// RANSAC found no model supported by enough inliers.
    #[error("no consensus: best model has {inliers} inliers, {needed} needed")]
    NoConsensus {
        /// Inliers of the best model.
        inliers: usize,
        /// Inliers required.
        needed: usize,
    },
    /// A numerical solver failed (singular system, no convergence).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// Invalid parameter value.
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// Parse error when reading a file format (g2o, TORO, vocabulary, calibration).
    #[error("parse error at line {line}: {msg}")]
    Parse {
        /// 1-based line number.
        line: usize,
        /// What went wrong.
        msg: String,
    },
}
