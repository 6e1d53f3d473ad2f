//! The `twin` subcommands, one module each.
pub mod graph;
