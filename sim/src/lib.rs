//! # sim — the world of the vslam-twin
//!
//! A differential-drive robot simulated with Rapier among textured walls, boxes and quads; noisy
//! wheel encoders; a pinhole camera with lens distortion rendering grayscale frames and depth;
//! ground truth for everything. Knows nothing of the SLAM under test.
//!
//! Frames: world x forward, y left, z up (metres, radians inside, degrees in scenario files);
//! camera optical frame x right, y down, z forward.
#![deny(missing_docs)]

pub mod camera;
pub mod motion;
pub mod physics;
pub mod rng;
pub mod robot;
pub mod scenario;
pub mod sim;
pub mod truth;
pub mod world;
