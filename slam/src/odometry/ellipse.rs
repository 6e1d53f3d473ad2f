//! Covariance ellipses of the position block (thesis Eq 5.7: `x = V √D y`).
//!
//! For a 2×2 position covariance `P = V D Vᵀ`, the points `x = μ + s V √D y` with `y` on the unit
//! circle trace the ellipse `(x − μ)ᵀ P⁻¹ (x − μ) = s²`. With `s² = χ²₂(p)` the ellipse contains
//! the position with probability `p` (Gaussian); `χ²₂(0.95) = −2 ln 0.05 ≈ 5.991`.

use crate::error::SlamError;
use nalgebra::{Matrix2, Vector2};
use std::f64::consts::PI;

/// `χ²₂(0.95) = −2 ln(0.05)`: squared scale of the 95 % confidence ellipse.
pub const CHI2_2DOF_95: f64 = 5.991_464_547_107_979;

/// A confidence ellipse: centre, semi-axes and orientation.
#[derive(Debug, Clone, PartialEq)]
pub struct Ellipse {
    /// Centre (m).
    pub center: Vector2<f64>,
    /// Semi-major axis length (m).
    pub semi_major_m: f64,
    /// Semi-minor axis length (m).
    pub semi_minor_m: f64,
    /// Angle of the major axis from world x (rad).
    pub angle_rad: f64,
    /// Boundary points `μ + s V √D y_k`, `y_k = (cos φ_k, sin φ_k)`, φ_k = 2πk/n.
    pub points: Vec<Vector2<f64>>,
}

/// Ellipse of `cov` around `center` with squared scale `chi2_scale` (e.g. [`CHI2_2DOF_95`]),
/// sampled at `n_points` boundary points. Errors on non-finite input, non-PSD covariance,
/// non-positive scale or fewer than 3 points.
pub fn covariance_ellipse(
    center: Vector2<f64>,
    cov: &Matrix2<f64>,
    chi2_scale: f64,
    n_points: usize,
) -> Result<Ellipse, SlamError> {
    if !(center.iter().all(|v| v.is_finite()) && cov.iter().all(|v| v.is_finite())) {
        return Err(SlamError::NonFinite("ellipse input"));
    }
    if !(chi2_scale.is_finite() && chi2_scale > 0.0) {
        return Err(SlamError::InvalidParameter {
            name: "chi2_scale",
            reason: format!("must be positive, got {chi2_scale}"),
        });
    }
    if n_points < 3 {
        return Err(SlamError::InvalidParameter {
            name: "n_points",
            reason: format!("need at least 3, got {n_points}"),
        });
    }
    let sym = (cov + cov.transpose()) * 0.5;
    let eig = sym.symmetric_eigen();
    let tol = 1e-12 * (1.0 + sym.abs().max());
    if eig.eigenvalues.min() < -tol {
        return Err(SlamError::InvalidParameter {
            name: "cov",
            reason: "not positive semi-definite".into(),
        });
    }
    // Order: major axis first.
    let (i_max, i_min) = if eig.eigenvalues[0] >= eig.eigenvalues[1] {
        (0, 1)
    } else {
        (1, 0)
    };
    let d_max = eig.eigenvalues[i_max].max(0.0);
    let d_min = eig.eigenvalues[i_min].max(0.0);
    let v_max = eig.eigenvectors.column(i_max).into_owned();
    let v_min = eig.eigenvectors.column(i_min).into_owned();
    let s = chi2_scale.sqrt();
    let a = s * d_max.sqrt();
    let b = s * d_min.sqrt();
    let points = (0..n_points)
        .map(|k| {
            let phi = 2.0 * PI * k as f64 / n_points as f64;
            center + v_max * (a * phi.cos()) + v_min * (b * phi.sin())
        })
        .collect();
    Ok(Ellipse {
        center,
        semi_major_m: a,
        semi_minor_m: b,
        angle_rad: v_max[1].atan2(v_max[0]),
        points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_lie_on_mahalanobis_contour() {
        let cov = Matrix2::new(0.04, 0.015, 0.015, 0.01);
        let c = Vector2::new(1.0, -2.0);
        let e = covariance_ellipse(c, &cov, CHI2_2DOF_95, 64).unwrap();
        let inv = cov.try_inverse().unwrap();
        for p in &e.points {
            let d = p - c;
            let m = (d.transpose() * inv * d)[0];
            assert!((m - CHI2_2DOF_95).abs() < 1e-9, "{m}");
        }
        // Semi-axes from the eigenvalues.
        let ev = cov.symmetric_eigenvalues();
        let lmax = ev.max();
        assert!((e.semi_major_m - (CHI2_2DOF_95 * lmax).sqrt()).abs() < 1e-12);
        assert!(e.semi_major_m >= e.semi_minor_m);
    }

    #[test]
    fn axis_aligned_and_errors() {
        let cov = Matrix2::new(4.0, 0.0, 0.0, 1.0);
        let e = covariance_ellipse(Vector2::zeros(), &cov, 1.0, 4).unwrap();
        assert!((e.semi_major_m - 2.0).abs() < 1e-12 && (e.semi_minor_m - 1.0).abs() < 1e-12);
        assert!(e.angle_rad.sin().abs() < 1e-12);
        assert!((e.points[0].norm() - 2.0).abs() < 1e-12);
        assert!((CHI2_2DOF_95 + 2.0 * 0.05f64.ln()).abs() < 1e-12);
        let bad = Matrix2::new(1.0, 0.0, 0.0, -1.0);
        assert!(covariance_ellipse(Vector2::zeros(), &bad, 1.0, 8).is_err());
        assert!(covariance_ellipse(Vector2::zeros(), &cov, 0.0, 8).is_err());
        assert!(covariance_ellipse(Vector2::zeros(), &cov, 1.0, 2).is_err());
    }
}
