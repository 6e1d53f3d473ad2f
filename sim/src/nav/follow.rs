//! The `Navigate` step's executor: plan to each goal from the believed pose, then follow the
//! plan with the chosen [`crate::spec::motion::Controller`], steering on the believed pose only.
//!
//! Turn-then-drive (thesis Eq 2.24, 2.30), as the `Waypoints` step: turn in place (v_L = −v_R)
//! until the bearing error e = wrap(atan2(Δy, Δx) − θ) to the next vertex is within 0.5° or
//! changes sign, then drive with the heading feedback ω = 1.5·e (updated at 10 Hz) until the
//! believed position passes the vertex along the leg direction. Pure pursuit: after the same
//! first turn, κ = 2·y_L / (x_L² + y_L²) toward the point L ahead along the path (x_L, y_L in
//! the body frame), ω = v·κ, each wheel v ∓ ω·l/2 clamped to [0, 2v]. A goal is arrived when the
//! believed position passes the goal along the last leg. An Ackermann car
//! ([`Navigator::with_car`]) cannot turn in place: it sets off along the plan at once and
//! follows it by pure pursuit on the bicycle model ([`super::car`]), both wheels at the step's
//! speed and the steering δ = atan(2 L sin α / ℓd) toward the point ℓd ahead on the plan, the
//! last arc ending on the goal; it has arrived when the goal comes abeam within the tolerance
//! ([`super::car::GoalPass`]). The step's parameters and events are in [`super::step`].
//! Frames: world x forward, y left.

use super::steer::{heading_feedback_rpms, Geometry, LEG_STEER_PERIOD_S};
use crate::robot::kinematics::{wrap_angle, Pose2};
use crate::spec::P2;

use super::car::{pursuit_target, to_body, CarGeometry, GoalPass};
use super::map::Grid;
use super::planner::{plan, point_along, polyline_length};
pub use super::step::{goal_time_limit_s, plan_bounds, KnownMap, NavEvent, NavSpec};
use super::GoalFailure;
use crate::spec::motion::{Controller, PoseSource};

/// In-place turns end within this bearing error, radians (0.5°, as `Waypoints`).
const TURN_TOL_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;

#[derive(Debug, Clone, PartialEq)]
enum Phase {
    /// Plan to the current goal at the next command.
    Plan,
    /// In-place turn toward `path[vertex]`, in direction `sign`.
    Turn { sign: f64 },
    /// Straight leg (turn-then-drive) or pursuit (pure pursuit) toward `path[vertex]`.
    Drive,
}

/// The executor of one `Navigate` step.
#[derive(Debug, Clone, PartialEq)]
pub struct Navigator {
    spec: NavSpec,
    goal: usize,
    phase: Phase,
    grid: Option<Grid>,
    path: Vec<P2>,
    vertex: usize,
    deadline_s: f64,
    next_steer_s: f64,
    cmd: (f64, f64),
    /// An Ackermann car's geometry (`None`: a differential drive).
    car: Option<CarGeometry>,
    /// The car's steering set point, radians.
    steer_rad: f64,
    /// A car's approach to its goal.
    goal_pass: GoalPass,
}

impl Navigator {
    /// An executor for `spec`.
    pub fn new(spec: NavSpec) -> Self {
        Navigator {
            spec,
            goal: 0,
            phase: Phase::Plan,
            grid: None,
            path: Vec::new(),
            vertex: 0,
            deadline_s: f64::INFINITY,
            next_steer_s: f64::NEG_INFINITY,
            cmd: (0.0, 0.0),
            car: None,
            steer_rad: 0.0,
            goal_pass: GoalPass::default(),
        }
    }

    /// The same executor for an Ackermann car (`Some`) or a differential drive (`None`). A car
    /// follows by pure pursuit on the bicycle model (the step's controller must be
    /// [`Controller::PurePursuit`]; the scenario's validation says so).
    pub fn with_car(mut self, car: Option<CarGeometry>) -> Self {
        self.car = car;
        self
    }

    /// An Ackermann car's steering set point now, radians (0 for a differential drive).
    pub fn steer_rad(&self) -> f64 {
        self.steer_rad
    }

    /// The pose source of the step.
    pub fn on(&self) -> PoseSource {
        self.spec.on
    }

    fn speed_mps(&self, geom: &Geometry) -> f64 {
        self.spec.rpm / 60.0 * std::f64::consts::PI * geom.wheel_diameter_m
    }

    /// Wheel set points (left, right) in RPM at `t_s` for the believed pose `pose`, or `None`
    /// when every goal has been handled. Events go to `events`.
    pub fn command(
        &mut self,
        t_s: f64,
        pose: Pose2,
        geom: &Geometry,
        map: &KnownMap,
        events: &mut Vec<NavEvent>,
    ) -> Option<(f64, f64)> {
        loop {
            if self.goal >= self.spec.goals.len() {
                return None;
            }
            match self.phase {
                Phase::Plan => self.start_goal(t_s, pose, geom, map, events),
                _ if t_s > self.deadline_s => {
                    self.end_goal(Some(GoalFailure::Timeout), pose, events);
                }
                Phase::Turn { sign } => {
                    let e = self.bearing_error(pose);
                    if e.abs() <= TURN_TOL_RAD || e * sign < 0.0 {
                        self.phase = Phase::Drive;
                        self.next_steer_s = f64::NEG_INFINITY;
                        continue;
                    }
                    return Some((-sign * self.spec.rpm, sign * self.spec.rpm));
                }
                Phase::Drive => {
                    if self.passed(pose) || self.car_at_goal(pose) {
                        self.vertex += 1;
                        if self.vertex >= self.path.len() {
                            self.end_goal(None, pose, events);
                            continue;
                        }
                        if self.spec.controller == Controller::TurnThenDrive && self.car.is_none() {
                            self.begin_turn(pose);
                            continue;
                        }
                    }
                    if t_s >= self.next_steer_s - 1e-9 {
                        self.next_steer_s = t_s + LEG_STEER_PERIOD_S;
                        self.cmd = match (self.spec.controller, self.car) {
                            (Controller::PurePursuit { lookahead_m }, Some(car)) => {
                                self.steer_rad = self.car_pursuit(pose, lookahead_m, &car);
                                (self.spec.rpm, self.spec.rpm)
                            }
                            (Controller::TurnThenDrive, _) => {
                                heading_feedback_rpms(self.spec.rpm, self.bearing_error(pose), geom)
                            }
                            (Controller::PurePursuit { lookahead_m }, None) => {
                                self.pursuit(pose, lookahead_m, geom)
                            }
                        };
                    }
                    return Some(self.cmd);
                }
            }
        }
    }

    fn start_goal(
        &mut self,
        t_s: f64,
        pose: Pose2,
        geom: &Geometry,
        map: &KnownMap,
        events: &mut Vec<NavEvent>,
    ) {
        let from = (pose.x_m, pose.y_m);
        let to = self.spec.goals[self.goal];
        if self.grid.is_none() {
            let bounds = plan_bounds(map, &self.spec, from);
            let inflate = map.footprint_m + self.spec.margin_m;
            self.grid = Grid::build(&map.obstacles, bounds, self.spec.cell_m, inflate).ok();
        }
        let Some(path) = self.grid.as_ref().and_then(|g| plan(g, from, to).ok()) else {
            events.push(self.started(Vec::new()));
            self.end_goal(Some(GoalFailure::NoPath), pose, events);
            return;
        };
        // A car turns on circles of at least R_min: half a turn per vertex is π R_min of travel,
        // which the limit's π/2 · track of an in-place turn becomes with track 2 R_min.
        let turn_track_m = self
            .car
            .map_or(geom.track_m, |c| 2.0 * c.min_turn_radius_m());
        self.deadline_s = t_s
            + goal_time_limit_s(
                path.length_m,
                path.points.len(),
                self.speed_mps(geom),
                turn_track_m,
            );
        events.push(self.started(path.points.clone()));
        self.path = path.points;
        self.vertex = 1;
        if self.path.len() < 2 || polyline_length(&self.path) < 1e-3 {
            self.end_goal(None, pose, events);
            return;
        }
        if self.car.is_some() {
            self.goal_pass = GoalPass::default();
            self.phase = Phase::Drive;
            self.next_steer_s = f64::NEG_INFINITY;
        } else {
            self.begin_turn(pose);
        }
    }

    fn started(&self, planned: Vec<P2>) -> NavEvent {
        NavEvent::Started {
            index: self.goal,
            goal: self.spec.goals[self.goal],
            tolerance_m: self.spec.tolerance_m,
            on: self.spec.on,
            planned,
        }
    }

    fn begin_turn(&mut self, pose: Pose2) {
        let e = self.bearing_error(pose);
        self.phase = if e.abs() <= TURN_TOL_RAD {
            self.next_steer_s = f64::NEG_INFINITY;
            Phase::Drive
        } else {
            Phase::Turn { sign: e.signum() }
        };
    }

    fn end_goal(&mut self, failure: Option<GoalFailure>, pose: Pose2, events: &mut Vec<NavEvent>) {
        events.push(NavEvent::Ended {
            index: self.goal,
            failure,
            believed: pose,
        });
        self.goal += 1;
        self.phase = Phase::Plan;
        self.deadline_s = f64::INFINITY;
    }

    /// Bearing error to the current vertex, radians.
    fn bearing_error(&self, pose: Pose2) -> f64 {
        let p = self.path[self.vertex.min(self.path.len() - 1)];
        wrap_angle((p.1 - pose.y_m).atan2(p.0 - pose.x_m) - pose.theta_rad)
    }

    /// True when the believed position has passed the current vertex along its leg (for a
    /// car, every vertex but the goal: see [`GoalPass`]).
    fn passed(&self, pose: Pose2) -> bool {
        if self.car.is_some() && self.vertex + 1 == self.path.len() {
            return false;
        }
        let (a, b) = (self.path[self.vertex - 1], self.path[self.vertex]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        (b.0 - pose.x_m) * dx + (b.1 - pose.y_m) * dy <= 0.0
    }

    /// Pure pursuit set points toward the path point `lookahead_m` beyond the believed
    /// position's projection on the current leg.
    fn pursuit(&self, pose: Pose2, lookahead_m: f64, geom: &Geometry) -> (f64, f64) {
        let (a, b) = (self.path[self.vertex - 1], self.path[self.vertex]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = dx.hypot(dy).max(1e-12);
        let s = (((pose.x_m - a.0) * dx + (pose.y_m - a.1) * dy) / len).clamp(0.0, len);
        let target = point_along(&self.path[self.vertex - 1..], s + lookahead_m);
        let (sn, cs) = pose.theta_rad.sin_cos();
        let (rx, ry) = (target.0 - pose.x_m, target.1 - pose.y_m);
        let (xl, yl) = (cs * rx + sn * ry, -sn * rx + cs * ry);
        let d2 = (xl * xl + yl * yl).max(1e-12);
        let v = self.speed_mps(geom);
        let omega = v * 2.0 * yl / d2;
        let dv = (0.5 * omega * geom.track_m).clamp(-v, v);
        let d_rpm = dv / (std::f64::consts::PI * geom.wheel_diameter_m) * 60.0;
        (self.spec.rpm - d_rpm, self.spec.rpm + d_rpm)
    }
}

impl Navigator {
    /// A car's arrival on the last leg ([`super::car::GoalPass`]).
    fn car_at_goal(&mut self, pose: Pose2) -> bool {
        let (Some(_), Controller::PurePursuit { lookahead_m }) = (self.car, self.spec.controller)
        else {
            return false;
        };
        let last = self.vertex + 1 == self.path.len();
        last && self.goal_pass.update(
            self.path[self.vertex],
            pose,
            lookahead_m,
            self.spec.tolerance_m,
        )
    }

    /// A car's steering toward the point `lookahead_m` beyond the believed position's
    /// projection on the current leg ([`super::car::pursuit_target`]).
    fn car_pursuit(&self, pose: Pose2, lookahead_m: f64, car: &CarGeometry) -> f64 {
        let rest = &self.path[self.vertex - 1..];
        let (x, y) = to_body(pose, pursuit_target(rest, pose, lookahead_m));
        car.pursuit_steer_rad(x, y)
    }
}

/// The believed pose between two SLAM estimates: the last estimate `slam` (taken when the
/// odometry read `odom_then`) moved by the odometry increment since, expressed in its body frame:
/// slam ⊕ (odom_then⁻¹ ⊕ odom_now).
pub fn propagate(slam: Pose2, odom_then: Pose2, odom_now: Pose2) -> Pose2 {
    let (s0, c0) = odom_then.theta_rad.sin_cos();
    let (dx, dy) = (odom_now.x_m - odom_then.x_m, odom_now.y_m - odom_then.y_m);
    let (lx, ly) = (c0 * dx + s0 * dy, -s0 * dx + c0 * dy);
    let (s1, c1) = slam.theta_rad.sin_cos();
    Pose2 {
        x_m: slam.x_m + c1 * lx - s1 * ly,
        y_m: slam.y_m + s1 * lx + c1 * ly,
        theta_rad: slam.theta_rad + (odom_now.theta_rad - odom_then.theta_rad),
    }
}

#[cfg(test)]
#[path = "follow_tests.rs"]
mod tests;
