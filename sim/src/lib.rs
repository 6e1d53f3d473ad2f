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

/// Projection through the simulated camera and its mount on the robot (§4.2).
pub mod camera_model;
/// Image formation over time: exposure blur and rolling shutter of a moving camera.
pub mod capture;
/// Floor roughness: camera pitch and roll from the floor under the wheels.
pub mod floor;
/// Recent ground-truth motion, one sample per physics step, for time-resolved capture.
pub mod history;
/// The one PNG reader and writer: gray, 16-bit depth (TUM convention) and RGB files.
pub mod image_io;
/// The motion script and the robot-side controller that executes it (§5.6 runs).
pub mod motion;
/// Navigation to goals on a believed pose: known map, planner, controllers, per-goal truth.
pub mod nav;
/// The Rapier 2D world: walls, boxes and the chassis body.
pub mod physics;
/// The renderer: gray frames and depth through the distorted camera.
pub mod render;
/// Motion blur from one wider sharp render, reprojected along each pixel's path.
pub mod reproject;
/// Seeded, portable random streams, one per noise source.
pub mod rng;
/// The differential-drive robot: kinematics, slip, motors and encoders (§2.1, §2.3).
pub mod robot;
/// Scenarios: one RON file of world, robot, camera, motion and noise, validated.
pub mod scenario;
/// The camera sensor: radiance to the 8-bit frame (noise, gain, MJPEG).
pub mod sensor;
/// The simulation loop: physics steps, encoder windows and camera-rate frame ticks.
pub mod simulation;
/// Every serde schema type of a scenario file, one module per section; depends on nothing.
pub mod spec;
/// The simulated stereo rig (§1.1 Figure 2): two cameras side by side.
pub mod stereo_rig;
/// Surface textures baked once into renderer materials.
pub mod texture;
/// Camera timing as the robot's software sees it: capture and delivery stamps.
pub mod timing;
/// Ground-truth records of the robot body (never shown to the SLAM).
pub mod truth;
/// The thesis webcam over time: triggered, exposed and delivered frames.
pub mod webcam;
/// The static world: its description and its prepared, render-ready form.
pub mod world;
