//! The Kalman measurement update shared by the linear and the extended filter (thesis Eq 3.16–3.20,
//! Eq 3.23–3.27 in the EKF's linearised form).
//!
//! Innovation `ν = z − ẑ` (Eq 3.18), `S = H P⁻ Hᵀ + R` (Eq 3.19), gain `W = P⁻ Hᵀ S⁻¹` (Eq 3.20),
//! `x̂ = x̂⁻ + W ν` (Eq 3.16), `P = P⁻ − W S Wᵀ` (Eq 3.17, symmetrised afterwards). A gate on the
//! normalised innovation squared `NIS = νᵀ S⁻¹ ν` can reject the measurement, leaving the state
//! unchanged. [`super::kf`] and [`super::ekf`] both call [`kalman_update`], so neither depends on
//! the other for it.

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
