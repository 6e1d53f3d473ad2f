//! Linear Kalman filter (thesis §3.1, Eq 3.14–3.20), generic over small fixed dimensions.
//!
//! Prediction: `x̂⁻ = F x̂ + B u` (Eq 3.14), `P⁻ = F P Fᵀ + Q` (Eq 3.15).
//! Update: innovation `ν = z − H x̂⁻` (Eq 3.18), `S = H P⁻ Hᵀ + R` (Eq 3.19),
//! gain `W = P⁻ Hᵀ S⁻¹` (Eq 3.20), `x̂ = x̂⁻ + W ν` (Eq 3.16), `P = P⁻ − W S Wᵀ` (Eq 3.17,
//! symmetrised afterwards). The update can be gated: if the normalised innovation squared
//! `NIS = νᵀ S⁻¹ ν` exceeds a threshold (e.g. a χ² quantile, see [`super::chi2`]) the
//! measurement is rejected and the state left unchanged.

use super::ekf::ExtendedKalmanFilter;
use crate::error::SlamError;
use nalgebra::{SMatrix, SVector};

/// What an update did.
#[derive(Debug, Clone, PartialEq)]
pub struct UpdateReport<const N: usize, const M: usize> {
    /// Innovation `ν`.
    pub innovation: SVector<f64, M>,
    /// Innovation covariance `S`.
    pub innovation_cov: SMatrix<f64, M, M>,
    /// Kalman gain `W`.
    pub gain: SMatrix<f64, N, M>,
    /// Normalised innovation squared `νᵀ S⁻¹ ν`.
    pub nis: f64,
    /// False if the gate rejected the measurement (state unchanged).
    pub accepted: bool,
}

pub(crate) fn check_cov<const N: usize>(
    p: &SMatrix<f64, N, N>,
    what: &'static str,
) -> Result<(), SlamError> {
    if !p.iter().all(|v| v.is_finite()) {
        return Err(SlamError::NonFinite(what));
    }
    let scale = 1.0 + p.abs().max();
    if (p - p.transpose()).abs().max() > 1e-9 * scale {
        return Err(SlamError::InvalidParameter {
            name: what,
            reason: "not symmetric".into(),
        });
    }
    // All eigenvalues ≥ −δ ⇔ P + δI is positive definite (Cholesky succeeds).
    let delta = 1e-12 * scale;
    let shifted = (p + p.transpose()) * 0.5 + SMatrix::<f64, N, N>::identity() * delta;
    if shifted.cholesky().is_none() {
        return Err(SlamError::InvalidParameter {
            name: what,
            reason: "not positive semi-definite".into(),
        });
    }
    Ok(())
}

/// The shared Kalman update for a given innovation and measurement Jacobian: modifies `x`, `p`
/// in place unless gated out. Errors if `S` is not positive definite or inputs are non-finite.
pub(crate) fn kalman_update<const N: usize, const M: usize>(
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    innovation: SVector<f64, M>,
    h: &SMatrix<f64, M, N>,
    r: &SMatrix<f64, M, M>,
    gate: Option<f64>,
) -> Result<UpdateReport<N, M>, SlamError> {
    if !(innovation.iter().all(|v| v.is_finite()) && h.iter().all(|v| v.is_finite())) {
        return Err(SlamError::NonFinite("innovation or measurement Jacobian"));
    }
    check_cov(r, "measurement covariance R")?;
    let s = h * *p * h.transpose() + r;
    let s = (s + s.transpose()) * 0.5;
    let chol = s.cholesky().ok_or_else(|| {
        SlamError::Numerical("innovation covariance not positive definite".into())
    })?;
    let nis = innovation.dot(&chol.solve(&innovation));
    // W = P Hᵀ S⁻¹  ⇔  Wᵀ = S⁻¹ H P (S, P symmetric).
    let gain = chol.solve(&(h * *p)).transpose();
    let accepted = gate.is_none_or(|g| nis <= g);
    if accepted {
        let xn = *x + gain * innovation;
        let pn = *p - gain * s * gain.transpose();
        let pn = (pn + pn.transpose()) * 0.5;
        if !(xn.iter().all(|v| v.is_finite()) && pn.iter().all(|v| v.is_finite())) {
            return Err(SlamError::NonFinite("updated state"));
        }
        *x = xn;
        *p = pn;
    }
    Ok(UpdateReport {
        innovation,
        innovation_cov: s,
        gain,
        nis,
        accepted,
    })
}

/// Linear Kalman filter with an `N`-dimensional state: the [`ExtendedKalmanFilter`] with linear
/// models `f(x) = F x + B u`, `h(x) = H x` (whose Jacobians are `F` and `H`), so the predict and
/// update arithmetic exists once.
#[derive(Debug, Clone, PartialEq)]
pub struct KalmanFilter<const N: usize> {
    ekf: ExtendedKalmanFilter<N>,
}

impl<const N: usize> KalmanFilter<N> {
    /// Filter with initial mean `x0` and covariance `p0` (finite, symmetric, PSD).
    pub fn new(x0: SVector<f64, N>, p0: SMatrix<f64, N, N>) -> Result<Self, SlamError> {
        ExtendedKalmanFilter::new(x0, p0).map(|ekf| Self { ekf })
    }

    /// State mean.
    pub fn state(&self) -> &SVector<f64, N> {
        self.ekf.state()
    }

    /// State covariance.
    pub fn covariance(&self) -> &SMatrix<f64, N, N> {
        self.ekf.covariance()
    }

    /// Prediction without input: `x = F x`, `P = F P Fᵀ + Q`.
    pub fn predict(
        &mut self,
        f: &SMatrix<f64, N, N>,
        q: &SMatrix<f64, N, N>,
    ) -> Result<(), SlamError> {
        self.predict_with_input(
            f,
            &SMatrix::<f64, N, 1>::zeros(),
            &SVector::<f64, 1>::zeros(),
            q,
        )
    }

    /// Prediction with input (Eq 3.14–3.15): `x = F x + B u`, `P = F P Fᵀ + Q`. On error (a
    /// non-finite model, an invalid `Q` or a non-finite result) the state is unchanged.
    pub fn predict_with_input<const U: usize>(
        &mut self,
        f: &SMatrix<f64, N, N>,
        b: &SMatrix<f64, N, U>,
        u: &SVector<f64, U>,
        q: &SMatrix<f64, N, N>,
    ) -> Result<(), SlamError> {
        if !(f.iter().all(|v| v.is_finite())
            && b.iter().all(|v| v.is_finite())
            && u.iter().all(|v| v.is_finite()))
        {
            return Err(SlamError::NonFinite("prediction model"));
        }
        self.ekf.predict(|x| f * x + b * u, |_| *f, q)
    }

    /// Update with `z = H x + w`, `w ~ N(0, R)` (Eq 3.16–3.20). With `gate = Some(g)` the
    /// measurement is rejected when NIS > g.
    pub fn update<const M: usize>(
        &mut self,
        z: &SVector<f64, M>,
        h: &SMatrix<f64, M, N>,
        r: &SMatrix<f64, M, M>,
        gate: Option<f64>,
    ) -> Result<UpdateReport<N, M>, SlamError> {
        self.ekf.update(z, |x| h * x, |_| *h, r, gate)
    }
}
