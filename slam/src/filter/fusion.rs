//! EKF fusion of encoder odometry with visual-odometry rotation (thesis §3.2, §5.6).
//!
//! State `s = (x, y, θ, x_k, y_k, θ_k)`: the current body pose and a *clone* of the pose at
//! the last keyframe (stochastic cloning). Frames: world x forward, y left, θ CCW.
//!
//! * **Prediction** per encoder window: the current pose follows the exact differential-drive
//!   arc update of [`crate::odometry::model`] (same model and `Q` as dead reckoning); the clone
//!   is constant. `F = diag(J_s, I₃)`, `Q₆ = diag(J_i Q J_iᵀ, 0)`.
//! * **Keyframe** ([`OdometryFusion::mark_keyframe`]): the clone is overwritten by the current
//!   pose, `P ← A P Aᵀ` with `A = [[I, 0], [I, 0]]`, so the clone carries the full correlation
//!   with the current pose.
//! * **Rotation update**: VO measures the relative rotation between the keyframe and the current
//!   frame, `Δθ_vo = θ − θ_k + w`, `H = [0 0 1 0 0 −1]`, wrapped residual.
//! * **Direction update** (optional): VO's unit translation between the two frames, expressed in
//!   the keyframe body frame as a bearing `φ = atan2(Δy, Δx) − θ_k`, `(Δx, Δy) = p − p_k`
//!   (callers convert a camera-frame direction with the camera extrinsics first). Needs a
//!   baseline of at least [`FusionConfig::min_baseline_m`].
//!
//! Why cloning: `Δθ_vo` is *relative*. Turning it into an absolute heading measurement
//! `θ_k,fused + Δθ_vo` and updating θ with it would treat the prior heading as independent of
//! the measurement, counting the keyframe-heading information twice and making the filter
//! over-confident (inconsistent). With the clone, `S = P_θθ + P_kk − 2P_θk + σ²` is exactly the
//! variance of the relative-rotation innovation, so the update is consistent.
//!
//! Usage per keyframe interval: [`OdometryFusion::predict`] for every encoder window, then at
//! the next processed frame [`OdometryFusion::update_rotation`] with the VO rotation between the
//! last keyframe and this frame (and optionally [`OdometryFusion::update_direction`]), then
//! [`OdometryFusion::mark_keyframe`] to make this frame the new reference.
//!
//! Every update is gated by the χ² test `NIS ≤ χ²₁(gate_probability)` (unless disabled);
//! rejected measurements leave the state unchanged and are reported in [`GateOutcome`].

use super::chi2::chi2_quantile;
use super::ekf::ExtendedKalmanFilter;
use crate::error::SlamError;
use crate::odometry::{wrap_angle, DiffDriveModel, Pose2, RobotGeometry, WheelReading};
use nalgebra::{Matrix1, Matrix3, RowSVector, SMatrix, SVector, Vector1, Vector3};

type V6 = SVector<f64, 6>;
type M6 = SMatrix<f64, 6, 6>;

/// Configuration of the fusion filter.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FusionConfig {
    /// Robot geometry.
    pub geometry: RobotGeometry,
    /// Encoder noise per wheel and window (RPM); thesis: 1.144.
    pub sigma_rpm: f64,
    /// Probability of the χ²₁ innovation gate (e.g. 0.99): measurements whose NIS exceeds
    /// `χ²₁(p)` are rejected. `None` disables gating.
    pub gate_probability: Option<f64>,
    /// Minimum keyframe-to-current baseline for a direction update (m).
    pub min_baseline_m: f64,
}

impl Default for FusionConfig {
    fn default() -> Self {
        Self {
            geometry: RobotGeometry::default(),
            sigma_rpm: 1.144,
            gate_probability: Some(0.99),
            min_baseline_m: 0.02,
        }
    }
}

/// Result of a gated measurement update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GateOutcome {
    /// Whether the measurement passed the gate and was applied.
    pub accepted: bool,
    /// Normalised innovation squared.
    pub nis: f64,
    /// Innovation (rad).
    pub innovation_rad: f64,
    /// Gate threshold used.
    pub threshold: f64,
}

/// Encoder + VO-rotation EKF with a cloned keyframe pose.
#[derive(Debug, Clone, PartialEq)]
pub struct OdometryFusion {
    model: DiffDriveModel,
    ekf: ExtendedKalmanFilter<6>,
    gate: f64,
    min_baseline_m: f64,
}

impl OdometryFusion {
    /// Starts at `initial` with covariance `initial_cov`; the initial pose is the first keyframe.
    pub fn new(
        config: FusionConfig,
        initial: Pose2,
        initial_cov: Matrix3<f64>,
    ) -> Result<Self, SlamError> {
        let model = DiffDriveModel::new(config.geometry, config.sigma_rpm)?;
        if !initial.is_finite() {
            return Err(SlamError::NonFinite("initial pose"));
        }
        if !(config.min_baseline_m.is_finite() && config.min_baseline_m > 0.0) {
            return Err(SlamError::InvalidParameter {
                name: "min_baseline_m",
                reason: format!("must be positive, got {}", config.min_baseline_m),
            });
        }
        let gate = match config.gate_probability {
            Some(p) => chi2_quantile(p, 1)?,
            None => f64::INFINITY,
        };
        let v = initial.to_vector();
        let x = V6::new(v[0], v[1], v[2], v[0], v[1], v[2]);
        let mut p = M6::zeros();
        for (r0, c0) in [(0, 0), (0, 3), (3, 0), (3, 3)] {
            p.fixed_view_mut::<3, 3>(r0, c0).copy_from(&initial_cov);
        }
        Ok(Self {
            model,
            ekf: ExtendedKalmanFilter::new(x, p)?,
            gate,
            min_baseline_m: config.min_baseline_m,
        })
    }

    /// Current pose estimate.
    pub fn pose(&self) -> Pose2 {
        let s = self.ekf.state();
        Pose2::new(s[0], s[1], s[2])
    }

    /// Covariance of the current pose.
    pub fn covariance(&self) -> Matrix3<f64> {
        self.ekf.covariance().fixed_view::<3, 3>(0, 0).into_owned()
    }

    /// Pose of the last keyframe (as filtered now).
    pub fn keyframe_pose(&self) -> Pose2 {
        let s = self.ekf.state();
        Pose2::new(s[3], s[4], s[5])
    }

    /// Full 6×6 covariance of (current pose, keyframe clone).
    pub fn full_covariance(&self) -> &M6 {
        self.ekf.covariance()
    }

    /// χ²₁ gate threshold in use (∞ when gating is disabled).
    pub fn gate_threshold(&self) -> f64 {
        self.gate
    }

    /// Prediction with one encoder reading.
    pub fn predict(&mut self, reading: &WheelReading) -> Result<(), SlamError> {
        reading.validate()?;
        let inc = self.model.increment(reading);
        let pose = self.ekf.state().fixed_rows::<3>(0).into_owned();
        let js = DiffDriveModel::jacobian_state(&pose, &inc);
        let ji = DiffDriveModel::jacobian_input(&pose);
        let qb = ji * self.model.body_noise(reading) * ji.transpose();
        let mut q = M6::zeros();
        q.fixed_view_mut::<3, 3>(0, 0).copy_from(&qb);
        self.ekf.predict(
            |s| {
                let p = DiffDriveModel::apply(&s.fixed_rows::<3>(0).into_owned(), &inc);
                V6::new(p[0], p[1], p[2], s[3], s[4], s[5])
            },
            |_| {
                let mut f = M6::identity();
                f.fixed_view_mut::<3, 3>(0, 0).copy_from(&js);
                f
            },
            &q,
        )
    }

    /// Makes the current pose the new keyframe (clones it with its correlations).
    pub fn mark_keyframe(&mut self) -> Result<(), SlamError> {
        let mut a = SMatrix::<f64, 6, 6>::zeros();
        a.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        a.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&Matrix3::identity());
        let x = a * self.ekf.state();
        let p = a * self.ekf.covariance() * a.transpose();
        self.ekf.set(x, p)
    }

    fn check_sigma(sigma_rad: f64) -> Result<(), SlamError> {
        if !(sigma_rad.is_finite() && sigma_rad > 0.0) {
            return Err(SlamError::InvalidParameter {
                name: "sigma_rad",
                reason: format!("must be finite and positive, got {sigma_rad}"),
            });
        }
        Ok(())
    }

    fn scalar_update(
        &mut self,
        z: f64,
        sigma_rad: f64,
        h: impl Fn(&V6) -> f64,
        jac: RowSVector<f64, 6>,
    ) -> Result<GateOutcome, SlamError> {
        Self::check_sigma(sigma_rad)?;
        if !z.is_finite() {
            return Err(SlamError::NonFinite("VO measurement"));
        }
        let r = Matrix1::new(sigma_rad * sigma_rad);
        let rep = self.ekf.update_with_residual(
            &Vector1::new(z),
            |s| Vector1::new(h(s)),
            |_| jac,
            &r,
            Some(self.gate),
            |a, b| Vector1::new(wrap_angle(a[0] - b[0])),
        )?;
        if rep.accepted {
            // Keep headings wrapped.
            let mut x = *self.ekf.state();
            x[2] = wrap_angle(x[2]);
            x[5] = wrap_angle(x[5]);
            let p = *self.ekf.covariance();
            self.ekf.set(x, p)?;
        }
        Ok(GateOutcome {
            accepted: rep.accepted,
            nis: rep.nis,
            innovation_rad: rep.innovation[0],
            threshold: self.gate,
        })
    }

    /// Update with the VO relative rotation `dtheta_vo_rad` (current frame w.r.t. the last
    /// keyframe, CCW) of standard deviation `sigma_rad`.
    pub fn update_rotation(
        &mut self,
        dtheta_vo_rad: f64,
        sigma_rad: f64,
    ) -> Result<GateOutcome, SlamError> {
        let jac = RowSVector::<f64, 6>::from_row_slice(&[0.0, 0.0, 1.0, 0.0, 0.0, -1.0]);
        self.scalar_update(dtheta_vo_rad, sigma_rad, |s| wrap_angle(s[2] - s[5]), jac)
    }

    /// Update with the VO translation direction: bearing of the keyframe→current displacement in
    /// the keyframe body frame (rad, CCW from the keyframe's forward axis), std `sigma_rad`.
    /// Errors with [`SlamError::Degenerate`] if the estimated baseline is below
    /// [`FusionConfig::min_baseline_m`].
    pub fn update_direction(
        &mut self,
        bearing_rad: f64,
        sigma_rad: f64,
    ) -> Result<GateOutcome, SlamError> {
        let s = self.ekf.state();
        let w = Vector3::new(s[0] - s[3], s[1] - s[4], 0.0);
        let d2 = w[0] * w[0] + w[1] * w[1];
        if d2.sqrt() < self.min_baseline_m {
            return Err(SlamError::Degenerate(
                "baseline too short for a direction update",
            ));
        }
        let (gx, gy) = (-w[1] / d2, w[0] / d2);
        let jac = RowSVector::<f64, 6>::from_row_slice(&[gx, gy, 0.0, -gx, -gy, -1.0]);
        self.scalar_update(bearing_rad, sigma_rad, Self::bearing, jac)
    }

    /// Predicted bearing `atan2(y − y_k, x − x_k) − θ_k` of a state.
    fn bearing(s: &V6) -> f64 {
        wrap_angle((s[1] - s[4]).atan2(s[0] - s[3]) - s[5])
    }

    /// The measurement functions and their analytic Jacobians at a state, for checking:
    /// `[(h_rot, H_rot), (h_dir, H_dir)]`.
    pub fn measurement_models(state: &V6) -> [(f64, RowSVector<f64, 6>); 2] {
        let w = (state[0] - state[3], state[1] - state[4]);
        let d2 = w.0 * w.0 + w.1 * w.1;
        let (gx, gy) = (-w.1 / d2, w.0 / d2);
        [
            (
                wrap_angle(state[2] - state[5]),
                RowSVector::<f64, 6>::from_row_slice(&[0.0, 0.0, 1.0, 0.0, 0.0, -1.0]),
            ),
            (
                Self::bearing(state),
                RowSVector::<f64, 6>::from_row_slice(&[gx, gy, 0.0, -gx, -gy, -1.0]),
            ),
        ]
    }
}
