//! Fusion of encoder odometry with visual relative rotations: an extended Kalman filter
//! (thesis Eq 3.21–3.27) with stochastic cloning of the last keyframe pose.
//!
//! State x = [p; p_k] with p = (x, y, θ) the current body pose in the world and p_k a clone of the
//! pose at the last keyframe. Prediction (Eq 5.4–5.6) with a body-frame increment u = (δx, δy, δθ)
//! of covariance Q: p ← (x + cosθ δx − sinθ δy, y + sinθ δx + cosθ δy, θ + δθ),
//! P ← F P Fᵀ + G Q Gᵀ with F = blkdiag(J_s, I), G = [J_i; 0]. At a keyframe the VO measures the
//! heading change z = Δθ_vo = h(x) + w, h(x) = θ − θ_k, H = [0 0 1 0 0 −1], w ~ N(0, σ²): the clone
//! makes the measurement's correlation with the past explicit, so the filter stays consistent.
//! Innovations failing a χ² gate (1 DOF) are rejected. After each keyframe the clone is reset.

use super::system::compose_with_jacobians;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

type M6 = SMatrix<f64, 6, 6>;
type V6 = SVector<f64, 6>;

/// Wraps an angle to (−π, π] (the one implementation, [`crate::odometry::wrap_angle`]).
pub use crate::odometry::wrap_angle as wrap;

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

    /// Visual update with the measured heading change since the last keyframe (variance `r`).
    pub fn update_heading_change(&mut self, dtheta_rad: f64, r: f64) -> UpdateOutcome {
        let mut h = V6::zeros();
        h[2] = 1.0;
        h[5] = -1.0;
        let innovation = wrap(dtheta_rad - (self.x[2] - self.x[5]));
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
        self.x[2] = wrap(self.x[2]);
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
        let (xk, yk, tk) = (self.x[3], self.x[4], self.x[5]);
        let (dx, dy) = (self.x[0] - xk, self.x[1] - yk);
        let (s, c) = tk.sin_cos();
        let mut j = SMatrix::<f64, 3, 6>::zeros();
        // d/d(current)
        j[(0, 0)] = c;
        j[(0, 1)] = s;
        j[(1, 0)] = -s;
        j[(1, 1)] = c;
        j[(2, 2)] = 1.0;
        // d/d(clone)
        j[(0, 3)] = -c;
        j[(0, 4)] = -s;
        j[(0, 5)] = -s * dx + c * dy;
        j[(1, 3)] = s;
        j[(1, 4)] = -c;
        j[(1, 5)] = -c * dx - s * dy;
        j[(2, 5)] = -1.0;
        let m = j * self.p * j.transpose();
        (m + m.transpose()) * 0.5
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
    fn prediction_jacobians_match_finite_differences() {
        // The covariance prediction uses J_s; check it numerically on the mean update.
        let u = Vector3::new(0.08, 0.01, 0.05);
        let f = |p: Vector3<f64>| {
            let (s, c) = p.z.sin_cos();
            Vector3::new(p.x + c * u.x - s * u.y, p.y + s * u.x + c * u.y, p.z + u.z)
        };
        let p0: Vector3<f64> = Vector3::new(0.3, -0.2, 0.7);
        let (_, js, _) = compose_with_jacobians(&p0, &u);
        let h = 1e-6;
        for k in 0..3 {
            let mut d = Vector3::zeros();
            d[k] = h;
            let num = (f(p0 + d) - f(p0 - d)) / (2.0 * h);
            assert!((num - js.column(k)).norm() < 1e-9);
        }
    }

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
        let mut j = SMatrix::<f64, 3, 6>::zeros();
        for k in 0..6 {
            let mut d = V6::zeros();
            d[k] = 1e-6;
            j.set_column(k, &((between(&(f.x + d)) - between(&(f.x - d))) / 2e-6));
        }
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
