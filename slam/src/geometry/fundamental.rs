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

use super::linalg::{
    accumulate, mat3_from_row_major, nullspace9, smallest_eigvec, unit_frobenius, Matrix9,
};
use super::normalize::hartley;
use super::ransac::{ransac, RansacConfig, RansacProblem, RansacResult};
use crate::error::SlamError;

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

/// Matches in structure-of-arrays form, for tight residual loops.
#[derive(Debug, Clone, Default)]
pub(crate) struct Soa {
    pub u1: Vec<f64>,
    pub v1: Vec<f64>,
    pub u2: Vec<f64>,
    pub v2: Vec<f64>,
}

impl Soa {
    pub fn new(x1: &[Vector2<f64>], x2: &[Vector2<f64>]) -> Self {
        Soa {
            u1: x1.iter().map(|p| p.x).collect(),
            v1: x1.iter().map(|p| p.y).collect(),
            u2: x2.iter().map(|p| p.x).collect(),
            v2: x2.iter().map(|p| p.y).collect(),
        }
    }

    /// A copy in a fixed pseudo-random order (for early rejection on a prefix); deterministic.
    pub fn shuffled(&self) -> Self {
        let n = self.len();
        let mut idx: Vec<usize> = (0..n).collect();
        // Fisher–Yates with a fixed SplitMix64 stream.
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        for i in (1..n).rev() {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            idx.swap(i, (z % (i as u64 + 1)) as usize);
        }
        Soa {
            u1: idx.iter().map(|&i| self.u1[i]).collect(),
            v1: idx.iter().map(|&i| self.v1[i]).collect(),
            u2: idx.iter().map(|&i| self.u2[i]).collect(),
            v2: idx.iter().map(|&i| self.v2[i]).collect(),
        }
    }

    pub fn len(&self) -> usize {
        self.u1.len()
    }

    pub fn row(&self, i: usize) -> [f64; 9] {
        epipolar_row(self.u1[i], self.v1[i], self.u2[i], self.v2[i])
    }

    #[inline]
    pub fn sampson_sq(&self, m: &Matrix3<f64>, i: usize) -> f64 {
        sampson_sq(
            m,
            &Vector2::new(self.u1[i], self.v1[i]),
            &Vector2::new(self.u2[i], self.v2[i]),
        )
    }

    /// MSAC cost Σ min(d², τ²) of the Sampson distances with bail-out every 64 matches.
    pub fn sampson_cost(&self, m: &Matrix3<f64>, thresh_sq: f64, bail_out: f64) -> Option<f64> {
        let f: [f64; 9] = [
            m[(0, 0)],
            m[(0, 1)],
            m[(0, 2)],
            m[(1, 0)],
            m[(1, 1)],
            m[(1, 2)],
            m[(2, 0)],
            m[(2, 1)],
            m[(2, 2)],
        ];
        let mut total = 0.0;
        let n = self.len();
        let mut start = 0;
        while start < n {
            let end = (start + 64).min(n);
            let (u1, v1) = (&self.u1[start..end], &self.v1[start..end]);
            let (u2, v2) = (&self.u2[start..end], &self.v2[start..end]);
            let mut block = 0.0;
            for k in 0..u1.len() {
                let (x, y, xp, yp) = (u1[k], v1[k], u2[k], v2[k]);
                let a = f[0] * x + f[1] * y + f[2];
                let b = f[3] * x + f[4] * y + f[5];
                let c = f[6] * x + f[7] * y + f[8];
                let a2 = f[0] * xp + f[3] * yp + f[6];
                let b2 = f[1] * xp + f[4] * yp + f[7];
                let e = xp * a + yp * b + c;
                let den = a * a + b * b + a2 * a2 + b2 * b2;
                // e² ≤ τ² den ⇔ d² ≤ τ² (no division in the common case).
                let e2 = e * e;
                block += if e2 < thresh_sq * den {
                    e2 / den
                } else {
                    thresh_sq
                };
            }
            total += block;
            // Exact bail-out, plus a statistical one on the (shuffled) prefix: a model whose
            // partial cost exceeds the best model's pro-rata cost by 3 standard deviations
            // (each term lies in [0, τ²]) is rejected early (cf. the T(d,d) / SPRT tests).
            let m = end as f64;
            if total > bail_out
                || (end < n && total > bail_out * m / n as f64 + 1.5 * thresh_sq * m.sqrt())
            {
                return None;
            }
            start = end;
        }
        Some(total)
    }
}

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

/// RANSAC problem for F: Hartley-normalized points for fitting, pixels for residuals.
pub struct FundamentalProblem {
    norm: Soa,
    px: Soa,
    px_shuffled: Soa,
    t1: Matrix3<f64>,
    t2t: Matrix3<f64>,
}

impl FundamentalProblem {
    /// Prepares the problem (normalizes once).
    pub fn new(x1: &[Vector2<f64>], x2: &[Vector2<f64>]) -> Result<Self, SlamError> {
        check_input(x1, x2, 8)?;
        let (n1, n2) = (hartley(x1)?, hartley(x2)?);
        let a: Vec<_> = x1.iter().map(|p| n1.apply(p)).collect();
        let b: Vec<_> = x2.iter().map(|p| n2.apply(p)).collect();
        let px = Soa::new(x1, x2);
        Ok(FundamentalProblem {
            norm: Soa::new(&a, &b),
            px_shuffled: px.shuffled(),
            px,
            t1: n1.matrix(),
            t2t: n2.matrix().transpose(),
        })
    }

    fn denormalize(&self, f: &[f64; 9]) -> Option<Matrix3<f64>> {
        let f = enforce_rank2(&mat3_from_row_major(f));
        let f = unit_frobenius(self.t2t * f * self.t1);
        f.iter().all(|v| v.is_finite()).then_some(f)
    }
}

impl RansacProblem for FundamentalProblem {
    type Model = Matrix3<f64>;
    fn sample_size(&self) -> usize {
        8
    }
    fn num_data(&self) -> usize {
        self.px.len()
    }
    fn fit_minimal(&self, s: &[usize]) -> Vec<Matrix3<f64>> {
        let rows: Vec<[f64; 9]> = s.iter().map(|&i| self.norm.row(i)).collect();
        nullspace9(&rows, 1)
            .and_then(|b| self.denormalize(&b[0]))
            .into_iter()
            .collect()
    }
    fn fit_refine(&self, idx: &[usize]) -> Option<Matrix3<f64>> {
        let mut ata = Matrix9::zeros();
        for &i in idx {
            accumulate(&mut ata, &self.norm.row(i));
        }
        self.denormalize(&smallest_eigvec(ata)?)
    }
    fn residual_sq(&self, f: &Matrix3<f64>, i: usize) -> f64 {
        self.px.sampson_sq(f, i)
    }
    fn cost(&self, f: &Matrix3<f64>, thresh_sq: f64, bail_out: f64) -> Option<f64> {
        self.px_shuffled.sampson_cost(f, thresh_sq, bail_out)
    }
}

/// RANSAC fundamental matrix on (undistorted) pixel matches; `cfg.threshold` is the Sampson
/// distance in pixels (the thesis used 1 px).
pub fn ransac_fundamental(
    x1: &[Vector2<f64>],
    x2: &[Vector2<f64>],
    cfg: &RansacConfig,
) -> Result<RansacResult<Matrix3<f64>>, SlamError> {
    ransac(&FundamentalProblem::new(x1, x2)?, cfg)
}
