//! Linear Kalman filter (thesis §3.1, Eq 3.14–3.20), generic over small fixed dimensions.
//!
//! Prediction: `x̂⁻ = F x̂ + B u` (Eq 3.14), `P⁻ = F P Fᵀ + Q` (Eq 3.15).
//! Update: innovation `ν = z − H x̂⁻` (Eq 3.18), `S = H P⁻ Hᵀ + R` (Eq 3.19),
//! gain `W = P⁻ Hᵀ S⁻¹` (Eq 3.20), `x̂ = x̂⁻ + W ν` (Eq 3.16), `P = P⁻ − W S Wᵀ` (Eq 3.17,
//! symmetrised afterwards). The update can be gated: if the normalised innovation squared
//! `NIS = νᵀ S⁻¹ ν` exceeds a threshold (e.g. a χ² quantile, see [`super::chi2`]) the
//! measurement is rejected and the state left unchanged.

use super::ekf::ExtendedKalmanFilter;
use super::update::UpdateReport;
use crate::error::SlamError;
use nalgebra::{SMatrix, SVector};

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
