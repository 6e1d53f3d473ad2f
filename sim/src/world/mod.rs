//! The static world: its serializable description ([`spec`]) and its prepared, render-ready form.

/// Distances in the floor plane (world x forward, y left, metres).
pub mod distance;
/// The render-ready scene prepared from a `WorldSpec`.
pub mod scene;
/// Serializable description of the static world (the `world:` section of a scenario).
pub mod spec;
/// Per-frame 2-D visibility structure.
pub mod visibility;
pub use spec::*;
