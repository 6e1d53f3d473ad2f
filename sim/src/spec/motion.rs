//! The `motion:` section: the script of steps the robot's controller executes in order (drive,
//! straight, turn, arc, waypoints, navigate, steer, kidnap, blackout, wait, repeat), and the
//! `Navigate` step's vocabulary (which pose it steers on, which path follower).
//!
//! Frames and units: world x forward, y left; metres, degrees (positive = counter-clockwise),
//! RPM, seconds. The executor is [`crate::motion`], navigation [`crate::nav`].

use serde::{Deserialize, Serialize};

use super::P2;

/// One step of the motion script.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum MotionStep {
    /// Fixed wheel set points for a duration.
    Drive {
        /// Left wheel set point, RPM (signed).
        left_rpm: f64,
        /// Right wheel set point, RPM (signed).
        right_rpm: f64,
        /// Duration, seconds.
        seconds: f64,
    },
    /// Straight line of `metres` (negative = backwards) with both wheels at `rpm`.
    Straight {
        /// Distance, metres.
        metres: f64,
        /// Wheel speed, RPM (> 0).
        rpm: f64,
    },
    /// In-place rotation (positive = counter-clockwise).
    Turn {
        /// Angle, degrees.
        degrees: f64,
        /// Wheel speed magnitude, RPM (> 0).
        rpm: f64,
    },
    /// Forward arc of radius `radius_m` through `degrees` (positive = left).
    Arc {
        /// Radius of the path of the axle midpoint, metres (> 0).
        radius_m: f64,
        /// Angle turned, degrees.
        degrees: f64,
        /// Speed of the axle midpoint expressed as wheel RPM (> 0).
        rpm: f64,
    },
    /// Visit world points in order: turn in place toward each, then drive straight to it.
    Waypoints {
        /// Points, metres (world frame, as dead-reckoned by the robot from its start pose).
        points: Vec<P2>,
        /// Wheel speed, RPM (> 0).
        rpm: f64,
    },
    /// Plan a collision-free path on the known map to each goal in turn and follow it, steering
    /// on the pose `on` names; see [`crate::nav`].
    Navigate {
        /// Goals, world metres (at most [`crate::nav::MAX_GOALS`]).
        goals: Vec<P2>,
        /// A goal is a success when the true position is within this of it when the robot
        /// believes it has arrived, metres (> 0).
        tolerance_m: f64,
        /// Wheel speed, RPM (> 0).
        rpm: f64,
        /// The pose the controller steers on.
        on: PoseSource,
        /// Path follower (default: turn-then-drive, as the thesis).
        #[serde(default)]
        controller: Controller,
        /// Clearance the planner keeps beyond the footprint radius, metres (≥ 0; default 0.08).
        #[serde(default = "default_margin_m")]
        margin_m: f64,
        /// Planning grid cell, metres (default 0.02).
        #[serde(default = "default_cell_m")]
        cell_m: f64,
    },
    /// Ackermann vehicles only: steer toward `steer_deg` (the servo is rate-limited; + = left)
    /// and drive the rear axle at `rpm` for `seconds` (bicycle model, [`crate::robot::ackermann`]).
    Steer {
        /// Steering angle set point, degrees (|δ| ≤ the vehicle's `max_steer_deg`).
        steer_deg: f64,
        /// Rear wheel speed set point, RPM (signed).
        rpm: f64,
        /// Duration, seconds.
        seconds: f64,
    },
    /// Teleport the robot to `to` = (x metres, y metres, θ degrees), world frame, in no time.
    /// The body jumps (physics), the wheels do not turn: the encoders and the robot's tick
    /// odometry see no motion, and nothing tells the SLAM.
    Kidnap {
        /// Target pose (x_m, y_m, θ_deg).
        to: (f64, f64, f64),
    },
    /// Stand still (both wheel set points 0) for `seconds` while the camera sees black: every
    /// frame captured during the step is all zeros.
    Blackout {
        /// Duration, seconds (0 < s ≤ [`crate::scenario::MAX_BLACKOUT_S`]).
        seconds: f64,
    },
    /// Stand still.
    Wait {
        /// Duration, seconds.
        seconds: f64,
    },
    /// Repeat a block of steps.
    Repeat {
        /// Number of repetitions.
        times: u32,
        /// The block.
        steps: Vec<MotionStep>,
    },
}

fn default_margin_m() -> f64 {
    0.08
}

fn default_cell_m() -> f64 {
    0.02
}

/// Which pose the controller steers on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub enum PoseSource {
    /// The estimate of the SLAM under test, given by the harness each frame and propagated
    /// between frames with the robot's own encoder increments (without a harness: `Ticks`).
    Slam,
    /// The dead reckoning of the estimator under test (Eq 2.30 on the noisy encoder readings
    /// the SLAM is given: its per-frame odometry), fed back and propagated between frames
    /// exactly as `Slam` (without a harness: `Ticks`).
    Odometry,
    /// The robot's own controller dead reckoning of its exact tick counts (Eq 2.30, nominal
    /// geometry), as the `Waypoints` step steers.
    Ticks,
    /// The ground-truth pose (a perfect localiser: the reference).
    Truth,
}

/// How the robot follows a planned path.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, Default)]
pub enum Controller {
    /// The thesis's way (Eq 2.24, 2.30): turn in place toward the next path vertex, then drive
    /// straight to it with heading feedback, as the `Waypoints` step does.
    #[default]
    TurnThenDrive,
    /// Pure pursuit: curvature κ = 2·y_L / L² toward the path point `lookahead_m` ahead, with
    /// y_L its lateral offset in the body frame; an in-place turn first when the path starts
    /// behind the robot.
    PurePursuit {
        /// Look-ahead distance L along the path, metres (> 0).
        lookahead_m: f64,
    },
}
