//! Navigation to goals on a believed pose: the `Navigate` motion step's vocabulary, the known
//! map and its planner, the path-following controllers, and what happened at each goal.
//!
//! The robot plans on the true map ([`map`], like a prebuilt map), then follows the plan
//! steering on the pose its [`crate::spec::motion::PoseSource`] names: its own encoder dead reckoning (Eq 2.30), the
//! ground truth, or the estimate of a SLAM under test that the harness hands back through
//! [`crate::simulation::Simulation::set_believed_pose`] (sim knows nothing of the SLAM: it gets
//! a plain pose). A goal is *arrived* when the believed pose says so; the record then keeps the
//! true pose of that instant, so the goal error is the truth against the goal.
//! Frames: world x forward, y left, z up; metres, radians.

/// Pure pursuit on the bicycle model: how an Ackermann car follows a path.
pub mod car;
/// The `Navigate` step's executor.
pub mod follow;
/// The known map a navigating robot plans on.
pub mod map;
/// Shortest paths on the inflated grid.
pub mod planner;
/// The robot's nominal geometry and the heading feedback of straight legs, shared by the
/// `Waypoints` and `Navigate` steps.
pub mod steer;
/// A `Navigate` step's parameters, known map, time limit and events.
pub mod step;
/// The ground-truth side of navigation.
pub mod track;

use serde::Serialize;

use crate::robot::kinematics::Pose2;
use crate::spec::motion::PoseSource;
use crate::spec::P2;

/// Most goals in one `Navigate` step (bounded before anything is planned).
pub const MAX_GOALS: usize = 1000;

/// Errors of planning and of navigation parameters; each names its field or its goal.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NavError {
    /// A parameter is out of range.
    #[error("{field}: {message}")]
    Invalid {
        /// The field at fault.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// No collision-free path on the inflated grid.
    #[error("no collision-free path from {from:?} to {to:?} on the inflated map")]
    NoPath {
        /// Start, metres.
        from: P2,
        /// Goal, metres.
        to: P2,
    },
}

impl NavError {
    /// An [`NavError::Invalid`] for `field`.
    pub fn field(field: &str, message: impl Into<String>) -> Self {
        NavError::Invalid {
            field: field.to_string(),
            message: message.into(),
        }
    }
}

/// Why a goal was given up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum GoalFailure {
    /// The planner found no path from where the robot believed it was.
    NoPath,
    /// The robot did not believe it had arrived within the goal's time limit
    /// ([`follow::goal_time_limit_s`]).
    Timeout,
}

/// What happened at one goal of a `Navigate` step.
#[derive(Debug, Clone, PartialEq)]
pub struct GoalRecord {
    /// Index of the `Navigate` step in the flattened script.
    pub step: usize,
    /// Index of the goal within the step.
    pub index: usize,
    /// The goal, world metres.
    pub goal: P2,
    /// The step's tolerance, metres.
    pub tolerance_m: f64,
    /// The pose the controller steered on.
    pub on: PoseSource,
    /// Time the robot set off for this goal, seconds.
    pub start_s: f64,
    /// Time it believed it had arrived (or gave up), seconds.
    pub end_s: f64,
    /// True when the robot believed it had arrived (false: see `failure`).
    pub arrived: bool,
    /// Why the goal was given up, if it was.
    pub failure: Option<GoalFailure>,
    /// The believed pose at `end_s`.
    pub believed: Pose2,
    /// The true pose at `end_s`.
    pub truth: Pose2,
    /// The planned path (world metres), from the believed start to the goal.
    pub planned: Vec<P2>,
    /// Its length, metres.
    pub planned_length_m: f64,
    /// Length of the true path driven for this goal, metres.
    pub driven_length_m: f64,
    /// Chassis contacts with walls or boxes that began during this goal (Rapier contacts).
    pub collisions: u64,
    /// Least distance of the true robot centre to an obstacle, less the footprint radius,
    /// over this goal, metres (negative: the footprint overlapped an obstacle).
    pub min_clearance_m: f64,
}

impl GoalRecord {
    /// Distance of the true position at `end_s` from the goal, metres.
    pub fn goal_error_m(&self) -> f64 {
        (self.truth.x_m - self.goal.0).hypot(self.truth.y_m - self.goal.1)
    }

    /// Arrived, and truly within the tolerance.
    pub fn success(&self) -> bool {
        self.arrived && self.goal_error_m() <= self.tolerance_m
    }
}
