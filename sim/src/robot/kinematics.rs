//! Exact ideal differential-drive kinematics (thesis §2.3, Eq 2.23–2.30).
//!
//! With wheel ground speeds v_L, v_R and track l_r: ω = (v_R − v_L)/l_r (Eq 2.26), turning
//! radius r = l_r (v_L + v_R) / (2 (v_R − v_L)) (Eq 2.25), ICC = (x − r sin θ, y + r cos θ)
//! (Eq 2.27); the pose rotates by Δθ = ω Δt about the ICC (Eq 2.28–2.30). Special cases:
//! v_L = v_R is a straight line (r infinite, handled without dividing by zero), v_L = −v_R an
//! in-place rotation (r = 0). Frames: world x forward, y left; θ counter-clockwise from x.

/// A planar pose in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose2 {
    /// x, metres.
    pub x_m: f64,
    /// y, metres.
    pub y_m: f64,
    /// Heading θ, radians (not wrapped: accumulates over turns).
    pub theta_rad: f64,
}

/// Turning angles below this (radians) are treated as a straight segment.
const STRAIGHT_EPS_RAD: f64 = 1e-12;

/// Body twist of Eq 2.26: (forward speed v = (v_L + v_R)/2, yaw rate ω = (v_R − v_L)/l_r).
pub fn body_twist(v_left_mps: f64, v_right_mps: f64, track_m: f64) -> (f64, f64) {
    (
        0.5 * (v_left_mps + v_right_mps),
        (v_right_mps - v_left_mps) / track_m,
    )
}

/// Wheel ground speeds (v_L, v_R) producing the body twist (v, ω): inverse of Eq 2.26.
pub fn wheel_speeds(v_mps: f64, omega_radps: f64, track_m: f64) -> (f64, f64) {
    let h = 0.5 * omega_radps * track_m;
    (v_mps - h, v_mps + h)
}

/// Exact pose after the left and right wheels roll `dl_m` and `dr_m` along the ground at
/// constant speeds (Eq 2.25–2.30). Covers every case without dividing by zero.
pub fn arc_update(pose: Pose2, dl_m: f64, dr_m: f64, track_m: f64) -> Pose2 {
    let dtheta = (dr_m - dl_m) / track_m; // ω Δt, Eq 2.26
    let (s, c) = pose.theta_rad.sin_cos();
    if dtheta.abs() < STRAIGHT_EPS_RAD {
        // v_L = v_R: no rotation, a straight segment of length d.
        let d = 0.5 * (dl_m + dr_m);
        return Pose2 {
            x_m: pose.x_m + d * c,
            y_m: pose.y_m + d * s,
            theta_rad: pose.theta_rad + dtheta,
        };
    }
    // Eq 2.25 (distances in place of speeds: the common Δt cancels). r = 0 when dl = −dr.
    let r = track_m * (dl_m + dr_m) / (2.0 * (dr_m - dl_m));
    // Eq 2.27: instantaneous centre of curvature.
    let icc_x = pose.x_m - r * s;
    let icc_y = pose.y_m + r * c;
    // Eq 2.28–2.30: translate the ICC to the origin, rotate by Δθ, translate back.
    let (sd, cd) = dtheta.sin_cos();
    let px = pose.x_m - icc_x;
    let py = pose.y_m - icc_y;
    Pose2 {
        x_m: cd * px - sd * py + icc_x,
        y_m: sd * px + cd * py + icc_y,
        theta_rad: pose.theta_rad + dtheta,
    }
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let t = a.rem_euclid(std::f64::consts::TAU);
    if t > std::f64::consts::PI {
        t - std::f64::consts::TAU
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn twist_roundtrip() {
        let (vl, vr) = wheel_speeds(0.3, -0.7, 0.2);
        let (v, w) = body_twist(vl, vr, 0.2);
        assert!((v - 0.3).abs() < 1e-15 && (w + 0.7).abs() < 1e-15);
    }

    #[test]
    fn pivot_about_stationary_wheel() {
        // v_L = 0: the robot rotates about its left wheel (thesis special case 3).
        let p0 = Pose2 {
            x_m: 1.0,
            y_m: 2.0,
            theta_rad: 0.3,
        };
        let track = 0.2;
        let dr = track * PI / 2.0; // quarter turn about the left wheel
        let p = arc_update(p0, 0.0, dr, track);
        let wheel = (
            p0.x_m - 0.1 * p0.theta_rad.sin(),
            p0.y_m + 0.1 * p0.theta_rad.cos(),
        );
        let dist = ((p.x_m - wheel.0).powi(2) + (p.y_m - wheel.1).powi(2)).sqrt();
        assert!((dist - 0.1).abs() < 1e-12);
        assert!((p.theta_rad - (0.3 + PI / 2.0)).abs() < 1e-12);
    }

    #[test]
    fn wrap() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI / 2.0 - 2.0 * PI) + PI / 2.0).abs() < 1e-12);
    }
}
