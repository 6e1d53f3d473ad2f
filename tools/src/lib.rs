//! # twin — the harness
//!
//! Scenario loading, the sim→slam loop, metrics, plots, sweeps and export: the only place where
//! the `sim` and `slam` crates meet.
#![deny(missing_docs)]

pub mod cmd;
pub mod metrics;
pub mod tum;
