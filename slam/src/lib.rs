//! # slam — the visual SLAM system under test
//!
//! The same code that would run on the thesis robot: it sees grayscale images, encoder readings
//! and a camera calibration, never ground truth, and it knows nothing of the simulator.
//! Geometry is f64 throughout. Module names follow the thesis (equation numbers in the docs refer
//! to it): [`features`] (§4.1), [`geometry`] (§3.4, §4.3.2), [`odometry`] (§2.3, §5.6),
//! [`filter`] (§3.1–3.2), [`place`] (§3.5), [`graph`] (§3.3, §5.6), [`stereo`] (§4.3.1, §4.3.3).
//!
//! Frames: world x forward, y left, z up; camera optical frame x right, y down, z forward.
#![deny(missing_docs)]
// `!(x > 0.0)` is the NaN-rejecting comparison this crate means wherever it appears.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod calib;
pub mod camera;
pub mod descriptor;
pub mod error;
pub mod features;
pub mod filter;
pub mod geometry;
pub mod graph;
pub mod image;
pub mod odometry;
pub mod place;
pub mod stereo;
pub mod vo;

pub use camera::Calibration;
pub use descriptor::{hamming, Descriptor};
pub use error::SlamError;
pub use image::GrayImage;
