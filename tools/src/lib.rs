//! # twin — the harness
//!
//! Scenario loading, the sim→slam loop, metrics, plots, sweeps and export: the only place where
//! the `sim` and `slam` crates meet.
#![deny(missing_docs)]
// `!(x > 0.0)` is the NaN-rejecting comparison this crate means wherever it appears.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

/// The one place sim meets slam: calibration, rig, configuration, encoders, images.
pub mod bridge;
/// Calibration files in OpenCV FileStorage YAML.
pub mod calibration_io;
/// Calibration scenarios: the camera looking at a checkerboard (§4.2, §5.3).
pub mod calibration_scene;
/// The `twin` subcommands, one module each.
pub mod cmd;
/// `twin eval`: scores any trajectory against a twin export or run.
pub mod eval;
/// Synthetic dataset export: TUM, EuRoC, KITTI and MCAP.
pub mod export;
/// Image files of the harness: PNGs as `slam` gray images, and RGB overlays.
pub mod imageio;
/// Trajectory metrics: alignment, ATE, RPE, the corner RMSE (Eq 5.3) and drift.
pub mod metrics;
/// Charts and pictures drawn with plotters.
pub mod plot;
/// Progress bars for long commands.
pub mod progress;
/// The twin against the thesis's real-robot figures (§5.6).
pub mod reality;
/// The scenario runner: simulation and estimators frame by frame, and the run report.
pub mod runner;
/// Scenario loading and the scenario's `slam` section.
pub mod scenario;
/// The frame source every simulating command takes its frames from.
pub mod source;
/// The stereo harness: rig glue, rectified truth and metrics (§4.3.1, §4.3.3).
pub mod stereo;
/// Parameter studies: `twin sweep`, shards and summaries.
pub mod sweep;
/// The TUM trajectory format.
pub mod tum;

/// Training the place-recognition vocabulary from training scenarios (§3.5).
pub mod vocab;
