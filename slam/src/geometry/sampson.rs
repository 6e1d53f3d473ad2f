//! The epipolar constraint `x2ᵀ M x1 = 0` (thesis Eq 4.90) for M = F in pixels or E in normalized
//! coordinates: one linear row of the system that the 8-point and 5-point solvers stack, and the
//! Sampson distance, the first-order geometric error of a match under M that every epipolar
//! estimator scores with. A leaf module, so that [`super::fundamental`], [`super::five_point`] and
//! [`super::epipolar`] share it without depending on one another.

use nalgebra::{Matrix3, Vector2};

/// One row of the epipolar system for x2ᵀ M x1 = 0 (Eq 4.90).
#[inline]
pub(crate) fn epipolar_row(u1: f64, v1: f64, u2: f64, v2: f64) -> [f64; 9] {
    [u2 * u1, u2 * v1, u2, v2 * u1, v2 * v1, v2, u1, v1, 1.0]
}

/// Squared Sampson distance of a match under an epipolar matrix M (F in pixels or E in
/// normalized coordinates); +∞ when it is undefined (match on both epipoles).
#[inline]
pub fn sampson_sq(m: &Matrix3<f64>, x1: &Vector2<f64>, x2: &Vector2<f64>) -> f64 {
    let a = m[(0, 0)] * x1.x + m[(0, 1)] * x1.y + m[(0, 2)];
    let b = m[(1, 0)] * x1.x + m[(1, 1)] * x1.y + m[(1, 2)];
    let c = m[(2, 0)] * x1.x + m[(2, 1)] * x1.y + m[(2, 2)];
    let a2 = m[(0, 0)] * x2.x + m[(1, 0)] * x2.y + m[(2, 0)];
    let b2 = m[(0, 1)] * x2.x + m[(1, 1)] * x2.y + m[(2, 1)];
    let e = x2.x * a + x2.y * b + c;
    let den = a * a + b * b + a2 * a2 + b2 * b2;
    if den > 0.0 {
        e * e / den
    } else {
        f64::INFINITY
    }
}
