//! Fusion of encoder odometry with visual relative motion: an extended Kalman filter
//! (thesis Eq 3.21–3.27) with stochastic cloning of the last keyframe pose (§3.2, §5.6).
//!
//! State x = [p; p_k] with p = (x, y, θ) the current body pose in the world and p_k a clone of the
//! pose at the last keyframe. Frames: world x forward, y left, θ CCW.
//!
//! * **Prediction** (Eq 5.4–5.6) with a body-frame increment u = (δx, δy, δθ) of covariance Q:
//!   p ← (x + cosθ δx − sinθ δy, y + sinθ δx + cosθ δy, θ + δθ), P ← F P Fᵀ + G Q Gᵀ with
//!   F = blkdiag(J_s, I), G = [J_i; 0]; the clone is constant. [`HeadingFusion::predict_reading`]
//!   takes u and Q from one encoder window through [`crate::odometry::DiffDriveModel`] (the exact
//!   arc of Eq 2.30, the same model and Q as dead reckoning).
//! * **Heading change** ([`HeadingFusion::update_heading_change`]): at a keyframe the VO measures
//!   z = Δθ_vo = h(x) + w, h(x) = θ − θ_k, H = [0 0 1 0 0 −1], w ~ N(0, σ²), wrapped residual.
//! * **Translation direction** (optional, [`HeadingFusion::update_direction`]): VO's unit
//!   translation between the two frames, as a bearing in the keyframe body frame,
//!   h(x) = atan2(y − y_k, x − x_k) − θ_k (callers convert a camera-frame direction with the
//!   camera extrinsics first). Needs a baseline the caller states as sufficient.
//! * **Keyframe** ([`HeadingFusion::reset_clone`]): the clone becomes the current pose,
//!   P ← A P Aᵀ with A = [[I, 0], [I, 0]], so the clone carries the full correlation.
//!
//! Why cloning: Δθ_vo is *relative*. Turning it into an absolute heading measurement
//! θ_k,fused + Δθ_vo and updating θ with it would treat the prior heading as independent of the
//! measurement, counting the keyframe-heading information twice and making the filter
//! over-confident. With the clone, S = P_θθ + P_kk − 2P_θk + σ² is exactly the variance of the
//! relative-rotation innovation, so the update is consistent (NEES test in
//! `slam/tests/odometry_fusion.rs`). Innovations failing a χ² gate (1 DOF, threshold given
//! directly or as a probability, [`HeadingFusion::with_gate_probability`]) are rejected and leave
//! the state unchanged; updates use the Joseph form.

use crate::error::SlamError;
use crate::filter::chi2_quantile;
use crate::odometry::{DiffDriveModel, WheelReading};
use crate::se2::{compose_with_jacobians, jacobians_between, wrap_angle};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

type M6 = SMatrix<f64, 6, 6>;
type V6 = SVector<f64, 6>;

/// The clone-augmented EKF.
#[derive(Debug, Clone)]
pub struct HeadingFusion {
    x: V6,
    p: M6,
    gate_chi2: f64,
}

/// Outcome of a visual update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpdateOutcome {
    /// The innovation (measured − predicted heading change), radians.
    pub innovation_rad: f64,
    /// Normalized innovation squared.
    pub nis: f64,
    /// Whether it passed the gate and was applied.
    pub accepted: bool,
}

impl HeadingFusion {
    /// Starts at `pose` with covariance `cov`; `gate_chi2` is the 1-DOF χ² gate (e.g. 6.63 for 99 %).
    pub fn new(pose: Vector3<f64>, cov: Matrix3<f64>, gate_chi2: f64) -> Self {
        let mut x = V6::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&pose);
        x.fixed_rows_mut::<3>(3).copy_from(&pose);
        let mut p = M6::zeros();
        for (r, c) in [(0, 0), (0, 3), (3, 0), (3, 3)] {
            p.fixed_view_mut::<3, 3>(r, c).copy_from(&cov);
        }
        HeadingFusion { x, p, gate_chi2 }
    }

    /// As [`Self::new`] with the gate given as a probability `gate_probability` of the 1-DOF χ²
    /// distribution (e.g. 0.99 → 6.63); errors unless it lies in (0, 1).
    pub fn with_gate_probability(
        pose: Vector3<f64>,
        cov: Matrix3<f64>,
        gate_probability: f64,
    ) -> Result<Self, SlamError> {
        Ok(Self::new(pose, cov, chi2_quantile(gate_probability, 1)?))
    }

    /// The 1-DOF χ² gate threshold in use (∞: no gating).
    pub fn gate_chi2(&self) -> f64 {
        self.gate_chi2
    }

    /// The keyframe clone p_k (x, y, θ).
    pub fn keyframe_pose(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(3).into_owned()
    }

    /// The full 6×6 covariance of [p; p_k].
    pub fn full_covariance(&self) -> &SMatrix<f64, 6, 6> {
        &self.p
    }

    /// Current pose (x, y, θ).
    pub fn pose(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(0).into_owned()
    }

    /// Covariance of the current pose.
    pub fn cov(&self) -> Matrix3<f64> {
        self.p.fixed_view::<3, 3>(0, 0).into_owned()
    }

    /// Prediction with a body-frame increment `u` = (δx, δy, δθ) of covariance `q`.
    pub fn predict(&mut self, u: Vector3<f64>, q: &Matrix3<f64>) {
        let pose = Vector3::new(self.x[0], self.x[1], self.x[2]);
        let (next, js, ji) = compose_with_jacobians(&pose, &u);
        self.x.fixed_rows_mut::<3>(0).copy_from(&next);
        let mut f = M6::identity();
        f.fixed_view_mut::<3, 3>(0, 0).copy_from(&js);
        let mut gqg = M6::zeros();
        gqg.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(ji * q * ji.transpose()));
        self.p = f * self.p * f.transpose() + gqg;
        self.symmetrize();
    }

    /// Prediction with one encoder window: u = (δx, δy, δθ) is the exact arc increment of
    /// `reading` under `model` (Eq 2.30) and Q its noise `model.body_noise` (Eq 5.6), as the VSLAM
    /// does per reading. Errors (state unchanged) for an invalid reading
    /// ([`WheelReading::validate`]: non-finite, or a window that is not positive).
    pub fn predict_reading(
        &mut self,
        model: &DiffDriveModel,
        reading: &WheelReading,
    ) -> Result<(), SlamError> {
        reading.validate()?;
        let inc = model.increment(reading);
        let u = inc.as_vector();
        self.predict(u, &model.body_noise(reading));
        Ok(())
    }

    /// Visual update with the measured heading change since the last keyframe (variance `r`).
    pub fn update_heading_change(&mut self, dtheta_rad: f64, r: f64) -> UpdateOutcome {
        let (predicted, h) = Self::heading_change_model(&self.x);
        self.scalar_update(wrap_angle(dtheta_rad - predicted), &h, r)
    }

    /// Visual update with the translation direction since the last keyframe: `bearing_rad` is the
    /// angle of the keyframe→current displacement in the keyframe body frame (CCW from its
    /// forward axis), of variance `r`. Errors with [`SlamError::InvalidParameter`] for a
    /// non-positive or non-finite `r` or `min_baseline_m`, and with [`SlamError::Degenerate`]
    /// (state unchanged) when the estimated baseline is shorter than `min_baseline_m`, where the
    /// bearing is ill-defined. A non-finite bearing is rejected like a gated outlier.
    pub fn update_direction(
        &mut self,
        bearing_rad: f64,
        r: f64,
        min_baseline_m: f64,
    ) -> Result<UpdateOutcome, SlamError> {
        for (name, v) in [("r", r), ("min_baseline_m", min_baseline_m)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SlamError::InvalidParameter {
                    name,
                    reason: format!("must be finite and positive, got {v}"),
                });
            }
        }
        let baseline = (self.x[0] - self.x[3]).hypot(self.x[1] - self.x[4]);
        if !(baseline >= min_baseline_m) {
            return Err(SlamError::Degenerate(
                "baseline too short for a direction update",
            ));
        }
        let (predicted, h) = Self::direction_model(&self.x).ok_or(SlamError::Degenerate(
            "zero baseline for a direction update",
        ))?;
        Ok(self.scalar_update(wrap_angle(bearing_rad - predicted), &h, r))
    }

    /// The heading-change measurement at a state `[p; p_k]`: the prediction `θ − θ_k` (unwrapped;
    /// residuals are wrapped) and its gradient `∂h/∂x = (0, 0, 1, 0, 0, −1)`.
    pub fn heading_change_model(state: &SVector<f64, 6>) -> (f64, SVector<f64, 6>) {
        let mut h = V6::zeros();
        h[2] = 1.0;
        h[5] = -1.0;
        (state[2] - state[5], h)
    }

    /// The direction measurement at a state `[p; p_k]`: the prediction
    /// `atan2(y − y_k, x − x_k) − θ_k` (unwrapped) and its gradient; `None` when the two
    /// positions coincide (or the state is not finite), where the bearing has no derivative.
    pub fn direction_model(state: &SVector<f64, 6>) -> Option<(f64, SVector<f64, 6>)> {
        let (wx, wy) = (state[0] - state[3], state[1] - state[4]);
        let d2 = wx * wx + wy * wy;
        if !(d2 > 0.0 && d2.is_finite() && state[5].is_finite()) {
            return None;
        }
        let (gx, gy) = (-wy / d2, wx / d2);
        let h = V6::from_column_slice(&[gx, gy, 0.0, -gx, -gy, -1.0]);
        Some((wy.atan2(wx) - state[5], h))
    }

    /// Gated scalar EKF update with a wrapped `innovation`, gradient `h` and variance `r`.
    fn scalar_update(&mut self, innovation: f64, h: &V6, r: f64) -> UpdateOutcome {
        let ph = self.p * h;
        let s = h.dot(&ph) + r;
        let nis = innovation * innovation / s;
        if !(s > 0.0) || !nis.is_finite() || nis > self.gate_chi2 {
            return UpdateOutcome {
                innovation_rad: innovation,
                nis,
                accepted: false,
            };
        }
        let k = ph / s;
        self.x += k * innovation;
        self.x[2] = wrap_angle(self.x[2]);
        // Joseph form keeps P symmetric positive semi-definite.
        let ikh = M6::identity() - k * h.transpose();
        self.p = ikh * self.p * ikh.transpose() + k * k.transpose() * r;
        self.symmetrize();
        UpdateOutcome {
            innovation_rad: innovation,
            nis,
            accepted: true,
        }
    }

    /// Starts a new keyframe: the clone becomes the current pose.
    pub fn reset_clone(&mut self) {
        let p = self.pose();
        self.x.fixed_rows_mut::<3>(3).copy_from(&p);
        let pcc = self.cov();
        for (r, c) in [(0, 3), (3, 0), (3, 3)] {
            self.p.fixed_view_mut::<3, 3>(r, c).copy_from(&pcc);
        }
    }

    /// Covariance of the motion from the clone (last keyframe) to the current pose, expressed in
    /// the clone's frame: Σ = J P Jᵀ with J the Jacobian of `between(p_k, p)` (used as the
    /// odometry-edge information of the pose graph, thesis Eq 5.6).
    pub fn relative_covariance(&self) -> Matrix3<f64> {
        let current = Vector3::new(self.x[0], self.x[1], self.x[2]);
        let clone = Vector3::new(self.x[3], self.x[4], self.x[5]);
        let (j_clone, j_current) = jacobians_between(&clone, &current);
        let mut j = SMatrix::<f64, 3, 6>::zeros();
        j.fixed_view_mut::<3, 3>(0, 0).copy_from(&j_current);
        j.fixed_view_mut::<3, 3>(0, 3).copy_from(&j_clone);
        let m = j * self.p * j.transpose();
        (m + m.transpose()) * 0.5
    }

    /// Adds `q` to the uncertainty of the whole trajectory (current pose and clone alike, fully
    /// correlated): the absolute pose is unknown by `q` when tracking is lost, the motion since
    /// the keyframe is not.
    pub fn inflate(&mut self, q: &Matrix3<f64>) {
        for (r, c) in [(0, 0), (0, 3), (3, 0), (3, 3)] {
            let b = self.p.fixed_view::<3, 3>(r, c) + q;
            self.p.fixed_view_mut::<3, 3>(r, c).copy_from(&b);
        }
    }

    /// Sets the covariance of the current pose to `cov` (uncorrelated with the clone; a
    /// relocalization knows the pose afresh); call [`Self::reset_clone`] next.
    pub fn set_covariance(&mut self, cov: &Matrix3<f64>) {
        self.p = M6::zeros();
        self.p.fixed_view_mut::<3, 3>(0, 0).copy_from(cov);
        self.p.fixed_view_mut::<3, 3>(3, 3).copy_from(cov);
        self.symmetrize();
    }

    /// Moves the current pose (after a loop closure re-estimated it); covariance unchanged.
    pub fn set_pose(&mut self, pose: Vector3<f64>) {
        self.x.fixed_rows_mut::<3>(0).copy_from(&pose);
    }

    fn symmetrize(&mut self) {
        self.p = (self.p + self.p.transpose()) * 0.5;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_heading_measurement_pulls_the_heading() {
        let mut f = HeadingFusion::new(Vector3::zeros(), Matrix3::zeros(), 1e9);
        let q = Matrix3::from_diagonal(&Vector3::new(1e-6, 1e-6, 1e-4));
        for _ in 0..10 {
            f.predict(Vector3::new(0.01, 0.0, 0.01), &q);
        }
        // Prior says 0.1 rad with variance 1e-3; a perfect measurement of 0.12 rad (r → 0) wins.
        let out = f.update_heading_change(0.12, 1e-12);
        assert!(out.accepted);
        assert!((f.pose().z - 0.12).abs() < 1e-6, "{}", f.pose().z);
        // Equal variances → midway.
        let mut g = HeadingFusion::new(Vector3::zeros(), Matrix3::zeros(), 1e9);
        g.predict(
            Vector3::new(0.0, 0.0, 0.1),
            &Matrix3::from_diagonal(&Vector3::new(0.0, 0.0, 1e-4)),
        );
        g.update_heading_change(0.2, 1e-4);
        assert!((g.pose().z - 0.15).abs() < 1e-12);
        assert!((g.cov()[(2, 2)] - 0.5e-4).abs() < 1e-15);
    }

    #[test]
    fn relative_covariance_jacobian_matches_finite_differences() {
        let between = |x: &V6| {
            let (s, c) = x[5].sin_cos();
            let (dx, dy) = (x[0] - x[3], x[1] - x[4]);
            Vector3::new(c * dx + s * dy, -s * dx + c * dy, x[2] - x[5])
        };
        let mut f = HeadingFusion::new(Vector3::new(0.2, -0.1, 0.4), Matrix3::zeros(), 1e9);
        f.reset_clone();
        f.predict(Vector3::new(0.3, 0.05, 0.2), &Matrix3::zeros());
        // Use an identity covariance so that J P Jᵀ = J Jᵀ exposes J.
        f.p = M6::identity();
        let rel = f.relative_covariance();
        let j = crate::filter::numerical_jacobian(between, &f.x, 1e-6);
        assert!(
            (rel - j * j.transpose()).norm() < 1e-8,
            "{rel} vs {}",
            j * j.transpose()
        );
    }

    #[test]
    fn gate_rejects_outliers() {
        let mut f = HeadingFusion::new(Vector3::zeros(), Matrix3::zeros(), 6.63);
        f.predict(
            Vector3::new(0.0, 0.0, 0.1),
            &Matrix3::from_diagonal(&Vector3::new(0.0, 0.0, 1e-4)),
        );
        let out = f.update_heading_change(1.0, 1e-4);
        assert!(!out.accepted);
        assert!((f.pose().z - 0.1).abs() < 1e-15);
    }
}
