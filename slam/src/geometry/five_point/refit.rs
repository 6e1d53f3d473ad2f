//! The least-squares refit of E on an inlier set (LO-RANSAC steps and the final refit): the
//! normalized 8-point normal equations AᵀA (Eq 4.89–4.91, Hartley-normalized), their smallest
//! eigenvector, then the singular-value correction (Eq 4.92–4.95).
//!
//! The smallest eigenvector is computed by inverse iteration: with AᵀA + δI = L Lᵀ (Cholesky,
//! δ = 10⁻¹³ tr AᵀA keeps it positive definite when AᵀA is singular), each step v ← (L Lᵀ)⁻¹ v
//! shrinks the other components by (λ₁ + δ)/(λᵢ + δ), i = 2..9. For a well-determined E
//! (λ₁ ≪ λ₂) it converges in a few steps, about 5× faster than a full symmetric
//! eigendecomposition; when it does not converge within [`MAX_STEPS`] (λ₁ ≈ λ₂: a degenerate,
//! e.g. planar, inlier set), the full decomposition is used.

use super::super::linalg::{smallest_eigvec, Matrix9};

/// Inverse-iteration steps before falling back to the full eigendecomposition.
const MAX_STEPS: usize = 12;

/// Unit eigenvector of the smallest eigenvalue of the symmetric matrix given by its upper
/// triangle (sign arbitrary); `None` when it is not finite.
#[allow(clippy::needless_range_loop)]
pub(super) fn smallest_eigvec_fast(ata: &Matrix9) -> Option<[f64; 9]> {
    let mut l = [[0.0; 9]; 9];
    for i in 0..9 {
        for j in 0..=i {
            l[i][j] = ata[(j, i)];
        }
    }
    if !l.iter().flatten().all(|v| v.is_finite()) {
        return None;
    }
    let trace: f64 = (0..9).map(|i| l[i][i]).sum();
    if !(trace > 0.0) || !cholesky_shifted(&mut l, 1e-13 * trace) {
        return smallest_eigvec(*ata);
    }
    let mut v: [f64; 9] = std::array::from_fn(|i| 1.0 + 0.1 * i as f64);
    normalize(&mut v);
    for _ in 0..MAX_STEPS {
        // Solve L y = v, then Lᵀ w = y.
        let mut w = v;
        for i in 0..9 {
            let mut s = w[i];
            for k in 0..i {
                s -= l[i][k] * w[k];
            }
            w[i] = s / l[i][i];
        }
        for i in (0..9).rev() {
            let mut s = w[i];
            for k in i + 1..9 {
                s -= l[k][i] * w[k];
            }
            w[i] = s / l[i][i];
        }
        if !normalize(&mut w) {
            break;
        }
        let sign = if w.iter().zip(&v).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
            -1.0
        } else {
            1.0
        };
        let change = w
            .iter()
            .zip(&v)
            .map(|(a, b)| (a - sign * b).powi(2))
            .sum::<f64>();
        v = w;
        if change < 1e-28 {
            return Some(v);
        }
    }
    smallest_eigvec(*ata)
}

/// In-place Cholesky factorization of A + δI (lower triangle of `a` given and replaced by L);
/// false when a pivot is not positive.
#[allow(clippy::needless_range_loop)]
fn cholesky_shifted(a: &mut [[f64; 9]; 9], delta: f64) -> bool {
    for j in 0..9 {
        let mut d = a[j][j] + delta;
        for k in 0..j {
            d -= a[j][k] * a[j][k];
        }
        if !(d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        a[j][j] = d;
        for i in j + 1..9 {
            let mut s = a[i][j];
            for k in 0..j {
                s -= a[i][k] * a[j][k];
            }
            a[i][j] = s / d;
        }
    }
    true
}

/// Scales to unit norm; false when the norm is zero or not finite.
fn normalize(v: &mut [f64; 9]) -> bool {
    let n = v.iter().map(|a| a * a).sum::<f64>().sqrt();
    if !(n > 0.0 && n.is_finite()) {
        return false;
    }
    v.iter_mut().for_each(|a| *a /= n);
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// AᵀA of `m` random rows near a hyperplane (normal `e`) plus `noise`.
    fn normal(rng: &mut ChaCha8Rng, e: &[f64; 9], m: usize, noise: f64) -> Matrix9 {
        let mut ata = Matrix9::zeros();
        for _ in 0..m {
            let mut r: [f64; 9] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let d: f64 = r.iter().zip(e).map(|(a, b)| a * b).sum();
            for (ri, ei) in r.iter_mut().zip(e) {
                *ri += (rng.random_range(-1.0..1.0) * noise - d) * ei;
            }
            for i in 0..9 {
                for j in i..9 {
                    ata[(i, j)] += r[i] * r[j];
                }
            }
        }
        ata
    }

    #[test]
    fn matches_the_full_eigendecomposition() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let mut worst = 0.0_f64;
        for (k, noise) in [0.0, 1e-6, 1e-3, 1e-2, 0.1]
            .iter()
            .cycle()
            .take(200)
            .enumerate()
        {
            let mut e: [f64; 9] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            normalize(&mut e);
            let ata = normal(&mut rng, &e, 20 + 10 * (k % 50), *noise);
            let fast = smallest_eigvec_fast(&ata).unwrap();
            let full = smallest_eigvec(ata).unwrap();
            let dist = |s: f64| -> f64 {
                fast.iter()
                    .zip(&full)
                    .map(|(a, b)| (a - s * b).powi(2))
                    .sum()
            };
            worst = worst.max(f64::sqrt(dist(1.0).min(dist(-1.0))));
        }
        println!("inverse iteration vs full eigendecomposition: worst distance {worst:.1e}");
        assert!(worst < 1e-10, "{worst:e}");
        let mut bad = Matrix9::identity();
        bad[(2, 5)] = f64::NAN;
        assert!(smallest_eigvec_fast(&bad).is_none());
        // A 2-D nullspace (degenerate): still a unit null vector.
        let mut deg = Matrix9::identity();
        deg[(0, 0)] = 0.0;
        deg[(1, 1)] = 0.0;
        let v = smallest_eigvec_fast(&deg).unwrap();
        assert!((v[0].hypot(v[1]) - 1.0).abs() < 1e-12, "{v:?}");
    }
}
