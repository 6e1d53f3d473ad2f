//! Parameter studies: `twin sweep SPEC.ron --out DIR [--jobs N] [--shard I/N|auto]`,
//! `twin sweep merge DIR...` and `twin sweep chart --spec SPEC DIR` (redraws the charts from
//! `runs.csv`). See [`spec`] for the specification format.

pub mod apply;
pub mod chart;
pub mod exec;
pub mod shard;
pub mod spec;
pub mod summary;

pub use exec::{merge, redraw_charts, run_sweep, run_sweep_with, SweepOptions};
pub use shard::{Shard, ShardError};
pub use spec::SweepSpec;
