//! The whole scenario, one RON file: world, robot, camera, motion, noise, physics rate and gates,
//! plus the limits it is checked against (set by the loader, not read from the file).
//!
//! Frames and units: world x forward, y left, z up, metres; angles in degrees in the file
//! (`theta_deg`, `degrees`), radians inside the simulator. Every struct rejects unknown fields.
//! Loading and validation are in [`crate::scenario`].

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::camera::CameraSpec;
use super::motion::MotionStep;
use super::noise::NoiseSpec;
use super::robot::RobotSpec;
use super::world::WorldSpec;

/// A complete scenario (one RON file).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Human-readable scenario name.
    pub name: String,
    /// Master seed; every noise source derives its own stream from it ([`crate::rng`]).
    pub seed: u64,
    /// The static world (walls, boxes, quads, floor, ceiling).
    pub world: WorldSpec,
    /// The differential-drive robot.
    #[serde(default)]
    pub robot: RobotSpec,
    /// The camera (write `camera: ()` for all defaults).
    pub camera: CameraSpec,
    /// The motion script, executed in order.
    pub motion: Vec<MotionStep>,
    /// Sensor noise and calibration errors.
    #[serde(default)]
    pub noise: NoiseSpec,
    /// Physics rate, Hz (≥ 100; default 200).
    #[serde(default = "default_physics_hz")]
    pub physics_hz: f64,
    /// Accuracy gates checked by the harness (`twin run --check`): metric name → bound.
    #[serde(default)]
    pub gates: BTreeMap<String, GateBound>,
    /// Configuration of the SLAM under test. Opaque to the simulator (which knows nothing of
    /// the SLAM); the harness reads it.
    /// `()` (the default) means the harness's defaults.
    #[serde(default = "unit_value")]
    pub slam: ron::Value,
    /// Directory against which relative paths (PNG textures) resolve: the scenario file's
    /// directory (set by the loader, not read from the file).
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// Where the scenario came from (file path or a caller-given name), for error messages.
    #[serde(skip)]
    pub origin: String,
    /// The scenario's source text (set by the loader), so that the harness can parse its own
    /// sections with positions.
    #[serde(skip)]
    pub source: String,
    /// The limits the scenario is validated and simulated against (not read from the file; the
    /// harness's `--max-sim-seconds` sets [`Limits::max_sim_seconds`]).
    #[serde(skip)]
    pub limits: Limits,
}

/// A gate's bound on a metric.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
pub enum GateBound {
    /// The metric must not exceed this.
    Max(f64),
    /// The metric must be at least this.
    Min(f64),
    /// The metric must lie in [lo, hi].
    Range(f64, f64),
}

impl GateBound {
    /// Lower bound, if any.
    pub fn min(&self) -> Option<f64> {
        match *self {
            GateBound::Min(v) | GateBound::Range(v, _) => Some(v),
            GateBound::Max(_) => None,
        }
    }

    /// Upper bound, if any.
    pub fn max(&self) -> Option<f64> {
        match *self {
            GateBound::Max(v) | GateBound::Range(_, v) => Some(v),
            GateBound::Min(_) => None,
        }
    }
}

fn unit_value() -> ron::Value {
    ron::Value::Unit
}

fn default_physics_hz() -> f64 {
    200.0
}

/// Default limit on the robot time a scenario may simulate, seconds: one hour. The thesis square
/// takes 56 s and the longest standard scenario (`corridor_loop`) about 3 minutes; an hour of
/// robot time is 720 000 physics steps at 200 Hz, a few minutes of wall time without rendering.
pub const DEFAULT_MAX_SIM_SECONDS: f64 = 3600.0;

/// Limits a scenario is checked against. Only the simulated-time limit can be changed (by the
/// harness's `--max-sim-seconds`); every other bound is a constant of this module.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Most robot time the motion script may take, seconds: checked up front against the
    /// script's nominal duration ([`Scenario::nominal_duration_s`]) and again while simulating.
    pub max_sim_seconds: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_sim_seconds: DEFAULT_MAX_SIM_SECONDS,
        }
    }
}
