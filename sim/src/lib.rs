//! # sim — the world of the vslam-twin
//!
//! A differential-drive robot simulated with Rapier among textured walls, boxes and quads; noisy
//! wheel encoders; a pinhole camera with lens distortion rendering grayscale frames and depth;
//! ground truth for everything. Knows nothing of the SLAM under test.
//!
//! Frames: world x forward, y left, z up (metres, radians inside, degrees in scenario files);
//! camera optical frame x right, y down, z forward.
#![deny(missing_docs)]
// `!(x > 0.0)` is the NaN-rejecting comparison this crate means wherever it appears.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod camera;
pub mod camera_model;
pub mod capture;
pub mod floor;
pub mod history;
pub mod image_io;
pub mod motion;
pub mod physics;
pub mod render;
pub mod rng;
pub mod robot;
pub mod scenario;
pub mod sensor;
pub mod simulation;
pub mod stereo_rig;
pub mod texture;
pub mod timing;
pub mod truth;
pub mod webcam;
pub mod world;
