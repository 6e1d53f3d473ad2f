//! The `twin` subcommands, one module each.

pub mod calibrate;
pub mod eval;
pub mod export;
pub mod features;
pub mod graph;
pub mod match_fixture;
pub mod matching;
pub mod reality;
pub mod render;
pub mod run;
pub mod sim;
pub mod stereo;
pub mod sweep;
pub mod vocab;
