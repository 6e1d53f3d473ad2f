//! Linear Kalman filter (thesis §3.1, Eq 3.14–3.20), generic over small fixed dimensions.
//!
//! Prediction: `x̂⁻ = F x̂ + B u` (Eq 3.14), `P⁻ = F P Fᵀ + Q` (Eq 3.15).
//! Update: innovation `ν = z − H x̂⁻` (Eq 3.18), `S = H P⁻ Hᵀ + R` (Eq 3.19),
//! gain `W = P⁻ Hᵀ S⁻¹` (Eq 3.20), `x̂ = x̂⁻ + W ν` (Eq 3.16), `P = P⁻ − W S Wᵀ` (Eq 3.17,
//! symmetrised afterwards). The update can be gated: if the normalised innovation squared
//! `NIS = νᵀ S⁻¹ ν` exceeds a threshold (e.g. a χ² quantile, see [`super::chi2`]) the
//! measurement is rejected and the state left unchanged.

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

/// Linear Kalman filter with an `N`-dimensional state.
#[derive(Debug, Clone, PartialEq)]
pub struct KalmanFilter<const N: usize> {
    x: SVector<f64, N>,
    p: SMatrix<f64, N, N>,
}

impl<const N: usize> KalmanFilter<N> {
    /// Filter with initial mean `x0` and covariance `p0` (finite, symmetric, PSD).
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

    /// Prediction with input (Eq 3.14–3.15): `x = F x + B u`, `P = F P Fᵀ + Q`.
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
        check_cov(q, "process covariance Q")?;
        let x = f * self.x + b * u;
        let p = f * self.p * f.transpose() + q;
        self.x = x;
        self.p = (p + p.transpose()) * 0.5;
        Ok(())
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
        if !z.iter().all(|v| v.is_finite()) {
            return Err(SlamError::NonFinite("measurement"));
        }
        let nu = z - h * self.x;
        kalman_update(&mut self.x, &mut self.p, nu, h, r, gate)
    }
}
