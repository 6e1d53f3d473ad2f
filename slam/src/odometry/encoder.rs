//! Encoder readings and robot geometry (thesis §5.6).
//!
//! The robot reads each wheel's speed as the RPM measured over a fixed window (0.1 s on the
//! thesis robot, synchronised with the camera). The thesis wheels have an 80 mm diameter
//! (perimeter 25.1327 cm); the wheel-to-wheel track is a configuration value (0.20 m default).
//! A wheel's ground distance over a window is `Δs = r · ω · dt` with `ω = 2π · rpm / 60` rad/s.

use crate::error::SlamError;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Converts revolutions per minute to rad/s.
pub fn rpm_to_rad_s(rpm: f64) -> f64 {
    rpm * 2.0 * PI / 60.0
}

/// One encoder reading: the mean wheel speeds measured over a window of `dt_s` seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WheelReading {
    /// Length of the measurement window (s).
    pub dt_s: f64,
    /// Measured left wheel speed over the window (RPM, positive drives the robot forward).
    pub left_rpm: f64,
    /// Measured right wheel speed over the window (RPM, positive drives the robot forward).
    pub right_rpm: f64,
    /// Cumulative left encoder ticks at the end of the window, if the driver provides them.
    #[serde(default)]
    pub left_ticks: Option<i64>,
    /// Cumulative right encoder ticks at the end of the window, if the driver provides them.
    #[serde(default)]
    pub right_ticks: Option<i64>,
    /// Measured steering angle over the window of a car-like vehicle, degrees (positive: left),
    /// if it has a steering encoder; a differential drive leaves it `None`. The VSLAM reads it
    /// only when configured for an Ackermann vehicle ([`crate::vo::VslamConfig::ackermann`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steer_deg: Option<f64>,
}

impl WheelReading {
    /// A reading without tick counts.
    pub fn new(dt_s: f64, left_rpm: f64, right_rpm: f64) -> Self {
        Self {
            dt_s,
            left_rpm,
            right_rpm,
            left_ticks: None,
            right_ticks: None,
            steer_deg: None,
        }
    }

    /// The same reading with a steering encoder's angle over the window, degrees.
    pub fn with_steer_deg(self, steer_deg: f64) -> Self {
        Self {
            steer_deg: Some(steer_deg),
            ..self
        }
    }

    /// Checks that the window is positive and the speeds are finite.
    pub fn validate(&self) -> Result<(), SlamError> {
        if !(self.dt_s.is_finite() && self.left_rpm.is_finite() && self.right_rpm.is_finite()) {
            return Err(SlamError::NonFinite("wheel reading"));
        }
        if self.dt_s <= 0.0 {
            return Err(SlamError::InvalidParameter {
                name: "dt_s",
                reason: format!("window must be positive, got {}", self.dt_s),
            });
        }
        Ok(())
    }
}

/// Differential-drive geometry.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RobotGeometry {
    /// Wheel radius (m); thesis: 80 mm wheels → 0.04 m.
    pub wheel_radius_m: f64,
    /// Distance between the two wheel contact points, `l_r` in Eq 2.23–2.26 (m).
    pub track_m: f64,
}

impl Default for RobotGeometry {
    fn default() -> Self {
        Self {
            wheel_radius_m: 0.04,
            track_m: 0.20,
        }
    }
}

impl RobotGeometry {
    /// Checks that radius and track are finite and positive.
    pub fn validate(&self) -> Result<(), SlamError> {
        for (name, v) in [
            ("wheel_radius_m", self.wheel_radius_m),
            ("track_m", self.track_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SlamError::InvalidParameter {
                    name,
                    reason: format!("must be finite and positive, got {v}"),
                });
            }
        }
        Ok(())
    }

    /// Metres of ground travelled per RPM per second of window: `Δs = k · rpm · dt`,
    /// `k = r · 2π / 60`.
    pub fn metres_per_rpm_second(&self) -> f64 {
        self.wheel_radius_m * 2.0 * PI / 60.0
    }

    /// Wheel ground distances `(Δs_l, Δs_r)` (m) over the reading's window.
    pub fn wheel_distances(&self, reading: &WheelReading) -> (f64, f64) {
        let k = self.metres_per_rpm_second() * reading.dt_s;
        (k * reading.left_rpm, k * reading.right_rpm)
    }

    /// Body increment `(Δs, Δθ)` of Eq 2.26 from wheel distances:
    /// `Δs = (Δs_r + Δs_l)/2`, `Δθ = (Δs_r − Δs_l)/l_r`.
    pub fn body_increment(&self, reading: &WheelReading) -> (f64, f64) {
        let (dl, dr) = self.wheel_distances(reading);
        (0.5 * (dr + dl), (dr - dl) / self.track_m)
    }

    /// Wheel RPM that produce the body speeds `v_mps` (forward) and `omega_rad_s` (CCW):
    /// the inverse of Eq 2.23–2.24 with `v_R = v + ω l/2`, `v_L = v − ω l/2`. Returns
    /// `(left_rpm, right_rpm)`.
    pub fn rpm_for_body_speed(&self, v_mps: f64, omega_rad_s: f64) -> (f64, f64) {
        let k = self.metres_per_rpm_second();
        let half = 0.5 * omega_rad_s * self.track_m;
        ((v_mps - half) / k, (v_mps + half) / k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_wheel_perimeter_and_speed() {
        let g = RobotGeometry::default();
        // Perimeter 25.1327 cm (thesis §5.6).
        assert!((2.0 * PI * g.wheel_radius_m - 0.251327).abs() < 1e-6);
        let r = WheelReading::new(0.1, 20.0, 20.0);
        let (ds, dth) = g.body_increment(&r);
        // 20 RPM · 0.251327 m / 60 s · 0.1 s
        assert!((ds - 20.0 * 0.2513274122871834 / 60.0 * 0.1).abs() < 1e-12);
        assert_eq!(dth, 0.0);
        let (l, rr) = g.rpm_for_body_speed(0.1, 0.5);
        let (ds2, dth2) = g.body_increment(&WheelReading::new(1.0, l, rr));
        assert!((ds2 - 0.1).abs() < 1e-12 && (dth2 - 0.5).abs() < 1e-12);
    }

    #[test]
    fn validation() {
        assert!(WheelReading::new(0.0, 1.0, 1.0).validate().is_err());
        assert!(WheelReading::new(0.1, f64::NAN, 1.0).validate().is_err());
        assert!(WheelReading::new(0.1, 1.0, 1.0).validate().is_ok());
        let bad = RobotGeometry {
            wheel_radius_m: -1.0,
            track_m: 0.2,
        };
        assert!(bad.validate().is_err());
        assert!(RobotGeometry::default().validate().is_ok());
    }
}
