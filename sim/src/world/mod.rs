//! The static world: its serializable description ([`spec`]) and its prepared, render-ready form.

pub mod distance;
pub mod scene;
pub mod spec;
pub mod visibility;
pub use spec::*;
