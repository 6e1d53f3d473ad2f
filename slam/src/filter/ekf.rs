//! Extended Kalman filter (thesis §3.2, Eq 3.21–3.27) with user-supplied models and Jacobians.
//!
//! Prediction: `x̂⁻ = f(x̂)` (Eq 3.21; any input `u` is captured by the closure),
//! `P⁻ = ∇F P ∇Fᵀ + Q` (Eq 3.22) with `∇F = ∂f/∂x` at `x̂`.
//! Update: `ν = z − h(x̂⁻)` — Eq 3.25 writes `∇H x̂⁻`, which is the linearised form; the
//! nonlinear prediction `h(x̂⁻)` is what the EKF evaluates — `S = ∇H P⁻ ∇Hᵀ + R` (Eq 3.26),
//! `W = P⁻ ∇Hᵀ S⁻¹` (Eq 3.27), `x̂ = x̂⁻ + W ν` (Eq 3.23), `P = P⁻ − W S Wᵀ` (Eq 3.24).
//! For angular measurements pass a residual function that wraps the difference.
//! Jacobians can be checked with [`super::numdiff::numerical_jacobian`].

use super::update::{check_cov, kalman_update, UpdateReport};
use crate::error::SlamError;
use nalgebra::{SMatrix, SVector};

/// Extended Kalman filter with an `N`-dimensional state.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtendedKalmanFilter<const N: usize> {
    x: SVector<f64, N>,
    p: SMatrix<f64, N, N>,
}

impl<const N: usize> ExtendedKalmanFilter<N> {
    /// Filter with initial mean and covariance (finite, symmetric, PSD).
    pub fn new(x0: SVector<f64, N>, p0: SMatrix<f64, N, N>) -> Result<Self, SlamError> {
        if !x0.iter().all(|v| v.is_finite()) {
            return Err(SlamError::NonFinite("initial state"));
        }
        check_cov(&p0, "initial covariance")?;
        Ok(Self { x: x0, p: p0 })
    }

    /// State mean.
    pub fn state(&self) -> &SVector<f64, N> {
        &self.x
    }

    /// State covariance.
    pub fn covariance(&self) -> &SMatrix<f64, N, N> {
        &self.p
    }

    /// Replaces mean and covariance (e.g. after augmenting or cloning state components).
    pub fn set(&mut self, x: SVector<f64, N>, p: SMatrix<f64, N, N>) -> Result<(), SlamError> {
        if !x.iter().all(|v| v.is_finite()) {
            return Err(SlamError::NonFinite("state"));
        }
        check_cov(&p, "covariance")?;
        self.x = x;
        self.p = (p + p.transpose()) * 0.5;
        Ok(())
    }

    /// Prediction (Eq 3.21–3.22) with the motion model `f`, its Jacobian `jac_f` and the process
    /// covariance `q` (already mapped into the state space). On error the state is unchanged.
    pub fn predict(
        &mut self,
        f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
        jac_f: impl Fn(&SVector<f64, N>) -> SMatrix<f64, N, N>,
        q: &SMatrix<f64, N, N>,
    ) -> Result<(), SlamError> {
        check_cov(q, "process covariance Q")?;
        let fx = jac_f(&self.x);
        let x = f(&self.x);
        let p = fx * self.p * fx.transpose() + q;
        let p = (p + p.transpose()) * 0.5;
        if !(x.iter().all(|v| v.is_finite()) && p.iter().all(|v| v.is_finite())) {
            return Err(SlamError::NonFinite("predicted state"));
        }
        self.x = x;
        self.p = p;
        Ok(())
    }

    /// Update (Eq 3.23–3.27) with measurement `z`, model `h` and its Jacobian `jac_h`,
    /// innovation `z − h(x)`. `gate = Some(g)` rejects the measurement when NIS > g.
    pub fn update<const M: usize>(
        &mut self,
        z: &SVector<f64, M>,
        h: impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
        jac_h: impl Fn(&SVector<f64, N>) -> SMatrix<f64, M, N>,
        r: &SMatrix<f64, M, M>,
        gate: Option<f64>,
    ) -> Result<UpdateReport<N, M>, SlamError> {
        self.update_with_residual(z, h, jac_h, r, gate, |a, b| a - b)
    }

    /// As [`Self::update`] with a custom residual `residual(z, h(x))` (e.g. wrapping angles).
    pub fn update_with_residual<const M: usize>(
        &mut self,
        z: &SVector<f64, M>,
        h: impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
        jac_h: impl Fn(&SVector<f64, N>) -> SMatrix<f64, M, N>,
        r: &SMatrix<f64, M, M>,
        gate: Option<f64>,
        residual: impl Fn(&SVector<f64, M>, &SVector<f64, M>) -> SVector<f64, M>,
    ) -> Result<UpdateReport<N, M>, SlamError> {
        if !z.iter().all(|v| v.is_finite()) {
            return Err(SlamError::NonFinite("measurement"));
        }
        let hx = h(&self.x);
        let nu = residual(z, &hx);
        let jh = jac_h(&self.x);
        kalman_update(&mut self.x, &mut self.p, nu, &jh, r, gate)
    }
}
