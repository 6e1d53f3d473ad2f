//! The robot's nominal geometry and the heading feedback of straight legs, shared by the
//! `Waypoints` and `Navigate` steps: commanded yaw rate ω = 1.5·e for a bearing error e (clamped
//! to ±0.5 rad), turned into wheel set points v ∓ ω·l/2 (Eq 2.26 inverted) with the offset at
//! most half the speed, in RPM of the nominal wheel. Frames: θ counter-clockwise from world x.

/// Nominal robot geometry the controller believes in (it does not know the true wheel radii).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// Nominal wheel diameter, metres.
    pub wheel_diameter_m: f64,
    /// Track, metres.
    pub track_m: f64,
    /// Encoder ticks per wheel turn.
    pub ticks_per_rev: f64,
}

impl Geometry {
    /// Ticks for a wheel ground distance, per the nominal geometry.
    pub fn ticks_for(&self, metres: f64) -> f64 {
        metres / (std::f64::consts::PI * self.wheel_diameter_m) * self.ticks_per_rev
    }
    /// Wheel ground distance of a tick count, per the nominal geometry.
    pub fn metres_for(&self, ticks: f64) -> f64 {
        ticks / self.ticks_per_rev * std::f64::consts::PI * self.wheel_diameter_m
    }
}

/// Heading-feedback gain of waypoint legs: commanded yaw rate = gain · bearing error, 1/s.
const LEG_HEADING_GAIN: f64 = 1.5;
/// Steering update period of waypoint legs, seconds (the controller rate).
pub const LEG_STEER_PERIOD_S: f64 = 0.1;

/// Wheel set points of a leg with heading feedback: commanded yaw rate ω = gain·err (err clamped
/// to ±0.5 rad), as a wheel offset ω·l/2 of at most half the speed, in RPM of the nominal wheel.
pub fn heading_feedback_rpms(rpm: f64, err: f64, geom: &Geometry) -> (f64, f64) {
    let err = err.clamp(-0.5, 0.5);
    let v = rpm / 60.0 * std::f64::consts::PI * geom.wheel_diameter_m;
    let dv = (LEG_HEADING_GAIN * err * 0.5 * geom.track_m).clamp(-0.5 * v, 0.5 * v);
    let d_rpm = dv / (std::f64::consts::PI * geom.wheel_diameter_m) * 60.0;
    (rpm - d_rpm, rpm + d_rpm)
}
