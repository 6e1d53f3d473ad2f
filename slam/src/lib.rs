//! # slam — the visual SLAM system under test
//!
//! The same code that would run on the thesis robot: it sees grayscale images, encoder readings
//! and a camera calibration, never ground truth, and it knows nothing of the simulator.
//! Geometry is f64 throughout. Module names follow the thesis (equation numbers in the docs refer
//! to it): [`features`] (§4.1), [`geometry`] (§3.4, §4.3.2), [`odometry`] (§2.3, §5.6),
//! [`filter`] (§3.1–3.2), [`place`] (§3.5), [`graph`] (§3.3, §5.6), [`stereo`] (§4.3.1, §4.3.3),
//! [`calib`] (§4.2, §5.3), [`vo`] (§5.5–5.6).
//!
//! Frames: world x forward, y left, z up; camera optical frame x right, y down, z forward.
#![deny(missing_docs)]
// `!(x > 0.0)` is the NaN-rejecting comparison this crate means wherever it appears.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

/// Camera calibration from checkerboard views (§4.2, §5.3).
pub mod calib;
/// The camera model the SLAM believes in: K and Brown–Conrady distortion (§4.2).
pub mod camera;
/// 256-bit BRIEF descriptors and their Hamming distance (§4.1.3).
pub mod descriptor;
/// The crate's error type.
pub mod error;
/// The feature front-end: FAST corners, Harris ranking, BRIEF (§4.1).
pub mod features;
/// Recursive state estimation: Kalman and extended Kalman filters (§3.1–3.2).
pub mod filter;
/// Two-view geometry: RANSAC, epipolar geometry, E = KᵀFK (§3.4, §4.3.2, §5.5).
pub mod geometry;
/// 2D pose-graph SLAM (§3.3, §5.6).
pub mod graph;
/// Gray images as the front-end sees them: 8-bit, row-major.
pub mod image;
/// Wheel odometry and its covariance (§2.1, §2.3, §5.6).
pub mod odometry;
/// Place recognition and loop-closure candidates (§3.5, §5.4).
pub mod place;
/// SE(2) poses, their composition, inverse, relative error and Jacobians (Eq 2.2, 5.2, 5.4–5.5,
/// 5.8–5.9), and angle wrapping: the one implementation.
pub mod se2;
/// Stereo vision: rectification, block matching, depth (§1.1 Figure 2, §4.3.1, §4.3.3).
pub mod stereo;
/// Encoder-scaled monocular visual odometry fused with dead reckoning, and the VSLAM (§5.5–5.6).
pub mod vo;

pub use camera::Calibration;
pub use descriptor::{hamming, Descriptor};
pub use error::SlamError;
pub use image::GrayImage;
