//! Parameter studies: `twin sweep SPEC.ron --out DIR [--jobs N] [--shard I/N]` and
//! `twin sweep merge DIR...`. See [`spec`] for the specification format.

pub mod apply;
pub mod chart;
pub mod exec;
pub mod spec;
pub mod summary;

pub use exec::{merge, run_sweep, run_sweep_with, SweepOptions};
pub use spec::SweepSpec;
