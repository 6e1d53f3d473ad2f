//! Helpers shared by the sim integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use sim::spec::scenario::Scenario;

/// The repository's `scenarios/` directory.
pub fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("scenarios")
}

/// Parses a scenario from text (base dir = the scenarios directory).
pub fn parse(text: &str) -> Result<Scenario, sim::scenario::ScenarioError> {
    Scenario::from_str(text, "test.ron", &scenarios_dir())
}

/// A minimal scenario text with the given world walls, robot section and motion.
pub fn scenario_text(walls: &str, robot: &str, motion: &str, noise: &str) -> String {
    format!(
        "(name: \"t\", seed: 9, world: (walls: [{walls}]), robot: ({robot}), camera: (), motion: [{motion}], noise: ({noise}))"
    )
}

/// True for robot scenario files (the calibration scenario is another file type).
#[allow(dead_code)]
pub fn is_robot_scenario(p: &std::path::Path) -> bool {
    p.extension().is_some_and(|e| e == "ron")
        && std::fs::read_to_string(p).is_ok_and(|t| !t.contains("CalibrationScene("))
}
