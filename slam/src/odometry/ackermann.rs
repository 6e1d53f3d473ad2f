//! Ackermann (car-like) odometry: rear-wheel encoders and a steering-angle encoder (thesis
//! §2.2, the bicycle model; covariance as Eq 5.4–5.6).
//!
//! Per window of `dt` the rear wheels (an unsteered axle of track b, radius r) give the
//! rear-axle travel and a first yaw source, the steering angle δ a second one:
//!
//! * `Δs = k dt (rpm_l + rpm_r)/2`, `k = r·2π/60`,
//! * `Δθ_w = k dt (rpm_r − rpm_l)/b` (the rear axle as a differential drive, Eq 2.26),
//! * `Δθ_δ = Δs tan δ / L` (θ̇ = v tan δ / L of the bicycle model, L the wheelbase),
//! * `Δθ = (1 − w) Δθ_w + w Δθ_δ` with a fixed weight w ∈ [0, 1] (1: steering only).
//!
//! The motion over the window is the exact arc of [`BodyIncrement::from_arc`] (reference point:
//! the rear-axle midpoint), applied by Eq 2.2 as the differential drive's. Covariance:
//! `P' = J_s P J_sᵀ + J_i Q J_iᵀ` (Eq 5.4, 5.5) with `Q = G Σ Gᵀ`, `Σ = diag(σ_rpm², σ_rpm², σ_δ²)`
//! and `G = ∂(v_x, v_y, Δθ)/∂(Δs, Δθ) · ∂(Δs, Δθ)/∂(rpm_l, rpm_r, δ)`, where
//! `∂Δs/∂(l, r, δ) = (k dt/2, k dt/2, 0)` and
//! `∂Δθ/∂(l, r, δ) = (−(1−w) k dt/b + w k dt tanδ/(2L), (1−w) k dt/b + w k dt tanδ/(2L),
//! w Δs (1 + tan²δ)/L)`. σ_δ should cover the steering encoder's noise and its quantization
//! step q (σ_δ² = σ_n² + q²/12). Frames: world x forward, y left, θ counter-clockwise; δ > 0
//! steers left.

use super::encoder::{RobotGeometry, WheelReading};
use super::model::{BodyIncrement, DiffDriveModel};
use crate::error::SlamError;
use nalgebra::{Matrix2x3, Matrix3, Matrix3x2, Vector3};
use serde::{Deserialize, Serialize};

/// What a configuration says of an Ackermann vehicle beyond the rear axle's wheel radius and
/// track (which it shares with a differential drive): the values [`AckermannModel::new`] takes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AckermannConfig {
    /// Wheelbase L (rear axle to front axle), metres.
    pub wheelbase_m: f64,
    /// σ of the measured steering angle, degrees (noise and quantization, σ² = σ_n² + q²/12).
    pub steer_sigma_deg: f64,
    /// Weight w of the steering's yaw against the rear wheels' (in [0, 1]; default 1: the
    /// steering encoder alone, the better yaw source on `ackermann_loop`).
    #[serde(default = "AckermannConfig::default_steer_weight")]
    pub steer_weight: f64,
}

impl AckermannConfig {
    fn default_steer_weight() -> f64 {
        1.0
    }

    /// The odometry model of this vehicle on a rear axle of `geometry` with wheel-speed σ
    /// `sigma_rpm`; errors name the bad field.
    pub fn model(
        &self,
        geometry: RobotGeometry,
        sigma_rpm: f64,
    ) -> Result<AckermannModel, SlamError> {
        AckermannModel::new(
            geometry,
            self.wheelbase_m,
            sigma_rpm,
            self.steer_sigma_deg,
            self.steer_weight,
        )
    }
}

/// One window of an Ackermann vehicle's encoders.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AckermannReading {
    /// The rear wheels' window (length, left and right RPM).
    pub wheels: WheelReading,
    /// Measured steering angle over the window, degrees (positive: left).
    pub steer_deg: f64,
}

/// The Ackermann odometry model with encoder noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AckermannModel {
    /// Rear wheel radius and rear track.
    pub geometry: RobotGeometry,
    /// Wheelbase L, metres.
    pub wheelbase_m: f64,
    /// σ of each measured rear wheel speed, RPM.
    pub sigma_rpm: f64,
    /// σ of the measured steering angle, degrees (noise and quantization).
    pub sigma_steer_deg: f64,
    /// Weight w of the steering's yaw against the rear wheels' (in [0, 1]).
    pub steer_weight: f64,
}

fn invalid(name: &'static str, reason: String) -> SlamError {
    SlamError::InvalidParameter { name, reason }
}

impl AckermannModel {
    /// A validated model; each bad parameter is an error naming it.
    pub fn new(
        geometry: RobotGeometry,
        wheelbase_m: f64,
        sigma_rpm: f64,
        sigma_steer_deg: f64,
        steer_weight: f64,
    ) -> Result<Self, SlamError> {
        geometry.validate()?;
        if !(wheelbase_m.is_finite() && wheelbase_m > 0.0) {
            return Err(invalid(
                "wheelbase_m",
                format!("must be finite and positive, got {wheelbase_m}"),
            ));
        }
        for (name, v) in [
            ("sigma_rpm", sigma_rpm),
            ("sigma_steer_deg", sigma_steer_deg),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(name, format!("must be finite and ≥ 0, got {v}")));
            }
        }
        if !(0.0..=1.0).contains(&steer_weight) {
            return Err(invalid(
                "steer_weight",
                format!("must be within [0, 1], got {steer_weight}"),
            ));
        }
        Ok(Self {
            geometry,
            wheelbase_m,
            sigma_rpm,
            sigma_steer_deg,
            steer_weight,
        })
    }

    /// The Ackermann reading of a wheel window that carries a steering angle
    /// ([`WheelReading::steer_deg`]); `None` without one, or with an angle outside (−90°, 90°).
    pub fn reading_of(w: &WheelReading) -> Option<AckermannReading> {
        let steer_deg = w.steer_deg.filter(|d| d.is_finite() && d.abs() < 90.0)?;
        Some(AckermannReading {
            wheels: WheelReading {
                steer_deg: None,
                ..*w
            },
            steer_deg,
        })
    }

    /// `(Δs, Δθ)` of a reading.
    pub fn arc(&self, r: &AckermannReading) -> (f64, f64) {
        let (dl, dr) = self.geometry.wheel_distances(&r.wheels);
        let ds = 0.5 * (dl + dr);
        let w = self.steer_weight;
        let dth_w = (dr - dl) / self.geometry.track_m;
        let dth_d = ds * r.steer_deg.to_radians().tan() / self.wheelbase_m;
        (ds, (1.0 - w) * dth_w + w * dth_d)
    }

    /// Body increment of a reading (exact arc).
    pub fn increment(&self, r: &AckermannReading) -> BodyIncrement {
        let (ds, dth) = self.arc(r);
        BodyIncrement::from_arc(ds, dth)
    }

    /// `∂(Δs, Δθ)/∂(rpm_l, rpm_r, δ)`, δ in radians.
    pub fn jacobian_inputs_to_arc(&self, r: &AckermannReading) -> Matrix2x3<f64> {
        let k = self.geometry.metres_per_rpm_second() * r.wheels.dt_s;
        let (b, l, w) = (self.geometry.track_m, self.wheelbase_m, self.steer_weight);
        let t = r.steer_deg.to_radians().tan();
        let (ds, _) = self.arc(r);
        let common = w * k * t / (2.0 * l);
        Matrix2x3::new(
            0.5 * k,
            0.5 * k,
            0.0,
            -(1.0 - w) * k / b + common,
            (1.0 - w) * k / b + common,
            w * ds * (1.0 + t * t) / l,
        )
    }

    /// `G = ∂(v_x, v_y, Δθ)/∂(rpm_l, rpm_r, δ)`.
    pub fn jacobian_inputs_to_body(&self, r: &AckermannReading) -> Matrix3<f64> {
        let j: Matrix3x2<f64> = self.increment(r).jacobian_arc();
        j * self.jacobian_inputs_to_arc(r)
    }

    /// Input covariance `Q = G Σ Gᵀ` of the body increment.
    pub fn body_noise(&self, r: &AckermannReading) -> Matrix3<f64> {
        let g = self.jacobian_inputs_to_body(r);
        let s2 = self.sigma_rpm * self.sigma_rpm;
        let d2 = self.sigma_steer_deg.to_radians().powi(2);
        g * Matrix3::from_diagonal(&Vector3::new(s2, s2, d2)) * g.transpose()
    }

    /// One step of mean and covariance: `(f(x, u), J_s P J_sᵀ + J_i Q J_iᵀ)`.
    pub fn propagate(
        &self,
        state: &Vector3<f64>,
        cov: &Matrix3<f64>,
        r: &AckermannReading,
    ) -> Result<(Vector3<f64>, Matrix3<f64>), SlamError> {
        r.wheels.validate()?;
        if !r.steer_deg.is_finite() || r.steer_deg.abs() >= 90.0 {
            return Err(invalid(
                "steer_deg",
                format!("must be finite and within (−90°, 90°), got {}", r.steer_deg),
            ));
        }
        let inc = self.increment(r);
        let js = DiffDriveModel::jacobian_state(state, &inc);
        let ji = DiffDriveModel::jacobian_input(state);
        let p = js * cov * js.transpose() + ji * self.body_noise(r) * ji.transpose();
        let p = (p + p.transpose()) * 0.5;
        let x = DiffDriveModel::apply(state, &inc);
        if !(x.iter().all(|v| v.is_finite()) && p.iter().all(|v| v.is_finite())) {
            return Err(SlamError::NonFinite("propagated pose or covariance"));
        }
        Ok((x, p))
    }
}

#[cfg(test)]
#[path = "ackermann_tests.rs"]
mod tests;
