//! # twin — the harness
//!
//! Scenario loading, the sim→slam loop, metrics, plots, sweeps and export: the only place where
//! the `sim` and `slam` crates meet.
#![deny(missing_docs)]

pub mod calibration_io;
pub mod cmd;
pub mod imageio;
pub mod progress;
pub mod scenario;
pub mod twin;
