//! Scenarios: one RON file = world + robot + camera + motion + noise + physics rate.
//!
//! [`Scenario::from_path`] / [`Scenario::from_str`] parse ([`load`]) and then check the
//! semantics ([`validate`]); every failure is a one-line [`ScenarioError`] naming the file,
//! the position (parse errors: `file:line:col`) or the field path, and the problem.

/// Bounds on what a scenario may ask for, checked up front by `validate`.
pub mod limits;
/// Reading a scenario file.
pub mod load;
/// Semantic checks after parsing.
pub mod validate;

pub use limits::MAX_BLACKOUT_S;

/// Everything that can be wrong with a scenario.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read scenario: {message}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        message: String,
    },
    /// RON syntax or schema error at a position.
    #[error("{origin}:{line}:{col}: {message}")]
    Parse {
        /// File name or caller-given origin.
        origin: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        col: usize,
        /// What is wrong (names the field).
        message: String,
    },
    /// Parsed, but semantically invalid.
    #[error("{origin}: {field}: {message}")]
    Invalid {
        /// File name or caller-given origin.
        origin: String,
        /// Path of the offending field, e.g. `world.walls[2].points`.
        field: String,
        /// What is wrong.
        message: String,
    },
}
