//! The RANSAC problem shared by the epipolar estimators (F by the 8-point algorithm in
//! [`super::fundamental`], E by the 5-point algorithm in [`super::five_point`]): the matches,
//! stored once in a scrambled structure-of-arrays order, their Hartley normalization (thesis
//! Eq 4.91), and the tight Sampson-distance loops used for scoring, classification and the
//! local optimization. Only the minimal and least-squares fits differ between F and E; they are
//! supplied by an [`EpipolarSolver`], and [`EpipolarProblem`] implements [`RansacProblem`] once
//! for both.
//!
//! The residual is the Sampson distance of [`super::sampson::sampson_sq`] (pixels for F,
//! normalized units for E).

use std::marker::PhantomData;

use nalgebra::{Matrix3, Vector2};

use super::linalg::Matrix9;
use super::normalize::{hartley, Normalization};
use super::ransac::RansacProblem;
use super::sampson::{epipolar_row, sampson_sq};
use crate::error::SlamError;

/// The model-specific part of an epipolar RANSAC problem (minimal and least-squares fits).
pub trait EpipolarSolver: Sized {
    /// Size of a minimal sample.
    const SAMPLE_SIZE: usize;
    /// Checks the caller's matches before the problem is built (lengths, count).
    fn check(x1: &[Vector2<f64>], x2: &[Vector2<f64>]) -> Result<(), SlamError>;
    /// All models fitting the minimal sample `s` (stored positions).
    fn fit_minimal(p: &EpipolarProblem<Self>, s: &[usize]) -> Vec<Matrix3<f64>>;
    /// Least-squares model on the stored positions `idx`.
    fn fit_refine(p: &EpipolarProblem<Self>, idx: &[usize]) -> Option<Matrix3<f64>>;
}

/// An epipolar RANSAC problem: matches stored once (scrambled), Hartley normalization computed
/// once and applied on the fly when fitting; `S` supplies the fits.
pub struct EpipolarProblem<S> {
    pub(crate) m: Matches,
    pub(crate) n1: Normalization,
    pub(crate) n2: Normalization,
    /// T1 (view-1 normalization).
    pub(crate) t1: Matrix3<f64>,
    /// T2ᵀ (view-2 normalization, transposed), so that M = T2ᵀ M̂ T1.
    pub(crate) t2t: Matrix3<f64>,
    solver: PhantomData<S>,
}

impl<S: EpipolarSolver> EpipolarProblem<S> {
    /// Prepares the problem (input checked by `S`, normalization computed once).
    pub fn new(x1: &[Vector2<f64>], x2: &[Vector2<f64>]) -> Result<Self, SlamError> {
        S::check(x1, x2)?;
        let (n1, n2) = (hartley(x1)?, hartley(x2)?);
        Ok(EpipolarProblem {
            m: Matches::new(x1, x2),
            n1,
            n2,
            t1: n1.matrix(),
            t2t: n2.matrix().transpose(),
            solver: PhantomData,
        })
    }

    /// The epipolar row (Eq 4.90) of the match stored at `i`, Hartley-normalized.
    #[inline]
    pub(crate) fn normalized_row(&self, i: usize) -> [f64; 9] {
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
    /// The normal matrix AᵀA (upper triangle, Eq 4.91) of the Hartley-normalized epipolar rows
    /// of the matches stored at `idx`. A row is the Kronecker product x̂2 ⊗ x̂1 of the homogeneous
    /// points, so (AᵀA)[3i+j][3k+l] = Σ x̂2ᵢ x̂2ₖ x̂1ⱼ x̂1ₗ: the 36 moments of the 6 distinct
    /// products of each point are accumulated (36 multiply-adds a match instead of 45) and the
    /// 9×9 matrix is assembled once.
    pub(crate) fn normal_matrix(&self, idx: &[usize]) -> Matrix9 {
        let (s1, s2) = (self.n1.scale, self.n2.scale);
        let (c1, c2) = (self.n1.centroid, self.n2.centroid);
        let mut mom = [[0.0; 6]; 6];
        for &i in idx {
            let (a, b, c, d) = self.m.get(i);
            let (u1, v1) = (s1 * (a - c1.x), s1 * (b - c1.y));
            let (u2, v2) = (s2 * (c - c2.x), s2 * (d - c2.y));
            let p1 = [u1 * u1, u1 * v1, u1, v1 * v1, v1, 1.0];
            let p2 = [u2 * u2, u2 * v2, u2, v2 * v2, v2, 1.0];
            for (row, &q2) in mom.iter_mut().zip(&p2) {
                for (m, &q1) in row.iter_mut().zip(&p1) {
                    *m += q2 * q1;
                }
            }
        }
        // Index of the product xᵢxₖ (i, k ∈ 0..3) among the 6 distinct ones.
        const PAIR: [[usize; 3]; 3] = [[0, 1, 2], [1, 3, 4], [2, 4, 5]];
        let mut ata = Matrix9::zeros();
        for r in 0..9 {
            for c in r..9 {
                let (i, j, k, l) = (r / 3, r % 3, c / 3, c % 3);
                ata[(r, c)] = mom[PAIR[i][k]][PAIR[j][l]];
            }
        }
        ata
    }
}

impl<S: EpipolarSolver> RansacProblem for EpipolarProblem<S> {
    type Model = Matrix3<f64>;
    fn sample_size(&self) -> usize {
        S::SAMPLE_SIZE
    }
    fn num_data(&self) -> usize {
        self.m.len()
    }
    fn fit_minimal(&self, s: &[usize]) -> Vec<Matrix3<f64>> {
        S::fit_minimal(self, s)
    }
    fn fit_refine(&self, idx: &[usize]) -> Option<Matrix3<f64>> {
        S::fit_refine(self, idx)
    }
    fn residual_sq(&self, m: &Matrix3<f64>, i: usize) -> f64 {
        self.m.sampson_sq(m, i)
    }
    fn classify(&self, m: &Matrix3<f64>, thresh_sq: f64, mask: &mut [bool]) -> (usize, f64) {
        self.m.classify(m, thresh_sq, mask)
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
    fn cost(&self, m: &Matrix3<f64>, thresh_sq: f64, bail_out: f64) -> Option<f64> {
        self.m.soa.sampson_cost(m, thresh_sq, bail_out)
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
        // Branch-free compaction: every index is written, the write position advances only
        // for inliers (the inlier test is unpredictable, a branch would mispredict often).
        let base = out.len();
        out.resize(base + n, 0);
        let buf = &mut out[base..];
        let mut w = 0;
        let mut k = 0;
        while k + 4 <= n {
            let d = self.soa.sampson4(&f, k);
            for (l, &dl) in d.iter().enumerate() {
                buf[w] = k + l;
                w += (dl <= thresh_sq) as usize;
            }
            k += 4;
            if w >= max {
                out.truncate(base + w);
                return k;
            }
        }
        while k < n {
            let s = &self.soa;
            buf[w] = k;
            w += (sampson_kernel(&f, s.u1[k], s.v1[k], s.u2[k], s.v2[k]) <= thresh_sq) as usize;
            k += 1;
        }
        out.truncate(base + w);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::five_point::FivePoint;
    use crate::geometry::linalg::accumulate;

    #[test]
    fn moment_normal_matrix_equals_stacked_rows() {
        let x1: Vec<Vector2<f64>> = (0..37)
            .map(|i| Vector2::new((i * 17 % 23) as f64 * 13.0, (i * 7 % 19) as f64 * 9.0))
            .collect();
        let x2: Vec<Vector2<f64>> = x1
            .iter()
            .enumerate()
            .map(|(i, p)| p * 0.9 + Vector2::new(3.0 + (i % 5) as f64, -2.0))
            .collect();
        let p = EpipolarProblem::<FivePoint>::new(&x1, &x2).unwrap();
        let idx: Vec<usize> = (0..37).step_by(2).collect();
        let mut want = Matrix9::zeros();
        for &i in &idx {
            accumulate(&mut want, &p.normalized_row(i));
        }
        let got = p.normal_matrix(&idx);
        let worst = (0..9)
            .flat_map(|r| (r..9).map(move |c| (r, c)))
            .map(|rc| (got[rc] - want[rc]).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12 * want.amax(), "worst {worst:e}");
    }
}
