//! Encoder dead reckoning with covariance propagation (thesis §2.1, §5.6, Eq 2.30, 5.4–5.6).
//!
//! Integrates [`WheelReading`]s with the exact arc update of [`DiffDriveModel`] and propagates
//! the pose covariance `P_t = J_s P_{t−1} J_sᵀ + J_i Q J_iᵀ`, `Q` derived from the encoder σ
//! (see [`super::model`] for the derivation). Frames: world x forward, y left, θ CCW.

use super::encoder::{RobotGeometry, WheelReading};
use super::model::DiffDriveModel;
use crate::error::SlamError;
use crate::se2::Se2;
use nalgebra::{Matrix3, Vector3};

/// Dead-reckoning integrator: pose, covariance and path length.
#[derive(Debug, Clone, PartialEq)]
pub struct DeadReckoning {
    model: DiffDriveModel,
    state: Vector3<f64>,
    cov: Matrix3<f64>,
    path_length_m: f64,
    elapsed_s: f64,
}

impl DeadReckoning {
    /// Starts at `initial` with zero covariance (the initial pose defines the map frame).
    pub fn new(geometry: RobotGeometry, sigma_rpm: f64, initial: Se2) -> Result<Self, SlamError> {
        Self::with_covariance(geometry, sigma_rpm, initial, Matrix3::zeros())
    }

    /// Starts at `initial` with the given initial covariance (symmetric, PSD, finite).
    pub fn with_covariance(
        geometry: RobotGeometry,
        sigma_rpm: f64,
        initial: Se2,
        initial_cov: Matrix3<f64>,
    ) -> Result<Self, SlamError> {
        let model = DiffDriveModel::new(geometry, sigma_rpm)?;
        if !initial.is_finite() {
            return Err(SlamError::NonFinite("initial pose"));
        }
        if !initial_cov.iter().all(|v| v.is_finite()) {
            return Err(SlamError::NonFinite("initial covariance"));
        }
        if (initial_cov - initial_cov.transpose()).abs().max()
            > 1e-12 * (1.0 + initial_cov.abs().max())
        {
            return Err(SlamError::InvalidParameter {
                name: "initial_cov",
                reason: "not symmetric".into(),
            });
        }
        if initial_cov.symmetric_eigenvalues().min() < -1e-12 {
            return Err(SlamError::InvalidParameter {
                name: "initial_cov",
                reason: "not positive semi-definite".into(),
            });
        }
        Ok(Self {
            model,
            state: initial.into(),
            cov: initial_cov,
            path_length_m: 0.0,
            elapsed_s: 0.0,
        })
    }

    /// Integrates one reading; returns the new pose and its covariance. On error the state is
    /// unchanged.
    pub fn update(&mut self, reading: &WheelReading) -> Result<(Se2, Matrix3<f64>), SlamError> {
        let (x, p) = self.model.propagate(&self.state, &self.cov, reading)?;
        self.state = x;
        self.cov = p;
        self.path_length_m += self.model.increment(reading).ds_m.abs();
        self.elapsed_s += reading.dt_s;
        Ok((self.pose(), self.cov))
    }

    /// Current pose.
    pub fn pose(&self) -> Se2 {
        Se2::new(self.state.x, self.state.y, self.state.z)
    }

    /// Current pose covariance over `(x, y, θ)` (m², m·rad, rad²).
    pub fn covariance(&self) -> Matrix3<f64> {
        self.cov
    }

    /// Arc length travelled by the body origin so far (m).
    pub fn path_length_m(&self) -> f64 {
        self.path_length_m
    }

    /// Sum of the integrated windows (s).
    pub fn elapsed_s(&self) -> f64 {
        self.elapsed_s
    }

    /// The motion model in use.
    pub fn model(&self) -> &DiffDriveModel {
        &self.model
    }
}
