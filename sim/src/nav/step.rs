//! The parameters of one `Navigate` step ([`NavSpec`]), the map it plans on ([`KnownMap`]),
//! its planning area and time limit per goal, and what its executor tells the simulation
//! ([`NavEvent`]). Frames: world x forward, y left; metres, seconds.

use crate::robot::kinematics::Pose2;
use crate::spec::P2;

use super::map::ObstacleMap;
use super::GoalFailure;
use crate::spec::motion::{Controller, PoseSource};

/// The parameters of one `Navigate` step.
#[derive(Debug, Clone, PartialEq)]
pub struct NavSpec {
    /// Goals in order, world metres.
    pub goals: Vec<P2>,
    /// Success radius of a goal, metres.
    pub tolerance_m: f64,
    /// Wheel speed, RPM.
    pub rpm: f64,
    /// The pose the controller steers on.
    pub on: PoseSource,
    /// Path follower.
    pub controller: Controller,
    /// Clearance kept beyond the footprint when planning, metres.
    pub margin_m: f64,
    /// Planning grid cell, metres.
    pub cell_m: f64,
}

/// The map a navigating robot knows: obstacles and the robot's footprint radius.
#[derive(Debug, Clone, PartialEq)]
pub struct KnownMap {
    /// Walls and boxes.
    pub obstacles: ObstacleMap,
    /// Footprint radius, metres.
    pub footprint_m: f64,
}

/// The planning area: the obstacles' bounding box joined with the start and the goals, grown by
/// the inflation radius and two cells.
pub fn plan_bounds(map: &KnownMap, spec: &NavSpec, start: P2) -> (P2, P2) {
    let pad = map.footprint_m + spec.margin_m + 2.0 * spec.cell_m;
    let first = (start, start);
    let ((lx, ly), (hx, hy)) = spec
        .goals
        .iter()
        .chain(
            map.obstacles
                .bounds()
                .as_ref()
                .map(|b| [b.0, b.1])
                .iter()
                .flatten(),
        )
        .fold(first, |(lo, hi), p| {
            (
                (lo.0.min(p.0), lo.1.min(p.1)),
                (hi.0.max(p.0), hi.1.max(p.1)),
            )
        });
    ((lx - pad, ly - pad), (hx + pad, hy + pad))
}

/// Time allowed for one goal, seconds: 30 s plus four times the nominal time of the plan (its
/// length and a half turn per vertex at the step's speed).
pub fn goal_time_limit_s(path_len_m: f64, vertices: usize, speed_mps: f64, track_m: f64) -> f64 {
    let turns = vertices as f64 * std::f64::consts::FRAC_PI_2 * track_m;
    30.0 + 4.0 * (path_len_m + turns) / speed_mps
}

/// What the executor tells the simulation.
#[derive(Debug, Clone, PartialEq)]
pub enum NavEvent {
    /// The robot set off for goal `index` on `planned` (empty when no path was found).
    Started {
        /// Goal index within the step.
        index: usize,
        /// The goal, world metres.
        goal: P2,
        /// The step's tolerance, metres.
        tolerance_m: f64,
        /// The step's pose source.
        on: PoseSource,
        /// The planned path, world metres.
        planned: Vec<P2>,
    },
    /// The robot believes it has arrived (`None`) or gave up (`Some`).
    Ended {
        /// Goal index within the step.
        index: usize,
        /// Why it gave up, if it did.
        failure: Option<GoalFailure>,
        /// The believed pose at that instant.
        believed: Pose2,
    },
}
