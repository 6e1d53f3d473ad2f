//! # Recursive state estimation (thesis §3.1–3.2)
//!
//! A linear Kalman filter ([`kf`], Eq 3.14–3.20), an extended Kalman filter with user-supplied
//! models and Jacobians ([`ekf`], Eq 3.21–3.27), χ² quantiles for innovation gating and NEES
//! bounds ([`chi2`]), the measurement update both filters share ([`update`]) and finite-difference
//! Jacobians for checking analytic ones ([`numdiff`]).
//! The encoder + visual-motion fusion filter (clone-augmented EKF) is
//! [`crate::vo::fusion::HeadingFusion`].

/// χ² quantiles and NEES bands, the consistency tests of the filters (§3.1–3.2).
pub mod chi2;
/// Extended Kalman filter (§3.2, Eq 3.21–3.27).
pub mod ekf;
/// Linear Kalman filter (§3.1, Eq 3.14–3.20).
pub mod kf;
/// Central finite-difference Jacobians, the one helper of every Jacobian test (not in the thesis).
pub mod numdiff;
/// The Kalman measurement update shared by the KF and the EKF (Eq 3.16–3.20, 3.23–3.27).
pub mod update;

pub use chi2::{chi2_cdf, chi2_quantile, chi2_quantile_wilson_hilferty, mean_nees_bounds};
pub use ekf::ExtendedKalmanFilter;
pub use kf::KalmanFilter;
pub use numdiff::{continuous_angle, numerical_jacobian};
pub use update::UpdateReport;
