//! The static world: its serializable description ([`crate::spec::world`]) and its prepared, render-ready form.

/// Distances in the floor plane (world x forward, y left, metres).
pub mod distance;
/// The render-ready scene prepared from a `WorldSpec`.
pub mod scene;
/// Per-frame 2-D visibility structure.
pub mod visibility;
