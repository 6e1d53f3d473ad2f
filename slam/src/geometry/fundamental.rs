//! The fundamental matrix by the normalized 8-point algorithm (thesis Eq 4.81, 4.89–4.91) and
//! its RANSAC estimation with the Sampson distance.
//!
//! x2ᵀ F x1 = 0 for pixel points x1 (view 1) and x2 (view 2) in homogeneous form. Each match
//! gives one row of A f = 0 with f = F in row-major order and
//! a = [u2u1, u2v1, u2, v2u1, v2v1, v2, u1, v1, 1] (Eq 4.90, x̃' = view 2). The points are
//! Hartley-normalized first ([`super::normalize`]); f is the exact nullspace for 8 points or the
//! least-squares one (smallest eigenvector of AᵀA) for more; rank 2 is enforced by zeroing the
//! smallest singular value (Frobenius-closest rank-2 matrix); F = T2ᵀ F̂ T1.
//!
//! Residual: the Sampson distance, the first-order distance of (x1, x2) to the variety
//! x2ᵀFx1 = 0 in the joint 4-D image space: d² = (x2ᵀFx1)² / ((Fx1)₁² + (Fx1)₂² + (Fᵀx2)₁² + (Fᵀx2)₂²),
//! in pixels. With isotropic pixel noise σ it is ≈ σ²·χ²₁ distributed, so τ = 2σ keeps ≈ 95 %.

use nalgebra::{Matrix3, Vector2};

use super::epipolar::{EpipolarProblem, EpipolarSolver};
use super::linalg::{
    accumulate, mat3_from_row_major, nullspace9, smallest_eigvec, unit_frobenius, Matrix9,
};
use super::normalize::hartley;
use super::ransac::{ransac, RansacConfig, RansacResult};
use super::sampson::epipolar_row;
use crate::error::SlamError;

/// The Frobenius-closest rank-2 matrix (smallest singular value set to zero).
pub fn enforce_rank2(f: &Matrix3<f64>) -> Matrix3<f64> {
    let svd = f.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return *f;
    };
    let mut s = svd.singular_values;
    s[2] = 0.0;
    u * Matrix3::from_diagonal(&s) * vt
}

fn check_input(x1: &[Vector2<f64>], x2: &[Vector2<f64>], needed: usize) -> Result<(), SlamError> {
    if x1.len() != x2.len() {
        return Err(SlamError::InvalidParameter {
            name: "x1/x2",
            reason: format!("lengths differ: {} vs {}", x1.len(), x2.len()),
        });
    }
    if x1.len() < needed {
        return Err(SlamError::TooFewPoints {
            got: x1.len(),
            needed,
        });
    }
    Ok(())
}

/// Normalized 8-point algorithm on n ≥ 8 matches (least squares for n > 8), unit Frobenius norm.
pub fn eight_point(x1: &[Vector2<f64>], x2: &[Vector2<f64>]) -> Result<Matrix3<f64>, SlamError> {
    check_input(x1, x2, 8)?;
    let (t1, t2) = (hartley(x1)?, hartley(x2)?);
    let mut ata = Matrix9::zeros();
    for (p, q) in x1.iter().zip(x2) {
        let (a, b) = (t1.apply(p), t2.apply(q));
        accumulate(&mut ata, &epipolar_row(a.x, a.y, b.x, b.y));
    }
    let f = smallest_eigvec(ata).ok_or(SlamError::Numerical("8-point eigen".into()))?;
    let f = enforce_rank2(&mat3_from_row_major(&f));
    let f = unit_frobenius(t2.matrix().transpose() * f * t1.matrix());
    if f.iter().all(|v| v.is_finite()) {
        Ok(f)
    } else {
        Err(SlamError::Numerical("8-point produced non-finite F".into()))
    }
}

/// The normalized 8-point solver for F (exact nullspace of 8 rows, least squares for more,
/// rank 2 enforced, denormalized, unit Frobenius norm).
#[derive(Debug, Clone, Copy, Default)]
pub struct EightPoint;

impl EightPoint {
    fn denormalize(p: &FundamentalProblem, f: &[f64; 9]) -> Option<Matrix3<f64>> {
        let f = enforce_rank2(&mat3_from_row_major(f));
        let f = unit_frobenius(p.t2t * f * p.t1);
        f.iter().all(|v| v.is_finite()).then_some(f)
    }
}

impl EpipolarSolver for EightPoint {
    const SAMPLE_SIZE: usize = 8;
    fn check(x1: &[Vector2<f64>], x2: &[Vector2<f64>]) -> Result<(), SlamError> {
        check_input(x1, x2, 8)
    }
    fn fit_minimal(p: &FundamentalProblem, s: &[usize]) -> Vec<Matrix3<f64>> {
        let rows: Vec<[f64; 9]> = s.iter().map(|&i| p.normalized_row(i)).collect();
        nullspace9(&rows, 1)
            .and_then(|b| Self::denormalize(p, &b[0]))
            .into_iter()
            .collect()
    }
    fn fit_refine(p: &FundamentalProblem, idx: &[usize]) -> Option<Matrix3<f64>> {
        Self::denormalize(p, &smallest_eigvec(p.normal_matrix(idx))?)
    }
}

/// RANSAC problem for F: matches stored once (scrambled, pixels); Hartley normalization is
/// applied on the fly when fitting.
pub type FundamentalProblem = EpipolarProblem<EightPoint>;

/// RANSAC fundamental matrix on (undistorted) pixel matches; `cfg.threshold` is the Sampson
/// distance in pixels (the thesis used 1 px).
pub fn ransac_fundamental(
    x1: &[Vector2<f64>],
    x2: &[Vector2<f64>],
    cfg: &RansacConfig,
) -> Result<RansacResult<Matrix3<f64>>, SlamError> {
    ransac(&FundamentalProblem::new(x1, x2)?, cfg)
}
