//! Planar robot pose `(x, y, θ)` in the world frame (world x forward, y left, θ counter-clockwise
//! about z), the state of the dead-reckoning model of thesis Eq 2.2.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Planar pose of the robot body in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// World x of the body origin (m).
    pub x_m: f64,
    /// World y of the body origin (m).
    pub y_m: f64,
    /// Heading, counter-clockwise from world x (rad), kept in (−π, π].
    pub theta_rad: f64,
}

impl Pose2 {
    /// Pose from components; the heading is wrapped to (−π, π].
    pub fn new(x_m: f64, y_m: f64, theta_rad: f64) -> Self {
        Self {
            x_m,
            y_m,
            theta_rad: wrap_angle(theta_rad),
        }
    }

    /// The state vector `(x, y, θ)`.
    pub fn to_vector(&self) -> Vector3<f64> {
        Vector3::new(self.x_m, self.y_m, self.theta_rad)
    }

    /// Pose from a state vector `(x, y, θ)`; the heading is wrapped.
    pub fn from_vector(v: &Vector3<f64>) -> Self {
        Self::new(v[0], v[1], v[2])
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.x_m.is_finite() && self.y_m.is_finite() && self.theta_rad.is_finite()
    }

    /// Difference `self − other` as a 3-vector with the heading difference wrapped to (−π, π]
    /// (the error used for NEES and innovations).
    pub fn error_to(&self, other: &Pose2) -> Vector3<f64> {
        Vector3::new(
            self.x_m - other.x_m,
            self.y_m - other.y_m,
            wrap_angle(self.theta_rad - other.theta_rad),
        )
    }
}

/// Wraps an angle to (−π, π]. Non-finite input is returned unchanged.
pub fn wrap_angle(a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    let mut w = a.rem_euclid(2.0 * PI);
    if w > PI {
        w -= 2.0 * PI;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-15);
        assert!((wrap_angle(-0.5 - 4.0 * PI) + 0.5).abs() < 1e-12);
        let e = Pose2::new(0.0, 0.0, 3.1).error_to(&Pose2::new(0.0, 0.0, -3.1));
        assert!((e[2] - (6.2 - 2.0 * PI)).abs() < 1e-12);
    }
}
