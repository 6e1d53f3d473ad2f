//! The static world: its serializable description ([`spec`]) and its prepared, render-ready form.

pub mod spec;
pub use spec::*;
