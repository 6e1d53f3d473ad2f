//! # twin — the harness
//!
//! Scenario loading, the sim→slam loop, metrics, plots, sweeps and export: the only place where
//! the `sim` and `slam` crates meet.
#![deny(missing_docs)]
// `!(x > 0.0)` is the NaN-rejecting comparison this crate means wherever it appears.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bridge;
pub mod calibration_io;
pub mod calibration_scene;
pub mod cmd;
pub mod eval;
pub mod export;
pub mod imageio;
pub mod metrics;
pub mod plot;
pub mod progress;
pub mod reality;
pub mod runner;
pub mod scenario;
pub mod stereo;
pub mod sweep;
pub mod tum;
pub mod twin;
pub mod vocab;
