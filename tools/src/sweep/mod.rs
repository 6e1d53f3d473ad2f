//! Parameter studies: `twin sweep SPEC.ron --out DIR [--jobs N] [--shard I/N|auto]`,
//! `twin sweep merge DIR...` and `twin sweep chart --spec SPEC DIR` (redraws the charts from
//! `runs.csv`). See [`spec`] for the specification format.

/// Applying a run's axis values to the base scenario and SLAM configuration.
pub mod apply;
/// The chart of one (metric, axis) of a sweep, drawn with `plotters` as PNG and SVG from one
/// layout.
pub mod chart;
/// Running a sweep.
pub mod exec;
/// Which shard of a sweep this process runs.
pub mod shard;
/// Sweep specifications (`scenarios/sweeps/*.ron`).
pub mod spec;
/// `summary.csv` (median and interquartile range of every metric per cell) and the charts (metric
/// against each axis: median line with IQR band, one series per value of a second axis).
pub mod summary;
/// Axis values with every number finite.
mod value;

pub use exec::{merge, redraw_charts, run_sweep, run_sweep_with, SweepOptions};
pub use shard::{Shard, ShardError};
pub use spec::SweepSpec;
