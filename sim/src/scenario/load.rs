//! Reading a scenario file: RON parsing with positioned, field-naming error messages.

use std::path::Path;

use ron::error::{Error as RonError, SpannedError};

use super::ScenarioError;
use crate::spec::scenario::{Limits, Scenario};

impl Scenario {
    /// Reads, parses and validates the scenario at `path`. Relative texture paths resolve
    /// against the file's directory.
    pub fn from_path(path: &Path) -> Result<Scenario, ScenarioError> {
        Scenario::from_path_with(path, Limits::default())
    }

    /// [`Self::from_path`] against `limits` instead of the defaults.
    pub fn from_path_with(path: &Path, limits: Limits) -> Result<Scenario, ScenarioError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: origin.clone(),
            message: e.to_string(),
        })?;
        let base = path.parent().unwrap_or_else(|| Path::new("."));
        Scenario::from_str_with(&text, &origin, base, limits)
    }

    /// Parses and validates scenario `text`; `origin_name` names it in errors and `base_dir` is
    /// where relative paths resolve.
    pub fn from_str(
        text: &str,
        origin_name: &str,
        base_dir: &Path,
    ) -> Result<Scenario, ScenarioError> {
        Scenario::from_str_with(text, origin_name, base_dir, Limits::default())
    }

    /// [`Self::from_str`] against `limits` instead of the defaults.
    pub fn from_str_with(
        text: &str,
        origin_name: &str,
        base_dir: &Path,
        limits: Limits,
    ) -> Result<Scenario, ScenarioError> {
        let mut sc: Scenario = ron::Options::default()
            .from_str(text)
            .map_err(|e| parse_error(origin_name, &e))?;
        sc.origin = origin_name.to_string();
        sc.source = text.to_string();
        sc.base_dir = base_dir.to_path_buf();
        sc.limits = limits;
        sc.validate()?;
        Ok(sc)
    }
}

fn quoted_list(items: &[&str]) -> String {
    items
        .iter()
        .map(|s| format!("\"{s}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

fn in_outer(outer: &Option<String>) -> String {
    outer
        .as_ref()
        .map(|o| format!(" in {o}"))
        .unwrap_or_default()
}

/// Turns ron's error into `origin:line:col: message` with the offending field named.
fn parse_error(origin: &str, e: &SpannedError) -> ScenarioError {
    let message = match &e.code {
        RonError::NoSuchStructField {
            expected,
            found,
            outer,
        } => format!(
            "unknown field \"{found}\"{}, expected one of {}",
            in_outer(outer),
            quoted_list(expected)
        ),
        RonError::MissingStructField { field, outer } => {
            format!("missing field \"{field}\"{}", in_outer(outer))
        }
        RonError::DuplicateStructField { field, outer } => {
            format!("duplicate field \"{field}\"{}", in_outer(outer))
        }
        RonError::NoSuchEnumVariant {
            expected,
            found,
            outer,
        } => format!(
            "unknown variant \"{found}\"{}, expected one of {}",
            in_outer(outer),
            quoted_list(expected)
        ),
        other => other.to_string(),
    };
    ScenarioError::Parse {
        origin: origin.to_string(),
        line: e.span.start.line,
        col: e.span.start.col,
        message: message.replace('\n', " "),
    }
}
