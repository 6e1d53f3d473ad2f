//! Model selection between the epipolar (F) and homography (H) models by Torr's Geometric
//! Robust Information Criterion, and pure-rotation detection.
//!
//! GRIC = Σᵢ ρ(eᵢ²/σ²) + λ₁ d n + λ₂ k, ρ(x) = min(x, λ₃ (r − d)), with r = 4 (dimension of the
//! data: two image points), λ₁ = ln r, λ₂ = ln(r n), λ₃ = 2; d is the model manifold dimension
//! and k the number of model parameters: F has d = 3, k = 7; H has d = 2, k = 8. eᵢ² must be the
//! squared 4-D distance of match i to the model manifold (Sampson distance for F, the halved
//! symmetric transfer error for H, see [`super::homography::transfer_error_sq`]), σ the image
//! noise. The model with the smaller GRIC is selected: H for a planar scene (or a pure rotation),
//! F for a general scene with translation.
//!
//! Pure rotation: the best rotation R* aligning the bearing vectors (Wahba's problem, solved with
//! the SVD of Σ b₂ b₁ᵀ) is found on the inliers; if the median rotation-compensated parallax
//! ∠(b₂, R* b₁) is below a threshold, translation is unobservable and the result is flagged.

use nalgebra::{Matrix3, Vector2, Vector3};

use super::linalg::median;
use super::triangulate::rotation_compensated_angle;

/// GRIC score of a model with manifold dimension `d` and `k` parameters in r = 4 dimensional
/// data, from squared residuals and the noise standard deviation σ (same units).
pub fn gric(residuals_sq: &[f64], sigma: f64, d: usize, k: usize) -> f64 {
    let r: f64 = 4.0;
    let n = residuals_sq.len() as f64;
    let (l1, l2, l3) = (r.ln(), (r * n).ln(), 2.0);
    let cap = l3 * (r - d as f64);
    let s2 = sigma * sigma;
    let data: f64 = residuals_sq
        .iter()
        .map(|&e| {
            if e.is_finite() {
                (e / s2).min(cap)
            } else {
                cap
            }
        })
        .sum();
    data + l1 * d as f64 * n + l2 * k as f64
}

/// GRIC of the fundamental-matrix model (d = 3, k = 7).
pub fn gric_fundamental(residuals_sq: &[f64], sigma: f64) -> f64 {
    gric(residuals_sq, sigma, 3, 7)
}

/// GRIC of the homography model (d = 2, k = 8).
pub fn gric_homography(residuals_sq: &[f64], sigma: f64) -> f64 {
    gric(residuals_sq, sigma, 2, 8)
}

/// Least-squares rotation R* = argmin Σ ‖b₂ − R b₁‖² over the masked matches (unit bearings of
/// normalized points). `None` with fewer than 2 matches or a degenerate configuration.
pub fn rotation_fit(
    x1n: &[Vector2<f64>],
    x2n: &[Vector2<f64>],
    mask: Option<&[bool]>,
) -> Option<Matrix3<f64>> {
    let mut m = Matrix3::zeros();
    let mut count = 0;
    for i in 0..x1n.len().min(x2n.len()) {
        if !mask.is_none_or(|mk| mk.get(i).copied().unwrap_or(false)) {
            continue;
        }
        let b1 = Vector3::new(x1n[i].x, x1n[i].y, 1.0).normalize();
        let b2 = Vector3::new(x2n[i].x, x2n[i].y, 1.0).normalize();
        m += b2 * b1.transpose();
        count += 1;
    }
    if count < 2 || !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let svd = m.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    if !(svd.singular_values[1] > 1e-12 * svd.singular_values[0]) {
        return None;
    }
    let d = (u * vt).determinant().signum();
    Some(u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * vt)
}

/// Median rotation-compensated parallax (degrees) of the masked matches under rotation `r`.
pub fn median_parallax_deg(
    r: &Matrix3<f64>,
    x1n: &[Vector2<f64>],
    x2n: &[Vector2<f64>],
    mask: Option<&[bool]>,
) -> f64 {
    let angles: Vec<f64> = (0..x1n.len().min(x2n.len()))
        .filter(|&i| mask.is_none_or(|mk| mk.get(i).copied().unwrap_or(false)))
        .map(|i| rotation_compensated_angle(r, &x1n[i], &x2n[i]).to_degrees())
        .collect();
    median(&angles)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn gric_penalties_and_cap() {
        // Perfect fits: the score is just the penalty terms.
        let z = vec![0.0; 100];
        let pf = 4f64.ln() * 3.0 * 100.0 + (400f64).ln() * 7.0;
        assert!((gric_fundamental(&z, 1.0) - pf).abs() < 1e-9);
        let ph = 4f64.ln() * 2.0 * 100.0 + (400f64).ln() * 8.0;
        assert!((gric_homography(&z, 1.0) - ph).abs() < 1e-9);
        // Outliers are capped at λ₃ (r − d).
        let big = vec![1e9; 10];
        assert!((gric(&big, 1.0, 3, 7) - gric(&[2.0; 10], 1.0, 3, 7)).abs() < 1e-9);
        assert!((gric(&big, 1.0, 2, 8) - gric(&[4.0; 10], 1.0, 2, 8)).abs() < 1e-9);
    }

    #[test]
    fn rotation_fit_is_exact_for_pure_rotation() {
        let r = *Rotation3::from_euler_angles(0.02, -0.1, 0.05).matrix();
        let mut x1 = Vec::new();
        let mut x2 = Vec::new();
        for i in 0..20 {
            let p = Vector3::new((i as f64 * 0.37).sin(), (i as f64 * 0.71).cos() * 0.5, 3.0);
            let q = r * p;
            x1.push(p.xy() / p.z);
            x2.push(q.xy() / q.z);
        }
        let rf = rotation_fit(&x1, &x2, None).unwrap();
        assert!((rf - r).norm() < 1e-12);
        assert!(median_parallax_deg(&rf, &x1, &x2, None) < 1e-9);
    }
}
