//! Exact differential-drive arc update and its Jacobians (thesis Eq 2.2, 2.23–2.30, 5.4–5.6).
//!
//! Over one encoder window both wheel speeds are constant, so the body moves on a circular arc
//! about the instantaneous centre of curvature (Eq 2.27). With wheel distances `Δs_l, Δs_r`
//! (see [`RobotGeometry::wheel_distances`]):
//!
//! * `Δs = (Δs_r + Δs_l)/2`, `Δθ = (Δs_r − Δs_l)/l_r` (Eq 2.26 times dt),
//! * the ICC rotation of Eq 2.28–2.30 with radius `ρ = Δs/Δθ` (Eq 2.25) is, in the body frame at
//!   the start of the window, the displacement
//!   `v_x = ρ sin Δθ = Δs · sinc(Δθ)`, `v_y = ρ (1 − cos Δθ) = Δs · cosc(Δθ)`, with
//!   `sinc(a) = sin a / a`, `cosc(a) = (1 − cos a)/a` evaluated by Taylor series near 0. This single
//!   form covers the three special cases of §2.3 without division by zero: straight motion
//!   (`Δθ = 0` → `v_x = Δs, v_y = 0`), rotation in place (`Δs = 0` → no translation) and
//!   rotation about a stopped wheel.
//! * the world update is Eq 2.2 with the body increment `u = (v_x, v_y, Δθ)` (here `v_x, v_y` are
//!   displacements over the window, already multiplied by dt) rotated by the heading at the
//!   *start* of the window: `x' = x + v_x cos θ − v_y sin θ`, `y' = y + v_x sin θ + v_y cos θ`,
//!   `θ' = θ + Δθ`. (Eq 2.2 writes θ(k); with `u` expressed in the start frame, the start
//!   heading is the one that makes it identical to the ICC rotation of Eq 2.30.)
//!
//! Covariance (Eq 5.4–5.6): `P' = J_s P J_sᵀ + J_i Q J_iᵀ` with `J_s` of Eq 5.4, `J_i = Rot(θ)`
//! of Eq 5.5 and `Q` the covariance of `u`. `Q` is derived from the encoder σ (RPM), each wheel
//! independent, `Σ_w = σ_rpm² I₂`: `u = g(rpm_l, rpm_r)` and `Q = G Σ_w Gᵀ` with
//! `G = ∂u/∂(Δs, Δθ) · ∂(Δs, Δθ)/∂(rpm_l, rpm_r)`, where
//! `∂(Δs, Δθ)/∂(rpm_l, rpm_r) = k dt [[½, ½], [−1/l, 1/l]]`, `k = r·2π/60`, and
//! `∂u/∂(Δs, Δθ) = [[sinc, Δs sinc'], [cosc, Δs cosc'], [0, 1]]`. `Q` is 3×3 of rank 2 (two
//! noise sources). All Jacobians are the exact derivatives of the discrete update.

use super::encoder::{RobotGeometry, WheelReading};
use crate::error::SlamError;
use crate::se2;
use nalgebra::{Matrix2, Matrix3, Matrix3x2, Vector3};

/// Below this |a| the Taylor series (through a⁸) are used for sinc, cosc and their
/// derivatives: truncation < 1e-17 there, while the closed forms lose ~1e-16/a² to cancellation.
pub const SMALL_ANGLE: f64 = 0.05;

/// `sin a / a`.
pub fn sinc(a: f64) -> f64 {
    if a.abs() < SMALL_ANGLE {
        let a2 = a * a;
        1.0 - a2 / 6.0 * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0 * (1.0 - a2 / 72.0)))
    } else {
        a.sin() / a
    }
}

/// `(1 − cos a) / a`.
pub fn cosc(a: f64) -> f64 {
    if a.abs() < SMALL_ANGLE {
        let a2 = a * a;
        a / 2.0 * (1.0 - a2 / 12.0 * (1.0 - a2 / 30.0 * (1.0 - a2 / 56.0 * (1.0 - a2 / 90.0))))
    } else {
        (1.0 - a.cos()) / a
    }
}

/// Derivative of [`sinc`]: `(a cos a − sin a)/a²`.
pub fn sinc_deriv(a: f64) -> f64 {
    if a.abs() < SMALL_ANGLE {
        let a2 = a * a;
        // −a/3 + a³/30 − a⁵/840 + a⁷/45360 − a⁹/3991680
        a * (-1.0 / 3.0
            + a2 * (1.0 / 30.0 + a2 * (-1.0 / 840.0 + a2 * (1.0 / 45_360.0 - a2 / 3_991_680.0))))
    } else {
        (a * a.cos() - a.sin()) / (a * a)
    }
}

/// Derivative of [`cosc`]: `(a sin a − (1 − cos a))/a²`.
pub fn cosc_deriv(a: f64) -> f64 {
    if a.abs() < SMALL_ANGLE {
        let a2 = a * a;
        // 1/2 − a²/8 + a⁴/144 − a⁶/5760 + a⁸/403200
        0.5 + a2 * (-1.0 / 8.0 + a2 * (1.0 / 144.0 + a2 * (-1.0 / 5_760.0 + a2 / 403_200.0)))
    } else {
        (a * a.sin() - (1.0 - a.cos())) / (a * a)
    }
}

/// Body-frame motion over one window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyIncrement {
    /// Arc length travelled by the body origin (m).
    pub ds_m: f64,
    /// Heading change (rad).
    pub dtheta_rad: f64,
    /// Forward displacement in the start-of-window body frame (m), `v_x` of Eq 2.2.
    pub dx_m: f64,
    /// Leftward displacement in the start-of-window body frame (m), `v_y` of Eq 2.2.
    pub dy_m: f64,
}

impl BodyIncrement {
    /// Increment from arc length and heading change (exact arc).
    pub fn from_arc(ds_m: f64, dtheta_rad: f64) -> Self {
        Self {
            ds_m,
            dtheta_rad,
            dx_m: ds_m * sinc(dtheta_rad),
            dy_m: ds_m * cosc(dtheta_rad),
        }
    }

    /// The increment as the body-frame pose vector `u = (v_x, v_y, Δθ)`.
    pub fn as_vector(&self) -> Vector3<f64> {
        Vector3::new(self.dx_m, self.dy_m, self.dtheta_rad)
    }

    /// `∂(v_x, v_y, Δθ)/∂(Δs, Δθ)`.
    pub fn jacobian_arc(&self) -> Matrix3x2<f64> {
        let a = self.dtheta_rad;
        Matrix3x2::new(
            sinc(a),
            self.ds_m * sinc_deriv(a),
            cosc(a),
            self.ds_m * cosc_deriv(a),
            0.0,
            1.0,
        )
    }
}

/// The differential-drive motion model with encoder noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiffDriveModel {
    /// Robot geometry.
    pub geometry: RobotGeometry,
    /// Standard deviation of each measured wheel speed (RPM), per window, independent wheels.
    pub sigma_rpm: f64,
}

impl DiffDriveModel {
    /// Validated model.
    pub fn new(geometry: RobotGeometry, sigma_rpm: f64) -> Result<Self, SlamError> {
        geometry.validate()?;
        if !(sigma_rpm.is_finite() && sigma_rpm >= 0.0) {
            return Err(SlamError::InvalidParameter {
                name: "sigma_rpm",
                reason: format!("must be finite and non-negative, got {sigma_rpm}"),
            });
        }
        Ok(Self {
            geometry,
            sigma_rpm,
        })
    }

    /// Body increment for a reading.
    pub fn increment(&self, reading: &WheelReading) -> BodyIncrement {
        let (ds, dth) = self.geometry.body_increment(reading);
        BodyIncrement::from_arc(ds, dth)
    }

    /// `∂(Δs, Δθ)/∂(rpm_l, rpm_r)` for a window of `dt_s`.
    pub fn jacobian_rpm_to_arc(&self, dt_s: f64) -> Matrix2<f64> {
        let k = self.geometry.metres_per_rpm_second() * dt_s;
        let l = self.geometry.track_m;
        Matrix2::new(0.5 * k, 0.5 * k, -k / l, k / l)
    }

    /// `G = ∂(v_x, v_y, Δθ)/∂(rpm_l, rpm_r)`.
    pub fn jacobian_rpm_to_body(&self, reading: &WheelReading) -> Matrix3x2<f64> {
        self.increment(reading).jacobian_arc() * self.jacobian_rpm_to_arc(reading.dt_s)
    }

    /// Input covariance `Q = G σ² I Gᵀ` of the body increment `(v_x, v_y, Δθ)` (Eq 5.6's Q).
    pub fn body_noise(&self, reading: &WheelReading) -> Matrix3<f64> {
        let g = self.jacobian_rpm_to_body(reading);
        g * g.transpose() * (self.sigma_rpm * self.sigma_rpm)
    }

    /// Applies a body increment to a state `(x, y, θ)` (Eq 2.2 in the start frame): `state ⊕ u`.
    pub fn apply(state: &Vector3<f64>, inc: &BodyIncrement) -> Vector3<f64> {
        se2::compose(state, &inc.as_vector())
    }

    /// `J_s = ∂f/∂(x, y, θ)` (Eq 5.4).
    pub fn jacobian_state(state: &Vector3<f64>, inc: &BodyIncrement) -> Matrix3<f64> {
        se2::jacobian_compose_pose(state, &inc.as_vector())
    }

    /// `J_i = ∂f/∂(v_x, v_y, Δθ)` = Rot(θ) (Eq 5.5).
    pub fn jacobian_input(state: &Vector3<f64>) -> Matrix3<f64> {
        se2::jacobian_compose_increment(state)
    }

    /// `∂f/∂(rpm_l, rpm_r)` = `J_i G`.
    pub fn jacobian_wheels(&self, state: &Vector3<f64>, reading: &WheelReading) -> Matrix3x2<f64> {
        Self::jacobian_input(state) * self.jacobian_rpm_to_body(reading)
    }

    /// One step of mean and covariance: returns `(f(x, u), J_s P J_sᵀ + J_i Q J_iᵀ)`.
    pub fn propagate(
        &self,
        state: &Vector3<f64>,
        cov: &Matrix3<f64>,
        reading: &WheelReading,
    ) -> Result<(Vector3<f64>, Matrix3<f64>), SlamError> {
        reading.validate()?;
        let inc = self.increment(reading);
        let js = Self::jacobian_state(state, &inc);
        let ji = Self::jacobian_input(state);
        let q = self.body_noise(reading);
        let p = js * cov * js.transpose() + ji * q * ji.transpose();
        let p = (p + p.transpose()) * 0.5;
        let x = Self::apply(state, &inc);
        if !(x.iter().all(|v| v.is_finite()) && p.iter().all(|v| v.is_finite())) {
            return Err(SlamError::NonFinite("propagated pose or covariance"));
        }
        Ok((x, p))
    }
}
