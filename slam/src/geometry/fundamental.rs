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
use super::normalize::{hartley, Normalization};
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

/// Row-major copy of a 3×3 matrix.
#[inline]
fn row_major(m: &Matrix3<f64>) -> [f64; 9] {
    std::array::from_fn(|k| m[(k / 3, k % 3)])
}

/// Squared Sampson distance with F given row-major.
#[inline(always)]
fn sampson_kernel(f: &[f64; 9], x: f64, y: f64, xp: f64, yp: f64) -> f64 {
    let a = f[0] * x + f[1] * y + f[2];
    let b = f[3] * x + f[4] * y + f[5];
    let c = f[6] * x + f[7] * y + f[8];
    let a2 = f[0] * xp + f[3] * yp + f[6];
    let b2 = f[1] * xp + f[4] * yp + f[7];
    let e = xp * a + yp * b + c;
    e * e / (a * a + b * b + a2 * a2 + b2 * b2)
}

/// Matches stored once, in a fixed scrambled order (the stride permutation i ↦ (i·P) mod n,
/// P ≈ 0.618 n coprime to n) so that a prefix is a fair sample for early rejection; `perm` maps
/// a stored position to the caller's index. All RANSAC-internal indices are stored positions;
/// the final mask is unscrambled once. Deterministic.
#[derive(Debug, Clone, Default)]
pub(crate) struct Matches {
    pub soa: Soa,
    perm: Vec<u32>,
}

impl Matches {
    pub fn new(x1: &[Vector2<f64>], x2: &[Vector2<f64>]) -> Self {
        let n = x1.len().min(x2.len());
        let mut m = Matches {
            soa: Soa {
                u1: Vec::with_capacity(n),
                v1: Vec::with_capacity(n),
                u2: Vec::with_capacity(n),
                v2: Vec::with_capacity(n),
            },
            perm: Vec::with_capacity(n),
        };
        if n == 0 {
            return m;
        }
        let gcd = |mut a: usize, mut b: usize| {
            while b != 0 {
                (a, b) = (b, a % b);
            }
            a
        };
        let mut p = ((n as f64 * 0.618_033_988_75) as usize).max(1);
        while gcd(p, n) != 1 {
            p += 1;
        }
        let mut i = 0;
        for _ in 0..n {
            m.soa.u1.push(x1[i].x);
            m.soa.v1.push(x1[i].y);
            m.soa.u2.push(x2[i].x);
            m.soa.v2.push(x2[i].y);
            m.perm.push(i as u32);
            i += p;
            if i >= n {
                i -= n;
            }
        }
        m
    }

    pub fn len(&self) -> usize {
        self.perm.len()
    }

    /// The match stored at position `k`: (u1, v1, u2, v2).
    #[inline]
    pub fn get(&self, k: usize) -> (f64, f64, f64, f64) {
        (
            self.soa.u1[k],
            self.soa.v1[k],
            self.soa.u2[k],
            self.soa.v2[k],
        )
    }

    /// Maps a mask in stored order to the caller's order.
    pub fn unscramble(&self, mask: Vec<bool>) -> Vec<bool> {
        let mut out = vec![false; mask.len()];
        for (k, &b) in mask.iter().enumerate() {
            if let Some(&i) = self.perm.get(k) {
                out[i as usize] = b;
            }
        }
        out
    }

    pub fn sampson_sq(&self, m: &Matrix3<f64>, i: usize) -> f64 {
        let (a, b, c, d) = self.get(i);
        sampson_sq(m, &Vector2::new(a, b), &Vector2::new(c, d))
    }

    /// Indices of the first `max` inliers in stored order; returns the number scanned.
    pub fn inlier_prefix(
        &self,
        m: &Matrix3<f64>,
        thresh_sq: f64,
        max: usize,
        out: &mut Vec<usize>,
    ) -> usize {
        let f = row_major(m);
        let n = self.len();
        let mut k = 0;
        while k + 4 <= n {
            let d = self.soa.sampson4(&f, k);
            for (l, &dl) in d.iter().enumerate() {
                if dl <= thresh_sq {
                    out.push(k + l);
                }
            }
            k += 4;
            if out.len() >= max {
                return k;
            }
        }
        while k < n {
            let s = &self.soa;
            if sampson_kernel(&f, s.u1[k], s.v1[k], s.u2[k], s.v2[k]) <= thresh_sq {
                out.push(k);
            }
            k += 1;
        }
        n
    }

    /// Inlier mask in stored order; returns (count, MSAC cost).
    pub fn classify(&self, m: &Matrix3<f64>, thresh_sq: f64, mask: &mut [bool]) -> (usize, f64) {
        let f = row_major(m);
        let s = &self.soa;
        let (mut count, mut cost) = (0, 0.0);
        let n = self.len().min(mask.len());
        let mut k = 0;
        while k + 4 <= n {
            let d = s.sampson4(&f, k);
            for (l, &dl) in d.iter().enumerate() {
                let inl = dl <= thresh_sq;
                mask[k + l] = inl;
                count += inl as usize;
                cost += if inl { dl } else { thresh_sq };
            }
            k += 4;
        }
        while k < n {
            let d = sampson_kernel(&f, s.u1[k], s.v1[k], s.u2[k], s.v2[k]);
            let inl = d <= thresh_sq;
            mask[k] = inl;
            count += inl as usize;
            cost += if inl { d } else { thresh_sq };
            k += 1;
        }
        (count, cost)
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
    pub fn len(&self) -> usize {
        self.u1.len()
    }

    /// Squared Sampson distances of 4 consecutive matches starting at `k` (4 independent
    /// lanes written out so that the compiler vectorizes them).
    #[inline(always)]
    fn sampson4(&self, f: &[f64; 9], k: usize) -> [f64; 4] {
        let mut x = [0.0; 4];
        let mut y = [0.0; 4];
        let mut xp = [0.0; 4];
        let mut yp = [0.0; 4];
        x.copy_from_slice(&self.u1[k..k + 4]);
        y.copy_from_slice(&self.v1[k..k + 4]);
        xp.copy_from_slice(&self.u2[k..k + 4]);
        yp.copy_from_slice(&self.v2[k..k + 4]);
        let mut out = [0.0; 4];
        for l in 0..4 {
            let a = f[0] * x[l] + f[1] * y[l] + f[2];
            let b = f[3] * x[l] + f[4] * y[l] + f[5];
            let c = f[6] * x[l] + f[7] * y[l] + f[8];
            let a2 = f[0] * xp[l] + f[3] * yp[l] + f[6];
            let b2 = f[1] * xp[l] + f[4] * yp[l] + f[7];
            let e = xp[l] * a + yp[l] * b + c;
            out[l] = e * e / (a * a + b * b + a2 * a2 + b2 * b2);
        }
        out
    }

    /// MSAC cost Σ min(d², τ²) of the Sampson distances with bail-out every 64 matches.
    pub fn sampson_cost(&self, m: &Matrix3<f64>, thresh_sq: f64, bail_out: f64) -> Option<f64> {
        let f = row_major(m);
        let n = self.len();
        let mut total = 0.0;
        let mut k = 0;
        while k < n {
            let end = (k + 64).min(n);
            let mut acc = [0.0; 4];
            while k + 4 <= end {
                let d = self.sampson4(&f, k);
                for l in 0..4 {
                    // Branch-free truncation; NaN (den = 0) maps to τ².
                    acc[l] += if d[l] < thresh_sq { d[l] } else { thresh_sq };
                }
                k += 4;
            }
            while k < end {
                let d = sampson_kernel(&f, self.u1[k], self.v1[k], self.u2[k], self.v2[k]);
                acc[0] += if d < thresh_sq { d } else { thresh_sq };
                k += 1;
            }
            total += (acc[0] + acc[1]) + (acc[2] + acc[3]);
            // Exact bail-out, plus a statistical one on the (scrambled) prefix: a model whose
            // partial cost exceeds the best model's pro-rata cost by 3 standard deviations
            // (each term lies in [0, τ²]) is rejected early (cf. the T(d,d) / SPRT tests).
            let m = end as f64;
            if total > bail_out
                || (end < n && total > bail_out * m / n as f64 + 1.5 * thresh_sq * m.sqrt())
            {
                return None;
            }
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

/// RANSAC problem for F: matches stored once (scrambled, pixels); Hartley normalization is
/// applied on the fly when fitting.
pub struct FundamentalProblem {
    m: Matches,
    n1: Normalization,
    n2: Normalization,
    t1: Matrix3<f64>,
    t2t: Matrix3<f64>,
}

impl FundamentalProblem {
    /// Prepares the problem (normalization computed once).
    pub fn new(x1: &[Vector2<f64>], x2: &[Vector2<f64>]) -> Result<Self, SlamError> {
        check_input(x1, x2, 8)?;
        let (n1, n2) = (hartley(x1)?, hartley(x2)?);
        Ok(FundamentalProblem {
            m: Matches::new(x1, x2),
            n1,
            n2,
            t1: n1.matrix(),
            t2t: n2.matrix().transpose(),
        })
    }

    #[inline]
    fn row(&self, i: usize) -> [f64; 9] {
        let (a, b, c, d) = self.m.get(i);
        let (s1, s2) = (self.n1.scale, self.n2.scale);
        let (c1, c2) = (self.n1.centroid, self.n2.centroid);
        epipolar_row(
            s1 * (a - c1.x),
            s1 * (b - c1.y),
            s2 * (c - c2.x),
            s2 * (d - c2.y),
        )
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
        self.m.len()
    }
    fn fit_minimal(&self, s: &[usize]) -> Vec<Matrix3<f64>> {
        let rows: Vec<[f64; 9]> = s.iter().map(|&i| self.row(i)).collect();
        nullspace9(&rows, 1)
            .and_then(|b| self.denormalize(&b[0]))
            .into_iter()
            .collect()
    }
    fn fit_refine(&self, idx: &[usize]) -> Option<Matrix3<f64>> {
        let mut ata = Matrix9::zeros();
        for &i in idx {
            accumulate(&mut ata, &self.row(i));
        }
        self.denormalize(&smallest_eigvec(ata)?)
    }
    fn residual_sq(&self, f: &Matrix3<f64>, i: usize) -> f64 {
        self.m.sampson_sq(f, i)
    }
    fn classify(&self, f: &Matrix3<f64>, thresh_sq: f64, mask: &mut [bool]) -> (usize, f64) {
        self.m.classify(f, thresh_sq, mask)
    }
    fn to_caller_order(&self, mask: Vec<bool>) -> Vec<bool> {
        self.m.unscramble(mask)
    }
    fn random_order(&self) -> bool {
        true
    }
    fn inlier_prefix(
        &self,
        model: &Matrix3<f64>,
        thresh_sq: f64,
        max: usize,
        out: &mut Vec<usize>,
    ) -> usize {
        self.m.inlier_prefix(model, thresh_sq, max, out)
    }
    fn cost(&self, f: &Matrix3<f64>, thresh_sq: f64, bail_out: f64) -> Option<f64> {
        self.m.soa.sampson_cost(f, thresh_sq, bail_out)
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
