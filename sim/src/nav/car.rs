//! Pure pursuit on the bicycle model: how an Ackermann car (thesis §2.2) follows a planned path,
//! since it cannot turn in place.
//!
//! Reference point: the rear-axle midpoint, as the bicycle model's (θ̇ = v tan δ / L). For a
//! target point T at distance d and bearing α in the body frame (x_T = d cos α ahead,
//! y_T = d sin α to the left), the circle through the rear axle tangent to the heading that
//! passes through T has curvature κ = 2 y_T / d² = 2 sin α / d (Coulter, "Implementation of the
//! Pure Pursuit Path Tracking Algorithm", CMU-RI-TR-92-01, 1992), so the steering angle is
//! δ = atan(L κ) = atan(2 L sin α / d), clamped to ±δ_max; the servo's rate limit is the
//! simulation's (`crate::robot::ackermann`). With d the look-ahead ℓd this is the textbook
//! law.
//!
//! The car's tightest circle has radius R_min = L / tan δ_max. A target with |κ| > κ_max =
//! 1/R_min lies inside the full-lock circle on its side, and no forward arc reaches it. These
//! rules make the car drive a wider path instead of circling for ever:
//! - target behind (x_T ≤ 0) and inside the full-lock circle: drive straight (δ = 0) until it
//!   is outside (the circle moves with the car, a fixed point leaves it within 2 R_min);
//! - target behind and outside it: full lock toward its side (y_T ≥ 0: left), which brings it
//!   ahead on an arc that still reaches it;
//! - target ahead: the clamped law above (a target inside the circle ahead turns behind under
//!   full lock, and the first rule takes over).
//!
//! The target ([`pursuit_target`]) is the point ℓd beyond the car's projection on its current
//! leg, the path continued along the leg's line before the last leg and stopping at the goal on
//! it, so that the last arc ends on the goal; the car has arrived ([`GoalPass`]) when the goal,
//! ahead within ℓd at the previous command, is abeam or behind within the tolerance to the side.
//! With ℓd ≥ 2 R_min every point at distance ℓd is outside both full-lock circles (|κ| =
//! 2 |sin α| / ℓd ≤ 1/R_min), so the last arc is always feasible; a shorter ℓd tracks the plan
//! more tightly. These manoeuvres are not checked against the map: the plan's inflation
//! (footprint + margin) is all the clearance they get.
//!
//! Frames: world x forward, y left; δ > 0 steers left; metres, radians.

use super::planner::point_along;
use crate::robot::kinematics::Pose2;
use crate::spec::P2;

/// What the car's path follower knows of the vehicle: wheelbase and steering limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarGeometry {
    /// Wheelbase L, metres (> 0).
    pub wheelbase_m: f64,
    /// Steering limit δ_max, radians (0 < δ_max < π/2).
    pub max_steer_rad: f64,
}

impl CarGeometry {
    /// The radius of the tightest circle of the rear axle, L / tan δ_max, metres.
    pub fn min_turn_radius_m(&self) -> f64 {
        self.wheelbase_m / self.max_steer_rad.tan()
    }

    /// The steering angle toward a target at (`x_m`, `y_m`) in the body frame (rear axle at the
    /// origin, x forward, y left), radians within ±δ_max, by the rules of the module doc.
    pub fn pursuit_steer_rad(&self, x_m: f64, y_m: f64) -> f64 {
        let d2 = (x_m * x_m + y_m * y_m).max(1e-12);
        let kappa = 2.0 * y_m / d2;
        let kappa_max = 1.0 / self.min_turn_radius_m();
        if x_m <= 0.0 {
            if kappa.abs() > kappa_max {
                return 0.0;
            }
            let side = if y_m >= 0.0 { 1.0 } else { -1.0 };
            return side * self.max_steer_rad;
        }
        (self.wheelbase_m * kappa)
            .atan()
            .clamp(-self.max_steer_rad, self.max_steer_rad)
    }
}

/// The point at arc length `s` along a polyline, continued beyond its end along the last leg
/// (so that a pursuit target short of the goal keeps the car on the leg's line).
pub fn point_along_extended(pts: &[P2], s: f64) -> P2 {
    super::planner::point_at(pts, s, true)
}

/// World point `p` in the body frame of `pose` (x forward, y left), metres.
pub fn to_body(pose: Pose2, p: P2) -> (f64, f64) {
    let (sn, cs) = pose.theta_rad.sin_cos();
    let (rx, ry) = (p.0 - pose.x_m, p.1 - pose.y_m);
    (cs * rx + sn * ry, -sn * rx + cs * ry)
}

/// The pursuit target on `rest`, the plan from the current leg's start vertex on: the point
/// `lookahead_m` beyond the projection of `pose` on that leg. Before the last leg the path is
/// continued along each leg's line ([`point_along_extended`]); on the last leg the target stops
/// at the goal, so that the pursuit arc ends on it.
pub fn pursuit_target(rest: &[P2], pose: Pose2, lookahead_m: f64) -> P2 {
    let (a, b) = (rest[0], rest[rest.len().min(2) - 1]);
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len = dx.hypot(dy).max(1e-12);
    let s = (((pose.x_m - a.0) * dx + (pose.y_m - a.1) * dy) / len).clamp(0.0, len);
    if rest.len() <= 2 {
        point_along(rest, s + lookahead_m)
    } else {
        point_along_extended(rest, s + lookahead_m)
    }
}

/// A car's arrival at its goal: the goal was ahead within the look-ahead at the previous
/// command and is now abeam or behind (x ≤ 0 in the believed body frame) within the tolerance
/// to the side, so the car has just passed its closest approach. A wider miss is no arrival:
/// the pursuit rules ([`CarGeometry::pursuit_steer_rad`]) bring the car round again.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GoalPass {
    ahead: bool,
}

impl GoalPass {
    /// One command at the believed `pose`: true when the car has just arrived at `goal`.
    pub fn update(&mut self, goal: P2, pose: Pose2, lookahead_m: f64, tolerance_m: f64) -> bool {
        let (x, y) = to_body(pose, goal);
        let arrived = self.ahead && x <= 0.0 && y.abs() <= tolerance_m;
        self.ahead = x > 0.0 && x.hypot(y) <= lookahead_m;
        arrived
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn car() -> CarGeometry {
        CarGeometry {
            wheelbase_m: 0.25,
            max_steer_rad: 30f64.to_radians(),
        }
    }

    #[test]
    fn steering_is_the_pure_pursuit_law_on_the_bicycle_model() {
        let c = car();
        assert!((c.min_turn_radius_m() - 0.25 / 30f64.to_radians().tan()).abs() < 1e-15);
        // α = 10° at ℓd = 0.5 m: δ = atan(2 L sin α / ℓd).
        let (ld, a) = (0.5f64, 10f64.to_radians());
        let d = c.pursuit_steer_rad(ld * a.cos(), ld * a.sin());
        let want = (2.0 * 0.25 * a.sin() / ld).atan();
        assert!((d - want).abs() < 1e-12, "{d} vs {want}");
        // Its arc passes through the target: the circle of radius L / tan δ centred on the left.
        let r = 0.25 / d.tan();
        let (x, y) = (ld * a.cos(), ld * a.sin());
        assert!((x.hypot(y - r) - r).abs() < 1e-12);
        // Right turns mirror; straight ahead is δ = 0.
        assert!((c.pursuit_steer_rad(x, -y) + d).abs() < 1e-15);
        assert_eq!(c.pursuit_steer_rad(1.0, 0.0), 0.0);
        // Clamped at δ_max: a target 60° off at 0.3 m asks for atan(2·0.25·sin 60°/0.3) = 55°.
        let t = 60f64.to_radians();
        assert_eq!(
            c.pursuit_steer_rad(0.3 * t.cos(), 0.3 * t.sin()),
            c.max_steer_rad
        );
    }

    #[test]
    fn targets_behind_widen_the_path() {
        let c = car();
        let r = c.min_turn_radius_m();
        // Behind and inside the left full-lock circle (centre (0, R)): straight on.
        assert_eq!(c.pursuit_steer_rad(-0.05, 0.3), 0.0);
        assert!((-0.05f64).hypot(0.3 - r) < r);
        // Behind and outside it: full lock toward its side; dead behind turns left.
        assert_eq!(c.pursuit_steer_rad(-1.0, 0.3), c.max_steer_rad);
        assert_eq!(c.pursuit_steer_rad(-1.0, -0.3), -c.max_steer_rad);
        assert_eq!(c.pursuit_steer_rad(-1.0, 0.0), c.max_steer_rad);
    }

    #[test]
    fn a_goal_is_arrived_at_its_closest_approach_and_not_on_a_wide_miss() {
        let mut pass = GoalPass::default();
        let at = |x: f64, y: f64| Pose2 {
            x_m: x,
            y_m: y,
            theta_rad: 0.0,
        };
        // Beside at the start (never seen ahead): no arrival.
        assert!(!pass.update((0.0, 0.3), at(0.0, 0.0), 0.45, 0.02));
        let mut pass = GoalPass::default();
        assert!(!pass.update((1.0, 0.0), at(0.7, 0.01), 0.45, 0.02));
        assert!(!pass.update((1.0, 0.0), at(0.99, 0.01), 0.45, 0.02));
        assert!(pass.update((1.0, 0.0), at(1.001, 0.01), 0.45, 0.02));
        // Passed 5 cm to the side with a 2 cm tolerance: it goes round again.
        let mut pass = GoalPass::default();
        assert!(!pass.update((1.0, 0.0), at(0.9, 0.05), 0.45, 0.02));
        assert!(!pass.update((1.0, 0.0), at(1.01, 0.05), 0.45, 0.02));
    }

    #[test]
    fn the_extended_polyline_continues_the_last_leg() {
        let p = [(0.0, 0.0), (1.0, 0.0), (1.0, 2.0)];
        assert_eq!(point_along_extended(&p, 0.5), (0.5, 0.0));
        assert_eq!(point_along_extended(&p, 2.0), (1.0, 1.0));
        assert_eq!(point_along_extended(&p, 3.5), (1.0, 2.5));
        assert_eq!(point_along_extended(&[(1.0, 1.0)], 3.0), (1.0, 1.0));
    }
}
